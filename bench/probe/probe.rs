//! Machine probe for the kernel roofline: sustained memory
//! bandwidth (STREAM triad `a = b + s c`, 24 B counted per element, write
//! allocation not counted, as STREAM does) and floating-point throughput
//! (independent multiply-add chains), on 1 and 2 threads.
//!
//! No dependencies: `bench/run.sh` compiles it twice with `rustc -O`, once
//! for the baseline x86-64 target the workspace is built for (SSE2: no FMA,
//! 2 doubles per vector) and once with `-C target-cpu=native` (the
//! hardware's ceiling), and prints one JSON object per build.

use std::hint::black_box;
use std::time::Instant;

const TRIAD_LEN: usize = 1 << 25; // 32 Mi doubles per array, 768 MiB in all
const LANES: usize = 128; // independent chains: latency x ports x vector width
const FMA_ITERS: usize = 4_000_000;

#[inline(always)]
fn madd(a: f64, m: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(m, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * m + c
    }
}

fn fma_chunk(iters: usize, seed: f64) -> f64 {
    let mut acc = [0.0f64; LANES];
    for (l, a) in acc.iter_mut().enumerate() {
        *a = seed + l as f64 * 1e-3;
    }
    let m = black_box(0.999_999_9);
    let c = black_box(1e-7);
    for _ in 0..iters {
        for a in acc.iter_mut() {
            *a = madd(*a, m, c);
        }
    }
    acc.iter().sum()
}

/// CPU time of the calling thread [ns] (`/proc/thread-self/schedstat`),
/// so that rates per CPU-second can be given on a loaded machine; 0 where
/// `/proc` has no schedstat. Read inside each worker: an exited thread's
/// time leaves the process's task list.
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Multiply-add throughput (2 flops per multiply-add): [flop/s] of wall
/// time and [flop per CPU-second] of one thread.
fn fma_rate(threads: usize) -> (f64, f64) {
    let t0 = Instant::now();
    let (s, cpu_ns): (f64, u64) = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..threads)
            .map(|t| {
                sc.spawn(move || {
                    let c0 = thread_cpu_ns();
                    let r = fma_chunk(FMA_ITERS, t as f64);
                    (r, thread_cpu_ns() - c0)
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| h.join().unwrap_or((0.0, 0)))
            .fold((0.0, 0), |(a, b), (r, c)| (a + r, b + c))
    });
    black_box(s);
    let dt = t0.elapsed().as_secs_f64();
    let cpu = cpu_ns as f64 * 1e-9;
    let flops = (threads * FMA_ITERS * LANES * 2) as f64;
    (flops / dt, flops / cpu)
}

/// Triad bandwidth, best of `reps`: [B/s] of wall time and [B per
/// CPU-second] (the thread's own rate, when it ran).
fn triad_rate(threads: usize, a: &mut [f64], b: &[f64], c: &[f64], reps: usize) -> (f64, f64) {
    let n = a.len();
    let chunk = n.div_ceil(threads);
    let s = black_box(3.0);
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        let cpu_ns: u64 = std::thread::scope(|sc| {
            let hs: Vec<_> = a
                .chunks_mut(chunk)
                .zip(b.chunks(chunk))
                .zip(c.chunks(chunk))
                .map(|((ac, bc), cc)| {
                    sc.spawn(move || {
                        let c0 = thread_cpu_ns();
                        for i in 0..ac.len() {
                            ac[i] = bc[i] + s * cc[i];
                        }
                        thread_cpu_ns() - c0
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap_or(0)).sum()
        });
        best = best.min(t0.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_ns as f64 * 1e-9);
        black_box(&a[0]);
    }
    ((24 * n) as f64 / best, (24 * n) as f64 / best_cpu)
}

fn main() {
    let native = cfg!(target_feature = "avx2");
    let mut a = vec![0.0f64; TRIAD_LEN];
    let b = vec![1.0f64; TRIAD_LEN];
    let c = vec![2.0f64; TRIAD_LEN];
    // first touch of every page outside the timing
    triad_rate(1, &mut a, &b, &c, 1);
    let (bw1, bw1c) = triad_rate(1, &mut a, &b, &c, 5);
    let (bw2, bw2c) = triad_rate(2, &mut a, &b, &c, 5);
    let (f1, f1c) = fma_rate(1);
    let (f2, f2c) = fma_rate(2);
    println!(
        "{{\"build\": \"{}\", \"fma\": {}, \"triad_bytes_per_s_1t\": {bw1:.4e}, \"triad_bytes_per_s_2t\": {bw2:.4e}, \"flops_1t\": {f1:.4e}, \"flops_2t\": {f2:.4e}, \"triad_bytes_per_cpu_s_1t\": {bw1c:.4e}, \"triad_bytes_per_cpu_s_2t\": {bw2c:.4e}, \"flops_per_cpu_s_1t\": {f1c:.4e}, \"flops_per_cpu_s_2t\": {f2c:.4e}}}",
        if native { "target-cpu=native" } else { "x86-64 baseline (as the workspace)" },
        cfg!(target_feature = "fma"),
    );
}
