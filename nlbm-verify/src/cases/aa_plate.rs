//! The Ayatollahi-Aliha diagonally loaded square plate (paper Section 3.4,
//! Figs. 15-17): crack paths from both pre-crack tips for every crack angle,
//! initiation angles against the maximum tangential stress (MTS) criterion
//! applied to FEM stress intensity factors, final crack directions against
//! the loading axis, failure loads against the MTS prediction, energy
//! balance, and the paper's rate beside the quasi-static scheme.

use super::{history_table, loading_of, VerifyCase};
use crate::compare::{Bound, Gate, KnownGap, Tolerance};
use crate::context::Context;
use crate::crack_trace::{path_distance, trace, CrackTrace, PathDistance};
use crate::error::Error;
use crate::io::Table;
use crate::plot::{Figure, Panel, Series, Style};
use crate::reference;
use nlbm_cases::aa_plate::{self, AaScene, Orientation};
use nlbm_cases::scene::{name_of, CrackPathDef, SCHEMES};
use nlbm_cases::solver::{Hooks, Solver};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::failure::energy_balance;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{LoadingReport, Snapshot};
use nlbm_core::solver::preload::elastic_start;

// ---- Gates -----------------------------------------------------------------
//
// quantity ({}: the run, e.g. `40x40 beta 0 deg tip 1`) | unit | reference
// (source) | tolerance | reason. The angle gates apply from the standard
// fidelity; the quick run asserts that both tips grow a crack.

/// Gate on the initiation angle against MTS [deg] (the acceptance gate's).
const INITIATION_TOLERANCE_DEG: f64 = 10.0;
/// The initiation angle at a tip against the MTS kink angle (the source:
/// the FEM + MTS reference file).
const INITIATION: Gate = Gate {
    quantity: "{}: initiation angle minus MTS kink angle",
    unit: "deg",
    source: "reference-data/aa-plate/sif.csv (MTS)",
    bound: Bound::Near {
        of: Some(0.0),
        tol: Tolerance::abs(INITIATION_TOLERANCE_DEG),
    },
    reason: "the acceptance gate: within 10 deg of the MTS prediction",
};
/// Gate on the final direction against the normal of the loading axis
/// [deg] (the acceptance gate's).
const PERPENDICULAR_TOLERANCE_DEG: f64 = 15.0;
/// The final crack direction at a tip, perpendicular to the load.
const PERPENDICULAR: Gate = Gate {
    quantity: "{}: final crack direction, angle to the loading axis",
    unit: "deg",
    source: "Section 3.4: the final paths are perpendicular to the tensile stress direction",
    bound: Bound::Near {
        of: Some(90.0),
        tol: Tolerance::abs(PERPENDICULAR_TOLERANCE_DEG),
    },
    reason: "the acceptance gate: perpendicular to the loading axis within 15 deg",
};
/// The initiation angle of a tracked crack against the MTS kink angle:
/// the same reference and tolerance as [`INITIATION`].
const TRACKED_INITIATION: Gate = Gate {
    quantity: "{}: tracked initiation angle minus MTS kink angle",
    reason: "the acceptance gate (within 10 deg of MTS) on the crack-direction-tracking option, \
             from the standard fidelity as the lattice model's",
    ..INITIATION
};
/// The final direction of a tracked crack, perpendicular to the load: as
/// [`PERPENDICULAR`].
const TRACKED_PERPENDICULAR: Gate = Gate {
    quantity: "{}: tracked final crack direction, angle to the loading axis",
    reason: "the acceptance gate (perpendicular to the loading axis within 15 deg) on the \
             crack-direction-tracking option, from the standard fidelity as the lattice model's",
    ..PERPENDICULAR
};
/// Quick fidelity: both tracked tips grow, as [`BOTH_TIPS_GROW`].
const TRACKED_BOTH_TIPS_GROW: Gate = Gate {
    quantity: "{}: tracked, 4 spacings less the shorter crack path",
    ..BOTH_TIPS_GROW
};
/// Gate on a tracked path's distance from the incremental-LEFM path
/// [spacings].
const LEFM_PATH_SPACINGS: f64 = 2.0;
/// A tracked crack path against the incremental-LEFM path from the same
/// tip (standard fidelity on, as the angle gates).
const TRACKED_LEFM_PATH: Gate = Gate {
    quantity: "{}: tracked path, largest distance from the incremental-LEFM path",
    unit: "spacings",
    source: "reference-data/aa-plate/crack_path_beta*.csv (incremental LEFM, MTS kinks, \
             remeshed slit-crack FEM; converged to 0.013 mm)",
    bound: Bound::Below(LEFM_PATH_SPACINGS),
    reason: "within 2 spacings over the common length: the traced path runs between particle \
             rows, half a spacing off the crack line, and a tracked tip steps up to its \
             look-ahead of 1.6 spacings along its aim before its direction is read again",
};
/// Sampling of the paths for [`path_distance`] [m]: that of the LEFM
/// references' own convergence study.
const PATH_SAMPLE: f64 = 1e-4;
/// Crack growth at each tip asked of the quick run [spacings].
const QUICK_GROWTH_SPACINGS: f64 = 4.0;
/// Quick fidelity: both tips grow a crack longer than
/// [`QUICK_GROWTH_SPACINGS`] (measured: that many less the shorter path,
/// below zero).
const BOTH_TIPS_GROW: Gate = Gate {
    quantity: "{}: 4 spacings less the shorter crack path",
    unit: "spacings",
    source: "Section 3.4: cracks initiate at both tips of the pre-crack",
    bound: Bound::Below(0.0),
    reason: "quick fidelity: the angle gates apply from the standard fidelity; here each tip must grow a crack longer than 4 spacings",
};
// the quantity names the growth asked for
const _: () = assert!(QUICK_GROWTH_SPACINGS == 4.0);

// ---- Known gaps ------------------------------------------------------------
//
// The angle gates the rate-free model misses, each at the fidelity where
// it was measured (the report shows the measured distance). The cause is
// one: a crack on the square lattice runs along a lattice axis or
// diagonal (the lattice-orientation case), so a kink or a final direction
// between them is missed. A gap that starts to pass fails the run
// (strict), so the list stays true when the model improves.

/// Why the turned plate misses an angle gate.
const LATTICE_REASON: &str = "the square lattice's fracture anisotropy: a crack grows along a \
     lattice axis or diagonal (the lattice-orientation case measures deviations up to 45 deg \
     from straight-on in pure mode I), so an MTS kink or a final direction between those \
     directions is missed; the loading axis is the lattice's y axis (decision 1), the cracks \
     perpendicular to it run on lattice rows only at beta = 0";
/// Where that is documented.
const LATTICE_DOCUMENTED: &str = "docs/valid-ranges.md \"Crack paths follow the lattice\"; \
     reports/standard/lattice-orientation/deviation.csv";
/// The known gap of the check `$run: initiation ...` (`init`) or `$run:
/// final ...` (`final`) at `$fid` (literals, so that the table is a
/// constant).
macro_rules! lattice_gap {
    (init $run:literal, $fid:expr) => {
        KnownGap {
            quantity: concat!($run, ": initiation angle minus MTS kink angle"),
            fidelities: $fid,
            reason: LATTICE_REASON,
            documented: LATTICE_DOCUMENTED,
        }
    };
    (final $run:literal, $fid:expr) => {
        KnownGap {
            quantity: concat!($run, ": final crack direction, angle to the loading axis"),
            fidelities: $fid,
            reason: LATTICE_REASON,
            documented: LATTICE_DOCUMENTED,
        }
    };
}
/// Why a tracked initiation angle misses.
const TRACKED_INITIATION_REASON: &str = "the initiation angle is read 2 to 4 spacings from the \
     pre-crack's tip, where the first breaks are the lattice's: the same angles with and \
     without tracking at every beta (examples/aa_tracked.rs), so tracking does not change them";
/// Why a tracked final direction misses.
const TRACKED_FINAL_REASON: &str = "the principal-stress rule aims a tip from the stress \
     averaged over the half-disc ahead of it; near a shear-loaded tip that average is close to \
     pure shear, so the tip turns by about 45 deg where the MTS kink is up to 70 deg, and the \
     final direction under mixed mode stays 13-21 deg off perpendicular (the hoop-stress rule \
     meets 12 of the 20 angle gates, the stress-intensity rule 8: examples/aa_tracked.rs)";
/// Why a tracked path misses the LEFM path.
const TRACKED_PATH_REASON: &str = "the tracked direction errors add up along the path: the \
     initiation is the lattice's first breaks (10.3 and 16.0 deg off the MTS kink at beta 0 \
     and 30), and the principal-stress rule turns a tip too little under \
     mixed mode (final directions 13-21 deg off perpendicular at beta 45 and 62.5), so the \
     paths lie 2.5-5.2 spacings off LEFM's at 75 cells (beta 15 meets it: 0.9 and 1.6 \
     spacings; the lattice model: 0.5 at beta 0, 3.1-9.4 elsewhere; examples/aa_tracked.rs)";
/// Where the tracked gaps are documented.
const TRACKED_DOCUMENTED: &str = "docs/valid-ranges.md \"Tracked crack paths\"";
/// The known gap of the tracked check `$run: tracked initiation ...`
/// (`init`) or `$run: tracked final ...` (`final`), standard fidelity.
macro_rules! tracked_gap {
    (init $run:literal) => {
        KnownGap {
            quantity: concat!($run, ": tracked initiation angle minus MTS kink angle"),
            fidelities: STANDARD,
            reason: TRACKED_INITIATION_REASON,
            documented: TRACKED_DOCUMENTED,
        }
    };
    (final $run:literal) => {
        KnownGap {
            quantity: concat!(
                $run,
                ": tracked final crack direction, angle to the loading axis"
            ),
            fidelities: STANDARD,
            reason: TRACKED_FINAL_REASON,
            documented: TRACKED_DOCUMENTED,
        }
    };
    (path $run:literal) => {
        KnownGap {
            quantity: concat!(
                $run,
                ": tracked path, largest distance from the incremental-LEFM path"
            ),
            fidelities: STANDARD,
            reason: TRACKED_PATH_REASON,
            documented: TRACKED_DOCUMENTED,
        }
    };
}
/// Standard fidelity (75 cells): 11 of the 20 angle gates, measured in
/// `reports/standard/aa-plate`.
const STANDARD: &[Fidelity] = &[Fidelity::Standard];
/// Paper fidelity (150 cells): 11 of the 20 angle gates, measured in
/// `reports/paper/aa-plate`.
const PAPER: &[Fidelity] = &[Fidelity::Paper];
/// The gates the model misses.
const KNOWN_GAPS: &[KnownGap] = &[
    lattice_gap!(init "75x75 beta 0 deg tip 1", STANDARD),
    lattice_gap!(init "75x75 beta 0 deg tip 2", STANDARD),
    lattice_gap!(init "75x75 beta 15 deg tip 1", STANDARD),
    lattice_gap!(final "75x75 beta 15 deg tip 2", STANDARD),
    lattice_gap!(init "75x75 beta 30 deg tip 1", STANDARD),
    lattice_gap!(final "75x75 beta 30 deg tip 1", STANDARD),
    lattice_gap!(init "75x75 beta 30 deg tip 2", STANDARD),
    lattice_gap!(final "75x75 beta 30 deg tip 2", STANDARD),
    lattice_gap!(final "75x75 beta 45 deg tip 1", STANDARD),
    lattice_gap!(final "75x75 beta 62.5 deg tip 1", STANDARD),
    lattice_gap!(final "75x75 beta 62.5 deg tip 2", STANDARD),
    // with tracking, 7 of the 20 (examples/aa_tracked.rs at 75 cells)
    tracked_gap!(init "75x75 beta 0 deg tip 1"),
    tracked_gap!(init "75x75 beta 0 deg tip 2"),
    tracked_gap!(init "75x75 beta 30 deg tip 1"),
    tracked_gap!(init "75x75 beta 30 deg tip 2"),
    tracked_gap!(final "75x75 beta 45 deg tip 1"),
    tracked_gap!(final "75x75 beta 62.5 deg tip 1"),
    tracked_gap!(final "75x75 beta 62.5 deg tip 2"),
    // the tracked paths against LEFM's: 2 of the 10 within 2 spacings
    tracked_gap!(path "75x75 beta 0 deg tip 1"),
    tracked_gap!(path "75x75 beta 0 deg tip 2"),
    tracked_gap!(path "75x75 beta 30 deg tip 1"),
    tracked_gap!(path "75x75 beta 30 deg tip 2"),
    tracked_gap!(path "75x75 beta 45 deg tip 1"),
    tracked_gap!(path "75x75 beta 45 deg tip 2"),
    tracked_gap!(path "75x75 beta 62.5 deg tip 1"),
    tracked_gap!(path "75x75 beta 62.5 deg tip 2"),
    lattice_gap!(init "150x150 beta 0 deg tip 1", PAPER),
    lattice_gap!(final "150x150 beta 0 deg tip 1", PAPER),
    lattice_gap!(init "150x150 beta 0 deg tip 2", PAPER),
    lattice_gap!(init "150x150 beta 15 deg tip 2", PAPER),
    lattice_gap!(final "150x150 beta 15 deg tip 2", PAPER),
    lattice_gap!(final "150x150 beta 30 deg tip 1", PAPER),
    lattice_gap!(final "150x150 beta 45 deg tip 1", PAPER),
    lattice_gap!(final "150x150 beta 45 deg tip 2", PAPER),
    lattice_gap!(init "150x150 beta 62.5 deg tip 1", PAPER),
    lattice_gap!(final "150x150 beta 62.5 deg tip 1", PAPER),
    lattice_gap!(init "150x150 beta 62.5 deg tip 2", PAPER),
];

// ---- Settings of the runs ---------------------------------------------------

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
/// Events after which the event scheme keeps fields, all of them up to
/// this many [-] (a run at the paper's size takes a few hundred).
const EVENT_SNAPSHOTS: usize = 5000;
/// The gated plate: turned so that the load runs along the lattice's y
/// axis, the paper's "applied ... to the lattices confined to the two
/// holes in the y direction". The plate with its
/// edges on the lattice axes is the rate study's.
const GATED: Orientation = Orientation::LoadOnAxis;
/// Pin displacement of the unit elastic solve [m] (any value: the elastic
/// problem is linear).
const UNIT_DISPLACEMENT: f64 = 1e-5;
/// Displacement per increment of the quasi-static scheme, as a fraction of
/// the elastic first-break displacement [-]: the peak is then resolved to
/// about 2 % of its displacement.
const QS_INCREMENT_FRACTION: f64 = 0.02;
/// Radius of the ring of the initiation angle [spacings]: the chord to the
/// path points 2 to 4 spacings from the tip ("the first few spacings").
const INITIATION_SPACINGS: f64 = 4.0;
/// Length of the path end whose direction is compared with the loading
/// axis [spacings].
const FINAL_SPACINGS: f64 = 8.0;

/// Crack angles run at a fidelity [deg]: all five from the standard
/// fidelity; the quick run (a CI gate) takes the two ends, pure mode I and
/// pure mode II, to stay within its time budget.
fn betas(fidelity: Fidelity) -> Vec<f64> {
    match fidelity {
        Fidelity::Quick => vec![0.0, 62.5],
        _ => aa_plate::BETAS_DEG.to_vec(),
    }
}

/// The Ayatollahi-Aliha plate case.
pub struct AaPlateCase;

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

    fn known_gaps(&self) -> &'static [KnownGap] {
        KNOWN_GAPS
    }

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        ctx.choices(aa_plate::choices());
        let (refs, source) = mts_reference()?;
        let mut study = Study::new(ctx.fidelity);
        let mut lattice = Vec::new();
        for beta in betas(ctx.fidelity) {
            let mts = mts_at(&refs, beta)?;
            let run = run_one(
                ctx,
                (study.n, GATED),
                beta,
                (Scheme::Events, false),
                study.rate,
                true,
            )?;
            study.angle(ctx, beta, &mts, &run)?;
            check_angles(ctx, &study, beta, &mts, &run.m, &source);
            lattice.push(run.m);
        }
        study.all_angles(ctx)?;
        tracked(ctx, &study, &refs, &source, &lattice)?;
        rate_study(ctx, &refs, &mut study.speed)?;
        study.loads_figure(ctx)?;
        final_notes(ctx, &study);
        Ok(())
    }
}

/// The same plates with crack-direction tracking (the default rule), gated
/// on the initiation and final angles at every fidelity, in
/// tracked_angles.csv beside the lattice model's angles (`lattice`, one
/// per crack angle, in the order of [`betas`]).
fn tracked(
    ctx: &mut Context,
    study: &Study,
    refs: &[(f64, Mts)],
    source: &str,
    lattice: &[Measured],
) -> Result<(), Error> {
    let mut t = Table::new(
        "tracked_angles",
        &[
            "beta_deg",
            "theta0_mts_deg",
            "initiation_tip1_deg",
            "initiation_tip2_deg",
            "final_to_axis_tip1_deg",
            "final_to_axis_tip2_deg",
            "nlbm_load_kN",
            "lattice_initiation_tip1_deg",
            "lattice_initiation_tip2_deg",
            "lattice_final_to_axis_tip1_deg",
            "lattice_final_to_axis_tip2_deg",
        ],
    );
    let mut paths = Table::new(
        "lefm_paths",
        &[
            "beta_deg",
            "tip",
            "tracked_common_length_mm",
            "tracked_max_distance_mm",
            "tracked_mean_distance_mm",
            "tracked_max_distance_spacings",
            "lattice_common_length_mm",
            "lattice_max_distance_mm",
            "lattice_mean_distance_mm",
            "lattice_max_distance_spacings",
        ],
    );
    let n = study.n;
    let (mut met, mut all) = (0, 0);
    let (mut path_met, mut path_all) = (0, 0);
    for (k, beta) in betas(ctx.fidelity).into_iter().enumerate() {
        let mts = mts_at(refs, beta)?;
        let run = run_one(
            ctx,
            (n, GATED),
            beta,
            (Scheme::Events, true),
            study.rate,
            false,
        )?;
        let m = &run.m;
        let (lefm, lefm_source) = lefm_paths(&run.scene)?;
        for tip in 0..2 {
            let tracked = path_distance(&m.traces[tip].points, &lefm[tip], PATH_SAMPLE);
            let lat = lattice
                .get(k)
                .and_then(|l| path_distance(&l.traces[tip].points, &lefm[tip], PATH_SAMPLE));
            let cols = |d: Option<PathDistance>| {
                d.map_or([f64::NAN; 4], |d| {
                    [
                        1e3 * d.common,
                        1e3 * d.max,
                        1e3 * d.mean,
                        d.max / study.spacing,
                    ]
                })
            };
            let mut row = vec![beta, (tip + 1) as f64];
            row.extend(cols(tracked));
            row.extend(cols(lat));
            paths.push(row);
            if ctx.fidelity != Fidelity::Quick {
                let name = format!("{n}x{n} beta {beta} deg tip {}", tip + 1);
                let d = tracked.map_or(f64::NAN, |d| d.max / study.spacing);
                let c = TRACKED_LEFM_PATH.check(&name, d).sourced(&lefm_source);
                path_all += 1;
                path_met += usize::from(c.passed);
                ctx.check(c);
            }
        }
        if ctx.fidelity == Fidelity::Quick {
            let shorter = m.traces[0].length().min(m.traces[1].length()) / study.spacing;
            let name = format!("{n}x{n} beta {beta} deg");
            let c = TRACKED_BOTH_TIPS_GROW.check(&name, QUICK_GROWTH_SPACINGS - shorter);
            all += 1;
            met += usize::from(c.passed);
            ctx.check(c);
        }
        let quick = ctx.fidelity == Fidelity::Quick;
        for tip in (0..2).filter(|_| !quick) {
            let name = format!("{n}x{n} beta {beta} deg tip {}", tip + 1);
            let d = (m.initiation[tip] - mts.theta0 + 180.0).rem_euclid(360.0) - 180.0;
            let checks = [
                TRACKED_INITIATION.check(&name, d).sourced(source),
                TRACKED_PERPENDICULAR.check(&name, m.final_to_axis[tip]),
            ];
            for c in checks {
                all += 1;
                met += usize::from(c.passed);
                ctx.check(c);
            }
        }
        let l = lattice.get(k);
        let lat = |f: &dyn Fn(&Measured) -> f64| l.map_or(f64::NAN, f);
        t.push(vec![
            beta,
            mts.theta0,
            m.initiation[0],
            m.initiation[1],
            m.final_to_axis[0],
            m.final_to_axis[1],
            m.peak_load * 1e-3,
            lat(&|m| m.initiation[0]),
            lat(&|m| m.initiation[1]),
            lat(&|m| m.final_to_axis[0]),
            lat(&|m| m.final_to_axis[1]),
        ]);
    }
    ctx.note(format!(
        "tracked_angles.csv: the same plates with crack-direction tracking (crack_path = \
         \"tracked\", principal-stress rule; docs/valid-ranges.md \"Tracked crack paths\"): \
         {met} of {all} angle gates met, beside the lattice model's angles"
    ));
    ctx.note(format!(
        "lefm_paths.csv: each tip's traced path against the incremental-LEFM path from the \
         same tip (reference-data/aa-plate/crack_path_beta*.csv), tracked and lattice model: \
         the largest and the mean distance over the common length; {}",
        if path_all > 0 {
            format!("{path_met} of {path_all} tracked paths within {LEFM_PATH_SPACINGS} spacings")
        } else {
            "gated from the standard fidelity".to_string()
        }
    ));
    ctx.table(&paths)?;
    ctx.table(&t)
}

/// A polyline per pre-crack tip [m].
type TipPaths = [Vec<[f64; 2]>; 2];

/// The incremental-LEFM crack path of `scene`'s crack angle from each
/// tip (tip 1 grows from the pre-crack's end [`AaScene::tips`] lists
/// first), in lattice coordinates [m], and the file it came from.
///
/// # Errors
/// The file cannot be read, a value is not finite, or a tip has no rows.
fn lefm_paths(scene: &AaScene) -> Result<(TipPaths, String), Error> {
    let rel = format!("aa-plate/crack_path_beta{}.csv", scene.beta_deg);
    let path = format!("reference-data/{rel}");
    let t = Table::read(&reference::root().join(&rel))?;
    let (tip, x, y) = (t.column("tip")?, t.column("x_m")?, t.column("y_m")?);
    let mut out = [Vec::new(), Vec::new()];
    for i in 0..tip.len() {
        if ![tip[i], x[i], y[i]].iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { path, row: i + 2 });
        }
        let k = if tip[i] == 1.0 {
            0
        } else if tip[i] == 2.0 {
            1
        } else {
            return Err(Error::NoRow {
                path,
                what: format!("tip 1 or 2 (row {} holds tip {})", i + 2, tip[i]),
            });
        };
        out[k].push(scene.to_lattice([x[i], y[i]]));
    }
    for (k, p) in out.iter().enumerate() {
        if p.len() < 2 {
            return Err(Error::NoRow {
                path,
                what: format!("two points of tip {}", k + 1),
            });
        }
    }
    Ok((out, path))
}

/// Sets the crack paths of the event scheme's run `p` of `scene`.
fn track(scene: &AaScene, p: &mut LoadingParams, path: CrackPathDef) -> Result<(), Error> {
    if let SchemeParams::Events(e) = &mut p.scheme {
        let mut s = scene.scene()?;
        s.material.crack_path = path;
        e.crack_path = s.crack_path();
    }
    Ok(())
}

/// What [`plate_angles`] measured on one plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateAngles {
    /// Events of the run [-].
    pub events: usize,
    /// Initiation angle at each tip [deg], in the frame of the MTS kink
    /// angle.
    pub initiation: [f64; 2],
    /// The final direction's angle to the loading axis at each tip [deg].
    pub final_to_axis: [f64; 2],
    /// Peak pin load [N].
    pub peak_load: f64,
    /// Each tip's traced path against the incremental-LEFM path from it
    /// (`None`: no path grew).
    pub lefm_distance: [Option<PathDistance>; 2],
    /// Lattice spacing [m].
    pub spacing: f64,
}

/// One gated plate (load on the lattice y axis, rate-free) run on its own,
/// outside a report (`examples/aa_tracked.rs`), with the crack paths
/// `path`.
///
/// # Errors
/// A bad scene, a run that gave no loading report, or an unreadable LEFM
/// path reference.
pub fn plate_angles(cells: usize, beta: f64, path: CrackPathDef) -> Result<PlateAngles, Error> {
    let scene = AaScene {
        cells,
        beta_deg: beta,
        rate: aa_plate::RATE,
        orientation: GATED,
    };
    let mut plate = scene.build()?;
    let mut p = params(&plate, Scheme::Events, false)?;
    track(&scene, &mut p, path)?;
    let solved = Solver::Loading(p).run(&mut plate, None, &mut Hooks::default());
    let r = solved.into_report()?;
    let m = measure(&scene, &plate, &r, scene.rate, 0.0, f64::NAN);
    let (lefm, _) = lefm_paths(&scene)?;
    Ok(PlateAngles {
        events: r.increments,
        initiation: m.initiation,
        final_to_axis: m.final_to_axis,
        peak_load: m.peak_load,
        lefm_distance: [0, 1].map(|k| path_distance(&m.traces[k].points, &lefm[k], PATH_SAMPLE)),
        spacing: scene.spacing(),
    })
}

/// The reference of the crack angle `beta` [deg].
fn mts_at(refs: &[(f64, Mts)], beta: f64) -> Result<Mts, Error> {
    refs.iter()
        .find(|(b, _)| (b - beta).abs() < 1e-9)
        .map(|&(_, m)| m)
        .ok_or_else(|| Error::NoRow {
            path: "reference-data/aa-plate/sif.csv".into(),
            what: format!("beta = {beta}"),
        })
}

/// The gates of one angle: at each tip the initiation against MTS and the
/// final direction against the load (from the standard fidelity); both
/// tips growing (quick).
fn check_angles(
    ctx: &mut Context,
    study: &Study,
    beta: f64,
    mts: &Mts,
    m: &Measured,
    source: &str,
) {
    let n = study.n;
    if ctx.fidelity == Fidelity::Quick {
        let shorter = m.traces[0].length().min(m.traces[1].length()) / study.spacing;
        let run = format!("{n}x{n} beta {beta} deg");
        ctx.check(BOTH_TIPS_GROW.check(&run, QUICK_GROWTH_SPACINGS - shorter));
        return;
    }
    for k in 0..2 {
        let run = format!("{n}x{n} beta {beta} deg tip {}", k + 1);
        // wrapped to (-180, 180]: a path that leaves backwards reads as the
        // turn it made, not 360 deg less
        let d = (m.initiation[k] - mts.theta0 + 180.0).rem_euclid(360.0) - 180.0;
        ctx.check(INITIATION.check(&run, d).sourced(source));
        ctx.check(PERPENDICULAR.check(&run, m.final_to_axis[k]));
    }
}

/// The tables and figures gathered over the crack angles.
struct Study {
    /// Cells along each side.
    n: usize,
    /// Lattice spacing [m].
    spacing: f64,
    /// The gated runs' rate [m/step].
    rate: f64,
    /// How the report names it.
    rate_name: String,
    loads: Table,
    speed: Table,
    curves: Vec<Series>,
    finals: Table,
    final_damage: Vec<Vec<f64>>,
    lattice_xy: Vec<[f64; 2]>,
    paths: Table,
}

impl Study {
    fn new(fidelity: Fidelity) -> Self {
        let n = aa_plate::cells(fidelity);
        // the scheme of the gates: rate-free, on the turned plate (the
        // pins' rate is the direction of the proportional load only)
        let (rate, rate_name) = (
            aa_plate::RATE,
            "rate-free, load on the lattice y axis".to_string(),
        );
        Self {
            n,
            spacing: aa_plate::WIDTH / n as f64,
            rate,
            rate_name,
            loads: Table::new(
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
            ),
            speed: Table::new(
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
            ),
            curves: Vec::new(),
            finals: Table::new("final_damage", &["x_mm", "y_mm"]),
            final_damage: Vec::new(),
            lattice_xy: Vec::new(),
            paths: Table::new("crack_paths", &["beta_deg", "tip", "x_mm", "y_mm"]),
        }
    }

    /// One crack angle's history, damage stages (Fig. 16), final state,
    /// path, rows of the load and speed tables, and note.
    fn angle(&mut self, ctx: &mut Context, beta: f64, mts: &Mts, run: &Run) -> Result<(), Error> {
        let c = ctx.case().to_string();
        let b = label(beta);
        let n = self.n;
        ctx.table(&aa_history(
            &format!("load_beta{b}"),
            &run.scene,
            &run.report,
            run.rate,
            run.preload,
        ))?;
        self.curves.push(Series {
            table: format!("{c}/load_beta{b}.csv"),
            x: "pin_displacement_mm".into(),
            y: "load_kN".into(),
            label: format!("beta = {beta} deg"),
            style: Style::Line,
        });
        stages_figure(ctx, beta, n, &self.rate_name, run)?;
        let plate = &run.plate;
        if self.lattice_xy.is_empty() {
            self.lattice_xy = (0..plate.model.len())
                .map(|i| plate.model.lattice.position(i))
                .collect();
        }
        self.final_damage.push(
            (0..plate.model.len())
                .map(|i| plate.state.damage(&plate.model, i))
                .collect(),
        );
        self.finals.columns.push(format!("damage_beta{b}"));
        for (k, t) in run.m.traces.iter().enumerate() {
            for p in &t.points {
                self.paths
                    .push(vec![beta, (k + 1) as f64, 1e3 * p[0], 1e3 * p[1]]);
            }
        }
        ctx.vtu(
            &format!("aa_final_beta{b}_{n}x{n}"),
            &plate.model,
            &plate.state,
            &plate.elastic,
            plate.section,
        )?;
        self.rows(beta, mts, run);
        angle_note(ctx, n, &self.rate_name, mts, run);
        Ok(())
    }

    /// The failure-load and speed-accuracy rows of one angle's run.
    fn rows(&mut self, beta: f64, mts: &Mts, run: &Run) {
        let m = &run.m;
        let ratio = m.peak_load / mts.load;
        self.loads.push(vec![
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
        self.speed.push(speed_row(beta, self.n, false, run, mts));
    }

    /// The final damage and paths of every angle (Fig. 16) and their load
    /// curves.
    fn all_angles(&mut self, ctx: &mut Context) -> Result<(), Error> {
        let c = ctx.case().to_string();
        let n = self.n;
        for (i, xy) in self.lattice_xy.iter().enumerate() {
            let mut row = vec![1e3 * xy[0], 1e3 * xy[1]];
            row.extend(self.final_damage.iter().map(|d| d[i]));
            self.finals.push(row);
        }
        ctx.table(&self.finals)?;
        ctx.table(&self.paths)?;
        ctx.figure(Figure::Maps {
            file: format!("{c}/fig16_final_paths.png"),
            title: format!(
                "Fig. 16: final damage for every crack angle, {n}x{n}, {}",
                self.rate_name
            ),
            table: format!("{c}/final_damage.csv"),
            x: "x_mm".into(),
            y: "y_mm".into(),
            x_label: "x [mm]".into(),
            y_label: "y [mm]".into(),
            unit: "damage D [-]".into(),
            panels: self.finals.columns[2..]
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
            series: std::mem::take(&mut self.curves),
        });
        Ok(())
    }

    /// The failure loads against MTS (Fig. 17), after the speed table.
    fn loads_figure(&self, ctx: &mut Context) -> Result<(), Error> {
        let c = ctx.case().to_string();
        let n = self.n;
        ctx.table(&self.speed)?;
        ctx.table(&self.loads)?;
        let series = [
            ("nlbm_load_kN", format!("NLBM {n}x{n}, {}", self.rate_name)),
            (
                "mts_load_kN",
                "FEM K_I, K_II + MTS, K_Ic = sqrt(Gc E)".to_string(),
            ),
        ]
        .map(|(y, label)| Series {
            table: format!("{c}/failure_loads.csv"),
            x: "beta_deg".into(),
            y: y.into(),
            label,
            style: Style::LinePoints,
        });
        ctx.figure(Figure::Lines {
            file: format!("{c}/fig17_failure_loads.png"),
            title: "Fig. 17: failure load against crack angle, NLBM (peak pin load) and LEFM (FEM K + MTS)".into(),
            x_label: "crack angle beta [deg]".into(),
            y_label: "failure load [kN]".into(),
            log_x: false,
            log_y: false,
            series: series.to_vec(),
        });
        Ok(())
    }
}

/// The speed-accuracy row of a run of the angle `beta` [deg] on `cells`.
fn speed_row(beta: f64, cells: usize, qs: bool, run: &Run, mts: &Mts) -> Vec<f64> {
    let m = &run.m;
    vec![
        beta,
        cells as f64,
        if qs { 1.0 } else { 0.0 },
        1e3 * run.rate,
        m.increments as f64,
        m.steps as f64,
        run.seconds,
        1e-3 * m.peak_load,
        m.peak_load / mts.load,
        m.initiation[0],
        m.final_to_axis[0],
        m.energy_ratio,
    ]
}

/// Fig. 16 of one angle: the damage at the load stages and at the end.
fn stages_figure(
    ctx: &mut Context,
    beta: f64,
    n: usize,
    rate_name: &str,
    run: &Run,
) -> Result<(), Error> {
    let c = ctx.case().to_string();
    let b = label(beta);
    let plate = &run.plate;
    let st = stages(&run.report);
    let shown: Vec<&Snapshot<2>> = st.iter().map(|&k| &run.report.snapshots[k]).collect();
    let mut maps = Table::new(&format!("damage_beta{b}"), &["x_mm", "y_mm"]);
    for s in &shown {
        maps.columns.push(format!("damage_inc{}", s.increment));
    }
    maps.columns.push("damage_final".into());
    for i in 0..plate.model.len() {
        let x = plate.model.lattice.position(i);
        let mut row = vec![1e3 * x[0], 1e3 * x[1]];
        row.extend(shown.iter().map(|s| s.damage[i]));
        row.push(plate.state.damage(&plate.model, i));
        maps.push(row);
    }
    ctx.table(&maps)?;
    let load_at = |inc: usize| {
        run.report
            .history
            .iter()
            .rev()
            .find(|h| h.increment <= inc)
            .map_or(f64::NAN, |h| run.scene.pin_load(h.reaction) * 1e-3)
    };
    let at = |inc: usize| {
        run.report
            .history
            .iter()
            .rev()
            .find(|h| h.increment <= inc)
            .map_or(f64::NAN, |h| {
                1e3 * (run.scene.pin_displacement(h.displacement) + run.preload * run.rate)
            })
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
                title: format!("{:.3} mm, {:.2} kN", at(s.increment), load_at(s.increment)),
            })
            .chain(std::iter::once(Panel {
                value: "damage_final".into(),
                title: format!("final ({:.3} mm)", at(run.m.increments)),
            }))
            .collect(),
    });
    Ok(())
}

/// What one angle's run measured, as a note.
fn angle_note(ctx: &mut Context, n: usize, rate_name: &str, mts: &Mts, run: &Run) {
    let m = &run.m;
    let beta = run.scene.beta_deg;
    let ratio = m.peak_load / mts.load;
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
}

/// Speed-accuracy at the quick lattice, beta = 0 (standard fidelity and
/// above): the paper's rate, ten times it, and the quasi-static scheme (one
/// angle: the paper's rate alone costs some 2e5 steps); rows added to
/// `speed`.
fn rate_study(ctx: &mut Context, refs: &[(f64, Mts)], speed: &mut Table) -> Result<(), Error> {
    let c = ctx.case().to_string();
    let qn = aa_plate::cells(Fidelity::Quick);
    let qs_betas: Vec<f64> = if ctx.fidelity == Fidelity::Quick {
        Vec::new()
    } else {
        vec![0.0]
    };
    let mut rate_series = Vec::new();
    for beta in qs_betas {
        let Ok(mts) = mts_at(refs, beta) else {
            continue;
        };
        for (scheme, rate) in [
            (Scheme::StepPerIncrement, aa_plate::RATE),
            (Scheme::StepPerIncrement, FAST_RATE),
            (Scheme::Events, aa_plate::RATE),
        ] {
            let on = (qn, Orientation::EdgesOnAxes);
            let r = run_one(ctx, on, beta, (scheme, false), rate, false)?;
            let qs = scheme == Scheme::Events;
            let name = format!(
                "load_{qn}_{}_beta{}",
                if qs {
                    "rate_free".to_string()
                } else {
                    format!("{:.0e}", r.rate * 1e3).replace('-', "m")
                },
                label(beta)
            );
            ctx.table(&aa_history(&name, &r.scene, &r.report, r.rate, r.preload))?;
            rate_series.push(Series {
                table: format!("{c}/{name}.csv"),
                x: "pin_displacement_mm".into(),
                y: "load_kN".into(),
                label: format!(
                    "beta = {beta} deg, {}",
                    if qs {
                        "rate-free".to_string()
                    } else {
                        format!("{:.1e} mm/step", r.rate * 1e3)
                    }
                ),
                style: Style::Line,
            });
            speed.push(speed_row(beta, qn, qs, &r, &mts));
        }
    }
    if !rate_series.is_empty() {
        ctx.figure(Figure::Lines {
            file: format!("{c}/rate_comparison.png"),
            title: format!(
                "DLSP {qn}x{qn} (edges on the lattice axes): the paper's rate, ten times it, and rate-free loading"
            ),
            x_label: "pin displacement [mm]".into(),
            y_label: "pin load [kN]".into(),
            log_x: false,
            log_y: false,
            series: rate_series,
        });
    }
    Ok(())
}

/// What the failure loads are compared with, and why the gated runs'
/// rate, as notes.
fn final_notes(ctx: &mut Context, study: &Study) {
    let (n, qn) = (study.n, aa_plate::cells(Fidelity::Quick));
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
        study.rate_name
    ));
}

/// The FEM + MTS reference of one angle.
#[derive(Debug, Clone, Copy)]
struct Mts {
    k1: f64,
    k2: f64,
    theta0: f64,
    load: f64,
}

fn mts_reference() -> Result<(Vec<(f64, Mts)>, String), Error> {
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
            return Err(Error::NonFinite {
                path: format!("reference-data/{rel}"),
                row: i + 2,
            });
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

/// Builds a plate and preloads it to [`aa_plate::PRELOAD_FRACTION`] of
/// its elastic first-break displacement (`nlbm_core::solver::preload`, the path of
/// the scene files' `preload_fraction` too); returns the plate, that
/// displacement [m] and the preload in increments of the scene's rate.
fn preloaded(scene: &AaScene) -> Result<(Specimen<2>, f64, f64), Error> {
    let mut plate = scene.build()?;
    let failure = plate.failure.ok_or(Error::NoFailure { case: "aa-plate" })?;
    let p = elastic_start(
        &plate.model,
        &mut plate.bc,
        &mut plate.state,
        &failure,
        aa_plate::PRELOAD_FRACTION,
        UNIT_DISPLACEMENT / scene.rate,
    )
    .map_err(|source| Error::Preload {
        case: "aa-plate",
        source,
    })?;
    Ok((plate, UNIT_DISPLACEMENT * p.scale, p.increments))
}

/// The plate's loading run (its scene's) with `scheme`, fields kept every
/// [`SNAPSHOT_EVERY`] increments when `snapshots` (after every event of the
/// event scheme, up to [`EVENT_SNAPSHOTS`]), a history row every increment
/// of the quasi-static and the event schemes.
fn params(plate: &Specimen<2>, scheme: Scheme, snapshots: bool) -> Result<LoadingParams, Error> {
    let kept = if snapshots {
        (1..=aa_plate::MAX_INCREMENTS / SNAPSHOT_EVERY)
            .map(|k| k * SNAPSHOT_EVERY)
            .collect()
    } else {
        Vec::new()
    };
    let mut p = loading_of(plate, scheme, kept)?;
    if scheme == Scheme::QuasiStatic {
        p.record_every = 1;
    }
    if scheme == Scheme::Events {
        // a row and, for the figures, the fields after every event
        p.record_every = 1;
        if snapshots {
            p.snapshots = (1..=EVENT_SNAPSHOTS).collect();
        }
    }
    Ok(p)
}

fn measure(
    scene: &AaScene,
    plate: &Specimen<2>,
    r: &LoadingReport<2>,
    rate: f64,
    preload: f64,
    first_break: f64,
) -> Measured {
    let m = &plate.model;
    let damage: Vec<f64> = (0..m.len()).map(|i| plate.state.damage(m, i)).collect();
    let a = m.lattice.spacing();
    let tips = scene.tips();
    let tr = |k: usize| {
        trace(
            &m.lattice,
            &damage,
            aa_plate::DAMAGE_THRESHOLD,
            tips,
            tips[k],
            &|x| scene.near_pin(x),
        )
    };
    let traces = [tr(0), tr(1)];
    let e = scene.axis();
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
        peak_load: scene.pin_load(r.peak_reaction),
        peak_displacement: peak.map_or(f64::NAN, |h| {
            scene.pin_displacement(h.displacement) + preload * rate
        }),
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
fn aa_history(name: &str, plate: &AaScene, r: &LoadingReport<2>, rate: f64, preload: f64) -> Table {
    history_table(
        name,
        r,
        ("pin_displacement_mm", &|h| {
            plate.pin_displacement(h.displacement) + preload * rate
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
    scene: AaScene,
    plate: Specimen<2>,
    report: LoadingReport<2>,
    m: Measured,
    preload: f64,
    rate: f64,
    seconds: f64,
}

/// One plate at crack angle `beta` [deg], with `scheme`, its cracks
/// tracked when `tracked` (event scheme only).
fn run_one(
    ctx: &mut Context,
    (cells, orientation): (usize, Orientation),
    beta: f64,
    (scheme, tracked): (Scheme, bool),
    step_rate: f64,
    snapshots: bool,
) -> Result<Run, Error> {
    let probe = AaScene {
        cells,
        beta_deg: beta,
        rate: step_rate,
        orientation,
    };
    let qs = scheme == Scheme::QuasiStatic;
    let rate = if qs {
        // the increment follows the elastic first-break displacement
        let (_, fb, _) = preloaded(&probe)?;
        QS_INCREMENT_FRACTION * fb
    } else {
        step_rate
    };
    let scene = AaScene { rate, ..probe };
    // the event scheme starts at rest: its first event is the exact first
    // break, with no elastic approach to shorten
    let events = scheme == Scheme::Events;
    let (mut plate, first_break, preload) = if events {
        (scene.build()?, f64::NAN, 0.0)
    } else {
        preloaded(&scene)?
    };
    let turned = if orientation == Orientation::LoadOnAxis {
        " load on y"
    } else {
        ""
    };
    let label = format!(
        "{cells}x{cells}{turned} beta {beta} deg {}",
        match scheme {
            Scheme::StepPerIncrement => format!("{:.2e} mm/step", rate * 1e3),
            Scheme::Events if tracked => "rate-free (event-driven) tracked".to_string(),
            Scheme::Events => "rate-free (event-driven)".to_string(),
            _ => {
                let name = name_of(&SCHEMES, &scheme).replace('_', "-");
                format!("{name} {:.2e} mm/increment", rate * 1e3)
            }
        }
    );
    let mut p = params(&plate, scheme, snapshots)?;
    if tracked {
        track(&scene, &mut p, CrackPathDef::tracked())?;
    }
    let report = ctx.load(&label, &mut plate, &p)?;
    let seconds = ctx.last_run_seconds();
    let first_break = if events {
        // the pin displacement of the first event that broke a bond
        report
            .breakages
            .first()
            .and_then(|b| report.history.iter().find(|h| h.increment == b.increment))
            .map_or(f64::NAN, |h| scene.pin_displacement(h.displacement))
    } else {
        first_break
    };
    let m = measure(&scene, &plate, &report, rate, preload, first_break);
    Ok(Run {
        scene,
        plate,
        report,
        m,
        preload,
        rate,
        seconds,
    })
}
