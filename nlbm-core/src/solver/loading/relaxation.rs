//! The relaxation schemes over adaptive dynamic relaxation, with the load
//! advanced by one rate per increment: [`Scheme::StepPerIncrement`] (one
//! step per increment, [`PerIncrement`]) and the quasi-static scheme's
//! [`Equilibrium::Relaxation`] (relaxed to equilibrium, [`AdrEquilibrium`]
//! inside [`super::quasi_static::QuasiStatic`]).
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
//!
//! [`Scheme::StepPerIncrement`]: super::Scheme::StepPerIncrement
//! [`Equilibrium::Relaxation`]: super::Equilibrium::Relaxation

use super::checkpoint::{Checkpoint, RelaxationCheckpoint, Resume};
use super::driver::{Advanced, Increment, Step};
use super::grip::Grip;
use super::params::LoadingError;
use super::quasi_static::{history_row, Equilibrate};
use super::report::{HistoryRow, LoadingReport, Stop};
use crate::bc::Boundary;
use crate::failure::{break_bonds, BrokenBond, FailureCriterion, FusedCheck};
use crate::force::Model;
use crate::solver::adr::{Adr, AdrParams};
use crate::solver::SolveError;
use crate::space::{Dim, Space};
use crate::state::State;

/// The ADR stepper of a loading run and the force scale of its residual.
pub(crate) struct AdrEquilibrium<'a, const D: usize> {
    params: &'a AdrParams,
    adr: Adr<D>,
    peak_norm: f64,
}

/// What a relaxation scheme starts from: the stepper, the report so far,
/// the first increment to run, and (for a checkpoint taken during an
/// increment) the breakages before that increment.
type Start<'a, const D: usize> = (
    AdrEquilibrium<'a, D>,
    LoadingReport<D>,
    usize,
    Option<usize>,
);

impl<'a, const D: usize> AdrEquilibrium<'a, D>
where
    Dim<D>: Space<D>,
{
    /// The stepper, fresh or resumed from `resume` (whose bonds, prescribed
    /// values and fields it restores into `bc` and `state`).
    ///
    /// # Errors
    /// [`LoadingError::Invalid`] for a checkpoint of another scheme or
    /// scene; [`LoadingError::Solve`] when the stepper cannot be set up.
    pub(crate) fn new(
        model: &Model<D>,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        params: &'a AdrParams,
        resume: Option<Checkpoint<D>>,
    ) -> Result<Start<'a, D>, LoadingError> {
        let Some(c) = resume else {
            let adr = Adr::new(model, state, params)?;
            let eq = Self {
                params,
                adr,
                peak_norm: 0.0,
            };
            return Ok((eq, LoadingReport::empty(), 1, None));
        };
        let (c, r) = c.relaxation(model, state)?;
        c.restore_loading(model, bc, state);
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
        let eq = Self {
            params,
            adr,
            peak_norm: r.peak_norm,
        };
        Ok((eq, c.report, start, r.in_progress))
    }

    fn save(&self, state: &State<D>, in_progress: Option<usize>) -> Resume<D> {
        Resume::Relaxation(RelaxationCheckpoint {
            peak_norm: self.peak_norm,
            adr: self.adr.save(),
            u: state.u.clone(),
            v: state.v.clone(),
            strain: state.strain.clone(),
            force: state.force.clone(),
            in_progress,
        })
    }
}

impl<const D: usize> Equilibrate<D> for AdrEquilibrium<'_, D>
where
    Dim<D>: Space<D>,
{
    fn equilibrate(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
        steps: &mut usize,
        fresh: bool,
        stop_now: &mut dyn FnMut() -> bool,
    ) -> Result<Option<f64>, SolveError> {
        relax(
            model,
            bc,
            state,
            &mut self.adr,
            &mut self.peak_norm,
            steps,
            self.params,
            fresh,
            stop_now,
        )
    }

    fn overflowed(&self, model: &Model<D>, state: &State<D>, what: &str) -> SolveError {
        overflowed(model, state, &self.adr, what)
    }

    fn save(&self, state: &State<D>, in_progress: Option<usize>) -> Resume<D> {
        AdrEquilibrium::save(self, state, in_progress)
    }
}

/// The paper's scheme, one ADR step per increment, as a [`Step`] of the
/// loading loop: the breakage check runs inside every force evaluation,
/// the broken bonds leave the forces from the next evaluation on, and the
/// stepper is never restarted, so the relaxation velocity carries over.
pub(crate) struct PerIncrement<'a, const D: usize> {
    model: &'a Model<D>,
    criterion: Option<&'a dyn FailureCriterion>,
    eq: AdrEquilibrium<'a, D>,
    grip: Grip,
    fused: FusedCheck,
    all_bonds: usize,
}

impl<'a, const D: usize> PerIncrement<'a, D>
where
    Dim<D>: Space<D>,
{
    /// The scheme, fresh or resumed (as [`AdrEquilibrium::new`]): the step,
    /// the report so far and the first increment to run.
    ///
    /// # Errors
    /// [`LoadingError::NoLoading`] without a nonzero rate; as
    /// [`AdrEquilibrium::new`].
    pub(crate) fn new(
        model: &'a Model<D>,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        criterion: Option<&'a dyn FailureCriterion>,
        params: &'a AdrParams,
        resume: Option<Checkpoint<D>>,
    ) -> Result<(Self, LoadingReport<D>, usize), LoadingError> {
        let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
        // a checkpoint of this scheme is never taken mid-increment
        let (eq, report, start, _) = AdrEquilibrium::new(model, bc, state, params, resume)?;
        let step = Self {
            model,
            criterion,
            eq,
            grip,
            fused: FusedCheck::new(),
            all_bonds: model.lattice.bond_count(),
        };
        Ok((step, report, start))
    }
}

impl<const D: usize> Step<D> for PerIncrement<'_, D>
where
    Dim<D>: Space<D>,
{
    fn advance(
        &mut self,
        inc: usize,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        report: &mut LoadingReport<D>,
        _stop_now: &mut dyn FnMut() -> bool,
    ) -> Advanced<D> {
        let model = self.model;
        bc.advance(1.0);
        let before = report.breakages.len();
        let eq = &mut self.eq;
        let outcome = one_step(
            model,
            bc,
            state,
            &mut eq.adr,
            &mut eq.peak_norm,
            &mut report.steps,
            self.criterion.map(|f| (&mut self.fused, f)),
        );
        let residual = match outcome {
            Ok((rel, found)) => {
                break_bonds(model, state, &found);
                report.record(model, inc, &found);
                rel
            }
            Err(e) => return Advanced::Stopped(Stop::SolverFailed(e)),
        };
        let reaction = self.grip.reaction(model, state);
        if !reaction.is_finite() {
            return Advanced::Stopped(Stop::SolverFailed(overflowed(
                model, state, &eq.adr, "reaction",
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
        history_row(self.model, &self.eq, self.all_bonds, inc, at, state, report)
    }

    fn after_increment(&mut self, bc: &Boundary<D>, state: &mut State<D>) {
        self.eq.adr.advance(bc, state);
    }

    fn checkpoint(
        &self,
        increment: usize,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Checkpoint<D> {
        Checkpoint::taken(increment, report, state, self.eq.save(state, None))
    }
}

/// Residual against the run's force scale (module docs).
fn scaled_residual(info: &crate::solver::adr::StepInfo, peak_norm: f64) -> f64 {
    scaled(
        info.free_norm,
        info.load_norm,
        info.reaction_norm,
        info.residual,
        peak_norm,
    )
}

/// `free / max(load, reaction, peak)` (module docs), `plain` when every
/// scale is zero, infinite when a norm overflowed. Norms [N/m^3].
pub(crate) fn scaled(free: f64, load: f64, reaction: f64, plain: f64, peak: f64) -> f64 {
    let scale = load.max(reaction).max(peak);
    if !(free.is_finite() && scale.is_finite()) {
        // the squared norms overflowed while every force is still finite:
        // the state has diverged (a finite ratio here would read as 0)
        return f64::INFINITY;
    }
    if scale > 0.0 {
        free / scale
    } else {
        plain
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
