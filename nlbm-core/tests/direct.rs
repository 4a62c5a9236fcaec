//! Gates: relaxation converges to the exact solution of the same linear
//! system (assembled from the force kernel, solved by sparse LU), and the
//! result does not depend on the number of threads.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;

fn loaded<const D: usize>(m: &Model<D>) -> Boundary<D>
where
    Dim<D>: Space<D>,
{
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    let all: Vec<usize> = (0..D).collect();
    bc.fix(lat, &Selection::Face(Face::min(0)), &all).unwrap();
    // shear and tension on the far face, gravity-like body force everywhere
    let mut t = [0.0; D];
    t[0] = 50e6;
    t[1] = 20e6;
    bc.traction(lat, Face::max(0), t).unwrap();
    let mut g = [0.0; D];
    g[D - 1] = -1e6;
    bc.body_force(lat, &Selection::All, g).unwrap();
    bc
}

fn compare<const D: usize>(counts: [usize; D], nu: f64)
where
    Dim<D>: Space<D>,
{
    let spec = LatticeSpec::boxed(0.02, counts).remove(Shape::Ball {
        center: std::array::from_fn(|d| counts[d] as f64 * 0.01),
        radius: 0.025,
    });
    let m = model(&spec, nu, section::<D>(), BondModel::Nlbm);
    let bc = loaded(&m);
    let mut exact = State::new(&m);
    let info = direct::solve(&m, &bc, &mut exact).unwrap();
    // the LU solution satisfies the relaxation's own residual to round-off
    assert!(info.residual < 1e-10, "direct residual {:e}", info.residual);
    let mut relaxed = State::new(&m);
    let params = AdrParams {
        tolerance: 1e-11,
        ..AdrParams::default()
    };
    let ainfo = adr::solve(&m, &bc, &mut relaxed, &params).unwrap();
    let umax = exact
        .u
        .iter()
        .flat_map(|u| u.iter().map(|c| c.abs()))
        .fold(0.0, f64::max);
    let err = exact
        .u
        .iter()
        .zip(&relaxed.u)
        .flat_map(|(a, b)| (0..D).map(move |d| (a[d] - b[d]).abs()))
        .fold(0.0, f64::max);
    // acceptance gate: 1e-6 relative
    assert!(
        err <= 1e-6 * umax,
        "{D}D nu={nu}: ADR ({} steps) differs from LU by {:e} relative",
        ainfo.iterations,
        err / umax
    );
}

#[test]
fn adr_matches_sparse_lu_in_2d() {
    for nu in [0.1, 0.3] {
        compare::<2>([16, 8], nu);
    }
}

#[test]
fn adr_matches_sparse_lu_in_3d() {
    for nu in [0.1, 0.3] {
        compare::<3>([10, 6, 6], nu);
    }
}

#[test]
fn one_and_two_threads_are_bit_identical_in_3d() {
    let spec = LatticeSpec::boxed(0.02, [24, 12, 12]).remove(Shape::Cylinder {
        axis: 2,
        center: [0.24, 0.12, 0.0],
        radius: 0.05,
    });
    let m = model(&spec, 0.2, Section::Solid, BondModel::Nlbm);
    let bc = loaded(&m);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut s = State::new(&m);
            let params = AdrParams {
                tolerance: 1e-9,
                ..AdrParams::default()
            };
            let info = adr::solve(&m, &bc, &mut s, &params).unwrap();
            (s.u, info)
        })
    };
    let (u1, i1) = run(1);
    let (u2, i2) = run(2);
    assert_eq!(i1.iterations, i2.iterations);
    assert_eq!(i1.history, i2.history, "residual histories differ");
    let same = u1
        .iter()
        .zip(&u2)
        .all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(same, "displacements differ between 1 and 2 threads");
}
