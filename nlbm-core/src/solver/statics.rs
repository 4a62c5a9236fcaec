//! Static solve of the linear elastic lattice, `K u = b` with the
//! prescribed components eliminated, for the paper's tangential form
//! (non-symmetric `K`) or the variational one (symmetric positive definite
//! `K`, [`crate::variational`]).
//!
//! Methods ([`Method`]):
//! - [`Method::Cg`]: preconditioned conjugate gradients, matrix-free (each
//!   operator application is one force evaluation), variational form only;
//! - [`Method::BiCgStab`]: BiCGSTAB, matrix-free, either form;
//! - [`Method::Direct`]: the stiffness probed from the force kernel
//!   ([`super::stiffness`]) and factored by faer: sparse Cholesky for the
//!   variational form, sparse LU for the paper's. Memory grows with the
//!   fill-in: 2D and small 3D lattices.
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
//!
//! Relaxation ([`super::adr`]) stays the default solver everywhere; this
//! one is for elastic scenes.

use super::krylov::{bicgstab, cg, KrylovFailure, System};
use super::multigrid::{Hierarchy, Kind, Level, Smoother};
use super::sparse::{assemble, Assembled, Factor, FreeDofs};
use super::{residual, SolveError};
use crate::bc::Boundary;
use crate::error::InvalidParameter;
use crate::force::Model;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::stability::TangentialForm;
use crate::state::State;
use crate::strain::BondState;
use crate::variational::VariationalForces;
use std::time::Instant;

/// A relative residual above this after a direct solve means `K_ff` was
/// singular or so ill-conditioned that the answer is not a solution:
/// sparse LU with partial pivoting factors a singular `K_ff` without
/// complaint (round-off pivots), the residual of its answer tells.
pub(crate) const SINGULAR_RESIDUAL: f64 = 1e-6;

/// The force kernel of one tangential form.
pub(crate) enum Kernel<const D: usize> {
    /// [`Model::internal_forces`], with its strain scratch.
    Paper(Vec<Tensor<D>>),
    /// [`VariationalForces`].
    Variational(VariationalForces<D>),
}

impl<const D: usize> Kernel<D>
where
    Dim<D>: Space<D>,
{
    /// `form` must be Paper or Variational (checked by [`StaticParams::validate`]).
    pub fn new(model: &Model<D>, bonds: &BondState<D>, form: TangentialForm) -> Self {
        match form {
            TangentialForm::Variational => Self::Variational(VariationalForces::new(model, bonds)),
            _ => Self::Paper(vec![[[0.0; D]; D]; model.len()]),
        }
    }

    /// Internal force density [N/m^3] for displacements `u` [m].
    pub fn forces(
        &mut self,
        model: &Model<D>,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        f: &mut [Vector<D>],
    ) {
        match self {
            Self::Paper(eps) => model.internal_forces(bonds, u, eps, f),
            Self::Variational(v) => v.forces(model, bonds, u, f),
        }
    }

    /// Grid steps along each axis within which displacements move the
    /// force on a particle (see [`for_each_entry_of`]).
    pub fn reach(&self) -> usize {
        match self {
            Self::Paper(_) => 2,
            Self::Variational(_) => 3,
        }
    }

    fn strain(&self) -> &[Tensor<D>] {
        match self {
            Self::Paper(eps) => eps,
            Self::Variational(v) => v.strain(),
        }
    }
}

/// The linear solver.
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

/// The preconditioner of the Krylov methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preconditioner {
    /// None.
    Identity,
    /// The inverse diagonal of the pairwise-spring stiffness (a proxy of
    /// `diag K`).
    Jacobi,
    /// One geometric multigrid V-cycle ([`super::multigrid`]).
    Multigrid,
}

/// Parameters of a static solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticParams {
    /// Tangential form: [`TangentialForm::Paper`] or
    /// [`TangentialForm::Variational`].
    pub form: TangentialForm,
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
}

impl Default for StaticParams {
    fn default() -> Self {
        Self {
            form: TangentialForm::Variational,
            method: Method::Cg,
            preconditioner: Preconditioner::Multigrid,
            tolerance: 1e-8,
            max_iterations: 2000,
            smoother: Smoother { degree: 3 },
            coarsest: 200,
        }
    }
}

impl StaticParams {
    /// Multigrid-preconditioned Krylov solves of `form` to the relative
    /// residual `tolerance` [-]: conjugate gradients for the symmetric
    /// variational form, BiCGSTAB for the paper's (or the pairwise) form;
    /// the other fields at their defaults.
    pub fn krylov(form: TangentialForm, tolerance: f64) -> Self {
        Self {
            form,
            method: if form == TangentialForm::Variational {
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
        InvalidParameter::positive(
            crate::invalid::Parameter::StaticTolerance,
            self.tolerance,
            "-",
        )?;
        if self.form == TangentialForm::Pairwise {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::StaticForm,
                value: f64::NAN,
                allowed: "Paper or Variational (the pairwise form has no force kernel)".into(),
            });
        }
        if self.method == Method::Cg && self.form == TangentialForm::Paper {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::StaticMethod,
                value: f64::NAN,
                allowed: "conjugate gradients need a symmetric stiffness: use the \
                          variational form, or BiCGSTAB / Direct for the paper's"
                    .into(),
            });
        }
        if self.max_iterations == 0 {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::StaticMaxIterations,
                value: 0.0,
                allowed: ">= 1".into(),
            });
        }
        if self.smoother.degree == 0 {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::StaticSmootherDegree,
                value: 0.0,
                allowed: ">= 1".into(),
            });
        }
        if self.coarsest == 0 {
            return Err(InvalidParameter {
                parameter: crate::invalid::Parameter::StaticCoarsest,
                value: 0.0,
                allowed: ">= 1 particle".into(),
            });
        }
        Ok(())
    }
}

/// What a static solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticInfo {
    /// Free degrees of freedom.
    pub unknowns: usize,
    /// Krylov iterations (0 for [`Method::Direct`]).
    pub iterations: usize,
    /// Final `|b_f - K_ff u_f| / |b_f - K_fc u_c|` [-].
    pub krylov_residual: f64,
    /// Relative residual as ADR measures it, from the final forces [-].
    pub residual: f64,
    /// Particles per multigrid level, finest first (one entry without
    /// multigrid).
    pub levels: Vec<usize>,
    /// Nonzeros of the factored matrix ([`Method::Direct`]; 0 otherwise).
    pub nonzeros: usize,
    /// Wall time of the setup (hierarchy, coarse or direct factorisation) [s].
    pub setup_seconds: f64,
    /// Wall time of the iteration or the triangular solves [s].
    pub solve_seconds: f64,
    /// Krylov relative residual after every iteration.
    pub history: Vec<f64>,
}

/// The finest level seen as a [`System`].
struct Fine<const D: usize> {
    h: Hierarchy<D>,
}

impl<const D: usize> System<D> for Fine<D>
where
    Dim<D>: Space<D>,
{
    fn apply(&mut self, x: &[Vector<D>], y: &mut [Vector<D>]) {
        self.h.levels[0].apply(x, y);
    }
    fn precondition(&mut self, r: &[Vector<D>], z: &mut [Vector<D>]) {
        self.h.precondition(r, z);
    }
}

/// How a [`StaticSolver`] solves: a Krylov method over the hierarchy (whose
/// finest level holds the bond state and the kernel), or the factored
/// stiffness.
enum Engine<const D: usize> {
    Krylov(Box<Fine<D>>),
    Direct(Box<DirectEngine<D>>),
}

/// The direct method's bond state, kernel and factorisation (refactored
/// lazily after bonds break).
struct DirectEngine<const D: usize> {
    bonds: BondState<D>,
    kernel: Kernel<D>,
    assembled: Option<(Assembled, Factor)>,
}

/// One linear solve of a [`StaticSolver`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSolve {
    /// Krylov iterations (0 for [`Method::Direct`]).
    pub iterations: usize,
    /// Final `|b_f - K_ff x| / |b_f|` (NaN for [`Method::Direct`]) [-].
    pub krylov_residual: f64,
    /// Krylov relative residual after every iteration.
    pub history: Vec<f64>,
    /// Wall time of a (re)factorisation this solve needed [s].
    pub setup_seconds: f64,
}

/// A static solver kept across solves of one lattice whose bonds only
/// break: the multigrid hierarchy (or the factorisation) is built once and
/// brought up to date by [`StaticSolver::break_bonds`], and each solve
/// starts from the solution it is given (a warm start). [`solve`] is one
/// use of it; the event-driven loading scheme
/// ([`super::events`]) another.
pub struct StaticSolver<const D: usize> {
    params: StaticParams,
    cons: Vec<u8>,
    dofs: FreeDofs<D>,
    engine: Engine<D>,
    levels: Vec<usize>,
}

impl<const D: usize> StaticSolver<D>
where
    Dim<D>: Space<D>,
{
    /// Prepares the solves of `model` with bond state `bonds` and the
    /// constraint masks `cons` (bit `d`: component `d` prescribed).
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for bad parameters; [`SolveError::Singular`]
    /// when a factorisation (the coarsest level, or the whole stiffness for
    /// [`Method::Direct`]) fails.
    pub fn new(
        model: &Model<D>,
        bonds: &BondState<D>,
        cons: &[u8],
        params: &StaticParams,
    ) -> Result<Self, SolveError> {
        params.validate()?;
        let dofs = FreeDofs::new(cons);
        let (engine, levels) = match params.method {
            Method::Direct => (
                Engine::Direct(Box::new(DirectEngine {
                    bonds: bonds.clone(),
                    kernel: Kernel::new(model, bonds, params.form),
                    assembled: None,
                })),
                vec![model.len()],
            ),
            Method::Cg | Method::BiCgStab => {
                let fine = Level::new(model.clone(), bonds.clone(), params.form, cons.to_vec());
                let kind = match params.preconditioner {
                    Preconditioner::Identity => Kind::Identity,
                    Preconditioner::Jacobi => Kind::Jacobi,
                    Preconditioner::Multigrid => Kind::Multigrid,
                };
                let h = Hierarchy::new(fine, params.form, kind, params.smoother, params.coarsest)?;
                let levels = h.sizes();
                (Engine::Krylov(Box::new(Fine { h })), levels)
            }
        };
        Ok(Self {
            params: params.clone(),
            cons: cons.to_vec(),
            dofs,
            engine,
            levels,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &StaticParams {
        &self.params
    }

    /// Free degrees of freedom.
    pub fn unknowns(&self) -> usize {
        self.dofs.unknowns()
    }

    /// Particles per multigrid level, finest first (one entry without
    /// multigrid).
    pub fn levels(&self) -> &[usize] {
        &self.levels
    }

    /// The solver's bond state.
    pub fn bonds(&self) -> &BondState<D> {
        match &self.engine {
            Engine::Krylov(f) => &f.h.levels[0].bonds,
            Engine::Direct(d) => &d.bonds,
        }
    }

    /// Takes in bonds broken since the solver was built: `broken` as
    /// (particle, stencil bond), each broken in the caller's bond state
    /// too. Bonds already broken here are skipped.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the coarsest multigrid level cannot be
    /// refactored.
    pub fn break_bonds(
        &mut self,
        model: &Model<D>,
        broken: &[(usize, usize)],
    ) -> Result<(), SolveError> {
        match &mut self.engine {
            Engine::Krylov(f) => f.h.break_fine_bonds(broken),
            Engine::Direct(d) => {
                let mut touched = Vec::new();
                for &(i, k) in broken {
                    if d.bonds.is_intact(i, k) {
                        d.bonds.break_bond(&model.lattice, i, k);
                        touched.push(i);
                        touched.push(model.lattice.partner(i, k));
                    }
                }
                if !touched.is_empty() {
                    touched.sort_unstable();
                    touched.dedup();
                    if let Kernel::Variational(v) = &mut d.kernel {
                        v.refresh(model, &d.bonds, &touched);
                    }
                    d.assembled = None;
                }
                Ok(())
            }
        }
    }

    /// Internal force density [N/m^3] of the solver's bond state and
    /// tangential form for displacements `u` [m]; [`StaticSolver::strain`]
    /// then holds the particle strains.
    pub fn forces(&mut self, model: &Model<D>, u: &[Vector<D>], f: &mut [Vector<D>]) {
        match &mut self.engine {
            Engine::Krylov(fine) => {
                let l = &mut fine.h.levels[0];
                l.kernel.forces(&l.model, &l.bonds, u, f);
            }
            Engine::Direct(d) => d.kernel.forces(model, &d.bonds, u, f),
        }
    }

    /// Particle strains [-] of displacements `u` [m], which must be those
    /// of the last [`StaticSolver::forces`] call: the kernel's own strains
    /// (the least-squares strain; for a lattice without tangential bonds the
    /// kernel skips them and they are computed here).
    pub fn strain(&self, model: &Model<D>, u: &[Vector<D>]) -> Vec<Tensor<D>> {
        if model.uses_strain() {
            self.kernel_strain().to_vec()
        } else {
            let mut eps = vec![[[0.0; D]; D]; model.len()];
            crate::strain::compute_strain(&model.lattice, self.bonds(), u, &mut eps);
            eps
        }
    }

    /// The kernel's strain scratch of the last [`StaticSolver::forces`].
    fn kernel_strain(&self) -> &[Tensor<D>] {
        match &self.engine {
            Engine::Krylov(f) => f.h.levels[0].kernel.strain(),
            Engine::Direct(d) => d.kernel.strain(),
        }
    }

    /// The right-hand side `b_f - K_fc u_c` on the free components (zero on
    /// the constrained ones) for the prescribed field `uc` [m] (zero on free
    /// components) and body force density `loads` [N/m^3].
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the direct method's factorisation,
    /// which it needs for the constrained columns, fails.
    pub fn rhs(
        &mut self,
        model: &Model<D>,
        uc: &[Vector<D>],
        loads: &[Vector<D>],
    ) -> Result<Vec<Vector<D>>, SolveError> {
        let n = model.len();
        if let Engine::Direct(_) = self.engine {
            // eliminated with the probed constrained columns, in probing
            // order: exactly the sums of the former sparse-LU solve
            self.factorise(model)?;
            let Engine::Direct(d) = &self.engine else {
                unreachable!("matched above")
            };
            let (a, _) = d.assembled.as_ref().expect("factorised above");
            let mut b = vec![0.0; self.dofs.unknowns()];
            for i in 0..n {
                for c in 0..D {
                    if let Some(j) = self.dofs.of(i, c) {
                        b[j] = loads[i][c];
                    }
                }
            }
            for &(row, m, c, k) in &a.constrained_columns {
                b[row] -= k * uc[m][c];
            }
            let mut out = vec![[0.0; D]; n];
            for (i, o) in out.iter_mut().enumerate() {
                for c in 0..D {
                    if let Some(j) = self.dofs.of(i, c) {
                        o[c] = b[j];
                    }
                }
            }
            return Ok(out);
        }
        let mut f0 = vec![[0.0; D]; n];
        self.forces(model, uc, &mut f0);
        let cons = &self.cons;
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

    /// Assembles and factors `K_ff` for the direct method if it is not
    /// (or no longer) factored; returns the time it took [s].
    fn factorise(&mut self, model: &Model<D>) -> Result<f64, SolveError> {
        let t0 = Instant::now();
        let symmetric = self.params.form == TangentialForm::Variational;
        let Engine::Direct(d) = &mut self.engine else {
            return Ok(0.0);
        };
        if d.assembled.is_none() {
            let DirectEngine { bonds, kernel, .. } = &mut **d;
            let reach = kernel.reach();
            let a = assemble(model, reach, &self.dofs, |u, f| {
                kernel.forces(model, bonds, u, f)
            })?;
            let f = Factor::new(&a, symmetric)?;
            d.assembled = Some((a, f));
        }
        Ok(t0.elapsed().as_secs_f64())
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
        let tolerance = self.params.tolerance;
        let max_iterations = self.params.max_iterations;
        let out = match self.params.method {
            Method::Direct => {
                let setup_seconds = self.factorise(model)?;
                let Engine::Direct(d) = &self.engine else {
                    unreachable!("the direct method has the direct engine")
                };
                let (_, f) = d.assembled.as_ref().expect("factorised above");
                let sol = f.solve(self.dofs.gather(rhs));
                self.dofs.scatter(&sol, x);
                LinearSolve {
                    iterations: 0,
                    krylov_residual: f64::NAN,
                    history: Vec::new(),
                    setup_seconds,
                }
            }
            method => {
                let Engine::Krylov(sys) = &mut self.engine else {
                    unreachable!("Krylov methods have the Krylov engine")
                };
                let run = if method == Method::Cg {
                    cg(&mut **sys, rhs, x, tolerance, max_iterations)
                } else {
                    bicgstab(&mut **sys, rhs, x, tolerance, max_iterations)
                };
                match run {
                    Ok(info) => LinearSolve {
                        iterations: info.iterations,
                        krylov_residual: info.residual,
                        history: info.history,
                        setup_seconds: 0.0,
                    },
                    Err(KrylovFailure::NoConvergence {
                        iterations,
                        residual,
                    }) => {
                        return Err(SolveError::NoConvergence {
                            steps: iterations,
                            residual,
                            tolerance,
                        })
                    }
                    Err(KrylovFailure::Breakdown { iteration, reason }) => {
                        return Err(SolveError::Singular {
                            detail: format!(
                                "Krylov breakdown at iteration {iteration}: {reason}; constrain \
                                 the rigid-body motions or check the lattice's stability"
                            ),
                        });
                    }
                }
            }
        };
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
    let n = model.len();
    let mut solver = StaticSolver::new(model, &state.bonds, bc.constrained(), params)?;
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
    if params.method == Method::Direct && (res.is_nan() || res > SINGULAR_RESIDUAL) {
        state.u = u_before;
        state.update_fields(model);
        return Err(SolveError::Singular {
            detail: format!(
                "relative residual of the direct solution is {res:e}, above {SINGULAR_RESIDUAL:e}"
            ),
        });
    }
    let nonzeros = match &solver.engine {
        Engine::Direct(d) => d.assembled.as_ref().map_or(0, |(a, _)| a.nonzeros),
        Engine::Krylov(_) => 0,
    };
    Ok(StaticInfo {
        unknowns: solver.unknowns(),
        iterations: run.iterations,
        krylov_residual: run.krylov_residual,
        residual: res,
        levels: solver.levels().to_vec(),
        nonzeros,
        setup_seconds: setup,
        solve_seconds: t_solve,
        history: run.history,
    })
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
    for i in 0..model.len() {
        for d in 0..D {
            state.u[i][d] = uc[i][d] + x[i][d];
        }
    }
    state.v.iter_mut().for_each(|v| *v = [0.0; D]);
    solver.forces(model, &state.u, &mut state.force);
    if model.uses_strain() {
        state.strain.copy_from_slice(solver.kernel_strain());
    } else {
        crate::strain::compute_strain(&model.lattice, &state.bonds, &state.u, &mut state.strain);
    }
    residual(&state.force, bc.body_forces(), bc.constrained()).relative()
}
