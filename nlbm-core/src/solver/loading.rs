//! Displacement-controlled loading to failure.
//!
//! The loaded set is every prescribed component with a nonzero
//! [`Prescribed::rate`](crate::bc::Prescribed): each increment advances
//! every prescribed value by its rate ([`Boundary::advance`]). Two schemes:
//!
//! - [`Scheme::StepPerIncrement`], the paper's "velocity per step": one ADR
//!   step per increment, relaxation and loading running together. The
//!   breakage check follows **every** force evaluation; the broken bonds
//!   leave the forces from the next evaluation on. The stepper is never
//!   restarted, so the relaxation velocity carries over.
//! - [`Scheme::QuasiStatic`]: after every increment, relax to equilibrium
//!   (the stepper restarted, ADR to [`AdrParams::tolerance`]); check the
//!   converged state; if any bond broke, relax again and check again, until
//!   a check breaks nothing; then the next increment. The check runs on
//!   converged states only: the transients of the relaxation (a boundary
//!   layer that jumped by one increment while its neighbours have not yet
//!   followed) are not physical and would break bonds at the grips.
//!
//! Convergence and divergence are measured by
//! `|F_free| / max(|b|, |reactions|, peak |reactions|)`, the peak taken over
//! the converged states of the run so far: once the specimen has broken
//! and the reactions fall to zero, the plain relative residual of
//! [`super::adr::solve`] would compare round-off with round-off.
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
//! [`Stop::Failed`] when, after bonds have broken, `R` falls below
//! [`LoadingParams::drop_fraction`] of its peak; [`Stop::Completed`] after
//! [`LoadingParams::increments`]; [`Stop::SolverFailed`] when a relaxation
//! does not converge within its step limit or diverges. The history up to
//! the stop is kept in every case, and every number in it is finite.

use super::adr::{Adr, AdrParams, AdrState};
use super::events::{EventParams, EventRow};
use super::SolveError;
use crate::bc::Boundary;
use crate::error::InvalidParameter;
use crate::failure::{break_bonds, break_overloaded, BrokenBond, Failure, FusedCheck};
use crate::force::Model;
use crate::space::{Dim, Space, Vector};
use crate::state::State;
use thiserror::Error;

/// How loading and relaxation interleave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// One ADR step per displacement increment (the paper's scheme).
    StepPerIncrement,
    /// Relax to equilibrium after every increment and after every breakage.
    QuasiStatic,
    /// Rate-free, event by event: a linear solve per break, the load scaled
    /// to the next bond's critical energy ([`super::events`]). Displacement
    /// loads only; [`LoadingParams::increments`] counts events.
    Events,
}

/// Parameters of a loading run.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadingParams {
    /// How loading and relaxation interleave.
    pub scheme: Scheme,
    /// Stop after this many increments [-].
    pub increments: usize,
    /// The relaxation: damping cap, density safety and divergence limit in
    /// both schemes; tolerance and step limit per relaxation in
    /// [`Scheme::QuasiStatic`].
    pub adr: AdrParams,
    /// Stop with [`Stop::Failed`] when, after bonds have broken, the reaction
    /// falls below this fraction of its peak [-]; `0` disables. In `[0, 1)`.
    pub drop_fraction: f64,
    /// Record a history row every this many increments (>= 1); the last
    /// increment is always recorded.
    pub record_every: usize,
    /// Increments after which to keep displacement and damage fields.
    pub snapshots: Vec<usize>,
    /// The linear solves and rules of [`Scheme::Events`] (unused by the
    /// relaxation schemes).
    pub events: EventParams,
}

impl Default for LoadingParams {
    fn default() -> Self {
        Self {
            scheme: Scheme::QuasiStatic,
            increments: 1000,
            adr: AdrParams {
                tolerance: 1e-6,
                max_steps: 100_000,
                ..AdrParams::default()
            },
            drop_fraction: 0.1,
            record_every: 1,
            snapshots: Vec::new(),
            events: EventParams::default(),
        }
    }
}

impl LoadingParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.adr.validate()?;
        if !(self.drop_fraction.is_finite() && (0.0..1.0).contains(&self.drop_fraction)) {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::LoadingDropFraction,
                value: self.drop_fraction,
                allowed: "must lie in [0, 1) (0 disables the post-peak stop)".into(),
            });
        }
        if self.record_every == 0 {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::LoadingRecordEvery,
                value: 0.0,
                allowed: "must be >= 1 [increments]".into(),
            });
        }
        Ok(())
    }
}

/// Why a loading run cannot start.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LoadingError {
    /// A parameter out of range.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// No prescribed component has a nonzero rate.
    #[error(
        "no prescribed displacement has a nonzero rate: give the loaded particles a rate \
         [m/increment] with Boundary::prescribe"
    )]
    NoLoading,
    /// The relaxation (or the first linear solve) could not be set up.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// [`Scheme::Events`] was given a load it cannot scale.
    #[error("the event-driven scheme needs a proportional displacement load: {0}")]
    NotProportional(String),
    /// [`Scheme::Events`] without a failure criterion.
    #[error(
        "the event-driven scheme breaks bonds event by event and needs a failure criterion \
         (a critical energy w0 or a fracture energy Gc); load an elastic body with a \
         relaxation scheme or solve it statically"
    )]
    NoFailure,
}

/// How a loading run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Every increment was applied.
    Completed,
    /// After bonds broke, the reaction fell below
    /// [`LoadingParams::drop_fraction`] of its peak.
    Failed {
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
    /// The observer of [`run_with`] asked to stop (an interrupted run); the
    /// last increment is recorded.
    Interrupted,
    /// [`Scheme::Events`]: no intact breakable bond is stretched (or loaded
    /// at all), so the load could grow without another break.
    NothingToBreak,
}

impl std::fmt::Display for Stop {
    /// One line for logs and result files, with the reactions in newtons.
    /// The specimen's words (`fractured`, `separated`) are kept apart from
    /// the run's (`solver failed`): a specimen breaking as intended is not
    /// a failed run.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Completed => write!(f, "completed"),
            Stop::Failed { peak, reaction } => write!(
                f,
                "fractured: the reaction fell to {reaction:.6e} N, below the stop fraction of its peak {peak:.6e} N"
            ),
            Stop::Separated => write!(f, "separated"),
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

/// The loaded set: `(particle, component, rate / r_ref)`.
pub(crate) struct Grip {
    entries: Vec<(usize, usize, f64)>,
    /// The largest `|rate|` [m/increment].
    pub r_ref: f64,
}

impl Grip {
    pub(crate) fn new<const D: usize>(bc: &Boundary<D>) -> Option<Self>
    where
        Dim<D>: Space<D>,
    {
        let r_ref = bc.reference_rate();
        if r_ref == 0.0 {
            return None;
        }
        let entries = bc
            .prescribed()
            .iter()
            .filter(|p| p.rate != 0.0)
            .map(|p| (p.particle, p.component, p.rate / r_ref))
            .collect();
        Some(Self { entries, r_ref })
    }

    fn reaction<const D: usize>(&self, model: &Model<D>, state: &State<D>) -> f64
    where
        Dim<D>: Space<D>,
    {
        self.reaction_of(model, &state.force)
    }

    /// `R` [N] of the internal force density `force` [N/m^3].
    pub(crate) fn reaction_of<const D: usize>(&self, model: &Model<D>, force: &[Vector<D>]) -> f64
    where
        Dim<D>: Space<D>,
    {
        let v = model.stiffness.cell_volume;
        self.entries
            .iter()
            .map(|&(p, c, w)| -force[p][c] * v * w)
            .sum()
    }
}

/// Whether every fragment (particles joined by intact bonds) can follow
/// its constraints by a rigid translation: for each displacement component,
/// all of its particles constrained in that component are driven at the
/// same rate. No fragment is then strained at equilibrium, so no load path
/// is left. (A set of constraints only a rotation could satisfy counts as a
/// load path: the test never claims a separation that is not one.)
pub(crate) fn separated<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    keys: &[Option<Vec<u64>>],
) -> bool
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let n = model.len();
    let mut seen = vec![false; n];
    let mut stack = Vec::new();
    for start in 0..n {
        if seen[start] || keys[start].is_none() {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut rate = vec![FREE; D];
        while let Some(i) = stack.pop() {
            if let Some(k) = &keys[i] {
                for d in 0..D {
                    if k[d] == FREE {
                        continue;
                    }
                    if rate[d] == FREE {
                        rate[d] = k[d];
                    } else if rate[d] != k[d] {
                        return false;
                    }
                }
            }
            let mut mask = state.bonds.intact()[i];
            while mask != 0 {
                let k = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let j = lat.partner(i, k);
                if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    true
}

/// Marks a free component in a constraint key (no finite rate has these
/// bits).
const FREE: u64 = u64::MAX;

/// Constraint key of every particle: per component the rate's bits, with
/// [`FREE`] for a free component (and 0 for a zero rate of either sign);
/// `None` for an unconstrained particle.
pub(crate) fn constraint_keys<const D: usize>(bc: &Boundary<D>, n: usize) -> Vec<Option<Vec<u64>>>
where
    Dim<D>: Space<D>,
{
    let mut keys: Vec<Option<Vec<u64>>> = vec![None; n];
    for p in bc.prescribed() {
        let k = keys[p.particle].get_or_insert_with(|| vec![FREE; D]);
        k[p.component] = if p.rate == 0.0 { 0 } else { p.rate.to_bits() };
    }
    keys
}

/// Residual against the run's force scale (module docs).
fn scaled_residual(info: &super::adr::StepInfo, peak_norm: f64) -> f64 {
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
    let p = super::adr::largest_force(&state.force);
    // measured after the evaluation, before the stepper's update
    super::adr::diverged(model, adr.steps(), p, &format!("the {what} is not finite"))
}

/// Keeps the bonds one check broke.
fn record<const D: usize>(
    model: &Model<D>,
    increment: usize,
    found: Vec<BrokenBond>,
    report: &mut LoadingReport<D>,
) where
    Dim<D>: Space<D>,
{
    for b in found {
        report.dissipated_energy += b.dissipated(model);
        report.breakages.push(Breakage { increment, bond: b });
    }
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
    check: Option<(&mut FusedCheck, &Failure)>,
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
    params: &LoadingParams,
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
        if rel <= params.adr.tolerance {
            *peak_norm = peak_norm.max(info.reaction_norm);
            return Ok(Some(rel));
        }
        adr.check_divergence(model, state, rel)?;
        if info.step == params.adr.max_steps {
            return Err(SolveError::NoConvergence {
                steps: params.adr.max_steps,
                residual: rel,
                tolerance: params.adr.tolerance,
            });
        }
        adr.advance(bc, state);
        if stop_now() {
            return Ok(None);
        }
    }
}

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
    failure: &Failure,
    params: &LoadingParams,
) -> Result<LoadingReport<D>, LoadingError>
where
    Dim<D>: Space<D>,
{
    run_with(model, bc, state, Some(failure), params, &mut |_| true)
}

/// As [`run`], with the failure criterion optional and an observer.
/// `failure = None` loads an elastic body: no breakage check and no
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
    failure: Option<&Failure>,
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
        failure,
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

/// Everything a loading run carries from one increment to the next, taken
/// at the end of an increment. With the model, boundary conditions and
/// initial state built anew from the same input, [`run_resumable`] given
/// this continues bit-identically to a run that was never stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint<const D: usize> {
    /// Increments done [-].
    pub increment: usize,
    /// Largest reaction norm of the converged states so far [N/m^3].
    pub peak_norm: f64,
    /// The report so far (its `stop` is [`Stop::Completed`]).
    pub report: LoadingReport<D>,
    /// The relaxation stepper.
    pub adr: AdrState<D>,
    /// Displacement [m].
    pub u: Vec<Vector<D>>,
    /// Relaxation velocity [m/step].
    pub v: Vec<Vector<D>>,
    /// Particle strains of the last evaluation [-].
    pub strain: Vec<crate::space::Tensor<D>>,
    /// Internal force density of the last evaluation [N/m^3].
    pub force: Vec<Vector<D>>,
    /// The bond log ([`crate::strain::BondState::broken_log`]), pre-cracks
    /// included, in breaking order.
    pub broken: Vec<(usize, usize)>,
    /// `Some(b)`: taken during the relaxation of increment `increment`
    /// (interrupted by [`Hooks::stop_now`]; the prescribed values already
    /// advanced for it, `b` bonds broken by the run before it started);
    /// resuming continues that relaxation. `None`: at the end of `increment`.
    pub in_progress: Option<usize>,
    /// [`Scheme::Events`]: the applied displacement and the unit solution
    /// the next event starts from (`None` for the relaxation schemes, whose
    /// [`Checkpoint::adr`] and [`Checkpoint::v`] carry their state).
    pub events: Option<EventCheckpoint<D>>,
}

/// What [`Scheme::Events`] carries from one event to the next.
#[derive(Debug, Clone, PartialEq)]
pub struct EventCheckpoint<const D: usize> {
    /// Applied displacement `delta` [m].
    pub displacement: f64,
    /// Free part of the unit-load solution (`u1` minus its prescribed
    /// values) [m per m of applied displacement].
    pub unit: Vec<Vector<D>>,
    /// Relative residual of its solve [-].
    pub residual: f64,
}

/// The checkpoint of the run as it stands (see [`Checkpoint`]).
fn checkpoint<const D: usize>(
    increment: usize,
    peak_norm: f64,
    report: &LoadingReport<D>,
    adr: &Adr<D>,
    state: &State<D>,
    in_progress: Option<usize>,
) -> Checkpoint<D>
where
    Dim<D>: Space<D>,
{
    Checkpoint {
        increment,
        peak_norm,
        report: report.clone(),
        adr: adr.save(),
        u: state.u.clone(),
        v: state.v.clone(),
        strain: state.strain.clone(),
        force: state.force.clone(),
        broken: state.bonds.broken_log().to_vec(),
        in_progress,
        events: None,
    }
}

/// What [`run_resumable`] calls besides loading.
pub struct Hooks<'a, const D: usize> {
    /// Called after every increment; `false` interrupts the run: the
    /// increment is recorded, a checkpoint is saved and the run ends with
    /// [`Stop::Interrupted`].
    pub observe: &'a mut dyn FnMut(&IncrementInfo) -> bool,
    /// Polled after every step of a quasi-static relaxation: `true`
    /// interrupts it where it stands; a checkpoint of the increment in
    /// progress is saved ([`Checkpoint::in_progress`]), no history row is
    /// recorded for it and the run ends with [`Stop::Interrupted`].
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

/// Checks that checkpoint `c` was taken by a run of this model from this
/// initial bond state.
///
/// # Errors
/// [`LoadingError::Invalid`] naming `checkpoint` when it does not fit.
pub(crate) fn check_fits<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    c: &Checkpoint<D>,
) -> Result<(), LoadingError>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let log = state.bonds.broken_log();
    let fits = c.u.len() == n
        && c.v.len() == n
        && c.strain.len() == n
        && c.force.len() == n
        && c.events.as_ref().is_none_or(|e| e.unit.len() == n)
        && c.broken.len() >= log.len()
        && c.broken[..log.len()] == *log
        && c.broken
            .iter()
            .all(|&(i, k)| i < n && k < 32 && model.lattice.bonds()[i] >> k & 1 == 1);
    if fits {
        Ok(())
    } else {
        Err(InvalidParameter {
            parameter: crate::invalid::Parameter::Checkpoint,
            value: c.increment as f64,
            allowed: "a checkpoint of this scene (same lattice, pre-cracks and parameters)".into(),
        }
        .into())
    }
}

/// As [`run_with`], resuming from `resume` when given (taken by a run of
/// the same model, parameters and initial state: `bc` and `state` as
/// freshly built, before any increment), with periodic checkpoints.
///
/// # Errors
/// As [`run`]; [`LoadingError::Invalid`] for a checkpoint that does not fit
/// the model or the initial bond state.
pub fn run_resumable<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    failure: Option<&Failure>,
    params: &LoadingParams,
    resume: Option<Checkpoint<D>>,
    hooks: &mut Hooks<D>,
) -> Result<LoadingReport<D>, LoadingError>
where
    Dim<D>: Space<D>,
{
    params.validate()?;
    if let Some(f) = failure {
        f.validate()?;
    }
    if params.scheme == Scheme::Events {
        let failure = failure.ok_or(LoadingError::NoFailure)?;
        return super::events::run(model, bc, state, failure, params, resume, hooks);
    }
    if resume.as_ref().is_some_and(|c| c.events.is_some()) {
        return Err(InvalidParameter {
            parameter: crate::invalid::Parameter::Checkpoint,
            value: f64::NAN,
            allowed: "a checkpoint of this relaxation scheme (this one was written by the \
                      event-driven scheme)"
                .into(),
        }
        .into());
    }
    let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
    let keys = constraint_keys(bc, model.len());
    let all_bonds = model.lattice.bond_count();
    // breakages before the increment a checkpoint interrupted mid-relaxation
    let mut mid = resume.as_ref().and_then(|c| c.in_progress);
    let (mut adr, mut report, mut peak_norm, start) = match resume {
        None => (
            Adr::new(model, state, &params.adr)?,
            LoadingReport::empty(),
            0.0f64,
            1,
        ),
        Some(c) => {
            check_fits(model, state, &c)?;
            let log = state.bonds.broken_log();
            // the prescribed values exactly as the run advanced them
            for _ in 0..c.increment {
                bc.advance(1.0);
            }
            for &(i, k) in &c.broken[log.len()..] {
                state.bonds.break_bond(&model.lattice, i, k);
            }
            state.u = c.u;
            state.v = c.v;
            state.strain = c.strain;
            state.force = c.force;
            (
                Adr::resume(model, &params.adr, c.adr)?,
                c.report,
                c.peak_norm,
                // an interrupted increment continues; otherwise the next
                if c.in_progress.is_some() {
                    c.increment
                } else {
                    c.increment + 1
                },
            )
        }
    };
    // `contains` on a long list at every increment would cost
    // O(increments x snapshots): look increments up in a sorted copy
    let mut fused = FusedCheck::new();
    let mut snapshot_at = params.snapshots.clone();
    snapshot_at.sort_unstable();
    snapshot_at.dedup();
    for inc in start..=params.increments {
        // a resumed interrupted increment: its values are already advanced
        // and its relaxation continues without a restart
        let continuing = mid.take();
        if continuing.is_none() {
            bc.advance(1.0);
        }
        let before = continuing.unwrap_or(report.breakages.len());
        let mut restart = continuing.is_none();
        let outcome = match params.scheme {
            // the breakage check runs inside the force evaluation
            Scheme::StepPerIncrement => one_step(
                model,
                bc,
                state,
                &mut adr,
                &mut peak_norm,
                &mut report.steps,
                failure.map(|f| (&mut fused, f)),
            )
            .map(|(rel, found)| {
                break_bonds(model, state, &found);
                record(model, inc, found, &mut report);
                Some(rel)
            }),
            Scheme::Events => unreachable!("dispatched to events::run above"),
            Scheme::QuasiStatic => loop {
                match relax(
                    model,
                    bc,
                    state,
                    &mut adr,
                    &mut peak_norm,
                    &mut report.steps,
                    params,
                    restart,
                    hooks.stop_now,
                ) {
                    Err(e) => break Err(e),
                    Ok(None) => break Ok(None),
                    Ok(Some(rel)) => {
                        let found = match failure {
                            Some(f) => break_overloaded(model, state, f),
                            None => Vec::new(),
                        };
                        if found.is_empty() {
                            break Ok(Some(rel));
                        }
                        record(model, inc, found, &mut report);
                        restart = true;
                    }
                }
            },
        };
        let residual = match outcome {
            Ok(Some(rel)) => rel,
            Ok(None) => {
                // interrupted mid-relaxation: keep the increment in progress
                (hooks.save)(&checkpoint(
                    inc,
                    peak_norm,
                    &report,
                    &adr,
                    state,
                    Some(before),
                ));
                report.stop = Stop::Interrupted;
                break;
            }
            Err(e) => {
                report.stop = Stop::SolverFailed(e);
                break;
            }
        };
        let broke_now = report.breakages.len() > before;
        let reaction = grip.reaction(model, state);
        if !reaction.is_finite() {
            report.stop = Stop::SolverFailed(overflowed(model, state, &adr, "reaction"));
            break;
        }
        report.increments = inc;
        report.peak_reaction = report.peak_reaction.max(reaction);
        // the first increment too: a specimen that starts without a load
        // path (every bond broken) must say so, not complete with R = 0
        let stop = if (broke_now || inc == 1) && separated(model, state, &keys) {
            Some(Stop::Separated)
        } else if params.drop_fraction > 0.0
            && !report.breakages.is_empty()
            && report.peak_reaction > 0.0
            && reaction < params.drop_fraction * report.peak_reaction
        {
            Some(Stop::Failed {
                peak: report.peak_reaction,
                reaction,
            })
        } else {
            None
        };
        let interrupted = stop.is_none()
            && !(hooks.observe)(&IncrementInfo {
                increment: inc,
                steps: report.steps,
                displacement: inc as f64 * grip.r_ref,
                reaction,
                broken_in_run: report.breakages.len(),
                residual,
            });
        let last = stop.is_some() || interrupted || inc == params.increments;
        if inc % params.record_every == 0 || last {
            let stored_energy = model.stored_energy(&state.bonds, &state.u, &state.strain);
            if !(stored_energy.is_finite() && report.dissipated_energy.is_finite()) {
                // the history keeps only finite numbers: end at the last
                // recorded increment
                report.increments = inc - 1;
                report.stop = Stop::SolverFailed(overflowed(model, state, &adr, "energy"));
                break;
            }
            report.history.push(HistoryRow {
                increment: inc,
                steps: report.steps,
                displacement: inc as f64 * grip.r_ref,
                reaction,
                broken: all_bonds - state.bonds.intact_count(),
                stored_energy,
                dissipated_energy: report.dissipated_energy,
                residual,
                event: None,
            });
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
        if params.scheme == Scheme::StepPerIncrement {
            adr.advance(bc, state);
        }
        let by_count = hooks.checkpoint_every > 0 && inc % hooks.checkpoint_every == 0;
        // the last increment ends the run: its results are written, no
        // checkpoint is due
        if interrupted || by_count || (inc < params.increments && (hooks.checkpoint_due)()) {
            report.increments = inc;
            (hooks.save)(&checkpoint(inc, peak_norm, &report, &adr, state, None));
        }
        if interrupted {
            report.stop = Stop::Interrupted;
            break;
        }
    }
    Ok(report)
}
