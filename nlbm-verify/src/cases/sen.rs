//! The single-edge-notched plate (paper Section 3.2, Figs. 11 and 12): crack
//! path from the damage field, peak load against LEFM, energy balance, and
//! the cost of resolution and loading rate.
//!
//! The primary result is the rate-free one (the event-driven scheme,
//! `nlbm_core::solver::events`): the gates below judge it. The paper's
//! scheme (one relaxation step per increment) runs beside it as the
//! paper's method, with its rate study; its path and grip damage are
//! reported, not gated, because they follow the loading rate.

use super::{history_table, loading_of, VerifyCase};
use crate::compare::{Bound, Check, Gate, Tolerance};
use crate::context::Context;
use crate::error::Error;
use crate::io::Table;
use crate::plot::{Figure, Panel, Series, Style};
use nlbm_cases::scene::{name_of, SCHEMES};
use nlbm_cases::sen::{self, CrackPath, SenScene};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{LoadingReport, Snapshot};

// ---- Gates -----------------------------------------------------------------
//
// quantity ({}: the lattice, e.g. 24x72) | unit | reference (source) |
// tolerance | reason.

/// The crack runs from the notch tip through the whole ligament.
const LIGAMENT: Gate = Gate {
    quantity: "{}: fraction of the ligament cracked continuously from the notch tip",
    unit: "-",
    source: "Section 3.2: the crack runs from the notch tip until the plate fails",
    bound: Bound::Near {
        of: Some(1.0),
        tol: Tolerance::abs(0.0),
    },
    reason: "every particle column of the ligament must hold damaged particles: the run stops only at separation or at 5 % of the peak reaction",
};
/// Allowed deviation of the crack path from the notch line [spacings]: the
/// acceptance gate ("within two lattice spacings of the notch line").
const MAX_DEVIATION: f64 = 2.0;
/// The crack stays on the notch line (mode I).
const ON_NOTCH_LINE: Gate = Gate {
    quantity: "{}: largest crack-path deviation from the notch line",
    unit: "spacings",
    source: "Section 3.2 and LEFM: mode I, the crack stays on the notch plane",
    bound: Bound::Below(MAX_DEVIATION),
    reason: "the acceptance gate: within two lattice spacings of the notch line",
};
/// The grips hold: no damaged particle in the [`sen::GRIP_ROWS`] rows at
/// either loaded edge (strictly fewer than one).
const GRIPS_HOLD: Gate = Gate {
    quantity: "{}: damaged particles in the 3 rows at the grips",
    unit: "particles",
    source: "Section 3.2: the plate fails by the crack from the notch",
    bound: Bound::Below(1.0),
    reason:
        "the loaded rows must not tear off: damage there means the loading outruns the relaxation",
};
// the quantity names the grip rows
const _: () = assert!(sen::GRIP_ROWS == 3);
/// Why a paper-rate run whose relaxation fails fails the case.
const MUST_NOT_FAIL: &str = "the relaxation must not fail";
/// The fixed-grip LEFM fracture load of the plate (FEM), the reference of
/// the peak-load ratios (notes, no gate: the lattice has its own strength).
const FEM_SIF: &str = "sen-plate/sif.csv";

// ---- Settings of the runs ---------------------------------------------------

/// The slow step-per-increment rate of the speed-accuracy table [m/step]:
/// a tenth of the paper's, to show how far the paper's rate is from the
/// quasi-static limit.
const SLOW_RATE: f64 = 2e-7;
/// Notch lengths `a / W` of the sensitivity study [-]: the chosen 0.5 and
/// a short notch, 0.25, which lies on a cell boundary on the coarse
/// lattices of every fidelity (16, 24, 50 cells: 4, 6, 12.5 -> 12 cells).
const NOTCH_SENSITIVITY: [f64; 2] = [0.25, 0.5];
/// Evenly spaced frames of the ParaView series (`.pvd`), besides the load
/// stages [-].
const REPLAY_FRAMES: usize = 24;

/// The SEN plate case.
pub struct SenPlateCase;

impl VerifyCase for SenPlateCase {
    fn name(&self) -> &'static str {
        "sen-plate"
    }

    fn title(&self) -> &'static str {
        "Single-edge-notched plate: 2D crack growth"
    }

    fn paper(&self) -> &'static str {
        "Section 3.2, Figs. 11 and 12"
    }

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        ctx.choices(sen::choices());
        let fem = FemLoads::read()?;
        let scene = SenScene::at(ctx.fidelity);
        let dims = format!("{}x{}", scene.cells_x, scene.cells_y());
        let (rate_free, seconds) = rate_free_run(ctx, &scene)?;
        check_path(ctx, &format!("{dims} rate-free"), &rate_free);
        rate_free_notes(ctx, &dims, &rate_free, &fem);
        peak_trend(ctx, (&rate_free, seconds), &fem)?;
        let Some(main) = paper_rate_run(ctx, &scene)? else {
            return Ok(());
        };
        let m = measure(
            &main.plate,
            scene.notch_length(),
            &main.report,
            &main.plate.state,
        );
        main_notes(ctx, &dims, &scene, &m, &main.report);
        damage_stages(ctx, &dims, &scene, &main)?;
        let coarse = speed_study(ctx, &scene, &main)?;
        notch_study(ctx, coarse, &fem)
    }
}

/// The fixed-grip LEFM fracture loads of the FEM reference ([`FEM_SIF`]):
/// the grip reaction [N] and displacement per grip [m] at which
/// `K_I = sqrt(Gc E)`, by `a / W`.
struct FemLoads {
    rows: Vec<(f64, f64, f64)>,
}

impl FemLoads {
    /// # Errors
    /// The reference file missing or without its columns.
    fn read() -> Result<Self, Error> {
        let t = Table::read(&crate::reference::root().join(FEM_SIF))?;
        let (a, p, d) = (
            t.column("a_over_W")?,
            t.column("critical_reaction_N")?,
            t.column("critical_grip_displacement_m")?,
        );
        Ok(Self {
            rows: (0..a.len()).map(|i| (a[i], p[i], d[i])).collect(),
        })
    }

    /// `(reaction [N], displacement per grip [m])` at `a_over_w` (NaN when
    /// the reference has no row within 1e-6 of it).
    fn at(&self, a_over_w: f64) -> (f64, f64) {
        self.rows
            .iter()
            .find(|r| (r.0 - a_over_w).abs() < 1e-6)
            .map_or((f64::NAN, f64::NAN), |r| (r.1, r.2))
    }
}

/// The rate-free (event-driven) run of `scene`: what it measured and its
/// wall time [s]. Its history is table `load_rate_free_<cells>`.
///
/// # Errors
/// A solver error that stops the case.
fn rate_free_run(ctx: &mut Context, scene: &SenScene) -> Result<(Measured, f64), Error> {
    let mut plate = scene.build()?;
    let p = loading_of(&plate, Scheme::Events, Vec::new())?;
    let label = format!("rate-free {}x{}", scene.cells_x, scene.cells_y());
    let r = ctx.load(&label, &mut plate, &p)?;
    let name = format!("load_rate_free_{}", scene.cells_x);
    ctx.table(&sen_history(&name, &r))?;
    let seconds = ctx.last_run_seconds();
    Ok((
        measure(&plate, scene.notch_length(), &r, &plate.state),
        seconds,
    ))
}

/// The rate-free run's path, peak against the FEM fixed-grip load and
/// energy balance, as notes.
fn rate_free_notes(ctx: &mut Context, dims: &str, m: &Measured, fem: &FemLoads) {
    let (p_c, d_c) = fem.at(sen::NOTCH_LENGTH / sen::WIDTH);
    ctx.note(format!(
        "{dims} rate-free (event-driven, {} events): crack path max deviation {:.2} spacings, {} damaged particles in the grip rows, ligament cracked {:.2}; peak specimen force {:.3} kN at {:.4} mm per grip against the fixed-grip LEFM load {:.3} kN at {:.4} mm (FEM, {FEM_SIF}): ratio {:.3} (force), {:.3} (displacement); energy balance {:.3}",
        m.increments,
        m.path.max_deviation,
        m.path.grip_damaged,
        m.path.ligament_fraction(),
        1e-3 * m.peak_force,
        1e3 * m.peak_displacement,
        1e-3 * p_c,
        1e3 * d_c,
        m.peak_force / p_c,
        m.peak_displacement / d_c,
        m.energy_ratio
    ));
}

/// Lattice sizes (cells along W) of the peak-load trend at a fidelity:
/// the fidelity's and its neighbours.
fn trend_sizes(fidelity: Fidelity) -> [usize; 3] {
    match fidelity {
        Fidelity::Quick => [16, 24, 50],
        Fidelity::Standard => [24, 50, 100],
        Fidelity::Paper => [50, 100, 200],
    }
}

/// The rate-free peak load at three resolutions against the FEM
/// fixed-grip LEFM load: table `peak_trend`, figure and note.
///
/// # Errors
/// A solver or I/O error.
fn peak_trend(ctx: &mut Context, main: (&Measured, f64), fem: &FemLoads) -> Result<(), Error> {
    let c = ctx.case().to_string();
    let (p_c, d_c) = fem.at(sen::NOTCH_LENGTH / sen::WIDTH);
    let mut t = Table::new(
        "peak_trend",
        &[
            "cells_x",
            "spacing_mm",
            "events",
            "wall_s",
            "peak_force_kN",
            "peak_displacement_mm",
            "force_over_fem",
            "displacement_over_fem",
            "max_deviation_spacings",
        ],
    );
    let own = sen::cells_x(ctx.fidelity);
    let mut row = |n: usize, (m, secs): (&Measured, f64)| {
        t.push(vec![
            n as f64,
            1e3 * sen::WIDTH / n as f64,
            m.increments as f64,
            secs,
            1e-3 * m.peak_force,
            1e3 * m.peak_displacement,
            m.peak_force / p_c,
            m.peak_displacement / d_c,
            m.path.max_deviation,
        ]);
    };
    for n in trend_sizes(ctx.fidelity) {
        if n == own {
            row(n, main);
        } else {
            let scene = SenScene {
                cells_x: n,
                ..SenScene::at(ctx.fidelity)
            };
            let (m, secs) = rate_free_run(ctx, &scene)?;
            row(n, (&m, secs));
        }
    }
    let ratios: Vec<String> = t
        .rows
        .iter()
        .map(|r| format!("{}x{}: {:.3}", r[0], 3.0 * r[0], r[6]))
        .collect();
    ctx.note(format!(
        "peak_trend.csv: rate-free peak specimen force over the fixed-grip LEFM load ({:.3} kN, FEM) by resolution: {}. No gate: the lattice's strength is its own (bonds break at w0 from the pointwise strain, with no process zone resolved); the ratio falling toward 1 with the spacing would mean LEFM is the lattice's limit",
        1e-3 * p_c,
        ratios.join("; ")
    ));
    ctx.table(&t)?;
    ctx.figure(Figure::Lines {
        file: format!("{c}/peak_trend.png"),
        title: "SEN plate, rate-free: peak force over the FEM fixed-grip LEFM load".into(),
        x_label: "spacing 2R [mm]".into(),
        y_label: "peak force / LEFM [-]".into(),
        log_x: true,
        log_y: false,
        series: vec![Series {
            table: format!("{c}/peak_trend.csv"),
            x: "spacing_mm".into(),
            y: "force_over_fem".into(),
            label: "rate-free (event-driven)".into(),
            style: Style::LinePoints,
        }],
    });
    Ok(())
}

/// The paper's run at the case's fidelity.
struct Main {
    plate: Specimen<2>,
    report: LoadingReport<2>,
    /// Increments of the damage maps.
    stages: Vec<usize>,
    /// Wall time of one run [s].
    seconds: f64,
}

/// The paper's run, twice: the first finds the load stages, the second
/// (bit-identical: the driver is deterministic) keeps them. `None` (with
/// a failed check) when the relaxation failed.
fn paper_rate_run(ctx: &mut Context, scene: &SenScene) -> Result<Option<Main>, Error> {
    let label = format!("paper rate {}x{}", scene.cells_x, scene.cells_y());
    let mut plate = scene.build()?;
    let p = loading_of(&plate, Scheme::StepPerIncrement, Vec::new())?;
    let first = ctx.load(&format!("{label} (finding the stages)"), &mut plate, &p)?;
    let seconds = ctx.last_run_seconds();
    let stages = stages(&first);
    let mut plate = scene.build()?;
    let frames = replay_frames(first.increments, &stages);
    let p = loading_of(&plate, Scheme::StepPerIncrement, frames)?;
    let report = ctx.load(&label, &mut plate, &p)?;
    if (&report.stop, &report.history, &report.breakages)
        != (&first.stop, &first.history, &first.breakages)
    {
        return Err(Error::NotDeterministic { case: "SEN" });
    }
    if let Stop::SolverFailed(e) = &report.stop {
        ctx.check(Check::failed(
            "SEN plate loaded to failure",
            "-",
            "-",
            MUST_NOT_FAIL,
            e.to_string(),
        ));
        return Ok(None);
    }
    Ok(Some(Main {
        plate,
        report,
        stages,
        seconds,
    }))
}

/// The gates (on the rate-free run): the crack crosses the ligament along
/// the notch line, the grips hold.
fn check_path(ctx: &mut Context, dims: &str, m: &Measured) {
    ctx.check(LIGAMENT.check(dims, m.path.ligament_fraction()));
    ctx.check(ON_NOTCH_LINE.check(dims, m.path.max_deviation));
    ctx.check(GRIPS_HOLD.check(dims, m.path.grip_damaged as f64));
}

/// The path, the peak load against LEFM and the energy balance, as notes.
fn main_notes(ctx: &mut Context, dims: &str, scene: &SenScene, m: &Measured, r: &LoadingReport<2>) {
    let sigma_lefm = sen::lefm_failure_stress(sen::NOTCH_LENGTH);
    let init = m.path.angle(Some(sen::INITIATION_COLUMNS));
    let overall = m.path.angle(None);
    let ratio = m.nominal / sigma_lefm;
    ctx.note(format!(
        "{dims} at {} mm/step: crack path max deviation {:.2} spacings, damage band beyond \
         the two crack rows {:.2} spacings (grip rows excluded; {} damaged particles in the \
         grip rows), initiation angle {init:.2} deg (first {} columns), \
         overall path angle {overall:.2} deg; {} after {} increments",
        rate_label(scene.rate),
        m.path.max_deviation,
        m.path.damage_band,
        m.path.grip_damaged,
        sen::INITIATION_COLUMNS,
        if m.separated {
            "separated"
        } else {
            "reaction fell below the stop fraction"
        },
        m.increments
    ));
    ctx.note(format!(
        "{dims}: peak specimen force {:.3} kN (half the summed grip reaction) at {:.4} mm \
         per edge, nominal stress {:.2} MPa; LEFM (K_Ic = sqrt(Gc E) = {:.2} MPa sqrt(m), \
         F(0.5) = {:.3}) sigma_c = {:.2} MPa; NLBM/LEFM = {ratio:.3}. The LEFM formula is for \
         remote uniform tension, the grips here impose a uniform displacement (fixed grip): \
         a difference of order 10 % is expected from that alone, and the paper's rate is far \
         from quasi-static (speed-accuracy table).",
        1e-3 * m.peak_force,
        1e3 * m.peak_displacement,
        1e-6 * m.nominal,
        1e-6 * sen::toughness(),
        sen::geometry_factor(0.5),
        1e-6 * sigma_lefm,
    ));
    ctx.note(format!(
        "{dims}: energy balance dissipated / (Gc x crack length x h) = {:.3} \
         (dissipated {:.4} J, crack {:.1} mm); a clean crack breaking at w0 reads about 1/2 in \
         this bookkeeping (failure.rs), the excess is bonds broken above w0 and off the crack line",
        m.energy_ratio,
        r.dissipated_energy,
        1e3 * m.path.length()
    ));
}

/// Fig. 12: the load-displacement history, the damage maps at the load
/// stages, the ParaView replay and the final state.
fn damage_stages(
    ctx: &mut Context,
    dims: &str,
    scene: &SenScene,
    main: &Main,
) -> Result<(), Error> {
    let c = ctx.case().to_string();
    let (plate, r) = (&main.plate, &main.report);
    ctx.table(&sen_history("load_paper_rate", r))?;
    let staged: Vec<&Snapshot<2>> = r
        .snapshots
        .iter()
        .filter(|s| main.stages.contains(&s.increment))
        .collect();
    let mut maps = Table::new("damage_maps", &["x_mm", "y_mm"]);
    for s in &staged {
        maps.columns.push(format!("damage_inc{}", s.increment));
    }
    // the window |y - H/2| <= W/2 around the crack: the full 1:3 plate
    // draws the crack as a hairline
    for i in 0..plate.model.len() {
        let x = plate.model.lattice.position(i);
        if (x[1] - 0.5 * sen::HEIGHT).abs() > 0.5 * sen::WIDTH {
            continue;
        }
        let mut row = vec![1e3 * x[0], 1e3 * x[1]];
        row.extend(staged.iter().map(|s| s.damage[i]));
        maps.push(row);
    }
    ctx.table(&maps)?;
    let disp_at = |inc: usize| {
        r.history
            .iter()
            .find(|h| h.increment == inc)
            .map_or(f64::NAN, |h| h.displacement * 1e3)
    };
    ctx.figure(Figure::Maps {
        file: format!("{c}/fig12_damage_stages.png"),
        title: format!(
            "Fig. 12: damage at the load stages, {dims}, {} mm/step (window |y - H/2| <= W/2)",
            rate_label(scene.rate)
        ),
        table: format!("{c}/damage_maps.csv"),
        x: "x_mm".into(),
        y: "y_mm".into(),
        x_label: "x [mm]".into(),
        y_label: "y [mm]".into(),
        unit: "damage D [-]".into(),
        panels: staged
            .iter()
            .map(|s| Panel {
                value: format!("damage_inc{}", s.increment),
                title: format!("step {} ({:.3} mm/edge)", s.increment, disp_at(s.increment)),
            })
            .collect(),
    });
    ctx.vtu_series(&format!("sen_series_{dims}"), &plate.model, r)?;
    ctx.vtu(
        &format!("sen_final_{dims}"),
        &plate.model,
        &plate.state,
        &plate.elastic,
        plate.section,
    )
}

/// One run of the speed-accuracy table: lattice, scheme, rate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Variant {
    cells_x: usize,
    scheme: Scheme,
    rate: f64,
}

impl Variant {
    /// A rate-free run (the event scheme): no rate.
    fn quasi_static(&self) -> bool {
        self.scheme != Scheme::StepPerIncrement
    }

    /// Its label in the run list, e.g. `24x72 step-per-increment 0.0020 mm/step`
    /// (the scheme's scene name).
    fn label(&self) -> String {
        let per = if self.scheme == Scheme::StepPerIncrement {
            "step"
        } else {
            "increment"
        };
        let scheme = name_of(&SCHEMES, &self.scheme).replace('_', "-");
        if self.quasi_static() {
            return format!("{}x{} {scheme}", self.cells_x, 3 * self.cells_x);
        }
        format!(
            "{}x{} {scheme} {} mm/{per}",
            self.cells_x,
            3 * self.cells_x,
            rate_label(self.rate),
        )
    }

    /// Its curve's label in the load-displacement figure.
    fn curve(&self) -> String {
        format!(
            "{}x{}, {}",
            self.cells_x,
            3 * self.cells_x,
            if self.quasi_static() {
                "rate-free".to_string()
            } else {
                format!("{} mm/step", rate_label(self.rate))
            }
        )
    }
}

/// The runs of the speed-accuracy table at a fidelity: two resolutions x
/// two paper-like rates, a slow rate at the coarse one, and the rate-free
/// reference at the coarse one (the line the rates should reach).
fn variants(fidelity: Fidelity) -> Vec<Variant> {
    let resolutions = match fidelity {
        Fidelity::Quick => [16, 24],
        Fidelity::Standard => [24, 50],
        Fidelity::Paper => [50, 100],
    };
    let v = |cells_x, scheme, rate| Variant {
        cells_x,
        scheme,
        rate,
    };
    let mut runs = Vec::new();
    for &n in &resolutions {
        for rate in [sen::RATE, 2.0 * sen::RATE] {
            runs.push(v(n, Scheme::StepPerIncrement, rate));
        }
    }
    runs.push(v(resolutions[0], Scheme::StepPerIncrement, SLOW_RATE));
    runs.push(v(resolutions[0], Scheme::Events, 0.0));
    runs
}

/// The speed-accuracy table (the main run reused for its own variant),
/// its front, and the load-displacement figure of every run; returns the
/// coarse resolution.
fn speed_study(ctx: &mut Context, scene: &SenScene, main: &Main) -> Result<usize, Error> {
    let c = ctx.case().to_string();
    let runs = variants(ctx.fidelity);
    let mut speed = Table::new(
        "speed_accuracy",
        &[
            "cells_x",
            "spacing_mm",
            "quasi_static",
            "rate_mm_per_step",
            "increments",
            "adr_steps",
            "wall_s",
            "first_break_force_kN",
            "peak_force_kN",
            "peak_displacement_mm",
            "nlbm_over_lefm",
            "max_deviation_spacings",
            "grip_damaged",
            "initiation_angle_deg",
            "energy_ratio",
            "lefm_gap",
        ],
    );
    let mut series = vec![Series {
        table: format!("{c}/load_paper_rate.csv"),
        x: "displacement_mm".into(),
        y: "force_kN".into(),
        label: format!(
            "{}x{}, {} mm/step",
            scene.cells_x,
            scene.cells_y(),
            rate_label(scene.rate)
        ),
        style: Style::Line,
    }];
    for v in &runs {
        let is_main = v.cells_x == scene.cells_x && v.rate == scene.rate && !v.quasi_static();
        let (m, secs, steps) = if is_main {
            let m = measure(
                &main.plate,
                scene.notch_length(),
                &main.report,
                &main.plate.state,
            );
            (m, main.seconds, main.report.steps)
        } else {
            let (m, secs, steps) = speed_run(ctx, v, &mut series)?;
            (m, secs, steps)
        };
        speed.push(speed_row(v, &m, secs, steps));
    }
    speed_notes(ctx, &speed);
    ctx.table(&speed)?;
    pareto(ctx, &speed)?;
    ctx.figure(Figure::Lines {
        file: format!("{c}/load_displacement.png"),
        title: "SEN plate: specimen force against the displacement of each grip".into(),
        x_label: "grip displacement per edge [mm]".into(),
        y_label: "specimen force [kN]".into(),
        log_x: false,
        log_y: false,
        series,
    });
    ctx.note(
        "speed_accuracy.csv: the same plate at two resolutions and two rates per step; one \
         ADR step per increment, so at the paper's rate the loaded edges run ahead of the \
         relaxation (a signal crosses about one cell per step and the plate is 3 W / 2R cells \
         tall): the grip reaction jumps in the first steps to a level that grows with the rate \
         (the grip rows push into particles that have not yet followed), so the peak \
         reaction is not the quasi-static failure load, and it rises with resolution and \
         rate. The slow rate and the rate-free (event-driven) run show the \
         limit; the NLBM/LEFM ratio means something only for those."
            .into(),
    );
    Ok(runs[0].cells_x)
}

/// One run of the table (not the main run): loaded, its history written
/// and added to the figure's `series`; its measurement, wall time [s]
/// and ADR steps.
fn speed_run(
    ctx: &mut Context,
    v: &Variant,
    series: &mut Vec<Series>,
) -> Result<(Measured, f64, usize), Error> {
    // the rate-free run takes the grips' rates as the direction of its
    // proportional load only: the paper's
    let s = SenScene {
        cells_x: v.cells_x,
        rate: if v.quasi_static() { sen::RATE } else { v.rate },
        notch: sen::NOTCH_LENGTH,
    };
    let mut p = s.build()?;
    let params = loading_of(&p, v.scheme, Vec::new())?;
    let rr = ctx.load(&v.label(), &mut p, &params)?;
    let m = measure(&p, s.notch_length(), &rr, &p.state);
    let secs = ctx.last_run_seconds();
    let name = if v.quasi_static() {
        // the same run as the peak trend's at this size, which wrote it
        format!("load_rate_free_{}", v.cells_x)
    } else {
        let name = format!(
            "load_{}_{}",
            v.cells_x,
            rate_label(v.rate).replace('.', "p")
        );
        ctx.table(&sen_history(&name, &rr))?;
        name
    };
    let c = ctx.case().to_string();
    series.push(Series {
        table: format!("{c}/{name}.csv"),
        x: "displacement_mm".into(),
        y: "force_kN".into(),
        label: v.curve(),
        style: Style::Line,
    });
    Ok((m, secs, rr.steps))
}

/// The speed-accuracy row of one run.
fn speed_row(v: &Variant, m: &Measured, secs: f64, steps: usize) -> Vec<f64> {
    let sigma_lefm = sen::lefm_failure_stress(sen::NOTCH_LENGTH);
    let spacing = sen::WIDTH / v.cells_x as f64;
    vec![
        v.cells_x as f64,
        1e3 * spacing,
        if v.quasi_static() { 1.0 } else { 0.0 },
        1e3 * v.rate,
        m.increments as f64,
        steps as f64,
        secs,
        1e-3 * m.first_break_force,
        1e-3 * m.peak_force,
        1e3 * m.peak_displacement,
        m.nominal / sigma_lefm,
        m.path.max_deviation,
        m.path.grip_damaged as f64,
        m.path.angle(Some(sen::INITIATION_COLUMNS)),
        m.energy_ratio,
        (m.nominal / sigma_lefm - 1.0).abs(),
    ]
}

/// The NLBM/LEFM ratio of every run, as a note.
fn speed_notes(ctx: &mut Context, speed: &Table) {
    let summary: Vec<String> = speed
        .rows
        .iter()
        .map(|row| {
            format!(
                "{}x{} {}: {:.2}",
                row[0],
                3.0 * row[0],
                if row[2] > 0.0 {
                    "quasi-static".to_string()
                } else {
                    format!("{:.4} mm/step", row[3])
                },
                row[10]
            )
        })
        .collect();
    ctx.note(format!(
        "NLBM/LEFM peak nominal stress by run: {}",
        summary.join("; ")
    ));
}

/// Sensitivity to the open notch length: a/W = 0.25 and 0.5, rate-free,
/// on the `coarse` lattice, each against its own fixed-grip LEFM load
/// (FEM) and the remote-tension formula.
fn notch_study(ctx: &mut Context, coarse: usize, fem: &FemLoads) -> Result<(), Error> {
    let mut notch_t = Table::new(
        "notch_sensitivity",
        &[
            "cells_x",
            "a_over_w",
            "peak_force_kN",
            "fem_force_kN",
            "force_over_fem",
            "nominal_MPa",
            "remote_lefm_MPa",
            "nominal_over_remote_lefm",
            "max_deviation_spacings",
            "energy_ratio",
        ],
    );
    let mut lines = Vec::new();
    for a_w in NOTCH_SENSITIVITY {
        let s = SenScene {
            cells_x: coarse,
            rate: sen::RATE,
            notch: a_w * sen::WIDTH,
        };
        let a = s.notch_length();
        let mut p = s.build()?;
        let label = format!(
            "{}x{} notch a/W = {:.3} rate-free",
            s.cells_x,
            s.cells_y(),
            a / sen::WIDTH,
        );
        let params = loading_of(&p, Scheme::Events, Vec::new())?;
        let rr = ctx.load(&label, &mut p, &params)?;
        let mm = measure(&p, a, &rr, &p.state);
        let lefm = sen::lefm_failure_stress(a);
        // the notch lies on a cell boundary at every coarse size
        // (NOTCH_SENSITIVITY), so the FEM row of the nominal a/W is its own
        let (p_c, _) = fem.at(a_w);
        notch_t.push(vec![
            s.cells_x as f64,
            a / sen::WIDTH,
            1e-3 * mm.peak_force,
            1e-3 * p_c,
            mm.peak_force / p_c,
            1e-6 * mm.nominal,
            1e-6 * lefm,
            mm.nominal / lefm,
            mm.path.max_deviation,
            mm.energy_ratio,
        ]);
        lines.push(format!(
            "a/W = {:.3}: {:.2} kN vs fixed-grip LEFM {:.2} kN, ratio {:.3}",
            a / sen::WIDTH,
            1e-3 * mm.peak_force,
            1e-3 * p_c,
            mm.peak_force / p_c
        ));
    }
    ctx.table(&notch_t)?;
    ctx.note(format!(
        "notch-length sensitivity ({}x{}, rate-free): {}. A ratio that stays put across \
         a/W means the lattice follows the LEFM dependence on the notch up to a constant \
         factor.",
        coarse,
        3 * coarse,
        lines.join("; ")
    ));
    Ok(())
}

/// What one run measured.
struct Measured {
    /// Specimen force at the peak [N]: half the driver's reaction, which
    /// sums both grips.
    peak_force: f64,
    /// Per-edge displacement at the peak [m].
    peak_displacement: f64,
    /// Peak nominal stress `F / (W h)` [Pa].
    nominal: f64,
    /// Specimen force at the increment of the first break [N].
    first_break_force: f64,
    /// Dissipated energy / (Gc x crack length x h) [-].
    energy_ratio: f64,
    path: CrackPath,
    increments: usize,
    separated: bool,
}

fn measure(plate: &Specimen<2>, notch: f64, r: &LoadingReport<2>, state: &State<2>) -> Measured {
    let damage: Vec<f64> = (0..plate.model.len())
        .map(|i| state.damage(&plate.model, i))
        .collect();
    let path = CrackPath::measure(&plate.model.lattice, &damage, notch);
    let peak = r
        .history
        .iter()
        .max_by(|a, b| a.reaction.total_cmp(&b.reaction));
    let peak_force = 0.5 * r.peak_reaction;
    let area = path.length() * sen::THICKNESS;
    let energy_ratio = if area > 0.0 {
        nlbm_core::failure::energy_balance(r.dissipated_energy, sen::fracture_energy(), area)
            .unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    let first_break_force = r
        .breakages
        .first()
        .and_then(|b| r.history.iter().find(|h| h.increment == b.increment))
        .map_or(f64::NAN, |h| 0.5 * h.reaction);
    Measured {
        first_break_force,
        peak_force,
        peak_displacement: peak.map_or(f64::NAN, |h| h.displacement),
        nominal: peak_force / (sen::WIDTH * sen::THICKNESS),
        energy_ratio,
        path,
        increments: r.increments,
        separated: r.stop == Stop::Separated,
    }
}

/// The history table: displacement per edge, specimen force = half the
/// driver's reaction (which sums both grips).
fn sen_history(name: &str, r: &LoadingReport<2>) -> Table {
    history_table(
        name,
        r,
        ("displacement_mm", &|h| h.displacement),
        ("force_kN", &|reaction| 0.5 * reaction),
    )
}

/// Increments of the damage maps: first break, half the run's breakages,
/// peak reaction, last increment (sorted, distinct).
fn stages(r: &LoadingReport<2>) -> Vec<usize> {
    let mut s = Vec::new();
    if let Some(b) = r.breakages.first() {
        s.push(b.increment);
    }
    if let Some(b) = r.breakages.get(r.breakages.len() / 2) {
        s.push(b.increment);
    }
    if let Some(h) = r
        .history
        .iter()
        .max_by(|a, b| a.reaction.total_cmp(&b.reaction))
    {
        s.push(h.increment);
    }
    s.push(r.increments);
    s.sort_unstable();
    s.dedup();
    s
}

/// The speed-accuracy front of the runs in `speed` (the `speed_accuracy`
/// table): |NLBM/LEFM - 1| of the peak nominal stress against wall time,
/// every run as a point, the non-dominated runs as the front, and the runs
/// at the lattice sizes of the three fidelities at the paper's rate marked.
///
/// # Errors
/// I/O errors of the tables.
fn pareto(ctx: &mut Context, speed: &Table) -> Result<(), Error> {
    let c = ctx.case().to_string();
    let col = |name: &str| speed.columns.iter().position(|x| x == name);
    let (Some(cells), Some(qs), Some(rate), Some(wall), Some(gap)) = (
        col("cells_x"),
        col("quasi_static"),
        col("rate_mm_per_step"),
        col("wall_s"),
        col("lefm_gap"),
    ) else {
        return Err(Error::NoColumn {
            table: speed.name.clone(),
            column: "a column of the front".into(),
            columns: speed.columns.clone(),
        });
    };
    let mut rows: Vec<&Vec<f64>> = speed.rows.iter().filter(|r| r[gap].is_finite()).collect();
    rows.sort_by(|a, b| a[wall].total_cmp(&b[wall]));
    let mut front = Table::new("pareto_front", &["wall_s", "lefm_gap", "cells_x"]);
    let mut best = f64::INFINITY;
    for r in &rows {
        if r[gap] < best {
            best = r[gap];
            front.push(vec![r[wall], r[gap], r[cells]]);
        }
    }
    let mut marks = Table::new("pareto_fidelities", &["wall_s", "lefm_gap", "cells_x"]);
    let sizes = [Fidelity::Quick, Fidelity::Standard, Fidelity::Paper].map(sen::cells_x);
    for r in &rows {
        let paper_rate = (r[rate] - 1e3 * sen::RATE).abs() <= 1e-9 * r[rate].abs();
        if r[qs] == 0.0 && paper_rate && sizes.contains(&(r[cells] as usize)) {
            marks.push(vec![r[wall], r[gap], r[cells]]);
        }
    }
    ctx.table(&front)?;
    ctx.table(&marks)?;
    ctx.figure(Figure::Lines {
        file: format!("{c}/pareto.png"),
        title: "SEN plate: |NLBM/LEFM - 1| of the peak stress against wall time (front: no faster run is closer)".into(),
        x_label: "wall time [s]".into(),
        y_label: "|NLBM/LEFM - 1| [-]".into(),
        log_x: true,
        log_y: true,
        series: vec![
            Series {
                table: format!("{c}/speed_accuracy.csv"),
                x: "wall_s".into(),
                y: "lefm_gap".into(),
                label: "every run (resolution x rate x scheme)".into(),
                style: Style::Points,
            },
            Series {
                table: format!("{c}/pareto_front.csv"),
                x: "wall_s".into(),
                y: "lefm_gap".into(),
                label: "front".into(),
                style: Style::LinePoints,
            },
            Series {
                table: format!("{c}/pareto_fidelities.csv"),
                x: "wall_s".into(),
                y: "lefm_gap".into(),
                label: format!(
                    "fidelity sizes at the paper's rate (quick {}, standard {}, paper {} cells)",
                    sizes[0], sizes[1], sizes[2]
                ),
                style: Style::Points,
            },
        ],
    });
    ctx.note(format!(
        "pareto.png / pareto_front.csv: the speed-accuracy front of the runs above; the gap to \
         LEFM is |NLBM/LEFM - 1| of the peak nominal stress, which includes the lattice's own \
         strength bias (~2x even quasi-static with fixed grips) besides the rate and resolution \
         errors. Front (wall s, gap): {}",
        front
            .rows
            .iter()
            .map(|r| format!("({:.2}, {:.3})", r[0], r[1]))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(())
}

/// Frames of the ParaView replay: the load stages and [`REPLAY_FRAMES`]
/// increments evenly spread over a run of `increments`.
fn replay_frames(increments: usize, stages: &[usize]) -> Vec<usize> {
    let mut f: Vec<usize> = (1..=REPLAY_FRAMES)
        .map(|k| (k * increments).div_ceil(REPLAY_FRAMES).max(1))
        .chain(stages.iter().copied())
        .collect();
    f.sort_unstable();
    f.dedup();
    f
}

fn rate_label(rate: f64) -> String {
    format!("{:.4}", rate * 1e3)
}
