//! The verification gates at quick fidelity: every case runs, every check
//! in `results.json` passes (the known gaps below excepted, each asserted to
//! fail the way the report says), and the structure of `results.json` is
//! pinned by an insta snapshot (rounded values, no paths or times).

#![allow(clippy::unwrap_used)]

use nlbm_cases::Fidelity;
use nlbm_verify::report::render;
use nlbm_verify::results::Results;
use nlbm_verify::run::{verify, Progress, VerifyOptions};
use serde_json::json;

/// Checks that fail today, with the reason the report gives. Each must
/// still fail as described; fixing one means moving it out of this list.
const KNOWN_GAPS: &[(&str, &str, &str)] = &[
    (
        "poisson-block",
        "nu at input 0.45",
        "the paper's tangential form diverges at the free edges of a 3D lattice near nu = 0.45 \
         (independent of the fictitious density: an instability of the lattice)",
    ),
    (
        "lattice-orientation",
        "40x40 phi 45 deg tip 1: crack direction minus the straight-on direction",
        ORIENTATION_GAP,
    ),
    (
        "lattice-orientation",
        "40x40 phi 45 deg tip 2: crack direction minus the straight-on direction",
        ORIENTATION_GAP,
    ),
];
/// Why the diagonal crack of the lattice-orientation case misses its gate.
const ORIENTATION_GAP: &str = "a mode-I crack along the lattice diagonal turns 45 deg onto a \
     lattice axis (measured -45.0 / +45.0 deg at 40 cells, gate 0 +/- 3): the square lattice's \
     fracture anisotropy";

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
    let mut unexpected = Vec::new();
    for c in &r.cases {
        for k in &c.checks {
            println!(
                "{}: {} = {:?} (reference {:?}) {}",
                c.name,
                k.quantity,
                k.measured,
                k.reference,
                if k.passed { "pass" } else { "FAIL" }
            );
            let known = KNOWN_GAPS
                .iter()
                .any(|(case, q, _)| *case == c.name && *q == k.quantity);
            if known {
                assert!(
                    !k.passed,
                    "{}: {} now passes: remove it from KNOWN_GAPS",
                    c.name, k.quantity
                );
            } else if !k.passed {
                unexpected.push(format!(
                    "{}: {} (measured {:?}, reference {:?}, {:?})",
                    c.name, k.quantity, k.measured, k.reference, k.failure
                ));
            }
        }
    }
    assert!(unexpected.is_empty(), "failed gates: {unexpected:#?}");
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
