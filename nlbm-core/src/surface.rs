//! Free-surface correction: per-bond stiffness factors that undo the
//! softening of a coarse lattice at its free surfaces.
//!
//! # Why a surface is soft
//!
//! A particle sits at the centre of its cell, so a line of `N` particles
//! along a bond direction holds `N` cells but only `N - 1` bonds. Inside the
//! body the bonds of one direction tile every lattice plane they cross; at a
//! free surface the outermost half cell of every line has no bond, and the
//! surface layer carries less force than the material it stands for. Under a
//! homogeneous strain the flat faces are still in equilibrium (the missing
//! bonds' forces are exactly the face's traction), but the force that
//! crosses a lattice plane near a lateral face is short by half a bond per
//! line: a bar reads `E` and `nu` off at first order in the spacing.
//!
//! # The factors
//!
//! Bond `k` of particle `i` carries a factor `g_n` on its normal energy and
//! force and `g_t` on its tangential ones:
//!
//! ```text
//! w = g_n kn dl^2 / 2 + g_t ks |t|^2 / 2                  [J/m^6]
//! f = g_n kn dl n + g_t ks t / l0                          [N/m^6]
//! ```
//!
//! the same at both ends of the bond (so pair forces stay opposite and the
//! energy of a bond is the same seen from either end); a dilatation term
//! ([`crate::material::BondModel::NlbmDilatation`]) belongs to particles, not
//! bonds, and takes none. [`BondFactors`] holds them for the particles that
//! have any factor other than 1; every other particle takes the uncorrected
//! kernel. Attach them with [`crate::force::Model::with_surface`].
//!
//! The factors are computed once, from the intact bonds given
//! ([`BondFactors::compute`]). Pass the lattice's own bonds
//! ([`Lattice::bonds`]): its outer faces and removed shapes are corrected,
//! and pre-cracks are treated like the cracks that grow during a run, with
//! uncorrected faces. (A bond state with its pre-cracks can be passed, which
//! corrects their faces too; on the SEN plate that stiffened the notch tip:
//! at the paper's rate the crack path strayed 2.0 spacings from the notch
//! line, against 0.5 uncorrected and 1.5 with the lattice's factors, 24x72.)
//! The factors are never recomputed: a bond that breaks takes its factor
//! with it and its neighbours keep theirs, so a growing crack has
//! uncorrected (slightly soft) faces, as the whole lattice had without the
//! correction; recomputing would change the stiffness of intact bonds in
//! the middle of a run and spoil the energy bookkeeping of
//! [`crate::failure`]. A corrected bond breaks at the same strain as any
//! other: the criterion reads its energy without the factors
//! ([`crate::force::Model::bond_failure_energy`]), the factors count in what
//! it stores and dissipates.
//!
//! # Methods ([`Method`])
//!
//! - [`Method::LineEnd`]: every bond whose line (the bonds of its direction
//!   through its two particles) ends at one of its particles takes half a
//!   bond more for that end: `g = 1 + [j lacks bond k]/2 + [i lacks bond
//!   -k]/2`, normal and tangential alike. A line of `N` particles then holds
//!   `N` bonds' worth of stiffness, as its `N` cells do. Local, from the
//!   bond masks alone.
//! - [`Method::Volume`]: the peridynamic volume correction: `g = 2 / (m_i +
//!   m_j)` with `m_i` the fraction of the bulk's normal stiffness
//!   `sum kn l0^2` that particle `i` still has.
//! - [`Method::EnergyProbe`]: the peridynamic energy method (Le and Bobaru
//!   2018): per particle and axis `d`, the ratio of the bulk's energy
//!   density to the particle's under the uniaxial strain `e_d e_d`; a bond
//!   takes the ellipsoidal interpolation of the two ends' mean ratios along
//!   its direction.
//! - [`Method::EnergyFit`]: least-squares factors for which every particle
//!   stores the bulk's energy density under **every** homogeneous strain
//!   (the quadratic form of its bonds fitted to the bulk's, all components).
//! - [`Method::ForceFit`]: least-squares factors for which every homogeneous
//!   strain is an equilibrium under the tractions `sigma N` on the exposed
//!   cell faces (applied, as [`crate::bc`] applies tractions, as
//!   `sigma N / (2R)` on the particle behind the face): the force patch test.
//!
//! The fits change the factors of bonds within [`FitParams::depth`] bonds
//! of a particle that lacks a bond, minimise the squared misfit of their
//! particles plus `regularisation` times the squared change of the factors
//! (each column scaled to unit norm), and are solved by conjugate
//! gradients on the normal equations, sequentially in a fixed order (the
//! factors do not depend on the thread count).
//!
//! # Which method: measured
//!
//! [`Method::LineEnd`] is the one to use: it meets every target of the
//! table below, has no parameter, is local and costs nothing to compute. The
//! others are kept to reproduce the comparison. Measured with the paper's
//! form (`cargo run --release -p nlbm-core --example surface_probe`, `nlbm-verify`
//! example `surface_blocks`):
//!
//! | | none | volume | energy-probe | line-end | force-fit | energy-fit |
//! |---|---|---|---|---|---|---|
//! | 3D bar 40x20x20, nu 0.2: E/E0, nu | 0.9658, 0.2031 | 1.0269, 0.2085 | 1.0063, 0.2052 | 0.9973, 0.2005 | 1.0038, 0.2000 | fails |
//! | 3D bar 40x20x20, nu 0.3: E/E0, nu | 0.9607, 0.3069 | 1.0196, 0.3131 | 1.0013, 0.3087 | 0.9947, 0.3008 | 1.0140, 0.3016 | fails |
//! | classical 40x20x20: nu (1/4) | 0.2549 | 0.2607 | 0.2568 | 0.2507 | 0.2550 | fails |
//! | body energy, random strains, 40x20x20: rms error | 7.3 % | | 1.2 % | 0.26 % | 4.2 % | |
//! | hole, 40 cells: error against FEM | 6.75 % | | 3.29 % | 1.85 % | 1.19 % | |
//! | Poisson block 50 cells, nu 0..0.3: worst nu error | 0.0056 | | 0.0071 | 0.0007 | 0.0013 | |
//!
//! The energy fit is ill-posed where a face is normal to a strain
//! component: a particle of the face must store the bulk's energy with
//! half its bonds along that normal, which doubles them, which over-stiffens
//! the next particle, and so on; the fitted factors (-24 .. 30 at the
//! default regularisation) make an indefinite lattice. The force fit
//! depends on its regularisation (nu = 0.2, 20x10x10: E/E0 1.008, 0.988,
//! 0.936 at 1e-4, 1e-2, 1). Line-end's whole-body energy error is second
//! order (1.04 % at 20x10x10, 0.26 % at 40x20x20): along every direction
//! each particle then owns exactly one bond's worth, except particles that
//! are alone on their line in some direction (corners and edges of the
//! diagonal directions). What it leaves is a force dipole between the two
//! outermost layers of a face (the patch test fails there by up to 1.9
//! `|sigma| / 2R`), which moves the surface layers but not the bulk.
//!
//! Cost: the corrected particles take a dense path of the force kernel;
//! at 50x25x25 line-end corrects 10,964 of 31,250 particles and a force
//! evaluation takes 5.3 ms against 3.6 ms (one thread, process CPU time,
//! loaded machine), at 100x50x50 46,864 of 250,000 and 39.6 ms against 28.5
//! ms.
//!
//! # Homogeneous strain only
//!
//! Only homogeneous strain enters the factors. A particle whose intact bonds
//! do not span space reads a projected strain ([`crate::strain`]), which the
//! fits do not model; such particles (lattice lines, isolated corners) keep
//! the factors the fit gives their bonds.

use crate::lattice::Lattice;
use crate::material::BondStiffness;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::strain::MaskBits;
use thiserror::Error;

/// Marks a particle with no factors (every factor 1).
const NONE: u32 = u32::MAX;

/// How the factors are computed (module docs). Scene files select
/// [`Method::LineEnd`] only (`[lattice] surface = "line-end"`); the other
/// methods are kept for the studies that compare them (the `surface_probe`
/// example of nlbm-core, the `surface_blocks` example and test of
/// nlbm-verify, `tests/surface.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Half a bond more at every line end.
    LineEnd,
    /// Peridynamic volume correction `2 / (m_i + m_j)`.
    Volume,
    /// Peridynamic energy method from uniaxial probe strains.
    EnergyProbe,
    /// Least-squares fit of every particle's energy density to the bulk's
    /// under every homogeneous strain.
    EnergyFit(FitParams),
    /// Least-squares fit of the force patch test.
    ForceFit(FitParams),
}

impl Method {
    /// A short name for reports: `line-end`, `volume`, `energy-probe`,
    /// `energy-fit`, `force-fit`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::LineEnd => "line-end",
            Method::Volume => "volume",
            Method::EnergyProbe => "energy-probe",
            Method::EnergyFit(_) => "energy-fit",
            Method::ForceFit(_) => "force-fit",
        }
    }
}

/// Settings of the least-squares fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// Bonds are fitted when one of their particles lies within this many
    /// bonds of a particle that lacks a bond (0: only the bonds of such
    /// particles).
    pub depth: usize,
    /// Weight of the squared change of the (column-scaled) factors [-].
    pub regularisation: f64,
    /// Relative residual of the normal equations at which CG stops [-].
    pub tolerance: f64,
    /// CG iteration limit.
    pub max_iterations: usize,
}

impl Default for FitParams {
    fn default() -> Self {
        Self {
            depth: 1,
            regularisation: 1e-4,
            tolerance: 1e-10,
            max_iterations: 5000,
        }
    }
}

/// Why factors cannot be computed or attached.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SurfaceError {
    /// The bond masks given do not belong to the lattice.
    #[error(
        "{given} bond masks for a lattice of {particles} particles: pass the intact masks of \
         this lattice (BondState::intact or Lattice::bonds)"
    )]
    Mismatch {
        /// Masks given.
        given: usize,
        /// Particles of the lattice.
        particles: usize,
    },
    /// A fit parameter out of range.
    #[error(transparent)]
    Invalid(#[from] crate::invalid::InvalidParameter),
    /// The least-squares fit did not converge.
    #[error(
        "the surface fit did not converge: relative residual {residual:e} after {iterations} \
         iterations; raise max_iterations or the regularisation"
    )]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Relative residual of the normal equations reached.
        residual: f64,
    },
}

/// Per-bond stiffness factors of a lattice (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BondFactors<const D: usize> {
    method: Method,
    /// Row of each particle in `normal` / `tangential`, or [`NONE`].
    slot: Vec<u32>,
    /// `g_n` of bond `k` of the particle of row `r` at `r * nb + k`.
    normal: Vec<f64>,
    /// `g_t`, laid out as `normal`.
    tangential: Vec<f64>,
}

impl<const D: usize> BondFactors<D>
where
    Dim<D>: Space<D>,
{
    /// The factors of `method` for `lattice` with intact bonds `intact`
    /// (one mask per particle: [`Lattice::bonds`], or
    /// [`crate::strain::BondState::intact`] with pre-cracks) and the
    /// calibrated `stiffness`.
    ///
    /// # Errors
    /// [`SurfaceError::Mismatch`] when `intact` does not have one mask per
    /// particle; [`SurfaceError::Invalid`] for fit parameters out of range;
    /// [`SurfaceError::NoConvergence`] when a fit does not converge.
    pub fn compute(
        lattice: &Lattice<D>,
        intact: &[u32],
        stiffness: &BondStiffness,
        method: Method,
    ) -> Result<Self, SurfaceError> {
        if intact.len() != lattice.len() {
            return Err(SurfaceError::Mismatch {
                given: intact.len(),
                particles: lattice.len(),
            });
        }
        let forms = BondForms::<D>::new(lattice, stiffness);
        let bonds: Vec<(usize, usize, f64, f64)> = match method {
            Method::LineEnd => line_end(lattice, intact),
            Method::Volume => volume(lattice, intact, &forms),
            Method::EnergyProbe => energy_probe(lattice, intact, &forms),
            Method::EnergyFit(p) => fit(lattice, intact, &forms, Target::Energy, &p)?,
            Method::ForceFit(p) => fit(lattice, intact, &forms, Target::Force, &p)?,
        };
        Ok(Self::from_bonds(lattice, method, &bonds))
    }

    /// Builds the table from `(particle, bond, g_n, g_t)`, each physical bond
    /// listed once (from either end); factors of exactly 1 are not stored.
    fn from_bonds(
        lattice: &Lattice<D>,
        method: Method,
        bonds: &[(usize, usize, f64, f64)],
    ) -> Self {
        let nb = <Dim<D> as Space<D>>::STENCIL.len();
        let mut slot = vec![NONE; lattice.len()];
        let mut normal = Vec::new();
        let mut tangential = Vec::new();
        let mut row = |p: usize, normal: &mut Vec<f64>, tangential: &mut Vec<f64>| -> usize {
            if slot[p] == NONE {
                slot[p] = (normal.len() / nb) as u32;
                normal.extend(std::iter::repeat_n(1.0, nb));
                tangential.extend(std::iter::repeat_n(1.0, nb));
            }
            slot[p] as usize
        };
        for &(i, k, gn, gt) in bonds {
            if gn == 1.0 && gt == 1.0 {
                continue;
            }
            let j = lattice.partner(i, k);
            let ri = row(i, &mut normal, &mut tangential);
            normal[ri * nb + k] = gn;
            tangential[ri * nb + k] = gt;
            let rj = row(j, &mut normal, &mut tangential);
            let kk = lattice.opposite(k);
            normal[rj * nb + kk] = gn;
            tangential[rj * nb + kk] = gt;
        }
        Self {
            method,
            slot,
            normal,
            tangential,
        }
    }

    /// The method the factors were computed with.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Number of particles the factors were computed for.
    pub fn len(&self) -> usize {
        self.slot.len()
    }

    /// Whether the table is for an empty lattice (never, for a built one).
    pub fn is_empty(&self) -> bool {
        self.slot.is_empty()
    }

    /// Particles with at least one factor other than 1.
    pub fn corrected_particles(&self) -> usize {
        self.slot.iter().filter(|&&s| s != NONE).count()
    }

    /// `(g_n, g_t)` of every stencil bond of particle `i`, or `None` when
    /// they are all 1.
    #[inline(always)]
    pub fn row(&self, i: usize) -> Option<(&[f64], &[f64])> {
        let s = self.slot[i];
        if s == NONE {
            return None;
        }
        let nb = <Dim<D> as Space<D>>::STENCIL.len();
        let r = s as usize * nb;
        Some((&self.normal[r..r + nb], &self.tangential[r..r + nb]))
    }

    /// `(g_n, g_t)` of bond `k` of particle `i` [-].
    #[inline(always)]
    pub fn of(&self, i: usize, k: usize) -> (f64, f64) {
        match self.row(i) {
            None => (1.0, 1.0),
            Some((n, t)) => (n[k], t[k]),
        }
    }

    /// Smallest and largest factor over existing bonds `(min g_n, max g_n,
    /// min g_t, max g_t)`.
    pub fn range(&self, lattice: &Lattice<D>) -> (f64, f64, f64, f64) {
        let mut r = (1.0f64, 1.0f64, 1.0f64, 1.0f64);
        for i in 0..lattice.len() {
            if let Some((n, t)) = self.row(i) {
                for k in MaskBits(lattice.bonds()[i]) {
                    r.0 = r.0.min(n[k]);
                    r.1 = r.1.max(n[k]);
                    r.2 = r.2.min(t[k]);
                    r.3 = r.3.max(t[k]);
                }
            }
        }
        r
    }
}

/// Strain components in Mandel form: `eps = sum_m e_m E_m` with the
/// orthonormal basis `E_m` (`e_p e_p`, and `(e_p e_q + e_q e_p)/sqrt 2`),
/// so that `eps : eps = |e|^2`.
fn mandel_basis<const D: usize>() -> Vec<Tensor<D>> {
    let mut out = Vec::new();
    for p in 0..D {
        let mut e = [[0.0; D]; D];
        e[p][p] = 1.0;
        out.push(e);
    }
    for p in 0..D {
        for q in (p + 1)..D {
            let mut e = [[0.0; D]; D];
            e[p][q] = std::f64::consts::FRAC_1_SQRT_2;
            e[q][p] = std::f64::consts::FRAC_1_SQRT_2;
            out.push(e);
        }
    }
    out
}

/// What one stencil bond contributes under homogeneous strain, per unit
/// factor, split into its normal and tangential parts.
#[derive(Debug, Clone)]
pub(crate) struct BondForms<const D: usize> {
    /// Strain basis (Mandel).
    pub basis: Vec<Tensor<D>>,
    /// `[normal, tangential]` energy-density form of bond `k`,
    /// `(V/2) w_k(E_m, E_n)` as an `M x M` matrix (row-major) [J/m^3]: the
    /// part of the particle's energy density `W = (V/2) sum_k w_k` from
    /// that bond.
    pub energy: Vec<[Vec<f64>; 2]>,
    /// `[normal, tangential]` force-density map of bond `k`: component `p`
    /// of `V f_k(E_m)` at `p * M + m` [N/m^3].
    pub force: Vec<[Vec<f64>; 2]>,
    /// Spacing [m].
    pub spacing: f64,
}

impl<const D: usize> BondForms<D>
where
    Dim<D>: Space<D>,
{
    pub(crate) fn new(lattice: &Lattice<D>, k: &BondStiffness) -> Self {
        let basis = mandel_basis::<D>();
        let m = basis.len();
        let nb = <Dim<D> as Space<D>>::STENCIL.len();
        let first = <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
        let v = k.cell_volume;
        let mut energy = Vec::with_capacity(nb);
        let mut force = Vec::with_capacity(nb);
        for b in 0..nb {
            let n = lattice.normals()[b];
            let l0 = lattice.lengths()[b];
            let kn = if b < first { k.kn1 } else { k.kn2 };
            // n . E n and the tangential part P_n E n of each basis strain
            let nen: Vec<f64> = basis
                .iter()
                .map(|e| {
                    let en = crate::space::mat_vec(e, &n);
                    crate::space::dot(&n, &en)
                })
                .collect();
            let tan: Vec<Vector<D>> = basis
                .iter()
                .zip(&nen)
                .map(|(e, &s)| {
                    let en = crate::space::mat_vec(e, &n);
                    std::array::from_fn(|p| en[p] - s * n[p])
                })
                .collect();
            let mut en = vec![0.0; m * m];
            let mut et = vec![0.0; m * m];
            for a in 0..m {
                for c in 0..m {
                    // w = kn dl^2/2 + ks |t|^2/2 with dl = l0 n.eps.n; times V/2
                    en[a * m + c] = 0.25 * v * kn * l0 * l0 * nen[a] * nen[c];
                    et[a * m + c] = 0.25 * v * k.ks * crate::space::dot(&tan[a], &tan[c]);
                }
            }
            let mut fnm = vec![0.0; D * m];
            let mut ftm = vec![0.0; D * m];
            for p in 0..D {
                for a in 0..m {
                    fnm[p * m + a] = v * kn * l0 * nen[a] * n[p];
                    ftm[p * m + a] = v * k.ks / l0 * tan[a][p];
                }
            }
            energy.push([en, et]);
            force.push([fnm, ftm]);
        }
        Self {
            basis,
            energy,
            force,
            spacing: lattice.spacing(),
        }
    }

    fn components(&self) -> usize {
        self.basis.len()
    }

    /// The energy-density form of a particle with intact mask `mask` and
    /// factors `g(k) = (g_n, g_t)` (`M x M`, row-major) [J/m^3].
    pub(crate) fn particle_energy(&self, mask: u32, g: impl Fn(usize) -> (f64, f64)) -> Vec<f64> {
        let m = self.components();
        weighted_sum(&self.energy, m * m, mask, g)
    }

    /// The force-density map of a particle (`D x M`) [N/m^3], as
    /// [`BondForms::particle_energy`].
    pub(crate) fn particle_force(&self, mask: u32, g: impl Fn(usize) -> (f64, f64)) -> Vec<f64> {
        weighted_sum(&self.force, D * self.components(), mask, g)
    }

    /// The force-density map [N/m^3] the exposed cell faces of a particle
    /// with intact mask `mask` ask for: `-sum_f sigma(E_m) N_f / (2R)` over
    /// the axis directions `N_f` whose bond is missing, `sigma` the bulk
    /// stress of the lattice (`dW/d eps` of a particle with every bond).
    pub(crate) fn face_traction(&self, mask: u32) -> Vec<f64> {
        let m = self.components();
        let first = <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
        let full = Lattice::<D>::full_mask();
        // bulk energy form Q: W = e.Q.e, so sigma_m = 2 (Q e)_m in Mandel
        let q = self.particle_energy(full, |_| (1.0, 1.0));
        let mut out = vec![0.0; D * m];
        for k in 0..first {
            if mask >> k & 1 == 1 {
                continue;
            }
            let o = <Dim<D> as Space<D>>::STENCIL[k];
            for a in 0..m {
                // stress of the basis strain E_a as a tensor
                let mut s = [[0.0; D]; D];
                for (c, e) in self.basis.iter().enumerate() {
                    let sc = 2.0 * q[c * m + a];
                    for p in 0..D {
                        for r in 0..D {
                            s[p][r] += sc * e[p][r];
                        }
                    }
                }
                for p in 0..D {
                    let sn: f64 = (0..D).map(|r| s[p][r] * f64::from(o[r])).sum();
                    out[p * m + a] -= sn / self.spacing;
                }
            }
        }
        out
    }
}

/// `sum_k (g_n table[k][0] + g_t table[k][1])` over the bonds `k` of `mask`,
/// every entry of length `len`.
fn weighted_sum(
    table: &[[Vec<f64>; 2]],
    len: usize,
    mask: u32,
    g: impl Fn(usize) -> (f64, f64),
) -> Vec<f64> {
    let mut out = vec![0.0; len];
    for k in MaskBits(mask) {
        let (gn, gt) = g(k);
        for (x, (a, b)) in out.iter_mut().zip(table[k][0].iter().zip(&table[k][1])) {
            *x += gn * a + gt * b;
        }
    }
    out
}

/// `(particle, bond, g_n, g_t)` of every bond, listed once from its end of
/// lower index.
fn each_bond<const D: usize>(
    lattice: &Lattice<D>,
    intact: &[u32],
    mut g: impl FnMut(usize, usize, usize) -> (f64, f64),
) -> Vec<(usize, usize, f64, f64)>
where
    Dim<D>: Space<D>,
{
    let mut out = Vec::new();
    for i in 0..lattice.len() {
        for k in MaskBits(intact[i]) {
            let j = lattice.partner(i, k);
            if j > i {
                let (gn, gt) = g(i, k, j);
                out.push((i, k, gn, gt));
            }
        }
    }
    out
}

fn line_end<const D: usize>(lattice: &Lattice<D>, intact: &[u32]) -> Vec<(usize, usize, f64, f64)>
where
    Dim<D>: Space<D>,
{
    each_bond(lattice, intact, |i, k, j| {
        let mut g = 1.0;
        if intact[j] >> k & 1 == 0 {
            g += 0.5;
        }
        if intact[i] >> lattice.opposite(k) & 1 == 0 {
            g += 0.5;
        }
        (g, g)
    })
}

fn volume<const D: usize>(
    lattice: &Lattice<D>,
    intact: &[u32],
    forms: &BondForms<D>,
) -> Vec<(usize, usize, f64, f64)>
where
    Dim<D>: Space<D>,
{
    let nb = <Dim<D> as Space<D>>::STENCIL.len();
    let m = forms.components();
    // the normal stiffness of a bond is the trace of its normal energy form
    let w: Vec<f64> = (0..nb)
        .map(|k| (0..m).map(|a| forms.energy[k][0][a * m + a]).sum())
        .collect();
    let total: f64 = w.iter().sum();
    let frac = |mask: u32| -> f64 {
        (0..nb)
            .filter(|&k| mask >> k & 1 == 1)
            .map(|k| w[k])
            .sum::<f64>()
            / total
    };
    each_bond(lattice, intact, |i, _, j| {
        let g = 2.0 / (frac(intact[i]) + frac(intact[j]));
        (g, g)
    })
}

fn energy_probe<const D: usize>(
    lattice: &Lattice<D>,
    intact: &[u32],
    forms: &BondForms<D>,
) -> Vec<(usize, usize, f64, f64)>
where
    Dim<D>: Space<D>,
{
    let m = forms.components();
    let full = Lattice::<D>::full_mask();
    // uniaxial strain e_d e_d is the Mandel basis vector d (d < D)
    let bulk = forms.particle_energy(full, |_| (1.0, 1.0));
    let ratio = |mask: u32| -> Vector<D> {
        let q = forms.particle_energy(mask, |_| (1.0, 1.0));
        std::array::from_fn(|d| {
            let w = q[d * m + d];
            if w > 0.0 {
                bulk[d * m + d] / w
            } else {
                1.0
            }
        })
    };
    let ratios: Vec<Vector<D>> = intact.iter().map(|&mk| ratio(mk)).collect();
    each_bond(lattice, intact, |i, k, j| {
        let n = lattice.normals()[k];
        let s: f64 = (0..D)
            .map(|d| {
                let gd = 0.5 * (ratios[i][d] + ratios[j][d]);
                (n[d] / gd).powi(2)
            })
            .sum();
        let g = 1.0 / s.sqrt();
        (g, g)
    })
}

/// What a least-squares fit matches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    /// Every particle's energy-density form equals the bulk's.
    Energy,
    /// Every particle's force-density map equals its exposed faces'.
    Force,
}

/// The least-squares fit of [`Method::EnergyFit`] and [`Method::ForceFit`].
fn fit<const D: usize>(
    lattice: &Lattice<D>,
    intact: &[u32],
    forms: &BondForms<D>,
    target: Target,
    params: &FitParams,
) -> Result<Vec<(usize, usize, f64, f64)>, SurfaceError>
where
    Dim<D>: Space<D>,
{
    use crate::invalid::{InvalidParameter, Parameter};
    InvalidParameter::positive(Parameter::FitRegularisation, params.regularisation, "-")?;
    InvalidParameter::positive(Parameter::FitTolerance, params.tolerance, "-")?;
    let n = lattice.len();
    let full = Lattice::<D>::full_mask();
    let nb = <Dim<D> as Space<D>>::STENCIL.len();
    let m = forms.components();
    // rows of one particle's misfit, and the per-bond contribution vectors
    // (for energy, the upper triangle with off-diagonals weighted sqrt 2, so
    // the Euclidean norm is the Frobenius norm of the M x M form)
    let pack_energy = |q: &[f64]| -> Vec<f64> {
        let mut out = Vec::with_capacity(m * (m + 1) / 2);
        for a in 0..m {
            out.push(q[a * m + a]);
            for c in (a + 1)..m {
                out.push(std::f64::consts::SQRT_2 * q[a * m + c]);
            }
        }
        out
    };
    let (rows, contrib, scale): (usize, Vec<[Vec<f64>; 2]>, f64) = match target {
        Target::Energy => {
            let c: Vec<[Vec<f64>; 2]> = (0..nb)
                .map(|k| {
                    [
                        pack_energy(&forms.energy[k][0]),
                        pack_energy(&forms.energy[k][1]),
                    ]
                })
                .collect();
            let bulk = pack_energy(&forms.particle_energy(full, |_| (1.0, 1.0)));
            let s = bulk.iter().map(|x| x * x).sum::<f64>().sqrt();
            (m * (m + 1) / 2, c, 1.0 / s)
        }
        Target::Force => {
            let c: Vec<[Vec<f64>; 2]> = (0..nb)
                .map(|k| [forms.force[k][0].clone(), forms.force[k][1].clone()])
                .collect();
            // a face's traction per unit strain sets the scale
            let face = forms.face_traction(full & !1);
            let s = face.iter().map(|x| x * x).sum::<f64>().sqrt();
            (D * m, c, 1.0 / s)
        }
    };
    // misfit of particle i at its current (all-one) factors
    let misfit = |mask: u32| -> Vec<f64> {
        match target {
            Target::Energy => {
                let q = pack_energy(&forms.particle_energy(mask, |_| (1.0, 1.0)));
                let b = pack_energy(&forms.particle_energy(full, |_| (1.0, 1.0)));
                q.iter().zip(&b).map(|(x, y)| (x - y) * scale).collect()
            }
            Target::Force => {
                let f = forms.particle_force(mask, |_| (1.0, 1.0));
                let t = forms.face_traction(mask);
                f.iter().zip(&t).map(|(x, y)| (x - y) * scale).collect()
            }
        }
    };
    // particles within `depth` bonds of one that lacks a bond
    let mut near: Vec<bool> = intact
        .iter()
        .enumerate()
        .map(|(i, &mk)| mk != full || lattice.bonds()[i] != full)
        .collect();
    for _ in 0..params.depth {
        let prev = near.clone();
        for i in 0..n {
            if prev[i] {
                for k in MaskBits(intact[i]) {
                    near[lattice.partner(i, k)] = true;
                }
            }
        }
    }
    // unknowns: bonds with an end near a surface, once each
    let mut unknown: Vec<(usize, usize, usize)> = Vec::new();
    for i in 0..n {
        for k in MaskBits(intact[i]) {
            let j = lattice.partner(i, k);
            if j > i && (near[i] || near[j]) {
                unknown.push((i, k, j));
            }
        }
    }
    // equations: the ends of those bonds
    let mut eq = vec![NONE; n];
    let mut eqs = 0usize;
    for &(i, _, j) in &unknown {
        for p in [i, j] {
            if eq[p] == NONE {
                eq[p] = eqs as u32;
                eqs += 1;
            }
        }
    }
    let mut rhs = vec![0.0; eqs * rows];
    for p in 0..n {
        if eq[p] != NONE {
            let r = misfit(intact[p]);
            let e = eq[p] as usize * rows;
            for (x, y) in rhs[e..e + rows].iter_mut().zip(&r) {
                *x = -y;
            }
        }
    }
    let parts = if forms.energy.iter().any(|e| e[1].iter().any(|&x| x != 0.0)) {
        2
    } else {
        1
    };
    let nu = unknown.len() * parts;
    // the contribution of bond k seen from its other end, opposite(k), is
    // the same energy form and the opposite force
    let sign_far = match target {
        Target::Energy => 1.0,
        Target::Force => -1.0,
    };
    let col = |b: usize, part: usize| -> (&[f64], usize, usize, usize) {
        let (i, k, j) = unknown[b];
        (&contrib[k][part], i, j, k)
    };
    // column norms (J^T J diagonal), with the scale applied
    let colnorm: Vec<f64> = (0..nu)
        .map(|c| {
            let (v, _, _, _) = col(c / parts, c % parts);
            2.0 * scale * scale * v.iter().map(|x| x * x).sum::<f64>()
        })
        .collect();
    // y = J x (rows at equation particles)
    let apply_j = |x: &[f64], y: &mut [f64]| {
        y.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..nu {
            if x[c] == 0.0 || colnorm[c] == 0.0 {
                continue;
            }
            let (v, i, j, _) = col(c / parts, c % parts);
            let (ei, ej) = (eq[i] as usize * rows, eq[j] as usize * rows);
            for r in 0..rows {
                y[ei + r] += scale * v[r] * x[c];
                y[ej + r] += sign_far * scale * v[r] * x[c];
            }
        }
    };
    let apply_jt = |y: &[f64], x: &mut [f64]| {
        for c in 0..nu {
            if colnorm[c] == 0.0 {
                x[c] = 0.0;
                continue;
            }
            let (v, i, j, _) = col(c / parts, c % parts);
            let (ei, ej) = (eq[i] as usize * rows, eq[j] as usize * rows);
            let mut s = 0.0;
            for r in 0..rows {
                s += scale * v[r] * (y[ei + r] + sign_far * y[ej + r]);
            }
            x[c] = s;
        }
    };
    let lambda = params.regularisation;
    let mut tmp = vec![0.0; eqs * rows];
    let mut normal_op = |x: &[f64], out: &mut [f64]| {
        apply_j(x, &mut tmp);
        apply_jt(&tmp, out);
        for c in 0..nu {
            out[c] += lambda * colnorm[c] * x[c];
        }
    };
    // b = J^T rhs; CG with the diagonal (1 + lambda) colnorm as preconditioner
    let mut b = vec![0.0; nu];
    apply_jt(&rhs, &mut b);
    let precond = |r: &[f64], z: &mut [f64]| {
        for c in 0..nu {
            z[c] = if colnorm[c] > 0.0 {
                r[c] / ((1.0 + lambda) * colnorm[c])
            } else {
                0.0
            };
        }
    };
    let mut x = vec![0.0; nu];
    let mut r = b.clone();
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut z = vec![0.0; nu];
    precond(&r, &mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ap = vec![0.0; nu];
    let mut it = 0;
    let mut res = if bnorm > 0.0 { 1.0 } else { 0.0 };
    while res > params.tolerance {
        if it >= params.max_iterations {
            return Err(SurfaceError::NoConvergence {
                iterations: it,
                residual: res,
            });
        }
        normal_op(&p, &mut ap);
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if pap <= 0.0 {
            break;
        }
        let alpha = rz / pap;
        for c in 0..nu {
            x[c] += alpha * p[c];
            r[c] -= alpha * ap[c];
        }
        res = r.iter().map(|v| v * v).sum::<f64>().sqrt() / bnorm;
        precond(&r, &mut z);
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for c in 0..nu {
            p[c] = z[c] + beta * p[c];
        }
        it += 1;
    }
    Ok(unknown
        .iter()
        .enumerate()
        .map(|(b, &(i, k, _))| {
            let gn = 1.0 + x[b * parts];
            let gt = if parts == 2 {
                1.0 + x[b * parts + 1]
            } else {
                1.0
            };
            (i, k, gn, gt)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::LatticeSpec;
    use crate::material::{calibrate, BondModel, Elastic, Section};

    fn stiffness<const D: usize>(nu: f64) -> BondStiffness
    where
        Dim<D>: Space<D>,
    {
        let el = Elastic {
            youngs_modulus: 200e9,
            poisson_ratio: nu,
            density: 7850.0,
        };
        let s = if D == 3 {
            Section::Solid
        } else {
            Section::PlaneStrain { thickness: 0.01 }
        };
        calibrate::<D>(&el, s, 0.01, BondModel::Nlbm).expect("valid")
    }

    #[test]
    fn the_bulk_has_no_misfit_and_flat_faces_are_in_equilibrium() {
        // the force patch test of the uncorrected lattice holds on a flat
        // face (the missing bonds' forces are the face's traction) and fails
        // on an edge (one diagonal bond is counted by both faces)
        let lat = Lattice::<3>::new(&LatticeSpec::boxed(0.01, [5, 5, 5])).expect("valid");
        let k = stiffness::<3>(0.2);
        let forms = BondForms::new(&lat, &k);
        let full = Lattice::<3>::full_mask();
        let scale = forms
            .face_traction(full & !1)
            .iter()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        let misfit = |g: [usize; 3]| -> f64 {
            let i = lat.particle_at(g).expect("inside");
            let mask = lat.bonds()[i];
            let f = forms.particle_force(mask, |_| (1.0, 1.0));
            let t = forms.face_traction(mask);
            f.iter()
                .zip(&t)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
                / scale
        };
        assert!(misfit([2, 2, 2]) < 1e-13, "bulk {}", misfit([2, 2, 2]));
        assert!(misfit([4, 2, 2]) < 1e-13, "face {}", misfit([4, 2, 2]));
        assert!(misfit([4, 4, 2]) > 1e-2, "edge {}", misfit([4, 4, 2]));
    }
}
