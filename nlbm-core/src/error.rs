//! Error types. Each module that can fail on user input has one small enum;
//! [`Error`] gathers them for callers that do not care which stage failed.
//! Every message names the offending field, its value and what is allowed.
//! [`InvalidParameter`] lives in [`crate::invalid`] (re-exported here), so
//! that the modules that raise it do not import the type that gathers them.

use thiserror::Error;

pub use crate::invalid::{InvalidParameter, Parameter};

/// Any error of this crate.
#[derive(Debug, Error)]
pub enum Error {
    /// Bad lattice geometry.
    #[error(transparent)]
    Lattice(#[from] crate::lattice::LatticeError),
    /// Bad material or section.
    #[error(transparent)]
    Material(#[from] crate::material::MaterialError),
    /// Bad boundary condition.
    #[error(transparent)]
    Boundary(#[from] crate::bc::BoundaryError),
    /// A solver failed.
    #[error(transparent)]
    Solve(#[from] crate::solver::SolveError),
    /// Bad pre-existing crack.
    #[error(transparent)]
    Crack(#[from] crate::crack::CrackError),
    /// Bad loading run.
    #[error(transparent)]
    Loading(#[from] crate::solver::loading::LoadingError),
    /// Bad crack normal for a cut energy.
    #[error(transparent)]
    CutEnergy(#[from] crate::cut_energy::CutEnergyError),
}
