//! The harness's files: written whole or not at all (the runner's
//! [`nlbm_cases::runner::files::write_atomic`]), and CSV tables.

use crate::error::Error;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file, then rename), as
/// the runner writes its result files.
///
/// # Errors
/// Any I/O error, with the path in the message ([`Error::Write`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    Ok(nlbm_cases::runner::files::write_atomic(path, bytes)?)
}

/// A table of named numeric columns, written as CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File stem (`<name>.csv`).
    pub name: String,
    /// Column names, with units in brackets.
    pub columns: Vec<String>,
    /// Rows; NaN is written as an empty field (a missing value), never as
    /// "NaN".
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table.
    pub fn new(name: &str, columns: &[&str]) -> Self {
        Self {
            name: name.to_string(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; its length must match the columns.
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row);
    }

    /// CSV text.
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            let cells: Vec<String> = r
                .iter()
                .map(|v| {
                    if v.is_finite() {
                        format!("{v:e}")
                    } else {
                        String::new()
                    }
                })
                .collect();
            s.push_str(&cells.join(","));
            s.push('\n');
        }
        s
    }

    /// Reads a CSV written by [`Table::to_csv`] (or any numeric CSV with a
    /// header); empty fields read as NaN.
    ///
    /// # Errors
    /// Unreadable file or a non-numeric field, with the path and line.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let csv = |source| Error::Csv {
            path: path.display().to_string(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(csv)?;
        let columns: Vec<String> = rdr
            .headers()
            .map_err(csv)?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for (line, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(csv)?;
            let row = rec
                .iter()
                .map(|f| {
                    let f = f.trim();
                    if f.is_empty() {
                        Ok(f64::NAN)
                    } else {
                        f.parse::<f64>().map_err(|source| Error::NotANumber {
                            path: path.display().to_string(),
                            line: line + 2,
                            field: f.to_string(),
                            source,
                        })
                    }
                })
                .collect::<Result<Vec<f64>, Error>>()?;
            rows.push(row);
        }
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        Ok(Self {
            name,
            columns,
            rows,
        })
    }

    /// The values of column `name`.
    ///
    /// # Errors
    /// When the column does not exist.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, Error> {
        let k = self
            .columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| Error::NoColumn {
                table: self.name.clone(),
                column: name.to_string(),
                columns: self.columns.clone(),
            })?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }
}
