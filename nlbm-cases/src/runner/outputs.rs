//! The result files of a run, each written whole or not at all
//! ([`super::files::write_atomic`]): `summary.json`, `particles.csv`,
//! `history.csv`, `particles.vtu` and the series of `[output] series_every`.

use super::files::{write_atomic, WriteError};
use super::vtk::{write_series, write_vtu, Frame};
use crate::scene::{
    name_of, CrackPathDef, Field, Scene, Specimen, FORMS, KRYLOV, PRECONDITIONERS, SCHEMES,
};
use crate::solver::{Solved, Solver};
use nlbm_core::failure::TrackState;
use nlbm_core::material::hooke_stress;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{LoadingReport, Snapshot};
use serde_json::{json, Value};
use std::path::Path;

/// What the run produced, for the result files.
pub(super) struct Ran<const D: usize> {
    /// The solver's stopping tolerance [-] ([`Solver::tolerance`]).
    pub(super) tolerance: f64,
    /// The solve.
    pub(super) solved: Solved<D>,
    /// Why the run failed (the solver's error, a loading run's failed
    /// increment, a checkpoint that could not be written).
    pub(super) error: Option<String>,
    /// `history.csv`.
    pub(super) history: String,
    /// Increment of the checkpoint the run resumed from.
    pub(super) resumed_from: Option<usize>,
    /// Checkpoints written by this process [-].
    pub(super) checkpoints: usize,
    /// Increment of the last of them.
    pub(super) last_checkpoint: Option<usize>,
    /// Interrupted inside a relaxation: the state is between increments.
    pub(super) mid_increment: bool,
}

/// A finished run: the specimen's final state with its fields updated, the
/// solve, and the summary its files will carry. Written by [`Kept::write`],
/// read by [`super::RunResult`].
pub(super) struct Kept<const D: usize> {
    /// The scene as read (its text and `[output]` table).
    pub(super) scene: Scene,
    /// The specimen in its final state.
    pub(super) b: Specimen<D>,
    /// The solve.
    pub(super) ran: Ran<D>,
    /// `summary.json`.
    pub(super) summary: Value,
    /// Whether every number of `particles.csv` is finite (it and
    /// `particles.vtu` are written only then).
    pub(super) finite: bool,
}

/// Ends a run: updates the fields of the final state, makes a non-finite
/// final state the run's error and forms the summary (with the files that
/// [`Kept::write`] will write).
pub(super) fn finish<const D: usize>(
    scene: &Scene,
    mut b: Specimen<D>,
    mut ran: Ran<D>,
    wall: f64,
) -> Kept<D>
where
    Dim<D>: Space<D>,
{
    b.state.update_fields(&b.model);
    // every number particles.csv and particles.vtu would hold: a diverged
    // state can have finite displacements whose stress overflows
    let finite = (0..b.model.len()).all(|i| {
        b.state.u[i].iter().all(|x| x.is_finite())
            && b.state.strain[i].iter().flatten().all(|x| x.is_finite())
            && hooke_stress(&b.elastic, b.section, &b.state.strain[i])
                .iter()
                .flatten()
                .all(|x| x.is_finite())
    });
    if !finite && ran.error.is_none() {
        ran.error = Some("the final state holds a non-finite number".into());
    }
    let mut kept = Kept {
        summary: summary(scene, &b, &ran, wall),
        scene: scene.clone(),
        b,
        ran,
        finite,
    };
    kept.summary["files"] = json!(kept.files());
    kept
}

impl<const D: usize> Kept<D>
where
    Dim<D>: Space<D>,
{
    /// The result files [`Kept::write`] writes, `scene.toml` aside.
    fn files(&self) -> Vec<&'static str> {
        let mut files = vec!["summary.json", "history.csv"];
        if self.finite {
            files.push("particles.csv");
            if self.scene.output.vtk {
                files.push("particles.vtu");
            }
        }
        if self.ran.solved.loading.is_some() && self.scene.output.series_every > 0 {
            files.push("series.pvd");
        }
        if self.tracks().is_some() {
            files.push("crack_paths.csv");
        }
        files
    }

    /// The tracked crack paths at the end of the run, when they were
    /// tracked.
    fn tracks(&self) -> Option<&TrackState> {
        self.ran.solved.loading.as_ref()?.tracks.as_ref()
    }

    /// `crack_paths.csv`'s text, when the crack paths were tracked.
    pub(super) fn crack_paths_csv(&self) -> Option<String> {
        self.tracks().map(crack_paths_csv)
    }

    /// Writes `history.csv`, `particles.csv` and `particles.vtu` (when the
    /// final state is finite), the series and `summary.json` to `out`
    /// (the summary last: a folder with a summary holds a whole result).
    pub(super) fn write(&self, out: &Path) -> Result<(), WriteError> {
        let (b, ran) = (&self.b, &self.ran);
        write_atomic(&out.join("history.csv"), ran.history.as_bytes())?;
        if self.finite {
            write_atomic(
                &out.join("particles.csv"),
                particles_csv(b, &self.scene.output.fields).as_bytes(),
            )?;
            if self.scene.output.vtk {
                write_vtu(
                    &out.join("particles.vtu"),
                    &b.model,
                    &b.state,
                    &b.elastic,
                    b.section,
                )?;
            }
        }
        if let Some(text) = self.crack_paths_csv() {
            write_atomic(&out.join("crack_paths.csv"), text.as_bytes())?;
        }
        if let (Some(r), true) = (&ran.solved.loading, self.scene.output.series_every > 0) {
            // the displacement applied before the first increment [m]: that
            // of an elastic start ([loading] preload_fraction), else 0
            let start = b.preload.map_or(0.0, |p| p.displacement);
            let last_is_good = ran.error.is_none() && !ran.mid_increment;
            write_run_series(b, r, start, last_is_good, out)?;
        }
        let text =
            serde_json::to_string_pretty(&self.summary).map_err(|source| WriteError::Json {
                path: out.join("summary.json").display().to_string(),
                source,
            })?;
        write_atomic(&out.join("summary.json"), text.as_bytes())?;
        Ok(())
    }

    /// Positions, row by row [m].
    pub(super) fn positions(&self) -> Vec<f64> {
        (0..self.b.model.len())
            .flat_map(|i| self.b.model.lattice.position(i))
            .collect()
    }

    /// One value or row per particle of the final state, `None` when it is
    /// not finite.
    pub(super) fn field(&self, field: Field) -> Option<Vec<f64>> {
        if !self.finite {
            return None;
        }
        let b = &self.b;
        let comps = components::<D>();
        let mut v = Vec::new();
        for i in 0..b.model.len() {
            match field {
                Field::Displacement => v.extend(b.state.u[i]),
                Field::Damage => v.push(b.state.damage(&b.model, i)),
                Field::Strain => v.extend(comps.iter().map(|&(p, q)| b.state.strain[i][p][q])),
                Field::Stress => {
                    let st = hooke_stress(&b.elastic, b.section, &b.state.strain[i]);
                    v.extend(comps.iter().map(|&(p, q)| st[p][q]));
                }
            }
        }
        Some(v)
    }
}

/// The column names of `field` in `particles.csv` (`ux,uy`,
/// `damage`, `exx,eyy,exy`, ...).
pub(super) fn field_columns<const D: usize>(field: Field) -> Vec<String>
where
    Dim<D>: Space<D>,
{
    columns::<D>(&[field])
        .into_iter()
        .skip(D)
        .map(|(c, _)| c)
        .collect()
}

/// `history.csv`'s columns for the event scheme: `increment` is the event
/// (0: the unit solve before the first break), `steps` the Krylov
/// iterations so far, then the event's own: the reaction just before its
/// breaks, the bonds it broke, whether it was an avalanche (1) or the next
/// critical bond (0), the secant envelope's next critical point
/// (displacement [m], reaction [N]; empty when nothing can break) and its
/// iterations.
const EVENT_COLUMNS: &str = "increment,steps,displacement,reaction,broken_bonds,stored_energy,\
dissipated_energy,residual,reaction_before,broken_now,avalanche,critical_displacement,\
critical_reaction,iterations";

/// `history.csv`: per recorded increment of a loading run (nothing when
/// it could not start), else per residual of the relaxations or the
/// Krylov solve.
pub(super) fn history_csv<const D: usize>(solver: &Solver, s: &Solved<D>, start: f64) -> String {
    if let Solver::Loading(_) = solver {
        let Some(r) = &s.loading else {
            return String::new();
        };
        let events = r.history.iter().any(|h| h.event.is_some());
        let mut t = String::from(if events {
            EVENT_COLUMNS
        } else {
            "increment,steps,displacement,reaction,broken_bonds,stored_energy,dissipated_energy,residual"
        });
        t.push('\n');
        for h in &r.history {
            t.push_str(&format!(
                "{},{},{:e},{:e},{},{:e},{:e},{:e}",
                h.increment,
                h.steps,
                start + h.displacement,
                h.reaction,
                h.broken,
                h.stored_energy,
                h.dissipated_energy,
                h.residual
            ));
            if let Some(e) = &h.event {
                // an event that leaves nothing to break has no next
                // critical point: empty cells, not inf
                let (cd, cr) = if e.critical_displacement.is_finite() {
                    (
                        format!("{:e}", start + e.critical_displacement),
                        format!("{:e}", e.critical_reaction),
                    )
                } else {
                    (String::new(), String::new())
                };
                t.push_str(&format!(
                    ",{:e},{},{},{cd},{cr},{}",
                    e.reaction_before,
                    e.broken_now,
                    u8::from(e.avalanche),
                    e.iterations
                ));
            }
            t.push('\n');
        }
        return t;
    }
    let mut t = String::from("relaxation,step,residual,broken_bonds\n");
    for r in &s.history {
        t.push_str(&format!(
            "{},{},{:e},{}\n",
            r.round, r.step, r.residual, r.broken
        ));
    }
    t
}

/// Which solver ran, for summary.json.
fn solver_summary<const D: usize>(b: &Specimen<D>, s: &Solved<D>) -> Value {
    match &b.statics {
        None => json!({
            "method": "adr",
            "tolerance": b.adr.tolerance,
            "tolerance_measure": "|F_free| / max(|b|, |reactions|)",
        }),
        Some(p) => json!({
            "method": "static",
            "krylov": name_of(&KRYLOV, &p.method),
            "preconditioner": name_of(&PRECONDITIONERS, &p.preconditioner),
            "form": name_of(&FORMS, &p.form),
            "tolerance": p.tolerance,
            "tolerance_measure": "|b_f - K_ff u_f| / |b_f - K_fc u_c| (Krylov); `residual` is ADR's measure",
            "iterations": s.steps(),
            "multigrid_levels": s.levels,
        }),
    }
}

/// Writes `DIR/series.pvd` and `DIR/series/series_<increment>.vtu`: the
/// frames kept every `series_every` increments and, when the run ended at
/// the end of an increment without a solver failure, its last state; the time of a frame is its
/// applied displacement [m]: `start` plus the increment times the largest
/// rate.
fn write_run_series<const D: usize>(
    b: &Specimen<D>,
    r: &LoadingReport<D>,
    start: f64,
    last_is_good: bool,
    out: &Path,
) -> Result<(), WriteError>
where
    Dim<D>: Space<D>,
{
    let r_ref = b.bc.reference_rate();
    let last = (last_is_good
        && r.increments > 0
        && r.snapshots.last().map(|s| s.increment) != Some(r.increments))
    .then(|| Snapshot {
        increment: r.increments,
        displacement: b.state.u.clone(),
        damage: (0..b.model.len())
            .map(|i| b.state.damage(&b.model, i))
            .collect(),
    });
    let frames: Vec<Frame<'_, D>> = r
        .snapshots
        .iter()
        .chain(last.as_ref())
        .map(|s| Frame {
            applied: start + s.increment as f64 * r_ref,
            snapshot: s,
        })
        .collect();
    write_series(out, "series", &b.model, &frames)?;
    Ok(())
}

fn axes<const D: usize>() -> &'static [&'static str]
where
    Dim<D>: Space<D>,
{
    <Dim<D> as Space<D>>::AXES
}

/// Strain and stress component index pairs in the order written.
fn components<const D: usize>() -> Vec<(usize, usize)> {
    if D == 2 {
        vec![(0, 0), (1, 1), (0, 1)]
    } else {
        vec![(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    }
}

/// Column names and units of `particles.csv`.
fn columns<const D: usize>(fields: &[Field]) -> Vec<(String, &'static str)>
where
    Dim<D>: Space<D>,
{
    let ax = axes::<D>();
    let mut c: Vec<(String, &str)> = ax.iter().map(|a| (a.to_string(), "m")).collect();
    for f in fields {
        match f {
            Field::Displacement => c.extend(ax.iter().map(|a| (format!("u{a}"), "m"))),
            Field::Damage => c.push(("damage".into(), "-")),
            Field::Strain => c.extend(
                components::<D>()
                    .into_iter()
                    .map(|(p, q)| (format!("e{}{}", ax[p], ax[q]), "-")),
            ),
            Field::Stress => c.extend(
                components::<D>()
                    .into_iter()
                    .map(|(p, q)| (format!("s{}{}", ax[p], ax[q]), "Pa")),
            ),
        }
    }
    c
}

fn particles_csv<const D: usize>(b: &Specimen<D>, fields: &[Field]) -> String
where
    Dim<D>: Space<D>,
{
    let cols = columns::<D>(fields);
    let mut s = cols
        .iter()
        .map(|c| c.0.as_str())
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    let comps = components::<D>();
    let mut row = Vec::with_capacity(cols.len());
    for i in 0..b.model.len() {
        row.clear();
        row.extend(b.model.lattice.position(i));
        for f in fields {
            match f {
                Field::Displacement => row.extend(b.state.u[i]),
                Field::Damage => row.push(b.state.damage(&b.model, i)),
                Field::Strain => row.extend(comps.iter().map(|&(p, q)| b.state.strain[i][p][q])),
                Field::Stress => {
                    let st = hooke_stress(&b.elastic, b.section, &b.state.strain[i]);
                    row.extend(comps.iter().map(|&(p, q)| st[p][q]));
                }
            }
        }
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// Support reaction: minus the internal force times the cell volume,
/// summed over the constrained components, per axis [N].
fn support_reaction<const D: usize>(b: &Specimen<D>) -> Vec<f64>
where
    Dim<D>: Space<D>,
{
    let v = b.model.stiffness.cell_volume;
    let mut r = vec![0.0; D];
    for p in b.bc.prescribed() {
        r[p.component] -= b.state.force[p.particle][p.component] * v;
    }
    r
}

/// The status word of `summary.json`. The specimen's word is kept apart
/// from the run's: a loading run whose specimen broke as intended (its
/// reaction fell below the stop fraction of the peak, or no load path is
/// left) is `fractured`; `failed` is for a run that failed (the solver's
/// error, a failed increment, a checkpoint not written).
fn status<const D: usize>(ran: &Ran<D>) -> &'static str {
    let s = &ran.solved;
    match &s.loading {
        _ if s.interrupted => "interrupted",
        _ if ran.error.is_some() => "failed",
        Some(r)
            if matches!(
                r.stop,
                Stop::Fractured { .. } | Stop::Separated | Stop::Arrested
            ) =>
        {
            "fractured"
        }
        Some(_) => "loaded",
        None if s.converged => "converged",
        None => "not converged",
    }
}

fn summary<const D: usize>(scene: &Scene, b: &Specimen<D>, ran: &Ran<D>, wall: f64) -> Value
where
    Dim<D>: Space<D>,
{
    let s = &ran.solved;
    let bonds = b.model.lattice.bond_count();
    let broken = bonds - b.state.bonds.intact_count();
    let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let loading = s.loading.as_ref().map(|r| {
        json!({
            "scheme": b.loading.as_ref().map(|l| name_of(&SCHEMES, &l.scheme.kind())),
            "increments": r.increments,
            "stop": r.stop.to_string(),
            "peak_reaction": num(r.peak_reaction),
            "dissipated_energy": num(r.dissipated_energy),
            "fragments": json!({
                "count": r.fragments.pieces.len(),
                "particles": r.fragments.particles(),
                "coarse_pinned": r.fragments.coarse_pinned,
                "pieces": r.fragments.pieces.iter().map(|p| json!({
                    "particles": p.particles,
                    "hold": p.hold.name(),
                    "since": p.since,
                    "handling": p.handling.name(),
                })).collect::<Vec<_>>(),
            }),
            "preload": b.preload.map(|p| json!({
                "fraction": scene.loading.as_ref().and_then(|l| l.preload_fraction),
                "increments": p.increments,
                "displacement": p.displacement,
                "first_break_increments": p.scale * crate::scene::PRELOAD_UNIT_INCREMENTS,
            })),
        })
    });
    let mut units = serde_json::Map::new();
    for (c, u) in columns::<D>(&scene.output.fields) {
        units.insert(format!("particles.csv:{c}"), json!(u));
    }
    let history: &[(&str, &str)] = if b.loading.is_some() {
        &[
            ("history.csv:displacement", "m"),
            ("history.csv:reaction", "N"),
            ("history.csv:stored_energy", "J"),
            ("history.csv:dissipated_energy", "J"),
            ("history.csv:residual", "-"),
            ("history.csv:reaction_before", "N"),
            ("history.csv:critical_displacement", "m"),
            ("history.csv:critical_reaction", "N"),
            ("peak_reaction", "N"),
            ("loading.dissipated_energy", "J"),
            ("loading.preload.displacement", "m"),
        ]
    } else {
        &[("history.csv:residual", "-")]
    };
    for &(c, u) in [
        ("residual", "-"),
        ("tolerance", "-"),
        ("wall_seconds", "s"),
        ("support_reaction", "N"),
        ("physics.thickness", "m"),
        ("physics.critical_energy", "J/m^6"),
        ("physics.dilatation_modulus", "Pa"),
        ("physics.crack_path.tracking_radius", "spacings"),
        ("physics.crack_path.look_ahead", "spacings"),
        ("crack_paths.csv:x", "m"),
        ("crack_paths.csv:y", "m"),
    ]
    .iter()
    .chain(history)
    {
        units.insert(c.into(), json!(u));
    }
    json!({
        "scene": scene.file,
        "status": status(ran),
        "interrupted": s.interrupted,
        "resumed_from_increment": ran.resumed_from,
        "checkpoints": { "written": ran.checkpoints, "last_increment": ran.last_checkpoint },
        "error": ran.error,
        "particles": b.model.len(),
        "bonds": bonds,
        "broken_bonds": broken,
        "pre_crack_bonds": b.crack_bonds,
        "broken_in_run": s.broken,
        "steps": s.steps(),
        "converged": s.converged && ran.error.is_none() && !s.interrupted,
        "residual": num(s.residual),
        "tolerance": ran.tolerance,
        "solver": solver_summary(b, s),
        "wall_seconds": wall,
        "threads": rayon::current_num_threads(),
        "physics": {
            "dimension": D,
            "section": b.section.name(),
            "thickness": if D == 2 { json!(b.section.thickness()) } else { Value::Null },
            "tangential_bonds": b.model.has_tangential(),
            "dilatation_modulus": b.model.stiffness.kv,
            "surface_correction": b.model.surface().map_or("none", |f| f.method().name()),
            "corrected_particles": b.model.surface().map_or(0, |f| f.corrected_particles()),
            "fracture": b.failure.is_some(),
            "critical_energy": b.failure.map(|f| f.critical_energy),
            "crack_path": b.failure.map(|_| crack_path_summary(scene.material.crack_path)),
            "disorder": b.disorder.map(|d| json!({
                "weibull_modulus": d.disorder.modulus,
                "seed": d.disorder.seed,
                "min_factor": d.min_factor,
            })),
            "loaded": b.loading.is_some(),
        },
        "support_reaction": support_reaction(b).into_iter().map(num).collect::<Vec<_>>(),
        "peak_reaction": s.loading.as_ref().map(|r| num(r.peak_reaction)).unwrap_or(Value::Null),
        "loading": loading,
        "warnings": b.warnings,
        "units": units,
    })
}

/// `physics.crack_path` of the summary: how the crack paths formed.
fn crack_path_summary(path: CrackPathDef) -> Value {
    match path {
        CrackPathDef::Lattice => json!({ "kind": "lattice" }),
        CrackPathDef::Tracked {
            radius,
            look_ahead,
            rule,
        } => json!({
            "kind": "tracked",
            "tracking_radius": radius,
            "look_ahead": look_ahead,
            "tracking_rule": rule.name(),
        }),
    }
}

/// `crack_paths.csv`: every tracked path at the end of the run, one row per
/// point of its polyline in reference coordinates [m]. `kind` is
/// `pre_crack` (a pre-crack segment) or `tip` (the path a tip grew, from
/// where it started; `active` 1 when the tip still grew at the end, 0 when
/// it had stopped at a free surface or another crack).
fn crack_paths_csv(t: &TrackState) -> String {
    let mut out = String::from("path,kind,active,point,x,y\n");
    for (k, path) in t.paths.iter().enumerate() {
        let tip = t.tips.iter().find(|tip| tip.path == k);
        let (kind, active) = match tip {
            Some(tip) => ("tip", if tip.active { "1" } else { "0" }),
            None => ("pre_crack", ""),
        };
        for (i, p) in path.iter().enumerate() {
            out.push_str(&format!("{k},{kind},{active},{i},{:e},{:e}\n", p[0], p[1]));
        }
    }
    out
}
