//! Bond forces and energies (paper Eqs. 1-7, 13, 18; model notes "Forces").
//!
//! For bond `k` of particle `i` with partner `j`, unit direction `n`, length
//! `l0` and bond strain `eps_b = (eps_i + eps_j) / 2`:
//!
//! ```text
//! stretch      dl  = n . (u_j - u_i)                         [m]
//! tangential   t   = eps_b n - (n . eps_b n) n               [-]
//! force on i   f   = kn dl n + ks t / l0                     [N/m^6]
//! energy       w   = kn dl^2 / 2 + ks |t|^2 / 2              [J/m^6]
//! ```
//!
//! and the body force density on `i` is `sum_k f_k V` [N/m^3]. The virial of
//! these pair forces equals `dW/deps` for homogeneous strain (the `1/l0` in
//! the tangential force is what makes it so), which is why they reproduce
//! the calibrated moduli. The tangential pair force is the paper's; it is not
//! the exact gradient of the energy, so the stiffness is not symmetric.
//!
//! # The kernel
//!
//! One evaluation is two gathers over the particles, in chunks that run on
//! the machine's vector units ([`crate::vector_units`]): the strains
//! ([`crate::strain::compute_strain`]), then the forces. Each particle takes
//! one of three paths:
//!
//! - every bond intact (the interior): `Model::full_force`, which sums
//!   each bond with its opposite and needs neither the own strain nor a
//!   per-bond coefficient (the neighbour class's coefficient multiplies the
//!   class sum once); four of them in consecutive cells of a row go
//!   through `Model::full_force_lanes` together, one particle per vector
//!   lane, with the same operations in the same order (the same bits);
//! - any other mask: `Model::particle_force_of`, bond by bond;
//! - a particle with surface-correction factors ([`crate::surface`]), and
//!   every particle of a model with a dilatation term
//!   ([`crate::material::BondModel::NlbmDilatation`]):
//!   `Model::particle_force_dense`, bond by bond with each bond's
//!   `(g_n, g_t)`, tested first in `particle_force_screened` (one branch
//!   on the per-particle row of [`crate::surface::BondFactors`]).
//!
//! The first two paths are those of the uncorrected model, unchanged: a
//! model without factors never takes the third, and a corrected one only
//! for its corrected particles (at 50x25x25 line-end corrects 35 % of
//! them). The fused breakage check reads the criterion energy, which is
//! without the factors ([`Model::bond_failure_energy`]), so its bound is
//! the same on every path.

use crate::failure::criterion::{BondLoad, BrokenBond, FailureCriterion, ScreenBound};
use crate::lattice::{add_signed, for_each_stencil_bond, Lattice};
use crate::material::BondStiffness;
use crate::reduce::{kernel_chunk, REDUCTION_BLOCK};
use crate::space::{dot, mat_vec, Dim, Space, Tensor, Vector};
use crate::strain::{compute_strain, interior_run, BondState};
use crate::surface::{BondFactors, SurfaceError};
use crate::vector_units::{self, LANES};
use rayon::prelude::*;

/// Relative margin on the screening bound of the fused breakage check: the
/// bound and the exact energy ([`Model::bond_energy`]) are computed in
/// different orders, so they may differ in the last bits; a bond whose
/// exact energy exceeds `w0` always has a bound above `w0 / (1 + margin)`.
const SCREEN_MARGIN: f64 = 1e-6;

/// The forces (and with `SCREEN` the screened breakage check) of the
/// particles `start..start + f.len()`.
struct ForceChunk<'a, const D: usize, const SCREEN: bool> {
    model: &'a Model<D>,
    bonds: &'a BondState<D>,
    u: &'a [Vector<D>],
    eps: &'a [Tensor<D>],
    screen: Option<&'a Screen<'a>>,
    start: usize,
    f: &'a mut [Vector<D>],
}

impl<const D: usize, const SCREEN: bool> vector_units::Chunk for ForceChunk<'_, D, SCREEN>
where
    Dim<D>: Space<D>,
{
    type Output = Vec<BrokenBond>;
    #[inline(always)]
    fn run(self) -> Vec<BrokenBond> {
        let Self {
            model,
            bonds,
            u,
            eps,
            screen,
            start,
            f,
        } = self;
        let mut found = Vec::new();
        let mut l = 0;
        while l < f.len() {
            let i = start + l;
            if l + LANES <= f.len() && model.lanes_fit(bonds, i) {
                let (forces, stretch) = if model.has_tangential() {
                    model.full_force_lanes::<true, SCREEN>(u, eps, i)
                } else {
                    model.full_force_lanes::<false, SCREEN>(u, eps, i)
                };
                f[l..l + LANES].copy_from_slice(&forces);
                for (m, st) in stretch.iter().enumerate() {
                    model.screen_particle::<SCREEN>(bonds, u, eps, screen, i + m, st, &mut found);
                }
                l += LANES;
            } else {
                let (force, stretch) = model.particle_force_screened::<SCREEN>(bonds, u, eps, i);
                f[l] = force;
                model.screen_particle::<SCREEN>(bonds, u, eps, screen, i, &stretch, &mut found);
                l += 1;
            }
        }
        found
    }
}

/// What the fused breakage check of [`Model::force_pass`] reads besides the
/// force inputs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Screen<'a> {
    /// Frobenius norm of every particle's strain [-].
    pub norms: &'a [f64],
    /// The largest of `norms`.
    pub max_norm: f64,
    /// The criterion's screening bound (`None`: examine every particle).
    pub bound: Option<ScreenBound>,
    /// The criterion.
    pub criterion: &'a dyn FailureCriterion,
}

/// The extreme bond stretches of one particle per neighbour class, as
/// `o . du = |o| dl` [m] (the largest and the smallest, both starting at
/// 0), gathered by the force kernels for the fused breakage check.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Stretch {
    hi: [f64; 2],
    lo: [f64; 2],
}

impl Stretch {
    /// Takes in one bond's `o . du` [m].
    #[inline(always)]
    fn add(&mut self, class: usize, s: f64) {
        self.hi[class] = self.hi[class].max(s);
        self.lo[class] = self.lo[class].min(s);
    }
}

/// The lattice with its bond constants: everything the force kernel reads.
#[derive(Debug, Clone)]
pub struct Model<const D: usize> {
    /// Geometry and bonds.
    pub lattice: Lattice<D>,
    /// Calibrated constants.
    pub stiffness: BondStiffness,
    kn: Vec<f64>,
    /// `kn / |o|^2` of the first and of the second neighbours (`o` a
    /// bond's integer grid offset).
    normal_coef: [f64; 2],
    /// `ks / (2 l0 |o|)` of the first and of the second neighbours.
    tangential_coef: [f64; 2],
    /// Surface-correction factors ([`crate::surface`]); `None`: every
    /// bond at its calibrated stiffness.
    surface: Option<BondFactors<D>>,
}

impl<const D: usize> Model<D>
where
    Dim<D>: Space<D>,
{
    /// Couples a lattice with its calibrated stiffness. The stiffness must
    /// have been calibrated for the lattice's spacing.
    pub fn new(lattice: Lattice<D>, stiffness: BondStiffness) -> Self {
        let first = <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
        let nb = <Dim<D> as Space<D>>::STENCIL.len();
        let kn: Vec<f64> = (0..nb)
            .map(|k| {
                if k < first {
                    stiffness.kn1
                } else {
                    stiffness.kn2
                }
            })
            .collect();
        // |o|^2 = 1 for first neighbours, 2 for second; l0 = 2R |o|
        let l0 = [lattice.lengths()[0], lattice.lengths()[first]];
        let normal_coef = [stiffness.kn1, stiffness.kn2 / 2.0];
        let tangential_coef = [
            0.5 * stiffness.ks / l0[0],
            0.5 * stiffness.ks / (l0[1] * 2f64.sqrt()),
        ];
        Self {
            lattice,
            stiffness,
            kn,
            normal_coef,
            tangential_coef,
            surface: None,
        }
    }

    /// The model with the surface-correction factors `factors`
    /// ([`crate::surface`]), which must have been computed for this
    /// lattice and stiffness.
    ///
    /// # Errors
    /// [`SurfaceError::Mismatch`] when `factors` is for another number of
    /// particles.
    pub fn with_surface(mut self, factors: BondFactors<D>) -> Result<Self, SurfaceError> {
        if factors.len() != self.len() {
            return Err(SurfaceError::Mismatch {
                given: factors.len(),
                particles: self.len(),
            });
        }
        self.surface = Some(factors);
        Ok(self)
    }

    /// The surface-correction factors, if the model has them.
    pub fn surface(&self) -> Option<&BondFactors<D>> {
        self.surface.as_ref()
    }

    /// `(g_n, g_t)` of bond `k` of particle `i` [-]: its surface-correction
    /// factors, `(1, 1)` without a correction.
    #[inline(always)]
    pub fn bond_factors(&self, i: usize, k: usize) -> (f64, f64) {
        match &self.surface {
            None => (1.0, 1.0),
            Some(s) => s.of(i, k),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.lattice.len()
    }

    /// Always false (a lattice is never empty).
    pub fn is_empty(&self) -> bool {
        self.lattice.is_empty()
    }

    /// Whether the tangential bonds carry force (false for the classical
    /// lattice, which then skips the strain pass entirely).
    pub fn has_tangential(&self) -> bool {
        self.stiffness.ks != 0.0
    }

    /// Whether the forces read the non-local strain: tangential bonds or a
    /// dilatation term ([`crate::material::BondModel::NlbmDilatation`]).
    pub fn uses_strain(&self) -> bool {
        self.stiffness.ks != 0.0 || self.stiffness.kv != 0.0
    }

    /// Internal force density [N/m^3] on every particle for displacements
    /// `u` [m], into `f`; `eps` receives the particle strains (left
    /// untouched for a lattice whose forces do not read the strain, see
    /// [`Model::uses_strain`]).
    ///
    /// A gather: each particle sums its own bonds in stencil order, in
    /// parallel over particles, so results are bit-identical for any thread
    /// count. Runs on the vector units of the machine
    /// ([`crate::vector_units`]), with the same results as the baseline
    /// build.
    pub fn internal_forces(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &mut [Tensor<D>],
        f: &mut [Vector<D>],
    ) {
        if self.uses_strain() {
            compute_strain(&self.lattice, bonds, u, eps);
        }
        self.force_pass::<false>(bonds, u, eps, f, None);
    }

    /// The force pass of [`Model::internal_forces`] (the strains `eps` of
    /// `u` already computed), parallel over chunks of particles. With
    /// `SCREEN` it also runs the breakage check of
    /// [`crate::failure::overloaded`] on the way: each particle bounds the
    /// energies of its bonds from the quantities the force needs (stretch,
    /// and the strain norms `screen.norms` of itself and its partners), and
    /// only particles whose bound reaches `w0` have their bonds' energies
    /// computed exactly. Returns the bonds that break, in the order and with
    /// the values of `overloaded` (empty without `SCREEN`).
    pub(crate) fn force_pass<const SCREEN: bool>(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        f: &mut [Vector<D>],
        screen: Option<Screen<'_>>,
    ) -> Vec<BrokenBond> {
        let chunk = kernel_chunk(f.len());
        let found: Vec<Vec<BrokenBond>> = f
            .par_chunks_mut(chunk)
            .enumerate()
            .map(|(c, f)| {
                vector_units::run(ForceChunk::<D, SCREEN> {
                    model: self,
                    bonds,
                    u,
                    eps,
                    screen: screen.as_ref(),
                    start: c * chunk,
                    f,
                })
            })
            .collect();
        found.into_iter().flatten().collect()
    }

    /// Force density [N/m^3] on particle `i` (the strains `eps` of `u`
    /// computed); what [`Model::internal_forces`] writes for it.
    #[inline(always)]
    pub(crate) fn particle_force(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> Vector<D> {
        self.particle_force_screened::<false>(bonds, u, eps, i).0
    }

    /// The force on `i` and, with `SCREEN`, the extreme stretches of its
    /// bonds (zero without `SCREEN`).
    #[inline(always)]
    fn particle_force_screened<const SCREEN: bool>(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> (Vector<D>, Stretch) {
        // corrected particles and the dilatation term: the dense path; the
        // unrolled paths below are those of the uncorrected model
        let factors = self.surface.as_ref().and_then(|s| s.row(i));
        if factors.is_some() || self.stiffness.kv != 0.0 {
            return self.particle_force_dense::<SCREEN>(bonds, u, eps, i, factors);
        }
        let full = bonds.intact()[i] == Lattice::<D>::full_mask();
        match (self.has_tangential(), full) {
            (true, true) => self.full_force::<true, SCREEN>(u, eps, i),
            (false, true) => self.full_force::<false, SCREEN>(u, eps, i),
            (true, false) => self.particle_force_of::<true, SCREEN>(bonds, u, eps, i),
            (false, false) => self.particle_force_of::<false, SCREEN>(bonds, u, eps, i),
        }
    }

    /// With `SCREEN`, the fused breakage check of particle `i`: its bonds'
    /// energies computed exactly into `found` when its bound
    /// ([`Model::may_break`]) from the stretches `stretch` reaches `w0`.
    #[allow(clippy::too_many_arguments)] // the force inputs, passed through
    #[inline(always)]
    fn screen_particle<const SCREEN: bool>(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        screen: Option<&Screen<'_>>,
        i: usize,
        stretch: &Stretch,
        found: &mut Vec<BrokenBond>,
    ) {
        if let (true, Some(s)) = (SCREEN, screen) {
            if self.may_break(bonds, i, stretch, s) {
                self.examine(bonds, u, eps, s.criterion, i, found);
            }
        }
    }

    /// Whether a bond of particle `i` may exceed the critical energy, from
    /// an upper bound of the energy `w = kn dl^2 / 2 + ks |t|^2 / 2` of
    /// each bond the compression policy lets break:
    /// `kn dl^2 / 2 = (kn / |o|^2) (o . du)^2 / 2` from the extreme
    /// stretches of each class, and `|t| <= |eps_b| <= (|eps_i| +
    /// |eps_j|) / 2` (Frobenius norms), first with the largest norm of the
    /// body for `|eps_j|`, then, only if that bound reaches `w0`, with the
    /// largest among the partners of `i`. False only when no bond of `i`
    /// can break.
    #[inline(always)]
    fn may_break(&self, bonds: &BondState<D>, i: usize, st: &Stretch, screen: &Screen<'_>) -> bool {
        let Some(b) = screen.bound else {
            return true;
        };
        let [cn1, cn2] = self.normal_coef;
        let breaks = !b.tension_only;
        let reach = |c: usize| {
            if breaks {
                st.hi[c].max(-st.lo[c])
            } else {
                st.hi[c]
            }
        };
        let (s1, s2) = (reach(0), reach(1));
        let normal = (0.5 * cn1 * s1 * s1).max(0.5 * cn2 * s2 * s2);
        let own = screen.norms[i];
        let w0 = b.energy / (1.0 + SCREEN_MARGIN);
        let bound = |partner: f64| {
            let t = own + partner;
            normal + 0.125 * self.stiffness.ks * t * t
        };
        if bound(screen.max_norm) <= w0 {
            return false;
        }
        let mut partner = 0.0f64;
        for k in bonds.intact_bonds(i) {
            partner = partner.max(screen.norms[self.lattice.partner(i, k)]);
        }
        bound(partner) > w0
    }

    /// The force of a particle with every bond intact. Each bond `o` is
    /// summed with its opposite `-o` (partners `j_+`, `j_-`):
    ///
    /// ```text
    /// normal       kn / |o|^2 (o . du_+ + o . du_-) o
    /// tangential   ks / (2 l0 |o|) (w - (o . w) / |o|^2 o),  w = (eps_+ - eps_-) o
    /// ```
    ///
    /// (the own strain's part of `w` cancels between the two, see
    /// [`Model::particle_force_of`]); displacements enter as differences
    /// `du = u_j - u_i`, so a large rigid translation costs no precision.
    /// For a first neighbour the tangential component along `o` is exactly
    /// zero and is left out. Equal to the general form within round-off.
    #[inline(always)]
    fn full_force<const TANGENTIAL: bool, const SCREEN: bool>(
        &self,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> (Vector<D>, Stretch) {
        let lat = &self.lattice;
        let mut acc_n = [[0.0; D]; 2];
        let mut acc_t = [[0.0; D]; 2];
        let mut stretch = Stretch::default();
        let ui = u[i];
        let cell = lat.cell(i);
        for_each_stencil_bond!(D, k => {
            let kk = <Dim<D> as Space<D>>::OPPOSITE[k];
            if kk > k {
                let o = <Dim<D> as Space<D>>::STENCIL[k];
                let class = usize::from(k >= <Dim<D> as Space<D>>::FIRST_NEIGHBOURS);
                let jp = lat.partner_of_cell(cell, k);
                let jm = lat.partner_of_cell(cell, kk);
                let (up, um) = (u[jp], u[jm]);
                let mut a = 0.0;
                let mut b = 0.0;
                for q in 0..D {
                    add_signed(&mut a, o[q], up[q] - ui[q]);
                    add_signed(&mut b, o[q], um[q] - ui[q]);
                }
                let ab = a + b;
                for p in 0..D {
                    add_signed(&mut acc_n[class][p], o[p], ab);
                }
                if SCREEN {
                    // o . du of bond +o is a; of bond -o, (-o) . du_- = -b
                    stretch.add(class, a);
                    stretch.add(class, -b);
                }
                if TANGENTIAL {
                    let (ep, em) = (&eps[jp], &eps[jm]);
                    let mut w = [0.0; D];
                    for q in 0..D {
                        for p in 0..D {
                            if o[q] != 0 {
                                add_signed(&mut w[p], o[q], ep[p][q] - em[p][q]);
                            }
                        }
                    }
                    let mut ow = 0.0;
                    for p in 0..D {
                        add_signed(&mut ow, o[p], w[p]);
                    }
                    let second = class == 1;
                    let s = if second { 0.5 * ow } else { ow };
                    for p in 0..D {
                        if o[p] == 0 {
                            acc_t[class][p] += w[p];
                        } else if second {
                            let mut t = w[p];
                            add_signed(&mut t, o[p], -s);
                            acc_t[class][p] += t;
                        }
                    }
                }
            }
        });
        (self.combine::<TANGENTIAL>(&acc_n, &acc_t), stretch)
    }

    /// Whether the particles `i..i + LANES` take [`Model::full_force_lanes`]:
    /// an interior run ([`interior_run`]) without surface factors or a
    /// dilatation term.
    #[inline(always)]
    fn lanes_fit(&self, bonds: &BondState<D>, i: usize) -> bool {
        self.stiffness.kv == 0.0
            && interior_run(&self.lattice, bonds, i)
            && self
                .surface
                .as_ref()
                .is_none_or(|s| (i..i + LANES).all(|j| s.row(j).is_none()))
    }

    /// [`Model::full_force`] of the `LANES` particles `i..i + LANES`, which
    /// must fit ([`Model::lanes_fit`]): the same operations in the same
    /// order, each particle in a vector lane of its own (the vector units
    /// work across particles, not within one), so every force is the same
    /// bits as `full_force` gives it.
    #[inline(always)]
    fn full_force_lanes<const TANGENTIAL: bool, const SCREEN: bool>(
        &self,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> ([Vector<D>; LANES], [Stretch; LANES]) {
        let lat = &self.lattice;
        let mut acc_n = [[[0.0; LANES]; D]; 2];
        let mut acc_t = [[[0.0; LANES]; D]; 2];
        let mut hi = [[0.0f64; LANES]; 2];
        let mut lo = [[0.0f64; LANES]; 2];
        let ui = &u[i..i + LANES];
        let cell = lat.cell(i);
        for_each_stencil_bond!(D, k => {
            let kk = <Dim<D> as Space<D>>::OPPOSITE[k];
            if kk > k {
                let o = <Dim<D> as Space<D>>::STENCIL[k];
                let class = usize::from(k >= <Dim<D> as Space<D>>::FIRST_NEIGHBOURS);
                let jp = lat.partner_of_cell(cell, k);
                let jm = lat.partner_of_cell(cell, kk);
                let (up, um) = (&u[jp..jp + LANES], &u[jm..jm + LANES]);
                let mut a = [0.0; LANES];
                let mut b = [0.0; LANES];
                for q in 0..D {
                    for l in 0..LANES {
                        add_signed(&mut a[l], o[q], up[l][q] - ui[l][q]);
                        add_signed(&mut b[l], o[q], um[l][q] - ui[l][q]);
                    }
                }
                for p in 0..D {
                    for l in 0..LANES {
                        add_signed(&mut acc_n[class][p][l], o[p], a[l] + b[l]);
                    }
                }
                if SCREEN {
                    for l in 0..LANES {
                        hi[class][l] = hi[class][l].max(a[l]).max(-b[l]);
                        lo[class][l] = lo[class][l].min(a[l]).min(-b[l]);
                    }
                }
                if TANGENTIAL {
                    let (ep, em) = (&eps[jp..jp + LANES], &eps[jm..jm + LANES]);
                    let mut w = [[0.0; LANES]; D];
                    for q in 0..D {
                        for p in 0..D {
                            if o[q] != 0 {
                                for l in 0..LANES {
                                    add_signed(&mut w[p][l], o[q], ep[l][p][q] - em[l][p][q]);
                                }
                            }
                        }
                    }
                    let mut ow = [0.0; LANES];
                    for p in 0..D {
                        for l in 0..LANES {
                            add_signed(&mut ow[l], o[p], w[p][l]);
                        }
                    }
                    let second = class == 1;
                    for p in 0..D {
                        for l in 0..LANES {
                            if o[p] == 0 {
                                acc_t[class][p][l] += w[p][l];
                            } else if second {
                                let mut t = w[p][l];
                                add_signed(&mut t, o[p], -(0.5 * ow[l]));
                                acc_t[class][p][l] += t;
                            }
                        }
                    }
                }
            }
        });
        let [cn1, cn2] = self.normal_coef;
        let [ct1, ct2] = self.tangential_coef;
        let v = self.stiffness.cell_volume;
        let forces = std::array::from_fn(|l| {
            std::array::from_fn(|p| {
                let fnorm = cn1 * acc_n[0][p][l] + cn2 * acc_n[1][p][l];
                if TANGENTIAL {
                    (fnorm + (ct1 * acc_t[0][p][l] + ct2 * acc_t[1][p][l])) * v
                } else {
                    fnorm * v
                }
            })
        });
        let stretch = std::array::from_fn(|l| Stretch {
            hi: [hi[0][l], hi[1][l]],
            lo: [lo[0][l], lo[1][l]],
        });
        (forces, stretch)
    }

    /// `V (sum_class cn acc_n + ct acc_t)`: the class coefficients times the
    /// class sums.
    #[inline(always)]
    fn combine<const TANGENTIAL: bool>(
        &self,
        acc_n: &[[f64; D]; 2],
        acc_t: &[[f64; D]; 2],
    ) -> Vector<D> {
        let [cn1, cn2] = self.normal_coef;
        let [ct1, ct2] = self.tangential_coef;
        let v = self.stiffness.cell_volume;
        std::array::from_fn(|p| {
            let fnorm = cn1 * acc_n[0][p] + cn2 * acc_n[1][p];
            if TANGENTIAL {
                (fnorm + (ct1 * acc_t[0][p] + ct2 * acc_t[1][p])) * v
            } else {
                fnorm * v
            }
        })
    }

    /// The force of [`Model::particle_force`] for any bond mask, with the
    /// bond directions written as integer grid offsets `o` (`n = o / |o|`,
    /// `|o|^2` = 1 or 2):
    ///
    /// ```text
    /// kn dl n        = kn / |o|^2 (o . du) o
    /// ks t / l0      = ks / (2 l0 |o|) (w - (o . w) / |o|^2 o),   w = (eps_i + eps_j) o
    /// ```
    ///
    /// With the stencil unrolled, `o` is a compile-time constant: its zero
    /// components drop out and its `+-1` components are additions, which
    /// is most of the work of the dense form; the coefficients, common to
    /// all bonds of one neighbour class, multiply the class sums once.
    /// Equal to the dense form within round-off. (The own strain's part of
    /// the tangential force, `sum_k ks/(2 l0 |o|) P_k eps_i o_k`, vanishes
    /// when the intact bonds come in opposite pairs, which
    /// [`Model::full_force`] uses.)
    #[inline(always)]
    fn particle_force_of<const TANGENTIAL: bool, const SCREEN: bool>(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> (Vector<D>, Stretch) {
        let lat = &self.lattice;
        // per neighbour class (first, second): the coefficients are common
        // to a class, so they multiply the class sums once at the end
        let mut acc_n = [[0.0; D]; 2]; // sum (o . du) o
        let mut acc_t = [[0.0; D]; 2]; // sum w - (o . w) / |o|^2 o
        let mut stretch = Stretch::default();
        let mask = bonds.intact()[i];
        let ui = u[i];
        let ei = eps[i];
        let cell = lat.cell(i);
        for_each_stencil_bond!(D, k => {
            if mask >> k & 1 == 1 {
                let o = <Dim<D> as Space<D>>::STENCIL[k];
                let second = k >= <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
                let class = usize::from(second);
                let j = lat.partner_of_cell(cell, k);
                let uj = u[j];
                let mut odu = 0.0;
                for q in 0..D {
                    add_signed(&mut odu, o[q], uj[q] - ui[q]);
                }
                for p in 0..D {
                    add_signed(&mut acc_n[class][p], o[p], odu);
                }
                if SCREEN {
                    stretch.add(class, odu);
                }
                if TANGENTIAL {
                    let ej = &eps[j];
                    let mut w = [0.0; D];
                    for q in 0..D {
                        for p in 0..D {
                            add_signed(&mut w[p], o[q], ei[p][q] + ej[p][q]);
                        }
                    }
                    let mut ow = 0.0;
                    for p in 0..D {
                        add_signed(&mut ow, o[p], w[p]);
                    }
                    // / |o|^2: 1 for first neighbours, 2 for second
                    let s = if second { 0.5 * ow } else { ow };
                    for p in 0..D {
                        let mut t = w[p];
                        add_signed(&mut t, o[p], -s);
                        acc_t[class][p] += t;
                    }
                }
            }
        });
        (self.combine::<TANGENTIAL>(&acc_n, &acc_t), stretch)
    }

    /// The force of particle `i`, written densely, for the particles the
    /// unrolled kernel does not serve: those whose bonds carry
    /// surface-correction factors `(g_n, g_t)` per stencil bond
    /// ([`crate::surface`]; `None`: all 1), and every particle of a model
    /// with a dilatation term. Per intact bond `k` (partner `j`):
    ///
    /// ```text
    /// V (g_n kn dl n + g_t ks t / l0) + kv l0 (tr(eps_i) B_i^+ + tr(eps_j) B_j^+) n
    /// ```
    ///
    /// the last term the exact gradient of the particles' dilatation energy
    /// `sum_i V kv (tr eps_i)^2 / 2` (as [`crate::variational`] derives its
    /// tangential force: `B^+` the strain basis of [`crate::strain`]).
    ///
    /// With `SCREEN` it also gathers the extreme stretches `o . du` of the
    /// bonds for the fused breakage check, which bounds the criterion
    /// energy ([`Model::bond_failure_energy`]: without the factors, so the
    /// bound of [`Model::may_break`] holds as it is).
    #[inline(never)]
    fn particle_force_dense<const SCREEN: bool>(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
        factors: Option<(&[f64], &[f64])>,
    ) -> (Vector<D>, Stretch) {
        let lat = &self.lattice;
        let ks = self.stiffness.ks;
        let kv = self.stiffness.kv;
        let trace = |e: &Tensor<D>| (0..D).map(|d| e[d][d]).sum::<f64>();
        let mi: Tensor<D> = if kv != 0.0 {
            let t = trace(&eps[i]);
            bonds.basis(i).map(|row| row.map(|x| t * x))
        } else {
            [[0.0; D]; D]
        };
        let mut acc = [0.0; D];
        let mut dil = [0.0; D];
        let mut stretch = Stretch::default();
        for k in bonds.intact_bonds(i) {
            let j = lat.partner(i, k);
            let n = &lat.normals()[k];
            let (gn, gt) = factors.map_or((1.0, 1.0), |(gn, gt)| (gn[k], gt[k]));
            let du: Vector<D> = std::array::from_fn(|p| u[j][p] - u[i][p]);
            let fnorm = gn * self.kn[k] * dot(n, &du);
            for p in 0..D {
                acc[p] += fnorm * n[p];
            }
            if SCREEN {
                let o = <Dim<D> as Space<D>>::STENCIL[k];
                let mut odu = 0.0;
                for q in 0..D {
                    add_signed(&mut odu, o[q], du[q]);
                }
                let class = usize::from(k >= <Dim<D> as Space<D>>::FIRST_NEIGHBOURS);
                stretch.add(class, odu);
            }
            if ks != 0.0 {
                let t = tangential_part(&eps[i], &eps[j], n);
                let c = gt * ks / lat.lengths()[k];
                for p in 0..D {
                    acc[p] += c * t[p];
                }
            }
            if kv != 0.0 {
                let tj = trace(&eps[j]);
                let bj = bonds.basis(j);
                let l0 = lat.lengths()[k];
                for p in 0..D {
                    let m: f64 = (0..D).map(|q| (mi[p][q] + tj * bj[p][q]) * n[q]).sum();
                    dil[p] += l0 * m;
                }
            }
        }
        let f = std::array::from_fn(|p| acc[p] * self.stiffness.cell_volume + kv * dil[p]);
        (f, stretch)
    }

    /// Energy `w` [J/m^6] of bond `k` of particle `i` (stretch plus rotation,
    /// each times its surface-correction factor)
    /// for displacements `u` [m] and particle strains `eps`.
    pub fn bond_energy(&self, u: &[Vector<D>], eps: &[Tensor<D>], i: usize, k: usize) -> f64 {
        let j = self.lattice.partner(i, k);
        let n = &self.lattice.normals()[k];
        let du: Vector<D> = std::array::from_fn(|p| u[j][p] - u[i][p]);
        let dl = dot(n, &du);
        let t = tangential_part(&eps[i], &eps[j], n);
        let (gn, gt) = self.bond_factors(i, k);
        0.5 * gn * self.kn[k] * dl * dl + 0.5 * gt * self.stiffness.ks * dot(&t, &t)
    }

    /// The energy [J/m^6] the failure criterion compares with `w0` for
    /// bond `k` of particle `i`: `kn dl^2 / 2 + ks |t|^2 / 2` without the
    /// surface-correction factors. A corrected bond stands for `g` bonds'
    /// worth of material (the half cells at the ends of its line), and that
    /// material breaks at the same strain as any other: with the factors in
    /// the criterion, every corrected surface would be weaker than the bulk
    /// (it would break at `1/sqrt(g)` of the strain). What the bond stores,
    /// and takes with it when it breaks, is [`Model::bond_energy`]. Equal
    /// to it without a correction.
    pub fn bond_failure_energy(
        &self,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
        k: usize,
    ) -> f64 {
        let j = self.lattice.partner(i, k);
        let n = &self.lattice.normals()[k];
        let du: Vector<D> = std::array::from_fn(|p| u[j][p] - u[i][p]);
        let dl = dot(n, &du);
        let t = tangential_part(&eps[i], &eps[j], n);
        0.5 * self.kn[k] * dl * dl + 0.5 * self.stiffness.ks * dot(&t, &t)
    }

    /// Stretch `dl = n . (u_j - u_i)` [m] of bond `k` of particle `i` for
    /// displacements `u` [m]; negative in compression. The same from both
    /// ends of the bond.
    pub fn bond_stretch(&self, u: &[Vector<D>], i: usize, k: usize) -> f64 {
        let j = self.lattice.partner(i, k);
        let n = &self.lattice.normals()[k];
        let du: Vector<D> = std::array::from_fn(|p| u[j][p] - u[i][p]);
        dot(n, &du)
    }

    /// Visits every intact bond of particle `i` that is not unbreakable,
    /// from its lower end (`i` below its partner), in stencil order, with
    /// its load for displacements `u` [m] and particle strains `eps`, and
    /// its partner; with a `criterion`, only the bonds it allows. The one
    /// walk behind every breakage check and critical-load scan.
    #[inline]
    pub(crate) fn for_each_bond_load(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        criterion: Option<&dyn FailureCriterion>,
        i: usize,
        mut visit: impl FnMut(BondLoad, usize),
    ) {
        let lat = &self.lattice;
        for k in bonds.breakable_bonds(i) {
            let j = lat.partner(i, k);
            if j < i || criterion.is_some_and(|c| !c.allows(i, k)) {
                continue;
            }
            let load = BondLoad {
                particle: i,
                bond: k,
                length: lat.lengths()[k],
                energy: self.bond_failure_energy(u, eps, i, k),
                stretch: self.bond_stretch(u, i, k),
            };
            visit(load, j);
        }
    }

    /// Appends to `found` every bond of particle `i` (from its lower end,
    /// in stencil order) that `criterion` breaks, with the energy it
    /// stored: the per-particle step of [`crate::failure::overloaded`] and
    /// of the fused check.
    #[inline]
    pub(crate) fn examine(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        criterion: &dyn FailureCriterion,
        i: usize,
        found: &mut Vec<BrokenBond>,
    ) {
        self.for_each_bond_load(bonds, u, eps, Some(criterion), i, |load, j| {
            if criterion.breaks(&load) {
                found.push(BrokenBond {
                    particle: i,
                    bond: load.bond,
                    partner: j,
                    // what it stored: with a correction, its factors count
                    energy: if self.surface().is_some() {
                        self.bond_energy(u, eps, i, load.bond)
                    } else {
                        load.energy
                    },
                    stretch: load.stretch,
                });
            }
        });
    }

    /// Stored elastic energy [J] of the body: `sum_i W_i V` over every
    /// particle (`W_i` from [`Model::energy_density`]), which counts each
    /// intact bond once with energy `w V^2`. Summed per block of particles in
    /// a fixed order, so the value does not depend on the thread count.
    pub fn stored_energy(&self, bonds: &BondState<D>, u: &[Vector<D>], eps: &[Tensor<D>]) -> f64 {
        let n = self.len();
        let blocks: Vec<f64> = (0..n.div_ceil(REDUCTION_BLOCK))
            .into_par_iter()
            .map(|b| {
                let end = ((b + 1) * REDUCTION_BLOCK).min(n);
                let mut s = 0.0;
                for i in b * REDUCTION_BLOCK..end {
                    s += self.energy_density(bonds, u, eps, i);
                }
                s
            })
            .collect();
        blocks.into_iter().sum::<f64>() * self.stiffness.cell_volume
    }

    /// Strain energy density [J/m^3] of particle `i`:
    /// `W = 1/2 sum_k w_k V` over its intact bonds (each bond is shared by
    /// two particles, hence the 1/2), plus `kv (tr eps_i)^2 / 2` with a
    /// dilatation term.
    pub fn energy_density(
        &self,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> f64 {
        let mut w = 0.0;
        for k in bonds.intact_bonds(i) {
            w += self.bond_energy(u, eps, i, k);
        }
        let dilatation = if self.stiffness.kv != 0.0 {
            let t: f64 = (0..D).map(|d| eps[i][d][d]).sum();
            0.5 * self.stiffness.kv * t * t
        } else {
            0.0
        };
        0.5 * w * self.stiffness.cell_volume + dilatation
    }
}

/// `t = eps_b n - (n . eps_b n) n` with `eps_b = (eps_i + eps_j) / 2` (also
/// the tangential strain of [`crate::variational`]).
#[inline(always)]
pub(crate) fn tangential_part<const D: usize>(
    ei: &Tensor<D>,
    ej: &Tensor<D>,
    n: &Vector<D>,
) -> Vector<D> {
    let mut eb = [[0.0; D]; D];
    for p in 0..D {
        for q in 0..D {
            eb[p][q] = 0.5 * (ei[p][q] + ej[p][q]);
        }
    }
    let en = mat_vec(&eb, n);
    let nen = dot(n, &en);
    std::array::from_fn(|p| en[p] - nen * n[p])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{LatticeSpec, Shape};
    use crate::material::{calibrate, BondModel, Elastic, Section};
    use crate::strain::particle_strain;

    /// The paper's force written densely with the unit normals and lengths
    /// of the lattice (Eqs. 13, 18 and the least-squares strain), against
    /// which the unrolled integer-offset kernel is checked.
    fn dense_force<const D: usize>(
        m: &Model<D>,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &[Tensor<D>],
        i: usize,
    ) -> Vector<D>
    where
        Dim<D>: Space<D>,
    {
        let lat = &m.lattice;
        let mut acc = [0.0; D];
        for k in 0..<Dim<D> as Space<D>>::STENCIL.len() {
            if !bonds.is_intact(i, k) {
                continue;
            }
            let j = lat.partner(i, k);
            let n = &lat.normals()[k];
            let du: Vector<D> = std::array::from_fn(|p| u[j][p] - u[i][p]);
            let fnorm = m.kn[k] * dot(n, &du);
            let t = tangential_part(&eps[i], &eps[j], n);
            for p in 0..D {
                acc[p] += fnorm * n[p] + m.stiffness.ks / lat.lengths()[k] * t[p];
            }
        }
        std::array::from_fn(|p| acc[p] * m.stiffness.cell_volume)
    }

    fn dense_strain<const D: usize>(
        lat: &Lattice<D>,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        i: usize,
    ) -> Tensor<D>
    where
        Dim<D>: Space<D>,
    {
        let mut a = [[0.0; D]; D];
        for k in 0..<Dim<D> as Space<D>>::STENCIL.len() {
            if bonds.is_intact(i, k) {
                let j = lat.partner(i, k);
                let xi: Vector<D> = std::array::from_fn(|q| lat.normals()[k][q] * lat.lengths()[k]);
                for p in 0..D {
                    for q in 0..D {
                        a[p][q] += (u[j][p] - u[i][p]) * xi[q];
                    }
                }
            }
        }
        crate::space::sym(&crate::space::mat_mul(&a, bonds.basis(i)))
    }

    /// A steel block of spacing 1 cm (plane stress in 2D) less `hole`.
    fn block<const D: usize>(
        counts: [usize; D],
        hole: Shape<D>,
        nu: f64,
        bonds: BondModel,
    ) -> Model<D>
    where
        Dim<D>: Space<D>,
    {
        let spacing = 0.01;
        let lat = Lattice::new(&LatticeSpec::boxed(spacing, counts).remove(hole)).unwrap();
        let section = if D == 3 {
            Section::Solid
        } else {
            Section::PlaneStress { thickness: spacing }
        };
        let elastic = Elastic {
            youngs_modulus: 200e9,
            poisson_ratio: nu,
            density: 7850.0,
        };
        let k = calibrate::<D>(&elastic, section, spacing, bonds).unwrap();
        Model::new(lat, k)
    }

    fn check<const D: usize>(counts: [usize; D], hole: Shape<D>)
    where
        Dim<D>: Space<D>,
    {
        let m = block(counts, hole, 0.3, BondModel::Nlbm);
        let mut bonds = BondState::new(&m.lattice);
        // break every 7th bond so that partial masks (full-rank ones) occur
        for i in (0..m.len()).step_by(7) {
            bonds.break_bond(&m.lattice, i, i % <Dim<D> as Space<D>>::STENCIL.len());
        }
        // a translation of 1 mm plus a rough field of 1 um
        let u: Vec<Vector<D>> = (0..m.len())
            .map(|i| std::array::from_fn(|p| 1e-3 + 1e-6 * ((i * (p + 3)) as f64 * 0.37).sin()))
            .collect();
        let mut eps = vec![[[0.0; D]; D]; m.len()];
        let mut f = vec![[0.0; D]; m.len()];
        m.internal_forces(&bonds, &u, &mut eps, &mut f);
        let full = Lattice::<D>::full_mask();
        let scale = m.stiffness.kn1 * 1e-6 * m.stiffness.cell_volume;
        for i in 0..m.len() {
            // the projector of rank-deficient masks is applied identically
            // by both forms; compare the strain where the bonds span space
            if bonds.intact()[i] == full || bonds.intact()[i].count_ones() as usize > D + 2 {
                let e = dense_strain(&m.lattice, &bonds, &u, i);
                let e_new = particle_strain(&m.lattice, &bonds, &u, i);
                for p in 0..D {
                    for q in 0..D {
                        // strains ~1e-4; round-off of sums of ~18 terms
                        // of displacement differences ~1e-6 m over 1e-2 m
                        assert!((e[p][q] - e_new[p][q]).abs() < 1e-15, "{D}D strain {i}");
                    }
                }
            }
            let want = dense_force(&m, &bonds, &u, &eps, i);
            for p in 0..D {
                // round-off: ~1e-16 relative to the bond force scale, times
                // ~36 terms; 1e-12 leaves room and still catches a wrong
                // sign or a missing bond (relative error ~1)
                assert!(
                    (f[i][p] - want[p]).abs() <= 1e-12 * scale,
                    "{D}D particle {i} comp {p}: {} vs dense {}",
                    f[i][p],
                    want[p]
                );
            }
        }
    }

    /// The strain and force passes, which take interior particles four at
    /// a time (`full_strain_lanes`, `full_force_lanes`), against the
    /// one-particle paths for every particle (the fused breakage check on the same path is compared
    /// with the separate check in `tests/kernels.rs`).
    fn lanes_match_one_particle<const D: usize>(
        counts: [usize; D],
        hole: Shape<D>,
        model: BondModel,
    ) where
        Dim<D>: Space<D>,
    {
        let m = block(counts, hole, 0.2, model);
        let mut bonds = BondState::new(&m.lattice);
        // a few broken bonds: rows of interior particles end early
        for i in (0..m.len()).step_by(23) {
            bonds.break_bond(&m.lattice, i, i % <Dim<D> as Space<D>>::STENCIL.len());
        }
        let groups = (0..m.len() - LANES)
            .filter(|&i| m.lanes_fit(&bonds, i))
            .count();
        assert!(groups > 10, "{D}D: {groups} groups of interior particles");
        let u: Vec<Vector<D>> = (0..m.len())
            .map(|i| std::array::from_fn(|p| 1e-3 + 1e-5 * ((i * (p + 3)) as f64 * 0.37).sin()))
            .collect();
        let mut eps = vec![[[0.0; D]; D]; m.len()];
        let mut f = vec![[0.0; D]; m.len()];
        m.internal_forces(&bonds, &u, &mut eps, &mut f);
        for i in 0..m.len() {
            // the classical lattice leaves the strains untouched
            let e_one = if m.uses_strain() {
                particle_strain(&m.lattice, &bonds, &u, i)
            } else {
                [[0.0; D]; D]
            };
            for p in 0..D {
                for q in 0..D {
                    assert_eq!(
                        eps[i][p][q].to_bits(),
                        e_one[p][q].to_bits(),
                        "{D}D strain {i}"
                    );
                }
            }
            let one = m.particle_force(&bonds, &u, &eps, i);
            // the same operations in the same order: round-off bound 0
            for p in 0..D {
                assert_eq!(f[i][p].to_bits(), one[p].to_bits(), "{D}D particle {i}");
            }
        }
    }

    #[test]
    fn the_lanes_give_the_one_particle_strains_and_forces_bit_for_bit() {
        for model in [BondModel::Nlbm, BondModel::Classical] {
            lanes_match_one_particle::<2>(
                [40, 12],
                Shape::Ball {
                    center: [0.2, 0.06],
                    radius: 0.03,
                },
                model,
            );
            lanes_match_one_particle::<3>(
                [16, 8, 7],
                Shape::Ball {
                    center: [0.08, 0.04, 0.035],
                    radius: 0.02,
                },
                model,
            );
        }
    }

    #[test]
    fn unrolled_kernel_matches_the_dense_form_to_round_off() {
        check::<2>(
            [12, 9],
            Shape::Ball {
                center: [0.06, 0.045],
                radius: 0.02,
            },
        );
        check::<3>(
            [7, 6, 5],
            Shape::Ball {
                center: [0.035, 0.03, 0.025],
                radius: 0.015,
            },
        );
    }
}
