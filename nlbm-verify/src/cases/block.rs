//! The 3D elastic blocks (paper Section 3.1): the Poisson's ratio sweep and
//! FEM comparison of the intact block (Figs. 7, 8), and the convergence of
//! the block with a hole against FEM (Figs. 9, 10).

use super::VerifyCase;
use crate::compare::{observed_order, relative_l2, Check, Tolerance};
use crate::io::Table;
use crate::plot::{Figure, Panel, Series, Style};
use crate::reference::{point_field, PointField};
use crate::run::Context;
use crate::sample::interpolate;
use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_cases::solver::{Solved, Solver, SolverError};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::analysis::affine_gradient;
use nlbm_core::material::{Elastic, Section};
use nlbm_core::prelude::*;

fn elastic(nu: f64) -> Elastic {
    Elastic {
        youngs_modulus: block::YOUNGS_MODULUS,
        poisson_ratio: nu,
        density: block::DENSITY,
    }
}

/// Solves with `solver`, recorded as `label, <solver>`; a static solve that
/// does not converge (or breaks down) is noted and followed by ADR from
/// zero on the same model (for the roller that is the pinned one, where
/// ADR is slower but gives the same answer). Returns the result and the solver that produced it.
fn solve_elastic(
    ctx: &mut Context,
    label: &str,
    sp: &mut Specimen<3>,
    solver: &Solver,
) -> (Result<Solved<3>, SolverError>, Solver) {
    let r = ctx.run(&format!("{label}, {}", solver.name()), sp, solver);
    match (&r, solver) {
        (
            Err(
                e @ SolverError::Solve(
                    SolveError::NoConvergence { .. } | SolveError::Singular { .. },
                ),
            ),
            Solver::Static(_),
        ) => {
            let adr = Solver::relaxation(block::ADR_TOLERANCE, block::ADR_MAX_STEPS);
            ctx.note(format!(
                "{label}: {} did not converge ({e}); relaxed with {} instead.",
                solver.name(),
                adr.name()
            ));
            sp.state = State::new(&sp.model);
            let r = ctx.run(&format!("{label}, {}", adr.name()), sp, &adr);
            (r, adr)
        }
        _ => (r, solver.clone()),
    }
}

/// The roller support for `solver`: pinned (no reaction, non-singular
/// stiffness) for a static solve, free for ADR (which does not move the
/// rigid modes and converges faster without the pins).
fn roller_for(solver: &Solver) -> Support {
    if solver.is_relaxation() {
        Support::Roller
    } else {
        Support::RollerPinned
    }
}

/// Apparent `(E, nu)` from the affine fit over the central region.
fn moduli(model: &Model<3>, state: &State<3>) -> Result<(f64, f64), String> {
    let g = affine_gradient(&model.lattice, &state.u, &block::central_region())
        .map_err(|e| e.to_string())?;
    Ok((
        block::TRACTION / g[0][0],
        -(g[1][1] + g[2][2]) / (2.0 * g[0][0]),
    ))
}

/// The lattice displacement at the reference points, where it can be
/// interpolated: `(index into the reference, lattice u)`.
fn sample_at(model: &Model<3>, state: &State<3>, fem: &PointField) -> Vec<(usize, [f64; 3])> {
    fem.points
        .iter()
        .enumerate()
        .filter_map(|(k, p)| interpolate(&model.lattice, &state.u, p).map(|u| (k, u)))
        .collect()
}

fn l2_on(indices: &[usize], lattice: &[Option<[f64; 3]>], fem: &PointField) -> f64 {
    let a: Vec<[f64; 3]> = indices.iter().filter_map(|&k| lattice[k]).collect();
    let b: Vec<[f64; 3]> = indices
        .iter()
        .filter(|&&k| lattice[k].is_some())
        .map(|&k| fem.u[k])
        .collect();
    relative_l2(&a, &b)
}

fn dense(n: usize, samples: &[(usize, [f64; 3])]) -> Vec<Option<[f64; 3]>> {
    let mut v = vec![None; n];
    for (k, u) in samples {
        v[*k] = Some(*u);
    }
    v
}

/// Table of a centre line: coordinate `s`, the FEM component and the
/// lattice component (empty where not interpolated).
fn profile(
    name: &str,
    axis: usize,
    comp: usize,
    fem: &PointField,
    lat: &[Option<[f64; 3]>],
    col: &str,
) -> Table {
    let c = ["ux", "uy", "uz"][comp];
    let s = ["x", "y", "z"][axis];
    let mut t = Table::new(
        name,
        &[
            &format!("{s}_m"),
            &format!("{c}_fem_mm"),
            &format!("{c}_{col}_mm"),
        ],
    );
    for (k, p) in fem.points.iter().enumerate() {
        t.push(vec![
            p[axis],
            1e3 * fem.u[k][comp],
            lat[k].map(|u| 1e3 * u[comp]).unwrap_or(f64::NAN),
        ]);
    }
    t
}

/// The intact block: Fig. 7 (Poisson's ratio sweep, NLBM against the
/// classical lattice and theory) and Fig. 8 (displacement field against
/// FEM at nu = 0.15).
pub struct PoissonBlock;

impl PoissonBlock {
    /// Band on the measured Poisson's ratio. The free surfaces of the lattice
    /// bias it at first order in the spacing: 0.0095 at nu = 0.4 on
    /// 50x25x25, i.e. about 0.47/n (measured, `cargo run --release -p
    /// nlbm-verify -- verify --case poisson-block`).
    fn nu_tol(f: Fidelity) -> (f64, &'static str) {
        match f {
            Fidelity::Quick => (0.01, "the issue's gate at quick size; the surface bias is ~0.47/n at nu = 0.4, 0.0095 at n = 50"),
            Fidelity::Standard => (0.008, "tighter at n = 64: the first-order surface bias predicts 0.0073 at nu = 0.4"),
            Fidelity::Paper => (0.005, "tighter at n = 100: the first-order surface bias predicts 0.0047 at nu = 0.4"),
        }
    }
}

impl VerifyCase for PoissonBlock {
    fn name(&self) -> &'static str {
        "poisson-block"
    }

    fn title(&self) -> &'static str {
        "Poisson block: Poisson's ratio sweep and FEM comparison"
    }

    fn paper(&self) -> &'static str {
        "Section 3.1, Figs. 7 and 8"
    }

    fn run(&self, ctx: &mut Context) -> Result<(), String> {
        ctx.choices(block::choices(false));
        ctx.choices(block::solver_choices(false, ctx.fidelity));
        let n = block::poisson_cells(ctx.fidelity);
        let (tol_nu, why_nu) = Self::nu_tol(ctx.fidelity);
        let mut sweep = Table::new(
            "nu_sweep",
            &[
                "nu_input",
                "nu_nlbm",
                "E_nlbm_over_E",
                "nu_classical",
                "E_classical_over_E",
                "nu_theory",
                "nu_classical_theory",
            ],
        );
        // the classical lattice ignores the nu asked for (its calibration
        // uses 1/4): one run stands for the whole sweep
        // the classical lattice has no tangential bonds: always stable
        let solver = Solver::bicgstab_multigrid(
            block::POISSON_STATIC_TOLERANCE,
            block::STATIC_MAX_ITERATIONS,
        );
        let classical = BlockScene {
            cells_x: n,
            nu: 0.2,
            support: roller_for(&solver),
            hole: None,
            bonds: BondModel::Classical,
        };
        let mut sp = classical.build().map_err(|e| e.to_string())?;
        let cl = match solve_elastic(
            ctx,
            &format!("classical {n}x{}x{}", n / 2, n / 2),
            &mut sp,
            &solver,
        )
        .0
        {
            Ok(_) => moduli(&sp.model, &sp.state)?,
            Err(_) => (f64::NAN, f64::NAN),
        };
        ctx.check(Check::near(
            "classical lattice nu (any input)",
            "-",
            cl.1,
            0.25,
            "central-force cubic lattice with kn1 = kn2 (Cauchy relation): 1/4",
            Tolerance::abs(tol_nu),
            why_nu,
        ));
        for nu in block::nu_sweep() {
            let solver = block::poisson_solver(nu);
            let scene = BlockScene {
                cells_x: n,
                nu,
                support: roller_for(&solver),
                hole: None,
                bonds: BondModel::Nlbm,
            };
            let mut sp = scene.build().map_err(|e| e.to_string())?;
            let quantity = format!("nu at input {nu:.2}");
            let (result, solver) =
                solve_elastic(ctx, &format!("NLBM nu={nu:.2}"), &mut sp, &solver);
            match result {
                Ok(_) => {
                    let (e, nu_read) = moduli(&sp.model, &sp.state)?;
                    sweep.push(vec![
                        nu,
                        nu_read,
                        e / block::YOUNGS_MODULUS,
                        cl.1,
                        cl.0 / block::YOUNGS_MODULUS,
                        nu,
                        0.25,
                    ]);
                    ctx.check(Check::near(
                        &quantity,
                        "-",
                        nu_read,
                        nu,
                        "input nu (uniaxial stress: -eps_lat/eps_xx = nu)",
                        Tolerance::abs(tol_nu),
                        why_nu,
                    ));
                }
                Err(err) => {
                    sweep.push(vec![
                        nu,
                        f64::NAN,
                        f64::NAN,
                        cl.1,
                        cl.0 / block::YOUNGS_MODULUS,
                        nu,
                        0.25,
                    ]);
                    ctx.check(Check::failed(
                        &quantity,
                        "-",
                        "input nu",
                        why_nu,
                        err.to_string(),
                    ));
                    ctx.note(format!(
                        "nu = {nu:.2}: {} failed ({err}). The paper's tangential form on a finite 3D \
                         lattice is unstable at its free edges for nu near 0.45 (it diverges for any fictitious \
                         density, so it is the lattice, not the solver): a measured gap, see the stability issue.",
                        solver.name()
                    ));
                }
            }
        }
        ctx.table(&sweep)?;
        let tbl = format!("{}/nu_sweep.csv", ctx.case());
        ctx.figure(Figure::Lines {
            file: format!("{}/fig7_poisson_ratio.png", ctx.case()),
            title: format!(
                "Fig. 7: measured against input Poisson's ratio ({n}x{}x{} block)",
                n / 2,
                n / 2
            ),
            x_label: "input Poisson's ratio [-]".into(),
            y_label: "measured Poisson's ratio [-]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series {
                    table: tbl.clone(),
                    x: "nu_input".into(),
                    y: "nu_theory".into(),
                    label: "theory".into(),
                    style: Style::Line,
                },
                Series {
                    table: tbl.clone(),
                    x: "nu_input".into(),
                    y: "nu_nlbm".into(),
                    label: "NLBM".into(),
                    style: Style::LinePoints,
                },
                Series {
                    table: tbl.clone(),
                    x: "nu_input".into(),
                    y: "nu_classical".into(),
                    label: "classical lattice".into(),
                    style: Style::LinePoints,
                },
            ],
        });

        // Fig. 8: the clamped block at nu = 0.15 against FEM
        let fem_x = point_field("poisson-block/centerline_x_clamped.csv")?;
        let fem_y = point_field("poisson-block/centerline_y_clamped.csv")?;
        let fem_m = point_field("poisson-block/midplane_clamped.csv")?;
        let scene = BlockScene {
            cells_x: n,
            nu: block::NU_FEM,
            support: Support::Clamped,
            hole: None,
            bonds: BondModel::Nlbm,
        };
        let mut sp = scene.build().map_err(|e| e.to_string())?;
        let run = solve_elastic(
            ctx,
            &format!("NLBM nu=0.15 clamped {n}x{}x{}", n / 2, n / 2),
            &mut sp,
            &block::poisson_solver(block::NU_FEM),
        )
        .0;
        let (m, s) = (&sp.model, &sp.state);
        let fem_tol = match ctx.fidelity {
            Fidelity::Quick => (0.03, "the issue's gate at quick size"),
            Fidelity::Standard => (0.03, "the quick gate (the clamp's half-cell offset and the surface softening are first order)"),
            Fidelity::Paper => (0.03, "the quick gate"),
        };
        let source = format!(
            "{} and {} ({})",
            fem_x.source, fem_y.source, fem_x.provenance
        );
        match run {
            Err(err) => ctx.check(Check::failed(
                "centre-line displacement, relative L2 vs FEM",
                "-",
                &source,
                fem_tol.1,
                err.to_string(),
            )),
            Ok(_) => {
                let lx = dense(fem_x.points.len(), &sample_at(m, s, &fem_x));
                let ly = dense(fem_y.points.len(), &sample_at(m, s, &fem_y));
                let mut a = Vec::new();
                let mut b = Vec::new();
                for (lat, fem) in [(&lx, &fem_x), (&ly, &fem_y)] {
                    for (k, u) in lat.iter().enumerate() {
                        if let Some(u) = u {
                            a.push(*u);
                            b.push(fem.u[k]);
                        }
                    }
                }
                let l2 = relative_l2(&a, &b);
                ctx.check(Check::below(
                    "centre-line displacement, relative L2 vs FEM",
                    "-",
                    l2,
                    fem_tol.0,
                    &source,
                    fem_tol.1,
                ));
                ctx.note(format!("Fig. 8 comparison at nu = 0.15, clamped: {} of {} centre-line points interpolated (the rest lie outside the hull of particle centres, within half a spacing of a face).", a.len(), fem_x.points.len() + fem_y.points.len()));
                ctx.table(&profile("centerline_x", 0, 0, &fem_x, &lx, "nlbm"))?;
                ctx.table(&profile("centerline_y", 1, 1, &fem_y, &ly, "nlbm"))?;
                let lm = dense(fem_m.points.len(), &sample_at(m, s, &fem_m));
                let mut mid = Table::new(
                    "midplane",
                    &[
                        "x_m",
                        "y_m",
                        "ux_fem_mm",
                        "ux_nlbm_mm",
                        "ux_diff_mm",
                        "uy_fem_mm",
                        "uy_nlbm_mm",
                    ],
                );
                for (k, p) in fem_m.points.iter().enumerate() {
                    let l = lm[k].unwrap_or([f64::NAN; 3]);
                    mid.push(vec![
                        p[0],
                        p[1],
                        1e3 * fem_m.u[k][0],
                        1e3 * l[0],
                        1e3 * (l[0] - fem_m.u[k][0]),
                        1e3 * fem_m.u[k][1],
                        1e3 * l[1],
                    ]);
                }
                ctx.table(&mid)?;
                let c = ctx.case().to_string();
                ctx.figure(Figure::Maps {
                    file: format!("{c}/fig8_ux_midplane.png"),
                    title: "Fig. 8: u_x on the mid-plane z = 0.5 m, nu = 0.15 (clamped x_min)"
                        .into(),
                    table: format!("{c}/midplane.csv"),
                    x: "x_m".into(),
                    y: "y_m".into(),
                    x_label: "x [m]".into(),
                    y_label: "y [m]".into(),
                    unit: "u_x [mm]".into(),
                    panels: vec![
                        Panel {
                            value: "ux_fem_mm".into(),
                            title: "FEM (scikit-fem, P2 tetrahedra)".into(),
                        },
                        Panel {
                            value: "ux_nlbm_mm".into(),
                            title: format!("NLBM {n}x{}x{}", n / 2, n / 2),
                        },
                    ],
                });
                ctx.figure(Figure::Lines {
                    file: format!("{c}/fig8_centerlines.png"),
                    title: "Fig. 8: centre-line displacements, nu = 0.15 (clamped x_min)".into(),
                    x_label: "position along the line [m]".into(),
                    y_label: "displacement [mm]".into(),
                    log_x: false,
                    log_y: false,
                    series: vec![
                        Series {
                            table: format!("{c}/centerline_x.csv"),
                            x: "x_m".into(),
                            y: "ux_fem_mm".into(),
                            label: "u_x on y=z=0.5, FEM".into(),
                            style: Style::Line,
                        },
                        Series {
                            table: format!("{c}/centerline_x.csv"),
                            x: "x_m".into(),
                            y: "ux_nlbm_mm".into(),
                            label: "u_x on y=z=0.5, NLBM".into(),
                            style: Style::Points,
                        },
                        Series {
                            table: format!("{c}/centerline_y.csv"),
                            x: "y_m".into(),
                            y: "uy_fem_mm".into(),
                            label: "u_y on x=1, z=0.5, FEM".into(),
                            style: Style::Line,
                        },
                        Series {
                            table: format!("{c}/centerline_y.csv"),
                            x: "y_m".into(),
                            y: "uy_nlbm_mm".into(),
                            label: "u_y on x=1, z=0.5, NLBM".into(),
                            style: Style::Points,
                        },
                    ],
                });
                ctx.vtu(
                    "nu015_clamped",
                    m,
                    s,
                    &elastic(block::NU_FEM),
                    Section::Solid,
                )?;
            }
        }
        Ok(())
    }
}

/// The block with a hole: displacements along the centre lines against FEM
/// at several lattice spacings (Fig. 9) and the displacement field (Fig. 10).
pub struct BlockWithHole;

impl BlockWithHole {
    /// Bound on the finest spacing's centre-line error. Measured on the
    /// front (`reports/solvers/hole_pareto.csv`): 19.6, 12.0, 8.6, 6.7, 5.5,
    /// 4.1, 3.2, 2.5, 2.0 % at 16, 24, 32, 40, 48, 64, 80, 104, 128 cells
    /// along x, order about 1.1 (free surfaces of the block and the hole
    /// soften a coarse lattice at first order, and the clamped layer sits
    /// half a cell inside the FEM's clamped face). The bounds sit about a
    /// fifth above the measured value, so a regression of the model or the
    /// solver shows.
    fn tol(f: Fidelity) -> (f64, &'static str) {
        match f {
            Fidelity::Quick => (0.05, "measured 4.1 % at 64x32x32 on a first-order trend (19.6 .. 2.0 % at 16..128 cells); 5 % flags a loss of that trend"),
            Fidelity::Standard => (0.03, "measured 2.5 % at 104x52x52 on the same trend; 3 % flags a loss of it"),
            Fidelity::Paper => (0.024, "measured 2.0 % at 128x64x64 on the same trend; 2.4 % flags a loss of it"),
        }
    }
}

impl VerifyCase for BlockWithHole {
    fn name(&self) -> &'static str {
        "block-hole"
    }

    fn title(&self) -> &'static str {
        "Block with a hole: convergence against FEM"
    }

    fn paper(&self) -> &'static str {
        "Section 3.1, Figs. 9 and 10"
    }

    fn run(&self, ctx: &mut Context) -> Result<(), String> {
        ctx.choices(block::choices(true));
        ctx.choices(block::solver_choices(true, ctx.fidelity));
        let cells = block::hole_cells(ctx.fidelity);
        let solver = block::hole_solver();
        let square = Study::run(ctx, Hole::Square, cells, "block-hole", "", &solver)?;
        let c = ctx.case().to_string();
        let ratio = square
            .errs
            .windows(2)
            .map(|w| w[1] / w[0])
            .fold(f64::NAN, f64::max);
        ctx.check(Check::below(
            "largest error ratio between successive spacings",
            "-",
            ratio,
            1.0,
            &square.source,
            "the error must fall monotonically as the lattice is refined",
        ));
        let (tol, why) = Self::tol(ctx.fidelity);
        ctx.check(Check::below(
            "centre-line error at the finest spacing, relative L2 vs FEM",
            "-",
            square.errs.last().copied().unwrap_or(f64::NAN),
            tol,
            &square.source,
            why,
        ));
        let order = observed_order(&square.spacings, &square.errs);
        ctx.note(format!(
            "Observed order of convergence (least-squares slope of log error against log spacing over {} spacings): {order:.2}.",
            square.errs.len()
        ));
        square.figures(ctx)?;
        solver_check(ctx)?;
        // the open choice of Fig. 6b: the same study with a cylindrical hole
        let cyl = Study::run(
            ctx,
            Hole::Cylinder,
            &[20, 24, 30, 40],
            "block-cylinder-hole",
            "cylinder_",
            &solver,
        )?;
        ctx.note(format!(
            "Hole-shape sensitivity (no gate): with a cylindrical hole of radius {} m the centre-line errors at {:?} cells are {:?} %; the staircase circle's removed area swings with the spacing, so its convergence is not monotone.",
            block::CYLINDER_RADIUS,
            cyl.cells,
            cyl.errs.iter().map(|e| (1e3 * e).round() / 10.0).collect::<Vec<_>>()
        ));
        ctx.figure(Figure::Lines {
            file: format!("{c}/hole_shape_sensitivity.png"),
            title: "Centre-line error against FEM: square hole (exact on the lattice) and cylinder (staircase)".into(),
            x_label: "lattice spacing 2R [m]".into(),
            y_label: "relative L2 error [-]".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series { table: format!("{c}/convergence.csv"), x: "spacing_m".into(), y: "err".into(), label: "square hole".into(), style: Style::LinePoints },
                Series { table: format!("{c}/cylinder_convergence.csv"), x: "spacing_m".into(), y: "err".into(), label: "cylindrical hole".into(), style: Style::LinePoints },
            ],
        });
        Ok(())
    }
}

/// A convergence study of the block with a hole against FEM.
struct Study {
    solver: String,
    cells: Vec<usize>,
    spacings: Vec<f64>,
    errs: Vec<f64>,
    source: String,
    prefix: String,
    fem: [PointField; 3],
    runs: Vec<(usize, Model<3>, State<3>)>,
    lat_x: Vec<Vec<Option<[f64; 3]>>>,
    lat_y: Vec<Vec<Option<[f64; 3]>>>,
}

impl Study {
    fn run(
        ctx: &mut Context,
        hole: Hole,
        cells: &[usize],
        dataset: &str,
        prefix: &str,
        solver: &Solver,
    ) -> Result<Self, String> {
        let fem_x = point_field(&format!("{dataset}/centerline_x_clamped.csv"))?;
        let fem_y = point_field(&format!("{dataset}/centerline_y_clamped.csv"))?;
        let fem_m = point_field(&format!("{dataset}/midplane_clamped.csv"))?;
        let source = format!(
            "{} and {} ({})",
            fem_x.source, fem_y.source, fem_x.provenance
        );
        let mut runs = Vec::new();
        let mut timing = Vec::new();
        for &n in cells {
            let scene = BlockScene {
                cells_x: n,
                nu: block::NU_HOLE,
                support: Support::Clamped,
                hole: Some(hole),
                bonds: BondModel::Nlbm,
            };
            let mut sp = scene.build().map_err(|e| e.to_string())?;
            let t = std::time::Instant::now();
            let label = format!(
                "{prefix}NLBM {n}x{}x{} (2R = {:.4} m)",
                n / 2,
                n / 2,
                scene.spacing()
            );
            match solve_elastic(ctx, &label, &mut sp, solver).0 {
                Ok(info) => {
                    timing.push((t.elapsed().as_secs_f64(), info.iterations));
                    runs.push((n, sp.model, sp.state));
                }
                Err(err) => ctx.check(Check::failed(
                    &format!("{prefix}run at {n} cells"),
                    "-",
                    &source,
                    "every spacing must converge",
                    err.to_string(),
                )),
            }
        }
        // compare on the points every run can interpolate, so the errors are
        // of the same thing
        let lat_x: Vec<_> = runs
            .iter()
            .map(|(_, m, s)| dense(fem_x.points.len(), &sample_at(m, s, &fem_x)))
            .collect();
        let lat_y: Vec<_> = runs
            .iter()
            .map(|(_, m, s)| dense(fem_y.points.len(), &sample_at(m, s, &fem_y)))
            .collect();
        let common = |lat: &[Vec<Option<[f64; 3]>>], len: usize| -> Vec<usize> {
            (0..len)
                .filter(|&k| lat.iter().all(|l| l[k].is_some()))
                .collect()
        };
        let cx = common(&lat_x, fem_x.points.len());
        let cy = common(&lat_y, fem_y.points.len());
        ctx.note(format!(
            "{}Errors are relative L2 norms of the displacement vector on the {} + {} centre-line points that every spacing can interpolate (of {} + {}): points within half a spacing of a face or next to a missing particle are left out.",
            if prefix.is_empty() { "" } else { "Cylindrical hole: " },
            cx.len(), cy.len(), fem_x.points.len(), fem_y.points.len()
        ));
        let mut conv = Table::new(
            &format!("{prefix}convergence"),
            &[
                "cells_x",
                "spacing_m",
                "particles",
                "err_x_line",
                "err_y_line",
                "err",
                "wall_s",
                "iterations",
            ],
        );
        let mut errs = Vec::new();
        let mut spacings = Vec::new();
        for (k, (n, m, _)) in runs.iter().enumerate() {
            let ex = l2_on(&cx, &lat_x[k], &fem_x);
            let ey = l2_on(&cy, &lat_y[k], &fem_y);
            let mut a = Vec::new();
            let mut b = Vec::new();
            for &i in &cx {
                a.extend(lat_x[k][i]);
                b.push(fem_x.u[i]);
            }
            for &i in &cy {
                a.extend(lat_y[k][i]);
                b.push(fem_y.u[i]);
            }
            let e = relative_l2(&a, &b);
            errs.push(e);
            spacings.push(m.lattice.spacing());
            conv.push(vec![
                *n as f64,
                m.lattice.spacing(),
                m.len() as f64,
                ex,
                ey,
                e,
                timing[k].0,
                timing[k].1 as f64,
            ]);
        }
        ctx.table(&conv)?;
        Ok(Self {
            solver: solver.name(),
            cells: runs.iter().map(|r| r.0).collect(),
            spacings,
            errs,
            source,
            prefix: prefix.into(),
            fem: [fem_x, fem_y, fem_m],
            runs,
            lat_x,
            lat_y,
        })
    }

    /// Figs. 9 and 10, error against particles and wall time, and the VTK
    /// file of the finest run.
    fn figures(&self, ctx: &mut Context) -> Result<(), String> {
        let c = ctx.case().to_string();
        let p = &self.prefix;
        let [fem_x, fem_y, fem_m] = &self.fem;
        let mut px = Table::new(&format!("{p}profile_x"), &["x_m", "ux_fem_mm"]);
        let mut py = Table::new(&format!("{p}profile_y"), &["y_m", "uy_fem_mm"]);
        for (n, ..) in &self.runs {
            px.columns.push(format!("ux_n{n}_mm"));
            py.columns.push(format!("uy_n{n}_mm"));
        }
        for (i, pt) in fem_x.points.iter().enumerate() {
            let mut row = vec![pt[0], 1e3 * fem_x.u[i][0]];
            row.extend(
                self.lat_x
                    .iter()
                    .map(|l| l[i].map(|u| 1e3 * u[0]).unwrap_or(f64::NAN)),
            );
            px.push(row);
        }
        for (i, pt) in fem_y.points.iter().enumerate() {
            let mut row = vec![pt[1], 1e3 * fem_y.u[i][1]];
            row.extend(
                self.lat_y
                    .iter()
                    .map(|l| l[i].map(|u| 1e3 * u[1]).unwrap_or(f64::NAN)),
            );
            py.push(row);
        }
        ctx.table(&px)?;
        ctx.table(&py)?;
        for (table, s, comp, line) in [
            ("profile_x", "x", "ux", "y = z = 0.5 m"),
            ("profile_y", "y", "uy", "x = 1 m, z = 0.5 m"),
        ] {
            let mut series = vec![Series {
                table: format!("{c}/{p}{table}.csv"),
                x: format!("{s}_m"),
                y: format!("{comp}_fem_mm"),
                label: "FEM".into(),
                style: Style::Line,
            }];
            for (n, ..) in &self.runs {
                series.push(Series {
                    table: format!("{c}/{p}{table}.csv"),
                    x: format!("{s}_m"),
                    y: format!("{comp}_n{n}_mm"),
                    label: format!("NLBM {n}x{}x{}", n / 2, n / 2),
                    style: Style::Points,
                });
            }
            ctx.figure(Figure::Lines {
                file: format!("{c}/{p}fig9_{comp}.png"),
                title: format!("Fig. 9: {comp} along {line}"),
                x_label: format!("{s} [m]"),
                y_label: format!("{comp} [mm]"),
                log_x: false,
                log_y: false,
                series,
            });
        }
        for (x, label, file) in [
            ("particles", "particles [-]", "error_vs_particles"),
            ("wall_s", "wall time of the solve [s]", "error_vs_time"),
        ] {
            ctx.figure(Figure::Lines {
                file: format!("{c}/{p}{file}.png"),
                title: format!(
                    "Centre-line error against FEM vs {}",
                    if x == "wall_s" {
                        "wall time"
                    } else {
                        "number of particles"
                    }
                ),
                x_label: label.into(),
                y_label: "relative L2 error [-]".into(),
                log_x: true,
                log_y: true,
                series: vec![Series {
                    table: format!("{c}/{p}convergence.csv"),
                    x: x.into(),
                    y: "err".into(),
                    label: format!("NLBM, {}", self.solver),
                    style: Style::LinePoints,
                }],
            });
        }
        if let Some((n, m, s)) = self.runs.last() {
            let lm = dense(fem_m.points.len(), &sample_at(m, s, fem_m));
            let mut mid = Table::new(
                &format!("{p}midplane"),
                &[
                    "x_m",
                    "y_m",
                    "ux_fem_mm",
                    "ux_nlbm_mm",
                    "uy_fem_mm",
                    "uy_nlbm_mm",
                ],
            );
            for (k, pt) in fem_m.points.iter().enumerate() {
                let l = lm[k].unwrap_or([f64::NAN; 3]);
                mid.push(vec![
                    pt[0],
                    pt[1],
                    1e3 * fem_m.u[k][0],
                    1e3 * l[0],
                    1e3 * fem_m.u[k][1],
                    1e3 * l[1],
                ]);
            }
            ctx.table(&mid)?;
            for (comp, unit) in [("ux", "u_x [mm]"), ("uy", "u_y [mm]")] {
                ctx.figure(Figure::Maps {
                    file: format!("{c}/{p}fig10_{comp}_midplane.png"),
                    title: format!("Fig. 10: {comp} on the mid-plane z = 0.5 m, nu = 0.2"),
                    table: format!("{c}/{p}midplane.csv"),
                    x: "x_m".into(),
                    y: "y_m".into(),
                    x_label: "x [m]".into(),
                    y_label: "y [m]".into(),
                    unit: unit.into(),
                    panels: vec![
                        Panel {
                            value: format!("{comp}_fem_mm"),
                            title: "FEM (scikit-fem, P2 tetrahedra)".into(),
                        },
                        Panel {
                            value: format!("{comp}_nlbm_mm"),
                            title: format!("NLBM {n}x{}x{}", n / 2, n / 2),
                        },
                    ],
                });
            }
            ctx.vtu(
                &format!("{p}hole_n{n}"),
                m,
                s,
                &elastic(block::NU_HOLE),
                Section::Solid,
            )?;
        }
        Ok(())
    }
}

/// The paper's method against the static solve of the same system: the
/// block with a hole at [`block::SOLVER_CHECK_CELLS`] by ADR (the paper's
/// tolerance) and by BiCGSTAB + MG to a tight tolerance; the displacements
/// must agree to what ADR's tolerance leaves.
fn solver_check(ctx: &mut Context) -> Result<(), String> {
    let n = block::SOLVER_CHECK_CELLS;
    let scene = BlockScene {
        cells_x: n,
        nu: block::NU_HOLE,
        support: Support::Clamped,
        hole: Some(Hole::Square),
        bonds: BondModel::Nlbm,
    };
    let built = scene.build().map_err(|e| e.to_string())?;
    let adr = Solver::relaxation(block::ADR_TOLERANCE, block::ADR_MAX_STEPS);
    let exact =
        Solver::bicgstab_multigrid(block::SOLVER_CHECK_TOLERANCE, block::STATIC_MAX_ITERATIONS);
    let mut table = Table::new(
        "solver_check",
        &[
            "cells_x",
            "particles",
            "adr_steps",
            "adr_wall_s",
            "static_iterations",
            "static_wall_s",
            "max_rel_diff",
            "l2_rel_diff",
        ],
    );
    let mut runs = Vec::new();
    for solver in [&adr, &exact] {
        let mut sp = built.clone();
        let label = format!("solver check {n}x{}x{}, {}", n / 2, n / 2, solver.name());
        let r = ctx.run(&label, &mut sp, solver);
        runs.push((r, ctx.last_run_seconds(), sp.state));
    }
    let m = &built.model;
    let quantity = "ADR against the static solve, max |u_ADR - u_static| / max |u_static|";
    let why = "ADR stops at relative residual 1e-8, which leaves a displacement error of 2.7e-8 to 7.1e-8 (relative L2) against the exact lattice solution on blocks of 1,024-250,000 particles (reports/solvers/report.md); 1e-6 (max norm) is the gate of ADR against sparse LU in nlbm-core/tests/direct.rs";
    let source = format!("{} of the same system", exact.name());
    match (&runs[0], &runs[1]) {
        ((Ok(a), ta, sa), (Ok(b), tb, sb)) => {
            let umax = sb.u.iter().flatten().fold(0.0_f64, |x, c| x.max(c.abs()));
            let dmax =
                sa.u.iter()
                    .zip(&sb.u)
                    .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
                    .fold(0.0_f64, f64::max);
            let l2 = relative_l2(&sa.u, &sb.u);
            table.push(vec![
                n as f64,
                m.len() as f64,
                a.iterations as f64,
                *ta,
                b.iterations as f64,
                *tb,
                dmax / umax,
                l2,
            ]);
            ctx.check(Check::below(quantity, "-", dmax / umax, 1e-6, &source, why));
            ctx.note(format!(
                "Solver check at {n}x{}x{}: ADR to {:e} ({} steps, {ta:.2} s) and {} ({} iterations, {tb:.2} s) give displacements that differ by {:.1e} (max norm, relative) and {:.1e} (relative L2): the static solve of the paper's form is the paper's method's answer to the round-off of ADR's tolerance.",
                n / 2,
                n / 2,
                block::ADR_TOLERANCE,
                a.iterations,
                exact.name(),
                b.iterations,
                dmax / umax,
                l2
            ));
        }
        ((ra, ..), (rb, ..)) => {
            let err = [ra.as_ref().err(), rb.as_ref().err()]
                .into_iter()
                .flatten()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; ");
            ctx.check(Check::failed(quantity, "-", &source, why, err));
        }
    }
    ctx.table(&table)?;
    Ok(())
}
