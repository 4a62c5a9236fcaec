//! The block cases with and without the surface correction of
//! `nlbm_core::surface`: the Poisson block's measured nu and E
//! over a nu sweep, and the block with a hole against FEM (the `block-hole`
//! case's measure: relative L2 of the centre-line displacements on the
//! points every run can interpolate).
//!
//! ```sh
//! cargo run --release -p nlbm-verify --example surface_blocks -- poisson 50 0,0.1,0.2,0.3,0.4,0.45
//! cargo run --release -p nlbm-verify --example surface_blocks -- hole 16,24,32,40,48,64
//! ```
//! Options: `m=none,line-end,...` (methods), `tol=1e-4` (hole: Krylov
//! tolerance, default 1e-6), `form=variational` (CG + MG
//! instead of BiCGSTAB + MG), `bonds=nlbm-dilatation`.

#![allow(clippy::unwrap_used)] // an example: a failed run is reported by the panic

use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_core::analysis::affine_gradient;
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, StaticParams};
use nlbm_core::surface::{BondFactors, FitParams, Method};
use nlbm_verify::compare::relative_l2;
use nlbm_verify::reference::point_field;
use nlbm_verify::sample::interpolate;
use std::time::Instant;

fn methods(args: &[String]) -> Vec<Option<Method>> {
    let p = FitParams::default();
    let all = vec![
        None,
        Some(Method::Volume),
        Some(Method::EnergyProbe),
        Some(Method::LineEnd),
        Some(Method::ForceFit(p)),
    ];
    let Some(pick) = args.iter().find_map(|a| a.strip_prefix("m=")) else {
        return all;
    };
    let names: Vec<&str> = pick.split(',').collect();
    all.into_iter()
        .filter(|m| names.contains(&m.map_or("none", |m| m.name())))
        .collect()
}

fn corrected(model: Model<3>, method: Option<Method>) -> Model<3> {
    match method {
        None => model,
        Some(m) => {
            let f =
                BondFactors::compute(&model.lattice, model.lattice.bonds(), &model.stiffness, m)
                    .unwrap();
            model.with_surface(f).unwrap()
        }
    }
}

fn solve(model: &Model<3>, bc: &Boundary<3>, form: Form, tol: f64) -> (State<3>, String) {
    let mut s = State::new(model);
    let p = StaticParams {
        max_iterations: 300,
        ..StaticParams::krylov(form, tol)
    };
    let t = Instant::now();
    match statics::solve(model, bc, &mut s, &p) {
        Ok(i) => (
            s,
            format!(
                "{:?}+MG {} it {:.1} s",
                p.method,
                i.iterations,
                t.elapsed().as_secs_f64()
            ),
        ),
        Err(e) => {
            let mut s = State::new(model);
            let r = adr::solve(
                model,
                bc,
                &mut s,
                &AdrParams {
                    tolerance: tol.max(1e-8),
                    max_steps: 200_000,
                    ..AdrParams::default()
                },
            );
            let what = match r {
                Ok(i) => format!("ADR {} steps", i.iterations),
                Err(e2) => format!("ADR FAILED: {e2}"),
            };
            (
                s,
                format!(
                    "static failed ({e}); {what} {:.1} s",
                    t.elapsed().as_secs_f64()
                ),
            )
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let bonds = if args.iter().any(|a| a == "bonds=nlbm-dilatation") {
        BondModel::NlbmDilatation
    } else {
        BondModel::Nlbm
    };
    let form = if args.iter().any(|a| a == "form=variational") {
        Form::Variational
    } else {
        Form::Paper
    };
    match args.first().map(String::as_str) {
        Some("poisson") => {
            let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(50);
            let nus: Vec<f64> = args
                .get(2)
                .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
                .unwrap_or_else(block::nu_sweep);
            for m in methods(&args) {
                for &nu in &nus {
                    let scene = BlockScene {
                        cells_x: n,
                        nu,
                        support: Support::RollerPinned,
                        hole: None,
                        bonds,
                    };
                    let nlbm_cases::Specimen { model, bc, .. } = scene.build().unwrap();
                    let model = corrected(model, m);
                    let (s, how) = solve(&model, &bc, form, 1e-8);
                    let g =
                        affine_gradient(&model.lattice, &s.u, &block::central_region()).unwrap();
                    let nu_read = -(g[1][1] + g[2][2]) / (2.0 * g[0][0]);
                    println!(
                        "poisson {n} {} {form} {:>12} nu_in {nu:.3}: nu {nu_read:.5} (err {:+.5}), E/E0 {:.5}  [{how}]",
                        bonds.name(),
                        m.map_or("none", |m| m.name()),
                        nu_read - nu,
                        block::TRACTION / g[0][0] / block::YOUNGS_MODULUS
                    );
                }
            }
        }
        Some("hole") => {
            let cells: Vec<usize> = args
                .get(1)
                .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
                .unwrap_or_else(|| vec![16, 24, 32, 40, 48, 64]);
            let tol: f64 = args
                .iter()
                .find_map(|a| a.strip_prefix("tol="))
                .map_or(1e-6, |t| t.parse().unwrap());
            let fem_x = point_field("block-hole/centerline_x_clamped.csv").unwrap();
            let fem_y = point_field("block-hole/centerline_y_clamped.csv").unwrap();
            let fem: Vec<[f64; 3]> = fem_x.u.iter().chain(fem_y.u.iter()).copied().collect();
            let mut runs = Vec::new();
            for m in methods(&args) {
                for &n in &cells {
                    let scene = BlockScene {
                        cells_x: n,
                        nu: block::NU_HOLE,
                        support: Support::Clamped,
                        hole: Some(Hole::Square),
                        bonds,
                    };
                    let nlbm_cases::Specimen { model, bc, .. } = scene.build().unwrap();
                    let model = corrected(model, m);
                    let (s, how) = solve(&model, &bc, form, tol);
                    let samples: Vec<Option<[f64; 3]>> = fem_x
                        .points
                        .iter()
                        .chain(fem_y.points.iter())
                        .map(|p| interpolate(&model.lattice, &s.u, p))
                        .collect();
                    eprintln!("  {} {n}: {how}", m.map_or("none", |m| m.name()));
                    runs.push((m.map_or("none", |m| m.name()), n, samples, how));
                }
            }
            let common: Vec<usize> = (0..fem.len())
                .filter(|&k| runs.iter().all(|r| r.2[k].is_some()))
                .collect();
            println!(
                "{} common centre-line points of {}",
                common.len(),
                fem.len()
            );
            let mut curves: Vec<(&str, Vec<f64>, Vec<f64>)> = Vec::new();
            for (name, n, samples, how) in &runs {
                let a: Vec<[f64; 3]> = common.iter().map(|&k| samples[k].unwrap()).collect();
                let b: Vec<[f64; 3]> = common.iter().map(|&k| fem[k]).collect();
                let e = relative_l2(&a, &b);
                println!("hole {form} {name:>12} {n:>4} cells: err {e:.4}  [{how}]");
                match curves.iter_mut().find(|c| c.0 == *name) {
                    Some(c) => {
                        c.1.push(block::SIZE[0] / *n as f64);
                        c.2.push(e);
                    }
                    None => curves.push((name, vec![block::SIZE[0] / *n as f64], vec![e])),
                }
            }
            for (name, h, e) in &curves {
                println!(
                    "{name}: observed order {:.2} (least-squares slope of log error on log spacing)",
                    nlbm_verify::compare::observed_order(h, e)
                );
            }
        }
        _ => {
            eprintln!("usage: surface_blocks poisson N NUS | hole CELLS [m=...] [form=variational]")
        }
    }
}
