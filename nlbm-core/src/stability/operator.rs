//! Dense stiffness matrices of a finite lattice in the three tangential
//! forms (see the [module docs](super) for their definitions).
//!
//! Every matrix here is in the units of [`crate::solver::stiffness`]: force
//! density per unit displacement [N/m^4], row `i * D + r` (force component
//! `r` on particle `i`), column `m * D + c` (displacement component `c` of
//! particle `m`). The energy forms are converted from the Hessian of the
//! total energy [N/m] by dividing by the particle volume `V`, so all three
//! forms are directly comparable and their long-wave limit is the acoustic
//! tensor.

use super::form::TangentialForm;
use super::StabilityError;
use crate::force::Model;
use crate::space::{dot, Dim, Space, Tensor, Vector};
use crate::strain::{particle_strain, BondState};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, EvdError, EvdParams};
use faer::{Auto, Mat, Par};

/// Largest number of degrees of freedom assembled densely (a 4000 x 4000
/// matrix is 128 MB; dense eigen-solvers are cubic in it).
pub const MAX_DENSE_DOFS: usize = 4000;

/// The dense stiffness `K` [N/m^4] of `model` with bond state `bonds` in the
/// tangential form `form`: `K = -df/du` of the force kernel for
/// [`TangentialForm::Paper`]; the Hessian of the lattice energy divided by
/// the particle volume for [`TangentialForm::Variational`] and
/// [`TangentialForm::Pairwise`] (symmetric).
///
/// # Errors
/// [`StabilityError::TooLarge`] when the lattice has more than
/// [`MAX_DENSE_DOFS`] degrees of freedom.
pub fn stiffness_matrix<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    form: TangentialForm,
) -> Result<Mat<f64>, StabilityError>
where
    Dim<D>: Space<D>,
{
    let dofs = model.len() * D;
    if dofs > MAX_DENSE_DOFS {
        return Err(StabilityError::TooLarge {
            dofs,
            max: MAX_DENSE_DOFS,
        });
    }
    let mut k = Mat::<f64>::zeros(dofs, dofs);
    match form {
        TangentialForm::Paper => {
            crate::solver::stiffness::for_each_entry(model, bonds, |i, r, m, c, v| {
                k[(i * D + r, m * D + c)] += v;
            });
        }
        TangentialForm::Variational => variational(model, bonds, &mut k),
        TangentialForm::Pairwise => pairwise(model, bonds, &mut k),
    }
    Ok(k)
}

/// Entries of modulus below this fraction of the largest are set to zero
/// before an eigen-solve ([`flush_tiny`]).
pub(crate) const FLUSH: f64 = 1e-15;

/// Sets entries with `|a_ij| < rel * max |a|` to exactly zero. faer 0.24.4's
/// non-symmetric `eigenvalues()` silently returns all zeros for some
/// matrices with entries near `1e-33` of the largest (seen on the 4 x 4
/// embedding of a 2D symbol at the zone corner, where `sin(pi)^2` leaves
/// such entries); flushing them perturbs the eigenvalues by round-off only.
pub(crate) fn flush_tiny(m: &mut Mat<f64>, rel: f64) {
    let mut big = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            big = big.max(m[(i, j)].abs());
        }
    }
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if m[(i, j)].abs() < rel * big {
                m[(i, j)] = 0.0;
            }
        }
    }
}

/// Eigenvalues `(re, im)` of the general real matrix `m`, by faer's
/// unblocked double-shift QR (LAPACK's `lahqr`) after the Hessenberg
/// reduction, single-threaded.
///
/// faer 0.24.4's default path for matrices above 75 rows (multishift QR
/// with aggressive early deflation) loops forever in `schur_swap` on some
/// stiffness matrices of the paper's form: a 5^3 cube at nu = 0.42-0.45
/// hung after a change of the force kernel's round-off only. The unblocked
/// QR has an iteration limit (30 sweeps per eigenvalue) and reports
/// non-convergence as an error instead; it costs O(n^3) like the blocked
/// one, without its cache blocking (seconds at the dense limit).
///
/// # Errors
/// [`EvdError`] when the QR iteration does not converge.
pub(crate) fn general_eigenvalues(m: &Mat<f64>) -> Result<Vec<(f64, f64)>, EvdError> {
    let n = m.nrows();
    let mut params = <EvdParams as Auto<f64>>::auto();
    params.schur.blocking_threshold = usize::MAX;
    let scratch = evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        Par::Seq,
        params.into(),
    );
    let mut re = Diag::<f64>::zeros(n);
    let mut im = Diag::<f64>::zeros(n);
    evd::evd_real(
        m.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut MemBuffer::new(scratch)),
        params.into(),
    )?;
    Ok((0..n)
        .map(|i| (re.column_vector()[i], im.column_vector()[i]))
        .collect())
}

/// Normal stiffness of stencil bond `k` [N/m^7].
fn kn<const D: usize>(model: &Model<D>, k: usize) -> f64
where
    Dim<D>: Space<D>,
{
    if k < <Dim<D> as Space<D>>::FIRST_NEIGHBOURS {
        model.stiffness.kn1
    } else {
        model.stiffness.kn2
    }
}

/// Adds `c * g g^T` to `k` for a sparse linear functional `g` given as
/// (dof, coefficient) pairs.
fn add_outer(k: &mut Mat<f64>, g: &[(usize, f64)], c: f64) {
    for &(a, ga) in g {
        let cga = c * ga;
        for &(b, gb) in g {
            k[(a, b)] += cga * gb;
        }
    }
}

/// Hessian of `E(u) = sum_i V W_i(u)` (divided by `V`), with `W_i` the
/// energy density of [`Model::energy_density`]: for bond `k` of particle
/// `i` (partner `j`) the energy `V^2/2 (kn dl^2 + ks |t|^2)/2` is a sum of
/// squares of linear functionals of `u` (`dl` and the components of `t`),
/// so its Hessian is the sum of their outer products. The strain's
/// derivatives are read from [`particle_strain`] itself (unit
/// displacements of each particle it depends on), so the strain definition
/// (pseudo-inverse, projection for rank-deficient neighbourhoods) is the
/// crate's, not a copy. The integration tests check this matrix against the
/// polarisation `E(e_a + e_b) - E(e_a) - E(e_b)` of the energies.
fn variational<const D: usize>(model: &Model<D>, bonds: &BondState<D>, k: &mut Mat<f64>)
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let n = lat.len();
    let v = model.stiffness.cell_volume;
    let ks = model.stiffness.ks;
    let jac = strain_jacobian(model, bonds);
    add_dilatation(model, &jac, k);
    let mut g: Vec<(usize, f64)> = Vec::new();
    let mut tcoef: Vec<(usize, Vector<D>)> = Vec::new();
    for i in 0..n {
        for b in bonds.intact_bonds(i) {
            let j = lat.partner(i, b);
            let nrm = lat.normals()[b];
            let w = 0.5 * v; // V^2/2 per bond instance, over V
                             // stretch dl = n . (u_j - u_i)
            g.clear();
            for c in 0..D {
                g.push((j * D + c, nrm[c]));
                g.push((i * D + c, -nrm[c]));
            }
            let (gn, gt) = model.bond_factors(i, b);
            add_outer(k, &g, w * gn * kn(model, b));
            if ks == 0.0 {
                continue;
            }
            // t = P_n eps_b n, eps_b = (eps_i + eps_j)/2: coefficient vector
            // of t for every displacement dof
            tcoef.clear();
            for &(m, ref d) in jac[i].iter().chain(jac[j].iter()) {
                for c in 0..D {
                    let en = crate::space::mat_vec(&d[c], &nrm);
                    let nen = dot(&nrm, &en);
                    let t: Vector<D> = std::array::from_fn(|p| 0.5 * (en[p] - nen * nrm[p]));
                    let dof = m * D + c;
                    match tcoef.iter_mut().find(|(a, _)| *a == dof) {
                        Some((_, acc)) => {
                            for p in 0..D {
                                acc[p] += t[p];
                            }
                        }
                        None => tcoef.push((dof, t)),
                    }
                }
            }
            for &(a, ta) in &tcoef {
                for &(bb, tb) in &tcoef {
                    k[(a, bb)] += w * gt * ks * dot(&ta, &tb);
                }
            }
        }
    }
}

/// `d eps_i / d u_(m c)` for every particle `i` and every particle `m` its
/// strain depends on (itself and its intact partners), read from
/// [`particle_strain`] by unit displacements.
fn strain_jacobian<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
) -> Vec<Vec<(usize, [Tensor<D>; D])>>
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let n = lat.len();
    let mut u: Vec<Vector<D>> = vec![[0.0; D]; n];
    let mut jac: Vec<Vec<(usize, [Tensor<D>; D])>> = Vec::with_capacity(n);
    for i in 0..n {
        let support = std::iter::once(i).chain(bonds.intact_bonds(i).map(|b| lat.partner(i, b)));
        let mut rows = Vec::new();
        for m in support {
            let mut d = [[[0.0; D]; D]; D];
            for (c, dc) in d.iter_mut().enumerate() {
                u[m][c] = 1.0;
                *dc = particle_strain(lat, bonds, &u, i);
                u[m][c] = 0.0;
            }
            rows.push((m, d));
        }
        jac.push(rows);
    }
    jac
}

/// Adds the Hessian of the dilatation energy `sum_i V kv (tr eps_i)^2 / 2`
/// (divided by `V`): `kv g_i g_i^T` with `g_i` the coefficients of
/// `tr eps_i`. Nothing when `kv = 0`.
fn add_dilatation<const D: usize>(
    model: &Model<D>,
    jac: &[Vec<(usize, [Tensor<D>; D])>],
    k: &mut Mat<f64>,
) where
    Dim<D>: Space<D>,
{
    let kv = model.stiffness.kv;
    if kv == 0.0 {
        return;
    }
    let mut g: Vec<(usize, f64)> = Vec::new();
    for rows in jac {
        g.clear();
        for &(m, ref d) in rows {
            for (c, dc) in d.iter().enumerate() {
                g.push((m * D + c, (0..D).map(|p| dc[p][p]).sum()));
            }
        }
        add_outer(k, &g, kv);
    }
}

/// The pairwise shear spring: per bond `V^2 (kn dl^2 + ks |du_perp|^2 /
/// l0^2) / 2` with `du_perp = du - (n . du) n`, so the force density on `i`
/// is `V sum_j [kn (n . du) n + ks du_perp / l0^2]`; a dilatation term is
/// added as in the variational form.
fn pairwise<const D: usize>(model: &Model<D>, bonds: &BondState<D>, k: &mut Mat<f64>)
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let v = model.stiffness.cell_volume;
    let ks = model.stiffness.ks;
    if model.stiffness.kv != 0.0 {
        add_dilatation(model, &strain_jacobian(model, bonds), k);
    }
    for i in 0..lat.len() {
        for b in bonds.intact_bonds(i) {
            let j = lat.partner(i, b);
            let nrm = lat.normals()[b];
            let l0 = lat.lengths()[b];
            let (gn, gt) = model.bond_factors(i, b);
            let kb = gn * kn(model, b);
            for p in 0..D {
                for q in 0..D {
                    let id = if p == q { 1.0 } else { 0.0 };
                    let nn = nrm[p] * nrm[q];
                    let e = v * (kb * nn + gt * ks / (l0 * l0) * (id - nn));
                    k[(i * D + p, i * D + q)] += e;
                    k[(i * D + p, j * D + q)] -= e;
                }
            }
        }
    }
}
