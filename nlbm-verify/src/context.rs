//! The context a case works in: where it writes, what it has recorded so
//! far (runs, checks, tables, figures, notes), and the progress display of
//! the harness.

use crate::compare::{Check, KnownGap};
use crate::error::Error;
use crate::io::{write_atomic, Table};
use crate::plot::Figure;
use crate::results::{commit, machine, CaseResult, RunRecord};
use indicatif::{ProgressBar, ProgressStyle};
use nlbm_cases::runner::vtk::{write_series, write_vtu, Frame};
use nlbm_cases::solver::{Hooks, Solved, Solver, SolverError};
use nlbm_cases::{Choice, Fidelity, Specimen};
use nlbm_core::material::{Elastic, Section};
use nlbm_core::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where progress goes: a bar on a terminal, plain lines otherwise, or
/// nothing.
pub enum Progress {
    /// A progress bar on stderr.
    Bar(ProgressBar),
    /// One line per run on stderr.
    Lines,
    /// Silent (tests).
    Quiet,
}

impl Progress {
    /// A bar when stderr is a terminal, else lines.
    pub fn auto() -> Self {
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new_spinner();
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
            Self::Bar(bar)
        } else {
            Self::Lines
        }
    }

    fn say(&self, msg: String) {
        match self {
            Self::Bar(b) => b.set_message(msg),
            Self::Lines => eprintln!("{msg}"),
            Self::Quiet => {}
        }
    }

    fn done(&self, msg: String) {
        match self {
            Self::Bar(b) => b.println(msg),
            Self::Lines => eprintln!("{msg}"),
            Self::Quiet => {}
        }
    }
}

/// What a case works with while it runs, and what it has produced so far.
pub struct Context<'a> {
    /// Fidelity of the run.
    pub fidelity: Fidelity,
    out: PathBuf,
    case: String,
    progress: &'a Progress,
    gaps: &'static [KnownGap],
    pub(crate) result: CaseResult,
}

impl<'a> Context<'a> {
    pub(crate) fn new(
        fidelity: Fidelity,
        out: &Path,
        name: &str,
        title: &str,
        paper: &str,
        gaps: &'static [KnownGap],
        progress: &'a Progress,
    ) -> Self {
        Self {
            fidelity,
            out: out.to_path_buf(),
            case: name.to_string(),
            progress,
            gaps,
            result: CaseResult {
                name: name.into(),
                title: title.into(),
                paper: paper.into(),
                choices: Vec::new(),
                runs: Vec::new(),
                checks: Vec::new(),
                tables: Vec::new(),
                figures: Vec::new(),
                vtk: Vec::new(),
                notes: Vec::new(),
                wall_seconds: 0.0,
                commit: commit(),
                machine: machine(),
            },
        }
    }

    /// Runs `solver` on `specimen` ([`Solver::run`]), timed and recorded
    /// under `label` with its steps, last residual and status: the one way
    /// a case runs a specimen.
    ///
    /// # Errors
    /// [`SolverError`]: the run gave no result (also recorded in the run
    /// list). A loading run that ends with [`Stop::SolverFailed`] is a
    /// result, not an error.
    pub fn run<const D: usize>(
        &mut self,
        label: &str,
        specimen: &mut Specimen<D>,
        solver: &Solver,
    ) -> Result<Solved<D>, SolverError>
    where
        Dim<D>: Space<D>,
    {
        self.progress.say(format!(
            "{}: {label} ({} particles) ...",
            self.case,
            specimen.model.len()
        ));
        let t = Instant::now();
        let solved = solver.run(specimen, None, &mut Hooks::default());
        let secs = t.elapsed().as_secs_f64();
        let (iterations, residual, status) = effort(&solved);
        self.record(label, &specimen.model, secs, iterations, residual, status);
        solved.into_result()
    }

    /// Loads `specimen` to failure with `params` ([`Context::run`] of a
    /// [`Solver::Loading`]) and returns the loading report.
    ///
    /// # Errors
    /// As [`Context::run`].
    pub fn load<const D: usize>(
        &mut self,
        label: &str,
        specimen: &mut Specimen<D>,
        params: &LoadingParams,
    ) -> Result<loading::LoadingReport<D>, SolverError>
    where
        Dim<D>: Space<D>,
    {
        self.run(label, specimen, &Solver::Loading(params.clone()))?
            .into_report()
    }

    /// Reports a finished run and adds it to the run list.
    fn record<const D: usize>(
        &mut self,
        label: &str,
        model: &Model<D>,
        wall_seconds: f64,
        iterations: usize,
        residual: Option<f64>,
        status: String,
    ) where
        Dim<D>: Space<D>,
    {
        self.progress.done(format!(
            "{}: {label}: {status} ({iterations} steps, {wall_seconds:.1} s)",
            self.case
        ));
        self.result.runs.push(RunRecord {
            label: label.into(),
            particles: model.len(),
            bonds: model.lattice.bond_count(),
            spacing_m: model.lattice.spacing(),
            iterations,
            residual,
            wall_seconds,
            status,
        });
    }

    /// Wall time [s] of the last recorded run (0 when none).
    pub fn last_run_seconds(&self) -> f64 {
        self.result.runs.last().map_or(0.0, |r| r.wall_seconds)
    }

    /// Records a check; one the case declares a known gap at this
    /// fidelity ([`crate::cases::VerifyCase::known_gaps`]) is judged as one.
    pub fn check(&mut self, c: Check) {
        let c = match self
            .gaps
            .iter()
            .find(|g| g.covers(&c.quantity, self.fidelity))
        {
            Some(g) => c.known_gap(g),
            None => c,
        };
        self.result.checks.push(c);
    }

    /// A failed check for every known gap declared at this fidelity that
    /// matched no check (a renamed quantity, a check no longer made): the
    /// list of known gaps must name checks that exist.
    pub(crate) fn check_gaps_matched(&mut self) {
        let missing: Vec<&KnownGap> = self
            .gaps
            .iter()
            .filter(|g| g.fidelities.contains(&self.fidelity))
            .filter(|g| !self.result.checks.iter().any(|k| k.quantity == g.quantity))
            .collect();
        for g in missing {
            self.result.checks.push(Check::failed(
                &format!("known gap `{}` matches a check", g.quantity),
                "-",
                "the case's list of known gaps",
                "a known gap must name a check the case makes at this fidelity",
                format!(
                    "no check named `{}` at {} fidelity: correct or remove the known gap",
                    g.quantity,
                    self.fidelity.name()
                ),
            ));
        }
    }

    /// Records a value the paper leaves open.
    pub fn choices(&mut self, c: Vec<Choice>) {
        self.result.choices.extend(c.into_iter().map(Into::into));
    }

    /// Records an observation for the report.
    pub fn note(&mut self, s: String) {
        self.result.notes.push(s);
    }

    /// Writes a table as `<case>/<name>.csv`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn table(&mut self, t: &Table) -> Result<(), Error> {
        let rel = format!("{}/{}.csv", self.case, t.name);
        // a row of the wrong length would shift every later column under
        // the wrong header: refuse the table rather than write it
        if let Some((k, r)) = t
            .rows
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != t.columns.len())
        {
            return Err(Error::RowLength {
                table: rel,
                row: k,
                values: r.len(),
                columns: t.columns.len(),
                names: t.columns.join(","),
            });
        }
        write_atomic(&self.out.join(&rel), t.to_csv().as_bytes())?;
        self.result.tables.push(rel);
        Ok(())
    }

    /// Records a figure to render.
    pub fn figure(&mut self, f: Figure) {
        self.result.figures.push(f);
    }

    /// Writes the state as `<case>/<name>.vtu`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn vtu<const D: usize>(
        &mut self,
        name: &str,
        model: &Model<D>,
        state: &State<D>,
        elastic: &Elastic,
        section: Section,
    ) -> Result<(), Error>
    where
        Dim<D>: Space<D>,
    {
        let rel = format!("{}/{name}.vtu", self.case);
        write_vtu(&self.out.join(&rel), model, state, elastic, section)?;
        self.result.vtk.push(rel);
        Ok(())
    }

    /// Writes a loading run's kept fields as a ParaView series
    /// `<case>/<stem>.pvd` (+ one `.vtu` per snapshot); each frame's time is
    /// its applied displacement [m], read from the run's history.
    ///
    /// # Errors
    /// I/O errors; a snapshot whose increment has no history row.
    pub fn vtu_series<const D: usize>(
        &mut self,
        stem: &str,
        model: &Model<D>,
        report: &loading::LoadingReport<D>,
    ) -> Result<(), Error>
    where
        Dim<D>: Space<D>,
    {
        let frames = report
            .snapshots
            .iter()
            .map(|s| {
                let h = report
                    .history
                    .iter()
                    .find(|h| h.increment == s.increment)
                    .ok_or_else(|| Error::Series {
                        stem: stem.to_string(),
                        problem: format!(
                            "no history row for the snapshot at increment {}",
                            s.increment
                        ),
                    })?;
                Ok(Frame {
                    applied: h.displacement,
                    snapshot: s,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        let dir = self.out.join(&self.case);
        write_series(&dir, stem, model, &frames)?;
        self.result.vtk.push(format!("{}/{stem}.pvd", self.case));
        Ok(())
    }

    /// The case's name.
    pub fn case(&self) -> &str {
        &self.case
    }
}

/// What a run record says of a run: its steps, its last residual (when
/// finite) and its status (`converged`, the loading run's stop, or why it
/// gave no result).
fn effort<const D: usize>(s: &Solved<D>) -> (usize, Option<f64>, String) {
    let finite = |r: f64| r.is_finite().then_some(r);
    match (&s.error, &s.loading) {
        (Some(SolverError::Loading(e)), _) => (0, None, format!("error: {e}")),
        (
            Some(
                e @ SolverError::Solve(SolveError::NoConvergence {
                    steps, residual, ..
                }),
            ),
            _,
        ) => (*steps, Some(*residual), e.to_string()),
        (Some(e @ SolverError::Solve(SolveError::Diverged { step, .. })), _) => {
            (*step, None, e.to_string())
        }
        (Some(e), _) => (0, None, e.to_string()),
        (None, Some(r)) => (r.steps, finite(s.residual), r.stop.to_string()),
        (None, None) => (s.iterations, finite(s.residual), "converged".to_string()),
    }
}
