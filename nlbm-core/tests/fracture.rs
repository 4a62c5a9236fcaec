//! Fracture: failure criterion, pre-existing cracks, loading to failure.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::specimens::*;
use common::*;
use nlbm_core::analysis::affine_gradient;
use nlbm_core::crack::cut_bonds;
use nlbm_core::failure::max_bond_energy;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;

/// Hand value: the applied displacement at which the most loaded bond of a
/// bar in uniform uniaxial stress reaches w0.
fn hand_breaking_strain<const D: usize>(m: &Model<D>, w0: f64) -> (f64, usize)
where
    Dim<D>: Space<D>,
{
    let k = m.stiffness;
    let stencil = <Dim<D> as Space<D>>::STENCIL;
    let first = <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
    // energy per unit eps_xx^2 of each bond direction under
    // eps = diag(1, -nu, -nu)
    let mut best = (0.0, 0);
    for (b, o) in stencil.iter().enumerate() {
        let len = (o.iter().map(|&x| (x * x) as f64).sum::<f64>()).sqrt();
        let n: Vec<f64> = o.iter().map(|&x| x as f64 / len).collect();
        let e: Vec<f64> = (0..D).map(|d| if d == 0 { 1.0 } else { -NU }).collect();
        let nen: f64 = (0..D).map(|d| n[d] * n[d] * e[d]).sum();
        let t2: f64 = (0..D).map(|d| (e[d] * n[d] - nen * n[d]).powi(2)).sum();
        let kn = if b < first { k.kn1 } else { k.kn2 };
        let dl = len * A * nen;
        let w = 0.5 * kn * dl * dl + 0.5 * k.ks * t2;
        if w > best.0 {
            best = (w, b);
        }
    }
    ((w0 / best.0).sqrt(), best.1)
}

fn quasi(increments: usize, tol: f64) -> LoadingParams {
    LoadingParams {
        scheme: SchemeParams::QuasiStatic(Equilibrium::Relaxation(AdrParams {
            tolerance: tol,
            max_steps: 200_000,
            ..AdrParams::default()
        })),
        increments,
        drop_fraction: 0.0,
        ..LoadingParams::default()
    }
}

fn first_break<const D: usize>(r: &LoadingReport<D>) -> Option<usize> {
    r.breakages.first().map(|b| b.increment)
}

fn finite_history<const D: usize>(r: &LoadingReport<D>) -> bool {
    r.history.iter().all(|h| {
        [
            h.displacement,
            h.reaction,
            h.stored_energy,
            h.dissipated_energy,
            h.residual,
        ]
        .iter()
        .all(|x| x.is_finite())
    })
}

/// Increments per hand breaking displacement: the hand value falls in the
/// middle of increment 51, so rounding cannot move the first break.
const PER_DELTA_C: f64 = 50.5;

fn tension_bar<const D: usize>(counts: [usize; D])
where
    Dim<D>: Space<D>,
{
    let (m0, _) = bar(counts, 1.0);
    let failure = Failure::from_fracture_energy::<D>(GC, section_of::<D>(), A).unwrap();
    let w0 = failure.critical_energy;
    let (eps_c, bond) = hand_breaking_strain(&m0, w0);
    // the axis bond along the load carries the most: kn1 (a eps)^2 / 2 = w0
    assert_eq!(bond, 0, "{D}D: most loaded bond {bond}");
    let closed = (2.0 * w0 / (m0.stiffness.kn1 * A * A)).sqrt();
    assert!(rel(eps_c, closed) < 1e-14);
    let grip = (counts[0] - 1) as f64 * A;
    let delta_c = eps_c * grip;
    let rate = delta_c / PER_DELTA_C;
    let (m, mut bc) = bar(counts, rate);
    let mut state = State::new(&m);
    let before = 45usize;
    let p = quasi(before, 1e-9);

    // 1. up to 0.89 delta_c: nothing breaks; measure the state
    let r = loading::run(&m, &mut bc, &mut state, &failure, &p).unwrap();
    assert!(r.breakages.is_empty(), "{D}D: broke before delta_c");
    assert_eq!(r.stop, Stop::Completed);
    let last = r.history.last().unwrap();
    let delta = before as f64 * rate;
    // linear elastic, nothing broken: stored energy = work = R delta / 2.
    // Gate 1e-3, not round-off: the paper's tangential pair force is not
    // the exact gradient of the bond energy (force.rs), so work and stored
    // energy differ where the strain is not uniform (measured 2.1e-5 in
    // 2D, 3.8e-4 in 3D, printed below).
    let work = 0.5 * last.reaction * delta;
    assert!(
        rel(last.stored_energy, work) < 1e-3,
        "{D}D: stored {:e} vs R delta / 2 = {work:e}",
        last.stored_energy
    );
    let ext: [f64; D] = std::array::from_fn(|d| counts[d] as f64 * A);
    let g = affine_gradient(
        &m.lattice,
        &state.u,
        &Selection::Box {
            min: std::array::from_fn(|d| 0.25 * ext[d]),
            max: std::array::from_fn(|d| 0.75 * ext[d]),
        },
    )
    .unwrap();
    let (w_max, _) = max_bond_energy(&m, &state, Compression::Holds);
    let w_uniform = w0 * (delta / delta_c).powi(2);
    // concentration of the most loaded bond over the uniform bar
    let kappa = w_max / w_uniform;
    // predicted breaking displacement: the energy grows as delta^2
    let delta_pred = delta_c / kappa.sqrt();
    let n_pred = (delta_pred / rate).ceil() as usize;
    println!(
        "{D}D {counts:?}: hand eps_c = {eps_c:.6e}, delta_c = {delta_c:.6e} m; at {before} \
         increments: interior eps_xx = {:.6e} (uniform {:.6e}), nu = {:.5}, stored/work - 1 = \
         {:.2e}, max bond energy / uniform = {kappa:.6} -> predicted break at {:.5} delta_c \
         (increment {n_pred})",
        g[0][0],
        delta / grip,
        -g[1][1] / g[0][0],
        last.stored_energy / work - 1.0,
        delta_pred / delta_c,
    );
    // the interior strain is the mean one up to the end effects of the
    // grips (measured 0.09 % in 2D, 0.59 % in the short 3D bar; gate 1 %)
    assert!(
        rel(g[0][0], delta / grip) < 1e-2,
        "{D}D: eps_xx {}",
        g[0][0]
    );
    // Hand value against the measured bar: the bonds next to the grips
    // carry a little more stretch than the uniform field (measured kappa =
    // 1.014 in 2D, 1.023 in 3D), so the bar breaks up to about 1 % below
    // the hand value: gate 2 %.
    let gate = 0.02;
    assert!(
        rel(delta_pred, delta_c) < gate,
        "{D}D: predicted break {delta_pred:e} vs hand {delta_c:e}"
    );

    // 2. continue: the first bonds break in the increment that crosses the
    //    predicted displacement, exactly (the check runs once per increment)
    let p2 = quasi(40, 1e-9);
    let r2 = loading::run(&m, &mut bc, &mut state, &failure, &p2).unwrap();
    let fb = first_break(&r2).map(|i| i + before);
    assert_eq!(fb, Some(n_pred), "{D}D: first break not where predicted");
    let first = &r2.breakages[0].bond;
    println!(
        "  first break at increment {n_pred}, delta = {:.6e} m = {:.4} delta_c ({} bonds in \
         that check, energy {:.5} w0); stop {:?} after {} more increments, {} bonds broken, \
         dissipated {:.4e} J",
        n_pred as f64 * rate,
        n_pred as f64 * rate / delta_c,
        r2.breakages
            .iter()
            .filter(|b| b.increment + before == n_pred)
            .count(),
        first.energy / w0,
        r2.stop,
        r2.increments,
        r2.breakages.len(),
        r2.dissipated_energy
    );
    assert!(first.energy > w0);
    assert!(finite_history(&r2));
}

#[test]
fn bar_in_tension_breaks_at_the_hand_strain_2d() {
    tension_bar::<2>([20, 5]);
}

#[test]
fn bar_in_tension_breaks_at_the_hand_strain_3d() {
    tension_bar::<3>([12, 4, 4]);
}

fn compressed<const D: usize>(counts: [usize; D])
where
    Dim<D>: Space<D>,
{
    let (m0, _) = bar(counts, 1.0);
    let failure = Failure::from_fracture_energy::<D>(GC, section_of::<D>(), A).unwrap();
    let (eps_c, _) = hand_breaking_strain(&m0, failure.critical_energy);
    let delta_c = eps_c * (counts[0] - 1) as f64 * A;
    let rate = -delta_c / PER_DELTA_C;
    // to 1.5 times the tension-breaking displacement, in compression: the
    // lateral bonds stretch by nu eps (energy nu^2 w0 * 2.25 = 0.09 w0)
    let (m, mut bc) = bar(counts, rate);
    let mut state = State::new(&m);
    let r = loading::run(&m, &mut bc, &mut state, &failure, &quasi(76, 1e-8)).unwrap();
    assert_eq!(r.stop, Stop::Completed);
    assert!(r.breakages.is_empty(), "{D}D: compression broke bonds");
    assert_eq!(state.bonds.intact_count(), m.lattice.bond_count());
    // the body resists the imposed motion: R > 0 in the documented
    // convention whatever the direction of the motion
    assert!(r.history.last().unwrap().reaction > 0.0);
    // the same load with compressed bonds allowed to break: they go at the
    // tension value, since the energy is quadratic in the stretch
    let (m, mut bc) = bar(counts, rate);
    let mut state = State::new(&m);
    let breaks = Failure {
        compression: Compression::Breaks,
        ..failure
    };
    let r = loading::run(&m, &mut bc, &mut state, &breaks, &quasi(76, 1e-8)).unwrap();
    let fb = first_break(&r).expect("compressed bonds break when allowed to");
    println!("{D}D compression with Compression::Breaks: first break at increment {fb}");
    // as in tension: within 2 % of the hand value (the lateral expansion
    // changes the end effect slightly)
    assert!(
        (fb as f64 / PER_DELTA_C - 1.0).abs() < 0.02 + 1.0 / PER_DELTA_C,
        "{D}D: {fb}"
    );
    assert!(r.breakages[0].bond.stretch < 0.0);
}

#[test]
fn a_block_compressed_by_the_tension_breaking_strain_stays_intact() {
    compressed::<2>([20, 5]);
    compressed::<3>([12, 4, 4]);
}

fn count<const D: usize>(counts: [usize; D], crack: Crack<D>) -> usize
where
    Dim<D>: Space<D>,
{
    let lat = Lattice::<D>::new(&LatticeSpec::boxed(A, counts)).unwrap();
    let cut = cut_bonds(&lat, &crack).unwrap();
    let mut bonds = nlbm_core::strain::BondState::new(&lat);
    let n = insert_crack(&lat, &mut bonds, &crack).unwrap();
    assert_eq!(n, cut.len());
    assert_eq!(bonds.intact_count(), lat.bond_count() - n);
    // a second insertion finds nothing left to break
    assert_eq!(insert_crack(&lat, &mut bonds, &crack).unwrap(), 0);
    n
}

#[test]
fn pre_cracks_cut_exactly_the_expected_bonds_2d() {
    let seg = |x0: f64, y0: f64, x1: f64, y1: f64| Crack::Segment {
        start: [x0 * A, y0 * A],
        end: [x1 * A, y1 * A],
    };
    // Along y = 5a (between rows 4 and 5), from x = 3a to 3a + L a, L = 6:
    // particles sit at (i + 1/2) a. Vertical bonds cross at x = 3.5 .. 8.5:
    // L = 6. Each pair of diagonals between the rows crosses at an integer
    // x; tips included (closed crack): x = 3 .. 9, L + 1 = 7 points, two
    // bonds each. 6 + 14 = 3 L + 2 = 20.
    assert_eq!(count([12, 10], seg(3.0, 5.0, 9.0, 5.0)), 20);
    // the same crack given backwards: same bonds
    assert_eq!(count([12, 10], seg(9.0, 5.0, 3.0, 5.0)), 20);
    // an edge crack from x = 0 (the body's edge; no bond crosses there):
    // L vertical + 2 L diagonals = 3 L = 18
    assert_eq!(count([12, 10], seg(0.0, 5.0, 6.0, 5.0)), 18);
    // started outside the body: the same
    assert_eq!(count([12, 10], seg(-3.0, 5.0, 6.0, 5.0)), 18);
    // a crack through the centres of row 5 (y = 5.5 a), from x = 2a to 7a,
    // direction +x: normal +y, so the row is on the positive side and only
    // its bonds to row 4 are cut: 5 particles (x = 2.5 .. 6.5) x 3 bonds
    // (down, down-left, down-right), all crossing at the particle itself.
    assert_eq!(count([12, 10], seg(2.0, 5.5, 7.0, 5.5)), 15);
    // backwards: normal -y, the bonds to row 6 instead: again 15
    assert_eq!(count([12, 10], seg(7.0, 5.5, 2.0, 5.5)), 15);
    // Inclined at 45 deg on y = x + a/2, which passes through no particle:
    // with particle (i, j) at (i + 1/2, j + 1/2) a, the line is crossed by
    // vertical bonds of j = i (at x = i + 1/2), anti-diagonals from j = i + 1
    // (x = i + 3/4), horizontal bonds of j = i + 1 (x = i + 1) and
    // anti-diagonals from j = i + 2 (x = i + 5/4): one crossing at every
    // quarter spacing in x; diagonals along (1, 1) are parallel to it. From
    // x = 2.1 a to 5.9 a the quarter points 2.25 .. 5.75: 15 bonds.
    assert_eq!(count([10, 10], seg(2.1, 2.6, 5.9, 6.4)), 15);
}

#[test]
fn pre_cracks_cut_exactly_the_expected_bonds_3d() {
    // Rectangle in the plane z = 3a, x in [2a, 5a] (Lx = 3), y in [1a, 5a]
    // (Ly = 4). Bonds through the plane: axis z bonds at cell centres
    // (Lx Ly = 12); xz face diagonals, two through each point (integer x,
    // half-integer y): (Lx + 1) Ly points, 2 (Lx + 1) Ly = 32; yz diagonals
    // likewise 2 Lx (Ly + 1) = 30; xy diagonals lie in z-planes. Total
    // 5 Lx Ly + 2 Lx + 2 Ly = 74.
    let rect = |c: [f64; 3], ea: [f64; 3], eb: [f64; 3]| Crack::Parallelogram {
        corner: c.map(|x| x * A),
        edge_a: ea.map(|x| x * A),
        edge_b: eb.map(|x| x * A),
    };
    assert_eq!(
        count(
            [8, 8, 6],
            rect([2.0, 1.0, 3.0], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0])
        ),
        74
    );
    // from the opposite corner with the edges reversed (same rectangle, same
    // normal): 74; edges swapped (normal flipped, no particle on the plane):
    // 74
    assert_eq!(
        count(
            [8, 8, 6],
            rect([5.0, 5.0, 3.0], [-3.0, 0.0, 0.0], [0.0, -4.0, 0.0])
        ),
        74
    );
    assert_eq!(
        count(
            [8, 8, 6],
            rect([2.0, 1.0, 3.0], [0.0, 4.0, 0.0], [3.0, 0.0, 0.0])
        ),
        74
    );
    // another orientation: the plane x = 4a, y in [1a, 4a] (3), z in [2a, 4a]
    // (2): 5 * 6 + 2 * 3 + 2 * 2 = 40
    assert_eq!(
        count(
            [8, 8, 6],
            rect([4.0, 1.0, 2.0], [0.0, 3.0, 0.0], [0.0, 0.0, 2.0])
        ),
        40
    );
}

/// Eq. 22 checked on the lattice: a crack across the whole body between two
/// lattice planes cuts 3 bonds per cell edge in 2D (3n - 2 across n cells:
/// the two outermost diagonals are missing) and 5 per cell face in 3D
/// (5nm - 2n - 2m). With w0 from Eqs. 23-24 those bonds hold, at w0 each,
/// w0 V^2 (3n - 2) against Gc A = w0 V^2 6 n (2D) and w0 V^2 (5nm - 2n - 2m)
/// against w0 V^2 10 nm (3D): the paper's N_c counts each cut bond twice, and
/// the energy balance of a clean straight crack tends to 1/2.
#[test]
fn a_straight_crack_dissipates_half_of_gc_a() {
    let n = 40usize;
    let lat = Lattice::<2>::new(&LatticeSpec::boxed(A, [n, 10])).unwrap();
    let crack = Crack::Segment {
        start: [-A, 5.0 * A],
        end: [(n + 1) as f64 * A, 5.0 * A],
    };
    let cut = cut_bonds(&lat, &crack).unwrap().len();
    assert_eq!(cut, 3 * n - 2);
    let section = Section::PlaneStress { thickness: H };
    let w0 = nlbm_core::material::critical_bond_energy::<2>(GC, section, A).unwrap();
    let v = A * A * H;
    let dissipated = cut as f64 * w0 * v * v;
    let balance = nlbm_core::failure::energy_balance(dissipated, GC, n as f64 * A * H).unwrap();
    let want = (3 * n - 2) as f64 / (6 * n) as f64;
    assert!(rel(balance, want) < 1e-12, "2D balance {balance}");

    let (nx, ny) = (12usize, 10usize);
    let lat = Lattice::<3>::new(&LatticeSpec::boxed(A, [nx, ny, 6])).unwrap();
    let crack = Crack::Parallelogram {
        corner: [-A, -A, 3.0 * A],
        edge_a: [(nx + 2) as f64 * A, 0.0, 0.0],
        edge_b: [0.0, (ny + 2) as f64 * A, 0.0],
    };
    let cut = cut_bonds(&lat, &crack).unwrap().len();
    assert_eq!(cut, 5 * nx * ny - 2 * nx - 2 * ny);
    let w0 = nlbm_core::material::critical_bond_energy::<3>(GC, Section::Solid, A).unwrap();
    let v = A * A * A;
    let balance =
        nlbm_core::failure::energy_balance(cut as f64 * w0 * v * v, GC, (nx * ny) as f64 * A * A)
            .unwrap();
    let want = (5 * nx * ny - 2 * nx - 2 * ny) as f64 / (10 * nx * ny) as f64;
    assert!(rel(balance, want) < 1e-12, "3D balance {balance}");
    println!(
        "straight-crack energy balance: 2D {:.4}, 3D {balance:.4}",
        (3 * n - 2) as f64 / (6 * n) as f64
    );
}

/// A small single-edge-notched plate pulled apart on its y faces.
#[test]
fn broken_bonds_never_heal() {
    let (m, mut bc, mut state) = sen_plate(16, 12, 5, 5e-8);
    let pre = state.bonds.intact().to_vec();
    let mut p = quasi(60, 1e-7);
    p.drop_fraction = 0.5;
    p.snapshots = (1..=60).collect();
    let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
    println!(
        "SEN 16x12 quasi-static: stop {:?} at increment {}, {} broken, peak {:.3} N",
        r.stop,
        r.increments,
        r.breakages.len(),
        r.peak_reaction
    );
    assert!(!r.breakages.is_empty(), "the plate must crack");
    // the intact set only shrinks: per particle the damage never falls,
    // and the pre-crack stays broken
    for w in r.snapshots.windows(2) {
        for (a, b) in w[0].damage.iter().zip(&w[1].damage) {
            assert!(b >= a, "damage fell from {a} to {b}");
        }
    }
    for (now, before) in state.bonds.intact().iter().zip(&pre) {
        assert_eq!(now & !before, 0, "a bond came back");
    }
    for w in r.history.windows(2) {
        assert!(w[1].broken >= w[0].broken);
    }
    // unload to zero: nothing heals
    let loaded = state.bonds.intact().to_vec();
    let mut back = Boundary::new(&m.lattice);
    let lat = &m.lattice;
    let top = bc.prescribed()[bc.prescribed().len() / 2].value.abs();
    let steps = 10usize;
    let r_back = top / steps as f64;
    back.prescribe(lat, &Selection::Face(Face::min(1)), 1, -top, r_back)
        .unwrap();
    back.prescribe(lat, &Selection::Face(Face::max(1)), 1, top, -r_back)
        .unwrap();
    back.fix(lat, &Selection::Nearest([16.0 * A, 0.0]), &[0])
        .unwrap();
    let r = loading::run(
        &m,
        &mut back,
        &mut state,
        &sen_failure(),
        &quasi(steps, 1e-7),
    )
    .unwrap();
    assert!(finite_history(&r));
    for (now, before) in state.bonds.intact().iter().zip(&loaded) {
        assert_eq!(now & !before, 0, "unloading restored a bond");
    }
}

fn bits(x: &[[f64; 2]]) -> Vec<u64> {
    x.iter()
        .flat_map(|v| v.iter().map(|c| c.to_bits()))
        .collect()
}

fn thread_invariance(scheme: Scheme) {
    // 1080 particles: more than one reduction block (1024) and several
    // parallel chunks (256)
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (rate, increments, tol) = match scheme {
                Scheme::StepPerIncrement => (2e-9, 3000, 1e-6),
                Scheme::QuasiStatic => (1.5e-7, 30, 1e-5),
                // the rate only names the loaded direction; the event limit
                Scheme::Events => (1.0, 10_000, 1e-5),
            };
            let (m, mut bc, mut state) = sen_plate(36, 30, 12, rate);
            let mut p = quasi(increments, tol);
            p.scheme = p.scheme.as_kind(scheme);
            p.drop_fraction = 0.3;
            let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
            (r, state)
        })
    };
    let (r1, s1) = run(1);
    let (r2, s2) = run(2);
    println!(
        "{scheme:?}: stop {:?} at increment {}, {} steps, {} broken",
        r1.stop,
        r1.increments,
        r1.steps,
        r1.breakages.len()
    );
    assert!(!r1.breakages.is_empty(), "{scheme:?}: nothing broke");
    assert_eq!(bits(&s1.u), bits(&s2.u), "{scheme:?}: displacements differ");
    assert_eq!(s1.bonds.intact(), s2.bonds.intact());
    assert_eq!(s1.bonds.broken_log(), s2.bonds.broken_log());
    assert_eq!(r1, r2, "{scheme:?}: reports differ");
    let hb = |r: &LoadingReport<2>| -> Vec<u64> {
        r.history
            .iter()
            .flat_map(|h| {
                [
                    h.displacement,
                    h.reaction,
                    h.stored_energy,
                    h.dissipated_energy,
                    h.residual,
                ]
                .map(f64::to_bits)
            })
            .collect()
    };
    assert_eq!(hb(&r1), hb(&r2), "{scheme:?}: history bits differ");
}

#[test]
fn a_step_per_increment_fracture_run_is_bit_identical_on_one_and_two_threads() {
    thread_invariance(Scheme::StepPerIncrement);
}

#[test]
fn a_quasi_static_fracture_run_is_bit_identical_on_one_and_two_threads() {
    thread_invariance(Scheme::QuasiStatic);
}

#[test]
fn an_event_driven_fracture_run_is_bit_identical_on_one_and_two_threads() {
    thread_invariance(Scheme::Events);
}

/// 30 % of the bonds of a block broken at random (seeded) while the
/// stepper is running: it takes the new densities in locally and relaxes to
/// the tolerance without diverging.
fn heavily_damaged<const D: usize>(counts: [usize; D])
where
    Dim<D>: Space<D>,
{
    use rand::{Rng, SeedableRng};
    let m = model(
        &LatticeSpec::boxed(A, counts),
        NU,
        section_of::<D>(),
        BondModel::Nlbm,
    );
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    let all: Vec<usize> = (0..D).collect();
    bc.fix(lat, &Selection::Face(Face::min(0)), &all).unwrap();
    bc.prescribe(lat, &Selection::Face(Face::max(0)), 0, 1e-6, 0.0)
        .unwrap();
    let mut state = State::new(&m);
    let params = AdrParams {
        tolerance: 1e-8,
        max_steps: 200_000,
        ..AdrParams::default()
    };
    let mut adr = Adr::new(&m, &state, &params).unwrap();
    let intact_density = adr.density().to_vec();
    for _ in 0..50 {
        adr.step(&m, &bc, &mut state).unwrap();
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(2024);
    let nb = <Dim<D> as Space<D>>::STENCIL.len();
    for i in 0..m.len() {
        for k in 0..nb {
            if state.bonds.is_intact(i, k) && lat.partner(i, k) > i && rng.random_bool(0.3) {
                state.bonds.break_bond(lat, i, k);
            }
        }
    }
    let frac = 1.0 - state.bonds.intact_count() as f64 / lat.bond_count() as f64;
    assert!((frac - 0.3).abs() < 0.05, "{D}D: broke {frac}");
    let mut steps = 0;
    let info = loop {
        let info = adr
            .step(&m, &bc, &mut state)
            .unwrap_or_else(|e| panic!("{D}D: damaged lattice: {e}"));
        steps += 1;
        if !info.updated || steps > params.max_steps {
            break info;
        }
    };
    assert!(!info.updated, "{D}D: no convergence in {steps} steps");
    assert!(info.residual <= params.tolerance);
    assert!(state.u.iter().flatten().all(|c| c.is_finite()));
    let umax = state.u.iter().flatten().fold(0.0f64, |a, c| a.max(c.abs()));
    // nothing runs away: displacements stay of the order of the load
    assert!(umax < 1e-4, "{D}D: max |u| = {umax:e}");
    let fresh = nlbm_core::solver::adr::fictitious_density(&m, &state, 1.0);
    assert_eq!(adr.density(), &fresh[..], "{D}D: local densities differ");
    let grew = fresh
        .iter()
        .zip(&intact_density)
        .filter(|(f, i)| f > i)
        .count();
    // the same relaxation from scratch converges as well
    let mut again = State::new(&m);
    again.bonds = state.bonds.clone();
    let solved = adr::solve(&m, &bc, &mut again, &params).unwrap();
    println!(
        "{D}D {counts:?}: {:.1} % of bonds broken, {grew} densities above the intact ones; \
         relaxed in {steps} steps after the damage (residual {:.2e}), {} from scratch, \
         max |u| {umax:.3e} m",
        100.0 * frac,
        info.residual,
        solved.iterations
    );
}

#[test]
fn a_heavily_damaged_lattice_relaxes_without_diverging_2d() {
    heavily_damaged::<2>([30, 15]);
}

#[test]
fn a_heavily_damaged_lattice_relaxes_without_diverging_3d() {
    heavily_damaged::<3>([10, 6, 6]);
}

#[test]
fn a_fully_broken_specimen_ends_cleanly() {
    // quasi-static: the deeply notched plate cracks through; with the drop
    // criterion off the run ends on separation, with the reaction relaxed
    // to zero. (With a 5-cell notch this small symmetric plate branches
    // towards the corners and keeps a ligament instead.)
    let (m, mut bc, mut state) = sen_plate(16, 12, 10, 2e-7);
    let mut p = quasi(200, 1e-7);
    p.drop_fraction = 0.0;
    let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
    let last = r.history.last().unwrap();
    println!(
        "quasi-static SEN 16x12 to separation: stop {:?} at increment {} ({} broken), peak {:.2} \
         N, final R {:.2e} N, stored {:.2e} J, dissipated {:.3e} J",
        r.stop,
        r.increments,
        r.breakages.len(),
        r.peak_reaction,
        last.reaction,
        last.stored_energy,
        last.dissipated_energy
    );
    assert_eq!(r.stop, Stop::Separated);
    assert!(r.increments < 200);
    assert!(finite_history(&r));
    assert!(state.u.iter().flatten().all(|c| c.is_finite()));
    // equilibrium of two free fragments: no reaction, no stored energy
    // (gates: the relaxation tolerance 1e-7 of the peak force scale)
    assert!(
        last.reaction.abs() < 1e-5 * r.peak_reaction,
        "R = {}",
        last.reaction
    );
    assert!(last.stored_energy < 1e-8 * last.dissipated_energy.max(1e-300));
    // the step-per-increment scheme ends on separation too
    let (m, mut bc, mut state) = sen_plate(16, 12, 10, 2e-9);
    let mut p = quasi(20_000, 1e-7);
    p.scheme = p.scheme.as_kind(Scheme::StepPerIncrement);
    p.drop_fraction = 0.0;
    p.record_every = 100;
    let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
    println!(
        "step-per-increment SEN 16x12: stop {:?} at increment {} ({} broken)",
        r.stop,
        r.increments,
        r.breakages.len()
    );
    assert_eq!(r.stop, Stop::Separated);
    assert!(finite_history(&r));
    assert!(state.u.iter().flatten().all(|c| c.is_finite()));
}

#[test]
fn loading_runs_report_their_status_and_reject_bad_input() {
    let (m, mut bc, mut state) = sen_plate(10, 8, 3, 1e-8);
    // a few small increments: nothing breaks, the run completes
    let mut p = quasi(3, 1e-6);
    p.record_every = 2;
    p.snapshots = vec![2];
    let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
    assert_eq!(r.stop, Stop::Completed);
    assert_eq!(r.increments, 3);
    // rows at 2 and at the last increment; one snapshot
    assert_eq!(
        r.history.iter().map(|h| h.increment).collect::<Vec<_>>(),
        [2, 3]
    );
    assert_eq!(r.snapshots.len(), 1);
    assert_eq!(r.snapshots[0].damage.len(), m.len());
    assert!(rel(r.history[1].displacement, 3e-8) < 1e-12);
    // a step limit too small for the relaxation: a status, not an error
    let mut tight = quasi(3, 1e-12);
    if let SchemeParams::QuasiStatic(Equilibrium::Relaxation(a)) = &mut tight.scheme {
        a.max_steps = 5;
    }
    let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &tight).unwrap();
    assert!(
        matches!(r.stop, Stop::SolverFailed(SolveError::NoConvergence { .. })),
        "{:?}",
        r.stop
    );
    // bad input
    let mut still = Boundary::new(&m.lattice);
    still
        .fix(&m.lattice, &Selection::Face(Face::min(1)), &[0, 1])
        .unwrap();
    let e = loading::run(&m, &mut still, &mut state, &sen_failure(), &p).unwrap_err();
    assert!(e.to_string().contains("nonzero rate"), "{e}");
    let mut bad = p.clone();
    bad.drop_fraction = 1.0;
    let e = loading::run(&m, &mut bc, &mut state, &sen_failure(), &bad).unwrap_err();
    assert!(e.to_string().contains("loading.drop_fraction"), "{e}");
    let e = Failure::new(-1.0).unwrap_err().to_string();
    assert!(e.contains("critical_energy") && e.contains("J/m^6"), "{e}");
    let e = nlbm_core::failure::energy_balance(1.0, 1.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("crack_area"), "{e}");
}

#[test]
fn unbreakable_bonds_are_never_overloaded() {
    // a 2D bar strained uniformly to twice the hand breaking strain: every
    // axis bond along x is overloaded, except those marked unbreakable
    // (every bond of the particles of the left half, both ends marked)
    let counts = [20, 6];
    let (m, _) = bar(counts, 1.0);
    let failure = Failure::from_fracture_energy::<2>(GC, section_of::<2>(), A).unwrap();
    let (eps_c, _) = hand_breaking_strain(&m, failure.critical_energy);
    let mut state = State::new(&m);
    for i in 0..m.len() {
        let x = m.lattice.position(i);
        state.u[i] = [2.0 * eps_c * x[0], -NU * 2.0 * eps_c * x[1]];
    }
    state.update_fields(&m);
    let half = 0.5 * counts[0] as f64 * A;
    let all = nlbm_core::failure::overloaded(&m, &state, &failure);
    let left_of = |b: &nlbm_core::failure::BrokenBond| {
        m.lattice.position(b.particle)[0] < half || m.lattice.position(b.partner)[0] < half
    };
    assert!(
        all.iter().any(left_of),
        "the unmarked bar overloads bonds on the left"
    );
    for i in 0..m.len() {
        if m.lattice.position(i)[0] < half {
            for k in 0..8 {
                state.bonds.make_unbreakable(&m.lattice, i, k);
            }
        }
    }
    let some = nlbm_core::failure::overloaded(&m, &state, &failure);
    assert!(!some.is_empty(), "the right half still breaks");
    assert!(!some.iter().any(left_of), "a marked bond was listed");
    // exactly the unmarked ones remain: the bonds with both ends on the right
    assert_eq!(some.len(), all.iter().filter(|b| !left_of(b)).count());
    let (w, _) = max_bond_energy(&m, &state, failure.compression);
    assert!(
        w > failure.critical_energy,
        "the right half's bonds count in the maximum"
    );
}
