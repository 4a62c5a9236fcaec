//! Geometric multigrid on the lattice hierarchy, as a preconditioner for
//! the Krylov backend ([`super::backend::Krylov`]).
//!
//! Each coarser level is the same body re-discretised on a lattice of twice
//! the spacing (`ceil(n/2)` particles per axis). Coarse particle `I` sits on
//! fine particle `2I` (grid indices, so a clamped outer layer stays a
//! clamped outer layer); it is present when any fine particle of its `3^D`
//! block `2I + {-1, 0, 1}^D` is, and a component is constrained on it when
//! it is constrained on any of them. The bond constants are recalibrated
//! for the spacing (`kn ~ (2R)^-(D+2)`, `ks ~ (2R)^-D`, `V ~ (2R)^D` at
//! fixed `E`, `nu`, Eqs. 12-17). Broken fine bonds cut the coarse bonds a
//! crack separates, and the interpolation does not reach across a crack.
//!
//! - prolongation: (multi)linear interpolation between the coincident
//!   particles: along an axis an even fine index takes its coincident
//!   coarse particle with weight 1, an odd one its two coarse neighbours
//!   with weight 1/2 each; the product over the axes, renormalised over the
//!   coarse particles present. Restriction is `2^-D` times its transpose,
//!   so the V-cycle is symmetric when the operator is;
//! - smoother: Chebyshev polynomial of degree [`Smoother::degree`] in
//!   `D^-1 A` on `[lmax / CHEBYSHEV_RATIO, lmax]`, `D` the diagonal of the
//!   pairwise shear-spring stiffness (a positive proxy of `diag A` that costs
//!   nothing to form), `lmax` from power iteration times
//!   [`LMAX_SAFETY`]; the same polynomial before and after the coarse
//!   correction;
//! - coarsest level: sparse LU of the probed stiffness (faer); when it
//!   fails because a crack left a coarse piece its constraints do not hold
//!   (a coarse particle cut off with one neighbour), that piece is pinned
//!   and the level factored again.
//!
//! The coarse operators are the re-discretised body by default
//! ([`CoarseOperator::Rediscretised`]). [`CoarseOperator::Galerkin`] makes
//! them the Galerkin products `2^-D R A P` of the level above, probed into
//! sparse matrices, with an interpolation that stays linear up to the last
//! fine layer (`linear_taps`). Measured on the rate-free Jenq-Shah beam
//! (`PROBE_GALERKIN=1` of the `event_speed` example of nlbm-cases), mean
//! Krylov iterations per event at 12 / 24 / 48 cells over the depth:
//! 8.9 / 10.6 / 12.0 with Galerkin operators against 8.6 / 15.8 / 17.4
//! re-discretised. Fewer, but not flat (+35 % from 12 to 48 cells), and at
//! 48 cells each iteration costs 1.5x (a coarse row couples `5^3`
//! particles), the set-up 17 s against 0.8 s and the peak memory 728 MB
//! against 210 MB: no gain in wall time, so it is not the default.

use super::krylov::{axpy, dot};
use super::operator::{Form, Operator};
use super::sparse::{assemble, CsrMatrix, Factor, FreeDofs};
use super::SolveError;
use crate::force::Model;
use crate::fragments::unheld;
use crate::lattice::{Lattice, LatticeSpec, Shape};
use crate::material::BondStiffness;
use crate::space::{Dim, Space, Vector};
use crate::strain::{BondState, MaskBits};
use rayon::prelude::*;

/// Chebyshev smoothing targets `[lmax / CHEBYSHEV_RATIO, lmax]` of
/// `D^-1 A`: the upper part of the spectrum that the coarse grid cannot
/// represent (the usual choice for elasticity, e.g. ML/MueLu's 30).
pub const CHEBYSHEV_RATIO: f64 = 30.0;
/// Power iterations for the largest eigenvalue of `D^-1 A` on each level.
pub const POWER_ITERATIONS: usize = 15;
/// Factor on the power-iteration estimate (which approaches `lmax` from
/// below): a Chebyshev interval that misses the top of the spectrum would
/// amplify those modes.
pub const LMAX_SAFETY: f64 = 1.2;

/// The operators of the coarse levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoarseOperator {
    /// The body re-discretised on the coarse lattice (matrix-free, the
    /// same force kernel), following the cracks as bonds break.
    #[default]
    Rediscretised,
    /// The Galerkin product `2^-D R A P` of the level above ([`galerkin`]),
    /// probed once into a sparse matrix when the hierarchy is built and
    /// kept as bonds break (a preconditioner only: the fine level and its
    /// interpolation follow the cracks).
    Galerkin,
}

/// Smoother settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Smoother {
    /// Degree of the Chebyshev polynomial (operator applications per
    /// smoothing), >= 1.
    pub degree: usize,
}

/// One level: a lattice, its operator and smoother data.
pub(crate) struct Level<const D: usize> {
    pub model: Model<D>,
    /// Bond state, kernel and constraints.
    pub op: Operator<D>,
    /// `1 / D_ii` per component, 0 on constrained components.
    pub inv_diag: Vec<Vector<D>>,
    /// The Galerkin operator of a coarse level, which [`Level::apply`]
    /// applies instead of the kernel of `op`.
    matrix: Option<CsrMatrix>,
    lmax: f64,
}

impl<const D: usize> Level<D>
where
    Dim<D>: Space<D>,
{
    pub fn new(model: Model<D>, op: Operator<D>) -> Self {
        let inv_diag = pairwise_inverse_diagonal(&model, op.bonds(), op.constraints());
        Self {
            model,
            op,
            inv_diag,
            matrix: None,
            lmax: 0.0,
        }
    }

    /// Makes `a` (on the free components of `cons()`) the level's operator
    /// and its diagonal the smoother's: the exact diagonal comes with the
    /// matrix.
    fn set_matrix(&mut self, a: CsrMatrix) {
        let all = (1u8 << D) - 1;
        self.inv_diag = vec![[0.0; D]; self.len()];
        for r in 0..a.rows() {
            let (i, d) = a.dof(r);
            let range = a.row_start()[r]..a.row_start()[r + 1];
            let diag = a.columns()[range.clone()]
                .iter()
                .zip(&a.values()[range])
                .find(|(&c, _)| c == r)
                .map_or(0.0, |(_, &v)| v);
            if diag > 0.0 && self.cons()[i] != all {
                self.inv_diag[i][d] = 1.0 / diag;
            }
        }
        self.matrix = Some(a);
    }

    pub fn len(&self) -> usize {
        self.model.len()
    }

    pub fn bonds(&self) -> &BondState<D> {
        self.op.bonds()
    }

    pub fn cons(&self) -> &[u8] {
        self.op.constraints()
    }

    /// Breaks `broken` (particle, stencil bond) and brings the kernel and
    /// the smoother's diagonal up to date for the particles that lost a
    /// bond. Bonds already broken are skipped.
    pub fn break_bonds(&mut self, broken: &[(usize, usize)]) {
        for i in self.op.break_bonds(&self.model, broken) {
            self.inv_diag[i] = pairwise_inverse_diagonal_of(
                &self.model,
                self.op.bonds(),
                self.op.constraints(),
                i,
            );
        }
    }

    /// `y = A x = -f_int(x)` with constrained components of `y` zeroed (`x`
    /// must be zero there).
    pub fn apply(&mut self, x: &[Vector<D>], y: &mut [Vector<D>]) {
        match &self.matrix {
            None => self.op.apply(&self.model, x, y),
            Some(a) => {
                // row by row, each summed in column order: the same on any
                // thread count
                let xf = x.as_flattened();
                let rows: Vec<f64> = (0..a.rows())
                    .into_par_iter()
                    .with_min_len(1024)
                    .map(|r| {
                        let range = a.row_start()[r]..a.row_start()[r + 1];
                        a.columns()[range.clone()]
                            .iter()
                            .zip(&a.values()[range])
                            .map(|(&c, &v)| v * xf[a.global_dofs()[c]])
                            .sum()
                    })
                    .collect();
                let yf = y.as_flattened_mut();
                yf.iter_mut().for_each(|v| *v = 0.0);
                for (r, v) in rows.into_iter().enumerate() {
                    yf[a.global_dofs()[r]] = v;
                }
            }
        }
    }

    pub fn jacobi(&self, r: &[Vector<D>], z: &mut [Vector<D>]) {
        let w = &self.inv_diag;
        z.par_iter_mut()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, z)| {
                for d in 0..D {
                    z[d] = w[i][d] * r[i][d];
                }
            });
    }

    fn estimate_lmax(&mut self) {
        let n = self.len();
        // a deterministic pseudo-random start vector of zero mean: a
        // constant offset would start the iteration in the smoothest mode,
        // the farthest from the top of the spectrum
        let mut x: Vec<Vector<D>> = (0..n)
            .map(|i| {
                std::array::from_fn(|d| {
                    if self.cons()[i] >> d & 1 == 1 {
                        0.0
                    } else {
                        (((i * 7919 + d * 104_729) % 1013) as f64 / 1013.0) - 0.5
                    }
                })
            })
            .collect();
        let mut y = vec![[0.0; D]; n];
        let mut z = vec![[0.0; D]; n];
        let mut lambda = 0.0;
        for _ in 0..POWER_ITERATIONS {
            let xn = dot(&x, &x).sqrt();
            if xn == 0.0 {
                break;
            }
            x.iter_mut()
                .for_each(|v| v.iter_mut().for_each(|c| *c /= xn));
            self.apply(&x, &mut y);
            self.jacobi(&y, &mut z);
            lambda = dot(&z, &z).sqrt();
            std::mem::swap(&mut x, &mut z);
        }
        self.lmax = LMAX_SAFETY * lambda;
    }
}

/// Diagonal of the pairwise-spring stiffness, `V sum_k [kn n_p^2 + ks (1 -
/// n_p^2) / l0^2]`, inverted; zero on constrained components and where the
/// particle has no bond.
fn pairwise_inverse_diagonal<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    cons: &[u8],
) -> Vec<Vector<D>>
where
    Dim<D>: Space<D>,
{
    (0..model.len())
        .map(|i| pairwise_inverse_diagonal_of(model, bonds, cons, i))
        .collect()
}

/// The entry of particle `i` of [`pairwise_inverse_diagonal`].
fn pairwise_inverse_diagonal_of<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    cons: &[u8],
    i: usize,
) -> Vector<D>
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let s = &model.stiffness;
    let first = <Dim<D> as Space<D>>::FIRST_NEIGHBOURS;
    let mut diag = [0.0; D];
    for k in bonds.intact_bonds(i) {
        let n = lat.normals()[k];
        let l0 = lat.lengths()[k];
        let kn = if k < first { s.kn1 } else { s.kn2 };
        let (gn, gt) = model.bond_factors(i, k);
        for p in 0..D {
            diag[p] += s.cell_volume
                * (gn * kn * n[p] * n[p] + gt * s.ks * (1.0 - n[p] * n[p]) / (l0 * l0));
        }
    }
    std::array::from_fn(|p| {
        if cons[i] >> p & 1 == 1 || diag[p] <= 0.0 {
            0.0
        } else {
            1.0 / diag[p]
        }
    })
}

/// Every bond of the lattice that is broken in `bonds`, once, from its
/// lower-index end, in increasing (particle, stencil bond) order.
fn broken_bonds<const D: usize>(lat: &Lattice<D>, bonds: &BondState<D>) -> Vec<(usize, usize)>
where
    Dim<D>: Space<D>,
{
    let mut out = Vec::new();
    for i in 0..lat.len() {
        for k in MaskBits(lat.bonds()[i] & !bonds.intact()[i]) {
            if lat.partner(i, k) > i {
                out.push((i, k));
            }
        }
    }
    out
}

/// The coarse bonds that broken fine bonds `broken` (particle, stencil
/// bond) may cut: every intact coarse bond near one of them that
/// [`cut_by_crack`] finds cut, once, in increasing (coarse particle,
/// stencil bond) order.
///
/// This is how a coarse level sees a crack. Coarse particle `I` sits on
/// fine particle `2I`; coarse bond `k` of `I` (grid offset `o`) joins fine
/// particles `2I` and `2I + 2o`. It is cut when a crack separates those
/// two within the fine box around them (one fine cell beyond both ends on
/// every axis) although the lattice joins them there: the coarse crack
/// follows the fine one and lags its tip (the path round the tip stays
/// inside the box), so a coarse level is never cut through while a fine
/// ligament holds, and geometry alone (holes, notches cut out of the
/// lattice) cuts nothing: a level of an unbroken lattice is the
/// re-discretised body unchanged.
fn coarse_cuts<const D: usize>(
    fine: &Level<D>,
    coarse_lat: &Lattice<D>,
    coarse_bonds: &BondState<D>,
    broken: &[(usize, usize)],
) -> Vec<(usize, usize)>
where
    Dim<D>: Space<D>,
{
    let lat = &fine.model.lattice;
    let cn = coarse_lat.counts();
    let mut near: Vec<usize> = Vec::new();
    for &(i, k) in broken {
        for p in [i, lat.partner(i, k)] {
            let g = lat.grid(p);
            // coarse particles whose bond boxes can hold fine point g:
            // |2I - g| <= 3 on every axis
            let lo: [usize; D] = std::array::from_fn(|d| (g[d].saturating_sub(3)).div_ceil(2));
            let hi: [usize; D] = std::array::from_fn(|d| ((g[d] + 3) / 2).min(cn[d] - 1));
            let mut cg = lo;
            'grid: loop {
                if let Some(c) = coarse_lat.particle_at(cg) {
                    near.push(c);
                }
                for d in 0..D {
                    if cg[d] < hi[d] {
                        cg[d] += 1;
                        continue 'grid;
                    }
                    cg[d] = lo[d];
                }
                break;
            }
        }
    }
    near.sort_unstable();
    near.dedup();
    let mut out = Vec::new();
    for c in near {
        for k in coarse_bonds.intact_bonds(c) {
            if coarse_lat.partner(c, k) > c && cut_by_crack(fine, coarse_lat, c, k) {
                out.push((c, k));
            }
        }
    }
    out
}

/// Whether coarse bond `k` of coarse particle `c` is cut by the fine
/// level's broken bonds ([`coarse_cuts`]): its fine end particles are
/// joined near them by the lattice's bonds but not by the intact ones.
/// `false` when an end has no fine particle.
fn cut_by_crack<const D: usize>(
    fine: &Level<D>,
    coarse_lat: &Lattice<D>,
    c: usize,
    k: usize,
) -> bool
where
    Dim<D>: Space<D>,
{
    let lat = &fine.model.lattice;
    let o = <Dim<D> as Space<D>>::STENCIL[k];
    let ci = coarse_lat.grid(c);
    let end = |s: i64| -> Option<usize> {
        let h: [i64; D] = std::array::from_fn(|d| 2 * ci[d] as i64 + s * i64::from(o[d]));
        if h.iter().any(|&x| x < 0) {
            return None;
        }
        lat.particle_at(std::array::from_fn(|d| h[d] as usize))
    };
    let (Some(pa), Some(pb)) = (end(0), end(2)) else {
        return false;
    };
    !joined_nearby(lat, fine.bonds().intact(), pa, pb) && joined_nearby(lat, lat.bonds(), pa, pb)
}

/// Whether fine particles `a` and `b` are joined by a chain of bonds of
/// `masks` (per-particle stencil masks) inside the grid box around them
/// (one cell beyond both on every axis).
fn joined_nearby<const D: usize>(lat: &Lattice<D>, masks: &[u32], a: usize, b: usize) -> bool
where
    Dim<D>: Space<D>,
{
    let (ga, gb) = (lat.grid(a), lat.grid(b));
    let lo: [usize; D] = std::array::from_fn(|d| ga[d].min(gb[d]).saturating_sub(1));
    let hi: [usize; D] = std::array::from_fn(|d| ga[d].max(gb[d]) + 1);
    let inside = |p: usize| {
        let g = lat.grid(p);
        (0..D).all(|d| (lo[d]..=hi[d]).contains(&g[d]))
    };
    let mut seen = vec![a];
    let mut stack = vec![a];
    while let Some(p) = stack.pop() {
        if p == b {
            return true;
        }
        for k in MaskBits(masks[p]) {
            let q = lat.partner(p, k);
            if inside(q) && !seen.contains(&q) {
                seen.push(q);
                stack.push(q);
            }
        }
    }
    false
}

/// Fine particles whose interpolation a break of `broken` can change: those
/// within two grid steps (on every axis) of an end of a broken bond, in
/// increasing order.
fn near_bonds<const D: usize>(lat: &Lattice<D>, broken: &[(usize, usize)]) -> Vec<usize>
where
    Dim<D>: Space<D>,
{
    let n = lat.counts();
    let mut out = Vec::new();
    for &(i, k) in broken {
        for p in [i, lat.partner(i, k)] {
            let g = lat.grid(p);
            let lo: [usize; D] = std::array::from_fn(|d| g[d].saturating_sub(2));
            let hi: [usize; D] = std::array::from_fn(|d| (g[d] + 2).min(n[d] - 1));
            let mut h = lo;
            'grid: loop {
                if let Some(q) = lat.particle_at(h) {
                    out.push(q);
                }
                for d in 0..D {
                    if h[d] < hi[d] {
                        h[d] += 1;
                        continue 'grid;
                    }
                    h[d] = lo[d];
                }
                break;
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Interpolation from a coarse level to a fine one (and its transpose).
///
/// On a cracked lattice the interpolation does not reach across the crack:
/// a fine particle takes only the coarse sources whose fine particle it is
/// joined to by intact bonds near it ([`joined_nearby`]), renormalised over
/// them ([`Transfer::follow_cracks`]), so the coarse correction can open
/// the crack instead of smearing a jump the coarse space cannot hold.
struct Transfer {
    /// Fine particle `i` takes `w x_c[c]` for `(c, w)` in
    /// `p_entries[p_start[i]..p_start[i + 1]]`.
    p_start: Vec<usize>,
    p_entries: Vec<(usize, f64)>,
    /// The unnormalised weight of every entry of `p_entries` on the
    /// unbroken lattice.
    base: Vec<f64>,
    /// The transpose: coarse particle `c` gathers `w r_f[i]`.
    r_start: Vec<usize>,
    r_entries: Vec<(usize, f64)>,
    /// Position in `r_entries` of every entry of `p_entries`.
    r_of_p: Vec<usize>,
}

impl Transfer {
    /// Re-weighs the interpolation of the fine particles `particles` for
    /// the fine level's current bonds: a coarse source counts only when the
    /// fine particle it sits on is joined to the fine particle by intact
    /// bonds near both, or when the lattice does not join them there
    /// either (geometry, not a crack, separates them; kept as built).
    fn follow_cracks<const D: usize>(
        &mut self,
        fine: &Level<D>,
        coarse: &Lattice<D>,
        particles: &[usize],
    ) where
        Dim<D>: Space<D>,
    {
        let lat = &fine.model.lattice;
        for &i in particles {
            let range = self.p_start[i]..self.p_start[i + 1];
            let mut keep = Vec::with_capacity(range.len());
            let mut total = 0.0;
            for e in range.clone() {
                let c = self.p_entries[e].0;
                let on = lat.particle_at(std::array::from_fn(|d| 2 * coarse.grid(c)[d]));
                let counts = match on {
                    None => true,
                    Some(q) => {
                        joined_nearby(lat, fine.bonds().intact(), i, q)
                            || !joined_nearby(lat, lat.bonds(), i, q)
                    }
                };
                keep.push(counts);
                if counts {
                    total += self.base[e];
                }
            }
            // an extrapolation (a negative weight) needs both its sources:
            // with one of them cut off, interpolate from the positive ones
            if keep.iter().any(|&k| !k) && range.clone().any(|e| self.base[e] < 0.0) {
                total = 0.0;
                for (k, e) in keep.iter_mut().zip(range.clone()) {
                    *k = *k && self.base[e] > 0.0;
                    if *k {
                        total += self.base[e];
                    }
                }
            }
            for (e, counts) in range.zip(keep) {
                let w = if counts && total > 0.0 {
                    self.base[e] / total
                } else {
                    0.0
                };
                self.p_entries[e].1 = w;
                self.r_entries[self.r_of_p[e]].1 = w;
            }
        }
    }

    fn prolong_add<const D: usize>(&self, xc: &[Vector<D>], xf: &mut [Vector<D>], cons: &[u8]) {
        xf.par_iter_mut()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, x)| {
                let mut acc = [0.0; D];
                for &(c, w) in &self.p_entries[self.p_start[i]..self.p_start[i + 1]] {
                    for d in 0..D {
                        acc[d] += w * xc[c][d];
                    }
                }
                for d in 0..D {
                    if cons[i] >> d & 1 == 0 {
                        x[d] += acc[d];
                    }
                }
            });
    }

    /// `r_c = 2^-D P^T r_f`: the operators are force densities (per unit
    /// volume), so a coarse particle, which stands for `2^D` fine volumes,
    /// takes the volume-weighted mean of the fine residuals; the scalar
    /// keeps the V-cycle symmetric.
    fn restrict<const D: usize>(&self, rf: &[Vector<D>], rc: &mut [Vector<D>], cons: &[u8]) {
        let scale = 0.5f64.powi(D as i32);
        rc.par_iter_mut()
            .with_min_len(256)
            .enumerate()
            .for_each(|(c, r)| {
                let mut acc = [0.0; D];
                for &(i, w) in &self.r_entries[self.r_start[c]..self.r_start[c + 1]] {
                    for d in 0..D {
                        acc[d] += w * rf[i][d];
                    }
                }
                for d in 0..D {
                    r[d] = if cons[c] >> d & 1 == 1 {
                        0.0
                    } else {
                        scale * acc[d]
                    };
                }
            });
    }
}

/// The grid of the next coarser level: `ceil(n/2)` cells per axis,
/// numbered axis 0 fastest.
struct CoarseGrid<const D: usize> {
    counts: [usize; D],
    strides: [usize; D],
    cells: usize,
}

impl<const D: usize> CoarseGrid<D> {
    fn of(fine_counts: [usize; D]) -> Self {
        let counts: [usize; D] = std::array::from_fn(|d| fine_counts[d].div_ceil(2));
        let mut strides = [0usize; D];
        let mut cells = 1;
        for d in 0..D {
            strides[d] = cells;
            cells *= counts[d];
        }
        Self {
            counts,
            strides,
            cells,
        }
    }

    /// The number of the cell at grid index `g`.
    fn cell(&self, g: [usize; D]) -> usize {
        (0..D).map(|d| g[d] * self.strides[d]).sum::<usize>()
    }

    /// Calls `visit` with every coarse grid index `I` whose `3^D` block
    /// `2I + {-1, 0, 1}^D` holds the fine grid index `g`: the coincident
    /// `I` along an axis where `g` is even, the two neighbours where it is
    /// odd.
    fn blocks_of(&self, g: [usize; D], visit: &mut dyn FnMut([usize; D])) {
        for corner in 0..3usize.pow(D as u32) {
            let mut cg = [0usize; D];
            let mut ok = true;
            for d in 0..D {
                // g = 2I + delta, delta = off - 1 in {-1, 0, 1}
                let off = (corner / 3usize.pow(d as u32)) % 3;
                let twice = g[d] as i64 - (off as i64 - 1);
                if twice < 0 || twice % 2 != 0 || twice / 2 >= self.counts[d] as i64 {
                    ok = false;
                    break;
                }
                cg[d] = (twice / 2) as usize;
            }
            if ok {
                visit(cg);
            }
        }
    }
}

/// Which coarse cells hold a particle, and their constraint masks: a cell
/// is present when any fine particle of its block is, and a component
/// constrained when it is on any of them.
fn occupied_cells<const D: usize>(fine: &Level<D>, grid: &CoarseGrid<D>) -> (Vec<bool>, Vec<u8>)
where
    Dim<D>: Space<D>,
{
    let lat = &fine.model.lattice;
    let mut present = vec![false; grid.cells];
    let mut cons_cell = vec![0u8; grid.cells];
    for i in 0..lat.len() {
        let g = lat.grid(i);
        let ci = fine.cons()[i];
        grid.blocks_of(g, &mut |cg| {
            present[grid.cell(cg)] = true;
            cons_cell[grid.cell(cg)] |= ci;
        });
    }
    (present, cons_cell)
}

/// The coarse lattice: spacing `2a`, its box half a fine cell below the
/// fine one, the absent cells removed as boxes, one per run along axis 0
/// (each box spans its run's cell centres, well inside the cells).
fn coarse_lattice<const D: usize>(
    fine: &Lattice<D>,
    grid: &CoarseGrid<D>,
    present: &[bool],
) -> Result<Lattice<D>, SolveError>
where
    Dim<D>: Space<D>,
{
    let cn = grid.counts;
    let a = fine.spacing();
    let a2 = 2.0 * a;
    let o: Vector<D> = std::array::from_fn(|d| fine.origin()[d] - 0.5 * a);
    let mut removed = Vec::new();
    let rows = grid.cells / cn[0];
    for row in 0..rows {
        let mut g = [0usize; D];
        let mut rest = row;
        for d in 1..D {
            g[d] = rest % cn[d];
            rest /= cn[d];
        }
        let mut x = 0;
        while x < cn[0] {
            g[0] = x;
            if present[grid.cell(g)] {
                x += 1;
                continue;
            }
            let start = x;
            while x < cn[0] && {
                g[0] = x;
                !present[grid.cell(g)]
            } {
                x += 1;
            }
            let lo: Vector<D> = std::array::from_fn(|d| {
                let k = if d == 0 { start } else { g[d] };
                o[d] + (k as f64 + 0.25) * a2
            });
            let hi: Vector<D> = std::array::from_fn(|d| {
                let k = if d == 0 { x - 1 } else { g[d] };
                o[d] + (k as f64 + 0.75) * a2
            });
            removed.push(Shape::Box { min: lo, max: hi });
        }
    }
    let spec = LatticeSpec {
        spacing: a2,
        counts: cn,
        origin: o,
        removed,
    };
    Lattice::new(&spec).map_err(|e| SolveError::Singular {
        detail: format!("coarse lattice: {e}"),
    })
}

/// The bond constants of `k` recalibrated for twice the spacing at the
/// same `E` and `nu` (Eqs. 12-17).
fn coarse_stiffness<const D: usize>(k: &BondStiffness) -> BondStiffness {
    let two = 2f64;
    BondStiffness {
        kn1: k.kn1 * two.powi(-(D as i32 + 2)),
        kn2: k.kn2 * two.powi(-(D as i32 + 2)),
        ks: k.ks * two.powi(-(D as i32)),
        // a modulus [Pa]: the same at every spacing
        kv: k.kv,
        cell_volume: k.cell_volume * two.powi(D as i32),
    }
}

/// The interpolation from `coarse` to `fine` on the unbroken lattice, and
/// its transpose: along an axis an even fine index takes its coincident
/// coarse particle (weight 1), an odd one the mean of its two coarse
/// neighbours (1/2 each); renormalised over the coarse particles present.
fn interpolation<const D: usize>(
    fine: &Lattice<D>,
    coarse: &Lattice<D>,
    grid: &CoarseGrid<D>,
    extrapolate: bool,
) -> Transfer
where
    Dim<D>: Space<D>,
{
    let mut p_start = Vec::with_capacity(fine.len() + 1);
    let mut p_entries = Vec::new();
    let mut base = Vec::new();
    p_start.push(0);
    for i in 0..fine.len() {
        let g = fine.grid(i);
        let mut taps: Vec<(usize, f64)> = Vec::new();
        let mut total = 0.0;
        if extrapolate {
            for (cg, w) in linear_taps(g, grid.counts) {
                if let Some(c) = coarse.particle_at(cg) {
                    taps.push((c, w));
                    total += w;
                }
            }
        } else {
            grid.blocks_of(g, &mut |cg| {
                let w: f64 = (0..D)
                    .map(|d| if g[d] % 2 == 0 { 1.0 } else { 0.5 })
                    .product();
                // an even index has only its coincident coarse particle in
                // reach with weight 1; the block rule also lists its +-1
                // neighbours (|2I - g| = 1 is impossible for even g), so no
                // filter needed
                if let Some(c) = coarse.particle_at(cg) {
                    taps.push((c, w));
                    total += w;
                }
            });
        }
        debug_assert!(total > 0.0, "every fine particle has a coarse source");
        for (c, w) in taps {
            p_entries.push((c, w / total));
            base.push(w);
        }
        p_start.push(p_entries.len());
    }
    let nc = coarse.len();
    let mut count = vec![0usize; nc + 1];
    for &(c, _) in &p_entries {
        count[c + 1] += 1;
    }
    for c in 0..nc {
        count[c + 1] += count[c];
    }
    let r_start = count.clone();
    let mut fill = count;
    let mut r_entries = vec![(0usize, 0.0); p_entries.len()];
    let mut r_of_p = vec![0usize; p_entries.len()];
    for i in 0..fine.len() {
        for e in p_start[i]..p_start[i + 1] {
            let (c, w) = p_entries[e];
            r_entries[fill[c]] = (i, w);
            r_of_p[e] = fill[c];
            fill[c] += 1;
        }
    }
    Transfer {
        p_start,
        p_entries,
        base,
        r_start,
        r_entries,
        r_of_p,
    }
}

/// The coarse sources of fine grid index `g` and their weights under
/// linear interpolation that stays linear up to the fine lattice's last
/// layer: along an axis an even index takes its coincident coarse index
/// (weight 1), an odd one its two neighbours (1/2 each), and the last
/// fine layer of an even count, which lies beyond the last coarse layer,
/// the linear extrapolation from the last two (3/2 and -1/2) instead of a
/// copy of the last (which breaks rotations, the near-null modes of
/// elasticity, in that layer). The product over the axes.
fn linear_taps<const D: usize>(g: [usize; D], cn: [usize; D]) -> Vec<([usize; D], f64)> {
    let axis: [Vec<(usize, f64)>; D] = std::array::from_fn(|d| {
        let x = g[d];
        if x % 2 == 0 {
            vec![(x / 2, 1.0)]
        } else if x / 2 + 1 < cn[d] {
            // odd x: its neighbours are x / 2 and x / 2 + 1
            vec![(x / 2, 0.5), (x / 2 + 1, 0.5)]
        } else if x >= 3 {
            vec![(x / 2, 1.5), (x / 2 - 1, -0.5)]
        } else {
            vec![(x / 2, 1.0)]
        }
    });
    let m: usize = axis.iter().map(Vec::len).product();
    (0..m)
        .map(|t| {
            let mut rest = t;
            let mut cg = [0usize; D];
            let mut w = 1.0;
            for d in 0..D {
                let (c, wd) = axis[d][rest % axis[d].len()];
                rest /= axis[d].len();
                cg[d] = c;
                w *= wd;
            }
            (cg, w)
        })
        .collect()
}

/// The next coarser level of `fine` and the interpolation between them.
///
/// Coarse particle `I` sits on fine particle `2I` (grid indices), so a
/// clamped outer layer of the fine lattice is a clamped outer layer of the
/// coarse one (with cell-centred coarsening it would sit half a fine cell
/// inside, and the coarse correction would be wrong next to every support).
/// The coarse box therefore starts half a fine cell below the fine one. A
/// coarse particle is present when any fine particle of its `3^D` block
/// `2I + {-1, 0, 1}^D` is (so every fine particle has a coarse source), and
/// a component is constrained when it is constrained on any of them. The
/// fine level's cracks (pre-cracks, broken bonds) are seen coarsely: the
/// coarse bonds they cut are broken ([`coarse_cuts`]) and the
/// interpolation follows them ([`Transfer::follow_cracks`]).
fn coarsen<const D: usize>(
    fine: &Level<D>,
    form: Form,
    coarse_op: CoarseOperator,
) -> Result<(Level<D>, Transfer), SolveError>
where
    Dim<D>: Space<D>,
{
    let lat = &fine.model.lattice;
    let grid = CoarseGrid::of(lat.counts());
    let (present, cons_cell) = occupied_cells(fine, &grid);
    let coarse_lat = coarse_lattice(lat, &grid, &present)?;
    let cons: Vec<u8> = (0..coarse_lat.len())
        .map(|c| cons_cell[grid.cell(coarse_lat.grid(c))])
        .collect();
    let mut transfer = interpolation(
        lat,
        &coarse_lat,
        &grid,
        coarse_op == CoarseOperator::Galerkin,
    );
    let model = Model::new(coarse_lat, coarse_stiffness::<D>(&fine.model.stiffness));
    let mut bonds = BondState::new(&model.lattice);
    let broken = broken_bonds(lat, fine.bonds());
    for (c, kc) in coarse_cuts(fine, &model.lattice, &bonds, &broken) {
        bonds.break_bond(&model.lattice, c, kc);
    }
    transfer.follow_cracks(fine, &model.lattice, &near_bonds(lat, &broken));
    let op = Operator::from_parts(&model, bonds, cons, form);
    Ok((Level::new(model, op), transfer))
}

/// The factored stiffness of the coarsest level on its free components.
///
/// A particle without intact bonds (cut loose by a crack) has no stiffness
/// and takes no unknown: it would make `K` singular. A crack also cuts
/// coarse bonds its own way ([`coarse_cuts`]), so the coarse lattice can
/// fall apart where the fine one holds: a small coarse piece whose
/// constraints do not pin its rigid motions (two coarse particles joined
/// by one bond, one of them on a driven layer) has no stiffness against
/// one of them. When the factorisation fails, every coarse piece its
/// constraints do not hold ([`crate::fragments::unheld`]) is pinned and the
/// level factored again: a pinned piece takes no unknown and its coarse
/// correction is zero, the fine smoother still acts there. A level that
/// factors is factored as it is, so a run that never meets a singular
/// coarse level is unchanged bit for bit.
struct CoarseSolve<const D: usize> {
    dofs: FreeDofs<D>,
    factor: Factor,
    /// Coarse particles pinned as parts of unheld pieces.
    pinned: usize,
}

impl<const D: usize> CoarseSolve<D>
where
    Dim<D>: Space<D>,
{
    /// The factored last level of `levels` ([`coarsest_matrix`]).
    fn new(
        levels: &mut [Level<D>],
        transfers: &[Transfer],
        op: CoarseOperator,
    ) -> Result<Self, SolveError> {
        let nl = levels.len();
        let all = (1u8 << D) - 1;
        let level = &levels[nl - 1];
        let mut cons: Vec<u8> = (0..level.len())
            .map(|i| {
                if level.bonds().intact()[i] == 0 {
                    all
                } else {
                    level.cons()[i]
                }
            })
            .collect();
        let dofs = FreeDofs::new(&cons);
        let a = coarsest_matrix(levels, transfers, op, &dofs);
        if let Ok(factor) = Factor::new(&a, false) {
            return Ok(Self {
                dofs,
                factor,
                pinned: 0,
            });
        }
        let mut pinned = 0;
        let level = &levels[nl - 1];
        for piece in unheld(&level.model.lattice, level.bonds().intact(), &cons) {
            pinned += piece.particles.len();
            for i in piece.particles {
                cons[i] = all;
            }
        }
        let dofs = FreeDofs::new(&cons);
        let a = coarsest_matrix(levels, transfers, op, &dofs);
        let factor = Factor::new(&a, false).map_err(|e| SolveError::Singular {
            detail: format!("coarsest level: {e}"),
        })?;
        Ok(Self {
            dofs,
            factor,
            pinned,
        })
    }

    fn solve(&self, b: &[Vector<D>], x: &mut [Vector<D>]) {
        if self.dofs.unknowns() == 0 {
            x.iter_mut().for_each(|v| *v = [0.0; D]);
            return;
        }
        let sol = self.factor.solve(self.dofs.gather(b));
        self.dofs.scatter(&sol, x);
    }
}

/// Grid steps within which the Galerkin operator of a level couples
/// coarse particles: a coarse column `P e_J` lives on fine grid indices
/// within 1 of `2J` (3 at an extrapolated last layer, which only the last
/// two coarse layers reach), the fine operator reaches 2 (paper form, or
/// any Galerkin level) or 3 (variational form) steps further, and row `c`
/// of the restriction gathers within 1 of `2c`: `|2c - 2J| <= 5`.
const GALERKIN_REACH: usize = 2;

/// The Galerkin operator `2^-D R A P` of `fine` through `t` on the
/// unknowns `dofs` of the coarse lattice of `coarse`, probed
/// ([`super::stiffness::for_each_entry_of`]): `5^D D` applications of the
/// fine operator. The coarse system it defines is the one the V-cycle
/// restricts to (`r_c = 2^-D P^T r_f`, [`Transfer::restrict`]), so the
/// coarse correction is the exact projection of the fine error on the
/// interpolation's range.
fn galerkin<const D: usize>(
    fine: &mut Level<D>,
    t: &Transfer,
    coarse: &Model<D>,
    coarse_cons: &[u8],
    dofs: &FreeDofs<D>,
) -> CsrMatrix
where
    Dim<D>: Space<D>,
{
    galerkin_probed(fine, t, coarse, coarse_cons, dofs, GALERKIN_REACH)
}

/// [`galerkin`] probed for a coupling of at most `reach` coarse steps.
fn galerkin_probed<const D: usize>(
    fine: &mut Level<D>,
    t: &Transfer,
    coarse: &Model<D>,
    coarse_cons: &[u8],
    dofs: &FreeDofs<D>,
    reach: usize,
) -> CsrMatrix
where
    Dim<D>: Space<D>,
{
    let nf = fine.len();
    let mut xf = vec![[0.0; D]; nf];
    let mut yf = vec![[0.0; D]; nf];
    let fine_cons = fine.cons().to_vec();
    assemble(coarse, reach, dofs, |u, f| {
        xf.iter_mut().for_each(|v| *v = [0.0; D]);
        t.prolong_add(u, &mut xf, &fine_cons);
        fine.apply(&xf, &mut yf);
        t.restrict(&yf, f, coarse_cons);
        // the probe reads forces: K = -d f / d u
        f.iter_mut()
            .for_each(|v| v.iter_mut().for_each(|c| *c = -*c));
    })
}

/// Probes the Galerkin operator of every level between the finest and the
/// coarsest ([`galerkin`]), finest first: each product goes through the
/// level above, which must be in place. The coarsest level's is formed
/// where it is factored ([`CoarseSolve::new`]).
fn probe_galerkin<const D: usize>(levels: &mut [Level<D>], transfers: &[Transfer])
where
    Dim<D>: Space<D>,
{
    for l in 1..levels.len() - 1 {
        let (above, rest) = levels.split_at_mut(l);
        let lvl = &mut rest[0];
        let dofs = lvl.op.dofs().clone();
        let a = galerkin(
            &mut above[l - 1],
            &transfers[l - 1],
            &lvl.model,
            lvl.cons(),
            &dofs,
        );
        lvl.set_matrix(a);
    }
}

/// The matrix of the last level of `levels` on the unknowns `dofs`: its
/// probed stiffness, or with `op` Galerkin its Galerkin operator through the
/// last transfer.
fn coarsest_matrix<const D: usize>(
    levels: &mut [Level<D>],
    transfers: &[Transfer],
    op: CoarseOperator,
    dofs: &FreeDofs<D>,
) -> CsrMatrix
where
    Dim<D>: Space<D>,
{
    let nl = levels.len();
    if op == CoarseOperator::Galerkin && nl >= 2 {
        let (above, last) = levels.split_at_mut(nl - 1);
        let last = &mut last[0];
        galerkin(
            &mut above[nl - 2],
            &transfers[nl - 2],
            &last.model,
            last.cons(),
            dofs,
        )
    } else {
        let last = &mut levels[nl - 1];
        last.op.assemble_on(&last.model, dofs)
    }
}

/// Scratch vectors of one level.
#[derive(Default)]
struct Buffers<const D: usize> {
    b: Vec<Vector<D>>,
    x: Vec<Vector<D>>,
    r: Vec<Vector<D>>,
    d: Vec<Vector<D>>,
    ad: Vec<Vector<D>>,
}

/// The preconditioner of a static solve, with the operator of the finest
/// level (which [`super::krylov::System`] needs too).
pub(crate) struct Hierarchy<const D: usize> {
    pub levels: Vec<Level<D>>,
    transfers: Vec<Transfer>,
    coarse: Option<CoarseSolve<D>>,
    bufs: Vec<Buffers<D>>,
    smoother: Smoother,
    kind: Kind,
    coarse_op: CoarseOperator,
    /// Galerkin coarse operators: iterations of the solves since they were
    /// last probed, and whether to probe them again.
    since_probe: Vec<usize>,
    stale: bool,
}

/// Solves after a probe of the Galerkin coarse operators whose mean
/// iterations are the reference of [`STALE_FACTOR`].
pub const STALE_REFERENCE: usize = 3;
/// The Galerkin coarse operators are probed again for the current bonds
/// when a solve takes more than this many times the reference iterations
/// (`Hierarchy::note_iterations`): kept as the crack grows they cost
/// iterations (beam 53 x 5 x 12: 10.9 per event in the last third of the
/// run against 7.1 in the first), probed every event they cost `5^D D`
/// applications of the level above each time.
pub const STALE_FACTOR: f64 = 1.5;

/// What [`Hierarchy::precondition`] does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Identity,
    Jacobi,
    Multigrid,
}

impl<const D: usize> Hierarchy<D>
where
    Dim<D>: Space<D>,
{
    /// Builds the levels down to at most `coarsest` particles (at least one
    /// coarsening when the finest has more).
    pub fn new(
        fine: Level<D>,
        form: Form,
        kind: Kind,
        smoother: Smoother,
        coarsest: usize,
        coarse_op: CoarseOperator,
    ) -> Result<Self, SolveError> {
        let mut levels = vec![fine];
        let mut transfers = Vec::new();
        let mut coarse = None;
        if kind == Kind::Multigrid {
            loop {
                let last = levels.last().expect("at least the finest level");
                if last.len() <= coarsest || last.model.lattice.counts().iter().all(|&c| c <= 2) {
                    break;
                }
                let (lvl, t) = coarsen(last, form, coarse_op)?;
                levels.push(lvl);
                transfers.push(t);
            }
            let nl = levels.len();
            if coarse_op == CoarseOperator::Galerkin {
                probe_galerkin(&mut levels, &transfers);
            }
            for l in 0..nl - 1 {
                levels[l].estimate_lmax();
            }
            coarse = Some(CoarseSolve::new(&mut levels, &transfers, coarse_op)?);
        }
        let bufs = levels
            .iter()
            .map(|l| {
                let z = vec![[0.0; D]; l.len()];
                Buffers {
                    b: z.clone(),
                    x: z.clone(),
                    r: z.clone(),
                    d: z.clone(),
                    ad: z,
                }
            })
            .collect();
        Ok(Self {
            levels,
            transfers,
            coarse,
            bufs,
            smoother,
            kind,
            coarse_op,
            since_probe: Vec::new(),
            stale: false,
        })
    }

    /// Takes in the iterations of a solve preconditioned by it: with
    /// Galerkin coarse operators, marks them for a new probe at the next
    /// break of bonds when the solve took more than [`STALE_FACTOR`] times
    /// the mean of the first [`STALE_REFERENCE`] solves since the last
    /// probe.
    pub fn note_iterations(&mut self, iterations: usize) {
        if self.coarse_op != CoarseOperator::Galerkin || self.levels.len() < 2 {
            return;
        }
        if self.since_probe.len() >= STALE_REFERENCE {
            let reference = self.since_probe[..STALE_REFERENCE].iter().sum::<usize>() as f64
                / STALE_REFERENCE as f64;
            if iterations as f64 > STALE_FACTOR * reference.max(1.0) {
                self.stale = true;
            }
        }
        self.since_probe.push(iterations);
    }

    /// Breaks the fine bonds `broken` (particle, stencil bond) on the finest
    /// level and every coarse bond the cracks then cut ([`coarse_cuts`]),
    /// level by level; refactors the coarsest level
    /// when its bonds changed. The same hierarchy as one built anew for
    /// the damaged lattice, except for the smoothers' spectral bounds,
    /// which keep the intact lattice's estimate (breaking bonds only
    /// softens the operator; the bound keeps its safety factor).
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the coarsest level cannot be factored.
    ///
    /// With Galerkin coarse operators only the finest level and the
    /// interpolation from the first coarse level follow: the coarse
    /// operators and the factored coarsest level stay those probed last
    /// (re-probing costs `5^D D` applications of the level above), and are
    /// probed again for the current bonds once a solve has taken more than
    /// [`STALE_FACTOR`] times the reference iterations
    /// ([`Hierarchy::note_iterations`]).
    pub fn break_fine_bonds(&mut self, broken: &[(usize, usize)]) -> Result<(), SolveError> {
        let mut now: Vec<(usize, usize)> = broken.to_vec();
        if self.coarse_op == CoarseOperator::Galerkin && self.levels.len() > 1 {
            now.retain(|&(i, k)| self.levels[0].bonds().is_intact(i, k));
            if now.is_empty() {
                return Ok(());
            }
            self.levels[0].break_bonds(&now);
            let (fine, coarse) = self.levels.split_at(1);
            self.transfers[0].follow_cracks(
                &fine[0],
                &coarse[0].model.lattice,
                &near_bonds(&fine[0].model.lattice, &now),
            );
            if self.stale {
                probe_galerkin(&mut self.levels, &self.transfers);
                if let Some(c) = self.coarse.as_mut() {
                    *c = CoarseSolve::new(&mut self.levels, &self.transfers, self.coarse_op)?;
                }
                self.stale = false;
                self.since_probe.clear();
            }
            return Ok(());
        }
        for l in 0..self.levels.len() {
            now.retain(|&(i, k)| self.levels[l].bonds().is_intact(i, k));
            if now.is_empty() {
                return Ok(());
            }
            self.levels[l].break_bonds(&now);
            if l + 1 == self.levels.len() {
                if let Some(c) = self.coarse.as_mut() {
                    *c = CoarseSolve::new(&mut self.levels, &self.transfers, self.coarse_op)?;
                }
                return Ok(());
            }
            let (fine, coarse) = self.levels.split_at(l + 1);
            let (fine, coarse) = (&fine[l], &coarse[0]);
            self.transfers[l].follow_cracks(
                fine,
                &coarse.model.lattice,
                &near_bonds(&fine.model.lattice, &now),
            );
            now = coarse_cuts(fine, &coarse.model.lattice, coarse.bonds(), &now);
        }
        Ok(())
    }

    /// Holds the fine particles `particles` at rest
    /// ([`Operator::hold_at_rest`]): their smoother diagonal becomes zero,
    /// and the coarse correction, which is added only on free components,
    /// leaves them at zero. The coarse levels keep the constraints they
    /// were built with (a piece without bonds to the rest is reached by no
    /// fine residual), except when the finest level is the coarsest: it is
    /// then refactored.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when that refactorisation fails.
    pub fn hold_fine(&mut self, particles: &[usize]) -> Result<(), SolveError> {
        let fine = &mut self.levels[0];
        if !fine.op.hold_at_rest(particles) {
            return Ok(());
        }
        for &i in particles {
            fine.inv_diag[i] = [0.0; D];
        }
        if self.levels.len() == 1 {
            if let Some(c) = self.coarse.as_mut() {
                *c = CoarseSolve::new(&mut self.levels, &self.transfers, self.coarse_op)?;
            }
        }
        Ok(())
    }

    /// Coarse particles the coarsest level pins as parts of pieces its
    /// constraints do not hold ([`CoarseSolve`]); 0 without multigrid.
    pub fn pinned_coarse(&self) -> usize {
        self.coarse.as_ref().map_or(0, |c| c.pinned)
    }

    /// Particles on each level, finest first.
    pub fn sizes(&self) -> Vec<usize> {
        self.levels.iter().map(Level::len).collect()
    }

    pub fn precondition(&mut self, r: &[Vector<D>], z: &mut [Vector<D>]) {
        match self.kind {
            Kind::Identity => z.copy_from_slice(r),
            Kind::Jacobi => self.levels[0].jacobi(r, z),
            Kind::Multigrid => self.vcycle(0, r, z),
        }
    }

    fn vcycle(&mut self, l: usize, b: &[Vector<D>], x: &mut [Vector<D>]) {
        if l + 1 == self.levels.len() {
            if let Some(c) = &self.coarse {
                c.solve(b, x);
            }
            return;
        }
        let mut buf = std::mem::take(&mut self.bufs[l]);
        x.iter_mut().for_each(|v| *v = [0.0; D]);
        self.chebyshev(l, b, x, true, &mut buf);
        // residual, restricted
        self.levels[l].apply(x, &mut buf.r);
        buf.r
            .par_iter_mut()
            .with_min_len(1024)
            .zip(b.par_iter())
            .for_each(|(r, b)| {
                for d in 0..D {
                    r[d] = b[d] - r[d];
                }
            });
        let mut cbuf = std::mem::take(&mut self.bufs[l + 1]);
        self.transfers[l].restrict(&buf.r, &mut cbuf.b, self.levels[l + 1].cons());
        let cb = std::mem::take(&mut cbuf.b);
        let mut cx = std::mem::take(&mut cbuf.x);
        self.bufs[l + 1] = cbuf;
        self.vcycle(l + 1, &cb, &mut cx);
        self.bufs[l + 1].b = cb;
        self.transfers[l].prolong_add(&cx, x, self.levels[l].cons());
        self.bufs[l + 1].x = cx;
        self.chebyshev(l, b, x, false, &mut buf);
        self.bufs[l] = buf;
    }

    /// Chebyshev iteration (Saad, Iterative Methods, Alg. 12.1, with the
    /// Jacobi scaling) on `A x = b` from `x` (zero when `zero_start`).
    fn chebyshev(
        &mut self,
        l: usize,
        b: &[Vector<D>],
        x: &mut [Vector<D>],
        zero_start: bool,
        buf: &mut Buffers<D>,
    ) {
        let level = &mut self.levels[l];
        let lmax = level.lmax;
        let lmin = lmax / CHEBYSHEV_RATIO;
        let theta = 0.5 * (lmax + lmin);
        let delta = 0.5 * (lmax - lmin);
        if zero_start {
            buf.r.copy_from_slice(b);
        } else {
            level.apply(x, &mut buf.r);
            buf.r
                .par_iter_mut()
                .with_min_len(1024)
                .zip(b.par_iter())
                .for_each(|(r, b)| {
                    for d in 0..D {
                        r[d] = b[d] - r[d];
                    }
                });
        }
        level.jacobi(&buf.r, &mut buf.d);
        buf.d
            .iter_mut()
            .for_each(|v| v.iter_mut().for_each(|c| *c /= theta));
        let sigma = theta / delta;
        let mut rho = 1.0 / sigma;
        for k in 0..self.smoother.degree {
            axpy(1.0, &buf.d, x);
            if k + 1 == self.smoother.degree {
                break;
            }
            level.apply(&buf.d, &mut buf.ad);
            axpy(-1.0, &buf.ad, &mut buf.r);
            let rho_new = 1.0 / (2.0 * sigma - rho);
            let (c1, c2) = (rho_new * rho, 2.0 * rho_new / delta);
            let w = &level.inv_diag;
            buf.d
                .par_iter_mut()
                .with_min_len(1024)
                .enumerate()
                .for_each(|(i, d)| {
                    for p in 0..D {
                        d[p] = c1 * d[p] + c2 * w[i][p] * buf.r[i][p];
                    }
                });
            rho = rho_new;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The Galerkin operator probed with [`GALERKIN_REACH`] is the one
    /// probed with a reach that cannot miss a coupling (4 coarse steps), on
    /// both forms and on a Galerkin level's own Galerkin operator, on a
    /// lattice of even counts (every axis has an extrapolated last layer)
    /// with a clamped face: a reach too small would fold two columns of the
    /// product into one probe and the entries would differ.
    #[test]
    fn galerkin_probe_reaches_every_coupling() {
        let a = 0.01;
        let lat = Lattice::new(&LatticeSpec::boxed(a, [10, 6, 8])).unwrap();
        // any positive constants: the probe is linear algebra
        let k = BondStiffness {
            kn1: 2e14,
            kn2: 1e14,
            ks: 3e9,
            kv: 1e10,
            cell_volume: a * a * a,
        };
        let model = Model::new(lat, k);
        let cons: Vec<u8> = (0..model.len())
            .map(|i| if model.lattice.grid(i)[0] == 0 { 7 } else { 0 })
            .collect();
        for form in [Form::Paper, Form::Variational] {
            let bonds = BondState::new(&model.lattice);
            let op = Operator::from_parts(&model, bonds, cons.clone(), form);
            let mut fine = Level::new(model.clone(), op);
            let (mut mid, t0) = coarsen(&fine, form, CoarseOperator::Galerkin).unwrap();
            let dofs = mid.op.dofs().clone();
            let same = |x: &CsrMatrix, y: &CsrMatrix| {
                assert_eq!(x.row_start(), y.row_start(), "{form}: sparsity");
                assert_eq!(x.columns(), y.columns(), "{form}: sparsity");
                let scale = y.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (u, v) in x.values().iter().zip(y.values()) {
                    assert!((u - v).abs() <= 1e-12 * scale, "{form}: {u} against {v}");
                }
            };
            let a1 = galerkin(&mut fine, &t0, &mid.model, mid.cons(), &dofs);
            let wide = galerkin_probed(&mut fine, &t0, &mid.model, mid.cons(), &dofs, 4);
            same(&a1, &wide);
            mid.set_matrix(a1);
            let (low, t1) = coarsen(&mid, form, CoarseOperator::Galerkin).unwrap();
            let dofs = low.op.dofs().clone();
            let a2 = galerkin(&mut mid, &t1, &low.model, low.cons(), &dofs);
            let wide = galerkin_probed(&mut mid, &t1, &low.model, low.cons(), &dofs, 4);
            same(&a2, &wide);
        }
    }
}
