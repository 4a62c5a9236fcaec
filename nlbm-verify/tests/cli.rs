//! The `nlbm` command: usage errors of `verify` and `render` (exit code 2 and
//! a message that says what is allowed), and `nlbm stability`: exit codes 0
//! stable / 1 unstable / 2 bad usage, a known stable and a known unstable
//! point (model notes, "Stability"), the sweep's files, usage messages
//! that name the flag, the value and the range, and `verify --update`
//! keeping the machine each case ran on and exiting 0 on a known gap
//! (the verdicts and exit codes themselves: unit tests of `results` and
//! `run`); `nlbm cut-energy`'s table, extremes and usage errors.

use std::process::Command;

fn nlbm(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_nlbm"))
        .args(args)
        .output()
        .expect("the nlbm binary runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code().unwrap_or(-1), text)
}

#[test]
fn unknown_case_and_fidelity_are_usage_errors() {
    let dir = std::env::temp_dir().join(format!("nlbm-cli-{}", std::process::id()));
    let (code, text) = nlbm(&[
        "verify",
        "--case",
        "no-such-case",
        "--out",
        dir.to_str().unwrap_or("x"),
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("poisson-block") && text.contains("block-hole"),
        "{text}"
    );
    assert!(
        !dir.join("results.json").exists(),
        "no results for a usage error"
    );
    let (code, text) = nlbm(&["verify", "--fidelity", "fast"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("quick, standard or paper"), "{text}");
    let (code, text) = nlbm(&["render", dir.to_str().unwrap_or("x")]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("results.json"), "{text}");
}

#[test]
fn a_known_stable_and_a_known_unstable_point() {
    // 3D paper form at nu = 0.2: stable, minimum 0.0500 at the zone corner
    // (tests/stability.rs of nlbm-core)
    let (code, text) = nlbm(&["stability", "--dim", "3", "--nu", "0.2"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("STABLE") && text.contains("5.0035"), "{text}");
    // paper form in plane stress below -0.8777: unstable, exit 1, and the
    // classification says why
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "2",
        "--plane",
        "stress",
        "--nu",
        "-0.9",
    ]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("UNSTABLE") && text.contains("-0.8777"),
        "{text}"
    );
    // the same nu is stable in plane strain
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "2",
        "--plane",
        "strain",
        "--nu",
        "-0.9",
    ]);
    assert_eq!(code, 0, "{text}");
    // pairwise in 3D above 0.3182: unstable
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "3",
        "--nu",
        "0.35",
        "--form",
        "pairwise",
    ]);
    assert_eq!(code, 1, "{text}");
}

#[test]
fn bad_usage_exits_2_naming_the_flag_value_and_range() {
    let cases: [(&[&str], &[&str]); 8] = [
        (
            &["stability", "--dim", "3", "--nu", "0.5"],
            &["--nu 0.5", "-0.5 < nu < 0.5"],
        ),
        (
            &["stability", "--dim", "2", "--plane", "stress", "--nu", "-1"],
            &["--nu -1", "-1 < nu < 0.5"],
        ),
        (
            &["stability", "--dim", "4", "--nu", "0.2"],
            &["--dim 4", "2 or 3"],
        ),
        (
            &["stability", "--dim", "2", "--nu", "0.2"],
            &["--plane stress"],
        ),
        (
            &[
                "stability",
                "--dim",
                "3",
                "--plane",
                "stress",
                "--nu",
                "0.2",
            ],
            &["--plane stress", "--dim 2"],
        ),
        (
            &[
                "stability",
                "--dim",
                "3",
                "--nu",
                "0.2",
                "--form",
                "cosserat",
            ],
            &["--form cosserat", "paper, variational or pairwise"],
        ),
        (
            &["stability", "--dim", "3", "--sweep", "0:0.4"],
            &["--sweep 0:0.4", "FROM:TO:STEP"],
        ),
        (
            &[
                "stability",
                "--dim",
                "3",
                "--sweep",
                "0.4:0.6:0.1",
                "--out",
                "/nonexistent",
            ],
            &["--nu 0.5", "-0.5 < nu < 0.5"],
        ),
    ];
    for (args, needles) in cases {
        let (code, text) = nlbm(args);
        assert_eq!(code, 2, "{args:?}: {text}");
        for n in needles {
            assert!(text.contains(n), "{args:?}: `{n}` not in {text}");
        }
    }
    // not a number: clap's own usage error, also 2
    let (code, text) = nlbm(&["stability", "--dim", "3", "--nu", "abc"]);
    assert_eq!(code, 2, "{text}");
}

#[test]
fn a_sweep_writes_a_table_and_a_plot_per_form() {
    let dir = std::env::temp_dir().join(format!("nlbm-stab-{}", std::process::id()));
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "2",
        "--plane",
        "stress",
        "--sweep",
        "-0.95:-0.8:0.05",
        "--form",
        "paper",
        "--form",
        "variational",
        "--out",
        dir.to_str().unwrap_or("x"),
    ]);
    assert_eq!(code, 0, "{text}");
    for f in ["paper", "variational"] {
        let csv =
            std::fs::read_to_string(dir.join(format!("plane_stress_{f}.csv"))).unwrap_or_default();
        // header and 4 rows: -0.95, -0.9, -0.85, -0.8
        assert_eq!(csv.lines().count(), 5, "{f}: {csv}");
        let png = std::fs::metadata(dir.join(format!("plane_stress_{f}.png")));
        assert!(png.map(|m| m.len() > 1000).unwrap_or(false), "{f}: no plot");
    }
    // the paper form is unstable at -0.95 and -0.9, stable at -0.85, -0.8
    let csv = std::fs::read_to_string(dir.join("plane_stress_paper.csv")).unwrap_or_default();
    let stable: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap_or(""))
        .collect();
    assert_eq!(stable, ["-1e0", "-1e0", "1e0", "1e0"], "{csv}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_updated_report_keeps_the_machine_of_each_case_and_exits_0_on_a_known_gap() {
    // a results file from before machines were recorded per case: its one
    // case ran on the file's machine; its one check is a known gap that
    // failed as expected, which leaves the exit code 0
    let dir = std::env::temp_dir().join(format!("nlbm-cli-update-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gap = r#"{"quantity": "kept gap", "unit": "-", "measured": 0.5, "reference": 0.45,
        "source": "s", "judgement": "near", "tolerance": {"abs_floor": 0.01, "rel": 0.0},
        "reason": "r", "passed": false, "failure": null, "verdict": "known_gap",
        "known_gap": {"reason": "documented instability", "documented": "docs/valid-ranges.md"}}"#;
    let old = format!(
        r#"{{"schema_version": {}, "commit": "old", "fidelity": "quick", "threads": 1,
        "machine": "Old CPU, 1 cores", "passed": true, "wall_seconds": 1.0,
        "cases": [{{"name": "sen-plate", "title": "t", "paper": "p", "choices": [], "runs": [],
        "checks": [{gap}], "tables": [], "figures": [], "vtk": [], "notes": [], "wall_seconds": 1.0,
        "commit": "old"}}]}}"#,
        nlbm_verify::results::SCHEMA_VERSION
    );
    std::fs::write(dir.join("results.json"), old).unwrap();
    let (code, text) = nlbm(&[
        "verify",
        "--case",
        "stability",
        "--update",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("all gates pass; 1 known gap\n")
            && text.trim_end().ends_with("1 known gap")
            && text.contains("known gaps (expected to fail): sen-plate: kept gap"),
        "{text}"
    );
    let r: nlbm_verify::results::Results =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let kept = r.cases.iter().find(|c| c.name == "sen-plate").unwrap();
    let new = r.cases.iter().find(|c| c.name == "stability").unwrap();
    assert_eq!(kept.machine, "Old CPU, 1 cores");
    assert_eq!(new.machine, nlbm_verify::results::machine());
    // in report order: the registry's (sen-plate before stability)
    assert_eq!(
        r.machine,
        format!("Old CPU, 1 cores; {}", nlbm_verify::results::machine())
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("commit `old` · Old CPU, 1 cores"),
        "{report}"
    );
    assert!(
        report.contains("**all gates pass; 1 known gap**")
            && report.contains("- sen-plate: kept gap: measured 0.50000 [-] against 0.45000")
            && report.contains("Why: documented instability (documented: docs/valid-ranges.md)"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stability_reports_the_range_of_the_lattice_asked_for() {
    // the finite-lattice warning follows `--surface` and
    // `--bonds` (nlbm_core::stability::validity: 3D variational form
    // uncorrected from 0.39, with line-end factors from 0.43; the
    // dilatation variant none up to 0.499)
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "3",
        "--nu",
        "0.42",
        "--form",
        "variational",
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("warning:"), "{text}");
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "3",
        "--nu",
        "0.42",
        "--form",
        "variational",
        "--surface",
        "line-end",
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("line-end surface correction"), "{text}");
    assert!(!text.contains("warning:"), "{text}");
    // the variant at 0.49: its own Bloch analysis, stable, nothing to warn
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "2",
        "--plane",
        "strain",
        "--nu",
        "0.49",
        "--bonds",
        "nlbm-dilatation",
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("nlbm-dilatation bonds") && text.contains("STABLE"),
        "{text}"
    );
    assert!(!text.contains("warning:"), "{text}");
    // names not known: usage errors naming the flag and the names allowed
    let (code, text) = nlbm(&[
        "stability",
        "--dim",
        "3",
        "--nu",
        "0.2",
        "--surface",
        "lineend",
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("--surface lineend is not allowed: expected none or line-end"),
        "{text}"
    );
    let (code, text) = nlbm(&["stability", "--dim", "3", "--nu", "0.2", "--bonds", "x"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--bonds x"), "{text}");
}

#[test]
fn cut_energy_prints_the_table_and_the_extremes() {
    let (code, text) = nlbm(&["cut-energy", "--dim", "2", "--gc", "100"]);
    assert_eq!(code, 0, "{text}");
    // along an axis the cut costs Gc; the diagonal is the cheapest
    assert!(text.contains("1.000000e2"), "{text}");
    assert!(
        text.contains("min: S = 2.8284 at normal {11} (45.00 deg)"),
        "{text}"
    );
    assert!(text.contains("max/min = 1.1180"), "{text}");
    let (code, text) = nlbm(&["cut-energy", "--dim", "3"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("min: S = 5.0000 at normal {100}"), "{text}");
    assert!(text.contains("max: S = 5.9161 at normal {531}"), "{text}");
    for (args, flag) in [
        (&["cut-energy", "--dim", "4"][..], "--dim 4"),
        (&["cut-energy", "--dim", "2", "--gc", "-1"][..], "--gc -1"),
        (&["cut-energy", "--dim", "2", "--step", "0"][..], "--step 0"),
        (&["cut-energy", "--dim", "3", "--step", "5"][..], "--step"),
    ] {
        let (code, text) = nlbm(args);
        assert_eq!(code, 2, "{args:?}: {text}");
        assert!(text.contains(flag), "{args:?}: {text}");
    }
}
