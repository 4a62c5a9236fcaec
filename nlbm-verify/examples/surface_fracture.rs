//! The SEN plate (Section 3.2) with and without the line-end surface
//! correction of `nlbm_core::surface` (the fracture benchmarks must not be
//! worse with the correction on): the `sen-plate` case's main run
//! (the paper's rate, one ADR step per increment) at a fidelity, and the
//! quantities its gates read; the factors computed from the notched bond
//! state (the notch a free surface) or from the lattice alone (the notch's
//! faces uncorrected), and kept while bonds break.
//!
//! `cargo run --release -p nlbm-verify --example surface_fracture -- quick [qs]`
//! (SEN plate), `-- quick beam` (the Jenq-Shah beam's main run, the same
//! way, factors of the lattice).

#![allow(clippy::unwrap_used)] // an example: a failed run is reported by the panic

use nlbm_cases::jenq_shah::{self as js, BeamScene};
use nlbm_cases::sen::{self, SenScene};
use nlbm_cases::Fidelity;
use nlbm_core::prelude::*;
use nlbm_core::surface::{BondFactors, Method};
use std::time::Instant;

/// The line-end factors of the lattice's own bonds (the notch's faces
/// uncorrected, like a crack grown later).
fn corrected<const D: usize>(model: &Model<D>) -> Model<D>
where
    Dim<D>: Space<D>,
{
    let f = BondFactors::compute(
        &model.lattice,
        model.lattice.bonds(),
        &model.stiffness,
        Method::LineEnd,
    )
    .unwrap();
    model.clone().with_surface(f).unwrap()
}

/// The `jenq-shah-beam` case's main run (the paper's rate) both ways.
fn beam(fidelity: Fidelity) {
    let scene = BeamScene::at(fidelity);
    for correct in [false, true] {
        let mut b = scene.build().unwrap();
        let model = if correct {
            corrected(&b.model)
        } else {
            b.model.clone()
        };
        // the case's own schedule (the scene's [loading])
        let params = b.loading.clone().unwrap();
        let t = Instant::now();
        let failure = b.failure.unwrap();
        let r = loading::run(&model, &mut b.bc, &mut b.state, &failure, &params).unwrap();
        let damage: Vec<f64> = (0..model.len())
            .map(|i| b.state.damage(&model, i))
            .collect();
        let path = js::BeamPath::measure(&model.lattice, &damage, scene.notch_x(), scene.load_x());
        let [nx, ny, nz] = scene.cells();
        println!(
            "beam {nx}x{ny}x{nz} {}: ligament cracked {:.3}, failure angle {:.1} deg, load zone damaged {}, \
             peak load {:.4} kN, {} increments, stop {:?}, {:.1} s",
            if correct { "line-end" } else { "none" },
            path.ligament_fraction(),
            path.failure_angle(),
            path.load_zone_damaged,
            1e-3 * r.peak_reaction,
            r.increments,
            r.stop,
            t.elapsed().as_secs_f64()
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fidelity = match args.first().map(String::as_str) {
        Some("standard") => Fidelity::Standard,
        Some("paper") => Fidelity::Paper,
        _ => Fidelity::Quick,
    };
    if args.iter().any(|a| a == "beam") {
        beam(fidelity);
        return;
    }
    // `qs`: the case's quasi-static reference (5 um per increment, relaxed
    // after every increment and breakage) instead of the paper's rate
    let qs = args.iter().any(|a| a == "qs");
    let mut scene = SenScene::at(fidelity);
    if qs {
        scene.rate = 5e-6;
    }
    let sigma_lefm = sen::lefm_failure_stress(sen::NOTCH_LENGTH);
    // 0: none; 1: factors of the notched bond state; 2: of the lattice
    // (the notch's faces left uncorrected, like a crack grown later)
    for correct in [0, 1, 2] {
        let mut plate = scene.build().unwrap();
        let model = if correct > 0 {
            let intact = if correct == 1 {
                plate.state.bonds.intact().to_vec()
            } else {
                plate.model.lattice.bonds().to_vec()
            };
            let f = BondFactors::compute(
                &plate.model.lattice,
                &intact,
                &plate.model.stiffness,
                Method::LineEnd,
            )
            .unwrap();
            plate.model.clone().with_surface(f).unwrap()
        } else {
            plate.model.clone()
        };
        // the case's own schedule (the scene's [loading]), quasi-static
        // with `qs`
        let mut params = plate.loading.clone().unwrap();
        if qs {
            params.scheme = params.scheme.as_kind(Scheme::QuasiStatic);
        }
        let t = Instant::now();
        let r = loading::run(
            &model,
            &mut plate.bc,
            &mut plate.state,
            &plate.failure.unwrap(),
            &params,
        )
        .unwrap();
        let wall = t.elapsed().as_secs_f64();
        let damage: Vec<f64> = (0..model.len())
            .map(|i| plate.state.damage(&model, i))
            .collect();
        let path = sen::CrackPath::measure(&model.lattice, &damage, scene.notch_length());
        let peak_force = 0.5 * r.peak_reaction;
        let nominal = peak_force / (sen::WIDTH * sen::THICKNESS);
        let area = path.length() * sen::THICKNESS;
        let energy = if area > 0.0 {
            nlbm_core::failure::energy_balance(r.dissipated_energy, sen::fracture_energy(), area)
                .unwrap_or(f64::NAN)
        } else {
            f64::NAN
        };
        println!(
            "SEN {}x{} {}: ligament cracked {:.3}, max deviation {:.2} spacings, grip damaged {}, \
             peak force {:.4} kN, NLBM/LEFM {:.4}, energy ratio {:.3}, {} increments, stop {:?}, {wall:.1} s",
            scene.cells_x,
            scene.cells_y(),
            ["none", "line-end (notched state)", "line-end (lattice)"][correct],
            path.ligament_fraction(),
            path.max_deviation,
            path.grip_damaged,
            1e-3 * peak_force,
            nominal / sigma_lefm,
            energy,
            r.increments,
            r.stop,
        );
    }
}
