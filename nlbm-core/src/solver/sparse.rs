//! Assembled solves: the numbering of the free degrees of freedom (one
//! unknown per unconstrained displacement component, particle-major), the
//! stiffness `K_ff` probed from a force kernel ([`super::stiffness`]) and its
//! sparse factorisation (faer). The direct method of [`super::statics`] and
//! the coarsest multigrid level of [`super::multigrid`] are both this one
//! path.

use super::stiffness::for_each_entry_of;
use super::SolveError;
use crate::force::Model;
use crate::space::{Dim, Space, Vector};
use faer::prelude::*;
use faer::sparse::linalg::solvers::{Llt, Lu};
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;

/// Unknown of every `(particle, component)`, or none for a constrained one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FreeDofs<const D: usize> {
    /// `index[i * D + d]`: the unknown of component `d` of particle `i`,
    /// `usize::MAX` when it is constrained.
    index: Vec<usize>,
    unknowns: usize,
}

impl<const D: usize> FreeDofs<D> {
    /// The map of constraint masks `cons` (bit `d` set: component `d`
    /// constrained).
    pub fn new(cons: &[u8]) -> Self {
        let mut index = vec![usize::MAX; cons.len() * D];
        let mut unknowns = 0;
        for (i, c) in cons.iter().enumerate() {
            for d in 0..D {
                if c >> d & 1 == 0 {
                    index[i * D + d] = unknowns;
                    unknowns += 1;
                }
            }
        }
        Self { index, unknowns }
    }

    /// Number of unknowns.
    pub fn unknowns(&self) -> usize {
        self.unknowns
    }

    /// The unknown of component `d` of particle `i`, if it is free.
    #[inline]
    pub fn of(&self, i: usize, d: usize) -> Option<usize> {
        let j = self.index[i * D + d];
        (j != usize::MAX).then_some(j)
    }

    /// The free components of a particle field as one column.
    pub fn gather(&self, field: &[Vector<D>]) -> Col<f64> {
        let mut col = Col::<f64>::zeros(self.unknowns);
        for (i, v) in field.iter().enumerate() {
            for d in 0..D {
                if let Some(j) = self.of(i, d) {
                    col[j] = v[d];
                }
            }
        }
        col
    }

    /// A column back into a particle field; constrained components get 0.
    pub fn scatter(&self, col: &Col<f64>, field: &mut [Vector<D>]) {
        for (i, v) in field.iter_mut().enumerate() {
            for d in 0..D {
                v[d] = self.of(i, d).map_or(0.0, |j| col[j]);
            }
        }
    }
}

/// `K_ff` of a linear force kernel, probed, with the entries of the
/// constrained columns kept to eliminate prescribed values.
pub(crate) struct Assembled {
    /// `K_ff` [N/m^4 per particle pair].
    pub k: Option<SparseColMat<usize, f64>>,
    /// `(row unknown, particle, component, K)` of every entry in a
    /// constrained column, in probing order.
    pub constrained_columns: Vec<(usize, usize, usize, f64)>,
    /// Nonzeros of `K_ff`.
    pub nonzeros: usize,
}

/// Probes `K = -d forces / d u` of the kernel `forces` (which must reach at
/// most `reach` grid steps, see [`for_each_entry_of`]) on the free
/// components of `dofs`.
///
/// # Errors
/// [`SolveError::Singular`] when faer refuses the triplets.
pub(crate) fn assemble<const D: usize>(
    model: &Model<D>,
    reach: usize,
    dofs: &FreeDofs<D>,
    forces: impl FnMut(&[Vector<D>], &mut [Vector<D>]),
) -> Result<Assembled, SolveError>
where
    Dim<D>: Space<D>,
{
    let mut triplets = Vec::new();
    let mut constrained_columns = Vec::new();
    for_each_entry_of(model, reach, forces, |i, r, m, c, k| {
        if let Some(row) = dofs.of(i, r) {
            match dofs.of(m, c) {
                Some(col) => triplets.push(Triplet::new(row, col, k)),
                None => constrained_columns.push((row, m, c, k)),
            }
        }
    });
    let n = dofs.unknowns();
    let nonzeros = triplets.len();
    let k = if n == 0 {
        None
    } else {
        Some(
            SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).map_err(|e| {
                SolveError::Singular {
                    detail: format!("assembly: {e:?}"),
                }
            })?,
        )
    };
    Ok(Assembled {
        k,
        constrained_columns,
        nonzeros,
    })
}

/// A sparse factorisation of `K_ff`.
pub(crate) enum Factor {
    /// No unknowns.
    Empty,
    /// Cholesky (symmetric positive definite `K`).
    Cholesky(Box<Llt<usize, f64>>),
    /// LU with partial pivoting (any `K`).
    Lu(Box<Lu<usize, f64>>),
}

impl Factor {
    /// Factors `a.k`: Cholesky when `symmetric`, LU otherwise.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the factorisation fails (a Cholesky of
    /// a matrix that is not positive definite).
    pub fn new(a: &Assembled, symmetric: bool) -> Result<Self, SolveError> {
        let Some(k) = &a.k else {
            return Ok(Self::Empty);
        };
        if symmetric {
            k.sp_cholesky(Side::Lower)
                .map(|f| Self::Cholesky(Box::new(f)))
                .map_err(|e| SolveError::Singular {
                    detail: format!("sparse Cholesky: {e:?} (not positive definite)"),
                })
        } else {
            k.sp_lu()
                .map(|f| Self::Lu(Box::new(f)))
                .map_err(|e| SolveError::Singular {
                    detail: format!("sparse LU: {e:?}"),
                })
        }
    }

    /// `K_ff^-1 b`.
    pub fn solve(&self, b: Col<f64>) -> Col<f64> {
        match self {
            Self::Empty => b,
            Self::Cholesky(f) => f.solve(b),
            Self::Lu(f) => f.solve(b),
        }
    }
}
