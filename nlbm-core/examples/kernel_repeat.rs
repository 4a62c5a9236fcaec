//! Repeats one force evaluation (`Model::internal_forces`) on the `n^D`
//! benchmark block of `benches/kernels.rs`, for instruction counts and
//! profiles of the kernel alone:
//! `valgrind --tool=callgrind target/release/examples/kernel_repeat 3 40 5`
//! (dimension, cells per axis, evaluations; a fourth argument `fused` runs
//! the evaluation with the fused breakage check, `FusedCheck`, at a
//! critical energy nothing reaches). Prints the time per evaluation [s] and
//! a checksum of the forces [N/m^3].

#![allow(clippy::unwrap_used)] // a measuring tool: bad arguments panic

#[path = "../benches/common/model.rs"]
mod model;

use nlbm_core::prelude::*;
use nlbm_core::strain::BondState;
use std::time::Instant;

fn run<const D: usize>(n: usize, reps: usize, fused: bool)
where
    Dim<D>: Space<D>,
{
    let m: Model<D> = model::block(n, 0.02, 200e9, 0.2);
    let u: Vec<Vector<D>> = (0..m.len())
        .map(|i| {
            let x = m.lattice.position(i);
            std::array::from_fn(|p| 1e-6 * ((p + 1) as f64 * 7.0 * x[0] + 3.0 * x[D - 1]).sin())
        })
        .collect();
    let bonds = BondState::new(&m.lattice);
    let mut eps = vec![[[0.0; D]; D]; m.len()];
    let mut f = vec![[0.0; D]; m.len()];
    let failure = nlbm_core::failure::Failure::new(1e30).unwrap();
    let mut check = nlbm_core::failure::FusedCheck::new();
    let t0 = Instant::now();
    for _ in 0..reps {
        if fused {
            let found = check.internal_forces(&m, &bonds, &u, &mut eps, &mut f, &failure);
            assert!(found.is_empty());
        } else {
            m.internal_forces(&bonds, &u, &mut eps, &mut f);
        }
    }
    let dt = t0.elapsed().as_secs_f64() / reps as f64;
    let sum: f64 = f.iter().flatten().map(|x| x.abs()).sum();
    println!("{D}D n={n}: {dt:.3e} s per evaluation, {:.3e} particles/s, checksum {sum:.6e}", m.len() as f64 / dt);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a: Vec<usize> = args.iter().take(3).map(|s| s.parse().unwrap()).collect();
    let (d, n, reps) = (a[0], a[1], a[2]);
    let fused = args.get(3).is_some_and(|s| s == "fused");
    if d == 2 {
        run::<2>(n, reps, fused);
    } else {
        run::<3>(n, reps, fused);
    }
}
