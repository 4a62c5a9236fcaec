//! Numerical stability at the extremes: the Bloch-wave table of
//! the infinite lattice with bisected thresholds, spectra of small finite
//! lattices, and the EXTREMES table: Poisson's ratio, scale, resolution and
//! loading pushed to their edges, each run ending with the right answer or
//! an error that says why.
//!
//! # Valid ranges
//!
//! Input is checked by `nlbm_core::stability::check_poisson_ratio`
//! (`calibrate_checked` wraps `calibrate` with it): outside the calibration
//! an error; outside the infinite-lattice stable region an error naming the
//! instability (or, on request, a warning); in the finite-lattice band a
//! warning.
//!
//! | dimension / section | form | calibration | infinite lattice (Bloch) | finite lattices with free surfaces: warning above |
//! |---|---|---|---|---|
//! | 3D | paper (implemented kernel) | -0.5 < nu < 0.5 | stable on the whole range (mechanism as nu -> -0.5) | nu > 0.39 (thin plate 0.39, bar 0.40, cube 0.431) |
//! | 3D | variational | -0.5 < nu < 0.5 | stable on the whole range | nu > 0.39 (cube 0.445) |
//! | 3D | pairwise | -0.5 < nu < 0.5 | **error** above nu = 0.3182 | nu > 0.25 |
//! | plane strain | paper, variational | -1 < nu < 0.5 | stable on the whole range | nu > 0.455 |
//! | plane strain | pairwise | -1 < nu < 0.5 | **error** above nu = 1/3 | nu > 0.25 |
//! | plane stress | paper | -1 < nu < 0.5 | **error** below nu = -0.8777 | none found up to 0.499 |
//! | plane stress | variational | -1 < nu < 0.5 | stable on the whole range | none found up to 0.499 |
//! | plane stress | pairwise | -1 < nu < 0.5 | stable (long-wave moduli off by `\|1 - 3 nu\|/2`) | nu > 1/3 |
//!
//! The paper's form is also unstable on a thin ring (6x6 section, hole of
//! radius 1.6 a) even at nu = 0: holes in thin bodies need a check of their
//! own (`nlbm_core::stability::spectrum`).

use super::VerifyCase;
use crate::compare::{Bound, Gate, Tolerance};
use crate::context::Context;
use crate::error::Error;
use crate::io::Table;
use crate::stability::{ratio_figure, stem, sweep_table};
use nlbm_cases::solver::{Solved, Solver, SolverError};
use nlbm_cases::{Fidelity, Specimen};
use nlbm_core::analysis::affine_gradient;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;
use nlbm_core::stability::validity::PAIRWISE_3D_UPPER;
use nlbm_core::stability::{
    calibrate_checked, spectrum, threshold, BlochParams, FiniteParams, Policy, TangentialForm,
    Verdict,
};
use nlbm_core::strain::BondState;
use std::f64::consts::PI;

const PS: Section = Section::PlaneStress { thickness: 1e-3 };
const PE: Section = Section::PlaneStrain { thickness: 1e-3 };
const NOTES: &str = "model notes, Stability (Bloch-wave table)";

// ---- Gates -----------------------------------------------------------------
//
// quantity ({}: the run) | unit | reference (source) | tolerance | reason.

/// A yes/no outcome (1 yes): exact.
const fn yes(quantity: &'static str, source: &'static str) -> Gate {
    Gate {
        quantity,
        unit: "-",
        source,
        bound: Bound::Near {
            of: Some(1.0),
            tol: Tolerance::abs(0.0),
        },
        reason: "a yes/no: exact",
    }
}

/// The input check rejects exactly the points the Bloch analysis finds
/// unstable (the source names the rows: a count known at run time).
const CLASSIFICATION: Gate = Gate {
    quantity: "table rows where the input check (Policy::Reject) disagrees with the Bloch verdict",
    unit: "rows",
    source: "nlbm_core::stability::check_poisson_ratio",
    bound: Bound::Below(0.5),
    reason: "the classification must follow the analysis exactly at every tabulated point",
};
/// Tolerance of the thresholds' bisection, in nu [-].
const BISECTION_TOL: f64 = 1e-3;
/// Band on a bisected threshold [-]: the bisection's 1e-3 plus the
/// notes' rounding to 3 digits.
const THRESHOLD_BAND: Tolerance = Tolerance::abs(0.003);
/// The paper's form in plane stress is unstable below this nu.
const THRESHOLD_PAPER_PS: Gate = Gate {
    quantity: "threshold: paper form, plane stress (unstable below)",
    unit: "-",
    source: NOTES,
    bound: Bound::Near {
        of: Some(-0.878),
        tol: THRESHOLD_BAND,
    },
    reason: "bisection to 1e-3 plus the notes' rounding to 3 digits (measured -0.8777)",
};
/// The pairwise spring in 3D is unstable above this nu (the bound the
/// input check uses, 0.3182; the notes print 0.318).
const THRESHOLD_PAIRWISE_3D: Gate = Gate {
    quantity: "threshold: pairwise spring, 3D (unstable above)",
    unit: "-",
    source: "model notes 0.318; nlbm_core::stability::validity::PAIRWISE_3D_UPPER = 0.3182",
    bound: Bound::Near {
        of: Some(PAIRWISE_3D_UPPER),
        tol: THRESHOLD_BAND,
    },
    reason: "bisection to 1e-3 plus the notes' rounding to 3 digits (measured 0.3182)",
};
/// The pairwise spring in plane strain: a long-wave instability above 1/3.
const THRESHOLD_PAIRWISE_PE: Gate = Gate {
    quantity: "threshold: pairwise spring, plane strain (unstable above)",
    unit: "-",
    source: "model notes: ks < 0 above 1/3 gives a long-wave instability",
    bound: Bound::Near {
        of: Some(1.0 / 3.0),
        tol: THRESHOLD_BAND,
    },
    reason: "bisection to 1e-3; the long-wave threshold is 1/3 exactly",
};
/// The 3D mechanism at nu = -1/2: the minimum ratio near it against its
/// closed form.
const MECHANISM_3D: Gate = Gate {
    quantity: "3D variational min ratio at nu = -0.499 (mechanism at -0.5)",
    unit: "-",
    source: "2 (1 + 2 nu) / (3 pi^2 (1 + nu)(1 - 2 nu)) at q a = (pi, 0, 0): only kn2 acts",
    bound: Bound::Near {
        of: None,
        tol: Tolerance::rel(1e-6),
    },
    reason: "the minimum sits on a sampled zone-face point; round-off only (1e-6 leaves margin)",
};
/// A free 3D box has 6 rigid-body modes and nothing unstable up to nu =
/// 0.3 (notes: finite-lattice instability from nu ~ 0.39).
const RIGID_MODES: Gate = Gate {
    quantity: "{}: zero modes + unstable modes",
    unit: "modes",
    source: "6 rigid-body modes of a free 3D body (nlbm-core tests/stability.rs)",
    bound: Bound::Near {
        of: Some(6.0),
        tol: Tolerance::abs(0.0),
    },
    reason: "a count: exact",
};
/// A free cube at nu = 0.45 has an unstable surface mode (measured
/// threshold 0.431 for the paper's form, 0.445 for the variational).
const SURFACE_MODE: Gate = Gate {
    quantity: "{}: minus the unstable modes",
    unit: "modes",
    source: "free surfaces destabilise 3D cubes above nu ~ 0.43 (notes)",
    bound: Bound::Below(-0.5),
    reason: "at least one unstable surface mode expected above the measured 0.431/0.445",
};
/// The small bars' apparent nu and E against uniaxial stress, per section
/// (3D, plane stress, plane strain): `(nu band [-], relative E band [-])`.
/// 3D bar 12x6x6: the free-surface bias of nu is first order, ~0.47/n
/// (poisson-block) -> 0.039 at n = 12; measured 0.034 at nu = 0.4. E is
/// 10-20 % low on so small a bar (surface layer), 20 % at nu = 0.4. 2D
/// 24x12: plane stress nu within 0.003, E within 6 % (measured); plane
/// strain reads the in-plane nu' = nu/(1-nu), E' = E/(1-nu^2), E' 11 %
/// high at nu = 0.45 (near the finite threshold 0.455).
const BAR_BANDS: [(Section, f64, f64, f64); 3] = [
    (Section::Solid, 3.0, 0.045, 0.25),
    (PS, 1.0, 0.01, 0.08),
    (PE, 2.0, 0.02, 0.15),
];

/// The gate of an apparent modulus of a small bar: `quantity` against
/// `source`, within `tol`.
const fn bar_gate(
    quantity: &'static str,
    source: &'static str,
    tol: Tolerance,
    reason: &'static str,
) -> Gate {
    Gate {
        quantity,
        unit: "-",
        source,
        bound: Bound::Near { of: None, tol },
        reason,
    }
}

const fn apparent_nu(band: f64) -> Gate {
    bar_gate(
        "{}: apparent nu",
        "uniaxial stress (plane strain: in-plane nu/(1-nu))",
        Tolerance::abs(band),
        "first-order free-surface bias of a small bar (table comment in the source)",
    )
}

const fn apparent_e(band: f64) -> Gate {
    bar_gate(
        "{}: apparent E / E",
        "uniaxial stress (plane strain: 1/(1-nu^2))",
        Tolerance::rel(band),
        "surface layer of a small bar (table comment in the source)",
    )
}

/// A bar that does not converge stops with an error the input check
/// warned of.
const PREDICTED_ERROR: Gate = yes(
    "{}: stopped with an error the input check predicted",
    "nlbm_core::stability::check_poisson_ratio warning + SolveError message",
);
/// Scale invariance, E 1e3..1e12 Pa and spacing 1e-6..1 m.
const SCALE: Gate = Gate {
    quantity: "scale: max |u E/(sigma L) - reference| / max |reference|, E 1e3..1e12 Pa, spacing 1e-6..1 m",
    unit: "-",
    source: "exact scale invariance of the model (every stiffness is E times a power of the spacing)",
    bound: Bound::Below(1e-12),
    reason: "direct LU solve: only the rounding of the scaled products differs, ~cond(K) eps ~ 1e-14",
};
/// Few particles across a section: a finite result or a message.
const ENDS_CLEANLY: Gate = yes(
    "{}: ends cleanly (finite result or an error message)",
    "never NaN, never a hang (step limit 20000)",
);
/// One increment of 100 breaking displacements.
const HUGE_INCREMENT: Gate = yes(
    "loading: huge increment ends broken or solver-failed within 2 increments, finite",
    "Stop::Separated, Stop::Fractured or Stop::SolverFailed with bonds broken",
);
/// A load that does not move.
const ZERO_LOAD: Gate = yes(
    "loading: zero load is refused with a message",
    "LoadingError::NoLoading",
);
/// Reversal to the opposite displacement: linear, nothing broken.
const REVERSAL: Gate = Gate {
    quantity: "loading reversal: grip force at -delta/2 over that at +delta/2",
    unit: "-",
    source: "linear elasticity, nothing broken (compressed bonds hold)",
    bound: Bound::Near {
        of: Some(-1.0),
        tol: Tolerance::abs(1e-4),
    },
    reason:
        "relaxation tolerance 1e-7 of the force scale, amplified by the conditioning of a 16x6 bar",
};
/// Both runs of the reversal complete.
const REVERSAL_COMPLETES: Gate = yes(
    "loading reversal: both runs complete with finite histories",
    "Stop::Completed",
);
/// A fully broken specimen has no load path.
const NO_LOAD_PATH: Gate = yes(
    "loading: a fully broken specimen stops as separated at increment 1",
    "Stop::Separated (no load path)",
);

// ---- Runs, measurements, checks, figures ------------------------------------

/// The `stability` case.
pub struct StabilityExtremes;

impl VerifyCase for StabilityExtremes {
    fn name(&self) -> &'static str {
        "stability"
    }

    fn title(&self) -> &'static str {
        "Numerical stability at the extremes"
    }

    fn paper(&self) -> &'static str {
        "Section 2 (calibration, Eqs. 12, 16, 17); model notes, Stability and Solver"
    }

    fn run(&self, ctx: &mut Context) -> Result<(), Error> {
        bloch_table(ctx)?;
        thresholds(ctx)?;
        finite_spectra(ctx)?;
        poisson_extremes(ctx)?;
        scale_extremes(ctx)?;
        resolution_extremes(ctx)?;
        loading_extremes(ctx)?;
        Ok(())
    }
}

fn nu_grid(section: Section, f: Fidelity) -> Vec<f64> {
    match (section, f) {
        (Section::Solid, Fidelity::Quick) => {
            vec![-0.499, -0.45, -0.3, 0.0, 0.2, 0.3, 0.33, 0.4, 0.45, 0.49]
        }
        (Section::Solid, _) => (0..=20).map(|k| -0.49 + 0.049 * k as f64).collect(),
        (_, Fidelity::Quick) => vec![
            -0.99, -0.95, -0.9, -0.85, -0.5, 0.0, 0.2, 0.3, 0.34, 0.4, 0.45, 0.49,
        ],
        (_, _) => (0..=30).map(|k| -0.99 + 0.0493 * k as f64).collect(),
    }
}

/// The Bloch table (3 sections x 3 forms x nu) and the classification of
/// every row.
fn bloch_table(ctx: &mut Context) -> Result<(), Error> {
    let p = BlochParams::default();
    let mut disagree = 0usize;
    let mut rows = 0usize;
    for section in [Section::Solid, PE, PS] {
        let nus = nu_grid(section, ctx.fidelity);
        let mut files = Vec::new();
        for form in TangentialForm::ALL {
            let (t, points) = sweep_table(section, &Default::default(), form, &nus, &p)?;
            for pt in &points {
                rows += 1;
                if !classified(ctx, section, form, pt.nu, pt.verdict) {
                    disagree += 1;
                }
            }
            ctx.table(&t)?;
            files.push((format!("stability/{}.csv", t.name), format!("{form} form")));
        }
        ctx.figure(ratio_figure(
            &format!("stability/bloch_{}.png", stem(section)),
            &format!(
                "Bloch-wave stability of the infinite lattice, {}",
                section.name()
            ),
            &files,
        ));
    }
    let source = format!("nlbm_core::stability::check_poisson_ratio over {rows} rows");
    ctx.check(CLASSIFICATION.check("", disagree as f64).sourced(&source));
    Ok(())
}

/// Whether the input check rejects (Policy::Reject) exactly the points the
/// analysis finds unstable at this row; a disagreement is noted.
fn classified(
    ctx: &mut Context,
    section: Section,
    form: TangentialForm,
    nu: f64,
    verdict: Verdict,
) -> bool {
    let ok = match section {
        Section::Solid => {
            nlbm_core::stability::check_poisson_ratio::<3>(section, form, nu, Policy::Reject)
        }
        _ => nlbm_core::stability::check_poisson_ratio::<2>(section, form, nu, Policy::Reject),
    }
    .is_ok();
    let agrees = ok == (verdict == Verdict::Stable);
    if !agrees {
        ctx.note(format!(
            "classification disagrees with the analysis: {} {} nu = {}: {} but {}",
            section.name(),
            form,
            nu,
            verdict,
            if ok { "accepted" } else { "rejected" }
        ));
    }
    agrees
}

/// Thresholds by bisection, to [`BISECTION_TOL`] in nu, and the 3D
/// mechanism at -1/2.
fn thresholds(ctx: &mut Context) -> Result<(), Error> {
    let p = BlochParams::default();
    let tol = BISECTION_TOL;
    let t_ps = threshold::<2>(PS, TangentialForm::Paper, -0.85, -0.90, tol, &p)?;
    ctx.check(THRESHOLD_PAPER_PS.check("", t_ps));
    let solid = Section::Solid;
    let t_3p = threshold::<3>(solid, TangentialForm::Pairwise, 0.30, 0.34, tol, &p)?;
    ctx.check(THRESHOLD_PAIRWISE_3D.check("", t_3p));
    let t_pe = threshold::<2>(PE, TangentialForm::Pairwise, 0.30, 0.34, tol, &p)?;
    ctx.check(THRESHOLD_PAIRWISE_PE.check("", t_pe));
    // the 3D mechanism at -0.5: the minimum is 2(1+2nu)/(3 pi^2 (1+nu)(1-2nu))
    // at q a = (pi, 0, 0), which vanishes at -0.5
    let nu = -0.499;
    let r = nlbm_core::stability::bloch::<3>(solid, nu, TangentialForm::Variational, &p)?;
    let exact = 2.0 * (1.0 + 2.0 * nu) / (3.0 * PI * PI * (1.0 + nu) * (1.0 - 2.0 * nu));
    ctx.check(MECHANISM_3D.check_against("", r.min_ratio, exact));
    ctx.note(format!(
        "Bloch thresholds (bisection to 1e-3): paper plane stress {t_ps:.4}, pairwise 3D \
         {t_3p:.4}, pairwise plane strain {t_pe:.4}; 3D min ratio at nu = -0.499: {:.3e} \
         (exact {exact:.3e}), at q a = ({:.2}, {:.2}, {:.2}) pi",
        r.min_ratio,
        r.q_min[0] / PI,
        r.q_min[1] / PI,
        r.q_min[2] / PI
    ));
    Ok(())
}

fn unit_model<const D: usize>(
    spec: &LatticeSpec<D>,
    section: Section,
    nu: f64,
) -> Result<Model<D>, Error>
where
    Dim<D>: Space<D>,
{
    let el = Elastic {
        youngs_modulus: 1.0,
        poisson_ratio: nu,
        density: 1.0,
    };
    let (k, _) = calibrate_checked::<D>(
        &el,
        section,
        spec.spacing,
        BondModel::Nlbm,
        None,
        TangentialForm::Paper,
        Policy::Warn,
    )?;
    Ok(Model::new(Lattice::new(spec)?, k))
}

/// The small 3D lattices of the finite spectra: name, lattice, edge crack.
fn spectra_lattices() -> [(&'static str, LatticeSpec<3>, bool); 4] {
    [
        ("cube 5x5x5", LatticeSpec::boxed(1.0, [5, 5, 5]), false),
        ("plate 8x8x2", LatticeSpec::boxed(1.0, [8, 8, 2]), false),
        (
            "block 7x7x3 with a hole (radius 1.5)",
            LatticeSpec::boxed(1.0, [7, 7, 3]).remove(Shape::Ball {
                center: [3.0, 3.0, 1.0],
                radius: 1.5,
            }),
            false,
        ),
        (
            "block 6x5x4 with an edge crack",
            LatticeSpec::boxed(1.0, [6, 5, 4]),
            true,
        ),
    ]
}

/// Spectra of a free cube, a thin plate, a block with a hole and one with
/// an edge crack (3D, spacing 1, E = 1).
fn finite_spectra(ctx: &mut Context) -> Result<(), Error> {
    let forms: &[TangentialForm] = match ctx.fidelity {
        Fidelity::Quick => &[TangentialForm::Paper],
        _ => &[TangentialForm::Paper, TangentialForm::Variational],
    };
    for &form in forms {
        let mut t = Table::new(
            &format!("finite_{}", form.name()),
            &[
                "lattice",
                "nu",
                "dofs",
                "zero_modes",
                "unstable_modes",
                "smallest_nonzero_a2_over_E",
            ],
        );
        for (li, (name, spec, cracked)) in spectra_lattices().iter().enumerate() {
            let mut line = Vec::new();
            for nu in [0.0, 0.2, 0.3, 0.4, 0.45] {
                let m = unit_model(spec, Section::Solid, nu)?;
                let mut b = BondState::new(&m.lattice);
                if *cracked {
                    edge_crack(&m, &mut b);
                }
                let s = spectrum(&m, &b, form, 1.0, &FiniteParams::default())?;
                t.push(vec![
                    li as f64,
                    nu,
                    s.dofs as f64,
                    s.zero_modes as f64,
                    s.negative_modes as f64,
                    s.smallest_nonzero,
                ]);
                line.push(format!(
                    "nu {nu}: {} zero, {} unstable, {:.3e}",
                    s.zero_modes, s.negative_modes, s.smallest_nonzero
                ));
                let run = format!("{form} {name}, nu = {nu}");
                if nu <= 0.3 && li < 2 {
                    // free boxes: 6 rigid-body modes, nothing unstable
                    let modes = (s.zero_modes + s.negative_modes) as f64;
                    ctx.check(RIGID_MODES.check(&run, modes));
                }
                if nu == 0.45 && li == 0 {
                    ctx.check(SURFACE_MODE.check(&run, -(s.negative_modes as f64)));
                }
            }
            ctx.note(format!("finite {form}, {name}: {}", line.join("; ")));
        }
        ctx.table(&t)?;
    }
    Ok(())
}

/// Breaks the bonds crossing x = 2.5 below y = 2.5.
fn edge_crack<const D: usize>(m: &Model<D>, b: &mut BondState<D>)
where
    Dim<D>: Space<D>,
{
    let lat = &m.lattice;
    for i in 0..m.len() {
        for k in 0..Dim::<D>::STENCIL.len() {
            if b.is_intact(i, k) {
                let (xi, xj) = (lat.position(i), lat.position(lat.partner(i, k)));
                if (xi[0] - 2.5) * (xj[0] - 2.5) < 0.0 && xi[1].max(xj[1]) < 2.5 {
                    b.break_bond(lat, i, k);
                }
            }
        }
    }
}

/// The uniaxial bar of nlbm-core's tests: traction on x_max, roller on
/// x_min, pins against the lateral rigid motions.
fn uniaxial_bc<const D: usize>(lat: &Lattice<D>, sigma: f64) -> Result<Boundary<D>, Error>
where
    Dim<D>: Space<D>,
{
    let a = lat.spacing();
    let ext: [f64; D] = std::array::from_fn(|d| lat.counts()[d] as f64 * a);
    let mut bc = Boundary::new(lat);
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0])?;
    let mut t = [0.0; D];
    t[0] = sigma;
    bc.traction(lat, Face::max(0), t)?;
    let mid: [f64; D] = std::array::from_fn(|d| if d == 0 { 0.0 } else { ext[d] / 2.0 });
    let lateral: Vec<usize> = (1..D).collect();
    bc.fix(lat, &Selection::Nearest(mid), &lateral)?;
    if D == 3 {
        let mut p = mid;
        p[2] = ext[2];
        bc.fix(lat, &Selection::Nearest(p), &[1])?;
    }
    Ok(bc)
}

/// Apparent `(E, nu)` of the central half.
fn apparent<const D: usize>(
    lat: &Lattice<D>,
    u: &[Vector<D>],
    sigma: f64,
) -> Result<(f64, f64), Error>
where
    Dim<D>: Space<D>,
{
    let a = lat.spacing();
    let ext: [f64; D] = std::array::from_fn(|d| lat.counts()[d] as f64 * a);
    let region = Selection::Box {
        min: std::array::from_fn(|d| 0.25 * ext[d]),
        max: std::array::from_fn(|d| 0.75 * ext[d]),
    };
    let g = affine_gradient(lat, u, &region)?;
    if !(g[0][0].is_finite() && g[0][0] > 0.0) {
        return Err(Error::NoModulus {
            counts: lat.counts().to_vec(),
            strain: g[0][0],
        });
    }
    let lat_strain: f64 = (1..D).map(|d| g[d][d]).sum::<f64>() / (D - 1) as f64;
    Ok((sigma / g[0][0], -lat_strain / g[0][0]))
}

fn adr_params() -> AdrParams {
    AdrParams {
        tolerance: 1e-8,
        // the slowest converging run needs ~2200 steps (plane strain, nu =
        // 0.45): a tenfold margin, and a bound on every run's time
        max_steps: 20_000,
        ..AdrParams::default()
    }
}

/// A small uniaxial bar of spacing 1 mm, E = 200 GPa, relaxed under 200
/// MPa, as a specimen; `Err` when the model refuses the input.
fn bar<const D: usize>(
    counts: [usize; D],
    section: Section,
    nu: f64,
    checked: bool,
) -> Result<(Specimen<D>, bool), Error>
where
    Dim<D>: Space<D>,
{
    let (a, sigma) = (1e-3, 200e6);
    let el = Elastic {
        youngs_modulus: 200e9,
        poisson_ratio: nu,
        density: 7850.0,
    };
    let (k, warned) = if checked {
        let (k, assess) = calibrate_checked::<D>(
            &el,
            section,
            a,
            BondModel::Nlbm,
            None,
            TangentialForm::Paper,
            Policy::Warn,
        )?;
        (k, !assess.is_clean())
    } else {
        (calibrate::<D>(&el, section, a, BondModel::Nlbm)?, false)
    };
    let m = Model::new(Lattice::new(&LatticeSpec::boxed(a, counts))?, k);
    let bc = uniaxial_bc(&m.lattice, sigma)?;
    Ok((Specimen::elastic(m, bc, el, section), warned))
}

/// Stress on the bars' x_max face [Pa].
const BAR_STRESS: f64 = 200e6;

struct PoissonRun {
    converged: bool,
    iterations: usize,
    e_app: f64,
    nu_app: f64,
    error: String,
    warned: bool,
}

fn poisson_run<const D: usize>(
    ctx: &mut Context,
    counts: [usize; D],
    section: Section,
    nu: f64,
) -> Result<PoissonRun, Error>
where
    Dim<D>: Space<D>,
{
    let (mut sp, warned) = bar(counts, section, nu, true)?;
    let r = ctx.run(
        &format!("{} bar nu={nu}", section.name()),
        &mut sp,
        &Solver::Relaxation(adr_params()),
    );
    Ok(match r {
        Ok(info) => {
            let (ea, na) = apparent(&sp.model.lattice, &sp.state.u, BAR_STRESS)?;
            PoissonRun {
                converged: true,
                iterations: info.iterations,
                e_app: ea / sp.elastic.youngs_modulus,
                nu_app: na,
                error: String::new(),
                warned,
            }
        }
        Err(err) => {
            let steps = match &err {
                SolverError::Solve(SolveError::Diverged { step, .. }) => *step,
                SolverError::Solve(SolveError::NoConvergence { steps, .. }) => *steps,
                _ => 0,
            };
            PoissonRun {
                converged: false,
                iterations: steps,
                e_app: f64::NAN,
                nu_app: f64::NAN,
                error: err.to_string(),
                warned,
            }
        }
    })
}

/// Poisson's ratio at the edges, 3D and both 2D modes.
fn poisson_extremes(ctx: &mut Context) -> Result<(), Error> {
    let nus = [-0.45, 0.0, 0.24, 0.25, 0.26, 0.33, 0.34, 0.45, 0.49, 0.499];
    let mut t = Table::new(
        "extremes_poisson",
        &[
            "section",
            "nu",
            "converged",
            "iterations",
            "E_apparent_over_E",
            "nu_apparent",
            "nu_expected",
            "warned",
        ],
    );
    let mut iters: Vec<(f64, f64, usize)> = Vec::new();
    for (section, code, tol_nu, tol_e) in BAR_BANDS {
        for nu in nus {
            let r = match section {
                Section::Solid => poisson_run::<3>(ctx, [12, 6, 6], section, nu)?,
                _ => poisson_run::<2>(ctx, [24, 12], section, nu)?,
            };
            let (e_exp, nu_exp) = match section {
                Section::PlaneStrain { .. } => (1.0 / (1.0 - nu * nu), nu / (1.0 - nu)),
                _ => (1.0, nu),
            };
            t.push(vec![
                code,
                nu,
                f64::from(u8::from(r.converged)),
                r.iterations as f64,
                r.e_app,
                r.nu_app,
                nu_exp,
                f64::from(u8::from(r.warned)),
            ]);
            let run = format!("{} nu = {nu}", section.name());
            if r.converged {
                iters.push((code, nu, r.iterations));
                ctx.check(apparent_nu(tol_nu).check_against(&run, r.nu_app, nu_exp));
                ctx.check(apparent_e(tol_e).check_against(&run, r.e_app, e_exp));
            } else {
                // an error is right only when the input check warned of it
                // and the message says why
                let says = r.error.contains("unstable") || r.error.contains("diverged");
                ctx.check(PREDICTED_ERROR.check(&run, f64::from(u8::from(r.warned && says))));
                ctx.note(format!("{run}: {} (after {} steps)", r.error, r.iterations));
            }
        }
    }
    ctx.table(&t)?;
    iteration_fits(ctx, &iters);
    Ok(())
}

/// ADR iterations against nu: the fit `log(it) = c - p log(1 - 2 nu)` over
/// nu >= 0 per section, as notes, and their figure.
fn iteration_fits(ctx: &mut Context, iters: &[(f64, f64, usize)]) {
    for (code, name) in [(3.0, "3D"), (1.0, "plane stress"), (2.0, "plane strain")] {
        let pts: Vec<(f64, f64)> = iters
            .iter()
            .filter(|x| x.0 == code && x.1 >= 0.0)
            .map(|x| ((1.0 - 2.0 * x.1).ln(), (x.2 as f64).ln()))
            .collect();
        let list: Vec<String> = iters
            .iter()
            .filter(|x| x.0 == code)
            .map(|x| format!("{}: {}", x.1, x.2))
            .collect();
        let n = pts.len() as f64;
        let p = if pts.len() >= 2 {
            let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
            let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
            -pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
                / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>()
        } else {
            f64::NAN
        };
        ctx.note(format!("ADR iterations against nu, {name} (converged runs): {}; fit it ~ (1 - 2 nu)^-p over nu >= 0: p = {p:.3}", list.join(", ")));
    }
    ctx.figure(crate::plot::Figure::Lines {
        file: "stability/iterations.png".into(),
        title: "ADR iterations against Poisson's ratio (small bars, tolerance 1e-8)".into(),
        x_label: "Poisson's ratio nu [-]".into(),
        y_label: "iterations [-]".into(),
        log_x: false,
        log_y: false,
        series: vec![crate::plot::Series {
            table: "stability/extremes_poisson.csv".into(),
            x: "nu".into(),
            y: "iterations".into(),
            label: "all sections (diverged: step of detection)".into(),
            style: crate::plot::Style::Points,
        }],
    });
}

/// `u E / (sigma L)` of the whole field, solved directly.
fn scaled_field(e: f64, a: f64) -> Result<Vec<[f64; 3]>, Error> {
    let el = Elastic {
        youngs_modulus: e,
        poisson_ratio: 0.2,
        density: 1000.0,
    };
    let k = calibrate::<3>(&el, Section::Solid, a, BondModel::Nlbm)?;
    let m = Model::new(Lattice::new(&LatticeSpec::boxed(a, [8, 4, 4]))?, k);
    let sigma = 1e-3 * e;
    let bc = uniaxial_bc(&m.lattice, sigma)?;
    let mut s = State::new(&m);
    nlbm_core::solver::direct::solve(&m, &bc, &mut s)?;
    let l = 8.0 * a;
    Ok(s.u
        .iter()
        .map(|u| std::array::from_fn(|d| u[d] * e / (sigma * l)))
        .collect())
}

/// The same nondimensional scene from E = 1e3 to 1e12 Pa, spacing 1e-6 to 1 m.
fn scale_extremes(ctx: &mut Context) -> Result<(), Error> {
    let reference = scaled_field(200e9, 1e-3)?;
    let mut t = Table::new("extremes_scale", &["E_Pa", "spacing_m", "max_rel_diff"]);
    let mut worst = 0.0f64;
    let umax = reference
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    for e in [1e3, 1e12] {
        for a in [1e-6, 1.0] {
            let f = scaled_field(e, a)?;
            let d = f
                .iter()
                .zip(&reference)
                .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
                .fold(0.0f64, f64::max)
                / umax;
            worst = worst.max(d);
            t.push(vec![e, a, d]);
        }
    }
    ctx.table(&t)?;
    ctx.check(SCALE.check("", worst));
    ctx.note(format!(
        "scale invariance (direct solve, 8x4x4, nu = 0.2): worst relative difference {worst:.2e}"
    ));
    Ok(())
}

/// Few particles across a section, one particle, a line.
fn resolution_extremes(ctx: &mut Context) -> Result<(), Error> {
    let mut t = Table::new(
        "extremes_resolution",
        &[
            "dim",
            "nx",
            "ny",
            "nz",
            "clean",
            "converged",
            "iterations",
            "E_apparent_over_E",
        ],
    );
    let shapes3: [[usize; 3]; 4] = [[10, 2, 2], [10, 3, 3], [1, 1, 1], [10, 1, 1]];
    let shapes2: [[usize; 2]; 3] = [[10, 2], [1, 1], [10, 1]];
    for c in shapes3 {
        let o = resolution_run::<3>(ctx, c);
        t.push(vec![
            3.0,
            c[0] as f64,
            c[1] as f64,
            c[2] as f64,
            o.0,
            o.1,
            o.2,
            o.3,
        ]);
    }
    for c in shapes2 {
        let o = resolution_run::<2>(ctx, c);
        t.push(vec![2.0, c[0] as f64, c[1] as f64, 1.0, o.0, o.1, o.2, o.3]);
    }
    ctx.table(&t)
}

/// `(clean, converged, iterations, E/E)` of one resolution run: a bar that
/// the model refuses or that gives no modulus is clean when it says why.
fn resolution_run<const D: usize>(ctx: &mut Context, counts: [usize; D]) -> (f64, f64, f64, f64)
where
    Dim<D>: Space<D>,
{
    let section = if D == 3 { Section::Solid } else { PS };
    let label = format!("resolution {D}D {counts:?}");
    let outcome: Result<(Solved<D>, Result<f64, Error>, bool), Error> = (|| {
        let (mut sp, _) = bar(counts, section, 0.2, false)?;
        let info = ctx.run(&label, &mut sp, &Solver::Relaxation(adr_params()))?;
        let finite = sp.state.u.iter().flatten().all(|x| x.is_finite());
        let e = sp.elastic.youngs_modulus;
        let ea = apparent(&sp.model.lattice, &sp.state.u, BAR_STRESS).map(|x| x.0 / e);
        Ok((info, ea, finite))
    })();
    let (clean, row, text) = match &outcome {
        // a finite modulus, or a message saying why there is none
        Ok((info, ea, finite)) => (
            *finite
                && info.residual.is_finite()
                && ea
                    .as_ref()
                    .map(|x| x.is_finite())
                    .unwrap_or_else(|m| !m.to_string().is_empty()),
            (
                1.0,
                info.iterations as f64,
                ea.as_ref().copied().unwrap_or(f64::NAN),
            ),
            match ea {
                Ok(x) => format!("converged in {} steps, E/E = {x:.4}", info.iterations),
                Err(m) => format!("converged in {} steps; {m}", info.iterations),
            },
        ),
        Err(m) => (
            !m.to_string().is_empty(),
            (0.0, f64::NAN, f64::NAN),
            format!("error: {m}"),
        ),
    };
    ctx.check(ENDS_CLEANLY.check(&label, f64::from(u8::from(clean))));
    ctx.note(format!("{label}: {text}"));
    (f64::from(u8::from(clean)), row.0, row.1, row.2)
}

fn finite_history<const D: usize>(r: &LoadingReport<D>) -> bool {
    r.history.iter().all(|h| {
        [
            h.displacement,
            h.reaction,
            h.stored_energy,
            h.dissipated_energy,
            h.residual,
        ]
        .iter()
        .all(|x| x.is_finite())
    })
}

/// A 2D bar driven on x_max at `rate` [m/increment] (value `start`), with
/// a failure criterion of Gc = 100 J/m^2.
fn loading_bar(start: f64, rate: f64) -> Result<Specimen<2>, Error> {
    let a = 1e-3;
    let el = Elastic {
        youngs_modulus: 200e9,
        poisson_ratio: 0.2,
        density: 7850.0,
    };
    let k = calibrate::<2>(&el, PS, a, BondModel::Nlbm)?;
    let m = Model::new(Lattice::new(&LatticeSpec::boxed(a, [16, 6]))?, k);
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0])?;
    bc.fix(lat, &Selection::Nearest([0.0, 3e-3]), &[1])?;
    bc.prescribe(lat, &Selection::Face(Face::max(0)), 0, start, rate)?;
    let mut sp = Specimen::elastic(m, bc, el, PS);
    sp.failure = Some(Failure::from_fracture_energy::<2>(100.0, PS, a)?);
    Ok(sp)
}

/// The loading runs of the extremes: quasi-static, 20 increments, a tight
/// relaxation, no post-peak stop.
fn extremes_loading(increments: usize) -> Solver {
    Solver::Loading(LoadingParams {
        scheme: SchemeParams::QuasiStatic(Equilibrium::Relaxation(AdrParams {
            tolerance: 1e-7,
            max_steps: 20_000,
            ..AdrParams::default()
        })),
        increments,
        drop_fraction: 0.0,
        ..LoadingParams::default()
    })
}

/// Loading at the edges: one huge increment, zero load, reversal, no load path.
fn loading_extremes(ctx: &mut Context) -> Result<(), Error> {
    // breaking strain of an axis bond: kn1 (a eps)^2 / 2 = w0
    let probe = loading_bar(0.0, 0.0)?;
    let w0 = probe.failure.map_or(f64::NAN, |f| f.critical_energy);
    let eps_c = (2.0 * w0 / (probe.model.stiffness.kn1 * 1e-6)).sqrt();
    let delta_c = eps_c * 15e-3;
    huge_increment(ctx, delta_c)?;
    zero_load(ctx)?;
    reversal(ctx, delta_c)?;
    no_load_path(ctx, delta_c)
}

/// An increment of 100 breaking displacements. Measured: the first
/// relaxation after the mass breakage does not converge (residual ~0.12
/// after 20000 steps: loose fragments), so the run ends as SolverFailed
/// with its message: a clear status. The check accepts a broken or
/// solver-failed end within 2 increments, never Completed (which would be
/// a plausible wrong answer).
fn huge_increment(ctx: &mut Context, delta_c: f64) -> Result<(), Error> {
    let mut sp = loading_bar(0.0, 100.0 * delta_c)?;
    let r = extremes_loading(20).solve(&mut sp)?.into_report()?;
    let ok = matches!(
        r.stop,
        Stop::Separated | Stop::Fractured { .. } | Stop::SolverFailed(_)
    ) && r.increments <= 2
        && !r.breakages.is_empty()
        && finite_history(&r)
        && sp.state.u.iter().flatten().all(|x| x.is_finite());
    ctx.note(format!("loading, one increment of 100 breaking displacements: {:?} after {} increment(s), {} bonds broken", r.stop, r.increments, r.breakages.len()));
    ctx.check(HUGE_INCREMENT.check("", f64::from(u8::from(ok))));
    Ok(())
}

/// Zero load: refused with a message.
fn zero_load(ctx: &mut Context) -> Result<(), Error> {
    let mut sp = loading_bar(0.0, 0.0)?;
    let msg = extremes_loading(20)
        .solve(&mut sp)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    ctx.note(format!("loading, zero rate: {msg}"));
    ctx.check(ZERO_LOAD.check("", f64::from(u8::from(msg.contains("nonzero rate")))));
    Ok(())
}

/// Reversal: to delta_c / 2 in 2 increments, then back to -delta_c / 2.
fn reversal(ctx: &mut Context, delta_c: f64) -> Result<(), Error> {
    let rate = 0.25 * delta_c;
    let mut sp = loading_bar(0.0, rate)?;
    let up = extremes_loading(2).solve(&mut sp)?.into_report()?;
    sp.bc = loading_bar(2.0 * rate, -rate)?.bc;
    let down = extremes_loading(4).solve(&mut sp)?.into_report()?;
    let r_up = up.history.last().map(|h| h.reaction).unwrap_or(f64::NAN);
    // the reversed run projects on its own (negative) rate: R > 0 means the
    // body resists compression; the force on the grip is -R
    let r_down = down.history.last().map(|h| -h.reaction).unwrap_or(f64::NAN);
    ctx.note(format!("loading reversal: R = {r_up:.4e} N at +delta_c/2, grip force {r_down:.4e} N at -delta_c/2; stops {:?}, {:?}; broken {}", up.stop, down.stop, down.breakages.len()));
    ctx.check(REVERSAL.check("", r_down / r_up));
    let complete = up.stop == Stop::Completed
        && down.stop == Stop::Completed
        && finite_history(&up)
        && finite_history(&down);
    ctx.check(REVERSAL_COMPLETES.check("", f64::from(u8::from(complete))));
    Ok(())
}

/// A fully broken specimen: no load path.
fn no_load_path(ctx: &mut Context, delta_c: f64) -> Result<(), Error> {
    let mut sp = loading_bar(0.0, 0.25 * delta_c)?;
    for i in 0..sp.model.len() {
        for k in 0..Dim::<2>::STENCIL.len() {
            if sp.state.bonds.is_intact(i, k) {
                sp.state.bonds.break_bond(&sp.model.lattice, i, k);
            }
        }
    }
    let r = extremes_loading(20).solve(&mut sp)?.into_report()?;
    ctx.note(format!(
        "loading, fully broken specimen: {:?} at increment {}",
        r.stop, r.increments
    ));
    let ok = r.stop == Stop::Separated && r.increments == 1 && finite_history(&r);
    ctx.check(NO_LOAD_PATH.check("", f64::from(u8::from(ok))));
    Ok(())
}
