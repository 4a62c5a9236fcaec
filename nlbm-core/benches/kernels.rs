//! Kernel benchmarks: the force evaluation (local
//! strain plus bond forces, `Model::internal_forces`) in 2D and 3D at three
//! lattice sizes, and one ADR step, each on 1 and 2 threads.
//!
//! Throughput is reported in particle updates per second (criterion
//! `Throughput::Elements` = particles per evaluation). The bond visits of
//! each benchmark (sum over particles of their intact bonds, so every bond
//! counts from both ends) are written to `target/bench-meta/*.json`, which
//! `bench/record.py` uses to turn particle rates into bond rates.
//!
//! Sizes, chosen from this machine's caches (lscpu: L1d 48 KiB, L2 2 MiB per
//! core, L3 480 MiB shared as reported by the hypervisor): the working set
//! of the force evaluation is ~150 B/particle in 3D, ~80 B in 2D, so
//! 12^3 and 48^2 sit in L2, 40^3 and 256^2 in L3 (10 MB, 5 MB), 160^3 and
//! 3072^2 far beyond every cache (600 MB, 750 MB).
//!
//! Run: `cargo bench -p nlbm-core --bench kernels` (all), or with a filter,
//! e.g. `cargo bench -p nlbm-core --bench kernels -- forces_3d`; with
//! `NLBM_BENCH_CLOCK=cpu` the time is process CPU time (for a loaded
//! machine, see `common/cputime.rs`).

#![allow(missing_docs, clippy::unwrap_used)] // a benchmark binary

mod common {
    pub mod cputime;
    pub mod isa;
    pub mod model;
}

use common::cputime::{cpu_clock, CpuTime};
use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, SamplingMode, Throughput};
use nlbm_core::prelude::*;
use nlbm_core::strain::BondState;
use std::hint::black_box;
use std::time::Duration;

const E: f64 = 200e9; // Pa, the paper's steel
const NU: f64 = 0.2; // the paper's Poisson block range
const SPACING: f64 = 0.02; // m; the kernel's speed does not depend on it

const SIZES_3D: [usize; 3] = [12, 40, 160];
const SIZES_2D: [usize; 3] = [48, 256, 3072];
const THREADS: [usize; 2] = [1, 2];

fn model<const D: usize>(n: usize) -> Model<D>
where
    Dim<D>: Space<D>,
{
    common::model::block(n, SPACING, E, NU)
}

/// A smooth non-affine displacement field (so that no force cancels
/// trivially) [m].
fn field<const D: usize>(m: &Model<D>) -> Vec<Vector<D>>
where
    Dim<D>: Space<D>,
{
    (0..m.len())
        .map(|i| {
            let x = m.lattice.position(i);
            std::array::from_fn(|p| 1e-6 * ((p + 1) as f64 * 7.0 * x[0] + 3.0 * x[D - 1]).sin())
        })
        .collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// Records particles and bond visits of one benchmark for the report.
fn meta(group: &str, id: &str, particles: usize, bond_visits: usize) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-meta");
    std::fs::create_dir_all(&dir).unwrap();
    let name = format!("{group}__{}.json", id.replace('/', "_"));
    std::fs::write(
        dir.join(name),
        format!(
            "{{\"group\": \"{group}\", \"id\": \"{id}\", \"particles\": {particles}, \"bond_visits\": {bond_visits}}}\n"
        ),
    )
    .unwrap();
}

fn bond_visits(masks: &[u32]) -> usize {
    masks.iter().map(|m| m.count_ones() as usize).sum()
}

/// Group name, with `_cpu` when timing CPU time.
fn group(name: &str) -> String {
    if cpu_clock() {
        format!("{name}_cpu")
    } else {
        name.to_string()
    }
}

fn forces<const D: usize, M: Measurement + Sync>(c: &mut Criterion<M>, sizes: &[usize])
where
    Dim<D>: Space<D>,
    M::Value: Send,
{
    let group_name = group(&format!("forces_{D}d"));
    let mut g = c.benchmark_group(&group_name);
    if cpu_clock() {
        // equal samples of ~0.2 s: the CPU clock advances in scheduler
        // ticks for threads other than the caller, too coarse for the
        // one-iteration samples of the default linear mode
        g.sampling_mode(SamplingMode::Flat);
    }
    g.warm_up_time(Duration::from_secs(2));
    g.measurement_time(Duration::from_secs(5));
    for &n in sizes {
        let m = model::<D>(n);
        let u = field(&m);
        let bonds = BondState::new(&m.lattice);
        let mut eps = vec![[[0.0; D]; D]; m.len()];
        let mut f = vec![[0.0; D]; m.len()];
        g.throughput(Throughput::Elements(m.len() as u64));
        if m.len() > 1_000_000 {
            g.sample_size(10);
        } else {
            g.sample_size(30);
        }
        for t in THREADS {
            let id = format!("n{n}/t{t}");
            meta(&group_name, &id, m.len(), bond_visits(bonds.intact()));
            let p = pool(t);
            g.bench_function(BenchmarkId::from_parameter(&id), |b| {
                p.install(|| {
                    b.iter(|| {
                        m.internal_forces(&bonds, black_box(&u), &mut eps, &mut f);
                        black_box(&f);
                    })
                })
            });
        }
    }
    g.finish();
}

fn forces_3d<M: Measurement + Sync>(c: &mut Criterion<M>)
where
    M::Value: Send,
{
    forces::<3, M>(c, &SIZES_3D);
}

fn forces_2d<M: Measurement + Sync>(c: &mut Criterion<M>)
where
    M::Value: Send,
{
    forces::<2, M>(c, &SIZES_2D);
}

/// One ADR step (force evaluation, residual, damping estimate, update) of
/// a block clamped at `x_min` and pulled at `x_max`, 40^3 particles.
fn adr_step<M: Measurement + Sync>(c: &mut Criterion<M>)
where
    M::Value: Send,
{
    let group_name = &group("adr_step_3d");
    let mut g = c.benchmark_group(group_name);
    g.warm_up_time(Duration::from_secs(2));
    g.measurement_time(Duration::from_secs(5));
    g.sample_size(30);
    let n = SIZES_3D[1];
    let m = model::<3>(n);
    let mut bc = Boundary::new(&m.lattice);
    bc.fix(&m.lattice, &Selection::Face(Face::min(0)), &[0, 1, 2])
        .unwrap();
    bc.traction(&m.lattice, Face::max(0), [200e6, 0.0, 0.0])
        .unwrap();
    let params = AdrParams {
        tolerance: 1e-30, // never converged: every step updates
        ..AdrParams::default()
    };
    let lambda = adr::fictitious_density(&m, &State::new(&m), 1.0);
    g.throughput(Throughput::Elements(m.len() as u64));
    for t in THREADS {
        let id = format!("n{n}/t{t}");
        let mut state = State::new(&m);
        meta(group_name, &id, m.len(), bond_visits(state.bonds.intact()));
        let mut stepper = Adr::with_density(&m, &state, &params, lambda.clone()).unwrap();
        let p = pool(t);
        g.bench_function(BenchmarkId::from_parameter(&id), |b| {
            p.install(|| {
                b.iter(|| {
                    let info = stepper.step(&m, &bc, &mut state).unwrap();
                    black_box(info);
                })
            })
        });
    }
    g.finish();
}

fn all<M: Measurement + Sync>(mut c: Criterion<M>)
where
    M::Value: Send,
{
    forces_3d(&mut c);
    forces_2d(&mut c);
    adr_step(&mut c);
    c.final_summary();
}

fn main() {
    common::isa::from_env();
    if cpu_clock() {
        all(Criterion::default()
            .with_measurement(CpuTime)
            .configure_from_args());
    } else {
        all(Criterion::default().configure_from_args());
    }
}
