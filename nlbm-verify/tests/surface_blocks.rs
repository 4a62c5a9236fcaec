//! Gates of the surface correction on the block cases at quick
//! size, the block scenes of `nlbm_cases::block` with `[lattice] surface =
//! "line-end"` (the line-end factors of `nlbm_core::surface`): the block
//! with a hole against FEM at 40 cells and the Poisson block's measured nu
//! at 50 cells.
//!
//! Measured when the gates were set (`cargo run --release -p nlbm-verify
//! --example surface_blocks -- hole 16,24,32,40,48,64` and `-- poisson 50
//! ...`, which print every method):
//!
//! - hole, centre-line error against FEM (the `block-hole` case's measure
//!   on the points every lattice of the quick study interpolates), 16, 24,
//!   32, 40, 48, 64 cells: uncorrected 19.65, 11.96, 8.62, 6.75, 5.55,
//!   4.09 %; line-end 6.01, 3.42, 2.44, 1.85, 1.48, 1.06 %; force-fit
//!   2.87 .. 0.83 %; energy-probe 7.22 .. 2.17 %.
//! - Poisson block 50x25x25, error of the measured nu: uncorrected -0.0018,
//!   0.0000, +0.0024, +0.0056, +0.0095 at nu = 0, 0.1, 0.2, 0.3, 0.4 (0.45
//!   diverges); NLBM with line-end -0.0001, +0.0002, +0.0004, +0.0007 at 0
//!   .. 0.3; the dilatation variant with line-end +0.0006, +0.0007, +0.0008,
//!   +0.0008, +0.0009 at 0.3, 0.35, 0.4, 0.45, 0.49.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_cases::Specimen;
use nlbm_core::analysis::affine_gradient;
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, StaticParams};
use nlbm_core::surface::Method;
use nlbm_verify::compare::relative_l2;
use nlbm_verify::reference::point_field;
use nlbm_verify::sample::interpolate;

/// The block of `scene` with `[lattice] surface = "line-end"`: the scene
/// option that `nlbm run` reads, which attaches the line-end factors of the
/// lattice's bonds.
fn line_end(scene: &BlockScene) -> Specimen<3> {
    let mut s = scene.scene().unwrap();
    s.lattice.surface = Some(Method::LineEnd);
    let sp = s.specimen::<3>().unwrap();
    assert!(
        sp.model.surface().is_some(),
        "the scene attaches the factors"
    );
    sp
}

fn solve(m: &Model<3>, bc: &Boundary<3>, form: Form, tol: f64) -> State<3> {
    let mut s = State::new(m);
    let p = StaticParams {
        max_iterations: 300,
        ..StaticParams::krylov(form, tol)
    };
    statics::solve(m, bc, &mut s, &p).unwrap();
    s
}

fn hole_scene(n: usize) -> BlockScene {
    BlockScene {
        cells_x: n,
        nu: block::NU_HOLE,
        support: Support::Clamped,
        hole: Some(Hole::Square),
        bonds: BondModel::Nlbm,
    }
}

#[test]
fn the_corrected_block_with_a_hole_halves_its_error_at_40_cells() {
    // The acceptance gate: at 40 cells the centre-line error against FEM at
    // most half of the uncorrected 6.7 % (measured 1.85 %, uncorrected
    // 6.75 %), on the points that every lattice of the quick study (16 ..
    // 64 cells) interpolates, as the `block-hole` case measures it: which
    // points a lattice interpolates depends on its geometry only.
    let fem_x = point_field("block-hole/centerline_x_clamped.csv").unwrap();
    let fem_y = point_field("block-hole/centerline_y_clamped.csv").unwrap();
    let points: Vec<[f64; 3]> = fem_x.points.iter().chain(&fem_y.points).copied().collect();
    let fem: Vec<[f64; 3]> = fem_x.u.iter().chain(&fem_y.u).copied().collect();
    let mut common = vec![true; points.len()];
    for n in block::hole_cells(nlbm_cases::Fidelity::Quick) {
        let m = hole_scene(*n).build().unwrap().model;
        let zero = vec![[0.0; 3]; m.len()];
        for (k, p) in points.iter().enumerate() {
            common[k] &= interpolate(&m.lattice, &zero, p).is_some();
        }
    }
    let err = |m: &Model<3>, s: &State<3>| {
        let (a, b): (Vec<[f64; 3]>, Vec<[f64; 3]>) = (0..points.len())
            .filter(|&k| common[k])
            .map(|k| (interpolate(&m.lattice, &s.u, &points[k]).unwrap(), fem[k]))
            .unzip();
        relative_l2(&a, &b)
    };
    let Specimen { model: m, bc, .. } = hole_scene(40).build().unwrap();
    let plain = err(&m, &solve(&m, &bc, Form::Paper, 1e-6));
    let Specimen { model: m, bc, .. } = line_end(&hole_scene(40));
    let corrected = err(&m, &solve(&m, &bc, Form::Paper, 1e-6));
    println!("hole 40 cells: uncorrected {plain:.4}, line-end {corrected:.4}");
    // the uncorrected value is the case's (a change of the measure would
    // show here first): 6.75 % measured, 1e-3 for the solver tolerance
    assert!((plain - 0.0675).abs() < 1e-3, "uncorrected {plain}");
    assert!(corrected <= 0.5 * 0.067, "corrected {corrected}");
}

#[test]
fn the_corrected_poisson_block_reads_nu_within_0003_up_to_045() {
    // The acceptance gate at quick size (50 cells): every nu within 0.003 of
    // its input. The NLBM with line-end factors below the Cauchy value
    // (measured errors 1e-4 .. 7e-4); above it the dilatation variant with
    // line-end factors, the formulation that stays stable on the free
    // block (8e-4 at 0.45; the NLBM diverges there). A subset of the sweep
    // keeps the test short; the probe above runs the whole of it.
    for (nu, bonds) in [
        (0.0, BondModel::Nlbm),
        (0.2, BondModel::Nlbm),
        (0.45, BondModel::NlbmDilatation),
    ] {
        let scene = BlockScene {
            cells_x: block::poisson_cells(nlbm_cases::Fidelity::Quick),
            nu,
            support: Support::RollerPinned,
            hole: None,
            bonds,
        };
        let Specimen { model: m, bc, .. } = line_end(&scene);
        // the variant's stiffness is symmetric: CG on the variational kernel
        // (the same operator as the paper's kernel, ks = 0)
        let form = if bonds == BondModel::Nlbm {
            Form::Paper
        } else {
            Form::Variational
        };
        let s = solve(&m, &bc, form, block::POISSON_STATIC_TOLERANCE);
        let g = affine_gradient(&m.lattice, &s.u, &block::central_region()).unwrap();
        let nu_read = -(g[1][1] + g[2][2]) / (2.0 * g[0][0]);
        println!("poisson 50 {} nu {nu}: read {nu_read:.5}", bonds.name());
        assert!((nu_read - nu).abs() < 0.003, "nu {nu}: read {nu_read}");
    }
}
