//! The quasi-static scheme ([`Scheme::QuasiStatic`]) over any equilibrium
//! method ([`Equilibrate`]): after every increment, equilibrium; check the
//! equilibrium state; if any bond broke, equilibrium again and check
//! again, until a check breaks nothing; then the next increment. The check
//! runs on equilibrium states only: the transients of a relaxation (a
//! boundary layer that jumped by one increment while its neighbours have
//! not yet followed) are not physical and would break bonds at the grips.
//!
//! The methods: adaptive dynamic relaxation restarted from rest
//! ([`super::relaxation::AdrEquilibrium`]) and a linear static solve of the
//! current bonds ([`super::linear::StaticEquilibrium`]). Both follow the
//! same rule; they differ by what their tolerances leave.
//!
//! [`Scheme::QuasiStatic`]: super::Scheme::QuasiStatic

use super::checkpoint::{Checkpoint, Resume};
use super::driver::{Advanced, Increment, Step};
use super::grip::Grip;
use super::report::{HistoryRow, LoadingReport, Stop};
use crate::bc::Boundary;
use crate::failure::{break_overloaded, BrokenBond, FailureCriterion};
use crate::force::Model;
use crate::fragments::{Handling, Hold};
use crate::solver::SolveError;
use crate::space::{Dim, Space};
use crate::state::State;

/// An equilibrium method of the quasi-static scheme.
pub(crate) trait Equilibrate<const D: usize> {
    /// Brings `state` to equilibrium under `bc` with its current bonds and
    /// leaves the forces and strains of that equilibrium in it: `fresh`
    /// after a change of the load or the bonds (a relaxation restarts from
    /// rest), else continuing an interrupted equilibrium where it stood.
    /// Adds its work (relaxation steps, Krylov iterations) to `steps`.
    /// Returns the residual of the equilibrium [-], or `None` when
    /// `stop_now` interrupted it (the state is then where it resumes).
    ///
    /// # Errors
    /// [`SolveError`] when no equilibrium is found.
    fn equilibrate(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
        steps: &mut usize,
        fresh: bool,
        stop_now: &mut dyn FnMut() -> bool,
    ) -> Result<Option<f64>, SolveError>;

    /// Takes `broken` (already broken in the loop's state) into the method.
    ///
    /// # Errors
    /// [`SolveError`] when the method cannot follow the new bonds.
    fn broke(&mut self, _model: &Model<D>, _broken: &[BrokenBond]) -> Result<(), SolveError> {
        Ok(())
    }

    /// The error for a measured quantity `what` that is not finite.
    fn overflowed(&self, model: &Model<D>, state: &State<D>, what: &str) -> SolveError;

    /// What the method did with the piece `particles` that the constraints
    /// hold as `hold` ([`crate::fragments`]); a relaxation leaves it to
    /// the relaxation.
    fn handling(&self, _hold: Hold, _particles: &[usize]) -> Handling {
        Handling::Relaxed
    }

    /// After the last increment: what the method adds to the report.
    fn finish(&self, _report: &mut LoadingReport<D>) {}

    /// What a checkpoint keeps of the method, with the breakages before an
    /// increment that `stop_now` interrupted (`in_progress`).
    fn save(&self, state: &State<D>, in_progress: Option<usize>) -> Resume<D>;
}

/// The quasi-static scheme as a [`Step`] of the loading loop.
pub(crate) struct QuasiStatic<'a, const D: usize, E> {
    model: &'a Model<D>,
    criterion: Option<&'a dyn FailureCriterion>,
    eq: E,
    grip: Grip,
    /// Bonds the run had broken before the increment a checkpoint
    /// interrupted mid-equilibrium; taken by the first increment.
    mid: Option<usize>,
    all_bonds: usize,
}

impl<'a, const D: usize, E: Equilibrate<D>> QuasiStatic<'a, D, E>
where
    Dim<D>: Space<D>,
{
    /// The scheme over `eq`, which a fresh or resumed run set up; `mid` is
    /// the breakages before an interrupted increment it resumes.
    pub(crate) fn new(
        model: &'a Model<D>,
        grip: Grip,
        criterion: Option<&'a dyn FailureCriterion>,
        eq: E,
        mid: Option<usize>,
    ) -> Self {
        Self {
            model,
            criterion,
            eq,
            grip,
            mid,
            all_bonds: model.lattice.bond_count(),
        }
    }
}

impl<const D: usize, E: Equilibrate<D>> Step<D> for QuasiStatic<'_, D, E>
where
    Dim<D>: Space<D>,
{
    fn advance(
        &mut self,
        inc: usize,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        report: &mut LoadingReport<D>,
        stop_now: &mut dyn FnMut() -> bool,
    ) -> Advanced<D> {
        let model = self.model;
        // a resumed interrupted increment: its values are already advanced
        // and its equilibrium continues where it stood
        let continuing = self.mid.take();
        if continuing.is_none() {
            bc.advance(1.0);
        }
        let before = continuing.unwrap_or(report.breakages.len());
        let mut fresh = continuing.is_none();
        let outcome = loop {
            match self
                .eq
                .equilibrate(model, bc, state, &mut report.steps, fresh, stop_now)
            {
                Err(e) => break Err(e),
                Ok(None) => break Ok(None),
                Ok(Some(rel)) => {
                    let found = match self.criterion {
                        Some(f) => break_overloaded(model, state, f),
                        None => Vec::new(),
                    };
                    if found.is_empty() {
                        break Ok(Some(rel));
                    }
                    report.record(model, inc, &found);
                    if let Err(e) = self.eq.broke(model, &found) {
                        break Err(e);
                    }
                    fresh = true;
                }
            }
        };
        let residual = match outcome {
            Ok(Some(rel)) => rel,
            // interrupted mid-equilibrium: keep the increment in progress
            Ok(None) => {
                let scheme = self.eq.save(state, Some(before));
                return Advanced::Interrupted(Box::new(Checkpoint::taken(
                    inc, report, state, scheme,
                )));
            }
            Err(e) => return Advanced::Stopped(Stop::SolverFailed(e)),
        };
        let reaction = self.grip.reaction(model, state);
        if !reaction.is_finite() {
            return Advanced::Stopped(Stop::SolverFailed(
                self.eq.overflowed(model, state, "reaction"),
            ));
        }
        Advanced::Done(Increment {
            displacement: inc as f64 * self.grip.r_ref,
            reaction,
            residual,
            broke: report.breakages.len() > before,
        })
    }

    fn row(
        &self,
        inc: usize,
        at: &Increment,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Result<HistoryRow, Stop> {
        history_row(self.model, &self.eq, self.all_bonds, inc, at, state, report)
    }

    fn checkpoint(
        &self,
        increment: usize,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Checkpoint<D> {
        Checkpoint::taken(increment, report, state, self.eq.save(state, None))
    }

    fn handling(&self, hold: Hold, particles: &[usize]) -> Handling {
        self.eq.handling(hold, particles)
    }

    fn finish(
        &mut self,
        _bc: &mut Boundary<D>,
        _state: &mut State<D>,
        report: &mut LoadingReport<D>,
    ) {
        self.eq.finish(report);
    }
}

/// The history row of a relaxed or solved state (or, in the paper's
/// scheme, of the state after the increment's step): its stored energy with the strains of the
/// last force evaluation. `Err` when an energy overflowed.
pub(crate) fn history_row<const D: usize>(
    model: &Model<D>,
    eq: &dyn Equilibrate<D>,
    all_bonds: usize,
    inc: usize,
    at: &Increment,
    state: &State<D>,
    report: &LoadingReport<D>,
) -> Result<HistoryRow, Stop>
where
    Dim<D>: Space<D>,
{
    let stored_energy = model.stored_energy(&state.bonds, &state.u, &state.strain);
    if !(stored_energy.is_finite() && report.dissipated_energy.is_finite()) {
        return Err(Stop::SolverFailed(eq.overflowed(model, state, "energy")));
    }
    Ok(HistoryRow {
        increment: inc,
        steps: report.steps,
        displacement: at.displacement,
        reaction: at.reaction,
        broken: all_bonds - state.bonds.intact_count(),
        stored_energy,
        dissipated_energy: report.dissipated_energy,
        residual: at.residual,
        event: None,
    })
}
