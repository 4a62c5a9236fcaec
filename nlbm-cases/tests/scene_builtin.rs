//! The built-in cases as scenes: each case builder yields the scene that
//! `nlbm run` reads, `nlbm-cases/scenes/*.toml` are those scenes written
//! at quick fidelity, every scene reads back from its text to itself, and
//! a committed file runs to the builder's results bit for bit.
//!
//! To rewrite the files after a builder changed:
//! `NLBM_WRITE_SCENES=1 cargo test --release -p nlbm-cases --test integration scene_builtin::`.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::aa_plate::{self, AaScene, Orientation};
use nlbm_cases::block;
use nlbm_cases::jenq_shah::BeamScene;
use nlbm_cases::scene::{self, builtin, typed, BuiltScene, Scene, ShapeDef, Specimen};
use nlbm_cases::sen::SenScene;
use nlbm_cases::solver::{Solved, Solver};
use nlbm_cases::Fidelity;
use nlbm_core::failure::{max_bond_energy, Compression};
use nlbm_core::prelude::*;
use nlbm_core::solver::preload::elastic_start;
use std::path::PathBuf;

const FIDELITIES: [Fidelity; 3] = [Fidelity::Quick, Fidelity::Standard, Fidelity::Paper];

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{name}.toml"))
}

/// The committed scene file of a built-in case, read.
fn read(name: &str) -> Scene {
    Scene::read(&path(name)).unwrap()
}

#[test]
fn the_scene_files_are_the_builders_scenes_written() {
    for name in builtin::NAMES {
        let p = path(name);
        let text = builtin::scene_text(name, Fidelity::Quick).unwrap();
        if std::env::var_os("NLBM_WRITE_SCENES").is_some() {
            std::fs::write(&p, &text).unwrap();
        }
        let file = std::fs::read_to_string(&p).unwrap();
        assert_eq!(
            file,
            text,
            "{} is out of date: rewrite it with NLBM_WRITE_SCENES=1 (module docs)",
            p.display()
        );
    }
}

#[test]
fn every_built_in_scene_reads_back_to_itself_at_every_fidelity() {
    for name in builtin::NAMES {
        for f in FIDELITIES {
            let s = builtin::scene(name, f).unwrap();
            let text = s.to_toml();
            let back = Scene::parse(name, &text).unwrap();
            assert_eq!(back.description(), s.description(), "{name} {f:?}");
            // written again, the same text but the comments (not read)
            let bare = |t: &str| -> Vec<String> {
                t.lines()
                    .filter(|l| !l.starts_with('#') && !l.is_empty())
                    .map(String::from)
                    .collect()
            };
            assert_eq!(bare(&back.to_toml()), bare(&text), "{name} {f:?}");
        }
    }
    assert!(builtin::scene_text("nope", Fidelity::Quick).is_err());
}

/// The numbers of a scene text (every token that parses as a float).
fn numbers(text: &str) -> Vec<(String, f64)> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .flat_map(|l| l.split([' ', ',', '[', ']']))
        .filter_map(|t| t.parse::<f64>().ok().map(|x| (t.to_string(), x)))
        .collect()
}

#[test]
fn the_scene_files_hold_the_numbers_a_person_types() {
    // every number is written as `typed` leaves it: no float noise of the
    // builders' arithmetic (0.30000000000000004); a value of its own (the
    // quick SEN spacing 0.1/24) stays exact
    for name in builtin::NAMES {
        for f in FIDELITIES {
            let text = builtin::scene_text(name, f).unwrap();
            for (t, x) in numbers(&text) {
                assert_eq!(typed(x), x, "{name} {f:?}: `{t}` is not a typed number");
                let mantissa = t.split('e').next().unwrap_or("");
                assert!(
                    !mantissa.contains("000000") && !mantissa.contains("999999"),
                    "{name} {f:?}: `{t}` looks like float noise"
                );
            }
        }
    }
    let sen = builtin::scene_text("sen-plate", Fidelity::Quick).unwrap();
    assert!(sen.contains("extent = [0.1, 0.3]"), "{sen}");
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

fn two(s: &Scene) -> Specimen<2> {
    let BuiltScene::Two(b) = s.build(u128::MAX).unwrap() else {
        panic!("{} is 2D", s.file);
    };
    b
}

fn three(s: &Scene) -> Specimen<3> {
    let BuiltScene::Three(b) = s.build(u128::MAX).unwrap() else {
        panic!("{} is 3D", s.file);
    };
    b
}

/// The two runs' results, compared exactly.
fn same_run<const D: usize>(a: &Specimen<D>, b: &Specimen<D>, ra: &Solved<D>, rb: &Solved<D>)
where
    Dim<D>: Space<D>,
{
    assert_eq!(ra, rb, "the runs differ");
    assert!(a.state.u == b.state.u, "displacements differ");
}

fn block(name: &str) {
    let mut file = three(&read(name));
    let scene = builtin::block_scene(name, Fidelity::Quick).unwrap();
    let mut built = scene.build().unwrap();
    // the file names the harness's solver for this case (the static solve)
    let solver = scene.solver();
    assert!(
        !solver.is_relaxation(),
        "{name}: the harness solves this block statically"
    );
    assert_eq!(Solver::of(&file), solver, "{name}: [solver]");
    let ra = solver.solve(&mut built).unwrap();
    let rb = solver.solve(&mut file).unwrap();
    same_run(&built, &file, &ra, &rb);
    // and the lattice is the finest of the harness's study at quick
    let cells = (block::SIZE[0] / file.model.lattice.spacing()).round() as usize;
    let want = match name {
        "poisson-block" => block::poisson_cells(Fidelity::Quick),
        _ => *block::hole_cells(Fidelity::Quick).last().unwrap(),
    };
    assert_eq!(cells, want, "{name}: cells along x");
}

#[test]
fn the_poisson_block_file_solves_like_the_builder() {
    block("poisson-block");
}

#[test]
fn the_block_hole_file_solves_like_the_builder() {
    block("block-hole");
}

/// The paper-rate variant of a rate-free built-in file, as docs/scenes.md
/// gives it: the `[solver]` table (the event solver's) and the event-only
/// `group_tolerance` and `avalanche` deleted, `scheme = "event_driven"`
/// set to `"step_per_increment"`.
fn paper_variant(text: &str) -> String {
    let i = text.find("[solver]").unwrap();
    let j = text[i..].find("\n[").map_or(text.len(), |j| i + j + 1);
    let t: String = format!("{}{}", &text[..i], &text[j..])
        .lines()
        .filter(|l| !l.starts_with("group_tolerance =") && !l.starts_with("avalanche ="))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(t.contains("scheme = \"event_driven\""));
    t.replacen(
        "scheme = \"event_driven\"",
        "scheme = \"step_per_increment\"",
        1,
    )
}

/// The committed file of `name` with the paper-rate edit, read.
fn paper_file(name: &str) -> Scene {
    let text = std::fs::read_to_string(path(name)).unwrap();
    Scene::parse(name, &paper_variant(&text)).unwrap()
}

/// The harness's gated run of a builder's specimen (nlbm-verify's
/// `loading_of`): its scene's loading run with the event scheme.
fn gated<const D: usize>(built: &Specimen<D>) -> LoadingParams {
    let mut p = built.loading.clone().unwrap();
    p.scheme = p.scheme.as_kind(Scheme::Events);
    p
}

/// The two loading runs' results, compared exactly, apart from
/// `converged`: the paper's scheme ends out of balance either way, judged
/// against ADR tolerances the variant leaves at their defaults.
fn same_loading<const D: usize>(a: &Specimen<D>, b: &Specimen<D>, ra: &Solved<D>, rb: &Solved<D>)
where
    Dim<D>: Space<D>,
{
    assert!(ra.loading.is_some());
    assert_eq!(ra.loading, rb.loading, "the loading runs differ");
    assert_eq!((ra.iterations, ra.broken), (rb.iterations, rb.broken));
    assert!(a.state.u == b.state.u, "displacements differ");
}

#[test]
fn the_sen_plate_file_is_the_gated_run() {
    // the file against the harness's gated run (nlbm-verify sen-plate): the
    // builder's plate loaded by the event scheme; the whole quick run to
    // separation, bit for bit
    let mut file = two(&read("sen-plate"));
    let mut built = SenScene::at(Fidelity::Quick).build().unwrap();
    let Solver::Loading(q) = Solver::of(&file) else {
        panic!("the plate is loaded");
    };
    assert_eq!(q.scheme.kind(), Scheme::Events, "the file is rate-free");
    assert!(file.preload.is_none());
    let ra = Solver::Loading(gated(&built)).solve(&mut built).unwrap();
    let rb = Solver::Loading(q).solve(&mut file).unwrap();
    let r = ra.loading.as_ref().unwrap();
    assert!(
        matches!(r.stop, Stop::Separated | Stop::Fractured { .. }),
        "quick SEN plate ended {:?}",
        r.stop
    );
    same_run(&built, &file, &ra, &rb);
    eprintln!(
        "sen-plate: {} events, {} bonds broke, stop {:?}",
        r.increments,
        r.breakages.len(),
        r.stop
    );
}

#[test]
fn the_sen_plate_files_paper_variant_runs_like_the_builder() {
    // the documented edit gives the builder's paper-rate run, bit for bit
    let mut file = two(&paper_file("sen-plate"));
    let mut built = SenScene::at(Fidelity::Quick).build().unwrap();
    let solver = Solver::of(&built);
    let ra = solver.solve(&mut built).unwrap();
    let rb = Solver::of(&file).solve(&mut file).unwrap();
    // The paper-rate run is chaotic after the peak (the kernel's round-off decides whether
    // the last rows separate or the reaction drops first); this test is about the file
    // equalling the builder, so either end is accepted and the two runs agree bit for bit.
    let stop = &ra.loading.as_ref().unwrap().stop;
    assert!(
        matches!(stop, Stop::Separated | Stop::Fractured { .. }),
        "quick SEN plate ended {stop:?}"
    );
    same_loading(&built, &file, &ra, &rb);
}

#[test]
fn the_jenq_shah_beam_file_is_the_gated_run_and_its_paper_variant_the_builders() {
    // the first events of the harness's gated run and the first 400
    // increments of the paper's scheme, bit for bit (the whole runs to
    // failure are the harness's job)
    let file_scene = read("jenq-shah-beam");
    let mut file = three(&file_scene);
    let scene = BeamScene::at(Fidelity::Quick);
    let mut built = scene.build().unwrap();
    assert!(file.preload.is_none());
    let Solver::Loading(q) = Solver::of(&file) else {
        panic!("the beam is loaded");
    };
    assert_eq!(q.scheme.kind(), Scheme::Events, "the file is rate-free");
    let events = 20;
    let ra = Solver::Loading(LoadingParams {
        increments: events,
        ..gated(&built)
    })
    .solve(&mut built)
    .unwrap();
    let rb = Solver::Loading(LoadingParams {
        increments: events,
        ..q
    })
    .solve(&mut file)
    .unwrap();
    let r = ra.loading.as_ref().unwrap();
    assert_eq!(r.increments, events);
    assert!(r.peak_reaction > 0.0 && !r.breakages.is_empty());
    same_run(&built, &file, &ra, &rb);

    let mut file = three(&paper_file("jenq-shah-beam"));
    let mut built = scene.build().unwrap();
    let Solver::Loading(p) = Solver::of(&built) else {
        panic!("the beam is loaded");
    };
    let Solver::Loading(q) = Solver::of(&file) else {
        panic!("the beam is loaded");
    };
    assert_eq!(q.scheme.kind(), Scheme::StepPerIncrement);
    let ra = Solver::Loading(LoadingParams {
        increments: 400,
        ..p
    })
    .solve(&mut built)
    .unwrap();
    let rb = Solver::Loading(LoadingParams {
        increments: 400,
        ..q
    })
    .solve(&mut file)
    .unwrap();
    let r = ra.loading.as_ref().unwrap();
    assert_eq!(r.increments, 400);
    assert!(r.peak_reaction > 0.0);
    same_loading(&built, &file, &ra, &rb);
}

/// Pin travel of the harness's unit solve [m] (nlbm-verify's AA case,
/// `UNIT_DISPLACEMENT`): its preload runs at `unit / rate` increments, the
/// scene's at [`scene::PRELOAD_UNIT_INCREMENTS`].
const HARNESS_UNIT_DISPLACEMENT: f64 = 1e-5;

#[test]
fn the_aa_plate_scene_starts_from_the_harness_preload() {
    // the paper's scheme from the elastic start of `preload_fraction`, as
    // the harness's rate study runs the plate with its edges on the axes
    // (the scene files are the rate-free turned plate, without a preload)
    for beta in aa_plate::BETAS_DEG {
        let name = &format!("beta {beta}");
        let s = AaScene::at(Fidelity::Quick, beta);
        let scene = s.scene().unwrap();
        assert_eq!(
            scene.loading.as_ref().unwrap().preload_fraction,
            Some(aa_plate::PRELOAD_FRACTION)
        );
        let mut p = s.build().unwrap();
        assert!(s.pins(&p.model.lattice).iter().all(|p| !p.is_empty()));
        assert!(p.state.bonds.unbreakable().iter().any(|&m| m != 0));
        // the elastic start: the builder's plate through the harness's path
        // against the scene's own (another unit solve, so equal to round-off)
        let unit = HARNESS_UNIT_DISPLACEMENT / s.rate;
        let f = p.failure.unwrap();
        let h = elastic_start(
            &p.model,
            &mut p.bc,
            &mut p.state,
            &f,
            aa_plate::PRELOAD_FRACTION,
            unit,
        )
        .unwrap();
        let b = two(&scene);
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
        let want = aa_plate::PRELOAD_FRACTION.powi(2) * f.critical_energy;
        assert!(
            (w - want).abs() <= 1e-12 * want,
            "{name}: w = {w:e}, want {want:e}"
        );
    }
}

#[test]
fn the_aa_plate_files_are_the_gated_plate_and_run_like_the_harness() {
    // the file against the harness's gated run (nlbm-verify aa-plate): the
    // plate turned on the lattice, built by AaScene::build, loaded by the
    // event scheme with a history row per event; the whole quick run, bit
    // for bit, with the unbreakable pin zones in play
    let s = AaScene {
        orientation: Orientation::LoadOnAxis,
        ..AaScene::at(Fidelity::Quick, 30.0)
    };
    let mut built = s.build().unwrap();
    let file_scene = read("aa-plate-beta-30");
    let mut file = file_scene.specimen::<2>().unwrap();
    assert_eq!(file.model.lattice.len(), built.model.lattice.len());
    let mut p = built.loading.clone().unwrap();
    p.scheme = p.scheme.as_kind(Scheme::Events);
    p.record_every = 1;
    let Solver::Loading(q) = Solver::of(&file) else {
        panic!("the plate is loaded");
    };
    assert_eq!(q.scheme.kind(), Scheme::Events, "the file is rate-free");
    assert!(file.preload.is_none());
    let ra = Solver::Loading(p).solve(&mut built).unwrap();
    let rb = Solver::Loading(q).solve(&mut file).unwrap();
    let r = ra.loading.as_ref().unwrap();
    assert!(
        matches!(r.stop, Stop::Separated | Stop::Fractured { .. }),
        "quick turned plate ended {:?}",
        r.stop
    );
    same_run(&built, &file, &ra, &rb);
    eprintln!(
        "aa-plate-beta-30: {} events, {} bonds broke, stop {:?}",
        r.increments,
        r.breakages.len(),
        r.stop
    );
    // every file is the turned plate: four half-planes, pins on the y axis
    for name in builtin::NAMES
        .iter()
        .filter(|n| n.starts_with(builtin::AA_PREFIX))
    {
        let f = read(name);
        assert_eq!(f.remove.len(), 4, "{name}");
        assert!(f
            .remove
            .iter()
            .all(|r| matches!(r, ShapeDef::HalfSpace { .. })));
        let beta = builtin::aa_beta(name).unwrap();
        let holes = AaScene {
            orientation: Orientation::LoadOnAxis,
            ..AaScene::at(Fidelity::Quick, beta)
        }
        .holes();
        assert!(
            (holes[0][0] - holes[1][0]).abs() < 1e-12,
            "{name}: pins on a y line"
        );
        assert_eq!(f.loading.as_ref().unwrap().scheme, Scheme::Events, "{name}");
    }
}

#[test]
fn a_quasi_static_scene_with_method_static_is_solved_statically() {
    // the gated SEN file with the quasi-static scheme in place of the
    // event scheme (its two event-only keys removed): its `[solver]` table
    // (method = "static") then sets the quasi-static scheme's equilibria
    let text = std::fs::read_to_string(path("sen-plate")).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.starts_with("group_tolerance =") && !l.starts_with("avalanche ="))
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .replacen("scheme = \"event_driven\"", "scheme = \"quasi_static\"", 1);
    let scene = Scene::parse("sen-quasi-static", &text).unwrap();
    let Solver::Loading(q) = Solver::of(&two(&scene)) else {
        panic!("the plate is loaded");
    };
    let Solver::Loading(events) = Solver::of(&two(&read("sen-plate"))) else {
        panic!("the plate is loaded");
    };
    // the same solver settings, now for the quasi-static equilibria
    match (&q.scheme, &events.scheme) {
        (SchemeParams::QuasiStatic(Equilibrium::Static(s)), SchemeParams::Events(e)) => {
            assert_eq!(*s, e.solver);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        (q.increments, q.drop_fraction),
        (events.increments, events.drop_fraction)
    );
    // the scene written back reads as the same run
    let again = Scene::parse("again", &scene.to_toml()).unwrap();
    let Solver::Loading(r) = Solver::of(&two(&again)) else {
        panic!("the plate is loaded");
    };
    assert_eq!(r, q);
}
