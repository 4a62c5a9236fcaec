//! # nlbm-verify
//!
//! The verification harness: runs the cases of `nlbm-cases`, compares their
//! measurements with analytic and FEM references, writes `results.json`, the
//! run's CSV tables and VTK files, and renders `report.md` with PNG figures
//! from those files alone.
//!
//! - [`compare`]: tolerances, gates and checks (one meaning everywhere).
//! - [`error`]: what can go wrong, typed.
//! - [`crack_trace`]: crack paths traced from a damage field in any direction.
//! - [`reference`]: reference data with provenance from `reference-data/`.
//! - [`sample`]: lattice fields evaluated at arbitrary points.
//! - [`cases`]: the verification of each paper case, each in a
//!   [`context::Context`]; [`run`]: the `verify` driver over them.
//! - [`results`]: the machine-readable results and how they are written.
//! - [`report`], [`plot`]: rendering.
//! - [`meter`]: the terminal progress of `nlbm run` and `nlbm case`, whose
//!   runs are [`nlbm_cases::runner`]'s (result files, ParaView output,
//!   checkpoints).
//! - [`stability`]: the Bloch-wave stability tool (`nlbm stability`).
//! - [`cut_energy`]: the lattice's cut energy as tables and text (`nlbm
//!   cut-energy`).

pub mod cases;
pub mod compare;
pub mod context;
pub mod crack_trace;
pub mod cut_energy;
pub mod error;
pub mod io;
pub mod meter;
pub mod plot;
pub mod reference;
pub mod report;
pub mod results;
pub mod run;
pub mod sample;
pub mod stability;
