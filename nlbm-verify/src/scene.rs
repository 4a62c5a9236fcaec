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

use crate::checkpoint;
use crate::io::write_atomic;
use crate::vtk::{write_series, write_vtu, Frame};
use indicatif::{ProgressBar, ProgressStyle};
use nlbm_cases::scene::{Built, BuiltScene, Field, OutputDef, Scene, SceneError};
use nlbm_core::failure::break_overloaded;
use nlbm_core::material::hooke_stress;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{
    run_resumable, Checkpoint, Hooks, IncrementInfo, LoadingReport, Snapshot,
};
use nlbm_core::solver::statics::{self, Method, Preconditioner};
use nlbm_core::stability::TangentialForm;
use serde_json::{json, Value};
use std::cell::Cell;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Memory limit when `/proc/meminfo` cannot be read [bytes].
pub const FALLBACK_MEMORY_LIMIT: u128 = 4 << 30;
/// Static fracturing scenes: relax-and-break rounds at most [-] (each
/// round breaks at least one bond, so a lattice with `B` bonds needs at
/// most `B`; this bounds a runaway).
pub const MAX_BREAK_ROUNDS: usize = 100_000;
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
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// Bad scene (exit 2, nothing written).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Bad command-line usage (exit 2, nothing written).
    #[error("{0}")]
    Usage(String),
    /// Writing failed (exit 1).
    #[error("writing the results failed: {0}")]
    Write(String),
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

/// What the solve produced.
struct Solved<const D: usize> {
    converged: bool,
    residual: f64,
    steps: usize,
    error: Option<String>,
    interrupted: bool,
    history: String,
    loading: Option<LoadingReport<D>>,
    broken_in_run: usize,
    /// Increment of the checkpoint the run resumed from.
    resumed_from: Option<usize>,
    /// Particles per multigrid level of a static solve (finest first).
    levels: Vec<usize>,
    /// Checkpoints written by this process [-].
    checkpoints: usize,
    /// Increment of the last of them.
    last_checkpoint: Option<usize>,
    /// Interrupted inside a relaxation: the state is between increments.
    mid_increment: bool,
}

fn run_d<const D: usize>(
    scene: &Scene,
    mut b: Built<D>,
    opts: &RunOptions,
) -> Result<Outcome, RunError>
where
    Dim<D>: Space<D>,
{
    let t0 = Instant::now();
    check_series_memory(scene, &b, opts)?;
    let resume = if opts.resume {
        let path = opts.out.join("checkpoint.bin");
        if b.loading.is_none() {
            return Err(RunError::Usage(format!(
                "{}: a static scene has no checkpoint to resume (only loading runs write one)",
                scene.file
            )));
        }
        let bytes = std::fs::read(&path)
            .map_err(|e| RunError::Usage(format!("{}: {e}", path.display())))?;
        Some(
            checkpoint::decode::<D>(&bytes)
                .map_err(|e| RunError::Usage(format!("{}: {e}", path.display())))?,
        )
    } else {
        write_atomic(&opts.out.join("scene.toml"), scene.source.as_bytes())
            .map_err(RunError::Write)?;
        None
    };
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
    let solved = solve(&mut b, opts, &mut meter, &scene.output, resume);
    meter.finish();
    let wall = t0.elapsed().as_secs_f64();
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
    let mut solved = solved;
    if !finite && solved.error.is_none() {
        solved.error = Some("the final state holds a non-finite number".into());
    }
    let summary = summary(scene, &b, &solved, wall);
    let out = &opts.out;
    let mut files = vec!["summary.json", "history.csv"];
    write_atomic(&out.join("history.csv"), solved.history.as_bytes()).map_err(RunError::Write)?;
    if finite {
        write_atomic(
            &out.join("particles.csv"),
            particles_csv(&b, &scene.output.fields).as_bytes(),
        )
        .map_err(RunError::Write)?;
        files.push("particles.csv");
        if scene.output.vtk {
            write_vtu(
                &out.join("particles.vtu"),
                &b.model,
                &b.state,
                &b.elastic,
                b.section,
            )
            .map_err(RunError::Write)?;
            files.push("particles.vtu");
        }
    }
    if let (Some(r), true) = (&solved.loading, scene.output.series_every > 0) {
        // the displacement applied before the first increment [m]: that of
        // an elastic start ([loading] preload_fraction), else 0
        let start = b.preload.map_or(0.0, |p| p.displacement);
        let last_is_good = solved.error.is_none() && !solved.mid_increment;
        write_run_series(&b, r, start, last_is_good, out)?;
        files.push("series.pvd");
    }
    let mut summary = summary;
    summary["files"] = json!(files);
    let text =
        serde_json::to_string_pretty(&summary).map_err(|e| RunError::Write(e.to_string()))?;
    write_atomic(&out.join("summary.json"), text.as_bytes()).map_err(RunError::Write)?;
    Ok(if solved.interrupted {
        Outcome::Interrupted
    } else if let Some(e) = solved.error {
        Outcome::Failed(e)
    } else if !solved.converged && solved.loading.is_none() {
        // a static scene must reach its tolerance; a loading run that ended
        // normally is done (`converged` in the summary says whether its last
        // state is an equilibrium)
        Outcome::Failed(format!(
            "not converged: residual {:e} above the tolerance {:e}",
            solved.residual,
            tolerance(&b)
        ))
    } else {
        Outcome::Done
    })
}

fn solve<const D: usize>(
    b: &mut Built<D>,
    opts: &RunOptions,
    meter: &mut Meter,
    output: &OutputDef,
    resume: Option<Checkpoint<D>>,
) -> Solved<D>
where
    Dim<D>: Space<D>,
{
    let mut s = Solved {
        converged: false,
        residual: f64::NAN,
        steps: 0,
        error: None,
        interrupted: false,
        history: String::new(),
        loading: None,
        broken_in_run: 0,
        resumed_from: resume.as_ref().map(|c| c.increment),
        levels: Vec::new(),
        checkpoints: 0,
        last_checkpoint: None,
        mid_increment: false,
    };
    if let Some(mut params) = b.loading.clone() {
        if output.series_every > 0 {
            let n = output.series_every;
            params.snapshots = (1..=params.increments / n).map(|k| k * n).collect();
        }
        // an elastic start ([loading] preload_fraction) already applied
        // this displacement [m]; the driver counts from it
        let start = b.preload.map_or(0.0, |p| p.displacement);
        let interrupt = opts.interrupt.clone();
        let stop_flag = opts.interrupt.clone();
        let mut stop_now = || stop_flag.load(Ordering::SeqCst);
        let mut observe = |i: &IncrementInfo| {
            meter.say(
                Some(i.increment as u64),
                format!(
                    "increment {} step {} load {:.4e} m reaction {:.4e} N residual {:.2e} broken {}",
                    i.increment,
                    i.steps,
                    start + i.displacement,
                    i.reaction,
                    i.residual,
                    i.broken_in_run
                ),
            );
            !interrupt.load(Ordering::SeqCst)
        };
        let path = opts.out.join("checkpoint.bin");
        let mut save_error = None;
        // wall-time schedule: measured from the start (or resume) of this
        // process and from every checkpoint written
        let last_save = Cell::new(Instant::now());
        let period = output
            .checkpoint_minutes
            .map(|m| Duration::from_secs_f64(m * 60.0));
        let mut due = || period.is_some_and(|p| last_save.get().elapsed() >= p);
        let (mut written, mut last_inc, mut mid) = (0usize, None, false);
        let mut save = |c: &Checkpoint<D>| {
            match write_atomic(&path, &checkpoint::encode(c)) {
                Ok(()) => {
                    written += 1;
                    last_inc = Some(c.increment);
                }
                Err(e) => save_error = Some(e),
            }
            mid = c.in_progress.is_some();
            last_save.set(Instant::now());
        };
        let r = run_resumable(
            &b.model,
            &mut b.bc,
            &mut b.state,
            b.failure.as_ref(),
            &params,
            resume,
            &mut Hooks {
                observe: &mut observe,
                stop_now: &mut stop_now,
                checkpoint_every: output.checkpoint_every,
                checkpoint_due: &mut due,
                save: &mut save,
            },
        );
        s.checkpoints = written;
        s.last_checkpoint = last_inc;
        s.mid_increment = mid;
        if let Some(e) = save_error {
            s.error = Some(format!("writing a checkpoint failed: {e}"));
        }
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                s.error = Some(e.to_string());
                return s;
            }
        };
        let save_failed = s.error.clone();
        s.history = String::from(
            "increment,steps,displacement,reaction,broken_bonds,stored_energy,dissipated_energy,residual\n",
        );
        for h in &r.history {
            s.history.push_str(&format!(
                "{},{},{:e},{:e},{},{:e},{:e},{:e}\n",
                h.increment,
                h.steps,
                start + h.displacement,
                h.reaction,
                h.broken,
                h.stored_energy,
                h.dissipated_energy,
                h.residual
            ));
        }
        s.steps = r.steps;
        s.residual = r.history.last().map(|h| h.residual).unwrap_or(f64::NAN);
        s.broken_in_run = r.breakages.len();
        match &r.stop {
            // the relaxation's step count restarts every increment in the
            // quasi-static scheme: name the increment too
            Stop::SolverFailed(e) => s.error = Some(format!("increment {}: {e}", r.increments + 1)),
            Stop::Interrupted => s.interrupted = true,
            // a loading run that ended normally is in equilibrium only if
            // its last state relaxed to the tolerance: one ADR step per
            // increment leaves it out of balance, and `converged` says so
            _ => s.converged = s.residual <= b.adr.tolerance,
        }
        if save_failed.is_some() {
            s.error = save_failed;
        }
        s.loading = Some(r);
        return s;
    }
    // an elastic scene with `[solver] method = "static"` (the reader
    // refuses it with a failure criterion): one linear solve; history.csv
    // holds its Krylov residual per iteration
    if let Some(p) = &b.statics {
        meter.say(None, "static solve".to_string());
        s.history = String::from("relaxation,step,residual,broken_bonds\n");
        match statics::solve(&b.model, &b.bc, &mut b.state, p) {
            Ok(info) => {
                for (k, r) in info.history.iter().enumerate() {
                    s.history.push_str(&format!("1,{},{r:e},0\n", k + 1));
                }
                s.steps = info.iterations;
                s.residual = info.residual;
                s.converged = true;
                s.levels = info.levels;
            }
            Err(e) => s.error = Some(e.to_string()),
        }
        return s;
    }
    // static scene: relax; with a failure criterion, break what is
    // overloaded and relax again until nothing breaks
    s.history = String::from("relaxation,step,residual,broken_bonds\n");
    for round in 1..=MAX_BREAK_ROUNDS {
        meter.say(
            None,
            format!("relaxation {round} ({} steps so far)", s.steps),
        );
        let before = b.state.bonds.broken_log().len();
        let flag = opts.interrupt.clone();
        let info = adr::solve_until(&b.model, &b.bc, &mut b.state, &b.adr, &mut || {
            flag.load(Ordering::SeqCst)
        });
        let info = match info {
            Ok(i) => i,
            Err(e) => {
                s.error = Some(e.to_string());
                return s;
            }
        };
        let every = b.adr.history_every;
        for (k, r) in info.history.iter().enumerate() {
            s.history
                .push_str(&format!("{round},{},{r:e},{before}\n", s.steps + k * every));
        }
        s.steps += info.iterations + 1;
        s.residual = info.residual;
        if info.interrupted {
            // Ctrl-C during the relaxation: the last iterate, not converged
            s.interrupted = true;
            return s;
        }
        s.converged = true;
        let found = match &b.failure {
            Some(f) => break_overloaded(&b.model, &mut b.state, f),
            None => Vec::new(),
        };
        if found.is_empty() {
            return s;
        }
        s.broken_in_run += found.len();
        s.converged = false;
        if opts.interrupt.load(Ordering::SeqCst) {
            s.interrupted = true;
            return s;
        }
    }
    s.error = Some(format!(
        "bonds still break after {MAX_BREAK_ROUNDS} relaxations"
    ));
    s
}

/// The stopping tolerance of the solver that ran [-].
fn tolerance<const D: usize>(b: &Built<D>) -> f64 {
    b.statics.as_ref().map_or(b.adr.tolerance, |p| p.tolerance)
}

/// Which solver ran, for summary.json.
fn solver_summary<const D: usize>(b: &Built<D>, s: &Solved<D>) -> Value {
    match &b.statics {
        None => json!({
            "method": "adr",
            "tolerance": b.adr.tolerance,
            "tolerance_measure": "|F_free| / max(|b|, |reactions|)",
        }),
        Some(p) => json!({
            "method": "static",
            "krylov": match p.method {
                Method::Cg => "cg",
                Method::BiCgStab => "bicgstab",
                Method::Direct => "direct",
            },
            "preconditioner": match p.preconditioner {
                Preconditioner::Multigrid => "multigrid",
                Preconditioner::Jacobi => "jacobi",
                Preconditioner::Identity => "none",
            },
            "form": match p.form {
                TangentialForm::Variational => "variational",
                _ => "paper",
            },
            "tolerance": p.tolerance,
            "tolerance_measure": "|b_f - K_ff u_f| / |b_f - K_fc u_c| (Krylov); `residual` is ADR's measure",
            "iterations": s.steps,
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
    b: &Built<D>,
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
        return Err(RunError::Usage(format!(
            "{}:{}: key `output.series_every`: value {n} keeps up to {frames} frames of {} \
             particles, about {:.2} GiB of memory (with the checkpoint copy); the limit is \
             {:.2} GiB: write a frame every more increments",
            scene.file,
            scene.line("output.series_every"),
            b.model.len(),
            gib(need),
            gib(limit)
        )));
    }
    Ok(())
}

/// Writes `DIR/series.pvd` and `DIR/series/series_<increment>.vtu`: the
/// frames kept every `series_every` increments and, when the run ended at
/// the end of an increment without a solver failure, its last state; the time of a frame is its
/// applied displacement [m]: `start` plus the increment times the largest
/// rate.
fn write_run_series<const D: usize>(
    b: &Built<D>,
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
    write_series(out, "series", &b.model, &frames).map_err(RunError::Write)?;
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

fn particles_csv<const D: usize>(b: &Built<D>, fields: &[Field]) -> String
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
fn support_reaction<const D: usize>(b: &Built<D>) -> Vec<f64>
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

fn summary<const D: usize>(scene: &Scene, b: &Built<D>, s: &Solved<D>, wall: f64) -> Value
where
    Dim<D>: Space<D>,
{
    let bonds = b.model.lattice.bond_count();
    let broken = bonds - b.state.bonds.intact_count();
    let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let loading = s.loading.as_ref().map(|r| {
        json!({
            "scheme": match b.loading.as_ref().map(|l| l.scheme) {
                Some(Scheme::StepPerIncrement) => "step_per_increment",
                _ => "quasi_static",
            },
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
    ]
    .iter()
    .chain(history)
    {
        units.insert(c.into(), json!(u));
    }
    json!({
        "scene": scene.file,
        "status": if s.interrupted { "interrupted" } else if s.error.is_some() { "failed" } else if s.loading.is_some() { "loaded" } else if s.converged { "converged" } else { "not converged" },
        "interrupted": s.interrupted,
        "resumed_from_increment": s.resumed_from,
        "checkpoints": { "written": s.checkpoints, "last_increment": s.last_checkpoint },
        "error": s.error,
        "particles": b.model.len(),
        "bonds": bonds,
        "broken_bonds": broken,
        "pre_crack_bonds": b.crack_bonds,
        "broken_in_run": s.broken_in_run,
        "steps": s.steps,
        "converged": s.converged && s.error.is_none() && !s.interrupted,
        "residual": num(s.residual),
        "tolerance": tolerance(b),
        "solver": solver_summary(b, s),
        "wall_seconds": wall,
        "threads": rayon::current_num_threads(),
        "physics": {
            "dimension": D,
            "section": b.section.name(),
            "thickness": if D == 2 { json!(b.section.thickness()) } else { Value::Null },
            "tangential_bonds": b.model.has_tangential(),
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
