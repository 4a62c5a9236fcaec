//! Fixed-order parallel reductions and scans: every sum and every list
//! over the particles is formed per block of [`REDUCTION_BLOCK`]
//! particles and combined in block order, so that results do not depend on
//! the number of threads; and the chunk size of the parallel kernels.

use crate::space::Vector;

/// Particles per block of the fixed-order reductions. Sums are formed per
/// block (sequentially inside it, in parallel across blocks) and the block
/// sums added in block order, so a global sum does not depend on the number
/// of threads.
pub(crate) const REDUCTION_BLOCK: usize = 1024;

/// What `find(i, &mut found)` appends for every particle `i < n`, gathered
/// in parallel over blocks of [`REDUCTION_BLOCK`] particles and
/// concatenated in particle order, so that the list does not depend on the
/// number of threads: the scans for overloaded bonds
/// ([`crate::failure::overloaded`]) and for the event scheme's candidates.
pub(crate) fn collect_in_order<T: Send>(
    n: usize,
    find: impl Fn(usize, &mut Vec<T>) + Sync,
) -> Vec<T> {
    use rayon::prelude::*;
    let blocks: Vec<Vec<T>> = (0..n.div_ceil(REDUCTION_BLOCK))
        .into_par_iter()
        .map(|b| {
            let mut found = Vec::new();
            for i in b * REDUCTION_BLOCK..((b + 1) * REDUCTION_BLOCK).min(n) {
                find(i, &mut found);
            }
            found
        })
        .collect();
    blocks.into_iter().flatten().collect()
}

/// Particles per parallel task of the strain and force kernels (each task
/// enters the vector-unit dispatch once, [`crate::vector_units::run`]) for
/// `n` particles: about 8 tasks per thread so that work stealing evens out
/// the cheaper full-bond particles against the boundary ones, between 64
/// (the dispatch and task overhead stay below a percent) and 1024. Results
/// do not depend on it: every particle is computed alone.
pub(crate) fn kernel_chunk(n: usize) -> usize {
    (n / (8 * rayon::current_num_threads())).clamp(64, 1024)
}

/// Residual norms of a force field, summed in a fixed order.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Residual {
    /// `sum |f_int + b|^2` over free components.
    pub free2: f64,
    /// `sum |b|^2` over all components.
    pub load2: f64,
    /// `sum |f_int|^2` over constrained components (the reactions).
    pub reaction2: f64,
}

impl Residual {
    /// `|f_free| / max(|b|, |reactions|)`, or the absolute norm when there
    /// is neither load nor reaction (then zero means converged).
    pub fn relative(&self) -> f64 {
        let r = self.load2.max(self.reaction2).sqrt();
        if r > 0.0 {
            self.free2.sqrt() / r
        } else {
            self.free2.sqrt()
        }
    }

    fn add(self, o: Self) -> Self {
        Self {
            free2: self.free2 + o.free2,
            load2: self.load2 + o.load2,
            reaction2: self.reaction2 + o.reaction2,
        }
    }
}

/// Residual of internal forces `f` against loads `b` with constraint masks.
pub(crate) fn residual<const D: usize>(f: &[Vector<D>], b: &[Vector<D>], cons: &[u8]) -> Residual {
    use rayon::prelude::*;
    let blocks: Vec<Residual> = f
        .par_chunks(REDUCTION_BLOCK)
        .zip(b.par_chunks(REDUCTION_BLOCK))
        .zip(cons.par_chunks(REDUCTION_BLOCK))
        .map(|((f, b), c)| {
            let mut r = Residual::default();
            for i in 0..f.len() {
                for d in 0..D {
                    r.load2 += b[i][d] * b[i][d];
                    if c[i] >> d & 1 == 1 {
                        r.reaction2 += f[i][d] * f[i][d];
                    } else {
                        let t = f[i][d] + b[i][d];
                        r.free2 += t * t;
                    }
                }
            }
            r
        })
        .collect();
    blocks.into_iter().fold(Residual::default(), Residual::add)
}
