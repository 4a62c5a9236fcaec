//! Seeded strength disorder through the scene file and the runner: the
//! factors depend on the seed alone, not on the thread count or a resume;
//! bad keys are refused with the key's name.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::runner::{self, Outcome, Report, RunOptions, RunResult};
use nlbm_cases::scene::{builtin, Scene};
use nlbm_cases::Fidelity;

/// The quick SEN plate (rate-free events) with `extra` after its fracture
/// energy.
fn sen_with(extra: &str) -> Scene {
    let text = builtin::scene_text("sen-plate", Fidelity::Quick).unwrap();
    let at = text.find("fracture_energy").unwrap();
    let eol = at + text[at..].find('\n').unwrap() + 1;
    let text = format!("{}{extra}{}", &text[..eol], &text[eol..]);
    Scene::parse("sen-disorder.toml", &text).unwrap()
}

fn run(scene: &Scene, threads: usize) -> RunResult {
    let opts = RunOptions {
        threads: Some(threads),
        ..RunOptions::in_memory()
    };
    let f = runner::run(
        scene,
        scene.build(u128::MAX).unwrap(),
        &opts,
        &mut runner::Silent,
    )
    .unwrap();
    assert_eq!(f.outcome, Outcome::Done);
    f.result
}

#[test]
fn a_seed_gives_the_same_run_on_any_thread_count_and_another_seed_another() {
    let one = sen_with("weibull_modulus = 6\ndisorder_seed = 1\n");
    let (a, b) = (run(&one, 1), run(&one, 2));
    assert_eq!(a.history_csv(), b.history_csv());
    assert_eq!(a.displacements(), b.displacements());
    let d = &a.summary()["physics"]["disorder"];
    assert_eq!(d["weibull_modulus"], 6.0);
    assert_eq!(d["seed"], 1);
    // the weakest of the plate's ~6,700 breakable bonds: a Weibull draw of
    // modulus 6 and unit mean has P(f < 0.2) = 1 - exp(-(0.2 G)^6) = 6e-5,
    // P(f < 0.6) = 0.037: the minimum lies between them
    let min = d["min_factor"].as_f64().unwrap();
    assert!((0.2..0.6).contains(&min), "smallest factor {min}");
    let two = run(&sen_with("weibull_modulus = 6\ndisorder_seed = 2\n"), 2);
    assert_ne!(a.history_csv(), two.history_csv());
    // without disorder: the paper's model, and a different run
    let plain = run(&sen_with(""), 2);
    assert_eq!(
        plain.summary()["physics"]["disorder"],
        serde_json::Value::Null
    );
    assert_ne!(a.history_csv(), plain.history_csv());
}

#[test]
fn a_disordered_run_resumes_bit_identically() {
    // the checkpoint holds no factors: they are drawn again from the seed
    let scene = sen_with("weibull_modulus = 4\ndisorder_seed = 7\n");
    let dir = std::env::temp_dir().join(format!("nlbm-disorder-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        threads: Some(2),
        ..RunOptions::new(&dir)
    };
    let mut stop = |r: &Report| !matches!(r, Report::Increment(i) if i.increment >= 5);
    let built = || scene.build(u128::MAX).unwrap();
    let part = runner::run(&scene, built(), &opts, &mut stop).unwrap();
    assert_eq!(part.outcome, Outcome::Interrupted);
    let resumed = runner::run(
        &scene,
        built(),
        &opts.clone().resuming(),
        &mut runner::Silent,
    )
    .unwrap()
    .result;
    let whole = run(&scene, 1);
    assert_eq!(resumed.history_csv(), whole.history_csv());
    assert_eq!(resumed.displacements(), whole.displacements());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_disorder_keys_round_trip_through_the_writer() {
    let s = sen_with("weibull_modulus = 6.5\ndisorder_seed = 12\n");
    let back = Scene::parse("written.toml", &s.to_toml()).unwrap();
    assert_eq!(back.description(), s.description());
    let d = back.material.disorder.unwrap();
    assert_eq!((d.modulus, d.seed), (6.5, 12));
}

fn refused(text: &str) -> String {
    let base = builtin::scene_text("sen-plate", Fidelity::Quick).unwrap();
    let at = base.find("fracture_energy").unwrap();
    let eol = at + base[at..].find('\n').unwrap() + 1;
    let text = format!("{}{text}{}", &base[..eol], &base[eol..]);
    Scene::parse("bad.toml", &text)
        .and_then(|s| s.build(u128::MAX).map(|_| ()))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_disorder_keys_are_refused_with_their_name_and_range() {
    let e = refused("disorder_seed = 3\n");
    assert!(
        e.contains("material.disorder_seed") && e.contains("together"),
        "{e}"
    );
    let e = refused("weibull_modulus = 0.5\ndisorder_seed = 3\n");
    assert!(
        e.contains("material.weibull_modulus") && e.contains(">= 1"),
        "{e}"
    );
    let e = refused("weibull_modulus = 6\ndisorder_seed = -1\n");
    assert!(e.contains("material.disorder_seed"), "{e}");
    // an elastic scene has nothing to scatter
    let plate = "[lattice]\ndim = 2\nspacing = 1e-3\nextent = [0.01, 0.01]\nplane = \"stress\"\n\
                 thickness = 1e-3\n[material]\nyoungs_modulus = 70e9\npoisson_ratio = 0.3\n\
                 density = 2700\nweibull_modulus = 6\ndisorder_seed = 1\n";
    let e = Scene::parse("elastic.toml", plate).unwrap_err().to_string();
    assert!(
        e.contains("material.weibull_modulus") && e.contains("only with"),
        "{e}"
    );
}
