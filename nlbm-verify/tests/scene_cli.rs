//! End-to-end tests of `nlbm run` and `nlbm case`: exit codes, the files
//! and their headers, a known result, and one test per class of bad input
//! (each message names the file, line and key; exit 2; no output folder).
#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nlbm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_nlbm"))
}

/// A fresh temporary folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nlbm-scene-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(scene: &Path, out: &Path) -> Output {
    nlbm()
        .args(["run", "--quiet", "--out"])
        .arg(out)
        .arg(scene)
        .output()
        .unwrap()
}

/// The 2D plate of the modulus test: 40 x 20 cells of 1 mm, plane stress,
/// a roller on x_min (u_x = 0, one pin u_y = 0), 100 MPa on x_max.
const PLATE: &str = r#"
[lattice]
dim = 2
spacing = 1.0e-3
extent = [0.04, 0.02]
plane = "stress"
thickness = 1.0e-3

[material]
youngs_modulus = 70e9
poisson_ratio = 0.3
density = 2700

[[boundary]]
select = { face = "x_min" }
fix = ["x"]

[[boundary]]
select = { nearest = [0.0, 0.0] }
fix = ["y"]

[[boundary]]
select = { face = "x_max" }
traction = [100e6, 0.0]
"#;

/// Affine least-squares fit `u = c0 + c1 x + c2 y` over the points; returns
/// `(c1, c2)`.
fn gradient(pts: &[(f64, f64, f64)]) -> (f64, f64) {
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    for &(x, y, u) in pts {
        let r = [1.0, x, y];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += r[i] * r[j];
            }
            b[i] += r[i] * u;
        }
    }
    // Cramer's rule on the 3x3 normal equations
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&a);
    let col = |k: usize| {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        det(&m) / d
    };
    (col(1), col(2))
}

/// The central half of the plate [m].
fn central(r: &[f64]) -> bool {
    r[0] > 0.01 && r[0] < 0.03 && r[1] > 0.005 && r[1] < 0.015
}

/// `(E, nu)` of the plate from the fit of `ux`, `uy` over its centre.
fn modulus(rows: &[Vec<f64>]) -> (f64, f64) {
    let inner: Vec<&Vec<f64>> = rows.iter().filter(|r| central(r)).collect();
    let (exx, _) = gradient(&inner.iter().map(|r| (r[0], r[1], r[2])).collect::<Vec<_>>());
    let (_, eyy) = gradient(&inner.iter().map(|r| (r[0], r[1], r[3])).collect::<Vec<_>>());
    (100e6 / exx, -eyy / exx)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_2d_plate_run_writes_every_file_and_gives_the_modulus() {
    let d = tmp("plate");
    let scene = d.join("plate.toml");
    std::fs::write(&scene, PLATE).unwrap();
    let out = d.join("out");
    let o = run(&scene, &out);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in [
        "summary.json",
        "particles.csv",
        "history.csv",
        "particles.vtu",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // no temporary file left behind
    for e in std::fs::read_dir(&out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!n.ends_with(".partial"), "{n}");
    }
    let s = summary(&out);
    assert_eq!(s["particles"], 800);
    // 2D n x m box: (n-1) m + n (m-1) + 2 (n-1)(m-1) bonds
    assert_eq!(s["bonds"], 39 * 20 + 40 * 19 + 2 * 39 * 19);
    assert_eq!(s["broken_bonds"], 0);
    assert_eq!(s["converged"], true);
    assert_eq!(s["physics"]["dimension"], 2);
    assert_eq!(s["physics"]["fracture"], false);
    assert_eq!(s["physics"]["tangential_bonds"], true);
    assert!(s["residual"].as_f64().unwrap() <= 1e-8);
    assert_eq!(s["units"]["particles.csv:sxx"], "Pa");
    // the support carries the applied force: 100 MPa x 20 mm x 1 mm = 2 kN;
    // the residual tolerance 1e-8 bounds the imbalance
    let rx = s["support_reaction"][0].as_f64().unwrap();
    assert!((rx + 2000.0).abs() <= 1e-6 * 2000.0, "reaction {rx}");
    let (header, rows) = read_csv(&out.join("particles.csv"));
    assert_eq!(
        header,
        ["x", "y", "ux", "uy", "damage", "exx", "eyy", "exy", "sxx", "syy", "sxy"]
    );
    assert_eq!(rows.len(), 800);
    let hist = std::fs::read_to_string(out.join("history.csv")).unwrap();
    assert!(hist.starts_with("relaxation,step,residual,broken_bonds\n"));
    // E and nu from an affine fit of u over the central half. A roller
    // support and a uniform traction make the exact field homogeneous; the
    // lattice's free edges bias the interior at first order in the spacing.
    // Measured (this test's fit): E off by -2.94 %, -1.47 %, -0.73 % and nu
    // by -1.6e-3, -8.1e-4, -4.2e-4 at 2, 1, 0.5 mm. Gates: at 1 mm |E err|
    // <= 1.6 % and |nu - 0.3| <= 1e-3, and halving the spacing halves the
    // E error (ratio 2 +- 0.1: first-order convergence to the analytic value).
    let (e1, nu1) = modulus(&rows);
    let coarse = d.join("coarse.toml");
    std::fs::write(
        &coarse,
        PLATE.replace("spacing = 1.0e-3", "spacing = 2.0e-3"),
    )
    .unwrap();
    let o = run(&coarse, &d.join("coarse"));
    assert_eq!(o.status.code(), Some(0));
    let (e2, _) = modulus(&read_csv(&d.join("coarse/particles.csv")).1);
    let (err1, err2) = (e1 / 70e9 - 1.0, e2 / 70e9 - 1.0);
    eprintln!("plate: E error {err2:e} at 2 mm, {err1:e} at 1 mm; nu = {nu1} at 1 mm");
    assert!(err1.abs() <= 0.016, "E = {e1:e} Pa at 1 mm");
    assert!((nu1 - 0.3).abs() <= 1e-3, "nu = {nu1} at 1 mm");
    assert!(
        (err2 / err1 - 2.0).abs() <= 0.1,
        "order: {err2:e} / {err1:e}"
    );
    let inner: Vec<&Vec<f64>> = rows.iter().filter(|r| central(r)).collect();
    // the stress column carries the applied stress in the interior
    let sxx: f64 = inner.iter().map(|r| r[8]).sum::<f64>() / inner.len() as f64;
    // (Hooke's law of the measured strain: off by the same first-order bias)
    assert!((sxx / 100e6 - 1.0).abs() <= 0.016, "sxx = {sxx:e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_3d_run_writes_3d_headers_and_only_the_fields_asked_for() {
    let d = tmp("block3d");
    let scene = d.join("block.toml");
    std::fs::write(
        &scene,
        r#"
[lattice]
dim = 3
spacing = 0.25
extent = [2.0, 1.0, 1.0]

[material]
youngs_modulus = 200e9
poisson_ratio = 0.2
density = 7850

[[remove]]
shape = "cylinder"
axis = "z"
center = [1.0, 0.5, 0.5]
radius = 0.2

[[boundary]]
select = { face = "x_min" }
fix = ["x", "y", "z"]

[[boundary]]
select = { face = "x_max" }
traction = [200e6, 0.0, 0.0]

[output]
fields = ["displacement", "stress"]
vtk = false
"#,
    )
    .unwrap();
    let out = d.join("out");
    let o = run(&scene, &out);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (header, rows) = read_csv(&out.join("particles.csv"));
    assert_eq!(
        header,
        ["x", "y", "z", "ux", "uy", "uz", "sxx", "syy", "szz", "syz", "sxz", "sxy"]
    );
    // 8 x 4 x 4 cells; the cylinder r = 0.2 m takes the 2 x 2 columns of
    // centres at distance 0.177 m from its axis: 4 columns x 4 layers
    assert_eq!(rows.len(), 8 * 4 * 4 - 16);
    assert!(!out.join("particles.vtu").exists());
    let s = summary(&out);
    assert_eq!(s["physics"]["dimension"], 3);
    assert_eq!(s["physics"]["section"], "solid");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_loaded_fracturing_case_reports_its_peak_and_history() {
    // `nlbm case sen-plate`: the rate-free run the harness gates; then the
    // paper's scheme (the builder's scene) as a file
    let d = tmp("sen");
    let out = d.join("out");
    let o = nlbm()
        .args([
            "case",
            "sen-plate",
            "--fidelity",
            "quick",
            "--quiet",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let paper = d.join("paper.toml");
    std::fs::write(&paper, sen_paper()).unwrap();
    let out_paper = d.join("paper");
    let o = nlbm()
        .args(["run", "--quiet", "--threads", "1", "--out"])
        .arg(&out_paper)
        .arg(&paper)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (dir, scheme) in [(&out, "event_driven"), (&out_paper, "step_per_increment")] {
        let s = summary(dir);
        assert_eq!(s["physics"]["fracture"], true);
        assert_eq!(s["loading"]["scheme"], scheme);
        // the notch of a/W = 1/2 on a 24-cell plate spans 12 columns: 12
        // vertical bonds and 2 x 12 diagonals (the two diagonals between
        // columns 11 and 12 cross the line at the tip itself, which counts)
        assert_eq!(s["pre_crack_bonds"], 12 + 2 * 12);
        assert!(s["broken_in_run"].as_u64().unwrap() > 0);
        // the run may end Failed (reaction below the stop fraction) as
        // well as Separated, as scene_builtin accepts; both are the
        // specimen breaking as intended: its word, not the run's "failed"
        let stop = s["loading"]["stop"].as_str().unwrap();
        assert!(
            stop == "separated" || stop.starts_with("fractured: the reaction fell to "),
            "{scheme}: {stop}"
        );
        assert_eq!(s["status"], "fractured");
        assert_eq!(s["threads"], 1);
        let residual = s["residual"].as_f64().unwrap();
        let tolerance = s["tolerance"].as_f64().unwrap();
        let events = scheme == "event_driven";
        if events {
            // every event ends in a Krylov solve to its tolerance: the
            // last state is an equilibrium
            assert_eq!(s["converged"], true);
            assert!(residual <= tolerance, "{residual:e}");
        } else {
            // one ADR step per increment: the separated plate is not an
            // equilibrium (residual of order 1e-1), and the summary must
            // not claim it is
            assert_eq!(s["converged"], false);
            assert!(residual > tolerance, "{residual:e}");
        }
        let peak = s["peak_reaction"].as_f64().unwrap();
        let (header, rows) = read_csv(&dir.join("history.csv"));
        assert_eq!(
            header[..8],
            [
                "increment",
                "steps",
                "displacement",
                "reaction",
                "broken_bonds",
                "stored_energy",
                "dissipated_energy",
                "residual"
            ]
        );
        assert_eq!(header.len(), if events { 14 } else { 8 });
        // the event scheme's peak can be the reaction just before an
        // event's breaks (column 8)
        let max = rows
            .iter()
            .map(|r| if events { r[3].max(r[8]) } else { r[3] })
            .fold(f64::MIN, f64::max);
        assert_eq!(max, peak, "the summary's peak is the history's maximum");
        let (_, p) = read_csv(&dir.join("particles.csv"));
        assert!(p.iter().any(|r| r[4] > 0.3), "a cracked particle");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let d = tmp("threads");
    let scene = d.join("plate.toml");
    std::fs::write(&scene, PLATE).unwrap();
    let mut csv = Vec::new();
    for t in ["1", "2"] {
        let out = d.join(format!("out{t}"));
        let o = nlbm()
            .args(["run", "--quiet", "--threads", t, "--out"])
            .arg(&out)
            .arg(&scene)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0));
        csv.push(std::fs::read(out.join("particles.csv")).unwrap());
    }
    assert!(
        csv[0] == csv[1],
        "particles.csv differs between 1 and 2 threads"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sigint_writes_an_interrupted_summary_and_exits_130() {
    let d = tmp("sigint");
    let scene = d.join("slow.toml");
    // the SEN plate loaded quasi-statically with a tight tolerance and a
    // small rate: thousands of increments, many seconds
    let text = sen_paper()
        .replace(
            "scheme = \"step_per_increment\"",
            "scheme = \"quasi_static\"",
        )
        .replace("tolerance = 1e-5", "tolerance = 1e-9")
        .replace("y = -2e-6", "y = -1e-8")
        .replace("y = 2e-6", "y = 1e-8");
    std::fs::write(&scene, text).unwrap();
    let out = d.join("out");
    let child = nlbm()
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .arg(&scene)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    assert_eq!(s["interrupted"], true);
    assert_eq!(s["loading"]["stop"], "interrupted");
    assert!(out.join("particles.csv").is_file());
    assert!(
        out.join("checkpoint.bin").is_file(),
        "no checkpoint on SIGINT"
    );
    assert!(out.join("scene.toml").is_file());
    for e in std::fs::read_dir(&out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!n.ends_with(".partial"), "{n}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Copies what a stopped run leaves for resuming (`scene.toml`,
/// `checkpoint.bin`) from `from` into a fresh folder `to` and runs
/// `nlbm run --resume to`.
fn resume_copy(from: &Path, to: &Path) -> Output {
    std::fs::create_dir_all(to).unwrap();
    for f in ["scene.toml", "checkpoint.bin"] {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
    resume(to)
}

/// `nlbm run --quiet --resume dir`.
fn resume(dir: &Path) -> Output {
    nlbm()
        .args(["run", "--quiet", "--resume"])
        .arg(dir)
        .output()
        .unwrap()
}

/// Runs `text` as `bad.toml`, expects exit 2, no output folder, and a
/// message starting `bad.toml:LINE: key `KEY`:` that contains `needle`.
fn rejects(name: &str, text: &str, line: usize, key: &str, needle: &str) -> String {
    rejects_with(name, text, line, key, needle, &[])
}

fn rejects_with(
    name: &str,
    text: &str,
    line: usize,
    key: &str,
    needle: &str,
    env: &[(&str, &str)],
) -> String {
    let d = tmp(name);
    let scene = d.join("bad.toml");
    std::fs::write(&scene, text).unwrap();
    let out = d.join("out");
    let mut cmd = nlbm();
    cmd.current_dir(&d)
        .args(["run", "--quiet", "--out", "out", "bad.toml"]);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!out.exists(), "an output folder was left behind: {err}");
    let head = if key.is_empty() {
        format!("nlbm run: bad.toml:{line}: ")
    } else {
        format!("nlbm run: bad.toml:{line}: key `{key}`: ")
    };
    assert!(err.starts_with(&head), "expected `{head}...`, got: {err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
    eprintln!("{err}");
    std::fs::remove_dir_all(&d).unwrap();
    err
}

/// `PLATE` with one line replaced.
fn plate_with(from: &str, to: &str) -> String {
    assert!(PLATE.contains(from), "{from}");
    PLATE.replacen(from, to, 1)
}

#[test]
fn error_unknown_key_suggests_the_nearest() {
    rejects(
        "unknown",
        &plate_with("poisson_ratio = 0.3", "poison_ratio = 0.3"),
        11,
        "material.poison_ratio",
        "unknown key (did you mean `poisson_ratio`?), allowed: youngs_modulus, poisson_ratio",
    );
}

#[test]
fn error_wrong_type() {
    rejects(
        "type",
        &plate_with("spacing = 1.0e-3", "spacing = \"1 mm\""),
        4,
        "lattice.spacing",
        "value is a string, allowed: a number [m]",
    );
}

#[test]
fn error_missing_value() {
    rejects(
        "missing",
        &plate_with("density = 2700\n", ""),
        9,
        "material.density",
        "missing value, required: the mass density [kg/m^3]",
    );
}

#[test]
fn error_poisson_ratio_out_of_the_lattice_range_with_the_reason() {
    rejects(
        "nu",
        &plate_with("poisson_ratio = 0.3", "poisson_ratio = 0.5"),
        11,
        "material.poisson_ratio",
        "every stiffness diverges as 1/(1 - 2 nu)",
    );
    // inside the calibration but outside the stable region: the stability
    // analysis names the instability
    rejects(
        "nu-unstable",
        &plate_with("poisson_ratio = 0.3", "poisson_ratio = -0.9"),
        11,
        "material.poisson_ratio",
        "unstable below nu = -0.8777",
    );
}

#[test]
fn error_non_positive_spacing_and_modulus() {
    rejects(
        "spacing",
        &plate_with("spacing = 1.0e-3", "spacing = -1.0e-3"),
        4,
        "lattice.spacing",
        "value -1e-3, allowed: must be a finite number > 0 [m]",
    );
    rejects(
        "modulus",
        &plate_with("youngs_modulus = 70e9", "youngs_modulus = 0"),
        10,
        "material.youngs_modulus",
        "allowed: must be a finite number > 0 [Pa]",
    );
}

#[test]
fn error_extent_under_two_spacings() {
    rejects(
        "extent",
        &plate_with("extent = [0.04, 0.02]", "extent = [0.04, 0.001]"),
        5,
        "lattice.extent[1]",
        "value 1e-3 m, allowed: at least two spacings, >= 2e-3 m",
    );
}

#[test]
fn error_shape_outside_the_body() {
    rejects(
        "shape",
        &format!("{PLATE}\n[[remove]]\nshape = \"circle\"\ncenter = [0.5, 0.5]\nradius = 0.01\n"),
        26,
        "remove[0]",
        "the removed circle holds no particle centre",
    );
}

#[test]
fn error_half_space() {
    // a normal of length 0, on its own line
    let table = "\n[[remove]]\nshape = \"half_space\"\npoint = [0.02, 0.01]\n";
    rejects(
        "half-space-normal",
        &format!("{PLATE}{table}normal = [0.0, 0.0]\n"),
        29,
        "remove[0].normal",
        "value [0.0, 0.0] (length 0), allowed: 2 finite numbers, not all 0",
    );
    // of the wrong dimension
    rejects(
        "half-space-dim",
        &format!("{PLATE}{table}normal = [1.0, 0.0, 0.0]\n"),
        29,
        "remove[0].normal",
        "value of 3 entries, allowed: an array of 2 numbers [-]",
    );
    // beyond the body: it removes no particle
    rejects(
        "half-space-outside",
        &format!(
            "{PLATE}{}normal = [-1.0, 0.0]\n",
            table.replace("0.02, 0.01", "-0.5, 0.0")
        ),
        26,
        "remove[0]",
        "the removed half-plane holds no particle centre",
    );
}

#[test]
fn error_crack_outside_the_body() {
    rejects(
        "crack",
        &format!("{PLATE}\n[[crack]]\nshape = \"segment\"\nstart = [1.0, 1.0]\nend = [1.1, 1.0]\n"),
        26,
        "crack[0]",
        "the crack cuts no intact bond",
    );
}

#[test]
fn error_selection_matching_no_particle() {
    rejects(
        "select",
        &format!(
            "{PLATE}\n[[boundary]]\nselect = {{ min = [0.1, 0.1], max = [0.2, 0.2] }}\nfix = [\"y\"]\n"
        ),
        27,
        "boundary[3].select",
        "matches no particle",
    );
}

#[test]
fn error_two_conditions_on_one_component() {
    // within one entry
    rejects(
        "conflict-entry",
        &plate_with(
            "fix = [\"x\"]",
            "fix = [\"x\"]\ndisplacement = { x = 1e-6 }",
        ),
        17,
        "boundary[0].displacement.x",
        "component `x` is both in `fix` and in `displacement`",
    );
    // across entries: the corner pin and a fixed x_min in y
    rejects(
        "conflict-across",
        &plate_with("fix = [\"x\"]", "fix = [\"x\", \"y\"]"),
        20,
        "boundary[1].fix",
        "already has a condition from an earlier [[boundary]]",
    );
}

#[test]
fn error_nan_and_infinity() {
    rejects(
        "nan",
        &plate_with("traction = [100e6, 0.0]", "traction = [nan, 0.0]"),
        24,
        "boundary[2].traction[0]",
        "value nan is not a finite number",
    );
    rejects(
        "inf",
        &plate_with("thickness = 1.0e-3", "thickness = inf"),
        7,
        "lattice.thickness",
        "value inf is not a finite number",
    );
}

#[test]
fn error_a_lattice_too_large_for_memory_is_refused_before_allocation() {
    // 10^12 cells: the estimate is refused against any real limit; the
    // limit is set so that the message is reproducible
    let err = rejects_with(
        "memory",
        &plate_with("spacing = 1.0e-3", "spacing = 4.0e-8")
            .replace("extent = [0.04, 0.02]", "extent = [0.04, 0.04]"),
        4,
        "lattice.spacing",
        "value asks for 1000000000000 particles, about 558793.54 GiB of memory; the limit is 8.00 GiB",
        &[("NLBM_MEMORY_LIMIT", "8589934592")],
    );
    assert!(err.contains("use a coarser spacing"), "{err}");
}

#[test]
fn error_checkpoint_minutes_not_positive() {
    rejects(
        "ckmin",
        &format!("{PLATE}\n[output]\ncheckpoint_minutes = 0\n"),
        27,
        "output.checkpoint_minutes",
        "value 0e0, allowed: must be a finite number > 0 [min]",
    );
}

#[test]
fn error_series_without_loading_or_beyond_memory() {
    rejects(
        "series-static",
        &format!("{PLATE}\n[output]\nseries_every = 10\n"),
        27,
        "output.series_every",
        "value 10, allowed: 0: a series needs a loading run",
    );
    // 3001 frames of 128 particles x 4 numbers x 8 bytes, twice: 24.6 MB
    let loaded = UNSTABLE_BAR
        .replace("NU", "0.3")
        .replace("LOAD", "rate = { x = 1e-9 }")
        + "\n[loading]\nscheme = \"step_per_increment\"\nincrements = 3000\n\
           \n[output]\nseries_every = 1\n";
    rejects_with(
        "series-memory",
        &loaded,
        25,
        "output.series_every",
        "value 1 keeps up to 3001 frames of 128 particles, about 0.02 GiB of memory \
         (with the checkpoint copy); the limit is 0.01 GiB",
        &[("NLBM_MEMORY_LIMIT", "10000000")],
    );
}

#[test]
fn error_not_toml_and_unknown_case() {
    rejects("syntax", "[lattice\ndim = 2\n", 1, "", "not valid TOML");
    let o = nlbm()
        .args(["case", "jenq", "--out", "/nonexistent/x"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("unknown case `jenq`: expected one of poisson-block"),
        "{err}"
    );
}

#[test]
fn a_run_resumed_from_its_checkpoint_is_bit_identical_to_an_uninterrupted_one() {
    let d = tmp("resume");
    let text = sen_paper();
    let plain = d.join("plain.toml");
    std::fs::write(&plain, &text).unwrap();
    let ck = d.join("ck.toml");
    // the run separates after a few hundred increments: a checkpoint every 50
    // (and a .vtu series, a frame every 50 increments, which a resumed run
    // must complete from the frames its checkpoint kept)
    std::fs::write(
        &ck,
        format!("{text}\n[output]\ncheckpoint_every = 50\nseries_every = 50\n"),
    )
    .unwrap();
    assert_eq!(run(&plain, &d.join("a")).status.code(), Some(0));
    assert_eq!(run(&ck, &d.join("b")).status.code(), Some(0));
    // a fresh folder holding only what a stopped run leaves: the scene copy
    // and the last checkpoint
    let c = d.join("c");
    let o = resume_copy(&d.join("b"), &c);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in ["particles.csv", "history.csv"] {
        let a = std::fs::read(d.join("a").join(f)).unwrap();
        assert!(
            a == std::fs::read(d.join("b").join(f)).unwrap(),
            "{f}: checkpointing changed the run"
        );
        assert!(
            a == std::fs::read(c.join(f)).unwrap(),
            "{f}: the resumed run differs"
        );
    }
    // checkpoints by wall time: every 1e-4 min = 6 ms of a run of a few
    // hundred increments (0.2-1 s): the schedule fires, neither more often
    // than its period allows nor at every increment, leaves the results
    // unchanged, and its last checkpoint resumes bit-identically
    let timed = d.join("timed.toml");
    std::fs::write(
        &timed,
        format!("{text}\n[output]\ncheckpoint_minutes = 1e-4\n"),
    )
    .unwrap();
    assert_eq!(run(&timed, &d.join("t")).status.code(), Some(0));
    let st = summary(&d.join("t"));
    let written = st["checkpoints"]["written"].as_u64().unwrap();
    let increments = st["loading"]["increments"].as_u64().unwrap();
    let wall = st["wall_seconds"].as_f64().unwrap();
    eprintln!("timed checkpoints: {written} in {wall} s, {increments} increments");
    assert!(written >= 1, "no checkpoint by wall time in {wall} s");
    assert!(
        written as f64 <= wall / 6e-3,
        "{written} checkpoints in {wall} s: more than one per 6 ms"
    );
    assert!(written < increments, "a checkpoint at every increment");
    let tc = d.join("tc");
    let o = resume_copy(&d.join("t"), &tc);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(
        summary(&tc)["resumed_from_increment"],
        st["checkpoints"]["last_increment"]
    );
    for f in ["particles.csv", "history.csv"] {
        let a = std::fs::read(d.join("a").join(f)).unwrap();
        assert!(
            a == std::fs::read(d.join("t").join(f)).unwrap(),
            "{f}: timed checkpoints changed the run"
        );
        assert!(
            a == std::fs::read(tc.join(f)).unwrap(),
            "{f}: the run resumed from a timed checkpoint differs"
        );
    }
    let s = summary(&c);
    let total = summary(&d.join("a"))["loading"]["increments"]
        .as_u64()
        .unwrap();
    check_series(&d.join("b"), total as usize, 50, 2e-6, 24 * 72);
    let pvd = std::fs::read(d.join("b/series.pvd")).unwrap();
    assert!(
        pvd == std::fs::read(c.join("series.pvd")).unwrap(),
        "the resumed run's series.pvd differs"
    );
    for e in std::fs::read_dir(d.join("b/series")).unwrap() {
        let n = e.unwrap().file_name();
        assert!(
            std::fs::read(d.join("b/series").join(&n)).unwrap()
                == std::fs::read(c.join("series").join(&n)).unwrap(),
            "{n:?}: the resumed run's frame differs"
        );
    }
    let from = s["resumed_from_increment"].as_u64().unwrap_or(0);
    assert!(
        from > 0 && from % 50 == 0 && from < total,
        "the run did not start from its last checkpoint: resumed from {from} of {total} increments"
    );
    assert_eq!(s["loading"]["increments"], total);
    assert_eq!(
        summary(&d.join("a"))["resumed_from_increment"],
        serde_json::Value::Null
    );
    // resuming a static scene is refused as bad input
    let o = run(&d.join("plain.toml"), &d.join("a2"));
    assert_eq!(o.status.code(), Some(0));
    let st = d.join("static");
    std::fs::create_dir_all(&st).unwrap();
    std::fs::write(st.join("scene.toml"), PLATE).unwrap();
    let o = resume(&st);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a static scene has no checkpoint"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A 3D bar (8 x 4 x 4 cells of 1 mm) at nu = 0.49, clamped on `x_min` and
/// pulled on `x_max`: inside the calibration and stable as an infinite
/// lattice, but in the band where free surfaces destabilise finite 3D
/// lattices of the paper's tangential form (docs/valid-ranges.md), so
/// ADR diverges. `NU` is replaced for the stable control.
const UNSTABLE_BAR: &str = r#"
[lattice]
dim = 3
spacing = 1.0e-3
extent = [0.008, 0.004, 0.004]

[material]
youngs_modulus = 70e9
poisson_ratio = NU
density = 2700

[[boundary]]
select = { face = "x_min" }
fix = ["x", "y", "z"]

[[boundary]]
select = { face = "x_max" }
LOAD
"#;

/// Every cell of a CSV file (after the header) parsed as a finite number.
fn all_finite_csv(path: &Path) -> usize {
    let (_, rows) = read_csv(path);
    for (k, r) in rows.iter().enumerate() {
        assert!(
            r.iter().all(|x| x.is_finite()),
            "{}: row {} holds a non-finite number: {r:?}",
            path.display(),
            k + 1
        );
    }
    rows.len()
}

/// A `.vtu` read back by vtkio: the point count and every point-data array
/// as `(name, values)`.
fn vtu_point_data(path: &Path) -> (usize, Vec<(String, Vec<f64>)>) {
    use vtkio::model::{Attribute, DataSet};
    let vtk = vtkio::Vtk::import(path).unwrap();
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{}: not an unstructured grid", path.display())
    };
    let piece = pieces
        .into_iter()
        .next()
        .unwrap()
        .into_loaded_piece_data(None)
        .unwrap();
    let points = piece.points.cast_into::<f64>().unwrap().len() / 3;
    let data = piece
        .data
        .point
        .into_iter()
        .map(|a| match a {
            Attribute::DataArray(d) => (d.name, d.data.cast_into::<f64>().unwrap()),
            Attribute::Field { name, .. } => (name, Vec::new()),
        })
        .collect();
    (points, data)
}

/// Checks `out/series.pvd` of a loading run of `total` increments with a
/// frame every `every` and a load rate `rate` [m/increment] on `particles`
/// particles: one frame per `every` increments and the last, each at time
/// increment x rate [m]; every frame reads back (vtkio) with the particle
/// count, a 3-component `displacement` and `damage`; the last frame holds
/// the displacement and damage of `particles.csv`.
fn check_series(out: &Path, total: usize, every: usize, rate: f64, particles: usize) {
    let pvd = std::fs::read_to_string(out.join("series.pvd")).unwrap();
    let mut want: Vec<usize> = (1..=total / every).map(|k| k * every).collect();
    if total % every != 0 {
        want.push(total);
    }
    let sets: Vec<(f64, String)> = pvd
        .lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .map(|l| {
            let attr = |a: &str| {
                let i = l.find(&format!("{a}=\"")).unwrap() + a.len() + 2;
                l[i..i + l[i..].find('"').unwrap()].to_string()
            };
            (attr("timestep").parse().unwrap(), attr("file"))
        })
        .collect();
    assert_eq!(sets.len(), want.len(), "{pvd}");
    for ((t, f), inc) in sets.iter().zip(&want) {
        // the applied displacement to round-off of increment x rate
        assert!(
            (t - *inc as f64 * rate).abs() <= 1e-12 * t.abs(),
            "{f}: time {t} at increment {inc}"
        );
        assert_eq!(f, &format!("series/series_{inc:07}.vtu"));
    }
    let (_, rows) = read_csv(&out.join("particles.csv"));
    for (k, (_, f)) in sets.iter().enumerate() {
        let (n, data) = vtu_point_data(&out.join(f));
        assert_eq!(n, particles, "{f}");
        let names: Vec<&str> = data.iter().map(|d| d.0.as_str()).collect();
        assert_eq!(names, ["displacement", "damage"], "{f}");
        assert_eq!(data[0].1.len(), 3 * particles, "{f}");
        if k + 1 == sets.len() {
            // particles.csv (2D): x, y, ux, uy, damage; both written from
            // the same f64 values, exactly
            for (i, r) in rows.iter().enumerate() {
                assert_eq!(data[0].1[3 * i], r[2], "{f}: ux of particle {i}");
                assert_eq!(data[0].1[3 * i + 1], r[3], "{f}: uy of particle {i}");
                assert_eq!(data[1].1[i], r[4], "{f}: damage of particle {i}");
            }
        }
    }
}

/// `(increment, step, particle)` from `nlbm run: increment N: diverged at
/// step S: ... at particle P (reference position [..] m); ...`.
fn divergence_site(err: &str) -> (usize, usize, usize) {
    let num = |after: &str| -> usize {
        let i = err
            .find(after)
            .unwrap_or_else(|| panic!("`{after}` in {err}"))
            + after.len();
        err[i..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect::<String>()
            .parse()
            .unwrap()
    };
    (
        num("increment "),
        num("diverged at step "),
        num("at particle "),
    )
}

#[test]
fn a_diverging_run_names_step_and_particle_keeps_its_checkpoint_and_writes_no_nan() {
    let d = tmp("diverge");
    let loaded = |nu: &str| {
        UNSTABLE_BAR
            .replace("NU", nu)
            .replace("LOAD", "rate = { x = 1e-9 }")
            + "\n[loading]\nscheme = \"step_per_increment\"\nincrements = 3000\n\
               \n[output]\ncheckpoint_every = 20\n"
    };
    // control: the same bar at nu = 0.3 takes all 3000 increments, so the
    // divergence below is the lattice's instability at nu = 0.49, not the
    // loading or the solver settings
    let control = d.join("control.toml");
    std::fs::write(&control, loaded("0.3")).unwrap();
    let o = run(&control, &d.join("control"));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(summary(&d.join("control"))["loading"]["stop"], "completed");

    let scene = d.join("bar.toml");
    std::fs::write(&scene, loaded("0.49")).unwrap();
    let out = d.join("out");
    let o = run(&scene, &out);
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    eprintln!("{err}");
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.starts_with("nlbm run: increment "), "{err}");
    assert!(err.contains("(reference position ["), "{err}");
    assert!(err.contains("the lattice may be unstable"), "{err}");
    let (inc, step, particle) = divergence_site(&err);
    // one ADR step per increment, counted from 0
    assert_eq!(step + 1, inc, "{err}");
    assert!(particle < 8 * 4 * 4, "{err}");
    // it diverges after some checkpoints and before the control's end
    assert!(inc > 20 && inc < 3000, "{err}");

    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["status"], "failed");
    assert_eq!(s["converged"], false);
    let e = s["error"].as_str().unwrap();
    assert!(err.contains(e), "summary error `{e}` not in the message");
    assert_eq!(s["loading"]["increments"], inc - 1);
    assert!(
        s["warnings"][0]
            .as_str()
            .unwrap()
            .contains("free surfaces destabilise"),
        "the scene was warned about: {}",
        s["warnings"]
    );
    // every number written is finite: history rows up to the last good
    // increment, the particles of the last finite state
    assert_eq!(all_finite_csv(&out.join("history.csv")), inc - 1);
    assert_eq!(all_finite_csv(&out.join("particles.csv")), 8 * 4 * 4);
    // (summary.json parsed above: JSON has no NaN; the writer maps a
    // non-finite number to null)
    let (points, data) = vtu_point_data(&out.join("particles.vtu"));
    assert_eq!(points, 8 * 4 * 4);
    assert_eq!(data.len(), 4, "displacement, strain, stress, damage");
    for (name, v) in &data {
        assert!(v.iter().all(|x| x.is_finite()), "particles.vtu: {name}");
    }
    // the last good checkpoint is kept and resumes: from it the run
    // diverges again at the same increment, step and particle, with the
    // same history (bit-identical continuation)
    let c = d.join("resume");
    let o = resume_copy(&out, &c);
    let err2 = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(o.status.code(), Some(1), "{err2}");
    assert_eq!(
        err2.replace(&c.display().to_string(), "DIR"),
        err.replace(&out.display().to_string(), "DIR")
    );
    let r = summary(&c);
    assert_eq!(r["resumed_from_increment"], (inc - 1) / 20 * 20);
    for f in ["history.csv", "particles.csv"] {
        assert!(
            std::fs::read(out.join(f)).unwrap() == std::fs::read(c.join(f)).unwrap(),
            "{f}: the resumed divergence differs"
        );
    }

    // a static scene: the relaxation's growth test stops it early
    let st = d.join("static.toml");
    std::fs::write(
        &st,
        UNSTABLE_BAR
            .replace("NU", "0.49")
            .replace("LOAD", "traction = [1e6, 0.0, 0.0]"),
    )
    .unwrap();
    let so = d.join("static");
    let o = run(&st, &so);
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    eprintln!("{err}");
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("nlbm run: diverged at step ")
            && err.contains("the free residual grew")
            && err.contains("at particle "),
        "{err}"
    );
    assert_eq!(summary(&so)["status"], "failed");
    assert_eq!(all_finite_csv(&so.join("particles.csv")), 8 * 4 * 4);
    assert!(!so.join("checkpoint.bin").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

/// `PLATE` made 60 x 30 mm (1,800 particles of 1 mm), its traction
/// replaced by `load`, relaxed to a residual of 1e-10: pulled
/// quasi-statically, each relaxation takes ~4,100 ADR steps (0.5-1.3 s),
/// long enough to be interrupted in the middle.
fn slow_relaxation(load: &str) -> String {
    plate_with("extent = [0.04, 0.02]", "extent = [0.06, 0.03]")
        .replace("traction = [100e6, 0.0]", load)
        + "\n[solver]\ntolerance = 1e-10\nmax_steps = 1000000\n"
}

/// Starts `nlbm run` on `scene`, sends SIGINT `after` the run has started
/// (its `scene.toml` copy is written once the signal handlers are in
/// place), and returns its output and the seconds from the signal to its
/// exit.
fn interrupt_after(scene: &Path, out: &Path, after: std::time::Duration) -> (Output, f64) {
    let child = nlbm()
        .args(["run", "--quiet", "--out"])
        .arg(out)
        .arg(scene)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !out.join("scene.toml").exists() {
        assert!(t0.elapsed().as_secs() < 30, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(after);
    let t = std::time::Instant::now();
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    (o, t.elapsed().as_secs_f64())
}

#[test]
fn sigint_during_a_long_relaxation_stops_it_at_once_and_resumes_bit_identically() {
    let d = tmp("sigint-relax");
    let scene = d.join("slow.toml");
    std::fs::write(
        &scene,
        slow_relaxation("rate = { x = 1e-6 }")
            + "\n[loading]\nscheme = \"quasi_static\"\nincrements = 2\n\
               \n[output]\nseries_every = 1\n",
    )
    .unwrap();
    // the uninterrupted run: the step counts at the ends of its increments
    let a = d.join("a");
    assert_eq!(run(&scene, &a).status.code(), Some(0));
    let (_, hist) = read_csv(&a.join("history.csv"));
    let ends: Vec<f64> = hist.iter().map(|r| r[1]).collect();
    let b = d.join("b");
    let (o, lag) = interrupt_after(&scene, &b, std::time::Duration::from_millis(100));
    eprintln!("quasi-static: exit {lag:.3} s after SIGINT");
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&b);
    assert_eq!(s["status"], "interrupted");
    let steps = s["steps"].as_f64().unwrap();
    // stopped inside a relaxation: before the run's end and at no
    // increment's end (polled only between increments, the run would have
    // stopped at one of them)
    assert!(
        steps < ends[ends.len() - 1] && !ends.contains(&steps),
        "stopped at step {steps}; increments end at {ends:?}"
    );
    assert_eq!(all_finite_csv(&b.join("particles.csv")), 60 * 30);
    // the series holds the completed increments only, not the state caught
    // inside a relaxation
    let frames = std::fs::read_to_string(b.join("series.pvd"))
        .unwrap()
        .matches("<DataSet")
        .count();
    assert_eq!(frames as u64, s["loading"]["increments"].as_u64().unwrap());
    // the checkpoint holds the increment in progress: resuming finishes its
    // relaxation and the run, bit-identically
    let o = resume(&b);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    check_series(&a, 2, 1, 1e-6, 60 * 30);
    let mut files = vec!["particles.csv", "history.csv", "series.pvd"];
    files.extend(["series/series_0000001.vtu", "series/series_0000002.vtu"]);
    for f in files {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f}: the run resumed from inside a relaxation differs"
        );
    }

    // a static scene: the relaxation ends at the signal, not converged
    let st = d.join("static.toml");
    std::fs::write(
        &st,
        slow_relaxation("traction = [1e6, 0.0]").replace("tolerance = 1e-10", "tolerance = 1e-14"),
    )
    .unwrap();
    let so = d.join("static");
    let (o, lag) = interrupt_after(&st, &so, std::time::Duration::from_millis(100));
    eprintln!("static: exit {lag:.3} s after SIGINT");
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&so);
    assert_eq!(s["status"], "interrupted");
    assert_eq!(s["converged"], false);
    assert!(
        s["residual"].as_f64().unwrap() > 1e-14,
        "the relaxation ran to convergence: {}",
        s["residual"]
    );
    assert_eq!(all_finite_csv(&so.join("particles.csv")), 60 * 30);
    std::fs::remove_dir_all(&d).unwrap();
}

/// The quick SEN plate scene (fracturing and loaded), the base of the
/// error tests of `[[unbreakable]]` and `preload_fraction`.
fn sen() -> String {
    sen_paper()
}

/// The quick SEN plate on the paper's scheme (one ADR step per increment):
/// the builder's scene, of which the built-in file is the rate-free run.
fn sen_paper() -> String {
    nlbm_cases::sen::SenScene::at(nlbm_cases::Fidelity::Quick)
        .scene()
        .unwrap()
        .to_toml()
}

/// Line (1-based) of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).unwrap_or_else(|| panic!("{needle}"));
    text[..at].matches('\n').count() + 1
}

#[test]
fn error_unbreakable_zones() {
    // an unknown key, with the nearest
    let t = format!("{}\n[[unbreakable]]\nselct = {{ all = true }}\n", sen());
    rejects(
        "unbreakable-key",
        &t,
        line_of(&t, "selct"),
        "unbreakable[0].selct",
        "unknown key (did you mean `select`?), allowed: select",
    );
    // in an elastic scene, where nothing breaks
    let t = format!("{PLATE}\n[[unbreakable]]\nselect = {{ all = true }}\n");
    rejects(
        "unbreakable-elastic",
        &t,
        line_of(&t, "[[unbreakable]]"),
        "unbreakable[0]",
        "[[unbreakable]] only with fracture_energy or critical_energy in [material]",
    );
    // a zone that holds no particle
    let t = format!(
        "{}\n[[unbreakable]]\nselect = {{ center = [0.5, 0.5], radius = 0.01 }}\n",
        sen()
    );
    rejects(
        "unbreakable-empty",
        &t,
        line_of(&t, "select = { center"),
        "unbreakable[0].select",
        "selection { center = [5e-1, 5e-1], radius = 1e-2 } matches no particle",
    );
}

#[test]
fn error_disc_selection() {
    let disc = |sel: &str| format!("{PLATE}\n[[boundary]]\nselect = {sel}\nfix = [\"y\"]\n");
    let t = disc("{ center = [0.02, 0.01], radius = 0.0 }");
    rejects(
        "disc-radius",
        &t,
        line_of(&t, "select = { center"),
        "boundary[3].select.radius",
        "value 0e0, allowed: must be a finite number > 0 [m]",
    );
    let t = disc("{ radius = 0.005 }");
    rejects(
        "disc-center",
        &t,
        line_of(&t, "select = { radius"),
        "boundary[3].select.center",
        "missing value, required: 2 numbers [m] (the centre)",
    );
    let t = disc("{ center = [0.02, 0.01], radius = 0.005, face = \"x_min\" }");
    rejects(
        "disc-two",
        &t,
        line_of(&t, "select = { center"),
        "boundary[3].select",
        "value face and center together, allowed: exactly one of face, min + max (a box), center + radius",
    );
}

#[test]
fn error_preload_fraction() {
    let with = |text: &str, f: &str| format!("{text}preload_fraction = {f}\n");
    // outside (0, 1)
    let t = with(&sen(), "1.5");
    rejects(
        "preload-range",
        &t,
        line_of(&t, "preload_fraction"),
        "loading.preload_fraction",
        "value 1.5e0, allowed: 0 < preload_fraction < 1",
    );
    // without a failure criterion there is no first break
    let elastic: String = sen()
        .lines()
        .filter(|l| !l.starts_with("fracture_energy"))
        .map(|l| format!("{l}\n"))
        .collect();
    let t = with(&elastic, "0.9");
    rejects(
        "preload-elastic",
        &t,
        line_of(&t, "preload_fraction"),
        "loading.preload_fraction",
        "allowed: only with fracture_energy or critical_energy in [material]",
    );
    // a load that does not scale with the increments (a body force)
    let t = with(
        &sen().replace(
            "[solver]",
            "[[boundary]]\nselect = { all = true }\nbody_force = [0.0, 1.0e3]\n\n[solver]",
        ),
        "0.9",
    );
    rejects(
        "preload-body-force",
        &t,
        line_of(&t, "preload_fraction"),
        "loading.preload_fraction",
        "an elastic start scales the solution at a unit load, so it needs a load proportional to \
         the increments: a traction or body force",
    );
}

#[test]
fn a_preloaded_run_starts_at_its_preload_and_resumes_bit_identically() {
    let d = tmp("preload");
    let text = format!(
        "{}preload_fraction = 0.95\n\n[output]\ncheckpoint_every = 20\n",
        sen()
    );
    let scene = d.join("pre.toml");
    std::fs::write(&scene, &text).unwrap();
    let o = run(&scene, &d.join("a"));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&d.join("a"));
    let pre = &s["loading"]["preload"];
    let (inc, disp) = (
        pre["increments"].as_f64().unwrap(),
        pre["displacement"].as_f64().unwrap(),
    );
    let first = pre["first_break_increments"].as_f64().unwrap();
    assert_eq!(pre["fraction"].as_f64(), Some(0.95));
    // the start is 0.95 of the first break, in increments and in metres
    // (rate 2e-6 m/increment); 1e-12: round-off of the product
    assert!((inc - 0.95 * first).abs() <= 1e-12 * inc, "{pre}");
    assert!((disp - inc * 2e-6).abs() <= 1e-12 * disp, "{pre}");
    // history.csv counts the preload: increment n at (preload + n) rates
    let (head, rows) = read_csv(&d.join("a").join("history.csv"));
    let col = head.iter().position(|h| h == "displacement").unwrap();
    let want = disp + rows[0][0] * 2e-6;
    assert!(
        (rows[0][col] - want).abs() <= 1e-9 * want,
        "{} vs {want}",
        rows[0][col]
    );
    assert!(s["broken_in_run"].as_u64().unwrap() > 0);
    // resumed from its last checkpoint: the same files
    let c = d.join("c");
    let o = resume_copy(&d.join("a"), &c);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(summary(&c)["resumed_from_increment"].as_u64().unwrap() > 0);
    for f in ["particles.csv", "history.csv"] {
        assert!(
            std::fs::read(d.join("a").join(f)).unwrap() == std::fs::read(c.join(f)).unwrap(),
            "{f}: the resumed preloaded run differs"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// The built-in Poisson block (clamped, nu = 0.15) at a coarse 20x10x10
/// lattice with the given `[solver]` table.
fn coarse_block(solver: &str) -> String {
    let text = nlbm_cases::scene::builtin::scene_text("poisson-block", nlbm_cases::Fidelity::Quick)
        .unwrap();
    let text = text.replacen("spacing = 0.04 ", "spacing = 0.1 ", 1);
    let i = text.find("[solver]").unwrap();
    format!("{}{solver}\n", &text[..i])
}

#[test]
fn a_static_run_of_the_block_matches_the_relaxation() {
    let mut u = Vec::new();
    for (name, solver) in [
        ("adr", "[solver]\ntolerance = 1e-10"),
        (
            "static",
            "[solver]\nmethod = \"static\"\nkrylov = \"bicgstab\"\npreconditioner = \"multigrid\"\nform = \"paper\"\ntolerance = 1e-10",
        ),
    ] {
        let d = tmp(&format!("block-{name}"));
        let scene = d.join("block.toml");
        std::fs::write(&scene, coarse_block(solver)).unwrap();
        let out = d.join("out");
        let o = run(&scene, &out);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let s = summary(&out);
        assert_eq!(s["solver"]["method"], name);
        assert_eq!(s["converged"], true);
        assert_eq!(s["particles"], 2000);
        if name == "static" {
            assert_eq!(s["solver"]["krylov"], "bicgstab");
            assert_eq!(s["solver"]["form"], "paper");
            assert!(s["solver"]["multigrid_levels"].as_array().unwrap().len() >= 2);
        }
        let (cols, rows) = read_csv(&out.join("particles.csv"));
        assert_eq!(&cols[3..6], ["ux", "uy", "uz"]);
        u.push(rows);
        std::fs::remove_dir_all(&d).unwrap();
    }
    let umax = u[1]
        .iter()
        .flat_map(|r| r[3..6].iter().map(|c| c.abs()))
        .fold(0.0, f64::max);
    let diff = u[0]
        .iter()
        .zip(&u[1])
        .flat_map(|(a, b)| (3..6).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0, f64::max);
    // both solve the paper's system to a relative residual of 1e-10: their
    // displacements agree to far below 1e-6 (the gate of ADR against sparse
    // LU in nlbm-core/tests/direct.rs); particles.csv prints 6+ digits
    assert!(
        diff <= 1e-6 * umax,
        "ADR and static differ by {:e}",
        diff / umax
    );
}

/// `PLATE` with a `[solver]` table appended (it starts on line 25).
fn plate_solver(solver: &str) -> String {
    format!("{PLATE}{solver}\n")
}

#[test]
fn error_static_solver_in_a_fracture_scene() {
    let text = plate_with(
        "density = 2700\n",
        "density = 2700\nfracture_energy = 100.0\n",
    ) + "[solver]\nmethod = \"static\"\n";
    rejects(
        "static-fracture",
        &text,
        27,
        "solver.method",
        "\"adr\" for [loading] scheme = \"step_per_increment\" (one ADR step per increment) and for a fracture scene without [loading]",
    );
}

#[test]
fn error_static_key_with_adr() {
    rejects(
        "static-key-adr",
        &plate_solver("[solver]\nkrylov = \"cg\""),
        26,
        "solver.krylov",
        "belongs to method = \"static\"",
    );
}

#[test]
fn error_adr_key_with_static() {
    rejects(
        "adr-key-static",
        &plate_solver("[solver]\nmethod = \"static\"\nmax_steps = 10"),
        27,
        "solver.max_steps",
        "belongs to method = \"adr\"",
    );
}

#[test]
fn error_unknown_method_and_krylov() {
    rejects(
        "method",
        &plate_solver("[solver]\nmethod = \"newton\""),
        26,
        "solver.method",
        "one of \"adr\", \"static\"",
    );
    rejects(
        "krylov",
        &plate_solver("[solver]\nmethod = \"static\"\nkrylov = \"gmres\""),
        27,
        "solver.krylov",
        "one of \"bicgstab\", \"cg\", \"direct\"",
    );
    rejects(
        "preconditioner",
        &plate_solver("[solver]\nmethod = \"static\"\npreconditioner = \"ilu\""),
        27,
        "solver.preconditioner",
        "one of \"multigrid\", \"jacobi\", \"none\"",
    );
    rejects(
        "form",
        &plate_solver("[solver]\nmethod = \"static\"\nform = \"pairwise\""),
        27,
        "solver.form",
        "one of \"paper\", \"variational\"",
    );
}

#[test]
fn error_cg_with_the_paper_form() {
    rejects(
        "cg-paper",
        &plate_solver("[solver]\nmethod = \"static\"\nkrylov = \"cg\""),
        27,
        "solver.krylov",
        "conjugate gradients need a symmetric stiffness",
    );
}

#[test]
fn error_static_solver_with_the_papers_scheme() {
    let text = sen_paper();
    let i = text.find("[solver]").unwrap();
    let line = text[..i].lines().count() + 2;
    let j = text[i..].find("\n[").map_or(text.len(), |j| i + j);
    let text = format!(
        "{}[solver]\nmethod = \"static\"\n{}",
        &text[..i],
        &text[j..]
    );
    rejects(
        "static-loading",
        &text,
        line,
        "solver.method",
        "\"adr\" for [loading] scheme = \"step_per_increment\" (one ADR step per increment)",
    );
}

/// The quick SEN plate's scene file on the event scheme: `[solver]` left
/// to its defaults (the event solver's static solve), `extra` appended.
fn sen_events(extra: &str) -> String {
    let text = sen_paper();
    let solver = "[solver]\ntolerance = 1e-5    # relative residual [-]\nmax_steps = 200000\n";
    assert!(text.contains(solver), "the SEN scene's [solver] changed");
    let text = text
        .replacen(solver, "", 1)
        .replacen(
            "scheme = \"step_per_increment\"",
            "scheme = \"event_driven\"",
            1,
        )
        .replacen("increments = 400000", "increments = 2000", 1);
    format!("{text}{extra}")
}

#[test]
fn an_event_driven_scene_runs_like_the_library_and_resumes_bit_identically() {
    let d = tmp("events");
    let plain = d.join("plain.toml");
    std::fs::write(&plain, sen_events("")).unwrap();
    let o = run(&plain, &d.join("a"));
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&d.join("a"));
    assert_eq!(s["loading"]["scheme"], "event_driven");
    assert_eq!(s["solver"]["method"], "static");
    // the same run through the library: the scene file is the builder's
    // scene with the scheme changed, so the peak and the event count agree
    // exactly
    let mut scene = nlbm_cases::sen::SenScene::at(nlbm_cases::Fidelity::Quick)
        .scene()
        .unwrap();
    let l = scene.loading.as_mut().unwrap();
    l.scheme = nlbm_core::solver::loading::Scheme::Events;
    l.increments = 2000;
    scene.solver = nlbm_core::solver::loading::loading_adr();
    scene.statics = Some(nlbm_core::solver::events::EventParams::default().solver);
    let mut b = scene.specimen::<2>().unwrap();
    let p = b.loading.clone().unwrap();
    let f = b.failure.unwrap();
    let r = nlbm_core::solver::loading::run(&b.model, &mut b.bc, &mut b.state, &f, &p).unwrap();
    assert_eq!(s["peak_reaction"].as_f64().unwrap(), r.peak_reaction);
    assert_eq!(
        s["loading"]["increments"].as_u64().unwrap() as usize,
        r.increments
    );
    assert!(
        r.increments > 10,
        "{} events: the crack did not grow",
        r.increments
    );
    let (header, rows) = read_csv(&d.join("a").join("history.csv"));
    assert_eq!(
        header[8..],
        [
            "reaction_before",
            "broken_now",
            "avalanche",
            "critical_displacement",
            "critical_reaction",
            "iterations"
        ]
    );
    // row 0 is the unit solve (no break yet); every later event broke at
    // least one bond, and the broken count grows by what each event broke
    assert_eq!(rows[0][0], 0.0);
    for w in rows.windows(2) {
        assert!(w[1][9] >= 1.0, "event {} broke nothing", w[1][0]);
        assert_eq!(w[1][4], w[0][4] + w[1][9], "event {}", w[1][0]);
    }
    // checkpoints every 10 events; a fresh folder with the scene copy and
    // the last checkpoint completes the run byte for byte
    let ck = d.join("ck.toml");
    std::fs::write(&ck, sen_events("\n[output]\ncheckpoint_every = 10\n")).unwrap();
    assert_eq!(run(&ck, &d.join("b")).status.code(), Some(0));
    let c = d.join("c");
    let o = resume_copy(&d.join("b"), &c);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(summary(&c)["resumed_from_increment"].as_u64().unwrap() >= 10);
    for f in ["particles.csv", "history.csv"] {
        let a = std::fs::read(d.join("a").join(f)).unwrap();
        assert!(
            a == std::fs::read(d.join("b").join(f)).unwrap(),
            "{f}: checkpointing changed the run"
        );
        assert!(
            a == std::fs::read(c.join(f)).unwrap(),
            "{f}: the resumed run differs"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_plate_with_the_line_end_surface_correction_reads_its_modulus() {
    // `[lattice] surface = "line-end"`: the plate of the modulus
    // test at 1 mm, whose free edges bias it (E -1.47 %, nu -8.1e-4
    // uncorrected, measured above), read with the line-end factors.
    // Measured: E off by -0.197 % (uncorrected -1.47 %), nu = 0.30111
    // (+1.1e-3; the correction turns nu's small bias over, as in
    // nlbm-core tests/surface.rs, 2D 40x20: 0.29919 -> 0.30111), 224
    // corrected particles. Gates: |E err| <= 0.5 % (a third of the
    // uncorrected bias) and |nu - 0.3| <= 1.5e-3 (the measured 1.1e-3 and
    // the fit's scatter, well within the 1 % of the bar's acceptance target).
    let d = tmp("surface-plate");
    let scene = d.join("plate.toml");
    std::fs::write(
        &scene,
        plate_with(
            "thickness = 1.0e-3\n",
            "thickness = 1.0e-3\nsurface = \"line-end\"\n",
        ),
    )
    .unwrap();
    let out = d.join("out");
    let o = run(&scene, &out);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&out);
    assert_eq!(s["physics"]["surface_correction"], "line-end");
    // the particles within two layers of an edge carry factors: 40 x 20
    // has 800 - 36 x 16 = 224 of them (measured 224)
    let corrected = s["physics"]["corrected_particles"].as_u64().unwrap();
    assert_eq!(corrected, 224);
    let (e, nu) = modulus(&read_csv(&out.join("particles.csv")).1);
    let err = e / 70e9 - 1.0;
    eprintln!("line-end plate: E error {err:e}, nu = {nu}, {corrected} corrected particles");
    assert!(err.abs() <= 0.005, "E = {e:e} Pa");
    assert!((nu - 0.3).abs() <= 1.5e-3, "nu = {nu}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn error_event_driven_keys() {
    // every bad key is appended: its line is the file's last
    let text = sen_events("");
    let adr = format!("{text}\n[solver]\nmethod = \"adr\"\n");
    let n = adr.lines().count();
    rejects(
        "ev-adr",
        &adr,
        n,
        "solver.method",
        "\"static\" with [loading] scheme = \"event_driven\"",
    );
    let steps = format!("{text}\n[solver]\nmax_steps = 10\n");
    rejects(
        "ev-steps",
        &steps,
        steps.lines().count(),
        "solver.max_steps",
        "method = \"static\"",
    );
    let group = format!("{text}group_tolerance = 0.5\n");
    rejects(
        "ev-group",
        &group,
        group.lines().count(),
        "loading.group_tolerance",
        "0 <= group_tolerance <= 0.1",
    );
    let aval = format!("{text}avalanche = \"some\"\n");
    rejects(
        "ev-aval",
        &aval,
        aval.lines().count(),
        "loading.avalanche",
        "all_overloaded",
    );
    let pre = format!("{text}preload_fraction = 0.9\n");
    rejects(
        "ev-pre",
        &pre,
        pre.lines().count(),
        "loading.preload_fraction",
        "no preload_fraction with scheme = \"event_driven\"",
    );
    // and the event keys with another scheme
    let other =
        sen_events("group_tolerance = 0.0\n").replacen("\"event_driven\"", "\"quasi_static\"", 1);
    let n = other.lines().count();
    rejects(
        "ev-other",
        &other,
        n,
        "loading.group_tolerance",
        "scheme = \"event_driven\"",
    );
}

#[test]
fn error_unknown_surface_correction_and_bonds() {
    rejects(
        "surface",
        &plate_with(
            "thickness = 1.0e-3\n",
            "thickness = 1.0e-3\nsurface = \"line_end\"\n",
        ),
        8,
        "lattice.surface",
        "(did you mean \"line-end\"?)",
    );
    rejects(
        "bonds",
        &plate_with(
            "thickness = 1.0e-3\n",
            "thickness = 1.0e-3\nbonds = \"dilatation\"\n",
        ),
        8,
        "lattice.bonds",
        "\"nlbm-dilatation\"",
    );
}
