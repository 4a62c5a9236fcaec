//! The quasi-static scheme over a static solve (`Equilibrium::Static`):
//! the same breakage rule as over a relaxation, with each equilibrium one
//! linear solve. Checked on the notched plate against the event scheme's
//! exact first break and against the relaxation, and across an
//! interruption.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test
use crate::common;
use common::specimens::*;
use nlbm_core::prelude::*;
use nlbm_core::solver::events::EventParams;
use nlbm_core::solver::loading::{run_resumable, Checkpoint, Hooks, LoadingReport};
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{Method, StaticParams};

/// The plate of the tests: 36 x 30 cells, a 12-cell notch, both grips
/// pulled apart.
fn plate(rate: f64) -> (Model<2>, Boundary<2>, State<2>) {
    sen_plate(36, 30, 12, rate)
}

/// The plate's first-break displacement [m] (of one grip) from the event
/// scheme: exact to its solve (1e-13 here), no increment to resolve it.
fn first_break() -> f64 {
    let (m, mut bc, mut state) = plate(1.0);
    let mut e = EventParams::default();
    e.solver.tolerance = 1e-13;
    let p = LoadingParams {
        scheme: SchemeParams::Events(e),
        increments: 1,
        ..LoadingParams::default()
    };
    let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
    r.history[1].displacement
}

/// Quasi-static loading over a static solve: BiCGSTAB + multigrid on the
/// paper's form (the system the relaxation relaxes) at `tolerance`, or a
/// direct solve.
fn static_loading(method: Method, tolerance: f64, increments: usize) -> LoadingParams {
    LoadingParams {
        scheme: SchemeParams::QuasiStatic(Equilibrium::Static(StaticParams {
            form: Form::Paper,
            method,
            tolerance,
            ..StaticParams::default()
        })),
        increments,
        drop_fraction: 0.3,
        ..LoadingParams::default()
    }
}

#[test]
fn the_static_equilibrium_breaks_first_where_the_event_scheme_does() {
    let delta = first_break();
    // the first break halfway between increments 20 and 21: neither the
    // solve's tolerance nor round-off can move it across either
    let rate = delta / 20.5;
    for method in [Method::BiCgStab, Method::Direct] {
        let (m, mut bc, mut state) = plate(rate);
        let p = static_loading(method, 1e-10, 25);
        let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), &p).unwrap();
        let first = r.breakages.first().expect("bonds break by increment 25");
        println!(
            "{method:?}: first break at increment {} ({} bonds in it), {} in all, stop {}",
            first.increment,
            r.breakages
                .iter()
                .filter(|b| b.increment == first.increment)
                .count(),
            r.breakages.len(),
            r.stop
        );
        assert_eq!(first.increment, 21, "{method:?}");
        // every recorded equilibrium is a solve to its tolerance: finite
        // residuals, never a relaxation's transient
        for h in &r.history {
            assert!(
                h.residual.is_finite() && h.residual < 1e-6,
                "{method:?} row {}: {}",
                h.increment,
                h.residual
            );
        }
    }
}

#[test]
fn the_static_and_the_relaxed_equilibrium_load_the_plate_alike() {
    let rate = first_break() / 10.5;
    let increments = 40;
    let run = |p: &LoadingParams| {
        let (m, mut bc, mut state) = plate(rate);
        let t = std::time::Instant::now();
        let r = loading::run(&m, &mut bc, &mut state, &sen_failure(), p).unwrap();
        println!("{:?}: {:.2} s wall", p.scheme, t.elapsed().as_secs_f64());
        r
    };
    let solved = run(&static_loading(Method::BiCgStab, 1e-10, increments));
    let relaxed = run(&LoadingParams {
        scheme: SchemeParams::QuasiStatic(Equilibrium::Relaxation(AdrParams {
            tolerance: 1e-8,
            max_steps: 200_000,
            ..AdrParams::default()
        })),
        increments,
        drop_fraction: 0.3,
        ..LoadingParams::default()
    });
    let first = |r: &LoadingReport<2>| r.breakages.first().map(|b| b.increment);
    println!(
        "static: peak {:.9e} N, first break {:?}, {} broken, {} steps, stop {}; \
         relaxed: peak {:.9e} N, first break {:?}, {} broken, {} steps, stop {}",
        solved.peak_reaction,
        first(&solved),
        solved.breakages.len(),
        solved.steps,
        solved.stop,
        relaxed.peak_reaction,
        first(&relaxed),
        relaxed.breakages.len(),
        relaxed.steps,
        relaxed.stop
    );
    assert_eq!(first(&solved), Some(11));
    // the same rule on the same equilibria: the same bonds break in the
    // same increments (the tolerances leave 1e-8 of the force scale, far
    // from any bond's margin to its critical energy here)
    let breaks = |r: &LoadingReport<2>| -> Vec<(usize, usize, usize)> {
        r.breakages
            .iter()
            .map(|b| (b.increment, b.bond.particle, b.bond.bond))
            .collect()
    };
    assert_eq!(breaks(&solved), breaks(&relaxed));
    assert_eq!(solved.stop.to_string().split(':').next(), Some("fractured"));
    let peak = (solved.peak_reaction - relaxed.peak_reaction).abs() / relaxed.peak_reaction;
    assert!(
        peak < 1e-6,
        "peaks {} vs {}",
        solved.peak_reaction,
        relaxed.peak_reaction
    );
    // before the first break both are the same linear elastic equilibrium:
    // the reactions agree to the relaxation's tolerance (1e-8 of the force
    // scale; 1e-6 leaves room for its conversion to a reaction)
    for (a, b) in solved.history.iter().zip(&relaxed.history).take(10) {
        let rel = (a.reaction - b.reaction).abs() / b.reaction.abs();
        assert!(
            rel < 1e-6,
            "increment {}: {} vs {}",
            a.increment,
            a.reaction,
            b.reaction
        );
    }
}

/// Runs the plate over a static solve, saving a checkpoint after increment
/// `stop_at` and interrupting there when `interrupt`.
fn plate_run(
    resume: Option<Checkpoint<2>>,
    stop_at: usize,
    interrupt: bool,
) -> (LoadingReport<2>, State<2>, Option<Checkpoint<2>>) {
    // the first break at increment 21 (above), the interruption after it
    let (m, mut bc, mut state) = plate(first_break() / 20.5);
    let mut saved = None;
    let r = run_resumable(
        &m,
        &mut bc,
        &mut state,
        Some(&sen_failure()),
        &static_loading(Method::BiCgStab, 1e-10, 60),
        resume,
        &mut Hooks {
            observe: &mut |i| !(interrupt && i.increment == stop_at),
            stop_now: &mut || false,
            checkpoint_every: stop_at,
            checkpoint_due: &mut || false,
            save: &mut |c| {
                if saved.is_none() {
                    saved = Some(c.clone());
                }
            },
        },
    )
    .unwrap();
    (r, state, saved)
}

#[test]
fn an_interrupted_and_resumed_static_run_equals_an_uninterrupted_one() {
    // the first break at increment 21, the crack runs to the stop a few
    // increments later: interrupted in between
    let (whole, s_whole, _) = plate_run(None, 22, false);
    let (cut, _, ckpt) = plate_run(None, 22, true);
    assert_eq!(cut.stop, Stop::Interrupted);
    let ckpt = ckpt.unwrap();
    assert_eq!(ckpt.increment, 22);
    let (resumed, s_resumed, _) = plate_run(Some(ckpt), 1_000_000, false);
    println!(
        "whole: {} increments, stop {}, {} broken (first at {:?})",
        whole.increments,
        whole.stop,
        whole.breakages.len(),
        whole.breakages.first().map(|b| b.increment)
    );
    assert!(
        whole.increments > 22,
        "the run must go past the interruption"
    );
    assert!(
        whole.breakages.first().is_some_and(|b| b.increment <= 22)
            && whole.breakages.last().is_some_and(|b| b.increment > 22),
        "the interruption must fall while the crack grows"
    );
    assert_eq!(resumed, whole, "reports differ");
    let bits = |u: &[[f64; 2]]| -> Vec<u64> { u.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&s_resumed.u), bits(&s_whole.u));
    assert_eq!(s_resumed.bonds.broken_log(), s_whole.bonds.broken_log());
}
