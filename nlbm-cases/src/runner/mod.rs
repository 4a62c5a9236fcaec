//! Running a scene: what `nlbm run` and `nlbm case` do, as a library.
//!
//! [`run`] takes a read and built scene ([`prepare`], or
//! [`Scene::read`] / [`Scene::parse`] and [`Scene::build`]), solves it on
//! [`RunOptions::threads`] worker threads with the scene's [`Solver`],
//! reports its progress to the caller's [`Progress`] (which can stop it),
//! returns the final state as a [`RunResult`] (arrays, history and summary
//! in memory) and, given an output folder ([`RunOptions::out`]), writes
//! there, each file atomically ([`files::write_atomic`]):
//!
//! - `summary.json`: counts, convergence, wall time, the physics modelled,
//!   the peak reaction of a loaded scene, and the unit of every column;
//! - `particles.csv`: `x,y[,z]` [m], then the fields of `[output] fields`:
//!   `ux,uy[,uz]` [m], `damage` [-], strain `exx,eyy,exy` (3D
//!   `exx,eyy,ezz,eyz,exz,exy`) [-] and stress `sxx,...` [Pa] (Hooke's law
//!   of the least-squares strain);
//! - `history.csv`: per recorded load increment (loaded scenes) or per ADR
//!   step (static scenes);
//! - `crack_paths.csv` of a run with tracked crack paths: the polyline of
//!   every pre-crack and of every path a tip grew [m];
//! - `particles.vtu` (unless `[output] vtk = false`), for ParaView
//!   ([`vtk`]);
//! - `scene.toml`, the scene as read, and `checkpoint.bin` of a loading run
//!   ([`checkpoint`]), to resume from.
//!
//! The scene is read and built before the output folder is created, so
//! bad input leaves nothing behind. The files are described in
//! docs/conventions.md.

pub mod checkpoint;
pub mod files;
pub mod outputs;
pub mod vtk;

use crate::scene::Field;
use crate::scene::{BuiltScene, OutputDef, Scene, SceneError, Specimen};
use crate::solver::{Hooks, Solver};
use checkpoint::CheckpointError;
use files::{write_atomic, WriteError};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::{Checkpoint, IncrementInfo};
use outputs::{field_columns, finish, history_csv, Kept, Ran};
use std::cell::{Cell, RefCell};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Memory limit when `/proc/meminfo` cannot be read [bytes].
pub const FALLBACK_MEMORY_LIMIT: u128 = 4 << 30;

/// How a run ended, for the exit code.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Converged or completed (exit 0).
    Done,
    /// The solver failed; results of the last finite state were written
    /// (exit 1).
    Failed(String),
    /// Stopped by the caller's [`Progress`] (Ctrl-C or SIGTERM for the
    /// command line): results written, summary marked interrupted (exit
    /// 130).
    Interrupted,
}

/// Why a run could not start or could not write.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad scene (exit 2, nothing written).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Resuming a static scene (exit 2, nothing written).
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
    /// A thread count of 0 (exit 2, nothing written).
    #[error("threads = 0: give at least 1 thread")]
    NoThreads,
    /// The thread pool of [`RunOptions::threads`] could not be made (exit
    /// 2, nothing written).
    #[error("cannot start {threads} worker threads: {message}; give fewer threads")]
    ThreadPool {
        /// The threads asked for.
        threads: usize,
        /// What the thread pool said.
        message: String,
    },
    /// Writing failed (exit 1).
    #[error("writing the results failed: {0}")]
    Write(#[from] WriteError),
}

impl RunError {
    /// Whether it is the input's fault (exit 2: nothing was written).
    pub fn is_usage(&self) -> bool {
        !matches!(self, Self::Write(_))
    }
}

/// Options of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Output folder (created): the scene's copy at the start, checkpoints
    /// as the scene asks, the result files at the end. `None`: nothing is
    /// written (the result stays in memory; no checkpoint is taken).
    pub out: Option<PathBuf>,
    /// Worker threads of the run; `None`: rayon's global pool (all cores,
    /// or `RAYON_NUM_THREADS`). The results do not depend on it.
    pub threads: Option<usize>,
    /// Memory limit [bytes]; `None`: the available memory
    /// ([`memory_limit`]).
    pub memory_limit: Option<u128>,
    /// Continue a loading run from this checkpoint file (the
    /// `checkpoint.bin` of an earlier run of the same scene).
    pub resume: Option<PathBuf>,
}

impl RunOptions {
    /// A fresh run into `out` on the global pool, within the available
    /// memory.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: Some(out.into()),
            ..Self::in_memory()
        }
    }

    /// A fresh run that writes nothing, on the global pool, within the
    /// available memory.
    pub fn in_memory() -> Self {
        Self {
            out: None,
            threads: None,
            memory_limit: None,
            resume: None,
        }
    }

    /// The same run continued from `out/checkpoint.bin` (what `nlbm run
    /// --resume DIR` does); unchanged without an output folder.
    pub fn resuming(mut self) -> Self {
        self.resume = self.out.as_ref().map(|o| o.join("checkpoint.bin"));
        self
    }
}

/// A run that ended: how, and its final state.
#[derive(Debug)]
pub struct Finished {
    /// How it ended.
    pub outcome: Outcome,
    /// What it produced.
    pub result: RunResult,
}

/// The final state of a run, its history and its summary, in memory: what
/// the result files hold ([`RunResult::write`] writes them). Arrays are
/// flat and row-major: particle `i`'s row of a field with `c` columns is
/// `[i * c, (i + 1) * c)`.
pub struct RunResult(Held);

enum Held {
    Two(Box<Kept<2>>),
    Three(Box<Kept<3>>),
}

impl From<Kept<2>> for RunResult {
    fn from(k: Kept<2>) -> Self {
        Self(Held::Two(Box::new(k)))
    }
}

impl From<Kept<3>> for RunResult {
    fn from(k: Kept<3>) -> Self {
        Self(Held::Three(Box::new(k)))
    }
}

/// Runs `$e` on the kept run `$k` of either dimension, with `$d` its
/// dimension as a constant.
macro_rules! on_kept {
    ($self:expr, $k:ident, $d:ident => $e:expr) => {
        match &$self.0 {
            Held::Two($k) => {
                const $d: usize = 2;
                $e
            }
            Held::Three($k) => {
                const $d: usize = 3;
                $e
            }
        }
    };
}

impl fmt::Debug for RunResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RunResult")
            .field("dimension", &self.dimension())
            .field("particles", &self.particles())
            .field("status", &self.summary()["status"])
            .finish()
    }
}

impl RunResult {
    /// 2 or 3.
    pub fn dimension(&self) -> usize {
        on_kept!(self, _k, D => D)
    }

    /// Particles [-].
    pub fn particles(&self) -> usize {
        on_kept!(self, k, _D => k.b.model.len())
    }

    /// Positions in the reference configuration, `dimension` per particle
    /// [m] (`x,y[,z]` of `particles.csv`).
    pub fn positions(&self) -> Vec<f64> {
        on_kept!(self, k, _D => k.positions())
    }

    /// Displacements, `dimension` per particle [m]; `None` when the final
    /// state is not finite (then `particles.csv` is not written either and
    /// the summary names the error).
    pub fn displacements(&self) -> Option<Vec<f64>> {
        on_kept!(self, k, _D => k.field(Field::Displacement))
    }

    /// Damage, the broken fraction of each particle's bonds [-]; `None`
    /// when the final state is not finite.
    pub fn damage(&self) -> Option<Vec<f64>> {
        on_kept!(self, k, _D => k.field(Field::Damage))
    }

    /// The least-squares strain [-], [`RunResult::tensor_columns`] per
    /// particle; `None` when the final state is not finite.
    pub fn strain(&self) -> Option<Vec<f64>> {
        on_kept!(self, k, _D => k.field(Field::Strain))
    }

    /// The stress of Hooke's law of the strain [Pa],
    /// [`RunResult::tensor_columns`] per particle; `None` when the final
    /// state is not finite.
    pub fn stress(&self) -> Option<Vec<f64>> {
        on_kept!(self, k, _D => k.field(Field::Stress))
    }

    /// The components of [`RunResult::strain`] in their order, named as in
    /// `particles.csv` without the leading `e`: `xx,yy,xy` in 2D,
    /// `xx,yy,zz,yz,xz,xy` in 3D.
    pub fn tensor_columns(&self) -> Vec<String> {
        on_kept!(self, _k, D => field_columns::<D>(Field::Strain)
            .into_iter()
            .map(|c| c[1..].to_string())
            .collect())
    }

    /// `history.csv`'s text: its header names the columns, whose units the
    /// summary's `units` gives.
    pub fn history_csv(&self) -> &str {
        on_kept!(self, k, _D => &k.ran.history)
    }

    /// `crack_paths.csv`'s text: the tracked crack paths at the end of the
    /// run (`[material] crack_path = "tracked"`), `None` when the paths
    /// were not tracked. Positions in reference coordinates [m].
    pub fn crack_paths_csv(&self) -> Option<String> {
        on_kept!(self, k, _D => k.crack_paths_csv())
    }

    /// `summary.json`'s content.
    pub fn summary(&self) -> &serde_json::Value {
        on_kept!(self, k, _D => &k.summary)
    }

    /// Writes the scene's copy and the result files into `out` (created),
    /// as a run into `out` does at its end; no checkpoint.
    ///
    /// # Errors
    /// [`RunError::Write`] when a file cannot be written.
    pub fn write(&self, out: &Path) -> Result<(), RunError> {
        on_kept!(self, k, _D => {
            write_atomic(&out.join("scene.toml"), k.scene.source.as_bytes())?;
            k.write(out)?;
        });
        Ok(())
    }
}

/// What a run reports as it goes ([`Progress::report`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Report<'a> {
    /// The scene is built and its solve starts (after the checks that
    /// write nothing, and the scene's copy written).
    Start(Start<'a>),
    /// A relaxation round or the static solve starts, in words:
    /// `relaxation 2 (1540 steps so far)`, `static solve`.
    Stage(&'a str),
    /// An increment of a loading run ended (an event, for the event
    /// scheme).
    Increment(Increment),
    /// The solve ended; the result files are written next (the answer to
    /// this report is not read).
    Solved,
}

/// The run about to start ([`Report::Start`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start<'a> {
    /// The scene file, as named in messages.
    pub scene: &'a str,
    /// 2 or 3.
    pub dimension: usize,
    /// Particles [-].
    pub particles: usize,
    /// Bonds [-].
    pub bonds: usize,
    /// Whether bonds can break (a failure criterion).
    pub fracture: bool,
    /// A loading run's increments at most (events, for the event scheme)
    /// [-]; `None` for a static scene.
    pub increments: Option<usize>,
    /// Warnings from building the scene.
    pub warnings: &'a [String],
}

impl fmt::Display for Start<'_> {
    /// `FILE: 2D, 1624 particles, 6254 bonds, fracture`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {}D, {} particles, {} bonds{}",
            self.scene,
            self.dimension,
            self.particles,
            self.bonds,
            if self.fracture { ", fracture" } else { "" }
        )
    }
}

/// The numbers of a finished increment ([`Report::Increment`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increment {
    /// Whether the run is event-driven: `increment` counts events and
    /// `steps` Krylov iterations.
    pub events: bool,
    /// The increment (event) [-].
    pub increment: usize,
    /// ADR steps (Krylov iterations) of the run so far [-].
    pub steps: usize,
    /// The applied displacement, an elastic start included [m].
    pub displacement: f64,
    /// The reaction [N].
    pub reaction: f64,
    /// The relative residual at the end of the increment [-] (NaN after
    /// a direct solve).
    pub residual: f64,
    /// Bonds broken by the run so far [-].
    pub broken_in_run: usize,
}

impl fmt::Display for Increment {
    /// The progress line of `nlbm run`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.events {
            write!(
                f,
                "event {} iterations {} load {:.4e} m reaction {:.4e} N broken {}",
                self.increment, self.steps, self.displacement, self.reaction, self.broken_in_run
            )
        } else {
            write!(
                f,
                "increment {} step {} load {:.4e} m reaction {:.4e} N residual {:.2e} broken {}",
                self.increment,
                self.steps,
                self.displacement,
                self.reaction,
                self.residual,
                self.broken_in_run
            )
        }
    }
}

/// The caller's side of a run: it receives the reports and can stop the
/// run. A stopped run writes its results so far, marked `interrupted`
/// ([`Outcome::Interrupted`]), and a loading run a checkpoint to resume
/// from. A closure `FnMut(&Report) -> bool` is a `Progress`.
pub trait Progress {
    /// Receives a report; `false` stops the run: at once after an
    /// increment, at the next ADR step after a stage.
    fn report(&mut self, report: &Report<'_>) -> bool;

    /// Polled after every ADR step of a relaxation (and of a quasi-static
    /// increment) and every increment: `true` stops the run there (an
    /// interrupt flag set by a signal handler). Never, by default.
    fn stop_requested(&mut self) -> bool {
        false
    }
}

impl<F: FnMut(&Report<'_>) -> bool> Progress for F {
    fn report(&mut self, report: &Report<'_>) -> bool {
        self(report)
    }
}

/// A run that says nothing and is never stopped.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn report(&mut self, _: &Report<'_>) -> bool {
        true
    }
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

/// Runs a built scene on `opts.threads` worker threads, reporting to
/// `progress` (which can stop it: [`Progress`]), and writes its results
/// to `opts.out` if given. Nothing is written when an error other than
/// [`RunError::Write`] is returned.
///
/// # Errors
/// [`RunError::NoThreads`] or [`RunError::ThreadPool`] for a thread count
/// that cannot run; a resume without a readable checkpoint
/// ([`RunError::NothingToResume`], [`RunError::ReadCheckpoint`],
/// [`RunError::Checkpoint`]); [`RunError::SeriesMemory`]; and
/// [`RunError::Write`] when a file cannot be written. A solver failure is
/// not an error: its results are written and it is
/// [`Outcome::Failed`].
pub fn run(
    scene: &Scene,
    built: BuiltScene,
    opts: &RunOptions,
    progress: &mut (dyn Progress + Send),
) -> Result<Finished, RunError> {
    let go = move || match built {
        BuiltScene::Two(b) => run_d(scene, b, opts, progress),
        BuiltScene::Three(b) => run_d(scene, b, opts, progress),
    };
    match opts.threads {
        None => go(),
        Some(0) => Err(RunError::NoThreads),
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| RunError::ThreadPool {
                threads,
                message: e.to_string(),
            })?
            .install(go),
    }
}

fn run_d<const D: usize>(
    scene: &Scene,
    mut b: Specimen<D>,
    opts: &RunOptions,
    progress: &mut dyn Progress,
) -> Result<Finished, RunError>
where
    Dim<D>: Space<D>,
    RunResult: From<Kept<D>>,
{
    let t0 = Instant::now();
    check_series_memory(scene, &b, opts)?;
    let resume = start_or_resume::<D>(scene, &b, opts)?;
    // the answer is read at the first stage or increment: a stop before
    // the solve still writes the built state
    let go = progress.report(&Report::Start(Start {
        scene: &scene.file,
        dimension: D,
        particles: b.model.len(),
        bonds: b.model.lattice.bond_count(),
        fracture: b.failure.is_some(),
        increments: b.loading.as_ref().map(|l| l.increments),
        warnings: &b.warnings,
    }));
    let ran = solve(&mut b, opts, progress, !go, &scene.output, resume);
    progress.report(&Report::Solved);
    let wall = t0.elapsed().as_secs_f64();
    let kept = finish(scene, b, ran, wall);
    if let Some(out) = &opts.out {
        kept.write(out)?;
    }
    let ran = &kept.ran;
    let outcome = if ran.solved.interrupted {
        Outcome::Interrupted
    } else if let Some(e) = &ran.error {
        Outcome::Failed(e.clone())
    } else if !ran.solved.converged && ran.solved.loading.is_none() {
        // a static scene must reach its tolerance; a loading run that ended
        // normally is done (`converged` in the summary says whether its last
        // state is an equilibrium)
        Outcome::Failed(format!(
            "not converged: residual {:e} above the tolerance {:e}",
            ran.solved.residual, ran.tolerance
        ))
    } else {
        Outcome::Done
    };
    Ok(Finished {
        outcome,
        result: kept.into(),
    })
}

/// A run into a folder writes its scene's copy there; a fresh run starts
/// from the built state, a resumed one from its checkpoint (read before
/// anything is written).
fn start_or_resume<const D: usize>(
    scene: &Scene,
    b: &Specimen<D>,
    opts: &RunOptions,
) -> Result<Option<Checkpoint<D>>, RunError>
where
    Dim<D>: Space<D>,
{
    let resume = match &opts.resume {
        None => None,
        Some(_) if b.loading.is_none() => {
            return Err(RunError::NothingToResume {
                scene: scene.file.clone(),
            })
        }
        Some(path) => {
            let file = path.display().to_string();
            let bytes = std::fs::read(path).map_err(|source| RunError::ReadCheckpoint {
                path: file.clone(),
                source,
            })?;
            Some(
                checkpoint::decode::<D>(&bytes)
                    .map_err(|source| RunError::Checkpoint { path: file, source })?,
            )
        }
    };
    if let Some(out) = &opts.out {
        write_atomic(&out.join("scene.toml"), scene.source.as_bytes())?;
    }
    Ok(resume)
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

/// Runs the scene's solver on `b`, reporting to `progress` and stopping
/// where it says so (from the start when `stopped`), with the checkpoints
/// of `output`.
fn solve<const D: usize>(
    b: &mut Specimen<D>,
    opts: &RunOptions,
    progress: &mut dyn Progress,
    stopped: bool,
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
    let progress = RefCell::new(progress);
    // a stage answered `false`: the run stops at its next poll
    let stopped = Cell::new(stopped);
    // no folder, no checkpoint file: the driver still hands its
    // checkpoints over (a stop inside a relaxation is told by one)
    let path = opts.out.as_ref().map(|o| o.join("checkpoint.bin"));
    let save_error = RefCell::new(None);
    // wall-time schedule: measured from the start (or resume) of this
    // process and from every checkpoint written
    let last_save = Cell::new(Instant::now());
    let period = output
        .checkpoint_minutes
        .map(|m| Duration::from_secs_f64(m * 60.0));
    let written = Cell::new((0usize, None, false));
    let events = matches!(&solver, Solver::Loading(p) if p.scheme.kind() == Scheme::Events);
    let mut hooks = Hooks {
        observe: Box::new(|i: &IncrementInfo| {
            let go = progress.borrow_mut().report(&Report::Increment(Increment {
                events,
                increment: i.increment,
                steps: i.steps,
                displacement: start + i.displacement,
                reaction: i.reaction,
                residual: i.residual,
                broken_in_run: i.broken_in_run,
            }));
            go && !stopped.get()
        }),
        stop_now: Box::new(|| stopped.get() || progress.borrow_mut().stop_requested()),
        status: Box::new(|msg| {
            if !progress.borrow_mut().report(&Report::Stage(&msg)) {
                stopped.set(true);
            }
        }),
        checkpoint_every: output.checkpoint_every,
        checkpoint_due: Box::new(|| period.is_some_and(|p| last_save.get().elapsed() >= p)),
        save: Box::new(|c: &Checkpoint<D>| {
            let (mut n, mut last, _) = written.get();
            if let Some(path) = &path {
                match write_atomic(path, &checkpoint::encode(c)) {
                    Ok(()) => {
                        n += 1;
                        last = Some(c.increment);
                    }
                    Err(e) => *save_error.borrow_mut() = Some(e),
                }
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
        tolerance: solver.tolerance(),
        history: history_csv(&solver, &solved, start),
        solved,
        error,
        resumed_from,
        checkpoints,
        last_checkpoint,
        mid_increment,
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
