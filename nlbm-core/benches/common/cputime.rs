//! A criterion measurement of process CPU time (every thread's time on a
//! CPU, [`nlbm_core::cputime`], in ns), for timing on a loaded
//! machine: wall time then counts the time other processes held the cores,
//! CPU time does not (cache sharing with them still slows the code). With
//! `NLBM_BENCH_CLOCK=cpu` the benches use it and name their groups
//! `*_cpu`; rates are then per CPU-second, i.e. per busy core. Idle rayon
//! workers spin briefly between jobs, which counts as CPU time, so for 2
//! threads this clock slightly underestimates the rate.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::Throughput;

/// CPU time of the whole process [ns] ([`nlbm_core::cputime`]); 0 where
/// `/proc` has no schedstat.
pub fn process_cpu_ns() -> u64 {
    nlbm_core::cputime::process_cpu_ns().unwrap_or(0)
}

/// Whether the benches should measure CPU time (`NLBM_BENCH_CLOCK=cpu`).
pub fn cpu_clock() -> bool {
    std::env::var("NLBM_BENCH_CLOCK").as_deref() == Ok("cpu")
}

/// Process CPU time as a criterion measurement [ns].
pub struct CpuTime;

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        process_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        process_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (f, unit) = if typical < 1e3 {
            (1.0, "ns cpu")
        } else if typical < 1e6 {
            (1e-3, "us cpu")
        } else if typical < 1e9 {
            (1e-6, "ms cpu")
        } else {
            (1e-9, "s cpu")
        };
        for v in values.iter_mut() {
            *v *= f;
        }
        unit
    }
    fn scale_throughputs(&self, typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let per = match *t {
            Throughput::Elements(n) | Throughput::ElementsAndBytes { elements: n, .. } => n as f64,
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Bits(n) => n as f64,
        };
        let rate = per * 1e9 / typical;
        let (f, unit) = if rate < 1e3 {
            (1.0, "elem/cpu-s")
        } else if rate < 1e6 {
            (1e-3, "Kelem/cpu-s")
        } else {
            (1e-6, "Melem/cpu-s")
        };
        for v in values.iter_mut() {
            *v = per * 1e9 / *v * f;
        }
        unit
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}
