//! The 3D elastic blocks (paper Section 3.1): the Poisson's ratio sweep and
//! FEM comparison of the intact block (Figs. 7, 8), and the convergence of
//! the block with a hole against FEM (Figs. 9, 10).

use super::VerifyCase;
use crate::compare::{observed_order, relative_l2, Bound, Check, Gate, KnownGap, Tolerance};
use crate::context::Context;
use crate::error::Error;
use crate::io::Table;
use crate::plot::{Figure, Panel, Series, Style};
use crate::reference::{point_field, PointField};
use crate::sample::interpolate;
use nlbm_cases::block::{self, BlockScene, Hole, Support};
use nlbm_cases::solver::{Solved, Solver, SolverError};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::analysis::affine_gradient;
use nlbm_core::material::{Elastic, Section};
use nlbm_core::prelude::*;

// ---- Gates -----------------------------------------------------------------
//
// quantity | unit | reference (source) | tolerance | reason, per fidelity where
// the tolerance follows the resolution (quick, standard, paper).

/// Why the band on the measured Poisson's ratio is what it is at each
/// fidelity. The free surfaces of the lattice bias it at first order in the
/// spacing: 0.0095 at nu = 0.4 on 50x25x25, i.e. about 0.47/n (measured,
/// `cargo run --release -p nlbm-verify -- verify --case poisson-block`).
const NU_REASONS: [&str; 3] = [
    "the acceptance gate at quick size; the surface bias is ~0.47/n at nu = 0.4, 0.0095 at n = 50",
    "tighter at n = 64: the first-order surface bias predicts 0.0073 at nu = 0.4",
    "tighter at n = 100: the first-order surface bias predicts 0.0047 at nu = 0.4",
];
/// The band on the measured Poisson's ratio at each fidelity [-].
const NU_BANDS: [f64; 3] = [0.01, 0.008, 0.005];

const fn nu_gate(quantity: &'static str, source: &'static str, of: Option<f64>, f: usize) -> Gate {
    Gate {
        quantity,
        unit: "-",
        source,
        bound: Bound::Near {
            of,
            tol: Tolerance::abs(NU_BANDS[f]),
        },
        reason: NU_REASONS[f],
    }
}

/// The classical (central-force) lattice's Poisson's ratio, whatever the
/// input: the Cauchy relation's 1/4.
const CLASSICAL_NU: [Gate; 3] = [classical_gate(0), classical_gate(1), classical_gate(2)];

const fn classical_gate(f: usize) -> Gate {
    nu_gate(
        "classical lattice nu (any input)",
        "central-force cubic lattice with kn1 = kn2 (Cauchy relation): 1/4",
        Some(0.25),
        f,
    )
}
/// The NLBM's measured Poisson's ratio against the input (Fig. 7).
const NU_AT_INPUT: [Gate; 3] = [input_gate(0), input_gate(1), input_gate(2)];

const fn input_gate(f: usize) -> Gate {
    nu_gate(
        "nu at input {}",
        "input nu (uniaxial stress: -eps_lat/eps_xx = nu)",
        None,
        f,
    )
}
/// Fig. 8: the clamped block at nu = 0.15 against FEM, relative L2 of the
/// displacement on the centre lines (the source: the FEM files).
const CENTRE_LINES_VS_FEM: [Gate; 3] = [
    fem_gate("the acceptance gate at quick size"),
    fem_gate(
        "the quick gate (the clamp's half-cell offset and the surface softening are first order)",
    ),
    fem_gate("the quick gate"),
];
/// Bound of [`CENTRE_LINES_VS_FEM`] [-].
const FEM_BOUND: f64 = 0.03;

const fn fem_gate(reason: &'static str) -> Gate {
    Gate {
        quantity: "centre-line displacement, relative L2 vs FEM",
        unit: "-",
        source: "reference-data/poisson-block (FEM)",
        bound: Bound::Below(FEM_BOUND),
        reason,
    }
}

/// The block with a hole: the centre-line error falls monotonically as the
/// lattice is refined (the source: the FEM files).
const MONOTONE: Gate = Gate {
    quantity: "largest error ratio between successive spacings",
    unit: "-",
    source: "reference-data/block-hole (FEM)",
    bound: Bound::Below(1.0),
    reason: "the error must fall monotonically as the lattice is refined",
};
/// The block with a hole: the centre-line error at the finest spacing of
/// each fidelity. Measured on the front (`reports/solvers/hole_pareto.csv`):
/// 19.6, 12.0, 8.6, 6.7, 5.5, 4.1, 3.2, 2.5, 2.0 % at 16, 24, 32, 40, 48,
/// 64, 80, 104, 128 cells along x, order about 1.1 (free surfaces of the
/// block and the hole soften a coarse lattice at first order, and the
/// clamped layer sits half a cell inside the FEM's clamped face). The
/// bounds sit about a fifth above the measured value, so a regression of
/// the model or the solver shows.
const FINEST_ERROR: [Gate; 3] = [
    finest_gate(0.05, "measured 4.1 % at 64x32x32 on a first-order trend (19.6 .. 2.0 % at 16..128 cells); 5 % flags a loss of that trend"),
    finest_gate(0.03, "measured 2.5 % at 104x52x52 on the same trend; 3 % flags a loss of it"),
    finest_gate(0.024, "measured 2.0 % at 128x64x64 on the same trend; 2.4 % flags a loss of it"),
];

const fn finest_gate(bound: f64, reason: &'static str) -> Gate {
    Gate {
        quantity: "centre-line error at the finest spacing, relative L2 vs FEM",
        unit: "-",
        source: "reference-data/block-hole (FEM)",
        bound: Bound::Below(bound),
        reason,
    }
}

/// Why a run of a convergence study that gives no result fails its
/// study (recorded as a failed check on that run).
const EVERY_SPACING_CONVERGES: &str = "every spacing must converge";
/// The paper's method against the static solve of the same system (the
/// source: the static solve).
const ADR_VS_STATIC: Gate = Gate {
    quantity: "ADR against the static solve, max |u_ADR - u_static| / max |u_static|",
    unit: "-",
    source: "the static solve of the same system",
    bound: Bound::Below(1e-6),
    reason: "ADR stops at relative residual 1e-8, which leaves a displacement error of 2.7e-8 to 7.1e-8 (relative L2) against the exact lattice solution on blocks of 1,024-250,000 particles (reports/solvers/report.md); 1e-6 (max norm) is the gate of ADR against sparse LU in nlbm-core/tests/direct.rs",
};

/// The gates the model misses ([`KnownGap`]): the top of the Poisson's
/// ratio sweep. The runs at nu = 0.45 diverge at a free corner of the
/// block at every fidelity: quick at ADR step 155 at [1.94, 0.98, 0.98] m
/// (`cargo run --release -p nlbm-verify -- verify`), standard at step 157
/// at [1.95, 0.98, 0.02] m, paper at step 161 at [1.97, 0.01, 0.99] m
/// (`reports/{standard,paper}/results.json`).
const KNOWN_GAPS: &[KnownGap] = &[KnownGap {
    quantity: "nu at input 0.45",
    fidelities: &[Fidelity::Quick, Fidelity::Standard, Fidelity::Paper],
    reason: "the paper's tangential form is unstable on finite 3D bodies with free surfaces \
             above nu of about 0.39-0.43 (thin plates 0.39, bars 0.40, cubes 0.431; the \
             infinite lattice is stable): the run diverges at the block's free edges for any \
             fictitious density, so it is the lattice, not the solver",
    documented: "docs/valid-ranges.md \"Poisson's ratio: calibration and stability\" (3D, paper \
                 form); nlbm_core::stability::validity \
                 (FINITE_3D_UPPER = 0.39, warned by check_poisson_ratio)",
}];

// ---- Runs, measurements, checks, figures ------------------------------------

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
fn moduli(model: &Model<3>, state: &State<3>) -> Result<(f64, f64), Error> {
    let g = affine_gradient(&model.lattice, &state.u, &block::central_region())?;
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

    fn known_gaps(&self) -> &'static [KnownGap] {
        KNOWN_GAPS
    }

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        ctx.choices(block::choices(false));
        ctx.choices(block::solver_choices(false, ctx.fidelity));
        let n = block::poisson_cells(ctx.fidelity);
        let classical = classical_run(ctx, n)?;
        nu_sweep(ctx, n, classical)?;
        fem_comparison(ctx, n)
    }
}

/// The intact block at `n` cells along x.
fn intact(n: usize, nu: f64, support: Support, bonds: BondModel) -> BlockScene {
    BlockScene {
        cells_x: n,
        nu,
        support,
        hole: None,
        bonds,
    }
}

/// The classical lattice ignores the nu asked for (its calibration uses
/// 1/4; it has no tangential bonds: always stable): one run stands for the
/// whole sweep. Returns its apparent `(E, nu)` (NaN when the run failed).
fn classical_run(ctx: &mut Context, n: usize) -> Result<(f64, f64), Error> {
    let solver = Solver::bicgstab_multigrid(
        block::POISSON_STATIC_TOLERANCE,
        block::STATIC_MAX_ITERATIONS,
    );
    let mut sp = intact(n, 0.2, roller_for(&solver), BondModel::Classical).build()?;
    let label = format!("classical {n}x{}x{}", n / 2, n / 2);
    let cl = match solve_elastic(ctx, &label, &mut sp, &solver).0 {
        Ok(_) => moduli(&sp.model, &sp.state)?,
        Err(_) => (f64::NAN, f64::NAN),
    };
    ctx.check(CLASSICAL_NU[ctx.fidelity.index()].check("", cl.1));
    Ok(cl)
}

/// Fig. 7: the NLBM's measured nu at every input of the sweep, beside the
/// classical lattice's `classical` `(E, nu)` and theory.
fn nu_sweep(ctx: &mut Context, n: usize, classical: (f64, f64)) -> Result<(), Error> {
    let gate = NU_AT_INPUT[ctx.fidelity.index()];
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
    let (e_cl, nu_cl) = (classical.0 / block::YOUNGS_MODULUS, classical.1);
    for nu in block::nu_sweep() {
        let solver = block::poisson_solver(nu);
        let mut sp = intact(n, nu, roller_for(&solver), BondModel::Nlbm).build()?;
        let at = format!("{nu:.2}");
        let (result, solver) = solve_elastic(ctx, &format!("NLBM nu={at}"), &mut sp, &solver);
        match result {
            Ok(_) => {
                let (e, nu_read) = moduli(&sp.model, &sp.state)?;
                let e = e / block::YOUNGS_MODULUS;
                sweep.push(vec![nu, nu_read, e, nu_cl, e_cl, nu, 0.25]);
                ctx.check(gate.check_against(&at, nu_read, nu));
            }
            Err(err) => {
                sweep.push(vec![nu, f64::NAN, f64::NAN, nu_cl, e_cl, nu, 0.25]);
                ctx.check(gate.failed(&at, err.to_string()).sourced("input nu"));
                ctx.note(format!(
                    "nu = {at}: {} failed ({err}). The paper's tangential form on a finite 3D \
                     lattice is unstable at its free edges for nu near 0.45 (it diverges for any fictitious \
                     density, so it is the lattice, not the solver): a measured gap, see docs/valid-ranges.md (Poisson's ratio: calibration and stability).",
                    solver.name()
                ));
            }
        }
    }
    ctx.table(&sweep)?;
    fig7(ctx, n);
    Ok(())
}

fn fig7(ctx: &mut Context, n: usize) {
    let tbl = format!("{}/nu_sweep.csv", ctx.case());
    let series = [
        ("nu_theory", "theory", Style::Line),
        ("nu_nlbm", "NLBM", Style::LinePoints),
        ("nu_classical", "classical lattice", Style::LinePoints),
    ]
    .map(|(y, label, style)| Series {
        table: tbl.clone(),
        x: "nu_input".into(),
        y: y.into(),
        label: label.into(),
        style,
    });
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
        series: series.to_vec(),
    });
}

/// Fig. 8: the clamped block at nu = 0.15 against FEM.
fn fem_comparison(ctx: &mut Context, n: usize) -> Result<(), Error> {
    let fem = [
        point_field("poisson-block/centerline_x_clamped.csv")?,
        point_field("poisson-block/centerline_y_clamped.csv")?,
        point_field("poisson-block/midplane_clamped.csv")?,
    ];
    let mut sp = intact(n, block::NU_FEM, Support::Clamped, BondModel::Nlbm).build()?;
    let run = solve_elastic(
        ctx,
        &format!("NLBM nu=0.15 clamped {n}x{}x{}", n / 2, n / 2),
        &mut sp,
        &block::poisson_solver(block::NU_FEM),
    )
    .0;
    let gate = CENTRE_LINES_VS_FEM[ctx.fidelity.index()];
    let source = format!(
        "{} and {} ({})",
        fem[0].source, fem[1].source, fem[0].provenance
    );
    if let Err(err) = run {
        ctx.check(gate.failed("", err.to_string()).sourced(&source));
        return Ok(());
    }
    let [fem_x, fem_y, fem_m] = &fem;
    let lx = dense(fem_x.points.len(), &sample_at(&sp.model, &sp.state, fem_x));
    let ly = dense(fem_y.points.len(), &sample_at(&sp.model, &sp.state, fem_y));
    let mut a = Vec::new();
    let mut b = Vec::new();
    for (lat, fem) in [(&lx, fem_x), (&ly, fem_y)] {
        for (k, u) in lat.iter().enumerate() {
            if let Some(u) = u {
                a.push(*u);
                b.push(fem.u[k]);
            }
        }
    }
    ctx.check(gate.check("", relative_l2(&a, &b)).sourced(&source));
    ctx.note(format!("Fig. 8 comparison at nu = 0.15, clamped: {} of {} centre-line points interpolated (the rest lie outside the hull of particle centres, within half a spacing of a face).", a.len(), fem_x.points.len() + fem_y.points.len()));
    ctx.table(&profile("centerline_x", 0, 0, fem_x, &lx, "nlbm"))?;
    ctx.table(&profile("centerline_y", 1, 1, fem_y, &ly, "nlbm"))?;
    let lm = dense(fem_m.points.len(), &sample_at(&sp.model, &sp.state, fem_m));
    ctx.table(&midplane_table("midplane", fem_m, &lm, true))?;
    fig8(ctx, n);
    ctx.vtu(
        "nu015_clamped",
        &sp.model,
        &sp.state,
        &elastic(block::NU_FEM),
        Section::Solid,
    )
}

/// The mid-plane table: FEM and lattice `u_x`, `u_y` [mm] at the FEM's
/// points (with the `u_x` difference when `diff`).
fn midplane_table(name: &str, fem: &PointField, lat: &[Option<[f64; 3]>], diff: bool) -> Table {
    let mut cols = vec!["x_m", "y_m", "ux_fem_mm", "ux_nlbm_mm"];
    if diff {
        cols.push("ux_diff_mm");
    }
    cols.extend(["uy_fem_mm", "uy_nlbm_mm"]);
    let mut t = Table::new(name, &cols);
    for (k, p) in fem.points.iter().enumerate() {
        let l = lat[k].unwrap_or([f64::NAN; 3]);
        let mut row = vec![p[0], p[1], 1e3 * fem.u[k][0], 1e3 * l[0]];
        if diff {
            row.push(1e3 * (l[0] - fem.u[k][0]));
        }
        row.extend([1e3 * fem.u[k][1], 1e3 * l[1]]);
        t.push(row);
    }
    t
}

/// A map of the mid-plane table's `comp` (`ux`, `uy`): FEM beside NLBM.
fn midplane_map(
    file: String,
    title: String,
    table: String,
    comp: &str,
    unit: &str,
    nlbm: String,
) -> Figure {
    Figure::Maps {
        file,
        title,
        table,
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
                title: nlbm,
            },
        ],
    }
}

fn fig8(ctx: &mut Context, n: usize) {
    let c = ctx.case().to_string();
    ctx.figure(midplane_map(
        format!("{c}/fig8_ux_midplane.png"),
        "Fig. 8: u_x on the mid-plane z = 0.5 m, nu = 0.15 (clamped x_min)".into(),
        format!("{c}/midplane.csv"),
        "ux",
        "u_x [mm]",
        format!("NLBM {n}x{}x{}", n / 2, n / 2),
    ));
    let series = [
        (
            "centerline_x",
            "x_m",
            "ux_fem_mm",
            "u_x on y=z=0.5, FEM",
            Style::Line,
        ),
        (
            "centerline_x",
            "x_m",
            "ux_nlbm_mm",
            "u_x on y=z=0.5, NLBM",
            Style::Points,
        ),
        (
            "centerline_y",
            "y_m",
            "uy_fem_mm",
            "u_y on x=1, z=0.5, FEM",
            Style::Line,
        ),
        (
            "centerline_y",
            "y_m",
            "uy_nlbm_mm",
            "u_y on x=1, z=0.5, NLBM",
            Style::Points,
        ),
    ]
    .map(|(t, x, y, label, style)| Series {
        table: format!("{c}/{t}.csv"),
        x: x.into(),
        y: y.into(),
        label: label.into(),
        style,
    });
    ctx.figure(Figure::Lines {
        file: format!("{c}/fig8_centerlines.png"),
        title: "Fig. 8: centre-line displacements, nu = 0.15 (clamped x_min)".into(),
        x_label: "position along the line [m]".into(),
        y_label: "displacement [mm]".into(),
        log_x: false,
        log_y: false,
        series: series.to_vec(),
    });
}

/// The block with a hole: displacements along the centre lines against FEM
/// at several lattice spacings (Fig. 9) and the displacement field (Fig. 10).
pub struct BlockWithHole;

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

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        ctx.choices(block::choices(true));
        ctx.choices(block::solver_choices(true, ctx.fidelity));
        let solver = block::hole_solver();
        let square = Study::run(
            ctx,
            Hole::Square,
            block::hole_cells(ctx.fidelity),
            "block-hole",
            "",
            &solver,
        )?;
        check_convergence(ctx, &square);
        square.figures(ctx)?;
        solver_check(ctx)?;
        hole_shape(ctx, &solver)
    }
}

/// The square hole's convergence: monotone, and within its bound at the
/// finest spacing; the observed order.
fn check_convergence(ctx: &mut Context, square: &Study) {
    let ratio = square
        .errs
        .windows(2)
        .map(|w| w[1] / w[0])
        .fold(f64::NAN, f64::max);
    ctx.check(MONOTONE.check("", ratio).sourced(&square.source));
    let finest = square.errs.last().copied().unwrap_or(f64::NAN);
    let gate = FINEST_ERROR[ctx.fidelity.index()];
    ctx.check(gate.check("", finest).sourced(&square.source));
    let order = observed_order(&square.spacings, &square.errs);
    ctx.note(format!(
        "Observed order of convergence (least-squares slope of log error against log spacing over {} spacings): {order:.2}.",
        square.errs.len()
    ));
}

/// The open choice of Fig. 6b: the same study with a cylindrical hole.
fn hole_shape(ctx: &mut Context, solver: &Solver) -> Result<(), Error> {
    let cyl = Study::run(
        ctx,
        Hole::Cylinder,
        &[20, 24, 30, 40],
        "block-cylinder-hole",
        "cylinder_",
        solver,
    )?;
    ctx.note(format!(
        "Hole-shape sensitivity (no gate): with a cylindrical hole of radius {} m the centre-line errors at {:?} cells are {:?} %; the staircase circle's removed area swings with the spacing, so its convergence is not monotone.",
        block::CYLINDER_RADIUS,
        cyl.cells,
        cyl.errs.iter().map(|e| (1e3 * e).round() / 10.0).collect::<Vec<_>>()
    ));
    let c = ctx.case().to_string();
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

/// The lattice displacement on a FEM field's points, per run.
type Sampled = Vec<Vec<Option<[f64; 3]>>>;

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
    lat_x: Sampled,
    lat_y: Sampled,
}

impl Study {
    /// Solves the block with `hole` at every lattice of `cells` (FEM data
    /// set `dataset`, tables and figures named with `prefix`) and tabulates
    /// the centre-line errors.
    fn run(
        ctx: &mut Context,
        hole: Hole,
        cells: &[usize],
        dataset: &str,
        prefix: &str,
        solver: &Solver,
    ) -> Result<Self, Error> {
        let fem = [
            point_field(&format!("{dataset}/centerline_x_clamped.csv"))?,
            point_field(&format!("{dataset}/centerline_y_clamped.csv"))?,
            point_field(&format!("{dataset}/midplane_clamped.csv"))?,
        ];
        let source = format!(
            "{} and {} ({})",
            fem[0].source, fem[1].source, fem[0].provenance
        );
        let (runs, timing) = Self::solve_all(ctx, hole, cells, prefix, solver, &source)?;
        let sample = |f: &PointField| -> Sampled {
            runs.iter()
                .map(|(_, m, s)| dense(f.points.len(), &sample_at(m, s, f)))
                .collect()
        };
        let (lat_x, lat_y) = (sample(&fem[0]), sample(&fem[1]));
        let mut study = Self {
            solver: solver.name(),
            cells: runs.iter().map(|r| r.0).collect(),
            spacings: Vec::new(),
            errs: Vec::new(),
            source,
            prefix: prefix.into(),
            fem,
            runs,
            lat_x,
            lat_y,
        };
        let conv = study.errors(ctx, &timing);
        ctx.table(&conv)?;
        Ok(study)
    }

    /// The converged runs `(cells, model, state)` and their `(wall time
    /// [s], iterations)`; a run that fails is a failed check.
    #[allow(clippy::type_complexity)]
    fn solve_all(
        ctx: &mut Context,
        hole: Hole,
        cells: &[usize],
        prefix: &str,
        solver: &Solver,
        source: &str,
    ) -> Result<(Vec<(usize, Model<3>, State<3>)>, Vec<(f64, usize)>), Error> {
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
            let mut sp = scene.build()?;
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
                    source,
                    EVERY_SPACING_CONVERGES,
                    err.to_string(),
                )),
            }
        }
        Ok((runs, timing))
    }

    /// The errors of every run on the centre-line points that every run
    /// can interpolate (so that they are errors of the same thing), as
    /// the convergence table.
    fn errors(&mut self, ctx: &mut Context, timing: &[(f64, usize)]) -> Table {
        let [fem_x, fem_y, _] = &self.fem;
        let common = |lat: &[Vec<Option<[f64; 3]>>], len: usize| -> Vec<usize> {
            (0..len)
                .filter(|&k| lat.iter().all(|l| l[k].is_some()))
                .collect()
        };
        let cx = common(&self.lat_x, fem_x.points.len());
        let cy = common(&self.lat_y, fem_y.points.len());
        ctx.note(format!(
            "{}Errors are relative L2 norms of the displacement vector on the {} + {} centre-line points that every spacing can interpolate (of {} + {}): points within half a spacing of a face or next to a missing particle are left out.",
            if self.prefix.is_empty() { "" } else { "Cylindrical hole: " },
            cx.len(), cy.len(), fem_x.points.len(), fem_y.points.len()
        ));
        let mut conv = Table::new(
            &format!("{}convergence", self.prefix),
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
        for (k, (n, m, _)) in self.runs.iter().enumerate() {
            let ex = l2_on(&cx, &self.lat_x[k], fem_x);
            let ey = l2_on(&cy, &self.lat_y[k], fem_y);
            let mut a = Vec::new();
            let mut b = Vec::new();
            for &i in &cx {
                a.extend(self.lat_x[k][i]);
                b.push(fem_x.u[i]);
            }
            for &i in &cy {
                a.extend(self.lat_y[k][i]);
                b.push(fem_y.u[i]);
            }
            let e = relative_l2(&a, &b);
            self.errs.push(e);
            self.spacings.push(m.lattice.spacing());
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
        conv
    }

    /// Figs. 9 and 10, error against particles and wall time, and the VTK
    /// file of the finest run.
    fn figures(&self, ctx: &mut Context) -> Result<(), Error> {
        self.profiles(ctx)?;
        self.error_figures(ctx);
        self.fig10(ctx)
    }

    /// Fig. 9: the centre-line profiles of every run against FEM.
    fn profiles(&self, ctx: &mut Context) -> Result<(), Error> {
        let c = ctx.case().to_string();
        let p = &self.prefix;
        let [fem_x, fem_y, _] = &self.fem;
        for (name, axis, fem, lat) in [("x", 0, fem_x, &self.lat_x), ("y", 1, fem_y, &self.lat_y)] {
            let comp = ["ux", "uy"][axis];
            let mut t = Table::new(
                &format!("{p}profile_{name}"),
                &[&format!("{name}_m"), &format!("{comp}_fem_mm")],
            );
            for (n, ..) in &self.runs {
                t.columns.push(format!("{comp}_n{n}_mm"));
            }
            for (i, pt) in fem.points.iter().enumerate() {
                let mut row = vec![pt[axis], 1e3 * fem.u[i][axis]];
                row.extend(
                    lat.iter()
                        .map(|l| l[i].map(|u| 1e3 * u[axis]).unwrap_or(f64::NAN)),
                );
                t.push(row);
            }
            ctx.table(&t)?;
        }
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
        Ok(())
    }

    /// The error against particles and against wall time.
    fn error_figures(&self, ctx: &mut Context) {
        let c = ctx.case().to_string();
        let p = &self.prefix;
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
    }

    /// Fig. 10: the mid-plane fields of the finest run against FEM, and
    /// its VTK file.
    fn fig10(&self, ctx: &mut Context) -> Result<(), Error> {
        let Some((n, m, s)) = self.runs.last() else {
            return Ok(());
        };
        let c = ctx.case().to_string();
        let p = &self.prefix;
        let fem_m = &self.fem[2];
        let lm = dense(fem_m.points.len(), &sample_at(m, s, fem_m));
        ctx.table(&midplane_table(&format!("{p}midplane"), fem_m, &lm, false))?;
        for (comp, unit) in [("ux", "u_x [mm]"), ("uy", "u_y [mm]")] {
            ctx.figure(midplane_map(
                format!("{c}/{p}fig10_{comp}_midplane.png"),
                format!("Fig. 10: {comp} on the mid-plane z = 0.5 m, nu = 0.2"),
                format!("{c}/{p}midplane.csv"),
                comp,
                unit,
                format!("NLBM {n}x{}x{}", n / 2, n / 2),
            ));
        }
        ctx.vtu(
            &format!("{p}hole_n{n}"),
            m,
            s,
            &elastic(block::NU_HOLE),
            Section::Solid,
        )
    }
}

/// The paper's method against the static solve of the same system: the
/// block with a hole at [`block::SOLVER_CHECK_CELLS`] by ADR (the paper's
/// tolerance) and by BiCGSTAB + MG to a tight tolerance; the displacements
/// must agree to what ADR's tolerance leaves.
fn solver_check(ctx: &mut Context) -> Result<(), Error> {
    let n = block::SOLVER_CHECK_CELLS;
    let built = BlockScene {
        cells_x: n,
        nu: block::NU_HOLE,
        support: Support::Clamped,
        hole: Some(Hole::Square),
        bonds: BondModel::Nlbm,
    }
    .build()?;
    let adr = Solver::relaxation(block::ADR_TOLERANCE, block::ADR_MAX_STEPS);
    let exact =
        Solver::bicgstab_multigrid(block::SOLVER_CHECK_TOLERANCE, block::STATIC_MAX_ITERATIONS);
    let mut runs = Vec::new();
    for solver in [&adr, &exact] {
        let mut sp = built.clone();
        let label = format!("solver check {n}x{}x{}, {}", n / 2, n / 2, solver.name());
        let r = ctx.run(&label, &mut sp, solver);
        runs.push((r, ctx.last_run_seconds(), sp.state));
    }
    let source = format!("{} of the same system", exact.name());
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
    match (&runs[0], &runs[1]) {
        ((Ok(a), ta, sa), (Ok(b), tb, sb)) => {
            let umax = sb.u.iter().flatten().fold(0.0_f64, |x, c| x.max(c.abs()));
            let dmax =
                sa.u.iter()
                    .zip(&sb.u)
                    .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
                    .fold(0.0_f64, f64::max);
            let l2 = relative_l2(&sa.u, &sb.u);
            let particles = built.model.len() as f64;
            table.push(vec![
                n as f64,
                particles,
                a.iterations as f64,
                *ta,
                b.iterations as f64,
                *tb,
                dmax / umax,
                l2,
            ]);
            ctx.check(ADR_VS_STATIC.check("", dmax / umax).sourced(&source));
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
            ctx.check(ADR_VS_STATIC.failed("", err).sourced(&source));
        }
    }
    ctx.table(&table)
}
