//! The relaxation schemes: adaptive dynamic relaxation, with the load
//! advanced by one rate per increment ([`Scheme::StepPerIncrement`]: one
//! step per increment; [`Scheme::QuasiStatic`]: relaxed to equilibrium and
//! relaxed again after every breakage, until a check breaks nothing).
//!
//! Convergence and divergence are measured by
//! `|F_free| / max(|b|, |reactions|, peak |reactions|)`, the peak taken over
//! the converged states of the run so far: once the specimen has broken
//! and the reactions fall to zero, the plain relative residual of
//! [`crate::solver::adr::solve`] would compare round-off with round-off.
//!
//! A piece the cracks cut off needs nothing here: no bond joins it to the
//! rest, so no force of the rest reaches it, and the damping acts on every
//! velocity, a rigid one too. [`LoadingReport::fragments`] lists such
//! pieces ([`crate::fragments::Handling::Relaxed`]).

use super::checkpoint::{Checkpoint, RelaxationCheckpoint, Resume};
use super::driver::{Advanced, Increment, Step};
use super::grip::Grip;
use super::params::LoadingError;
use super::report::{HistoryRow, LoadingReport, Stop};
use crate::bc::Boundary;
use crate::failure::{break_bonds, break_overloaded, BrokenBond, FailureCriterion, FusedCheck};
use crate::force::Model;
use crate::solver::adr::{Adr, AdrParams};
use crate::solver::SolveError;
use crate::space::{Dim, Space};
use crate::state::State;

/// A relaxation scheme as a [`Step`] of the loading loop.
pub(crate) struct Relaxation<'a, const D: usize> {
    model: &'a Model<D>,
    criterion: Option<&'a dyn FailureCriterion>,
    /// Relax to equilibrium after every increment (quasi-static), or take
    /// one step per increment (the paper's).
    to_equilibrium: bool,
    params: &'a AdrParams,
    adr: Adr<D>,
    grip: Grip,
    peak_norm: f64,
    fused: FusedCheck,
    /// Bonds the run had broken before the increment a checkpoint
    /// interrupted mid-relaxation; taken by the first increment.
    mid: Option<usize>,
    all_bonds: usize,
}

impl<'a, const D: usize> Relaxation<'a, D>
where
    Dim<D>: Space<D>,
{
    /// The scheme (relaxed to equilibrium after every increment, or one
    /// step per increment), fresh or resumed from `resume` (whose bonds, prescribed
    /// values and fields it restores into `bc` and `state`): the step, the
    /// report so far and the first increment to run.
    ///
    /// # Errors
    /// [`LoadingError::NoLoading`] without a nonzero rate;
    /// [`LoadingError::Invalid`] for a checkpoint of another scheme or
    /// scene; [`LoadingError::Solve`] when the stepper cannot be set up.
    pub(crate) fn new(
        model: &'a Model<D>,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        criterion: Option<&'a dyn FailureCriterion>,
        to_equilibrium: bool,
        params: &'a AdrParams,
        resume: Option<Checkpoint<D>>,
    ) -> Result<(Self, LoadingReport<D>, usize), LoadingError> {
        let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
        let step = |adr, peak_norm, mid| Self {
            model,
            criterion,
            to_equilibrium,
            params,
            adr,
            grip,
            peak_norm,
            fused: FusedCheck::new(),
            mid,
            all_bonds: model.lattice.bond_count(),
        };
        let Some(c) = resume else {
            let adr = Adr::new(model, state, params)?;
            return Ok((step(adr, 0.0, None), LoadingReport::empty(), 1));
        };
        let (c, r) = c.relaxation(model, state)?;
        // the prescribed values exactly as the run advanced them
        for _ in 0..c.increment {
            bc.advance(1.0);
        }
        c.restore_bonds(model, state);
        state.u = r.u;
        state.v = r.v;
        state.strain = r.strain;
        state.force = r.force;
        let adr = Adr::resume(model, params, r.adr)?;
        // an interrupted increment continues; otherwise the next
        let start = if r.in_progress.is_some() {
            c.increment
        } else {
            c.increment + 1
        };
        Ok((step(adr, r.peak_norm, r.in_progress), c.report, start))
    }

    fn save(
        &self,
        increment: usize,
        state: &State<D>,
        report: &LoadingReport<D>,
        in_progress: Option<usize>,
    ) -> Checkpoint<D> {
        Checkpoint {
            increment,
            report: report.clone(),
            broken: state.bonds.broken_log().to_vec(),
            scheme: Resume::Relaxation(RelaxationCheckpoint {
                peak_norm: self.peak_norm,
                adr: self.adr.save(),
                u: state.u.clone(),
                v: state.v.clone(),
                strain: state.strain.clone(),
                force: state.force.clone(),
                in_progress,
            }),
        }
    }
}

impl<const D: usize> Step<D> for Relaxation<'_, D>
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
        // and its relaxation continues without a restart
        let continuing = self.mid.take();
        if continuing.is_none() {
            bc.advance(1.0);
        }
        let before = continuing.unwrap_or(report.breakages.len());
        let outcome = if self.to_equilibrium {
            let mut restart = continuing.is_none();
            loop {
                match relax(
                    model,
                    bc,
                    state,
                    &mut self.adr,
                    &mut self.peak_norm,
                    &mut report.steps,
                    self.params,
                    restart,
                    stop_now,
                ) {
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
                        restart = true;
                    }
                }
            }
        } else {
            // the breakage check runs inside the force evaluation
            one_step(
                model,
                bc,
                state,
                &mut self.adr,
                &mut self.peak_norm,
                &mut report.steps,
                self.criterion.map(|f| (&mut self.fused, f)),
            )
            .map(|(rel, found)| {
                break_bonds(model, state, &found);
                report.record(model, inc, &found);
                Some(rel)
            })
        };
        let residual = match outcome {
            Ok(Some(rel)) => rel,
            // interrupted mid-relaxation: keep the increment in progress
            Ok(None) => {
                return Advanced::Interrupted(Box::new(self.save(inc, state, report, Some(before))))
            }
            Err(e) => return Advanced::Stopped(Stop::SolverFailed(e)),
        };
        let reaction = self.grip.reaction(model, state);
        if !reaction.is_finite() {
            return Advanced::Stopped(Stop::SolverFailed(overflowed(
                model, state, &self.adr, "reaction",
            )));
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
        let model = self.model;
        let stored_energy = model.stored_energy(&state.bonds, &state.u, &state.strain);
        if !(stored_energy.is_finite() && report.dissipated_energy.is_finite()) {
            return Err(Stop::SolverFailed(overflowed(
                model, state, &self.adr, "energy",
            )));
        }
        Ok(HistoryRow {
            increment: inc,
            steps: report.steps,
            displacement: at.displacement,
            reaction: at.reaction,
            broken: self.all_bonds - state.bonds.intact_count(),
            stored_energy,
            dissipated_energy: report.dissipated_energy,
            residual: at.residual,
            event: None,
        })
    }

    fn after_increment(&mut self, bc: &Boundary<D>, state: &mut State<D>) {
        if !self.to_equilibrium {
            self.adr.advance(bc, state);
        }
    }

    fn checkpoint(
        &self,
        increment: usize,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Checkpoint<D> {
        self.save(increment, state, report, None)
    }
}

/// Residual against the run's force scale (module docs).
fn scaled_residual(info: &crate::solver::adr::StepInfo, peak_norm: f64) -> f64 {
    let scale = info.load_norm.max(info.reaction_norm).max(peak_norm);
    if !(info.free_norm.is_finite() && scale.is_finite()) {
        // the squared norms overflowed while every force is still finite:
        // the state has diverged (a finite ratio here would read as 0)
        return f64::INFINITY;
    }
    if scale > 0.0 {
        info.free_norm / scale
    } else {
        info.residual
    }
}

/// [`SolveError::Diverged`] for a measured quantity (`what`) that overflowed,
/// at the particle with the largest force.
fn overflowed<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    adr: &Adr<D>,
    what: &str,
) -> SolveError
where
    Dim<D>: Space<D>,
{
    let p = crate::solver::adr::largest_force(&state.force);
    // measured after the evaluation, before the stepper's update
    crate::solver::adr::diverged(model, adr.steps(), p, &format!("the {what} is not finite"))
}

/// One evaluation of the step-per-increment scheme (the update follows
/// after the increment is recorded).
/// With `check`, the breakage check is fused into the evaluation and the
/// bonds it finds are returned (not yet broken).
fn one_step<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    adr: &mut Adr<D>,
    peak_norm: &mut f64,
    steps: &mut usize,
    check: Option<(&mut FusedCheck, &dyn FailureCriterion)>,
) -> Result<(f64, Vec<BrokenBond>), SolveError>
where
    Dim<D>: Space<D>,
{
    let (info, found) = match check {
        Some((fused, f)) => adr.evaluate_checked(model, bc, state, fused, f)?,
        None => (adr.evaluate(model, bc, state)?, Vec::new()),
    };
    *steps += 1;
    let rel = scaled_residual(&info, *peak_norm);
    adr.check_divergence(model, state, rel)?;
    *peak_norm = peak_norm.max(info.reaction_norm);
    Ok((rel, found))
}

/// Relaxes to the tolerance, from rest when `restart` (else continuing the
/// stepper where it stands: a resumed interrupted relaxation); the state is
/// left at the converged evaluation (forces and strains of its
/// displacement). `Ok(None)` when `stop_now` asked to stop: polled after
/// every update, so the stepper and state are where the next step starts.
#[allow(clippy::too_many_arguments)]
fn relax<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    adr: &mut Adr<D>,
    peak_norm: &mut f64,
    steps: &mut usize,
    params: &AdrParams,
    restart: bool,
    stop_now: &mut dyn FnMut() -> bool,
) -> Result<Option<f64>, SolveError>
where
    Dim<D>: Space<D>,
{
    if restart {
        adr.restart();
    }
    loop {
        let info = adr.evaluate(model, bc, state)?;
        *steps += 1;
        let rel = scaled_residual(&info, *peak_norm);
        if rel <= params.tolerance {
            *peak_norm = peak_norm.max(info.reaction_norm);
            return Ok(Some(rel));
        }
        adr.check_divergence(model, state, rel)?;
        if info.step == params.max_steps {
            return Err(SolveError::NoConvergence {
                steps: params.max_steps,
                residual: rel,
                tolerance: params.tolerance,
            });
        }
        adr.advance(bc, state);
        if stop_now() {
            return Ok(None);
        }
    }
}
