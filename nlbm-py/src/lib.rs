//! # nlbm-py
//!
//! The extension module `nlbm._nlbm` of the Python package `nlbm`: scenes
//! read from files or text, the built-in cases, runs through
//! [`nlbm_cases::runner`] with the GIL released, results as NumPy arrays,
//! and the verification of `nlbm verify`. The package around it
//! (`python/nlbm`) re-exports it and adds what is easier in Python; the API
//! is documented in docs/python.md and by the type stubs.
//!
//! Every error reaches Python as an exception of the `nlbm.Error` family
//! with the message the command line prints; a panic inside a run is
//! caught at the thread that ran it and raised as `nlbm.Error`.

use nlbm_cases::runner::{self, Finished, Outcome, Progress, Report, RunError, RunOptions};
use nlbm_cases::scene::{builtin, memory_estimate, BuiltScene, Scene as CaseScene};
use nlbm_cases::Fidelity;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

create_exception!(
    nlbm,
    Error,
    PyException,
    "Base class of nlbm's errors: a run that cannot start or cannot write, \
     a verification that cannot run."
);
create_exception!(
    nlbm,
    SceneError,
    Error,
    "A scene that cannot be read or built: the message names the file, the \
     line, the key, the value and the allowed range, as the command line does."
);
create_exception!(
    nlbm,
    SolveError,
    Error,
    "The solver failed. The results of the last finite state are in the \
     exception's `result` attribute (an `nlbm.Result`, status 'failed'), and \
     in the output folder if one was given."
);

/// How often a run polls for Ctrl-C while it solves [s]: short enough to
/// stop at once for a person, long enough to cost nothing.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

fn scene_error(e: impl std::fmt::Display) -> PyErr {
    SceneError::new_err(e.to_string())
}

/// A run error as the exception a user can act on: a scene's fault
/// (including a series too large for memory) is a `SceneError`, the rest
/// (threads, checkpoints, writing) an `Error`.
fn run_error(e: RunError) -> PyErr {
    match e {
        RunError::Scene(_) | RunError::SeriesMemory { .. } => SceneError::new_err(e.to_string()),
        other => Error::new_err(other.to_string()),
    }
}

/// A scene: a lattice, a material, cracks, supports and loads, and how to
/// solve and write them, read and checked. Make one with
/// `Scene.from_file(path)`, `Scene.from_toml(text)` or `nlbm.case(name)`;
/// run it with `run()`.
#[pyclass(frozen, module = "nlbm", name = "Scene")]
struct Scene {
    scene: CaseScene,
}

#[pymethods]
impl Scene {
    /// Reads a scene file (TOML, SI units; every key in docs/scenes.md).
    ///
    /// Raises SceneError naming the file, line, key, value and allowed
    /// range for bad input, or the file that cannot be read.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let scene = CaseScene::read(&path).map_err(scene_error)?;
        Ok(Self { scene })
    }

    /// Reads a scene from TOML text; `name` stands for the file in
    /// messages.
    ///
    /// Raises SceneError as from_file does.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        let scene = CaseScene::parse(name, text).map_err(scene_error)?;
        Ok(Self { scene })
    }

    /// The scene as TOML text: the text read, or for a scene made in code
    /// its written form. `Scene.from_toml(s.to_toml())` is the same scene.
    fn to_toml(&self) -> String {
        if self.scene.source.is_empty() {
            self.scene.to_toml()
        } else {
            self.scene.source.clone()
        }
    }

    /// The file name, as messages give it.
    #[getter]
    fn name(&self) -> &str {
        &self.scene.file
    }

    /// 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        self.scene.lattice.dim
    }

    /// Lattice spacing 2R [m].
    #[getter]
    fn spacing(&self) -> f64 {
        self.scene.lattice.spacing
    }

    /// Cells of the lattice's box [-]: an upper bound of the particles
    /// (removed shapes are not subtracted; `particles()` counts them).
    #[getter]
    fn cells(&self) -> u128 {
        self.scene
            .lattice
            .counts
            .iter()
            .map(|&n| n as u128)
            .product()
    }

    /// Estimated peak memory of a run [bytes], over every cell of the box;
    /// a run refuses a scene whose estimate exceeds the available memory.
    #[getter]
    fn memory_estimate(&self) -> u128 {
        memory_estimate(self.scene.lattice.dim, self.cells())
    }

    /// Whether bonds can break (the material has a fracture energy or a
    /// critical energy).
    #[getter]
    fn fracture(&self) -> bool {
        self.scene.fractures()
    }

    /// The particles of the built lattice [-], removed shapes subtracted.
    /// Builds the lattice (without the solve) to count them.
    ///
    /// Raises SceneError when the scene does not build.
    fn particles(&self, py: Python<'_>) -> PyResult<usize> {
        let scene = &self.scene;
        let built = py
            .detach(|| scene.build_at_rest(runner::memory_limit()))
            .map_err(scene_error)?;
        Ok(match built {
            BuiltScene::Two(b) => b.model.len(),
            BuiltScene::Three(b) => b.model.len(),
        })
    }

    /// Runs the scene and returns its Result.
    ///
    /// threads: worker threads (None: all cores, or RAYON_NUM_THREADS); the
    ///     results do not depend on it.
    /// progress: None, or a callable taking one dict per report: its
    ///     'stage' is 'start' (with 'particles', 'bonds', 'dimension',
    ///     'fracture', 'increments', 'warnings'), 'status' (a 'message' such
    ///     as 'static solve'), 'increment' or 'event' (with 'increment',
    ///     'steps', 'displacement' [m], 'reaction' [N], 'residual' [-] or
    ///     None after a direct solve, 'broken_in_run' bonds broken by the run so
    ///     far) or 'solved'. Returning False stops the run cleanly: the
    ///     Result holds the state so far, status 'interrupted'. An exception
    ///     raised in it stops the run and is raised by run().
    /// checkpoint: None, or the path of a checkpoint.bin written by an
    ///     earlier run of this loading scene, to continue from; the result
    ///     is bit-identical to an uninterrupted run.
    /// out: None (nothing written), or a folder (created) that gets the
    ///     files of `nlbm run --out`: scene.toml, summary.json,
    ///     particles.csv, history.csv, particles.vtu, and the checkpoints
    ///     the scene asks for.
    ///
    /// Ctrl-C stops the run as on the command line (results so far written
    /// to `out` with a checkpoint) and raises KeyboardInterrupt.
    ///
    /// Raises SceneError when the scene does not build, SolveError when the
    /// solver fails (its `result` attribute holds the last finite state),
    /// Error for a thread count of 0, an unreadable checkpoint or a file
    /// that cannot be written.
    #[pyo3(signature = (threads = None, progress = None, checkpoint = None, out = None))]
    fn run(
        &self,
        py: Python<'_>,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
        checkpoint: Option<PathBuf>,
        out: Option<PathBuf>,
    ) -> PyResult<Result> {
        let scene = &self.scene;
        let limit = runner::memory_limit();
        let built = py.detach(|| scene.build(limit)).map_err(scene_error)?;
        let opts = RunOptions {
            out,
            threads,
            memory_limit: Some(limit),
            resume: checkpoint,
        };
        let stop = AtomicBool::new(false);
        let mut bridge = Bridge {
            callback: progress,
            error: None,
            stop: &stop,
        };
        let (done, finished) = mpsc::channel();
        let mut interrupt = None;
        let joined = std::thread::scope(|s| {
            let worker = s.spawn(|| {
                let r = runner::run(scene, built, &opts, &mut bridge);
                // the receiver lives until the join below
                let _ = done.send(());
                r
            });
            // the solve runs on its own thread, the GIL released; this one
            // wakes every SIGNAL_POLL for Python's signal handlers, which
            // run only on the main thread
            let mut finished = finished;
            loop {
                // a receiver is not Sync: it goes into the closure and back
                let (r, back) = py.detach(move || (finished.recv_timeout(SIGNAL_POLL), finished));
                finished = back;
                // done, or the worker dropped its sender while unwinding
                // from a panic (the join below reports it)
                if !matches!(r, Err(mpsc::RecvTimeoutError::Timeout)) {
                    break;
                }
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::Relaxed);
                    interrupt.get_or_insert(e);
                }
            }
            worker.join()
        });
        let ran = joined.map_err(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("a panic");
            Error::new_err(format!(
                "internal error: the run panicked ({what}); please report it with the scene"
            ))
        })?;
        if let Some(e) = interrupt {
            return Err(e);
        }
        if let Some(e) = bridge.error {
            return Err(e);
        }
        let Finished { outcome, result } = ran.map_err(run_error)?;
        let result = Result { result };
        match outcome {
            Outcome::Done | Outcome::Interrupted => Ok(result),
            Outcome::Failed(message) => {
                let e = SolveError::new_err(message);
                e.value(py).setattr("result", Py::new(py, result)?)?;
                Err(e)
            }
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {}D, {} cells)",
            self.scene.file,
            self.scene.lattice.dim,
            self.cells()
        )
    }
}

/// The caller's Python callback as the runner's [`Progress`]: each report
/// a dict, `False` a stop; an exception raised by it is kept and stops the
/// run, as does Ctrl-C (`stop`).
struct Bridge<'a> {
    callback: Option<Py<PyAny>>,
    error: Option<PyErr>,
    stop: &'a AtomicBool,
}

impl Progress for Bridge<'_> {
    fn report(&mut self, report: &Report<'_>) -> bool {
        if self.error.is_some() || self.stop.load(Ordering::Relaxed) {
            return false;
        }
        let Some(callback) = &self.callback else {
            return true;
        };
        let answer = Python::attach(|py| -> PyResult<bool> {
            let d = report_dict(py, report)?;
            let a = callback.call1(py, (d,))?;
            let a = a.bind(py);
            // only False stops: None (no return statement) goes on
            Ok(!a.is_instance_of::<PyBool>() || a.extract::<bool>()?)
        });
        answer.unwrap_or_else(|e| {
            self.error = Some(e);
            false
        })
    }

    fn stop_requested(&mut self) -> bool {
        self.error.is_some() || self.stop.load(Ordering::Relaxed)
    }
}

/// A report as the dict the progress callback receives (no NaN: a residual
/// that does not exist is None).
fn report_dict<'py>(py: Python<'py>, report: &Report<'_>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match report {
        Report::Start(s) => {
            d.set_item("stage", "start")?;
            d.set_item("scene", s.scene)?;
            d.set_item("dimension", s.dimension)?;
            d.set_item("particles", s.particles)?;
            d.set_item("bonds", s.bonds)?;
            d.set_item("fracture", s.fracture)?;
            d.set_item("increments", s.increments)?;
            d.set_item("warnings", PyList::new(py, s.warnings)?)?;
        }
        Report::Stage(message) => {
            d.set_item("stage", "status")?;
            d.set_item("message", *message)?;
        }
        Report::Increment(i) => {
            d.set_item("stage", if i.events { "event" } else { "increment" })?;
            d.set_item("increment", i.increment)?;
            d.set_item("steps", i.steps)?;
            d.set_item("displacement", i.displacement)?;
            d.set_item("reaction", i.reaction)?;
            d.set_item("residual", i.residual.is_finite().then_some(i.residual))?;
            d.set_item("broken_in_run", i.broken_in_run)?;
        }
        Report::Solved => d.set_item("stage", "solved")?,
    }
    Ok(d)
}

/// The result of a run: the final state as NumPy arrays, the history and
/// the summary; `write(dir)` writes the files of `nlbm run`.
#[pyclass(frozen, module = "nlbm", name = "Result")]
struct Result {
    result: runner::RunResult,
}

/// `v` as an array of `cols` columns (one dimension when `cols` is 0).
fn array<'py>(py: Python<'py>, v: Vec<f64>, cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, v);
    if cols == 0 {
        return Ok(a.into_any());
    }
    let rows = a.len()? / cols;
    Ok(a.reshape([rows, cols])?.into_any())
}

/// Cell `c` of a row of `history.csv` (a missing cell is empty).
fn at<'a>(r: &[&'a str], c: usize) -> &'a str {
    r.get(c).copied().unwrap_or("")
}

/// Columns of `history.csv` that count (integers); the rest are floats.
const COUNT_COLUMNS: [&str; 8] = [
    "increment",
    "steps",
    "broken_bonds",
    "broken_now",
    "avalanche",
    "iterations",
    "relaxation",
    "step",
];

#[pymethods]
impl Result {
    /// 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        self.result.dimension()
    }

    /// Particles [-].
    #[getter]
    fn particles(&self) -> usize {
        self.result.particles()
    }

    /// The summary's status: 'converged' or 'not converged' (a static
    /// scene), 'loaded' or 'fractured' (a loading run), 'interrupted',
    /// 'failed'.
    #[getter]
    fn status(&self) -> String {
        self.result.summary()["status"]
            .as_str()
            .unwrap_or("unknown")
            .to_string()
    }

    /// Positions in the reference configuration, shape (N, D) [m].
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.result.positions(), self.result.dimension())
    }

    /// Displacements, shape (N, D) [m]; None when the final state is not
    /// finite (the summary's 'error' says so).
    #[getter]
    fn displacements<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let d = self.result.dimension();
        self.result
            .displacements()
            .map(|v| array(py, v, d))
            .transpose()
    }

    /// Damage, the broken fraction of each particle's bonds, shape (N,)
    /// [-]; None when the final state is not finite.
    #[getter]
    fn damage<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.result.damage().map(|v| array(py, v, 0)).transpose()
    }

    /// The least-squares strain, shape (N, 3) in 2D (xx, yy, xy) or (N, 6)
    /// in 3D (xx, yy, zz, yz, xz, xy) [-], tensor components (not Voigt's
    /// doubled shear); None when the final state is not finite.
    #[getter]
    fn strain<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let c = self.result.tensor_columns().len();
        self.result.strain().map(|v| array(py, v, c)).transpose()
    }

    /// The stress of Hooke's law of the strain, shape (N, 3) or (N, 6) [Pa]
    /// in the order of `tensor_columns`; None when the final state is not
    /// finite.
    #[getter]
    fn stress<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let c = self.result.tensor_columns().len();
        self.result.stress().map(|v| array(py, v, c)).transpose()
    }

    /// The components of `strain` and `stress` in their column order.
    #[getter]
    fn tensor_columns(&self) -> Vec<String> {
        self.result.tensor_columns()
    }

    /// history.csv as a dict of NumPy arrays, one per column, named as its
    /// header: counts as int64, the rest float64, an empty cell (an event
    /// that leaves nothing to break has no next critical point) as NaN.
    /// Units: summary['units']['history.csv:COLUMN'].
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let text = self.result.history_csv();
        let mut lines = text.lines();
        let names: Vec<&str> = lines.next().map_or(Vec::new(), |h| h.split(',').collect());
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        let d = PyDict::new(py);
        for (c, name) in names.iter().enumerate() {
            let bad = |v: &str| {
                Error::new_err(format!(
                    "internal error: history.csv column `{name}` holds `{v}`; please report it"
                ))
            };
            if COUNT_COLUMNS.contains(name) {
                let v = rows
                    .iter()
                    .map(|r| at(r, c).parse::<i64>().map_err(|_| bad(at(r, c))))
                    .collect::<PyResult<Vec<i64>>>()?;
                d.set_item(*name, PyArray1::from_vec(py, v))?;
            } else {
                let v = rows
                    .iter()
                    .map(|r| match at(r, c) {
                        "" => Ok(f64::NAN),
                        s => s.parse::<f64>().map_err(|_| bad(s)),
                    })
                    .collect::<PyResult<Vec<f64>>>()?;
                d.set_item(*name, PyArray1::from_vec(py, v))?;
            }
        }
        Ok(d)
    }

    /// The tracked crack paths at the end of the run (crack_paths.csv of a
    /// scene with `crack_path = "tracked"`), None when the paths were not
    /// tracked: a list of dicts, one per path, with 'kind' ('pre_crack' or
    /// 'tip': the path a tip grew, from where it started), 'active' (a
    /// tip: whether it still grew at the end; None for a pre-crack) and
    /// 'points', shape (k, 2) [m], in reference coordinates.
    #[getter]
    fn crack_paths<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        let Some(text) = self.result.crack_paths_csv() else {
            return Ok(None);
        };
        let bad = |line: &str| {
            Error::new_err(format!(
                "internal error: crack_paths.csv holds the row `{line}`; please report it"
            ))
        };
        // rows: path, kind, active, point, x, y; a path's rows are
        // consecutive, in the order of its points
        let mut paths: Vec<(String, String, String, Vec<f64>)> = Vec::new();
        for line in text.lines().skip(1) {
            let r: Vec<&str> = line.split(',').collect();
            let (x, y) = match (at(&r, 4).parse::<f64>(), at(&r, 5).parse::<f64>()) {
                (Ok(x), Ok(y)) => (x, y),
                _ => return Err(bad(line)),
            };
            match paths.last_mut() {
                Some(p) if p.0 == at(&r, 0) => p.3.extend([x, y]),
                _ => paths.push((
                    at(&r, 0).to_string(),
                    at(&r, 1).to_string(),
                    at(&r, 2).to_string(),
                    vec![x, y],
                )),
            }
        }
        let out = PyList::empty(py);
        for (_, kind, active, xy) in paths {
            let d = PyDict::new(py);
            let active = match active.as_str() {
                "1" => Some(true),
                "0" => Some(false),
                _ => None,
            };
            d.set_item("kind", kind)?;
            d.set_item("active", active)?;
            d.set_item("points", array(py, xy, 2)?)?;
            out.append(d)?;
        }
        Ok(Some(out))
    }

    /// summary.json as a dict: counts, convergence, the physics modelled,
    /// the reactions, the loading run's stop and fragments, and the unit of
    /// every number ('units').
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, self.result.summary())
    }

    /// Writes scene.toml, summary.json, history.csv, particles.csv,
    /// particles.vtu (as the scene's [output] asks) and crack_paths.csv (of
    /// tracked crack paths) into `out` (created),
    /// as `nlbm run --out` does; no checkpoint.
    ///
    /// Raises Error when a file cannot be written.
    fn write(&self, py: Python<'_>, out: PathBuf) -> PyResult<()> {
        let r = &self.result;
        py.detach(|| r.write(&out)).map_err(run_error)
    }

    fn __repr__(&self) -> String {
        format!(
            "Result({}D, {} particles, status {:?})",
            self.result.dimension(),
            self.result.particles(),
            self.status()
        )
    }
}

/// A JSON value as the Python object `json.loads` gives (floats exact:
/// both sides round-trip).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| Error::new_err(format!("internal error: {e}; please report it")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A built-in case as a Scene: 'poisson-block', 'block-hole', 'sen-plate',
/// 'jenq-shah-beam' or 'aa-plate-beta-BETA' (BETA = 0, 15, 30, 45, 62.5
/// deg), at fidelity 'quick', 'standard' or 'paper' (what `nlbm case NAME
/// --fidelity F` runs).
///
/// Raises SceneError for an unknown name or fidelity, listing the valid ones.
#[pyfunction]
#[pyo3(signature = (name, fidelity = "quick"))]
fn case(name: &str, fidelity: &str) -> PyResult<Scene> {
    let f = Fidelity::parse(fidelity).map_err(scene_error)?;
    let text = builtin::scene_text(name, f).map_err(scene_error)?;
    let scene =
        CaseScene::parse(&format!("<case {name} ({})>", f.name()), &text).map_err(scene_error)?;
    Ok(Scene { scene })
}

/// Runs the verification of `nlbm verify` and returns results.json as a
/// dict (the package's `nlbm.verify` flattens its checks). `out`: the
/// report folder (results.json, tables, figures, report.md); None: a
/// temporary folder, removed afterwards.
#[pyfunction]
#[pyo3(signature = (fidelity = "quick", cases = None, out = None))]
fn _verify<'py>(
    py: Python<'py>,
    fidelity: &str,
    cases: Option<Vec<String>>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    use nlbm_verify::run::{verify, Progress as VerifyProgress, VerifyOptions};
    let fidelity = Fidelity::parse(fidelity).map_err(|e| Error::new_err(e.to_string()))?;
    let keep = out.is_some();
    let out = out.unwrap_or_else(|| {
        std::env::temp_dir().join(format!(
            "nlbm-verify-{}-{:x}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ))
    });
    let opts = VerifyOptions {
        fidelity,
        cases: cases.unwrap_or_default(),
        out: out.clone(),
        update: false,
    };
    let ran = py.detach(|| {
        let r = verify(&opts, &VerifyProgress::Quiet);
        let rendered = match (&r, keep) {
            (Ok(_), true) => nlbm_verify::report::render(&out).err(),
            _ => None,
        };
        if !keep {
            let _ = std::fs::remove_dir_all(&out);
        }
        (r, rendered)
    });
    let results = match ran {
        (Err(e), _) => return Err(Error::new_err(e.to_string())),
        (Ok(_), Some(e)) => {
            return Err(Error::new_err(format!("rendering the report failed: {e}")))
        }
        (Ok(r), None) => r,
    };
    let v = serde_json::to_value(&results)
        .map_err(|e| Error::new_err(format!("internal error: {e}; please report it")))?;
    json_to_py(py, &v)
}

/// The extension module.
#[pymodule]
fn _nlbm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("SolveError", py.get_type::<SolveError>())?;
    m.add_class::<Scene>()?;
    m.add_class::<Result>()?;
    m.add_function(wrap_pyfunction!(case, m)?)?;
    m.add_function(wrap_pyfunction!(_verify, m)?)?;
    Ok(())
}
