//! The failure-criterion seam: a second criterion, a critical bond
//! stretch defined only here, runs through the event scheme, the
//! quasi-static relaxation and the paper's step-per-increment scheme, and
//! each breaks where that criterion says.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test
use crate::common;
use common::specimens::*;
use nlbm_core::failure::{BondLoad, Critical, FailureCriterion};
use nlbm_core::prelude::*;
use nlbm_core::solver::events::EventParams;

/// A bond breaks when its strain `dl / l0` exceeds `s0`, in tension only.
#[derive(Debug)]
struct CriticalStretch {
    s0: f64,
}

impl FailureCriterion for CriticalStretch {
    fn breaks(&self, load: &BondLoad) -> bool {
        load.stretch / load.length > self.s0
    }

    fn critical(&self, unit: &BondLoad) -> Option<Critical> {
        let strain = unit.stretch / unit.length;
        (strain > 0.0).then(|| Critical {
            factor: self.s0 / strain,
            energy: unit.energy * (self.s0 / strain).powi(2),
        })
    }
}

/// Critical bond strain of the tests [-]: well inside the linear range.
const S0: f64 = 1e-3;

/// Bar of the tests: 24 x 6 cells, pulled along x.
const COUNTS: [usize; 2] = [24, 6];

/// Applied displacement [m] at which the first bond reaches `S0`, from an
/// independent linear solve (sparse LU at one rate, the largest bond
/// strain over every intact bond read through the model's public API,
/// scaled: strains grow linearly with the load).
fn first_break_by_direct_solve(rate: f64) -> f64 {
    let (m, mut bc) = bar(COUNTS, rate);
    bc.advance(1.0);
    let mut s = State::new(&m);
    direct::solve(&m, &bc, &mut s).unwrap();
    let lat = &m.lattice;
    let mut largest = 0.0f64;
    for i in 0..m.len() {
        for k in s.bonds.intact_bonds(i) {
            largest = largest.max(m.bond_stretch(&s.u, i, k) / lat.lengths()[k]);
        }
    }
    rate * S0 / largest
}

#[test]
fn a_critical_stretch_criterion_sets_the_first_event() {
    let want = first_break_by_direct_solve(1e-6);
    // a bar in uniaxial tension is strained uniformly to first order: the
    // axial bonds reach S0 near delta = S0 L (printed, not gated: the
    // free surfaces of the non-local strain perturb it)
    println!(
        "first break by direct solve at {want:.9e} m; S0 L = {:.9e} m",
        S0 * COUNTS[0] as f64 * A
    );
    let (m, mut bc) = bar(COUNTS, 1e-6);
    let mut state = State::new(&m);
    let mut e = EventParams::default();
    e.solver.tolerance = 1e-13;
    let p = LoadingParams {
        scheme: SchemeParams::Events(e),
        increments: 3,
        drop_fraction: 0.0,
        ..LoadingParams::default()
    };
    let r = loading::run(&m, &mut bc, &mut state, &CriticalStretch { s0: S0 }, &p).unwrap();
    let got = r.history[1].displacement;
    let rel = (got - want).abs() / want;
    println!("first event at {got:.12e} m ({rel:.2e})");
    // as for the bond-energy criterion's first event: only the two solves'
    // round-off separates them (measured below 1e-12)
    assert!(rel < 1e-9, "{got} vs {want}");
    // every bond an event broke was at or beyond S0 where it broke (the
    // stable event's bonds exactly at it, to round-off)
    for b in &r.breakages {
        let strain = b.bond.stretch / m.lattice.lengths()[b.bond.bond];
        assert!(strain >= S0 * (1.0 - 1e-9), "{b:?}: strain {strain}");
    }
}

#[test]
fn a_critical_stretch_criterion_breaks_the_quasi_static_run_at_its_increment() {
    let delta = first_break_by_direct_solve(1e-6);
    // the first break halfway between increments 20 and 21: the relaxation
    // tolerance (1e-6 relative) cannot move it across either
    let rate = delta / 20.5;
    let (m, mut bc) = bar(COUNTS, rate);
    let mut state = State::new(&m);
    let p = LoadingParams {
        scheme: SchemeParams::defaults(Scheme::QuasiStatic),
        increments: 30,
        ..LoadingParams::default()
    };
    let r = loading::run(&m, &mut bc, &mut state, &CriticalStretch { s0: S0 }, &p).unwrap();
    let first = r.breakages.first().expect("bonds break by increment 30");
    assert_eq!(first.increment, 21, "{:?}", r.stop);
    for b in &r.breakages {
        let strain = b.bond.stretch / m.lattice.lengths()[b.bond.bond];
        assert!(strain > S0, "{b:?}: strain {strain}");
    }
}

#[test]
fn a_critical_stretch_criterion_runs_through_the_papers_scheme() {
    let delta = first_break_by_direct_solve(1e-6);
    let rate = delta / 200.0;
    let (m, mut bc) = bar(COUNTS, rate);
    let mut state = State::new(&m);
    let p = LoadingParams {
        scheme: SchemeParams::defaults(Scheme::StepPerIncrement),
        increments: 20_000,
        ..LoadingParams::default()
    };
    let r = loading::run(&m, &mut bc, &mut state, &CriticalStretch { s0: S0 }, &p).unwrap();
    println!(
        "{:?} after {} increments, {} bonds broken",
        r.stop,
        r.increments,
        r.breakages.len()
    );
    assert!(
        matches!(r.stop, Stop::Separated | Stop::Fractured { .. }),
        "the bar breaks: {:?}",
        r.stop
    );
    // the criterion is the one applied: every broken bond was beyond S0
    // at the check that broke it
    for b in &r.breakages {
        let strain = b.bond.stretch / m.lattice.lengths()[b.bond.bond];
        assert!(strain > S0, "{b:?}: strain {strain}");
    }
}
