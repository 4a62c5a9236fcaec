//! Speed against accuracy for the 3D block with a square hole (Section 3.1,
//! Figs. 9-10): centre-line displacement error against the FEM reference
//! (relative L2, the `block-hole` case's measure) against wall time, over
//! lattice size x solver x tolerance. Writes `OUT/hole_pareto.csv`, the
//! Pareto front `OUT/hole_front.csv` and the plot `OUT/hole_pareto.png`;
//! the quick / standard / paper fidelities are marked at their finest
//! lattice with the solver and tolerance the `block-hole` case uses
//! (`nlbm_cases::block::hole_cells`, `hole_solver`), measured here.
//!
//! `--surface METHOD` (a scene name of `nlbm_cases::scene::SURFACES`:
//! `none`, the default, or `line-end`) builds every block with that
//! free-surface correction (`[lattice] surface` of the block's scene, the
//! path `nlbm run` takes) and writes its files with the suffix `_METHOD`
//! (`hole_pareto_line-end.csv`, `hole_front_line-end.csv`, ...), so that
//! the uncorrected ones stay. `--rerun` adds `_rerun` to the suffix: a
//! like-for-like re-measure beside committed files. Every run also records
//! the process CPU time of each solve (`cpu_s`, all threads, from
//! `/proc/self/task/*/schedstat`) and the time to build each block with its
//! correction (`hole_build<suffix>.csv`).
//!
//! After measuring, and with `--replot` (which measures nothing), every
//! variant found in OUT (`hole_pareto<suffix>.csv`) has its front, fidelity
//! marks and plot redrawn from its CSV, and when there are two or more,
//! `hole_fronts.png` draws their fronts on one figure against wall time
//! (`hole_fronts_cpu.png` against CPU time, for the variants that have it),
//! each with its fidelities' current settings marked; the fitted order of
//! convergence of each is printed.
//!
//! ```sh
//! cargo run --release -p nlbm-verify --example hole_pareto -- \
//!     --cells 16,24,32,40,48,64,80,104,128 --adr-max 40 --cg-max 64 \
//!     --out reports/solvers
//! # the corrected front (BiCGSTAB + MG and ADR; no CG)
//! cargo run --release -p nlbm-verify --example hole_pareto -- --surface line-end \
//!     --cells 16,24,32,40,48,64,80,104,128 --adr-max 40 --cg-max 0 \
//!     --out reports/solvers
//! ```

#![allow(clippy::unwrap_used)] // an example: a failed run is reported by the panic

use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_cases::scene::SURFACES;
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams};
use nlbm_core::surface::Method as SurfaceMethod;
use nlbm_verify::compare::{observed_order, relative_l2};
use nlbm_verify::plot::{draw, Figure, Series, Style};
use nlbm_verify::reference::{point_field, PointField};
use nlbm_verify::results::{load_average, process_cpu_seconds};
use nlbm_verify::sample::interpolate;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

const ADR: &str = "ADR (paper form)";
const BICGSTAB: &str = "BiCGSTAB+MG (paper form)";
const CG: &str = "CG+MG (variational form)";
const SOLVERS: [&str; 3] = [ADR, BICGSTAB, CG];

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn list<T: std::str::FromStr>(s: &str) -> Vec<T>
where
    T::Err: std::fmt::Debug,
{
    s.split(',').map(|x| x.parse().unwrap()).collect()
}

struct Run {
    solver: &'static str,
    cells: usize,
    tol: f64,
    /// Wall time of the solve [s].
    wall: f64,
    /// Process CPU time of the solve, all threads [s] (NaN when not measured).
    cpu: f64,
    iterations: usize,
    load: f64,
    samples: Vec<Option<[f64; 3]>>,
    err: f64,
}

/// One set of runs: a correction, and whether it re-measures beside
/// committed files.
struct Variant {
    /// File-name suffix (`""` for the uncorrected first measurement).
    suffix: String,
    /// Legend name.
    label: String,
}

/// Every variant this example can write, uncorrected first.
fn variants() -> Vec<Variant> {
    let mut v = Vec::new();
    for rerun in [false, true] {
        for (name, method) in SURFACES {
            let base = if method.is_some() {
                format!("_{name}")
            } else {
                String::new()
            };
            let what = if method.is_some() {
                name
            } else {
                "uncorrected"
            };
            v.push(Variant {
                suffix: format!("{base}{}", if rerun { "_rerun" } else { "" }),
                label: if rerun {
                    format!("{what} (re-measured)")
                } else {
                    what.to_string()
                },
            });
        }
    }
    v
}

fn sample(m: &Model<3>, s: &State<3>, fem: &PointField) -> Vec<Option<[f64; 3]>> {
    fem.points
        .iter()
        .map(|p| interpolate(&m.lattice, &s.u, p))
        .collect()
}

fn cpu_now() -> f64 {
    process_cpu_seconds().unwrap_or(f64::NAN)
}

/// The block with a hole at `n` cells, through its scene with `[lattice]
/// surface` set (`None`: uncorrected, the same as `BlockScene::build`).
fn block(n: usize, surface: Option<SurfaceMethod>) -> nlbm_cases::Specimen<3> {
    let mut scene = BlockScene {
        cells_x: n,
        nu: block::NU_HOLE,
        support: Support::Clamped,
        hole: Some(Hole::Square),
        bonds: BondModel::Nlbm,
    }
    .scene()
    .unwrap();
    scene.lattice.surface = surface;
    scene.specimen::<3>().unwrap()
}

/// Times `solve` (wall and process CPU) and samples its field on the FEM
/// centre lines.
fn timed(
    solver: &'static str,
    n: usize,
    tol: f64,
    m: &Model<3>,
    fem: [&PointField; 2],
    solve: impl FnOnce(&mut State<3>) -> usize,
) -> Run {
    let load = load_average().unwrap_or(f64::NAN);
    let mut s = State::new(m);
    let c = cpu_now();
    let t = Instant::now();
    let iterations = solve(&mut s);
    let wall = t.elapsed().as_secs_f64();
    let cpu = cpu_now() - c;
    let mut samples = sample(m, &s, fem[0]);
    samples.extend(sample(m, &s, fem[1]));
    eprintln!("{n} {solver} {tol:e}: {iterations} it {wall:.2} s wall {cpu:.2} s cpu load {load}");
    Run {
        solver,
        cells: n,
        tol,
        wall,
        cpu,
        iterations,
        load,
        samples,
        err: f64::NAN,
    }
}

/// The runs of `OUT/hole_pareto<suffix>.csv` (`cpu_s` NaN in files written
/// before it was measured).
fn read_runs(path: &Path) -> Vec<Run> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let num = |c: &[&str], name: &str| col(name).map_or(f64::NAN, |i| c[i].parse().unwrap());
    lines
        .map(|line| {
            let c: Vec<&str> = line.split(',').collect();
            Run {
                solver: SOLVERS.into_iter().find(|n| *n == c[0]).unwrap(),
                cells: c[col("cells_x").unwrap()].parse().unwrap(),
                tol: num(&c, "tolerance"),
                iterations: c[col("iterations").unwrap()].parse().unwrap(),
                wall: num(&c, "wall_s"),
                err: num(&c, "err"),
                load: num(&c, "load1"),
                cpu: num(&c, "cpu_s"),
                samples: Vec::new(),
            }
        })
        .collect()
}

/// The runs no faster run beats in error, fastest first, by `time`.
fn front(runs: &[Run], time: fn(&Run) -> f64) -> Vec<&Run> {
    let mut order: Vec<&Run> = runs.iter().filter(|r| time(r).is_finite()).collect();
    order.sort_by(|a, b| time(a).total_cmp(&time(b)));
    let mut best = f64::INFINITY;
    order.retain(|r| {
        let better = r.err < best;
        best = best.min(r.err);
        better
    });
    order
}

/// Each fidelity's finest lattice with the solver and tolerance the
/// block-hole case uses (`hole_cells`, `hole_solver`), where measured.
fn fidelity_runs(runs: &[Run]) -> Vec<&Run> {
    [
        nlbm_cases::Fidelity::Quick,
        nlbm_cases::Fidelity::Standard,
        nlbm_cases::Fidelity::Paper,
    ]
    .into_iter()
    .filter_map(|f| {
        let n = *block::hole_cells(f).last().unwrap();
        runs.iter()
            .find(|r| r.solver == BICGSTAB && r.cells == n && r.tol == block::HOLE_STATIC_TOLERANCE)
    })
    .collect()
}

/// The derived tables and the plot of one variant from its runs: one table
/// per solver, the front (by wall time; by CPU time too when measured), the
/// fidelity marks, `hole_pareto<suffix>.png`. CPU columns only where the
/// runs have CPU times, so that a replot leaves older files as they were.
fn write_variant(out: &Path, v: &Variant, runs: &[Run]) -> bool {
    let sfx = &v.suffix;
    let has_cpu = runs.iter().any(|r| r.cpu.is_finite());
    let cpu_col = |r: &Run| {
        if has_cpu {
            format!(",{:.4}", r.cpu)
        } else {
            String::new()
        }
    };
    let cpu_head = if has_cpu { ",cpu_s" } else { "" };
    let write = |file: &str, text: &str| {
        nlbm_verify::io::write_atomic(&out.join(file), text.as_bytes()).unwrap();
    };
    let mut series = Vec::new();
    for name in SOLVERS {
        let file = format!(
            "hole_pareto_{}{sfx}.csv",
            name.split_whitespace()
                .next()
                .unwrap()
                .replace('+', "_")
                .to_lowercase()
        );
        let mut t = format!("wall_s,err{cpu_head}\n");
        for r in runs.iter().filter(|r| r.solver == name) {
            writeln!(t, "{:.4},{:.6e}{}", r.wall, r.err, cpu_col(r)).unwrap();
        }
        write(&file, &t);
        series.push(Series {
            table: file,
            x: "wall_s".into(),
            y: "err".into(),
            label: name.into(),
            style: Style::Points,
        });
    }
    // numeric columns only (the plot reads every column as a number):
    // solver 0 = ADR, 1 = BiCGSTAB+MG, 2 = CG+MG
    let id = |name: &str| SOLVERS.iter().position(|s| *s == name).unwrap();
    let mut t = format!("wall_s,err,solver,cells_x,tolerance{cpu_head}\n");
    for r in front(runs, |r| r.wall) {
        let (w, e, s, n, tol) = (r.wall, r.err, id(r.solver), r.cells, r.tol);
        writeln!(t, "{w:.4},{e:.6e},{s},{n},{tol:e}{}", cpu_col(r)).unwrap();
    }
    write(&format!("hole_front{sfx}.csv"), &t);
    if has_cpu {
        let mut t = String::from("cpu_s,err,solver,cells_x,tolerance,wall_s\n");
        for r in front(runs, |r| r.cpu) {
            let (c, e, s, n, tol, w) = (r.cpu, r.err, id(r.solver), r.cells, r.tol, r.wall);
            writeln!(t, "{c:.4},{e:.6e},{s},{n},{tol:e},{w:.4}").unwrap();
        }
        write(&format!("hole_front{sfx}_cpu.csv"), &t);
    }
    series.push(Series {
        table: format!("hole_front{sfx}.csv"),
        x: "wall_s".into(),
        y: "err".into(),
        label: "Pareto front".into(),
        style: Style::Line,
    });
    let mut t = format!("wall_s,err,cells_x{cpu_head}\n");
    for r in fidelity_runs(runs) {
        writeln!(t, "{:.4},{:.6e},{}{}", r.wall, r.err, r.cells, cpu_col(r)).unwrap();
    }
    write(&format!("hole_fidelities{sfx}.csv"), &t);
    series.push(Series {
        table: format!("hole_fidelities{sfx}.csv"),
        x: "wall_s".into(),
        y: "err".into(),
        label: "fidelities quick / standard / paper (BiCGSTAB+MG 1e-4)".into(),
        style: Style::LinePoints,
    });
    let fig = Figure::Lines {
        file: format!("hole_pareto{sfx}.png"),
        title: format!(
            "Block with a hole ({}): centre-line error against FEM vs wall time",
            v.label
        ),
        x_label: format!("wall time [s] (shared machine, see load1 in hole_pareto{sfx}.csv)"),
        y_label: "relative L2 error vs FEM [-]".into(),
        log_x: true,
        log_y: true,
        series,
    };
    draw(&fig, out).unwrap();
    has_cpu
}

/// The fitted order of convergence of the BiCGSTAB + MG solves at the
/// tightest tolerance measured (the lattice's discretisation error), and
/// the cells it spans.
fn order(runs: &[Run]) -> Option<(f64, f64, usize, usize)> {
    let b: Vec<&Run> = runs.iter().filter(|r| r.solver == BICGSTAB).collect();
    let tol = b.iter().map(|r| r.tol).min_by(f64::total_cmp)?;
    let pts: Vec<&&Run> = b.iter().filter(|r| r.tol == tol).collect();
    let h: Vec<f64> = pts
        .iter()
        .map(|r| block::SIZE[0] / r.cells as f64)
        .collect();
    let e: Vec<f64> = pts.iter().map(|r| r.err).collect();
    let n0 = pts.iter().map(|r| r.cells).min()?;
    let n1 = pts.iter().map(|r| r.cells).max()?;
    Some((observed_order(&h, &e), tol, n0, n1))
}

/// Redraws every variant found in `out` from its CSV and, when there are
/// two or more, their fronts on one figure (wall time; CPU time for those
/// that have it).
fn draw_variants(out: &Path) {
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for v in variants() {
        let path = out.join(format!("hole_pareto{}.csv", v.suffix));
        if !path.exists() {
            continue;
        }
        let runs = read_runs(&path);
        let has_cpu = write_variant(out, &v, &runs);
        let (l0, l1) = runs.iter().fold((f64::MAX, f64::MIN), |(a, b), r| {
            (a.min(r.load), b.max(r.load))
        });
        if let Some((p, tol, n0, n1)) = order(&runs) {
            println!(
                "{}: observed order {p:.2} (BiCGSTAB+MG {tol:e}, {n0}..{n1} cells; load {l0:.1}-{l1:.1})",
                v.label
            );
        }
        let label = format!("{}, load {l0:.1}-{l1:.1}", v.label);
        let both = |time: &str, front: String, list: &mut Vec<Series>| {
            list.push(Series {
                table: front,
                x: time.into(),
                y: "err".into(),
                label: format!("front, {label}"),
                style: Style::Line,
            });
            list.push(Series {
                table: format!("hole_fidelities{}.csv", v.suffix),
                x: time.into(),
                y: "err".into(),
                label: format!("{}: quick / standard / paper settings", v.label),
                style: Style::Points,
            });
        };
        both("wall_s", format!("hole_front{}.csv", v.suffix), &mut wall);
        if has_cpu {
            both("cpu_s", format!("hole_front{}_cpu.csv", v.suffix), &mut cpu);
        }
    }
    for (series, file, what) in [
        (
            wall,
            "hole_fronts.png",
            "wall time [s] (shared machine, load in the legend)",
        ),
        (
            cpu,
            "hole_fronts_cpu.png",
            "process CPU time, all threads [s]",
        ),
    ] {
        if series.len() < 4 {
            continue;
        }
        let fig = Figure::Lines {
            file: file.into(),
            title: "Block with a hole: fronts with and without the surface correction".into(),
            x_label: what.into(),
            y_label: "relative L2 error vs FEM [-]".into(),
            log_x: true,
            log_y: true,
            series,
        };
        draw(&fig, out).unwrap();
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cells: Vec<usize> = arg(&args, "--cells").map_or_else(|| vec![16, 24, 32, 40], list);
    let adr_max: usize = arg(&args, "--adr-max").map_or(40, |s| s.parse().unwrap());
    let out = std::path::PathBuf::from(arg(&args, "--out").unwrap_or("reports/solvers"));
    let tols: Vec<f64> = arg(&args, "--tols").map_or_else(|| vec![1e-4, 1e-6, 1e-8], list);
    // CG + MG on the variational form (a different model) only up to this size
    let cg_max: usize = arg(&args, "--cg-max").map_or(usize::MAX, |s| s.parse().unwrap());
    let name = arg(&args, "--surface").unwrap_or("none");
    let Some(&(_, surface)) = SURFACES.iter().find(|(n, _)| *n == name) else {
        let known: Vec<&str> = SURFACES.iter().map(|(n, _)| *n).collect();
        eprintln!("--surface {name}: unknown; one of {}", known.join(", "));
        std::process::exit(2);
    };
    let rerun = args.iter().any(|a| a == "--rerun");
    let suffix = format!(
        "{}{}",
        if surface.is_some() {
            format!("_{name}")
        } else {
            String::new()
        },
        if rerun { "_rerun" } else { "" }
    );
    // --replot: redraw every variant's front, fidelity marks and plots from
    // the runs of the CSVs in OUT, measuring nothing
    if args.iter().any(|a| a == "--replot") {
        draw_variants(&out);
        return;
    }
    let fem_x = point_field("block-hole/centerline_x_clamped.csv").unwrap();
    let fem_y = point_field("block-hole/centerline_y_clamped.csv").unwrap();
    let fem2 = [&fem_x, &fem_y];
    let mut runs: Vec<Run> = Vec::new();
    let mut build =
        String::from("cells_x,particles,corrected_particles,build_wall_s,build_cpu_s,load1\n");
    for &n in &cells {
        let load = load_average().unwrap_or(f64::NAN);
        let (c, t) = (cpu_now(), Instant::now());
        let nlbm_cases::Specimen { model: m, bc, .. } = block(n, surface);
        let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_now() - c);
        let corrected = m.surface().map_or(0, |f| f.corrected_particles());
        writeln!(
            build,
            "{n},{},{corrected},{wall:.4},{cpu:.4},{load:.2}",
            m.len()
        )
        .unwrap();
        eprintln!(
            "{n} cells: built in {wall:.2} s wall {cpu:.2} s cpu ({corrected} corrected particles)"
        );
        for &tol in &tols {
            for (solver, form, method) in [
                (BICGSTAB, Form::Paper, Method::BiCgStab),
                (CG, Form::Variational, Method::Cg),
            ] {
                if method == Method::Cg && n > cg_max {
                    continue;
                }
                let p = StaticParams {
                    form,
                    method,
                    preconditioner: Preconditioner::Multigrid,
                    tolerance: tol,
                    ..StaticParams::default()
                };
                runs.push(timed(solver, n, tol, &m, fem2, |s| {
                    statics::solve(&m, &bc, s, &p).unwrap().iterations
                }));
            }
            if n <= adr_max {
                let p = AdrParams {
                    tolerance: tol,
                    ..AdrParams::default()
                };
                runs.push(timed(ADR, n, tol, &m, fem2, |s| {
                    adr::solve(&m, &bc, s, &p).unwrap().iterations
                }));
            }
        }
    }
    // errors on the centre-line points every run can interpolate (as the
    // block-hole case does, so that the errors measure the same thing)
    let fem: Vec<[f64; 3]> = fem_x.u.iter().chain(fem_y.u.iter()).copied().collect();
    let common: Vec<usize> = (0..fem.len())
        .filter(|&k| runs.iter().all(|r| r.samples[k].is_some()))
        .collect();
    eprintln!(
        "{} common centre-line points of {}",
        common.len(),
        fem.len()
    );
    for r in &mut runs {
        let a: Vec<[f64; 3]> = common.iter().map(|&k| r.samples[k].unwrap()).collect();
        let b: Vec<[f64; 3]> = common.iter().map(|&k| fem[k]).collect();
        r.err = relative_l2(&a, &b);
    }
    let mut csv = String::from("solver,cells_x,tolerance,iterations,wall_s,err,load1,cpu_s\n");
    for r in &runs {
        writeln!(
            csv,
            "{},{},{:e},{},{:.4},{:.6e},{:.2},{:.4}",
            r.solver, r.cells, r.tol, r.iterations, r.wall, r.err, r.load, r.cpu
        )
        .unwrap();
    }
    let write = |file: String, text: &str| {
        nlbm_verify::io::write_atomic(&out.join(file), text.as_bytes()).unwrap();
    };
    write(format!("hole_pareto{suffix}.csv"), &csv);
    write(format!("hole_build{suffix}.csv"), &build);
    draw_variants(&out);
}
