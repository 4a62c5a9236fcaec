//! The Ayatollahi-Aliha plate as the harness gates it (load on the lattice
//! y axis, rate-free), with and without crack-direction tracking, outside
//! the harness:
//!
//! `cargo run --release -p nlbm-verify --example aa_tracked -- CELLS BETA_DEG...`
//!
//! Prints, per crack angle and model (`lattice`, the paper's; tracked with
//! the `principal_stress` or the `max_tangential_stress` rule), the events, each tip's initiation
//! angle [deg] beside the MTS kink angle of reference-data/aa-plate/sif.csv
//! (the gate: within 10 deg), each tip's final direction to the loading
//! axis [deg] (the gate: 90 within 15), the peak pin load [kN], and each
//! tip's path against the incremental-LEFM path of
//! reference-data/aa-plate/crack_path_beta*.csv: the largest and the mean
//! distance over their common length [spacings] (the tracked gate: the
//! largest within 2). The `aa-plate` case runs the same plates at its
//! fidelity's size.
#![allow(clippy::unwrap_used)] // a study: a failed unwrap names the bad argument

use nlbm_cases::scene::{CrackPathDef, TrackingRuleDef};
use nlbm_verify::cases::plate_angles;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: aa_tracked CELLS BETA_DEG...");
        std::process::exit(2);
    }
    let cells: usize = args[0].parse().unwrap();
    println!(
        "beta_deg,model,events,seconds,initiation_tip1_deg,initiation_tip2_deg,\
         final_to_axis_tip1_deg,final_to_axis_tip2_deg,peak_kN,\
         lefm_max_tip1_spacings,lefm_mean_tip1_spacings,lefm_max_tip2_spacings,\
         lefm_mean_tip2_spacings"
    );
    for beta in &args[1..] {
        let beta: f64 = beta.parse().unwrap();
        let with = |rule| match CrackPathDef::tracked() {
            CrackPathDef::Tracked {
                radius, look_ahead, ..
            } => CrackPathDef::Tracked {
                radius,
                look_ahead,
                rule,
            },
            other => other,
        };
        let all = [
            (CrackPathDef::Lattice, "lattice"),
            (CrackPathDef::tracked(), "principal_stress"),
            (
                with(TrackingRuleDef::MaxTangentialStress),
                "max_tangential_stress",
            ),
            (with(TrackingRuleDef::StressIntensity), "stress_intensity"),
        ];
        let wanted = std::env::var("MODELS").unwrap_or_default();
        let models = all
            .into_iter()
            .filter(|(_, n)| wanted.is_empty() || wanted.split(',').any(|w| w == *n));
        for (path, name) in models {
            let t0 = Instant::now();
            let p = plate_angles(cells, beta, path).unwrap();
            let (init, fin) = (p.initiation, p.final_to_axis);
            let lefm = p.lefm_distance.map(|d| {
                d.map_or("nan,nan".to_string(), |d| {
                    format!("{:.2},{:.2}", d.max / p.spacing, d.mean / p.spacing)
                })
            });
            println!(
                "{beta},{name},{},{:.1},{:.2},{:.2},{:.2},{:.2},{:.3},{},{}",
                p.events,
                t0.elapsed().as_secs_f64(),
                init[0],
                init[1],
                fin[0],
                fin[1],
                p.peak_load * 1e-3,
                lefm[0],
                lefm[1],
            );
        }
    }
}
