//! What a loading run records: how it ended, its history rows, snapshots,
//! breakages and timings.

use crate::failure::{BrokenBond, TrackState};
use crate::force::Model;
use crate::fragments::FragmentReport;
use crate::solver::SolveError;
use crate::space::{Dim, Space, Vector};

/// How a loading run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Every increment was applied.
    Completed,
    /// After bonds broke, the reaction fell below
    /// [`LoadingParams::drop_fraction`] of its peak.
    Fractured {
        /// Peak reaction of the run [N].
        peak: f64,
        /// Reaction at the stop [N].
        reaction: f64,
    },
    /// No intact load path is left: every fragment can follow its
    /// constraints by a rigid translation (module docs).
    Separated,
    /// A relaxation failed (no convergence within its step limit, or
    /// divergence); the history stops at the last good increment.
    SolverFailed(SolveError),
    /// The observer of [`run_with`] or the stop hook ([`Hooks`]) asked to
    /// stop (an interrupted run); the last increment is recorded.
    Interrupted,
    /// [`Scheme::Events`]: no intact breakable bond is stretched (or loaded
    /// at all), so the load could grow without another break.
    NothingToBreak,
    /// [`Scheme::Events`] with tracked crack paths: every crack tip has
    /// stopped at a free surface or at another crack
    /// ([`crate::failure::tracking`]).
    Arrested,
}

impl std::fmt::Display for Stop {
    /// One line for logs and result files, with the reactions in newtons.
    /// The specimen's words (`fractured`, `separated`) are kept apart from
    /// the run's (`solver failed`): a specimen breaking as intended is not
    /// a failed run.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Completed => write!(f, "completed"),
            Stop::Fractured { peak, reaction } => write!(
                f,
                "fractured: the reaction fell to {reaction:.6e} N, below the stop fraction of its peak {peak:.6e} N"
            ),
            Stop::Separated => write!(f, "separated"),
            Stop::Arrested => write!(
                f,
                "arrested: every tracked crack tip reached a free surface or another crack"
            ),
            Stop::SolverFailed(e) => write!(f, "solver failed: {e}"),
            Stop::Interrupted => write!(f, "interrupted"),
            Stop::NothingToBreak => write!(
                f,
                "nothing to break: no breakable bond is stretched by the load"
            ),
        }
    }
}

/// What the observer of [`run_with`] sees after every increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IncrementInfo {
    /// Increment (1 for the first) [-].
    pub increment: usize,
    /// ADR force evaluations since the start of the run [-].
    pub steps: usize,
    /// Applied displacement `delta` [m].
    pub displacement: f64,
    /// Reaction `R` [N].
    pub reaction: f64,
    /// Bonds broken by the criterion during the run [-].
    pub broken_in_run: usize,
    /// Scaled residual of the state [-].
    pub residual: f64,
}

/// One recorded increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryRow {
    /// Increment (1 for the first) [-].
    pub increment: usize,
    /// ADR force evaluations since the start of the run [-].
    pub steps: usize,
    /// Applied displacement `delta` [m] (module docs).
    pub displacement: f64,
    /// Reaction `R` on the loaded set [N] (module docs for the sign).
    pub reaction: f64,
    /// Broken bonds of the body, pre-cracks included [-].
    pub broken: usize,
    /// Stored elastic energy [J].
    pub stored_energy: f64,
    /// Energy taken by the bonds broken during the run [J].
    pub dissipated_energy: f64,
    /// Residual `|F_free| / max(|b|, |reactions|, peak |reactions|)` of the
    /// recorded state [-]; for [`Scheme::Events`] the relative residual of
    /// the event's linear solve (NaN for a direct solve).
    pub residual: f64,
    /// [`Scheme::Events`]: what the event adds (`None` for the relaxation
    /// schemes).
    pub event: Option<EventRow>,
}

/// Fields kept after an increment.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot<const D: usize> {
    /// The increment [-].
    pub increment: usize,
    /// Displacement of every particle [m].
    pub displacement: Vec<Vector<D>>,
    /// Damage of every particle (Eq. 20) [-].
    pub damage: Vec<f64>,
}

/// A bond broken during the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Breakage {
    /// Increment during which it broke [-].
    pub increment: usize,
    /// The bond, with its energy at the breaking check.
    pub bond: BrokenBond,
}

/// What a loading run did.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadingReport<const D: usize> {
    /// Why it stopped.
    pub stop: Stop,
    /// Increments applied [-].
    pub increments: usize,
    /// ADR force evaluations [-].
    pub steps: usize,
    /// Largest reaction of the run [N] (0 if it never was positive).
    pub peak_reaction: f64,
    /// Energy taken by the bonds broken during the run [J].
    pub dissipated_energy: f64,
    /// Recorded increments.
    pub history: Vec<HistoryRow>,
    /// Fields at the requested increments.
    pub snapshots: Vec<Snapshot<D>>,
    /// Every bond broken by the criterion, in breaking order.
    pub breakages: Vec<Breakage>,
    /// Where the wall time went ([`Scheme::Events`]; zero otherwise).
    pub timing: Timing,
    /// The pieces of the final lattice that the constraints do not hold,
    /// and what the run did with them (read at the end of the run).
    pub fragments: FragmentReport,
    /// [`Scheme::Events`] with tracked crack paths: the paths and tips at
    /// the end of the run ([`crate::failure::tracking`]); `None` otherwise.
    pub tracks: Option<TrackState>,
}

impl<const D: usize> LoadingReport<D> {
    /// The report of a run before its first increment (or event).
    pub(crate) fn empty() -> Self {
        Self {
            stop: Stop::Completed,
            increments: 0,
            steps: 0,
            peak_reaction: 0.0,
            dissipated_energy: 0.0,
            history: Vec::new(),
            snapshots: Vec::new(),
            breakages: Vec::new(),
            timing: Timing::default(),
            fragments: FragmentReport::default(),
            tracks: None,
        }
    }

    /// Keeps the bonds one check broke during increment `increment`.
    pub(crate) fn record(&mut self, model: &Model<D>, increment: usize, found: &[BrokenBond])
    where
        Dim<D>: Space<D>,
    {
        for b in found {
            self.dissipated_energy += b.dissipated(model);
            self.breakages.push(Breakage {
                increment,
                bond: *b,
            });
        }
    }
}

/// Wall time of the parts of an event-driven run [s], since the run (or
/// its resumption) started. Not part of a run's result: two reports that
/// differ only in their timings compare equal.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timing {
    /// Building the solver (multigrid hierarchy, factorisations) [s].
    pub setup: f64,
    /// Linear solves: right-hand sides and Krylov iterations [s].
    pub solve: f64,
    /// Reading each solution: forces, strains, reaction, energy and the
    /// critical displacements of every breakable bond [s].
    pub scan: f64,
    /// Taking broken bonds into the solver (the hierarchy's levels,
    /// transfers and coarsest factorisation) [s].
    pub update: f64,
}

impl PartialEq for Timing {
    /// Always true: timings are not results (see [`Timing`]).
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// What an event adds to its [`HistoryRow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventRow {
    /// Reaction on the branch just before this event's breaks, at the same
    /// applied displacement [N] (equal to the row's reaction for row 0).
    pub reaction_before: f64,
    /// Bonds this event broke [-].
    pub broken_now: usize,
    /// Whether the event broke bonds that were overloaded at the applied
    /// displacement (an avalanche) rather than the next critical bond.
    pub avalanche: bool,
    /// Secant envelope: the smallest critical displacement of the new
    /// branch [m] (infinite when no bond can break). Below the row's
    /// displacement: snap-back.
    pub critical_displacement: f64,
    /// Reaction at [`EventRow::critical_displacement`] on the new branch
    /// [N] (0 when no bond can break).
    pub critical_reaction: f64,
    /// Krylov iterations of this event's solve [-].
    pub iterations: usize,
}
