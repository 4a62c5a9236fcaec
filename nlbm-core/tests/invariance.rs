//! Gates: rigid motions produce no force; an affine field is an exact
//! equilibrium of the interior (the lattice patch test), and relaxation
//! from zero recovers it.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;

/// Force density one first-neighbour bond carries under a stretch of `du`
/// [m]: the scale against which "round-off" is judged.
fn force_scale<const D: usize>(m: &Model<D>, du: f64) -> f64
where
    Dim<D>: Space<D>,
{
    m.stiffness.kn1 * du * m.stiffness.cell_volume
}

fn rigid<const D: usize>(nu: f64)
where
    Dim<D>: Space<D>,
{
    let m = model(
        &LatticeSpec::boxed(0.02, [7; D]),
        nu,
        section::<D>(),
        BondModel::Nlbm,
    );
    let a = m.lattice.spacing();
    let mut state = State::new(&m);
    // translation by 1e-4 m, then rotation by 1e-4 rad about every axis
    // (linearised: u = W x, W antisymmetric)
    let theta = 1e-4;
    let mut w = [[0.0; D]; D];
    for p in 0..D {
        for q in (p + 1)..D {
            w[p][q] = theta * (1.0 + (p + 2 * q) as f64 * 0.1);
            w[q][p] = -w[p][q];
        }
    }
    for (label, field) in [("translation", 0), ("rotation", 1)] {
        for i in 0..m.len() {
            let x = m.lattice.position(i);
            state.u[i] = if field == 0 {
                [1e-4; D]
            } else {
                std::array::from_fn(|p| (0..D).map(|q| w[p][q] * x[q]).sum())
            };
        }
        state.update_fields(&m);
        let scale = force_scale(&m, theta * a);
        let worst = state
            .force
            .iter()
            .map(|f| f.iter().map(|c| c.abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        // every particle, surface ones included; round-off of u ~ theta * 7a
        // differenced over one spacing: ~1e-15 relative, gate 1e-10
        assert!(
            worst <= 1e-10 * scale,
            "{D}D nu={nu} {label}: max |f| = {worst:e} vs scale {scale:e}"
        );
    }
}

#[test]
fn rigid_motions_produce_no_force() {
    for nu in [0.0, 0.2, 0.3, 0.45] {
        rigid::<2>(nu);
        rigid::<3>(nu);
    }
}

fn patch<const D: usize>(nu: f64, n: usize)
where
    Dim<D>: Space<D>,
{
    let m = model(
        &LatticeSpec::boxed(0.02, [n; D]),
        nu,
        section::<D>(),
        BondModel::Nlbm,
    );
    let lat = &m.lattice;
    // a general gradient: stretch, shear and rotation, plus an offset
    let g: [[f64; D]; D] = std::array::from_fn(|p| {
        std::array::from_fn(|q| 1e-3 * (1.0 + p as f64 - 0.7 * q as f64) / (1.0 + (p * q) as f64))
    });
    let affine = |x: [f64; D]| -> [f64; D] {
        std::array::from_fn(|p| 2e-5 + (0..D).map(|q| g[p][q] * x[q]).sum::<f64>())
    };
    let full = Lattice::<D>::full_mask();
    let boundary: Vec<usize> = (0..lat.len()).filter(|&i| lat.bonds()[i] != full).collect();
    let interior: Vec<usize> = (0..lat.len()).filter(|&i| lat.bonds()[i] == full).collect();
    assert!(!interior.is_empty());

    // 1. the affine field is an equilibrium of every interior particle
    let mut state = State::new(&m);
    for i in 0..lat.len() {
        state.u[i] = affine(lat.position(i));
    }
    state.update_fields(&m);
    let scale = force_scale(&m, 1e-3 * lat.spacing());
    for &i in &interior {
        let f = state.force[i].iter().map(|c| c.abs()).fold(0.0, f64::max);
        assert!(
            f <= 1e-10 * scale,
            "{D}D nu={nu}: interior force {f:e} at {i}, scale {scale:e}"
        );
    }

    // 2. prescribe it on the boundary layer, relax from zero
    let mut bc = Boundary::new(lat);
    for &i in &boundary {
        let x = lat.position(i);
        let v = affine(x);
        for d in 0..D {
            bc.prescribe(lat, &Selection::Nearest(x), d, v[d], 0.0)
                .unwrap();
        }
    }
    let mut state = State::new(&m);
    let params = AdrParams {
        tolerance: 1e-11,
        ..AdrParams::default()
    };
    let info = adr::solve(&m, &bc, &mut state, &params).unwrap();
    let umax = (0..lat.len())
        .map(|i| {
            affine(lat.position(i))
                .iter()
                .map(|c| c.abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let err = interior
        .iter()
        .map(|&i| {
            let want = affine(lat.position(i));
            (0..D)
                .map(|d| (state.u[i][d] - want[d]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    // acceptance gate: 1e-6 relative to the largest displacement
    assert!(
        err <= 1e-6 * umax,
        "{D}D nu={nu}: ADR ({} steps) misses the affine field by {:e} relative",
        info.iterations,
        err / umax
    );
}

#[test]
fn patch_test_2d() {
    for nu in [0.0, 0.2, 0.3, 0.45] {
        patch::<2>(nu, 12);
    }
}

#[test]
fn patch_test_3d() {
    for nu in [0.0, 0.2, 0.3, 0.45] {
        patch::<3>(nu, 8);
    }
}
