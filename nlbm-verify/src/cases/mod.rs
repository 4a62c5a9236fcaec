//! The verification of each paper case: what it runs, measures and checks.
//!
//! Each case file reads as a test specification: its gates first (a
//! [`crate::compare::Gate`] per row: quantity, unit, reference source,
//! tolerance and the reason for it), then short functions for the runs,
//! the measurements, the checks and the figures.

mod aa_plate;
mod block;
mod jenq_shah;
mod sen;
mod stability;

use crate::error::Error;
use crate::io::Table;
use crate::run::Context;
use nlbm_cases::solver::SolverError;
use nlbm_cases::Specimen;
use nlbm_core::solver::loading::{HistoryRow, LoadingParams, LoadingReport, Scheme};

/// A case the harness can run at any fidelity.
pub trait VerifyCase {
    /// Short name (`--case NAME`).
    fn name(&self) -> &'static str;
    /// Title for the report.
    fn title(&self) -> &'static str;
    /// Section and figures of the paper it reproduces.
    fn paper(&self) -> &'static str;
    /// Runs, measures and records checks, tables and figures in `ctx`.
    ///
    /// # Errors
    /// An I/O or reference-data error that stops the case; solver failures
    /// are recorded as failed checks instead.
    fn run(&self, ctx: &mut Context) -> Result<(), Error>;
}

/// Every case, in report order.
pub fn all() -> Vec<Box<dyn VerifyCase>> {
    vec![
        Box::new(block::PoissonBlock),
        Box::new(block::BlockWithHole),
        Box::new(sen::SenPlateCase),
        Box::new(jenq_shah::JenqShahBeamCase),
        Box::new(aa_plate::AaPlateCase),
        Box::new(stability::StabilityExtremes),
    ]
}

/// The loading run of `specimen`'s scene (its increments, relaxation,
/// stop fraction, records) with `scheme` and the fields kept after the
/// increments `snapshots`: a case loads its specimens as their scene says.
///
/// # Errors
/// [`SolverError::NotLoading`] for a specimen without a loading schedule.
pub(crate) fn loading_of<const D: usize>(
    specimen: &Specimen<D>,
    scheme: Scheme,
    snapshots: Vec<usize>,
) -> Result<LoadingParams, Error> {
    let mut p = specimen.loading.clone().ok_or(SolverError::NotLoading)?;
    p.scheme = scheme;
    p.snapshots = snapshots;
    Ok(p)
}

/// The load-displacement history of a fracture run as a table: increment,
/// `<displacement>` [mm], `<load>` [kN], broken bonds, stored and dissipated
/// energy [J], residual [-]. `displacement` gives a row's displacement [m]
/// and `load` the case's load [N] from the driver's reaction [N] (the
/// cases differ in what they call the load: one grip, the load line, a pin).
pub(crate) fn history_table<const D: usize>(
    name: &str,
    r: &LoadingReport<D>,
    (displacement_column, displacement): (&str, &dyn Fn(&HistoryRow) -> f64),
    (load_column, load): (&str, &dyn Fn(f64) -> f64),
) -> Table {
    let mut t = Table::new(
        name,
        &[
            "increment",
            displacement_column,
            load_column,
            "broken",
            "stored_J",
            "dissipated_J",
            "residual",
        ],
    );
    for h in &r.history {
        t.push(vec![
            h.increment as f64,
            1e3 * displacement(h),
            1e-3 * load(h.reaction),
            h.broken as f64,
            h.stored_energy,
            h.dissipated_energy,
            h.residual,
        ]);
    }
    t
}
