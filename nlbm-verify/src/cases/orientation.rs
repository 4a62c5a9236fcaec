//! Lattice-orientation bias: a mode-I crack under uniaxial
//! strain at angle `phi` to the lattice, which continuum fracture mechanics
//! says grows straight on; the measured turn is what a user should expect
//! of any crack path on this lattice. Rate-free (event-driven) runs.
//! Beside it, the lattice's cut energy over the crack's normal
//! ([`nlbm_core::cut_energy`]): the grown cracks sit in its cusps.

use super::VerifyCase;
use crate::compare::{Bound, Gate, KnownGap, Tolerance};
use crate::context::Context;
use crate::crack_trace::{trace, CrackTrace};
use crate::cut_energy::{angle_table, s_2d};
use crate::error::Error;
use crate::io::Table;
use crate::plot::{Figure, Series, Style};
use nlbm_cases::orientation::{self as orient, OrientationScene};
use nlbm_cases::scene::CrackPathDef;
use nlbm_cases::solver::{Hooks, Solver};
use nlbm_cases::Fidelity;
use nlbm_cases::Specimen;
use nlbm_core::failure::Disorder;

// ---- Gates -----------------------------------------------------------------
//
// quantity ({}: the run, e.g. `40x40 phi 0 deg tip 1`) | unit | reference
// (source) | tolerance | reason.

/// Allowed turn along a lattice direction [deg] (the acceptance gate).
const STRAIGHT_TOLERANCE_DEG: f64 = 3.0;
/// Along a lattice direction (phi = 0, 45) the crack grows straight on.
const STRAIGHT_ON_AXIS: Gate = Gate {
    quantity: "{}: crack direction minus the straight-on direction",
    unit: "deg",
    source: "LEFM: a mode-I crack grows straight on (the pre-crack's direction)",
    bound: Bound::Near {
        of: Some(0.0),
        tol: Tolerance::abs(STRAIGHT_TOLERANCE_DEG),
    },
    reason: "the acceptance gate at the lattice directions phi = 0 and 45 deg, where the lattice has a row along the straight path",
};
/// Angles with a gate [deg].
const GATED: [f64; 2] = [0.0, 45.0];
/// Allowed turn of the disorder ensemble's mean [deg]: the resolution of
/// a direction at 80 cells.
const ENSEMBLE_TOLERANCE_DEG: f64 = 5.0;
/// The disorder ensemble's mean turn is straight on, within its
/// uncertainty: `|mean| + 2 sd / sqrt(n)` below the tolerance.
const ENSEMBLE_STRAIGHT: Gate = Gate {
    quantity: "{}: |mean deviation| + 2 sd / sqrt(n) of the disorder ensemble",
    unit: "deg",
    source: "LEFM: a mode-I crack grows straight on (the pre-crack's direction)",
    bound: Bound::Below(ENSEMBLE_TOLERANCE_DEG),
    reason: "a disorder scatters each tip by 10-15 deg; the mean of 32 tips \
             must be straight on within 5 deg with two standard errors",
};

/// Allowed turn of a tracked crack [deg]: the resolution of a direction
/// fitted over 0.25 L at 60 cells, about atan(1 / 13).
const TRACKED_TOLERANCE_DEG: f64 = 5.0;
/// With crack-direction tracking a mode-I crack grows straight on at
/// every angle to the lattice.
const TRACKED_STRAIGHT: Gate = Gate {
    quantity: "{}: tracked crack direction minus the straight-on direction",
    unit: "deg",
    source: "LEFM: a mode-I crack grows straight on (the pre-crack's direction)",
    bound: Bound::Near {
        of: Some(0.0),
        tol: Tolerance::abs(TRACKED_TOLERANCE_DEG),
    },
    reason: "tracking (crack_path = \"tracked\", the default principal-stress rule) must \
             remove the lattice's turn at every angle; 5 deg is the direction's resolution at \
             60 cells (fitted over 13 spacings)",
};

/// Why the diagonal crack misses [`STRAIGHT_ON_AXIS`].
const DIAGONAL_REASON: &str = "a mode-I crack along the lattice diagonal turns 45 deg onto a \
     lattice axis (measured -45.0 / +45.0 deg at 40, 60 and 100 cells): the square lattice's \
     fracture anisotropy, the same that makes every crack of the study run on an axis or a \
     diagonal";
/// Where that is documented.
const DIAGONAL_DOCUMENTED: &str = "docs/valid-ranges.md \"Crack paths follow the lattice\"; \
     reports/standard/lattice-orientation/deviation.csv";
/// The known gap of the run `$run` at `$fid`: the gate's quantity with
/// `$run` for its `{}` (a literal, so that the table is a constant).
macro_rules! diagonal {
    ($run:literal, $fid:expr) => {
        KnownGap {
            quantity: concat!($run, ": crack direction minus the straight-on direction"),
            fidelities: $fid,
            reason: DIAGONAL_REASON,
            documented: DIAGONAL_DOCUMENTED,
        }
    };
}
/// The gates the model misses: phi = 45 at every size measured (quick 40
/// cells, standard 60 and 100; the paper's 200 cells is not measured yet).
const KNOWN_GAPS: &[KnownGap] = &[
    diagonal!("40x40 phi 45 deg tip 1", &[Fidelity::Quick]),
    diagonal!("40x40 phi 45 deg tip 2", &[Fidelity::Quick]),
    diagonal!("60x60 phi 45 deg tip 1", &[Fidelity::Standard]),
    diagonal!("60x60 phi 45 deg tip 2", &[Fidelity::Standard]),
    diagonal!(
        "100x100 phi 45 deg tip 1",
        &[Fidelity::Standard, Fidelity::Paper]
    ),
    diagonal!(
        "100x100 phi 45 deg tip 2",
        &[Fidelity::Standard, Fidelity::Paper]
    ),
];

// ---- Settings of the measurement ---------------------------------------------

/// Damage above which a particle is on the crack [-] (as the AA plate).
const DAMAGE_THRESHOLD: f64 = 0.3;
/// The path's direction is fitted from this far from the tip [spacings]
/// (the seeds beside the tip lie on either side of the pre-crack line).
const FIT_FROM_SPACINGS: f64 = 2.0;
/// ... to this far along it, or its end [fraction of the side].
const FIT_TO_SIDE: f64 = 0.25;
/// Step of the cut-energy curve over the crack's normal [deg].
const CUT_STEP_DEG: f64 = 0.5;

/// Particles this close to the outer edge are left out of the trace
/// [spacings]: the driven layer is not the crack.
const EDGE_SPACINGS: f64 = 2.0;

/// The lattice-orientation case.
pub struct LatticeOrientationCase;

impl VerifyCase for LatticeOrientationCase {
    fn name(&self) -> &'static str {
        "lattice-orientation"
    }

    fn title(&self) -> &'static str {
        "Lattice-orientation bias: a mode-I crack at angle phi to the lattice"
    }

    fn paper(&self) -> &'static str {
        "not in the paper: the bias behind every crack path of Sections 3.2-3.4"
    }

    fn known_gaps(&self) -> &'static [KnownGap] {
        KNOWN_GAPS
    }

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        ctx.choices(orient::choices());
        let mut t = Table::new(
            "deviation",
            &[
                "phi_deg",
                "cells",
                "events",
                "wall_s",
                "deviation_tip1_deg",
                "deviation_tip2_deg",
                "path_tip1_mm",
                "path_tip2_mm",
            ],
        );
        for cells in orient::cells(ctx.fidelity) {
            for phi in angles(ctx.fidelity) {
                let row = one_angle(ctx, cells, phi)?;
                t.push(row);
            }
        }
        worst_note(ctx, &t);
        ctx.table(&t)?;
        tracked(ctx, &t)?;
        figure(ctx);
        cut_energy(ctx, &t)?;
        if ctx.fidelity != Fidelity::Quick {
            disorder_ensemble(ctx)?;
        }
        Ok(())
    }
}

/// The angles run at a fidelity: the gated two and one between at quick
/// (CI), all of [`orient::ANGLES`] from the standard fidelity up.
fn angles(fidelity: Fidelity) -> Vec<f64> {
    if fidelity == Fidelity::Quick {
        vec![0.0, 22.5, 45.0]
    } else {
        orient::ANGLES.to_vec()
    }
}

/// One plate: run, trace both tips, check the gated angles; the table row.
fn one_angle(ctx: &mut Context, cells: usize, phi: f64) -> Result<Vec<f64>, Error> {
    let scene = OrientationScene {
        cells,
        phi_deg: phi,
        disorder: None,
        crack_path: CrackPathDef::Lattice,
    };
    let label = format!("{cells}x{cells} phi {phi} deg rate-free");
    let (events, seconds, dev, traces) = measure(ctx, &scene, &label)?;
    if GATED.contains(&phi) {
        for (k, d) in dev.iter().enumerate() {
            let run = format!("{cells}x{cells} phi {phi} deg tip {}", k + 1);
            ctx.check(STRAIGHT_ON_AXIS.check(&run, *d));
        }
    }
    Ok(vec![
        phi,
        cells as f64,
        events as f64,
        seconds,
        dev[0],
        dev[1],
        1e3 * traces[0].length(),
        1e3 * traces[1].length(),
    ])
}

/// Runs one plate (recorded in the report) and traces both tips: the
/// events, the wall time [s], each tip's deviation [deg] and trace.
fn measure(
    ctx: &mut Context,
    scene: &OrientationScene,
    label: &str,
) -> Result<(usize, f64, [f64; 2], Vec<CrackTrace>), Error> {
    let mut plate = scene.build()?;
    let r = ctx.load(label, &mut plate, &scene.loading()?)?;
    let seconds = ctx.last_run_seconds();
    let (dev, traces) = tip_deviations(scene, &plate);
    Ok((r.increments, seconds, dev, traces))
}

/// One plate of the study run on its own, outside a report (the disorder
/// study of `examples/disorder_ensemble.rs`): the events and each tip's
/// deviation from straight on [deg] (NaN for a tip that did not grow far
/// enough to fit a direction).
///
/// # Errors
/// A plate that does not build ([`OrientationScene::build`]) or a run
/// that fails.
pub fn plate_deviations(scene: &OrientationScene) -> Result<(usize, [f64; 2]), Error> {
    let mut plate = scene.build()?;
    let solved = Solver::Loading(scene.loading()?).run(&mut plate, None, &mut Hooks::default());
    let r = solved.into_report()?;
    Ok((r.increments, tip_deviations(scene, &plate).0))
}

/// Each tip's traced path and its deviation from straight on [deg].
fn tip_deviations(scene: &OrientationScene, plate: &Specimen<2>) -> ([f64; 2], Vec<CrackTrace>) {
    let m = &plate.model;
    let damage: Vec<f64> = (0..m.len()).map(|i| plate.state.damage(m, i)).collect();
    let a = m.lattice.spacing();
    let tips = scene.tips();
    let edge = EDGE_SPACINGS * a;
    let near_edge = |x: [f64; 2]| x.iter().any(|&c| c < edge || c > orient::SIDE - edge);
    let traces: Vec<CrackTrace> = (0..2)
        .map(|k| {
            trace(
                &m.lattice,
                &damage,
                DAMAGE_THRESHOLD,
                tips,
                tips[k],
                &near_edge,
            )
        })
        .collect();
    let dev = [deviation(&traces[0], a), deviation(&traces[1], a)];
    (dev, traces)
}

/// The statistics of an ensemble's tip deviations [deg]: the mean, the
/// sample standard deviation and the gated `|mean| + 2 sd / sqrt(n)`
/// (NaN for fewer than two tips).
pub fn ensemble_statistics(tips: &[f64]) -> (f64, f64, f64) {
    let n = tips.len() as f64;
    let mean = tips.iter().sum::<f64>() / n;
    let sd = (tips.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (mean, sd, mean.abs() + 2.0 * sd / n.sqrt())
}

/// The disorder ensemble: at every angle, [`orient::ENSEMBLE_SEEDS`]
/// plates of [`orient::ENSEMBLE_CELLS`] cells whose bonds' critical
/// energies scatter (Weibull modulus [`orient::ENSEMBLE_WEIBULL_MODULUS`]);
/// each tip's deviation, and per angle the mean over every tip that grew
/// with its gate ([`ENSEMBLE_STRAIGHT`]).
fn disorder_ensemble(ctx: &mut Context) -> Result<(), Error> {
    let cells = orient::ENSEMBLE_CELLS;
    let mut each = Table::new(
        "disorder",
        &[
            "phi_deg",
            "seed",
            "events",
            "deviation_tip1_deg",
            "deviation_tip2_deg",
        ],
    );
    let mut mean = Table::new(
        "disorder_mean",
        &["phi_deg", "tips", "mean_deg", "sd_deg", "bound_deg"],
    );
    let mut worst = (0.0_f64, 0.0_f64);
    for phi in orient::ANGLES {
        let mut tips = Vec::new();
        for seed in 1..=orient::ENSEMBLE_SEEDS {
            let scene = OrientationScene {
                cells,
                phi_deg: phi,
                disorder: Some(Disorder {
                    modulus: orient::ENSEMBLE_WEIBULL_MODULUS,
                    seed,
                }),
                crack_path: CrackPathDef::Lattice,
            };
            let label = format!("{cells}x{cells} phi {phi} deg seed {seed} rate-free");
            let (events, _, dev, _) = measure(ctx, &scene, &label)?;
            each.push(vec![phi, seed as f64, events as f64, dev[0], dev[1]]);
            tips.extend(dev.into_iter().filter(|d| d.is_finite()));
        }
        let (m, sd, bound) = ensemble_statistics(&tips);
        mean.push(vec![phi, tips.len() as f64, m, sd, bound]);
        if bound.is_nan() || bound > worst.0 {
            worst = (bound, phi);
        }
        let run = format!("{cells}x{cells} phi {phi} deg, {} tips", tips.len());
        ctx.check(ENSEMBLE_STRAIGHT.check(&run, bound));
    }
    ctx.note(format!(
        "disorder_mean.csv: {} seeds of a Weibull strength disorder (m = {}) at {cells} cells; \
         per angle the mean deviation of every tip that grew, its standard deviation, and \
         |mean| + 2 sd / sqrt(n), at most {:.1} deg (phi = {} deg); disorder.csv: each tip",
        orient::ENSEMBLE_SEEDS,
        orient::ENSEMBLE_WEIBULL_MODULUS,
        worst.0,
        worst.1
    ));
    ctx.table(&each)?;
    ctx.table(&mean)?;
    let c = ctx.case().to_string();
    let line = |y: &str, label: &str, style| Series {
        table: format!("{c}/disorder_mean.csv"),
        x: "phi_deg".into(),
        y: y.into(),
        label: label.into(),
        style,
    };
    ctx.figure(Figure::Lines {
        file: format!("{c}/disorder.png"),
        title: format!(
            "Disorder ensemble ({} seeds, m = {}): crack direction minus straight-on",
            orient::ENSEMBLE_SEEDS,
            orient::ENSEMBLE_WEIBULL_MODULUS
        ),
        x_label: "phi [deg]".into(),
        y_label: "deviation [deg]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series {
                table: format!("{c}/disorder.csv"),
                x: "phi_deg".into(),
                y: "deviation_tip1_deg".into(),
                label: "each tip 1".into(),
                style: Style::Points,
            },
            Series {
                table: format!("{c}/disorder.csv"),
                x: "phi_deg".into(),
                y: "deviation_tip2_deg".into(),
                label: "each tip 2".into(),
                style: Style::Points,
            },
            line("mean_deg", "mean", Style::Line),
            line(
                "bound_deg",
                "|mean| + 2 sd / sqrt(n) (gate: 5 deg)",
                Style::Line,
            ),
        ],
    });
    Ok(())
}

/// Signed angle [deg] of the path's fitted direction against the
/// pre-crack's outward direction at the tip, counter-clockwise positive;
/// NaN when the crack did not grow far enough to fit.
fn deviation(tr: &CrackTrace, spacing: f64) -> f64 {
    let to = (FIT_TO_SIDE * orient::SIDE).min(tr.length());
    let Some(d) = tr.direction(FIT_FROM_SPACINGS * spacing, to) else {
        return f64::NAN;
    };
    let o = tr.outward;
    (o[0] * d[1] - o[1] * d[0])
        .atan2(o[0] * d[0] + o[1] * d[1])
        .to_degrees()
}

/// The worst deviation of each resolution, as a note (docs/valid-ranges.md
/// quotes it).
/// The same plates with crack-direction tracking, gated at every angle;
/// `lattice` (the paper's model, the rows of deviation.csv) is the
/// negative control, shown beside them in tracked.csv.
fn tracked(ctx: &mut Context, lattice: &Table) -> Result<(), Error> {
    let mut t = Table::new(
        "tracked",
        &[
            "phi_deg",
            "cells",
            "events",
            "wall_s",
            "deviation_tip1_deg",
            "deviation_tip2_deg",
            "lattice_tip1_deg",
            "lattice_tip2_deg",
        ],
    );
    let mut worst = (0.0_f64, 0.0_f64, 0usize);
    for cells in orient::cells(ctx.fidelity) {
        for phi in angles(ctx.fidelity) {
            let scene = OrientationScene {
                cells,
                phi_deg: phi,
                disorder: None,
                crack_path: CrackPathDef::tracked(),
            };
            let label = format!("{cells}x{cells} phi {phi} deg tracked rate-free");
            let (events, seconds, dev, _) = measure(ctx, &scene, &label)?;
            for (k, d) in dev.iter().enumerate() {
                let run = format!("{cells}x{cells} phi {phi} deg tip {}", k + 1);
                ctx.check(TRACKED_STRAIGHT.check(&run, *d));
                if d.abs() > worst.0.abs() {
                    worst = (*d, phi, cells);
                }
            }
            let control = lattice
                .rows
                .iter()
                .find(|r| r[0] == phi && r[1] == cells as f64)
                .map_or([f64::NAN; 2], |r| [r[4], r[5]]);
            t.push(vec![
                phi,
                cells as f64,
                events as f64,
                seconds,
                dev[0],
                dev[1],
                control[0],
                control[1],
            ]);
        }
    }
    ctx.note(format!(
        "tracked.csv: the same plates with crack-direction tracking (crack_path = \"tracked\", \
         principal-stress rule, radius 3 and look-ahead 1.6 spacings; docs/valid-ranges.md \
         \"Tracked crack paths\"); worst {:.1} deg at phi = {} deg, {} cells, against the \
         lattice model's turns beside it",
        worst.0, worst.1, worst.2
    ));
    ctx.table(&t)
}

fn worst_note(ctx: &mut Context, t: &Table) {
    let mut parts = Vec::new();
    for cells in orient::cells(ctx.fidelity) {
        let rows: Vec<&Vec<f64>> = t.rows.iter().filter(|r| r[1] == cells as f64).collect();
        let worst = rows
            .iter()
            .flat_map(|r| [(r[4], r[0]), (r[5], r[0])])
            .filter(|(d, _)| d.is_finite())
            .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
        if let Some((d, phi)) = worst {
            parts.push(format!("{cells}x{cells}: {d:.1} deg at phi = {phi} deg"));
        }
    }
    ctx.note(format!(
        "deviation.csv: the direction of each tip's grown crack (fitted from {FIT_FROM_SPACINGS} \
         spacings off the tip to {FIT_TO_SIDE} L) against straight on; worst by resolution: {}. \
         This is the turn the square lattice gives a crack that the continuum would grow \
         straight: expect it in any crack path on this lattice",
        parts.join("; ")
    ));
}

fn figure(ctx: &mut Context) {
    let c = ctx.case().to_string();
    ctx.figure(Figure::Lines {
        file: format!("{c}/deviation.png"),
        title: "Crack direction minus straight-on against the load's angle to the lattice".into(),
        x_label: "phi [deg]".into(),
        y_label: "deviation [deg]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series {
                table: format!("{c}/deviation.csv"),
                x: "phi_deg".into(),
                y: "deviation_tip1_deg".into(),
                label: "tip 1 (both resolutions)".into(),
                style: Style::Points,
            },
            Series {
                table: format!("{c}/deviation.csv"),
                x: "phi_deg".into(),
                y: "deviation_tip2_deg".into(),
                label: "tip 2".into(),
                style: Style::Points,
            },
            Series {
                table: format!("{c}/tracked.csv"),
                x: "phi_deg".into(),
                y: "deviation_tip1_deg".into(),
                label: "tracked, tip 1".into(),
                style: Style::Points,
            },
            Series {
                table: format!("{c}/tracked.csv"),
                x: "phi_deg".into(),
                y: "deviation_tip2_deg".into(),
                label: "tracked, tip 2".into(),
                style: Style::Points,
            },
        ],
    });
}

/// The cut energy over the crack's normal (`cut_energy.csv`), its value
/// at each tip's straight-on and grown directions (`grown_cut.csv`, from
/// the deviation table `t`), a note and the figure of both.
fn cut_energy(ctx: &mut Context, t: &Table) -> Result<(), Error> {
    let curve = angle_table("cut_energy", CUT_STEP_DEG, None)?;
    let min = nlbm_core::cut_energy::extremes::<2>().min.bonds_cut;
    let mut grown = Table::new(
        "grown_cut",
        &[
            "phi_deg",
            "cells",
            "tip",
            "grown_normal_deg",
            "straight_over_min",
            "grown_over_min",
        ],
    );
    for r in &t.rows {
        for (tip, dev) in [(1.0, r[4]), (2.0, r[5])] {
            // the square lattice's cut repeats every 90 deg of the normal
            // and is mirrored about 45
            let normal = (r[0] + dev).rem_euclid(90.0);
            let normal = normal.min(90.0 - normal);
            grown.push(vec![
                r[0],
                r[1],
                tip,
                normal,
                s_2d(r[0]) / min,
                s_2d(normal) / min,
            ]);
        }
    }
    let e = nlbm_core::cut_energy::extremes::<2>();
    let deg = |c: &nlbm_core::cut_energy::Cut<2>| c.normal[1].atan2(c.normal[0]).to_degrees();
    ctx.note(format!(
        "cut_energy.csv: the energy to cut a straight crack through the lattice, Gamma = Gc S / \
         S(axis), over the crack's normal (at phi for a straight-on crack): least at the \
         diagonal ({:.1} deg), a cusp at the axes (0, 90 deg, Gamma = Gc), largest at {:.2} deg; \
         max/min {:.3} (`nlbm cut-energy --dim 2`). grown_cut.csv: its value at each tip's \
         straight-on and grown directions",
        deg(&e.min),
        deg(&e.max),
        e.ratio()
    ));
    ctx.table(&curve)?;
    ctx.table(&grown)?;
    let c = ctx.case().to_string();
    ctx.figure(Figure::Lines {
        file: format!("{c}/cut_energy.png"),
        title: "Cut energy over the crack's normal, and where the cracks were sent and went".into(),
        x_label: "crack normal to the lattice x axis [deg]".into(),
        y_label: "Gamma / Gamma_min [-]".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series {
                table: format!("{c}/cut_energy.csv"),
                x: "normal_deg".into(),
                y: "gamma_over_min".into(),
                label: "Gamma / Gamma_min".into(),
                style: Style::Line,
            },
            Series {
                table: format!("{c}/grown_cut.csv"),
                x: "phi_deg".into(),
                y: "straight_over_min".into(),
                label: "straight on (normal phi)".into(),
                style: Style::Points,
            },
            Series {
                table: format!("{c}/grown_cut.csv"),
                x: "grown_normal_deg".into(),
                y: "grown_over_min".into(),
                label: "grown (normal phi + deviation, folded into 0..45)".into(),
                style: Style::Points,
            },
        ],
    });
    Ok(())
}
