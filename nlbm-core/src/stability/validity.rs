//! Input checks that follow the stability analysis: where a combination of
//! dimension, section, tangential form and Poisson's ratio lies relative to
//! the stable region measured by this module ([module docs](super)).
//!
//! | dimension / section | form | calibration | infinite lattice (Bloch) | finite lattice: warning above |
//! |---|---|---|---|---|
//! | 3D | paper | -0.5 < nu < 0.5 | stable on the whole range (mechanism at -0.5) | nu > 0.39 (thin plates 0.39, bars 0.40, cubes 0.431) |
//! | 3D | variational | -0.5 < nu < 0.5 | stable on the whole range | nu > 0.39 (thin plates, bars; cubes 0.445) |
//! | 3D | pairwise | -0.5 < nu < 0.5 | unstable above nu = 0.3182 | nu > 0.25 (`ks < 0`: a free body's rotation has negative energy) |
//! | plane strain | paper, variational | -1 < nu < 0.5 | stable on the whole range | nu > 0.455 |
//! | plane strain | pairwise | -1 < nu < 0.5 | unstable above nu = 1/3 | nu > 0.25 |
//! | plane stress | paper | -1 < nu < 0.5 | unstable below nu = -0.8777 | none found up to 0.499 |
//! | plane stress | variational | -1 < nu < 0.5 | stable on the whole range | none found up to 0.499 |
//! | plane stress | pairwise | -1 < nu < 0.5 | stable | nu > 1/3; its long-wave moduli are off by `\|1 - 3 nu\| / 2` everywhere |
//! | 3D | paper / variational, line-end surface correction | -0.5 < nu < 0.5 | as uncorrected | nu >= 0.40 / 0.43 (thin plates) |
//! | plane strain | paper / variational, line-end surface correction | -1 < nu < 0.5 | as uncorrected | nu >= 0.49 / 0.48 |
//! | every section | any, with [`BondModel::NlbmDilatation`] above the Cauchy value (1/4; plane stress 1/3), with or without line-end factors | as the NLBM | stable | none found up to 0.499 ([`check_bonds_poisson_ratio`]) |
//!
//! Outside the calibration's range [`check_poisson_ratio`] returns the
//! calibration's error; outside the infinite-lattice stable region an
//! [`StabilityError::Unstable`] naming the instability, unless the caller
//! asks for [`Policy::Warn`]; in the band where finite lattices with free
//! surfaces were found unstable, a warning text. The bounds are the
//! measured thresholds of `tests/stability.rs` (Bloch: bisected to 1e-3 or
//! better; finite: the lowest nu at which a small free lattice had a
//! negative eigenvalue), rounded towards the unstable side by nothing: a nu
//! within a bisection tolerance of a threshold is classified by the
//! rounded number printed here.

use super::form::TangentialForm;
use super::StabilityError;
use crate::material::{calibrate, BondModel, BondStiffness, Elastic, Section};
use crate::space::{Dim, Space};
use crate::surface::Method;

/// Paper form, plane stress: unstable below this nu (Bloch, short waves).
pub const PAPER_PLANE_STRESS_LOWER: f64 = -0.8777;
/// Pairwise spring, 3D: unstable above this nu (Bloch, short waves).
pub const PAIRWISE_3D_UPPER: f64 = 0.3182;
/// Pairwise spring, plane strain: unstable above 1/3 (Bloch, long waves).
pub const PAIRWISE_PLANE_STRAIN_UPPER: f64 = 1.0 / 3.0;
/// 3D, paper and variational forms: finite free lattices (thin plates,
/// bars) were found unstable from this nu.
pub const FINITE_3D_UPPER: f64 = 0.39;
/// Plane strain, paper and variational forms: finite free lattices were
/// found unstable from this nu.
pub const FINITE_PLANE_STRAIN_UPPER: f64 = 0.455;
/// 3D with the line-end surface correction ([`crate::surface`]): the
/// lowest nu at which a small free lattice (cube, thin plate, bar, hole,
/// crack) had a negative eigenvalue, `[paper, variational]` (thin plates
/// both; `cargo run --release -p nlbm-core --example surface_stability`).
pub const FINITE_3D_UPPER_LINE_END: [f64; 2] = [0.40, 0.43];
/// Plane strain with the line-end surface correction, as
/// [`FINITE_3D_UPPER_LINE_END`] (plates, holes, cracks; the variational
/// form's first is the crack).
pub const FINITE_PLANE_STRAIN_UPPER_LINE_END: [f64; 2] = [0.49, 0.48];

/// What to do with a nu outside the infinite-lattice stable region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Policy {
    /// Refuse it with [`StabilityError::Unstable`] (the default).
    #[default]
    Reject,
    /// Accept it with a warning (for studies of the instability itself).
    Warn,
}

/// The outcome of a check that passed: warnings, possibly none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Assessment {
    /// Why the run may still misbehave, one sentence each.
    pub warnings: Vec<String>,
}

impl Assessment {
    /// Whether there is nothing to warn about.
    pub fn is_clean(&self) -> bool {
        self.warnings.is_empty()
    }
}

/// `(lower, upper, why)` of the infinite-lattice stable region inside the
/// calibration's range, `None` for an end at the calibration's bound.
fn bloch_bounds(
    section: Section,
    form: TangentialForm,
) -> (Option<f64>, Option<f64>, &'static str) {
    use TangentialForm::*;
    match (section, form) {
        (Section::Solid, Pairwise) => (
            None,
            Some(PAIRWISE_3D_UPPER),
            "the pairwise shear spring in 3D is unstable above nu = 0.3182 (short waves first)",
        ),
        (Section::PlaneStrain { .. }, Pairwise) => (
            None,
            Some(PAIRWISE_PLANE_STRAIN_UPPER),
            "the pairwise shear spring in plane strain is unstable above nu = 1/3 (long waves)",
        ),
        (Section::PlaneStress { .. }, Paper) => (
            Some(PAPER_PLANE_STRESS_LOWER),
            None,
            "the paper's tangential form in plane stress is unstable below nu = -0.8777 \
             (short waves, q a ~ (pi, 0.53 pi))",
        ),
        _ => (None, None, ""),
    }
}

/// Whether `bonds` can be calibrated at `nu` in `section` (its error names
/// `nu` and the bound); a unit thickness, so that a 2D check does not fail
/// on the thickness it does not use.
fn check_calibration<const D: usize>(
    section: Section,
    bonds: BondModel,
    nu: f64,
) -> Result<(), StabilityError>
where
    Dim<D>: Space<D>,
{
    let unit = Elastic {
        youngs_modulus: 1.0,
        poisson_ratio: nu,
        density: 1.0,
    };
    let section = match section {
        Section::Solid => Section::Solid,
        Section::PlaneStress { .. } => Section::PlaneStress { thickness: 1.0 },
        Section::PlaneStrain { .. } => Section::PlaneStrain { thickness: 1.0 },
    };
    calibrate::<D>(&unit, section, 1.0, bonds)?;
    Ok(())
}

/// Classifies Poisson's ratio `nu` for a `D`-dimensional lattice with
/// `section` and tangential `form` against the stability analysis (table in
/// the [module docs](self)).
///
/// # Errors
/// [`StabilityError::Material`] outside the calibration's range or for a
/// section that does not fit `D`; [`StabilityError::Unstable`] outside the
/// infinite-lattice stable region under [`Policy::Reject`].
pub fn check_poisson_ratio<const D: usize>(
    section: Section,
    form: TangentialForm,
    nu: f64,
    policy: Policy,
) -> Result<Assessment, StabilityError>
where
    Dim<D>: Space<D>,
{
    assess::<D>(section, form, None, nu, policy)
}

/// [`check_poisson_ratio`] for the NLBM with the surface correction
/// `surface`: the finite-lattice warnings are those measured with its
/// factors (line-end), or, for a method whose lattices were not analysed,
/// the uncorrected ones with a warning that says so. The infinite lattice
/// has no surface: its bounds are the same.
fn assess<const D: usize>(
    section: Section,
    form: TangentialForm,
    surface: Option<Method>,
    nu: f64,
    policy: Policy,
) -> Result<Assessment, StabilityError>
where
    Dim<D>: Space<D>,
{
    check_calibration::<D>(section, BondModel::Nlbm, nu)?;
    let mut out = Assessment::default();
    let (lo, hi, why) = bloch_bounds(section, form);
    let below = lo.is_some_and(|l| nu < l);
    let above = hi.is_some_and(|h| nu > h);
    if below || above {
        let bound = if below { lo } else { hi }.unwrap_or(f64::NAN);
        match policy {
            Policy::Reject => {
                return Err(StabilityError::Unstable {
                    form,
                    section: section.name(),
                    nu,
                    bound,
                    why,
                })
            }
            Policy::Warn => out.warnings.push(format!(
                "nu = {nu} is outside the stable region of the infinite lattice: {why}; \
                 relaxation will diverge"
            )),
        }
    }
    use TangentialForm::*;
    let line_end = surface == Some(Method::LineEnd);
    if let Some(m) = surface.filter(|_| !line_end) {
        out.warnings.push(format!(
            "the stability of finite lattices with the {} surface correction was not \
             analysed: the warnings are those of the uncorrected lattice",
            m.name()
        ));
    }
    let corrected_bound = |bounds: [f64; 2]| if form == Paper { bounds[0] } else { bounds[1] };
    match (section, form) {
        (Section::Solid, Paper | Variational)
            if line_end && nu >= corrected_bound(FINITE_3D_UPPER_LINE_END) =>
        {
            out.warnings.push(format!(
                "nu = {nu} >= {}: free surfaces destabilise finite 3D lattices of the {form} \
                 form with the line-end surface correction (measured from nu = {} on thin \
                 plates); expect divergence on small or thin bodies, or use bonds = \
                 \"nlbm-dilatation\", stable up to 0.499",
                corrected_bound(FINITE_3D_UPPER_LINE_END),
                corrected_bound(FINITE_3D_UPPER_LINE_END),
            ))
        }
        (Section::PlaneStrain { .. }, Paper | Variational)
            if line_end && nu >= corrected_bound(FINITE_PLANE_STRAIN_UPPER_LINE_END) =>
        {
            out.warnings.push(format!(
                "nu = {nu} >= {}: free surfaces destabilise finite plane-strain lattices of the \
                 {form} form with the line-end surface correction; use bonds = \
                 \"nlbm-dilatation\", stable up to 0.499",
                corrected_bound(FINITE_PLANE_STRAIN_UPPER_LINE_END),
            ))
        }
        (Section::Solid | Section::PlaneStrain { .. }, Paper | Variational) if line_end => {}
        (Section::Solid, Paper | Variational) if nu > FINITE_3D_UPPER => {
            out.warnings.push(format!(
            "nu = {nu} > {FINITE_3D_UPPER}: free surfaces destabilise finite 3D lattices of the \
             {form} form (measured from nu = 0.39 on thin plates, 0.40 on bars, {} on cubes); \
             expect divergence on small or thin bodies",
            if form == Paper { "0.431" } else { "0.445" }
        ))
        }
        (Section::PlaneStrain { .. }, Paper | Variational) if nu > FINITE_PLANE_STRAIN_UPPER => {
            out.warnings.push(format!(
                "nu = {nu} > {FINITE_PLANE_STRAIN_UPPER}: free surfaces destabilise finite \
                 plane-strain lattices (measured from nu = 0.455-0.463)"
            ))
        }
        (Section::Solid | Section::PlaneStrain { .. }, Pairwise) if nu > 0.25 => {
            out.warnings.push(format!(
                "nu = {nu} > 1/4: ks < 0, so a free body of the pairwise spring has a rigid \
                 rotation of negative energy (unstable)"
            ))
        }
        (Section::PlaneStress { .. }, Pairwise) => {
            if nu > 1.0 / 3.0 {
                out.warnings.push(format!(
                    "nu = {nu} > 1/3: ks < 0, so a free body of the pairwise spring has a \
                     rigid rotation of negative energy (unstable)"
                ));
            }
            let off = (1.0 - 3.0 * nu).abs() / 2.0;
            if off > 1e-12 {
                out.warnings.push(format!(
                    "the pairwise spring's long-wave moduli are off by |1 - 3 nu| / 2 = \
                     {:.0} % at nu = {nu}",
                    100.0 * off
                ));
            }
        }
        _ => {}
    }
    Ok(out)
}

/// [`check_poisson_ratio`] for the lattice of `bonds` with the surface
/// correction `surface` (`None`: uncorrected): [`BondModel::Nlbm`] as
/// there, with the finite-lattice bounds measured with the correction
/// (line-end: [`FINITE_3D_UPPER_LINE_END`],
/// [`FINITE_PLANE_STRAIN_UPPER_LINE_END`]); [`BondModel::Classical`]
/// ignores `nu` (nothing to check); [`BondModel::NlbmDilatation`] is the
/// NLBM up to the lattice's Cauchy value (1/4 in 3D and plane strain, 1/3
/// in plane stress) and checked as it there, and above it a lattice whose
/// energy is a sum of squares with positive coefficients: stable on every
/// body, with and without line-end factors (measured: `tests/stability.rs`),
/// so nothing to warn about.
///
/// # Errors
/// As [`check_poisson_ratio`] (the calibration's range for every model but
/// the classical one).
pub fn check_bonds_poisson_ratio<const D: usize>(
    section: Section,
    bonds: BondModel,
    surface: Option<Method>,
    form: TangentialForm,
    nu: f64,
    policy: Policy,
) -> Result<Assessment, StabilityError>
where
    Dim<D>: Space<D>,
{
    let cauchy = crate::material::cauchy_poisson_ratio(section);
    match bonds {
        BondModel::Classical => Ok(Assessment::default()),
        BondModel::Nlbm => assess::<D>(section, form, surface, nu, policy),
        BondModel::NlbmDilatation if nu > cauchy => {
            check_calibration::<D>(section, bonds, nu)?;
            Ok(Assessment::default())
        }
        BondModel::NlbmDilatation => assess::<D>(section, form, surface, nu, policy),
    }
}

/// [`calibrate`] with the stability check first: the bond stiffnesses of
/// `elastic` and the warnings of [`check_bonds_poisson_ratio`] for the
/// bonds `model`, the surface correction `surface` (`None`: uncorrected)
/// and the tangential `form` that will be used. [`BondModel::Classical`]
/// ignores `nu` and is not checked against it.
///
/// # Errors
/// As [`check_poisson_ratio`] and [`calibrate`].
pub fn calibrate_checked<const D: usize>(
    elastic: &Elastic,
    section: Section,
    spacing: f64,
    model: BondModel,
    surface: Option<Method>,
    form: TangentialForm,
    policy: Policy,
) -> Result<(BondStiffness, Assessment), StabilityError>
where
    Dim<D>: Space<D>,
{
    let k = calibrate::<D>(elastic, section, spacing, model)?;
    let a = check_bonds_poisson_ratio::<D>(
        section,
        model,
        surface,
        form,
        elastic.poisson_ratio,
        policy,
    )?;
    Ok((k, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PS: Section = Section::PlaneStress { thickness: 1e-3 };
    const PE: Section = Section::PlaneStrain { thickness: 1e-3 };

    #[test]
    fn regions() {
        use TangentialForm::*;
        // inside, clean
        assert!(
            check_poisson_ratio::<3>(Section::Solid, Paper, 0.2, Policy::Reject)
                .unwrap()
                .is_clean()
        );
        // the calibration's range is an error under either policy
        for p in [Policy::Reject, Policy::Warn] {
            let e = check_poisson_ratio::<3>(Section::Solid, Paper, -0.5, p).unwrap_err();
            assert!(matches!(e, StabilityError::Material(_)), "{e}");
            let e = check_poisson_ratio::<2>(PS, Paper, 0.5, p).unwrap_err();
            assert!(e.to_string().contains("poisson_ratio"), "{e}");
        }
        // outside the Bloch region: an error naming it, or a warning
        let e = check_poisson_ratio::<2>(PS, Paper, -0.9, Policy::Reject).unwrap_err();
        assert!(e.to_string().contains("-0.8777"), "{e}");
        let w = check_poisson_ratio::<2>(PS, Paper, -0.9, Policy::Warn).unwrap();
        assert!(w.warnings[0].contains("-0.8777"), "{w:?}");
        assert!(check_poisson_ratio::<2>(PS, Paper, -0.87, Policy::Reject).is_ok());
        assert!(check_poisson_ratio::<2>(PE, Paper, -0.95, Policy::Reject).is_ok());
        let e = check_poisson_ratio::<3>(Section::Solid, Pairwise, 0.32, Policy::Reject);
        assert!(e.unwrap_err().to_string().contains("0.3182"));
        // the finite-lattice band: a warning
        let w = check_poisson_ratio::<3>(Section::Solid, Paper, 0.45, Policy::Reject).unwrap();
        assert!(w.warnings[0].contains("free surfaces"), "{w:?}");
        assert!(check_poisson_ratio::<2>(PS, Paper, 0.499, Policy::Reject)
            .unwrap()
            .is_clean());
        let w = check_poisson_ratio::<2>(PE, Variational, 0.46, Policy::Reject).unwrap();
        assert_eq!(w.warnings.len(), 1);
        // the section must fit the dimension
        assert!(check_poisson_ratio::<2>(Section::Solid, Paper, 0.2, Policy::Reject).is_err());
    }

    #[test]
    fn the_finite_lattice_warnings_follow_the_surface_correction() {
        use TangentialForm::*;
        const PE: Section = Section::PlaneStrain { thickness: 1e-3 };
        let le = Some(Method::LineEnd);
        let solid = |surface, form, nu| {
            check_bonds_poisson_ratio::<3>(
                Section::Solid,
                BondModel::Nlbm,
                surface,
                form,
                nu,
                Policy::Reject,
            )
            .unwrap()
        };
        let strain = |surface, form, nu| {
            check_bonds_poisson_ratio::<2>(PE, BondModel::Nlbm, surface, form, nu, Policy::Reject)
                .unwrap()
        };
        // the measured thresholds (surface_stability): uncorrected 0.39 in
        // 3D for both forms; line-end 0.40 (paper), 0.43 (variational)
        assert!(!solid(None, Variational, 0.42).is_clean());
        assert!(solid(le, Variational, 0.42).is_clean());
        assert!(!solid(le, Variational, 0.43).is_clean());
        assert!(solid(le, Paper, 0.395).is_clean());
        let w = solid(le, Paper, 0.40);
        assert!(w.warnings[0].contains("line-end"), "{w:?}");
        // plane strain: uncorrected 0.455; line-end 0.49 (paper), 0.48
        assert!(!strain(None, Paper, 0.47).is_clean());
        assert!(strain(le, Paper, 0.485).is_clean());
        assert!(!strain(le, Paper, 0.49).is_clean());
        assert!(!strain(le, Variational, 0.48).is_clean());
        // a correction whose lattices were not analysed: the uncorrected
        // warnings, and one that says so
        let w = solid(Some(Method::Volume), Paper, 0.42);
        assert_eq!(w.warnings.len(), 2, "{w:?}");
        assert!(w.warnings[0].contains("volume"), "{w:?}");
        // the variant above the Cauchy value has nothing to warn about with
        // or without the correction
        let d = check_bonds_poisson_ratio::<3>(
            Section::Solid,
            BondModel::NlbmDilatation,
            le,
            Paper,
            0.49,
            Policy::Reject,
        );
        assert!(d.unwrap().is_clean());
    }

    #[test]
    fn the_dilatation_variant_is_checked_as_the_nlbm_below_the_cauchy_value_only() {
        use TangentialForm::*;
        let check3 = |bonds, nu| {
            check_bonds_poisson_ratio::<3>(Section::Solid, bonds, None, Paper, nu, Policy::Reject)
        };
        // above 1/4: stable on every body (tests/stability.rs), no warning
        // where the NLBM warns
        assert!(check3(BondModel::NlbmDilatation, 0.45).unwrap().is_clean());
        assert!(!check3(BondModel::Nlbm, 0.45).unwrap().is_clean());
        assert!(check3(BondModel::NlbmDilatation, 0.499).unwrap().is_clean());
        // the calibration's range still holds
        let e = check3(BondModel::NlbmDilatation, 0.5).unwrap_err();
        assert!(e.to_string().contains("poisson_ratio"), "{e}");
        // below the Cauchy value it is the NLBM: the paper form's plane
        // stress bound applies
        let e = check_bonds_poisson_ratio::<2>(
            PS,
            BondModel::NlbmDilatation,
            None,
            Paper,
            -0.9,
            Policy::Reject,
        );
        assert!(e.unwrap_err().to_string().contains("-0.8777"));
        // the pairwise form's 3D bound is the NLBM's ks < 0: the variant has none
        assert!(check_bonds_poisson_ratio::<3>(
            Section::Solid,
            BondModel::NlbmDilatation,
            None,
            Pairwise,
            0.4,
            Policy::Reject
        )
        .unwrap()
        .is_clean());
        // the classical lattice ignores nu
        assert!(check3(BondModel::Classical, 0.49).unwrap().is_clean());
    }

    #[test]
    fn the_classification_agrees_with_the_bloch_analysis_on_each_side_of_a_bound() {
        use super::super::{bloch, BlochParams, Verdict};
        use TangentialForm::*;
        let p = BlochParams::default();
        // 0.01 either side of each bound: well outside the bisection
        // tolerances (1e-3) the bounds were measured with
        let v2 = |s: Section, f, nu| bloch::<2>(s, nu, f, &p).unwrap().verdict;
        let v3 = |f, nu| bloch::<3>(Section::Solid, nu, f, &p).unwrap().verdict;
        let ok2 = |s, f, nu| check_poisson_ratio::<2>(s, f, nu, Policy::Reject).is_ok();
        let ok3 = |f, nu| check_poisson_ratio::<3>(Section::Solid, f, nu, Policy::Reject).is_ok();
        for (nu, stable) in [(-0.8677, true), (-0.8877, false)] {
            assert_eq!(v2(PS, Paper, nu) == Verdict::Stable, stable, "{nu}");
            assert_eq!(ok2(PS, Paper, nu), stable, "{nu}");
        }
        for (nu, stable) in [(0.3233, true), (0.3433, false)] {
            assert_eq!(v2(PE, Pairwise, nu) == Verdict::Stable, stable, "{nu}");
            assert_eq!(ok2(PE, Pairwise, nu), stable, "{nu}");
        }
        for (nu, stable) in [(0.3082, true), (0.3282, false)] {
            assert_eq!(v3(Pairwise, nu) == Verdict::Stable, stable, "{nu}");
            assert_eq!(ok3(Pairwise, nu), stable, "{nu}");
        }
    }
}
