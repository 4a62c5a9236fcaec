//! Rate-free quasi-static fracture, event by event ([`super::Scheme::Events`]):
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
//!    stop fraction of its peak, the event limit is reached, no bond can
//!    break (every breakable bond compressed or unloaded), or, with
//!    tracked crack paths, every tip has stopped.
//!
//! With [`EventParams::crack_path`] tracked, steps 2 and 3 see only the
//! bonds the tracker allows on the current branch
//! ([`crate::failure::tracking`]): the event is still the exact first
//! break among them.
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
//! # Fragments
//!
//! A piece the cracks cut off with no constraint on it is held at rest and
//! dropped from the solve by the static solver (zero in `u1`, so at every
//! applied displacement); a piece held in part stays in the solve; the
//! coarsest multigrid level pins coarse pieces its constraints do not hold
//! ([`StaticSolver`], [`crate::fragments`]). [`LoadingReport::fragments`]
//! lists the pieces of the final lattice.
//!
//! # Determinism and resuming
//!
//! Every reduction is summed in a fixed block order, the smallest critical
//! displacement is taken with ties going to the lower (particle, stencil
//! bond), and a resumed run rebuilds the solver from the initial bonds and
//! replays the logged breaks before continuing from the checkpoint's unit
//! solution: results are bit-identical for any thread count and across an
//! interruption.

pub use super::params::{Avalanche, EventParams, TIE_TOLERANCE};
pub use super::report::EventRow;

use super::checkpoint::{Checkpoint, EventCheckpoint, Resume};
use super::driver::{Advanced, Increment, Step};
use super::grip::Grip;
use super::params::LoadingError;
use super::report::{HistoryRow, LoadingReport, Stop, Timing};
use crate::bc::Boundary;
use crate::failure::tracking::{Along, Tracker};
use crate::failure::{
    first_critical, BondLoad, BrokenBond, CrackPath, CriticalBond, FailureCriterion,
};
use crate::force::Model;
use crate::fragments::{Handling, Hold};
use crate::reduce::collect_in_order;
use crate::solver::statics::StaticSolver;
use crate::solver::SolveError;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::state::State;
use crate::strain::BondState;
use std::time::Instant;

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
    first: Option<CriticalBond>,
    /// Relative Krylov residual of the solve (NaN for a direct solve).
    residual: f64,
}

/// The event-driven scheme as a [`Step`] of the loading loop.
pub(crate) struct Events<'a, const D: usize> {
    model: &'a Model<D>,
    criterion: &'a dyn FailureCriterion,
    params: &'a EventParams,
    solver: StaticSolver<D>,
    grip: Grip,
    /// Unit prescribed field (zero on free components).
    uc1: Vec<Vector<D>>,
    zero_loads: Vec<Vector<D>>,
    /// Free part of the unit solution (the warm start).
    x: Vec<Vector<D>>,
    branch: Branch<D>,
    /// Applied displacement [m].
    delta: f64,
    /// What the last event did, for its history row: the reaction just
    /// before its breaks [N], bonds broken, avalanche, Krylov iterations.
    last: (f64, usize, bool, usize),
    all_bonds: usize,
    timing: Timing,
    /// Crack-direction tracking, when the crack paths are tracked.
    tracker: Option<Tracker>,
}

impl<'a, const D: usize> Events<'a, D>
where
    Dim<D>: Space<D>,
{
    /// The scheme on `state`'s bonds: fresh (the first solve made and
    /// recorded as row 0), or resumed from `resume` (its bonds replayed
    /// into `state` and the solver). Returns the step, the report so far and
    /// the first event to run.
    ///
    /// # Errors
    /// [`LoadingError::Invalid`] for bad parameters or a checkpoint of
    /// another scheme or scene, [`LoadingError::NoLoading`] without a
    /// nonzero rate, [`LoadingError::NotProportional`] for offsets, body
    /// forces or tractions, [`LoadingError::Solve`] when the first solve or
    /// its setup fails.
    pub(crate) fn new(
        model: &'a Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
        criterion: &'a dyn FailureCriterion,
        params: &'a EventParams,
        resume: Option<Checkpoint<D>>,
    ) -> Result<(Self, LoadingReport<D>, usize), LoadingError> {
        params.validate()?;
        let grip = Grip::new(bc).ok_or(LoadingError::NoLoading)?;
        check_proportional(bc)?;
        let n = model.len();
        let mut uc1 = vec![[0.0; D]; n];
        for p in bc.prescribed() {
            uc1[p.particle][p.component] = p.rate / grip.r_ref;
        }
        let t_setup = Instant::now();
        let (resume, tracks) = match resume {
            Some(c) => {
                let (c, e) = c.events(model, state)?;
                (Some((c, e.clone())), e.tracks)
            }
            None => (None, None),
        };
        let tracker = match &params.crack_path {
            CrackPath::Lattice if tracks.is_some() => {
                return Err(LoadingError::Invalid(tracks_mismatch(
                    "holds tracked crack paths, but this run's crack paths are the lattice's",
                )))
            }
            CrackPath::Lattice => None,
            CrackPath::Tracked(_) if resume.is_some() && tracks.is_none() => {
                return Err(LoadingError::Invalid(tracks_mismatch(
                    "holds no tracked crack paths, but this run tracks them",
                )))
            }
            CrackPath::Tracked(t) => Some(Tracker::new(t, &model.lattice, tracks)?),
        };
        let solver = StaticSolver::new(model, &state.bonds, bc.constrained(), &params.solver)?;
        let setup = t_setup.elapsed().as_secs_f64();
        let mut step = Self {
            model,
            criterion,
            params,
            solver,
            grip,
            uc1,
            zero_loads: vec![[0.0; D]; n],
            x: vec![[0.0; D]; n],
            branch: Branch {
                u: Vec::new(),
                strain: Vec::new(),
                force: Vec::new(),
                reaction: 0.0,
                energy: 0.0,
                first: None,
                residual: f64::NAN,
            },
            delta: 0.0,
            last: (0.0, 0, false, 0),
            all_bonds: model.lattice.bond_count(),
            timing: Timing {
                setup,
                ..Timing::default()
            },
            tracker,
        };
        let Some((c, e)) = resume else {
            let (branch, iterations) = step.solve()?;
            step.branch = branch;
            step.last = (0.0, 0, false, iterations);
            let mut report = LoadingReport::empty();
            report.steps = iterations;
            let row = step.event_row(0, state, 0.0);
            report.history.push(row);
            return Ok((step, report, 1));
        };
        // the hierarchy's levels, kernels and coarsest factorisation are
        // functions of the bond set alone, so one update with every logged
        // break gives the hierarchy the run had
        let todo = c.restore_bonds(model, state);
        step.break_bonds(&todo)?;
        step.x = e.unit;
        step.branch = step.branch_of(e.residual);
        step.delta = e.displacement;
        Ok((step, c.report, c.increment + 1))
    }

    /// Solves the unit load on the current bonds from the warm start `x`.
    fn solve(&mut self) -> Result<(Branch<D>, usize), SolveError> {
        let t = Instant::now();
        let rhs = self.solver.rhs(self.model, &self.uc1, &self.zero_loads)?;
        let info = self.solver.solve(self.model, &rhs, &mut self.x)?;
        self.timing.solve += t.elapsed().as_secs_f64();
        Ok((self.branch_of(info.krylov_residual), info.iterations))
    }

    /// Takes broken bonds into the solver.
    fn break_bonds(&mut self, broken: &[(usize, usize)]) -> Result<(), SolveError> {
        let t = Instant::now();
        let r = self.solver.break_bonds(self.model, broken);
        self.timing.update += t.elapsed().as_secs_f64();
        r
    }

    /// The branch of the current unit solution `x` (no solve).
    fn branch_of(&mut self, residual: f64) -> Branch<D> {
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
        if let Some(t) = &mut self.tracker {
            t.aim(&model.lattice, bonds, &strain);
        }
        let first = first_critical(model, bonds, &u, &strain, &self.scan_criterion());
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

    /// The criterion of the scans: the run's, confined to the tracked
    /// paths when they are tracked.
    fn scan_criterion(&self) -> Along<'_> {
        Along {
            inner: self.criterion,
            tracker: self.tracker.as_ref(),
        }
    }

    /// The history row of event `event` on the current branch at the
    /// applied displacement (row 0: the unbroken lattice at 0).
    fn event_row(&self, event: usize, state: &State<D>, dissipated: f64) -> HistoryRow {
        let branch = &self.branch;
        let delta = self.delta;
        let (reaction_before, broken_now, avalanche, iterations) = self.last;
        let reaction = delta * branch.reaction;
        let (critical_displacement, critical_reaction) = match branch.first {
            Some(c) => (c.factor, c.factor * branch.reaction),
            None => (f64::INFINITY, 0.0),
        };
        HistoryRow {
            increment: event,
            steps: iterations,
            displacement: delta,
            reaction,
            broken: self.all_bonds - state.bonds.intact_count(),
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

    /// `state` at the applied displacement on the current branch.
    fn write_state(&self, state: &mut State<D>) {
        let (branch, delta) = (&self.branch, self.delta);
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
}

impl<const D: usize> Step<D> for Events<'_, D>
where
    Dim<D>: Space<D>,
{
    fn advance(
        &mut self,
        event: usize,
        _bc: &mut Boundary<D>,
        state: &mut State<D>,
        report: &mut LoadingReport<D>,
        _stop_now: &mut dyn FnMut() -> bool,
    ) -> Advanced<D> {
        let model = self.model;
        if self.tracker.as_ref().is_some_and(|t| t.arrested()) {
            return Advanced::Stopped(Stop::Arrested);
        }
        let Some((at, found, avalanche)) = next_event(
            model,
            self.solver.bonds(),
            &self.branch,
            &self.scan_criterion(),
            self.params,
            self.delta,
        ) else {
            return Advanced::Stopped(Stop::NothingToBreak);
        };
        if let Some(t) = &mut self.tracker {
            t.advance(&model.lattice, &self.branch.strain, &found);
        }
        let reaction_before = at * self.branch.reaction;
        report.peak_reaction = report.peak_reaction.max(reaction_before);
        let pairs: Vec<(usize, usize)> = found.iter().map(|b| (b.particle, b.bond)).collect();
        for b in &found {
            state.bonds.break_bond(&model.lattice, b.particle, b.bond);
        }
        report.record(model, event, &found);
        self.delta = at;
        let solved = self.break_bonds(&pairs).and_then(|()| self.solve());
        let (next, iterations) = match solved {
            Ok(b) => b,
            Err(e) => return Advanced::Stopped(Stop::SolverFailed(e)),
        };
        self.branch = next;
        report.steps += iterations;
        self.last = (reaction_before, found.len(), avalanche, iterations);
        // the loop's snapshots and stop rules read the state
        self.write_state(state);
        Advanced::Done(Increment {
            displacement: at,
            reaction: at * self.branch.reaction,
            residual: self.branch.residual,
            broke: true,
        })
    }

    fn row(
        &self,
        event: usize,
        _at: &Increment,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Result<HistoryRow, Stop> {
        Ok(self.event_row(event, state, report.dissipated_energy))
    }

    fn checkpoint(
        &self,
        event: usize,
        state: &State<D>,
        report: &LoadingReport<D>,
    ) -> Checkpoint<D> {
        let scheme = Resume::Events(EventCheckpoint {
            displacement: self.delta,
            unit: self.x.clone(),
            residual: self.branch.residual,
            tracks: self.tracker.as_ref().map(|t| t.state().clone()),
        });
        Checkpoint::taken(event, report, state, scheme)
    }

    fn handling(&self, hold: Hold, particles: &[usize]) -> Handling {
        self.solver.handling(hold, particles)
    }

    fn finish(
        &mut self,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        report: &mut LoadingReport<D>,
    ) {
        report.timing = self.timing;
        report.fragments.coarse_pinned = self.solver.pinned_coarse();
        report.tracks = self.tracker.as_ref().map(|t| t.state().clone());
        self.write_state(state);
        // the prescribed values of the final applied displacement (they
        // start at zero, checked on construction): rate * delta / r_ref
        bc.advance(self.delta / self.grip.r_ref);
    }
}

/// The bonds an event breaks on `branch` at applied displacement `delta`
/// (the one before the event): the new applied displacement, the bonds
/// with their energies at it, and whether it is an avalanche. `None` when
/// no bond can break.
fn next_event<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    branch: &Branch<D>,
    criterion: &dyn FailureCriterion,
    params: &EventParams,
    delta: f64,
) -> Option<(f64, Vec<BrokenBond>, bool)>
where
    Dim<D>: Space<D>,
{
    let first = branch.first?;
    let broken = |c: &CriticalBond, at: f64| BrokenBond {
        particle: c.unit.particle,
        bond: c.unit.bond,
        partner: c.partner,
        energy: c.unit.energy * at * at * c.stored,
        stretch: c.unit.stretch * at,
    };
    if first.factor > delta {
        // stable: the branch holds up to the next critical displacement
        let at = first.factor;
        let mut out = vec![BrokenBond {
            energy: first.energy * first.stored,
            ..broken(&first, at)
        }];
        if params.group_tolerance > 0.0 {
            let limit = at * (1.0 + params.group_tolerance);
            out.extend(
                collect(model, bonds, branch, criterion, |c| c.factor <= limit)
                    .into_iter()
                    .filter(|c| {
                        (c.unit.particle, c.unit.bond) != (first.unit.particle, first.unit.bond)
                    })
                    .map(|c| broken(&c, at)),
            );
        }
        // one event, listed in (particle, stencil bond) order like every
        // breakage list: which of a tie the solve found first is round-off
        out.sort_by_key(|b| (b.particle, b.bond));
        return Some((at, out, false));
    }
    // avalanche: bonds the criterion breaks at the applied displacement
    let out = match params.avalanche {
        Avalanche::MostOverloaded => vec![broken(&first, delta)],
        Avalanche::AllOverloaded => collect(model, bonds, branch, criterion, |c| {
            criterion.breaks(&BondLoad {
                energy: c.unit.energy * delta * delta,
                stretch: c.unit.stretch * delta,
                ..c.unit
            })
        })
        .iter()
        .map(|c| broken(c, delta))
        .collect(),
    };
    // round-off can put the smallest critical displacement at the applied
    // one with no bond strictly above it: break that one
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
    bonds: &BondState<D>,
    branch: &Branch<D>,
    criterion: &dyn FailureCriterion,
    keep: impl Fn(&CriticalBond) -> bool + Sync,
) -> Vec<CriticalBond>
where
    Dim<D>: Space<D>,
{
    collect_in_order(model.len(), |i, found| {
        model.for_each_critical(bonds, &branch.u, &branch.strain, criterion, i, |c| {
            if keep(&c) {
                found.push(c);
            }
        });
    })
}

/// The error for a checkpoint whose crack paths do not match the run's.
fn tracks_mismatch(what: &str) -> crate::invalid::InvalidParameter {
    crate::invalid::InvalidParameter {
        parameter: crate::invalid::Parameter::CrackPath,
        value: f64::NAN,
        allowed: format!(
            "the checkpoint {what}: resume with the crack_path the run was started with"
        ),
    }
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
