//! The built-in cases as scene text, from the same constants as their
//! builders ([`crate::block`], [`crate::sen`], [`crate::jenq_shah`],
//! [`crate::aa_plate`], the AA plate once per crack angle of
//! [`crate::aa_plate::BETAS_DEG`]): `nlbm case NAME` runs
//! these, and `nlbm-cases/scenes/*.toml` are their quick-fidelity output
//! (a test keeps the files and the builders identical).
//!
//! Numbers are printed with Rust's shortest round-trip form, so the scene
//! reads back the builder's exact `f64` values.

use crate::aa_plate::{self, AaScene};
use crate::block::{self, Hole, Support};
use crate::jenq_shah::{self, BeamScene};
use crate::sen::{self, SenScene};
use crate::solver::Solver;
use crate::Fidelity;
use nlbm_core::prelude::{AdrParams, Crack, Selection};
use nlbm_core::solver::statics::{Method, Preconditioner};
use nlbm_core::stability::TangentialForm;

/// Names of the built-in cases with a scene: the AA plate once per crack
/// angle `beta` [deg] of [`aa_plate::BETAS_DEG`], `aa-plate-beta-{beta}`
/// (a test keeps the two lists equal).
pub const NAMES: [&str; 9] = [
    "poisson-block",
    "block-hole",
    "sen-plate",
    "jenq-shah-beam",
    "aa-plate-beta-0",
    "aa-plate-beta-15",
    "aa-plate-beta-30",
    "aa-plate-beta-45",
    "aa-plate-beta-62.5",
];

/// Prefix of the AA plate's names; the crack angle [deg] follows.
pub const AA_PREFIX: &str = "aa-plate-beta-";

/// Increments of a Jenq-Shah beam run at most [-]: the bound of the
/// harness's beam case, which reads it from here (`MAX_INCREMENTS` there,
/// with the reason); the run stops on the post-peak drop.
pub const JENQ_SHAH_MAX_INCREMENTS: usize = 100_000;
/// History row every N increments of the beam [-] (the harness's
/// `RECORD_EVERY`, read from here).
pub const JENQ_SHAH_RECORD_EVERY: usize = 10;
/// Increments of an AA plate run at most [-] (the harness's
/// `MAX_INCREMENTS`, read from here); the run stops on separation or the post-peak drop.
pub const AA_MAX_INCREMENTS: usize = 600_000;
/// History row every N increments of the AA plate [-] (the harness's
/// step-per-increment runs read it from here).
pub const AA_RECORD_EVERY: usize = 50;
/// ADR tolerance of the AA plate [-] (the harness's `QS_TOLERANCE`, read
/// from here; the step-per-increment
/// scheme does not stop on it).
pub const AA_TOLERANCE: f64 = 1e-5;

/// Increments of a SEN plate run at most [-]: the bound of the harness's
/// SEN case (`MAX_INCREMENTS` there, read from here); a run stops long before on
/// separation or the post-peak drop.
pub const SEN_MAX_INCREMENTS: usize = 400_000;
/// ADR tolerance of the SEN plate [-] (the harness's quasi-static
/// reference tolerance `QS_TOLERANCE`, read from here; the step-per-increment scheme does not stop on it).
pub const SEN_TOLERANCE: f64 = 1e-5;
/// ADR step limit of every built-in case [-].
pub const MAX_STEPS: usize = 200_000;

/// Cells along x of the Poisson block: the harness's
/// ([`block::poisson_cells`]).
pub fn poisson_block_cells(f: Fidelity) -> usize {
    block::poisson_cells(f)
}

/// Cells along x of the block with a hole: the finest lattice of the
/// harness's convergence study at each fidelity ([`block::hole_cells`],
/// chosen from the measured speed-accuracy front).
pub fn block_hole_cells(f: Fidelity) -> usize {
    // a non-empty constant list at every fidelity (a test reads them all)
    block::hole_cells(f).last().copied().unwrap_or(0)
}

/// The solver of a block scene: the harness's for the same run (the
/// static BiCGSTAB + multigrid solve at the case's tolerance:
/// [`block::poisson_solver`] at the FEM comparison's nu,
/// [`block::hole_solver`]).
pub fn block_solver(name: &str) -> Option<Solver> {
    match name {
        "poisson-block" => Some(block::poisson_solver(block::NU_FEM)),
        "block-hole" => Some(block::hole_solver()),
        _ => None,
    }
}

/// The `[solver]` table of `solver`.
fn solver_table(solver: &Solver) -> String {
    match solver {
        Solver::Relaxation(p) => format!(
            "[solver]\ntolerance = {:?}\nmax_steps = {}\n",
            p.tolerance, p.max_steps
        ),
        Solver::Static(p) => format!(
            "[solver]    # the harness's static solve (nlbm_cases::block)\nmethod = \"static\"\nkrylov = \"{}\"\npreconditioner = \"{}\"\nform = \"{}\"\ntolerance = {:?}\nmax_iterations = {}\n",
            match p.method {
                Method::Cg => "cg",
                Method::BiCgStab => "bicgstab",
                Method::Direct => "direct",
            },
            match p.preconditioner {
                Preconditioner::Multigrid => "multigrid",
                Preconditioner::Jacobi => "jacobi",
                Preconditioner::Identity => "none",
            },
            match p.form {
                TangentialForm::Variational => "variational",
                // the block solvers use the paper's form; a scene cannot
                // name another, and the parse test would catch one
                _ => "paper",
            },
            p.tolerance,
            p.max_iterations
        ),
    }
}

/// The block scene of one case: the Poisson block at the FEM comparison's
/// nu (clamped, the paper's "fixed") or the block with the square hole.
pub fn block_scene(name: &str, f: Fidelity) -> Option<block::BlockScene> {
    let (cells_x, nu, hole) = match name {
        "poisson-block" => (poisson_block_cells(f), block::NU_FEM, None),
        "block-hole" => (block_hole_cells(f), block::NU_HOLE, Some(Hole::Square)),
        _ => return None,
    };
    Some(block::BlockScene {
        cells_x,
        nu,
        support: Support::Clamped,
        hole,
        bonds: nlbm_core::material::BondModel::Nlbm,
    })
}

/// Scene text of a built-in case.
///
/// # Errors
/// An unknown name, with the known ones.
pub fn scene_text(name: &str, f: Fidelity) -> Result<String, String> {
    let fid = f.name();
    if let Some(s) = block_scene(name, f) {
        let [lx, ly, lz] = block::SIZE;
        let hole = if s.hole.is_some() {
            let (c, h) = (block::HOLE_CENTER, block::HOLE_HALF_SIDE);
            format!(
                "\n# the square through-hole along z (nlbm_cases::block::HOLE_*)\n[[remove]]\nshape = \"box\"\nmin = [{:?}, {:?}, -1.0]\nmax = [{:?}, {:?}, {:?}]\n",
                c[0] - h,
                c[1] - h,
                c[0] + h,
                c[1] + h,
                lz + 1.0
            )
        } else {
            String::new()
        };
        let title = if s.hole.is_some() {
            "The block with a square hole (paper Section 3.1, Figs. 9-10)"
        } else {
            "The Poisson block (paper Section 3.1, Fig. 8: nu = 0.15, x_min clamped)"
        };
        return Ok(format!(
            "# {title}, {fid} fidelity.\n\
             # Generated by nlbm_cases::scene::builtin::scene_text(\"{name}\", {fid}); SI units.\n\
             \n[lattice]\ndim = 3\nspacing = {:?}    # 2R [m]\nextent = [{lx:?}, {ly:?}, {lz:?}]    # [m]\n\
             \n[material]\nyoungs_modulus = {:?}    # [Pa]\npoisson_ratio = {:?}\ndensity = {:?}    # [kg/m^3]\n\
             {hole}\
             \n[[boundary]]\nselect = {{ face = \"x_min\" }}\nfix = [\"x\", \"y\", \"z\"]\n\
             \n[[boundary]]\nselect = {{ face = \"x_max\" }}\ntraction = [{:?}, 0.0, 0.0]    # [Pa]\n\
             \n{}",
            s.spacing(),
            block::YOUNGS_MODULUS,
            s.nu,
            block::DENSITY,
            block::TRACTION,
            block_solver(name).map_or_else(String::new, |p| solver_table(&p)),
        ));
    }
    if name == "sen-plate" {
        let s = SenScene::at(f);
        let a = s.spacing();
        let mid = 0.5 * sen::HEIGHT;
        return Ok(format!(
            "# The single-edge-notched plate (paper Section 3.2), {fid} fidelity.\n\
             # Generated by nlbm_cases::scene::builtin::scene_text(\"{name}\", {fid}); SI units.\n\
             \n[lattice]\ndim = 2\nspacing = {a:?}    # 2R [m]\nextent = [{:?}, {:?}]    # [m]\nplane = \"stress\"\nthickness = {:?}    # [m]\n\
             \n[material]\nyoungs_modulus = {:?}    # [Pa]\npoisson_ratio = {:?}\ndensity = {:?}    # [kg/m^3]\nfracture_energy = {:?}    # Gc [J/m^2]\n\
             \n# the notch: a zero-width pre-crack on the mid-height line\n[[crack]]\nshape = \"segment\"\nstart = [{:?}, {mid:?}]\nend = [{:?}, {mid:?}]\n\
             \n# grips: the lower and upper particle rows pulled apart along y\n[[boundary]]\nselect = {{ face = \"y_min\" }}\nrate = {{ y = {:?} }}    # [m/increment]\n\
             \n[[boundary]]\nselect = {{ face = \"y_max\" }}\nrate = {{ y = {:?} }}\n\
             \n# one pin against the rigid translation in x\n[[boundary]]\nselect = {{ nearest = [{:?}, 0.0] }}\nfix = [\"x\"]\n\
             \n[solver]\ntolerance = {:?}\nmax_steps = {MAX_STEPS}\n\
             \n[loading]\nscheme = \"step_per_increment\"\nincrements = {SEN_MAX_INCREMENTS}\ndrop_fraction = {:?}\nrecord_every = 1\n",
            sen::WIDTH,
            sen::HEIGHT,
            sen::THICKNESS,
            sen::YOUNGS_MODULUS,
            sen::POISSON_RATIO,
            sen::DENSITY,
            sen::fracture_energy(),
            -sen::WIDTH,
            s.notch_length(),
            -s.rate,
            s.rate,
            sen::WIDTH,
            SEN_TOLERANCE,
            sen::DROP_FRACTION,
        ));
    }
    if name == "jenq-shah-beam" {
        return beam_text(name, f);
    }
    if let Some(beta) = aa_beta(name) {
        return aa_text(name, f, beta);
    }
    Err(format!(
        "unknown case `{name}`: expected one of {}",
        NAMES.join(", ")
    ))
}

/// The crack angle [deg] of an AA plate name, if it is one of
/// [`aa_plate::BETAS_DEG`].
pub fn aa_beta(name: &str) -> Option<f64> {
    let b = name.strip_prefix(AA_PREFIX)?;
    aa_plate::BETAS_DEG
        .into_iter()
        .find(|beta| format!("{beta}") == b)
}

/// `[x, y, ..]` in shortest round-trip form.
fn list(x: &[f64]) -> String {
    let items: Vec<String> = x.iter().map(|c| format!("{c:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// `select = { min = .., max = .. }` of a box selection.
fn boxed(sel: &Selection<3>) -> String {
    match sel {
        Selection::Box { min, max } => {
            format!("select = {{ min = {}, max = {} }}", list(min), list(max))
        }
        other => format!("# not a box: {other:?}"),
    }
}

fn beam_text(name: &str, f: Fidelity) -> Result<String, String> {
    let fid = f.name();
    let s = BeamScene::at(f);
    let a = s.spacing();
    let cells = s.cells();
    let extent: Vec<f64> = cells.iter().map(|&n| n as f64 * a).collect();
    let width = s.width();
    let load_x = s.load_x();
    let [left, right] = s.supports_x();
    let bottom = 0.5 * a;
    let top = jenq_shah::DEPTH - 0.5 * a;
    let notch_x = load_x - s.built_offset();
    let Crack::Parallelogram {
        corner,
        edge_a,
        edge_b,
    } = jenq_shah::notch(notch_x, width)
    else {
        return Err("jenq-shah-beam: the notch is not a parallelogram".into());
    };
    let adr = AdrParams::default();
    Ok(format!(
        "# The Jenq-Shah offset-notch beam in three-point bending (paper Section 3.3), {fid} fidelity.\n\
         # Generated by nlbm_cases::scene::builtin::scene_text(\"{name}\", {fid}); SI units.\n\
         # x along the length, y across the thickness, z up the depth (nlbm_cases::jenq_shah).\n\
         \n[lattice]\ndim = 3\nspacing = {a:?}    # 2R = depth / {} [m]\nextent = {}    # [m]\n\
         \n[material]\nyoungs_modulus = {:?}    # [Pa]\npoisson_ratio = {:?}\ndensity = {:?}    # [kg/m^3]\nfracture_energy = {:?}    # Gc [J/m^2]\n\
         \n# the notch: a zero-width pre-crack, the plane x = {notch_x:?} m from below the bottom face to z = {:?} m\n\
         [[crack]]\nshape = \"parallelogram\"\ncorner = {}\nedge_a = {}\nedge_b = {}\n\
         \n# left support line (pin): u_x = u_z = 0 on the bottom particle layer at x = {left:?} m\n\
         [[boundary]]\n{}\nfix = [\"x\", \"z\"]\n\
         \n# right support line (roller): u_z = 0 at x = {right:?} m\n\
         [[boundary]]\n{}\nfix = [\"z\"]\n\
         \n# against the rigid translation along y: one particle of the left line\n\
         [[boundary]]\nselect = {{ nearest = {} }}\nfix = [\"y\"]\n\
         \n# the load line: the top particle layer at x = {load_x:?} m pushed down\n\
         [[boundary]]\n{}\nrate = {{ z = {:?} }}    # [m/increment]\n\
         \n[solver]\ntolerance = {:?}\nmax_steps = {}\n\
         \n[loading]\nscheme = \"step_per_increment\"\nincrements = {JENQ_SHAH_MAX_INCREMENTS}\ndrop_fraction = {:?}\nrecord_every = {JENQ_SHAH_RECORD_EVERY}\n",
        s.cells_z,
        list(&extent),
        jenq_shah::YOUNGS_MODULUS,
        jenq_shah::POISSON_RATIO,
        jenq_shah::DENSITY,
        jenq_shah::FRACTURE_ENERGY,
        jenq_shah::NOTCH_DEPTH,
        list(&corner),
        list(&edge_a),
        list(&edge_b),
        boxed(&s.line(left, bottom)),
        boxed(&s.line(right, bottom)),
        list(&[left, 0.5 * width, bottom]),
        boxed(&s.line(load_x, top)),
        -s.rate,
        adr.tolerance,
        adr.max_steps,
        jenq_shah::DROP_FRACTION,
    ))
}

fn aa_text(name: &str, f: Fidelity, beta: f64) -> Result<String, String> {
    let fid = f.name();
    let s = AaScene::at(f, beta);
    let a = s.spacing();
    let w = aa_plate::WIDTH;
    let tips = aa_plate::crack_tips(beta);
    let holes = aa_plate::hole_centres();
    let r = 0.5 * aa_plate::HOLE_DIAMETER;
    let mut pins = String::new();
    for (c, (sign, corner)) in holes
        .iter()
        .zip([(-1.0, "lower-left"), (1.0, "upper-right")])
    {
        // the builder's drive, sign * rate * e_L per component
        let v: Vec<f64> = aa_plate::LOAD_AXIS
            .iter()
            .map(|e| sign * s.rate * e)
            .collect();
        pins.push_str(&format!(
            "\n# the {corner} pin: every particle inside the hole driven rigidly along {}e_L\n\
             [[boundary]]\nselect = {{ center = {}, radius = {r:?} }}\nrate = {{ x = {:?}, y = {:?} }}    # [m/increment]\n",
            if sign < 0.0 { "-" } else { "+" },
            list(c),
            v[0],
            v[1],
        ));
    }
    let zones: Vec<String> = holes
        .iter()
        .map(|c| {
            format!(
                "[[unbreakable]]\nselect = {{ center = {}, radius = {:?} }}\n",
                list(c),
                aa_plate::PROTECT_RADIUS
            )
        })
        .collect();
    let zones = zones.join("\n");
    let others: Vec<&str> = NAMES
        .iter()
        .filter(|n| n.starts_with(AA_PREFIX) && **n != name)
        .copied()
        .collect();
    Ok(format!(
        "# The Ayatollahi-Aliha diagonally loaded square plate (paper Section 3.4), beta = {beta} deg, {fid} fidelity.\n\
         # Generated by nlbm_cases::scene::builtin::scene_text(\"{name}\", {fid}); SI units.\n\
         # Loading axis e_L = (1, 1)/sqrt 2; the crack at -45 deg + beta from +x (nlbm_cases::aa_plate).\n\
         # The other crack angles: {}.\n\
         # The paper's rate; the harness's gated quick and standard runs use ten times it.\n\
         \n[lattice]\ndim = 2\nspacing = {a:?}    # 2R [m]\nextent = [{w:?}, {w:?}]    # [m]\nplane = \"stress\"\nthickness = {:?}    # [m]\n\
         \n[material]\nyoungs_modulus = {:?}    # [Pa]\npoisson_ratio = {:?}\ndensity = {:?}    # [kg/m^3]\nfracture_energy = {:?}    # Gc [J/m^2]\n\
         \n# the central crack, 2a = {:?} m: a zero-width pre-crack\n[[crack]]\nshape = \"segment\"\nstart = {}\nend = {}\n\
         {pins}\
         \n# the pin zones: bonds with an end within {:?} m of a hole centre never break\n\
         # (the lattice's strength at a pin is below PMMA's: nlbm_cases::aa_plate::PROTECT_RADIUS)\n\
         {zones}\
         \n[solver]\ntolerance = {AA_TOLERANCE:?}\nmax_steps = {}\n\
         \n[loading]\nscheme = \"step_per_increment\"\nincrements = {AA_MAX_INCREMENTS}\ndrop_fraction = {:?}\nrecord_every = {AA_RECORD_EVERY}\n\
         # start from the elastic state at this fraction of the first-break load (aa_plate::PRELOAD_FRACTION)\n\
         preload_fraction = {:?}\n",
        others.join(", "),
        aa_plate::THICKNESS,
        aa_plate::YOUNGS_MODULUS,
        aa_plate::POISSON_RATIO,
        aa_plate::DENSITY,
        aa_plate::FRACTURE_ENERGY,
        2.0 * aa_plate::HALF_CRACK,
        list(&tips[1]),
        list(&tips[0]),
        aa_plate::PROTECT_RADIUS,
        AdrParams::default().max_steps,
        aa_plate::DROP_FRACTION,
        aa_plate::PRELOAD_FRACTION,
    ))
}
