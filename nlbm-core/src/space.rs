//! What differs between 2D and 3D, and nothing else: the bond stencil, the
//! calibration constants (in [`crate::material`]) and small dense algebra on
//! `D`-vectors and `D x D` tensors.
//!
//! Everything else in the crate is written once, generic over `const D`, with
//! the bound `Dim<D>: Space<D>`. Only `Dim<2>` and `Dim<3>` implement
//! [`Space`] (the trait is sealed).

/// A point or displacement in `D` dimensions [m].
pub type Vector<const D: usize> = [f64; D];
/// A `D x D` tensor (strain, stress), row-major.
pub type Tensor<const D: usize> = [[f64; D]; D];

/// Marker type for the spatial dimension.
#[derive(Debug, Clone, Copy)]
pub struct Dim<const D: usize>;

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Dim<2> {}
    impl Sealed for super::Dim<3> {}
}

/// The dimension-specific facts of the regular lattice.
pub trait Space<const D: usize>: sealed::Sealed {
    /// Bond directions as grid offsets: the first neighbours (along the axes,
    /// `l0 = 2R`) come first, then the second neighbours (diagonals,
    /// `l0 = 2 sqrt(2) R`). 2D follows the paper's Table 2, 3D its Table 1
    /// with the typo in `n14` corrected to `(-1, 0, 1)/sqrt(2)` (model notes).
    const STENCIL: &'static [[i32; D]];
    /// How many entries of [`Space::STENCIL`] are first neighbours.
    const FIRST_NEIGHBOURS: usize;
    /// Index of the bond opposite to each bond of [`Space::STENCIL`]
    /// (`STENCIL[OPPOSITE[k]] = -STENCIL[k]`): the kernels of particles
    /// with every bond intact sum each bond with its opposite.
    const OPPOSITE: &'static [usize];
    /// Lower-case axis names, for messages and output headers.
    const AXES: &'static [&'static str];
}

impl Space<2> for Dim<2> {
    const STENCIL: &'static [[i32; 2]] = &[
        [1, 0],
        [0, -1],
        [-1, 0],
        [0, 1],
        [1, -1],
        [-1, -1],
        [-1, 1],
        [1, 1],
    ];
    const FIRST_NEIGHBOURS: usize = 4;
    const OPPOSITE: &'static [usize] = &[2, 3, 0, 1, 6, 7, 4, 5];
    const AXES: &'static [&'static str] = &["x", "y"];
}

impl Space<3> for Dim<3> {
    const STENCIL: &'static [[i32; 3]] = &[
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
        [-1, 0, 0],
        [0, -1, 0],
        [0, 0, -1],
        [1, 1, 0],
        [-1, 1, 0],
        [-1, -1, 0],
        [1, -1, 0],
        [1, 0, 1],
        [1, 0, -1],
        [-1, 0, -1],
        [-1, 0, 1],
        [0, 1, 1],
        [0, -1, 1],
        [0, -1, -1],
        [0, 1, -1],
    ];
    const FIRST_NEIGHBOURS: usize = 6;
    const OPPOSITE: &'static [usize] = &[3, 4, 5, 0, 1, 2, 8, 9, 6, 7, 12, 13, 10, 11, 16, 17, 14, 15];
    const AXES: &'static [&'static str] = &["x", "y", "z"];
}

/// `a . b`.
#[inline(always)]
pub fn dot<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> f64 {
    nalgebra::SVector::<f64, D>::from(*a).dot(&nalgebra::SVector::<f64, D>::from(*b))
}

#[inline(always)]
fn to_na<const D: usize>(m: &Tensor<D>) -> nalgebra::SMatrix<f64, D, D> {
    nalgebra::SMatrix::<f64, D, D>::from_fn(|i, j| m[i][j])
}

#[inline(always)]
fn from_na<const D: usize>(m: &nalgebra::SMatrix<f64, D, D>) -> Tensor<D> {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// `m . v`.
#[inline(always)]
pub fn mat_vec<const D: usize>(m: &Tensor<D>, v: &Vector<D>) -> Vector<D> {
    (to_na(m) * nalgebra::SVector::<f64, D>::from(*v)).into()
}

/// `a . b` for tensors.
#[inline(always)]
pub fn mat_mul<const D: usize>(a: &Tensor<D>, b: &Tensor<D>) -> Tensor<D> {
    from_na(&(to_na(a) * to_na(b)))
}

/// `(m + m^T) / 2`.
#[inline(always)]
pub fn sym<const D: usize>(m: &Tensor<D>) -> Tensor<D> {
    let a = to_na(m);
    from_na(&((a + a.transpose()) * 0.5))
}

/// Moore-Penrose pseudo-inverse of a symmetric positive semi-definite
/// matrix, from its eigen-decomposition (nalgebra's `SymmetricEigen`).
/// Eigenvalues below `rel_tol` times the largest count as zero, so a matrix
/// of rank `r < D` is inverted on its range only; the zero matrix maps to
/// zero. Used once per distinct bond mask, never in the hot loop.
pub fn pinv_sym<const D: usize>(m: &Tensor<D>, rel_tol: f64) -> Tensor<D> {
    // dynamically sized: nalgebra's eigen-solver wants type-level sizes
    // that a `const D` cannot name; a few heap allocations per distinct
    // bond mask cost nothing
    let eig = nalgebra::DMatrix::<f64>::from_fn(D, D, |i, j| m[i][j]).symmetric_eigen();
    let lmax = eig.eigenvalues.iter().copied().fold(0.0_f64, f64::max);
    let mut r = [[0.0; D]; D];
    if lmax <= 0.0 {
        return r;
    }
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        if l > rel_tol * lmax {
            let v = eig.eigenvectors.column(k);
            for i in 0..D {
                for j in 0..D {
                    r[i][j] += v[i] * v[j] / l;
                }
            }
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_inverts_a_full_rank_matrix() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let p = pinv_sym(&m, 1e-12);
        let id = mat_mul(&m, &p);
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                // round-off of a few Jacobi sweeps on a well-conditioned 3x3
                assert!((id[i][j] - want).abs() < 1e-13, "{i}{j}: {}", id[i][j]);
            }
        }
    }

    #[test]
    fn pinv_of_rank_one_is_its_range_inverse() {
        // m = 2 e_x e_x: pseudo-inverse is e_x e_x / 2, zero elsewhere.
        let m = [[2.0, 0.0], [0.0, 0.0]];
        let p = pinv_sym(&m, 1e-12);
        assert!((p[0][0] - 0.5).abs() < 1e-15);
        assert_eq!(p[1][1], 0.0);
        assert_eq!(pinv_sym(&[[0.0; 3]; 3], 1e-12), [[0.0; 3]; 3]);
    }

    #[test]
    fn stencils_are_symmetric_and_complete() {
        fn check<const D: usize>(stencil: &[[i32; D]], first: usize)
        where
            Dim<D>: Space<D>,
        {
            for (k, o) in stencil.iter().enumerate() {
                let neg: [i32; D] = std::array::from_fn(|d| -o[d]);
                assert!(stencil.contains(&neg), "bond {k} has no opposite");
                assert_eq!(stencil[<Dim<D> as Space<D>>::OPPOSITE[k]], neg, "OPPOSITE[{k}]");
                let n2: i32 = o.iter().map(|x| x * x).sum();
                assert_eq!(n2, if k < first { 1 } else { 2 }, "bond {k} length");
            }
        }
        check::<2>(Dim::<2>::STENCIL, 4);
        check::<3>(Dim::<3>::STENCIL, 6);
        assert_eq!(Dim::<2>::STENCIL.len(), 8);
        assert_eq!(Dim::<3>::STENCIL.len(), 18);
    }
}
