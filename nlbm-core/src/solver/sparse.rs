//! Assembled solves: the numbering of the free degrees of freedom (one
//! unknown per unconstrained displacement component, particle-major,
//! [`FreeDofs`]), the stiffness `K_ff` probed from a force kernel
//! ([`super::stiffness`]) as a public compressed-sparse-row matrix
//! ([`CsrMatrix`], what an assembled linear backend is given) and its
//! sparse factorisation (faer). The built-in direct backend
//! ([`super::backend::Direct`]) and the coarsest multigrid level of
//! [`super::multigrid`] are both this one path.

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
pub struct FreeDofs<const D: usize> {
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
    pub(crate) fn gather(&self, field: &[Vector<D>]) -> Col<f64> {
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

    /// The free components of a particle field as one vector, in the order
    /// of the unknowns.
    pub fn to_unknowns(&self, field: &[Vector<D>]) -> Vec<f64> {
        let mut out = vec![0.0; self.unknowns];
        for (i, v) in field.iter().enumerate() {
            for d in 0..D {
                if let Some(j) = self.of(i, d) {
                    out[j] = v[d];
                }
            }
        }
        out
    }

    /// Values of the unknowns back into a particle field; constrained
    /// components get 0.
    pub fn to_field(&self, unknowns: &[f64], field: &mut [Vector<D>]) {
        for (i, v) in field.iter_mut().enumerate() {
            for d in 0..D {
                v[d] = self.of(i, d).map_or(0.0, |j| unknowns[j]);
            }
        }
    }

    /// A column back into a particle field; constrained components get 0.
    pub(crate) fn scatter(&self, col: &Col<f64>, field: &mut [Vector<D>]) {
        for (i, v) in field.iter_mut().enumerate() {
            for d in 0..D {
                v[d] = self.of(i, d).map_or(0.0, |j| col[j]);
            }
        }
    }
}

/// An entry of `K_fc`: the stiffness coupling a free row to a prescribed
/// component, kept to move prescribed values to the right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstrainedEntry {
    /// The row (unknown).
    pub row: usize,
    /// The particle of the prescribed component.
    pub particle: usize,
    /// The prescribed component.
    pub component: usize,
    /// `K` [N/m^4 per particle pair].
    pub value: f64,
}

/// `K_ff` in compressed sparse rows, with the free-DOF map: row (and
/// column) `j` is component `dof(j).1` of particle `dof(j).0`. Entries are
/// [N/m^4 per particle pair: force density per unit displacement], sorted
/// by column within each row, no duplicates, no explicit zeros. The entries
/// of the constrained columns (`K_fc`) come with it.
#[derive(Debug, Clone, PartialEq)]
pub struct CsrMatrix {
    dim: usize,
    row_start: Vec<usize>,
    columns: Vec<usize>,
    values: Vec<f64>,
    dofs: Vec<usize>,
    constrained: Vec<ConstrainedEntry>,
}

impl CsrMatrix {
    /// Rows (= columns = unknowns).
    pub fn rows(&self) -> usize {
        self.dofs.len()
    }

    /// Stored entries.
    pub fn nonzeros(&self) -> usize {
        self.values.len()
    }

    /// Row `j` holds entries `row_start()[j]..row_start()[j + 1]` of
    /// [`CsrMatrix::columns`] and [`CsrMatrix::values`] (`rows() + 1`
    /// offsets).
    pub fn row_start(&self) -> &[usize] {
        &self.row_start
    }

    /// Column of every entry, increasing within a row.
    pub fn columns(&self) -> &[usize] {
        &self.columns
    }

    /// Value of every entry [N/m^4 per particle pair].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The global degree of freedom of every row, `particle * D +
    /// component`, increasing.
    pub fn global_dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// `(particle, component)` of row `j`.
    pub fn dof(&self, j: usize) -> (usize, usize) {
        (self.dofs[j] / self.dim, self.dofs[j] % self.dim)
    }

    /// The entries of the constrained columns, in the order the probe found
    /// them (the order [`super::statics::StaticSolver::rhs`] sums them in).
    pub fn constrained_entries(&self) -> &[ConstrainedEntry] {
        &self.constrained
    }

    /// `y = K_ff x` (`x`, `y` of length [`CsrMatrix::rows`]).
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (j, y) in y.iter_mut().enumerate() {
            let r = self.row_start[j]..self.row_start[j + 1];
            *y = self.columns[r.clone()]
                .iter()
                .zip(&self.values[r])
                .map(|(&c, &v)| v * x[c])
                .sum();
        }
    }

    /// Every entry as `(row, column, value)`, row by row.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.rows()).flat_map(move |j| {
            (self.row_start[j]..self.row_start[j + 1])
                .map(move |e| (j, self.columns[e], self.values[e]))
        })
    }
}

/// Probes `K = -d forces / d u` of the kernel `forces` (which must reach at
/// most `reach` grid steps, see [`for_each_entry_of`]) on the free
/// components of `dofs`.
pub(crate) fn assemble<const D: usize>(
    model: &Model<D>,
    reach: usize,
    dofs: &FreeDofs<D>,
    forces: impl FnMut(&[Vector<D>], &mut [Vector<D>]),
) -> CsrMatrix
where
    Dim<D>: Space<D>,
{
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    let mut constrained = Vec::new();
    for_each_entry_of(model, reach, forces, |i, r, m, c, k| {
        if let Some(row) = dofs.of(i, r) {
            match dofs.of(m, c) {
                Some(col) => triplets.push((row, col, k)),
                None => constrained.push(ConstrainedEntry {
                    row,
                    particle: m,
                    component: c,
                    value: k,
                }),
            }
        }
    });
    // the probe visits every (row, column) once: a sort, no sums
    triplets.sort_unstable_by_key(|&(r, c, _)| (r, c));
    let n = dofs.unknowns();
    let mut row_start = vec![0usize; n + 1];
    for &(r, _, _) in &triplets {
        row_start[r + 1] += 1;
    }
    for j in 0..n {
        row_start[j + 1] += row_start[j];
    }
    let dofs: Vec<usize> = (0..dofs.index.len())
        .filter(|&g| dofs.index[g] != usize::MAX)
        .collect();
    CsrMatrix {
        dim: D,
        row_start,
        columns: triplets.iter().map(|t| t.1).collect(),
        values: triplets.iter().map(|t| t.2).collect(),
        dofs,
        constrained,
    }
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
    /// Factors `k`: Cholesky when `symmetric`, LU otherwise.
    ///
    /// # Errors
    /// [`SolveError::Singular`] when the factorisation fails (a Cholesky of
    /// a matrix that is not positive definite).
    pub fn new(k: &CsrMatrix, symmetric: bool) -> Result<Self, SolveError> {
        let n = k.rows();
        if n == 0 {
            return Ok(Self::Empty);
        }
        let triplets: Vec<Triplet<usize, usize, f64>> =
            k.entries().map(|(r, c, v)| Triplet::new(r, c, v)).collect();
        let k =
            SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets).map_err(|e| {
                SolveError::Singular {
                    detail: format!("assembly: {e:?}"),
                }
            })?;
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
