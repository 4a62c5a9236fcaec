//! The energy-consistent ("variational") tangential form: forces that are
//! the exact gradient of the lattice energy of [`Model::stored_energy`], so
//! that the stiffness is symmetric (model notes "Tangential forms"; the
//! dense Hessian of the same energy is [`crate::stability::stiffness_matrix`]
//! with [`TangentialForm::Variational`](crate::stability::TangentialForm)).
//!
//! The energy is `E = sum_bonds V^2 (g_n kn dl^2 + g_t ks |t|^2) / 2` (each
//! physical bond once; `g_n`, `g_t` the surface-correction factors of
//! [`crate::surface`], 1 without a correction), plus `sum_i V kv (tr
//! eps_i)^2 / 2` with a dilatation term
//! ([`crate::material::BondModel::NlbmDilatation`]), with `t = (I - n n)
//! eps_b n`, `eps_b = (eps_i + eps_j) / 2`
//! and `eps_i = P_i sym(A_i B_i^+) P_i` the least-squares strain of
//! [`crate::strain`] (`A_i = sum_k (u_j - u_i) (x) l0 n_k` over the intact
//! bonds of `i`, `P_i` the projector onto the span of those bonds, the
//! identity when they span space). Its gradient, in three passes:
//!
//! ```text
//! strain        eps_i                                               [-]
//! dual stress   S_i = ks/2 sum_k g_t sym(t_ik (x) n_k)
//!                     + kv tr(eps_i) I / V                          [N/m^5]
//!               M_i = P_i S_i P_i B_i^+                             [N/m^7]
//! force on i    f_i = V sum_k [ g_n kn dl n_k + l0 (M_i + M_j) n_k ] [N/m^3]
//! ```
//!
//! (`dE/d eps_i = V^2 S_i`, and `S : eps_i` is linear in the bond
//! displacements with coefficients `l0 M_i n_k`). `f = -(1/V) dE/du`, the
//! same force density [N/m^3] as [`Model::internal_forces`]; the normal part
//! is identical to the paper's. For a homogeneous strain far from surfaces
//! the two forms give the same forces (both are the virial of the same
//! energy), so the calibration is unchanged; they differ where the strain
//! varies and at surfaces, where only this one is a gradient.

use crate::force::{tangential_part, Model};
use crate::space::{dot, mat_mul, mat_vec, pinv_sym, Dim, Space, Tensor, Vector};
use crate::strain::{compute_strain, BondState};
use rayon::prelude::*;
use std::collections::HashMap;

/// Eigenvalues of `B` below this fraction of the largest count as zero (the
/// value [`crate::strain`] uses, so that `P` matches its pseudo-inverse).
const PINV_TOL: f64 = 1e-10;

/// The variational force kernel of one model and bond state, with its
/// scratch fields. Build it again after bonds break.
#[derive(Debug, Clone)]
pub struct VariationalForces<const D: usize> {
    /// Index into `projectors` for particles whose intact bonds do not span
    /// space; `u32::MAX` for full rank (then `P = I`).
    projector: Vec<u32>,
    projectors: Vec<Tensor<D>>,
    kn: Vec<f64>,
    eps: Vec<Tensor<D>>,
    dual: Vec<Tensor<D>>,
}

impl<const D: usize> VariationalForces<D>
where
    Dim<D>: Space<D>,
{
    /// Prepares the kernel for `model` with bond state `bonds`.
    pub fn new(model: &Model<D>, bonds: &BondState<D>) -> Self {
        let lat = &model.lattice;
        let stencil = <Dim<D> as Space<D>>::STENCIL;
        let first = <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
        let kn = (0..stencil.len())
            .map(|k| {
                if k < first {
                    model.stiffness.kn1
                } else {
                    model.stiffness.kn2
                }
            })
            .collect();
        let mut lookup: HashMap<u32, u32> = HashMap::new();
        let mut projectors = Vec::new();
        let projector = bonds
            .intact()
            .iter()
            .map(|&mask| {
                *lookup
                    .entry(mask)
                    .or_insert_with(|| match projector_of(lat, mask) {
                        None => u32::MAX,
                        Some(p) => {
                            projectors.push(p);
                            (projectors.len() - 1) as u32
                        }
                    })
            })
            .collect();
        let n = model.len();
        Self {
            projector,
            projectors,
            kn,
            eps: vec![[[0.0; D]; D]; n],
            dual: vec![[[0.0; D]; D]; n],
        }
    }

    /// Takes in the bonds broken since the kernel was built or last
    /// refreshed: `particles` are those whose intact-bond mask changed (both
    /// ends of every newly broken bond). Equal to a kernel built anew for
    /// `bonds`, at a cost proportional to `particles.len()`.
    pub fn refresh(&mut self, model: &Model<D>, bonds: &BondState<D>, particles: &[usize]) {
        for &i in particles {
            self.projector[i] = match projector_of(&model.lattice, bonds.intact()[i]) {
                None => u32::MAX,
                Some(p) => {
                    self.projectors.push(p);
                    (self.projectors.len() - 1) as u32
                }
            };
        }
    }

    /// Particle strains [-] of the last [`VariationalForces::forces`] call.
    pub fn strain(&self) -> &[Tensor<D>] {
        &self.eps
    }

    /// Internal force density [N/m^3] `f = -(1/V) dE/du` for displacements
    /// `u` [m], into `f`. Parallel gathers over particles, each writing its
    /// own entry: bit-identical for any thread count.
    ///
    /// `model` and `bonds` must be those the kernel was built for (same
    /// particle count; checked in debug builds).
    pub fn forces(
        &mut self,
        model: &Model<D>,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        f: &mut [Vector<D>],
    ) {
        debug_assert_eq!(u.len(), self.eps.len());
        let lat = &model.lattice;
        let ks = model.stiffness.ks;
        let kv = model.stiffness.kv;
        let v = model.stiffness.cell_volume;
        let tangential = model.uses_strain();
        if tangential {
            compute_strain(lat, bonds, u, &mut self.eps);
            let eps: &[Tensor<D>] = &self.eps;
            let projector = &self.projector;
            let projectors = &self.projectors;
            self.dual
                .par_iter_mut()
                .with_min_len(256)
                .enumerate()
                .for_each(|(i, m)| {
                    let mut s = [[0.0; D]; D];
                    let row = model.surface().and_then(|f| f.row(i));
                    for k in bonds.intact_bonds(i) {
                        let j = lat.partner(i, k);
                        let n = &lat.normals()[k];
                        let t = tangential_part(&eps[i], &eps[j], n);
                        let c = 0.25 * ks * row.map_or(1.0, |(_, gt)| gt[k]);
                        for p in 0..D {
                            for q in 0..D {
                                s[p][q] += c * (t[p] * n[q] + t[q] * n[p]);
                            }
                        }
                    }
                    if kv != 0.0 {
                        // d/d eps_i of V kv (tr eps_i)^2 / 2, over V^2
                        let tr: f64 = (0..D).map(|d| eps[i][d][d]).sum();
                        for d in 0..D {
                            s[d][d] += kv * tr / v;
                        }
                    }
                    if let Some(p) = projectors.get(projector[i] as usize) {
                        s = mat_mul(p, &mat_mul(&s, p));
                    }
                    *m = mat_mul(&s, bonds.basis(i));
                });
        }
        let dual: &[Tensor<D>] = &self.dual;
        let kn = &self.kn;
        f.par_iter_mut()
            .with_min_len(256)
            .enumerate()
            .for_each(|(i, fi)| {
                let mut acc = [0.0; D];
                let ui = u[i];
                let row = model.surface().and_then(|f| f.row(i));
                for k in bonds.intact_bonds(i) {
                    let j = lat.partner(i, k);
                    let n = &lat.normals()[k];
                    let du: Vector<D> = std::array::from_fn(|p| u[j][p] - ui[p]);
                    let fnorm = kn[k] * row.map_or(1.0, |(gn, _)| gn[k]) * dot(n, &du);
                    for p in 0..D {
                        acc[p] += fnorm * n[p];
                    }
                    if tangential {
                        let l0 = lat.lengths()[k];
                        let mi = mat_vec(&dual[i], n);
                        let mj = mat_vec(&dual[j], n);
                        for p in 0..D {
                            acc[p] += l0 * (mi[p] + mj[p]);
                        }
                    }
                }
                *fi = std::array::from_fn(|p| acc[p] * v);
            });
    }
}

/// The projector `P = B B^+` onto the span of the bonds in `mask`, or
/// `None` when they span space (`P = I`).
fn projector_of<const D: usize>(lat: &crate::lattice::Lattice<D>, mask: u32) -> Option<Tensor<D>>
where
    Dim<D>: Space<D>,
{
    let mut b = [[0.0; D]; D];
    for k in 0..<Dim<D> as Space<D>>::STENCIL.len() {
        if mask >> k & 1 == 1 {
            let n = lat.normals()[k];
            let l2 = lat.lengths()[k].powi(2);
            for p in 0..D {
                for q in 0..D {
                    b[p][q] += l2 * n[p] * n[q];
                }
            }
        }
    }
    let p = mat_mul(&b, &pinv_sym(&b, PINV_TOL));
    if (0..D).all(|d| (p[d][d] - 1.0).abs() < 1e-8) {
        None
    } else {
        Some(p)
    }
}
