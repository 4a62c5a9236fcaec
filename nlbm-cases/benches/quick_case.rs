//! A full quick elastic case: the quick-fidelity
//! Poisson block (50 x 25 x 25 = 31,250 particles, nu = 0.2, roller
//! support, 200 MPa traction) built and relaxed by ADR to the relative
//! residual 1e-8, as the `poisson-block` case runs each point of its sweep.
//! One iteration is the whole run: build, fictitious density (stiffness
//! probing), relaxation.
//!
//! Throughput: `Throughput::Elements` = particles x ADR steps of the run
//! (particle updates); the bond visits are written to
//! `target/bench-meta/` for `bench/record.py`.
//!
//! Run: `cargo bench -p nlbm-cases --bench quick_case` (10 samples of a few
//! seconds each); `NLBM_BENCH_CLOCK=cpu` times process CPU time instead.

#![allow(missing_docs, clippy::unwrap_used)] // a benchmark binary

#[path = "../../nlbm-core/benches/common/cputime.rs"]
mod cputime;

use cputime::{cpu_clock, CpuTime};
use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, Throughput};
use nlbm_cases::block::{BlockScene, Support};
use nlbm_core::prelude::*;
use std::hint::black_box;
use std::time::Duration;

const CELLS_X: usize = 50; // the quick fidelity of the poisson-block case
const NU: f64 = 0.2;
const THREADS: [usize; 2] = [1, 2];

fn run() -> (usize, usize, usize) {
    let scene = BlockScene {
        cells_x: CELLS_X,
        nu: NU,
        support: Support::Roller,
        hole: None,
        bonds: BondModel::Nlbm,
    };
    let nlbm_cases::Specimen {
        model,
        bc,
        mut state,
        ..
    } = scene.build().unwrap();
    let params = AdrParams {
        tolerance: 1e-8,
        ..AdrParams::default()
    };
    let info = adr::solve(&model, &bc, &mut state, &params).unwrap();
    let visits = state
        .bonds
        .intact()
        .iter()
        .map(|m| m.count_ones() as usize)
        .sum();
    (model.len(), info.iterations, visits)
}

fn quick_poisson_block<M: Measurement + Sync>(c: &mut Criterion<M>)
where
    M::Value: Send,
{
    let group_name = &if cpu_clock() {
        "quick_case_cpu".to_string()
    } else {
        "quick_case".to_string()
    };
    let mut g = c.benchmark_group(group_name);
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(20));
    let (particles, steps, visits) = run();
    g.throughput(Throughput::Elements((particles * steps) as u64));
    for t in THREADS {
        let id = format!("poisson_block_{CELLS_X}/t{t}");
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-meta");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join(format!("{group_name}__{}.json", id.replace('/', "_"))),
            format!(
                "{{\"group\": \"{group_name}\", \"id\": \"{id}\", \"particles\": {}, \"bond_visits\": {}, \"steps\": {steps}}}\n",
                particles * steps,
                visits * steps
            ),
        )
        .unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap();
        g.bench_function(BenchmarkId::from_parameter(&id), |b| {
            pool.install(|| b.iter(|| black_box(run())))
        });
    }
    g.finish();
}

fn main() {
    if cpu_clock() {
        let mut c = Criterion::default()
            .with_measurement(CpuTime)
            .configure_from_args();
        quick_poisson_block(&mut c);
        c.final_summary();
    } else {
        let mut c = Criterion::default().configure_from_args();
        quick_poisson_block(&mut c);
        c.final_summary();
    }
}
