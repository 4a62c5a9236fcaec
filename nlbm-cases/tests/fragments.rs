//! Fragments and cut-off coarse nodes never stop a rate-free run: the
//! inclined mode-I plate whose multigrid coarsest level falls apart at a
//! loose solve tolerance, and a plate that sheds a corner, each run
//! through `nlbm_cases::runner` from a scene file and read back from
//! `summary.json` and the CSV files.
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use nlbm_cases::runner::{self, RunOptions};
use nlbm_cases::scene::Scene;
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nlbm-fragments-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The square plate of both tests: 40 x 40 cells of 1 mm, plane stress,
/// 1 mm thick, E 70 GPa, nu 0.25, Gc 1000 J/m^2.
const PLATE: &str = r#"
[lattice]
dim = 2
spacing = 1e-3
extent = [0.04, 0.04]
plane = "stress"
thickness = 1e-3

[material]
youngs_modulus = 70e9
poisson_ratio = 0.25
density = 2700.0
fracture_energy = 1000.0
"#;

/// The rate-free loading of both tests, to 30 % of the peak reaction.
const EVENTS: &str = r#"
[loading]
scheme = "event_driven"
increments = 20000
drop_fraction = 0.3
"#;

/// The inclined plate with `n` along x: every particle of the outer layer
/// driven as `u = lambda (n . (x - c)) n` (a `nearest` selection each),
/// a central pre-crack of 8 mm perpendicular to `n`, the static solver at
/// `tolerance` (its default when `None`).
fn inclined_plate(tolerance: Option<f64>) -> String {
    let mut s = String::from(PLATE);
    s.push_str("\n[[crack]]\nshape = \"segment\"\nstart = [0.02, 0.016]\nend = [0.02, 0.024]\n");
    let (n, a, c, lambda) = (40usize, 1e-3, 0.02, 1e-6);
    for i in 0..n {
        for j in 0..n {
            if !(i == 0 || j == 0 || i + 1 == n || j + 1 == n) {
                continue;
            }
            let (x, y) = ((i as f64 + 0.5) * a, (j as f64 + 0.5) * a);
            let ux = lambda * (x - c);
            write!(
                s,
                "\n[[boundary]]\nselect = {{ nearest = [{x:?}, {y:?}] }}\nrate = {{ x = {ux:?}, y = 0.0 }}\n"
            )
            .unwrap();
        }
    }
    s.push_str("\n[solver]\nmethod = \"static\"\n");
    if let Some(t) = tolerance {
        writeln!(s, "tolerance = {t:e}").unwrap();
    }
    s.push_str(EVENTS);
    s
}

/// What a test reads back from a run.
struct Run {
    summary: serde_json::Value,
    /// `history.csv` rows by column name.
    history: Vec<std::collections::HashMap<String, f64>>,
    /// `particles.csv` rows (x, y, ux, uy, ...).
    particles: Vec<Vec<f64>>,
}

fn run(name: &str, text: &str) -> Run {
    let scene = Scene::parse(name, text).unwrap();
    let built = scene.build(u128::MAX).unwrap();
    let out = tmp(name);
    let opts = RunOptions {
        threads: Some(2),
        ..RunOptions::new(&out)
    };
    // a solver failure is an outcome too (summary.json says it): the
    // assertions read the files
    let _ = runner::run(&scene, built, &opts, &mut runner::Silent).unwrap();
    let r = Run {
        summary: serde_json::from_str(&read(&out, "summary.json")).unwrap(),
        history: csv(&read(&out, "history.csv"))
            .1
            .into_iter()
            .map(|(h, v)| h.into_iter().zip(v).collect())
            .collect(),
        particles: csv(&read(&out, "particles.csv"))
            .1
            .into_iter()
            .map(|(_, v)| v)
            .collect(),
    };
    std::fs::remove_dir_all(&out).unwrap();
    r
}

fn read(out: &Path, file: &str) -> String {
    std::fs::read_to_string(out.join(file)).unwrap()
}

/// A CSV table: its header, and every row with the header's names.
#[allow(clippy::type_complexity)]
fn csv(text: &str) -> (Vec<String>, Vec<(Vec<String>, Vec<f64>)>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            (
                header.clone(),
                l.split(',').map(|v| v.parse().unwrap()).collect(),
            )
        })
        .collect();
    (header, rows)
}

fn broken(r: &Run) -> f64 {
    r.summary["broken_bonds"].as_f64().unwrap()
}

#[test]
fn the_inclined_plate_runs_to_its_end_at_every_solve_tolerance() {
    let base = run("inclined-default", &inclined_plate(None));
    for (tol, want_pinned) in [(None, false), (Some(1e-5), true), (Some(1e-4), false)] {
        let r = if tol.is_none() {
            &base
        } else {
            &run(&format!("inclined-{tol:?}"), &inclined_plate(tol))
        };
        let s = &r.summary;
        let l = &s["loading"];
        eprintln!(
            "tolerance {tol:?}: {} events, {}, peak {} N, {} bonds broken, {} coarse particles pinned",
            l["increments"], l["stop"], l["peak_reaction"], s["broken_bonds"],
            l["fragments"]["coarse_pinned"]
        );
        // the run ends by the specimen's stop, never by the solver's
        assert!(s["error"].is_null(), "tolerance {tol:?}: {}", s["error"]);
        assert_eq!(s["status"], "fractured", "tolerance {tol:?}");
        assert!(
            l["stop"].as_str().unwrap().starts_with("fractured"),
            "{}",
            l["stop"]
        );
        // no fine fragment: what falls apart is the coarsest multigrid
        // level, at 1e-5 (the case this test exists for: a coarse piece
        // of two particles, one on the driven layer, pinned)
        assert_eq!(l["fragments"]["count"], 0);
        let pinned = l["fragments"]["coarse_pinned"].as_u64().unwrap();
        assert_eq!(pinned > 0, want_pinned, "tolerance {tol:?}: {pinned}");
        let Some(t) = tol else { continue };
        // The first critical displacement is one solve away from the
        // exact one: within 10 tolerances of the tight run's (measured
        // 1.4 tolerances at 1e-5 and 0.9 at 1e-4).
        let first = |r: &Run| r.history[0]["critical_displacement"];
        let rel = (first(r) - first(&base)).abs() / first(&base);
        assert!(rel <= 10.0 * t, "tolerance {t}: first break {rel:e} off");
        // From there the runs part: the two tips' first bonds, tied on
        // the symmetric plate, break in one event at the default
        // tolerance and in two at a loose one (their critical
        // displacements then differ by more than the group tolerance
        // 1e-6), and the cracks take other lattice paths. The peak comes
        // within the first few events: within 5 % of the tight run's
        // (measured 3.4 % at 1e-5, 0.02 % at 1e-4). The broken bonds at
        // the stop: between the tight run's and 3 times it (measured 2.3
        // and 1.8 times: the loose runs' cracks branch before the
        // reaction falls to the stop fraction).
        let peak = |r: &Run| r.summary["loading"]["peak_reaction"].as_f64().unwrap();
        let dp = (peak(r) - peak(&base)).abs() / peak(&base);
        assert!(dp <= 0.05, "tolerance {t}: peak {dp:e} off");
        let ratio = broken(r) / broken(&base);
        assert!(
            (1.0..=3.0).contains(&ratio),
            "tolerance {t}: {ratio} times the broken bonds"
        );
    }
}

/// The plate with an edge notch at mid-height from `x_min`, gripped on the
/// bottom row and on the top row left of the corner, the corner
/// `x, y > 32 mm` cut off by two pre-cracks that meet (each runs on 2 mm
/// past the meeting point, so that no bond slips through where they
/// meet). With `removed`, the corner is not there at all.
fn corner_plate(removed: bool) -> String {
    let mut s = String::from(PLATE);
    if removed {
        s.push_str("\n[[remove]]\nshape = \"box\"\nmin = [0.032, 0.032]\nmax = [0.041, 0.041]\n");
    }
    s.push_str(
        r#"
[[crack]]
shape = "segment"
start = [-0.001, 0.02]
end = [0.01, 0.02]

[[crack]]
shape = "segment"
start = [0.032, 0.03]
end = [0.032, 0.041]

[[crack]]
shape = "segment"
start = [0.03, 0.032]
end = [0.041, 0.032]

[[boundary]]
select = { face = "y_min" }
rate = { y = -1e-6 }

[[boundary]]
select = { min = [0.0, 0.0395], max = [0.0315, 0.0405] }
rate = { y = 1e-6 }

[[boundary]]
select = { nearest = [0.0, 0.0] }
fix = ["x"]

[solver]
method = "static"
"#,
    );
    s.push_str(EVENTS);
    s
}

#[test]
fn a_corner_cut_off_by_two_pre_cracks_is_held_at_rest_and_reported() {
    let r = run("corner", &corner_plate(false));
    let s = &r.summary;
    let f = &s["loading"]["fragments"];
    eprintln!(
        "corner: {} events, {}, {f}",
        s["loading"]["increments"], s["loading"]["stop"]
    );
    assert!(s["error"].is_null(), "{}", s["error"]);
    assert_eq!(s["status"], "fractured");
    // one piece: the corner's 8 x 8 particles (centres 32.5 to 39.5 mm),
    // cut off by the pre-cracks (event 0), no constraint on it
    assert_eq!(f["count"], 1);
    assert_eq!(f["particles"], 64);
    let piece = &f["pieces"][0];
    assert_eq!(piece["hold"], "free");
    assert_eq!(piece["since"], 0);
    assert_eq!(piece["handling"], "held_at_rest");
    let ids: Vec<usize> = piece["particles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    for &i in &ids {
        let p = &r.particles[i];
        assert!(p[0] > 0.032 && p[1] > 0.032, "particle {i} at {p:?}");
        // at rest: no displacement
        assert_eq!((p[2], p[3]), (0.0, 0.0), "particle {i}");
    }
    // The piece does not change the rest: the plate without the corner
    // breaks the same bonds in the same events, at the same loads to the
    // solve tolerance (the two lattices differ, so do their multigrid
    // hierarchies and round-off: 1e-6 of the reaction, where the solve's
    // relative residual is 1e-8).
    let without = run("corner-removed", &corner_plate(true));
    assert_eq!(
        r.history.len(),
        without.history.len(),
        "the same number of events"
    );
    for (a, b) in r.history.iter().zip(&without.history) {
        assert_eq!(a["broken_now"], b["broken_now"], "event {}", a["increment"]);
        for k in ["displacement", "reaction"] {
            let scale = b[k].abs().max(1e-30);
            assert!(
                (a[k] - b[k]).abs() <= 1e-6 * scale,
                "event {}: {k} {} vs {}",
                a["increment"],
                a[k],
                b[k]
            );
        }
    }
    assert_eq!(without.summary["loading"]["fragments"]["count"], 0);
}

/// Runs `text` whole, and stopped after event `stop_at` and resumed; the
/// files must be the same. Returns the resumed run's summary.
fn resumes_bit_identically(name: &str, text: &str, stop_at: usize) -> serde_json::Value {
    let scene = Scene::parse(name, text).unwrap();
    let whole = tmp(&format!("{name}-whole"));
    let parts = tmp(&format!("{name}-parts"));
    let opts = |out: &Path, resume: bool| {
        let o = RunOptions {
            threads: Some(2),
            ..RunOptions::new(out)
        };
        if resume {
            o.resuming()
        } else {
            o
        }
    };
    let built = || scene.build(u128::MAX).unwrap();
    runner::run(&scene, built(), &opts(&whole, false), &mut runner::Silent).unwrap();
    let mut stop = |r: &runner::Report| match r {
        runner::Report::Increment(i) => i.increment < stop_at,
        _ => true,
    };
    runner::run(&scene, built(), &opts(&parts, false), &mut stop).unwrap();
    let s: serde_json::Value = serde_json::from_str(&read(&parts, "summary.json")).unwrap();
    assert_eq!(s["status"], "interrupted");
    runner::run(&scene, built(), &opts(&parts, true), &mut runner::Silent).unwrap();
    for f in ["history.csv", "particles.csv"] {
        assert!(
            read(&whole, f) == read(&parts, f),
            "{name}: {f} differs after the resume"
        );
    }
    let s: serde_json::Value = serde_json::from_str(&read(&parts, "summary.json")).unwrap();
    assert_eq!(s["resumed_from_increment"], stop_at);
    std::fs::remove_dir_all(&whole).unwrap();
    std::fs::remove_dir_all(&parts).unwrap();
    s
}

#[test]
fn the_inclined_plate_resumes_bit_identically_past_its_pinned_coarse_piece() {
    // at 1e-5 the coarsest level is pinned from event 133 on; a run
    // stopped at event 150 and resumed rebuilds the hierarchy from the
    // initial bonds with every logged break at once, and must pin the same
    // coarse piece and give the same files
    let s = resumes_bit_identically("inclined-resume", &inclined_plate(Some(1e-5)), 150);
    assert!(s["loading"]["fragments"]["coarse_pinned"].as_u64().unwrap() > 0);
}

/// The plate gripped on its bottom and top rows, with a crack across it at
/// mid-height from the left edge to `x = 30 mm`, interrupted by a bridge:
/// the block `x 10-16 mm, y 17-23 mm`, cut free on its sides, joins the two
/// halves through a ligament on its top side (the bonds across `y = 23 mm`
/// between `x = 12.2` and `13.8 mm`) and its mirror on its bottom side.
/// The load runs through the bridge and round the crack's tip at 30 mm;
/// the plate is symmetric about mid-height, so the two ligaments' bonds
/// break in pairs and the last pair frees the bridge while the rest of the
/// plate still carries the load.
fn bridge_plate() -> String {
    let mut s = String::from(PLATE);
    let segments = [
        ([-0.001, 0.02], [0.01, 0.02]),
        ([0.016, 0.02], [0.03, 0.02]),
        ([0.01, 0.017], [0.01, 0.023]),
        ([0.016, 0.017], [0.016, 0.023]),
        ([0.01, 0.023], [0.0122, 0.023]),
        ([0.0138, 0.023], [0.016, 0.023]),
        ([0.01, 0.017], [0.0122, 0.017]),
        ([0.0138, 0.017], [0.016, 0.017]),
    ];
    for (a, b) in segments {
        write!(
            s,
            "\n[[crack]]\nshape = \"segment\"\nstart = [{:?}, {:?}]\nend = [{:?}, {:?}]\n",
            a[0], a[1], b[0], b[1]
        )
        .unwrap();
    }
    s.push_str(
        r#"
[[boundary]]
select = { face = "y_min" }
rate = { y = -1e-6 }

[[boundary]]
select = { face = "y_max" }
rate = { y = 1e-6 }

[[boundary]]
select = { nearest = [0.0, 0.0] }
fix = ["x"]

[solver]
method = "static"
"#,
    );
    s.push_str(EVENTS);
    s
}

#[test]
fn a_bridge_its_ligaments_cut_off_is_held_at_rest_and_the_run_goes_on() {
    let r = run("bridge", &bridge_plate());
    let s = &r.summary;
    let l = &s["loading"];
    let f = &l["fragments"];
    eprintln!("bridge: {} events, {}, {f}", l["increments"], l["stop"]);
    // Without the fragment handling this run stopped at event 4, where
    // the bridge came free: BiCGSTAB did not converge (relative residual
    // 1.4e-2 after 2000 iterations).
    assert!(s["error"].is_null(), "{}", s["error"]);
    assert_eq!(s["status"], "fractured");
    // one piece: the bridge's 6 x 6 particles, no constraint on it
    assert_eq!(f["count"], 1);
    assert_eq!(f["particles"], 36);
    let piece = &f["pieces"][0];
    assert_eq!(piece["hold"], "free");
    assert_eq!(piece["handling"], "held_at_rest");
    // cut off by the run's breaks, and the run went on past them: the
    // crack grew from its tip at 30 mm to the drop stop
    let since = piece["since"].as_u64().unwrap();
    let events = l["increments"].as_u64().unwrap();
    assert!(since >= 1, "cut off during the run, not by the pre-cracks");
    assert!(
        events >= since + 5,
        "{events} events, the bridge free at {since}"
    );
    for v in piece["particles"].as_array().unwrap() {
        let i = v.as_u64().unwrap() as usize;
        let p = &r.particles[i];
        assert!(
            (0.01..0.016).contains(&p[0]) && (0.017..0.023).contains(&p[1]),
            "particle {i} at {p:?}"
        );
        assert_eq!((p[2], p[3]), (0.0, 0.0), "particle {i} at rest");
    }
}

#[test]
fn a_loaded_free_body_stays_in_the_solve() {
    // an unconstrained block pulled by equal and opposite tractions: a
    // free piece, but a loaded one, so the static solver keeps it (its
    // rigid motions leave the balanced system consistent) and solves it
    for krylov in ["bicgstab", "direct"] {
        let mut s = String::from(
            r#"
[lattice]
dim = 2
spacing = 1e-3
extent = [0.02, 0.01]
plane = "stress"
thickness = 1e-3

[material]
youngs_modulus = 70e9
poisson_ratio = 0.25
density = 2700.0

[[boundary]]
select = { face = "x_max" }
traction = [1e6, 0.0]

[[boundary]]
select = { face = "x_min" }
traction = [-1e6, 0.0]

[solver]
method = "static"
"#,
        );
        writeln!(s, "krylov = \"{krylov}\"").unwrap();
        let scene = Scene::parse("free-body", &s).unwrap();
        let out = tmp(&format!("free-body-{krylov}"));
        let opts = RunOptions {
            threads: Some(2),
            ..RunOptions::new(&out)
        };
        runner::run(
            &scene,
            scene.build(u128::MAX).unwrap(),
            &opts,
            &mut runner::Silent,
        )
        .unwrap();
        let s: serde_json::Value = serde_json::from_str(&read(&out, "summary.json")).unwrap();
        assert_eq!(s["status"], "converged", "{krylov}: {}", s["error"]);
        let res = s["residual"].as_f64().unwrap();
        assert!(res < 1e-8, "{krylov}: residual {res}");
        std::fs::remove_dir_all(&out).unwrap();
    }
}

#[test]
fn the_bridge_plate_resumes_bit_identically_past_the_shed_bridge() {
    // the bridge comes free at event 4; stopped at event 8 and resumed,
    // the solver replays every break at once and holds the bridge again
    let s = resumes_bit_identically("bridge-resume", &bridge_plate(), 8);
    assert_eq!(s["loading"]["fragments"]["count"], 1);
    assert_eq!(s["loading"]["fragments"]["pieces"][0]["since"], 4);
}
