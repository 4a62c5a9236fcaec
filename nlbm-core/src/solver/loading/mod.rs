//! Displacement-controlled loading to failure.
//!
//! The loaded set is every prescribed component with a nonzero
//! [`Prescribed::rate`](crate::bc::Prescribed): each increment advances
//! every prescribed value by its rate ([`Boundary::advance`]). Three
//! schemes, each a step inside one loading loop (`driver.rs`: stops,
//! history, snapshots, checkpoints and hooks, once), with the failure
//! criterion behind one trait ([`FailureCriterion`]); a run names its
//! scheme and the scheme's equilibrium method in one typed value,
//! [`SchemeParams`], so that only the pairs that make sense can be written:
//!
//! - [`SchemeParams::StepPerIncrement`], the paper's "velocity per step":
//!   one ADR step per increment, relaxation and loading running together.
//!   The breakage check follows **every** force evaluation; the broken
//!   bonds leave the forces from the next evaluation on. The stepper is
//!   never restarted, so the relaxation velocity carries over.
//! - [`SchemeParams::QuasiStatic`]: after every increment, equilibrium;
//!   check the equilibrium state; if any bond broke, equilibrium again and
//!   check again, until a check breaks nothing; then the next increment
//!   (`quasi_static.rs`). The equilibrium is a relaxation
//!   ([`Equilibrium::Relaxation`]: the stepper restarted, ADR to
//!   [`AdrParams::tolerance`](crate::solver::adr::AdrParams::tolerance)) or a linear solve of the current bonds
//!   ([`Equilibrium::Static`], `linear.rs`). The check runs on equilibrium
//!   states only: the transients of a relaxation (a boundary layer that
//!   jumped by one increment while its neighbours have not yet followed)
//!   are not physical and would break bonds at the grips.
//! - [`SchemeParams::Events`]: rate-free, event by event: one linear solve
//!   per break, the load scaled to the next bond's critical load
//!   ([`events`]). [`LoadingParams::increments`] counts events.
//!
//! ADR in a loading run is `relaxation.rs` (its residual measure is
//! documented there; the static equilibrium records the same measure); the
//! loaded set and the separation test are in `grip.rs`; the elastic start
//! of a run at a fraction of its first-break load is [`preload`].
//!
//! # Measurements (one [`HistoryRow`] per recorded increment)
//!
//! - applied displacement `delta = increment * r_ref` [m], with `r_ref` the
//!   largest `|rate|` of the loaded set (the displacement of its fastest
//!   component since the start of the run);
//! - reaction `R = sum_loaded (-f_int,pc V) rate_pc / r_ref` [N]: the force
//!   the loading device exerts on the body (minus the internal force
//!   density times the cell volume), projected on the direction each
//!   component is driven. `R` is positive when the body resists the imposed
//!   motion (tension for grips pulled apart) and `R * d(delta)` is the work
//!   done per increment. For one grip against a fixed support it is the grip
//!   force; for two grips pulled apart at equal rates it is the sum of both
//!   grip forces (twice the force in the specimen).
//!   In the step-per-increment scheme `R` comes from the force evaluation of
//!   that increment (still including the bonds broken by its check);
//! - broken bonds: all broken bonds of the body, pre-cracks included;
//! - stored energy `sum_i W_i V` [J] ([`Model::stored_energy`]), over the
//!   bonds intact after the increment's checks, with the strains of the
//!   last force evaluation;
//! - dissipated energy [J]: the energy `w V^2` of every bond broken by the
//!   criterion during the run, taken at the check that broke it (see
//!   [`crate::failure`] for the factor `V^2` and the comparison with Eq. 22).
//!
//! # Stopping
//!
//! Each run ends with a [`Stop`]: [`Stop::Separated`] when no load path is
//! left: every fragment (particles joined by intact bonds) can follow its
//! constraints by a rigid translation, because in each displacement
//! component all of its constrained particles are driven at one rate (the
//! check runs after the first increment and after every increment in which
//! bonds broke);
//! [`Stop::Fractured`] when, after bonds have broken, `R` falls below
//! [`LoadingParams::drop_fraction`] of its peak; [`Stop::Completed`] after
//! [`LoadingParams::increments`]; [`Stop::SolverFailed`] when a relaxation
//! does not converge within its step limit or diverges, or a linear solve
//! fails; [`Stop::Interrupted`] when the observer or the stop hook asks
//! ([`Hooks`]); [`Stop::NothingToBreak`] when no bond can break under the
//! event scheme's load; [`Stop::Arrested`] when the event scheme tracks
//! crack paths and every tip has stopped. The history up to the stop is kept in every case,
//! and every number in it is finite. The rules are the same in every
//! scheme.

mod checkpoint;
mod driver;
pub mod events;
mod grip;
mod linear;
mod params;
pub mod preload;
mod quasi_static;
mod relaxation;
mod report;

pub use checkpoint::{Checkpoint, EventCheckpoint, RelaxationCheckpoint, Resume, StaticCheckpoint};
pub use driver::Hooks;
pub use events::{EventParams, EventRow};
pub use params::{loading_adr, Equilibrium, LoadingError, LoadingParams, Scheme, SchemeParams};
pub use report::{Breakage, HistoryRow, IncrementInfo, LoadingReport, Snapshot, Stop, Timing};

use crate::bc::Boundary;
use crate::failure::FailureCriterion;
use crate::force::Model;
use crate::space::{Dim, Space};
use crate::state::State;
use driver::{drive, Step};
use grip::Grip;
use quasi_static::QuasiStatic;

/// Loads `state` under `bc` increment by increment until it fails, separates
/// or the increments run out (module docs). `bc` is advanced by one rate per
/// increment and keeps its final values; `state` holds the final (or last
/// good) state and its broken bonds.
///
/// # Errors
/// [`LoadingError::Invalid`] for bad parameters or failure criterion,
/// [`LoadingError::NoLoading`] when no prescribed component has a nonzero
/// rate. A relaxation that fails during the run ends it with
/// [`Stop::SolverFailed`], not an error.
pub fn run<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    criterion: &dyn FailureCriterion,
    params: &LoadingParams,
) -> Result<LoadingReport<D>, LoadingError>
where
    Dim<D>: Space<D>,
{
    run_with(model, bc, state, Some(criterion), params, &mut |_| true)
}

/// As [`run`], with the failure criterion optional and an observer.
/// `criterion = None` loads an elastic body: no breakage check and no
/// failure bookkeeping at all. `observe` is called after every increment
/// (before it is recorded); returning `false` ends the run with
/// [`Stop::Interrupted`] after recording that increment.
///
/// # Errors
/// As [`run`].
pub fn run_with<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    criterion: Option<&dyn FailureCriterion>,
    params: &LoadingParams,
    observe: &mut dyn FnMut(&IncrementInfo) -> bool,
) -> Result<LoadingReport<D>, LoadingError>
where
    Dim<D>: Space<D>,
{
    run_resumable(
        model,
        bc,
        state,
        criterion,
        params,
        None,
        &mut Hooks {
            observe,
            stop_now: &mut || false,
            checkpoint_every: 0,
            checkpoint_due: &mut || false,
            save: &mut |_| {},
        },
    )
}

/// As [`run_with`], resuming from `resume` when given (taken by a run of
/// the same model, parameters and initial state: `bc` and `state` as
/// freshly built, before any increment), with periodic checkpoints.
///
/// # Errors
/// As [`run`]; [`LoadingError::Invalid`] for a checkpoint that does not fit
/// the model, the initial bond state or the scheme;
/// [`LoadingError::NoFailure`] for [`Scheme::Events`] without a criterion;
/// for [`Scheme::Events`] also [`LoadingError::NotProportional`] and
/// [`LoadingError::Solve`] when the first solve fails.
pub fn run_resumable<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    criterion: Option<&dyn FailureCriterion>,
    params: &LoadingParams,
    resume: Option<Checkpoint<D>>,
    hooks: &mut Hooks<D>,
) -> Result<LoadingReport<D>, LoadingError>
where
    Dim<D>: Space<D>,
{
    params.validate()?;
    if let Some(f) = criterion {
        f.validate()?;
    }
    let mut per_increment;
    let mut relaxed;
    let mut solved;
    let mut events;
    let (step, report, start): (&mut dyn Step<D>, _, _) = match &params.scheme {
        SchemeParams::StepPerIncrement(adr) => {
            let (s, report, start) =
                relaxation::PerIncrement::new(model, bc, state, criterion, adr, resume)?;
            per_increment = s;
            (&mut per_increment, report, start)
        }
        SchemeParams::QuasiStatic(Equilibrium::Relaxation(adr)) => {
            let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
            let (eq, report, start, mid) =
                relaxation::AdrEquilibrium::new(model, bc, state, adr, resume)?;
            relaxed = QuasiStatic::new(model, grip, criterion, eq, mid);
            (&mut relaxed, report, start)
        }
        SchemeParams::QuasiStatic(Equilibrium::Static(statics)) => {
            let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
            let (eq, report, start) =
                linear::StaticEquilibrium::new(model, bc, state, statics, resume)?;
            solved = QuasiStatic::new(model, grip, criterion, eq, None);
            (&mut solved, report, start)
        }
        SchemeParams::Events(p) => {
            let criterion = criterion.ok_or(LoadingError::NoFailure)?;
            let (s, report, start) = events::Events::new(model, bc, state, criterion, p, resume)?;
            events = s;
            (&mut events, report, start)
        }
    };
    Ok(drive(model, bc, state, step, params, report, start, hooks))
}
