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

use crate::space::Vector;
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

/// Particles per block of the fixed-order reductions. Sums are formed per
/// block (sequentially inside it, in parallel across blocks) and the block
/// sums added in block order, so a global sum does not depend on the number
/// of threads.
pub(crate) const REDUCTION_BLOCK: usize = 1024;

/// What `find(i, &mut found)` appends for every particle `i < n`, gathered
/// in parallel over blocks of [`REDUCTION_BLOCK`] particles and
/// concatenated in particle order, so that the list does not depend on the
/// number of threads: the scans for overloaded bonds
/// ([`crate::failure::overloaded`]) and for the event scheme's candidates.
pub(crate) fn collect_in_order<T: Send>(
    n: usize,
    find: impl Fn(usize, &mut Vec<T>) + Sync,
) -> Vec<T> {
    use rayon::prelude::*;
    let blocks: Vec<Vec<T>> = (0..n.div_ceil(REDUCTION_BLOCK))
        .into_par_iter()
        .map(|b| {
            let mut found = Vec::new();
            for i in b * REDUCTION_BLOCK..((b + 1) * REDUCTION_BLOCK).min(n) {
                find(i, &mut found);
            }
            found
        })
        .collect();
    blocks.into_iter().flatten().collect()
}

/// Particles per parallel task of the strain and force kernels (each task
/// enters the vector-unit dispatch once, [`crate::vector_units::run`]) for
/// `n` particles: about 8 tasks per thread so that work stealing evens out
/// the cheaper full-bond particles against the boundary ones, between 64
/// (the dispatch and task overhead stay below a percent) and 1024. Results
/// do not depend on it: every particle is computed alone.
pub(crate) fn kernel_chunk(n: usize) -> usize {
    (n / (8 * rayon::current_num_threads())).clamp(64, 1024)
}

/// Residual norms of a force field, summed in a fixed order.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Residual {
    /// `sum |f_int + b|^2` over free components.
    pub free2: f64,
    /// `sum |b|^2` over all components.
    pub load2: f64,
    /// `sum |f_int|^2` over constrained components (the reactions).
    pub reaction2: f64,
}

impl Residual {
    /// `|f_free| / max(|b|, |reactions|)`, or the absolute norm when there
    /// is neither load nor reaction (then zero means converged).
    pub fn relative(&self) -> f64 {
        let r = self.load2.max(self.reaction2).sqrt();
        if r > 0.0 {
            self.free2.sqrt() / r
        } else {
            self.free2.sqrt()
        }
    }

    fn add(self, o: Self) -> Self {
        Self {
            free2: self.free2 + o.free2,
            load2: self.load2 + o.load2,
            reaction2: self.reaction2 + o.reaction2,
        }
    }
}

/// Residual of internal forces `f` against loads `b` with constraint masks.
pub(crate) fn residual<const D: usize>(f: &[Vector<D>], b: &[Vector<D>], cons: &[u8]) -> Residual {
    use rayon::prelude::*;
    let blocks: Vec<Residual> = f
        .par_chunks(REDUCTION_BLOCK)
        .zip(b.par_chunks(REDUCTION_BLOCK))
        .zip(cons.par_chunks(REDUCTION_BLOCK))
        .map(|((f, b), c)| {
            let mut r = Residual::default();
            for i in 0..f.len() {
                for d in 0..D {
                    r.load2 += b[i][d] * b[i][d];
                    if c[i] >> d & 1 == 1 {
                        r.reaction2 += f[i][d] * f[i][d];
                    } else {
                        let t = f[i][d] + b[i][d];
                        r.free2 += t * t;
                    }
                }
            }
            r
        })
        .collect();
    blocks.into_iter().fold(Residual::default(), Residual::add)
}
