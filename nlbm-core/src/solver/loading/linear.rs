//! The quasi-static scheme's static equilibrium
//! ([`Equilibrium::Static`](super::Equilibrium::Static)): with its bonds
//! fixed the lattice is linear, so an increment's equilibrium is one
//! linear solve of the current bonds under the advanced prescribed values
//! (and any body force), warm-started from the last equilibrium, and a
//! breakage round is one more solve after the solver has taken the broken
//! bonds in. There is no transient and no stepper: what the equilibrium
//! leaves is the solve's tolerance.
//!
//! The residual recorded is the relaxation schemes' measure
//! (`relaxation.rs`): the free force against the larger of the load, the
//! reactions and the run's peak reactions. A direct solve whose residual
//! exceeds [`SINGULAR_RESIDUAL`] is a singular system, as in
//! [`crate::solver::statics::solve`]. The stop hook is polled between
//! increments only: a solve is not interrupted. A piece the cracks cut
//! off is handled as in the event scheme: the solver holds a free piece at
//! rest ([`StaticSolver`]), and the report lists it.

use super::checkpoint::{Checkpoint, Resume, StaticCheckpoint};
use super::params::LoadingError;
use super::quasi_static::Equilibrate;
use super::relaxation::scaled;
use super::report::LoadingReport;
use crate::bc::Boundary;
use crate::failure::BrokenBond;
use crate::force::Model;
use crate::fragments::{Handling, Hold};
use crate::reduce::residual;
use crate::solver::statics::{
    fill_state, singular_direct, StaticParams, StaticSolver, SINGULAR_RESIDUAL,
};
use crate::solver::SolveError;
use crate::space::{Dim, Space, Vector};
use crate::state::State;

/// A static solver kept across the increments of one run.
pub(crate) struct StaticEquilibrium<const D: usize> {
    solver: StaticSolver<D>,
    /// Free part of the last equilibrium's displacement [m] (the warm
    /// start; zero on constrained components).
    x: Vec<Vector<D>>,
    /// The run's peak reaction norm [N/m^3] (the residual's scale).
    peak_norm: f64,
    /// Solves so far (the step count of a divergence report).
    solves: usize,
}

impl<const D: usize> StaticEquilibrium<D>
where
    Dim<D>: Space<D>,
{
    /// The solver on `state`'s bonds, fresh or resumed from `resume`
    /// (whose bonds and prescribed values it restores into `state` and
    /// `bc`, and whose last equilibrium it writes into `state`): the
    /// method, the report so far and the first increment to run.
    ///
    /// # Errors
    /// [`LoadingError::Invalid`] for bad parameters or a checkpoint of
    /// another scheme or scene; [`LoadingError::Solve`] when the solver
    /// cannot be set up.
    pub(crate) fn new(
        model: &Model<D>,
        bc: &mut Boundary<D>,
        state: &mut State<D>,
        params: &StaticParams,
        resume: Option<Checkpoint<D>>,
    ) -> Result<(Self, LoadingReport<D>, usize), LoadingError> {
        params.validate()?;
        let solver = StaticSolver::new(model, &state.bonds, bc.constrained(), params)?;
        let mut eq = Self {
            solver,
            x: vec![[0.0; D]; model.len()],
            peak_norm: 0.0,
            solves: 0,
        };
        let Some(c) = resume else {
            return Ok((eq, LoadingReport::empty(), 1));
        };
        let (c, s) = c.statics(model, state)?;
        // the backend is a function of the bond set: one update with every
        // logged break gives the one the run had
        let todo = c.restore_loading(model, bc, state);
        eq.solver.break_bonds(model, &todo)?;
        eq.x = s.free;
        eq.peak_norm = s.peak_norm;
        let mut uc = vec![[0.0; D]; model.len()];
        bc.impose(&mut uc);
        fill_state(model, state, &mut eq.solver, &uc, &eq.x);
        Ok((eq, c.report, c.increment + 1))
    }
}

impl<const D: usize> Equilibrate<D> for StaticEquilibrium<D>
where
    Dim<D>: Space<D>,
{
    fn equilibrate(
        &mut self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
        steps: &mut usize,
        _fresh: bool,
        _stop_now: &mut dyn FnMut() -> bool,
    ) -> Result<Option<f64>, SolveError> {
        let mut uc = vec![[0.0; D]; model.len()];
        bc.impose(&mut uc);
        let rhs = self.solver.rhs(model, &uc, bc.body_forces())?;
        self.solves += 1;
        let run = self.solver.solve(model, &rhs, &mut self.x)?;
        *steps += run.iterations;
        fill_state(model, state, &mut self.solver, &uc, &self.x);
        let r = residual(&state.force, bc.body_forces(), bc.constrained());
        let reaction = r.reaction2.sqrt();
        let rel = scaled(
            r.free2.sqrt(),
            r.load2.sqrt(),
            reaction,
            r.relative(),
            self.peak_norm,
        );
        if self.solver.backend().is_direct() && (rel.is_nan() || rel > SINGULAR_RESIDUAL) {
            return Err(singular_direct(rel));
        }
        self.peak_norm = self.peak_norm.max(reaction);
        Ok(Some(rel))
    }

    fn broke(&mut self, model: &Model<D>, broken: &[BrokenBond]) -> Result<(), SolveError> {
        let pairs: Vec<(usize, usize)> = broken.iter().map(|b| (b.particle, b.bond)).collect();
        self.solver.break_bonds(model, &pairs)
    }

    fn overflowed(&self, model: &Model<D>, state: &State<D>, what: &str) -> SolveError {
        let p = crate::solver::adr::largest_force(&state.force);
        crate::solver::adr::diverged(model, self.solves, p, &format!("the {what} is not finite"))
    }

    fn handling(&self, hold: Hold, particles: &[usize]) -> Handling {
        self.solver.handling(hold, particles)
    }

    fn finish(&self, report: &mut LoadingReport<D>) {
        report.fragments.coarse_pinned = self.solver.pinned_coarse();
    }

    fn save(&self, _state: &State<D>, _in_progress: Option<usize>) -> Resume<D> {
        Resume::Static(StaticCheckpoint {
            free: self.x.clone(),
            peak_norm: self.peak_norm,
        })
    }
}
