//! Speed against accuracy for the 3D block with a square hole (Section 3.1,
//! Figs. 9-10): centre-line displacement error against the FEM reference
//! (relative L2, the `block-hole` case's measure) against wall time, over
//! lattice size x solver x tolerance. Writes `OUT/hole_pareto.csv`, the
//! Pareto front `OUT/hole_front.csv` and the plot `OUT/hole_pareto.png`;
//! the quick / standard / paper fidelities are marked at their finest
//! lattice with the solver and tolerance the `block-hole` case uses
//! (`nlbm_cases::block::hole_cells`, `hole_solver`), measured here.
//!
//! `--replot` redraws from an existing `OUT/hole_pareto.csv` without
//! measuring (after a change of the fidelity marks).
//!
//! ```sh
//! cargo run --release -p nlbm-verify --example hole_pareto -- \
//!     --cells 16,24,32,40,48,64,80,104,128 --adr-max 40 --cg-max 64 \
//!     --out reports/solvers
//! ```

#![allow(clippy::unwrap_used)] // an example: a failed run is reported by the panic

use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_core::prelude::*;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams};
use nlbm_core::stability::TangentialForm;
use nlbm_verify::compare::relative_l2;
use nlbm_verify::plot::{draw, Figure, Series, Style};
use nlbm_verify::reference::{point_field, PointField};
use nlbm_verify::sample::interpolate;
use std::fmt::Write as _;
use std::time::Instant;

fn load() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

struct Run {
    solver: &'static str,
    cells: usize,
    tol: f64,
    wall: f64,
    iterations: usize,
    load: f64,
    samples: Vec<Option<[f64; 3]>>,
    err: f64,
}

fn sample(m: &Model<3>, s: &State<3>, fem: &PointField) -> Vec<Option<[f64; 3]>> {
    fem.points
        .iter()
        .map(|p| interpolate(&m.lattice, &s.u, p))
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cells: Vec<usize> = arg(&args, "--cells")
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or_else(|| vec![16, 24, 32, 40]);
    let adr_max: usize = arg(&args, "--adr-max")
        .map(|s| s.parse().unwrap())
        .unwrap_or(40);
    let out = std::path::PathBuf::from(arg(&args, "--out").unwrap_or("reports/solvers"));
    let fem_x = point_field("block-hole/centerline_x_clamped.csv").unwrap();
    let fem_y = point_field("block-hole/centerline_y_clamped.csv").unwrap();
    let tols: Vec<f64> = arg(&args, "--tols")
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or_else(|| vec![1e-4, 1e-6, 1e-8]);
    // CG + MG on the variational form (a different model) only up to this size
    let cg_max: usize = arg(&args, "--cg-max")
        .map(|s| s.parse().unwrap())
        .unwrap_or(usize::MAX);
    let mut runs: Vec<Run> = Vec::new();
    // --replot: redraw the front, the fidelity marks and the plot from the
    // runs of an earlier OUT/hole_pareto.csv, measuring nothing
    let replot = args.iter().any(|a| a == "--replot");
    let cells = if replot { Vec::new() } else { cells };
    for &n in &cells {
        let scene = BlockScene {
            cells_x: n,
            nu: block::NU_HOLE,
            support: Support::Clamped,
            hole: Some(Hole::Square),
            bonds: BondModel::Nlbm,
        };
        let nlbm_cases::Specimen { model: m, bc, .. } = scene.build().unwrap();
        for &tol in &tols {
            for (solver, form, method) in [
                (
                    "BiCGSTAB+MG (paper form)",
                    TangentialForm::Paper,
                    Method::BiCgStab,
                ),
                (
                    "CG+MG (variational form)",
                    TangentialForm::Variational,
                    Method::Cg,
                ),
            ] {
                if method == Method::Cg && n > cg_max {
                    continue;
                }
                let l = load();
                let mut s = State::new(&m);
                let t = Instant::now();
                let p = StaticParams {
                    form,
                    method,
                    preconditioner: Preconditioner::Multigrid,
                    tolerance: tol,
                    ..StaticParams::default()
                };
                let info = statics::solve(&m, &bc, &mut s, &p).unwrap();
                let wall = t.elapsed().as_secs_f64();
                let mut samples = sample(&m, &s, &fem_x);
                samples.extend(sample(&m, &s, &fem_y));
                eprintln!(
                    "{n} {solver} {tol:e}: {} it {wall:.2} s load {l}",
                    info.iterations
                );
                runs.push(Run {
                    solver,
                    cells: n,
                    tol,
                    wall,
                    iterations: info.iterations,
                    load: l,
                    samples,
                    err: f64::NAN,
                });
            }
            if n <= adr_max {
                let l = load();
                let mut s = State::new(&m);
                let t = Instant::now();
                let info = adr::solve(
                    &m,
                    &bc,
                    &mut s,
                    &AdrParams {
                        tolerance: tol,
                        ..AdrParams::default()
                    },
                )
                .unwrap();
                let wall = t.elapsed().as_secs_f64();
                let mut samples = sample(&m, &s, &fem_x);
                samples.extend(sample(&m, &s, &fem_y));
                eprintln!(
                    "{n} ADR {tol:e}: {} steps {wall:.2} s load {l}",
                    info.iterations
                );
                runs.push(Run {
                    solver: "ADR (paper form)",
                    cells: n,
                    tol,
                    wall,
                    iterations: info.iterations,
                    load: l,
                    samples,
                    err: f64::NAN,
                });
            }
        }
    }
    // errors on the centre-line points every run can interpolate (as the
    // block-hole case does, so that the errors measure the same thing)
    let fem: Vec<[f64; 3]> = fem_x.u.iter().chain(fem_y.u.iter()).copied().collect();
    let common: Vec<usize> = (0..fem.len())
        .filter(|&k| runs.iter().all(|r| r.samples[k].is_some()))
        .collect();
    for r in &mut runs {
        let a: Vec<[f64; 3]> = common.iter().map(|&k| r.samples[k].unwrap()).collect();
        let b: Vec<[f64; 3]> = common.iter().map(|&k| fem[k]).collect();
        r.err = relative_l2(&a, &b);
    }
    if replot {
        let text = std::fs::read_to_string(out.join("hole_pareto.csv")).unwrap();
        for line in text.lines().skip(1) {
            let c: Vec<&str> = line.split(',').collect();
            let solver = [
                "ADR (paper form)",
                "BiCGSTAB+MG (paper form)",
                "CG+MG (variational form)",
            ]
            .into_iter()
            .find(|n| *n == c[0])
            .unwrap();
            runs.push(Run {
                solver,
                cells: c[1].parse().unwrap(),
                tol: c[2].parse().unwrap(),
                iterations: c[3].parse().unwrap(),
                wall: c[4].parse().unwrap(),
                err: c[5].parse().unwrap(),
                load: c[6].parse().unwrap(),
                samples: Vec::new(),
            });
        }
    }
    let mut csv = String::from("solver,cells_x,tolerance,iterations,wall_s,err,load1\n");
    for r in &runs {
        writeln!(
            csv,
            "{},{},{:e},{},{:.4},{:.6e},{:.2}",
            r.solver, r.cells, r.tol, r.iterations, r.wall, r.err, r.load
        )
        .unwrap();
    }
    nlbm_verify::io::write_atomic(&out.join("hole_pareto.csv"), csv.as_bytes()).unwrap();
    // one table per solver for the plot, and the front
    let mut series = Vec::new();
    for name in [
        "ADR (paper form)",
        "BiCGSTAB+MG (paper form)",
        "CG+MG (variational form)",
    ] {
        let file = format!(
            "hole_pareto_{}.csv",
            name.split_whitespace()
                .next()
                .unwrap()
                .replace('+', "_")
                .to_lowercase()
        );
        let mut t = String::from("wall_s,err\n");
        for r in runs.iter().filter(|r| r.solver == name) {
            writeln!(t, "{:.4},{:.6e}", r.wall, r.err).unwrap();
        }
        nlbm_verify::io::write_atomic(&out.join(&file), t.as_bytes()).unwrap();
        series.push(Series {
            table: file,
            x: "wall_s".into(),
            y: "err".into(),
            label: name.into(),
            style: Style::Points,
        });
    }
    let mut order: Vec<&Run> = runs.iter().collect();
    order.sort_by(|a, b| a.wall.total_cmp(&b.wall));
    // numeric columns only (the plot reads every column as a number):
    // solver 0 = ADR, 1 = BiCGSTAB+MG, 2 = CG+MG
    let id = |name: &str| match name {
        "ADR (paper form)" => 0,
        "BiCGSTAB+MG (paper form)" => 1,
        _ => 2,
    };
    let mut front = String::from("wall_s,err,solver,cells_x,tolerance\n");
    let mut best = f64::INFINITY;
    for r in order {
        if r.err < best {
            best = r.err;
            writeln!(
                front,
                "{:.4},{:.6e},{},{},{:e}",
                r.wall,
                r.err,
                id(r.solver),
                r.cells,
                r.tol
            )
            .unwrap();
        }
    }
    nlbm_verify::io::write_atomic(&out.join("hole_front.csv"), front.as_bytes()).unwrap();
    series.push(Series {
        table: "hole_front.csv".into(),
        x: "wall_s".into(),
        y: "err".into(),
        label: "Pareto front".into(),
        style: Style::Line,
    });
    // fidelity markers: each fidelity's finest lattice with the solver and
    // tolerance the block-hole case uses (nlbm_cases::block::hole_cells,
    // hole_solver), where this run measured it
    let mut fid = String::from("wall_s,err,cells_x\n");
    let tol = block::HOLE_STATIC_TOLERANCE;
    for f in [
        nlbm_cases::Fidelity::Quick,
        nlbm_cases::Fidelity::Standard,
        nlbm_cases::Fidelity::Paper,
    ] {
        let n = *block::hole_cells(f).last().unwrap();
        if let Some(r) = runs
            .iter()
            .find(|r| r.solver == "BiCGSTAB+MG (paper form)" && r.cells == n && r.tol == tol)
        {
            writeln!(fid, "{:.4},{:.6e},{n}", r.wall, r.err).unwrap();
        }
    }
    nlbm_verify::io::write_atomic(&out.join("hole_fidelities.csv"), fid.as_bytes()).unwrap();
    series.push(Series {
        table: "hole_fidelities.csv".into(),
        x: "wall_s".into(),
        y: "err".into(),
        label: "fidelities quick / standard / paper (BiCGSTAB+MG 1e-4)".into(),
        style: Style::LinePoints,
    });
    let fig = Figure::Lines {
        file: "hole_pareto.png".into(),
        title: "Block with a hole: centre-line error against FEM vs wall time".into(),
        x_label: "wall time [s] (shared machine, see load1 in hole_pareto.csv)".into(),
        y_label: "relative L2 error vs FEM [-]".into(),
        log_x: true,
        log_y: true,
        series,
    };
    draw(&fig, &out).unwrap();
    print!("{front}");
    print!("{fid}");
}
