//! The machine-readable results of a verification run: everything the
//! report is rendered from.

use crate::compare::{Check, Verdict};
use crate::plot::Figure;
use nlbm_cases::Choice;
use serde::{Deserialize, Serialize};

/// Version of the `results.json` layout. 2: each check records its
/// `verdict` and, for a declared known gap, `known_gap` (its reason);
/// files of version 1 still read (verdict from `passed`).
pub const SCHEMA_VERSION: u32 = 2;

/// One solver run inside a case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// What was run.
    pub label: String,
    /// Particles.
    pub particles: usize,
    /// Bonds.
    pub bonds: usize,
    /// Lattice spacing 2R [m].
    pub spacing_m: f64,
    /// Solver steps.
    pub iterations: usize,
    /// Final relative residual [-] (null if the run failed).
    pub residual: Option<f64>,
    /// Wall time [s].
    pub wall_seconds: f64,
    /// `converged`, or the error.
    pub status: String,
}

/// Everything one case produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Short name (`--case`).
    pub name: String,
    /// Title.
    pub title: String,
    /// Which part of the paper it reproduces.
    pub paper: String,
    /// Values chosen where the paper is silent.
    pub choices: Vec<ChoiceRecord>,
    /// Solver runs.
    pub runs: Vec<RunRecord>,
    /// Measured against reference.
    pub checks: Vec<Check>,
    /// CSV tables written, relative to the output folder.
    pub tables: Vec<String>,
    /// Figures to render.
    pub figures: Vec<Figure>,
    /// VTK files written, relative to the output folder.
    pub vtk: Vec<String>,
    /// Observations for the report.
    pub notes: Vec<String>,
    /// Wall time of the whole case [s].
    pub wall_seconds: f64,
    /// Commit of the code that ran this case (a report updated case by
    /// case can mix commits).
    #[serde(default)]
    pub commit: String,
    /// CPU and core count of the machine that ran this case ([`machine`]);
    /// empty in results written before it was recorded per case, whose
    /// machine is the file's.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub machine: String,
}

/// A [`Choice`] as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChoiceRecord {
    /// What.
    pub name: String,
    /// Value with unit.
    pub value: String,
    /// Why.
    pub why: String,
}

impl From<Choice> for ChoiceRecord {
    fn from(c: Choice) -> Self {
        Self {
            name: c.name.into(),
            value: c.value,
            why: c.why.into(),
        }
    }
}

/// A whole verification run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// `git describe` of the code the binary was built from (with
    /// `-dirty`), or `unknown`; several when cases were run separately.
    pub commit: String,
    /// `quick`, `standard` or `paper`.
    pub fidelity: String,
    /// Rayon threads.
    pub threads: usize,
    /// CPU and core count of the machine; several, `; `-separated, when
    /// the cases of an updated report ran on different machines.
    pub machine: String,
    /// Cases, in run order.
    pub cases: Vec<CaseResult>,
    /// Whether no check fails the run: every check passed or is a known
    /// gap that failed as expected ([`Verdict::fails_the_run`]).
    pub passed: bool,
    /// Wall time of the run [s].
    pub wall_seconds: f64,
}

impl Results {
    /// Every check whose verdict satisfies `which`, with its case's name.
    pub fn checks_where(&self, which: impl Fn(Verdict) -> bool) -> Vec<(&str, &Check)> {
        self.cases
            .iter()
            .flat_map(|c| c.checks.iter().map(move |k| (c.name.as_str(), k)))
            .filter(|(_, k)| which(k.verdict()))
            .collect()
    }

    /// Every check that fails the run (a missed gate, a known gap that
    /// passed), as `case: quantity`.
    pub fn failures(&self) -> Vec<String> {
        self.checks_where(Verdict::fails_the_run)
            .into_iter()
            .map(|(c, k)| format!("{c}: {}", k.quantity))
            .collect()
    }

    /// Every known gap that failed as expected, with its case's name.
    pub fn known_gaps(&self) -> Vec<(&str, &Check)> {
        self.checks_where(|v| v == Verdict::KnownGap)
    }

    /// One line for the report's header and the command's last line:
    /// `all gates pass; 2 known gaps`, `3 of 40 gates fail; 2 known
    /// gaps`, with the known gaps that passed named among the failures.
    pub fn verdict_line(&self) -> String {
        let total: usize = self.cases.iter().map(|c| c.checks.len()).sum();
        let failing = self.checks_where(Verdict::fails_the_run).len();
        let unexpected = self.checks_where(|v| v == Verdict::UnexpectedPass).len();
        let gaps = self.known_gaps().len();
        let mut line = match failing {
            0 => "all gates pass".to_string(),
            1 => format!("1 of {total} gates fails"),
            n => format!("{n} of {total} gates fail"),
        };
        match unexpected {
            0 => {}
            1 if failing == 1 => line.push_str(": a known gap that now passes"),
            1 => line.push_str(", 1 of them a known gap that now passes"),
            n => line.push_str(&format!(", {n} of them known gaps that now pass")),
        }
        match gaps {
            0 => {}
            1 => line.push_str("; 1 known gap"),
            n => line.push_str(&format!("; {n} known gaps")),
        }
        line
    }

    /// The exit code of `nlbm verify`: 1 when a check fails the run (a
    /// missed gate, a known gap that passed), or with `strict` when a
    /// known gap failed as expected; else 0.
    pub fn exit_code(&self, strict: bool) -> u8 {
        let known = strict && !self.known_gaps().is_empty();
        if known || !self.failures().is_empty() {
            1
        } else {
            0
        }
    }
}

/// The commit the binary was built from (`git describe` at build time,
/// with `-dirty` when tracked files differ from it; `unknown` without
/// git).
pub fn commit() -> String {
    env!("NLBM_COMMIT").to_string()
}

/// `model name, N cores` from /proc/cpuinfo where available.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{cpu}, {cores} cores")
}

/// The 1-minute load average of the machine (`/proc/loadavg`), to label a
/// wall time measured on a shared machine; `None` where `/proc` has none.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// CPU time of this process so far [s], from the one reader in nlbm-core.
pub use nlbm_core::cputime::process_cpu_seconds;

/// Results to test the reading and rendering of: no runs, tables or files.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;

    /// The case `name` with `checks`.
    pub(crate) fn case(name: &str, checks: Vec<Check>) -> CaseResult {
        CaseResult {
            name: name.into(),
            title: format!("title of {name}"),
            paper: "Section 0".into(),
            choices: Vec::new(),
            runs: Vec::new(),
            checks,
            tables: Vec::new(),
            figures: Vec::new(),
            vtk: Vec::new(),
            notes: Vec::new(),
            wall_seconds: 1.0,
            commit: "test".into(),
            machine: String::new(),
        }
    }

    /// A quick run of `cases`.
    pub(crate) fn results(cases: Vec<CaseResult>) -> Results {
        Results {
            schema_version: SCHEMA_VERSION,
            commit: "test".into(),
            fidelity: "quick".into(),
            threads: 1,
            machine: "test".into(),
            cases,
            passed: true,
            wall_seconds: 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::{KnownGap, Tolerance};
    use nlbm_cases::Fidelity;

    const GAP: KnownGap = KnownGap {
        quantity: "q",
        fidelities: &[Fidelity::Quick],
        reason: "r",
        documented: "d",
    };

    fn results(checks: Vec<Check>) -> Results {
        fixtures::results(vec![fixtures::case("c", checks)])
    }

    #[test]
    fn the_process_cpu_clock_counts_work_within_the_bound_of_the_cores() {
        // Linux only (the machine the harness runs on): both read /proc.
        let load = load_average().expect("/proc/loadavg");
        assert!(load.is_finite() && load >= 0.0, "load average {load}");
        // Spin until the clock has counted 20 ms of CPU. A unit error of
        // 1e3 either way breaks one of the two bounds: it never gets there
        // in 10 s, or it counts more than every core could have run in
        // the wall time (other test threads of this process run too, so the
        // bound is all cores, not one).
        let t = std::time::Instant::now();
        let c0 = process_cpu_seconds().expect("/proc/self/task/*/schedstat");
        let mut x = 0u64;
        let mut c1 = c0;
        while c1 - c0 < 0.02 && t.elapsed().as_secs_f64() < 10.0 {
            for k in 0..100_000u64 {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(k));
            }
            c1 = process_cpu_seconds().expect("schedstat");
        }
        let wall = t.elapsed().as_secs_f64();
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
        assert!(
            c1 - c0 >= 0.02,
            "CPU clock counted {} s in {wall} s",
            c1 - c0
        );
        // 10 ms slack: schedstat is updated at scheduler ticks
        assert!(
            c1 - c0 <= wall * cores + 0.01,
            "CPU {} s in {wall} s on {cores} cores",
            c1 - c0
        );
    }

    #[test]
    fn the_verdict_line_counts_failures_and_known_gaps() {
        let band = Tolerance::abs(0.1);
        let pass = || Check::near("q", "-", 1.0, 1.0, "s", band, "r");
        let fail = || Check::near("q", "-", 2.0, 1.0, "s", band, "r");
        // (checks, line, exit code, exit code with --strict)
        let cases = [
            (vec![pass(), pass()], "all gates pass", 0, 0),
            (
                vec![pass(), fail().known_gap(&GAP), fail().known_gap(&GAP)],
                "all gates pass; 2 known gaps",
                0,
                1,
            ),
            (
                vec![fail(), fail(), fail(), pass(), fail().known_gap(&GAP)],
                "3 of 5 gates fail; 1 known gap",
                1,
                1,
            ),
            (
                vec![fail(), pass().known_gap(&GAP), pass().known_gap(&GAP)],
                "3 of 3 gates fail, 2 of them known gaps that now pass",
                1,
                1,
            ),
            (
                vec![fail(), pass().known_gap(&GAP), fail().known_gap(&GAP)],
                "2 of 3 gates fail, 1 of them a known gap that now passes; 1 known gap",
                1,
                1,
            ),
        ];
        for (checks, line, code, strict) in cases {
            let r = results(checks);
            assert_eq!(r.verdict_line(), line);
            assert_eq!(
                (r.exit_code(false), r.exit_code(true)),
                (code, strict),
                "{line}"
            );
        }
    }
}
