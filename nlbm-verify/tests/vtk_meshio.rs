//! A written `.vtu` read back by an independent reader (meshio, in Python):
//! point count and a field value. CI installs meshio (`.ci/setup`, into
//! `.ci/.venv`) and sets `NLBM_PYTHON` (a python with meshio) and
//! `NLBM_REQUIRE_MESHIO=1`, so the check cannot be skipped there; elsewhere
//! it runs when meshio is found (`NLBM_PYTHON`, else `.ci/.venv` when
//! `.ci/setup` made it, else `python3`) and says it was skipped when not.

#![allow(clippy::unwrap_used)]

use nlbm_cases::runner::vtk::write_vtu;
use nlbm_core::material::{Elastic, Section};
use nlbm_core::prelude::*;
use std::io::Write;
use std::process::Command;

/// A python that imports meshio; `None` (after saying so, `what` being
/// what is skipped) when there is none, which fails the test when
/// `NLBM_REQUIRE_MESHIO` is set (CI).
fn python(what: &str) -> Option<String> {
    let venv = concat!(env!("CARGO_MANIFEST_DIR"), "/../.ci/.venv/bin/python");
    let py = std::env::var("NLBM_PYTHON").unwrap_or_else(|_| {
        if std::path::Path::new(venv).exists() {
            venv.into()
        } else {
            "python3".into()
        }
    });
    // the import's traceback is captured, not printed: a missing meshio is
    // a skip, not an error
    let ok = Command::new(&py)
        .args(["-c", "import meshio"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return Some(py);
    }
    assert!(
        std::env::var("NLBM_REQUIRE_MESHIO").is_err(),
        "NLBM_REQUIRE_MESHIO is set but `{py}` cannot import meshio (run .ci/setup, set NLBM_PYTHON)"
    );
    // straight to stderr: the test harness would hide eprintln! of a
    // passing test
    let _ = writeln!(
        std::io::stderr(),
        "{what} skipped: meshio not installed (run .ci/setup)"
    );
    None
}

#[test]
fn vtu_reads_back_in_meshio() {
    let Some(py) = python("vtu_reads_back_in_meshio:") else {
        return;
    };
    let e = Elastic {
        youngs_modulus: 70e9,
        poisson_ratio: 0.3,
        density: 2700.0,
    };
    let section = Section::PlaneStress { thickness: 1e-3 };
    let lattice = Lattice::<2>::new(&LatticeSpec::boxed(1e-3, [7, 5])).unwrap();
    let k = calibrate::<2>(&e, section, 1e-3, BondModel::Nlbm).unwrap();
    let m = Model::new(lattice, k);
    let mut s = State::new(&m);
    for i in 0..m.len() {
        let x = m.lattice.position(i);
        s.u[i] = [1e-3 * x[0], -3e-4 * x[1]];
    }
    s.update_fields(&m);
    let dir = std::env::temp_dir().join(format!("nlbm-vtk-{}", std::process::id()));
    let path = dir.join("plate.vtu");
    write_vtu(&path, &m, &s, &e, section).unwrap();
    let script = r#"
import sys, meshio
m = meshio.read(sys.argv[1])
d = m.point_data["displacement"]
print(len(m.points), repr(float(d[int(sys.argv[2])][0])), repr(float(m.point_data["strain"][0].ravel()[0])))
"#;
    let probe = 12;
    let out = Command::new(&py)
        .args(["-c", script, path.to_str().unwrap(), &probe.to_string()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "meshio failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let v: Vec<&str> = text.split_whitespace().collect();
    assert_eq!(v[0].parse::<usize>().unwrap(), 35, "point count");
    let ux: f64 = v[1].parse().unwrap();
    // the file stores the displacement as written; ASCII or binary, it must
    // come back to round-off
    assert!(
        (ux - s.u[probe][0]).abs() <= 1e-12 * s.u[probe][0].abs(),
        "{ux} vs {}",
        s.u[probe][0]
    );
    let exx: f64 = v[2].parse().unwrap();
    assert!((exx - 1e-3).abs() < 1e-12, "strain_xx read back {exx}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A two-frame series: the `.pvd` names every frame with its applied
/// displacement as time, and each frame reads back in meshio with the
/// damage and displacement that were kept.
#[test]
fn series_lists_frames_that_read_back() {
    use nlbm_cases::runner::vtk::{write_series, Frame};
    use nlbm_core::solver::loading::Snapshot;
    let lattice = Lattice::<2>::new(&LatticeSpec::boxed(1e-3, [4, 3])).unwrap();
    let e = Elastic {
        youngs_modulus: 70e9,
        poisson_ratio: 0.3,
        density: 2700.0,
    };
    let section = Section::PlaneStress { thickness: 1e-3 };
    let k = calibrate::<2>(&e, section, 1e-3, BondModel::Nlbm).unwrap();
    let m = Model::new(lattice, k);
    let n = m.len();
    let snaps: Vec<Snapshot<2>> = (1..=2)
        .map(|inc| Snapshot {
            increment: inc * 10,
            displacement: (0..n).map(|i| [0.0, 1e-6 * (inc * i) as f64]).collect(),
            damage: (0..n)
                .map(|i| if i == 5 { 0.125 * inc as f64 } else { 0.0 })
                .collect(),
        })
        .collect();
    let frames: Vec<Frame<'_, 2>> = snaps
        .iter()
        .map(|s| Frame {
            applied: 2e-6 * s.increment as f64,
            snapshot: s,
        })
        .collect();
    let dir = std::env::temp_dir().join(format!("nlbm-series-{}", std::process::id()));
    let pvd = write_series(&dir, "run", &m, &frames).unwrap();
    let text = std::fs::read_to_string(&pvd).unwrap();
    let files: Vec<&str> = text
        .split("file=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    assert_eq!(files, ["run/run_0000010.vtu", "run/run_0000020.vtu"]);
    let times: Vec<f64> = text
        .split("timestep=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().parse().unwrap())
        .collect();
    let applied: Vec<f64> = frames.iter().map(|f| f.applied).collect();
    assert_eq!(
        times, applied,
        "time = applied displacement [m], written to round-trip"
    );
    let Some(py) = python("series_lists_frames_that_read_back: reading the frames back in meshio")
    else {
        return;
    };
    let script = r#"
import sys, meshio
m = meshio.read(sys.argv[1])
print(repr(float(m.point_data["damage"].ravel()[5])), repr(float(m.point_data["displacement"][7][1])))
"#;
    let out = Command::new(&py)
        .args(["-c", script, dir.join(files[1]).to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(v[0], 0.25, "damage of particle 5 in frame 2");
    assert!(
        (v[1] - 1.4e-5).abs() <= 1e-12 * 1.4e-5,
        "u_y of particle 7: {}",
        v[1]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
