//! Linear backends: what solves `K_ff x = r` for a
//! [`StaticSolver`](super::statics::StaticSolver). A backend owns the
//! [`Operator`] it solves with (bond state, force kernel, free degrees of
//! freedom) and keeps whatever it builds on it (a factorisation, a
//! multigrid hierarchy) up to date as bonds break.
//!
//! Two are built in, behind [`statics::Method`](super::statics::Method):
//! - [`Krylov`]: conjugate gradients or BiCGSTAB, matrix-free (one force
//!   evaluation per operator application), preconditioned by nothing, the
//!   Jacobi diagonal or one V-cycle of lattice multigrid
//!   ([`super::multigrid`]);
//! - [`Direct`]: the assembled `K_ff` ([`CsrMatrix`]) factored by faer,
//!   sparse Cholesky for a symmetric form and sparse LU for the paper's.
//!
//! A backend on the assembled matrix (PETSc, hypre, MUMPS) is one more
//! implementation: it takes [`Operator::assemble`]'s matrix in
//! [`LinearBackend::prepare`], shows it through [`LinearBackend::matrix`]
//! (the right-hand side is then eliminated with the same entries), and
//! solves on the unknowns ([`FreeDofs::to_unknowns`],
//! [`FreeDofs::to_field`]).

use super::krylov::{bicgstab, cg, KrylovFailure, System};
use super::multigrid::{CoarseOperator, Hierarchy, Kind, Level, Smoother};
use super::operator::{Form, Operator};
use super::sparse::{CsrMatrix, Factor};
use super::SolveError;
use crate::error::InvalidParameter;
use crate::force::Model;
use crate::space::{Dim, Space, Vector};

/// One linear solve of a backend.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSolve {
    /// Iterations (0 for a direct solve).
    pub iterations: usize,
    /// Final `|b_f - K_ff x| / |b_f|` (NaN for a direct solve) [-].
    pub krylov_residual: f64,
    /// Relative residual after every iteration (empty for a direct solve).
    pub history: Vec<f64>,
    /// Wall time of a (re)factorisation this solve needed [s].
    pub setup_seconds: f64,
}

/// A solver of `K_ff x = r` on the free components of one lattice whose
/// bonds only break.
///
/// A [`StaticSolver`](super::statics::StaticSolver) calls
/// [`LinearBackend::prepare`] before it forms a right-hand side and before
/// every [`LinearBackend::solve`], and [`LinearBackend::break_bonds`] when
/// bonds break.
pub trait LinearBackend<const D: usize>: Send
where
    Dim<D>: Space<D>,
{
    /// The operator it solves with.
    fn operator(&self) -> &Operator<D>;

    /// The operator, to evaluate its forces.
    fn operator_mut(&mut self) -> &mut Operator<D>;

    /// Takes in bonds broken since it was built: `broken` as (particle,
    /// stencil bond); bonds already broken in its operator are skipped
    /// ([`Operator::break_bonds`]).
    ///
    /// # Errors
    /// [`SolveError::Singular`] when what it keeps cannot be rebuilt.
    fn break_bonds(
        &mut self,
        model: &Model<D>,
        broken: &[(usize, usize)],
    ) -> Result<(), SolveError>;

    /// Holds `particles` at rest and drops them from the solve: every
    /// component of each constrained at zero in its operator
    /// ([`Operator::hold_at_rest`]), and what it builds on the operator
    /// brought up to date; returns whether it did. The static solver calls
    /// it with a piece that has no bond to the rest of the lattice, no
    /// constraint and no load (a free fragment), whose rigid motions make
    /// `K_ff` singular. The default keeps the piece in the solve (`false`:
    /// a backend that keeps anything built on the operator must say how it
    /// follows), as a backend without it always did.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when it cannot rebuild what it keeps.
    fn hold_at_rest(&mut self, model: &Model<D>, particles: &[usize]) -> Result<bool, SolveError> {
        let _ = (model, particles);
        Ok(false)
    }

    /// Coarse particles a multigrid coarsest level pins because their
    /// coarse piece is not held by its constraints (see
    /// [`super::multigrid`]); the default is 0.
    fn pinned_coarse(&self) -> usize {
        0
    }

    /// Brings what it builds on the operator up to date (assembly,
    /// factorisation); a no-op when it is. The default does nothing.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when a factorisation fails.
    fn prepare(&mut self, model: &Model<D>) -> Result<(), SolveError> {
        let _ = model;
        Ok(())
    }

    /// The assembled `K_ff` after [`LinearBackend::prepare`], for a backend
    /// that solves on it: the right-hand side is then `b_f - K_fc u_c` from
    /// its constrained entries, so that it and the solve see the same
    /// matrix. `None` (the default) for a matrix-free backend: the
    /// right-hand side then comes from the forces of `u_c`.
    fn matrix(&self) -> Option<&CsrMatrix> {
        None
    }

    /// Whether a solve is exact up to round-off (a factorisation): then a
    /// relative residual above
    /// [`SINGULAR_RESIDUAL`](super::statics::SINGULAR_RESIDUAL) means
    /// `K_ff` was singular. The default is `false`.
    fn is_direct(&self) -> bool {
        false
    }

    /// Particles per multigrid level, finest first; the default is one
    /// entry, the lattice.
    fn levels(&self) -> Vec<usize> {
        vec![self.operator().constraints().len()]
    }

    /// Solves `K_ff x = rhs` on the free components, starting from `x`
    /// (constrained components of `rhs` and `x` are, and must stay, zero).
    ///
    /// # Errors
    /// [`SolveError::NoConvergence`] when an iteration does not reach its
    /// tolerance (`x`: the last iterate); [`SolveError::Singular`] for a
    /// breakdown or a failed factorisation.
    fn solve(
        &mut self,
        model: &Model<D>,
        rhs: &[Vector<D>],
        x: &mut [Vector<D>],
    ) -> Result<LinearSolve, SolveError>;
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

/// A Krylov method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KrylovMethod {
    /// Preconditioned conjugate gradients (symmetric positive definite `K`:
    /// the variational form).
    Cg,
    /// Preconditioned BiCGSTAB (any `K`).
    BiCgStab,
}

/// Settings of the [`Krylov`] backend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KrylovSettings {
    /// The method.
    pub method: KrylovMethod,
    /// Its preconditioner.
    pub preconditioner: Preconditioner,
    /// Stop at this relative residual `|b_f - K_ff x| / |b_f|` [-].
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
    /// Multigrid smoother.
    pub smoother: Smoother,
    /// Coarsen until a level has at most this many particles; it is then
    /// factored.
    pub coarsest: usize,
    /// The coarse levels' operators.
    pub coarse_operator: CoarseOperator,
}

impl KrylovSettings {
    /// Checks every field for an operator of tangential form `form`.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range, or
    /// conjugate gradients on the paper's (non-symmetric) form.
    pub fn validate(&self, form: Form) -> Result<(), InvalidParameter> {
        InvalidParameter::positive(
            crate::invalid::Parameter::StaticTolerance,
            self.tolerance,
            "-",
        )?;
        if self.method == KrylovMethod::Cg && !form.is_symmetric() {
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

/// The built-in matrix-free backend: a Krylov method over the lattice
/// hierarchy, whose finest level holds the operator.
pub struct Krylov<const D: usize> {
    fine: Fine<D>,
    settings: KrylovSettings,
}

impl<const D: usize> Krylov<D>
where
    Dim<D>: Space<D>,
{
    /// The backend of `op` (built for `model`) with `settings`: the
    /// multigrid hierarchy (or the Jacobi diagonal) is built here.
    ///
    /// # Errors
    /// [`SolveError::Invalid`] for conjugate gradients on the paper's form
    /// or settings out of range; [`SolveError::Singular`] when the coarsest
    /// multigrid level cannot be factored.
    pub fn new(
        model: &Model<D>,
        op: Operator<D>,
        settings: KrylovSettings,
    ) -> Result<Self, SolveError> {
        settings.validate(op.form())?;
        let kind = match settings.preconditioner {
            Preconditioner::Identity => Kind::Identity,
            Preconditioner::Jacobi => Kind::Jacobi,
            Preconditioner::Multigrid => Kind::Multigrid,
        };
        let form = op.form();
        let fine = Level::new(model.clone(), op);
        let h = Hierarchy::new(
            fine,
            form,
            kind,
            settings.smoother,
            settings.coarsest,
            settings.coarse_operator,
        )?;
        Ok(Self {
            fine: Fine { h },
            settings,
        })
    }
}

impl<const D: usize> LinearBackend<D> for Krylov<D>
where
    Dim<D>: Space<D>,
{
    fn operator(&self) -> &Operator<D> {
        &self.fine.h.levels[0].op
    }

    fn operator_mut(&mut self) -> &mut Operator<D> {
        &mut self.fine.h.levels[0].op
    }

    fn break_bonds(
        &mut self,
        _model: &Model<D>,
        broken: &[(usize, usize)],
    ) -> Result<(), SolveError> {
        self.fine.h.break_fine_bonds(broken)
    }

    fn hold_at_rest(&mut self, _model: &Model<D>, particles: &[usize]) -> Result<bool, SolveError> {
        self.fine.h.hold_fine(particles).map(|()| true)
    }

    fn pinned_coarse(&self) -> usize {
        self.fine.h.pinned_coarse()
    }

    fn levels(&self) -> Vec<usize> {
        self.fine.h.sizes()
    }

    fn solve(
        &mut self,
        _model: &Model<D>,
        rhs: &[Vector<D>],
        x: &mut [Vector<D>],
    ) -> Result<LinearSolve, SolveError> {
        let KrylovSettings {
            method,
            tolerance,
            max_iterations,
            ..
        } = self.settings;
        let run = match method {
            KrylovMethod::Cg => cg(&mut self.fine, rhs, x, tolerance, max_iterations),
            KrylovMethod::BiCgStab => bicgstab(&mut self.fine, rhs, x, tolerance, max_iterations),
        };
        if let Ok(info) = &run {
            self.fine.h.note_iterations(info.iterations);
        }
        match run {
            Ok(info) => Ok(LinearSolve {
                iterations: info.iterations,
                krylov_residual: info.residual,
                history: info.history,
                setup_seconds: 0.0,
            }),
            Err(KrylovFailure::NoConvergence {
                iterations,
                residual,
            }) => Err(SolveError::NoConvergence {
                steps: iterations,
                residual,
                tolerance,
            }),
            Err(KrylovFailure::Breakdown { iteration, reason }) => Err(SolveError::Singular {
                detail: format!("Krylov breakdown at iteration {iteration}: {reason}"),
            }),
        }
    }
}

/// The built-in direct backend: `K_ff` assembled and factored by faer
/// (sparse Cholesky for a symmetric form, sparse LU otherwise), again
/// after bonds break, lazily at the next [`LinearBackend::prepare`].
/// Memory grows with the fill-in: 2D and small 3D lattices.
pub struct Direct<const D: usize> {
    op: Operator<D>,
    assembled: Option<(CsrMatrix, Factor)>,
}

impl<const D: usize> Direct<D>
where
    Dim<D>: Space<D>,
{
    /// The backend of `op`; nothing is assembled until it is needed.
    pub fn new(op: Operator<D>) -> Self {
        Self {
            op,
            assembled: None,
        }
    }
}

impl<const D: usize> LinearBackend<D> for Direct<D>
where
    Dim<D>: Space<D>,
{
    fn operator(&self) -> &Operator<D> {
        &self.op
    }

    fn operator_mut(&mut self) -> &mut Operator<D> {
        &mut self.op
    }

    fn break_bonds(
        &mut self,
        model: &Model<D>,
        broken: &[(usize, usize)],
    ) -> Result<(), SolveError> {
        if !self.op.break_bonds(model, broken).is_empty() {
            self.assembled = None;
        }
        Ok(())
    }

    fn hold_at_rest(&mut self, _model: &Model<D>, particles: &[usize]) -> Result<bool, SolveError> {
        if self.op.hold_at_rest(particles) {
            self.assembled = None;
        }
        Ok(true)
    }

    fn prepare(&mut self, model: &Model<D>) -> Result<(), SolveError> {
        if self.assembled.is_none() {
            let k = self.op.assemble(model);
            let f = Factor::new(&k, self.op.form().is_symmetric())?;
            self.assembled = Some((k, f));
        }
        Ok(())
    }

    fn matrix(&self) -> Option<&CsrMatrix> {
        self.assembled.as_ref().map(|(k, _)| k)
    }

    fn is_direct(&self) -> bool {
        true
    }

    fn solve(
        &mut self,
        model: &Model<D>,
        rhs: &[Vector<D>],
        x: &mut [Vector<D>],
    ) -> Result<LinearSolve, SolveError> {
        self.prepare(model)?;
        if let Some((_, f)) = &self.assembled {
            let dofs = self.op.dofs();
            let sol = f.solve(dofs.gather(rhs));
            dofs.scatter(&sol, x);
        }
        Ok(LinearSolve {
            iterations: 0,
            krylov_residual: f64::NAN,
            history: Vec::new(),
            setup_seconds: 0.0,
        })
    }
}
