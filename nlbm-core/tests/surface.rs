//! Gates of the surface correction (`nlbm_core::surface`): a
//! bar in uniaxial tension reads its moduli to 1 % at 40x20x20 with the
//! line-end factors, the whole corrected body stores the continuum's energy
//! under random homogeneous strains, the corrected kernel is the pair force
//! it claims to be, and the dilatation variant reads its moduli toward
//! nu = 1/2.
//!
//! Measured when the gates were set (static BiCGSTAB + multigrid on the
//! paper's form to 1e-10, the bar of `common::uniaxial`; `cargo run
//! --release -p nlbm-core --example surface_probe -- bar 40 0.2` prints
//! every method):
//!
//! | lattice | model, nu | E/E0 none | nu none | E/E0 line-end | nu line-end |
//! |---|---|---|---|---|---|
//! | 3D 20x10x10 | NLBM 0.2 | 0.93155 | 0.20683 | 0.99518 | 0.20010 |
//! | 3D 40x20x20 | NLBM 0.2 | 0.96580 | 0.20310 | 0.99726 | 0.20052 |
//! | 3D 40x20x20 | NLBM 0.3 | 0.96067 | 0.30693 | 0.99470 | 0.30077 |
//! | 3D 40x20x20 | classical | 0.96395 | 0.25490 | 0.99619 | 0.25066 |
//! | 2D ps 40x20 | NLBM 0.2 | 0.98169 | 0.19815 | 0.99878 | 0.20061 |
//! | 2D ps 40x20 | NLBM 0.3 | 0.98534 | 0.29919 | 0.99803 | 0.30111 |
//! | 3D 20x10x10 | dilatation 0.45 | 0.90897 | 0.45124 | 0.98372 | 0.45044 |
//!
//! The other methods at 40x20x20, nu = 0.2 (E/E0, nu): volume 1.02691,
//! 0.20847; energy-probe 1.00625, 0.20519; force-fit 1.00375, 0.20002;
//! energy-fit: factors from -24 to 30, an indefinite lattice (the fit is
//! ill-posed at faces normal to a strain: module docs of `surface`).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method as Krylov, Preconditioner, StaticParams};
use nlbm_core::strain::{compute_strain, BondState};
use nlbm_core::surface::{BondFactors, Method};
use rand::{Rng, SeedableRng};

fn line_end<const D: usize>(m: Model<D>) -> Model<D>
where
    Dim<D>: Space<D>,
{
    let f =
        BondFactors::compute(&m.lattice, m.lattice.bonds(), &m.stiffness, Method::LineEnd).unwrap();
    m.with_surface(f).unwrap()
}

/// The bar of `common::uniaxial`, solved statically (the same equilibrium
/// as ADR to the tolerance, in a fraction of the time).
fn bar<const D: usize>(m: &Model<D>) -> Apparent
where
    Dim<D>: Space<D>,
{
    uniaxial_with(m, |m, bc, state| {
        let p = StaticParams {
            form: Form::Paper,
            method: Krylov::BiCgStab,
            preconditioner: Preconditioner::Multigrid,
            tolerance: 1e-10,
            max_iterations: 500,
            ..StaticParams::default()
        };
        statics::solve(m, bc, state, &p).unwrap().iterations
    })
}

fn block(n: usize, nu: f64, bonds: BondModel) -> Model<3> {
    model(
        &LatticeSpec::boxed(0.02, [n, n / 2, n / 2]),
        nu,
        Section::Solid,
        bonds,
    )
}

#[test]
fn the_corrected_3d_bar_reads_its_moduli_to_one_percent() {
    // the acceptance gates at 40x20x20: E and nu within 1 % (measured, line-end:
    // E 0.27 % and 0.53 % low, nu 0.26 % high at nu = 0.2 and 0.3; without:
    // E 3.4 % and 3.9 % low, nu 1.5 % and 2.3 % high)
    for nu in [0.2, 0.3] {
        let a = bar(&line_end(block(40, nu, BondModel::Nlbm)));
        println!(
            "40x20x20 nu={nu} line-end: E/E0 {:.5}, nu {:.5}",
            a.youngs / E,
            a.poisson
        );
        assert!(rel(a.youngs, E) < 0.01, "nu={nu}: E/E0 = {}", a.youngs / E);
        assert!(rel(a.poisson, nu) < 0.01, "nu={nu}: nu read {}", a.poisson);
    }
    // the correction, not the size, does it: at 20x10x10 the uncorrected
    // bar is 6.8 % soft, the corrected one 0.5 % (gate 1 %)
    let coarse = bar(&line_end(block(20, 0.2, BondModel::Nlbm)));
    assert!(
        rel(coarse.youngs, E) < 0.01,
        "20x10x10: E/E0 = {}",
        coarse.youngs / E
    );
    let plain = bar(&block(20, 0.2, BondModel::Nlbm));
    assert!(
        rel(plain.youngs, E) > 0.05,
        "uncorrected 20x10x10: E/E0 = {}",
        plain.youngs / E
    );
}

#[test]
fn the_corrected_classical_lattice_reads_a_quarter() {
    // measured 0.25066 at 40x20x20 (uncorrected 0.25490, 2 % high);
    // gate 1 % as for the NLBM
    let a = bar(&line_end(block(40, 0.2, BondModel::Classical)));
    assert!(
        rel(a.poisson, 0.25) < 0.01,
        "classical nu read {}",
        a.poisson
    );
    assert!(rel(a.youngs, E) < 0.01, "classical E/E0 = {}", a.youngs / E);
}

#[test]
fn the_corrected_plane_stress_plate_reads_its_moduli() {
    // measured at 40x20: E 0.12 % / 0.20 % low, nu 0.3 % / 0.4 % high at
    // nu = 0.2 / 0.3 (uncorrected E 1.8 % / 1.5 % low); gate 1 %
    for nu in [0.2, 0.3] {
        let m = line_end(model(
            &LatticeSpec::boxed(0.02, [40, 20]),
            nu,
            section::<2>(),
            BondModel::Nlbm,
        ));
        let a = bar(&m);
        assert!(rel(a.youngs, E) < 0.01, "nu={nu}: E/E0 = {}", a.youngs / E);
        assert!(rel(a.poisson, nu) < 0.01, "nu={nu}: nu read {}", a.poisson);
    }
}

#[test]
fn the_corrected_dilatation_variant_reads_its_moduli_toward_a_half() {
    // the variant above the Cauchy value, with the line-end factors on its
    // bonds (the particles' dilatation term needs none: each particle
    // stores it whole): measured at 20x10x10, nu = 0.45, E 1.6 % low, nu
    // 0.1 % high (uncorrected 9.1 % low, 0.3 % high); gates 2.5 % and 1 %
    let a = bar(&line_end(block(20, 0.45, BondModel::NlbmDilatation)));
    println!(
        "20x10x10 dilatation 0.45 line-end: E/E0 {:.5}, nu {:.5}",
        a.youngs / E,
        a.poisson
    );
    assert!(rel(a.youngs, E) < 0.025, "E/E0 = {}", a.youngs / E);
    assert!(rel(a.poisson, 0.45) < 0.01, "nu read {}", a.poisson);
}

#[test]
fn the_corrected_body_stores_the_continuum_energy() {
    // The figure of merit of the acceptance gate: the whole body, corners and edges
    // included, under 20 random homogeneous strains. The line-end factors
    // give every line of N particles N bonds' worth, so the only deficit
    // left is that of particles alone on their line in some direction
    // (corners and edges of the diagonal families): second order in the
    // spacing. Measured rms / worst: 3D 20x10x10 1.04 % / 1.36 %, 40x20x20
    // 0.26 % / 0.34 % (uncorrected 14.3 % / 16.0 % and 7.3 % / 8.2 %);
    // force-fit 4.2 % / 5.5 % at 40x20x20, energy-probe 1.2 % / 2.1 %.
    // Gates a third above the measured worst values.
    let (rms, worst) = body_energy_error(&line_end(block(40, 0.2, BondModel::Nlbm)), 0.2, 20);
    println!("40x20x20 line-end: energy error rms {rms:.3e}, worst {worst:.3e}");
    assert!(worst < 0.0045, "40x20x20: worst {worst:e}");
    let (_, coarse) = body_energy_error(&line_end(block(20, 0.2, BondModel::Nlbm)), 0.2, 20);
    assert!(coarse < 0.018, "20x10x10: worst {coarse:e}");
    // second order: the error falls about 4x per halving of the spacing
    assert!(coarse / worst > 3.0, "{coarse:e} -> {worst:e}");
    let (plain, _) = body_energy_error(&block(40, 0.2, BondModel::Nlbm), 0.2, 20);
    assert!(plain > 0.05, "uncorrected rms {plain:e}");
}

#[test]
fn corrected_forces_are_the_scaled_pair_forces() {
    // The kernel's corrected path against the pair force written out here
    // from the module docs, g_n kn dl n + g_t ks t / l0 per intact bond,
    // with factors from every method on a lattice with a hole and broken
    // bonds; and factors of exactly 1 give the uncorrected kernel.
    fn check<const D: usize>(spec: LatticeSpec<D>)
    where
        Dim<D>: Space<D>,
    {
        let plain = model(&spec, 0.2, section::<D>(), BondModel::Nlbm);
        let mut bonds = BondState::new(&plain.lattice);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for _ in 0..plain.len() / 4 {
            let i = rng.random_range(0..plain.len());
            let k = rng.random_range(0..Dim::<D>::STENCIL.len());
            bonds.break_bond(&plain.lattice, i, k);
        }
        let u: Vec<Vector<D>> = (0..plain.len())
            .map(|_| std::array::from_fn(|_| 1e-6 * rng.random_range(-1.0..1.0)))
            .collect();
        let mut eps = vec![[[0.0; D]; D]; plain.len()];
        compute_strain(&plain.lattice, &bonds, &u, &mut eps);
        let scale = plain.stiffness.kn1 * 1e-6 * plain.stiffness.cell_volume;
        for method in [Method::LineEnd, Method::Volume, Method::EnergyProbe] {
            let f = BondFactors::compute(&plain.lattice, bonds.intact(), &plain.stiffness, method)
                .unwrap();
            let m = plain.clone().with_surface(f).unwrap();
            let mut got = vec![[0.0; D]; m.len()];
            let mut e2 = eps.clone();
            m.internal_forces(&bonds, &u, &mut e2, &mut got);
            let lat = &m.lattice;
            for i in 0..m.len() {
                let mut want = [0.0; D];
                for k in 0..Dim::<D>::STENCIL.len() {
                    if !bonds.is_intact(i, k) {
                        continue;
                    }
                    let j = lat.partner(i, k);
                    let n = lat.normals()[k];
                    let (gn, gt) = m.bond_factors(i, k);
                    // the factors belong to the bond: the same from j
                    assert_eq!((gn, gt), m.bond_factors(j, lat.opposite(k)));
                    let kn = if k < Dim::<D>::FIRST_NEIGHBOURS {
                        m.stiffness.kn1
                    } else {
                        m.stiffness.kn2
                    };
                    let dl: f64 = (0..D).map(|p| n[p] * (u[j][p] - u[i][p])).sum();
                    // t = P_n eps_b n, eps_b the mean of the two strains
                    let eb: Tensor<D> = std::array::from_fn(|p| {
                        std::array::from_fn(|q| 0.5 * (eps[i][p][q] + eps[j][p][q]))
                    });
                    let en: Vector<D> =
                        std::array::from_fn(|p| (0..D).map(|q| eb[p][q] * n[q]).sum());
                    let nen: f64 = (0..D).map(|p| n[p] * en[p]).sum();
                    for p in 0..D {
                        let t = en[p] - nen * n[p];
                        want[p] += (gn * kn * dl * n[p]
                            + gt * m.stiffness.ks * t / lat.lengths()[k])
                            * m.stiffness.cell_volume;
                    }
                }
                for p in 0..D {
                    // round-off of ~36 terms of size `scale`
                    assert!(
                        (got[i][p] - want[p]).abs() <= 1e-12 * scale,
                        "{D}D {} particle {i}: {} vs {}",
                        method.name(),
                        got[i][p],
                        want[p]
                    );
                }
            }
        }
    }
    check::<2>(LatticeSpec::boxed(0.01, [9, 7]).remove(Shape::Ball {
        center: [0.045, 0.035],
        radius: 0.015,
    }));
    check::<3>(LatticeSpec::boxed(0.01, [6, 5, 4]).remove(Shape::Ball {
        center: [0.03, 0.025, 0.02],
        radius: 0.012,
    }));
}

#[test]
fn the_paper_and_variational_kernels_agree_on_the_dilatation_variant() {
    // above the Cauchy value the variant has no tangential bond, and its
    // dilatation force is the energy gradient in both kernels: the two
    // forms are one operator (to round-off), with and without factors
    fn check<const D: usize>(spec: LatticeSpec<D>, nu: f64)
    where
        Dim<D>: Space<D>,
    {
        let plain = model(&spec, nu, section::<D>(), BondModel::NlbmDilatation);
        assert_eq!(plain.stiffness.ks, 0.0);
        let bonds = BondState::new(&plain.lattice);
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let u: Vec<Vector<D>> = (0..plain.len())
            .map(|_| std::array::from_fn(|_| 1e-6 * rng.random_range(-1.0..1.0)))
            .collect();
        for m in [plain.clone(), line_end(plain)] {
            let mut eps = vec![[[0.0; D]; D]; m.len()];
            let mut fp = vec![[0.0; D]; m.len()];
            m.internal_forces(&bonds, &u, &mut eps, &mut fp);
            let mut kern = nlbm_core::variational::VariationalForces::new(&m, &bonds);
            let mut fv = vec![[0.0; D]; m.len()];
            kern.forces(&m, &bonds, &u, &mut fv);
            let big = fp.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
            for i in 0..m.len() {
                for p in 0..D {
                    assert!(
                        (fp[i][p] - fv[i][p]).abs() <= 1e-12 * big,
                        "{D}D particle {i}: paper {} variational {}",
                        fp[i][p],
                        fv[i][p]
                    );
                }
            }
        }
    }
    check::<2>(LatticeSpec::boxed(0.01, [8, 6]), 0.45);
    check::<3>(
        LatticeSpec::boxed(0.01, [6, 5, 4]).remove(Shape::Box {
            min: [0.015, 0.015, -1.0],
            max: [0.035, 0.025, 1.0],
        }),
        0.49,
    );
}

#[test]
fn line_end_factors_give_every_line_its_cells() {
    // Along every bond direction, a line of N >= 2 particles (consecutive
    // along the direction, through a box with a hole) holds bonds whose
    // factors sum to N: the N - 1 bonds plus half a bond at each end.
    fn check<const D: usize>(spec: LatticeSpec<D>)
    where
        Dim<D>: Space<D>,
    {
        let m = line_end(model(&spec, 0.2, section::<D>(), BondModel::Nlbm));
        let lat = &m.lattice;
        let mut lines = 0;
        for k in 0..Dim::<D>::STENCIL.len() {
            let back = lat.opposite(k);
            for start in 0..lat.len() {
                // a line starts where there is no bond backwards
                if lat.bonds()[start] >> back & 1 == 1 || lat.bonds()[start] >> k & 1 == 0 {
                    continue;
                }
                let (mut i, mut count, mut sum) = (start, 1usize, 0.0);
                while lat.bonds()[i] >> k & 1 == 1 {
                    sum += m.bond_factors(i, k).0;
                    assert_eq!(m.bond_factors(i, k).0, m.bond_factors(i, k).1);
                    i = lat.partner(i, k);
                    count += 1;
                }
                assert_eq!(sum, count as f64, "{D}D line from {start} along {k}");
                lines += 1;
            }
        }
        assert!(lines > 0);
    }
    check::<2>(LatticeSpec::boxed(0.01, [7, 5]).remove(Shape::Ball {
        center: [0.035, 0.025],
        radius: 0.012,
    }));
    check::<3>(LatticeSpec::boxed(0.01, [5, 4, 3]).remove(Shape::Box {
        min: [0.015, 0.0, 0.0],
        max: [0.025, 0.015, 0.03],
    }));
}

#[test]
fn a_corrected_bond_breaks_at_the_same_strain_and_dissipates_its_factor() {
    // The failure criterion reads the energy without the factors: under a
    // homogeneous strain the corrected plate's overloaded bonds are the
    // uncorrected plate's, one for one, and each reports what it stored,
    // its factor times the criterion's energy (line-end: g_n = g_t).
    let plain = model(
        &LatticeSpec::boxed(0.01, [8, 6]),
        0.2,
        section::<2>(),
        BondModel::Nlbm,
    );
    let corrected = line_end(plain.clone());
    let mut state = State::new(&plain);
    let e = [[1e-3, 2e-4], [2e-4, -3e-4]];
    for i in 0..plain.len() {
        let x = plain.lattice.position(i);
        state.u[i] = std::array::from_fn(|p| (0..2).map(|q| e[p][q] * x[q]).sum());
    }
    state.update_fields(&plain);
    // w0 between the energies of an axis bond (x) and a diagonal one
    // (stencil bond 4, (1, -1)) of an interior particle
    let w: Vec<f64> = [0, 4]
        .iter()
        .map(|&k| plain.bond_energy(&state.u, &state.strain, 20, k))
        .collect();
    assert!((w[0] - w[1]).abs() > 0.1 * w[0], "{w:?}");
    let failure = Failure::new(0.5 * (w[0] + w[1])).unwrap();
    let a = nlbm_core::failure::overloaded(&plain, &state, &failure);
    let b = nlbm_core::failure::overloaded(&corrected, &state, &failure);
    assert!(!a.is_empty());
    assert_eq!(a.len(), b.len());
    let mut scaled = 0;
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            (x.particle, x.bond, x.stretch),
            (y.particle, y.bond, y.stretch)
        );
        let (gn, _) = corrected.bond_factors(y.particle, y.bond);
        assert!(
            (y.energy - gn * x.energy).abs() <= 1e-14 * y.energy,
            "{x:?} {y:?}"
        );
        scaled += usize::from(gn != 1.0);
    }
    assert!(scaled > 0, "some overloaded bonds carry a factor");
}
