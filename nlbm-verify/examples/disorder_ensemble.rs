//! The lattice-orientation plate with a seeded strength disorder, outside
//! the harness: at one load angle, a run per seed, each tip's deviation
//! from straight on, and the ensemble's mean with its gate
//! (`|mean| + 2 sd / sqrt(n) <= 5 deg`):
//!
//! `cargo run --release -p nlbm-verify --example disorder_ensemble --
//! CELLS PHI_DEG SEEDS [MODULUS]`
//!
//! - `CELLS`: cells along the plate's side (the case's ensemble: 80);
//! - `PHI_DEG`: the load's angle to the lattice, 0 to 90 deg;
//! - `SEEDS`: seeds 1 to SEEDS (two tips each; the case: 16);
//! - `MODULUS`: the Weibull modulus (default 6, the case's).
//!
//! Prints `seed,events,deviation_tip1_deg,deviation_tip2_deg` (seed 0: the
//! paper's model, no disorder) and the ensemble's line. The
//! `lattice-orientation` case runs the same plates at every angle from the
//! standard fidelity up.
#![allow(clippy::unwrap_used)] // a study: a failed unwrap names the bad argument

use nlbm_cases::orientation::OrientationScene;
use nlbm_cases::scene::CrackPathDef;
use nlbm_core::failure::Disorder;
use nlbm_verify::cases::{ensemble_statistics, plate_deviations};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: disorder_ensemble CELLS PHI_DEG SEEDS [MODULUS]");
        std::process::exit(2);
    }
    let cells: usize = args[0].parse().unwrap();
    let phi: f64 = args[1].parse().unwrap();
    let seeds: u64 = args[2].parse().unwrap();
    let modulus: f64 = args.get(3).map_or(6.0, |m| m.parse().unwrap());
    let t0 = Instant::now();
    println!("seed,events,deviation_tip1_deg,deviation_tip2_deg");
    let mut tips = Vec::new();
    for seed in 0..=seeds {
        let scene = OrientationScene {
            cells,
            phi_deg: phi,
            disorder: (seed > 0).then_some(Disorder { modulus, seed }),
            crack_path: CrackPathDef::Lattice,
        };
        let (events, dev) = plate_deviations(&scene).unwrap();
        println!("{seed},{events},{:.2},{:.2}", dev[0], dev[1]);
        if seed > 0 {
            tips.extend(dev.into_iter().filter(|d| d.is_finite()));
        }
    }
    let (mean, sd, bound) = ensemble_statistics(&tips);
    println!(
        "# {cells} cells, phi {phi} deg, m {modulus}: {} tips, mean {mean:.2} deg, sd {sd:.2} deg, \
         |mean| + 2 sd/sqrt(n) = {bound:.2} deg (gate 5: {}); {:.0} s",
        tips.len(),
        if bound <= 5.0 { "met" } else { "missed" },
        t0.elapsed().as_secs_f64()
    );
}
