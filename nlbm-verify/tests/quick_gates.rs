//! The verification gates at quick fidelity: every case runs, every check
//! in `results.json` passes or fails as a known gap the case declares (a
//! known gap that passes is a failure: the harness judges it so), the
//! known gaps are the ones `docs/` documents, and the structure of
//! `results.json` is pinned by an insta snapshot (rounded values, no paths
//! or times).

#![allow(clippy::unwrap_used)]

use nlbm_cases::Fidelity;
use nlbm_verify::compare::Verdict;
use nlbm_verify::report::render;
use nlbm_verify::results::Results;
use nlbm_verify::run::{verify, Progress, VerifyOptions};
use serde_json::json;

/// The known gaps at quick fidelity, as `case: quantity`: the ones
/// `docs/valid-ranges.md` and `docs/status.md` document (the paper's
/// tangential form at nu = 0.45 on a finite 3D block; a crack along the
/// lattice diagonal turning onto an axis). A gap added to or taken off a
/// case's list must be added or taken off here too, with the docs.
const KNOWN_GAPS: &[&str] = &[
    "poisson-block: nu at input 0.45",
    "lattice-orientation: 40x40 phi 45 deg tip 1: crack direction minus the straight-on direction",
    "lattice-orientation: 40x40 phi 45 deg tip 2: crack direction minus the straight-on direction",
];

/// Checks a known gap's `documented` (`KnownGap::documented`): it starts
/// with a page of `docs/` that exists, then the heading of one of its
/// sections in quotes, which the page holds.
fn documented_section(documented: &str) -> Result<(), String> {
    let page = documented
        .split(|c: char| c.is_whitespace() || c == ';')
        .next()
        .unwrap_or("");
    if !(page.starts_with("docs/") && page.ends_with(".md")) {
        return Err(format!(
            "does not start with a docs/*.md page: {documented:?}"
        ));
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join(page)).map_err(|e| format!("{page}: {e}"))?;
    let section = documented[page.len()..]
        .trim_start()
        .strip_prefix('"')
        .and_then(|q| q.split('"').next())
        .ok_or_else(|| format!("names no section of {page} in quotes: {documented:?}"))?;
    let holds = text
        .lines()
        .any(|l| l.starts_with('#') && l.trim_start_matches('#').trim() == section);
    if holds {
        Ok(())
    } else {
        Err(format!("{page} has no section headed {section:?}"))
    }
}

/// The check of a known gap's `documented` fails on a missing page or
/// section, or on a pointer that is not a docs/ page.
#[test]
fn a_known_gap_must_name_a_docs_section_that_exists() {
    assert_eq!(
        documented_section("docs/valid-ranges.md \"Crack paths follow the lattice\"; more"),
        Ok(())
    );
    for bad in [
        "docs/valid-ranges.md \"No such section\"",
        "docs/valid-ranges.md",
        "docs/no-such-page.md \"Resolution\"",
        "README \"Valid ranges\"",
    ] {
        assert!(documented_section(bad).is_err(), "{bad}");
    }
}

fn snapshot_view(r: &Results) -> serde_json::Value {
    let round = |v: Option<f64>| v.map(|x| format!("{x:.3e}"));
    json!({
        "schema_version": r.schema_version,
        "fidelity": r.fidelity,
        "cases": r.cases.iter().map(|c| json!({
            "name": c.name,
            "choices": c.choices.iter().map(|k| &k.name).collect::<Vec<_>>(),
            "runs": c.runs.iter().map(|k| json!({"label": k.label, "particles": k.particles, "bonds": k.bonds, "status": k.status.split(':').next()})).collect::<Vec<_>>(),
            "checks": c.checks.iter().map(|k| json!({
                "quantity": k.quantity, "unit": k.unit, "judgement": k.judgement,
                "measured": round(k.measured), "reference": round(k.reference), "passed": k.passed,
                "verdict": k.verdict(),
            })).collect::<Vec<_>>(),
            "tables": c.tables,
            "figures": c.figures.iter().map(|f| f.file()).collect::<Vec<_>>(),
            "vtk": c.vtk,
        })).collect::<Vec<_>>(),
    })
}

#[test]
fn quick_suite_passes_its_gates() {
    let out = std::env::temp_dir().join(format!("nlbm-quick-gates-{}", std::process::id()));
    let opts = VerifyOptions {
        fidelity: Fidelity::Quick,
        cases: vec![],
        out: out.clone(),
        update: false,
    };
    let r = verify(&opts, &Progress::Lines).unwrap();
    // rendering reads only what the run wrote
    render(&out).unwrap();
    assert!(out.join("report.md").exists());
    for c in &r.cases {
        for k in &c.checks {
            println!(
                "{}: {} = {:?} (reference {:?}) {:?}",
                c.name,
                k.quantity,
                k.measured,
                k.reference,
                k.verdict()
            );
        }
    }
    let failing: Vec<String> = r
        .checks_where(Verdict::fails_the_run)
        .iter()
        .map(|(c, k)| {
            format!(
                "{c}: {} {:?} (measured {:?}, reference {:?}, {:?})",
                k.quantity,
                k.verdict(),
                k.measured,
                k.reference,
                k.failure
            )
        })
        .collect();
    assert!(failing.is_empty(), "failed gates: {failing:#?}");
    let gaps: Vec<String> = r
        .known_gaps()
        .iter()
        .map(|(c, k)| format!("{c}: {}", k.quantity))
        .collect();
    assert_eq!(gaps, KNOWN_GAPS, "the known gaps that failed as expected");
    // each with the reason the report gives and where it is documented:
    // a docs/ page that holds the section the gap names
    for (_, k) in r.known_gaps() {
        let g = k.known_gap.as_ref().unwrap();
        assert!(g.reason.len() > 40, "{g:?}");
        if let Err(e) = documented_section(&g.documented) {
            panic!("{g:?}: {e}");
        }
    }
    assert!(r.passed && r.exit_code(false) == 0 && r.exit_code(true) == 1);
    // every case ran and produced its figures and files
    assert_eq!(r.cases.len(), nlbm_verify::cases::all().len());
    for c in &r.cases {
        assert!(!c.figures.is_empty(), "{} produced no figure", c.name);
        let files = c.figures.iter().map(|f| f.file().to_string());
        for f in files
            .chain(c.vtk.iter().cloned())
            .chain(c.tables.iter().cloned())
        {
            assert!(out.join(&f).exists(), "missing {f}");
        }
    }
    insta::assert_json_snapshot!("quick_results_structure", snapshot_view(&r));
    let _ = std::fs::remove_dir_all(&out);
}
