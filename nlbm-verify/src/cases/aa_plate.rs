//! The Ayatollahi-Aliha diagonally loaded square plate (paper Section 3.4,
//! Figs. 15-17): crack paths from both pre-crack tips for every crack angle,
//! initiation angles against the maximum tangential stress (MTS) criterion
//! applied to FEM stress intensity factors, final crack directions against
//! the loading axis, failure loads against the MTS prediction, energy
//! balance, and the paper's rate beside the quasi-static scheme.

use super::{history_table, VerifyCase};
use crate::compare::{Check, Tolerance};
use crate::crack_trace::{trace, CrackTrace};
use crate::io::Table;
use crate::plot::{Figure, Panel, Series, Style};
use crate::reference;
use crate::run::Context;
use nlbm_cases::aa_plate::{self, AaPlate, AaScene};
use nlbm_cases::preload::elastic_start;
use nlbm_cases::Fidelity;
use nlbm_core::failure::energy_balance;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;

/// The Ayatollahi-Aliha plate case.
pub struct AaPlateCase;

/// Safety bound on the increments of one run [-]: at the paper's rate the
/// runs of the standard fidelity need a few 10^4 after the preload.
const MAX_INCREMENTS: usize = nlbm_cases::scene::builtin::AA_MAX_INCREMENTS;
/// Displacement per step of the gated runs at the quick and standard
/// fidelities [m/step]: ten times the paper's. At the paper's rate a
/// 40x40 run needs about 2.3e5 steps after the preload (the crack grows
/// stably under the pins' displacement control long after the first
/// break); the speed-accuracy table measures what the factor changes.
/// The paper fidelity runs at the paper's rate.
const FAST_RATE: f64 = 10.0 * aa_plate::RATE;
/// Increments between kept fields [-]: the damage stages of Fig. 16 are
/// chosen among them after the run.
const SNAPSHOT_EVERY: usize = 2000;
/// Pin displacement of the unit elastic solve [m] (any value: the elastic
/// problem is linear).
const UNIT_DISPLACEMENT: f64 = 1e-5;
/// Displacement per increment of the quasi-static scheme, as a fraction of
/// the elastic first-break displacement [-]: the peak is then resolved to
/// about 2 % of its displacement.
const QS_INCREMENT_FRACTION: f64 = 0.02;
/// Relaxation tolerance of the quasi-static scheme [-] (as the SEN plate).
const QS_TOLERANCE: f64 = nlbm_cases::scene::builtin::AA_TOLERANCE;
/// Radius of the ring of the initiation angle [spacings]: the chord to the
/// path points 2 to 4 spacings from the tip ("the first few spacings").
const INITIATION_SPACINGS: f64 = 4.0;
/// Length of the path end whose direction is compared with the loading
/// axis [spacings].
const FINAL_SPACINGS: f64 = 8.0;
/// Gate on the initiation angle against MTS [deg] (the issue's).
const INITIATION_TOLERANCE_DEG: f64 = 10.0;
/// Gate on the final direction against the normal of the loading axis
/// [deg] (the issue's).
const PERPENDICULAR_TOLERANCE_DEG: f64 = 15.0;

/// Crack angles run at a fidelity [deg]: all five from the standard
/// fidelity; the quick run (a CI gate) takes the two ends, pure mode I and
/// pure mode II, to stay within its time budget.
fn betas(fidelity: Fidelity) -> Vec<f64> {
    match fidelity {
        Fidelity::Quick => vec![0.0, 62.5],
        _ => aa_plate::BETAS_DEG.to_vec(),
    }
}

/// The FEM + MTS reference of one angle.
#[derive(Debug, Clone, Copy)]
struct Mts {
    k1: f64,
    k2: f64,
    theta0: f64,
    load: f64,
}

fn mts_reference() -> Result<(Vec<(f64, Mts)>, String), String> {
    let rel = "aa-plate/sif.csv";
    let t = Table::read(&reference::root().join(rel))?;
    let (b, k1, k2, th, p) = (
        t.column("beta_deg")?,
        t.column("KI_per_N")?,
        t.column("KII_per_N")?,
        t.column("theta0_deg")?,
        t.column("fracture_load_N")?,
    );
    let mut out = Vec::new();
    for i in 0..b.len() {
        let m = Mts {
            k1: k1[i],
            k2: k2[i],
            theta0: th[i],
            load: p[i],
        };
        if [b[i], m.k1, m.k2, m.theta0, m.load]
            .iter()
            .any(|v| !v.is_finite())
        {
            return Err(format!(
                "reference-data/{rel}: non-finite value in row {}",
                i + 2
            ));
        }
        out.push((b[i], m));
    }
    Ok((
        out,
        format!("reference-data/{rel} (scikit-fem P2 plane stress, displacement correlation; MTS)"),
    ))
}

/// What one run measured.
struct Measured {
    /// Peak pin load [N].
    peak_load: f64,
    /// Pin displacement along the loading axis at the peak [m].
    peak_displacement: f64,
    /// Elastic first-break pin displacement [m].
    first_break: f64,
    traces: [CrackTrace; 2],
    /// Initiation angle at each tip [deg].
    initiation: [f64; 2],
    /// Angle of the final direction at each tip to the loading axis [deg],
    /// in [0, 90].
    final_to_axis: [f64; 2],
    energy_ratio: f64,
    increments: usize,
    steps: usize,
    stop: String,
}

/// Whether `x` [m] lies in one of the plate's unbreakable pin zones.
fn near_pin(plate: &AaPlate, x: [f64; 2]) -> bool {
    plate
        .holes
        .iter()
        .any(|c| ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt() < aa_plate::PROTECT_RADIUS)
}

/// Builds a plate and preloads it to [`aa_plate::PRELOAD_FRACTION`] of
/// its elastic first-break displacement (`nlbm_cases::preload`, the path of
/// the scene files' `preload_fraction` too); returns the plate, that
/// displacement [m] and the preload in increments of the scene's rate.
fn preloaded(scene: &AaScene) -> Result<(AaPlate, f64, f64), String> {
    let mut plate = scene.build().map_err(|e| e.to_string())?;
    let p = elastic_start(
        &plate.model,
        &mut plate.bc,
        &mut plate.state,
        &plate.failure,
        aa_plate::PRELOAD_FRACTION,
        UNIT_DISPLACEMENT / scene.rate,
    )
    .map_err(|e| format!("aa-plate: {e}"))?;
    Ok((plate, UNIT_DISPLACEMENT * p.scale, p.increments))
}

fn params(scheme: Scheme, snapshots: bool) -> LoadingParams {
    let snapshots = if snapshots {
        (1..=MAX_INCREMENTS / SNAPSHOT_EVERY)
            .map(|k| k * SNAPSHOT_EVERY)
            .collect()
    } else {
        Vec::new()
    };
    LoadingParams {
        scheme,
        increments: MAX_INCREMENTS,
        adr: AdrParams {
            tolerance: QS_TOLERANCE,
            max_steps: 200_000,
            ..AdrParams::default()
        },
        drop_fraction: aa_plate::DROP_FRACTION,
        record_every: if scheme == Scheme::QuasiStatic {
            1
        } else {
            nlbm_cases::scene::builtin::AA_RECORD_EVERY
        },
        snapshots,
        events: Default::default(),
    }
}

fn measure(
    plate: &AaPlate,
    r: &LoadingReport<2>,
    rate: f64,
    preload: f64,
    first_break: f64,
) -> Measured {
    let m = &plate.model;
    let damage: Vec<f64> = (0..m.len()).map(|i| plate.state.damage(m, i)).collect();
    let a = m.lattice.spacing();
    let tr = |k: usize| {
        trace(
            &m.lattice,
            &damage,
            aa_plate::DAMAGE_THRESHOLD,
            plate.tips,
            plate.tips[k],
            &|x| near_pin(plate, x),
        )
    };
    let traces = [tr(0), tr(1)];
    let e = plate.axis();
    let initiation = [0, 1].map(|k| traces[k].initiation_angle(INITIATION_SPACINGS * a));
    let final_to_axis = [0, 1].map(|k| {
        traces[k]
            .final_direction(FINAL_SPACINGS * a)
            .map_or(f64::NAN, |d| {
                (d[0] * e[0] + d[1] * e[1])
                    .abs()
                    .min(1.0)
                    .acos()
                    .to_degrees()
            })
    });
    let peak = r
        .history
        .iter()
        .max_by(|x, y| x.reaction.total_cmp(&y.reaction));
    let length = traces[0].length() + traces[1].length();
    let energy_ratio = if length > 0.0 {
        energy_balance(
            r.dissipated_energy,
            aa_plate::FRACTURE_ENERGY,
            length * aa_plate::THICKNESS,
        )
        .unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    Measured {
        peak_load: plate.pin_load(r.peak_reaction),
        peak_displacement: peak.map_or(f64::NAN, |h| (preload + h.increment as f64) * rate),
        first_break,
        traces,
        initiation,
        final_to_axis,
        energy_ratio,
        increments: r.increments,
        steps: r.steps,
        stop: r.stop.to_string(),
    }
}

/// The history table: pin displacement along the loading axis, counting
/// the `preload` increments of the scaled elastic start at `rate` [m/step],
/// and the pin load.
fn aa_history(name: &str, plate: &AaPlate, r: &LoadingReport<2>, rate: f64, preload: f64) -> Table {
    history_table(
        name,
        r,
        ("pin_displacement_mm", &|h| {
            (preload + h.increment as f64) * rate
        }),
        ("load_kN", &|reaction| plate.pin_load(reaction)),
    )
}

/// Indices of the kept fields shown as damage stages: the first kept
/// after the first break, those after a third and two thirds of the
/// breakages, and the last kept (the final state is drawn beside them).
fn stages(r: &LoadingReport<2>) -> Vec<usize> {
    let n = r.breakages.len();
    let mut s: Vec<usize> = [0, n / 3, 2 * n / 3]
        .iter()
        .filter_map(|&k| r.breakages.get(k))
        .filter_map(|b| r.snapshots.iter().position(|x| x.increment >= b.increment))
        .collect();
    if !r.snapshots.is_empty() {
        s.push(r.snapshots.len() - 1);
    }
    s.sort_unstable();
    s.dedup();
    s
}

fn label(beta: f64) -> String {
    format!("{beta}").replace('.', "p")
}

struct Run {
    plate: AaPlate,
    report: LoadingReport<2>,
    m: Measured,
    preload: f64,
    rate: f64,
    seconds: f64,
}

fn run_one(
    ctx: &mut Context,
    cells: usize,
    beta: f64,
    scheme: Scheme,
    step_rate: f64,
    snapshots: bool,
) -> Result<Run, String> {
    let probe = AaScene {
        cells,
        beta_deg: beta,
        rate: step_rate,
        orientation: aa_plate::Orientation::EdgesOnAxes,
    };
    let rate = if scheme == Scheme::QuasiStatic {
        // the increment follows the elastic first-break displacement
        let (_, fb, _) = preloaded(&probe)?;
        QS_INCREMENT_FRACTION * fb
    } else {
        step_rate
    };
    let scene = AaScene { rate, ..probe };
    let (mut plate, first_break, preload) = preloaded(&scene)?;
    let qs = scheme == Scheme::QuasiStatic;
    let report = ctx
        .load(
            &format!(
                "{cells}x{cells} beta {beta} deg {}",
                if qs {
                    format!("quasi-static {:.2e} mm/increment", rate * 1e3)
                } else {
                    format!("{:.2e} mm/step", rate * 1e3)
                }
            ),
            &plate.model,
            &mut plate.bc,
            &mut plate.state,
            &plate.failure,
            &params(scheme, snapshots),
        )
        .map_err(|e| e.to_string())?;
    let seconds = ctx.last_run_seconds();
    let m = measure(&plate, &report, rate, preload, first_break);
    Ok(Run {
        plate,
        report,
        m,
        preload,
        rate,
        seconds,
    })
}

impl VerifyCase for AaPlateCase {
    fn name(&self) -> &'static str {
        "aa-plate"
    }

    fn title(&self) -> &'static str {
        "Ayatollahi-Aliha diagonally loaded square plate: mixed-mode cracks"
    }

    fn paper(&self) -> &'static str {
        "Section 3.4, Figs. 15-17"
    }

    fn run(&self, ctx: &mut Context) -> Result<(), String> {
        ctx.choices(aa_plate::choices());
        let c = ctx.case().to_string();
        let (refs, source) = mts_reference()?;
        let n = aa_plate::cells(ctx.fidelity);
        let gated = ctx.fidelity != Fidelity::Quick;
        // the scheme of the gates: the paper's rate (see the note on the
        // speed-accuracy table for why it is close to quasi-static here)
        let main_scheme = Scheme::StepPerIncrement;
        let main_rate = if ctx.fidelity == Fidelity::Paper {
            aa_plate::RATE
        } else {
            FAST_RATE
        };
        let rate_name = if ctx.fidelity == Fidelity::Paper {
            "paper rate".to_string()
        } else {
            format!("{:.2e} mm/step (10 x the paper's)", FAST_RATE * 1e3)
        };
        let mut loads = Table::new(
            "failure_loads",
            &[
                "beta_deg",
                "nlbm_load_kN",
                "mts_load_kN",
                "nlbm_over_mts",
                "peak_pin_displacement_mm",
                "first_break_pin_displacement_mm",
                "theta0_mts_deg",
                "initiation_tip1_deg",
                "initiation_tip2_deg",
                "final_to_axis_tip1_deg",
                "final_to_axis_tip2_deg",
                "path_length_tip1_mm",
                "path_length_tip2_mm",
                "energy_ratio",
                "KI_per_N",
                "KII_per_N",
            ],
        );
        let mut speed = Table::new(
            "speed_accuracy",
            &[
                "beta_deg",
                "cells",
                "quasi_static",
                "mm_per_increment",
                "increments",
                "adr_steps",
                "wall_s",
                "load_kN",
                "nlbm_over_mts",
                "initiation_tip1_deg",
                "final_to_axis_tip1_deg",
                "energy_ratio",
            ],
        );
        let mut curves = Vec::new();
        let mut finals = Table::new("final_damage", &["x_mm", "y_mm"]);
        let mut final_damage: Vec<Vec<f64>> = Vec::new();
        let mut paths = Table::new("crack_paths", &["beta_deg", "tip", "x_mm", "y_mm"]);
        let mut lattice_xy: Vec<[f64; 2]> = Vec::new();
        for beta in betas(ctx.fidelity) {
            let Some(&(_, mts)) = refs.iter().find(|(b, _)| (b - beta).abs() < 1e-9) else {
                return Err(format!(
                    "reference-data/aa-plate/sif.csv has no row for beta = {beta}"
                ));
            };
            let run = run_one(ctx, n, beta, main_scheme, main_rate, true)?;
            let st = stages(&run.report);
            let m = &run.m;
            let b = label(beta);
            ctx.table(&aa_history(
                &format!("load_beta{b}"),
                &run.plate,
                &run.report,
                run.rate,
                run.preload,
            ))?;
            curves.push(Series {
                table: format!("{c}/load_beta{b}.csv"),
                x: "pin_displacement_mm".into(),
                y: "load_kN".into(),
                label: format!("beta = {beta} deg"),
                style: Style::Line,
            });
            // damage stages (Fig. 16)
            let shown: Vec<&nlbm_core::solver::loading::Snapshot<2>> =
                st.iter().map(|&k| &run.report.snapshots[k]).collect();
            let mut maps = Table::new(&format!("damage_beta{b}"), &["x_mm", "y_mm"]);
            for s in &shown {
                maps.columns.push(format!("damage_inc{}", s.increment));
            }
            maps.columns.push("damage_final".into());
            for i in 0..run.plate.model.len() {
                let x = run.plate.model.lattice.position(i);
                let mut row = vec![1e3 * x[0], 1e3 * x[1]];
                row.extend(shown.iter().map(|s| s.damage[i]));
                row.push(run.plate.state.damage(&run.plate.model, i));
                maps.push(row);
            }
            ctx.table(&maps)?;
            let load_at = |inc: usize| {
                run.report
                    .history
                    .iter()
                    .rev()
                    .find(|h| h.increment <= inc)
                    .map_or(f64::NAN, |h| run.plate.pin_load(h.reaction) * 1e-3)
            };
            ctx.figure(Figure::Maps {
                file: format!("{c}/fig16_damage_beta{b}.png"),
                title: format!(
                    "Fig. 16: damage at the load stages, beta = {beta} deg, {n}x{n}, {rate_name}"
                ),
                table: format!("{c}/damage_beta{b}.csv"),
                x: "x_mm".into(),
                y: "y_mm".into(),
                x_label: "x [mm]".into(),
                y_label: "y [mm]".into(),
                unit: "damage D [-]".into(),
                panels: shown
                    .iter()
                    .map(|s| Panel {
                        value: format!("damage_inc{}", s.increment),
                        title: format!(
                            "{:.3} mm, {:.2} kN",
                            1e3 * (run.preload + s.increment as f64) * run.rate,
                            load_at(s.increment)
                        ),
                    })
                    .chain(std::iter::once(Panel {
                        value: "damage_final".into(),
                        title: format!(
                            "final ({:.3} mm)",
                            1e3 * (run.preload + run.m.increments as f64) * run.rate
                        ),
                    }))
                    .collect(),
            });
            if lattice_xy.is_empty() {
                lattice_xy = (0..run.plate.model.len())
                    .map(|i| run.plate.model.lattice.position(i))
                    .collect();
            }
            final_damage.push(
                (0..run.plate.model.len())
                    .map(|i| run.plate.state.damage(&run.plate.model, i))
                    .collect(),
            );
            finals.columns.push(format!("damage_beta{b}"));
            for (k, t) in m.traces.iter().enumerate() {
                for p in &t.points {
                    paths.push(vec![beta, (k + 1) as f64, 1e3 * p[0], 1e3 * p[1]]);
                }
            }
            ctx.vtu(
                &format!("aa_final_beta{b}_{n}x{n}"),
                &run.plate.model,
                &run.plate.state,
                &run.plate.elastic,
                run.plate.section,
            )?;
            let ratio = m.peak_load / mts.load;
            loads.push(vec![
                beta,
                1e-3 * m.peak_load,
                1e-3 * mts.load,
                ratio,
                1e3 * m.peak_displacement,
                1e3 * m.first_break,
                mts.theta0,
                m.initiation[0],
                m.initiation[1],
                m.final_to_axis[0],
                m.final_to_axis[1],
                1e3 * m.traces[0].length(),
                1e3 * m.traces[1].length(),
                m.energy_ratio,
                mts.k1,
                mts.k2,
            ]);
            speed.push(vec![
                beta,
                n as f64,
                0.0,
                1e3 * run.rate,
                m.increments as f64,
                m.steps as f64,
                run.seconds,
                1e-3 * m.peak_load,
                ratio,
                m.initiation[0],
                m.final_to_axis[0],
                m.energy_ratio,
            ]);
            ctx.note(format!(
                "beta = {beta} deg ({n}x{n}, {rate_name}, {}; {} increments after a preload of \
                 {:.3} mm): peak pin load {:.3} kN at {:.4} mm per pin (elastic first break at \
                 {:.4} mm); MTS (K_I = {:.2}, K_II = {:.2} Pa sqrt(m)/N) {:.3} kN, NLBM/MTS = \
                 {ratio:.3}; initiation angle tip 1 {:.1} deg, tip 2 {:.1} deg vs MTS {:.1} deg \
                 (chord to the path {}-{} spacings from the tip, damage D > {}); final direction \
                 (last {} spacings) to the loading axis: tip 1 {:.1} deg, tip 2 {:.1} deg \
                 (90 = perpendicular); paths {:.1} mm and {:.1} mm; energy balance \
                 dissipated / (Gc x path length x h) = {:.3}",
                m.stop,
                m.increments,
                1e3 * run.preload * run.rate,
                1e-3 * m.peak_load,
                1e3 * m.peak_displacement,
                1e3 * m.first_break,
                mts.k1,
                mts.k2,
                1e-3 * mts.load,
                m.initiation[0],
                m.initiation[1],
                mts.theta0,
                INITIATION_SPACINGS / 2.0,
                INITIATION_SPACINGS,
                aa_plate::DAMAGE_THRESHOLD,
                FINAL_SPACINGS,
                m.final_to_axis[0],
                m.final_to_axis[1],
                1e3 * m.traces[0].length(),
                1e3 * m.traces[1].length(),
                m.energy_ratio,
            ));
            for k in 0..2 {
                let q = format!(
                    "{n}x{n} beta {beta} deg tip {}: initiation angle minus MTS kink angle",
                    k + 1
                );
                // wrapped to (-180, 180]: a path that leaves backwards reads
                // as the turn it made, not 360 deg less
                let d = (m.initiation[k] - mts.theta0 + 180.0).rem_euclid(360.0) - 180.0;
                let q2 = format!(
                    "{n}x{n} beta {beta} deg tip {}: final crack direction, angle to the loading axis",
                    k + 1
                );
                if gated {
                    ctx.check(Check::near(
                        &q,
                        "deg",
                        d,
                        0.0,
                        &source,
                        Tolerance::abs(INITIATION_TOLERANCE_DEG),
                        "the issue's gate: within 10 deg of the MTS prediction",
                    ));
                    ctx.check(Check::near(
                        &q2,
                        "deg",
                        m.final_to_axis[k],
                        90.0,
                        "Section 3.4: the final paths are perpendicular to the tensile stress direction",
                        Tolerance::abs(PERPENDICULAR_TOLERANCE_DEG),
                        "the issue's gate: perpendicular to the loading axis within 15 deg",
                    ));
                }
            }
            if !gated {
                let shorter = m.traces[0].length().min(m.traces[1].length())
                    / run.plate.model.lattice.spacing();
                ctx.check(Check::below(
                    &format!("{n}x{n} beta {beta} deg: 4 spacings less the shorter crack path"),
                    "spacings",
                    4.0 - shorter,
                    0.0,
                    "Section 3.4: cracks initiate at both tips of the pre-crack",
                    "quick fidelity: the angle gates apply from the standard fidelity; here each tip must grow a crack longer than 4 spacings",
                ));
            }
        }
        for (i, xy) in lattice_xy.iter().enumerate() {
            let mut row = vec![1e3 * xy[0], 1e3 * xy[1]];
            row.extend(final_damage.iter().map(|d| d[i]));
            finals.push(row);
        }
        ctx.table(&finals)?;
        ctx.table(&paths)?;
        ctx.figure(Figure::Maps {
            file: format!("{c}/fig16_final_paths.png"),
            title: format!("Fig. 16: final damage for every crack angle, {n}x{n}, {rate_name}"),
            table: format!("{c}/final_damage.csv"),
            x: "x_mm".into(),
            y: "y_mm".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            unit: "damage D [-]".into(),
            panels: finals.columns[2..]
                .iter()
                .map(|col| Panel {
                    value: col.clone(),
                    title: format!(
                        "beta = {} deg",
                        col.trim_start_matches("damage_beta").replace('p', ".")
                    ),
                })
                .collect(),
        });
        ctx.figure(Figure::Lines {
            file: format!("{c}/load_displacement.png"),
            title: "DLSP: pin load against the displacement of each pin along the loading axis"
                .into(),
            x_label: "pin displacement [mm]".into(),
            y_label: "pin load [kN]".into(),
            log_x: false,
            log_y: false,
            series: curves,
        });

        // speed-accuracy at the quick lattice, beta = 0: the paper's rate,
        // ten times it, and the quasi-static scheme (one angle: the
        // paper's rate alone costs some 2e5 steps)
        let qn = aa_plate::cells(Fidelity::Quick);
        let qs_betas: Vec<f64> = if ctx.fidelity == Fidelity::Quick {
            Vec::new()
        } else {
            vec![0.0]
        };
        let mut rate_series = Vec::new();
        for beta in qs_betas {
            let Some(&(_, mts)) = refs.iter().find(|(b, _)| (b - beta).abs() < 1e-9) else {
                continue;
            };
            for (scheme, rate) in [
                (Scheme::StepPerIncrement, aa_plate::RATE),
                (Scheme::StepPerIncrement, FAST_RATE),
                (Scheme::QuasiStatic, 0.0),
            ] {
                let r = run_one(ctx, qn, beta, scheme, rate.max(aa_plate::RATE), false)?;
                let qs = scheme == Scheme::QuasiStatic;
                let name = format!(
                    "load_{qn}_{}_beta{}",
                    if qs {
                        "qs".to_string()
                    } else {
                        format!("{:.0e}", r.rate * 1e3).replace('-', "m")
                    },
                    label(beta)
                );
                ctx.table(&aa_history(&name, &r.plate, &r.report, r.rate, r.preload))?;
                rate_series.push(Series {
                    table: format!("{c}/{name}.csv"),
                    x: "pin_displacement_mm".into(),
                    y: "load_kN".into(),
                    label: format!(
                        "beta = {beta} deg, {}",
                        if qs {
                            "quasi-static".to_string()
                        } else {
                            format!("{:.1e} mm/step", r.rate * 1e3)
                        }
                    ),
                    style: Style::Line,
                });
                speed.push(vec![
                    beta,
                    qn as f64,
                    if qs { 1.0 } else { 0.0 },
                    1e3 * r.rate,
                    r.m.increments as f64,
                    r.m.steps as f64,
                    r.seconds,
                    1e-3 * r.m.peak_load,
                    r.m.peak_load / mts.load,
                    r.m.initiation[0],
                    r.m.final_to_axis[0],
                    r.m.energy_ratio,
                ]);
            }
        }
        ctx.table(&speed)?;
        if !rate_series.is_empty() {
            ctx.figure(Figure::Lines {
                file: format!("{c}/rate_comparison.png"),
                title: format!(
                    "DLSP {qn}x{qn}: the paper's rate, ten times it, and quasi-static loading"
                ),
                x_label: "pin displacement [mm]".into(),
                y_label: "pin load [kN]".into(),
                log_x: false,
                log_y: false,
                series: rate_series,
            });
        }
        ctx.table(&loads)?;
        ctx.figure(Figure::Lines {
            file: format!("{c}/fig17_failure_loads.png"),
            title: "Fig. 17: failure load against crack angle, NLBM (peak pin load) and LEFM (FEM K + MTS)".into(),
            x_label: "crack angle beta [deg]".into(),
            y_label: "failure load [kN]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series {
                    table: format!("{c}/failure_loads.csv"),
                    x: "beta_deg".into(),
                    y: "nlbm_load_kN".into(),
                    label: format!("NLBM {n}x{n}, {rate_name}"),
                    style: Style::LinePoints,
                },
                Series {
                    table: format!("{c}/failure_loads.csv"),
                    x: "beta_deg".into(),
                    y: "mts_load_kN".into(),
                    label: "FEM K_I, K_II + MTS, K_Ic = sqrt(Gc E)".into(),
                    style: Style::LinePoints,
                },
            ],
        });
        ctx.note(
            "No experimental table of the DLSP failure loads was available to us (Fig. 17's \
             experimental points are not in the text): the failure loads are compared with \
             the LEFM prediction only, none is invented."
                .into(),
        );
        ctx.note(format!(
            "Loading rate: an elastic wave crosses about one cell per step and the plate is {n} \
             cells wide, so at 0.17e-5 mm/step the pins lag their equilibrium by about {:.1e} mm \
             against a first-break displacement of about 0.1 mm: the paper's rate is close to \
             quasi-static here (unlike the SEN plate's 0.002 mm/step), but the crack then grows \
             stably under the pins' displacement control over some 0.4 mm, 2e5 steps or more. \
             The gated runs (quick, standard) use {} to fit the time budget; speed_accuracy.csv \
             and rate_comparison.png set the paper's rate, ten times it and the quasi-static \
             scheme (relaxed after every increment and every breakage) side by side on the \
             {qn}x{qn} lattice for beta = 0 (standard fidelity and above).",
            n as f64 * 1.7e-6,
            rate_name
        ));
        Ok(())
    }
}
