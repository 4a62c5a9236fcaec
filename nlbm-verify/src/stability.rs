//! The stability tool behind `nlbm stability` and the `stability` case:
//! Bloch-wave analysis of the infinite lattice ([`nlbm_core::stability`])
//! for a dimension, plane mode, bond model, surface correction, tangential
//! form and Poisson's ratio, with the input checked by
//! [`nlbm_core::stability::check_bonds_poisson_ratio`] for the lattice asked
//! for ([`LatticeChoice`]: the finite-lattice warnings depend on the bonds
//! and on the surface correction, the infinite lattice on the bonds only).

use crate::error::Error;
use crate::io::{write_atomic, Table};
use crate::plot::{draw, Figure, Series, Style};
use nlbm_cases::scene::{name_of, BONDS, SURFACES};
use nlbm_core::material::{BondModel, Section};
use nlbm_core::stability::{
    bloch_with_bonds, check_bonds_poisson_ratio, Assessment, BlochParams, Policy, StabilityError,
    TangentialForm, Verdict,
};
use nlbm_core::surface::Method as SurfaceMethod;
use std::f64::consts::PI;
use std::path::Path;

/// A command line `nlbm stability` cannot run (exit 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UsageError {
    /// A plane mode with a 3D lattice.
    #[error(
        "--plane {0} is not allowed with --dim 3: a plane mode (stress|strain) applies to --dim \
         2 only"
    )]
    PlaneIn3d(String),
    /// An unknown plane mode.
    #[error("--plane {0} is not allowed: expected stress or strain")]
    Plane(String),
    /// A 2D lattice without its plane mode.
    #[error("--dim 2 needs --plane stress or --plane strain")]
    NoPlane,
    /// A dimension other than 2 or 3.
    #[error("--dim {0} is not allowed: expected 2 or 3")]
    Dim(usize),
    /// An unknown tangential form.
    #[error("--form {0} is not allowed: expected paper, variational or pairwise")]
    Form(String),
    /// An unknown bond model.
    #[error("--bonds {0} is not allowed: expected nlbm, classical or nlbm-dilatation")]
    Bonds(String),
    /// An unknown surface correction.
    #[error("--surface {0} is not allowed: expected none or line-end")]
    Surface(String),
    /// A sweep that is not `FROM:TO:STEP` with `STEP > 0`, `TO > FROM`.
    #[error("--sweep {spec} is not allowed: {why}")]
    Sweep {
        /// The sweep as given.
        spec: String,
        /// What is wrong.
        why: String,
    },
    /// Options that do not go together, or one missing.
    #[error("{0}")]
    Options(&'static str),
    /// A Poisson's ratio outside the calibration's range.
    #[error("--nu {nu}: {source}")]
    Nu {
        /// The value given.
        nu: f64,
        /// Why it is refused.
        #[source]
        source: StabilityError,
    },
}

/// Thickness of the 2D sections analysed [m]: `K` does not depend on it
/// (module docs of `nlbm_core::stability`).
const THICKNESS: f64 = 1e-3;

/// The section of `dim` (2 or 3) and plane mode (`stress`, `strain`, only
/// in 2D).
///
/// # Errors
/// A message naming the flag, the value and what is allowed.
pub fn section(dim: usize, plane: Option<&str>) -> Result<Section, UsageError> {
    match (dim, plane) {
        (3, None) => Ok(Section::Solid),
        (3, Some(p)) => Err(UsageError::PlaneIn3d(p.to_string())),
        (2, Some("stress")) => Ok(Section::PlaneStress {
            thickness: THICKNESS,
        }),
        (2, Some("strain")) => Ok(Section::PlaneStrain {
            thickness: THICKNESS,
        }),
        (2, Some(p)) => Err(UsageError::Plane(p.to_string())),
        (2, None) => Err(UsageError::NoPlane),
        (d, _) => Err(UsageError::Dim(d)),
    }
}

/// Parses a tangential form: `paper`, `variational` or `pairwise`.
///
/// # Errors
/// A message listing the valid names.
pub fn form(s: &str) -> Result<TangentialForm, UsageError> {
    TangentialForm::ALL
        .into_iter()
        .find(|f| f.name() == s)
        .ok_or_else(|| UsageError::Form(s.to_string()))
}

/// The lattice a stability question is about, as a scene's `[lattice]`
/// gives it: the bonds and the surface correction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeChoice {
    /// `[lattice] bonds`.
    pub bonds: BondModel,
    /// `[lattice] surface` (`None`: uncorrected).
    pub surface: Option<SurfaceMethod>,
}

impl Default for LatticeChoice {
    /// The paper's lattice: NLBM bonds, no surface correction.
    fn default() -> Self {
        Self {
            bonds: BondModel::Nlbm,
            surface: None,
        }
    }
}

impl LatticeChoice {
    /// The lattice of `--bonds` and `--surface` (scene names; absent: the
    /// default's).
    ///
    /// # Errors
    /// A message naming the flag, the value and the names allowed.
    pub fn parse(bonds: Option<&str>, surface: Option<&str>) -> Result<Self, UsageError> {
        fn named<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
            table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
        }
        let mut c = Self::default();
        if let Some(b) = bonds {
            c.bonds = named(&BONDS, b).ok_or_else(|| UsageError::Bonds(b.to_string()))?;
        }
        if let Some(f) = surface {
            c.surface = named(&SURFACES, f).ok_or_else(|| UsageError::Surface(f.to_string()))?;
        }
        Ok(c)
    }

    /// `""` for the default lattice, else `", <bonds> bonds, <surface>
    /// surface correction"` (the parts that differ), for the report line.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        if self.bonds != BondModel::Nlbm {
            s.push_str(&format!(", {} bonds", name_of(&BONDS, &self.bonds)));
        }
        if self.surface.is_some() {
            s.push_str(&format!(
                ", {} surface correction",
                name_of(&SURFACES, &self.surface)
            ));
        }
        s
    }

    /// The classification of `nu` for this lattice ([`Policy::Warn`]).
    ///
    /// # Errors
    /// The calibration's range error.
    pub fn check(
        &self,
        section: Section,
        form: TangentialForm,
        nu: f64,
    ) -> Result<Assessment, StabilityError> {
        let (b, f, w) = (self.bonds, self.surface, Policy::Warn);
        match section {
            Section::Solid => check_bonds_poisson_ratio::<3>(section, b, f, form, nu, w),
            _ => check_bonds_poisson_ratio::<2>(section, b, f, form, nu, w),
        }
    }
}

/// Parses `FROM:TO:STEP` into the values `FROM, FROM + STEP, ...` up to
/// `TO` (included when it falls on the grid within 1e-9 of a step).
///
/// # Errors
/// A message naming `--sweep` and what is wrong.
pub fn sweep_values(spec: &str) -> Result<Vec<f64>, UsageError> {
    let parts: Vec<&str> = spec.split(':').collect();
    let bad = |why: &str| UsageError::Sweep {
        spec: spec.to_string(),
        why: why.to_string(),
    };
    if parts.len() != 3 {
        return Err(bad("expected FROM:TO:STEP, e.g. -0.4:0.45:0.05"));
    }
    let nums: Vec<f64> = parts
        .iter()
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| bad(&format!("not a number ({e})")))?;
    let (from, to, step) = (nums[0], nums[1], nums[2]);
    if !(from.is_finite() && to.is_finite() && step.is_finite()) {
        return Err(bad("FROM, TO and STEP must be finite"));
    }
    if !(step > 0.0 && to > from) {
        return Err(bad("needs STEP > 0 and TO > FROM"));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > 500 {
        return Err(bad(&format!("{n} values: at most 500")));
    }
    Ok((0..n).map(|k| from + k as f64 * step).collect())
}

/// One analysed point.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Tangential form.
    pub form: TangentialForm,
    /// Poisson's ratio [-].
    pub nu: f64,
    /// Minimum over the zone of `min Re lambda(K(q)) / (E |q a|^2)` [-].
    pub min_ratio: f64,
    /// Where (`q a / pi`).
    pub q_over_pi: Vec<f64>,
    /// Stable, marginal or unstable.
    pub verdict: Verdict,
    /// What [`check_bonds_poisson_ratio`] says (with [`Policy::Warn`]).
    pub assessment: Assessment,
}

/// Bloch-wave analysis of one point, the input first checked against the
/// calibration's range and classified against the stability analysis
/// (warnings, not errors: the tool reports instability, it does not refuse
/// to look at it).
///
/// # Errors
/// The calibration's range error, or a failed eigen-analysis.
pub fn analyse(
    section: Section,
    lattice: &LatticeChoice,
    form: TangentialForm,
    nu: f64,
    params: &BlochParams,
) -> Result<Point, StabilityError> {
    let assessment = lattice.check(section, form, nu)?;
    let b = lattice.bonds;
    let r = match section {
        Section::Solid => {
            let r = bloch_with_bonds::<3>(section, nu, b, form, params)?;
            (r.min_ratio, r.q_min.to_vec(), r.verdict)
        }
        _ => {
            let r = bloch_with_bonds::<2>(section, nu, b, form, params)?;
            (r.min_ratio, r.q_min.to_vec(), r.verdict)
        }
    };
    Ok(Point {
        form,
        nu,
        min_ratio: r.0,
        q_over_pi: r.1.iter().map(|q| q / PI).collect(),
        verdict: r.2,
        assessment,
    })
}

/// Short file-name stem of a section: `3d`, `plane_stress`, `plane_strain`.
pub fn stem(section: Section) -> &'static str {
    match section {
        Section::Solid => "3d",
        Section::PlaneStress { .. } => "plane_stress",
        Section::PlaneStrain { .. } => "plane_strain",
    }
}

/// The sweep of `form` over `nus` as a table `<stem>_<form>` (then
/// `_<bonds>` for bonds other than the NLBM's): `nu`, `min_ratio`,
/// `qa_<axis>_over_pi`, `stable` (1 stable, 0 marginal, -1 unstable),
/// `zero` (the stability bound, for plots).
///
/// # Errors
/// As [`analyse`], for the first value that fails.
pub fn sweep_table(
    section: Section,
    lattice: &LatticeChoice,
    form: TangentialForm,
    nus: &[f64],
    params: &BlochParams,
) -> Result<(Table, Vec<Point>), StabilityError> {
    let axes: &[&str] = if section == Section::Solid {
        &["qa_x_over_pi", "qa_y_over_pi", "qa_z_over_pi"]
    } else {
        &["qa_x_over_pi", "qa_y_over_pi"]
    };
    let mut cols = vec!["nu", "min_ratio"];
    cols.extend_from_slice(axes);
    cols.extend_from_slice(&["stable", "zero"]);
    let bonds = match lattice.bonds {
        BondModel::Nlbm => String::new(),
        b => format!("_{}", name_of(&BONDS, &b).replace('-', "_")),
    };
    let mut t = Table::new(&format!("{}_{}{bonds}", stem(section), form.name()), &cols);
    let mut points = Vec::new();
    for &nu in nus {
        let p = analyse(section, lattice, form, nu, params)?;
        let mut row = vec![p.nu, p.min_ratio];
        row.extend_from_slice(&p.q_over_pi);
        row.push(verdict_code(p.verdict));
        row.push(0.0);
        t.push(row);
        points.push(p);
    }
    Ok((t, points))
}

/// 1 stable, 0 marginal, -1 unstable.
pub fn verdict_code(v: Verdict) -> f64 {
    match v {
        Verdict::Stable => 1.0,
        Verdict::Marginal => 0.0,
        Verdict::Unstable => -1.0,
    }
}

/// A figure of the minimum ratio against nu of the given tables (paths
/// relative to the output folder, one series each, labelled by `labels`).
pub fn ratio_figure(file: &str, title: &str, tables: &[(String, String)]) -> Figure {
    let mut series: Vec<Series> = tables
        .iter()
        .map(|(path, label)| Series {
            table: path.clone(),
            x: "nu".into(),
            y: "min_ratio".into(),
            label: label.clone(),
            style: Style::LinePoints,
        })
        .collect();
    if let Some((path, _)) = tables.first() {
        series.push(Series {
            table: path.clone(),
            x: "nu".into(),
            y: "zero".into(),
            label: "stability bound (0)".into(),
            style: Style::Line,
        });
    }
    Figure::Lines {
        file: file.into(),
        title: title.into(),
        x_label: "Poisson's ratio nu [-]".into(),
        y_label: "min lambda_min(K(q)) / (E |q a|^2) [-]".into(),
        log_x: false,
        log_y: false,
        series,
    }
}

/// `nlbm stability --sweep`: writes `<out>/<stem>_<form>.csv` and `.png`
/// for each form; returns the files written and the points.
///
/// # Errors
/// An analysis or I/O error, as a message.
pub fn write_sweep(
    section: Section,
    lattice: &LatticeChoice,
    forms: &[TangentialForm],
    nus: &[f64],
    out: &Path,
    params: &BlochParams,
) -> Result<(Vec<String>, Vec<Point>), Error> {
    let mut files = Vec::new();
    let mut all = Vec::new();
    for &f in forms {
        let (t, points) = sweep_table(section, lattice, f, nus, params)?;
        let csv = format!("{}.csv", t.name);
        write_atomic(&out.join(&csv), t.to_csv().as_bytes())?;
        let fig = ratio_figure(
            &format!("{}.png", t.name),
            &format!(
                "Bloch-wave stability, {}, {} form",
                section.name(),
                f.name()
            ),
            &[(csv.clone(), format!("{} form", f.name()))],
        );
        draw(&fig, out)?;
        files.push(csv);
        files.push(fig.file().to_string());
        all.extend(points);
    }
    Ok((files, all))
}
