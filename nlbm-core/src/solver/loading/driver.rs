//! The one loading loop: every scheme is a [`Step`] inside it, and the
//! loop owns what they share (the stop rules, the history, snapshots,
//! checkpoints and the hooks), once.
//!
//! Per increment (an event in the event-driven scheme):
//!
//! 1. the step advances the load, finds the equilibrium and breaks the
//!    bonds its criterion finds ([`Step::advance`]);
//! 2. the stop rules, in this order: [`Stop::Separated`] when bonds broke
//!    in this increment, or in the first increment whatever broke (a
//!    specimen that starts without a load path says so); then
//!    [`Stop::Fractured`] when, after bonds have broken, the reaction falls
//!    below [`LoadingParams::drop_fraction`] of its peak;
//! 3. the observer sees the increment (the last one too: a front end
//!    reports every increment); unless the run stops there, its answer
//!    and the stop hook are read: either asks to stop, and the run is
//!    interrupted after recording it;
//! 4. the history row (every [`LoadingParams::record_every`] increments and
//!    at the last) and the snapshots;
//! 5. the step prepares the next increment ([`Step::after_increment`]);
//! 6. a checkpoint, by count, by the schedule hook, or on interruption.

use super::checkpoint::Checkpoint;
use super::grip::{fragment_report, separated};
use super::params::LoadingParams;
use super::report::{HistoryRow, IncrementInfo, LoadingReport, Snapshot, Stop};
use crate::bc::Boundary;
use crate::force::Model;
use crate::fragments::{Handling, Hold};
use crate::space::{Dim, Space};
use crate::state::State;

/// What one increment of a step gave.
#[derive(Debug)]
pub(crate) enum Advanced<const D: usize> {
    /// The increment's equilibrium, its breaks done.
    Done(Increment),
    /// The stop hook interrupted the increment's equilibrium where it
    /// stood: the checkpoint of the increment in progress.
    Interrupted(Box<Checkpoint<D>>),
    /// The run ends before this increment is recorded.
    Stopped(Stop),
}

/// The measures of an increment the loop reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Increment {
    /// Applied displacement `delta` [m].
    pub displacement: f64,
    /// Reaction `R` [N].
    pub reaction: f64,
    /// Residual of the recorded state [-].
    pub residual: f64,
    /// Whether the increment broke bonds.
    pub broke: bool,
}

/// One scheme: how an increment is loaded, equilibrated and broken.
pub(crate) trait Step<const D: usize> {
    /// Loads, equilibrates and breaks increment `increment`, pushing its
    /// breakages (and steps) to `report`; `stop_now` may interrupt a long
    /// equilibrium.
    fn advance(
        &mut self,
        increment: usize,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        report: &mut LoadingReport<D>,
        stop_now: &mut dyn FnMut() -> bool,
    ) -> Advanced<D>;

    /// The history row of the state `advance` left. `Err` ends the run
    /// at the last recorded increment (a quantity that is not finite).
    fn row(
        &self,
        increment: usize,
        at: &Increment,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Result<HistoryRow, Stop>;

    /// After the increment is recorded: prepare the next one.
    fn after_increment(&mut self, _bc: &Boundary<D>, _state: &mut State<D>) {}

    /// The checkpoint at the end of increment `increment`.
    fn checkpoint(
        &self,
        increment: usize,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Checkpoint<D>;

    /// What the scheme did with the piece `particles` of the lattice that
    /// the constraints hold as `hold` ([`crate::fragments`]); the
    /// relaxation schemes leave it to the relaxation.
    fn handling(&self, _hold: Hold, _particles: &[usize]) -> Handling {
        Handling::Relaxed
    }

    /// After the last increment, whatever ended the run: leave `bc` and
    /// `state` at the run's final values; add the step's timings.
    fn finish(
        &mut self,
        _bc: &mut Boundary<D>,
        _state: &mut State<D>,
        _report: &mut LoadingReport<D>,
    ) {
    }
}

/// What [`run_resumable`] calls besides loading.
pub struct Hooks<'a, const D: usize> {
    /// Called after every increment, the last one included; `false`
    /// interrupts the run: the increment is recorded, a checkpoint is
    /// saved and the run ends with [`Stop::Interrupted`] (unless the
    /// increment ended the run anyway: then the answer is not read).
    pub observe: &'a mut dyn FnMut(&IncrementInfo) -> bool,
    /// Polled after every increment, as `observe`, and after every step of
    /// a quasi-static relaxation: there `true` interrupts it where it
    /// stands; a checkpoint of the increment in progress is saved
    /// ([`RelaxationCheckpoint::in_progress`]), no history row is recorded
    /// for it and the run ends with [`Stop::Interrupted`].
    pub stop_now: &'a mut dyn FnMut() -> bool,
    /// Save a checkpoint every this many increments (0: only on interrupt).
    pub checkpoint_every: usize,
    /// Asked after every increment not checkpointed by count (and not the
    /// run's last): `true` saves a checkpoint now (e.g. a wall-time
    /// schedule; it does not change the run's results).
    pub checkpoint_due: &'a mut dyn FnMut() -> bool,
    /// Receives each checkpoint.
    pub save: &'a mut dyn FnMut(&Checkpoint<D>),
}

/// Runs `step` from increment `start` to [`LoadingParams::increments`]
/// (module docs); `report` is the run so far (empty, or a checkpoint's).
#[allow(clippy::too_many_arguments)]
pub(crate) fn drive<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    step: &mut dyn Step<D>,
    params: &LoadingParams,
    mut report: LoadingReport<D>,
    start: usize,
    hooks: &mut Hooks<D>,
) -> LoadingReport<D>
where
    Dim<D>: Space<D>,
{
    let keys = super::grip::constraint_keys(bc, model.len());
    // `contains` on a long list at every increment would cost
    // O(increments x snapshots): look increments up in a sorted copy
    let mut snapshot_at = params.snapshots.clone();
    snapshot_at.sort_unstable();
    snapshot_at.dedup();
    for inc in start..=params.increments {
        let at = match step.advance(inc, bc, state, &mut report, hooks.stop_now) {
            Advanced::Done(at) => at,
            Advanced::Interrupted(c) => {
                (hooks.save)(&c);
                report.stop = Stop::Interrupted;
                break;
            }
            Advanced::Stopped(s) => {
                report.stop = s;
                break;
            }
        };
        report.increments = inc;
        report.peak_reaction = report.peak_reaction.max(at.reaction);
        let stop = if (at.broke || inc == 1) && separated(model, state, &keys) {
            Some(Stop::Separated)
        } else if params.drop_fraction > 0.0
            && !report.breakages.is_empty()
            && report.peak_reaction > 0.0
            && at.reaction < params.drop_fraction * report.peak_reaction
        {
            Some(Stop::Fractured {
                peak: report.peak_reaction,
                reaction: at.reaction,
            })
        } else {
            None
        };
        let go_on = (hooks.observe)(&IncrementInfo {
            increment: inc,
            steps: report.steps,
            displacement: at.displacement,
            reaction: at.reaction,
            broken_in_run: report.breakages.len(),
            residual: at.residual,
        });
        let interrupted = stop.is_none() && (!go_on || (hooks.stop_now)());
        let last = stop.is_some() || interrupted || inc == params.increments;
        if inc % params.record_every == 0 || last {
            match step.row(inc, &at, state, &report) {
                Ok(row) => report.history.push(row),
                Err(s) => {
                    // the history keeps only finite numbers
                    report.increments = inc - 1;
                    report.stop = s;
                    break;
                }
            }
        }
        if snapshot_at.binary_search(&inc).is_ok() {
            report.snapshots.push(Snapshot {
                increment: inc,
                displacement: state.u.clone(),
                damage: (0..model.len()).map(|i| state.damage(model, i)).collect(),
            });
        }
        if let Some(s) = stop {
            report.stop = s;
            break;
        }
        step.after_increment(bc, state);
        let by_count = hooks.checkpoint_every > 0 && inc % hooks.checkpoint_every == 0;
        // the last increment ends the run: its results are written, no
        // checkpoint is due
        if interrupted || by_count || (inc < params.increments && (hooks.checkpoint_due)()) {
            (hooks.save)(&step.checkpoint(inc, state, &report));
        }
        if interrupted {
            report.stop = Stop::Interrupted;
            break;
        }
    }
    report.fragments = fragment_report(model, bc, state, &report.breakages, |h, p| {
        step.handling(h, p)
    });
    step.finish(bc, state, &mut report);
    report
}
