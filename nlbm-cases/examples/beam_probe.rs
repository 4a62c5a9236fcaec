//! One Jenq-Shah beam run outside the harness, for rate and resolution
//! probes: `cargo run --release -p nlbm-cases --example beam_probe --
//! CELLS_Z RATE_M_PER_STEP [qs|events|step] [OFFSET_M]`. Prints the peak load, the
//! failure angle (as the `jenq-shah-beam` case measures it), the path and
//! an ASCII damage map of the mid-thickness slice.
#![allow(missing_docs, clippy::unwrap_used)]
use nlbm_cases::jenq_shah::*;
use nlbm_core::prelude::*;
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let nz: usize = args[1].parse().unwrap();
    let rate: f64 = args[2].parse().unwrap();
    let qs = args.get(3).is_some_and(|s| s == "qs");
    let events = args.get(3).is_some_and(|s| s == "events");
    let offset: f64 = args.get(4).map_or(NOTCH_OFFSET, |s| s.parse().unwrap());
    let s = BeamScene {
        cells_z: nz,
        rate,
        offset,
    };
    let mut b = s.build().unwrap();
    println!(
        "cells {:?} particles {} notch bonds {} loaded {} load_x {} notch_x {} supports {:?}",
        s.cells(),
        b.model.len(),
        b.crack_bonds,
        b.bc.prescribed().iter().filter(|p| p.rate != 0.0).count(),
        s.load_x(),
        s.notch_x(),
        s.supports_x()
    );
    let adr = AdrParams {
        tolerance: 1e-4,
        max_steps: 500_000,
        ..AdrParams::default()
    };
    let p = LoadingParams {
        scheme: if events {
            SchemeParams::Events(Default::default())
        } else if qs {
            SchemeParams::QuasiStatic(Equilibrium::Relaxation(adr))
        } else {
            SchemeParams::StepPerIncrement(adr)
        },
        increments: 2_000_000,
        drop_fraction: DROP_FRACTION,
        record_every: 1,
        snapshots: vec![],
    };
    let t = Instant::now();
    let f = b.failure.unwrap();
    let r = loading::run(&b.model, &mut b.bc, &mut b.state, &f, &p).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let peak = r
        .history
        .iter()
        .max_by(|a, b| a.reaction.total_cmp(&b.reaction))
        .unwrap();
    println!("stop {:?} inc {} steps {} wall {secs:.1}s peak {:.1} N at {:.5} mm (inc {}), first break inc {:?}", r.stop, r.increments, r.steps, peak.reaction, peak.displacement*1e3, peak.increment, r.breakages.first().map(|b| b.increment));
    for h in r.history.iter().step_by((r.history.len() / 15).max(1)) {
        println!(
            "  inc {} d {:.5} mm R {:.1} N broken {}",
            h.increment,
            h.displacement * 1e3,
            h.reaction,
            h.broken
        );
    }
    let damage: Vec<f64> = (0..b.model.len())
        .map(|i| b.state.damage(&b.model, i))
        .collect();
    let path = BeamPath::measure(&b.model.lattice, &damage, s.notch_x(), s.load_x());
    println!(
        "path cont {}/{} load zone dmg {} angle {:.1} fit {:.1} init {:.1} miss {:.1} mm",
        path.continuous_layers,
        path.ligament_layers,
        path.load_zone_damaged,
        path.failure_angle(),
        path.fitted_angle(None),
        path.fitted_angle(Some(INITIATION_LAYERS)),
        path.miss_distance() * 1e3
    );
    for pt in &path.points {
        println!(
            "   z {:.1} x-notch {:.1} mm",
            pt[0] * 1e3,
            (pt[1] - s.notch_x()) * 1e3
        );
    }
    // ascii map mid-thickness
    let lat = &b.model.lattice;
    let [nx, ny, nz] = lat.counts();
    for k in (0..nz).rev() {
        let mut line = String::new();
        for i in 0..nx {
            let c = lat
                .particle_at([i, ny / 2, k])
                .map(|p| damage[p])
                .unwrap_or(0.0);
            line.push(if c > 0.2 {
                '#'
            } else if c > 0.0 {
                '.'
            } else {
                ' '
            });
        }
        println!("|{line}|");
    }
}
