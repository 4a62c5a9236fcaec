//! The one way a specimen is solved, for the harness, `nlbm run` and the
//! case builders: a [`Solver`] says what to run (the paper's adaptive
//! dynamic relaxation, the static Krylov + multigrid solve of
//! [`nlbm_core::solver::statics`], or a loading run of any scheme), and
//! [`Solver::run`] runs it on a [`Specimen`] and says what it did in one
//! [`Solved`].
//!
//! Loading runs go through [`loading::run_resumable`] whatever their
//! scheme: a scheme added to [`nlbm_core::solver::loading::Scheme`] runs
//! here without a change (its scene name is one entry of
//! [`crate::scene::SCHEMES`]).
//!
//! The stopping measures differ (ADR: `|F_free| / max(|b|, |reactions|)`;
//! Krylov: `|b_f - K_ff u_f| / |b_f - K_fc u_c|`); [`Solved::residual`] is
//! ADR's measure for both, recomputed from the final forces by the static
//! solve.

use crate::scene::{criterion, name_of, LoadingDef, Scene, Specimen, SCHEMES};
use nlbm_core::failure::break_overloaded;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{
    loading_adr, run_resumable, Checkpoint, Equilibrium, IncrementInfo, LoadingError,
    LoadingReport, SchemeParams,
};
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams};
use thiserror::Error;

/// Relax-and-break rounds of a fracturing relaxation at most [-] (each
/// round breaks at least one bond, so a lattice with `B` bonds needs at
/// most `B`; this bounds a runaway).
pub const MAX_BREAK_ROUNDS: usize = 100_000;

/// How a specimen is solved.
#[derive(Debug, Clone, PartialEq)]
pub enum Solver {
    /// Adaptive dynamic relaxation to equilibrium (the paper's method);
    /// with a failure criterion, relaxed again after every round of
    /// breakage until no bond breaks.
    Relaxation(AdrParams),
    /// A static solve of the linear system (elastic specimens).
    Static(StaticParams),
    /// A loading run to failure, any scheme ([`loading::run_resumable`]).
    Loading(LoadingParams),
}

/// Why a solve gave no result.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// The relaxation or the static solve failed (no convergence,
    /// divergence, a singular system, invalid parameters).
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// The loading run could not start.
    #[error(transparent)]
    Loading(#[from] LoadingError),
    /// A fracturing relaxation still broke bonds after
    /// [`MAX_BREAK_ROUNDS`] rounds.
    #[error("bonds still break after {0} relaxations")]
    Rounds(usize),
    /// The loading report of a run that was not a loading run
    /// ([`Solved::into_report`]).
    #[error("not a loading run: a relaxation or a static solve has no loading report")]
    NotLoading,
}

/// One relative residual of a relaxation or a Krylov solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residual {
    /// Relaxation round, from 1 (1 for a static solve) [-].
    pub round: usize,
    /// Step (ADR: force evaluations before it over the whole run; Krylov:
    /// the iteration) [-].
    pub step: usize,
    /// Relative residual [-].
    pub residual: f64,
    /// Bonds broken before the round (pre-cracks included) [-].
    pub broken: usize,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved<const D: usize> {
    /// ADR steps (summed over the rounds), Krylov iterations, or the ADR
    /// steps of a loading run [-].
    pub iterations: usize,
    /// Relaxations run (fracturing relaxations: one per round; 0 for a
    /// static solve or a loading run) [-].
    pub rounds: usize,
    /// Final relative residual, ADR's measure [-]; NaN when none.
    pub residual: f64,
    /// Whether the final state is an equilibrium to the tolerance (a
    /// loading run: its last state; one ADR step per increment leaves it
    /// out of balance; an event run's last solve is one, exactly when
    /// direct).
    pub converged: bool,
    /// Stopped by [`Hooks::stop_now`] or [`Hooks::observe`].
    pub interrupted: bool,
    /// Residuals of the relaxations or the Krylov solve (empty for a
    /// loading run: its history is [`LoadingReport::history`]).
    pub history: Vec<Residual>,
    /// Particles per multigrid level of a static solve, finest first.
    pub levels: Vec<usize>,
    /// Bonds broken by the run [-].
    pub broken: usize,
    /// The report of a loading run.
    pub loading: Option<LoadingReport<D>>,
    /// Why the run gave no result; the state is the last iterate.
    pub error: Option<SolverError>,
}

impl<const D: usize> Solved<D> {
    fn nothing() -> Self {
        Self {
            iterations: 0,
            rounds: 0,
            residual: f64::NAN,
            converged: false,
            interrupted: false,
            history: Vec::new(),
            levels: Vec::new(),
            broken: 0,
            loading: None,
            error: None,
        }
    }

    /// Force evaluations of the run [-]: the steps, plus the first
    /// evaluation of every relaxation.
    pub fn steps(&self) -> usize {
        self.iterations + self.rounds
    }

    /// The run as a result: `Err` when it gave none ([`Solved::error`]).
    ///
    /// # Errors
    /// [`Solved::error`].
    pub fn into_result(mut self) -> Result<Self, SolverError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }
}

impl<const D: usize> Solved<D> {
    /// The loading run's report, as a result.
    ///
    /// # Errors
    /// [`Solved::error`]; [`SolverError::NotLoading`] for a relaxation or
    /// a static solve.
    pub fn into_report(self) -> Result<LoadingReport<D>, SolverError> {
        self.into_result()?.loading.ok_or(SolverError::NotLoading)
    }
}

/// What a run reports to its caller and asks of it: progress, interrupts,
/// checkpoints ([`Hooks::default`]: none).
pub struct Hooks<'a, const D: usize> {
    /// A loading run calls it after every increment; `false` interrupts
    /// the run ([`loading::Hooks::observe`]).
    pub observe: Box<dyn FnMut(&IncrementInfo) -> bool + 'a>,
    /// Polled after every relaxation step (of a relaxation and of a
    /// quasi-static loading run): `true` interrupts it.
    pub stop_now: Box<dyn FnMut() -> bool + 'a>,
    /// A message before every relaxation round and before a static solve.
    pub status: Box<dyn FnMut(String) + 'a>,
    /// A loading run saves a checkpoint every this many increments (0:
    /// only on interrupt).
    pub checkpoint_every: usize,
    /// A loading run asks it after every increment not checkpointed by
    /// count: `true` saves one now.
    pub checkpoint_due: Box<dyn FnMut() -> bool + 'a>,
    /// Receives each checkpoint of a loading run.
    pub save: Box<dyn FnMut(&Checkpoint<D>) + 'a>,
}

impl<const D: usize> Default for Hooks<'_, D> {
    fn default() -> Self {
        Self {
            observe: Box::new(|_| true),
            stop_now: Box::new(|| false),
            status: Box::new(|_| {}),
            checkpoint_every: 0,
            checkpoint_due: Box::new(|| false),
            save: Box::new(|_| {}),
        }
    }
}

impl Solver {
    /// ADR to the relative residual `tolerance` [-] with a step limit.
    pub fn relaxation(tolerance: f64, max_steps: usize) -> Self {
        Self::Relaxation(AdrParams {
            tolerance,
            max_steps,
            ..AdrParams::default()
        })
    }

    /// BiCGSTAB preconditioned by lattice multigrid on the paper's
    /// tangential form (the form ADR relaxes: the same system) to the
    /// relative Krylov residual `tolerance` [-], giving up after
    /// `max_iterations`.
    pub fn bicgstab_multigrid(tolerance: f64, max_iterations: usize) -> Self {
        Self::Static(StaticParams {
            form: Form::Paper,
            method: Method::BiCgStab,
            preconditioner: Preconditioner::Multigrid,
            tolerance,
            max_iterations,
            ..StaticParams::default()
        })
    }

    /// The solver a specimen's scene asks for: its loading run, its static
    /// solve, or its relaxation.
    pub fn of<const D: usize>(specimen: &Specimen<D>) -> Self {
        match (&specimen.loading, &specimen.statics) {
            (Some(l), _) => Self::Loading(l.clone()),
            (None, Some(p)) => Self::Static(p.clone()),
            (None, None) => Self::Relaxation(specimen.adr.clone()),
        }
    }

    /// Writes this solver into `scene`'s `[solver]` (and `[loading]`)
    /// tables.
    pub fn configure(&self, scene: &mut Scene) {
        match self {
            Self::Relaxation(p) => {
                scene.solver = p.clone();
                scene.statics = None;
            }
            Self::Static(p) => {
                scene.solver = AdrParams::default();
                scene.statics = Some(p.clone());
            }
            Self::Loading(p) => {
                // a static equilibrium writes `method = "static"`; ADR's keys
                // are then not written, so they stay the reader's defaults
                scene.solver = p.scheme.adr().cloned().unwrap_or_else(loading_adr);
                scene.statics = p.scheme.statics().cloned();
                // the event scheme has no elastic approach to shorten
                let preload = match p.scheme {
                    SchemeParams::Events(_) => None,
                    _ => scene.loading.as_ref().and_then(|l| l.preload_fraction),
                };
                scene.loading = Some(LoadingDef::of(p, preload));
            }
        }
    }

    /// The stopping tolerance [-] (a loading run: of its relaxations; of
    /// the event scheme: of its Krylov solves, unused by a direct one).
    pub fn tolerance(&self) -> f64 {
        match self {
            Self::Relaxation(p) => p.tolerance,
            Self::Static(p) => p.tolerance,
            Self::Loading(p) => match &p.scheme {
                SchemeParams::StepPerIncrement(a)
                | SchemeParams::QuasiStatic(Equilibrium::Relaxation(a)) => a.tolerance,
                SchemeParams::QuasiStatic(Equilibrium::Static(s)) => s.tolerance,
                SchemeParams::Events(e) => e.solver.tolerance,
            },
        }
    }

    /// Short name for tables and labels, e.g. `ADR 1e-8`,
    /// `BiCGSTAB+MG (paper form) 1e-4` or `step_per_increment loading`.
    pub fn name(&self) -> String {
        match self {
            Self::Relaxation(p) => format!("ADR {:e}", p.tolerance),
            Self::Static(p) => format!(
                "{}{} ({} form) {:e}",
                match p.method {
                    Method::Cg => "CG",
                    Method::BiCgStab => "BiCGSTAB",
                    Method::Direct => "direct",
                },
                match (p.method, p.preconditioner) {
                    (Method::Direct, _) => "",
                    (_, Preconditioner::Multigrid) => "+MG",
                    (_, Preconditioner::Jacobi) => "+Jacobi",
                    (_, Preconditioner::Identity) => "",
                },
                p.form.name(),
                p.tolerance
            ),
            Self::Loading(p) => format!("{} loading", name_of(&SCHEMES, &p.scheme.kind())),
        }
    }

    /// Whether this is the paper's relaxation.
    pub fn is_relaxation(&self) -> bool {
        matches!(self, Self::Relaxation(_))
    }

    /// Runs on `specimen` in place, from its current state (the static
    /// solve starts from zero for the free components); a loading run
    /// continues from `resume` when given (taken by a run of the same
    /// specimen, built anew). The run stops early where `hooks` say so.
    /// A run that fails says why in [`Solved::error`] and leaves the last
    /// iterate in the specimen.
    pub fn run<const D: usize>(
        &self,
        specimen: &mut Specimen<D>,
        resume: Option<Checkpoint<D>>,
        hooks: &mut Hooks<D>,
    ) -> Solved<D>
    where
        Dim<D>: Space<D>,
    {
        match self {
            Self::Relaxation(p) => relax(p, specimen, hooks),
            Self::Static(p) => solve_static(p, specimen, hooks),
            Self::Loading(p) => load(p, specimen, resume, hooks),
        }
    }

    /// [`Solver::run`] without hooks, as a result.
    ///
    /// # Errors
    /// [`SolverError`]: why the run gave no result.
    pub fn solve<const D: usize>(
        &self,
        specimen: &mut Specimen<D>,
    ) -> Result<Solved<D>, SolverError>
    where
        Dim<D>: Space<D>,
    {
        self.run(specimen, None, &mut Hooks::default())
            .into_result()
    }
}

/// Relaxation rounds: relax, break what is overloaded, relax again until
/// nothing breaks (one round without a failure criterion).
fn relax<const D: usize>(p: &AdrParams, sp: &mut Specimen<D>, hooks: &mut Hooks<D>) -> Solved<D>
where
    Dim<D>: Space<D>,
{
    let mut s = Solved::nothing();
    for round in 1..=MAX_BREAK_ROUNDS {
        (hooks.status)(format!("relaxation {round} ({} steps so far)", s.steps()));
        let before = sp.state.bonds.broken_log().len();
        let info = match adr::solve_until(&sp.model, &sp.bc, &mut sp.state, p, &mut *hooks.stop_now)
        {
            Ok(i) => i,
            Err(e) => {
                s.error = Some(e.into());
                return s;
            }
        };
        for (k, r) in info.history.iter().enumerate() {
            s.history.push(Residual {
                round,
                step: s.steps() + k * p.history_every,
                residual: *r,
                broken: before,
            });
        }
        s.iterations += info.iterations;
        s.rounds += 1;
        s.residual = info.residual;
        if info.interrupted {
            // the last iterate, not converged
            s.interrupted = true;
            return s;
        }
        s.converged = true;
        let found = match criterion(&sp.failure, &sp.disorder) {
            Some(f) => break_overloaded(&sp.model, &mut sp.state, f),
            None => Vec::new(),
        };
        if found.is_empty() {
            return s;
        }
        s.broken += found.len();
        s.converged = false;
        if (hooks.stop_now)() {
            s.interrupted = true;
            return s;
        }
    }
    s.error = Some(SolverError::Rounds(MAX_BREAK_ROUNDS));
    s
}

fn solve_static<const D: usize>(
    p: &StaticParams,
    sp: &mut Specimen<D>,
    hooks: &mut Hooks<D>,
) -> Solved<D>
where
    Dim<D>: Space<D>,
{
    let mut s = Solved::nothing();
    (hooks.status)("static solve".to_string());
    match statics::solve(&sp.model, &sp.bc, &mut sp.state, p) {
        Ok(info) => {
            s.history = (info.history.iter().enumerate())
                .map(|(k, r)| Residual {
                    round: 1,
                    step: k + 1,
                    residual: *r,
                    broken: 0,
                })
                .collect();
            s.iterations = info.iterations;
            s.residual = info.residual;
            s.converged = true;
            s.levels = info.levels;
        }
        Err(e) => s.error = Some(e.into()),
    }
    s
}

fn load<const D: usize>(
    p: &LoadingParams,
    sp: &mut Specimen<D>,
    resume: Option<Checkpoint<D>>,
    hooks: &mut Hooks<D>,
) -> Solved<D>
where
    Dim<D>: Space<D>,
{
    let mut s = Solved::nothing();
    let r = run_resumable(
        &sp.model,
        &mut sp.bc,
        &mut sp.state,
        criterion(&sp.failure, &sp.disorder),
        p,
        resume,
        &mut loading::Hooks {
            observe: &mut *hooks.observe,
            stop_now: &mut *hooks.stop_now,
            checkpoint_every: hooks.checkpoint_every,
            checkpoint_due: &mut *hooks.checkpoint_due,
            save: &mut *hooks.save,
        },
    );
    let r = match r {
        Ok(r) => r,
        Err(e) => {
            s.error = Some(e.into());
            return s;
        }
    };
    s.iterations = r.steps;
    s.residual = r.history.last().map_or(f64::NAN, |h| h.residual);
    s.broken = r.breakages.len();
    match &r.stop {
        Stop::SolverFailed(_) => {}
        Stop::Interrupted => s.interrupted = true,
        // every event ends in a linear solve of the current bonds: a direct
        // one is exact (it has no residual, NaN), a Krylov one met its
        // tolerance or the run failed
        _ => match &p.scheme {
            SchemeParams::Events(e) => {
                s.converged = e.solver.method == Method::Direct || s.residual <= e.solver.tolerance;
            }
            // likewise every static equilibrium (its residual is the force
            // residual, not the solve's)
            SchemeParams::QuasiStatic(Equilibrium::Static(_)) => s.converged = true,
            // the last state is an equilibrium only if it relaxed to the
            // tolerance
            SchemeParams::StepPerIncrement(a)
            | SchemeParams::QuasiStatic(Equilibrium::Relaxation(a)) => {
                s.converged = s.residual <= a.tolerance;
            }
        },
    }
    s.loading = Some(r);
    s
}
