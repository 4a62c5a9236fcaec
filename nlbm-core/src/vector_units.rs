//! Run-time choice of the instruction set the hot kernels (strain, force,
//! the fused breakage check) are compiled for: one portable binary that
//! uses the vector units of the machine it runs on.
//!
//! The workspace builds for the x86-64 baseline (SSE2). `run` hands the
//! kernel body to `pulp`'s dispatcher, which calls it inside a function
//! compiled with the widest instruction set the CPU reports (x86-64-v3:
//! AVX2 and FMA, when present); the body is `#[inline(always)]` code, so it
//! is compiled once per instruction set. No `unsafe` here: `pulp` checks
//! the CPU features before it enters the featured function.
//!
//! The kernels never ask for fused multiply-adds (Rust does not contract
//! `a * b + c` on its own), so the baseline and the vector builds perform
//! the same IEEE operations in the same order: **their results are
//! bit-identical** (tested in `tests/kernels.rs`), on this machine and
//! on any other.

use std::sync::atomic::{AtomicU8, Ordering};

/// The instruction set of the kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The x86-64 baseline the workspace is built for (SSE2).
    Baseline,
    /// The widest the CPU supports (x86-64-v3, AVX2 and FMA, where
    /// present; otherwise the baseline).
    Native,
}

/// Particles the interior kernels take at once, one per vector lane: four
/// `f64` fill an AVX2 register. The lanes run across particles, each
/// performing the operations of the one-particle kernel in its order, so
/// the results are the same bits.
pub(crate) const LANES: usize = 4;

const AUTO: u8 = 0;
const BASELINE: u8 = 1;
static CHOICE: AtomicU8 = AtomicU8::new(AUTO);

/// Makes every later kernel call use `isa` (process-wide; for tests and
/// benchmarks that compare the two builds: results are the same either
/// way). The default is [`Isa::Native`].
pub fn set_isa(isa: Isa) {
    let v = match isa {
        Isa::Baseline => BASELINE,
        Isa::Native => AUTO,
    };
    CHOICE.store(v, Ordering::Relaxed);
}

/// The instruction set the kernels use now.
pub fn isa() -> Isa {
    if CHOICE.load(Ordering::Relaxed) == BASELINE {
        Isa::Baseline
    } else {
        Isa::Native
    }
}

/// Name of the instruction set [`Isa::Native`] selects on this CPU, for
/// benchmark records (`"x86-64-v3 (AVX2, FMA)"` or `"baseline"`).
pub fn native_name() -> &'static str {
    match pulp::Arch::new() {
        pulp::Arch::Scalar => "baseline",
        #[allow(unreachable_patterns)]
        _ => "x86-64-v3 (AVX2, FMA)",
    }
}

/// A piece of kernel work (one chunk of particles) that [`run`] compiles
/// per instruction set. Implementations mark [`Chunk::run`]
/// `#[inline(always)]` and call only `#[inline(always)]` code: only what is
/// inlined into the featured function is compiled for the vector units (a
/// closure is not: it stays a separate function built for the baseline).
pub(crate) trait Chunk {
    /// What the chunk returns.
    type Output;
    /// Does the work.
    fn run(self) -> Self::Output;
}

struct Dispatch<C>(C);

impl<C: Chunk> pulp::WithSimd for Dispatch<C> {
    type Output = C::Output;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> C::Output {
        self.0.run()
    }
}

/// Runs `chunk` compiled for the instruction set of [`isa`]. Call it once
/// per chunk of work, inside each parallel task (rayon's workers run code
/// compiled for the baseline).
#[inline(always)]
pub(crate) fn run<C: Chunk>(chunk: C) -> C::Output {
    if CHOICE.load(Ordering::Relaxed) == BASELINE {
        chunk.run()
    } else {
        pulp::Arch::new().dispatch(Dispatch(chunk))
    }
}
