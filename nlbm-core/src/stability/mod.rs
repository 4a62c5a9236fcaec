//! Linear stability of the lattice: Bloch-wave analysis of the infinite
//! lattice ([`mod@bloch`]) and eigen-analysis of small finite lattices
//! ([`finite`]), for three forms of the tangential interaction
//! ([`TangentialForm`]). Model notes, "Stability".
//!
//! # The three tangential forms
//!
//! All three share the normal bonds `kn dl^2 / 2`, `dl = n . (u_j - u_i)`,
//! and the calibrated constants of [`crate::material::calibrate`] (`ks` in
//! the 3D form `ks |t|^2 / 2` in every dimension, so the 2D `ks` is twice
//! the paper's). For bond `(i, j)` with direction `n`, length `l0` and
//! `du = u_j - u_i`:
//!
//! - [`TangentialForm::Paper`]: the force kernel as implemented
//!   ([`crate::force`]): force density on `i` is `V sum_j (kn dl n + ks t /
//!   l0)` with `t = P_n eps_b n`, `P_n = I - n n^T`, `eps_b` the mean of the
//!   two particles' least-squares strains. Its stiffness `K = -df/du` is
//!   read by probing the kernel ([`crate::solver::stiffness`]); it is not
//!   symmetric (the pair force is not the gradient of the bond energy).
//! - [`TangentialForm::Variational`]: the Hessian of the lattice energy
//!   `E(u) = sum_i V W_i(u)`, `W_i` the energy density of
//!   [`crate::force::Model::energy_density`] (`1/2 sum_j (kn dl^2 + ks
//!   |t|^2)/2 V`, same least-squares strains), divided by `V`. Symmetric;
//!   its forces are the exact gradient of the energy the paper calibrates.
//! - [`TangentialForm::Pairwise`]: a plain shear spring on the relative
//!   displacement, energy per bond `V^2 (kn dl^2 + ks |du_perp|^2 /
//!   l0^2) / 2`, `du_perp = P_n du`, force density on `i`
//!   `V sum_j (kn dl n + ks du_perp / l0^2)`. For a homogeneous *symmetric*
//!   displacement gradient `du_perp / l0 = t`, so it has the same energy and
//!   the same `ks`; it is not rotation invariant (a rigid rotation shears
//!   every bond), which is why its long-wave moduli are wrong.
//!
//! # Units and normalisation
//!
//! Stiffnesses are force density per unit displacement [N/m^4], as
//! [`crate::solver::stiffness`]: row `(i, r)` is the force density
//! component `r` on particle `i` (N/m^3, the kernel's `V sum_j f_ij`
//! carries the partner volume), column `(m, c)` a unit displacement (m). The
//! energy forms' Hessian of the total energy [N/m] is divided by the
//! particle volume `V` (uniform) to be in the same units. The dynamics is
//! `rho u'' = -K u`: the eigenvalues of `K / rho` are squared frequencies.
//!
//! The symbol of the infinite lattice is
//! `K(q) = sum_m K_(0 m) exp(i q . (x_m - x_0))` [N/m^4] (`D x D`,
//! complex in general). For a plane wave `u_m = u^ exp(i q . x_m)` the force
//! density at `x_0` is `-K(q) u^ exp(i q . x_0)`; the continuum's is
//! `div sigma = -A(q) u^ exp(i q . x)` with the acoustic tensor
//! `A_ik(q) = C_ijkl q_j q_l = mu |q|^2 delta_ik + (lambda + mu) q_i q_k`
//! (plane stress: `lambda* = E nu / (1 - nu^2)`; plane strain and 3D:
//! `lambda = E nu / ((1 + nu)(1 - 2 nu))`; `mu = E / (2 (1 + nu))`). So a
//! lattice consistent with the continuum has `K(q) = A(q) (1 + O((q a)^2))`
//! with no further volume factor: `V` is already inside `K` (2D: `V = a^2
//! h` cancels `h` in the 2D constants, so `K` does not depend on the
//! thickness). [`bloch::acoustic_tensor`] returns `A(q) / E`.
//!
//! The reported measure is `lambda(K(q)) / (E |q|^2)`, dimensionless,
//! independent of `E` and of the spacing `a` (the model notes write it
//! `lambda / (E |q a|^2)` with `K` in units of `E / a^2`: the same
//! number). Its long-wave limit is `min(mu, lambda + 2 mu) / E` for a
//! consistent lattice ([`bloch::BlochResult::continuum_ratio`]). Wave
//! vectors are reported as `q a`, the zone is `[-pi, pi]^D`.
//!
//! # Stability of a non-symmetric operator
//!
//! A Bloch mode `u = phi exp(s t)` of the damped dynamics that dynamic
//! relaxation integrates, `u'' + c u' + K u / rho = 0` (`rho` the
//! fictitious density, `c >= 0` the damping), needs
//! `s^2 + c s + lambda / rho = 0` for an eigenvalue `lambda` of `K(q)`.
//! With `s = i w` on the boundary of stability, `w = -Im(lambda) /(rho c)`
//! and `w^2 = Re(lambda) / rho`, so all modes decay iff
//! `Re(lambda) > 0` and `Im(lambda)^2 < c^2 rho Re(lambda)` for every
//! eigenvalue. Hence:
//!
//! - `Re(lambda) > 0` for every `q` is **necessary** for any damped
//!   relaxation (and for the equilibrium to be an attractor of any
//!   gradient-like iteration `u <- u - tau (K u - b)` with small `tau`):
//!   an eigenvalue with `Re(lambda) < 0` grows whatever the damping. This is
//!   the measure used: `min over q of min Re(lambda(K(q))) / (E |q|^2)`.
//! - With enough damping it is also sufficient; without damping (`c = 0`) a
//!   complex `lambda` gives `Re(s) > 0` (flutter), so undamped dynamics needs
//!   real positive eigenvalues. [`bloch::BlochResult::max_imag_ratio`] reports
//!   how far the paper's form is from that.
//! - The Hermitian part `(K + K^H)/2` positive definite (coercivity) implies
//!   `Re(lambda) > 0` (`Re(lambda) = Re(v^H K v) >= lambda_min(H)` for a unit
//!   eigenvector `v`), but is only sufficient: the paper's form has no
//!   energy, so `u . K u` is not an energy and its sign proves nothing on its
//!   own. It is reported as a conservative second measure
//!   ([`bloch::BlochResult::min_hermitian_ratio`]). For the symmetric forms
//!   the two measures coincide.
//!
//! For the finite lattices the same criterion is applied to the eigenvalues
//! of the assembled matrix ([`finite::spectrum`]), after counting the
//! rigid-body zero modes.
//!
//! # Results (asserted in `tests/stability.rs`; table: `stability_table` example)
//!
//! Infinite lattice, min over the zone of `min Re lambda / (E |q|^2)`:
//!
//! | form | 3D | plane strain | plane stress |
//! |---|---|---|---|
//! | variational | stable on (-0.5, 0.5); mechanism at -0.5: the minimum is `2 (1 + 2 nu) / (3 pi^2 (1 + nu)(1 - 2 nu))` at `q a = (pi, 0, 0)` (only `kn2` acts) | stable, -0.99..0.49 | stable, -0.99..0.49 |
//! | paper | as variational (same minimum; `K(q)` real, non-symmetric, real eigenvalues) | stable | unstable below nu = -0.8777 (short waves, `q a ~ (pi, 0.53 pi)`) |
//! | pairwise | unstable above nu = 0.3182 (short waves first) | unstable above 1/3 (long waves) | stable; long-wave tensor off by `|1 - 3 nu| / 2` |
//!
//! Finite lattices (free surfaces, holes, cracks), which the Bloch analysis
//! does not cover:
//!
//! - 3 (2D) / 6 (3D) rigid-body zero modes and nothing else for the
//!   variational and paper forms at moderate `nu`; the pairwise spring has
//!   only the `D` translations (it resists rotation).
//! - Free surfaces destabilise the variational and paper forms at high `nu`
//!   (surface modes, `ks < 0`): 3D cubes from nu ~ 0.445 (paper 0.431),
//!   thin plates and bars from ~0.39-0.41; plane strain from ~0.46; plane
//!   stress stays stable to 0.499.
//! - The pairwise spring fails on any free body once `ks < 0` (nu > 1/4 in
//!   3D and plane strain, 1/3 in plane stress): a rigid rotation then has
//!   negative energy.
//! - The paper's form is unstable on a thin ring (6x6 section, hole of
//!   radius 1.6 a on a cell corner, 2-4 layers) even at nu = 0, where the
//!   variational form is stable: non-symmetric boundary rows. Its
//!   finite-lattice eigenvalues are complex, so undamped dynamics flutters.
//!
//! # Toward nu = 1/2
//!
//! The normal bonds of the cubic (square) lattice give a Cauchy solid,
//! `lambda = mu` (nu = 1/4; plane stress 1/3), and a tangential term of
//! positive `ks` adds more to `mu` than to `lambda`: above the Cauchy value
//! the NLBM needs `ks < 0`, and the finite-lattice instabilities above are
//! that negative term at free surfaces. The surface correction of
//! [`crate::surface`] moves the thresholds little (first negative
//! eigenvalue with line-end factors: paper form 0.40-0.43 in 3D, 0.49 in
//! plane strain; variational 0.43-0.47 and 0.48-0.49; small cubes, plates,
//! bars, holes and cracks). Within the NLBM's bonds there is no cure: a
//! tangential term of either sign is a square times `ks`.
//!
//! [`crate::material::BondModel::NlbmDilatation`] replaces the negative
//! `ks` by a dilatation term `kv (tr eps_i)^2 / 2` of the non-local strain
//! with `kv = lambda - mu >= 0`, on the classical lattice's normal bonds
//! (for `nu` above the Cauchy value; the NLBM below it). Its energy is a
//! sum of squares with positive coefficients, so no lattice can have a
//! negative eigenvalue; measured: no negative eigenvalue from 0.3 to 0.499
//! on any small free lattice (3D and plane strain, with and without holes,
//! cracks and surface factors), smallest nonzero `lambda a^2 / E` 0.003 to
//! 0.1 at 0.49, and a stable Bloch analysis whose long waves are the
//! continuum's (`tests/stability.rs`; `cargo run --release -p nlbm-core
//! --example surface_stability`). Its paper and variational kernels are
//! the same operator (no tangential bond; the dilatation force is the
//! energy gradient in both).

pub mod bloch;
pub mod finite;
pub(crate) mod form;
pub mod operator;
pub mod validity;

use crate::invalid::InvalidParameter;
use crate::lattice::LatticeError;
use crate::material::MaterialError;
use thiserror::Error;

pub use bloch::{
    bloch, bloch_with_bonds, sweep, table, threshold, BlochParams, BlochResult, Stencil,
};
pub use finite::{spectrum, FiniteParams, Spectrum};
pub use form::{TangentialForm, Verdict};
pub use operator::stiffness_matrix;
pub use validity::{
    calibrate_checked, check_bonds_poisson_ratio, check_poisson_ratio, Assessment, Policy,
};

/// Why a stability analysis could not be done.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StabilityError {
    /// The material or section cannot be calibrated.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The lattice cannot be built.
    #[error(transparent)]
    Lattice(#[from] LatticeError),
    /// A parameter out of range.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// Too many degrees of freedom for a dense analysis.
    #[error(
        "{dofs} degrees of freedom is more than the {max} a dense eigen-analysis allows: \
         use a lattice of at most a few hundred particles"
    )]
    TooLarge {
        /// Degrees of freedom of the lattice.
        dofs: usize,
        /// The limit.
        max: usize,
    },
    /// The eigen-solver failed.
    #[error("the eigen-solver failed: {detail}")]
    Eigen {
        /// Solver message.
        detail: String,
    },
    /// A bisection was asked for between ends that do not bracket a sign
    /// change of the stability ratio.
    #[error(
        "no bracket: nu = {stable_nu} must be stable (ratio > 0) and nu = {unstable_nu} \
         not (ratio <= 0), but their ratios are {stable_ratio:e} and {unstable_ratio:e}"
    )]
    NoBracket {
        /// The end meant to be stable.
        stable_nu: f64,
        /// Its ratio.
        stable_ratio: f64,
        /// The end meant to be unstable.
        unstable_nu: f64,
        /// Its ratio.
        unstable_ratio: f64,
    },
    /// Poisson's ratio lies outside the stable region of the infinite
    /// lattice for this form and section ([`validity`]).
    #[error(
        "poisson_ratio = {nu} is not allowed with the {form} tangential form in {section}: {why} \
         (bound {bound}); pick nu on the stable side, another form, or ask for a warning \
         (Policy::Warn) to study the instability"
    )]
    Unstable {
        /// Tangential form.
        form: TangentialForm,
        /// Section name.
        section: &'static str,
        /// The rejected Poisson's ratio.
        nu: f64,
        /// The threshold it crosses.
        bound: f64,
        /// The instability.
        why: &'static str,
    },
    /// An internal invariant failed (a bug).
    #[error("internal error: {0}")]
    Internal(&'static str),
}
