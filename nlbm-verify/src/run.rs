//! The top-level `verify`: runs the cases, each in its [`Context`], and
//! writes `results.json`.

use crate::cases;
use crate::compare::Check;
use crate::context::Context;
pub use crate::context::Progress;
use crate::error::Error;
use crate::io::write_atomic;
use crate::results::{commit, machine, CaseResult, Results, SCHEMA_VERSION};
use nlbm_cases::Fidelity;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `nlbm verify`.
pub struct VerifyOptions {
    /// Fidelity.
    pub fidelity: Fidelity,
    /// Only these cases (all when empty).
    pub cases: Vec<String>,
    /// Output folder.
    pub out: PathBuf,
    /// Keep the other cases of an existing `results.json` of the same
    /// fidelity in the output folder, replacing only the cases run now.
    pub update: bool,
}

/// Runs the cases, writes `results.json` into the output folder and
/// returns the results.
///
/// # Errors
/// An unknown case name, or an I/O error writing the results. A case whose
/// run fails is not an error here: its checks fail and say why.
pub fn verify(opts: &VerifyOptions, progress: &Progress) -> Result<Results, Error> {
    let all = cases::all();
    for c in &opts.cases {
        if !all.iter().any(|k| k.name() == c) {
            let names: Vec<&str> = all.iter().map(|k| k.name()).collect();
            return Err(Error::UnknownCase {
                name: c.clone(),
                known: names.join(", "),
            });
        }
    }
    let t0 = Instant::now();
    let mut results = Vec::new();
    for case in all
        .iter()
        .filter(|c| opts.cases.is_empty() || opts.cases.iter().any(|n| n == c.name()))
    {
        let mut ctx = Context::new(
            opts.fidelity,
            &opts.out,
            case.name(),
            case.title(),
            case.paper(),
            case.known_gaps(),
            progress,
        );
        let t = Instant::now();
        if let Err(e) = case.run(&mut ctx) {
            ctx.check(Check::failed(
                "case ran to completion",
                "-",
                "-",
                "an I/O or reference error stops the case",
                e.to_string(),
            ));
        }
        ctx.check_gaps_matched();
        ctx.result.wall_seconds = t.elapsed().as_secs_f64();
        results.push(ctx.result);
    }
    if opts.update {
        results = kept_with(&opts.out, opts.fidelity, results, &all)?;
    }
    let wall = if opts.update {
        results.iter().map(|c| c.wall_seconds).sum()
    } else {
        t0.elapsed().as_secs_f64()
    };
    let r = stamped(results, opts.fidelity, wall);
    let path = opts.out.join("results.json");
    let json = serde_json::to_string_pretty(&r).map_err(|source| Error::Json {
        path: path.display().to_string(),
        source,
    })?;
    write_atomic(&path, json.as_bytes())?;
    Ok(r)
}

/// `--update`: the cases run now, with the other cases of `out`'s
/// `results.json` (same fidelity) kept, in the registry's order.
fn kept_with(
    out: &Path,
    fidelity: Fidelity,
    results: Vec<CaseResult>,
    all: &[Box<dyn cases::VerifyCase>],
) -> Result<Vec<CaseResult>, Error> {
    let path = out.join("results.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(results);
    };
    let old: Results = serde_json::from_str(&text).map_err(|source| Error::Json {
        path: path.display().to_string(),
        source,
    })?;
    if old.fidelity != fidelity.name() {
        return Err(Error::UpdateFidelity {
            path: path.display().to_string(),
            found: old.fidelity,
            wanted: fidelity.name().to_string(),
        });
    }
    let mut merged = Vec::new();
    for case in all {
        if let Some(c) = results.iter().find(|c| c.name == case.name()) {
            merged.push(c.clone());
        } else if let Some(c) = old.cases.iter().find(|c| c.name == case.name()) {
            let mut c = c.clone();
            // a case kept from a file written before machines were
            // recorded per case ran on that file's machine
            if c.machine.is_empty() {
                c.machine.clone_from(&old.machine);
            }
            merged.push(c);
        }
    }
    Ok(merged)
}

/// The results of `cases`, stamped: a report updated case by case names
/// every commit and machine that ran one of its cases.
fn stamped(cases: Vec<CaseResult>, fidelity: Fidelity, wall_seconds: f64) -> Results {
    let passed = cases
        .iter()
        .all(|c| c.checks.iter().all(|k| !k.verdict().fails_the_run()));
    let mut commits: Vec<String> = Vec::new();
    let mut machines: Vec<String> = Vec::new();
    for c in &cases {
        if !commits.contains(&c.commit) {
            commits.push(c.commit.clone());
        }
        if !c.machine.is_empty() && !machines.contains(&c.machine) {
            machines.push(c.machine.clone());
        }
    }
    Results {
        schema_version: SCHEMA_VERSION,
        commit: if commits.is_empty() {
            commit()
        } else {
            commits.join(", ")
        },
        fidelity: fidelity.name().into(),
        threads: rayon::current_num_threads(),
        machine: if machines.is_empty() {
            machine()
        } else {
            machines.join("; ")
        },
        cases,
        passed,
        wall_seconds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::{KnownGap, Tolerance, Verdict};

    const GAPS: &[KnownGap] = &[
        KnownGap {
            quantity: "nu at input 0.45",
            fidelities: &[Fidelity::Quick],
            reason: "unstable at free surfaces",
            documented: "docs/valid-ranges.md",
        },
        KnownGap {
            quantity: "a check never made",
            fidelities: &[Fidelity::Standard],
            reason: "-",
            documented: "-",
        },
    ];

    fn nu_check(measured: f64) -> Check {
        Check::near(
            "nu at input 0.45",
            "-",
            measured,
            0.45,
            "input nu",
            Tolerance::abs(0.01),
            "band",
        )
    }

    /// The case `gaps` at `fidelity` after one check of nu at 0.45 measured
    /// as `measured`, stamped as a whole run.
    fn run_with(fidelity: Fidelity, measured: f64) -> Results {
        let out = std::env::temp_dir();
        let mut ctx = Context::new(fidelity, &out, "gaps", "t", "p", GAPS, &Progress::Quiet);
        ctx.check(nu_check(measured));
        ctx.check_gaps_matched();
        stamped(vec![ctx.result], fidelity, 0.0)
    }

    #[test]
    fn a_known_gap_that_passes_flips_the_exit_code() {
        // missed as declared: the run passes, unless --strict
        let r = run_with(Fidelity::Quick, 0.40);
        assert_eq!(r.cases[0].checks[0].verdict(), Verdict::KnownGap);
        assert!(r.passed);
        assert_eq!((r.exit_code(false), r.exit_code(true)), (0, 1));
        assert_eq!(r.verdict_line(), "all gates pass; 1 known gap");
        // met: an unexpected pass, which fails the run with or without --strict
        let r = run_with(Fidelity::Quick, 0.451);
        assert_eq!(r.cases[0].checks[0].verdict(), Verdict::UnexpectedPass);
        assert!(!r.passed);
        assert_eq!((r.exit_code(false), r.exit_code(true)), (1, 1));
        assert_eq!(
            r.verdict_line(),
            "1 of 1 gates fails: a known gap that now passes"
        );
    }

    #[test]
    fn a_known_gap_holds_only_at_its_fidelities_and_must_name_a_check() {
        // at standard the nu gap is not declared: a plain failure; and the
        // gap declared at standard names no check of the case: a failure
        let r = run_with(Fidelity::Standard, 0.40);
        let verdicts: Vec<Verdict> = r.cases[0].checks.iter().map(Check::verdict).collect();
        assert_eq!(verdicts, [Verdict::Fail, Verdict::Fail]);
        let unmatched = &r.cases[0].checks[1];
        assert!(
            unmatched.quantity.contains("a check never made")
                && unmatched
                    .failure
                    .as_deref()
                    .is_some_and(|f| f.contains("standard fidelity")),
            "{unmatched:?}"
        );
        assert_eq!(r.exit_code(false), 1);
        assert_eq!(r.verdict_line(), "2 of 2 gates fail");
    }
}
