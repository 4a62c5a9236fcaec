//! Reference data from `reference-data/`, each file with its provenance in
//! a `.meta.toml` beside it. Tests and the harness read the committed CSVs;
//! no FEM code is needed to run them.

use crate::error::Error;
use crate::io::Table;
use std::path::PathBuf;

/// The `reference-data/` folder: `$NLBM_REFERENCE_DATA` if set, else the
/// one of this source tree.
pub fn root() -> PathBuf {
    std::env::var_os("NLBM_REFERENCE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../reference-data")))
}

/// A displacement field sampled at points: columns `x,y,z,ux,uy,uz` [m].
#[derive(Debug, Clone)]
pub struct PointField {
    /// Path relative to `reference-data/`.
    pub source: String,
    /// Sample points [m].
    pub points: Vec<[f64; 3]>,
    /// Displacements [m].
    pub u: Vec<[f64; 3]>,
    /// FEM code, version, element and size from the meta file, for the report.
    pub provenance: String,
}

/// Loads `reference-data/<rel>` as a [`PointField`].
///
/// # Errors
/// A message naming the file when it is missing, lacks a column or has a
/// non-numeric or missing value.
pub fn point_field(rel: &str) -> Result<PointField, Error> {
    let path = root().join(rel);
    let t = Table::read(&path)?;
    let col = |n: &str| t.column(n);
    let (x, y, z) = (col("x")?, col("y")?, col("z")?);
    let (ux, uy, uz) = (col("ux")?, col("uy")?, col("uz")?);
    let mut points = Vec::with_capacity(x.len());
    let mut u = Vec::with_capacity(x.len());
    for i in 0..x.len() {
        let p = [x[i], y[i], z[i]];
        let v = [ux[i], uy[i], uz[i]];
        if p.iter().chain(v.iter()).any(|c| !c.is_finite()) {
            return Err(Error::MissingValue {
                path: path.display().to_string(),
                row: i + 2,
            });
        }
        points.push(p);
        u.push(v);
    }
    let meta = path.with_extension("meta.toml");
    let provenance = std::fs::read_to_string(&meta)
        .map(|s| {
            s.lines()
                .filter(|l| {
                    let key = l.split('=').next().unwrap_or("").trim();
                    matches!(key, "fem" | "scikit_fem_version" | "element" | "n_dofs")
                })
                .map(str::trim)
                .collect::<Vec<_>>()
                .join("; ")
        })
        .unwrap_or_else(|_| format!("(no {} found)", meta.display()));
    Ok(PointField {
        source: format!("reference-data/{rel}"),
        points,
        u,
        provenance,
    })
}
