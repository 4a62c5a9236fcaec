//! Spectra of small finite lattices (free surfaces, holes, broken bonds):
//! the Bloch analysis covers only the infinite, intact lattice.

use super::form::TangentialForm;
use super::operator::{flush_tiny, general_eigenvalues, stiffness_matrix, FLUSH};
use super::StabilityError;
use crate::force::Model;
use crate::invalid::{InvalidParameter, Parameter};
use crate::space::{Dim, Space};
use crate::strain::BondState;
use faer::{Mat, Side};

/// What counts as a zero eigenvalue.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiniteParams {
    /// An eigenvalue (or singular value) with modulus at most this fraction
    /// of the largest is a zero mode [-].
    pub zero_tolerance: f64,
}

impl Default for FiniteParams {
    /// `1e-9`: rigid-body eigenvalues come out near `1e-14` of the largest,
    /// the smallest elastic ones of a lattice of a few hundred particles
    /// above `1e-4`.
    fn default() -> Self {
        Self {
            zero_tolerance: 1e-9,
        }
    }
}

/// The spectrum of the full (singular, unconstrained) stiffness of a finite
/// lattice. Eigenvalues are reported normalised as `lambda a^2 / E`
/// (`a` the spacing; `K` is a force density per displacement, of order
/// `E / a^2`).
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Tangential form.
    pub form: TangentialForm,
    /// Degrees of freedom (`D` per particle).
    pub dofs: usize,
    /// Rigid-body modes of a connected body: 3 in 2D, 6 in 3D.
    pub rigid_modes: usize,
    /// `max |K r| / (max |K_ab| |r|)` over the rigid-body fields `r`
    /// (translations, rotations about the centroid) [-]: round-off when
    /// the form does not resist rigid motion.
    pub rigid_residual: f64,
    /// Eigenvalues with `|lambda| <= zero_tolerance * max |lambda|`
    /// (algebraic count).
    pub zero_modes: usize,
    /// Singular values `<= zero_tolerance * sigma_max`: the dimension of
    /// the null space (geometric count).
    pub null_space: usize,
    /// The largest `|lambda| a^2 / E` among the zero modes.
    pub largest_zero: f64,
    /// The smallest real part among the other eigenvalues, `a^2 / E`.
    pub smallest_nonzero: f64,
    /// Nonzero eigenvalues with a negative real part: unstable modes.
    pub negative_modes: usize,
    /// `max |Im lambda| a^2 / E` (zero for a symmetric form).
    pub max_imag: f64,
    /// `max |lambda| a^2 / E`.
    pub largest: f64,
}

impl Spectrum {
    /// Zero modes beyond the rigid-body ones: mechanisms.
    pub fn mechanisms(&self) -> usize {
        self.zero_modes.saturating_sub(self.rigid_modes)
    }
}

/// Eigen-analysis of the dense stiffness of `model` with bond state `bonds`
/// in `form`. `youngs_modulus` (Pa) (the `E` the model was calibrated
/// with) only normalises the output. Symmetric forms use faer's
/// self-adjoint solver; the paper's form its general (complex) eigenvalue
/// solver and an SVD for the null space.
///
/// # Errors
/// [`StabilityError::TooLarge`] beyond [`super::operator::MAX_DENSE_DOFS`]
/// degrees of freedom, [`StabilityError::Invalid`] for a non-positive `E`
/// or a zero tolerance outside `(0, 1)`, [`StabilityError::Eigen`] if the
/// eigen-solver fails.
pub fn spectrum<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    form: TangentialForm,
    youngs_modulus: f64,
    params: &FiniteParams,
) -> Result<Spectrum, StabilityError>
where
    Dim<D>: Space<D>,
{
    InvalidParameter::positive(Parameter::YoungsModulus, youngs_modulus, "Pa")?;
    let tol = params.zero_tolerance;
    if !(tol > 0.0 && tol < 1.0) {
        return Err(InvalidParameter {
            parameter: Parameter::ZeroTolerance,
            value: tol,
            allowed: "a fraction of the largest eigenvalue, 0 < zero_tolerance < 1".into(),
        }
        .into());
    }
    let k = stiffness_matrix(model, bonds, form)?;
    let a = model.lattice.spacing();
    let norm = a * a / youngs_modulus;
    let eig_err = |e: &dyn std::fmt::Debug| StabilityError::Eigen {
        detail: format!("{e:?}"),
    };
    // (re, im) of every eigenvalue, and the singular values
    let (eig, sing): (Vec<(f64, f64)>, Vec<f64>) = if form.is_symmetric() {
        let ev = k
            .self_adjoint_eigenvalues(Side::Lower)
            .map_err(|e| eig_err(&e))?;
        let s = ev.iter().map(|x| x.abs()).collect();
        (ev.into_iter().map(|x| (x, 0.0)).collect(), s)
    } else {
        let mut kf = k.clone();
        flush_tiny(&mut kf, FLUSH);
        let ev = general_eigenvalues(&kf).map_err(|e| eig_err(&e))?;
        let s = kf.singular_values().map_err(|e| eig_err(&e))?;
        // guard against a silent solver failure (see `bloch::Stencil::at`)
        let trace: f64 = (0..k.nrows()).map(|i| k[(i, i)]).sum();
        let sum: f64 = ev.iter().map(|z| z.0).sum();
        let scale: f64 = ev.iter().map(|z| z.0.hypot(z.1)).sum();
        if !(sum - trace).is_finite() || (sum - trace).abs() > 1e-9 * scale {
            return Err(StabilityError::Eigen {
                detail: format!("the eigenvalues sum to {sum:e}, the trace is {trace:e}"),
            });
        }
        (ev, s)
    };
    let modulus = |&(re, im): &(f64, f64)| re.hypot(im);
    let largest = eig.iter().map(modulus).fold(0.0, f64::max);
    let smax = sing.iter().copied().fold(0.0, f64::max);
    let mut zero_modes = 0;
    let mut largest_zero = 0.0f64;
    let mut smallest_nonzero = f64::INFINITY;
    let mut negative_modes = 0;
    let mut max_imag = 0.0f64;
    for e in &eig {
        max_imag = max_imag.max(e.1.abs());
        if modulus(e) <= tol * largest {
            zero_modes += 1;
            largest_zero = largest_zero.max(modulus(e));
        } else {
            smallest_nonzero = smallest_nonzero.min(e.0);
            if e.0 < 0.0 {
                negative_modes += 1;
            }
        }
    }
    let null_space = sing.iter().filter(|&&s| s <= tol * smax).count();
    Ok(Spectrum {
        form,
        dofs: k.nrows(),
        rigid_modes: D * (D + 1) / 2,
        rigid_residual: rigid_residual(model, &k),
        zero_modes,
        null_space,
        largest_zero: largest_zero * norm,
        smallest_nonzero: smallest_nonzero * norm,
        negative_modes,
        max_imag: max_imag * norm,
        largest: largest * norm,
    })
}

/// `max |K r| / (max |K_ab| |r|)` over translations and rotations about
/// the centroid.
fn rigid_residual<const D: usize>(model: &Model<D>, k: &Mat<f64>) -> f64
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let n = lat.len();
    let mut c = [0.0; D];
    for i in 0..n {
        let x = lat.position(i);
        for d in 0..D {
            c[d] += x[d] / n as f64;
        }
    }
    let mut fields: Vec<Vec<f64>> = Vec::new();
    for d in 0..D {
        let mut r = vec![0.0; n * D];
        for i in 0..n {
            r[i * D + d] = 1.0;
        }
        fields.push(r);
    }
    for p in 0..D {
        for q in (p + 1)..D {
            let mut r = vec![0.0; n * D];
            for i in 0..n {
                let x = lat.position(i);
                r[i * D + p] = -(x[q] - c[q]);
                r[i * D + q] = x[p] - c[p];
            }
            fields.push(r);
        }
    }
    let kmax = (0..k.nrows())
        .flat_map(|i| (0..k.ncols()).map(move |j| (i, j)))
        .fold(0.0f64, |m, (i, j)| m.max(k[(i, j)].abs()));
    let mut worst = 0.0f64;
    for r in &fields {
        let rn = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        for i in 0..k.nrows() {
            let s: f64 = (0..k.ncols()).map(|j| k[(i, j)] * r[j]).sum();
            worst = worst.max(s.abs() / (kmax * rn));
        }
    }
    worst
}
