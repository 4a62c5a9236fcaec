//! Rendering: `results.json` and the run's CSV tables to `report.md` and PNG
//! figures. Reads nothing else, so a report can be re-rendered from a
//! finished run (`nlbm render DIR`).

use crate::compare::{Check, Judgement, Verdict};
use crate::error::Error;
use crate::io::write_atomic;
use crate::plot::draw;
use crate::results::{CaseResult, Results};
use std::fmt::Write;
use std::path::Path;

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) => format!("{x:.4e}"),
        Some(x) => format!("{x:.5}"),
        None => "—".into(),
    }
}

fn tolerance(c: &Check) -> String {
    match (c.judgement, c.tolerance) {
        (Judgement::Below, _) => format!("< {}", num(c.reference)),
        (Judgement::Near, Some(t)) if t.rel == 0.0 => format!("± {}", num(Some(t.abs_floor))),
        (Judgement::Near, Some(t)) if t.abs_floor == 0.0 => format!("± {:.2} %", 100.0 * t.rel),
        (Judgement::Near, Some(t)) => {
            format!("± {} or {:.2} %", num(Some(t.abs_floor)), 100.0 * t.rel)
        }
        (Judgement::Near, None) => "—".into(),
    }
}

/// File name of a case's hand-written analysis, `dir/<case>/analysis.md`:
/// [`render`] copies it into the case's section after the notes. It is not
/// written by any run, so it survives `verify --update` and re-rendering;
/// whoever re-runs a case checks that its text still matches the numbers.
pub const ANALYSIS_FILE: &str = "analysis.md";

/// Reads `dir/results.json`, draws every figure and writes `dir/report.md`
/// (with each case's [`ANALYSIS_FILE`], when present).
///
/// # Errors
/// A missing or malformed results file, table or figure.
pub fn render(dir: &Path) -> Result<(), Error> {
    let path = dir.join("results.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let r: Results = serde_json::from_str(&text).map_err(|source| Error::Json {
        path: path.display().to_string(),
        source,
    })?;
    let mut md = head(&r);
    for c in &r.cases {
        case_section(&mut md, c, dir)?;
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())
}

/// The report's title, stamp, how to reproduce and read it, its verdict
/// line ([`Results::verdict_line`]), its known gaps (with reason and
/// measured distance) and its failed checks.
fn head(r: &Results) -> String {
    let mut md = String::new();
    let verdict = r.verdict_line();
    let _ = writeln!(md, "# NLBM verification report ({} fidelity)\n", r.fidelity);
    let _ = writeln!(
        md,
        "Commit `{}` · {} · {} threads · {:.0} s in all · **{verdict}**\n",
        r.commit, r.machine, r.threads, r.wall_seconds
    );
    let _ = writeln!(
        md,
        "Reproduce with `cargo run --release -p nlbm-verify -- verify --fidelity {}`. \
         Every number below comes from `results.json` beside this file; the figures \
         from the CSV tables in the case folders; the `.vtu` files (written by the run, \
         not committed: up to 70 MB each) open in ParaView.\n",
        r.fidelity
    );
    let _ = writeln!(
        md,
        "How to read it: each case lists the values it chose where the paper is silent, \
         then its checks (measured against reference, with the tolerance and why), its \
         solver runs with their wall time, and its figures. A failed check is a measured \
         gap, not hidden: its row says by how much. A known gap is a gate the model \
         misses for a documented reason: it stays a gate, expected to fail (`nlbm verify` \
         exits 0 when only known gaps fail, 1 with `--strict`); one that passes is a \
         failure until it is taken off the case's list.\n"
    );
    let gaps = r.known_gaps();
    if !gaps.is_empty() {
        let _ = writeln!(md, "Known gaps (failed as expected):\n");
        for (case, k) in gaps {
            let (reason, documented) = k
                .known_gap
                .as_ref()
                .map_or(("", ""), |g| (g.reason.as_str(), g.documented.as_str()));
            let _ = writeln!(
                md,
                "- {case}: {}: {}. Why: {reason} (documented: {documented}).",
                k.quantity,
                miss(k)
            );
        }
        md.push('\n');
    }
    let failures = r.failures();
    if !failures.is_empty() {
        let _ = writeln!(md, "Failed checks: {}.\n", failures.join("; "));
    }
    md
}

/// How far a check is from its gate: the measured value against the
/// reference and band, and the distance; or why there is no value.
fn miss(k: &Check) -> String {
    match (&k.failure, k.distance()) {
        (Some(f), _) => format!("no value ({f})"),
        (None, Some(d)) => format!(
            "measured {} [{}] against {} {}, off by {}",
            num(k.measured),
            k.unit,
            num(k.reference),
            tolerance(k),
            num(Some(d))
        ),
        (None, None) => format!("measured {} against {}", num(k.measured), num(k.reference)),
    }
}

/// One case: its stamp, choices, checks, runs, figures (drawn into
/// `dir`), notes, hand-written analysis and VTK files.
fn case_section(md: &mut String, c: &CaseResult, dir: &Path) -> Result<(), Error> {
    let _ = writeln!(md, "## {} (`{}`)\n", c.title, c.name);
    let _ = writeln!(
        md,
        "{} · case wall time {:.1} s · commit `{}`{}\n",
        c.paper,
        c.wall_seconds,
        c.commit,
        if c.machine.is_empty() {
            String::new()
        } else {
            format!(" · {}", c.machine)
        }
    );
    if !c.choices.is_empty() {
        let _ = writeln!(md, "### Choices where the paper is silent\n");
        let _ = writeln!(md, "| what | value | why |\n|---|---|---|");
        for ch in &c.choices {
            let _ = writeln!(md, "| {} | {} | {} |", ch.name, ch.value, ch.why);
        }
        md.push('\n');
    }
    checks_table(md, c);
    runs_table(md, c);
    for f in &c.figures {
        draw(f, dir).map_err(|e| Error::Figure {
            file: f.file().to_string(),
            message: e.to_string(),
        })?;
        let _ = writeln!(md, "![{}]({})\n\n*{}*\n", f.title(), f.file(), f.title());
    }
    if !c.notes.is_empty() {
        let _ = writeln!(md, "### Notes\n");
        for n in &c.notes {
            let _ = writeln!(md, "- {n}");
        }
        md.push('\n');
    }
    // a hand-written analysis committed beside the case's tables (what
    // a controlled probe outside the harness measured, with its
    // commands): kept across re-runs and re-renders, which rewrite
    // everything else here
    let analysis = dir.join(&c.name).join(ANALYSIS_FILE);
    if analysis.is_file() {
        let text = std::fs::read_to_string(&analysis).map_err(|e| Error::io(&analysis, e))?;
        let _ = writeln!(md, "{}\n", text.trim_end());
    }
    if !c.vtk.is_empty() {
        let _ = writeln!(
            md,
            "VTK: {}\n",
            c.vtk
                .iter()
                .map(|v| format!("`{v}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// The case's checks: measured against reference, tolerance, verdict.
fn checks_table(md: &mut String, c: &CaseResult) {
    let _ = writeln!(md, "### Checks\n");
    let _ = writeln!(md, "| quantity | measured | reference | tolerance | verdict | reference source | why this tolerance |\n|---|---|---|---|---|---|---|");
    for k in &c.checks {
        let verdict = match (k.verdict(), &k.failure) {
            (Verdict::Pass, _) => "pass".into(),
            (Verdict::Fail, Some(f)) => format!("FAIL: {f}"),
            (Verdict::Fail, None) => "**FAIL**".into(),
            (Verdict::KnownGap, _) => format!("known gap: {}", miss(k)),
            (Verdict::UnexpectedPass, _) => {
                "**UNEXPECTED PASS** of a known gap: take it off the case's list".into()
            }
        };
        let _ = writeln!(
            md,
            "| {} [{}] | {} | {} | {} | {} | {} | {} |",
            k.quantity,
            k.unit,
            num(k.measured),
            num(k.reference),
            tolerance(k),
            verdict,
            k.source,
            k.reason
        );
    }
    md.push('\n');
}

/// The case's solver runs with their wall time.
fn runs_table(md: &mut String, c: &CaseResult) {
    let _ = writeln!(md, "### Runs\n");
    let _ = writeln!(md, "| run | particles | bonds | spacing [m] | steps | residual | wall [s] | status |\n|---|---|---|---|---|---|---|---|");
    for run in &c.runs {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.2} | {} |",
            run.label,
            run.particles,
            run.bonds,
            num(Some(run.spacing_m)),
            run.iterations,
            num(run.residual),
            run.wall_seconds,
            run.status
        );
    }
    md.push('\n');
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::results::fixtures::{self, results};

    fn case(name: &str) -> CaseResult {
        let mut c = fixtures::case(name, Vec::new());
        c.notes = vec![format!("note of {name}")];
        c
    }

    #[test]
    fn the_header_counts_known_gaps_and_lists_each_with_its_reason_and_distance() {
        use crate::compare::{KnownGap, Tolerance};
        use nlbm_cases::Fidelity;
        let gap = KnownGap {
            quantity: "nu at input 0.45",
            fidelities: &[Fidelity::Quick],
            reason: "unstable at free surfaces",
            documented: "docs/valid-ranges.md",
        };
        let band = Tolerance::abs(0.01);
        let mut c = case("poisson-block");
        c.checks = vec![
            Check::near("nu at input 0.40", "-", 0.405, 0.4, "s", band, "r"),
            Check::near("nu at input 0.45", "-", 0.42, 0.45, "s", band, "r").known_gap(&gap),
        ];
        let r = results(vec![c]);
        let md = head(&r);
        assert!(md.contains("**all gates pass; 1 known gap**"), "{md}");
        let line = "- poisson-block: nu at input 0.45: measured 0.42000 [-] against 0.45000 \
                    ± 0.01000, off by 0.03000. Why: unstable at free surfaces (documented: \
                    docs/valid-ranges.md).";
        assert!(md.contains(line), "{md}");
        assert!(!md.contains("Failed checks"), "{md}");
        let mut table = String::new();
        checks_table(&mut table, &r.cases[0]);
        assert!(table.contains("| known gap: measured 0.42000"), "{table}");
    }

    #[test]
    fn a_case_analysis_file_is_rendered_after_its_notes_and_only_there() {
        let dir = std::env::temp_dir().join(format!("nlbm-report-analysis-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("with")).unwrap();
        let r = results(vec![case("with"), case("without")]);
        std::fs::write(dir.join("results.json"), serde_json::to_string(&r).unwrap()).unwrap();
        let text = "### Why\n\nmeasured 42 deg";
        std::fs::write(dir.join("with").join(ANALYSIS_FILE), format!("{text}\n\n")).unwrap();
        render(&dir).unwrap();
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        // once, in the case that has it, after that case's notes and
        // before the next case
        assert_eq!(md.matches(text).count(), 1, "{md}");
        let at = md.find(text).unwrap();
        assert!(md.find("note of with").unwrap() < at, "{md}");
        assert!(at < md.find("## title of without").unwrap(), "{md}");
    }
}
