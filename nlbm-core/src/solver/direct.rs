//! Direct solve of the linear elastic lattice in the paper's tangential
//! form: `K` probed from the force kernel ([`super::stiffness`]), the
//! prescribed components eliminated and `K_ff u_f = b_f - K_fc u_c` factored
//! by faer's sparse LU (the paper's form makes `K` non-symmetric). Exact to
//! round-off, for small and medium lattices; memory grows with the fill-in
//! of the factorisation. It is [`super::statics::solve`] with
//! [`Method::Direct`] on the paper's form, kept as the short name the
//! fracture drivers use.

use super::operator::Form;
use super::statics::{self, Method, StaticParams};
use super::SolveError;
use crate::bc::Boundary;
use crate::force::Model;
use crate::space::{Dim, Space};
use crate::state::State;

/// What a direct solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectInfo {
    /// Free degrees of freedom solved for.
    pub unknowns: usize,
    /// Nonzeros of the assembled `K_ff`.
    pub nonzeros: usize,
    /// Relative residual of the solution, as ADR measures it [-].
    pub residual: f64,
}

/// Solves for the equilibrium displacement of the current bond state and
/// writes it into `state.u` (prescribed values imposed), with the forces
/// and strains of that displacement in `state`.
///
/// # Errors
/// [`SolveError::Singular`] when `K_ff` cannot be factored or its solution
/// leaves a relative residual above 1e-6 (unconstrained rigid-body modes or
/// a mechanism; the state keeps its displacement), [`SolveError::Diverged`]
/// if the solution is not finite.
pub fn solve<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &mut State<D>,
) -> Result<DirectInfo, SolveError>
where
    Dim<D>: Space<D>,
{
    let params = StaticParams {
        form: Form::Paper,
        method: Method::Direct,
        ..StaticParams::default()
    };
    let info = statics::solve(model, bc, state, &params)?;
    Ok(DirectInfo {
        unknowns: info.unknowns,
        nonzeros: info.nonzeros,
        residual: info.residual,
    })
}
