//! The event-driven (sequentially linear) loading scheme: exactness of the
//! first event, resuming, bad input.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test
use crate::common;
use common::specimens::*;
use nlbm_core::failure::max_bond_energy;
use nlbm_core::prelude::*;
use nlbm_core::solver::events::EventParams;
use nlbm_core::solver::loading::{run_resumable, Checkpoint, Hooks, LoadingError, LoadingReport};
use nlbm_core::solver::statics::Method;

fn events(max_events: usize) -> LoadingParams {
    LoadingParams {
        scheme: SchemeParams::defaults(Scheme::Events),
        increments: max_events,
        drop_fraction: 0.3,
        ..LoadingParams::default()
    }
}

/// Applied displacement [m] at which the first bond of a bar pulled at
/// `x_max` reaches `w0`, from an independent linear solve: the sparse LU
/// of the same lattice at a prescribed end displacement of one rate, the
/// largest breakable bond energy there, scaled (energies grow with the
/// square of the load).
fn first_break_by_direct_solve<const D: usize>(counts: [usize; D], failure: &Failure) -> f64
where
    Dim<D>: Space<D>,
{
    let rate = 1e-6;
    let (m, mut bc) = bar(counts, rate);
    bc.advance(1.0);
    let mut s = State::new(&m);
    direct::solve(&m, &bc, &mut s).unwrap();
    let (w1, _) = max_bond_energy(&m, &s, failure.compression);
    rate * (failure.critical_energy / w1).sqrt()
}

fn first_event_is_exact<const D: usize>(counts: [usize; D])
where
    Dim<D>: Space<D>,
{
    let failure = Failure::from_fracture_energy::<D>(GC, section_of::<D>(), A).unwrap();
    let want = first_break_by_direct_solve(counts, &failure);
    for method in [Method::BiCgStab, Method::Direct] {
        let (m, mut bc) = bar(counts, 1e-6);
        let mut state = State::new(&m);
        let mut e = EventParams::default();
        e.solver.method = method;
        // the first event is exact to the solve: tight enough for 1e-9
        e.solver.tolerance = 1e-13;
        let p = LoadingParams {
            scheme: SchemeParams::Events(e),
            ..events(1)
        };
        let r = loading::run(&m, &mut bc, &mut state, &failure, &p).unwrap();
        let got = r.history[1].displacement;
        let rel = (got - want).abs() / want;
        println!(
            "{D}D bar {counts:?}, {method:?}: first event at {got:.12e} m, direct solve {want:.12e} m \
             ({rel:.2e}), {} bonds broken in it",
            r.history[1].event.unwrap().broken_now
        );
        // the acceptance tolerance 1e-9: no increment to resolve, only the two solves'
        // round-off (measured below 1e-12)
        assert!(rel < 1e-9, "{D}D {method:?}: {got} vs {want}");
        assert_eq!(r.history[0].displacement, 0.0);
        assert!(r.history[1].event.unwrap().broken_now >= 1);
    }
}

#[test]
fn the_first_event_of_a_bar_in_tension_is_the_direct_solution_2d() {
    first_event_is_exact::<2>([24, 6]);
}

#[test]
fn the_first_event_of_a_bar_in_tension_is_the_direct_solution_3d() {
    first_event_is_exact::<3>([12, 4, 4]);
}

/// Runs the notched plate, saving a checkpoint after event `stop_at` and
/// interrupting there when `interrupt`; returns the report, the final
/// state and the checkpoint.
fn plate_run(
    resume: Option<Checkpoint<2>>,
    stop_at: usize,
    interrupt: bool,
) -> (LoadingReport<2>, State<2>, Option<Checkpoint<2>>) {
    let (m, mut bc, mut state) = sen_plate(36, 30, 12, 1.0);
    let mut saved = None;
    let r = run_resumable(
        &m,
        &mut bc,
        &mut state,
        Some(&sen_failure()),
        &events(10_000),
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
fn an_interrupted_and_resumed_event_run_equals_an_uninterrupted_one() {
    let (whole, s_whole, _) = plate_run(None, 7, false);
    let (cut, _, ckpt) = plate_run(None, 7, true);
    assert_eq!(cut.stop, Stop::Interrupted);
    assert_eq!(cut.increments, 7);
    let ckpt = ckpt.unwrap();
    assert_eq!(ckpt.increment, 7);
    let (resumed, s_resumed, _) = plate_run(Some(ckpt), 1_000_000, false);
    println!(
        "whole: {} events, stop {}, {} broken; resumed: {} events, stop {}",
        whole.increments,
        whole.stop,
        whole.breakages.len(),
        resumed.increments,
        resumed.stop
    );
    assert!(
        whole.increments > 7,
        "the run must go past the interruption"
    );
    assert_eq!(resumed, whole, "reports differ");
    let bits = |u: &[[f64; 2]]| -> Vec<u64> { u.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&s_resumed.u), bits(&s_whole.u));
    assert_eq!(s_resumed.bonds.broken_log(), s_whole.bonds.broken_log());
}

#[test]
fn the_event_scheme_refuses_what_it_cannot_scale() {
    let failure = sen_failure();
    // a traction does not scale with the applied displacement
    let (m, mut bc) = bar([12, 4], 1e-6);
    bc.traction(&m.lattice, Face::max(1), [0.0, 1e6]).unwrap();
    let e = loading::run(&m, &mut bc, &mut State::new(&m), &failure, &events(10)).unwrap_err();
    assert!(matches!(e, LoadingError::NotProportional(_)), "{e}");
    assert!(e.to_string().contains("body force or traction"), "{e}");
    // an offset before the first event
    let (m, mut bc) = bar([12, 4], 1e-6);
    bc.advance(3.0);
    let e = loading::run(&m, &mut bc, &mut State::new(&m), &failure, &events(10)).unwrap_err();
    assert!(e.to_string().contains("prescribed value"), "{e}");
    // no failure criterion: nothing to drive the events
    let (m, mut bc) = bar([12, 4], 1e-6);
    let e = loading::run_with(
        &m,
        &mut bc,
        &mut State::new(&m),
        None,
        &events(10),
        &mut |_| true,
    )
    .unwrap_err();
    assert!(matches!(e, LoadingError::NoFailure), "{e}");
    // a group tolerance out of range names the key and the range
    let (m, mut bc) = bar([12, 4], 1e-6);
    let p = LoadingParams {
        scheme: SchemeParams::Events(EventParams {
            group_tolerance: 0.5,
            ..EventParams::default()
        }),
        ..events(10)
    };
    let e = loading::run(&m, &mut bc, &mut State::new(&m), &failure, &p).unwrap_err();
    assert!(e.to_string().contains("loading.group_tolerance"), "{e}");
    assert!(e.to_string().contains("[0, 0.1]"), "{e}");
}
