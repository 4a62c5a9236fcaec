//! Adaptive dynamic relaxation (Kilic & Madenci 2010; model notes "Solver").
//!
//! With unit fictitious time step:
//!
//! ```text
//! lambda_i   = s/4 * max_r sum |K_(i r), .|          fictitious density (row sums)
//! v^(1/2)    = F^0 / (2 lambda)
//! v^(n+1/2)  = ((2 - c_n) v^(n-1/2) + 2 F^n / lambda) / (2 + c_n)
//! u^(n+1)    = u^n + v^(n+1/2)
//! c_n        = 2 sqrt( (u.K1 u) / (u.u) ),  K1_ii = -(F^n_i - F^(n-1)_i) / (lambda_i v^(n-1/2)_i)
//! ```
//!
//! `F = f_int + b` on free components; constrained components hold their
//! prescribed value and zero velocity. `c = 0` when the Rayleigh quotient is
//! negative and `c` is capped at [`AdrParams::damping_cap`]. `c` is one
//! global scalar, summed in a fixed block order so that the iteration is
//! bit-identical for any thread count. The run stops when the relative
//! residual `|F_free| / max(|b|, |reactions|)` falls to the tolerance.
//!
//! [`Adr`] is the iteration as a stepper ([`Adr::evaluate`] computes `F^n`,
//! [`Adr::advance`] makes the update, [`Adr::step`] does both the way
//! [`solve`] does), for drivers that change prescribed values or break bonds
//! between steps; [`solve`] is a loop over it. What the stepper does when
//! bonds break (new fictitious density for the affected particles, which
//! are left out of the next damping estimate) is documented on [`Adr`].

use super::stiffness::{local_row_abs_sum, row_abs_sums, Probe};
use super::SolveError;
use crate::bc::Boundary;
use crate::failure::{BrokenBond, FailureCriterion, FusedCheck};
use crate::force::Model;
use crate::invalid::{InvalidParameter, Parameter};
use crate::reduce::{residual, REDUCTION_BLOCK};
use crate::space::{Dim, Space, Vector};
use crate::state::State;
use rayon::prelude::*;

/// Parameters of a relaxation.
#[derive(Debug, Clone, PartialEq)]
pub struct AdrParams {
    /// Stop when the relative residual is at or below this [-].
    pub tolerance: f64,
    /// Give up after this many steps.
    pub max_steps: usize,
    /// Upper bound on the damping coefficient `c` (below 2).
    pub damping_cap: f64,
    /// Safety factor `s >= 1` on the fictitious density.
    pub density_safety: f64,
    /// Record the residual every this many steps in the history (>= 1).
    pub history_every: usize,
    /// A relative residual above this, or (in [`solve`]) a free residual this
    /// many times its running minimum, means divergence.
    pub divergence_limit: f64,
}

impl Default for AdrParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            max_steps: 200_000,
            damping_cap: 1.9,
            density_safety: 1.0,
            history_every: 1,
            divergence_limit: 1e8,
        }
    }
}

impl AdrParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        InvalidParameter::positive(Parameter::AdrTolerance, self.tolerance, "-")?;
        InvalidParameter::positive(Parameter::AdrDivergenceLimit, self.divergence_limit, "-")?;
        if !(self.damping_cap.is_finite() && self.damping_cap > 0.0 && self.damping_cap < 2.0) {
            return Err(InvalidParameter {
                parameter: Parameter::AdrDampingCap,
                value: self.damping_cap,
                allowed: "must lie in (0, 2): c >= 2 overdamps the central difference".into(),
            });
        }
        if !(self.density_safety.is_finite() && self.density_safety >= 1.0) {
            return Err(InvalidParameter {
                parameter: Parameter::AdrDensitySafety,
                value: self.density_safety,
                allowed: "must be >= 1 (below 1 the explicit scheme may be unstable)".into(),
            });
        }
        if self.history_every == 0 {
            return Err(InvalidParameter {
                parameter: Parameter::AdrHistoryEvery,
                value: 0.0,
                allowed: "must be >= 1 [steps]".into(),
            });
        }
        Ok(())
    }
}

/// What a relaxation did.
#[derive(Debug, Clone, PartialEq)]
pub struct AdrInfo {
    /// Steps taken (force evaluations after the first).
    pub iterations: usize,
    /// Final relative residual [-].
    pub residual: f64,
    /// Relative residual every [`AdrParams::history_every`] steps, from step 0.
    pub history: Vec<f64>,
    /// Damping coefficient of the last step [-].
    pub damping: f64,
    /// Stopped by the caller ([`solve_until`]) before convergence; the
    /// state is the last iterate.
    pub interrupted: bool,
}

/// The damping coefficient from the Rayleigh quotient `num / den` of the
/// local diagonal stiffness: `2 sqrt(num / den)`, zero when the quotient is
/// not positive (or the displacement is zero), capped at `cap`.
pub fn damping_coefficient(num: f64, den: f64, cap: f64) -> f64 {
    if den > 0.0 && num > 0.0 {
        let c = 2.0 * (num / den).sqrt();
        if c.is_finite() {
            c.min(cap)
        } else {
            cap
        }
    } else {
        0.0
    }
}

/// Fictitious density per particle for ADR [N/m^4 step^2], from the
/// stiffness row sums of the current bond state.
pub fn fictitious_density<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    safety: f64,
) -> Vec<f64>
where
    Dim<D>: Space<D>,
{
    row_abs_sums(model, &state.bonds)
        .into_iter()
        .map(|r| density_from_row(r, safety))
        .collect()
}

/// What one evaluation (and possibly one update) of the stepper did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Index of this force evaluation since the last (re)start of the
    /// stepper; 0 is the first [-].
    pub step: usize,
    /// Relative residual of the evaluated displacement, as [`solve`]
    /// measures it [-].
    pub residual: f64,
    /// `|f_int + b|` over free components [N/m^3].
    pub free_norm: f64,
    /// `|b|` over all components [N/m^3].
    pub load_norm: f64,
    /// `|f_int|` over constrained components (the reactions) [N/m^3].
    pub reaction_norm: f64,
    /// Damping coefficient `c` of the update that followed the evaluation,
    /// 0 when there was none [-].
    pub damping: f64,
    /// Whether the displacement was updated after the evaluation (false
    /// when [`Adr::step`] found it converged).
    pub updated: bool,
}

/// What [`Adr`] carries from one step to the next ([`Adr::save`],
/// [`Adr::resume`]); fields as in the module docs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AdrState<const D: usize> {
    /// Fictitious density per particle [N/m^4 step^2].
    pub lambda: Vec<f64>,
    /// `F^(n-1)` of the damping estimate [N/m^3].
    pub f_old: Vec<Vector<D>>,
    /// Evaluations since the last (re)start [-].
    pub step: usize,
    /// Residual reference of the current relaxation.
    pub reference: f64,
    /// Damping coefficient of the last update [-].
    pub damping: f64,
    /// Entries of the bond log already taken in [-].
    pub log_seen: usize,
    /// Particles left out of the next damping estimate.
    pub affected: Vec<usize>,
    /// Whether an evaluation awaits its update.
    pub pending: bool,
}

/// The adaptive dynamic relaxation as a stepper: one force evaluation and
/// one velocity/displacement update at a time, so that loading drivers can
/// interleave boundary increments and bond breakage with the relaxation.
/// [`solve`] is a loop over it.
///
/// # Changes between steps
///
/// - **Prescribed values** are imposed at every evaluation, so
///   [`Boundary::advance`] between steps takes effect at the next one. A
///   moving boundary is not treated as a disturbance: its motion enters
///   `F^n - F^(n-1)` exactly like the motion of neighbouring free particles
///   does, which the local stiffness estimate already lumps in.
/// - **Broken bonds** (found through [`BondState::broken_log`]) change the
///   force law of the two particles of each bond and of their intact
///   partners (whose strains read the broken bond's ends). At the next
///   evaluation the stepper
///   1. recomputes the fictitious density of exactly those particles by
///      local probing (bit-identical to a global [`fictitious_density`] of
///      the new bond state). The old density is *not* a safe bound: losing
///      bonds shrinks `B = sum xi (x) xi`, so `B^+` and with it the
///      tangential stiffness of the remaining bonds can grow;
///   2. leaves those particles out of the damping estimate of that one
///      step, since their `F^n - F^(n-1)` contains the jump of the removed
///      bond force, not a response to their velocity (it would give a
///      spurious, possibly negative or huge local stiffness). If no entry
///      is left, the previous `c` is kept.
///
/// [`BondState::broken_log`]: crate::strain::BondState::broken_log
#[derive(Debug, Clone)]
pub struct Adr<const D: usize> {
    params: AdrParams,
    lambda: Vec<f64>,
    f_old: Vec<Vector<D>>,
    step: usize,
    reference: f64,
    damping: f64,
    log_seen: usize,
    affected: Vec<usize>,
    excluded: Vec<bool>,
    probe: Option<Probe<D>>,
    pending: bool,
}

impl<const D: usize> Adr<D>
where
    Dim<D>: Space<D>,
{
    /// A stepper for `state` with the fictitious density of its current bond
    /// state ([`fictitious_density`]).
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for bad parameters.
    pub fn new(model: &Model<D>, state: &State<D>, params: &AdrParams) -> Result<Self, SolveError> {
        params.validate()?;
        let lambda = fictitious_density(model, state, params.density_safety);
        Self::with_density(model, state, params, lambda)
    }

    /// As [`Adr::new`] with a precomputed fictitious density [N/m^4 step^2],
    /// one entry per particle, valid for the current bond state of `state`.
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for bad parameters or a density of the wrong
    /// length or with an entry that is not a positive finite number.
    pub fn with_density(
        model: &Model<D>,
        state: &State<D>,
        params: &AdrParams,
        lambda: Vec<f64>,
    ) -> Result<Self, SolveError> {
        params.validate()?;
        if lambda.len() != model.len() {
            return Err(InvalidParameter {
                parameter: Parameter::AdrDensityLen,
                value: lambda.len() as f64,
                allowed: format!("must equal the number of particles, {}", model.len()),
            }
            .into());
        }
        for &l in &lambda {
            InvalidParameter::positive(Parameter::AdrDensity, l, "N/m^4 step^2")?;
        }
        Ok(Self {
            params: params.clone(),
            lambda,
            f_old: vec![[0.0; D]; model.len()],
            step: 0,
            reference: 0.0,
            damping: 0.0,
            log_seen: state.bonds.broken_log().len(),
            affected: Vec::new(),
            excluded: vec![false; model.len()],
            probe: None,
            pending: false,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AdrParams {
        &self.params
    }

    /// Fictitious density of every particle [N/m^4 step^2], as of the last
    /// evaluation.
    pub fn density(&self) -> &[f64] {
        &self.lambda
    }

    /// Evaluations since the last (re)start.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// Damping coefficient of the last update [-].
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Starts afresh at the next evaluation: velocities of constrained
    /// components zeroed, first update `v = F / (2 lambda)` (which discards
    /// the old velocity), no damping, residual reference reset. The density
    /// is kept.
    pub fn restart(&mut self) {
        self.step = 0;
        self.reference = 0.0;
        self.pending = false;
        self.clear_affected();
    }

    /// The stepper's evolving state, for a checkpoint: [`Adr::resume`]
    /// with it continues bit-identically.
    pub fn save(&self) -> AdrState<D> {
        AdrState {
            lambda: self.lambda.clone(),
            f_old: self.f_old.clone(),
            step: self.step,
            reference: self.reference,
            damping: self.damping,
            log_seen: self.log_seen,
            affected: self.affected.clone(),
            pending: self.pending,
        }
    }

    /// A stepper continuing from a state saved by [`Adr::save`] (the
    /// probing buffers are scratch and start afresh).
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for bad parameters or a saved state whose
    /// lengths do not match the model.
    pub fn resume(
        model: &Model<D>,
        params: &AdrParams,
        s: AdrState<D>,
    ) -> Result<Self, SolveError> {
        params.validate()?;
        let n = model.len();
        if s.lambda.len() != n || s.f_old.len() != n || s.affected.iter().any(|&p| p >= n) {
            return Err(InvalidParameter {
                parameter: Parameter::AdrStateLen,
                value: s.lambda.len() as f64,
                allowed: format!("a saved stepper of this model's {n} particles"),
            }
            .into());
        }
        let mut excluded = vec![false; n];
        for &p in &s.affected {
            excluded[p] = true;
        }
        Ok(Self {
            params: params.clone(),
            lambda: s.lambda,
            f_old: s.f_old,
            step: s.step,
            reference: s.reference,
            damping: s.damping,
            log_seen: s.log_seen,
            affected: s.affected,
            excluded,
            probe: None,
            pending: s.pending,
        })
    }

    fn clear_affected(&mut self) {
        for &p in &self.affected {
            self.excluded[p] = false;
        }
        self.affected.clear();
    }

    /// Takes in bonds broken since the last evaluation: new density and
    /// damping exclusion for the particles whose force law changed.
    fn absorb_breakage(&mut self, model: &Model<D>, state: &State<D>) {
        let log = state.bonds.broken_log();
        if log.len() == self.log_seen {
            return;
        }
        let lat = &model.lattice;
        let mut touched = Vec::new();
        for &(i, k) in &log[self.log_seen..] {
            for end in [i, lat.partner(i, k)] {
                touched.push(end);
                for b in state.bonds.intact_bonds(end) {
                    touched.push(lat.partner(end, b));
                }
            }
        }
        self.log_seen = log.len();
        touched.sort_unstable();
        touched.dedup();
        let probe = self.probe.get_or_insert_with(|| Probe::new(model.len()));
        for &p in &touched {
            let r = local_row_abs_sum(model, &state.bonds, p, probe);
            self.lambda[p] = density_from_row(r, self.params.density_safety);
            if !self.excluded[p] {
                self.excluded[p] = true;
                self.affected.push(p);
            }
        }
    }

    /// Evaluates the internal forces at the current displacement into
    /// `state.force` (and `state.strain`) after imposing the prescribed
    /// values, and measures the residual. Does not move anything; follow it
    /// with [`Adr::advance`]. Evaluating twice without an update in between
    /// re-evaluates (e.g. after breaking bonds) and keeps the previous
    /// evaluation's force as `F^(n-1)`.
    ///
    /// # Errors
    /// [`SolveError::Diverged`] on a non-finite force (`state.u` is still the
    /// finite displacement that produced it).
    pub fn evaluate(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
    ) -> Result<StepInfo, SolveError> {
        self.evaluate_with(model, bc, state, |state| {
            model.internal_forces(&state.bonds, &state.u, &mut state.strain, &mut state.force);
        })
    }

    /// [`Adr::evaluate`] with the breakage check of
    /// [`crate::failure::overloaded`] fused into the force evaluation
    /// ([`FusedCheck::internal_forces`]): returns the step's measures and
    /// the bonds above the critical energy for this evaluation's
    /// displacement and strains (exactly those `overloaded` would find
    /// after `evaluate`). Breaks nothing.
    ///
    /// # Errors
    /// As [`Adr::evaluate`].
    pub fn evaluate_checked(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
        check: &mut FusedCheck,
        criterion: &dyn FailureCriterion,
    ) -> Result<(StepInfo, Vec<BrokenBond>), SolveError> {
        let mut found = Vec::new();
        let info = self.evaluate_with(model, bc, state, |state| {
            found = check.internal_forces(
                model,
                &state.bonds,
                &state.u,
                &mut state.strain,
                &mut state.force,
                criterion,
            );
        })?;
        Ok((info, found))
    }

    fn evaluate_with(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
        forces: impl FnOnce(&mut State<D>),
    ) -> Result<StepInfo, SolveError> {
        let cons = bc.constrained();
        let b = bc.body_forces();
        if self.step == 0 && !self.pending {
            for (v, &c) in state.v.iter_mut().zip(cons) {
                for (d, vd) in v.iter_mut().enumerate() {
                    if c >> d & 1 == 1 {
                        *vd = 0.0;
                    }
                }
            }
        }
        bc.impose(&mut state.u);
        self.absorb_breakage(model, state);
        if !self.pending {
            std::mem::swap(&mut self.f_old, &mut state.force);
        }
        self.pending = true;
        forces(state);
        if let Some(p) = first_non_finite(&state.force) {
            return Err(diverged(model, self.step, p, "non-finite force"));
        }
        let res = residual(&state.force, b, cons);
        let mut rel = res.relative();
        if res.load2 == 0.0 && res.reaction2 == 0.0 {
            // no load and no reaction: measure against the first residual
            if self.step == 0 {
                self.reference = rel;
            }
            rel = if self.reference > 0.0 {
                rel / self.reference
            } else {
                0.0
            };
        }
        Ok(StepInfo {
            step: self.step,
            residual: rel,
            free_norm: res.free2.sqrt(),
            load_norm: res.load2.sqrt(),
            reaction_norm: res.reaction2.sqrt(),
            damping: 0.0,
            updated: false,
        })
    }

    /// Updates velocities and displacements of the free components from
    /// the last evaluation and returns the damping coefficient used [-].
    /// Does nothing (and returns 0) without a pending evaluation.
    pub fn advance(&mut self, bc: &Boundary<D>, state: &mut State<D>) -> f64 {
        if !self.pending {
            return 0.0;
        }
        let cons = bc.constrained();
        let b = bc.body_forces();
        let step = self.step;
        let c = if step == 0 {
            0.0
        } else {
            let excluded = (!self.affected.is_empty()).then_some(&self.excluded[..]);
            let (num, den) = rayleigh(
                &state.u,
                &state.v,
                &state.force,
                &self.f_old,
                b,
                &self.lambda,
                cons,
                excluded,
            );
            if excluded.is_some() && den == 0.0 {
                self.damping
            } else {
                damping_coefficient(num, den, self.params.damping_cap)
            }
        };
        self.damping = c;
        let f = &state.force;
        let lambda = &self.lambda;
        state
            .u
            .par_iter_mut()
            .zip(state.v.par_iter_mut())
            .with_min_len(256)
            .enumerate()
            .for_each(|(i, (u, v))| {
                for d in 0..D {
                    if cons[i] >> d & 1 == 1 {
                        continue;
                    }
                    let a = (f[i][d] + b[i][d]) / lambda[i];
                    v[d] = if step == 0 {
                        0.5 * a
                    } else {
                        ((2.0 - c) * v[d] + 2.0 * a) / (2.0 + c)
                    };
                    u[d] += v[d];
                }
            });
        self.clear_affected();
        self.pending = false;
        self.step += 1;
        c
    }

    /// One step as [`solve`] takes it: evaluate; stop without moving when
    /// the relative residual is at or below [`AdrParams::tolerance`]
    /// (`updated` false); otherwise update.
    ///
    /// # Errors
    /// [`SolveError::Diverged`] on a non-finite force or a relative residual
    /// above [`AdrParams::divergence_limit`] (the state keeps the last
    /// finite displacement).
    pub fn step(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
    ) -> Result<StepInfo, SolveError> {
        let mut info = self.evaluate(model, bc, state)?;
        if info.residual <= self.params.tolerance {
            return Ok(info);
        }
        self.check_divergence(model, state, info.residual)?;
        info.damping = self.advance(bc, state);
        info.updated = true;
        Ok(info)
    }

    /// [`SolveError::Diverged`] when `rel` is above the divergence limit or
    /// not finite.
    ///
    /// # Errors
    /// As described.
    pub fn check_divergence(
        &self,
        model: &Model<D>,
        state: &State<D>,
        rel: f64,
    ) -> Result<(), SolveError> {
        if rel > self.params.divergence_limit || !rel.is_finite() {
            let p = largest_force(&state.force);
            let reason = if rel.is_finite() {
                format!(
                    "relative residual {rel:e} above the divergence limit {:e}",
                    self.params.divergence_limit
                )
            } else {
                // the squared force norms overflowed (forces beyond ~1e154)
                format!("the force norms overflowed (relative residual {rel:e})")
            };
            return Err(diverged(model, self.step, p, &reason));
        }
        Ok(())
    }
}

fn density_from_row(r: f64, safety: f64) -> f64 {
    // an isolated particle has no stiffness; any positive mass keeps it at rest
    if r > 0.0 {
        0.25 * safety * r
    } else {
        1.0
    }
}

/// Relaxes `state` to equilibrium under `bc`, starting from its current
/// displacement (prescribed values are imposed first).
///
/// # Errors
/// [`SolveError::NoConvergence`] at the step limit,
/// [`SolveError::Diverged`] on a non-finite force or a residual above
/// [`AdrParams::divergence_limit`] (the state keeps the last finite
/// displacement), [`SolveError::Invalid`] for bad parameters.
pub fn solve<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    params: &AdrParams,
) -> Result<AdrInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    solve_until(model, bc, state, params, &mut || false)
}

/// As [`solve`], polling `stop` after every update: when it returns `true`
/// the relaxation ends at once with [`AdrInfo::interrupted`] set (an
/// interrupted run: Ctrl-C during a long relaxation).
///
/// # Errors
/// As [`solve`].
pub fn solve_until<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    params: &AdrParams,
    stop: &mut dyn FnMut() -> bool,
) -> Result<AdrInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    params.validate()?;
    let lambda = fictitious_density(model, state, params.density_safety);
    relax_with_density(model, bc, state, params, &lambda, stop)
}

/// As [`solve`], with a precomputed fictitious density (see
/// [`fictitious_density`]).
///
/// # Errors
/// As [`solve`].
pub fn solve_with_density<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    params: &AdrParams,
    lambda: &[f64],
) -> Result<AdrInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    relax_with_density(model, bc, state, params, lambda, &mut || false)
}

fn relax_with_density<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    params: &AdrParams,
    lambda: &[f64],
    stop: &mut dyn FnMut() -> bool,
) -> Result<AdrInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    let mut adr = Adr::with_density(model, state, params, lambda.to_vec())?;
    let mut info = AdrInfo {
        iterations: 0,
        residual: f64::INFINITY,
        history: Vec::new(),
        damping: 0.0,
        interrupted: false,
    };
    let mut min_free = f64::INFINITY;
    loop {
        let step = adr.evaluate(model, bc, state)?;
        info.iterations = step.step;
        info.residual = step.residual;
        if step.step % params.history_every == 0 {
            info.history.push(step.residual);
        }
        if step.residual <= params.tolerance {
            return Ok(info);
        }
        adr.check_divergence(model, state, step.residual)?;
        // Under fixed loads an instability makes the reactions grow with the
        // residual, so the relative residual stays O(1) until overflow; a
        // free residual that grows far above its running minimum shows it
        // early. Damped relaxation of a stable lattice never does this.
        min_free = min_free.min(step.free_norm);
        if step.free_norm > params.divergence_limit * min_free {
            let p = largest_force(&state.force);
            return Err(diverged(
                model,
                step.step,
                p,
                &format!(
                    "the free residual grew {:.1e}-fold above its minimum (an unstable mode)",
                    step.free_norm / min_free
                ),
            ));
        }
        if step.step == params.max_steps {
            break;
        }
        info.damping = adr.advance(bc, state);
        if stop() {
            info.interrupted = true;
            return Ok(info);
        }
    }
    Err(SolveError::NoConvergence {
        steps: params.max_steps,
        residual: info.residual,
        tolerance: params.tolerance,
    })
}

/// `(sum u K1 u, sum u u)` over free components with nonzero velocity,
/// leaving out particles marked in `excluded`.
#[allow(clippy::too_many_arguments)]
fn rayleigh<const D: usize>(
    u: &[Vector<D>],
    v: &[Vector<D>],
    f: &[Vector<D>],
    f_old: &[Vector<D>],
    b: &[Vector<D>],
    lambda: &[f64],
    cons: &[u8],
    excluded: Option<&[bool]>,
) -> (f64, f64) {
    let blocks: Vec<(f64, f64)> = (0..u.len().div_ceil(REDUCTION_BLOCK))
        .into_par_iter()
        .map(|blk| {
            let (mut num, mut den) = (0.0, 0.0);
            let end = ((blk + 1) * REDUCTION_BLOCK).min(u.len());
            for i in blk * REDUCTION_BLOCK..end {
                if excluded.is_some_and(|x| x[i]) {
                    continue;
                }
                for d in 0..D {
                    if cons[i] >> d & 1 == 1 || v[i][d] == 0.0 {
                        continue;
                    }
                    // b cancels in F^n - F^(n-1); kept explicit for clarity
                    let df = (f[i][d] + b[i][d]) - (f_old[i][d] + b[i][d]);
                    let k1 = -df / (lambda[i] * v[i][d]);
                    num += u[i][d] * k1 * u[i][d];
                    den += u[i][d] * u[i][d];
                }
            }
            (num, den)
        })
        .collect();
    blocks
        .into_iter()
        .fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d))
}

fn first_non_finite<const D: usize>(f: &[Vector<D>]) -> Option<usize> {
    f.par_iter()
        .position_first(|x| x.iter().any(|c| !c.is_finite()))
}

pub(super) fn largest_force<const D: usize>(f: &[Vector<D>]) -> usize {
    let mut best = (0, -1.0);
    for (i, x) in f.iter().enumerate() {
        let m: f64 = x.iter().map(|c| c * c).sum();
        if m > best.1 {
            best = (i, m);
        }
    }
    best.0
}

pub(super) fn diverged<const D: usize>(
    model: &Model<D>,
    step: usize,
    p: usize,
    reason: &str,
) -> SolveError
where
    Dim<D>: Space<D>,
{
    SolveError::Diverged {
        step,
        particle: p,
        position: model.lattice.position(p).to_vec(),
        reason: reason.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bc::{Face, Selection};
    use crate::lattice::{Lattice, LatticeSpec};
    use crate::material::{calibrate, BondModel, Elastic, Section};
    use rand::{Rng, SeedableRng};

    fn damaged_density_matches_global<const D: usize>(counts: [usize; D], section: Section)
    where
        Dim<D>: Space<D>,
    {
        let lattice = Lattice::<D>::new(&LatticeSpec::boxed(0.01, counts)).unwrap();
        let e = Elastic {
            youngs_modulus: 70e9,
            poisson_ratio: 0.2,
            density: 2700.0,
        };
        let k = calibrate::<D>(&e, section, 0.01, BondModel::Nlbm).unwrap();
        let model = Model::new(lattice, k);
        let lat = &model.lattice;
        let mut bc = Boundary::new(lat);
        bc.fix(lat, &Selection::Face(Face::min(0)), &[0]).unwrap();
        bc.prescribe(lat, &Selection::Face(Face::max(0)), 0, 1e-5, 0.0)
            .unwrap();
        let mut state = State::new(&model);
        let params = AdrParams::default();
        let mut adr = Adr::new(&model, &state, &params).unwrap();
        let intact = adr.density().to_vec();
        adr.step(&model, &bc, &mut state).unwrap();
        // break a quarter of the bonds in two batches, stepping in between
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let nb = <Dim<D> as Space<D>>::STENCIL.len();
        for _batch in 0..2 {
            for i in 0..model.len() {
                for kk in 0..nb {
                    if rng.random_bool(0.15) {
                        state.bonds.break_bond(lat, i, kk);
                    }
                }
            }
            adr.step(&model, &bc, &mut state).unwrap();
        }
        let global = fictitious_density(&model, &state, params.density_safety);
        for (i, (a, b)) in adr.density().iter().zip(&global).enumerate() {
            // same probes in the same column order: bit-identical
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{D}D particle {i}: {a:e} vs {b:e}"
            );
        }
        // the intact density is not a bound for the damaged lattice: losing
        // bonds raises the tangential stiffness of the remaining ones
        let grew = global.iter().zip(&intact).filter(|(g, i)| g > i).count();
        assert!(grew > 0, "{D}D: no row sum grew");
        println!(
            "{D}D: {grew} of {} densities grew after breakage",
            global.len()
        );
    }

    #[test]
    fn local_density_updates_equal_a_global_recomputation() {
        damaged_density_matches_global::<2>([12, 8], Section::PlaneStress { thickness: 0.01 });
        damaged_density_matches_global::<3>([7, 5, 5], Section::Solid);
    }

    #[test]
    fn damping_at_its_limits() {
        // zero velocity everywhere: no entries, den = 0 -> no damping
        assert_eq!(damping_coefficient(0.0, 0.0, 1.9), 0.0);
        // negative Rayleigh quotient -> 0
        assert_eq!(damping_coefficient(-1.0, 1.0, 1.9), 0.0);
        // quotient 4 -> c = 4 > 2: capped
        assert_eq!(damping_coefficient(4.0, 1.0, 1.9), 1.9);
        // quotient 0.25 -> 2 sqrt(0.25) = 1
        assert_eq!(damping_coefficient(0.25, 1.0, 1.9), 1.0);
        // infinite quotient -> capped, never NaN
        assert_eq!(damping_coefficient(f64::INFINITY, 1.0, 1.9), 1.9);
    }
}
