//! Bloch-wave analysis of the infinite lattice: the stencil of one interior
//! particle, its symbol `K(q)`, a scan of the Brillouin zone and sweeps over
//! Poisson's ratio. Conventions and the stability criterion are in the
//! [module docs](super).

use super::form::{TangentialForm, Verdict};
use super::operator::{flush_tiny, stiffness_matrix, FLUSH};
use super::StabilityError;
use crate::force::Model;
use crate::invalid::{InvalidParameter, Parameter};
use crate::lattice::{Lattice, LatticeSpec};
use crate::material::{calibrate, BondModel, Elastic, Section};
use crate::space::{Dim, Space, Tensor, Vector};
use crate::strain::BondState;
use faer::{c64, Mat, Side};
use std::f64::consts::PI;
use std::fmt;

/// Half-width of the block the stencil is read from: the variational
/// stiffness couples particles up to three grid steps apart on every axis
/// (`u_m` enters the strain of `m`'s neighbours, which enter bonds to
/// their neighbours, whose strains read their neighbours); the paper's form
/// reaches two, the pairwise spring one. A block of `7^D` particles makes
/// the centre particle's row complete for all three.
const HALF: usize = 3;

/// Compass searches started from the lowest samples.
const REFINE_STARTS: usize = 4;

/// `|ratio|` at or below this counts as zero (a mechanism): [`Verdict::Marginal`].
pub const MARGINAL_RATIO: f64 = 1e-9;

/// The infinite-lattice stiffness stencil of one particle, for `E = 1 Pa`
/// and spacing `a = 1 m`: `K(q) = sum_m K_(0 m) exp(i q . (x_m - x_0))`.
/// Entries scale as `E / a^2`, so the numbers are the dimensionless
/// `K_(0 m) a^2 / E`, and `q` is the dimensionless `q a`.
#[derive(Debug, Clone)]
pub struct Stencil<const D: usize> {
    /// Form of the tangential term.
    pub form: TangentialForm,
    /// `x_m - x_0` in grid steps.
    pub offsets: Vec<[i32; D]>,
    /// `K_(0 m) a^2 / E` [-], row: force component on the centre particle,
    /// column: displacement component of particle `m`.
    pub blocks: Vec<Tensor<D>>,
    /// `max |sum_m K_(0 m)| / max |K_(0 m)|` [-]: zero for a stencil that
    /// does not resist translation (round-off only).
    pub translation_residual: f64,
}

impl<const D: usize> Stencil<D>
where
    Dim<D>: Space<D>,
{
    /// The stencil of `form` for Poisson's ratio `nu` in `section`
    /// (its thickness is irrelevant: `K` does not depend on it), read from
    /// the centre row of the dense stiffness of a full `7^D` block.
    ///
    /// # Errors
    /// [`StabilityError::Material`] when `nu` is outside the calibration's
    /// range (3D `-1/2 < nu < 1/2`, 2D `-1 < nu < 1/2`) or the section does
    /// not fit `D`.
    pub fn new(section: Section, nu: f64, form: TangentialForm) -> Result<Self, StabilityError> {
        Self::with_bonds(section, nu, BondModel::Nlbm, form)
    }

    /// [`Stencil::new`] for the lattice of `bonds` (the interactions and
    /// calibration of [`BondModel`]).
    ///
    /// # Errors
    /// As [`Stencil::new`].
    pub fn with_bonds(
        section: Section,
        nu: f64,
        bonds: BondModel,
        form: TangentialForm,
    ) -> Result<Self, StabilityError> {
        let elastic = unit_elastic(nu);
        let k = calibrate::<D>(&elastic, section, 1.0, bonds)?;
        let lattice = Lattice::new(&LatticeSpec::boxed(1.0, [2 * HALF + 1; D]))?;
        let centre = lattice
            .particle_at([HALF; D])
            .ok_or(StabilityError::Internal("the block has no centre particle"))?;
        let model = Model::new(lattice, k);
        let bonds = BondState::new(&model.lattice);
        let kmat = stiffness_matrix(&model, &bonds, form)?;
        let mut offsets = Vec::new();
        let mut blocks = Vec::new();
        let mut scale = 0.0f64;
        let mut sum = [[0.0; D]; D];
        for m in 0..model.len() {
            let mut b = [[0.0; D]; D];
            for r in 0..D {
                for c in 0..D {
                    b[r][c] = kmat[(centre * D + r, m * D + c)];
                }
            }
            if b.iter().flatten().all(|&x| x == 0.0) {
                continue;
            }
            let g = model.lattice.grid(m);
            offsets.push(std::array::from_fn(|d| g[d] as i32 - HALF as i32));
            for r in 0..D {
                for c in 0..D {
                    scale = scale.max(b[r][c].abs());
                    sum[r][c] += b[r][c];
                }
            }
            blocks.push(b);
        }
        let residual = sum.iter().flatten().fold(0.0f64, |a, &x| a.max(x.abs()));
        Ok(Self {
            form,
            offsets,
            blocks,
            translation_residual: if scale > 0.0 { residual / scale } else { 0.0 },
        })
    }

    /// The symbol `K(q) a^2 / E` [-] at the dimensionless wave vector
    /// `q a`, as `sum_m K_(0 m) (exp(i q . (x_m - x_0)) - 1)`: the `- 1`
    /// removes the (round-off) translation residual and keeps long waves
    /// accurate (`exp(i t) - 1 = -2 sin^2(t/2) + i sin t`, no cancellation).
    pub fn symbol(&self, q: &Vector<D>) -> [[c64; D]; D] {
        let mut k = [[c64::new(0.0, 0.0); D]; D];
        for (o, b) in self.offsets.iter().zip(&self.blocks) {
            let theta: f64 = (0..D).map(|d| q[d] * f64::from(o[d])).sum();
            let h = (0.5 * theta).sin();
            let z = c64::new(-2.0 * h * h, theta.sin());
            for r in 0..D {
                for c in 0..D {
                    k[r][c] += z * b[r][c];
                }
            }
        }
        k
    }

    /// Stability measures of the single wave vector `q a` (nonzero).
    ///
    /// The eigenvalues are taken from the real `2D x 2D` embedding
    /// `[[Re K, -Im K], [Im K, Re K]]`, whose spectrum is that of `K(q)` and
    /// its conjugate (same real parts and `|Im|`), with faer's real
    /// solvers: faer 0.24.4's complex `eigenvalues()` returns all zeros for
    /// some nearly diagonal 3 x 3 matrices (seen here at
    /// `q a = (-pi/8, -pi, -pi)` on the pairwise stencil), and the real
    /// solver does the same when entries near `1e-33` of the largest are
    /// present, so those are flushed to zero first
    /// ([`super::operator`]). The sum of the eigenvalues is checked against
    /// the trace.
    ///
    /// # Errors
    /// [`StabilityError::Eigen`] if an eigenproblem fails or its
    /// eigenvalues do not sum to the trace.
    pub fn at(&self, q: &Vector<D>) -> Result<WaveMeasure, StabilityError> {
        let k = self.symbol(q);
        let q2: f64 = q.iter().map(|x| x * x).sum();
        let fail = |what: String| StabilityError::Eigen {
            detail: format!("{what} at q a = {q:?}"),
        };
        let embed = |re: &dyn Fn(usize, usize) -> f64, im: &dyn Fn(usize, usize) -> f64| {
            Mat::<f64>::from_fn(2 * D, 2 * D, |r, c| match (r < D, c < D) {
                (true, true) => re(r, c),
                (false, false) => re(r - D, c - D),
                (true, false) => -im(r, c - D),
                (false, true) => im(r - D, c),
            })
        };
        let mut m = embed(&|r, c| k[r][c].re, &|r, c| k[r][c].im);
        flush_tiny(&mut m, FLUSH);
        let ev = m.eigenvalues().map_err(|e| fail(format!("{e:?}")))?;
        let trace: f64 = (0..D).map(|d| 2.0 * k[d][d].re).sum();
        let sum: f64 = ev.iter().map(|z| z.re).sum();
        let scale: f64 = ev.iter().map(|z| z.re.hypot(z.im)).sum::<f64>() + trace.abs();
        if !(sum - trace).is_finite() || (sum - trace).abs() > 1e-10 * scale.max(f64::MIN_POSITIVE)
        {
            return Err(fail(format!(
                "eigenvalues {ev:?} sum to {sum:e}, the trace is {trace:e}"
            )));
        }
        let min_re = ev.iter().map(|z| z.re).fold(f64::INFINITY, f64::min);
        let max_im = ev.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
        // Hermitian part H = (K + K^H)/2: Re H symmetric, Im H antisymmetric
        let h = embed(&|r, c| 0.5 * (k[r][c].re + k[c][r].re), &|r, c| {
            0.5 * (k[r][c].im - k[c][r].im)
        });
        let hev = h
            .self_adjoint_eigenvalues(Side::Lower)
            .map_err(|e| fail(format!("{e:?}")))?;
        let min_h = hev.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(WaveMeasure {
            ratio: min_re / q2,
            hermitian_ratio: min_h / q2,
            imag_ratio: max_im / q2,
        })
    }
}

fn unit_elastic(nu: f64) -> Elastic {
    Elastic {
        youngs_modulus: 1.0,
        poisson_ratio: nu,
        density: 1.0,
    }
}

/// The three normalised measures at one wave vector, each divided by
/// `E |q|^2` (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveMeasure {
    /// `min Re lambda(K(q)) / (E |q|^2)`: the stability measure.
    pub ratio: f64,
    /// `lambda_min((K + K^H)/2) / (E |q|^2)`: coercivity (sufficient for
    /// stability; equal to `ratio` for a symmetric form).
    pub hermitian_ratio: f64,
    /// `max |Im lambda(K(q))| / (E |q|^2)`: zero for a symmetric form.
    pub imag_ratio: f64,
}

/// How the Brillouin zone is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlochParams {
    /// Points per axis of the regular grid over the zone
    /// `[-pi/a, pi/a)^D` (even, so that the grid holds `q = 0` (skipped),
    /// the zone faces, edges and corners).
    pub grid: usize,
    /// Rays from the zone boundary towards `q = 0` along the 2D 4 / 3D 13
    /// lattice directions `(0|±1, ...)`, at `q a = pi 2^-s v`,
    /// `s = 0..=ray_halvings`: the long waves.
    pub ray_halvings: usize,
    /// Refine the grid minimum by a compass search (to `1e-7` in `q a`).
    pub refine: bool,
}

impl Default for BlochParams {
    /// 16 points per axis, 12 halvings (down to `q a = 7.7e-4`), refined.
    fn default() -> Self {
        Self {
            grid: 16,
            ray_halvings: 12,
            refine: true,
        }
    }
}

impl BlochParams {
    fn validate(&self, d: usize) -> Result<(), InvalidParameter> {
        let max_grid = if d == 3 { 64 } else { 512 };
        if self.grid < 2 || self.grid % 2 != 0 || self.grid > max_grid {
            return Err(InvalidParameter {
                parameter: Parameter::Grid,
                value: self.grid as f64,
                allowed: format!(
                    "an even number of points per axis from 2 to {max_grid} (in {d}D)"
                ),
            });
        }
        if self.ray_halvings > 30 {
            return Err(InvalidParameter {
                parameter: Parameter::RayHalvings,
                value: self.ray_halvings as f64,
                allowed: "0 to 30 (q a = pi 2^-30 is already round-off dominated)".into(),
            });
        }
        Ok(())
    }
}

/// Outcome of the zone scan for one form, section and `nu`. Wave vectors
/// are the dimensionless `q a`, components in `[-pi, pi]`; ratios are
/// `lambda / (E |q|^2)` (dimensionless; see the [module docs](super)).
#[derive(Debug, Clone, PartialEq)]
pub struct BlochResult<const D: usize> {
    /// Tangential form.
    pub form: TangentialForm,
    /// Section name (`solid`, `plane stress`, `plane strain`).
    pub section: &'static str,
    /// Poisson's ratio [-].
    pub poisson_ratio: f64,
    /// Minimum over the sampled zone of `min Re lambda(K(q)) / (E |q|^2)`.
    pub min_ratio: f64,
    /// Where it occurs (`q a`).
    pub q_min: Vector<D>,
    /// Minimum of the Hermitian part's `lambda_min / (E |q|^2)` (grid and
    /// rays, not refined).
    pub min_hermitian_ratio: f64,
    /// Where it occurs (`q a`).
    pub q_min_hermitian: Vector<D>,
    /// Maximum of `max |Im lambda| / (E |q|^2)` over the sampled zone.
    pub max_imag_ratio: f64,
    /// Minimum of the ratio over the rays at their shortest wave vector
    /// (`|q a| = pi 2^-ray_halvings` times the ray's length).
    pub long_wave_ratio: f64,
    /// The continuum's `min(mu, lambda + 2 mu) / E` (plane stress
    /// `lambda*`), the exact long-wave limit of a consistent lattice.
    pub continuum_ratio: f64,
    /// Stable, marginal or unstable.
    pub verdict: Verdict,
}

impl<const D: usize> fmt::Display for BlochResult<D> {
    /// One row of [`table`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let q: Vec<String> = self
            .q_min
            .iter()
            .map(|x| format!("{:.3}", x / PI))
            .collect();
        write!(
            f,
            "{:<12} {:<13} {:>7.4} {:>11.3e} {:<22} {:>11.3e} {:>9.3e} {:>9.5} {:>9.5} {}",
            self.form.name(),
            self.section,
            self.poisson_ratio,
            self.min_ratio,
            format!("({})", q.join(", ")),
            self.min_hermitian_ratio,
            self.max_imag_ratio,
            self.long_wave_ratio,
            self.continuum_ratio,
            self.verdict
        )
    }
}

/// A fixed-width text table of sweep rows, with a header.
pub fn table<const D: usize>(rows: &[BlochResult<D>]) -> String {
    let mut s = format!(
        "{:<12} {:<13} {:>7} {:>11} {:<22} {:>11} {:>9} {:>9} {:>9} verdict\n",
        "form",
        "section",
        "nu",
        "min ratio",
        "at q a / pi",
        "min herm",
        "max imag",
        "long wave",
        "continuum"
    );
    for r in rows {
        s.push_str(&r.to_string());
        s.push('\n');
    }
    s
}

/// The continuum acoustic tensor divided by `E`: `A(q)/E` with
/// `A_ik = C_ijkl q_j q_l = mu |q|^2 delta_ik + (lambda + mu) q_i q_k`
/// (plane stress: `lambda* = E nu / (1 - nu^2)`), `q` in 1/m, result in
/// 1/m^2. The lattice symbol `K(q)` [N/m^4] tends to `A(q)` [Pa/m^2]
/// as `q a -> 0` (module docs).
///
/// # Errors
/// [`StabilityError::Material`] when `nu` or the section is invalid for `D`
/// (the calibration's ranges).
pub fn acoustic_tensor<const D: usize>(
    section: Section,
    nu: f64,
    q: &Vector<D>,
) -> Result<Tensor<D>, StabilityError>
where
    Dim<D>: Space<D>,
{
    calibrate::<D>(&unit_elastic(nu), section, 1.0, BondModel::Nlbm)?;
    let (lambda, mu) = lame(section, nu);
    let q2: f64 = q.iter().map(|x| x * x).sum();
    Ok(std::array::from_fn(|i| {
        std::array::from_fn(|k| {
            let d = if i == k { 1.0 } else { 0.0 };
            mu * q2 * d + (lambda + mu) * q[i] * q[k]
        })
    }))
}

/// `(lambda, mu) / E` of the section (plane stress: `lambda*`).
fn lame(section: Section, nu: f64) -> (f64, f64) {
    let mu = 1.0 / (2.0 * (1.0 + nu));
    let lambda = match section {
        Section::PlaneStress { .. } => nu / (1.0 - nu * nu),
        _ => nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    };
    (lambda, mu)
}

/// The lattice directions of the long-wave rays, one per `±` pair.
fn ray_directions<const D: usize>() -> Vec<Vector<D>> {
    let mut out = Vec::new();
    for code in 0..3usize.pow(D as u32) {
        let v: Vector<D> = std::array::from_fn(|d| (code / 3usize.pow(d as u32) % 3) as f64 - 1.0);
        let first = v.iter().find(|&&x| x != 0.0);
        if first.is_some_and(|&x| x > 0.0) {
            out.push(v);
        }
    }
    out
}

/// Scans the Brillouin zone of `form` at Poisson's ratio `nu` in `section`.
///
/// # Errors
/// [`StabilityError::Material`] for an invalid `nu` or section,
/// [`StabilityError::Invalid`] for invalid sampling parameters,
/// [`StabilityError::Eigen`] if an eigenproblem fails.
pub fn bloch<const D: usize>(
    section: Section,
    nu: f64,
    form: TangentialForm,
    params: &BlochParams,
) -> Result<BlochResult<D>, StabilityError>
where
    Dim<D>: Space<D>,
{
    bloch_with_bonds(section, nu, BondModel::Nlbm, form, params)
}

/// [`bloch`] for the lattice of `bonds`.
///
/// # Errors
/// As [`bloch`].
pub fn bloch_with_bonds<const D: usize>(
    section: Section,
    nu: f64,
    bonds: BondModel,
    form: TangentialForm,
    params: &BlochParams,
) -> Result<BlochResult<D>, StabilityError>
where
    Dim<D>: Space<D>,
{
    params.validate(D)?;
    let stencil = Stencil::<D>::with_bonds(section, nu, bonds, form)?;
    scan(&stencil, section, nu, params)
}

/// [`bloch`] on a given stencil.
fn scan<const D: usize>(
    stencil: &Stencil<D>,
    section: Section,
    nu: f64,
    params: &BlochParams,
) -> Result<BlochResult<D>, StabilityError>
where
    Dim<D>: Space<D>,
{
    let mut samples: Vec<(f64, Vector<D>)> = Vec::new();
    let mut best_h = (f64::INFINITY, [0.0; D]);
    let mut max_imag = 0.0f64;
    let mut visit = |q: Vector<D>| -> Result<WaveMeasure, StabilityError> {
        let w = stencil.at(&q)?;
        samples.push((w.ratio, q));
        if w.hermitian_ratio < best_h.0 {
            best_h = (w.hermitian_ratio, q);
        }
        max_imag = max_imag.max(w.imag_ratio);
        Ok(w)
    };
    let n = params.grid;
    for idx in 0..n.pow(D as u32) {
        let q: Vector<D> = std::array::from_fn(|d| {
            let k = idx / n.pow(d as u32) % n;
            PI * (2.0 * k as f64 / n as f64 - 1.0)
        });
        if q.iter().all(|&x| x == 0.0) {
            continue;
        }
        visit(q)?;
    }
    let mut long_wave = f64::INFINITY;
    let smallest = PI * 0.5f64.powi(params.ray_halvings as i32);
    for v in ray_directions::<D>() {
        for s in 0..=params.ray_halvings {
            let h = PI * 0.5f64.powi(s as i32);
            let w = visit(std::array::from_fn(|d| h * v[d]))?;
            if h == smallest {
                long_wave = long_wave.min(w.ratio);
            }
        }
    }
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = samples[0];
    if params.refine {
        // from the lowest few samples, in case the lowest sits in a shallower
        // basin than a neighbour between grid points
        for &start in samples.iter().take(REFINE_STARTS) {
            let r = compass_min(stencil, start, PI / n as f64, 0.5 * smallest)?;
            if r.0 < best.0 {
                best = r;
            }
        }
    }
    let (lambda, mu) = lame(section, nu);
    Ok(BlochResult {
        form: stencil.form,
        section: section.name(),
        poisson_ratio: nu,
        min_ratio: best.0,
        q_min: best.1,
        min_hermitian_ratio: best_h.0,
        q_min_hermitian: best_h.1,
        max_imag_ratio: max_imag,
        long_wave_ratio: long_wave,
        continuum_ratio: mu.min(lambda + 2.0 * mu),
        verdict: Verdict::of(best.0, MARGINAL_RATIO),
    })
}

/// Compass search for the minimum of the stability ratio from `start`,
/// steps from `step` down to 1e-7, staying in the zone and off `|q a| <
/// floor`.
fn compass_min<const D: usize>(
    stencil: &Stencil<D>,
    start: (f64, Vector<D>),
    step: f64,
    floor: f64,
) -> Result<(f64, Vector<D>), StabilityError>
where
    Dim<D>: Space<D>,
{
    let (mut f, mut q) = start;
    let mut h = step;
    while h > 1e-7 {
        let mut moved = false;
        for d in 0..D {
            for s in [-1.0, 1.0] {
                let mut c = q;
                c[d] = (c[d] + s * h).clamp(-PI, PI);
                let norm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
                if c == q || norm < floor {
                    continue;
                }
                let w = stencil.at(&c)?;
                if w.ratio < f {
                    f = w.ratio;
                    q = c;
                    moved = true;
                }
            }
        }
        if !moved {
            h *= 0.5;
        }
    }
    Ok((f, q))
}

/// [`bloch`] for every `nu` in `nus`, in order: a table of the form's
/// stability against Poisson's ratio (print it with [`table`]).
///
/// # Errors
/// As [`bloch`], for the first `nu` that fails.
pub fn sweep<const D: usize>(
    section: Section,
    form: TangentialForm,
    nus: &[f64],
    params: &BlochParams,
) -> Result<Vec<BlochResult<D>>, StabilityError>
where
    Dim<D>: Space<D>,
{
    nus.iter()
        .map(|&nu| bloch::<D>(section, nu, form, params))
        .collect()
}

/// Locates by bisection the Poisson's ratio at which the form's minimum
/// ratio changes sign between `stable_nu` (ratio > 0) and `unstable_nu`
/// (ratio <= 0), to within `tolerance` [-]; returns the midpoint of the
/// last bracket.
///
/// # Errors
/// [`StabilityError::NoBracket`] when the ends do not have those signs,
/// [`StabilityError::Invalid`] for a tolerance that is not a positive
/// number, and the errors of [`bloch`].
pub fn threshold<const D: usize>(
    section: Section,
    form: TangentialForm,
    stable_nu: f64,
    unstable_nu: f64,
    tolerance: f64,
    params: &BlochParams,
) -> Result<f64, StabilityError>
where
    Dim<D>: Space<D>,
{
    InvalidParameter::positive(Parameter::BlochTolerance, tolerance, "-")?;
    let ratio = |nu: f64| bloch::<D>(section, nu, form, params).map(|r| r.min_ratio);
    let (rs, ru) = (ratio(stable_nu)?, ratio(unstable_nu)?);
    if !(rs > 0.0 && ru <= 0.0) {
        return Err(StabilityError::NoBracket {
            stable_nu,
            stable_ratio: rs,
            unstable_nu,
            unstable_ratio: ru,
        });
    }
    let (mut s, mut u) = (stable_nu, unstable_nu);
    while (u - s).abs() > tolerance {
        let mid = 0.5 * (s + u);
        if ratio(mid)? > 0.0 {
            s = mid;
        } else {
            u = mid;
        }
    }
    Ok(0.5 * (s + u))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_cover_the_lattice_directions_once() {
        // one of each +- pair of the (0|+-1)^D directions
        assert_eq!(ray_directions::<2>().len(), 4);
        assert_eq!(ray_directions::<3>().len(), 13);
    }

    #[test]
    fn symbol_vanishes_at_zero_and_is_periodic() {
        let s = Stencil::<2>::new(
            Section::PlaneStress { thickness: 1.0 },
            0.2,
            TangentialForm::Paper,
        )
        .unwrap();
        let z = s.symbol(&[0.0, 0.0]);
        assert!(z.iter().flatten().all(|c| c.norm() == 0.0));
        let (a, b) = (s.symbol(&[0.3, -1.1]), s.symbol(&[0.3 + 2.0 * PI, -1.1]));
        for r in 0..2 {
            for c in 0..2 {
                assert!((a[r][c] - b[r][c]).norm() < 1e-13 * a[r][c].norm().max(1.0));
            }
        }
    }

    #[test]
    fn verdicts() {
        assert_eq!(Verdict::of(1e-3, 1e-9), Verdict::Stable);
        assert_eq!(Verdict::of(-1e-12, 1e-9), Verdict::Marginal);
        assert_eq!(Verdict::of(-1e-3, 1e-9), Verdict::Unstable);
    }
}
