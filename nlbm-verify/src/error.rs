//! The error type of the harness: every way a case, a report or a result
//! file can fail, with the file or the run it concerns.

use nlbm_cases::solver::SolverError;
use nlbm_core::bc::BoundaryError;
use nlbm_core::lattice::LatticeError;
use nlbm_core::material::MaterialError;
use nlbm_core::solver::loading::LoadingError;
use nlbm_core::solver::preload::PreloadError;
use nlbm_core::solver::SolveError;
use nlbm_core::stability::StabilityError;
use thiserror::Error;

/// Why the harness could not do what it was asked.
#[derive(Debug, Error)]
pub enum Error {
    /// A file or folder could not be read, made or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A CSV file could not be read.
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: String,
        /// What the reader said.
        #[source]
        source: csv::Error,
    },
    /// A CSV field that is not a number.
    #[error("{path} line {line}: `{field}`: {source}")]
    NotANumber {
        /// The file.
        path: String,
        /// Line, 1-based, the header being line 1.
        line: usize,
        /// The field as written.
        field: String,
        /// Why it is not a number.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// A table without a column a case needs.
    #[error("table {table} has no column `{column}` ({columns:?})")]
    NoColumn {
        /// The table.
        table: String,
        /// The column asked for.
        column: String,
        /// The columns it has.
        columns: Vec<String>,
    },
    /// A reference value that is missing or not finite.
    #[error("{path}: missing or non-finite value in row {row}")]
    MissingValue {
        /// The file.
        path: String,
        /// Row, 1-based, the header being row 1.
        row: usize,
    },
    /// A reference value that is not finite.
    #[error("{path}: non-finite value in row {row}")]
    NonFinite {
        /// The file.
        path: String,
        /// Row, 1-based, the header being row 1.
        row: usize,
    },
    /// A reference file without the row a run needs.
    #[error("{path} has no row for {what}")]
    NoRow {
        /// The file.
        path: String,
        /// The row's key, e.g. `beta = 15`.
        what: String,
    },
    /// A JSON file that could not be read or written.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: String,
        /// What serde_json said.
        #[source]
        source: serde_json::Error,
    },
    /// A table row of the wrong length (the table is not written).
    #[error(
        "{table}: row {row} holds {values} values for {columns} columns ({names}); not written"
    )]
    RowLength {
        /// The table's file.
        table: String,
        /// Row, from 0.
        row: usize,
        /// Values in the row.
        values: usize,
        /// Columns of the table.
        columns: usize,
        /// The column names, comma-separated.
        names: String,
    },
    /// A ParaView series frame that cannot be written.
    #[error("series {stem}: {problem}")]
    Series {
        /// The series.
        stem: String,
        /// What is wrong with the frame.
        problem: String,
    },
    /// A result file (of the runner's writers: an atomic write, a `.vtu`
    /// file or series) that could not be written.
    #[error(transparent)]
    Write(#[from] nlbm_cases::runner::files::WriteError),
    /// The plotting library refused (its own words).
    #[error("{0}")]
    Draw(String),
    /// A figure that could not be drawn.
    #[error("figure {file}: {message}")]
    Figure {
        /// The figure's file.
        file: String,
        /// What the plotting library said.
        message: String,
    },
    /// A case name that does not exist.
    #[error("unknown case `{name}`: expected one of {known}")]
    UnknownCase {
        /// The name given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// `--update` on a report of another fidelity.
    #[error("--update: {path} holds a {found} run, not {wanted}")]
    UpdateFidelity {
        /// The report's `results.json`.
        path: String,
        /// Its fidelity.
        found: String,
        /// The fidelity asked for.
        wanted: String,
    },
    /// A repeated run that did not reproduce the first.
    #[error("the repeated {case} run differs from the first: not deterministic")]
    NotDeterministic {
        /// The case's short name.
        case: &'static str,
    },
    /// A lattice too small or too thin to read a modulus from.
    #[error(
        "no apparent modulus: the central half of a {counts:?} lattice does not extend along x \
         (fitted strain {strain:e})"
    )]
    NoModulus {
        /// Cells per axis.
        counts: Vec<usize>,
        /// The fitted axial strain [-].
        strain: f64,
    },
    /// An elastic start of a case that cannot be made.
    #[error("{case}: {source}")]
    Preload {
        /// The case's name.
        case: &'static str,
        /// Why.
        #[source]
        source: PreloadError,
    },
    /// A specimen without the failure criterion its case needs.
    #[error("{case}: the specimen has no failure criterion")]
    NoFailure {
        /// The case's name.
        case: &'static str,
    },
    /// A command line that cannot run.
    #[error(transparent)]
    Usage(#[from] crate::stability::UsageError),
    /// A cut-energy table or command line that cannot be made.
    #[error(transparent)]
    CutEnergy(#[from] crate::cut_energy::UsageError),
    /// A checkpoint file that cannot be read.
    #[error(transparent)]
    Checkpoint(#[from] nlbm_cases::runner::checkpoint::CheckpointError),
    /// A case builder or the case registry refused.
    #[error(transparent)]
    Case(#[from] nlbm_cases::Error),
    /// A solve or loading run gave no result.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// A direct solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// A loading run could not start.
    #[error(transparent)]
    Loading(#[from] LoadingError),
    /// A lattice the model refused.
    #[error(transparent)]
    Lattice(#[from] LatticeError),
    /// A material the model refused.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// A boundary condition or selection the model refused.
    #[error(transparent)]
    Boundary(#[from] BoundaryError),
    /// A stability analysis that could not be made.
    #[error(transparent)]
    Stability(#[from] StabilityError),
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}
