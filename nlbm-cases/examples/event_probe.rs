//! Probe of the event-driven scheme on the SEN plate: events, solver
//! iterations per event, wall time, peak reaction, crack path.
//!
//! `cargo run --release -p nlbm-cases --example event_probe -- CELLS_X [events|qs|step] [TOL] [GROUP]`

use nlbm_cases::sen::{CrackPath, SenScene, DROP_FRACTION};
use nlbm_core::prelude::*;
use nlbm_core::solver::events::EventParams;
use nlbm_core::solver::loading::{loading_adr, run, Scheme};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cells: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(24);
    let scheme = match args.get(2).map(String::as_str) {
        Some("qs") => Scheme::QuasiStatic,
        Some("step") => Scheme::StepPerIncrement,
        _ => Scheme::Events,
    };
    let tol: f64 = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(1e-8);
    let group: f64 = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(0.0);
    // relaxation schemes: PROBE_RATE_DIV (rate divisor), PROBE_PRELOAD
    // (fraction of the first-break load to start from), PROBE_ADR_TOL
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let base = SenScene::at(nlbm_cases::Fidelity::Quick);
    let scene = SenScene {
        cells_x: cells,
        rate: base.rate / env("PROBE_RATE_DIV").unwrap_or(1.0),
        ..base
    };
    let mut p = scene.build().expect("build");
    let mut offset = 0.0;
    if scheme != Scheme::Events {
        if let Some(f) = env("PROBE_PRELOAD") {
            offset = nlbm_core::solver::preload::elastic_start(
                &p.model,
                &mut p.bc,
                &mut p.state,
                p.failure.as_ref().expect("the SEN plate fractures"),
                f,
                1.0,
            )
            .expect("preload")
            .displacement;
        }
    }
    let mut adr = loading_adr();
    if let Some(t) = env("PROBE_ADR_TOL") {
        adr.tolerance = t;
    }
    let mut events = EventParams {
        group_tolerance: group,
        ..EventParams::default()
    };
    events.solver.tolerance = tol;
    let (scheme_params, increments) = match scheme {
        Scheme::Events => (SchemeParams::Events(events), 1_000_000),
        Scheme::QuasiStatic => (
            SchemeParams::QuasiStatic(Equilibrium::Relaxation(adr)),
            200_000,
        ),
        Scheme::StepPerIncrement => (SchemeParams::StepPerIncrement(adr), 200_000),
    };
    let params = LoadingParams {
        scheme: scheme_params,
        increments,
        drop_fraction: DROP_FRACTION,
        ..LoadingParams::default()
    };
    let t = Instant::now();
    let r = run(
        &p.model,
        &mut p.bc,
        &mut p.state,
        p.failure.as_ref().expect("the SEN plate fractures"),
        &params,
    )
    .expect("run");
    let secs = t.elapsed().as_secs_f64();
    let damage: Vec<f64> = (0..p.model.len())
        .map(|i| p.state.damage(&p.model, i))
        .collect();
    let path = CrackPath::measure(&p.model.lattice, &damage, scene.notch_length());
    println!(
        "cells {cells} scheme {scheme:?} tol {tol:e} group {group} rate {:e} preload offset {offset:e}: stop {} | rows {} increments {} steps {} | {secs:.2} s | peak {:.6e} N | dissipated {:.6e} J | broken {} | path dev {:.2} lig {:.2} grip {}",
        scene.rate,
        r.stop,
        r.history.len(),
        r.increments,
        r.steps,
        r.peak_reaction,
        r.dissipated_energy,
        r.breakages.len(),
        path.max_deviation,
        path.ligament_fraction(),
        path.grip_damaged
    );
    if let Ok(path) = std::env::var("PROBE_BONDS") {
        let text: String = r
            .breakages
            .iter()
            .map(|b| {
                format!(
                    "{} {} {} {:.9e}\n",
                    b.increment, b.bond.particle, b.bond.bond, b.bond.energy
                )
            })
            .collect();
        std::fs::write(path, text).expect("write bonds");
    }
    if scheme == Scheme::Events {
        for h in r.history.iter().step_by((r.history.len() / 25).max(1)) {
            let e = h.event.expect("event row");
            println!(
                "  event {:5} delta {:.6e} R {:.5e} before {:.5e} broken {:5} now {:3} aval {} crit {:.5e} it {:3} res {:.1e}",
                h.increment, h.displacement, h.reaction, e.reaction_before, h.broken, e.broken_now, e.avalanche as u8, e.critical_displacement, e.iterations, h.residual
            );
        }
    }
}
