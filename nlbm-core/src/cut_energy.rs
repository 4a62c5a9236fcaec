//! The lattice's cut energy: the energy to cut a straight crack of unit
//! normal `m` through the intact lattice, per unit crack area,
//! `Gamma(m)` [J/m^2]. It is why crack paths lock onto the lattice's
//! directions: `Gamma` has cusps (sharp minima) there.
//!
//! # The closed form
//!
//! Each pair of opposite bonds of [`Space::STENCIL`] is one bond family
//! `f` with grid offset `e_f` (in units of the spacing `2R`). A plane of
//! normal `m` cuts the bonds of family `f` whose start lies in a slab of
//! width `|e_f . m| 2R` beside it: `|e_f . m|` bonds per cell cross-section
//! `V / 2R` (`(2R)^2` in 3D, `2R h` in 2D, `V` the cell volume). So the
//! plane cuts
//!
//! ```text
//! S(m) = sum_f |e_f . m|                  [-]
//! ```
//!
//! bonds per cell cross-section ([`bonds_cut`]): 3 along a lattice axis
//! in 2D, 5 in 3D ([`axis_bonds_cut`]). With the bond energy at break
//! `w0 V^2` and each cut bond counted from both of its ends (the paper's
//! `N_c` of Eq. 22, [`crate::failure`] module docs), `Gamma(m) = 2 w0 V^2
//! S(m) / (V / 2R)`, and the calibration of `w0` from `Gc`
//! ([`crate::material::critical_bond_energy`], Eqs. 23-24) is exactly
//! `Gamma(axis) = Gc`. Hence
//!
//! ```text
//! Gamma(m) = Gc S(m) / S(axis)            [J/m^2]
//! ```
//!
//! ([`cut_energy`]). The energy the broken bonds take with them in this
//! crate's bookkeeping is half of it (the failure module docs).
//!
//! # Extremes
//!
//! `S` is linear in `m` on each region of the unit sphere where no
//! `e_f . m` changes sign, so its minimum lies at a corner of those
//! regions, a normal perpendicular to `D - 1` families, and its maximum
//! is the longest `|sum_f s_f e_f|` over the signs `s_f = +-1`, taken at
//! that vector's direction ([`extremes`]: exact, not a search). The 2D
//! square lattice has its minimum `2 sqrt(2)` at the diagonal normal and
//! its maximum `sqrt(10)` at the normal `(3, 1)` (18.43 deg): max/min
//! 1.118. The 3D cubic lattice has its minimum 5 on the {100} planes and
//! its maximum `sqrt(35)` at the normal `(5, 3, 1)`: max/min 1.183.

use crate::invalid::InvalidParameter;
use crate::space::{Dim, Space, Vector};
use thiserror::Error;

/// How far from 1 the length of a normal may be [-]: any normal computed
/// as `(cos, sin)` or divided by its length is well within it.
pub const UNIT_TOLERANCE: f64 = 1e-9;

/// Why a cut energy cannot be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CutEnergyError {
    /// A normal that is not a finite unit vector.
    #[error(
        "crack normal {normal:?} (length {length}) is not allowed: give finite components of \
         length 1 within {UNIT_TOLERANCE:e} (divide the vector by its length)"
    )]
    Normal {
        /// The normal given [-].
        normal: Vec<f64>,
        /// Its length [-].
        length: f64,
    },
    /// A fracture energy that is not a positive finite number.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
}

/// The bond families of the lattice: one grid offset (in units of the
/// spacing `2R`) per pair of opposite bonds of [`Space::STENCIL`], in
/// stencil order. 4 in 2D, 9 in 3D.
pub fn families<const D: usize>() -> Vec<[i32; D]>
where
    Dim<D>: Space<D>,
{
    let stencil = <Dim<D> as Space<D>>::STENCIL;
    let opposite = <Dim<D> as Space<D>>::OPPOSITE;
    (0..stencil.len())
        .filter(|&k| k < opposite[k])
        .map(|k| stencil[k])
        .collect()
}

/// `S(m) = sum_f |e_f . m|` for any `m`, unchecked.
fn sum_of<const D: usize>(families: &[[i32; D]], m: &Vector<D>) -> f64 {
    families
        .iter()
        .map(|e| (0..D).map(|d| f64::from(e[d]) * m[d]).sum::<f64>().abs())
        .sum()
}

/// The bonds a plane of unit normal `normal` [-] cuts per cell
/// cross-section `V / 2R` [-]: `S(m) = sum_f |e_f . m|` (module docs).
///
/// # Errors
/// [`CutEnergyError::Normal`] when `normal` has a component that is not
/// finite or its length is not 1 within [`UNIT_TOLERANCE`].
pub fn bonds_cut<const D: usize>(normal: &Vector<D>) -> Result<f64, CutEnergyError>
where
    Dim<D>: Space<D>,
{
    unit(normal)?;
    Ok(sum_of(&families::<D>(), normal))
}

/// [`bonds_cut`] along a lattice axis [-]: 3 in 2D, 5 in 3D, the bonds the
/// paper's calibration counts (Eq. 22's `N_c` is twice it).
pub fn axis_bonds_cut<const D: usize>() -> f64
where
    Dim<D>: Space<D>,
{
    let x: Vector<D> = std::array::from_fn(|d| if d == 0 { 1.0 } else { 0.0 });
    sum_of(&families::<D>(), &x)
}

/// The cut energy `Gamma(m) = Gc S(m) / S(axis)` [J/m^2] of a plane of
/// unit normal `normal` [-] through a lattice calibrated to the fracture
/// energy `gc` [J/m^2] (module docs).
///
/// # Errors
/// [`CutEnergyError::Invalid`] naming `fracture_energy` when `gc` is not a
/// positive finite number; [`CutEnergyError::Normal`] as [`bonds_cut`].
pub fn cut_energy<const D: usize>(gc: f64, normal: &Vector<D>) -> Result<f64, CutEnergyError>
where
    Dim<D>: Space<D>,
{
    InvalidParameter::positive(crate::invalid::Parameter::FractureEnergy, gc, "J/m^2")?;
    Ok(gc * (bonds_cut(normal)? / axis_bonds_cut::<D>()))
}

/// Checks that `m` is a finite unit vector.
fn unit<const D: usize>(m: &Vector<D>) -> Result<(), CutEnergyError> {
    let length = m.iter().map(|c| c * c).sum::<f64>().sqrt();
    if m.iter().all(|c| c.is_finite()) && (length - 1.0).abs() <= UNIT_TOLERANCE {
        Ok(())
    } else {
        Err(CutEnergyError::Normal {
            normal: m.to_vec(),
            length,
        })
    }
}

/// A plane's normal and the bonds it cuts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut<const D: usize> {
    /// The normal as the shortest integer direction, its components
    /// non-negative and in decreasing order (the lattice's symmetry maps
    /// every normal to one of this form with the same cut).
    pub direction: [i32; D],
    /// The unit normal along `direction` [-].
    pub normal: Vector<D>,
    /// [`bonds_cut`] of `normal` [-].
    pub bonds_cut: f64,
}

impl<const D: usize> Cut<D>
where
    Dim<D>: Space<D>,
{
    /// The cut of the plane normal to integer direction `v` (not zero).
    fn of(families: &[[i32; D]], v: [i32; D]) -> Self {
        let direction = canonical(v);
        let length = direction
            .iter()
            .map(|&c| f64::from(c) * f64::from(c))
            .sum::<f64>()
            .sqrt();
        let normal = std::array::from_fn(|d| f64::from(direction[d]) / length);
        Self {
            direction,
            normal,
            bonds_cut: sum_of(families, &normal),
        }
    }

    /// The cut [J/m^2] of a lattice calibrated to `gc` [J/m^2]:
    /// `gc S / S(axis)`.
    pub fn energy(&self, gc: f64) -> f64 {
        gc * (self.bonds_cut / axis_bonds_cut::<D>())
    }

    /// The direction as the planes' family name: `{100}`, `{531}`; in 2D
    /// the lines' normal `{10}`, `{31}`. Components above 9 are separated
    /// by commas.
    pub fn name(&self) -> String {
        let sep = if self.direction.iter().any(|&c| c > 9) {
            ","
        } else {
            ""
        };
        let parts: Vec<String> = self.direction.iter().map(i32::to_string).collect();
        format!("{{{}}}", parts.join(sep))
    }
}

/// `v` with absolute components in decreasing order, divided by their
/// greatest common divisor.
fn canonical<const D: usize>(v: [i32; D]) -> [i32; D] {
    let mut a: [i32; D] = std::array::from_fn(|d| v[d].abs());
    a.sort_unstable_by(|x, y| y.cmp(x));
    let g = a.iter().fold(0, |g, &c| gcd(g, c)).max(1);
    std::array::from_fn(|d| a[d] / g)
}

fn gcd(a: i32, b: i32) -> i32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The cheapest and the dearest plane through the lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes<const D: usize> {
    /// The least [`bonds_cut`]: the plane a crack prefers.
    pub min: Cut<D>,
    /// The largest.
    pub max: Cut<D>,
}

impl<const D: usize> Extremes<D> {
    /// `Gamma_max / Gamma_min` [-].
    pub fn ratio(&self) -> f64 {
        self.max.bonds_cut / self.min.bonds_cut
    }
}

/// The exact extremes of [`bonds_cut`] over all unit normals (module
/// docs): the minimum over the normals perpendicular to `D - 1` bond
/// families, the maximum over the sign choices of `sum_f s_f e_f`. Ties
/// (the lattice's symmetric copies) go to the first found.
pub fn extremes<const D: usize>() -> Extremes<D>
where
    Dim<D>: Space<D>,
{
    let fam = families::<D>();
    let mut corners = Vec::new();
    for (i, a) in fam.iter().enumerate() {
        if D == 2 {
            corners.push(std::array::from_fn(|d| if d == 0 { -a[1] } else { a[0] }));
        } else {
            for b in &fam[i + 1..] {
                let c: [i32; D] = std::array::from_fn(|d| {
                    let (p, q) = ((d + 1) % D, (d + 2) % D);
                    a[p] * b[q] - a[q] * b[p]
                });
                if c.iter().any(|&x| x != 0) {
                    corners.push(c);
                }
            }
        }
    }
    let min = corners
        .into_iter()
        .map(|c| Cut::of(&fam, c))
        .reduce(|best, c| {
            if c.bonds_cut < best.bonds_cut {
                c
            } else {
                best
            }
        })
        .expect("every stencil has a family");
    let max = (0u32..1 << fam.len())
        .map(|signs| {
            std::array::from_fn(|d| {
                fam.iter()
                    .enumerate()
                    .map(|(f, e)| if signs >> f & 1 == 1 { e[d] } else { -e[d] })
                    .sum()
            })
        })
        .filter(|v: &[i32; D]| v.iter().any(|&x| x != 0))
        .map(|v| Cut::of(&fam, v))
        .reduce(|best, c| {
            if c.bonds_cut > best.bonds_cut {
                c
            } else {
                best
            }
        })
        .expect("a nonzero family sum exists");
    Extremes { min, max }
}

/// The planes normal to the lattice's named directions: `{10}`, `{11}` in
/// 2D; `{100}`, `{110}`, `{111}` in 3D (the first `k` components 1).
pub fn named<const D: usize>() -> Vec<Cut<D>>
where
    Dim<D>: Space<D>,
{
    let fam = families::<D>();
    (1..=D)
        .map(|k| Cut::of(&fam, std::array::from_fn(|d| i32::from(d < k))))
        .collect()
}

/// The 2D unit normal at `normal_deg` [deg] from the lattice x axis,
/// counter-clockwise: `(cos, sin)`. A crack with this normal runs at
/// `normal_deg + 90` deg; the square lattice's cut is the same at both
/// angles.
pub fn normal_2d(normal_deg: f64) -> Vector<2> {
    let (s, c) = normal_deg.to_radians().sin_cos();
    [c, s]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_families_are_half_the_stencil() {
        assert_eq!(families::<2>().len(), 4);
        assert_eq!(families::<3>().len(), 9);
        assert_eq!(axis_bonds_cut::<2>(), 3.0);
        assert_eq!(axis_bonds_cut::<3>(), 5.0);
    }

    #[test]
    fn a_normal_that_is_not_a_finite_unit_vector_is_refused() {
        for m in [
            [0.6, 0.9],
            [0.0, 0.0],
            [f64::NAN, 1.0],
            [f64::INFINITY, 0.0],
        ] {
            let e = bonds_cut::<2>(&m).unwrap_err();
            assert!(
                e.to_string().contains("divide the vector by its length"),
                "{e}"
            );
        }
        let e = cut_energy::<3>(-1.0, &[1.0, 0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("fracture_energy"), "{e}");
        assert!(bonds_cut::<2>(&normal_2d(33.0)).is_ok());
    }

    #[test]
    fn names_follow_the_canonical_direction() {
        let fam = families::<3>();
        assert_eq!(Cut::of(&fam, [0, -3, 5]).name(), "{530}");
        assert_eq!(Cut::of(&fam, [2, 2, -2]).name(), "{111}");
        assert_eq!(Cut::of(&fam, [12, 1, 0]).name(), "{12,1,0}");
    }
}
