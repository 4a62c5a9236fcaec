//! Krylov iterations on particle fields: preconditioned conjugate gradients
//! (symmetric positive definite systems, the variational form) and
//! BiCGSTAB (non-symmetric systems, the paper's form), over a [`System`]
//! that supplies the operator and the preconditioner. Vectors are fields of
//! `D`-vectors per particle; constrained components are held at zero by the
//! system. Every inner product is summed per block of
//! `REDUCTION_BLOCK` (`crate::reduce`) particles in block order, so
//! the iterates are bit-identical for any thread count.

use crate::reduce::REDUCTION_BLOCK;
use crate::space::Vector;
use rayon::prelude::*;

/// A linear system `A x = b` with a preconditioner `z = M^-1 r`.
pub trait System<const D: usize> {
    /// `y = A x` [N/m^3 for x in m].
    fn apply(&mut self, x: &[Vector<D>], y: &mut [Vector<D>]);
    /// `z = M^-1 r` (an approximate inverse of `A`).
    fn precondition(&mut self, r: &[Vector<D>], z: &mut [Vector<D>]);
}

/// How a Krylov iteration ended.
#[derive(Debug, Clone, PartialEq)]
pub struct KrylovInfo {
    /// Iterations taken (one operator and one preconditioner application
    /// each for CG, two of each for BiCGSTAB).
    pub iterations: usize,
    /// `|b - A x| / |b|` at the end (recomputed from `x`).
    pub residual: f64,
    /// The recurrence's relative residual after every iteration.
    pub history: Vec<f64>,
}

/// Why a Krylov iteration stopped without a solution.
#[derive(Debug, Clone, PartialEq)]
pub enum KrylovFailure {
    /// The iteration limit was reached.
    NoConvergence {
        /// Iterations taken.
        iterations: usize,
        /// Relative residual reached.
        residual: f64,
    },
    /// A breakdown: `p . A p <= 0` in CG (the operator is not positive
    /// definite: a free rigid-body mode, a mechanism or an unstable
    /// lattice), a zero denominator in BiCGSTAB, or a non-finite value.
    Breakdown {
        /// Iteration at which it happened.
        iteration: usize,
        /// What was seen.
        reason: String,
    },
}

/// `a . b`, summed in fixed block order.
pub fn dot<const D: usize>(a: &[Vector<D>], b: &[Vector<D>]) -> f64 {
    let blocks: Vec<f64> = a
        .par_chunks(REDUCTION_BLOCK)
        .zip(b.par_chunks(REDUCTION_BLOCK))
        .map(|(a, b)| {
            let mut s = 0.0;
            for (x, y) in a.iter().zip(b) {
                for d in 0..D {
                    s += x[d] * y[d];
                }
            }
            s
        })
        .collect();
    blocks.into_iter().sum()
}

/// `y <- y + alpha x`.
pub fn axpy<const D: usize>(alpha: f64, x: &[Vector<D>], y: &mut [Vector<D>]) {
    y.par_iter_mut()
        .with_min_len(1024)
        .zip(x.par_iter())
        .for_each(|(y, x)| {
            for d in 0..D {
                y[d] += alpha * x[d];
            }
        });
}

/// `y <- x + beta y`.
fn xpby<const D: usize>(x: &[Vector<D>], beta: f64, y: &mut [Vector<D>]) {
    y.par_iter_mut()
        .with_min_len(1024)
        .zip(x.par_iter())
        .for_each(|(y, x)| {
            for d in 0..D {
                y[d] = x[d] + beta * y[d];
            }
        });
}

fn residual_of<const D: usize, S: System<D>>(
    sys: &mut S,
    b: &[Vector<D>],
    x: &[Vector<D>],
    r: &mut [Vector<D>],
) {
    sys.apply(x, r);
    r.par_iter_mut()
        .with_min_len(1024)
        .zip(b.par_iter())
        .for_each(|(r, b)| {
            for d in 0..D {
                r[d] = b[d] - r[d];
            }
        });
}

/// Preconditioned conjugate gradients from the initial guess `x`, until
/// `|r| <= tol |b|` or `max_iter` iterations. `A` and `M` must be symmetric
/// positive definite.
///
/// # Errors
/// [`KrylovFailure`]: no convergence, or a breakdown (non-positive
/// curvature, non-finite numbers). `x` holds the last iterate.
pub fn cg<const D: usize, S: System<D>>(
    sys: &mut S,
    b: &[Vector<D>],
    x: &mut [Vector<D>],
    tol: f64,
    max_iter: usize,
) -> Result<KrylovInfo, KrylovFailure> {
    let n = b.len();
    let bnorm = dot(b, b).sqrt();
    let mut r = vec![[0.0; D]; n];
    residual_of(sys, b, x, &mut r);
    if bnorm == 0.0 {
        x.iter_mut().for_each(|v| *v = [0.0; D]);
        return Ok(KrylovInfo {
            iterations: 0,
            residual: 0.0,
            history: vec![],
        });
    }
    let mut z = vec![[0.0; D]; n];
    let mut q = vec![[0.0; D]; n];
    sys.precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut history = Vec::new();
    let mut rel = dot(&r, &r).sqrt() / bnorm;
    let mut it = 0;
    while rel > tol {
        if it >= max_iter {
            return Err(KrylovFailure::NoConvergence {
                iterations: it,
                residual: rel,
            });
        }
        sys.apply(&p, &mut q);
        let pq = dot(&p, &q);
        if pq.is_nan() || pq <= 0.0 || !rz.is_finite() {
            return Err(KrylovFailure::Breakdown {
                iteration: it,
                reason: format!("p.Ap = {pq:e} (the operator is not positive definite)"),
            });
        }
        let alpha = rz / pq;
        axpy(alpha, &p, x);
        axpy(-alpha, &q, &mut r);
        sys.precondition(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        xpby(&z, beta, &mut p);
        it += 1;
        rel = dot(&r, &r).sqrt() / bnorm;
        history.push(rel);
    }
    residual_of(sys, b, x, &mut r);
    Ok(KrylovInfo {
        iterations: it,
        residual: dot(&r, &r).sqrt() / bnorm,
        history,
    })
}

/// Right-preconditioned BiCGSTAB (van der Vorst 1992) from the initial
/// guess `x`, until `|r| <= tol |b|` or `max_iter` iterations. For
/// non-symmetric `A`.
///
/// # Errors
/// As [`cg`]; a breakdown when `rho` or `omega` vanishes.
pub fn bicgstab<const D: usize, S: System<D>>(
    sys: &mut S,
    b: &[Vector<D>],
    x: &mut [Vector<D>],
    tol: f64,
    max_iter: usize,
) -> Result<KrylovInfo, KrylovFailure> {
    let n = b.len();
    let bnorm = dot(b, b).sqrt();
    let mut r = vec![[0.0; D]; n];
    residual_of(sys, b, x, &mut r);
    if bnorm == 0.0 {
        x.iter_mut().for_each(|v| *v = [0.0; D]);
        return Ok(KrylovInfo {
            iterations: 0,
            residual: 0.0,
            history: vec![],
        });
    }
    let r0 = r.clone();
    let mut p = vec![[0.0; D]; n];
    let mut v = vec![[0.0; D]; n];
    let mut phat = vec![[0.0; D]; n];
    let mut shat = vec![[0.0; D]; n];
    let mut t = vec![[0.0; D]; n];
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut history = Vec::new();
    let mut rel = dot(&r, &r).sqrt() / bnorm;
    let mut it = 0;
    let breakdown = |iteration: usize, what: &str, value: f64| KrylovFailure::Breakdown {
        iteration,
        reason: format!("{what} = {value:e}"),
    };
    while rel > tol {
        if it >= max_iter {
            return Err(KrylovFailure::NoConvergence {
                iterations: it,
                residual: rel,
            });
        }
        let rho_new = dot(&r0, &r);
        if rho_new == 0.0 || !rho_new.is_finite() {
            return Err(breakdown(it, "rho", rho_new));
        }
        let beta = (rho_new / rho) * (alpha / omega);
        rho = rho_new;
        // p = r + beta (p - omega v)
        p.par_iter_mut()
            .with_min_len(1024)
            .zip(r.par_iter().zip(v.par_iter()))
            .for_each(|(p, (r, v))| {
                for d in 0..D {
                    p[d] = r[d] + beta * (p[d] - omega * v[d]);
                }
            });
        sys.precondition(&p, &mut phat);
        sys.apply(&phat, &mut v);
        let r0v = dot(&r0, &v);
        if r0v == 0.0 || !r0v.is_finite() {
            return Err(breakdown(it, "r0.v", r0v));
        }
        alpha = rho / r0v;
        axpy(alpha, &phat, x);
        axpy(-alpha, &v, &mut r); // r is now s
        let srel = dot(&r, &r).sqrt() / bnorm;
        it += 1;
        if srel <= tol {
            rel = srel;
            history.push(rel);
            break;
        }
        sys.precondition(&r, &mut shat);
        sys.apply(&shat, &mut t);
        let tt = dot(&t, &t);
        omega = if tt > 0.0 { dot(&t, &r) / tt } else { 0.0 };
        if omega == 0.0 || !omega.is_finite() {
            return Err(breakdown(it, "omega", omega));
        }
        axpy(omega, &shat, x);
        axpy(-omega, &t, &mut r);
        rel = dot(&r, &r).sqrt() / bnorm;
        history.push(rel);
    }
    residual_of(sys, b, x, &mut r);
    Ok(KrylovInfo {
        iterations: it,
        residual: dot(&r, &r).sqrt() / bnorm,
        history,
    })
}
