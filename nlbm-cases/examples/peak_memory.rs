//! Peak resident memory per particle of a 3D elastic relaxation:
//! the paper-size Poisson block (`cells_x` = 100: 100 x 50 x 50 = 250,000
//! particles, nu = 0.2, roller support, 200 MPa traction), a few hundred ADR
//! steps, then the peak resident set (`VmHWM` of `/proc/self/status`)
//! divided by the number of particles.
//!
//! `cargo run --release -p nlbm-cases --example peak_memory -- [CELLS_X] [STEPS]`
//! prints one JSON line. Target: at most 250 B/particle.

use nlbm_cases::block::{BlockScene, Support};
use nlbm_core::prelude::*;
use std::time::Instant;

/// `VmHWM` (peak resident set) or `VmRSS` of this process [B], if the
/// kernel reports it.
fn status_bytes(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// CPU time of the whole process [ns] ([`nlbm_core::cputime`]), so that
/// the rate can be judged on a loaded machine; 0 where `/proc` has no
/// schedstat.
fn process_cpu_ns() -> u64 {
    nlbm_core::cputime::process_cpu_ns().unwrap_or(0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let cells_x: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(100);
    let steps: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(300);
    let base = status_bytes("VmRSS:").unwrap_or(0);
    let scene = BlockScene {
        cells_x,
        nu: 0.2,
        support: Support::Roller,
        hole: None,
        bonds: BondModel::Nlbm,
    };
    let t0 = Instant::now();
    let nlbm_cases::Specimen {
        model,
        bc,
        mut state,
        ..
    } = scene.build()?;
    let params = AdrParams {
        tolerance: 1e-30, // run exactly `steps` steps
        ..AdrParams::default()
    };
    let mut adr = Adr::new(&model, &state, &params)?;
    let setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let c1 = process_cpu_ns();
    for _ in 0..steps {
        adr.step(&model, &bc, &mut state)?;
    }
    let run = t1.elapsed().as_secs_f64();
    let cpu = (process_cpu_ns() - c1) as f64 * 1e-9;
    let visits: usize = state
        .bonds
        .intact()
        .iter()
        .map(|m| m.count_ones() as usize)
        .sum();
    let n = model.len();
    let peak = status_bytes("VmHWM:").ok_or("no VmHWM in /proc/self/status (not Linux?)")?;
    println!(
        "{{\"cells_x\": {cells_x}, \"particles\": {n}, \"steps\": {steps}, \"threads\": {}, \"peak_rss_bytes\": {peak}, \"rss_before_build_bytes\": {base}, \"bytes_per_particle\": {:.1}, \"setup_s\": {setup:.3}, \"steps_s\": {run:.3}, \"steps_cpu_s\": {cpu:.3}, \"bond_visits_per_step\": {visits}, \"particle_steps_per_s\": {:.4e}, \"bond_visits_per_s\": {:.4e}, \"bond_visits_per_cpu_s\": {:.4e}, \"load_1min_after\": {}}}",
        rayon::current_num_threads(),
        peak as f64 / n as f64,
        (n * steps) as f64 / run,
        (visits * steps) as f64 / run,
        (visits * steps) as f64 / cpu,
        std::fs::read_to_string("/proc/loadavg")
            .ok()
            .and_then(|l| l.split_whitespace().next().map(str::to_string))
            .unwrap_or_else(|| "null".into()),
    );
    Ok(())
}
