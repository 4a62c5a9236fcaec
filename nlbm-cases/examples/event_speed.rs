//! Speed of the event-driven scheme on the paper's fracture cases, for
//! `reports/bench/` (run by `bash bench/events.sh`; never a timed test).
//!
//! `cargo run --release -p nlbm-cases --example event_speed -- CASE SIZE`
//! with CASE `sen` (SIZE: cells across, the paper's 100), `aa` (SIZE: cells
//! along an edge, the paper's 150; beta 30 deg, the plate turned so that
//! the load runs along the lattice's y axis), `beam` (SIZE: cells over the
//! depth, the paper's 48) or `sen-qs` (the relaxation-based quasi-static
//! scheme of today on the SEN plate of SIZE cells and the event scheme on
//! the same plate, for their ratio). Prints one JSON object: the case,
//! particles, events, broken bonds, Krylov iterations (first solve, mean
//! per event, first and last third), wall and CPU time, time per event and
//! the split of the wall time.
#![allow(missing_docs, clippy::unwrap_used)]

use nlbm_cases::aa_plate::{AaScene, Orientation};
use nlbm_cases::jenq_shah::{self as js, BeamScene};
use nlbm_cases::sen::{self, SenScene};
use nlbm_cases::Fidelity;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;
use std::time::Instant;

/// Process CPU time [s] ([`nlbm_core::cputime`]); NaN where `/proc` has
/// no schedstat.
fn cpu_seconds() -> f64 {
    nlbm_core::cputime::process_cpu_seconds().unwrap_or(f64::NAN)
}

/// The event scheme's defaults; for probes, the environment variables
/// `PROBE_DEGREE` (Chebyshev degree), `PROBE_COARSEST` (particles of the
/// coarsest multigrid level), `PROBE_GALERKIN=1` (Galerkin coarse
/// operators) and `PROBE_FORM=variational` (the variational form, solved by
/// CG) override the solver's, and `PROBE_EVENTS` caps the events.
fn events(drop: f64) -> LoadingParams {
    let mut p = LoadingParams {
        scheme: SchemeParams::defaults(Scheme::Events),
        increments: std::env::var("PROBE_EVENTS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1_000_000),
        drop_fraction: drop,
        ..LoadingParams::default()
    };
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
    if let SchemeParams::Events(e) = &mut p.scheme {
        if let Some(d) = env("PROBE_DEGREE") {
            e.solver.smoother.degree = d;
        }
        if let Some(c) = env("PROBE_COARSEST") {
            e.solver.coarsest = c;
        }
        if std::env::var("PROBE_GALERKIN").is_ok_and(|v| v == "1") {
            e.solver.coarse_operator = nlbm_core::solver::multigrid::CoarseOperator::Galerkin;
        }
        if std::env::var("PROBE_FORM").is_ok_and(|v| v == "variational") {
            e.solver.form = nlbm_core::solver::operator::Form::Variational;
            e.solver.method = nlbm_core::solver::statics::Method::Cg;
        }
    }
    p
}

fn summary<const D: usize>(
    case: &str,
    particles: usize,
    r: &LoadingReport<D>,
    wall: f64,
    cpu: f64,
) -> String {
    let its: Vec<f64> = r
        .history
        .iter()
        .skip(1)
        .filter_map(|h| h.event.map(|e| e.iterations as f64))
        .collect();
    let mean = |s: &[f64]| {
        if s.is_empty() {
            f64::NAN
        } else {
            s.iter().sum::<f64>() / s.len() as f64
        }
    };
    let third = its.len() / 3;
    let t = r.timing;
    format!(
        "{{\"case\": \"{case}\", \"particles\": {particles}, \"stop\": \"{}\", \"events\": {}, \
         \"broken\": {}, \"iterations\": {}, \"first_solve_iterations\": {}, \
         \"iterations_per_event\": {:.2}, \"iterations_first_third\": {:.2}, \
         \"iterations_last_third\": {:.2}, \"peak_reaction_n\": {:.6e}, \"wall_s\": {wall:.3}, \
         \"cpu_s\": {cpu:.3}, \"wall_per_event_ms\": {:.2}, \"setup_s\": {:.3}, \
         \"solve_s\": {:.3}, \"scan_s\": {:.3}, \"update_s\": {:.3}, \"threads\": {}}}",
        r.stop,
        r.increments,
        r.breakages.len(),
        r.steps,
        r.history[0].event.map_or(0, |e| e.iterations),
        mean(&its),
        mean(&its[..third]),
        mean(&its[its.len() - third..]),
        r.peak_reaction,
        1e3 * wall / r.increments.max(1) as f64,
        t.setup,
        t.solve,
        t.scan,
        t.update,
        rayon::current_num_threads(),
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map_or("sen", String::as_str);
    let size: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let (t0, c0) = (Instant::now(), cpu_seconds());
    match case {
        "sen" => {
            let mut p = SenScene {
                cells_x: size,
                ..SenScene::at(Fidelity::Quick)
            }
            .build()
            .unwrap();
            let r = loading::run(
                &p.model,
                &mut p.bc,
                &mut p.state,
                p.failure.as_ref().unwrap(),
                &events(sen::DROP_FRACTION),
            )
            .unwrap();
            let name = format!("sen-plate {}x{}", size, 3 * size);
            println!(
                "{}",
                summary(
                    &name,
                    p.model.len(),
                    &r,
                    t0.elapsed().as_secs_f64(),
                    cpu_seconds() - c0
                )
            );
        }
        "aa" => {
            let mut p = AaScene {
                cells: size,
                orientation: Orientation::LoadOnAxis,
                ..AaScene::at(Fidelity::Quick, 30.0)
            }
            .build()
            .unwrap();
            let r = loading::run(
                &p.model,
                &mut p.bc,
                &mut p.state,
                p.failure.as_ref().unwrap(),
                &events(nlbm_cases::aa_plate::DROP_FRACTION),
            )
            .unwrap();
            let name = format!("aa-plate {size} cells, beta 30 deg, load on the lattice y axis");
            println!(
                "{}",
                summary(
                    &name,
                    p.model.len(),
                    &r,
                    t0.elapsed().as_secs_f64(),
                    cpu_seconds() - c0
                )
            );
        }
        "beam" => {
            let s = BeamScene {
                cells_z: size,
                ..BeamScene::at(Fidelity::Quick)
            };
            let mut b = s.build().unwrap();
            let r = loading::run(
                &b.model,
                &mut b.bc,
                &mut b.state,
                b.failure.as_ref().unwrap(),
                &events(js::DROP_FRACTION),
            )
            .unwrap();
            let c = s.cells();
            let name = format!("jenq-shah-beam {}x{}x{}", c[0], c[1], c[2]);
            println!(
                "{}",
                summary(
                    &name,
                    b.model.len(),
                    &r,
                    t0.elapsed().as_secs_f64(),
                    cpu_seconds() - c0
                )
            );
        }
        "sen-qs" => {
            let scene = SenScene {
                cells_x: size,
                ..SenScene::at(Fidelity::Quick)
            };
            let mut p = scene.build().unwrap();
            let qs = LoadingParams {
                scheme: SchemeParams::defaults(Scheme::QuasiStatic),
                increments: 1_000_000,
                drop_fraction: sen::DROP_FRACTION,
                ..LoadingParams::default()
            };
            let r = loading::run(
                &p.model,
                &mut p.bc,
                &mut p.state,
                p.failure.as_ref().unwrap(),
                &qs,
            )
            .unwrap();
            let (wq, cq) = (t0.elapsed().as_secs_f64(), cpu_seconds() - c0);
            let (t1, c1) = (Instant::now(), cpu_seconds());
            let mut e = scene.build().unwrap();
            let re = loading::run(
                &e.model,
                &mut e.bc,
                &mut e.state,
                e.failure.as_ref().unwrap(),
                &events(sen::DROP_FRACTION),
            )
            .unwrap();
            let (we, ce) = (t1.elapsed().as_secs_f64(), cpu_seconds() - c1);
            println!(
                "{{\"case\": \"sen-plate {}x{} quasi-static against events\", \"quasi_static_increments\": {}, \
                 \"quasi_static_steps\": {}, \"quasi_static_wall_s\": {wq:.3}, \"quasi_static_cpu_s\": {cq:.3}, \
                 \"events\": {}, \"events_wall_s\": {we:.3}, \"events_cpu_s\": {ce:.3}, \"ratio_wall\": {:.1}, \
                 \"ratio_cpu\": {:.1}, \"quasi_static_peak_n\": {:.6e}, \"events_peak_n\": {:.6e}}}",
                size,
                3 * size,
                r.increments,
                r.steps,
                re.increments,
                wq / we,
                cq / ce,
                r.peak_reaction,
                re.peak_reaction
            );
        }
        other => {
            eprintln!("unknown case {other}: sen, aa, beam or sen-qs");
            std::process::exit(2);
        }
    }
}
