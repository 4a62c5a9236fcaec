//! The variational tangential form ([`nlbm_core::variational`]): its forces
//! are the gradient of the lattice energy, its stiffness is symmetric, and
//! it reads the calibrated moduli like the paper's form; the static solvers
//! ([`nlbm_core::solver::statics`]) agree with each other and with the
//! sparse LU of the paper's form.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;
use nlbm_core::solver::statics::{self, StaticParams};
use nlbm_core::solver::stiffness::for_each_entry_of;
use nlbm_core::strain::{compute_strain, BondState};
use nlbm_core::variational::VariationalForces;
use rand::{Rng, SeedableRng};

fn energy<const D: usize>(m: &Model<D>, bonds: &BondState<D>, u: &[Vector<D>]) -> f64
where
    Dim<D>: Space<D>,
{
    let mut eps = vec![[[0.0; D]; D]; m.len()];
    compute_strain(&m.lattice, bonds, u, &mut eps);
    m.stored_energy(bonds, u, &eps)
}

/// Random displacements of size `scale` [m] on a lattice with a hole and a
/// few broken bonds (surfaces, edges and rank-deficient neighbourhoods).
fn gradient_check<const D: usize>(spec: LatticeSpec<D>, nu: f64)
where
    Dim<D>: Space<D>,
{
    gradient_check_of(model(&spec, nu, section::<D>(), BondModel::Nlbm), false);
}

/// [`gradient_check`] of a given model; with `correct`, the line-end
/// surface factors computed from the broken bond state are attached first.
fn gradient_check_of<const D: usize>(m: Model<D>, correct: bool)
where
    Dim<D>: Space<D>,
{
    let mut bonds = BondState::new(&m.lattice);
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for _ in 0..m.len() / 3 {
        let i = rng.random_range(0..m.len());
        let k = rng.random_range(0..Dim::<D>::STENCIL.len());
        bonds.break_bond(&m.lattice, i, k);
    }
    let m = if correct {
        let f = nlbm_core::surface::BondFactors::compute(
            &m.lattice,
            bonds.intact(),
            &m.stiffness,
            nlbm_core::surface::Method::LineEnd,
        )
        .unwrap();
        m.with_surface(f).unwrap()
    } else {
        m
    };
    let scale = 1e-4 * m.lattice.spacing();
    let u: Vec<Vector<D>> = (0..m.len())
        .map(|_| std::array::from_fn(|_| scale * rng.random_range(-1.0..1.0)))
        .collect();
    let mut kern = VariationalForces::new(&m, &bonds);
    let mut f = vec![[0.0; D]; m.len()];
    kern.forces(&m, &bonds, &u, &mut f);
    let v = m.stiffness.cell_volume;
    // E is quadratic, so the central difference is exact up to round-off:
    // error ~ eps_mach E / h. With h = 1e-3 of the displacement scale the
    // round-off is ~1e-16 * E / h against a gradient ~ E / scale: relative
    // ~1e-13 of the largest component; 1e-7 leaves ample room for
    // cancellation on small components (compared with the largest).
    let h = 1e-3 * scale;
    let fmax = f
        .iter()
        .flat_map(|x| x.iter())
        .fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut up = u.clone();
    let mut worst = 0.0f64;
    for i in (0..m.len()).step_by(3) {
        for d in 0..D {
            up[i][d] = u[i][d] + h;
            let ep = energy(&m, &bonds, &up);
            up[i][d] = u[i][d] - h;
            let em = energy(&m, &bonds, &up);
            up[i][d] = u[i][d];
            let fd = -(ep - em) / (2.0 * h) / v;
            worst = worst.max((fd - f[i][d]).abs() / fmax);
        }
    }
    println!("{D}D gradient: worst |f - f_FD| / max|f| = {worst:e}");
    assert!(worst < 1e-7, "{D}D: force is not -dE/du: {worst:e}");
}

#[test]
fn forces_are_the_energy_gradient() {
    gradient_check(
        LatticeSpec::boxed(0.01, [7, 6]).remove(Shape::Box {
            min: [0.025, 0.02],
            max: [0.045, 0.04],
        }),
        0.2,
    );
    gradient_check(
        LatticeSpec::boxed(0.01, [5, 4, 4]).remove(Shape::Box {
            min: [0.015, 0.015, -1.0],
            max: [0.035, 0.025, 1.0],
        }),
        0.3,
    );
}

#[test]
fn forces_with_surface_factors_and_dilatation_are_the_energy_gradient() {
    // the same check with the line-end factors on every bond and, for the
    // dilatation variant, the particles' kv (tr eps)^2 / 2 in the energy
    let spec2 = || {
        LatticeSpec::boxed(0.01, [7, 6]).remove(Shape::Box {
            min: [0.025, 0.02],
            max: [0.045, 0.04],
        })
    };
    let spec3 = || {
        LatticeSpec::boxed(0.01, [5, 4, 4]).remove(Shape::Box {
            min: [0.015, 0.015, -1.0],
            max: [0.035, 0.025, 1.0],
        })
    };
    for (nu, bonds) in [(0.2, BondModel::Nlbm), (0.45, BondModel::NlbmDilatation)] {
        gradient_check_of(model(&spec2(), nu, section::<2>(), bonds), true);
        gradient_check_of(model(&spec3(), nu, section::<3>(), bonds), true);
    }
    gradient_check_of(
        model(&spec3(), 0.49, section::<3>(), BondModel::NlbmDilatation),
        false,
    );
}

/// The probed stiffness of the variational kernel is symmetric to
/// round-off; the paper's is not (a control that the probe can tell).
#[test]
fn stiffness_is_symmetric() {
    fn asym<const D: usize>(m: &Model<D>, variational: bool) -> f64
    where
        Dim<D>: Space<D>,
    {
        let bonds = BondState::new(&m.lattice);
        let mut kern = VariationalForces::new(m, &bonds);
        let mut eps = vec![[[0.0; D]; D]; m.len()];
        let mut entries = std::collections::HashMap::new();
        for_each_entry_of(
            m,
            3,
            |u, f| {
                if variational {
                    kern.forces(m, &bonds, u, f)
                } else {
                    m.internal_forces(&bonds, u, &mut eps, f)
                }
            },
            |i, r, j, c, v| {
                *entries.entry((i * D + r, j * D + c)).or_insert(0.0) += v;
            },
        );
        let big = entries.values().fold(0.0f64, |a, b| a.max(b.abs()));
        let worst = entries
            .iter()
            .map(|(&(a, b), v)| (v - entries.get(&(b, a)).copied().unwrap_or(0.0)).abs())
            .fold(0.0f64, f64::max);
        worst / big
    }
    let m2 = model(
        &LatticeSpec::boxed(0.01, [8, 6]),
        0.2,
        section::<2>(),
        BondModel::Nlbm,
    );
    let m3 = model(
        &LatticeSpec::boxed(0.01, [6, 5, 5]),
        0.2,
        Section::Solid,
        BondModel::Nlbm,
    );
    for (name, v, p) in [
        ("2D", asym(&m2, true), asym(&m2, false)),
        ("3D", asym(&m3, true), asym(&m3, false)),
    ] {
        println!("{name}: max |K - K^T| / max |K|: variational {v:e}, paper {p:e}");
        // round-off of sums of ~100 products of O(1) relative size
        assert!(v < 1e-13, "{name} variational asymmetry {v:e}");
        // the paper's form is asymmetric at O(ks / kn) near surfaces
        assert!(p > 1e-3, "{name} paper asymmetry only {p:e}");
    }
}

/// Uniaxial tension read by an affine fit over the central half, like
/// `uniaxial.rs` but solved with the variational form (CG + multigrid).
fn uniaxial_variational<const D: usize>(m: &Model<D>) -> (Apparent, usize)
where
    Dim<D>: Space<D>,
{
    let params = StaticParams {
        tolerance: 1e-10,
        ..StaticParams::default()
    };
    let a = uniaxial_with(m, |m, bc, state| {
        statics::solve(m, bc, state, &params).unwrap().iterations
    });
    (a, a.iterations)
}

#[test]
fn reads_the_calibrated_moduli_like_the_paper_form() {
    // the gates of uniaxial.rs at the same sizes: 2D plane stress 80x40
    // within 1.5 % in E and nu; 3D 40x20x20 nu within 3 %, E within 5 %
    for nu in [0.2, 0.3] {
        let m = model(
            &LatticeSpec::boxed(0.02, [80, 40]),
            nu,
            section::<2>(),
            BondModel::Nlbm,
        );
        let (a, it) = uniaxial_variational(&m);
        println!(
            "2D ps 80x40 nu={nu}: E/E0 = {:.5}, nu = {:.5} ({it} CG iterations)",
            a.youngs / E,
            a.poisson
        );
        assert!(rel(a.youngs, E) < 0.015, "E/E0 = {}", a.youngs / E);
        assert!(rel(a.poisson, nu) < 0.015, "nu read {}", a.poisson);
    }
    let nu = 0.2;
    let m = model(
        &LatticeSpec::boxed(0.02, [40, 20, 20]),
        nu,
        Section::Solid,
        BondModel::Nlbm,
    );
    let (a, it) = uniaxial_variational(&m);
    println!(
        "3D 40x20x20 nu={nu}: E/E0 = {:.5}, nu = {:.5} ({it} CG iterations)",
        a.youngs / E,
        a.poisson
    );
    assert!(rel(a.poisson, nu) < 0.03, "nu read {}", a.poisson);
    assert!(rel(a.youngs, E) < 0.05, "E/E0 = {}", a.youngs / E);
}
