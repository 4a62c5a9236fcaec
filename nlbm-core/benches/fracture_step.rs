//! What failure bookkeeping costs: one step of the step-per-increment
//! loading scheme (`solver::loading`: force evaluation and residual, then
//! the update), on the same lattice, without the breakage check
//! (`elastic`), with the check fused into the force evaluation as the
//! loading driver runs it (`fracture`: `Adr::evaluate_checked`, then
//! `failure::break_bonds`) and with the separate check that follows the
//! evaluation (`separate`: `failure::break_overloaded`, the energy of every
//! breakable intact bond against `w0`, what the driver did before the
//! fused check), in 2D and 3D, on an intact lattice and on one with a
//! pre-crack, 1 and 2 threads.
//!
//! `w0` is set far above any bond energy of the run, so the check finds
//! nothing and every step does the same work (a bond that broke would
//! change the lattice between samples). The pre-crack cuts every bond that
//! crosses the mid-plane `x = L/2` below half the height (`y < L/2`): about
//! one bond in 2n of the lattice, the masks the kernels then skip.
//!
//! Throughput: particle updates per second. Run:
//! `cargo bench -p nlbm-core --bench fracture_step`; with
//! `NLBM_BENCH_CLOCK=cpu` the time is process CPU time (a loaded machine).

#![allow(missing_docs, clippy::unwrap_used)] // a benchmark binary

mod common {
    pub mod cputime;
    pub mod isa;
    pub mod model;
}

use common::cputime::{cpu_clock, CpuTime};
use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, SamplingMode, Throughput};
use nlbm_core::failure::{break_bonds, break_overloaded, FusedCheck};
use nlbm_core::prelude::*;
use std::hint::black_box;
use std::time::Duration;

const E: f64 = 200e9; // Pa, the paper's steel
const NU: f64 = 0.2;
const SPACING: f64 = 0.02; // m; the speed does not depend on it
/// Lattice sizes: the mid sizes of `kernels.rs` (L3-resident, 64,000 and
/// 65,536 particles).
const N_3D: usize = 40;
const N_2D: usize = 256;
const THREADS: [usize; 2] = [1, 2];
/// Critical bond energy [J/m^6]: far above every bond energy of these runs
/// (at 200 MPa a bond stores ~1e5 J/m^6), so no bond breaks.
const W0_NEVER: f64 = 1e30;

fn model<const D: usize>(n: usize) -> Model<D>
where
    Dim<D>: Space<D>,
{
    common::model::block(n, SPACING, E, NU)
}

/// Breaks the bonds crossing `x = L/2` below `y = L/2` (module docs).
fn pre_crack<const D: usize>(m: &Model<D>, state: &mut State<D>, n: usize)
where
    Dim<D>: Space<D>,
{
    let half = 0.5 * n as f64 * SPACING;
    for i in 0..m.len() {
        let mut mask = state.bonds.intact()[i];
        while mask != 0 {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let (a, b) = (
                m.lattice.position(i),
                m.lattice.position(m.lattice.partner(i, k)),
            );
            if (a[0] - half) * (b[0] - half) < 0.0 && a[1].max(b[1]) < half {
                state.bonds.break_bond(&m.lattice, i, k);
            }
        }
    }
}

fn group(name: &str) -> String {
    if cpu_clock() {
        format!("{name}_cpu")
    } else {
        name.to_string()
    }
}

fn steps<const D: usize, M: Measurement + Sync>(c: &mut Criterion<M>, n: usize)
where
    Dim<D>: Space<D>,
    M::Value: Send,
{
    let mut g = c.benchmark_group(group(&format!("loading_step_{D}d")));
    if cpu_clock() {
        g.sampling_mode(SamplingMode::Flat);
    }
    g.warm_up_time(Duration::from_secs(2));
    g.measurement_time(Duration::from_secs(5));
    g.sample_size(30);
    let m = model::<D>(n);
    let mut bc = Boundary::new(&m.lattice);
    let all: Vec<usize> = (0..D).collect();
    bc.fix(&m.lattice, &Selection::Face(Face::min(0)), &all)
        .unwrap();
    let mut t = [0.0; D];
    t[0] = 200e6;
    bc.traction(&m.lattice, Face::max(0), t).unwrap();
    let params = AdrParams {
        tolerance: 1e-30, // never converged: every step updates
        ..AdrParams::default()
    };
    let failure = Failure::new(W0_NEVER).unwrap();
    g.throughput(Throughput::Elements(m.len() as u64));
    for cracked in [false, true] {
        for check in ["elastic", "fracture", "separate"] {
            for th in THREADS {
                let id = format!(
                    "{}/{check}/n{n}/t{th}",
                    if cracked { "cracked" } else { "intact" },
                );
                let mut state = State::new(&m);
                if cracked {
                    pre_crack(&m, &mut state, n);
                }
                let mut adr = Adr::new(&m, &state, &params).unwrap();
                let mut fused = FusedCheck::new();
                let p = rayon::ThreadPoolBuilder::new()
                    .num_threads(th)
                    .build()
                    .unwrap();
                g.bench_function(BenchmarkId::from_parameter(&id), |b| {
                    p.install(|| {
                        b.iter(|| {
                            let found = match check {
                                "elastic" => {
                                    black_box(adr.evaluate(&m, &bc, &mut state).unwrap());
                                    Vec::new()
                                }
                                "fracture" => {
                                    let (info, found) = adr
                                        .evaluate_checked(&m, &bc, &mut state, &mut fused, &failure)
                                        .unwrap();
                                    black_box(info);
                                    break_bonds(&m, &mut state, &found);
                                    found
                                }
                                _ => {
                                    black_box(adr.evaluate(&m, &bc, &mut state).unwrap());
                                    break_overloaded(&m, &mut state, &failure)
                                }
                            };
                            assert!(found.is_empty(), "a bond broke: raise W0_NEVER");
                            black_box(adr.advance(&bc, &mut state));
                        })
                    })
                });
            }
        }
    }
    g.finish();
}

fn all<M: Measurement + Sync>(mut c: Criterion<M>)
where
    M::Value: Send,
{
    steps::<3, M>(&mut c, N_3D);
    steps::<2, M>(&mut c, N_2D);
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
