//! The Jenq-Shah beam (paper Section 3.3, Figs. 13 and 14): a 3D beam with
//! an offset notch in three-point bending; crack path and failure angle from
//! the damage field, peak load, energy balance, and how the failure angle
//! follows the loading rate, the resolution and the (unknown) notch offset.
//!
//! The primary result is the rate-free one (the event-driven scheme): the
//! gates judge it. The paper's scheme (one relaxation step per increment)
//! runs beside it as the paper's method with its rate study; its angle is
//! reported, not gated, because it follows the loading rate.

use super::{history_table, loading_of, rate_figures, RateQuantity, VerifyCase};
use crate::compare::{Bound, Check, Gate, KnownGap, Tolerance};
use crate::context::Context;
use crate::crack_trace::path_distance;
use crate::error::Error;
use crate::io::Table;
use crate::plot::{Figure, Panel, Series, Style};
use crate::reference;
use nlbm_cases::jenq_shah::{self as js, BeamPath, BeamScene};
use nlbm_cases::scene::{name_of, SCHEMES};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;

// ---- Gates -----------------------------------------------------------------
//
// quantity ({}: the lattice, e.g. 53x5x12) | unit | reference (source) |
// tolerance | reason.

/// The crack runs from the notch tip to the load zone.
const LIGAMENT: Gate = Gate {
    quantity: "{}: fraction of the ligament (notch tip to load zone) cracked continuously",
    unit: "-",
    source: "Section 3.3: the crack runs from the notch tip to the middle of the beam until it fails",
    bound: Bound::Near {
        of: Some(1.0),
        tol: Tolerance::abs(0.0),
    },
    reason: "every particle layer from the tip to the load zone must hold damaged particles: the run stops only when the load has fallen to 5 % of its peak",
};
/// Allowed deviation of the failure angle from the paper's 28 degrees
/// [deg]: the acceptance gate.
const ANGLE_TOLERANCE: f64 = 5.0;
/// The failure angle of the rate-free run, gated from the standard
/// fidelity (the quick lattice has too few layers to resolve an angle).
const FAILURE_ANGLE: Gate = Gate {
    quantity: "{}: failure angle beta",
    unit: "deg",
    source: "Section 3.3: beta = 28 deg (Fig. 14)",
    bound: Bound::Near {
        of: Some(js::PAPER_FAILURE_ANGLE),
        tol: Tolerance::abs(ANGLE_TOLERANCE),
    },
    reason: "the acceptance gate: 28 +/- 5 deg, measured as stated in the choices (chord from the notch tip to the crack's highest point below the load zone, from the vertical)",
};
/// The failure angle of the rate-free run against the incremental-LEFM
/// path grown from the case's notch (from the standard fidelity, as
/// [`FAILURE_ANGLE`]).
const LEFM_FAILURE_ANGLE: Gate = Gate {
    quantity: "{}: failure angle beta minus the incremental-LEFM failure angle",
    unit: "deg",
    source: "reference-data/jenq-shah-beam/crack_path_offset25.4mm.csv (incremental LEFM on \
             the 2D section, MTS kinks, remeshed slit-crack FEM)",
    bound: Bound::Near {
        of: Some(0.0),
        tol: Tolerance::abs(ANGLE_TOLERANCE),
    },
    reason: "the failure angle's 5 deg against the mechanics' path for the case's span, notch \
             and offset (the paper's 28 deg comes with no offset; LEFM gives 10.2 deg at the \
             case's 25.4 mm), measured the same way: the chord from the notch tip to the \
             path's end below the load zone, from the vertical",
};
/// Sampling of the paths for [`path_distance`] [m]: that of the LEFM
/// references' own convergence study.
const PATH_SAMPLE: f64 = 1e-4;
/// Why the rate-free beam misses [`LEFM_FAILURE_ANGLE`].
const LEFM_ANGLE_REASON: &str = "rate-free, the crack runs straight up from the notch tip \
     along a lattice column (measured 0.0 deg at 105x10x24, 3.3 deg at 209x20x48) where LEFM \
     turns it 10.2 deg towards the load line: the cubic lattice's fracture anisotropy, as for \
     the paper's angle; crack-direction tracking, which removes it in 2D, has no 3D crack front";
/// Why the rate-free beam misses [`FAILURE_ANGLE`].
const ANGLE_REASON: &str = "rate-free, the crack runs straight up from the notch tip along a \
     lattice column (measured 0.0 deg at 105x10x24, 3.3 deg at 209x20x48): the cubic \
     lattice's fracture anisotropy (the lattice-orientation case: cracks follow lattice axes or \
     diagonals). The paper's 28 deg is approached only by the paper's one-step-per-increment \
     scheme, whose angle follows the loading rate (this case's rate study and its \
     rate_study_failure_angle_deg.png)";
/// Where that is documented.
const ANGLE_DOCUMENTED: &str = "docs/valid-ranges.md \"Crack paths follow the lattice\"; \
     reports/standard/report.md (jenq-shah-beam, the rate-free notes)";
/// The gates the model misses: the rate-free failure angle at the
/// standard lattice (measured) and at the paper's (the same mechanism; the
/// paper report measures it, and a pass there fails the run as an
/// unexpected pass).
const KNOWN_GAPS: &[KnownGap] = &[
    KnownGap {
        quantity: "105x10x24 rate-free: failure angle beta",
        fidelities: &[Fidelity::Standard],
        reason: ANGLE_REASON,
        documented: ANGLE_DOCUMENTED,
    },
    KnownGap {
        quantity: "209x20x48 rate-free: failure angle beta",
        fidelities: &[Fidelity::Paper],
        reason: ANGLE_REASON,
        documented: ANGLE_DOCUMENTED,
    },
    KnownGap {
        quantity:
            "105x10x24 rate-free: failure angle beta minus the incremental-LEFM failure angle",
        fidelities: &[Fidelity::Standard],
        reason: LEFM_ANGLE_REASON,
        documented: ANGLE_DOCUMENTED,
    },
    KnownGap {
        quantity:
            "209x20x48 rate-free: failure angle beta minus the incremental-LEFM failure angle",
        fidelities: &[Fidelity::Paper],
        reason: LEFM_ANGLE_REASON,
        documented: ANGLE_DOCUMENTED,
    },
];
/// Why a run whose relaxation fails fails the case.
const MUST_NOT_FAIL: &str = "the relaxation must not fail";

// ---- Settings of the runs ---------------------------------------------------

/// The slow step-per-increment rate of the speed-accuracy table [m/step]:
/// a quarter of the paper's, to show how far the paper's rate is from the
/// quasi-static limit.
const SLOW_RATE: f64 = 2.5e-9;
/// Keep fields every this many increments [-] (the damage maps are picked
/// from them after the run, so the run is not repeated).
const SNAPSHOT_EVERY: usize = 500;

/// Cells over the depth of the coarse lattice of the rate and offset
/// studies [-]: the quick lattice at quick fidelity (its main run is
/// reused, which keeps the CI time down), 16 at standard (12 cells leave
/// four layers between the tip and the load zone, too few to resolve an
/// angle), 24 at paper fidelity.
fn coarse_cells_z(fidelity: Fidelity) -> usize {
    match fidelity {
        Fidelity::Quick => js::cells_z(Fidelity::Quick),
        Fidelity::Standard => 16,
        Fidelity::Paper => js::cells_z(Fidelity::Standard),
    }
}

/// The Jenq-Shah beam case.
pub struct JenqShahBeamCase;

impl VerifyCase for JenqShahBeamCase {
    fn name(&self) -> &'static str {
        "jenq-shah-beam"
    }

    fn title(&self) -> &'static str {
        "Jenq-Shah beam: 3D mixed-mode crack from an offset notch"
    }

    fn paper(&self) -> &'static str {
        "Section 3.3, Figs. 13 and 14"
    }

    fn known_gaps(&self) -> &'static [KnownGap] {
        KNOWN_GAPS
    }

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        ctx.choices(js::choices());
        let scene = BeamScene::at(ctx.fidelity);
        let [nx, ny, nz] = scene.cells();
        let dims = format!("{nx}x{ny}x{nz}");
        let (_, rf, free) = run_scene(ctx, &scene, Scheme::Events, Vec::new())?;
        let lefm = LefmPath::read(&scene)?;
        check_path(ctx, &format!("{dims} rate-free"), &free, &lefm);
        lefm_notes(ctx, &dims, &scene, &free, &lefm)?;
        main_notes(ctx, &dims, (Scheme::Events, &scene), &free, &rf);
        drop(rf);
        // the paper's run, with fields kept every SNAPSHOT_EVERY increments
        let snaps: Vec<usize> = (1..=js::MAX_INCREMENTS / SNAPSHOT_EVERY)
            .map(|k| k * SNAPSHOT_EVERY)
            .collect();
        let (beam, r, m) = run_scene(ctx, &scene, Scheme::StepPerIncrement, snaps)?;
        if let Stop::SolverFailed(e) = &r.stop {
            ctx.check(Check::failed(
                &format!("{dims}: beam loaded to failure"),
                "-",
                "-",
                MUST_NOT_FAIL,
                e.to_string(),
            ));
            return Ok(());
        }
        main_notes(ctx, &dims, (Scheme::StepPerIncrement, &scene), &m, &r);
        path_and_stages(ctx, &dims, &scene, &beam, &r, &m)?;
        drop((beam, r));
        let done = speed_study(ctx, &dims, &scene, m)?;
        rate_study_figures(ctx, &scene, &free, &done)?;
        offset_study(ctx, &done)
    }
}

/// Loads one scene to failure with `scheme` and measures it.
fn run_scene(
    ctx: &mut Context,
    scene: &BeamScene,
    scheme: Scheme,
    snapshots: Vec<usize>,
) -> Result<(Specimen<3>, LoadingReport<3>, Measured), Error> {
    let mut beam = scene.build()?;
    let [nx, ny, nz] = scene.cells();
    let label = format!(
        "{nx}x{ny}x{nz} {}, offset {:.1} mm",
        scheme_label(scheme, scene.rate),
        1e3 * scene.built_offset()
    );
    let p = loading_of(&beam, scheme, snapshots)?;
    let r = ctx.load(&label, &mut beam, &p)?;
    let m = measure(scene, &beam, &r, ctx.last_run_seconds());
    Ok((beam, r, m))
}

/// The crack path gates (on the rate-free run): through the ligament, and
/// the failure angle against the paper's and against LEFM's from the
/// standard fidelity.
fn check_path(ctx: &mut Context, dims: &str, m: &Measured, lefm: &LefmPath) {
    ctx.check(LIGAMENT.check(dims, m.path.ligament_fraction()));
    if ctx.fidelity != Fidelity::Quick {
        let beta = m.path.failure_angle();
        ctx.check(FAILURE_ANGLE.check(dims, beta));
        ctx.check(
            LEFM_FAILURE_ANGLE
                .check(dims, beta - lefm.failure_angle)
                .sourced(&lefm.source),
        );
    }
}

/// The incremental-LEFM crack path of a beam's notch offset, moved onto the
/// lattice's notch tip.
struct LefmPath {
    /// `(x, z)` from the notch tip [m].
    points: Vec<[f64; 2]>,
    /// Its failure angle [deg], as [`BeamPath::failure_angle`].
    failure_angle: f64,
    /// The file.
    source: String,
}

impl LefmPath {
    /// The path of `scene`'s asked notch offset
    /// (reference-data/jenq-shah-beam/crack_path_offset*.csv), translated
    /// so that it starts at the lattice's notch tip (the lattice builds the
    /// notch on a cell boundary, within half a spacing of the nominal one).
    ///
    /// # Errors
    /// No file for the offset, a non-finite value, or fewer than two points.
    fn read(scene: &BeamScene) -> Result<Self, Error> {
        let rel = format!(
            "jenq-shah-beam/crack_path_offset{:.1}mm.csv",
            1e3 * scene.offset
        );
        let source = format!("reference-data/{rel}");
        let t = Table::read(&reference::root().join(&rel))?;
        let (x, y) = (t.column("x_m")?, t.column("y_m")?);
        let mut points = Vec::with_capacity(x.len());
        let tip = [scene.notch_x(), js::NOTCH_DEPTH];
        for i in 0..x.len() {
            if !(x[i].is_finite() && y[i].is_finite()) {
                return Err(Error::NonFinite {
                    path: source,
                    row: i + 2,
                });
            }
            points.push([x[i] - x[0] + tip[0], y[i] - y[0] + tip[1]]);
        }
        let Some(&end) = points.last().filter(|_| points.len() >= 2) else {
            return Err(Error::NoRow {
                path: source,
                what: "two path points".into(),
            });
        };
        Ok(Self {
            failure_angle: (end[0] - tip[0]).atan2(end[1] - tip[1]).to_degrees(),
            points,
            source,
        })
    }
}

/// The rate-free path against LEFM's: a note, and the LEFM path beside
/// crack_path.csv's columns.
fn lefm_notes(
    ctx: &mut Context,
    dims: &str,
    scene: &BeamScene,
    m: &Measured,
    lefm: &LefmPath,
) -> Result<(), Error> {
    let mut t = Table::new("lefm_path", &["z_mm", "x_mm", "x_minus_notch_mm"]);
    for p in &lefm.points {
        t.push(vec![1e3 * p[1], 1e3 * p[0], 1e3 * (p[0] - scene.notch_x())]);
    }
    ctx.table(&t)?;
    let d = path_distance(&m.path.polyline(), &lefm.points, PATH_SAMPLE);
    ctx.note(format!(
        "{dims} rate-free against the incremental-LEFM path of the same span, notch and \
         offset ({}; lefm_path.csv, moved onto the lattice's notch tip): failure angle \
         {:.1} deg against LEFM's {:.1} deg (the paper's {} deg); the path's largest distance \
         from LEFM's over their common {:.1} mm is {:.2} mm ({:.2} spacings), the mean {:.2} mm",
        lefm.source,
        m.path.failure_angle(),
        lefm.failure_angle,
        js::PAPER_FAILURE_ANGLE,
        d.map_or(f64::NAN, |d| 1e3 * d.common),
        d.map_or(f64::NAN, |d| 1e3 * d.max),
        d.map_or(f64::NAN, |d| d.max / scene.spacing()),
        d.map_or(f64::NAN, |d| 1e3 * d.mean),
    ));
    Ok(())
}

/// The path and the peak load with the energy balance, as notes.
fn main_notes(
    ctx: &mut Context,
    dims: &str,
    (scheme, scene): (Scheme, &BeamScene),
    m: &Measured,
    r: &LoadingReport<3>,
) {
    let beta = m.path.failure_angle();
    ctx.note(format!(
        "{dims} at {}: failure angle beta = {beta:.1} deg (chord from the notch tip to the \
         highest continuous path point, z = {:.1} mm; it ends {:.1} mm from the load line), \
         least-squares path angle {:.1} deg, initiation angle {:.1} deg (first {} layers); \
         {} of {} layers cracked continuously; {} damaged particles in the load zone; \
         stopped after {} increments",
        scheme_label(scheme, scene.rate),
        m.path
            .points
            .get(m.path.continuous_layers.saturating_sub(1))
            .map_or(f64::NAN, |p| 1e3 * p[0]),
        1e3 * m.path.miss_distance(),
        m.path.fitted_angle(None),
        m.path.fitted_angle(Some(js::INITIATION_LAYERS)),
        js::INITIATION_LAYERS,
        m.path.continuous_layers,
        m.path.ligament_layers,
        m.path.load_zone_damaged,
        m.increments,
    ));
    ctx.note(format!(
        "{dims} {}: peak load {:.3} kN at a load-line displacement of {:.4} mm; energy balance \
         dissipated / (Gc x crack area) = {:.3} (dissipated {:.4e} J, crack area = path \
         length {:.1} mm x thickness {:.1} mm); a clean crack breaking at w0 reads about 1/2 \
         in this bookkeeping (failure.rs), the excess is bonds broken above w0 and off the \
         path",
        scheme_label(scheme, scene.rate),
        1e-3 * m.peak_load,
        1e3 * m.peak_displacement,
        m.energy_ratio,
        r.dissipated_energy,
        1e3 * m.path.length(),
        1e3 * scene.cells()[1] as f64 * scene.spacing(),
    ));
}

/// Fig. 14: the crack path, the load-displacement history, the damage maps
/// of the mid-thickness slice at the load stages and the final state.
fn path_and_stages(
    ctx: &mut Context,
    dims: &str,
    scene: &BeamScene,
    beam: &Specimen<3>,
    r: &LoadingReport<3>,
    m: &Measured,
) -> Result<(), Error> {
    let mut path_t = Table::new("crack_path", &["z_mm", "x_mm", "x_minus_notch_mm"]);
    for p in &m.path.points {
        path_t.push(vec![1e3 * p[0], 1e3 * p[1], 1e3 * (p[1] - scene.notch_x())]);
    }
    ctx.table(&path_t)?;
    ctx.table(&beam_history("load_paper_rate", r))?;
    let st = stages(r);
    let centre = 0.5 * (scene.notch_x() + scene.load_x());
    ctx.table(&damage_maps(beam, r, &st, centre))?;
    fig14(ctx, dims, scene, r, &st, centre);
    ctx.vtu(
        &format!("beam_final_{dims}"),
        &beam.model,
        &beam.state,
        &beam.elastic,
        Section::Solid,
    )
}

/// The damage of the mid-thickness slice at the stages `st` and at the
/// end, in the window `|x - centre| <= H` around the notch and the load
/// line (the whole 4.3:1 beam draws the crack as a hairline).
fn damage_maps(beam: &Specimen<3>, r: &LoadingReport<3>, st: &[usize], centre: f64) -> Table {
    let lat = &beam.model.lattice;
    let mid_y = lat.counts()[1] / 2;
    let mut maps = Table::new("damage_maps", &["x_mm", "z_mm"]);
    for s in st {
        maps.columns.push(format!("damage_inc{s}"));
    }
    maps.columns.push("damage_final".into());
    for i in 0..beam.model.len() {
        let g = lat.grid(i);
        let x = lat.position(i);
        if g[1] != mid_y || (x[0] - centre).abs() > js::DEPTH {
            continue;
        }
        let mut row = vec![1e3 * x[0], 1e3 * x[2]];
        for s in st {
            let snap = r.snapshots.iter().find(|k| k.increment == *s);
            row.push(snap.map_or(f64::NAN, |k| k.damage[i]));
        }
        row.push(beam.state.damage(&beam.model, i));
        maps.push(row);
    }
    maps
}

fn fig14(
    ctx: &mut Context,
    dims: &str,
    scene: &BeamScene,
    r: &LoadingReport<3>,
    st: &[usize],
    centre: f64,
) {
    let c = ctx.case().to_string();
    let disp_at = |inc: usize| {
        r.history
            .iter()
            .find(|h| h.increment == inc)
            .map_or(f64::NAN, |h| 1e3 * h.displacement)
    };
    let mut panels: Vec<Panel> = st
        .iter()
        .map(|s| Panel {
            value: format!("damage_inc{s}"),
            title: format!("step {s} ({:.4} mm)", disp_at(*s)),
        })
        .collect();
    panels.push(Panel {
        value: "damage_final".into(),
        title: format!(
            "final, step {} ({:.4} mm)",
            r.increments,
            disp_at(r.increments)
        ),
    });
    ctx.figure(Figure::Maps {
        file: format!("{c}/fig14_damage_stages.png"),
        title: format!(
            "Fig. 14: damage on the mid-thickness slice, {dims}, {} (window |x - {:.0} mm| <= H)",
            scheme_label(Scheme::StepPerIncrement, scene.rate),
            1e3 * centre
        ),
        table: format!("{c}/damage_maps.csv"),
        x: "x_mm".into(),
        y: "z_mm".into(),
        x_label: "x [mm]".into(),
        y_label: "z [mm]".into(),
        unit: "damage D [-]".into(),
        panels,
    });
}

/// A measured run of the rate study: cells over the depth, scheme, rate
/// [m/step].
type Done = (usize, Scheme, f64, Measured);

/// The speed-accuracy study: the paper's rate at two resolutions, twice
/// and a quarter of it on the coarse lattice (from the standard fidelity
/// up). The quasi-static scheme is left out: it relaxes the whole beam in
/// bending after every increment and every breakage, an estimated hour or
/// more even on the coarse lattice; the quarter rate shows how far the
/// paper's rate is from that limit. Returns every measured run, the main
/// one `main` first.
fn speed_study(
    ctx: &mut Context,
    dims: &str,
    scene: &BeamScene,
    main: Measured,
) -> Result<Vec<Done>, Error> {
    let c = ctx.case().to_string();
    let coarse = coarse_cells_z(ctx.fidelity);
    let mut runs: Vec<(usize, Scheme, f64)> = Vec::new();
    if ctx.fidelity != Fidelity::Quick {
        runs.push((coarse, Scheme::StepPerIncrement, js::RATE));
        runs.push((coarse, Scheme::StepPerIncrement, 2.0 * js::RATE));
        runs.push((coarse, Scheme::StepPerIncrement, SLOW_RATE));
    }
    let mut done = vec![(scene.cells_z, Scheme::StepPerIncrement, scene.rate, main)];
    let mut series = vec![Series {
        table: format!("{c}/load_paper_rate.csv"),
        x: "displacement_mm".into(),
        y: "load_kN".into(),
        label: format!(
            "{dims}, {}",
            scheme_label(Scheme::StepPerIncrement, scene.rate)
        ),
        style: Style::Line,
    }];
    for (cz, scheme, rate) in runs {
        let s = BeamScene {
            cells_z: cz,
            rate,
            offset: js::NOTCH_OFFSET,
        };
        let (_, rr, mm) = run_scene(ctx, &s, scheme, Vec::new())?;
        let [sx, sy, _] = s.cells();
        let name = format!(
            "load_{cz}_{}{}",
            if scheme == Scheme::QuasiStatic {
                "qs_"
            } else {
                ""
            },
            short(rate * 1e3)
        )
        .replace(['.', '-'], "p");
        ctx.table(&beam_history(&name, &rr))?;
        series.push(Series {
            table: format!("{c}/{name}.csv"),
            x: "displacement_mm".into(),
            y: "load_kN".into(),
            label: format!("{sx}x{sy}x{cz}, {}", scheme_label(scheme, rate)),
            style: Style::Line,
        });
        done.push((cz, scheme, rate, mm));
    }
    speed_table(ctx, &done)?;
    ctx.figure(Figure::Lines {
        file: format!("{c}/load_displacement.png"),
        title: "Jenq-Shah beam: load against the load-line displacement".into(),
        x_label: "load-line displacement [mm]".into(),
        y_label: "load P [kN]".into(),
        log_x: false,
        log_y: false,
        series,
    });
    Ok(done)
}

/// The rate study's quantities against the rate on the coarse lattice
/// (from the standard fidelity up: the quick run has one rate), with the
/// rate-free run of the same lattice (`free` when it is the main lattice,
/// else run here) as the line to reach.
fn rate_study_figures(
    ctx: &mut Context,
    scene: &BeamScene,
    free: &Measured,
    done: &[Done],
) -> Result<(), Error> {
    if ctx.fidelity == Fidelity::Quick {
        return Ok(());
    }
    let coarse = coarse_cells_z(ctx.fidelity);
    let coarse_free;
    let free = if coarse == scene.cells_z {
        free
    } else {
        let s = BeamScene {
            cells_z: coarse,
            rate: js::RATE,
            offset: js::NOTCH_OFFSET,
        };
        coarse_free = run_scene(ctx, &s, Scheme::Events, Vec::new())?.2;
        &coarse_free
    };
    let mut runs: Vec<&Done> = done
        .iter()
        .filter(|(cz, scheme, ..)| *cz == coarse && *scheme == Scheme::StepPerIncrement)
        .collect();
    runs.sort_by(|a, b| a.2.total_cmp(&b.2));
    let rates: Vec<f64> = runs.iter().map(|d| d.2).collect();
    let quantity = |column, label, f: &dyn Fn(&Measured) -> f64| RateQuantity {
        column,
        label,
        values: runs.iter().map(|d| f(&d.3)).collect(),
        rate_free: f(free),
    };
    let [nx, ny, _] = BeamScene {
        cells_z: coarse,
        ..*scene
    }
    .cells();
    rate_figures(
        ctx,
        ("rate_study", &format!("Jenq-Shah beam {nx}x{ny}x{coarse}")),
        &rates,
        js::RATE,
        &[
            quantity("failure_angle_deg", "failure angle beta [deg]", &|m| {
                m.path.failure_angle()
            }),
            quantity("peak_load_kN", "peak load [kN]", &|m| 1e-3 * m.peak_load),
            quantity(
                "energy_ratio",
                "dissipated energy / (Gc x crack area) [-]",
                &|m| m.energy_ratio,
            ),
        ],
    )
}

/// The speed-accuracy table of the measured runs, with its note.
fn speed_table(ctx: &mut Context, done: &[Done]) -> Result<(), Error> {
    let mut speed = Table::new(
        "speed_accuracy",
        &[
            "cells_z",
            "spacing_mm",
            "quasi_static",
            "rate_mm",
            "increments",
            "adr_steps",
            "wall_s",
            "peak_load_kN",
            "peak_displacement_mm",
            "failure_angle_deg",
            "fitted_angle_deg",
            "initiation_angle_deg",
            "ligament_fraction",
            "load_zone_damaged",
            "energy_ratio",
        ],
    );
    let mut lines = Vec::new();
    for (cz, scheme, rate, mm) in done {
        speed.push(vec![
            *cz as f64,
            1e3 * js::DEPTH / *cz as f64,
            if *scheme == Scheme::QuasiStatic {
                1.0
            } else {
                0.0
            },
            1e3 * rate,
            mm.increments as f64,
            mm.steps as f64,
            mm.seconds,
            1e-3 * mm.peak_load,
            1e3 * mm.peak_displacement,
            mm.path.failure_angle(),
            mm.path.fitted_angle(None),
            mm.path.fitted_angle(Some(js::INITIATION_LAYERS)),
            mm.path.ligament_fraction(),
            mm.path.load_zone_damaged as f64,
            mm.energy_ratio,
        ]);
        lines.push(format!(
            "{cz} cells over the depth, {}: beta {:.1} deg, peak {:.3} kN at {:.4} mm, {:.0} s",
            scheme_label(*scheme, *rate),
            mm.path.failure_angle(),
            1e-3 * mm.peak_load,
            1e3 * mm.peak_displacement,
            mm.seconds
        ));
    }
    ctx.table(&speed)?;
    ctx.note(format!("speed_accuracy.csv by run: {}", lines.join("; ")));
    Ok(())
}

/// Sensitivity to the open notch offset, on the coarse lattice at the
/// paper's rate (the chosen offset's run of `done` reused).
fn offset_study(ctx: &mut Context, done: &[Done]) -> Result<(), Error> {
    let coarse = coarse_cells_z(ctx.fidelity);
    let mut off_t = Table::new(
        "offset_sensitivity",
        &[
            "cells_z",
            "offset_mm",
            "gamma",
            "chord_to_load_point_deg",
            "failure_angle_deg",
            "fitted_angle_deg",
            "initiation_angle_deg",
            "peak_load_kN",
            "ligament_fraction",
            "lefm_failure_angle_deg",
        ],
    );
    let mut lines = Vec::new();
    for off in js::OFFSET_SENSITIVITY {
        let s = BeamScene {
            cells_z: coarse,
            rate: js::RATE,
            offset: off,
        };
        let reuse = done.iter().find(|(cz, sch, rate, _)| {
            *cz == coarse
                && *sch == Scheme::StepPerIncrement
                && *rate == js::RATE
                && off == js::NOTCH_OFFSET
        });
        let mm = match reuse {
            Some((_, _, _, mm)) => Measured {
                path: mm.path.clone(),
                ..*mm
            },
            None => run_scene(ctx, &s, Scheme::StepPerIncrement, Vec::new())?.2,
        };
        let built = s.built_offset();
        let lefm = LefmPath::read(&s)?;
        // where a straight crack from the tip to the load point would run
        let chord = built.atan2(js::DEPTH - js::NOTCH_DEPTH).to_degrees();
        off_t.push(vec![
            coarse as f64,
            1e3 * built,
            built / (0.5 * js::SPAN),
            chord,
            mm.path.failure_angle(),
            mm.path.fitted_angle(None),
            mm.path.fitted_angle(Some(js::INITIATION_LAYERS)),
            1e-3 * mm.peak_load,
            mm.path.ligament_fraction(),
            lefm.failure_angle,
        ]);
        lines.push(format!(
            "offset {:.1} mm: beta {:.1} deg (incremental LEFM {:.1} deg, tip-to-load-point \
             chord {chord:.1} deg), peak {:.3} kN",
            1e3 * built,
            mm.path.failure_angle(),
            lefm.failure_angle,
            1e-3 * mm.peak_load
        ));
    }
    ctx.table(&off_t)?;
    ctx.note(format!(
        "notch-offset sensitivity ({coarse} cells over the depth, paper's rate; the \
         offset is built on the nearest cell boundary): {}",
        lines.join("; ")
    ));
    Ok(())
}

/// What one run measured.
struct Measured {
    /// Peak load [N] (the reaction of the load line).
    peak_load: f64,
    /// Load-line displacement at the peak [m].
    peak_displacement: f64,
    /// Dissipated energy / (Gc x crack area) [-].
    energy_ratio: f64,
    path: BeamPath,
    increments: usize,
    steps: usize,
    seconds: f64,
}

fn measure(scene: &BeamScene, beam: &Specimen<3>, r: &LoadingReport<3>, seconds: f64) -> Measured {
    let damage: Vec<f64> = (0..beam.model.len())
        .map(|i| beam.state.damage(&beam.model, i))
        .collect();
    let path = BeamPath::measure(
        &beam.model.lattice,
        &damage,
        scene.notch_x(),
        scene.load_x(),
    );
    let peak = r
        .history
        .iter()
        .max_by(|a, b| a.reaction.total_cmp(&b.reaction));
    let width = beam.model.lattice.counts()[1] as f64 * beam.model.lattice.spacing();
    let area = path.length() * width;
    let energy_ratio = if area > 0.0 {
        nlbm_core::failure::energy_balance(r.dissipated_energy, js::FRACTURE_ENERGY, area)
            .unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    Measured {
        peak_load: r.peak_reaction,
        peak_displacement: peak.map_or(f64::NAN, |h| h.displacement),
        energy_ratio,
        path,
        increments: r.increments,
        steps: r.steps,
        seconds,
    }
}

/// The history table: load-line displacement and load.
fn beam_history(name: &str, r: &LoadingReport<3>) -> Table {
    history_table(
        name,
        r,
        ("displacement_mm", &|h| h.displacement),
        ("load_kN", &|reaction| reaction),
    )
}

/// A number with three significant digits in the shortest exponent form
/// (`1e-5`, `2.5e-6`).
fn short(v: f64) -> String {
    let r: f64 = format!("{v:.2e}").parse().unwrap_or(v);
    format!("{r:e}")
}

/// `1e-5 mm/step` for the paper's scheme, `event-driven (rate-free)` for
/// the event solver, `quasi-static 1e-5 mm/increment` for another (its
/// scene name).
fn scheme_label(scheme: Scheme, rate: f64) -> String {
    match scheme {
        Scheme::StepPerIncrement => format!("{} mm/step", short(rate * 1e3)),
        Scheme::Events => "event-driven (rate-free)".into(),
        other => {
            let name = name_of(&SCHEMES, &other).replace('_', "-");
            format!("{name} {} mm/increment", short(rate * 1e3))
        }
    }
}

/// The snapshots of the damage maps: first break, half the run's breakages,
/// peak load (each the first kept snapshot at or after it), sorted and
/// distinct; the final state is drawn beside them.
fn stages(r: &LoadingReport<3>) -> Vec<usize> {
    let after = |inc: usize| r.snapshots.iter().map(|s| s.increment).find(|&s| s >= inc);
    let mut s = Vec::new();
    if let Some(b) = r.breakages.first() {
        s.extend(after(b.increment));
    }
    if let Some(h) = r
        .history
        .iter()
        .max_by(|a, b| a.reaction.total_cmp(&b.reaction))
    {
        s.extend(after(h.increment));
    }
    if let Some(b) = r.breakages.get(r.breakages.len() / 2) {
        s.extend(after(b.increment));
    }
    s.sort_unstable();
    s.dedup();
    s
}
