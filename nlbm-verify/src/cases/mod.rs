//! The verification of each paper case: what it runs, measures and checks.
//!
//! Each case file reads as a test specification: its gates first (a
//! [`crate::compare::Gate`] per row: quantity, unit, reference source,
//! tolerance and the reason for it), then short functions for the runs,
//! the measurements, the checks and the figures.

mod aa_plate;
mod block;
mod jenq_shah;
mod orientation;
pub use aa_plate::{plate_angles, PlateAngles};
pub use orientation::{ensemble_statistics, plate_deviations};
mod sen;
mod stability;

use crate::compare::KnownGap;
use crate::context::Context;
use crate::error::Error;
use crate::io::Table;
use crate::plot::{Figure, Series, Style};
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
    /// The gates this case's model is known to miss, with the fidelities,
    /// the reason and where it is documented: each is judged
    /// [`Verdict::KnownGap`](crate::compare::Verdict::KnownGap) while it
    /// fails, and fails the run once it passes. None by default.
    fn known_gaps(&self) -> &'static [KnownGap] {
        &[]
    }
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
        Box::new(orientation::LatticeOrientationCase),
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
    p.scheme = p.scheme.as_kind(scheme);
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

/// One quantity of a rate study: its table column (with the unit in it,
/// e.g. `failure_angle_deg`), its axis label with the unit, its value at
/// each rate of the study and the rate-free value of the same lattice.
pub(crate) struct RateQuantity<'a> {
    /// Column name.
    pub column: &'a str,
    /// Axis label, with the unit.
    pub label: &'a str,
    /// Value at each rate of [`rate_figures`]'s `rates`.
    pub values: Vec<f64>,
    /// The rate-free (event-driven) value: the line the rates should reach.
    pub rate_free: f64,
}

/// The rate study as one figure per quantity: the
/// quantity against the loading rate [m/step, plotted in mm/step, log
/// scale] of the paper's one-step-per-increment scheme, the paper's rate
/// marked by a vertical line and the rate-free value as the horizontal
/// line the rates should reach. Writes the tables `<stem>`,
/// `<stem>_rate_free` and `<stem>_paper_rate` and the figures
/// `<stem>_<column>.png`; `what` names the specimen and lattice in the
/// captions.
///
/// # Errors
/// An I/O error writing a table.
pub(crate) fn rate_figures(
    ctx: &mut Context,
    (stem, what): (&str, &str),
    rates: &[f64],
    paper_rate: f64,
    quantities: &[RateQuantity],
) -> Result<(), Error> {
    let c = ctx.case().to_string();
    let columns: Vec<&str> = std::iter::once("rate_mm_per_step")
        .chain(quantities.iter().map(|q| q.column))
        .collect();
    let mut points = Table::new(stem, &columns);
    for (k, r) in rates.iter().enumerate() {
        points.push(
            std::iter::once(1e3 * r)
                .chain(quantities.iter().map(|q| q.values[k]))
                .collect(),
        );
    }
    // the horizontal line spans the rates shown, the paper's included
    let lo = rates.iter().copied().fold(paper_rate, f64::min);
    let hi = rates.iter().copied().fold(paper_rate, f64::max);
    let mut free = Table::new(&format!("{stem}_rate_free"), &columns);
    for x in [lo, hi] {
        free.push(
            std::iter::once(1e3 * x)
                .chain(quantities.iter().map(|q| q.rate_free))
                .collect(),
        );
    }
    // the vertical marker spans every value of its quantity (a missing
    // value when none was measured: an empty field, not an infinity)
    let range = |q: &RateQuantity| {
        let (a, b) = q
            .values
            .iter()
            .copied()
            .chain(std::iter::once(q.rate_free))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if a <= b {
            (a, b)
        } else {
            (f64::NAN, f64::NAN)
        }
    };
    let mut mark = Table::new(&format!("{stem}_paper_rate"), &columns);
    for end in [0, 1] {
        mark.push(
            std::iter::once(1e3 * paper_rate)
                .chain(quantities.iter().map(|q| {
                    let (a, b) = range(q);
                    if end == 0 {
                        a
                    } else {
                        b
                    }
                }))
                .collect(),
        );
    }
    for t in [&points, &free, &mark] {
        ctx.table(t)?;
    }
    for q in quantities {
        let series = |table: &Table, label: String, style| Series {
            table: format!("{c}/{}.csv", table.name),
            x: "rate_mm_per_step".into(),
            y: q.column.into(),
            label,
            style,
        };
        ctx.figure(Figure::Lines {
            file: format!("{c}/{stem}_{}.png", q.column),
            title: format!("{what}: {} against the loading rate", q.label),
            x_label: "displacement per relaxation step [mm/step]".into(),
            y_label: q.label.into(),
            log_x: true,
            log_y: false,
            series: vec![
                series(
                    &points,
                    "the paper's scheme (one relaxation step per increment)".into(),
                    Style::LinePoints,
                ),
                series(&free, "rate-free (event-driven)".into(), Style::Line),
                series(
                    &mark,
                    format!("the paper's rate, {:.1e} mm/step", 1e3 * paper_rate),
                    Style::Line,
                ),
            ],
        });
    }
    Ok(())
}
