//! Bond state and the non-local strain.
//!
//! The paper does not say how the strain tensor `eps` that enters the
//! tangential bonds is formed. We use the least-squares strain of Zhao's
//! distinct lattice spring model: at particle `i`, over its **intact** bonds
//! `j` with reference vector `xi_j = l0 n_j` and relative displacement
//! `dU_j = u_j - u_i`,
//!
//! ```text
//! eps_i = sym( (sum_j dU_j (x) xi_j) B_i^+ ),   B_i = sum_j xi_j (x) xi_j,
//! ```
//!
//! and a bond uses the mean of its two particles' strains. A rigid motion
//! gives `eps = 0` and an affine field gives the exact strain at every
//! particle whose intact bonds span space.
//!
//! `B_i^+` is the Moore-Penrose pseudo-inverse: a particle whose intact bonds
//! do not span space (a lattice line, an isolated particle) gets the strain
//! in the directions its bonds do span and zero in the others, so it never
//! produces NaN; an isolated particle has zero strain. `B_i^+` depends only
//! on the bond mask, so each distinct mask is inverted once and particles
//! hold an index into that table.
//!
//! For a rank-deficient `B` the strain is also projected onto the range of
//! `B` (`eps = P sym(A B^+) P`, `P = B B^+`), which keeps a rigid rotation
//! strain-free there too.

use crate::lattice::{add_signed, for_each_stencil_bond, Lattice};
use crate::reduce::kernel_chunk;
use crate::space::{mat_mul, pinv_sym, sym, Dim, Space, Tensor, Vector};
use crate::vector_units::{self, LANES};
use rayon::prelude::*;
use std::collections::HashMap;

/// Eigenvalues of `B` below this fraction of the largest are treated as zero.
const PINV_TOL: f64 = 1e-10;

/// `B^+` of one bond mask, with the projector onto the range of `B` when
/// the mask's bonds do not span space.
#[derive(Debug, Clone)]
struct Basis<const D: usize> {
    pinv: Tensor<D>,
    projector: Option<Tensor<D>>,
}

/// Intact bonds of every particle and the strain basis `B^+` of each.
///
/// Bonds only ever break (there is no way to restore one), and every
/// breakage is appended to a log ([`BondState::broken_log`]) so that a
/// solver can find what changed since it last looked (see
/// [`crate::solver::adr::Adr`]).
#[derive(Debug, Clone)]
pub struct BondState<const D: usize> {
    intact: Vec<u32>,
    /// Bonds the failure criterion never breaks (per particle, stencil
    /// bits; both ends marked).
    unbreakable: Vec<u32>,
    basis: Vec<u32>,
    table: Vec<Basis<D>>,
    lookup: HashMap<u32, u32>,
    log: Vec<(usize, usize)>,
}

impl<const D: usize> BondState<D>
where
    Dim<D>: Space<D>,
{
    /// Every existing bond intact.
    pub fn new(lattice: &Lattice<D>) -> Self {
        let mut s = Self {
            intact: lattice.bonds().to_vec(),
            unbreakable: vec![0; lattice.len()],
            basis: Vec::new(),
            table: Vec::new(),
            lookup: HashMap::new(),
            log: Vec::new(),
        };
        s.basis = (0..lattice.len())
            .map(|i| s.basis_index(lattice, s.intact[i]))
            .collect();
        s
    }

    fn basis_index(&mut self, lattice: &Lattice<D>, mask: u32) -> u32 {
        if let Some(&b) = self.lookup.get(&mask) {
            return b;
        }
        let mut b = [[0.0; D]; D];
        for k in 0..<Dim<D> as Space<D>>::STENCIL.len() {
            if mask >> k & 1 == 1 {
                let n = lattice.normals()[k];
                let l2 = lattice.lengths()[k].powi(2);
                for p in 0..D {
                    for q in 0..D {
                        b[p][q] += l2 * n[p] * n[q];
                    }
                }
            }
        }
        let idx = self.table.len() as u32;
        let pinv = pinv_sym(&b, PINV_TOL);
        let p = mat_mul(&b, &pinv);
        let full_rank = (0..D).all(|d| (p[d][d] - 1.0).abs() < 1e-8);
        self.table.push(Basis {
            pinv,
            projector: (!full_rank).then_some(p),
        });
        self.lookup.insert(mask, idx);
        idx
    }

    /// Intact-bond mask of every particle.
    pub fn intact(&self) -> &[u32] {
        &self.intact
    }

    /// Stencil indices of the intact bonds of particle `i`, ascending.
    #[inline]
    pub fn intact_bonds(&self, i: usize) -> MaskBits {
        MaskBits(self.intact[i])
    }

    /// Stencil indices of the intact bonds of particle `i` that the failure
    /// criterion may break (not marked unbreakable), ascending.
    #[inline]
    pub fn breakable_bonds(&self, i: usize) -> MaskBits {
        MaskBits(self.intact[i] & !self.unbreakable[i])
    }

    /// Whether bond `k` of particle `i` is intact.
    #[inline(always)]
    pub fn is_intact(&self, i: usize, k: usize) -> bool {
        self.intact[i] >> k & 1 == 1
    }

    /// Marks bond `k` of particle `i` (and its mirror at the partner) as one
    /// the failure criterion never breaks ([`crate::failure::overloaded`]
    /// skips it): for load-introduction zones whose real strength the
    /// lattice cannot resolve. A pre-crack ([`BondState::break_bond`]) can
    /// still break it. Marking an absent bond does nothing.
    pub fn make_unbreakable(&mut self, lattice: &Lattice<D>, i: usize, k: usize) {
        if lattice.bonds()[i] >> k & 1 == 0 {
            return;
        }
        let j = lattice.partner(i, k);
        self.unbreakable[i] |= 1 << k;
        self.unbreakable[j] |= 1 << lattice.opposite(k);
    }

    /// Mask of the bonds of every particle the criterion never breaks.
    pub fn unbreakable(&self) -> &[u32] {
        &self.unbreakable
    }

    /// Breaks bond `k` of particle `i` (and its mirror at the partner),
    /// irreversibly, and appends `(i, k)` to [`BondState::broken_log`].
    /// Breaking a broken or absent bond does nothing.
    pub fn break_bond(&mut self, lattice: &Lattice<D>, i: usize, k: usize) {
        if !self.is_intact(i, k) {
            return;
        }
        self.log.push((i, k));
        let j = lattice.partner(i, k);
        self.intact[i] &= !(1 << k);
        self.intact[j] &= !(1 << lattice.opposite(k));
        self.basis[i] = self.basis_index(lattice, self.intact[i]);
        self.basis[j] = self.basis_index(lattice, self.intact[j]);
    }

    /// Every bond broken since [`BondState::new`], as `(particle, stencil
    /// bond)` in the order [`BondState::break_bond`] broke them (each
    /// physical bond once, named from the side it was broken from).
    pub fn broken_log(&self) -> &[(usize, usize)] {
        &self.log
    }

    /// Number of intact bonds, each counted once.
    pub fn intact_count(&self) -> usize {
        self.intact
            .iter()
            .map(|m| m.count_ones() as usize)
            .sum::<usize>()
            / 2
    }

    /// `B_i^+` of particle `i` [1/m^2].
    #[inline(always)]
    pub fn basis(&self, i: usize) -> &Tensor<D> {
        &self.table[self.basis[i] as usize].pinv
    }

    /// Projector onto the directions the intact bonds of `i` span, when they
    /// do not span space.
    #[inline(always)]
    fn projector(&self, i: usize) -> Option<&Tensor<D>> {
        self.table[self.basis[i] as usize].projector.as_ref()
    }
}

/// The set bits of a bond mask as stencil indices, ascending
/// ([`BondState::intact_bonds`]).
#[derive(Debug, Clone, Copy)]
pub struct MaskBits(pub u32);

impl Iterator for MaskBits {
    type Item = usize;

    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        if self.0 == 0 {
            return None;
        }
        let k = self.0.trailing_zeros() as usize;
        self.0 &= self.0 - 1;
        Some(k)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.0.count_ones() as usize;
        (n, Some(n))
    }
}

/// Least-squares strain of particle `i` from displacements `u` [m].
///
/// `A = sum_j dU_j (x) xi_j` is summed as `2R sum_j dU_j (x) o_j` over the
/// integer grid offsets `o_j` of the stencil (`xi_j = 2R o_j`): with the
/// stencil unrolled the zero components of `o_j` cost nothing and the
/// others are additions, a fifth of the multiply-adds of the dense form.
#[inline(always)]
pub fn particle_strain<const D: usize>(
    lattice: &Lattice<D>,
    bonds: &BondState<D>,
    u: &[Vector<D>],
    i: usize,
) -> Tensor<D>
where
    Dim<D>: Space<D>,
{
    let mask = bonds.intact[i];
    let cell = lattice.cell(i);
    if mask == Lattice::<D>::full_mask() {
        return full_strain(lattice, u, cell);
    }
    let mut a = [[0.0; D]; D];
    let ui = u[i];
    for_each_stencil_bond!(D, k => {
        if mask >> k & 1 == 1 {
            let o = <Dim<D> as Space<D>>::STENCIL[k];
            let uj = u[lattice.partner_of_cell(cell, k)];
            for p in 0..D {
                let du = uj[p] - ui[p];
                for q in 0..D {
                    add_signed(&mut a[p][q], o[q], du);
                }
            }
        }
    });
    let s = lattice.spacing();
    for row in a.iter_mut() {
        for x in row.iter_mut() {
            *x *= s;
        }
    }
    let e = sym(&mat_mul(&a, bonds.basis(i)));
    match bonds.projector(i) {
        None => e,
        Some(p) => mat_mul(p, &mat_mul(&e, p)),
    }
}

/// `sum_k o_k[0]^2` over the stencil: `B = (2R)^2 m I` for a particle with
/// every bond (the stencil is symmetric under the axis permutations and
/// reflections, so `B` is isotropic; tested below).
#[inline(always)]
pub(crate) fn full_moment<const D: usize>() -> f64
where
    Dim<D>: Space<D>,
{
    let m: i32 = <Dim<D> as Space<D>>::STENCIL
        .iter()
        .map(|o| o[0] * o[0])
        .sum();
    f64::from(m)
}

/// [`particle_strain`] of a particle with every bond intact, in the cell
/// `cell`. Each bond is summed with its opposite,
/// `A = 2R sum_(pairs) (u_+ - u_-) (x) o`, and with the isotropic
/// `B^+ = I / (m (2R)^2)` ([`full_moment`]) the strain is
/// `eps = (A' + A'^T) / (2 m 2R)`, `A' = A / 2R`: a third of the flops of
/// the general form, equal to it within round-off.
#[inline(always)]
fn full_strain<const D: usize>(lattice: &Lattice<D>, u: &[Vector<D>], cell: usize) -> Tensor<D>
where
    Dim<D>: Space<D>,
{
    let mut a = [[0.0; D]; D];
    for_each_stencil_bond!(D, k => {
        let kk = <Dim<D> as Space<D>>::OPPOSITE[k];
        if kk > k {
            let o = <Dim<D> as Space<D>>::STENCIL[k];
            let up = u[lattice.partner_of_cell(cell, k)];
            let um = u[lattice.partner_of_cell(cell, kk)];
            for p in 0..D {
                let d = up[p] - um[p];
                for q in 0..D {
                    add_signed(&mut a[p][q], o[q], d);
                }
            }
        }
    });
    let c = 1.0 / (full_moment::<D>() * lattice.spacing());
    let half = 0.5 * c;
    std::array::from_fn(|p| {
        std::array::from_fn(|q| {
            if p == q {
                c * a[p][p]
            } else {
                half * (a[p][q] + a[q][p])
            }
        })
    })
}

/// Whether the particles `i..i + LANES` are an interior run: every bond
/// intact and in consecutive cells of one row, so that each bond's
/// partners are consecutive particles too (particles are numbered in cell
/// order). The kernels take such a run in one call, a particle per vector
/// lane ([`LANES`]).
#[inline(always)]
pub(crate) fn interior_run<const D: usize>(
    lattice: &Lattice<D>,
    bonds: &BondState<D>,
    i: usize,
) -> bool
where
    Dim<D>: Space<D>,
{
    let full = Lattice::<D>::full_mask();
    i + LANES <= lattice.len()
        && lattice.cell(i + LANES - 1) == lattice.cell(i) + LANES - 1
        && bonds.intact[i..i + LANES].iter().all(|&m| m == full)
}

/// [`full_strain`] of the interior run `i..i + LANES` ([`interior_run`]),
/// one particle per vector lane, in `full_strain`'s order of operations.
#[inline(always)]
fn full_strain_lanes<const D: usize>(
    lattice: &Lattice<D>,
    u: &[Vector<D>],
    i: usize,
) -> [Tensor<D>; LANES]
where
    Dim<D>: Space<D>,
{
    let cell = lattice.cell(i);
    let mut a = [[[0.0; LANES]; D]; D];
    for_each_stencil_bond!(D, k => {
        let kk = <Dim<D> as Space<D>>::OPPOSITE[k];
        if kk > k {
            let o = <Dim<D> as Space<D>>::STENCIL[k];
            let jp = lattice.partner_of_cell(cell, k);
            let jm = lattice.partner_of_cell(cell, kk);
            let (up, um) = (&u[jp..jp + LANES], &u[jm..jm + LANES]);
            for p in 0..D {
                for l in 0..LANES {
                    let d = up[l][p] - um[l][p];
                    for q in 0..D {
                        add_signed(&mut a[p][q][l], o[q], d);
                    }
                }
            }
        }
    });
    let c = 1.0 / (full_moment::<D>() * lattice.spacing());
    let half = 0.5 * c;
    std::array::from_fn(|l| {
        std::array::from_fn(|p| {
            std::array::from_fn(|q| {
                if p == q {
                    c * a[p][p][l]
                } else {
                    half * (a[p][q][l] + a[q][p][l])
                }
            })
        })
    })
}

/// Least-squares strain of every particle into `eps` (dimensionless).
/// Parallel over particles; each writes only its own entry, so the result
/// does not depend on the thread count.
pub fn compute_strain<const D: usize>(
    lattice: &Lattice<D>,
    bonds: &BondState<D>,
    u: &[Vector<D>],
    eps: &mut [Tensor<D>],
) where
    Dim<D>: Space<D>,
{
    let chunk = kernel_chunk(eps.len());
    eps.par_chunks_mut(chunk).enumerate().for_each(|(c, eps)| {
        vector_units::run(StrainChunk {
            lattice,
            bonds,
            u,
            start: c * chunk,
            eps,
            norms: None,
        });
    });
}

/// The strains (and, with `norms`, their Frobenius norms) of the particles
/// `start..start + eps.len()`.
struct StrainChunk<'a, const D: usize> {
    lattice: &'a Lattice<D>,
    bonds: &'a BondState<D>,
    u: &'a [Vector<D>],
    start: usize,
    eps: &'a mut [Tensor<D>],
    norms: Option<&'a mut [f64]>,
}

impl<const D: usize> vector_units::Chunk for StrainChunk<'_, D>
where
    Dim<D>: Space<D>,
{
    /// The largest norm (0 without norms).
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        let (lattice, bonds, u, start) = (self.lattice, self.bonds, self.u, self.start);
        let eps = self.eps;
        let mut l = 0;
        while l < eps.len() {
            if l + LANES <= eps.len() && interior_run(lattice, bonds, start + l) {
                eps[l..l + LANES].copy_from_slice(&full_strain_lanes(lattice, u, start + l));
                l += LANES;
            } else {
                eps[l] = particle_strain(lattice, bonds, u, start + l);
                l += 1;
            }
        }
        match self.norms {
            None => 0.0,
            Some(norms) => {
                let mut largest = 0.0f64;
                for (e, nrm) in eps.iter().zip(norms.iter_mut()) {
                    let mut s = 0.0;
                    for row in e.iter() {
                        for x in row {
                            s += x * x;
                        }
                    }
                    *nrm = s.sqrt();
                    largest = largest.max(*nrm);
                }
                largest
            }
        }
    }
}

/// [`compute_strain`], also writing the Frobenius norm `|eps_i|` [-] of
/// every particle's strain into `norms` (for the fused breakage check,
/// [`crate::failure::FusedCheck`]).
pub(crate) fn compute_strain_and_norms<const D: usize>(
    lattice: &Lattice<D>,
    bonds: &BondState<D>,
    u: &[Vector<D>],
    eps: &mut [Tensor<D>],
    norms: &mut [f64],
) -> f64
where
    Dim<D>: Space<D>,
{
    let chunk = kernel_chunk(eps.len());
    eps.par_chunks_mut(chunk)
        .zip(norms.par_chunks_mut(chunk))
        .enumerate()
        .map(|(c, (eps, norms))| {
            vector_units::run(StrainChunk {
                lattice,
                bonds,
                u,
                start: c * chunk,
                eps,
                norms: Some(norms),
            })
        })
        // the maximum does not depend on the order
        .reduce(|| 0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{LatticeSpec, Shape};

    #[test]
    fn degenerate_neighbourhoods_give_finite_strain() {
        // a 2D lattice line: bonds along x only; an isolated particle left by
        // a removed box between two blocks
        let line = Lattice::<2>::new(&LatticeSpec::boxed(1.0, [5, 1])).unwrap();
        let bonds = BondState::new(&line);
        let u: Vec<[f64; 2]> = (0..5).map(|i| [1e-3 * i as f64, 2e-3 * i as f64]).collect();
        let e = particle_strain(&line, &bonds, &u, 2);
        // the line measures its own stretch and nothing else: u_x = 1e-3 x
        // gives eps_xx = 1e-3; the transverse motion of a line is not strain
        assert!((e[0][0] - 1e-3).abs() < 1e-15, "{e:?}");
        assert!(e[0][1].abs() < 1e-15 && e[1][1].abs() < 1e-15, "{e:?}");

        let spec = LatticeSpec::boxed(1.0, [5, 3])
            .remove(Shape::Box {
                min: [0.9, 0.0],
                max: [2.1, 3.0],
            })
            .remove(Shape::Box {
                min: [2.9, 0.0],
                max: [4.1, 3.0],
            })
            .remove(Shape::Box {
                min: [0.0, 0.0],
                max: [5.0, 0.9],
            })
            .remove(Shape::Box {
                min: [0.0, 2.1],
                max: [5.0, 3.0],
            });
        let l = Lattice::<2>::new(&spec).unwrap();
        // left: (0.5,1.5), middle (2.5,1.5): isolated, none bonded
        assert!(l.bonds().iter().all(|&m| m == 0));
        let bonds = BondState::new(&l);
        let u = vec![[1.0, -1.0]; l.len()];
        for i in 0..l.len() {
            assert_eq!(particle_strain(&l, &bonds, &u, i), [[0.0; 2]; 2]);
        }
    }

    #[test]
    fn broken_bonds_leave_the_strain_basis() {
        let l = Lattice::<3>::new(&LatticeSpec::boxed(1.0, [3, 3, 3])).unwrap();
        let mut b = BondState::new(&l);
        let c = l.particle_at([1, 1, 1]).unwrap();
        let before = b.intact_count();
        b.break_bond(&l, c, 0);
        b.break_bond(&l, c, 0); // twice: no effect the second time
        assert_eq!(b.intact_count(), before - 1);
        let j = l.partner(c, 0);
        assert!(!b.is_intact(j, l.opposite(0)));
        // an affine field is still read exactly from the 17 remaining bonds
        let g = [[1e-3, 2e-4, 0.0], [0.0, -5e-4, 1e-4], [3e-4, 0.0, 2e-3]];
        let u: Vec<[f64; 3]> = (0..l.len())
            .map(|i| {
                let x = l.position(i);
                std::array::from_fn(|p| (0..3).map(|q| g[p][q] * x[q]).sum())
            })
            .collect();
        let e = particle_strain(&l, &b, &u, c);
        for p in 0..3 {
            for q in 0..3 {
                assert!((e[p][q] - 0.5 * (g[p][q] + g[q][p])).abs() < 1e-15);
            }
        }
    }
}
