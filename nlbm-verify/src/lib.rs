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
//! - [`cases`]: the verification of each paper case.
//! - [`results`]: the machine-readable results and how they are written.
//! - [`report`], [`plot`]: rendering.
//! - [`vtk`]: ParaView output.
//! - [`scene`]: `nlbm run` and `nlbm case`, one scene to its result files.
//! - [`stability`]: the Bloch-wave stability tool (`nlbm stability`).

pub mod cases;
pub mod checkpoint;
pub mod compare;
pub mod crack_trace;
pub mod error;
pub mod io;
pub mod plot;
pub mod reference;
pub mod report;
pub mod results;
pub mod run;
pub mod sample;
pub mod scene;
pub mod stability;
pub mod vtk;
