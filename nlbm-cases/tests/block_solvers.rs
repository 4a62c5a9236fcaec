//! Gate: the static solve the block cases use (BiCGSTAB + lattice
//! multigrid on the paper's tangential form) gives the paper's method's
//! answer. ADR and the static solver on the same small blocks (the
//! clamped block with a hole, and the roller-supported intact block with
//! its determinate pins) must agree to what ADR's tolerance leaves.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_cases::solver::Solver;
use nlbm_core::prelude::*;

/// `(max |u_a - u_b| / max |u_b|, steps of ADR, iterations of the static solve)`.
fn compare(scene: &BlockScene, pinned: &BlockScene) -> (f64, usize, usize) {
    let mut relaxed = scene.build().unwrap();
    let a = Solver::relaxation(block::ADR_TOLERANCE, block::ADR_MAX_STEPS)
        .solve(&mut relaxed)
        .unwrap();
    let mut solved = pinned.build().unwrap();
    let b = Solver::bicgstab_multigrid(1e-10, block::STATIC_MAX_ITERATIONS)
        .solve(&mut solved)
        .unwrap();
    let m = &solved.model;
    let (mut relaxed, solved) = (relaxed.state, solved.state);
    if scene.support == Support::Roller {
        remove_rigid_motion(m, &mut relaxed);
    }
    let umax = solved
        .u
        .iter()
        .flatten()
        .fold(0.0_f64, |x, c| x.max(c.abs()));
    let d = relaxed
        .u
        .iter()
        .zip(&solved.u)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0_f64, f64::max);
    (d / umax, a.iterations, b.iterations)
}

/// Subtracts from `s` the rigid motion the free roller leaves (translation
/// in y and z, small rotation about x) that makes it vanish where
/// [`block::ROLLER_PINS`] hold the pinned roller: then the two solutions
/// are comparable particle by particle.
fn remove_rigid_motion(m: &Model<3>, s: &mut State<3>) {
    let nearest = |p: [f64; 3]| {
        (0..m.len())
            .min_by(|&a, &b| {
                let d = |i: usize| {
                    let x = m.lattice.position(i);
                    (0..3).map(|k| (x[k] - p[k]).powi(2)).sum::<f64>()
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap()
    };
    let (p1, p2) = (
        nearest(block::ROLLER_PINS[0].0),
        nearest(block::ROLLER_PINS[1].0),
    );
    let (x1, x2) = (m.lattice.position(p1), m.lattice.position(p2));
    let (ty, tz) = (s.u[p1][1], s.u[p1][2]);
    let theta = (s.u[p2][2] - tz) / (x2[1] - x1[1]);
    for i in 0..m.len() {
        let x = m.lattice.position(i);
        s.u[i][1] -= ty - theta * (x[2] - x1[2]);
        s.u[i][2] -= tz + theta * (x[1] - x1[1]);
    }
}

// ADR stops at relative residual 1e-8 (the cases' tolerance); on blocks of
// this size that leaves a displacement error of about 3e-8 (relative L2)
// against the exact lattice solution (reports/solvers/report.md), the static
// solve at 1e-10 leaves 1e-10. Gate 1e-6 (max norm): the gate of ADR
// against sparse LU in nlbm-core/tests/direct.rs.
const GATE: f64 = 1e-6;

#[test]
fn adr_and_static_agree_on_the_clamped_block_with_a_hole() {
    let scene = BlockScene {
        cells_x: 16,
        nu: block::NU_HOLE,
        support: Support::Clamped,
        hole: Some(Hole::Square),
        bonds: BondModel::Nlbm,
    };
    let (d, steps, its) = compare(&scene, &scene);
    assert!(
        d < GATE,
        "ADR ({steps} steps) and BiCGSTAB+MG ({its} iterations) differ by {d:e}"
    );
}

#[test]
fn adr_and_static_agree_on_the_roller_block_sweep_points() {
    // the pins must carry no reaction: the static answer on the pinned
    // roller is ADR's on the free one
    // (at nu = 0.35 BiCGSTAB stagnates on this block: the case relaxes there)
    for nu in [0.0, 0.2, 0.3] {
        let scene = BlockScene {
            cells_x: 16,
            nu,
            support: Support::Roller,
            hole: None,
            bonds: BondModel::Nlbm,
        };
        let pinned = BlockScene {
            support: Support::RollerPinned,
            ..scene
        };
        let (d, steps, its) = compare(&scene, &pinned);
        assert!(
            d < GATE,
            "nu = {nu}: ADR ({steps} steps) and BiCGSTAB+MG ({its} iterations) differ by {d:e}"
        );
    }
}

#[test]
fn the_lattice_band_where_finite_blocks_go_unstable_relaxes() {
    // a static solve would return an equilibrium of an unstable lattice
    assert!(block::poisson_solver(0.45).is_relaxation());
    assert!(block::poisson_solver(0.40).is_relaxation());
    assert!(block::poisson_solver(0.35).is_relaxation());
    assert!(!block::poisson_solver(0.30).is_relaxation());
}
