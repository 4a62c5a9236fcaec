//! The lattice's cut energy as tables and text: `nlbm cut-energy` and the
//! lattice-orientation case's `cut_energy.csv` ([`nlbm_core::cut_energy`]
//! computes it).

use crate::io::Table;
use nlbm_core::cut_energy::{self as cut, Cut};
use nlbm_core::space::{Dim, Space};
use std::fmt::Write as _;

/// A command line `nlbm cut-energy` cannot run (exit 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UsageError {
    /// A dimension other than 2 or 3.
    #[error("--dim {0} is not allowed: expected 2 or 3")]
    Dim(usize),
    /// A fracture energy that is not a positive finite number.
    #[error("--gc {0} is not allowed: give the fracture energy as a finite number > 0 [J/m^2]")]
    Gc(f64),
    /// An angle step outside (0, 90] deg.
    #[error("--step {0} is not allowed: give a finite angle step in (0, 90] [deg]")]
    Step(f64),
    /// A step with a 3D lattice.
    #[error("--step goes with --dim 2 only: the 3D table lists named planes")]
    StepIn3d,
}

/// Angle step of the 2D table of `nlbm cut-energy` [deg]: the
/// lattice-orientation case's angles.
pub const DEFAULT_STEP_DEG: f64 = 7.5;

/// The 2D cut over the normal's angle to the lattice x axis, from 0 to 90
/// deg in steps of `step_deg` [deg] (90 included when the step divides
/// it), as table `name` with the columns `normal_deg` [deg] (also the
/// load angle phi of a straight-on crack in the lattice-orientation case),
/// `crack_deg` [deg] (the crack's direction, normal + 90), `bonds_cut`
/// [-] (`S`, bonds cut per spacing and thickness) and `gamma_over_min`
/// [-]; with `gc` [J/m^2] also `gamma_j_m2`.
///
/// # Errors
/// [`UsageError::Step`] for a step that is not in (0, 90] deg,
/// [`UsageError::Gc`] for a `gc` that is not a positive finite number.
pub fn angle_table(name: &str, step_deg: f64, gc: Option<f64>) -> Result<Table, UsageError> {
    if !(step_deg.is_finite() && step_deg > 0.0 && step_deg <= 90.0) {
        return Err(UsageError::Step(step_deg));
    }
    let gc = gc.map(check_gc).transpose()?;
    let mut columns = vec!["normal_deg", "crack_deg", "bonds_cut", "gamma_over_min"];
    if gc.is_some() {
        columns.push("gamma_j_m2");
    }
    let mut t = Table::new(name, &columns);
    let min = cut::extremes::<2>().min.bonds_cut;
    // integer steps: no drift over the range, 90 met exactly when it is one
    let steps = (90.0 / step_deg + 1e-9).floor() as usize;
    for k in 0..=steps {
        let deg = k as f64 * step_deg;
        let s = s_2d(deg);
        let mut row = vec![deg, deg + 90.0, s, s / min];
        if let Some(g) = gc {
            row.push(g * (s / cut::axis_bonds_cut::<2>()));
        }
        t.push(row);
    }
    Ok(t)
}

/// `S` of the 2D normal at `normal_deg` [deg].
pub fn s_2d(normal_deg: f64) -> f64 {
    // (cos, sin) is a unit vector to far better than the check's tolerance
    cut::bonds_cut::<2>(&cut::normal_2d(normal_deg)).unwrap_or(f64::NAN)
}

fn check_gc(gc: f64) -> Result<f64, UsageError> {
    if gc.is_finite() && gc > 0.0 {
        Ok(gc)
    } else {
        Err(UsageError::Gc(gc))
    }
}

/// The text `nlbm cut-energy` prints: a table (2D: over the normal's angle
/// in steps of `step_deg` [deg], [`DEFAULT_STEP_DEG`] when `None`; 3D: the
/// named planes and the extremes), then the minimum, the maximum and
/// max/min. With `gc` [J/m^2] a column of `Gamma` [J/m^2].
///
/// # Errors
/// [`UsageError`] for a dimension other than 2 or 3, a bad `gc` or step,
/// or a step with `dim = 3`.
pub fn report(dim: usize, gc: Option<f64>, step_deg: Option<f64>) -> Result<String, UsageError> {
    let gc = gc.map(check_gc).transpose()?;
    match dim {
        2 => report_2d(gc, step_deg.unwrap_or(DEFAULT_STEP_DEG)),
        3 if step_deg.is_some() => Err(UsageError::StepIn3d),
        3 => Ok(report_3d(gc)),
        d => Err(UsageError::Dim(d)),
    }
}

/// The heading shared by both dimensions.
fn heading<const D: usize>(lattice: &str, out: &mut String)
where
    Dim<D>: Space<D>,
{
    let _ = writeln!(
        out,
        "{D}D {lattice} ({} bonds, {} families): cut energy Gamma(m) = Gc S(m) / S(axis)\n\
         S(m) = sum over families |e_f . m|, the bonds cut per cell cross-section; S(axis) = \
         {} (Gamma = Gc)",
        <Dim<D> as Space<D>>::STENCIL.len(),
        cut::families::<D>().len(),
        cut::axis_bonds_cut::<D>()
    );
}

/// The closing lines: where the extremes are and their ratio.
fn extremes_lines<const D: usize>(where_: impl Fn(&Cut<D>) -> String, out: &mut String)
where
    Dim<D>: Space<D>,
{
    let e = cut::extremes::<D>();
    let _ = writeln!(
        out,
        "min: S = {:.4} at normal {}",
        e.min.bonds_cut,
        where_(&e.min)
    );
    let _ = writeln!(
        out,
        "max: S = {:.4} at normal {}",
        e.max.bonds_cut,
        where_(&e.max)
    );
    let _ = writeln!(out, "max/min = {:.4}", e.ratio());
}

fn report_2d(gc: Option<f64>, step_deg: f64) -> Result<String, UsageError> {
    let t = angle_table("cut_energy", step_deg, gc)?;
    let mut out = String::new();
    heading::<2>("square lattice", &mut out);
    let _ = write!(
        out,
        "{:>12} {:>12} {:>8} {:>16}",
        "normal [deg]", "crack [deg]", "S", "Gamma/Gamma_min"
    );
    let _ = writeln!(
        out,
        "{}",
        if gc.is_some() {
            "    Gamma [J/m^2]"
        } else {
            ""
        }
    );
    for r in &t.rows {
        let _ = write!(
            out,
            "{:>12.2} {:>12.2} {:>8.4} {:>16.4}",
            r[0], r[1], r[2], r[3]
        );
        match r.get(4) {
            Some(g) => {
                let _ = writeln!(out, " {g:>16.6e}");
            }
            None => out.push('\n'),
        }
    }
    extremes_lines::<2>(
        |c| {
            format!(
                "{} ({:.2} deg)",
                c.name(),
                c.normal[1].atan2(c.normal[0]).to_degrees()
            )
        },
        &mut out,
    );
    Ok(out)
}

fn report_3d(gc: Option<f64>) -> String {
    let e = cut::extremes::<3>();
    let mut rows = cut::named::<3>();
    for c in [e.min, e.max] {
        if !rows.iter().any(|r| r.direction == c.direction) {
            rows.push(c);
        }
    }
    let mut out = String::new();
    heading::<3>("cubic lattice", &mut out);
    let _ = write!(
        out,
        "{:>8} {:>26} {:>8} {:>16}",
        "planes", "unit normal", "S", "Gamma/Gamma_min"
    );
    let _ = writeln!(
        out,
        "{}",
        if gc.is_some() {
            "    Gamma [J/m^2]"
        } else {
            ""
        }
    );
    for c in &rows {
        let n = format!(
            "({:.4}, {:.4}, {:.4})",
            c.normal[0], c.normal[1], c.normal[2]
        );
        let _ = write!(
            out,
            "{:>8} {n:>26} {:>8.4} {:>16.4}",
            c.name(),
            c.bonds_cut,
            c.bonds_cut / e.min.bonds_cut
        );
        match gc {
            Some(g) => {
                let _ = writeln!(out, " {:>16.6e}", c.energy(g));
            }
            None => out.push('\n'),
        }
    }
    extremes_lines::<3>(Cut::name, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_2d_table_spans_0_to_90_deg() {
        let t = angle_table("t", 7.5, Some(2.0)).unwrap();
        assert_eq!(t.rows.len(), 13);
        assert_eq!(t.rows[12][0], 90.0);
        // along an axis the cut costs Gc
        assert_eq!(t.rows[0][4], 2.0);
        assert_eq!(t.rows[6][3], 1.0);
        for bad in [0.0, -1.0, 91.0, f64::NAN] {
            assert!(matches!(
                angle_table("t", bad, None),
                Err(UsageError::Step(_))
            ));
        }
    }

    #[test]
    fn the_report_names_the_extremes() {
        let r2 = report(2, None, None).unwrap();
        assert!(
            r2.contains("min: S = 2.8284 at normal {11} (45.00 deg)"),
            "{r2}"
        );
        assert!(
            r2.contains("max: S = 3.1623 at normal {31} (18.43 deg)"),
            "{r2}"
        );
        assert!(r2.contains("max/min = 1.1180"), "{r2}");
        let r3 = report(3, Some(10.0), None).unwrap();
        assert!(r3.contains("min: S = 5.0000 at normal {100}"), "{r3}");
        assert!(r3.contains("max: S = 5.9161 at normal {531}"), "{r3}");
        assert!(r3.contains("max/min = 1.1832"), "{r3}");
        assert_eq!(report(4, None, None), Err(UsageError::Dim(4)));
        assert_eq!(report(3, None, Some(5.0)), Err(UsageError::StepIn3d));
        assert_eq!(report(2, Some(-1.0), None), Err(UsageError::Gc(-1.0)));
    }
}
