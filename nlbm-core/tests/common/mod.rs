#![allow(clippy::unwrap_used)]
//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod specimens;

use nlbm_core::analysis::affine_gradient;
use nlbm_core::prelude::*;
use nlbm_core::strain::{compute_strain, BondState};
use rand::Rng;

pub const E: f64 = 200e9; // Pa, the paper's steel
pub const RHO: f64 = 7850.0; // kg/m^3

pub fn elastic(nu: f64) -> Elastic {
    Elastic {
        youngs_modulus: E,
        poisson_ratio: nu,
        density: RHO,
    }
}

/// Isotropic strain energy density `1/2 eps:C:eps` [J/m^3]
/// (`mu eps:eps + lambda/2 tr(eps)^2`, plane stress with
/// `lambda* = E nu / (1 - nu^2)`): the continuum the lattice is calibrated to.
pub fn hooke_energy<const D: usize>(eps: &Tensor<D>, nu: f64, section: Section) -> f64 {
    let mu = E / (2.0 * (1.0 + nu));
    let lambda = match section {
        Section::PlaneStress { .. } => E * nu / (1.0 - nu * nu),
        _ => E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    };
    let mut ee = 0.0;
    let mut tr = 0.0;
    for p in 0..D {
        tr += eps[p][p];
        for q in 0..D {
            ee += eps[p][q] * eps[p][q];
        }
    }
    mu * ee + 0.5 * lambda * tr * tr
}

pub fn model<const D: usize>(
    spec: &LatticeSpec<D>,
    nu: f64,
    section: Section,
    bonds: BondModel,
) -> Model<D>
where
    Dim<D>: Space<D>,
{
    let lattice = Lattice::new(spec).expect("valid lattice");
    let k = calibrate::<D>(&elastic(nu), section, spec.spacing, bonds).expect("valid material");
    Model::new(lattice, k)
}

pub fn section<const D: usize>() -> Section {
    if D == 3 {
        Section::Solid
    } else {
        Section::PlaneStress { thickness: 0.01 }
    }
}

/// Apparent moduli of a bar under uniaxial tension.
#[derive(Debug, Clone, Copy)]
pub struct Apparent {
    pub youngs: f64,
    /// `-eps_yy / eps_xx` (and the mean with `-eps_zz / eps_xx` in 3D).
    pub poisson: f64,
    pub iterations: usize,
}

/// Traction `sigma` on `x_max`, roller (`u_x = 0`) on `x_min`, and the
/// fewest pins that remove the remaining rigid motions without stressing
/// the bar. Moduli from an affine fit over the central half of every axis.
pub fn uniaxial<const D: usize>(model: &Model<D>, params: &AdrParams) -> Apparent
where
    Dim<D>: Space<D>,
{
    uniaxial_with(model, |m, bc, state| {
        adr::solve(m, bc, state, params)
            .expect("ADR converges")
            .iterations
    })
}

/// [`uniaxial`] with the equilibrium found by `solve` (returns its
/// iteration count) instead of ADR.
pub fn uniaxial_with<const D: usize>(
    model: &Model<D>,
    solve: impl FnOnce(&Model<D>, &Boundary<D>, &mut State<D>) -> usize,
) -> Apparent
where
    Dim<D>: Space<D>,
{
    let sigma = 200e6;
    let lat = &model.lattice;
    let a = lat.spacing();
    let ext: [f64; D] = std::array::from_fn(|d| lat.counts()[d] as f64 * a);
    let mut bc = Boundary::new(lat);
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0]).unwrap();
    let mut t = [0.0; D];
    t[0] = sigma;
    bc.traction(lat, Face::max(0), t).unwrap();
    let mid: [f64; D] = std::array::from_fn(|d| if d == 0 { 0.0 } else { ext[d] / 2.0 });
    let lateral: Vec<usize> = (1..D).collect();
    bc.fix(lat, &Selection::Nearest(mid), &lateral).unwrap();
    if D == 3 {
        // u_y at a second point, off the first along z: stops rotation about x
        let mut p = mid;
        p[2] = ext[2];
        bc.fix(lat, &Selection::Nearest(p), &[1]).unwrap();
    }
    let mut state = State::new(model);
    let iterations = solve(model, &bc, &mut state);
    let region = Selection::Box {
        min: std::array::from_fn(|d| 0.25 * ext[d]),
        max: std::array::from_fn(|d| 0.75 * ext[d]),
    };
    let g = affine_gradient(lat, &state.u, &region).unwrap();
    let exx = g[0][0];
    let lat_strain: f64 = (1..D).map(|d| g[d][d]).sum::<f64>() / (D - 1) as f64;
    Apparent {
        youngs: sigma / exx,
        poisson: -lat_strain / exx,
        iterations,
    }
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A random symmetric strain, components uniform in `(-1e-3, 1e-3)` [-].
pub fn random_strain<const D: usize>(rng: &mut impl Rng) -> Tensor<D> {
    let mut e = [[0.0; D]; D];
    for p in 0..D {
        for q in p..D {
            let v = rng.random_range(-1e-3..1e-3);
            e[p][q] = v;
            e[q][p] = v;
        }
    }
    e
}

/// The affine displacement `u = e x` [m] of every particle.
pub fn affine<const D: usize>(lattice: &Lattice<D>, e: &Tensor<D>) -> Vec<Vector<D>>
where
    Dim<D>: Space<D>,
{
    (0..lattice.len())
        .map(|i| {
            let x = lattice.position(i);
            std::array::from_fn(|p| (0..D).map(|q| e[p][q] * x[q]).sum())
        })
        .collect()
}

/// `sum_i W_i V` of the whole body for `u = e x` [J], against `1/2
/// e:C:e` times the cells' volume: `(rms, worst)` of the relative error
/// over `samples` random strains (seeded: the same strains every call).
pub fn body_energy_error<const D: usize>(m: &Model<D>, nu: f64, samples: usize) -> (f64, f64)
where
    Dim<D>: Space<D>,
{
    use rand::SeedableRng;
    let lat = &m.lattice;
    let bonds = BondState::new(lat);
    let volume = m.len() as f64 * m.stiffness.cell_volume;
    let mut rng = rand::rngs::StdRng::seed_from_u64(15);
    let (mut s2, mut worst) = (0.0f64, 0.0f64);
    for _ in 0..samples {
        let e = random_strain::<D>(&mut rng);
        let u = affine(lat, &e);
        let mut eps = vec![[[0.0; D]; D]; m.len()];
        compute_strain(lat, &bonds, &u, &mut eps);
        let got = m.stored_energy(&bonds, &u, &eps);
        let want = hooke_energy(&e, nu, section::<D>()) * volume;
        let r = got / want - 1.0;
        s2 += r * r;
        worst = worst.max(r.abs());
    }
    ((s2 / samples as f64).sqrt(), worst)
}
