//! Pre-existing cracks: bonds whose segment crosses a crack surface start
//! broken (model notes "Failure"; the paper's Figs. 4 and 5).
//!
//! A crack is a segment in 2D ([`Crack::Segment`]) and a planar
//! parallelogram in 3D ([`Crack::Parallelogram`], a rectangle when its two
//! edges are perpendicular). A bond is the segment between its two
//! particles' **reference** positions.
//!
//! # The crossing rule
//!
//! With `n` the unit normal of the crack and `d(x) = n . (x - corner)` the
//! signed distance of a point from the crack's line or plane:
//!
//! 1. **Sides are half-open.** A point with `d >= -tol` is on the positive
//!    side, so a particle lying on the crack line/plane belongs to the
//!    positive side. A bond is a candidate only when its two ends are on
//!    different sides. Consequences: a bond lying in the crack plane is never
//!    cut, and a crack through a row of particle centres cuts the row off
//!    from the negative side only (the row stays with the positive side); no
//!    particle is isolated by a crack through it.
//! 2. **The crack is closed.** The candidate is cut when the point where
//!    it meets the plane lies in the crack including its boundary (tips in
//!    2D, edges and corners in 3D), within `tol`. A bond through a crack tip
//!    is cut. On a lattice this matters: a crack ending on a cell boundary
//!    has the crossing point of two diagonal bonds exactly at its tip.
//!
//! `tol = 1e-9` spacings absorbs round-off in the positions, so that a
//! point on the crack in exact arithmetic is treated as on it whatever the
//! rounding. The normal is `(-e_y, e_x)/|e|` for a segment from `start` to
//! `end` (`e = end - start`: the positive side is on the left) and
//! `e_a x e_b / |e_a x e_b|` for a parallelogram.
//!
//! Counts on a lattice of spacing `a` (tested in `tests/fracture.rs`): a 2D
//! crack along a line between two rows, from `x0` to `x0 + L a` with `x0`
//! on a cell boundary, cuts `L` axis bonds and `2 (L + 1)` diagonals (two
//! cross at every cell boundary from `x0` to `x0 + L a`, tips included):
//! `3 L + 2`; starting at the body's edge, `3 L`.

use crate::invalid::{InvalidParameter, Parameter};
use crate::lattice::Lattice;
use crate::space::{dot, Dim, Space, Vector};
use crate::strain::{BondState, MaskBits};
use thiserror::Error;

/// Relative tolerance (in spacings) of the crossing test.
const TOL: f64 = 1e-9;

/// A pre-existing crack, in absolute reference coordinates [m].
#[derive(Debug, Clone, PartialEq)]
pub enum Crack<const D: usize> {
    /// A segment from `start` to `end` (2D only).
    Segment {
        /// One tip [m].
        start: Vector<D>,
        /// The other tip [m].
        end: Vector<D>,
    },
    /// The parallelogram `corner + s edge_a + r edge_b`, `0 <= s, r <= 1`
    /// (3D only); a rectangle when the edges are perpendicular.
    Parallelogram {
        /// One corner [m].
        corner: Vector<D>,
        /// First edge from `corner` [m].
        edge_a: Vector<D>,
        /// Second edge from `corner` [m].
        edge_b: Vector<D>,
    },
}

/// Why a crack cannot be placed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CrackError {
    /// A coordinate is NaN or infinite.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// The crack shape does not exist in this dimension.
    #[error("a {shape} crack needs a {needs}D lattice, this one is {dim}D")]
    WrongDimension {
        /// The shape given.
        shape: &'static str,
        /// The dimension it needs.
        needs: usize,
        /// The lattice's dimension.
        dim: usize,
    },
    /// The crack has no extent (a zero-length segment, a zero edge or two
    /// parallel edges).
    #[error("degenerate crack: {reason}")]
    Degenerate {
        /// What is wrong, with the lengths [m].
        reason: String,
    },
}

/// A crack prepared for the crossing test.
#[derive(Debug, Clone)]
struct Surface<const D: usize> {
    corner: Vector<D>,
    edges: Vec<Vector<D>>,
    normal: Vector<D>,
    /// Inverse Gram matrix of the edges (1x1 or 2x2, row-major in 2x2).
    gram_inv: [[f64; 2]; 2],
    /// Tolerance on each in-plane coordinate (tol / |edge|).
    slack: [f64; 2],
    tol: f64,
}

impl<const D: usize> Crack<D>
where
    Dim<D>: Space<D>,
{
    fn surface(&self, spacing: f64) -> Result<Surface<D>, CrackError> {
        let tol = TOL * spacing;
        let finite = |name: Parameter, v: &Vector<D>| -> Result<(), CrackError> {
            for &c in v {
                InvalidParameter::finite(name, c, "m")?;
            }
            Ok(())
        };
        match self {
            Crack::Segment { start, end } => {
                if D != 2 {
                    return Err(CrackError::WrongDimension {
                        shape: "segment",
                        needs: 2,
                        dim: D,
                    });
                }
                finite(Parameter::CrackStart, start)?;
                finite(Parameter::CrackEnd, end)?;
                let e: Vector<D> = std::array::from_fn(|d| end[d] - start[d]);
                let len = dot(&e, &e).sqrt();
                if len <= tol {
                    return Err(CrackError::Degenerate {
                        reason: format!(
                            "segment length {len:e} m is not above {tol:e} m (1e-9 spacings)"
                        ),
                    });
                }
                // (-e_y, e_x) / |e|; D == 2 here
                let normal = std::array::from_fn(|d| if d == 0 { -e[1] } else { e[0] } / len);
                Ok(Surface {
                    corner: *start,
                    edges: vec![e],
                    normal,
                    gram_inv: [[1.0 / (len * len), 0.0], [0.0, 0.0]],
                    slack: [tol / len, 0.0],
                    tol,
                })
            }
            Crack::Parallelogram {
                corner,
                edge_a,
                edge_b,
            } => {
                if D != 3 {
                    return Err(CrackError::WrongDimension {
                        shape: "parallelogram",
                        needs: 3,
                        dim: D,
                    });
                }
                finite(Parameter::CrackCorner, corner)?;
                finite(Parameter::CrackEdgeA, edge_a)?;
                finite(Parameter::CrackEdgeB, edge_b)?;
                let (la, lb) = (dot(edge_a, edge_a).sqrt(), dot(edge_b, edge_b).sqrt());
                // D == 3 here: the indices below stay in range
                let cross: Vector<D> = std::array::from_fn(|d| {
                    edge_a[(d + 1) % 3] * edge_b[(d + 2) % 3]
                        - edge_a[(d + 2) % 3] * edge_b[(d + 1) % 3]
                });
                let area = dot(&cross, &cross).sqrt();
                if la <= tol || lb <= tol || area <= 1e-9 * la * lb {
                    return Err(CrackError::Degenerate {
                        reason: format!(
                            "edges of length {la:e} m and {lb:e} m spanning an area of \
                             {area:e} m^2: both must be longer than 1e-9 spacings and not \
                             parallel"
                        ),
                    });
                }
                let normal = std::array::from_fn(|d| cross[d] / area);
                let (gaa, gab, gbb) = (la * la, dot(edge_a, edge_b), lb * lb);
                let det = gaa * gbb - gab * gab;
                Ok(Surface {
                    corner: *corner,
                    edges: vec![*edge_a, *edge_b],
                    normal,
                    gram_inv: [[gbb / det, -gab / det], [-gab / det, gaa / det]],
                    slack: [tol / la * (la * lb / area), tol / lb * (la * lb / area)],
                    tol,
                })
            }
        }
    }
}

impl<const D: usize> Surface<D> {
    /// Whether the segment `p`-`q` crosses the surface (module docs).
    fn cuts(&self, p: &Vector<D>, q: &Vector<D>) -> bool {
        let rel = |x: &Vector<D>| -> Vector<D> { std::array::from_fn(|d| x[d] - self.corner[d]) };
        let (dp, dq) = (dot(&self.normal, &rel(p)), dot(&self.normal, &rel(q)));
        let (sp, sq) = (dp >= -self.tol, dq >= -self.tol);
        if sp == sq {
            return false;
        }
        let t = (dp / (dp - dq)).clamp(0.0, 1.0);
        let x: Vector<D> = std::array::from_fn(|d| p[d] + t * (q[d] - p[d]));
        let r = rel(&x);
        let proj: Vec<f64> = self.edges.iter().map(|e| dot(&r, e)).collect();
        (0..self.edges.len()).all(|a| {
            let s: f64 = (0..self.edges.len())
                .map(|b| self.gram_inv[a][b] * proj[b])
                .sum();
            s >= -self.slack[a] && s <= 1.0 + self.slack[a]
        })
    }
}

/// Bonds of `lattice` that `crack` cuts, as `(particle, stencil bond)` from
/// the end with the lower particle index, in increasing order. Only bonds
/// that exist in the lattice are considered (broken or not).
///
/// # Errors
/// [`CrackError`] for a non-finite coordinate, a shape that does not fit
/// the dimension, or a degenerate crack.
pub fn cut_bonds<const D: usize>(
    lattice: &Lattice<D>,
    crack: &Crack<D>,
) -> Result<Vec<(usize, usize)>, CrackError>
where
    Dim<D>: Space<D>,
{
    let surface = crack.surface(lattice.spacing())?;
    let mut cut = Vec::new();
    for i in 0..lattice.len() {
        let xi = lattice.position(i);
        for k in MaskBits(lattice.bonds()[i]) {
            let j = lattice.partner(i, k);
            if j < i {
                continue;
            }
            if surface.cuts(&xi, &lattice.position(j)) {
                cut.push((i, k));
            }
        }
    }
    Ok(cut)
}

/// Breaks every bond `crack` cuts (see [`cut_bonds`]) and returns how many
/// were intact before.
///
/// # Errors
/// As [`cut_bonds`]; nothing is broken on error.
pub fn insert_crack<const D: usize>(
    lattice: &Lattice<D>,
    bonds: &mut BondState<D>,
    crack: &Crack<D>,
) -> Result<usize, CrackError>
where
    Dim<D>: Space<D>,
{
    let cut = cut_bonds(lattice, crack)?;
    let mut broken = 0;
    for (i, k) in cut {
        if bonds.is_intact(i, k) {
            bonds.break_bond(lattice, i, k);
            broken += 1;
        }
    }
    Ok(broken)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::LatticeSpec;

    #[test]
    fn wrong_dimension_and_degenerate_cracks_are_errors() {
        let l2 = Lattice::<2>::new(&LatticeSpec::boxed(1.0, [4, 4])).unwrap();
        let e = cut_bonds(
            &l2,
            &Crack::Parallelogram {
                corner: [0.0; 2],
                edge_a: [1.0, 0.0],
                edge_b: [0.0, 1.0],
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("3D"), "{e}");
        let e = cut_bonds(
            &l2,
            &Crack::Segment {
                start: [1.0, 1.0],
                end: [1.0, 1.0],
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("segment length"), "{e}");
        let e = cut_bonds(
            &l2,
            &Crack::Segment {
                start: [f64::NAN, 1.0],
                end: [1.0, 1.0],
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("crack.start"), "{e}");
        let l3 = Lattice::<3>::new(&LatticeSpec::boxed(1.0, [3, 3, 3])).unwrap();
        let e = cut_bonds(
            &l3,
            &Crack::Parallelogram {
                corner: [0.0; 3],
                edge_a: [1.0, 0.0, 0.0],
                edge_b: [2.0, 0.0, 0.0],
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("parallel"), "{e}");
        let e = cut_bonds(
            &l3,
            &Crack::Segment {
                start: [0.0; 3],
                end: [1.0; 3],
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("2D"), "{e}");
    }
}
