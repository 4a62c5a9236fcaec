//! The runner as a library: a built-in scene run through
//! `nlbm_cases::runner` alone (no harness, no command line) into a
//! temporary folder, its files checked against what the scene implies, and
//! a run stopped by its progress callback.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::runner::{self, Outcome, Report, RunOptions};
use nlbm_cases::scene::{builtin, Scene};
use nlbm_cases::Fidelity;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nlbm-runner-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn case(name: &str) -> Scene {
    let text = builtin::scene_text(name, Fidelity::Quick).unwrap();
    Scene::parse(name, &text).unwrap()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn the_poisson_block_runs_through_the_library_and_its_support_carries_the_load() {
    let scene = case("poisson-block");
    let built = scene.build(u128::MAX).unwrap();
    let out = tmp("poisson-block");
    let opts = RunOptions {
        threads: Some(2),
        ..RunOptions::new(&out)
    };
    // the reports a front end sees: the start, the static solve, the end
    let mut seen = Vec::new();
    let mut progress = |r: &Report| {
        seen.push(match r {
            Report::Start(s) => format!("start {}D {}", s.dimension, s.particles),
            Report::Stage(m) => format!("stage {m}"),
            Report::Increment(i) => format!("increment {}", i.increment),
            Report::Solved => "solved".into(),
        });
        true
    };
    let outcome = runner::run(&scene, built, &opts, &mut progress)
        .unwrap()
        .outcome;
    assert_eq!(outcome, Outcome::Done);
    // 2 m x 1 m x 1 m at 40 mm: 50 x 25 x 25 particles
    assert_eq!(seen, ["start 3D 31250", "stage static solve", "solved"]);
    let s = summary(&out);
    assert_eq!(s["status"], "converged");
    assert_eq!(s["converged"], true);
    assert_eq!(s["threads"], 2);
    assert_eq!(s["particles"], 31250);
    // The clamped face carries the applied load: 200 MPa on the 1 m x 1 m
    // face is 2e8 N, whatever the lattice does inside. The Krylov solve
    // stops at a relative residual of 1e-8; the sum of the free forces it
    // leaves is at most sqrt(n) times their norm (n = 93,750 components,
    // sqrt(n) = 306), so the imbalance is below 3.1e-6 of the load norm:
    // a bound of 1e-5 of the load.
    let rx = s["support_reaction"][0].as_f64().unwrap();
    eprintln!(
        "support reaction {rx:e} N, {:e} of the load off",
        (rx + 2e8) / 2e8
    );
    assert!((rx + 2e8).abs() <= 1e-5 * 2e8, "support reaction {rx} N");
    for k in [1, 2] {
        let r = s["support_reaction"][k].as_f64().unwrap();
        assert!(r.abs() <= 1e-5 * 2e8, "support reaction {k}: {r} N");
    }
    // particles.csv: a row per particle; the loaded face moves along +x
    let text = std::fs::read_to_string(out.join("particles.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..6], ["x", "y", "z", "ux", "uy", "uz"]);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 31250);
    let x_max = rows.iter().map(|r| r[0]).fold(f64::MIN, f64::max);
    let face: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == x_max).collect();
    assert_eq!(face.len(), 25 * 25);
    assert!(face.iter().all(|r| r[3] > 0.0));
    for f in ["history.csv", "particles.vtu", "scene.toml"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_callback_that_answers_false_stops_the_run_with_a_checkpoint() {
    // the AA plate, rate-free: stopped after its first event, it writes its
    // results so far, a checkpoint of that event, and says interrupted
    let scene = case("aa-plate-beta-30");
    let built = scene.build(u128::MAX).unwrap();
    let out = tmp("aa-stop");
    let mut events = 0;
    let mut progress = |r: &Report| {
        if let Report::Increment(i) = r {
            assert!(i.events);
            events += 1;
            return false;
        }
        true
    };
    let outcome = runner::run(&scene, built, &RunOptions::new(&out), &mut progress)
        .unwrap()
        .outcome;
    assert_eq!(outcome, Outcome::Interrupted);
    // the first report is event 1, the first break (event 0, the unit
    // solve, is a history row only): stopped there
    assert_eq!(events, 1);
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    assert_eq!(s["interrupted"], true);
    assert_eq!(s["converged"], false);
    assert_eq!(s["checkpoints"]["last_increment"], 1);
    assert!(out.join("checkpoint.bin").is_file());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn zero_threads_is_refused_before_anything_is_written() {
    let scene = case("poisson-block");
    let built = scene.build(u128::MAX).unwrap();
    let out = tmp("zero-threads");
    let opts = RunOptions {
        threads: Some(0),
        ..RunOptions::new(&out)
    };
    let e = runner::run(&scene, built, &opts, &mut runner::Silent).unwrap_err();
    assert!(e.is_usage(), "{e}");
    assert!(e.to_string().contains("at least 1 thread"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_run_in_memory_holds_what_a_run_into_a_folder_writes() {
    // the AA plate stopped after three events, once in memory and once into
    // a folder: the arrays, history and summary in memory are the folder's
    // files to the last digit, and writing the in-memory result gives the
    // same files
    let scene = case("aa-plate-beta-30");
    let stop_after = |n: usize| {
        move |r: &Report| match r {
            Report::Increment(i) => i.increment < n,
            _ => true,
        }
    };
    let folder = tmp("aa-folder");
    let run = |opts: &RunOptions| {
        let built = scene.build(u128::MAX).unwrap();
        runner::run(&scene, built, opts, &mut stop_after(3)).unwrap()
    };
    let on_disk = run(&RunOptions {
        threads: Some(2),
        ..RunOptions::new(&folder)
    });
    let memory = run(&RunOptions {
        threads: Some(1),
        ..RunOptions::in_memory()
    });
    assert_eq!(on_disk.outcome, Outcome::Interrupted);
    assert_eq!(memory.outcome, Outcome::Interrupted);
    let r = &memory.result;
    assert_eq!(r.dimension(), 2);
    let read = |f: &str| std::fs::read_to_string(folder.join(f)).unwrap();
    assert_eq!(r.history_csv(), read("history.csv"));
    let events = r.history_csv().lines().count() - 2; // header, event 0
    assert_eq!(events, 3);
    // the summary's run-dependent entries aside, the two summaries agree
    let mut a = r.summary().clone();
    let mut b = summary(&folder);
    for s in [&mut a, &mut b] {
        s["wall_seconds"] = serde_json::Value::Null;
        s["threads"] = serde_json::Value::Null;
        s["checkpoints"] = serde_json::Value::Null;
    }
    assert_eq!(a, b);
    // particles.csv: x,y,ux,uy,damage,exx,eyy,exy,sxx,syy,sxy
    let text = read("particles.csv");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), r.particles());
    let (x, u, d) = (
        r.positions(),
        r.displacements().unwrap(),
        r.damage().unwrap(),
    );
    let (e, s) = (r.strain().unwrap(), r.stress().unwrap());
    assert_eq!(r.tensor_columns(), ["xx", "yy", "xy"]);
    for (i, row) in rows.iter().enumerate() {
        let want: Vec<f64> = [&x[2 * i..2 * i + 2], &u[2 * i..2 * i + 2], &d[i..=i]]
            .into_iter()
            .chain([&e[3 * i..3 * i + 3], &s[3 * i..3 * i + 3]])
            .flatten()
            .copied()
            .collect();
        assert_eq!(row, &want, "particle {i}");
    }
    // the in-memory result written out: the same result files
    let written = tmp("aa-written");
    r.write(&written).unwrap();
    for f in ["history.csv", "particles.csv", "scene.toml"] {
        assert!(
            std::fs::read(written.join(f)).unwrap() == std::fs::read(folder.join(f)).unwrap(),
            "{f} differs"
        );
    }
    assert!(!written.join("checkpoint.bin").exists());
    for d in [folder, written] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
