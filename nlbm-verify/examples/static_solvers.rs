//! Static solvers against adaptive dynamic relaxation on the clamped
//! Poisson block (nu = 0.15, the paper's Fig. 8 setup) and a 2D plate (direct solves up to 14x `--direct-max` cells along x, ADR up to 4x `--adr-max`):
//! iterations, wall time and displacement error against a tightly solved
//! reference of the same tangential form, per lattice size. Writes
//! `OUT/solvers.csv` and prints the markdown table of
//! `reports/solvers/report.md`.
//!
//! ```sh
//! cargo run --release -p nlbm-verify --example static_solvers -- \
//!     --cells 16,24,32,50,64,100 --adr-max 100 --direct-max 24 --out reports/solvers
//! ```
//!
//! Timings are whole-run wall times on a shared machine: every row carries
//! the 1-minute load average read just before it.

#![allow(clippy::unwrap_used)] // an example: a failed run is reported by the panic

use nlbm_cases::block::{BlockScene, Support};
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams};
use nlbm_verify::compare::relative_l2;
use std::fmt::Write as _;
use std::time::Instant;

/// Krylov tolerance of the reference solutions.
const REFERENCE_TOLERANCE: f64 = 1e-11;
/// Poisson's ratio of the 2D plate (the block's Fig. 8 value).
const PLATE_NU: f64 = 0.15;

fn load() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

struct Row {
    scene: String,
    cells: String,
    particles: usize,
    form: &'static str,
    solver: String,
    tolerance: f64,
    iterations: usize,
    levels: usize,
    setup: f64,
    wall: f64,
    residual: f64,
    error: f64,
    load: f64,
    status: String,
}

fn form_name(f: Form) -> &'static str {
    match f {
        Form::Paper => "paper",
        _ => "variational",
    }
}

fn params(form: Form, method: Method, pre: Preconditioner, tol: f64) -> StaticParams {
    StaticParams {
        form,
        method,
        preconditioner: pre,
        tolerance: tol,
        max_iterations: 5000,
        ..StaticParams::default()
    }
}

struct Scene<const D: usize> {
    name: String,
    cells: String,
    model: Model<D>,
    bc: Boundary<D>,
}

fn run_scene<const D: usize>(
    s: &Scene<D>,
    adr: bool,
    direct: bool,
    jacobi: bool,
    tols: &[f64],
    rows: &mut Vec<Row>,
) where
    Dim<D>: Space<D>,
{
    let krylov = |form| {
        if form == Form::Paper {
            Method::BiCgStab
        } else {
            Method::Cg
        }
    };
    for form in [Form::Variational, Form::Paper] {
        let mut reference = State::new(&s.model);
        let t = Instant::now();
        let ri = statics::solve(
            &s.model,
            &s.bc,
            &mut reference,
            &params(
                form,
                krylov(form),
                Preconditioner::Multigrid,
                REFERENCE_TOLERANCE,
            ),
        )
        .unwrap();
        eprintln!(
            "{} {} {}: reference in {:.1} s ({} iterations, residual {:e})",
            s.name,
            s.cells,
            form_name(form),
            t.elapsed().as_secs_f64(),
            ri.iterations,
            ri.residual
        );
        let mut runs: Vec<(String, Method, Preconditioner, f64)> = Vec::new();
        let kname = if form == Form::Paper {
            "BiCGSTAB"
        } else {
            "CG"
        };
        for &tol in tols {
            runs.push((
                format!("{kname}+MG"),
                krylov(form),
                Preconditioner::Multigrid,
                tol,
            ));
        }
        if jacobi {
            runs.push((
                format!("{kname}+Jacobi"),
                krylov(form),
                Preconditioner::Jacobi,
                1e-8,
            ));
        }
        if direct {
            let name = if form == Form::Paper {
                "sparse LU"
            } else {
                "sparse Cholesky"
            };
            runs.push((name.into(), Method::Direct, Preconditioner::Identity, 0.0));
        }
        for (name, method, pre, tol) in runs {
            let l = load();
            let mut st = State::new(&s.model);
            let t = Instant::now();
            let p = params(form, method, pre, if tol > 0.0 { tol } else { 1e-8 });
            let r = statics::solve(&s.model, &s.bc, &mut st, &p);
            let wall = t.elapsed().as_secs_f64();
            let (iterations, levels, setup, residual, status) = match &r {
                Ok(i) => (
                    i.iterations,
                    i.levels.len(),
                    i.setup_seconds,
                    i.residual,
                    "ok".to_string(),
                ),
                Err(e) => (0, 0, f64::NAN, f64::NAN, e.to_string()),
            };
            rows.push(Row {
                scene: s.name.clone(),
                cells: s.cells.clone(),
                particles: s.model.len(),
                form: form_name(form),
                solver: name,
                tolerance: tol,
                iterations,
                levels,
                setup,
                wall,
                residual,
                error: relative_l2(&st.u, &reference.u),
                load: l,
                status,
            });
            print_row(rows.last().unwrap());
        }
        if adr && form == Form::Paper {
            let l = load();
            let mut st = State::new(&s.model);
            let t = Instant::now();
            let r = adr::solve(
                &s.model,
                &s.bc,
                &mut st,
                &AdrParams {
                    tolerance: 1e-8,
                    ..AdrParams::default()
                },
            );
            let wall = t.elapsed().as_secs_f64();
            let (iterations, residual, status) = match &r {
                Ok(i) => (i.iterations, i.residual, "ok".to_string()),
                Err(e) => (0, f64::NAN, e.to_string()),
            };
            rows.push(Row {
                scene: s.name.clone(),
                cells: s.cells.clone(),
                particles: s.model.len(),
                form: "paper",
                solver: "ADR".into(),
                tolerance: 1e-8,
                iterations,
                levels: 1,
                setup: f64::NAN,
                wall,
                residual,
                error: relative_l2(&st.u, &reference.u),
                load: l,
                status,
            });
            print_row(rows.last().unwrap());
        }
    }
}

fn print_row(r: &Row) {
    eprintln!(
        "{} {} {} {} tol {:e}: {} it, {} levels, {:.2} s (setup {:.2}), residual {:.2e}, error {:.2e}, load {:.1} {}",
        r.scene, r.cells, r.form, r.solver, r.tolerance, r.iterations, r.levels, r.wall, r.setup, r.residual, r.error, r.load, r.status
    );
}

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn list<T: std::str::FromStr>(s: &str) -> Vec<T> {
    s.split(',').map(|x| x.parse().ok().unwrap()).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cells: Vec<usize> = arg(&args, "--cells")
        .map(list)
        .unwrap_or_else(|| vec![16, 24, 32, 50]);
    let plate: Vec<usize> = arg(&args, "--plate-cells")
        .map(list)
        .unwrap_or_else(|| vec![40, 80, 160, 320]);
    let tols: Vec<f64> = arg(&args, "--tols").map(list).unwrap_or_else(|| vec![1e-8]);
    let adr_max: usize = arg(&args, "--adr-max")
        .map(|s| s.parse().unwrap())
        .unwrap_or(50);
    let direct_max: usize = arg(&args, "--direct-max")
        .map(|s| s.parse().unwrap())
        .unwrap_or(24);
    let jacobi_max: usize = arg(&args, "--jacobi-max")
        .map(|s| s.parse().unwrap())
        .unwrap_or(100);
    let out = std::path::PathBuf::from(arg(&args, "--out").unwrap_or("reports/solvers"));
    let mut rows = Vec::new();
    for &n in &plate {
        let lattice = Lattice::new(&LatticeSpec::boxed(2.0 / n as f64, [n, n / 2])).unwrap();
        let el = Elastic {
            youngs_modulus: 200e9,
            poisson_ratio: PLATE_NU,
            density: 7850.0,
        };
        let k = calibrate::<2>(
            &el,
            Section::PlaneStress { thickness: 0.01 },
            2.0 / n as f64,
            BondModel::Nlbm,
        )
        .unwrap();
        let model = Model::new(lattice, k);
        let mut bc = Boundary::new(&model.lattice);
        bc.fix(&model.lattice, &Selection::Face(Face::min(0)), &[0, 1])
            .unwrap();
        bc.traction(&model.lattice, Face::max(0), [200e6, 0.0])
            .unwrap();
        let s = Scene {
            name: "plate 2D".into(),
            cells: format!("{n}x{}", n / 2),
            model,
            bc,
        };
        run_scene(
            &s,
            n <= adr_max * 4,
            n <= direct_max * 14,
            true,
            &tols,
            &mut rows,
        );
    }
    for &n in &cells {
        let nlbm_cases::Specimen { model, bc, .. } = BlockScene {
            cells_x: n,
            nu: 0.15,
            support: Support::Clamped,
            hole: None,
            bonds: BondModel::Nlbm,
        }
        .build()
        .unwrap();
        let s = Scene {
            name: "Poisson block".into(),
            cells: format!("{n}x{}x{}", n / 2, n / 2),
            model,
            bc,
        };
        run_scene(
            &s,
            n <= adr_max,
            n <= direct_max,
            n <= jacobi_max,
            &tols,
            &mut rows,
        );
    }
    let mut csv = String::from("scene,cells,particles,form,solver,tolerance,iterations,levels,setup_s,wall_s,residual,u_error,load1,status\n");
    for r in &rows {
        writeln!(
            csv,
            "{},{},{},{},{},{:e},{},{},{:.3},{:.3},{:e},{:e},{:.2},\"{}\"",
            r.scene,
            r.cells,
            r.particles,
            r.form,
            r.solver,
            r.tolerance,
            r.iterations,
            r.levels,
            r.setup,
            r.wall,
            r.residual,
            r.error,
            r.load,
            r.status.replace('"', "'")
        )
        .unwrap();
    }
    nlbm_verify::io::write_atomic(&out.join("solvers.csv"), csv.as_bytes()).unwrap();
    println!("| scene | lattice | particles | form | solver | tol | iterations | MG levels | wall [s] (setup) | residual | u error | load |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {} | {} | {:.0e} | {} | {} | {:.2} ({:.2}) | {:.1e} | {:.1e} | {:.1} |{}",
            r.scene, r.cells, r.particles, r.form, r.solver, r.tolerance, r.iterations, r.levels, r.wall, r.setup, r.residual, r.error, r.load,
            if r.status == "ok" { String::new() } else { format!(" {}", r.status) }
        );
    }
}
