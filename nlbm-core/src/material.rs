//! Elastic constants to bond stiffnesses (paper Eqs. 12, 16, 17, as checked
//! in the model notes) and fracture energy to critical bond energy
//! (Eqs. 23, 24).
//!
//! # The 2D rotation-energy convention
//!
//! The paper's 2D rotation energy per bond is `ks (beta'^2 + beta''^2) / 2`
//! with `beta' = -beta''`, that is `ks |t|^2`, twice the 3D form
//! `ks |t|^2 / 2` (`t` the tangential part of `eps . n`). Eqs. 15-17 hold only
//! with that doubled form. This crate uses the 3D form in every dimension,
//! so [`BondStiffness::ks`] in 2D is **twice** the `ks` of Eqs. 16 and 17.
//! Mixing the two silently gives wrong moduli (plane stress, nu = 0.2 would
//! read nu = 0.263); the calibration test in this module guards it.

use crate::invalid::{InvalidParameter, Parameter};
use crate::space::{Dim, Space};
use thiserror::Error;

/// Isotropic linear elastic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// Young's modulus `E` [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio `nu` [-].
    pub poisson_ratio: f64,
    /// Mass density `rho` [kg/m^3]. Quasi-static solvers do not use it; it is
    /// validated so that a scene carries a physical material.
    pub density: f64,
}

/// How a lattice of dimension `D` represents the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Section {
    /// A 3D body.
    Solid,
    /// A 2D plate of thickness `thickness` [m] in plane stress.
    PlaneStress {
        /// Plate thickness `h` [m].
        thickness: f64,
    },
    /// A 2D section of thickness `thickness` [m] in plane strain.
    PlaneStrain {
        /// Thickness `h` [m] the 2D cells represent.
        thickness: f64,
    },
}

impl Section {
    /// Thickness `h` [m] of a 2D section; 1 for [`Section::Solid`] (unused).
    pub fn thickness(&self) -> f64 {
        match self {
            Section::Solid => 1.0,
            Section::PlaneStress { thickness } | Section::PlaneStrain { thickness } => *thickness,
        }
    }

    /// A short name for reports: `solid`, `plane stress`, `plane strain`.
    pub fn name(&self) -> &'static str {
        match self {
            Section::Solid => "solid",
            Section::PlaneStress { .. } => "plane stress",
            Section::PlaneStrain { .. } => "plane strain",
        }
    }
}

/// Which interactions the lattice carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BondModel {
    /// The non-local lattice bond model: normal bonds plus the paper's
    /// tangential pair force `ks t / l0` (Eq. 18) built from the non-local
    /// (least-squares) strain. Poisson's ratio is free.
    Nlbm,
    /// The classical lattice of the paper's Fig. 7: normal bonds only,
    /// `ks = 0`, calibrated from `E` alone. Its Poisson's ratio is fixed by
    /// the lattice (1/4 in 3D and plane strain, 1/3 in plane stress) whatever
    /// `nu` the material asks for.
    Classical,
    /// [`BondModel::Nlbm`] below the lattice's Cauchy value `nu_c` (1/4 in
    /// 3D and plane strain, 1/3 in plane stress), where `ks >= 0`; above
    /// it, instead of a negative `ks`, the normal bonds of the classical
    /// lattice with the material's shear modulus plus a dilatation term of
    /// the non-local strain, energy density `kv (tr eps_i)^2 / 2` per
    /// particle with `kv = lambda - mu >= 0` (plane stress: `lambda*`).
    /// Every term of its energy is a square with a positive coefficient,
    /// so every lattice, with free surfaces, holes or cracks, is stable
    /// (no negative eigenvalue) up to `nu -> 1/2` (see [`crate::stability`]).
    NlbmDilatation,
}

impl BondModel {
    /// The scene-file name: `nlbm`, `classical`, `nlbm-dilatation`.
    pub fn name(&self) -> &'static str {
        match self {
            BondModel::Nlbm => "nlbm",
            BondModel::Classical => "classical",
            BondModel::NlbmDilatation => "nlbm-dilatation",
        }
    }
}

/// The Poisson's ratio of the lattice with normal bonds only (the Cauchy
/// relation `lambda = mu` of its cubic or square stencil): 1/4 in 3D and
/// plane strain, 1/3 in plane stress. The NLBM's `ks` vanishes there, the
/// classical lattice has it whatever the material asks, and
/// [`BondModel::NlbmDilatation`] switches to its dilatation term above it.
pub fn cauchy_poisson_ratio(section: Section) -> f64 {
    match section {
        Section::PlaneStress { .. } => 1.0 / 3.0,
        _ => 0.25,
    }
}

/// Calibrated bond constants of a regular lattice of spacing `2R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondStiffness {
    /// First-neighbour normal stiffness `kn1` [N/m^7] (force density per
    /// unit length change, per unit volume of the partner).
    pub kn1: f64,
    /// Second-neighbour normal stiffness `kn2` [N/m^7].
    pub kn2: f64,
    /// Tangential stiffness `ks` [N/m^5] of the energy `ks |t|^2 / 2` (3D form
    /// in every dimension: see the module docs for the 2D factor of 2).
    pub ks: f64,
    /// Dilatation modulus `kv` [Pa] of the non-local strain: every particle
    /// stores `kv (tr eps_i)^2 / 2` [J/m^3] besides its bonds' energy
    /// ([`BondModel::NlbmDilatation`] above the Cauchy value; 0 otherwise).
    pub kv: f64,
    /// Cell volume `V` [m^3]: `(2R)^3` in 3D, `(2R)^2 h` in 2D.
    pub cell_volume: f64,
}

/// Why a material cannot be represented.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MaterialError {
    /// A parameter is NaN, infinite or out of range.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// The section does not fit the dimension (a 3D lattice given a plane
    /// section, or a 2D lattice given `Solid`).
    #[error("a {dim}D lattice cannot use section `{section}`: use {expected}")]
    SectionMismatch {
        /// Lattice dimension.
        dim: usize,
        /// The section given.
        section: &'static str,
        /// What the dimension needs.
        expected: &'static str,
    },
}

fn check_nu(nu: f64, lo: f64, lo_reason: &str) -> Result<f64, InvalidParameter> {
    if nu.is_finite() && nu > lo && nu < 0.5 {
        Ok(nu)
    } else {
        Err(InvalidParameter {
            parameter: Parameter::PoissonRatio,
            value: nu,
            allowed: format!(
                "the lattice is defined for {lo} < nu < 0.5 ({lo_reason}; at nu -> 0.5 \
                 every stiffness diverges as 1/(1 - 2 nu))"
            ),
        })
    }
}

fn check_common(e: &Elastic, spacing: f64) -> Result<(), MaterialError> {
    InvalidParameter::positive(Parameter::YoungsModulus, e.youngs_modulus, "Pa")?;
    InvalidParameter::positive(Parameter::Density, e.density, "kg/m^3")?;
    InvalidParameter::positive(Parameter::Spacing, spacing, "m")?;
    Ok(())
}

/// Calibrates bond stiffnesses for a lattice of dimension `D` and spacing
/// `2R = spacing` [m].
///
/// [`BondModel::Classical`] ignores `nu` (it uses the value at which the NLBM
/// tangential stiffness vanishes: 1/4 in 3D and plane strain, 1/3 in plane
/// stress, where Eqs. 12, 16, 17 reduce to normal bonds only).
/// [`BondModel::NlbmDilatation`] is [`BondModel::Nlbm`] up to that value;
/// above it, the classical lattice's constants for `E_c = 2 mu (1 + nu_c)`
/// (the material's shear modulus `mu`) with `ks = 0` and the dilatation
/// modulus `kv = lambda - mu` [Pa] (plane stress `lambda* = E nu / (1 -
/// nu^2)`): normal bonds give `lambda = mu`, the dilatation term the rest.
///
/// # Errors
/// [`MaterialError`] when `E`, the density, the spacing or the thickness is
/// not a positive finite number, when `nu` is outside the range in which the
/// lattice is defined (3D: `-1/2 < nu < 1/2`, where `kn2 > 0`; 2D:
/// `-1 < nu < 1/2`), or when the section does not fit `D`.
pub fn calibrate<const D: usize>(
    elastic: &Elastic,
    section: Section,
    spacing: f64,
    model: BondModel,
) -> Result<BondStiffness, MaterialError>
where
    Dim<D>: Space<D>,
{
    check_common(elastic, spacing)?;
    let e = elastic.youngs_modulus;
    let r = spacing / 2.0;
    // the section's thickness, checked, and the range of nu
    let (h, lo, lo_reason) = match (D, section) {
        (3, Section::Solid) => (
            1.0,
            -0.5,
            "in 3D kn2 = E(1+2nu)/(192 R^5 (1+nu)(1-2nu)) must be > 0",
        ),
        (2, Section::PlaneStress { thickness }) => (
            InvalidParameter::positive(Parameter::Thickness, thickness, "m")?,
            -1.0,
            "plane-stress stiffnesses carry 1/(1 - nu^2)",
        ),
        (2, Section::PlaneStrain { thickness }) => (
            InvalidParameter::positive(Parameter::Thickness, thickness, "m")?,
            -1.0,
            "plane-strain stiffnesses carry 1/(1 + nu)",
        ),
        (3, s) => {
            return Err(MaterialError::SectionMismatch {
                dim: 3,
                section: s.name(),
                expected: "Section::Solid",
            })
        }
        (_, s) => {
            return Err(MaterialError::SectionMismatch {
                dim: D,
                section: s.name(),
                expected: "Section::PlaneStress or Section::PlaneStrain with a thickness",
            })
        }
    };
    let cauchy = cauchy_poisson_ratio(section);
    let nu = match model {
        BondModel::Nlbm | BondModel::NlbmDilatation => {
            check_nu(elastic.poisson_ratio, lo, lo_reason)?
        }
        // the value at which the NLBM tangential stiffness vanishes
        BondModel::Classical => cauchy,
    };
    if model == BondModel::NlbmDilatation && nu > cauchy {
        // the classical lattice with the material's shear modulus, plus the
        // dilatation modulus that raises lambda from mu to its value
        let mu = e / (2.0 * (1.0 + nu));
        let lambda = match section {
            Section::PlaneStress { .. } => e * nu / (1.0 - nu * nu),
            _ => e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
        };
        let e_c = 2.0 * mu * (1.0 + cauchy);
        let mut k = nlbm_constants(section, e_c, cauchy, r, h);
        k.ks = 0.0; // exactly: it is zero at the Cauchy value up to round-off
        k.kv = lambda - mu;
        return Ok(k);
    }
    let mut k = nlbm_constants(section, e, nu, r, h);
    if model == BondModel::Classical {
        k.ks = 0.0;
    }
    Ok(k)
}

/// Eqs. 12, 16, 17 (the 2D `ks` doubled: module docs) for a section that
/// fits `D`, radius `r = 2R / 2` [m] and thickness `h` [m] (2D).
fn nlbm_constants(section: Section, e: f64, nu: f64, r: f64, h: f64) -> BondStiffness {
    let a = 2.0 * r; // the spacing, exactly
    match section {
        Section::Solid => {
            let d = (1.0 + nu) * (1.0 - 2.0 * nu);
            BondStiffness {
                kn1: e * (1.0 - nu) / (96.0 * r.powi(5) * d),
                kn2: e * (1.0 + 2.0 * nu) / (192.0 * r.powi(5) * d),
                ks: e * (1.0 - 4.0 * nu) / (24.0 * r.powi(3) * d),
                kv: 0.0,
                cell_volume: a.powi(3),
            }
        }
        Section::PlaneStress { .. } => BondStiffness {
            kn1: e / (32.0 * r.powi(4) * h * (1.0 - nu)),
            kn2: e / (64.0 * r.powi(4) * h * (1.0 - nu)),
            ks: e * (1.0 - 3.0 * nu) / (8.0 * r * r * h * (1.0 - nu * nu)),
            kv: 0.0,
            cell_volume: a * a * h,
        },
        Section::PlaneStrain { .. } => {
            let d = (1.0 + nu) * (1.0 - 2.0 * nu);
            BondStiffness {
                kn1: e / (32.0 * r.powi(4) * h * d),
                kn2: e / (64.0 * r.powi(4) * h * d),
                ks: e * (1.0 - 4.0 * nu) / (8.0 * r * r * h * d),
                kv: 0.0,
                cell_volume: a * a * h,
            }
        }
    }
}

/// Critical bond energy `w0` [J/m^6] from the critical energy release rate
/// `Gc` [J/m^2]: `Gc / (160 R^4)` in 3D (Eq. 23), `Gc / (48 R^3 h)` in 2D
/// (Eq. 24), with `2R = spacing` [m].
///
/// # Errors
/// [`MaterialError`] when `Gc`, the spacing or the thickness is not a
/// positive finite number, or the section does not fit `D`.
pub fn critical_bond_energy<const D: usize>(
    gc: f64,
    section: Section,
    spacing: f64,
) -> Result<f64, MaterialError>
where
    Dim<D>: Space<D>,
{
    InvalidParameter::positive(Parameter::FractureEnergy, gc, "J/m^2")?;
    InvalidParameter::positive(Parameter::Spacing, spacing, "m")?;
    let r = spacing / 2.0;
    match (D, section) {
        (3, Section::Solid) => Ok(gc / (160.0 * r.powi(4))),
        (2, Section::PlaneStress { thickness } | Section::PlaneStrain { thickness }) => {
            let h = InvalidParameter::positive(Parameter::Thickness, thickness, "m")?;
            Ok(gc / (48.0 * r.powi(3) * h))
        }
        (d, s) => Err(MaterialError::SectionMismatch {
            dim: d,
            section: s.name(),
            expected: if d == 3 {
                "Section::Solid"
            } else {
                "Section::PlaneStress or Section::PlaneStrain with a thickness"
            },
        }),
    }
}

/// Continuum stress [Pa] of strain `eps` by isotropic Hooke's law:
/// `sigma = lambda tr(eps) I + 2 mu eps`, with `lambda* = E nu / (1 - nu^2)`
/// in plane stress. Outputs use it to turn the lattice's least-squares
/// strain into a stress field.
pub fn hooke_stress<const D: usize>(
    elastic: &Elastic,
    section: Section,
    eps: &crate::space::Tensor<D>,
) -> crate::space::Tensor<D> {
    let (e, nu) = (elastic.youngs_modulus, elastic.poisson_ratio);
    let mu = e / (2.0 * (1.0 + nu));
    let lambda = match section {
        Section::PlaneStress { .. } => e * nu / (1.0 - nu * nu),
        _ => e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    };
    let tr: f64 = (0..D).map(|d| eps[d][d]).sum();
    std::array::from_fn(|p| {
        std::array::from_fn(|q| 2.0 * mu * eps[p][q] + if p == q { lambda * tr } else { 0.0 })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel(nu: f64) -> Elastic {
        Elastic {
            youngs_modulus: 200e9,
            poisson_ratio: nu,
            density: 7850.0,
        }
    }

    #[test]
    fn classical_3d_is_the_nlbm_at_a_quarter() {
        // Eq. 12 at nu = 1/4 gives ks = 0 and kn1 = kn2 = E/(80 R^5).
        let c = calibrate::<3>(&steel(0.1), Section::Solid, 0.02, BondModel::Classical).unwrap();
        let r5 = 0.01f64.powi(5);
        assert!((c.kn1 * 80.0 * r5 / 200e9 - 1.0).abs() < 1e-14);
        assert!((c.kn2 * 80.0 * r5 / 200e9 - 1.0).abs() < 1e-14);
        assert_eq!(c.ks, 0.0);
    }

    #[test]
    fn critical_energy_matches_the_papers_sen_plate_units() {
        // Eq. 24 inverted: w0 = 6.07e15 J/m^6 at Gc = w0 * 48 R^3 h.
        let (a, h) = (1.0e-3, 1.0e-3);
        let w0 = 6.07e15;
        let gc = w0 * 48.0 * (a / 2.0f64).powi(3) * h;
        let got = critical_bond_energy::<2>(gc, Section::PlaneStress { thickness: h }, a).unwrap();
        assert!((got / w0 - 1.0).abs() < 1e-14);
        // Eq. 23: Gc / (160 R^4)
        let got3 = critical_bond_energy::<3>(20.7368, Section::Solid, 2e-3).unwrap();
        assert!((got3 - 20.7368 / (160.0 * 1e-12)).abs() / got3 < 1e-14);
    }
}
