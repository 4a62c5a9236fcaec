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
use super::stiffness::for_each_entry_of;
use super::{residual, SolveError};
use crate::bc::Boundary;
use crate::error::InvalidParameter;
use crate::force::Model;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::stability::TangentialForm;
use crate::state::State;
use crate::strain::BondState;
use crate::variational::VariationalForces;
use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;
use std::time::Instant;

/// A relative residual above this after a direct solve means the matrix
/// was singular (the value [`super::direct`] uses).
const SINGULAR_RESIDUAL: f64 = 1e-6;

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
    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range or the
    /// combination that is not supported.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        InvalidParameter::positive("static.tolerance", self.tolerance, "-")?;
        if self.form == TangentialForm::Pairwise {
            return Err(InvalidParameter {
                parameter: "static.form",
                value: f64::NAN,
                allowed: "Paper or Variational (the pairwise form has no force kernel)".into(),
            });
        }
        if self.method == Method::Cg && self.form == TangentialForm::Paper {
            return Err(InvalidParameter {
                parameter: "static.method",
                value: f64::NAN,
                allowed: "conjugate gradients need a symmetric stiffness: use the \
                          variational form, or BiCGSTAB / Direct for the paper's"
                    .into(),
            });
        }
        if self.max_iterations == 0 {
            return Err(InvalidParameter {
                parameter: "static.max_iterations",
                value: 0.0,
                allowed: ">= 1".into(),
            });
        }
        if self.smoother.degree == 0 {
            return Err(InvalidParameter {
                parameter: "static.smoother.degree",
                value: 0.0,
                allowed: ">= 1".into(),
            });
        }
        if self.coarsest == 0 {
            return Err(InvalidParameter {
                parameter: "static.coarsest",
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
    params.validate()?;
    let t0 = Instant::now();
    let n = model.len();
    let cons = bc.constrained().to_vec();
    let unknowns: usize = cons
        .iter()
        .map(|c| D - (c.count_ones() as usize).min(D))
        .sum();
    let loads = bc.body_forces();
    // prescribed part of u and the right-hand side b_f - K_fc u_c
    let mut uc = vec![[0.0; D]; n];
    bc.impose(&mut uc);
    let mut kernel = Kernel::new(model, &state.bonds, params.form);
    let mut f0 = vec![[0.0; D]; n];
    kernel.forces(model, &state.bonds, &uc, &mut f0);
    let rhs: Vec<Vector<D>> = (0..n)
        .map(|i| {
            std::array::from_fn(|d| {
                if cons[i] >> d & 1 == 1 {
                    0.0
                } else {
                    loads[i][d] + f0[i][d]
                }
            })
        })
        .collect();
    let mut x = vec![[0.0; D]; n];
    let (iterations, krylov_residual, levels, nonzeros, setup, history);
    match params.method {
        Method::Direct => {
            let (nnz, t_setup) = direct(
                model,
                &state.bonds,
                &mut kernel,
                params.form,
                &cons,
                &rhs,
                &mut x,
            )?;
            iterations = 0;
            krylov_residual = f64::NAN;
            levels = vec![n];
            nonzeros = nnz;
            setup = t_setup;
            history = Vec::new();
        }
        Method::Cg | Method::BiCgStab => {
            let fine = Level::new(
                model.clone(),
                state.bonds.clone(),
                params.form,
                cons.clone(),
            );
            let kind = match params.preconditioner {
                Preconditioner::Identity => Kind::Identity,
                Preconditioner::Jacobi => Kind::Jacobi,
                Preconditioner::Multigrid => Kind::Multigrid,
            };
            let h = Hierarchy::new(fine, params.form, kind, params.smoother, params.coarsest)?;
            levels = h.sizes();
            setup = t0.elapsed().as_secs_f64();
            let mut sys = Fine { h };
            let run = if params.method == Method::Cg {
                cg(
                    &mut sys,
                    &rhs,
                    &mut x,
                    params.tolerance,
                    params.max_iterations,
                )
            } else {
                bicgstab(
                    &mut sys,
                    &rhs,
                    &mut x,
                    params.tolerance,
                    params.max_iterations,
                )
            };
            match run {
                Ok(info) => {
                    iterations = info.iterations;
                    krylov_residual = info.residual;
                    history = info.history;
                }
                Err(KrylovFailure::NoConvergence {
                    iterations,
                    residual,
                }) => {
                    write_state(model, bc, state, &mut kernel, &uc, &x);
                    return Err(SolveError::NoConvergence {
                        steps: iterations,
                        residual,
                        tolerance: params.tolerance,
                    });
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
            nonzeros = 0;
        }
    }
    let t_solve = t0.elapsed().as_secs_f64() - setup;
    for (i, xi) in x.iter().enumerate() {
        if xi.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::Diverged {
                step: iterations,
                particle: i,
                position: model.lattice.position(i).to_vec(),
                reason: "non-finite displacement from the linear solve".into(),
            });
        }
    }
    let u_before = state.u.clone();
    let res = write_state(model, bc, state, &mut kernel, &uc, &x);
    if params.method == Method::Direct && (res.is_nan() || res > SINGULAR_RESIDUAL) {
        state.u = u_before;
        return Err(SolveError::Singular {
            detail: format!(
                "relative residual of the direct solution is {res:e}, above {SINGULAR_RESIDUAL:e}"
            ),
        });
    }
    Ok(StaticInfo {
        unknowns,
        iterations,
        krylov_residual,
        residual: res,
        levels,
        nonzeros,
        setup_seconds: setup,
        solve_seconds: t_solve,
        history,
    })
}

/// `u = u_c + x`, forces and strains of the form into the state; returns
/// the ADR-style relative residual.
fn write_state<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
    kernel: &mut Kernel<D>,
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
    kernel.forces(model, &state.bonds, &state.u, &mut state.force);
    if model.uses_strain() {
        state.strain.copy_from_slice(kernel.strain());
    } else {
        crate::strain::compute_strain(&model.lattice, &state.bonds, &state.u, &mut state.strain);
    }
    residual(&state.force, bc.body_forces(), bc.constrained()).relative()
}

/// Probes `K_ff`, factors it (Cholesky for the variational form, LU for the
/// paper's) and solves for `x`. Returns the nonzeros and the setup time [s].
fn direct<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    kernel: &mut Kernel<D>,
    form: TangentialForm,
    cons: &[u8],
    rhs: &[Vector<D>],
    x: &mut [Vector<D>],
) -> Result<(usize, f64), SolveError>
where
    Dim<D>: Space<D>,
{
    let t0 = Instant::now();
    let n = model.len();
    let mut dof = vec![usize::MAX; n * D];
    let mut unknowns = 0;
    for i in 0..n {
        for d in 0..D {
            if cons[i] >> d & 1 == 0 {
                dof[i * D + d] = unknowns;
                unknowns += 1;
            }
        }
    }
    if unknowns == 0 {
        return Ok((0, 0.0));
    }
    let mut triplets = Vec::new();
    let reach = kernel.reach();
    for_each_entry_of(
        model,
        reach,
        |u, f| kernel.forces(model, bonds, u, f),
        |i, r, m, c, k| {
            let (row, col) = (dof[i * D + r], dof[m * D + c]);
            if row != usize::MAX && col != usize::MAX {
                triplets.push(Triplet::new(row, col, k));
            }
        },
    );
    let nnz = triplets.len();
    let k = SparseColMat::<usize, f64>::try_new_from_triplets(unknowns, unknowns, &triplets)
        .map_err(|e| SolveError::Singular {
            detail: format!("assembly: {e:?}"),
        })?;
    drop(triplets);
    let mut b = Col::<f64>::zeros(unknowns);
    for i in 0..n {
        for d in 0..D {
            let j = dof[i * D + d];
            if j != usize::MAX {
                b[j] = rhs[i][d];
            }
        }
    }
    let sol = if form == TangentialForm::Variational {
        let llt = k
            .sp_cholesky(Side::Lower)
            .map_err(|e| SolveError::Singular {
                detail: format!("sparse Cholesky: {e:?} (not positive definite)"),
            })?;
        llt.solve(b)
    } else {
        let lu = k.sp_lu().map_err(|e| SolveError::Singular {
            detail: format!("sparse LU: {e:?}"),
        })?;
        lu.solve(b)
    };
    let setup = t0.elapsed().as_secs_f64();
    for i in 0..n {
        for d in 0..D {
            let j = dof[i * D + d];
            x[i][d] = if j == usize::MAX { 0.0 } else { sol[j] };
        }
    }
    Ok((nnz, setup))
}
