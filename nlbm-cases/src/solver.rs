//! The solver of an elastic run (no bond breaks, no load history): the
//! paper's adaptive dynamic relaxation or the static Krylov + multigrid
//! solve of [`nlbm_core::solver::statics`]. The block cases and static
//! scene files pick one; fracture and loading runs always relax.
//!
//! Both stop on a relative residual; their stopping measures differ
//! (ADR: `|F_free| / max(|b|, |reactions|)`; Krylov: `|b_f - K_ff u_f| /
//! |b_f - K_fc u_c|`), and [`Solved::residual`] is ADR's measure for both,
//! recomputed from the final forces by the static solve.

use nlbm_core::prelude::*;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams};
use nlbm_core::stability::TangentialForm;

/// How an elastic run is solved.
#[derive(Debug, Clone, PartialEq)]
pub enum Solver {
    /// Adaptive dynamic relaxation (the paper's method).
    Relaxation(AdrParams),
    /// A static solve of the linear system.
    Static(StaticParams),
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solved {
    /// ADR steps or Krylov iterations.
    pub iterations: usize,
    /// Relative residual as ADR measures it [-].
    pub residual: f64,
}

impl Solver {
    /// ADR to the relative residual `tolerance` [-] with a step limit.
    pub fn relaxation(tolerance: f64, max_steps: usize) -> Self {
        Self::Relaxation(AdrParams {
            tolerance,
            max_steps,
            ..AdrParams::default()
        })
    }

    /// BiCGSTAB preconditioned by lattice multigrid on the paper's
    /// tangential form (the form ADR relaxes: the same system) to the
    /// relative Krylov residual `tolerance` [-], giving up after
    /// `max_iterations`.
    pub fn bicgstab_multigrid(tolerance: f64, max_iterations: usize) -> Self {
        Self::Static(StaticParams {
            form: TangentialForm::Paper,
            method: Method::BiCgStab,
            preconditioner: Preconditioner::Multigrid,
            tolerance,
            max_iterations,
            ..StaticParams::default()
        })
    }

    /// The stopping tolerance [-].
    pub fn tolerance(&self) -> f64 {
        match self {
            Self::Relaxation(p) => p.tolerance,
            Self::Static(p) => p.tolerance,
        }
    }

    /// Short name for tables and labels, e.g. `ADR 1e-8` or
    /// `BiCGSTAB+MG (paper form) 1e-4`.
    pub fn name(&self) -> String {
        match self {
            Self::Relaxation(p) => format!("ADR {:e}", p.tolerance),
            Self::Static(p) => format!(
                "{}{} ({} form) {:e}",
                match p.method {
                    Method::Cg => "CG",
                    Method::BiCgStab => "BiCGSTAB",
                    Method::Direct => "direct",
                },
                match (p.method, p.preconditioner) {
                    (Method::Direct, _) => "",
                    (_, Preconditioner::Multigrid) => "+MG",
                    (_, Preconditioner::Jacobi) => "+Jacobi",
                    (_, Preconditioner::Identity) => "",
                },
                match p.form {
                    TangentialForm::Variational => "variational",
                    TangentialForm::Pairwise => "pairwise",
                    _ => "paper",
                },
                p.tolerance
            ),
        }
    }

    /// Whether this is the paper's method.
    pub fn is_relaxation(&self) -> bool {
        matches!(self, Self::Relaxation(_))
    }

    /// Solves `state` in place (from its current displacement for ADR;
    /// the static solve starts from zero for the free components).
    ///
    /// # Errors
    /// The solver's [`SolveError`]: no convergence, divergence (ADR),
    /// a singular system or invalid parameters (static).
    pub fn solve<const D: usize>(
        &self,
        model: &Model<D>,
        bc: &Boundary<D>,
        state: &mut State<D>,
    ) -> Result<Solved, SolveError>
    where
        Dim<D>: Space<D>,
    {
        match self {
            Self::Relaxation(p) => adr::solve(model, bc, state, p).map(|i| Solved {
                iterations: i.iterations,
                residual: i.residual,
            }),
            Self::Static(p) => statics::solve(model, bc, state, p).map(|i| Solved {
                iterations: i.iterations,
                residual: i.residual,
            }),
        }
    }
}
