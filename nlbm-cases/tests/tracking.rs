//! Crack-direction tracking through the scene file and the runner: the
//! tracked SEN plate, whose crack the mechanics and the lattice both send
//! along the notch's row, breaks the same bonds in the same order as the
//! paper's model until its tip reaches the far edge; a tracked run is the
//! same on any thread count and across a resume; it writes its paths
//! (`crack_paths.csv`) and says how they formed; bad keys are refused with
//! the key's name.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::runner::{self, Outcome, Report, RunOptions, RunResult};
use nlbm_cases::scene::{builtin, CrackPathDef, Scene};
use nlbm_cases::Fidelity;

/// The quick SEN plate (rate-free events) with `extra` after its fracture
/// energy.
fn sen_with(extra: &str) -> Scene {
    Scene::parse("sen-tracked.toml", &with(extra)).unwrap()
}

fn with(extra: &str) -> String {
    let text = builtin::scene_text("sen-plate", Fidelity::Quick).unwrap();
    let at = text.find("fracture_energy").unwrap();
    let eol = at + text[at..].find('\n').unwrap() + 1;
    format!("{}{extra}{}", &text[..eol], &text[eol..])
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

/// The history's column `name`.
fn column(r: &RunResult, name: &str) -> Vec<f64> {
    let csv = r.history_csv();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn the_tracked_sen_plate_follows_the_lattice_run_along_the_notch_row() {
    let tracked = run(&sen_with("crack_path = \"tracked\"\n"), 2);
    let plain = run(&sen_with(""), 2);
    assert_eq!(tracked.summary()["status"], "fractured");
    // the notch's row is both the mechanics' path (mode I, straight on)
    // and the lattice's: tracking must not change which bonds break, so
    // the peak reactions agree to the solver's tolerance (1e-8 relative,
    // a few units of it through the reductions)
    let peak = |r: &RunResult| {
        column(r, "reaction")
            .into_iter()
            .fold(0.0_f64, |m, x| m.max(x))
    };
    let (pt, pp) = (peak(&tracked), peak(&plain));
    assert!(
        pt > 0.0 && ((pt - pp) / pp).abs() < 1e-6,
        "peaks {pt} / {pp} N"
    );
    // the tracked run stops when its tip reaches the far edge; the plain
    // one when the reaction falls: by then both have cut the ligament
    let broken = |r: &RunResult| *column(r, "broken_bonds").last().unwrap();
    let (bt, bp) = (broken(&tracked), broken(&plain));
    assert!(bt > 0.5 * bp, "broken bonds: tracked {bt}, lattice {bp}");
}

#[test]
fn a_tracked_run_writes_its_paths_and_says_how_they_formed() {
    let scene = sen_with("crack_path = \"tracked\"\n");
    let dir = std::env::temp_dir().join(format!("nlbm-tracked-paths-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        threads: Some(2),
        ..RunOptions::new(&dir)
    };
    let f = runner::run(
        &scene,
        scene.build(u128::MAX).unwrap(),
        &opts,
        &mut runner::Silent,
    )
    .unwrap();
    assert_eq!(f.outcome, Outcome::Done);
    let text = std::fs::read_to_string(dir.join("crack_paths.csv")).unwrap();
    assert_eq!(Some(&text), f.result.crack_paths_csv().as_ref());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let cp = &summary["physics"]["crack_path"];
    assert_eq!(cp["kind"], "tracked");
    assert_eq!(cp["tracking_rule"], "principal_stress");
    assert_eq!(cp["tracking_radius"], 3.0);
    assert!(summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .any(|f| f == "crack_paths.csv"));
    std::fs::remove_dir_all(&dir).unwrap();

    // rows: path, kind, active, point, x [m], y [m]
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(text.lines().next(), Some("path,kind,active,point,x,y"));
    let xy = |r: &Vec<&str>| [r[4].parse::<f64>().unwrap(), r[5].parse::<f64>().unwrap()];
    let of =
        |kind: &str| -> Vec<[f64; 2]> { rows.iter().filter(|r| r[1] == kind).map(xy).collect() };
    // the scene's notch, from outside the plate to its tip at x = 0.05 m
    assert_eq!(of("pre_crack"), vec![[-0.1, 0.15], [0.05, 0.15]]);
    // the notch has two ends: its mouth, outside the plate, never grows
    // (a one-point path of a stopped tip), its tip grows along the row
    let grown: Vec<&Vec<&str>> = rows.iter().filter(|r| r[1] == "tip").collect();
    let tip_paths: std::collections::BTreeSet<&str> = grown.iter().map(|r| r[0]).collect();
    assert_eq!(tip_paths.len(), 2, "{text}");
    let longest = tip_paths
        .iter()
        .map(|p| {
            grown
                .iter()
                .filter(|r| r[0] == *p)
                .map(|r| xy(r))
                .collect::<Vec<_>>()
        })
        .max_by_key(|p| p.len())
        .unwrap();
    assert_eq!(longest[0], [0.05, 0.15], "a tip path starts at its tip");
    // mode I: straight on along the notch's line. The run breaks the bonds
    // of the lattice run (the test above), which cross the line between
    // the two rows next to y = 0.15 m, so a path that strayed half a
    // spacing (2.08 mm) off the line would have broken others
    let a = 0.1 / 24.0;
    for p in &longest {
        assert!((p[1] - 0.15).abs() < 0.5 * a, "{p:?} off the notch line");
    }
    // the run stopped when the tip reached the far edge (x = 0.1 m): its
    // path runs on to the end of its last look-ahead, 1.6 spacings on
    let end = longest.last().unwrap()[0];
    assert!(
        end > 0.1 - 0.5 * a && end < 0.1 + 1.6 * a + 1e-12,
        "ends at x = {end} m"
    );
    assert!(grown.iter().all(|r| r[2] == "0"), "every tip stopped");

    // a run that does not track writes no paths, and says so
    let plain = run(&sen_with(""), 2);
    assert_eq!(plain.crack_paths_csv(), None);
    assert_eq!(plain.summary()["physics"]["crack_path"]["kind"], "lattice");
}

#[test]
fn a_tracked_run_is_the_same_on_any_thread_count_and_across_a_resume() {
    let scene = sen_with("crack_path = \"tracked\"\n");
    let whole = run(&scene, 1);
    let two = run(&scene, 2);
    assert_eq!(whole.history_csv(), two.history_csv());
    assert_eq!(whole.displacements(), two.displacements());
    // the checkpoint holds the paths and the tips' headings; the aims are
    // formed again from the branch
    let dir = std::env::temp_dir().join(format!("nlbm-tracked-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        threads: Some(2),
        ..RunOptions::new(&dir)
    };
    let mut stop = |r: &Report| !matches!(r, Report::Increment(i) if i.increment >= 6);
    let built = || scene.build(u128::MAX).unwrap();
    let part = runner::run(&scene, built(), &opts, &mut stop).unwrap();
    assert_eq!(part.outcome, Outcome::Interrupted);
    let kept = dir.with_extension("checkpoint.bin");
    std::fs::copy(dir.join("checkpoint.bin"), &kept).unwrap();
    let resumed = runner::run(
        &scene,
        built(),
        &opts.clone().resuming(),
        &mut runner::Silent,
    )
    .unwrap()
    .result;
    assert_eq!(resumed.history_csv(), whole.history_csv());
    assert_eq!(resumed.displacements(), whole.displacements());
    assert_eq!(resumed.crack_paths_csv(), whole.crack_paths_csv());
    assert_eq!(two.crack_paths_csv(), whole.crack_paths_csv());
    // the same checkpoint refused by a run that does not track
    let plain = sen_with("");
    let from_kept = RunOptions {
        resume: Some(kept.clone()),
        ..RunOptions::in_memory()
    };
    let e = match runner::run(
        &plain,
        plain.build(u128::MAX).unwrap(),
        &from_kept,
        &mut runner::Silent,
    ) {
        Ok(f) => match f.outcome {
            Outcome::Failed(e) => e,
            other => format!("{other:?}"),
        },
        Err(e) => e.to_string(),
    };
    assert!(e.contains("crack_path"), "{e:?}");
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_file(&kept).unwrap();
}

#[test]
fn the_tracking_keys_round_trip_through_the_writer() {
    let s = sen_with(
        "crack_path = \"tracked\"\ntracking_radius = 4\nlook_ahead = 2.5\n\
         tracking_rule = \"max_tangential_stress\"\n",
    );
    let back = Scene::parse("written.toml", &s.to_toml()).unwrap();
    assert_eq!(back.material.crack_path, s.material.crack_path);
    assert!(matches!(
        back.material.crack_path,
        CrackPathDef::Tracked { radius, look_ahead, .. } if radius == 4.0 && look_ahead == 2.5
    ));
}

fn refused(extra: &str) -> String {
    Scene::parse("bad.toml", &with(extra))
        .and_then(|s| s.build(u128::MAX).map(|_| ()))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_tracking_keys_are_refused_with_their_name_and_range() {
    let e = refused("crack_path = \"tracked\"\ntracking_radius = 1\n");
    assert!(
        e.contains("material.tracking_radius") && e.contains(">= 1.5"),
        "{e}"
    );
    let e = refused("crack_path = \"tracked\"\nlook_ahead = 20\n");
    assert!(
        e.contains("material.look_ahead") && e.contains("1 to 10"),
        "{e}"
    );
    let e = refused("look_ahead = 2\n");
    assert!(
        e.contains("material.look_ahead") && e.contains("crack_path = \"tracked\""),
        "{e}"
    );
    let e = refused("crack_path = \"curved\"\n");
    assert!(e.contains("material.crack_path"), "{e}");
    // the paper's scheme has no exact scan to confine
    let text: String = with("crack_path = \"tracked\"\n")
        .replace(
            "scheme = \"event_driven\"",
            "scheme = \"step_per_increment\"",
        )
        .lines()
        .filter(|l| !l.starts_with("group_tolerance") && !l.starts_with("avalanche"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = Scene::parse("paper.toml", &text).unwrap_err().to_string();
    assert!(
        e.contains("material.crack_path") && e.contains("event_driven"),
        "{e}"
    );
    // a 3D front is not tracked
    let beam = builtin::scene_text("jenq-shah-beam", Fidelity::Quick).unwrap();
    let at = beam.find("fracture_energy").unwrap();
    let eol = at + beam[at..].find('\n').unwrap() + 1;
    let text = format!("{}crack_path = \"tracked\"\n{}", &beam[..eol], &beam[eol..]);
    let e = Scene::parse("beam.toml", &text).unwrap_err().to_string();
    assert!(e.contains("material.crack_path") && e.contains("2D"), "{e}");
}
