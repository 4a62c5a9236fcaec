//! The built-in cases as scene files: `nlbm-cases/scenes/*.toml` are the
//! quick-fidelity text of `scene::builtin`, and a scene file builds exactly
//! the model of the case's builder (same particles, bonds, stiffnesses,
//! supports, loads, pre-cracks and criterion) and runs to bit-identical
//! results.
//!
//! To regenerate the files after a builder changed:
//! `NLBM_WRITE_SCENES=1 cargo test --release -p nlbm-cases --test scene_builtin`.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::aa_plate::{self, AaPlate, AaScene};
use nlbm_cases::block;
use nlbm_cases::jenq_shah::BeamScene;
use nlbm_cases::preload::elastic_start;
use nlbm_cases::scene::{self, builtin, Built, BuiltScene, Scene};
use nlbm_cases::sen::SenScene;
use nlbm_cases::solver::Solver;
use nlbm_cases::Fidelity;
use nlbm_core::failure::{max_bond_energy, Compression};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingParams;
use std::path::PathBuf;

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"))
}

fn read(name: &str) -> Scene {
    let p = path(name);
    let text = builtin::scene_text(name, Fidelity::Quick).unwrap();
    if std::env::var_os("NLBM_WRITE_SCENES").is_some() {
        std::fs::write(&p, &text).unwrap();
    }
    let file = std::fs::read_to_string(&p).unwrap();
    assert_eq!(
        file,
        text,
        "{} is out of date: regenerate with NLBM_WRITE_SCENES=1 (module docs)",
        p.display()
    );
    Scene::read(&p).unwrap()
}

/// Everything the builders set, compared exactly.
fn same_model<const D: usize>(a: &Model<D>, abc: &Boundary<D>, astate: &State<D>, b: &Built<D>)
where
    Dim<D>: Space<D>,
{
    assert_eq!(a.len(), b.model.len(), "particles");
    assert_eq!(a.lattice.bonds(), b.model.lattice.bonds(), "bond masks");
    assert_eq!(
        a.lattice.spacing().to_bits(),
        b.model.lattice.spacing().to_bits()
    );
    for i in 0..a.len() {
        assert_eq!(a.lattice.position(i), b.model.lattice.position(i));
    }
    assert_eq!(a.stiffness, b.model.stiffness, "bond stiffnesses");
    assert_eq!(
        abc.constrained(),
        b.bc.constrained(),
        "constrained components"
    );
    assert_eq!(
        abc.prescribed(),
        b.bc.prescribed(),
        "prescribed values and rates"
    );
    assert_eq!(abc.body_forces(), b.bc.body_forces(), "body forces");
    assert_eq!(
        astate.bonds.intact(),
        b.state.bonds.intact(),
        "pre-cracked bonds"
    );
    assert_eq!(
        astate.bonds.unbreakable(),
        b.state.bonds.unbreakable(),
        "unbreakable bonds"
    );
    assert!(astate.u == b.state.u, "initial displacements");
}

fn block(name: &str) {
    let scene = read(name);
    let BuiltScene::Three(mut b) = scene.build(u128::MAX).unwrap() else {
        panic!("{name} is 3D");
    };
    let (m, bc) = builtin::block_scene(name, Fidelity::Quick)
        .unwrap()
        .build()
        .unwrap();
    let mut state = State::new(&m);
    same_model(&m, &bc, &state, &b);
    assert!(b.failure.is_none() && b.loading.is_none());
    // the file names the harness's solver for this case, and solving both
    // with it gives the same displacements bit for bit
    let Some(Solver::Static(params)) = builtin::block_solver(name) else {
        panic!("{name}: the harness solves this block statically");
    };
    assert_eq!(b.statics.as_ref(), Some(&params), "{name}: [solver]");
    let solver = Solver::Static(params);
    let r1 = solver.solve(&m, &bc, &mut state).unwrap();
    let r2 = solver.solve(&b.model, &b.bc, &mut b.state).unwrap();
    assert_eq!(r1, r2);
    assert!(state.u == b.state.u, "displacements differ");
    // and the lattice is the finest of the harness's study at quick
    let cells = (block::SIZE[0] / b.model.lattice.spacing()).round() as usize;
    let want = match name {
        "poisson-block" => block::poisson_cells(Fidelity::Quick),
        _ => *block::hole_cells(Fidelity::Quick).last().unwrap(),
    };
    assert_eq!(cells, want, "{name}: cells along x");
}

#[test]
fn the_poisson_block_scene_is_the_built_in_case() {
    block("poisson-block");
}

#[test]
fn the_block_hole_scene_is_the_built_in_case() {
    block("block-hole");
}

#[test]
fn the_sen_plate_scene_is_the_built_in_case() {
    let scene = read("sen-plate");
    let BuiltScene::Two(mut b) = scene.build(u128::MAX).unwrap() else {
        panic!("sen-plate is 2D");
    };
    let mut p = SenScene::at(Fidelity::Quick).build().unwrap();
    same_model(&p.model, &p.bc, &p.state, &b);
    assert_eq!(b.failure, Some(p.failure), "failure criterion");
    assert_eq!(b.crack_bonds, p.notch_bonds);
    // the whole loading run to separation, bit for bit
    let params = b.loading.clone().unwrap();
    let r1 = loading::run(&p.model, &mut p.bc, &mut p.state, &p.failure, &params).unwrap();
    let f = b.failure.unwrap();
    let r2 = loading::run(&b.model, &mut b.bc, &mut b.state, &f, &params).unwrap();
    // The paper-rate run is chaotic after the peak (the kernel's round-off decides whether
    // the last rows separate or fail the grips); this test is about the scene equalling the
    // builder, so either end is accepted and the two runs must agree bit for bit.
    assert!(
        matches!(r1.stop, Stop::Separated | Stop::Failed { .. }),
        "quick SEN plate ended {:?}",
        r1.stop
    );
    assert_eq!(r1, r2, "loading reports differ");
    assert!(p.state.u == b.state.u, "displacements differ");
}

#[test]
fn every_built_in_scene_parses_at_every_fidelity() {
    for name in builtin::NAMES {
        for f in [Fidelity::Quick, Fidelity::Standard, Fidelity::Paper] {
            let t = builtin::scene_text(name, f).unwrap();
            Scene::parse(name, &t).unwrap();
        }
    }
    assert!(builtin::scene_text("nope", Fidelity::Quick).is_err());
}

#[test]
fn the_built_in_names_are_the_builders_cases() {
    // one AA scene per crack angle of the builder, named from it
    let aa: Vec<String> = aa_plate::BETAS_DEG
        .iter()
        .map(|b| format!("{}{b}", builtin::AA_PREFIX))
        .collect();
    let listed: Vec<&str> = builtin::NAMES
        .iter()
        .copied()
        .filter(|n| n.starts_with(builtin::AA_PREFIX))
        .collect();
    assert_eq!(listed, aa);
    assert!(builtin::NAMES.contains(&"jenq-shah-beam"));
    assert!(builtin::scene_text("aa-plate-beta-20", Fidelity::Quick).is_err());
}

#[test]
fn the_jenq_shah_beam_scene_is_the_built_in_case() {
    let scene = read("jenq-shah-beam");
    let BuiltScene::Three(mut b) = scene.build(u128::MAX).unwrap() else {
        panic!("jenq-shah-beam is 3D");
    };
    let mut beam = BeamScene::at(Fidelity::Quick).build().unwrap();
    same_model(&beam.model, &beam.bc, &beam.state, &b);
    assert_eq!(b.failure, Some(beam.failure), "failure criterion");
    assert_eq!(b.crack_bonds, beam.notch_bonds);
    assert!(b.preload.is_none());
    // the first 400 increments of the paper's scheme, bit for bit (the
    // whole run to failure is the harness's job; identical inputs and one
    // code path make the rest follow)
    let params = LoadingParams {
        increments: 400,
        ..b.loading.clone().unwrap()
    };
    let f = b.failure.unwrap();
    let r1 = loading::run(
        &beam.model,
        &mut beam.bc,
        &mut beam.state,
        &beam.failure,
        &params,
    )
    .unwrap();
    let r2 = loading::run(&b.model, &mut b.bc, &mut b.state, &f, &params).unwrap();
    assert_eq!(r1.increments, 400);
    assert!(r1.peak_reaction > 0.0);
    assert_eq!(r1, r2, "loading reports differ");
    assert!(beam.state.u == b.state.u, "displacements differ");
}

/// Pin travel of the harness's unit solve [m] (nlbm-verify's AA case,
/// `UNIT_DISPLACEMENT`): its preload runs at `unit / rate` increments, the
/// scene's at [`scene::PRELOAD_UNIT_INCREMENTS`].
const HARNESS_UNIT_DISPLACEMENT: f64 = 1e-5;

fn aa_model(name: &str) -> (Scene, AaScene, AaPlate, Built<2>) {
    let scene = read(name);
    let BuiltScene::Two(b) = scene.build_at_rest(u128::MAX).unwrap() else {
        panic!("{name} is 2D");
    };
    let beta = builtin::aa_beta(name).unwrap();
    let s = AaScene::at(Fidelity::Quick, beta);
    let p = s.build().unwrap();
    same_model(&p.model, &p.bc, &p.state, &b);
    assert_eq!(b.failure, Some(p.failure), "failure criterion");
    assert_eq!(b.crack_bonds, p.crack_bonds);
    // the pins and the protected zones are there at all
    assert!(p.pins.iter().all(|p| !p.is_empty()));
    assert!(b.state.bonds.unbreakable().iter().any(|&m| m != 0));
    (scene, s, p, b)
}

#[test]
fn the_aa_plate_scenes_are_the_built_in_cases() {
    for name in builtin::NAMES
        .iter()
        .filter(|n| n.starts_with(builtin::AA_PREFIX))
    {
        let (scene, s, mut p, _) = aa_model(name);
        // the elastic start: the builder's plate through the harness's path
        // against the scene's own (another unit solve, so equal to round-off)
        let unit = HARNESS_UNIT_DISPLACEMENT / s.rate;
        let h = elastic_start(
            &p.model,
            &mut p.bc,
            &mut p.state,
            &p.failure,
            aa_plate::PRELOAD_FRACTION,
            unit,
        )
        .unwrap();
        let BuiltScene::Two(b) = scene.build(u128::MAX).unwrap() else {
            panic!("{name} is 2D");
        };
        let sp = b.preload.unwrap();
        // the same first-break load in increments, to round-off (1e-12:
        // two LU solves of the same system at loads 1 and 5.9e3 increments)
        let (fb_h, fb_s) = (h.scale * unit, sp.scale * scene::PRELOAD_UNIT_INCREMENTS);
        assert!(
            (fb_h - fb_s).abs() <= 1e-12 * fb_h,
            "{name}: {fb_h} vs {fb_s}"
        );
        assert!((h.increments - sp.increments).abs() <= 1e-12 * h.increments);
        let umax = p
            .state
            .u
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let du = p
            .state
            .u
            .iter()
            .zip(&b.state.u)
            .flat_map(|(x, y)| (0..2).map(move |d| (x[d] - y[d]).abs()))
            .fold(0.0f64, f64::max);
        assert!(du <= 1e-12 * umax, "{name}: preloaded u differ by {du:e} m");
        // energy is quadratic in the load: the largest breakable bond energy
        // of the start is fraction^2 w0 (1e-12: round-off of the scaling)
        let (w, _) = max_bond_energy(&b.model, &b.state, Compression::Holds);
        let want = aa_plate::PRELOAD_FRACTION.powi(2) * p.failure.critical_energy;
        assert!(
            (w - want).abs() <= 1e-12 * want,
            "{name}: w = {w:e}, want {want:e}"
        );
    }
}

#[test]
fn the_aa_plate_scene_runs_like_the_built_in_case() {
    // both from the harness's elastic start, here at 0.99 of the first
    // break (1.6e5 increments at beta = 0) so that bonds break within the
    // 4000 increments run: the paper's scheme bit for bit, with the
    // unbreakable pin zones in play
    let (_, s, mut p, mut b) = aa_model("aa-plate-beta-0");
    let unit = HARNESS_UNIT_DISPLACEMENT / s.rate;
    let fr = 0.99;
    let f = b.failure.unwrap();
    elastic_start(&p.model, &mut p.bc, &mut p.state, &p.failure, fr, unit).unwrap();
    elastic_start(&b.model, &mut b.bc, &mut b.state, &f, fr, unit).unwrap();
    same_model(&p.model, &p.bc, &p.state, &b);
    let params = LoadingParams {
        increments: 4000,
        ..b.loading.clone().unwrap()
    };
    let r1 = loading::run(&p.model, &mut p.bc, &mut p.state, &p.failure, &params).unwrap();
    let r2 = loading::run(&b.model, &mut b.bc, &mut b.state, &f, &params).unwrap();
    assert!(
        !r1.breakages.is_empty(),
        "no bond broke: the run shows nothing"
    );
    assert_eq!(r1, r2, "loading reports differ");
    assert!(p.state.u == b.state.u, "displacements differ");
    eprintln!(
        "aa-plate-beta-0: {} bonds broke in 4000 increments",
        r1.breakages.len()
    );
}

#[test]
fn the_standard_fidelity_scenes_are_the_built_in_cases_too() {
    // the generated text at another resolution: the rounding of supports,
    // load line, notch and pins to the lattice follows the builders
    let f = Fidelity::Standard;
    let parse = |name: &str| {
        Scene::parse(name, &builtin::scene_text(name, f).unwrap())
            .unwrap()
            .build_at_rest(u128::MAX)
            .unwrap()
    };
    let BuiltScene::Three(b) = parse("jenq-shah-beam") else {
        panic!("3D");
    };
    let beam = BeamScene::at(f).build().unwrap();
    same_model(&beam.model, &beam.bc, &beam.state, &b);
    assert_eq!(b.failure, Some(beam.failure));
    let BuiltScene::Two(b) = parse("aa-plate-beta-62.5") else {
        panic!("2D");
    };
    let p = AaScene::at(f, 62.5).build().unwrap();
    same_model(&p.model, &p.bc, &p.state, &b);
    assert_eq!(b.failure, Some(p.failure));
}
