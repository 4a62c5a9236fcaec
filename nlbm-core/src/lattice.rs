//! The regular lattice: a box of `counts[d]` cells of side `spacing = 2R`,
//! one particle at the centre of each cell that holds material, and a bond
//! to every present stencil neighbour.
//!
//! Particles are stored compactly (only where there is material) and
//! addressed by their cell; neighbours are found by a fixed linear offset in
//! the cell grid, so the hot loop needs no neighbour lists: a bond `k` of
//! particle `i` exists when bit `k` of [`Lattice::bonds`]`[i]` is set, and
//! its partner is `cell_particle[cell[i] + offset[k]]`.

use crate::invalid::{InvalidParameter, Parameter};
use crate::space::{Dim, Space, Vector};
use thiserror::Error;

/// Marks a cell without a particle.
pub const NO_PARTICLE: u32 = u32::MAX;

/// Bonds of the largest stencil (3D).
const MAX_STENCIL: usize = 18;

/// Runs `$body` once for every bond `$k` of the stencil of `Dim<$d>`, with
/// `$k` a literal constant: the loop is unrolled, so that inside the body
/// `STENCIL[$k]` is a compile-time constant and the kernels can skip the
/// zero components of a bond's grid offset and turn its `+-1` components
/// into additions (see [`crate::force`], [`crate::strain`]). Written out to
/// 18, the size of the 3D stencil; the guard drops the tail in 2D.
macro_rules! for_each_stencil_bond {
    ($d:ident, $k:ident => $body:block) => {
        for_each_stencil_bond!(@ $d, $k, $body; 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17)
    };
    (@ $d:ident, $k:ident, $body:block; $($n:literal)*) => {
        $({
            let $k: usize = $n;
            if $k < <$crate::space::Dim<$d> as $crate::space::Space<$d>>::STENCIL.len() $body
        })*
    };
}
pub(crate) use for_each_stencil_bond;

/// `s += x` for an offset component `o = 1`, `s -= x` for `o = -1`,
/// nothing for `o = 0` (`o` is a compile-time constant in the kernels).
#[inline(always)]
pub(crate) fn add_signed(s: &mut f64, o: i32, x: f64) {
    match o {
        1 => *s += x,
        -1 => *s -= x,
        _ => {}
    }
}

/// A region of material removed from the box (a hole, a notch or the
/// outside of a turned body). Coordinates are absolute [m]; a particle is
/// removed when its centre lies inside the shape (strictly inside for
/// balls, cylinders and half-spaces, within the closed box for boxes).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape<const D: usize> {
    /// A circle (2D) or sphere (3D).
    Ball {
        /// Centre [m].
        center: Vector<D>,
        /// Radius [m].
        radius: f64,
    },
    /// A circular cylinder along coordinate axis `axis` (3D only), infinite
    /// along it.
    Cylinder {
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
        /// A point on the axis [m] (its `axis` coordinate is ignored).
        center: Vector<D>,
        /// Radius [m].
        radius: f64,
    },
    /// An axis-aligned box `[min, max]` [m].
    Box {
        /// Lower corner [m].
        min: Vector<D>,
        /// Upper corner [m].
        max: Vector<D>,
    },
    /// A half-plane (2D) or half-space (3D): the centres `p` with
    /// `(p - point) . normal > 0`; those on the plane stay.
    HalfSpace {
        /// A point on the plane [m].
        point: Vector<D>,
        /// The direction out of the kept material [-], of any nonzero
        /// length: it is scaled by a power of two before use, which changes
        /// no sign and no sum of the products but keeps them finite for a
        /// very long or short normal.
        normal: Vector<D>,
    },
}

impl<const D: usize> Shape<D> {
    /// Whether point `x` [m] lies inside the shape.
    pub fn contains(&self, x: &Vector<D>) -> bool {
        self.contains_with(x, &self.direction())
    }

    /// A half-space's normal scaled by a power of two (see
    /// [`Shape::HalfSpace`]), computed once per shape rather than once per
    /// cell; zero for the other shapes.
    fn direction(&self) -> Vector<D> {
        match self {
            Shape::HalfSpace { normal, .. } => power_of_two_scaled(normal),
            _ => [0.0; D],
        }
    }

    /// [`Shape::contains`] with the shape's [`Shape::direction`] given.
    fn contains_with(&self, x: &Vector<D>, dir: &Vector<D>) -> bool {
        match self {
            Shape::Ball { center, radius } => {
                let d2: f64 = (0..D).map(|k| (x[k] - center[k]).powi(2)).sum();
                d2 < radius * radius
            }
            Shape::Cylinder {
                axis,
                center,
                radius,
            } => {
                let d2: f64 = (0..D)
                    .filter(|k| k != axis)
                    .map(|k| (x[k] - center[k]).powi(2))
                    .sum();
                d2 < radius * radius
            }
            Shape::Box { min, max } => (0..D).all(|k| x[k] >= min[k] && x[k] <= max[k]),
            Shape::HalfSpace { point, .. } => {
                (0..D).map(|k| (x[k] - point[k]) * dir[k]).sum::<f64>() > 0.0
            }
        }
    }

    fn validate(&self, index: usize) -> Result<(), LatticeError> {
        let bad = |what: &str| LatticeError::BadShape {
            index,
            reason: what.to_string(),
        };
        let finite = |v: &Vector<D>| v.iter().all(|c| c.is_finite());
        match self {
            Shape::Ball { center, radius } => {
                if !(finite(center) && radius.is_finite() && *radius > 0.0) {
                    return Err(bad("a ball needs a finite centre and a radius > 0 [m]"));
                }
            }
            Shape::Cylinder {
                axis,
                center,
                radius,
            } => {
                if D != 3 {
                    return Err(bad("a cylinder needs a 3D lattice (use a ball in 2D)"));
                }
                if *axis >= D {
                    return Err(bad("a cylinder axis must be 0 (x), 1 (y) or 2 (z)"));
                }
                if !(finite(center) && radius.is_finite() && *radius > 0.0) {
                    return Err(bad("a cylinder needs a finite centre and a radius > 0 [m]"));
                }
            }
            Shape::Box { min, max } => {
                if !finite(min) || !finite(max) || (0..D).any(|k| min[k] > max[k]) {
                    return Err(bad(
                        "a box needs finite corners with min <= max on every axis",
                    ));
                }
            }
            Shape::HalfSpace { point, normal } => {
                if !finite(point) || !finite(normal) || normal.iter().all(|&c| c == 0.0) {
                    return Err(bad(
                        "a half-space needs a finite point [m] and a finite normal, not all 0 [-]",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// `v` times the power of two that brings its largest component into
/// `[1, 2)` (clamped to `2^-1000..2^1000`: `2^1024` is not a number), so
/// that products with it neither overflow nor underflow while their signs
/// and the sign of their sum stay those of `v`'s.
fn power_of_two_scaled<const D: usize>(v: &Vector<D>) -> Vector<D> {
    let largest = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let scale = 2f64.powi((-(largest.log2().floor() as i32)).clamp(-1000, 1000));
    std::array::from_fn(|d| v[d] * scale)
}

/// The geometry a lattice is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeSpec<const D: usize> {
    /// Lattice spacing `2R` [m].
    pub spacing: f64,
    /// Number of cells along each axis; the box spans `counts[d] * spacing`.
    pub counts: [usize; D],
    /// Lower corner of the box [m].
    pub origin: Vector<D>,
    /// Material removed from the box.
    pub removed: Vec<Shape<D>>,
}

impl<const D: usize> LatticeSpec<D> {
    /// A full box of `counts` cells of side `spacing` [m] with its lower
    /// corner at the origin.
    pub fn boxed(spacing: f64, counts: [usize; D]) -> Self {
        Self {
            spacing,
            counts,
            origin: [0.0; D],
            removed: Vec::new(),
        }
    }

    /// Adds a removed shape.
    pub fn remove(mut self, shape: Shape<D>) -> Self {
        self.removed.push(shape);
        self
    }
}

/// Why a lattice cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LatticeError {
    /// A number out of range.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// A count of zero cells.
    #[error("counts[{axis}] = 0: every axis needs at least one cell")]
    ZeroCount {
        /// The axis.
        axis: usize,
    },
    /// More cells than this lattice can index.
    #[error("{cells} cells is more than the {max} a lattice can index: use a coarser spacing")]
    TooLarge {
        /// Requested number of cells.
        cells: u128,
        /// Limit.
        max: u64,
    },
    /// A removed shape is malformed.
    #[error("removed shape #{index}: {reason}")]
    BadShape {
        /// Position in [`LatticeSpec::removed`].
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// Nothing is left after removal.
    #[error("the removed shapes leave no particle in the box")]
    Empty,
}

/// A regular lattice of present particles.
#[derive(Debug, Clone)]
pub struct Lattice<const D: usize> {
    spacing: f64,
    counts: [usize; D],
    origin: Vector<D>,
    strides: [usize; D],
    /// Particle index of each cell, or [`NO_PARTICLE`].
    cell_particle: Vec<u32>,
    /// Cell of each particle.
    particle_cell: Vec<u32>,
    /// Bit `k` set when bond `k` of the stencil exists (partner present).
    bonds: Vec<u32>,
    /// Linear cell offset of each stencil bond (a fixed-size array: the
    /// kernels index it with constants, without a length check; entries
    /// past the stencil are 0).
    offsets: [isize; MAX_STENCIL],
    /// Index of the opposite bond.
    opposite: Vec<usize>,
    /// Unit direction of each stencil bond.
    normals: Vec<Vector<D>>,
    /// Reference length of each stencil bond [m].
    lengths: Vec<f64>,
}

impl<const D: usize> Lattice<D>
where
    Dim<D>: Space<D>,
{
    /// Builds the lattice.
    ///
    /// # Errors
    /// [`LatticeError`] for a non-positive or non-finite spacing or origin, a
    /// zero count, more than `u32::MAX - 1` cells, a malformed shape, or a
    /// body with no particle left.
    pub fn new(spec: &LatticeSpec<D>) -> Result<Self, LatticeError> {
        InvalidParameter::positive(Parameter::Spacing, spec.spacing, "m")?;
        for c in spec.origin {
            InvalidParameter::finite(Parameter::Origin, c, "m")?;
        }
        for (axis, &n) in spec.counts.iter().enumerate() {
            if n == 0 {
                return Err(LatticeError::ZeroCount { axis });
            }
        }
        let cells: u128 = spec.counts.iter().map(|&n| n as u128).product();
        let max = u64::from(u32::MAX - 1);
        if cells > u128::from(max) {
            return Err(LatticeError::TooLarge { cells, max });
        }
        for (i, s) in spec.removed.iter().enumerate() {
            s.validate(i)?;
        }
        let mut strides = [0usize; D];
        let mut s = 1;
        for d in 0..D {
            strides[d] = s;
            s *= spec.counts[d];
        }
        let ncells = cells as usize;
        let mut cell_particle = vec![NO_PARTICLE; ncells];
        let mut particle_cell = Vec::with_capacity(ncells);
        let removed: Vec<(&Shape<D>, Vector<D>)> =
            spec.removed.iter().map(|sh| (sh, sh.direction())).collect();
        for (c, slot) in cell_particle.iter_mut().enumerate() {
            let x = Self::cell_position(spec, &strides, c);
            if !removed.iter().any(|(sh, dir)| sh.contains_with(&x, dir)) {
                *slot = particle_cell.len() as u32;
                particle_cell.push(c as u32);
            }
        }
        if particle_cell.is_empty() {
            return Err(LatticeError::Empty);
        }
        let stencil = <Dim<D> as Space<D>>::STENCIL;
        let mut offsets = [0isize; MAX_STENCIL];
        for (off, o) in offsets.iter_mut().zip(stencil) {
            *off = (0..D).map(|d| o[d] as isize * strides[d] as isize).sum();
        }
        let opposite = stencil
            .iter()
            .map(|o| {
                stencil
                    .iter()
                    .position(|p| (0..D).all(|d| p[d] == -o[d]))
                    .expect("stencils are symmetric (tested in space.rs)")
            })
            .collect();
        let normals = stencil
            .iter()
            .map(|o| {
                let n = (o.iter().map(|&x| (x * x) as f64).sum::<f64>()).sqrt();
                std::array::from_fn(|d| o[d] as f64 / n)
            })
            .collect();
        let lengths = stencil
            .iter()
            .map(|o| spec.spacing * (o.iter().map(|&x| (x * x) as f64).sum::<f64>()).sqrt())
            .collect();
        let mut lattice = Self {
            spacing: spec.spacing,
            counts: spec.counts,
            origin: spec.origin,
            strides,
            cell_particle,
            particle_cell,
            bonds: Vec::new(),
            offsets,
            opposite,
            normals,
            lengths,
        };
        lattice.bonds = (0..lattice.len())
            .map(|i| {
                let g = lattice.grid(i);
                let mut mask = 0u32;
                for (k, o) in stencil.iter().enumerate() {
                    let inside = (0..D).all(|d| {
                        let q = g[d] as i64 + i64::from(o[d]);
                        q >= 0 && q < lattice.counts[d] as i64
                    });
                    if inside {
                        let c = (lattice.particle_cell[i] as isize + lattice.offsets[k]) as usize;
                        if lattice.cell_particle[c] != NO_PARTICLE {
                            mask |= 1 << k;
                        }
                    }
                }
                mask
            })
            .collect();
        Ok(lattice)
    }

    fn cell_position(spec: &LatticeSpec<D>, strides: &[usize; D], c: usize) -> Vector<D> {
        std::array::from_fn(|d| {
            let g = (c / strides[d]) % spec.counts[d];
            spec.origin[d] + (g as f64 + 0.5) * spec.spacing
        })
    }

    /// Number of present particles.
    pub fn len(&self) -> usize {
        self.particle_cell.len()
    }

    /// Always false: a lattice has at least one particle.
    pub fn is_empty(&self) -> bool {
        self.particle_cell.is_empty()
    }

    /// Spacing `2R` [m].
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Cells per axis.
    pub fn counts(&self) -> [usize; D] {
        self.counts
    }

    /// Lower corner of the box [m].
    pub fn origin(&self) -> Vector<D> {
        self.origin
    }

    /// Grid coordinates of particle `i`.
    pub fn grid(&self, i: usize) -> [usize; D] {
        let c = self.particle_cell[i] as usize;
        std::array::from_fn(|d| (c / self.strides[d]) % self.counts[d])
    }

    /// Particle at grid coordinates `g`, if present.
    pub fn particle_at(&self, g: [usize; D]) -> Option<usize> {
        if (0..D).any(|d| g[d] >= self.counts[d]) {
            return None;
        }
        let c: usize = (0..D).map(|d| g[d] * self.strides[d]).sum();
        match self.cell_particle[c] {
            NO_PARTICLE => None,
            p => Some(p as usize),
        }
    }

    /// Reference position of particle `i` [m] (its cell centre).
    pub fn position(&self, i: usize) -> Vector<D> {
        let g = self.grid(i);
        std::array::from_fn(|d| self.origin[d] + (g[d] as f64 + 0.5) * self.spacing)
    }

    /// Existing-bond mask of every particle (bit `k` for stencil bond `k`).
    pub fn bonds(&self) -> &[u32] {
        &self.bonds
    }

    /// Partner of bond `k` of particle `i`; only meaningful when the bond
    /// exists.
    #[inline(always)]
    pub fn partner(&self, i: usize, k: usize) -> usize {
        let c = self.particle_cell[i] as isize + self.offsets[k];
        self.cell_particle[c as usize] as usize
    }

    /// Cell of particle `i` (the kernels find partners from it with
    /// [`Lattice::partner_of_cell`], reading it once per particle).
    #[inline(always)]
    pub(crate) fn cell(&self, i: usize) -> usize {
        self.particle_cell[i] as usize
    }

    /// Partner of bond `k` of the particle in cell `cell`; only meaningful
    /// when the bond exists.
    #[inline(always)]
    pub(crate) fn partner_of_cell(&self, cell: usize, k: usize) -> usize {
        self.cell_particle[(cell as isize + self.offsets[k]) as usize] as usize
    }

    /// Index of the bond opposite to stencil bond `k`.
    pub fn opposite(&self, k: usize) -> usize {
        self.opposite[k]
    }

    /// Unit directions of the stencil bonds.
    pub fn normals(&self) -> &[Vector<D>] {
        &self.normals
    }

    /// Reference lengths of the stencil bonds [m].
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    /// Number of existing bonds, each counted once.
    pub fn bond_count(&self) -> usize {
        self.bonds
            .iter()
            .map(|m| m.count_ones() as usize)
            .sum::<usize>()
            / 2
    }

    /// Mask of a particle with every stencil bond.
    pub fn full_mask() -> u32 {
        (1u32 << <Dim<D> as Space<D>>::STENCIL.len()) - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_box_has_the_expected_bonds() {
        // 3D n^3 box: axis bonds 3 n^2 (n-1); face-diagonal bonds
        // 3 planes-orientations * 2 diagonals * n (n-1)^2.
        let n = 4usize;
        let l = Lattice::<3>::new(&LatticeSpec::boxed(1.0, [n, n, n])).unwrap();
        assert_eq!(l.len(), n * n * n);
        assert_eq!(
            l.bond_count(),
            3 * n * n * (n - 1) + 6 * n * (n - 1) * (n - 1)
        );
        // 2D n x m: axis (n-1) m + n (m-1), diagonals 2 (n-1)(m-1)
        let (n, m) = (5usize, 3usize);
        let l = Lattice::<2>::new(&LatticeSpec::boxed(1.0, [n, m])).unwrap();
        assert_eq!(
            l.bond_count(),
            (n - 1) * m + n * (m - 1) + 2 * (n - 1) * (m - 1)
        );
    }

    #[test]
    fn removed_material_has_no_particles_and_no_bonds() {
        let spec = LatticeSpec::boxed(1.0, [10, 10]).remove(Shape::Ball {
            center: [5.0, 5.0],
            radius: 2.0,
        });
        let l = Lattice::<2>::new(&spec).unwrap();
        for i in 0..l.len() {
            let x = l.position(i);
            assert!((x[0] - 5.0).powi(2) + (x[1] - 5.0).powi(2) >= 4.0);
            for k in 0..8 {
                if l.bonds()[i] >> k & 1 == 1 {
                    let j = l.partner(i, k);
                    assert!(j < l.len());
                    // bonds are mutual
                    assert_eq!(l.bonds()[j] >> l.opposite(k) & 1, 1);
                    assert_eq!(l.partner(j, l.opposite(k)), i);
                }
            }
        }
        // cells with centres at distance < 2 from (5, 5): (4.5|5.5, 4.5|5.5)
        // at 0.71, 8 at 1.58, and 4 at 2.12 (kept) -> 12 removed
        assert_eq!(l.len(), 100 - 12);
    }

    #[test]
    fn a_half_space_removes_the_centres_beyond_its_plane_only() {
        // the plane x + y = 3 passes through three centres of a 4 x 4 box
        // of 1 m cells: they stay, with the 3 below it
        let cut = |normal: [f64; 2]| {
            let spec = LatticeSpec::boxed(1.0, [4, 4]).remove(Shape::HalfSpace {
                point: [2.5, 0.5],
                normal,
            });
            let l = Lattice::<2>::new(&spec).unwrap();
            (0..l.len()).map(|i| l.position(i)).collect::<Vec<_>>()
        };
        let kept = cut([1.0, 1.0]);
        assert_eq!(kept.len(), 6);
        assert!(kept.iter().all(|x| x[0] + x[1] <= 3.0), "{kept:?}");
        // the normal's length does not matter, even where its products
        // would overflow or underflow unscaled
        assert_eq!(cut([1e-310, 1e-310]), kept);
        assert_eq!(cut([1e308, 1e308]), kept);
        assert_eq!(cut([3.0, 3.0]), kept);
        for normal in [[0.0, 0.0], [f64::NAN, 1.0]] {
            let e = Lattice::<2>::new(&LatticeSpec::boxed(1.0, [3, 3]).remove(Shape::HalfSpace {
                point: [0.0, 0.0],
                normal,
            }))
            .unwrap_err();
            assert!(e.to_string().contains("normal"), "{e}");
        }
    }

    #[test]
    fn bad_geometry_is_rejected_with_the_field_named() {
        let e = Lattice::<2>::new(&LatticeSpec::boxed(-1.0, [3, 3])).unwrap_err();
        assert!(e.to_string().contains("spacing"), "{e}");
        let e = Lattice::<2>::new(&LatticeSpec::boxed(f64::NAN, [3, 3])).unwrap_err();
        assert!(e.to_string().contains("spacing"), "{e}");
        let e = Lattice::<3>::new(&LatticeSpec::boxed(1.0, [3, 0, 3])).unwrap_err();
        assert!(e.to_string().contains("counts[1]"), "{e}");
        let e = Lattice::<2>::new(&LatticeSpec::boxed(1.0, [3, 3]).remove(Shape::Cylinder {
            axis: 2,
            center: [0.0, 0.0],
            radius: 1.0,
        }))
        .unwrap_err();
        assert!(e.to_string().contains("3D"), "{e}");
        let e = Lattice::<2>::new(&LatticeSpec::boxed(1.0, [3, 3]).remove(Shape::Box {
            min: [-1.0, -1.0],
            max: [9.0, 9.0],
        }))
        .unwrap_err();
        assert_eq!(e, LatticeError::Empty);
    }
}
