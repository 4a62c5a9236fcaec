//! Static solve of the linear lattice, `K u = b` with the prescribed
//! components eliminated, for the paper's tangential form (non-symmetric
//! `K`) or the variational one (symmetric positive definite `K`,
//! [`crate::variational`]): the solve of an elastic scene, and each
//! solve of the event-driven loading scheme ([`super::events`]).
//!
//! A [`StaticSolver`] solves through a linear backend
//! ([`super::backend::LinearBackend`]); [`Method`] picks a built-in one:
//! - [`Method::Cg`]: preconditioned conjugate gradients, matrix-free (each
//!   operator application is one force evaluation), variational form only;
//! - [`Method::BiCgStab`]: BiCGSTAB, matrix-free, either form;
//! - [`Method::Direct`]: the stiffness probed from the force kernel
//!   ([`super::stiffness`]) and factored by faer: sparse Cholesky for the
//!   variational form, sparse LU for the paper's. Memory grows with the
//!   fill-in: 2D and small 3D lattices.
//!
//! [`StaticSolver::with_backend`] takes any other.
//!
//! Preconditioners ([`Preconditioner`]): none, Jacobi, or geometric
//! multigrid on the lattice hierarchy ([`super::multigrid`]), one V-cycle
//! per application.
//!
//! Boundary conditions come from [`Boundary`]: fixed and prescribed
//! components are eliminated (`K_ff u_f = b_f - K_fc u_c`), body forces and
//! tractions are the right-hand side. The Krylov methods stop when
//! `|b_f - K_ff u_f| <= tolerance |b_f - K_fc u_c|`; the returned
//! [`StaticInfo::residual`] is the relative residual as
//! [`super::adr`] measures it, recomputed from the final displacement (for
//! traction loading it is at most the Krylov one, as its denominator
//! `max(|b|, |reactions|)` is at least `|b_f|`).

use super::backend::{Direct, Krylov, KrylovMethod, KrylovSettings, LinearBackend};
pub use super::backend::{LinearSolve, Preconditioner};
use super::multigrid::{CoarseOperator, Smoother};
use super::operator::{Form, Operator};
use super::SolveError;
use crate::bc::Boundary;
use crate::error::InvalidParameter;
use crate::force::Model;
use crate::fragments::{free, Handling, Hold};
use crate::reduce::residual;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::state::State;
use crate::strain::BondState;
use std::time::Instant;

/// A relative residual above this after a direct solve means `K_ff` was
/// singular or so ill-conditioned that the answer is not a solution:
/// sparse LU with partial pivoting factors a singular `K_ff` without
/// complaint (round-off pivots), the residual of its answer tells.
pub const SINGULAR_RESIDUAL: f64 = 1e-6;

/// The built-in linear backend ([`StaticParams::backend`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Preconditioned conjugate gradients (variational form only).
    Cg,
    /// Preconditioned BiCGSTAB (either form).
    BiCgStab,
    /// Sparse Cholesky (variational) or sparse LU (paper) of the probed
    /// stiffness.
    Direct,
}

/// Parameters of a static solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticParams {
    /// Tangential form.
    pub form: Form,
    /// Linear solver.
    pub method: Method,
    /// Preconditioner (Krylov methods).
    pub preconditioner: Preconditioner,
    /// Stop at this relative Krylov residual [-].
    pub tolerance: f64,
    /// Give up after this many Krylov iterations.
    pub max_iterations: usize,
    /// Multigrid smoother.
    pub smoother: Smoother,
    /// Coarsen until a level has at most this many particles; it is then
    /// factored.
    pub coarsest: usize,
    /// The multigrid coarse levels' operators.
    pub coarse_operator: CoarseOperator,
}

impl Default for StaticParams {
    fn default() -> Self {
        Self {
            form: Form::Variational,
            method: Method::Cg,
            preconditioner: Preconditioner::Multigrid,
            tolerance: 1e-8,
            max_iterations: 2000,
            smoother: Smoother { degree: 3 },
            coarsest: 200,
            coarse_operator: CoarseOperator::Rediscretised,
        }
    }
}

impl StaticParams {
    /// Multigrid-preconditioned Krylov solves of `form` to the relative
    /// residual `tolerance` [-]: conjugate gradients for the symmetric
    /// variational form, BiCGSTAB for the paper's; the other fields at
    /// their defaults.
    pub fn krylov(form: Form, tolerance: f64) -> Self {
        Self {
            form,
            method: if form.is_symmetric() {
                Method::Cg
            } else {
                Method::BiCgStab
            },
            preconditioner: Preconditioner::Multigrid,
            tolerance,
            ..Self::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range or the
    /// combination that is not supported.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.krylov_settings().validate(self.form)
    }

    /// The settings of the built-in Krylov backend (for [`Method::Direct`],
    /// those it would have with BiCGSTAB).
    fn krylov_settings(&self) -> KrylovSettings {
        KrylovSettings {
            method: if self.method == Method::Cg {
                KrylovMethod::Cg
            } else {
                KrylovMethod::BiCgStab
            },
            preconditioner: self.preconditioner,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            smoother: self.smoother,
            coarsest: self.coarsest,
            coarse_operator: self.coarse_operator,
        }
    }

    /// The built-in backend of [`StaticParams::method`] for `model` with
    /// bond state `bonds` and the constraint masks `cons`.
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for bad parameters; [`SolveError::Singular`]
    /// when the coarsest multigrid level cannot be factored.
    pub fn backend<const D: usize>(
        &self,
        model: &Model<D>,
        bonds: &BondState<D>,
        cons: &[u8],
    ) -> Result<Box<dyn LinearBackend<D>>, SolveError>
    where
        Dim<D>: Space<D>,
    {
        self.validate()?;
        let op = Operator::new(model, bonds, cons, self.form);
        Ok(match self.method {
            Method::Direct => Box::new(Direct::new(op)),
            Method::Cg | Method::BiCgStab => {
                Box::new(Krylov::new(model, op, self.krylov_settings())?)
            }
        })
    }
}

/// What a static solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticInfo {
    /// Free degrees of freedom.
    pub unknowns: usize,
    /// Krylov iterations (0 for a direct solve).
    pub iterations: usize,
    /// Final `|b_f - K_ff u_f| / |b_f - K_fc u_c|` [-].
    pub krylov_residual: f64,
    /// Relative residual as ADR measures it, from the final forces [-].
    pub residual: f64,
    /// Particles per multigrid level, finest first (one entry without
    /// multigrid).
    pub levels: Vec<usize>,
    /// Nonzeros of the assembled matrix (0 for a matrix-free backend).
    pub nonzeros: usize,
    /// Wall time of the setup (hierarchy, coarse or direct factorisation) [s].
    pub setup_seconds: f64,
    /// Wall time of the iteration or the triangular solves [s].
    pub solve_seconds: f64,
    /// Krylov relative residual after every iteration.
    pub history: Vec<f64>,
}

/// A static solver kept across solves of one lattice whose bonds only
/// break: its backend (the multigrid hierarchy, the factorisation) is built
/// once and brought up to date by [`StaticSolver::break_bonds`], and each
/// solve starts from the solution it is given (a warm start). [`solve`] is
/// one use of it; the event-driven loading scheme ([`super::events`])
/// another.
///
/// # Free fragments
///
/// A crack can cut a piece off the lattice that no constraint holds (a
/// corner cut off by two cracks that meet, an island between two, a
/// particle whose bonds all broke). It has no stiffness against its rigid
/// motions. Before every right-hand side after the bonds changed
/// ([`StaticSolver::rhs`]), the solver finds the pieces with no
/// constrained component ([`crate::fragments::free`]) that no load
/// reaches (no body force or traction on any of their particles; no bond
/// joins them to the rest), holds each at rest and drops
/// it from the solve ([`LinearBackend::hold_at_rest`]): its components
/// become constrained at zero, so its displacement, strain and force stay
/// zero (an unloaded piece at rest is an equilibrium of it) and it takes no
/// unknown. The equations of the rest of the lattice do not change: the
/// piece shares no bond with it. The rigid position of a free piece is not
/// determined by statics; the rest position is the one choice that needs
/// no history. Every other unheld piece stays in the solve: a loaded free
/// body (self-equilibrated tractions on an unconstrained block), and a
/// piece some constraint holds in part
/// ([`Hold::Partial`]: one pinned
/// particle it can turn about). Its free rigid motions stretch no bond,
/// so the equations are consistent when its loads balance, and the Krylov
/// methods solve them (the multigrid coarsest level pins such pieces when
/// it cannot factor them, [`super::multigrid`]).
pub struct StaticSolver<const D: usize> {
    backend: Box<dyn LinearBackend<D>>,
    /// The pieces held at rest, each as it was when it was dropped.
    held: Vec<Vec<usize>>,
    /// Whether the bonds changed since the last search for free pieces.
    search: bool,
}

impl<const D: usize> StaticSolver<D>
where
    Dim<D>: Space<D>,
{
    /// Prepares the solves of `model` with bond state `bonds` and the
    /// constraint masks `cons` (bit `d`: component `d` prescribed) on the
    /// built-in backend of `params` ([`StaticParams::backend`]).
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for bad parameters; [`SolveError::Singular`]
    /// when the coarsest multigrid level cannot be factored.
    pub fn new(
        model: &Model<D>,
        bonds: &BondState<D>,
        cons: &[u8],
        params: &StaticParams,
    ) -> Result<Self, SolveError> {
        params.backend(model, bonds, cons).map(Self::with_backend)
    }

    /// Solves through `backend`, whose operator holds the bond state and
    /// the constraint masks.
    pub fn with_backend(backend: Box<dyn LinearBackend<D>>) -> Self {
        Self {
            backend,
            held: Vec::new(),
            search: true,
        }
    }

    /// The free pieces held at rest so far (type docs; none when the
    /// backend keeps them in its solve), each as it was
    /// when it was dropped (a held piece that splits later stays one
    /// entry), in the order they were found.
    pub fn held_fragments(&self) -> &[Vec<usize>] {
        &self.held
    }

    /// What the solver did with the piece `particles` of the current bonds
    /// that the constraints hold as `hold`: a free piece is held at rest
    /// when its backend could drop it, every other piece stays in the
    /// solve (type docs).
    pub fn handling(&self, hold: Hold, particles: &[usize]) -> Handling {
        // a held piece may have split since: look for its first particle
        let held = hold == Hold::Free
            && self
                .held_fragments()
                .iter()
                .any(|h| h.binary_search(&particles[0]).is_ok());
        if held {
            Handling::HeldAtRest
        } else {
            Handling::InSolve
        }
    }

    /// Coarse particles its multigrid coarsest level pins
    /// ([`LinearBackend::pinned_coarse`]).
    pub fn pinned_coarse(&self) -> usize {
        self.backend.pinned_coarse()
    }

    /// Holds every free piece of the current bonds that no load of `loads`
    /// [N/m^3] reaches at rest (type docs), once after the bonds changed.
    fn hold_free_pieces(
        &mut self,
        model: &Model<D>,
        loads: &[Vector<D>],
    ) -> Result<(), SolveError> {
        if !self.search {
            return Ok(());
        }
        let op = self.backend.operator();
        let unloaded: Vec<Vec<usize>> = free(&model.lattice, op.bonds().intact(), op.constraints())
            .into_iter()
            .filter(|p| p.iter().all(|&i| loads[i] == [0.0; D]))
            .collect();
        for piece in unloaded {
            if self.backend.hold_at_rest(model, &piece)? {
                self.held.push(piece);
            }
        }
        self.search = false;
        Ok(())
    }

    /// Its backend.
    pub fn backend(&self) -> &dyn LinearBackend<D> {
        &*self.backend
    }

    /// Free degrees of freedom.
    pub fn unknowns(&self) -> usize {
        self.backend.operator().dofs().unknowns()
    }

    /// Particles per multigrid level, finest first (one entry without
    /// multigrid).
    pub fn levels(&self) -> Vec<usize> {
        self.backend.levels()
    }

    /// The solver's bond state.
    pub fn bonds(&self) -> &BondState<D> {
        self.backend.operator().bonds()
    }

    /// Takes in bonds broken since the solver was built: `broken` as
    /// (particle, stencil bond), each broken in the caller's bond state
    /// too. Bonds already broken here are skipped.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the backend cannot be brought up to
    /// date (the coarsest multigrid level cannot be refactored).
    pub fn break_bonds(
        &mut self,
        model: &Model<D>,
        broken: &[(usize, usize)],
    ) -> Result<(), SolveError> {
        self.search = true;
        self.backend.break_bonds(model, broken)
    }

    /// Internal force density [N/m^3] of the solver's bond state and
    /// tangential form for displacements `u` [m]; [`StaticSolver::strain`]
    /// then holds the particle strains.
    pub fn forces(&mut self, model: &Model<D>, u: &[Vector<D>], f: &mut [Vector<D>]) {
        self.backend.operator_mut().forces(model, u, f);
    }

    /// Particle strains [-] of displacements `u` [m], which must be those
    /// of the last [`StaticSolver::forces`] call: the kernel's own strains
    /// (the least-squares strain; for a lattice without tangential bonds the
    /// kernel skips them and they are computed here).
    pub fn strain(&self, model: &Model<D>, u: &[Vector<D>]) -> Vec<Tensor<D>> {
        if model.uses_strain() {
            self.backend.operator().strain().to_vec()
        } else {
            let mut eps = vec![[[0.0; D]; D]; model.len()];
            crate::strain::compute_strain(&model.lattice, self.bonds(), u, &mut eps);
            eps
        }
    }

    /// The right-hand side `b_f - K_fc u_c` on the free components (zero on
    /// the constrained ones) for the prescribed field `uc` [m] (zero on free
    /// components) and body force density `loads` [N/m^3]: from the
    /// constrained entries of the backend's matrix when it solves on one
    /// ([`LinearBackend::matrix`]), from the forces of `uc` otherwise.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the backend's factorisation, which it
    /// needs for the constrained columns, fails.
    pub fn rhs(
        &mut self,
        model: &Model<D>,
        uc: &[Vector<D>],
        loads: &[Vector<D>],
    ) -> Result<Vec<Vector<D>>, SolveError> {
        let n = model.len();
        self.hold_free_pieces(model, loads)?;
        self.backend.prepare(model)?;
        if let Some(k) = self.backend.matrix() {
            // summed in probing order, the order of the factored entries
            let dofs = self.backend.operator().dofs();
            let mut b = dofs.to_unknowns(loads);
            for e in k.constrained_entries() {
                b[e.row] -= e.value * uc[e.particle][e.component];
            }
            let mut out = vec![[0.0; D]; n];
            dofs.to_field(&b, &mut out);
            return Ok(out);
        }
        let mut f0 = vec![[0.0; D]; n];
        self.forces(model, uc, &mut f0);
        let cons = self.backend.operator().constraints();
        Ok((0..n)
            .map(|i| {
                std::array::from_fn(|d| {
                    if cons[i] >> d & 1 == 1 {
                        0.0
                    } else {
                        loads[i][d] + f0[i][d]
                    }
                })
            })
            .collect())
    }

    /// Solves `K_ff x = rhs` on the free components, starting from `x`
    /// (constrained components must be, and stay, zero).
    ///
    /// # Errors
    /// [`SolveError::NoConvergence`] when the Krylov method does not reach
    /// the tolerance in `max_iterations` (`x`: the last iterate);
    /// [`SolveError::Singular`] for a Krylov breakdown or a failed
    /// factorisation; [`SolveError::Diverged`] for a non-finite solution.
    pub fn solve(
        &mut self,
        model: &Model<D>,
        rhs: &[Vector<D>],
        x: &mut [Vector<D>],
    ) -> Result<LinearSolve, SolveError> {
        let t0 = Instant::now();
        // a piece dropped since the caller's last solve (by the right-hand
        // side before it) takes no unknown: its warm start goes too
        for &i in self.held.iter().flatten() {
            x[i] = [0.0; D];
        }
        self.backend.prepare(model)?;
        let setup_seconds = t0.elapsed().as_secs_f64();
        let mut out = self.backend.solve(model, rhs, x)?;
        out.setup_seconds += setup_seconds;
        for (i, xi) in x.iter().enumerate() {
            if xi.iter().any(|v| !v.is_finite()) {
                return Err(SolveError::Diverged {
                    step: out.iterations,
                    particle: i,
                    position: model.lattice.position(i).to_vec(),
                    reason: "non-finite displacement from the linear solve".into(),
                });
            }
        }
        Ok(out)
    }
}

/// Solves for the equilibrium displacement of the current bond state in
/// tangential form `params.form` and writes it into `state.u` (prescribed
/// values imposed); `state.force` and `state.strain` receive that form's
/// forces and strains, `state.v` is zeroed.
///
/// # Errors
/// [`SolveError::Invalid`] for bad parameters;
/// [`SolveError::NoConvergence`] when the Krylov method does not reach the
/// tolerance in `max_iterations` (state: the last iterate);
/// [`SolveError::Singular`] when the system is singular or not positive
/// definite (a CG or BiCGSTAB breakdown, a failed factorisation, or a
/// direct solution with residual above 1e-6; state unchanged);
/// [`SolveError::Diverged`] for a non-finite solution.
pub fn solve<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    params: &StaticParams,
) -> Result<StaticInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    let t0 = Instant::now();
    let solver = StaticSolver::new(model, &state.bonds, bc.constrained(), params)?;
    solve_from(t0, model, bc, state, solver)
}

/// [`solve`] through `backend`, which must have been built for `model`,
/// the bond state `state.bonds` and the constraints of `bc`.
///
/// # Errors
/// [`SolveError::Invalid`] when the backend's constraint masks are not
/// those of `bc`; otherwise as [`solve`], the direct-solution check for a
/// backend that says it is direct ([`LinearBackend::is_direct`]).
pub fn solve_with_backend<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    backend: Box<dyn LinearBackend<D>>,
) -> Result<StaticInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    if backend.operator().constraints() != bc.constrained() {
        return Err(SolveError::Invalid(InvalidParameter {
            parameter: crate::invalid::Parameter::StaticBackend,
            value: f64::NAN,
            allowed: "a backend whose operator was built with the constraint masks of the \
                      boundary conditions (Boundary::constrained)"
                .into(),
        }));
    }
    solve_from(
        Instant::now(),
        model,
        bc,
        state,
        StaticSolver::with_backend(backend),
    )
}

/// [`solve`] with `solver`, its clock started at `t0`.
fn solve_from<const D: usize>(
    t0: Instant,
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    mut solver: StaticSolver<D>,
) -> Result<StaticInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    // prescribed part of u and the right-hand side b_f - K_fc u_c
    let mut uc = vec![[0.0; D]; n];
    bc.impose(&mut uc);
    let rhs = solver.rhs(model, &uc, bc.body_forces())?;
    let mut setup = t0.elapsed().as_secs_f64();
    let mut x = vec![[0.0; D]; n];
    let run = match solver.solve(model, &rhs, &mut x) {
        Ok(run) => run,
        Err(e @ SolveError::NoConvergence { .. }) => {
            write_state(model, bc, state, &mut solver, &uc, &x);
            return Err(e);
        }
        Err(e) => return Err(e),
    };
    setup += run.setup_seconds;
    let t_solve = t0.elapsed().as_secs_f64() - setup;
    let u_before = state.u.clone();
    let res = write_state(model, bc, state, &mut solver, &uc, &x);
    if solver.backend.is_direct() && (res.is_nan() || res > SINGULAR_RESIDUAL) {
        state.u = u_before;
        state.update_fields(model);
        return Err(singular_direct(res));
    }
    let nonzeros = solver.backend.matrix().map_or(0, |k| k.nonzeros());
    Ok(StaticInfo {
        unknowns: solver.unknowns(),
        iterations: run.iterations,
        krylov_residual: run.krylov_residual,
        residual: res,
        levels: solver.levels(),
        nonzeros,
        setup_seconds: setup,
        solve_seconds: t_solve,
        history: run.history,
    })
}

/// The error of a direct solution whose relative residual `res` [-] is
/// above [`SINGULAR_RESIDUAL`]: the system is singular.
pub(crate) fn singular_direct(res: f64) -> SolveError {
    SolveError::Singular {
        detail: format!(
            "relative residual of the direct solution is {res:e}, above {SINGULAR_RESIDUAL:e}"
        ),
    }
}

/// `u = u_c + x`, forces and strains of the solver's form into the state;
/// returns the ADR-style relative residual.
fn write_state<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    solver: &mut StaticSolver<D>,
    uc: &[Vector<D>],
    x: &[Vector<D>],
) -> f64
where
    Dim<D>: Space<D>,
{
    fill_state(model, state, solver, uc, x);
    residual(&state.force, bc.body_forces(), bc.constrained()).relative()
}

/// `u = u_c + x` [m] into the state, `v` zeroed, and the forces and
/// strains of the solver's form.
pub(crate) fn fill_state<const D: usize>(
    model: &Model<D>,
    state: &mut State<D>,
    solver: &mut StaticSolver<D>,
    uc: &[Vector<D>],
    x: &[Vector<D>],
) where
    Dim<D>: Space<D>,
{
    for i in 0..model.len() {
        for d in 0..D {
            state.u[i][d] = uc[i][d] + x[i][d];
        }
    }
    state.v.iter_mut().for_each(|v| *v = [0.0; D]);
    solver.forces(model, &state.u, &mut state.force);
    if model.uses_strain() {
        state
            .strain
            .copy_from_slice(solver.backend.operator().strain());
    } else {
        crate::strain::compute_strain(&model.lattice, &state.bonds, &state.u, &mut state.strain);
    }
}
