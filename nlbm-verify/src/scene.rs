//! `nlbm run` and `nlbm case`: run one scene and write its results.
//!
//! A run writes, each file atomically ([`write_atomic`]):
//!
//! - `summary.json`: counts, convergence, wall time, the physics modelled,
//!   the peak reaction of a loaded scene, and the unit of every column;
//! - `particles.csv`: `x,y[,z]` [m], then the fields of `[output] fields`:
//!   `ux,uy[,uz]` [m], `damage` [-], strain `exx,eyy,exy` (3D
//!   `exx,eyy,ezz,eyz,exz,exy`) [-] and stress `sxx,...` [Pa] (Hooke's law
//!   of the least-squares strain);
//! - `history.csv`: per recorded load increment (loaded scenes) or per ADR
//!   step (static scenes);
//! - `particles.vtu` (unless `[output] vtk = false`), for ParaView.
//!
//! The scene is read and built before the output folder is created, so
//! bad input leaves nothing behind.

use crate::checkpoint::{self, CheckpointError};
use crate::error::Error;
use crate::io::write_atomic;
use crate::vtk::{write_series, write_vtu, Frame};
use indicatif::{ProgressBar, ProgressStyle};
use nlbm_cases::scene::{
    name_of, BuiltScene, Field, OutputDef, Scene, SceneError, Specimen, FORMS, KRYLOV,
    PRECONDITIONERS, SCHEMES,
};
use nlbm_cases::solver::{Hooks, Solved, Solver};
use nlbm_core::material::hooke_stress;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{Checkpoint, IncrementInfo, LoadingReport, Snapshot};
use serde_json::{json, Value};
use std::cell::{Cell, RefCell};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Memory limit when `/proc/meminfo` cannot be read [bytes].
pub const FALLBACK_MEMORY_LIMIT: u128 = 4 << 30;
/// Seconds between plain progress lines when stderr is not a terminal.
pub const LINE_INTERVAL: Duration = Duration::from_secs(5);

/// How a run ended, for the exit code.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Converged or completed (exit 0).
    Done,
    /// The solver failed; results of the last finite state were written
    /// (exit 1).
    Failed(String),
    /// SIGINT or SIGTERM: results written, summary marked interrupted
    /// (exit 130).
    Interrupted,
}

/// Why a run could not start or could not write.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad scene (exit 2, nothing written).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// `--resume` of a static scene (exit 2, nothing written).
    #[error("{scene}: a static scene has no checkpoint to resume (only loading runs write one)")]
    NothingToResume {
        /// The scene file.
        scene: String,
    },
    /// A checkpoint file that cannot be read (exit 2, nothing written).
    #[error("{path}: {source}")]
    ReadCheckpoint {
        /// The checkpoint file.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint that does not decode (exit 2, nothing written).
    #[error("{path}: {source}")]
    Checkpoint {
        /// The checkpoint file.
        path: String,
        /// Why.
        #[source]
        source: CheckpointError,
    },
    /// A series whose kept frames would not fit in memory (exit 2,
    /// nothing written).
    #[error(
        "{file}:{line}: key `output.series_every`: value {every} keeps up to {frames} frames of \
         {particles} particles, about {need_gib:.2} GiB of memory (with the checkpoint copy); \
         the limit is {limit_gib:.2} GiB: write a frame every more increments"
    )]
    SeriesMemory {
        /// The scene file.
        file: String,
        /// Line of the key.
        line: usize,
        /// `series_every` [increments].
        every: usize,
        /// Frames kept at most [-].
        frames: u128,
        /// Particles of the scene [-].
        particles: usize,
        /// Memory the frames need [GiB].
        need_gib: f64,
        /// The memory limit [GiB].
        limit_gib: f64,
    },
    /// Writing failed (exit 1).
    #[error("writing the results failed: {0}")]
    Write(#[from] Error),
}

impl RunError {
    /// Whether it is the input's fault (exit 2: nothing was written).
    pub fn is_usage(&self) -> bool {
        !matches!(self, Self::Write(_))
    }
}

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (created).
    pub out: PathBuf,
    /// No progress output.
    pub quiet: bool,
    /// Memory limit [bytes]; `None`: the available memory.
    pub memory_limit: Option<u128>,
    /// Set when SIGINT/SIGTERM arrived; checked after every ADR step of a
    /// relaxation and after every increment.
    pub interrupt: Arc<AtomicBool>,
    /// Continue from `out/checkpoint.bin` (a loading run).
    pub resume: bool,
}

/// The available memory [bytes]: `NLBM_MEMORY_LIMIT` if set, else
/// `MemAvailable` of `/proc/meminfo`, else [`FALLBACK_MEMORY_LIMIT`].
pub fn memory_limit() -> u128 {
    if let Some(v) = std::env::var("NLBM_MEMORY_LIMIT")
        .ok()
        .and_then(|s| s.trim().parse::<u128>().ok())
    {
        return v;
    }
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<u128>().ok())
                .map(|kib| kib * 1024)
        })
        .unwrap_or(FALLBACK_MEMORY_LIMIT)
}

/// Reads and builds a scene file (nothing written).
///
/// # Errors
/// [`RunError::Scene`].
pub fn prepare(path: &Path, memory_limit: u128) -> Result<(Scene, BuiltScene), RunError> {
    let scene = Scene::read(path)?;
    let built = scene.build(memory_limit)?;
    Ok((scene, built))
}

/// Runs a built scene and writes its results to `opts.out`.
///
/// # Errors
/// [`RunError::Write`] when a file cannot be written.
pub fn run(scene: &Scene, built: BuiltScene, opts: &RunOptions) -> Result<Outcome, RunError> {
    match built {
        BuiltScene::Two(b) => run_d(scene, b, opts),
        BuiltScene::Three(b) => run_d(scene, b, opts),
    }
}

/// Progress on stderr: a bar on a terminal, lines otherwise, or nothing.
struct Meter {
    bar: Option<ProgressBar>,
    lines: bool,
    last: Instant,
}

impl Meter {
    fn new(quiet: bool, len: Option<u64>) -> Self {
        if quiet {
            return Self {
                bar: None,
                lines: false,
                last: Instant::now(),
            };
        }
        if std::io::stderr().is_terminal() {
            let (bar, tpl) = match len {
                Some(n) => (
                    ProgressBar::new(n),
                    "{bar:30} {pos}/{len} increments [{elapsed_precise}, {per_sec}, ETA {eta}] {msg}",
                ),
                None => (ProgressBar::new_spinner(), "{spinner} [{elapsed_precise}] {msg}"),
            };
            bar.set_style(
                ProgressStyle::with_template(tpl).unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.enable_steady_tick(Duration::from_millis(200));
            Self {
                bar: Some(bar),
                lines: false,
                last: Instant::now(),
            }
        } else {
            Self {
                bar: None,
                lines: true,
                last: Instant::now(),
            }
        }
    }

    fn say(&mut self, pos: Option<u64>, msg: String) {
        if let Some(b) = &self.bar {
            if let Some(p) = pos {
                b.set_position(p);
            }
            b.set_message(msg);
        } else if self.lines && self.last.elapsed() >= LINE_INTERVAL {
            self.last = Instant::now();
            eprintln!("{msg}");
        }
    }

    fn line(&self, msg: &str) {
        match &self.bar {
            Some(b) => b.println(msg),
            None if self.lines => eprintln!("{msg}"),
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// What the run produced, for the result files.
struct Ran<const D: usize> {
    /// The solve.
    solved: Solved<D>,
    /// Why the run failed (the solver's error, a loading run's failed
    /// increment, a checkpoint that could not be written).
    error: Option<String>,
    /// `history.csv`.
    history: String,
    /// Increment of the checkpoint the run resumed from.
    resumed_from: Option<usize>,
    /// Checkpoints written by this process [-].
    checkpoints: usize,
    /// Increment of the last of them.
    last_checkpoint: Option<usize>,
    /// Interrupted inside a relaxation: the state is between increments.
    mid_increment: bool,
}

fn run_d<const D: usize>(
    scene: &Scene,
    mut b: Specimen<D>,
    opts: &RunOptions,
) -> Result<Outcome, RunError>
where
    Dim<D>: Space<D>,
{
    let t0 = Instant::now();
    check_series_memory(scene, &b, opts)?;
    let resume = start_or_resume::<D>(scene, &b, opts)?;
    let mut meter = Meter::new(opts.quiet, b.loading.as_ref().map(|l| l.increments as u64));
    for w in &b.warnings {
        meter.line(&format!("warning: {w}"));
    }
    meter.line(&format!(
        "{}: {}D, {} particles, {} bonds{}",
        scene.file,
        D,
        b.model.len(),
        b.model.lattice.bond_count(),
        if b.failure.is_some() {
            ", fracture"
        } else {
            ""
        }
    ));
    let mut ran = solve(&mut b, opts, &mut meter, &scene.output, resume);
    meter.finish();
    let wall = t0.elapsed().as_secs_f64();
    write_results(scene, &mut b, &mut ran, wall, &opts.out)?;
    Ok(if ran.solved.interrupted {
        Outcome::Interrupted
    } else if let Some(e) = ran.error {
        Outcome::Failed(e)
    } else if !ran.solved.converged && ran.solved.loading.is_none() {
        // a static scene must reach its tolerance; a loading run that ended
        // normally is done (`converged` in the summary says whether its last
        // state is an equilibrium)
        Outcome::Failed(format!(
            "not converged: residual {:e} above the tolerance {:e}",
            ran.solved.residual,
            solver_of(&b, &scene.output).tolerance()
        ))
    } else {
        Outcome::Done
    })
}

/// A fresh run writes its scene's copy and starts from the built state; a
/// resumed one reads the folder's checkpoint (nothing written yet).
fn start_or_resume<const D: usize>(
    scene: &Scene,
    b: &Specimen<D>,
    opts: &RunOptions,
) -> Result<Option<Checkpoint<D>>, RunError>
where
    Dim<D>: Space<D>,
{
    if !opts.resume {
        write_atomic(&opts.out.join("scene.toml"), scene.source.as_bytes())?;
        return Ok(None);
    }
    if b.loading.is_none() {
        return Err(RunError::NothingToResume {
            scene: scene.file.clone(),
        });
    }
    let path = opts.out.join("checkpoint.bin");
    let file = path.display().to_string();
    let bytes = std::fs::read(&path).map_err(|source| RunError::ReadCheckpoint {
        path: file.clone(),
        source,
    })?;
    Ok(Some(checkpoint::decode::<D>(&bytes).map_err(|source| {
        RunError::Checkpoint { path: file, source }
    })?))
}

/// Writes `history.csv`, `particles.csv` and `particles.vtu` (when the
/// final state is finite), the series and `summary.json` to `out`; a
/// non-finite final state is the run's error.
fn write_results<const D: usize>(
    scene: &Scene,
    b: &mut Specimen<D>,
    ran: &mut Ran<D>,
    wall: f64,
    out: &Path,
) -> Result<(), RunError>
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
    let mut summary = summary(scene, b, ran, wall);
    let mut files = vec!["summary.json", "history.csv"];
    write_atomic(&out.join("history.csv"), ran.history.as_bytes())?;
    if finite {
        write_atomic(
            &out.join("particles.csv"),
            particles_csv(b, &scene.output.fields).as_bytes(),
        )?;
        files.push("particles.csv");
        if scene.output.vtk {
            write_vtu(
                &out.join("particles.vtu"),
                &b.model,
                &b.state,
                &b.elastic,
                b.section,
            )?;
            files.push("particles.vtu");
        }
    }
    if let (Some(r), true) = (&ran.solved.loading, scene.output.series_every > 0) {
        // the displacement applied before the first increment [m]: that of
        // an elastic start ([loading] preload_fraction), else 0
        let start = b.preload.map_or(0.0, |p| p.displacement);
        let last_is_good = ran.error.is_none() && !ran.mid_increment;
        write_run_series(b, r, start, last_is_good, out)?;
        files.push("series.pvd");
    }
    summary["files"] = json!(files);
    let text = serde_json::to_string_pretty(&summary).map_err(|source| Error::Json {
        path: out.join("summary.json").display().to_string(),
        source,
    })?;
    write_atomic(&out.join("summary.json"), text.as_bytes())?;
    Ok(())
}

/// The scene's solver, with the frames of `[output] series_every` kept by
/// a loading run.
fn solver_of<const D: usize>(b: &Specimen<D>, output: &OutputDef) -> Solver
where
    Dim<D>: Space<D>,
{
    match Solver::of(b) {
        Solver::Loading(mut p) if output.series_every > 0 => {
            let n = output.series_every;
            p.snapshots = (1..=p.increments / n).map(|k| k * n).collect();
            Solver::Loading(p)
        }
        other => other,
    }
}

/// Runs the scene's solver on `b` with progress on `meter`, interrupts
/// from `opts.interrupt` and the checkpoints of `output`.
fn solve<const D: usize>(
    b: &mut Specimen<D>,
    opts: &RunOptions,
    meter: &mut Meter,
    output: &OutputDef,
    resume: Option<Checkpoint<D>>,
) -> Ran<D>
where
    Dim<D>: Space<D>,
{
    let resumed_from = resume.as_ref().map(|c| c.increment);
    let solver = solver_of(b, output);
    // an elastic start ([loading] preload_fraction) already applied this
    // displacement [m]; the driver counts from it
    let start = b.preload.map_or(0.0, |p| p.displacement);
    let meter = RefCell::new(meter);
    let path = opts.out.join("checkpoint.bin");
    let save_error = RefCell::new(None);
    // wall-time schedule: measured from the start (or resume) of this
    // process and from every checkpoint written
    let last_save = Cell::new(Instant::now());
    let period = output
        .checkpoint_minutes
        .map(|m| Duration::from_secs_f64(m * 60.0));
    let written = Cell::new((0usize, None, false));
    let events = matches!(&solver, Solver::Loading(p) if p.scheme == Scheme::Events);
    let mut hooks = Hooks {
        observe: Box::new(|i: &IncrementInfo| {
            let line = if events {
                format!(
                    "event {} iterations {} load {:.4e} m reaction {:.4e} N broken {}",
                    i.increment,
                    i.steps,
                    start + i.displacement,
                    i.reaction,
                    i.broken_in_run
                )
            } else {
                format!(
                    "increment {} step {} load {:.4e} m reaction {:.4e} N residual {:.2e} broken {}",
                    i.increment,
                    i.steps,
                    start + i.displacement,
                    i.reaction,
                    i.residual,
                    i.broken_in_run
                )
            };
            meter.borrow_mut().say(Some(i.increment as u64), line);
            !opts.interrupt.load(Ordering::SeqCst)
        }),
        stop_now: Box::new(|| opts.interrupt.load(Ordering::SeqCst)),
        status: Box::new(|msg| meter.borrow_mut().say(None, msg)),
        checkpoint_every: output.checkpoint_every,
        checkpoint_due: Box::new(|| period.is_some_and(|p| last_save.get().elapsed() >= p)),
        save: Box::new(|c: &Checkpoint<D>| {
            let (mut n, mut last, _) = written.get();
            match write_atomic(&path, &checkpoint::encode(c)) {
                Ok(()) => {
                    n += 1;
                    last = Some(c.increment);
                }
                Err(e) => *save_error.borrow_mut() = Some(e),
            }
            written.set((n, last, c.in_progress()));
            last_save.set(Instant::now());
        }),
    };
    let solved = solver.run(b, resume, &mut hooks);
    drop(hooks);
    let (checkpoints, last_checkpoint, mid_increment) = written.get();
    let mut error = solved.error.as_ref().map(ToString::to_string);
    if let Some(Stop::SolverFailed(e)) = solved.loading.as_ref().map(|r| &r.stop) {
        // the relaxation's step count restarts every increment in the
        // quasi-static scheme: name the increment too
        let n = solved.loading.as_ref().map_or(0, |r| r.increments);
        error = Some(format!("increment {}: {e}", n + 1));
    }
    if let Some(e) = save_error.into_inner() {
        error = Some(format!("writing a checkpoint failed: {e}"));
    }
    Ran {
        history: history_csv(&solver, &solved, start),
        solved,
        error,
        resumed_from,
        checkpoints,
        last_checkpoint,
        mid_increment,
    }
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
fn history_csv<const D: usize>(solver: &Solver, s: &Solved<D>, start: f64) -> String {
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

/// Bytes one kept frame of the series takes: displacement and damage.
fn frame_bytes<const D: usize>(particles: usize) -> u128 {
    (particles * (D + 1) * std::mem::size_of::<f64>()) as u128
}

/// Refuses (as bad input, before anything is written) a series whose kept
/// frames would not fit in memory: the frames of `[output] series_every`
/// stay in memory until the end of the run, twice while a checkpoint holding
/// them is written.
fn check_series_memory<const D: usize>(
    scene: &Scene,
    b: &Specimen<D>,
    opts: &RunOptions,
) -> Result<(), RunError>
where
    Dim<D>: Space<D>,
{
    let (Some(l), n) = (&b.loading, scene.output.series_every) else {
        return Ok(());
    };
    if n == 0 {
        return Ok(());
    }
    let frames = (l.increments / n + 1) as u128;
    let need = 2 * frames * frame_bytes::<D>(b.model.len());
    let limit = opts.memory_limit.unwrap_or_else(memory_limit);
    if need > limit {
        let gib = |x: u128| x as f64 / (1u128 << 30) as f64;
        return Err(RunError::SeriesMemory {
            file: scene.file.clone(),
            line: scene.line("output.series_every"),
            every: n,
            frames,
            particles: b.model.len(),
            need_gib: gib(need),
            limit_gib: gib(limit),
        });
    }
    Ok(())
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
) -> Result<(), RunError>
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
        Some(r) if matches!(r.stop, Stop::Fractured { .. } | Stop::Separated) => "fractured",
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
            "scheme": b.loading.as_ref().map(|l| name_of(&SCHEMES, &l.scheme)),
            "increments": r.increments,
            "stop": r.stop.to_string(),
            "peak_reaction": num(r.peak_reaction),
            "dissipated_energy": num(r.dissipated_energy),
            "preload": b.preload.map(|p| json!({
                "fraction": scene.loading.as_ref().and_then(|l| l.preload_fraction),
                "increments": p.increments,
                "displacement": p.displacement,
                "first_break_increments": p.scale * nlbm_cases::scene::PRELOAD_UNIT_INCREMENTS,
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
        "tolerance": solver_of(b, &scene.output).tolerance(),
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
            "loaded": b.loading.is_some(),
        },
        "support_reaction": support_reaction(b).into_iter().map(num).collect::<Vec<_>>(),
        "peak_reaction": s.loading.as_ref().map(|r| num(r.peak_reaction)).unwrap_or(Value::Null),
        "loading": loading,
        "warnings": b.warnings,
        "units": units,
    })
}
