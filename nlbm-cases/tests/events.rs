//! The event-driven scheme on the quick SEN plate (24 x 72) and the quick
//! Jenq-Shah beam: against the relaxation-based quasi-static scheme, its
//! independence of the solve tolerance, the solver's iterations per event,
//! and the paper's scheme approaching it as the loading rate falls.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nlbm_cases::jenq_shah::{self as js, BeamScene};
use nlbm_cases::sen::{self, CrackPath, SenScene};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;
use nlbm_core::solver::preload::elastic_start;
use std::time::Instant;

fn events() -> LoadingParams {
    LoadingParams {
        scheme: SchemeParams::defaults(Scheme::Events),
        increments: 10_000,
        drop_fraction: sen::DROP_FRACTION,
        ..LoadingParams::default()
    }
}

fn path_of(p: &Specimen<2>, notch: f64) -> CrackPath {
    let damage: Vec<f64> = (0..p.model.len())
        .map(|i| p.state.damage(&p.model, i))
        .collect();
    CrackPath::measure(&p.model.lattice, &damage, notch)
}

fn run_events(scene: SenScene, params: &LoadingParams) -> (LoadingReport<2>, CrackPath, f64) {
    let mut p = scene.build().unwrap();
    let t = Instant::now();
    let r = loading::run(
        &p.model,
        &mut p.bc,
        &mut p.state,
        p.failure.as_ref().unwrap(),
        params,
    )
    .unwrap();
    (
        r,
        path_of(&p, scene.notch_length()),
        t.elapsed().as_secs_f64(),
    )
}

/// The quick Jenq-Shah beam run to fracture by the event scheme, with the
/// beam's stop fraction and `tune` applied to the parameters.
fn quick_beam_events(tune: impl FnOnce(&mut LoadingParams)) -> LoadingReport<3> {
    let mut b = BeamScene::at(Fidelity::Quick).build().unwrap();
    let mut p = events();
    p.drop_fraction = js::DROP_FRACTION;
    tune(&mut p);
    loading::run(
        &b.model,
        &mut b.bc,
        &mut b.state,
        b.failure.as_ref().unwrap(),
        &p,
    )
    .unwrap()
}

/// Reaction [N] of an event history at applied displacement `delta` [m]:
/// on the branch of the last event at or below it (each branch is linear
/// through the origin).
fn event_reaction(r: &LoadingReport<2>, delta: f64) -> f64 {
    match r
        .history
        .iter()
        .rev()
        .find(|h| h.displacement > 0.0 && h.displacement <= delta)
    {
        Some(h) => h.reaction / h.displacement * delta,
        None => {
            let e = r.history[0].event.unwrap();
            e.critical_reaction / e.critical_displacement * delta
        }
    }
}

/// The acceptance comparison. The quasi-static reference starts from the
/// elastic state at 0.95 of the first-break load and steps at the paper's
/// rate, 2e-6 m per grip per increment (0.66 % of the peak displacement):
/// its peak lies 0.34 % below the event solver's saw-tooth top, within the
/// 1 % gate. Measured (the test prints them): reaction at equal
/// displacement up to the peak within 2e-6, the same crack along the notch
/// line, dissipated energy 0.7 % apart; at a quarter of that rate with
/// the relaxation tolerance 1e-8 the reference comes to 0.17 % (too slow
/// for this test). At a quarter of the rate with the default relaxation
/// tolerance 1e-6 the reference's own unstable phase breaks the plate's
/// mirror symmetry (38 bonds against 36, 8 % more energy): its avalanche
/// depends on its increment and tolerance, the event solver's on neither.
#[test]
fn the_event_scheme_matches_the_quasi_static_relaxation_on_the_quick_sen_plate() {
    let scene = SenScene::at(Fidelity::Quick);
    let (re, pe, te) = run_events(scene, &events());

    let t = Instant::now();
    let mut qs = scene.build().unwrap();
    let pre = elastic_start(
        &qs.model,
        &mut qs.bc,
        &mut qs.state,
        qs.failure.as_ref().unwrap(),
        0.95,
        1.0,
    )
    .unwrap();
    let qparams = LoadingParams {
        scheme: SchemeParams::defaults(Scheme::QuasiStatic),
        increments: 100_000,
        drop_fraction: sen::DROP_FRACTION,
        ..LoadingParams::default()
    };
    let rq = loading::run(
        &qs.model,
        &mut qs.bc,
        &mut qs.state,
        qs.failure.as_ref().unwrap(),
        &qparams,
    )
    .unwrap();
    let tq = t.elapsed().as_secs_f64();
    let pq = path_of(&qs, scene.notch_length());
    println!(
        "events: {} events, {} iterations, {te:.2} s, {}, peak {:.5e} N, dissipated {:.5e} J, \
         {} broken, path deviation {:.2}",
        re.increments,
        re.steps,
        re.stop,
        re.peak_reaction,
        re.dissipated_energy,
        re.breakages.len(),
        pe.max_deviation
    );
    println!(
        "quasi-static: {} increments of {:e} m from {:.4e} m, {} steps, {tq:.2} s ({:.0}x the \
         event solver), {}, peak {:.5e} N, dissipated {:.5e} J, {} broken, path deviation {:.2}",
        rq.increments,
        sen::RATE,
        pre.displacement,
        rq.steps,
        tq / te,
        rq.stop,
        rq.peak_reaction,
        rq.dissipated_energy,
        rq.breakages.len(),
        pq.max_deviation
    );
    // reaction at equal applied displacement, every recorded increment up
    // to the reference's peak: 1 %, the acceptance gate
    let peak_row = rq
        .history
        .iter()
        .position(|h| h.reaction == rq.peak_reaction)
        .unwrap();
    let mut worst = 0.0f64;
    for h in &rq.history[..=peak_row] {
        let delta = pre.displacement + h.increment as f64 * sen::RATE;
        let ev = event_reaction(&re, delta);
        worst = worst.max((h.reaction - ev).abs() / ev);
    }
    println!("worst reaction difference up to the peak: {worst:.2e}");
    assert!(worst < 0.01, "reaction differs by {worst:e}");
    let peak_gap = (re.peak_reaction - rq.peak_reaction).abs() / re.peak_reaction;
    assert!(peak_gap < 0.01, "peaks differ by {peak_gap:e}");
    // the crack path column by column: half a spacing, the acceptance gate
    let a = scene.spacing();
    assert_eq!(
        pe.points.len(),
        pq.points.len(),
        "paths cover different columns"
    );
    for (e, q) in pe.points.iter().zip(&pq.points) {
        assert_eq!(e[0], q[0]);
        assert!(
            (e[1] - q[1]).abs() <= 0.5 * a,
            "path at x = {} m: {} vs {} m",
            e[0],
            e[1],
            q[1]
        );
    }
    // dissipated energy: 2 %, the acceptance gate
    let de = (re.dissipated_energy - rq.dissipated_energy).abs() / rq.dissipated_energy;
    println!("dissipated energy difference {de:.2e}");
    assert!(de < 0.02, "dissipated energy differs by {de:e}");
}

/// The order of the events does not depend on the solve tolerance: the
/// default 1e-8 and 1e-12 break the same bonds in the same events (so do
/// 1e-9, 1e-10 and 1e-11, measured). Without the tie grouping
/// ([`nlbm_core::solver::events::TIE_TOLERANCE`]) they would not: the
/// plate's mirror-image bonds differ by the solve's error, and which of
/// them breaks first would follow the tolerance.
#[test]
fn the_event_order_does_not_depend_on_the_solve_tolerance() {
    let scene = SenScene::at(Fidelity::Quick);
    let seq = |tol: f64| {
        let mut p = events();
        if let SchemeParams::Events(e) = &mut p.scheme {
            e.solver.tolerance = tol;
        }
        let (r, _, _) = run_events(scene, &p);
        r.breakages
            .iter()
            .map(|b| (b.increment, b.bond.particle, b.bond.bond))
            .collect::<Vec<_>>()
    };
    let (a, b) = (seq(1e-8), seq(1e-12));
    assert!(a.len() > 20, "only {} bonds broke", a.len());
    assert_eq!(a, b);
}

/// Mean Krylov iterations per event, at two sizes of the SEN plate: the
/// multigrid hierarchy follows the crack, so the count does not grow with
/// the lattice or with the crack. Measured 7.7 (24 x 72) and 6.3
/// (50 x 150); 6.1 at 100 x 300 (not run here). Gates: the larger plate
/// at most 1.25 times the smaller (a count that grows with the side would
/// double), and the events of the last third of each run (the longest
/// crack) at most 1.5 times those of the first third.
#[test]
fn iterations_per_event_do_not_grow_with_size_or_crack_length() {
    let mut means = Vec::new();
    for fidelity in [Fidelity::Quick, Fidelity::Standard] {
        let scene = SenScene::at(fidelity);
        let (r, _, secs) = run_events(scene, &events());
        let its: Vec<f64> = r
            .history
            .iter()
            .skip(1)
            .map(|h| h.event.unwrap().iterations as f64)
            .collect();
        let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
        let third = its.len() / 3;
        let (first, last) = (mean(&its[..third]), mean(&its[its.len() - third..]));
        println!(
            "{}x{}: {} events, first solve {} iterations, then {:.2} per event (first third \
             {first:.2}, last third {last:.2}), {secs:.2} s",
            scene.cells_x,
            scene.cells_y(),
            its.len(),
            r.history[0].event.unwrap().iterations,
            mean(&its)
        );
        assert!(last <= 1.5 * first, "{last} vs {first}");
        means.push(mean(&its));
    }
    assert!(means[1] <= 1.25 * means[0], "{means:?}");
}

/// The paper's scheme (one relaxation step per increment) approaches the
/// event solver's answer as its rate falls: the peak reaction of the quick
/// SEN plate at the paper's rate and at 1/4 and 1/16 of it. Measured: 3.06,
/// 1.59 and 1.11 times the event solver's peak. The crack path differs by
/// at most one spacing at every rate (0.5, 1.0, 1.0 spacings from the notch
/// line against 0.0): at 24 x 72 the path cannot show a trend finer than
/// the lattice. Gate: the peak's distance shrinks at every step down in
/// rate, and the path stays within the SEN gate of two spacings.
#[test]
fn the_paper_scheme_approaches_the_event_solution_as_the_rate_falls_sen() {
    let scene = SenScene::at(Fidelity::Quick);
    let (re, _, _) = run_events(scene, &events());
    let mut gaps = Vec::new();
    for div in [1.0, 4.0, 16.0] {
        let s = SenScene {
            rate: sen::RATE / div,
            ..scene
        };
        let mut p = s.build().unwrap();
        let params = LoadingParams {
            scheme: SchemeParams::defaults(Scheme::StepPerIncrement),
            increments: 1_000_000,
            drop_fraction: sen::DROP_FRACTION,
            ..LoadingParams::default()
        };
        let r = loading::run(
            &p.model,
            &mut p.bc,
            &mut p.state,
            p.failure.as_ref().unwrap(),
            &params,
        )
        .unwrap();
        let path = path_of(&p, s.notch_length());
        let ratio = r.peak_reaction / re.peak_reaction;
        println!(
            "rate 1/{div}: peak {:.4e} N = {ratio:.3} x the event solver's, path deviation {:.2} \
             spacings, {} broken",
            r.peak_reaction,
            path.max_deviation,
            r.breakages.len()
        );
        assert!(path.max_deviation <= 2.0);
        gaps.push((ratio - 1.0).abs());
    }
    assert!(gaps.windows(2).all(|w| w[1] < w[0]), "{gaps:?}");
}

/// The same on the quick Jenq-Shah beam (53 x 5 x 12), up to the peak load
/// (the run stops when the load has fallen 10 % below it), at the paper's
/// rate and a quarter of it. Measured: 1.189 and 1.054 times the event
/// solver's peak of 648 N; at 1/16 of the rate 1.030 (62,202 increments,
/// 260 s on the shared machine: too slow for this suite, as is the crack
/// path after the peak, which needs some 100,000 increments at the paper's
/// rate and 16 times as many at 1/16; the harness's rate study reports
/// both).
#[test]
fn the_paper_scheme_approaches_the_event_solution_as_the_rate_falls_beam() {
    let scene = BeamScene::at(Fidelity::Quick);
    let re = quick_beam_events(|_| {});
    let mut gaps = Vec::new();
    for div in [1.0, 4.0] {
        let s = BeamScene {
            rate: js::RATE / div,
            ..scene
        };
        let mut b = s.build().unwrap();
        let params = LoadingParams {
            scheme: SchemeParams::defaults(Scheme::StepPerIncrement),
            increments: 10_000_000,
            // stop soon after the peak: the reaction 10 % below it
            drop_fraction: 0.9,
            ..LoadingParams::default()
        };
        let t = Instant::now();
        let r = loading::run(
            &b.model,
            &mut b.bc,
            &mut b.state,
            b.failure.as_ref().unwrap(),
            &params,
        )
        .unwrap();
        let ratio = r.peak_reaction / re.peak_reaction;
        println!(
            "beam rate 1/{div}: peak {:.4e} N = {ratio:.3} x the event solver's {:.4e} N, {} \
             increments, {:.1} s",
            r.peak_reaction,
            re.peak_reaction,
            r.increments,
            t.elapsed().as_secs_f64()
        );
        gaps.push((ratio - 1.0).abs());
    }
    assert!(gaps.windows(2).all(|w| w[1] < w[0]), "{gaps:?}");
}

/// Galerkin coarse operators precondition the same event solves as the
/// re-discretised ones: on the quick Jenq-Shah beam run to fracture the same
/// bonds break and the peak reaction agrees to 1e-6 (the solves' relative
/// tolerance is 1e-8; a coarse operator that changed the solution, not just
/// the iterations, would move the peak by far more). This runs the path
/// where the interpolation follows the crack and the coarse operators are
/// probed again when they go stale. Measured: 110 bonds in 30 events each,
/// peaks 648.3184 N both, 8.6 and 8.9 iterations per event.
#[test]
fn galerkin_coarse_operators_break_the_same_bonds_on_the_quick_beam() {
    use nlbm_core::solver::multigrid::CoarseOperator;
    let run = |op: CoarseOperator| {
        let r = quick_beam_events(|p| {
            if let SchemeParams::Events(e) = &mut p.scheme {
                e.solver.coarse_operator = op;
            }
        });
        let mut broken: Vec<(usize, usize)> = r
            .breakages
            .iter()
            .map(|b| (b.bond.particle, b.bond.bond))
            .collect();
        broken.sort_unstable();
        (broken, r.peak_reaction)
    };
    let (a, pa) = run(CoarseOperator::Rediscretised);
    let (b, pb) = run(CoarseOperator::Galerkin);
    assert!(a.len() > 50, "only {} bonds broke", a.len());
    assert_eq!(a, b);
    assert!((pa - pb).abs() <= 1e-6 * pa, "peaks {pa} N and {pb} N");
}
