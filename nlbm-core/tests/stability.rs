//! Gates: the stability analysis of `nlbm_core::stability` reproduces the
//! model notes' Bloch-wave table ("Stability"), the lattice symbol tends to
//! the continuum acoustic tensor, the assembled operators are the ones they
//! claim to be, and small finite lattices have the expected zero modes.
//!
//! Where a measured value differs from the notes, the test asserts what was
//! measured and says so in a comment.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_core::prelude::*;
use nlbm_core::stability::bloch::acoustic_tensor;
use nlbm_core::stability::*;
use nlbm_core::strain::{compute_strain, BondState};
use std::f64::consts::PI;

const PS: Section = Section::PlaneStress { thickness: 1e-3 };
const PE: Section = Section::PlaneStrain { thickness: 1e-3 };
const E: f64 = 70e9; // Pa; any E, the ratios do not depend on it
const A: f64 = 2e-3; // m, spacing

fn params() -> BlochParams {
    BlochParams::default()
}

fn model<const D: usize>(spec: &LatticeSpec<D>, section: Section, nu: f64) -> Model<D>
where
    Dim<D>: Space<D>,
{
    let el = Elastic {
        youngs_modulus: E,
        poisson_ratio: nu,
        density: 2700.0,
    };
    let k = calibrate::<D>(&el, section, spec.spacing, BondModel::Nlbm).unwrap();
    Model::new(Lattice::new(spec).unwrap(), k)
}

/// Breaks every bond whose segment crosses the plane `x_axis = at` [m]
/// where the other coordinate `x_(axis+1)` is below `below` [m]: an edge
/// crack.
fn crack<const D: usize>(m: &Model<D>, axis: usize, at: f64, below: f64) -> BondState<D>
where
    Dim<D>: Space<D>,
{
    let lat = &m.lattice;
    let mut b = BondState::new(lat);
    let o = (axis + 1) % D;
    for i in 0..m.len() {
        for k in 0..Dim::<D>::STENCIL.len() {
            if b.is_intact(i, k) {
                let (xi, xj) = (lat.position(i), lat.position(lat.partner(i, k)));
                if (xi[axis] - at) * (xj[axis] - at) < 0.0 && xi[o].max(xj[o]) < below {
                    b.break_bond(lat, i, k);
                }
            }
        }
    }
    assert!(
        b.intact_count() < lat.bond_count(),
        "the crack breaks bonds"
    );
    b
}

fn max_abs(m: &faer::Mat<f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s = s.max(m[(i, j)].abs());
        }
    }
    s
}

// ---------------------------------------------------------------------------
// The operators are what they claim to be

/// `sum_i V W_i(u)` [J] with the crate's energy density and strains.
fn lattice_energy<const D: usize>(m: &Model<D>, b: &BondState<D>, u: &[Vector<D>]) -> f64
where
    Dim<D>: Space<D>,
{
    let mut eps = vec![[[0.0; D]; D]; m.len()];
    compute_strain(&m.lattice, b, u, &mut eps);
    let v = m.stiffness.cell_volume;
    (0..m.len())
        .map(|i| v * m.energy_density(b, u, &eps, i))
        .sum()
}

/// The pairwise shear spring's energy, written out from its definition
/// (module docs): `sum over bonds V^2 (kn dl^2 + ks |du_perp|^2 / l0^2) / 2`.
fn pairwise_energy<const D: usize>(m: &Model<D>, b: &BondState<D>, u: &[Vector<D>]) -> f64
where
    Dim<D>: Space<D>,
{
    let lat = &m.lattice;
    let v = m.stiffness.cell_volume;
    let mut e = 0.0;
    for i in 0..m.len() {
        for k in 0..Dim::<D>::STENCIL.len() {
            if b.is_intact(i, k) {
                let j = lat.partner(i, k);
                let n = lat.normals()[k];
                let l0 = lat.lengths()[k];
                let kn = if k < Dim::<D>::FIRST_NEIGHBOURS {
                    m.stiffness.kn1
                } else {
                    m.stiffness.kn2
                };
                let du: Vector<D> = std::array::from_fn(|p| u[j][p] - u[i][p]);
                let dl: f64 = (0..D).map(|p| n[p] * du[p]).sum();
                let perp2: f64 = (0..D).map(|p| (du[p] - dl * n[p]).powi(2)).sum();
                // each bond is visited from both ends: half each
                e += 0.5 * v * v * 0.5 * (kn * dl * dl + m.stiffness.ks * perp2 / (l0 * l0));
            }
        }
    }
    e
}

/// Max over entries of `|K_ab - H_ab / V|` over `max |K|`, with `H` the
/// polarisation `E(e_a + e_b) - E(e_a) - E(e_b)` of a quadratic energy.
fn polarisation_error<const D: usize>(
    m: &Model<D>,
    b: &BondState<D>,
    form: TangentialForm,
    energy: impl Fn(&[Vector<D>]) -> f64,
) -> f64
where
    Dim<D>: Space<D>,
{
    let k = stiffness_matrix(m, b, form).unwrap();
    let n = m.len() * D;
    let v = m.stiffness.cell_volume;
    let unit = |a: usize, bb: Option<usize>| {
        let mut u = vec![[0.0; D]; m.len()];
        u[a / D][a % D] += A;
        if let Some(bb) = bb {
            u[bb / D][bb % D] += A;
        }
        u
    };
    let single: Vec<f64> = (0..n).map(|a| energy(&unit(a, None))).collect();
    let scale = max_abs(&k);
    let mut worst = 0.0f64;
    for a in 0..n {
        // diagonal: E(2 e_a) = 4 E(e_a) -> H_aa = 2 E(e_a)
        let h = 2.0 * single[a] / (A * A);
        worst = worst.max((k[(a, a)] - h / v).abs() / scale);
        for bb in (a + 1)..n {
            let h = (energy(&unit(a, Some(bb))) - single[a] - single[bb]) / (A * A);
            worst = worst.max((k[(a, bb)] - h / v).abs() / scale);
            worst = worst.max((k[(bb, a)] - h / v).abs() / scale);
        }
    }
    worst
}

#[test]
fn variational_stiffness_is_the_hessian_of_the_lattice_energy() {
    // 2D plate with a hole and an edge crack (rank-deficient strain bases
    // at the crack tip and hole), 3D block with a crack: the assembled
    // Hessian equals the polarisation of sum_i V W_i to round-off (the
    // polarisation differences lose ~1e-13 of the largest entry).
    let spec = LatticeSpec::boxed(A, [7, 6]).remove(Shape::Ball {
        center: [4.5 * A, 3.0 * A],
        radius: 0.9 * A,
    });
    let m = model(&spec, PS, 0.3);
    let b = crack(&m, 0, 2.0 * A, 3.0 * A);
    let err = polarisation_error(&m, &b, TangentialForm::Variational, |u| {
        lattice_energy(&m, &b, u)
    });
    assert!(err < 1e-11, "2D: {err:e}");
    let err = polarisation_error(&m, &b, TangentialForm::Pairwise, |u| {
        pairwise_energy(&m, &b, u)
    });
    assert!(err < 1e-11, "2D pairwise: {err:e}");

    let m = model(&LatticeSpec::boxed(A, [4, 4, 4]), Section::Solid, 0.2);
    let b = crack(&m, 0, 2.0 * A, 2.0 * A);
    let err = polarisation_error(&m, &b, TangentialForm::Variational, |u| {
        lattice_energy(&m, &b, u)
    });
    assert!(err < 1e-11, "3D: {err:e}");
}

#[test]
fn corrected_dilatation_stiffness_is_the_hessian_of_its_energy() {
    // the dense Hessian with surface factors and the particles' dilatation
    // energy against the polarisation of sum_i V W_i (which holds both)
    for (nu, bonds) in [(0.3, BondModel::Nlbm), (0.45, BondModel::NlbmDilatation)] {
        let el = Elastic {
            youngs_modulus: E,
            poisson_ratio: nu,
            density: 2700.0,
        };
        let spec = LatticeSpec::boxed(A, [4, 4, 3]);
        let k = calibrate::<3>(&el, Section::Solid, A, bonds).unwrap();
        let plain = Model::new(Lattice::new(&spec).unwrap(), k);
        let b = crack(&plain, 0, 2.0 * A, 2.0 * A);
        let f = nlbm_core::surface::BondFactors::compute(
            &plain.lattice,
            b.intact(),
            &plain.stiffness,
            nlbm_core::surface::Method::LineEnd,
        )
        .unwrap();
        let m = plain.with_surface(f).unwrap();
        let err = polarisation_error(&m, &b, TangentialForm::Variational, |u| {
            lattice_energy(&m, &b, u)
        });
        assert!(err < 1e-11, "{bonds:?} nu {nu}: {err:e}");
    }
}

#[test]
fn paper_stiffness_is_minus_the_force_kernels_derivative() {
    // K u = -f_int(u) for a random displacement (the kernel is linear), with
    // a hole and broken bonds; and K is not symmetric while the energy forms
    // are.
    let spec = LatticeSpec::boxed(A, [7, 6, 3]).remove(Shape::Ball {
        center: [3.5 * A, 3.0 * A, 1.5 * A],
        radius: 0.9 * A,
    });
    let m = model(&spec, Section::Solid, 0.1);
    let b = crack(&m, 0, 2.0 * A, 3.0 * A);
    let k = stiffness_matrix(&m, &b, TangentialForm::Paper).unwrap();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let u: Vec<[f64; 3]> = (0..m.len())
        .map(|_| std::array::from_fn(|_| 1e-6 * rnd()))
        .collect();
    let mut eps = vec![[[0.0; 3]; 3]; m.len()];
    let mut f = vec![[0.0; 3]; m.len()];
    m.internal_forces(&b, &u, &mut eps, &mut f);
    let fmax = f.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    for r in 0..k.nrows() {
        let ku: f64 = (0..k.ncols()).map(|c| k[(r, c)] * u[c / 3][c % 3]).sum();
        // round-off of a sum of ~100 terms of mixed sign
        assert!((ku + f[r / 3][r % 3]).abs() < 1e-12 * fmax, "row {r}");
    }
    let asym = |k: &faer::Mat<f64>| {
        let mut s = 0.0f64;
        for i in 0..k.nrows() {
            for j in 0..k.ncols() {
                s = s.max((k[(i, j)] - k[(j, i)]).abs());
            }
        }
        s / max_abs(k)
    };
    assert!(asym(&k) > 1e-3, "the paper's form is not symmetric");
    for form in [TangentialForm::Variational, TangentialForm::Pairwise] {
        let k = stiffness_matrix(&m, &b, form).unwrap();
        assert!(asym(&k) < 1e-14, "{form}: {}", asym(&k));
    }
}

// ---------------------------------------------------------------------------
// Long waves

/// `max |K(q)/|q|^2 - A(q^)| / max |A(q^)|` at `|q a| = qa` along `dir`.
fn long_wave_error<const D: usize>(
    s: &Stencil<D>,
    section: Section,
    nu: f64,
    dir: Vector<D>,
    qa: f64,
) -> f64
where
    Dim<D>: Space<D>,
{
    let n = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
    let q: Vector<D> = std::array::from_fn(|d| qa * dir[d] / n);
    let k = s.symbol(&q);
    let unit: Vector<D> = std::array::from_fn(|d| dir[d] / n);
    // stencil numbers are K a^2 / E and q a; A(q^)/E for the unit direction
    let a = acoustic_tensor::<D>(section, nu, &unit).unwrap();
    let amax = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut err = 0.0f64;
    for r in 0..D {
        for c in 0..D {
            let z = k[r][c] / (qa * qa);
            err = err.max((z.re - a[r][c]).hypot(z.im) / amax);
        }
    }
    err
}

#[test]
fn long_waves_tend_to_the_continuum_acoustic_tensor() {
    // K(q) = A(q) (1 + O((q a)^2)) for the paper and variational forms in
    // 3D, plane strain and plane stress; at q a = 1e-4 the O((q a)^2) term
    // is ~1e-9 and round-off ~1e-12, far inside the 1e-6 gate. The error
    // must also shrink like (q a)^2 (ratio 4 per halving; 3 allows for
    // round-off).
    let dirs3 = [
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.3, -0.7, 0.5],
    ];
    let dirs2 = [[1.0, 0.0], [1.0, 1.0], [0.3, -0.8]];
    for form in [TangentialForm::Paper, TangentialForm::Variational] {
        for nu in [-0.45, 0.0, 0.24, 0.3, 0.45] {
            let s = Stencil::<3>::new(Section::Solid, nu, form).unwrap();
            assert!(s.translation_residual < 1e-13, "{}", s.translation_residual);
            for d in dirs3 {
                let e = long_wave_error(&s, Section::Solid, nu, d, 1e-4);
                assert!(e < 1e-6, "3D {form} nu {nu} {d:?}: {e:e}");
                let (e1, e2) = (
                    long_wave_error(&s, Section::Solid, nu, d, 2e-2),
                    long_wave_error(&s, Section::Solid, nu, d, 1e-2),
                );
                assert!(e1 > 3.0 * e2, "3D {form} nu {nu} {d:?}: {e1:e} {e2:e}");
            }
        }
        for section in [PS, PE] {
            for nu in [-0.9, -0.5, 0.0, 0.3, 0.45] {
                let s = Stencil::<2>::new(section, nu, form).unwrap();
                for d in dirs2 {
                    let e = long_wave_error(&s, section, nu, d, 1e-4);
                    assert!(e < 1e-6, "{} {form} nu {nu} {d:?}: {e:e}", section.name());
                }
            }
        }
    }
}

#[test]
fn pairwise_spring_has_the_wrong_long_wave_moduli() {
    // Not rotation invariant: its long-wave tensor is not the acoustic
    // tensor. Notes: "stable, but wrong long-wave moduli by 10-120 %" in
    // plane stress. Measured (max entry error over the acoustic tensor's
    // largest entry, directions x, xy, (0.3, -0.8)): |1 - 3 nu| / 2, i.e.
    // 185 % at -0.9, 125 % at -0.5, 50 % at 0, 5 % at 0.3, 0 at 1/3 (ks = 0,
    // the form is exact), 23.5 % at 0.49. The notes' 10-120 % is this over
    // roughly -0.5 < nu < 0.27 or 0.4 < nu < 0.5; the notes do not define
    // their measure.
    let mut worst = 0.0f64;
    for nu in [-0.9, -0.5, 0.0, 0.2, 0.3, 0.4, 0.49] {
        let s = Stencil::<2>::new(PS, nu, TangentialForm::Pairwise).unwrap();
        let e = [[1.0, 0.0], [1.0, 1.0], [0.3, -0.8]]
            .iter()
            .map(|&d| long_wave_error(&s, PS, nu, d, 1e-4))
            .fold(0.0, f64::max);
        // measured: exactly |1 - 3 nu| / 2 (the error is proportional to ks)
        assert!(
            (e - (1.0 - 3.0 * nu).abs() / 2.0).abs() < 1e-6,
            "nu {nu}: {e}"
        );
        worst = worst.max(e);
    }
    assert!(worst > 1.2, "{worst}");
    // exact where ks = 0 (nu = 1/3): all forms are the normal-bond lattice
    let s = Stencil::<2>::new(PS, 1.0 / 3.0, TangentialForm::Pairwise).unwrap();
    assert!(long_wave_error(&s, PS, 1.0 / 3.0, [0.3, -0.8], 1e-4) < 1e-6);
}

// ---------------------------------------------------------------------------
// The notes' table

#[test]
fn variational_3d_is_stable_with_a_mechanism_at_minus_half() {
    // Notes: stable for -0.5 < nu < 0.5, mechanism at -0.5. Reproduced.
    for nu in [-0.49, -0.45, -0.3, 0.0, 0.2, 0.25, 0.3, 0.4, 0.45, 0.49] {
        let r = bloch::<3>(Section::Solid, nu, TangentialForm::Variational, &params()).unwrap();
        assert_eq!(r.verdict, Verdict::Stable, "{r}");
        assert!(r.max_imag_ratio < 1e-10, "symmetric: real eigenvalues; {r}");
    }
    // The mechanism: at an X point q a = (pi, 0, 0) with u transverse, the
    // mode has zero least-squares strain (the tangential term vanishes) and
    // stretches no axis bond, so only kn2 acts:
    // ratio = 4 kn2 V / (E pi^2 / a^2) = 2 (1 + 2 nu) / (3 pi^2 (1 + nu)(1 - 2 nu)),
    // which -> 0 as nu -> -1/2 (kn2 -> 0). The zone minimum is exactly this.
    for nu in [-0.49, -0.499, -0.4999] {
        let r = bloch::<3>(Section::Solid, nu, TangentialForm::Variational, &params()).unwrap();
        let x = 2.0 * (1.0 + 2.0 * nu) / (3.0 * PI * PI * (1.0 + nu) * (1.0 - 2.0 * nu));
        assert!((r.min_ratio / x - 1.0).abs() < 1e-9, "{r} vs {x:e}");
        let mut q: Vec<f64> = r.q_min.iter().map(|c| c.abs()).collect();
        q.sort_by(f64::total_cmp);
        assert!(
            q[0] < 1e-12 && q[1] < 1e-12 && (q[2] - PI).abs() < 1e-12,
            "{r}"
        );
    }
}

#[test]
fn paper_form_3d_is_stable_like_the_variational_form() {
    // Notes: "as the variational form; stiffness not symmetric". Reproduced
    // at the sample nus. Measured: the zone minimum is the variational one
    // to round-off (it sits at zone-boundary points where the mode's strain
    // vanishes, so only normal bonds act and the two forms agree; at 0.49
    // the minimum is the long-wave limit, equal to O((q a)^2)), and the
    // eigenvalues of K(q) are real (max |Im| / (E |q|^2) ~ 1e-12): K(q) is a
    // real non-symmetric matrix (inversion symmetry of the stencil) with a
    // real spectrum.
    for nu in [-0.45, 0.0, 0.24, 0.25, 0.26, 0.33, 0.45, 0.49] {
        let p = bloch::<3>(Section::Solid, nu, TangentialForm::Paper, &params()).unwrap();
        let v = bloch::<3>(Section::Solid, nu, TangentialForm::Variational, &params()).unwrap();
        assert_eq!(p.verdict, Verdict::Stable, "{p}");
        // round-off (~1e-15) where the minimum is a zone-boundary point;
        // at nu = 0.49 it is the long-wave limit, where both forms equal the
        // continuum up to O((q a)^2) ~ 6e-7 at the rays' shortest q
        assert!((p.min_ratio / v.min_ratio - 1.0).abs() < 2e-6, "{p}\n{v}");
        assert!(p.max_imag_ratio < 1e-10, "{p}");
        assert!(
            (p.long_wave_ratio / p.continuum_ratio - 1.0).abs() < 1e-5,
            "{p}"
        );
    }
}

#[test]
fn pairwise_spring_3d_turns_unstable_above_0318_short_waves_first() {
    // Notes: unstable above nu = 0.318, short waves first. Reproduced:
    // measured threshold 0.3182.
    let p = params();
    let s = bloch::<3>(Section::Solid, 0.30, TangentialForm::Pairwise, &p).unwrap();
    assert_eq!(s.verdict, Verdict::Stable, "{s}");
    let u = bloch::<3>(Section::Solid, 0.33, TangentialForm::Pairwise, &p).unwrap();
    assert_eq!(u.verdict, Verdict::Unstable, "{u}");
    // short waves first: long waves still stable at 0.33, the minimum at
    // |q a| ~ pi
    assert!(u.long_wave_ratio > 0.0, "{u}");
    let qa = u.q_min.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(qa > 2.0, "{u}");
    let t = threshold::<3>(
        Section::Solid,
        TangentialForm::Pairwise,
        0.30,
        0.33,
        1e-3,
        &p,
    )
    .unwrap();
    #[allow(clippy::approx_constant)] // the notes' 0.318, not 1/pi
    let notes = 0.318;
    assert!((t - notes).abs() < 0.005, "threshold {t}");
}

#[test]
fn paper_form_plane_stress_turns_unstable_below_minus_0878() {
    // Notes: unstable below nu = -0.878. Reproduced: measured -0.8777, at a
    // short wave (q a ~ (pi, 0.53 pi)); long waves stay stable.
    let p = params();
    let s = bloch::<2>(PS, -0.85, TangentialForm::Paper, &p).unwrap();
    assert_eq!(s.verdict, Verdict::Stable, "{s}");
    let u = bloch::<2>(PS, -0.90, TangentialForm::Paper, &p).unwrap();
    assert_eq!(u.verdict, Verdict::Unstable, "{u}");
    assert!(u.long_wave_ratio > 0.0, "{u}");
    let t = threshold::<2>(PS, TangentialForm::Paper, -0.85, -0.90, 1e-3, &p).unwrap();
    assert!((t + 0.878).abs() < 0.01, "threshold {t}");
    // the variational form of the same energy is stable there
    let v = bloch::<2>(PS, -0.95, TangentialForm::Variational, &p).unwrap();
    assert_eq!(v.verdict, Verdict::Stable, "{v}");
}

#[test]
fn two_dimensional_rows_of_the_table() {
    // Notes: variational stable in plane strain and plane stress for all
    // nu < 0.5 tried; paper form stable in plane strain; pairwise unstable
    // above 1/3 in plane strain, stable in plane stress. Reproduced; the
    // plane-strain pairwise threshold is 1/3 itself (measured 0.33333, a
    // long-wave instability: q -> 0).
    let p = params();
    let nus = [-0.99, -0.9, -0.5, 0.0, 0.2, 0.3, 0.34, 0.4, 0.45, 0.49];
    for r in sweep::<2>(PE, TangentialForm::Variational, &nus, &p).unwrap() {
        assert_eq!(r.verdict, Verdict::Stable, "{r}");
    }
    for r in sweep::<2>(PS, TangentialForm::Variational, &nus, &p).unwrap() {
        assert_eq!(r.verdict, Verdict::Stable, "{r}");
    }
    for r in sweep::<2>(PE, TangentialForm::Paper, &nus, &p).unwrap() {
        assert_eq!(r.verdict, Verdict::Stable, "{r}");
    }
    for r in sweep::<2>(PS, TangentialForm::Pairwise, &nus, &p).unwrap() {
        assert_eq!(r.verdict, Verdict::Stable, "{r}");
    }
    let t = threshold::<2>(PE, TangentialForm::Pairwise, 0.30, 0.34, 1e-4, &p).unwrap();
    assert!((t - 1.0 / 3.0).abs() < 1e-3, "threshold {t}");
    let u = bloch::<2>(PE, 0.34, TangentialForm::Pairwise, &p).unwrap();
    assert!(u.long_wave_ratio < 0.0, "{u}");
}

// ---------------------------------------------------------------------------
// Finite lattices

fn spec2(kind: &str) -> LatticeSpec<2> {
    match kind {
        "hole" => LatticeSpec::boxed(A, [14, 14]).remove(Shape::Ball {
            center: [7.0 * A, 7.0 * A],
            radius: 3.0 * A,
        }),
        _ => LatticeSpec::boxed(A, [12, 12]),
    }
}

fn spec3(kind: &str) -> LatticeSpec<3> {
    match kind {
        // a hole centred on a particle column; the same radius centred on a
        // cell corner of a 6x6 section leaves a thin ring on which the
        // paper's form is unstable (see the test below)
        "hole" => LatticeSpec::boxed(A, [7, 7, 4]).remove(Shape::Cylinder {
            axis: 2,
            center: [3.5 * A, 3.5 * A, 0.0],
            radius: 1.6 * A,
        }),
        _ => LatticeSpec::boxed(A, [5, 5, 5]),
    }
}

fn finite<const D: usize>(
    spec: &LatticeSpec<D>,
    section: Section,
    nu: f64,
    cracked: bool,
    form: TangentialForm,
) -> Spectrum
where
    Dim<D>: Space<D>,
{
    let m = model(spec, section, nu);
    let b = if cracked {
        // between particle layers (centres sit at (k + 1/2) a)
        let at = (spec.counts[0] / 2) as f64 * A;
        crack(&m, 0, at, 0.5 * spec.counts[1] as f64 * A)
    } else {
        BondState::new(&m.lattice)
    };
    spectrum(&m, &b, form, E, &FiniteParams::default()).unwrap()
}

fn check_rigid(s: &Spectrum, what: &str) {
    assert_eq!(s.zero_modes, s.rigid_modes, "{what}: {s:?}");
    assert_eq!(s.null_space, s.rigid_modes, "{what}: {s:?}");
    assert_eq!(s.negative_modes, 0, "{what}: {s:?}");
    // rigid-body eigenvalues are round-off (~1e-14 of the largest), the
    // smallest elastic ones of these lattices above 1e-3 E/a^2
    assert!(s.largest_zero < 1e-12 * s.largest, "{what}: {s:?}");
    assert!(s.smallest_nonzero > 1e-3, "{what}: {s:?}");
    assert!(s.rigid_residual < 1e-13, "{what}: {s:?}");
}

#[test]
fn finite_2d_lattices_have_only_rigid_zero_modes() {
    // Free surfaces, a hole and an edge crack, plane stress and strain: 3
    // rigid-body modes, no mechanism, no unstable mode, for both
    // rotation-invariant forms. Measured smallest nonzero lambda a^2/E:
    // plate ~0.04, hole ~0.006, crack ~0.003.
    for nu in [-0.5, 0.0, 0.3, 0.45] {
        for section in [PS, PE] {
            for (kind, cracked) in [("plate", false), ("hole", false), ("plate", true)] {
                for form in [TangentialForm::Variational, TangentialForm::Paper] {
                    let s = finite(&spec2(kind), section, nu, cracked, form);
                    let what = format!("{} {kind} crack={cracked} {form} nu {nu}", section.name());
                    check_rigid(&s, &what);
                    if form == TangentialForm::Variational {
                        assert_eq!(s.max_imag, 0.0);
                    }
                }
            }
        }
    }
}

#[test]
fn finite_3d_lattices_have_only_rigid_zero_modes() {
    // As in 2D, 6 rigid-body modes, for -0.45 <= nu <= 0.3.
    for nu in [-0.45, 0.0, 0.3] {
        for (kind, cracked) in [("block", false), ("hole", false), ("block", true)] {
            for form in [TangentialForm::Variational, TangentialForm::Paper] {
                let s = finite(&spec3(kind), Section::Solid, nu, cracked, form);
                check_rigid(&s, &format!("3D {kind} crack={cracked} {form} nu {nu}"));
            }
        }
    }
}

#[test]
fn free_surfaces_destabilise_the_3d_and_plane_strain_lattice_at_high_nu() {
    // NOT in the notes (which leave finite lattices open): the infinite
    // lattice is stable up to nu -> 0.5, but finite lattices with free
    // surfaces are not. Measured first negative eigenvalue (variational):
    // cubes 3^3..7^3 at nu = 0.429, 0.440, 0.445, 0.446, 0.445; a 10x10x2
    // plate at 0.390, 10x10x1 at 0.406, a 12x3x3 bar at 0.402; plane strain
    // 8^2, 12^2, 20^2 at 0.455, 0.460, 0.463; the paper form on cubes at
    // 0.431. The unstable modes live on the faces and edges (98 % of |v|^2
    // on particles missing bonds): surface modes with ks < 0, outside any
    // Bloch analysis. Plane stress stays stable up to 0.499.
    let cube = LatticeSpec::boxed(A, [5, 5, 5]);
    let v = |nu| {
        finite(
            &cube,
            Section::Solid,
            nu,
            false,
            TangentialForm::Variational,
        )
    };
    assert_eq!(v(0.43).negative_modes, 0);
    assert!(v(0.46).negative_modes > 0);
    let p = |nu| finite(&cube, Section::Solid, nu, false, TangentialForm::Paper);
    assert_eq!(p(0.42).negative_modes, 0);
    assert!(p(0.45).negative_modes > 0);
    // while the infinite lattice is stable at both
    let r = bloch::<3>(Section::Solid, 0.46, TangentialForm::Variational, &params()).unwrap();
    assert_eq!(r.verdict, Verdict::Stable, "{r}");
    let plate = LatticeSpec::boxed(A, [12, 12]);
    let pe = |nu| finite(&plate, PE, nu, false, TangentialForm::Variational);
    assert_eq!(pe(0.45).negative_modes, 0);
    assert!(pe(0.47).negative_modes > 0);
    let ps = finite(&plate, PS, 0.499, false, TangentialForm::Variational);
    check_rigid(&ps, "plane stress 0.499");
}

#[test]
fn the_dilatation_variant_is_stable_on_free_lattices_up_to_nu_half() {
    // The NLBM needs ks < 0 above the Cauchy value
    // (1/4): the normal bonds of a cubic lattice give lambda = mu, and a
    // tangential term adds more to mu than to lambda. The negative ks is
    // what free surfaces turn into negative eigenvalues (the test above).
    // The variant replaces it by a dilatation term kv (tr eps_i)^2 / 2 of
    // the non-local strain, kv = lambda - mu >= 0: every term of its energy
    // is then a square with a positive coefficient, so no lattice can have
    // a negative eigenvalue. Measured smallest nonzero lambda a^2/E at
    // nu = 0.49 (no negative eigenvalue from 0.3 to 0.499 on any of them;
    // `cargo run --release -p nlbm-core --example surface_stability`):
    // cube 5^3 0.096, plate 10x10x2 0.0031, bar 12x3x3 0.0074, block with a
    // hole 0.012, edge-cracked block 0.012; plane strain plate 0.036, with
    // a hole 0.0085, cracked 0.0044; the same or larger with line-end
    // factors. Where the NLBM's first negative eigenvalue appears (same
    // probe): paper form 0.38-0.43 in 3D, 0.46-0.47 in plane strain;
    // variational 0.39-0.45 and 0.46; with line-end factors 0.40-0.43 /
    // 0.49 (paper) and 0.43-0.47 / 0.48-0.49 (variational).
    let at = |spec: &LatticeSpec<3>, nu: f64, form| {
        let el = Elastic {
            youngs_modulus: E,
            poisson_ratio: nu,
            density: 2700.0,
        };
        let k = calibrate::<3>(&el, Section::Solid, A, BondModel::NlbmDilatation).unwrap();
        let m = Model::new(Lattice::new(spec).unwrap(), k);
        spectrum(
            &m,
            &BondState::new(&m.lattice),
            form,
            E,
            &FiniteParams::default(),
        )
        .unwrap()
    };
    for spec in [
        LatticeSpec::boxed(A, [5, 5, 5]),
        LatticeSpec::boxed(A, [10, 10, 2]),
        LatticeSpec::boxed(A, [12, 3, 3]),
    ] {
        for nu in [0.45, 0.49] {
            for form in [TangentialForm::Paper, TangentialForm::Variational] {
                let s = at(&spec, nu, form);
                check_rigid(&s, &format!("{:?} nu {nu} {form}", spec.counts));
            }
        }
    }
    // the NLBM itself on the thin plate at 0.45: unstable (the control)
    let plate = LatticeSpec::boxed(A, [10, 10, 2]);
    let s = finite(
        &plate,
        Section::Solid,
        0.45,
        false,
        TangentialForm::Variational,
    );
    assert!(s.negative_modes > 0, "{s:?}");
    // plane strain with an edge crack
    let el = Elastic {
        youngs_modulus: E,
        poisson_ratio: 0.49,
        density: 2700.0,
    };
    let k = calibrate::<2>(&el, PE, A, BondModel::NlbmDilatation).unwrap();
    let m = Model::new(Lattice::new(&spec2("plate")).unwrap(), k);
    let b = crack(&m, 0, 6.0 * A, 6.0 * A);
    let s = spectrum(&m, &b, TangentialForm::Paper, E, &FiniteParams::default()).unwrap();
    check_rigid(&s, "plane strain cracked 0.49");
    // and the infinite lattice: stable, the long waves the continuum's
    for nu in [0.3, 0.45, 0.49] {
        let r = bloch_with_bonds::<3>(
            Section::Solid,
            nu,
            BondModel::NlbmDilatation,
            TangentialForm::Paper,
            &params(),
        )
        .unwrap();
        assert_eq!(r.verdict, Verdict::Stable, "{r}");
        // long-wave ratio at |q a| = pi 2^-12: the continuum's to O((q a)^2)
        assert!(
            (r.long_wave_ratio - r.continuum_ratio).abs() < 1e-5 * r.continuum_ratio,
            "{r}"
        );
        for section in [PE, PS] {
            let r = bloch_with_bonds::<2>(
                section,
                nu,
                BondModel::NlbmDilatation,
                TangentialForm::Paper,
                &params(),
            )
            .unwrap();
            assert_eq!(r.verdict, Verdict::Stable, "{r}");
        }
    }
}

#[test]
fn paper_form_is_unstable_on_a_thin_ring_at_nu_zero() {
    // NOT in the notes: the non-symmetric paper form can be unstable on a
    // finite lattice where ks > 0 and the variational form of the same
    // energy is stable. A 6x6 section with a cylindrical hole of radius
    // 1.6 a centred on a cell corner leaves a ring one to two particles
    // wide; two layers of it (48 particles) at nu = 0 have a real
    // eigenvalue lambda a^2/E = -2.07e-3 (measured; 3 and 4 layers:
    // -4.8e-4, -4.7e-4; one layer and rings centred on a particle are
    // stable). Checked here against the force kernel itself: the real
    // eigenvector v satisfies -f_int(v) = lambda v, so the mode grows as
    // cosh(sqrt(-lambda/rho) t) in any dynamics. (A damped time integration
    // of it grew at the predicted rate.)
    let spec = LatticeSpec::boxed(A, [6, 6, 2]).remove(Shape::Cylinder {
        axis: 2,
        center: [3.0 * A, 3.0 * A, 0.0],
        radius: 1.6 * A,
    });
    let m = model(&spec, Section::Solid, 0.0);
    let b = BondState::new(&m.lattice);
    let p = spectrum(&m, &b, TangentialForm::Paper, E, &FiniteParams::default()).unwrap();
    assert_eq!(p.zero_modes, 6, "{p:?}");
    assert_eq!(p.negative_modes, 1, "{p:?}");
    assert!((p.smallest_nonzero / -2.071e-3 - 1.0).abs() < 1e-3, "{p:?}");
    let v = spectrum(
        &m,
        &b,
        TangentialForm::Variational,
        E,
        &FiniteParams::default(),
    )
    .unwrap();
    // soft (a thin ring) but stable: 6 rigid modes, smallest 3.6e-4
    assert_eq!((v.zero_modes, v.negative_modes), (6, 0), "{v:?}");
    assert!(v.smallest_nonzero > 1e-4, "{v:?}");

    let k = stiffness_matrix(&m, &b, TangentialForm::Paper).unwrap();
    let eig = k.eigen().unwrap();
    let s = eig.S().column_vector();
    let lambda = p.smallest_nonzero * E / (A * A);
    let i = (0..k.nrows())
        .min_by(|&a, &b| {
            (s[a].re - lambda)
                .abs()
                .total_cmp(&(s[b].re - lambda).abs())
        })
        .unwrap();
    assert!(
        s[i].im.abs() < 1e-9 * lambda.abs(),
        "real eigenvalue: {:?}",
        s[i]
    );
    let col = eig.U().col(i);
    // a real eigenvalue has a real eigenvector up to a complex phase
    let big = (0..k.nrows())
        .max_by(|&a, &b| col[a].norm().total_cmp(&col[b].norm()))
        .unwrap();
    let phase = col[big].conj() / col[big].norm();
    let u: Vec<[f64; 3]> = (0..m.len())
        .map(|p| std::array::from_fn(|d| (col[3 * p + d] * phase).re))
        .collect();
    let mut eps = vec![[[0.0; 3]; 3]; m.len()];
    let mut f = vec![[0.0; 3]; m.len()];
    m.internal_forces(&b, &u, &mut eps, &mut f);
    let un = u.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    let res = u
        .iter()
        .flatten()
        .zip(f.iter().flatten())
        .map(|(ui, fi)| (-fi - s[i].re * ui).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(res < 1e-9 * s[i].re.abs() * un, "residual {res:e}");
}

#[test]
fn paper_form_finite_plane_stress_plate_below_the_threshold() {
    // The plane-stress instability of the paper's form shows on a finite
    // plate too; measured first negative eigenvalue at nu = -0.895 on 4^2 to
    // 16^2 plates (boundary modes), between -0.880 and -0.885 on 24^2: the
    // finite threshold approaches the Bloch one (-0.8777) from below as the
    // plate grows. Its finite-lattice eigenvalues are complex (max |Im|
    // lambda a^2/E ~ 1 at nu = -0.9) although those of K(q) are real:
    // non-normal boundary rows.
    let plate = LatticeSpec::boxed(A, [12, 12]);
    let s = finite(&plate, PS, -0.85, false, TangentialForm::Paper);
    check_rigid(&s, "paper -0.85");
    let u = finite(&plate, PS, -0.92, false, TangentialForm::Paper);
    assert!(u.negative_modes > 0, "{u:?}");
    assert!(u.max_imag > 0.1, "{u:?}");
}

#[test]
fn pairwise_spring_resists_rotation_and_fails_on_finite_bodies_once_ks_is_negative() {
    // Not rotation invariant: only the D translations are zero modes, and
    // a rigid rotation has energy ks sum |omega x xi|^2 / l0^2 ..., negative
    // once ks < 0 (nu > 1/4 in 3D and plane strain, 1/3 in plane stress):
    // every free finite body is then unstable, well below the infinite
    // lattice's 0.318. Measured: 3 negative modes on a 5^3 cube at 0.26.
    let s = finite(
        &spec3("block"),
        Section::Solid,
        0.2,
        false,
        TangentialForm::Pairwise,
    );
    assert_eq!(s.zero_modes, 3, "{s:?}");
    assert_eq!(s.negative_modes, 0, "{s:?}");
    assert!(s.rigid_residual > 1e-3, "{s:?}");
    let u = finite(
        &spec3("block"),
        Section::Solid,
        0.26,
        false,
        TangentialForm::Pairwise,
    );
    assert!(u.negative_modes > 0, "{u:?}");
    let r = bloch::<3>(Section::Solid, 0.26, TangentialForm::Pairwise, &params()).unwrap();
    assert_eq!(r.verdict, Verdict::Stable, "{r}");
    let s = finite(&spec2("plate"), PS, 0.3, false, TangentialForm::Pairwise);
    assert_eq!((s.zero_modes, s.negative_modes), (2, 0), "{s:?}");
    let u = finite(&spec2("plate"), PS, 0.36, false, TangentialForm::Pairwise);
    assert!(u.negative_modes > 0, "{u:?}");
}

// ---------------------------------------------------------------------------
// Bad input

#[test]
fn bad_input_is_rejected_with_the_field_named() {
    let p = params();
    let e = bloch::<3>(Section::Solid, 0.5, TangentialForm::Paper, &p).unwrap_err();
    assert!(e.to_string().contains("poisson_ratio"), "{e}");
    let e = bloch::<3>(PS, 0.2, TangentialForm::Paper, &p).unwrap_err();
    assert!(e.to_string().contains("Section::Solid"), "{e}");
    let e = bloch::<2>(PS, f64::NAN, TangentialForm::Paper, &p).unwrap_err();
    assert!(e.to_string().contains("poisson_ratio"), "{e}");
    let odd = BlochParams { grid: 7, ..p };
    let e = bloch::<2>(PS, 0.2, TangentialForm::Paper, &odd).unwrap_err();
    assert!(e.to_string().contains("grid"), "{e}");
    let e = threshold::<2>(PS, TangentialForm::Paper, -0.5, 0.0, 1e-3, &p).unwrap_err();
    assert!(matches!(e, StabilityError::NoBracket { .. }), "{e}");
    assert!(e.to_string().contains("no bracket"), "{e}");
    let e = threshold::<2>(PS, TangentialForm::Paper, -0.85, -0.9, 0.0, &p).unwrap_err();
    assert!(e.to_string().contains("tolerance"), "{e}");

    let m = model(&LatticeSpec::boxed(A, [4, 4]), PS, 0.2);
    let b = BondState::new(&m.lattice);
    let e = spectrum(
        &m,
        &b,
        TangentialForm::Paper,
        -1.0,
        &FiniteParams::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("youngs_modulus"), "{e}");
    let bad = FiniteParams {
        zero_tolerance: 2.0,
    };
    let e = spectrum(&m, &b, TangentialForm::Paper, E, &bad).unwrap_err();
    assert!(e.to_string().contains("zero_tolerance"), "{e}");
    let big = model(&LatticeSpec::boxed(A, [50, 50]), PS, 0.2);
    let bb = BondState::new(&big.lattice);
    let e = stiffness_matrix(&big, &bb, TangentialForm::Variational).unwrap_err();
    assert!(
        matches!(e, StabilityError::TooLarge { dofs: 5000, .. }),
        "{e}"
    );
}
