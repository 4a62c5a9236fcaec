//! # nlbm-cases
//!
//! The paper's benchmarks as scene builders: geometry, material, supports
//! and loads, at a chosen [`Fidelity`]. Every value the paper leaves open is
//! a named constant here and is listed by the case's `choices()`, so that
//! the report can print it.
//!
//! A case is described once: its builder (`SenScene`, `BeamScene`,
//! `AaScene`, `BlockScene`) yields the [`scene::Scene`] that `nlbm run`
//! reads (`scene()`), builds it into a [`Specimen`] (`build()`), and knows
//! where the case's features sit (notch, tips, pins); the committed scene
//! files are those scenes written ([`scene::Scene::to_toml`]). Every run,
//! of the harness, of `nlbm run` and of the tests, goes through the one
//! [`solver::Solver`].
//!
//! [`runner`] runs a scene to its result files (`summary.json`,
//! `particles.csv`, `history.csv`, `.vtu`, checkpoints) on a chosen number
//! of threads, with progress and stopping through a caller's callback:
//! `nlbm run` and any other front end.
//!
//! Fidelity changes only the resolution (and, in the harness, the
//! tolerances), never the physics.

pub mod aa_plate;
pub mod block;
mod error;
pub mod jenq_shah;
pub mod orientation;
pub mod path;
pub mod runner;
pub mod scene;
pub mod sen;
pub mod solver;

pub use error::Error;
pub use scene::Specimen;
use serde::Serialize;

/// How finely a case is resolved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// The whole suite in a few minutes on a 2-core machine (the CI gates).
    Quick,
    /// The committed report: tens of minutes.
    Standard,
    /// The paper's lattice sizes.
    Paper,
}

impl Fidelity {
    /// Parses `quick`, `standard` or `paper`.
    ///
    /// # Errors
    /// [`Error::UnknownFidelity`], listing the valid names.
    pub fn parse(s: &str) -> Result<Self, Error> {
        match s {
            "quick" => Ok(Self::Quick),
            "standard" => Ok(Self::Standard),
            "paper" => Ok(Self::Paper),
            other => Err(Error::UnknownFidelity(other.to_string())),
        }
    }

    /// Position in quick, standard, paper order (0, 1, 2): the index of a
    /// per-fidelity table.
    pub const fn index(self) -> usize {
        match self {
            Self::Quick => 0,
            Self::Standard => 1,
            Self::Paper => 2,
        }
    }

    /// The lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Quick => "quick",
            Self::Standard => "standard",
            Self::Paper => "paper",
        }
    }
}

/// A value the paper leaves open, chosen here.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Choice {
    /// What was chosen.
    pub name: &'static str,
    /// The value, with its unit.
    pub value: String,
    /// Why.
    pub why: &'static str,
}
