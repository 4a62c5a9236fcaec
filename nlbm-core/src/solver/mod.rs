//! Solvers for the quasi-static equilibrium `f_int(u) + b = 0` with the
//! prescribed components held, and the loading schemes that drive them
//! while bonds break. Each takes parameters in and returns information
//! out: `Result<Info, SolveError>`.
//!
//! - [`adr`]: adaptive dynamic relaxation, the paper's method;
//! - [`statics`]: the linear static solve `K_ff u_f = b_f - K_fc u_c`
//!   through a linear backend ([`backend`]: Krylov methods preconditioned
//!   by lattice multigrid ([`multigrid`], [`krylov`]), or a sparse
//!   factorisation ([`sparse`])) of the operator of a tangential form
//!   ([`operator`]); [`direct`] is its sparse LU on the paper's form;
//! - [`loading`]: the loading schemes, and [`events`], the event-driven
//!   one, whose every event is a static solve;
//! - [`stiffness`]: the stiffness probed from the force kernel.

pub mod adr;
pub mod backend;
pub mod direct;
pub mod krylov;
pub mod loading;
pub use loading::{events, preload};
pub mod multigrid;
pub mod operator;
pub mod sparse;
pub mod statics;
pub mod stiffness;

use thiserror::Error;

/// Why a solve did not produce a result.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolveError {
    /// The step limit was reached before the residual fell to the tolerance.
    /// The state holds the last (finite) iterate.
    #[error(
        "no convergence after {steps} steps: relative residual {residual:e} is above the \
         tolerance {tolerance:e}; raise max_steps or loosen the tolerance"
    )]
    NoConvergence {
        /// Steps taken.
        steps: usize,
        /// Relative residual reached.
        residual: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
    /// The iteration produced a non-finite number or grew without bound.
    /// The state holds the last finite displacement.
    #[error(
        "diverged at step {step}: {reason} at particle {particle} (reference position \
         {position:?} m); the lattice may be unstable for these parameters"
    )]
    Diverged {
        /// Step at which it was detected.
        step: usize,
        /// A particle where it shows (the lowest index).
        particle: usize,
        /// Its reference position [m].
        position: Vec<f64>,
        /// What was seen.
        reason: String,
    },
    /// The linear system is singular (rigid-body modes not constrained, or a
    /// mechanism).
    #[error(
        "the stiffness matrix is singular ({detail}): constrain the rigid-body motions, or check \
         the lattice's stability"
    )]
    Singular {
        /// Solver message.
        detail: String,
    },
    /// A solver parameter out of range.
    #[error(transparent)]
    Invalid(#[from] crate::invalid::InvalidParameter),
}
