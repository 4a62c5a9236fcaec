//! The error type of the case builders, the built-in case registry and
//! the solver interface: what the caller did wrong, with the messages the
//! library's own errors give.

use crate::scene::SceneError;
use crate::solver::SolverError;
use thiserror::Error;

/// A case builder's parameter out of its range (a field of a case's
/// parameter struct, such as `cells_x` or `beta`).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{parameter} = {value:e} is not allowed: {allowed}")]
pub struct InvalidCaseParameter {
    /// The field's name.
    pub parameter: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range and why, in words.
    pub allowed: String,
}

/// Why a case cannot be described, built or run.
#[derive(Debug, Error)]
pub enum Error {
    /// A parameter of a case builder out of its range (the parameter, its
    /// value and what is allowed).
    #[error(transparent)]
    Invalid(#[from] InvalidCaseParameter),
    /// The scene of a case does not build (a builder bug: the scene names
    /// the key).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The model refused an input (calibration, lattice, boundary).
    #[error(transparent)]
    Model(#[from] nlbm_core::error::Error),
    /// A solve or loading run gave no result.
    #[error(transparent)]
    Solve(#[from] SolverError),
    /// A built-in case name that does not exist.
    #[error("unknown case `{name}`: expected one of {known}")]
    UnknownCase {
        /// The name given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A fidelity name that does not exist.
    #[error("unknown fidelity `{0}`: expected quick, standard or paper")]
    UnknownFidelity(String),
}

/// The displacement per step of a loaded case [m/step]: positive and
/// finite.
pub(crate) fn positive_rate(rate: f64) -> Result<(), Error> {
    if rate.is_finite() && rate > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            "rate",
            rate,
            "must be a positive finite number [m/step]",
        ))
    }
}

/// A builder parameter out of range: `parameter` = `value`, `allowed`.
pub(crate) fn invalid(parameter: &'static str, value: f64, allowed: &str) -> Error {
    Error::Invalid(InvalidCaseParameter {
        parameter,
        value,
        allowed: allowed.into(),
    })
}
