//! Rate-free quasi-static fracture, event by event ([`Scheme::Events`]):
//! the sequentially linear analysis of discrete lattice models (Rots'
//! sequentially linear analysis; Schlangen and van Mier's lattice; Eliáš,
//! Frantík and Vořechovský 2010 for the redistribution after a break).
//!
//! # Why it is exact
//!
//! With the set of intact bonds fixed the lattice is linear (either
//! tangential form), and a bond's energy `w = kn dl^2/2 + ks |t|^2/2` is a
//! quadratic form of the displacements. Under a proportional displacement
//! load (every prescribed component `rate_pc / r_ref` times one applied
//! displacement `delta` [m], no body force or traction) the equilibrium at
//! `delta` is `delta u1`, `u1` the solution for `delta = 1 m`, and every bond
//! holds `delta^2 w(u1)`. A bond therefore reaches the critical energy `w0`
//! at its critical displacement `delta_b = sqrt(w0 / w(u1))`, and the first
//! break of a branch is found to the solver's tolerance with no increment
//! to resolve it. The sign of a bond's stretch does not change with
//! `delta`, so the compression rule ([`Compression`]) is decided once per
//! branch.
//!
//! # The loop
//!
//! 1. Solve the unit load on the current bonds (the static solver of
//!    [`super::statics`], warm-started from the previous event's solution;
//!    the multigrid hierarchy follows the cracks, see
//!    [`super::multigrid`]).
//! 2. Find the smallest critical displacement `delta*` of the breakable
//!    bonds (intact, not unbreakable, allowed by the compression rule).
//! 3. Under monotone displacement control the applied displacement never
//!    falls. If `delta* > delta`, the branch is stable up to `delta*`: the
//!    applied displacement becomes `delta*` and that bond breaks (with
//!    [`EventParams::group_tolerance`] > 0, every bond whose `delta_b` lies
//!    within that relative distance of `delta*` breaks with it). Otherwise
//!    the last break left bonds above `w0` at the applied displacement (an
//!    avalanche: the crack runs unstably under displacement control), and
//!    the [`Avalanche`] rule breaks them at that displacement without
//!    lowering it.
//! 4. Repeat until the specimen separates, the reaction falls below the
//!    stop fraction of its peak, the event limit is reached, or no bond can
//!    break (every breakable bond compressed or unloaded).
//!
//! # What is recorded (one [`HistoryRow`] per event, with its [`EventRow`])
//!
//! Row 0 is the unbroken (pre-cracked) lattice at `delta = 0`. Row `m` is
//! the equilibrium after event `m`'s breaks at its applied displacement
//! `delta_m`: reaction `delta_m R(u1)` [N] (the loading device's force on
//! the body, as in [`super::loading`]), stored energy `delta_m^2 E(u1)` [J],
//! broken bonds, dissipated energy [J] (each broken bond's `w V^2` at the
//! displacement it broke at: `w0 V^2` in a stable event, more in an
//! avalanche, where the bonds are overloaded). Its [`EventRow`] adds the
//! reaction just before the break (the top of the saw tooth), whether the
//! event was an avalanche, and the secant envelope: the next critical
//! displacement of the new branch and the reaction there. The envelope is
//! the load-displacement curve of sequentially linear analysis: where it
//! falls below the applied displacement the specimen snaps back, which a
//! displacement-controlled history hides.
//!
//! "Increment" in [`LoadingParams`], [`HistoryRow`] and [`IncrementInfo`]
//! means event here; [`LoadingParams::increments`] is the event limit and
//! `steps` counts Krylov iterations.
//!
//! # Determinism and resuming
//!
//! Every reduction is summed in a fixed block order, the smallest critical
//! displacement is taken with ties going to the lower (particle, stencil
//! bond), and a resumed run rebuilds the solver from the initial bonds and
//! replays the logged breaks before continuing from the checkpoint's unit
//! solution: results are bit-identical for any thread count and across an
//! interruption.

use super::adr::AdrState;
use super::loading::{
    check_fits, constraint_keys, separated, Breakage, Checkpoint, EventCheckpoint, Grip,
    HistoryRow, Hooks, IncrementInfo, LoadingError, LoadingParams, LoadingReport, Snapshot, Stop,
    Timing,
};
use super::statics::{StaticParams, StaticSolver};
use super::{collect_in_order, SolveError, REDUCTION_BLOCK};
use crate::bc::Boundary;
use crate::error::InvalidParameter;
use crate::failure::{BrokenBond, Compression, Failure};
use crate::force::Model;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::stability::TangentialForm;
use crate::state::State;
use rayon::prelude::*;
use std::time::Instant;

/// How the bonds overloaded after a break (an avalanche) are broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Avalanche {
    /// Every bond above `w0` at the applied displacement breaks at once,
    /// then the lattice is solved again (the rule of the relaxation-based
    /// [`super::loading::Scheme::QuasiStatic`]); the default.
    #[default]
    AllOverloaded,
    /// Only the most overloaded bond breaks per solve (Eliáš et al. 2010):
    /// one solve per broken bond, slower, and it dissipates less in the
    /// unstable phase.
    MostOverloaded,
}

/// Default [`EventParams::group_tolerance`] [-]: critical displacements
/// closer than this (relative) are ties. Two orders of magnitude above the
/// spread the default solve tolerance (1e-8) leaves between mirror-image
/// bonds of the SEN plate (1.1e-8), and far below the spacing of genuinely
/// different bonds' critical displacements (1e-4 and more).
pub const TIE_TOLERANCE: f64 = 1e-6;

/// Settings of the event-driven scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct EventParams {
    /// The linear solve of every event. Its tolerance must be tight enough
    /// that the order of the events does not depend on it.
    pub solver: StaticParams,
    /// In a stable event, also break every bond whose critical displacement
    /// lies within this relative distance of the smallest one [-], at the
    /// smallest one. The default, [`TIE_TOLERANCE`], groups only ties:
    /// bonds the solve cannot tell apart, such as the mirror images of a
    /// symmetric specimen, whose critical displacements differ by the
    /// solve's error (measured 1e-8 relative at tolerance 1e-8); breaking
    /// one of them first would let round-off choose the crack's side. `0`
    /// breaks exactly one bond per stable event; a value well above the
    /// default trades accuracy for fewer solves. In `[0, 0.1]`.
    pub group_tolerance: f64,
    /// The avalanche rule.
    pub avalanche: Avalanche,
}

impl Default for EventParams {
    fn default() -> Self {
        Self {
            solver: StaticParams {
                form: TangentialForm::Paper,
                method: super::statics::Method::BiCgStab,
                tolerance: 1e-8,
                // Measured with examples/event_speed (nlbm-cases): a cheaper smoother and a
                // larger direct coarsest level cost fewer CPU seconds per event on cracked
                // lattices (beam 105x10x24: 116 -> 63 s; SEN 50x150: 2.91 -> 2.42 s) with the
                // same events and loads.
                smoother: super::multigrid::Smoother { degree: 2 },
                coarsest: 600,
                ..StaticParams::default()
            },
            group_tolerance: TIE_TOLERANCE,
            avalanche: Avalanche::AllOverloaded,
        }
    }
}

impl EventParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.solver.validate()?;
        if !(self.group_tolerance.is_finite() && (0.0..=0.1).contains(&self.group_tolerance)) {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::LoadingGroupTolerance,
                value: self.group_tolerance,
                allowed: "must lie in [0, 0.1] (a relative distance of critical \
                          displacements; 0 breaks one bond per event)"
                    .into(),
            });
        }
        Ok(())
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

/// A breakable bond's critical displacement on the current branch.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Candidate {
    /// `sqrt(w0 / w(u1))` [m].
    delta: f64,
    particle: usize,
    bond: usize,
    partner: usize,
    /// `w(u1)` [J/m^6 per m^2], the criterion's energy
    /// ([`Model::bond_failure_energy`]).
    w1: f64,
    /// What the bond stores over what the criterion reads [-]: its
    /// surface-correction factors' share ([`Model::bond_energy`] over
    /// `w1`); exactly 1 without a correction.
    stored: f64,
    /// `dl(u1)` [m per m].
    dl1: f64,
}

/// The unit-load solution of the current bonds and what the criterion
/// reads from it.
struct Branch<const D: usize> {
    /// `u1` [m per m of applied displacement].
    u: Vec<Vector<D>>,
    strain: Vec<Tensor<D>>,
    force: Vec<Vector<D>>,
    /// `R(u1)` [N/m].
    reaction: f64,
    /// `E(u1)` [J/m^2].
    energy: f64,
    /// The smallest critical displacement, if any bond can break.
    first: Option<Candidate>,
    /// Relative Krylov residual of the solve (NaN for a direct solve).
    residual: f64,
}

/// Everything the event loop carries between events.
struct Run<'a, const D: usize> {
    model: &'a Model<D>,
    failure: &'a Failure,
    solver: StaticSolver<D>,
    grip: Grip,
    /// Unit prescribed field (zero on free components).
    uc1: Vec<Vector<D>>,
    zero_loads: Vec<Vector<D>>,
    /// Free part of the unit solution (the warm start).
    x: Vec<Vector<D>>,
    timing: Timing,
}

impl<const D: usize> Run<'_, D>
where
    Dim<D>: Space<D>,
{
    /// Solves the unit load on the current bonds from the warm start `x`.
    fn solve(&mut self) -> Result<(Branch<D>, usize), SolveError> {
        let t = Instant::now();
        let rhs = self.solver.rhs(self.model, &self.uc1, &self.zero_loads)?;
        let info = self.solver.solve(self.model, &rhs, &mut self.x)?;
        self.timing.solve += t.elapsed().as_secs_f64();
        Ok((self.branch(info.krylov_residual), info.iterations))
    }

    /// Takes broken bonds into the solver.
    fn break_bonds(&mut self, broken: &[(usize, usize)]) -> Result<(), SolveError> {
        let t = Instant::now();
        let r = self.solver.break_bonds(self.model, broken);
        self.timing.update += t.elapsed().as_secs_f64();
        r
    }

    /// The branch of the current unit solution `x` (no solve).
    fn branch(&mut self, residual: f64) -> Branch<D> {
        let t = Instant::now();
        let model = self.model;
        let n = model.len();
        let u: Vec<Vector<D>> = (0..n)
            .map(|i| std::array::from_fn(|d| self.uc1[i][d] + self.x[i][d]))
            .collect();
        let mut force = vec![[0.0; D]; n];
        self.solver.forces(model, &u, &mut force);
        let strain = self.solver.strain(model, &u);
        let bonds = self.solver.bonds();
        let energy = model.stored_energy(bonds, &u, &strain);
        let reaction = self.grip.reaction_of(model, &force);
        let first = smallest_critical(model, bonds, &u, &strain, self.failure);
        self.timing.scan += t.elapsed().as_secs_f64();
        Branch {
            u,
            strain,
            force,
            reaction,
            energy,
            first,
            residual,
        }
    }
}

/// The breakable bond with the smallest critical displacement on the
/// branch `u1`, ties to the lower (particle, stencil bond).
fn smallest_critical<const D: usize>(
    model: &Model<D>,
    bonds: &crate::strain::BondState<D>,
    u1: &[Vector<D>],
    strain: &[Tensor<D>],
    failure: &Failure,
) -> Option<Candidate>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let best = |a: Option<Candidate>, b: Option<Candidate>| match (a, b) {
        (Some(a), Some(b)) => Some(if b.delta < a.delta { b } else { a }),
        (a, None) => a,
        (None, b) => b,
    };
    let blocks: Vec<Option<Candidate>> = (0..n.div_ceil(REDUCTION_BLOCK))
        .into_par_iter()
        .map(|blk| {
            let mut found: Option<Candidate> = None;
            let end = ((blk + 1) * REDUCTION_BLOCK).min(n);
            for i in blk * REDUCTION_BLOCK..end {
                for_each_breakable(model, bonds, u1, strain, failure, i, |c| {
                    found = best(found, Some(c));
                });
            }
            found
        })
        .collect();
    blocks.into_iter().fold(None, best)
}

/// Every breakable bond of particle `i` examined from its lower end
/// (intact, not unbreakable, stretched unless compressed bonds break,
/// loaded), with its critical displacement.
fn for_each_breakable<const D: usize>(
    model: &Model<D>,
    bonds: &crate::strain::BondState<D>,
    u1: &[Vector<D>],
    strain: &[Tensor<D>],
    failure: &Failure,
    i: usize,
    mut visit: impl FnMut(Candidate),
) where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let mut mask = bonds.intact()[i] & !bonds.unbreakable()[i];
    while mask != 0 {
        let k = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let j = lat.partner(i, k);
        if j < i {
            continue;
        }
        let dl1 = model.bond_stretch(u1, i, k);
        if failure.compression == Compression::Holds && dl1 < 0.0 {
            continue;
        }
        let w1 = model.bond_failure_energy(u1, strain, i, k);
        if w1 > 0.0 {
            let stored = if model.surface().is_some() {
                model.bond_energy(u1, strain, i, k) / w1
            } else {
                1.0
            };
            visit(Candidate {
                delta: (failure.critical_energy / w1).sqrt(),
                particle: i,
                bond: k,
                partner: j,
                w1,
                stored,
                dl1,
            });
        }
    }
}

/// The bonds an event breaks on `branch` at applied displacement `delta`
/// (the one before the event): the new applied displacement, the bonds
/// with their energies at it, and whether it is an avalanche. `None` when
/// no bond can break.
fn next_event<const D: usize>(
    model: &Model<D>,
    bonds: &crate::strain::BondState<D>,
    branch: &Branch<D>,
    failure: &Failure,
    params: &EventParams,
    delta: f64,
) -> Option<(f64, Vec<BrokenBond>, bool)>
where
    Dim<D>: Space<D>,
{
    let first = branch.first?;
    let broken = |c: &Candidate, at: f64| BrokenBond {
        particle: c.particle,
        bond: c.bond,
        partner: c.partner,
        energy: c.w1 * at * at * c.stored,
        stretch: c.dl1 * at,
    };
    if first.delta > delta {
        // stable: the branch holds up to the next critical displacement
        let at = first.delta;
        let mut out = vec![BrokenBond {
            energy: failure.critical_energy * first.stored,
            ..broken(&first, at)
        }];
        if params.group_tolerance > 0.0 {
            let limit = at * (1.0 + params.group_tolerance);
            out.extend(
                collect(model, bonds, branch, failure, |c| c.delta <= limit)
                    .into_iter()
                    .filter(|c| (c.particle, c.bond) != (first.particle, first.bond))
                    .map(|c| broken(&c, at)),
            );
        }
        // one event, listed in (particle, stencil bond) order like every
        // breakage list: which of a tie the solve found first is round-off
        out.sort_by_key(|b| (b.particle, b.bond));
        return Some((at, out, false));
    }
    // avalanche: bonds above w0 at the applied displacement
    let out = match params.avalanche {
        Avalanche::MostOverloaded => vec![broken(&first, delta)],
        Avalanche::AllOverloaded => collect(model, bonds, branch, failure, |c| {
            failure.breaks(c.w1 * delta * delta, c.dl1 * delta)
        })
        .iter()
        .map(|c| broken(c, delta))
        .collect(),
    };
    // round-off can put the smallest critical displacement at the applied
    // one with no bond strictly above w0: break that one
    let out = if out.is_empty() {
        vec![broken(&first, delta)]
    } else {
        out
    };
    Some((delta, out, true))
}

/// Breakable bonds that `keep` accepts, in (particle, stencil bond) order.
fn collect<const D: usize>(
    model: &Model<D>,
    bonds: &crate::strain::BondState<D>,
    branch: &Branch<D>,
    failure: &Failure,
    keep: impl Fn(&Candidate) -> bool + Sync,
) -> Vec<Candidate>
where
    Dim<D>: Space<D>,
{
    collect_in_order(model.len(), |i, found| {
        for_each_breakable(model, bonds, &branch.u, &branch.strain, failure, i, |c| {
            if keep(&c) {
                found.push(c);
            }
        });
    })
}

/// Checks that the load is a proportional displacement load: every
/// prescribed value zero at the start, no body force or traction.
fn check_proportional<const D: usize>(bc: &Boundary<D>) -> Result<(), LoadingError>
where
    Dim<D>: Space<D>,
{
    if let Some(p) = bc.prescribed().iter().find(|p| p.value != 0.0) {
        return Err(LoadingError::NotProportional(format!(
            "particle {} has the prescribed value {:e} m in component {} before the first \
             event; the event-driven scheme scales one proportional displacement load from \
             zero: give prescribed components a rate and no offset",
            p.particle, p.value, p.component
        )));
    }
    if let Some((i, _)) = bc
        .body_forces()
        .iter()
        .enumerate()
        .find(|(_, b)| b.iter().any(|&x| x != 0.0))
    {
        return Err(LoadingError::NotProportional(format!(
            "particle {i} carries a body force or traction; the event-driven scheme supports \
             prescribed displacements only (a fixed load would break the scaling of the \
             solution with the applied displacement)"
        )));
    }
    Ok(())
}

/// Runs the event-driven scheme (module docs); called by
/// [`super::loading::run_resumable`] for [`Scheme::Events`]. On return `bc`
/// holds the prescribed values of the final applied displacement and
/// `state` the final equilibrium and its bonds.
///
/// # Errors
/// [`LoadingError::Invalid`] for bad parameters or a checkpoint of another
/// scene, [`LoadingError::NoLoading`] without a nonzero rate,
/// [`LoadingError::NotProportional`] for offsets, body forces or tractions,
/// [`LoadingError::Solve`] when the first solve's setup fails. A solve that
/// fails later ends the run with [`Stop::SolverFailed`].
pub(crate) fn run<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    failure: &Failure,
    params: &LoadingParams,
    resume: Option<Checkpoint<D>>,
    hooks: &mut Hooks<D>,
) -> Result<LoadingReport<D>, LoadingError>
where
    Dim<D>: Space<D>,
{
    params.events.validate()?;
    let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
    check_proportional(bc)?;
    let n = model.len();
    let keys = constraint_keys(bc, n);
    let all_bonds = model.lattice.bond_count();
    let mut uc1 = vec![[0.0; D]; n];
    for p in bc.prescribed() {
        uc1[p.particle][p.component] = p.rate / grip.r_ref;
    }
    let t_setup = Instant::now();
    let solver = StaticSolver::new(model, &state.bonds, bc.constrained(), &params.events.solver)?;
    let setup = t_setup.elapsed().as_secs_f64();
    let mut run = Run {
        model,
        failure,
        solver,
        grip,
        uc1,
        zero_loads: vec![[0.0; D]; n],
        x: vec![[0.0; D]; n],
        timing: Timing {
            setup,
            ..Timing::default()
        },
    };
    let (mut report, mut delta, start, mut branch) = match resume {
        None => {
            let (branch, iterations) = match run.solve() {
                Ok(b) => b,
                Err(e) => return Err(LoadingError::Solve(e)),
            };
            let mut report = LoadingReport::empty();
            report.steps = iterations;
            let row = row(
                &branch, state, all_bonds, 0, 0.0, 0.0, 0, false, iterations, 0.0,
            );
            report.history.push(row);
            (report, 0.0, 1, branch)
        }
        Some(c) => {
            let Some(e) = c.events.clone() else {
                return Err(InvalidParameter {
                    parameter: crate::invalid::Parameter::Checkpoint,
                    value: c.increment as f64,
                    allowed: "a checkpoint of the event-driven scheme (this one was written \
                              by a relaxation scheme)"
                        .into(),
                }
                .into());
            };
            replay(&mut run, state, &c)?;
            run.x = e.unit;
            let branch = run.branch(e.residual);
            (c.report, e.displacement, c.increment + 1, branch)
        }
    };
    let mut snapshot_at = params.snapshots.clone();
    snapshot_at.sort_unstable();
    snapshot_at.dedup();
    let mut stop = None;
    for event in start..=params.increments {
        let Some((at, found, avalanche)) = next_event(
            model,
            run.solver.bonds(),
            &branch,
            failure,
            &params.events,
            delta,
        ) else {
            stop = Some(Stop::NothingToBreak);
            break;
        };
        let reaction_before = at * branch.reaction;
        report.peak_reaction = report.peak_reaction.max(reaction_before);
        let pairs: Vec<(usize, usize)> = found.iter().map(|b| (b.particle, b.bond)).collect();
        for b in &found {
            state.bonds.break_bond(&model.lattice, b.particle, b.bond);
            report.dissipated_energy += b.dissipated(model);
            report.breakages.push(Breakage {
                increment: event,
                bond: *b,
            });
        }
        delta = at;
        let solved = run.break_bonds(&pairs).and_then(|()| run.solve());
        let (next, iterations) = match solved {
            Ok(b) => b,
            Err(e) => {
                stop = Some(Stop::SolverFailed(e));
                break;
            }
        };
        branch = next;
        report.steps += iterations;
        report.increments = event;
        let r = row(
            &branch,
            state,
            all_bonds,
            event,
            delta,
            reaction_before,
            found.len(),
            avalanche,
            iterations,
            report.dissipated_energy,
        );
        report.peak_reaction = report.peak_reaction.max(r.reaction);
        let ends = if separated(model, state, &keys) {
            Some(Stop::Separated)
        } else if params.drop_fraction > 0.0
            && report.peak_reaction > 0.0
            && r.reaction < params.drop_fraction * report.peak_reaction
        {
            Some(Stop::Failed {
                peak: report.peak_reaction,
                reaction: r.reaction,
            })
        } else {
            None
        };
        let interrupted = ends.is_none()
            && (!(hooks.observe)(&IncrementInfo {
                increment: event,
                steps: report.steps,
                displacement: delta,
                reaction: r.reaction,
                broken_in_run: report.breakages.len(),
                residual: r.residual,
            }) || (hooks.stop_now)());
        let last = ends.is_some() || interrupted || event == params.increments;
        if event % params.record_every == 0 || last {
            report.history.push(r);
        }
        if snapshot_at.binary_search(&event).is_ok() {
            report.snapshots.push(Snapshot {
                increment: event,
                displacement: branch.u.iter().map(|v| v.map(|c| c * delta)).collect(),
                damage: (0..n).map(|i| state.damage(model, i)).collect(),
            });
        }
        if ends.is_some() {
            stop = ends;
            break;
        }
        let by_count = hooks.checkpoint_every > 0 && event % hooks.checkpoint_every == 0;
        if interrupted || by_count || (event < params.increments && (hooks.checkpoint_due)()) {
            write_state(&branch, state, delta);
            (hooks.save)(&checkpoint(&branch, &run.x, state, &report, event, delta));
        }
        if interrupted {
            stop = Some(Stop::Interrupted);
            break;
        }
    }
    report.stop = stop.unwrap_or(Stop::Completed);
    report.timing = run.timing;
    write_state(&branch, state, delta);
    // the prescribed values of the final applied displacement (they start
    // at zero, checked above): rate * delta / r_ref
    bc.advance(delta / run.grip.r_ref);
    Ok(report)
}

/// The checkpoint after event `event` (the state written at `delta`).
fn checkpoint<const D: usize>(
    branch: &Branch<D>,
    x: &[Vector<D>],
    state: &State<D>,
    report: &LoadingReport<D>,
    event: usize,
    delta: f64,
) -> Checkpoint<D>
where
    Dim<D>: Space<D>,
{
    Checkpoint {
        increment: event,
        peak_norm: 0.0,
        report: report.clone(),
        adr: AdrState::default(),
        u: state.u.clone(),
        v: state.v.clone(),
        strain: state.strain.clone(),
        force: state.force.clone(),
        broken: state.bonds.broken_log().to_vec(),
        in_progress: None,
        events: Some(EventCheckpoint {
            displacement: delta,
            unit: x.to_vec(),
            residual: branch.residual,
        }),
    }
}

/// Brings `state` and the solver (both as freshly built) to the bonds of
/// checkpoint `c`. The hierarchy's levels, kernels and coarsest
/// factorisation are functions of the bond set alone, so one update with
/// every logged break gives the hierarchy the run had.
fn replay<const D: usize>(
    run: &mut Run<D>,
    state: &mut State<D>,
    c: &Checkpoint<D>,
) -> Result<(), LoadingError>
where
    Dim<D>: Space<D>,
{
    check_fits(run.model, state, c)?;
    let todo = &c.broken[state.bonds.broken_log().len()..];
    for &(i, k) in todo {
        state.bonds.break_bond(&run.model.lattice, i, k);
    }
    run.break_bonds(todo)?;
    Ok(())
}

/// The history row of event `event` on `branch` at `delta`.
#[allow(clippy::too_many_arguments)]
fn row<const D: usize>(
    branch: &Branch<D>,
    state: &State<D>,
    all_bonds: usize,
    event: usize,
    delta: f64,
    reaction_before: f64,
    broken_now: usize,
    avalanche: bool,
    iterations: usize,
    dissipated: f64,
) -> HistoryRow
where
    Dim<D>: Space<D>,
{
    let reaction = delta * branch.reaction;
    let (critical_displacement, critical_reaction) = match branch.first {
        Some(c) => (c.delta, c.delta * branch.reaction),
        None => (f64::INFINITY, 0.0),
    };
    HistoryRow {
        increment: event,
        steps: iterations,
        displacement: delta,
        reaction,
        broken: all_bonds - state.bonds.intact_count(),
        stored_energy: delta * delta * branch.energy,
        dissipated_energy: dissipated,
        residual: branch.residual,
        event: Some(EventRow {
            reaction_before: if event == 0 {
                reaction
            } else {
                reaction_before
            },
            broken_now,
            avalanche,
            critical_displacement,
            critical_reaction,
            iterations,
        }),
    }
}

/// `state` at applied displacement `delta` on `branch`.
fn write_state<const D: usize>(branch: &Branch<D>, state: &mut State<D>, delta: f64)
where
    Dim<D>: Space<D>,
{
    for (s, u) in state.u.iter_mut().zip(&branch.u) {
        *s = u.map(|c| c * delta);
    }
    state.v.iter_mut().for_each(|v| *v = [0.0; D]);
    for (s, e) in state.strain.iter_mut().zip(&branch.strain) {
        *s = e.map(|row| row.map(|c| c * delta));
    }
    for (s, f) in state.force.iter_mut().zip(&branch.force) {
        *s = f.map(|c| c * delta);
    }
}
