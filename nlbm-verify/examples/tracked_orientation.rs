//! The lattice-orientation plate with tracked crack directions, outside
//! the harness: at each load angle given, the paper's model and the
//! tracked one, each tip's deviation from straight on [deg]:
//!
//! `cargo run --release -p nlbm-verify --example tracked_orientation --
//! CELLS RULE PHI_DEG...`
//!
//! - `CELLS`: cells along the plate's side;
//! - `RULE`: `principal_stress`, `max_tangential_stress`, or `lattice`
//!   (the paper's model, the negative control);
//! - `PHI_DEG`: the load's angles to the lattice, 0 to 90 deg.
//!
//! Prints `phi_deg,rule,events,seconds,deviation_tip1_deg,deviation_tip2_deg`.
//! With `ASCII=1` in the environment, each plate is also run once more and
//! its damage drawn on stderr (`#` damage > 0.3, `+` any), one character
//! per particle. The `lattice-orientation` case runs the tracked plates at
//! its fidelity's sizes and angles, gated.
#![allow(clippy::unwrap_used)] // a study: a failed unwrap names the bad argument

use nlbm_cases::orientation::OrientationScene;
use nlbm_cases::scene::{CrackPathDef, TrackingRuleDef};
use nlbm_verify::cases::plate_deviations;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: tracked_orientation CELLS RULE PHI_DEG...");
        std::process::exit(2);
    }
    let cells: usize = args[0].parse().unwrap();
    let crack_path = match args[1].as_str() {
        "lattice" => CrackPathDef::Lattice,
        "principal_stress" => CrackPathDef::tracked(),
        "max_tangential_stress" => match CrackPathDef::tracked() {
            CrackPathDef::Tracked {
                radius, look_ahead, ..
            } => CrackPathDef::Tracked {
                radius,
                look_ahead,
                rule: TrackingRuleDef::MaxTangentialStress,
            },
            other => other,
        },
        "stress_intensity" => match CrackPathDef::tracked() {
            CrackPathDef::Tracked {
                radius, look_ahead, ..
            } => CrackPathDef::Tracked {
                radius,
                look_ahead,
                rule: TrackingRuleDef::StressIntensity,
            },
            other => other,
        },
        other => panic!("unknown rule {other}: principal_stress, max_tangential_stress or lattice"),
    };
    println!("phi_deg,rule,events,seconds,deviation_tip1_deg,deviation_tip2_deg");
    for phi in &args[2..] {
        let phi: f64 = phi.parse().unwrap();
        let scene = OrientationScene {
            cells,
            phi_deg: phi,
            disorder: None,
            crack_path,
        };
        if std::env::var_os("ASCII").is_some() {
            ascii(&scene);
        }
        let t0 = Instant::now();
        let (events, dev) = plate_deviations(&scene).unwrap();
        println!(
            "{phi},{},{events},{:.1},{:.2},{:.2}",
            args[1],
            t0.elapsed().as_secs_f64(),
            dev[0],
            dev[1]
        );
    }
}

/// Runs the plate and draws its final damage on stderr.
fn ascii(scene: &OrientationScene) {
    use nlbm_cases::solver::{Hooks, Solver};
    let mut plate = scene.build().unwrap();
    let solved =
        Solver::Loading(scene.loading().unwrap()).run(&mut plate, None, &mut Hooks::default());
    let r = solved.into_report().unwrap();
    eprintln!("events {} stop {:?}", r.increments, r.stop);
    let m = &plate.model;
    let n = m.lattice.counts();
    for y in (0..n[1]).rev() {
        let line: String = (0..n[0])
            .map(|x| {
                let i = m.lattice.particle_at([x, y]).unwrap();
                let d = plate.state.damage(m, i);
                if d > 0.3 {
                    '#'
                } else if d > 0.0 {
                    '+'
                } else {
                    '.'
                }
            })
            .collect();
        eprintln!("{line}");
    }
}
