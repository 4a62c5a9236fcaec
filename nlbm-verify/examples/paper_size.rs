//! The paper-size clamped Poisson block (100x50x50, nu = 0.15): ADR against
//! BiCGSTAB + multigrid (paper form) with displacement errors against a
//! 1e-11 solve, then CG + MG (variational) and BiCGSTAB + MG at 1e-8.
//! `cargo run --release -p nlbm-verify --example paper_size`

#![allow(missing_docs, clippy::unwrap_used)]
use nlbm_cases::block::{BlockScene, Support};
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method, StaticParams};
fn main() {
    let nlbm_cases::Specimen { model: m, bc, .. } = BlockScene {
        cells_x: 100,
        nu: 0.15,
        support: Support::Clamped,
        hole: None,
        bonds: BondModel::Nlbm,
    }
    .build()
    .unwrap();
    let mut reference = State::new(&m);
    statics::solve(
        &m,
        &bc,
        &mut reference,
        &StaticParams {
            form: Form::Paper,
            method: Method::BiCgStab,
            tolerance: 1e-11,
            ..StaticParams::default()
        },
    )
    .unwrap();
    let l = std::fs::read_to_string("/proc/loadavg").unwrap();
    let mut s = State::new(&m);
    let t = std::time::Instant::now();
    let i = adr::solve(&m, &bc, &mut s, &AdrParams::default()).unwrap();
    println!(
        "ADR: {} steps, residual {:e}, {:.2} s, error {:e}, load before: {}",
        i.iterations,
        i.residual,
        t.elapsed().as_secs_f64(),
        nlbm_verify::compare::relative_l2(&s.u, &reference.u),
        l.trim()
    );
    for tol in [1e-7, 1e-8] {
        let l = std::fs::read_to_string("/proc/loadavg").unwrap();
        let mut s = State::new(&m);
        let t = std::time::Instant::now();
        let i = statics::solve(
            &m,
            &bc,
            &mut s,
            &StaticParams {
                form: Form::Paper,
                method: Method::BiCgStab,
                tolerance: tol,
                ..StaticParams::default()
            },
        )
        .unwrap();
        println!(
            "BiCGSTAB+MG {tol:e}: {} it, {:.2} s, error {:e}, load before: {}",
            i.iterations,
            t.elapsed().as_secs_f64(),
            nlbm_verify::compare::relative_l2(&s.u, &reference.u),
            l.trim()
        );
    }
    for (form, method) in [
        (Form::Variational, Method::Cg),
        (Form::Paper, Method::BiCgStab),
    ] {
        let l = std::fs::read_to_string("/proc/loadavg").unwrap();
        let mut s = State::new(&m);
        let t = std::time::Instant::now();
        let i = statics::solve(
            &m,
            &bc,
            &mut s,
            &StaticParams {
                form,
                method,
                ..StaticParams::default()
            },
        )
        .unwrap();
        println!(
            "{form:?} {method:?}: {} it, residual {:e}, {:.2} s (setup {:.2}), load before: {}",
            i.iterations,
            i.residual,
            t.elapsed().as_secs_f64(),
            i.setup_seconds,
            l.trim()
        );
    }
}
