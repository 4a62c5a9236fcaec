//! Numerical stability at the extremes (issue 7): the Bloch-wave table of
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
use crate::compare::{Check, Tolerance};
use crate::io::Table;
use crate::run::Context;
use crate::stability::{ratio_figure, stem, sweep_table};
use nlbm_cases::Fidelity;
use nlbm_core::analysis::affine_gradient;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;
use nlbm_core::stability::{
    calibrate_checked, spectrum, threshold, BlochParams, FiniteParams, Policy, TangentialForm,
    Verdict,
};
use nlbm_core::strain::BondState;
use std::f64::consts::PI;

const PS: Section = Section::PlaneStress { thickness: 1e-3 };
const PE: Section = Section::PlaneStrain { thickness: 1e-3 };
const NOTES: &str = "model notes, Stability (Bloch-wave table)";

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

    fn run(&self, ctx: &mut Context) -> Result<(), String> {
        bloch_table(ctx)?;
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

/// The Bloch table (3 sections x 3 forms x nu), thresholds by bisection,
/// the classification of every row.
fn bloch_table(ctx: &mut Context) -> Result<(), String> {
    let p = BlochParams::default();
    let mut disagree = 0usize;
    let mut rows = 0usize;
    for section in [Section::Solid, PE, PS] {
        let nus = nu_grid(section, ctx.fidelity);
        let mut files = Vec::new();
        for form in TangentialForm::ALL {
            let (t, points) = sweep_table(section, form, &nus, &p).map_err(|e| e.to_string())?;
            for pt in &points {
                rows += 1;
                // the input check rejects (Policy::Reject) exactly the
                // points the analysis finds unstable
                let ok = match section {
                    Section::Solid => nlbm_core::stability::check_poisson_ratio::<3>(
                        section,
                        form,
                        pt.nu,
                        Policy::Reject,
                    ),
                    _ => nlbm_core::stability::check_poisson_ratio::<2>(
                        section,
                        form,
                        pt.nu,
                        Policy::Reject,
                    ),
                }
                .is_ok();
                if ok != (pt.verdict == Verdict::Stable) {
                    disagree += 1;
                    ctx.note(format!(
                        "classification disagrees with the analysis: {} {} nu = {}: {} but {}",
                        section.name(),
                        form,
                        pt.nu,
                        pt.verdict,
                        if ok { "accepted" } else { "rejected" }
                    ));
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
    ctx.check(Check::below(
        "table rows where the input check (Policy::Reject) disagrees with the Bloch verdict",
        "rows",
        disagree as f64,
        0.5,
        &format!("nlbm_core::stability::check_poisson_ratio over {rows} rows"),
        "the classification must follow the analysis exactly at every tabulated point",
    ));
    // thresholds by bisection, to 1e-3 in nu
    let tol = 1e-3;
    let err = |e: nlbm_core::stability::StabilityError| e.to_string();
    let t_ps = threshold::<2>(PS, TangentialForm::Paper, -0.85, -0.90, tol, &p).map_err(err)?;
    ctx.check(Check::near(
        "threshold: paper form, plane stress (unstable below)",
        "-",
        t_ps,
        -0.878,
        NOTES,
        Tolerance::abs(0.003),
        "bisection to 1e-3 plus the notes' rounding to 3 digits (measured -0.8777)",
    ));
    let t_3p = threshold::<3>(
        Section::Solid,
        TangentialForm::Pairwise,
        0.30,
        0.34,
        tol,
        &p,
    )
    .map_err(err)?;
    ctx.check(Check::near(
        "threshold: pairwise spring, 3D (unstable above)",
        "-",
        t_3p,
        // the bound the input check uses (0.3182); the notes print 0.318
        nlbm_core::stability::validity::PAIRWISE_3D_UPPER,
        "model notes 0.318; nlbm_core::stability::validity::PAIRWISE_3D_UPPER = 0.3182",
        Tolerance::abs(0.003),
        "bisection to 1e-3 plus the notes' rounding to 3 digits (measured 0.3182)",
    ));
    let t_pe = threshold::<2>(PE, TangentialForm::Pairwise, 0.30, 0.34, tol, &p).map_err(err)?;
    ctx.check(Check::near(
        "threshold: pairwise spring, plane strain (unstable above)",
        "-",
        t_pe,
        1.0 / 3.0,
        "model notes: ks < 0 above 1/3 gives a long-wave instability",
        Tolerance::abs(0.003),
        "bisection to 1e-3; the long-wave threshold is 1/3 exactly",
    ));
    // the 3D mechanism at -0.5: the minimum is 2(1+2nu)/(3 pi^2 (1+nu)(1-2nu))
    // at q a = (pi, 0, 0), which vanishes at -0.5
    let nu = -0.499;
    let r = nlbm_core::stability::bloch::<3>(Section::Solid, nu, TangentialForm::Variational, &p)
        .map_err(err)?;
    let exact = 2.0 * (1.0 + 2.0 * nu) / (3.0 * PI * PI * (1.0 + nu) * (1.0 - 2.0 * nu));
    ctx.check(Check::near(
        "3D variational min ratio at nu = -0.499 (mechanism at -0.5)",
        "-",
        r.min_ratio,
        exact,
        "2 (1 + 2 nu) / (3 pi^2 (1 + nu)(1 - 2 nu)) at q a = (pi, 0, 0): only kn2 acts",
        Tolerance::rel(1e-6),
        "the minimum sits on a sampled zone-face point; round-off only (1e-6 leaves margin)",
    ));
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
) -> Result<Model<D>, String>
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
    )
    .map_err(|e| e.to_string())?;
    Ok(Model::new(
        Lattice::new(spec).map_err(|e| e.to_string())?,
        k,
    ))
}

/// Spectra of a free cube, a thin plate, a block with a hole and one with
/// an edge crack (3D, spacing 1, E = 1).
fn finite_spectra(ctx: &mut Context) -> Result<(), String> {
    let forms: &[TangentialForm] = match ctx.fidelity {
        Fidelity::Quick => &[TangentialForm::Paper],
        _ => &[TangentialForm::Paper, TangentialForm::Variational],
    };
    let lattices: [(&str, LatticeSpec<3>, bool); 4] = [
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
    ];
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
        for (li, (name, spec, cracked)) in lattices.iter().enumerate() {
            let mut line = Vec::new();
            for nu in [0.0, 0.2, 0.3, 0.4, 0.45] {
                let m = unit_model(spec, Section::Solid, nu)?;
                let mut b = BondState::new(&m.lattice);
                if *cracked {
                    edge_crack(&m, &mut b);
                }
                let s = spectrum(&m, &b, form, 1.0, &FiniteParams::default())
                    .map_err(|e| e.to_string())?;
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
                if nu <= 0.3 && li < 2 {
                    // free boxes: 6 rigid-body modes, nothing unstable
                    // (notes: finite-lattice instability from nu ~ 0.39)
                    ctx.check(Check::near(
                        &format!("{form} {name}, nu = {nu}: zero modes + unstable modes"),
                        "modes",
                        (s.zero_modes + s.negative_modes) as f64,
                        6.0,
                        "6 rigid-body modes of a free 3D body (nlbm-core tests/stability.rs)",
                        Tolerance::abs(0.0),
                        "a count: exact",
                    ));
                }
                if nu == 0.45 && li == 0 {
                    ctx.check(Check::below(
                        &format!("{form} {name}, nu = 0.45: minus the unstable modes"),
                        "modes",
                        -(s.negative_modes as f64),
                        -0.5,
                        "free surfaces destabilise 3D cubes above nu ~ 0.43 (notes)",
                        "at least one unstable surface mode expected above the measured 0.431/0.445",
                    ));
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
fn uniaxial_bc<const D: usize>(lat: &Lattice<D>, sigma: f64) -> Result<Boundary<D>, String>
where
    Dim<D>: Space<D>,
{
    let a = lat.spacing();
    let ext: [f64; D] = std::array::from_fn(|d| lat.counts()[d] as f64 * a);
    let mut bc = Boundary::new(lat);
    let e = |e: nlbm_core::bc::BoundaryError| e.to_string();
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0])
        .map_err(e)?;
    let mut t = [0.0; D];
    t[0] = sigma;
    bc.traction(lat, Face::max(0), t).map_err(e)?;
    let mid: [f64; D] = std::array::from_fn(|d| if d == 0 { 0.0 } else { ext[d] / 2.0 });
    let lateral: Vec<usize> = (1..D).collect();
    bc.fix(lat, &Selection::Nearest(mid), &lateral).map_err(e)?;
    if D == 3 {
        let mut p = mid;
        p[2] = ext[2];
        bc.fix(lat, &Selection::Nearest(p), &[1]).map_err(e)?;
    }
    Ok(bc)
}

/// Apparent `(E, nu)` of the central half.
fn apparent<const D: usize>(
    lat: &Lattice<D>,
    u: &[Vector<D>],
    sigma: f64,
) -> Result<(f64, f64), String>
where
    Dim<D>: Space<D>,
{
    let a = lat.spacing();
    let ext: [f64; D] = std::array::from_fn(|d| lat.counts()[d] as f64 * a);
    let region = Selection::Box {
        min: std::array::from_fn(|d| 0.25 * ext[d]),
        max: std::array::from_fn(|d| 0.75 * ext[d]),
    };
    let g = affine_gradient(lat, u, &region).map_err(|e| e.to_string())?;
    if !(g[0][0].is_finite() && g[0][0] > 0.0) {
        return Err(format!(
            "no apparent modulus: the central half of a {:?} lattice does not extend along x \
             (fitted strain {:e})",
            lat.counts(),
            g[0][0]
        ));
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
) -> Result<PoissonRun, String>
where
    Dim<D>: Space<D>,
{
    let a = 1e-3;
    let e = 200e9;
    let sigma = 200e6;
    let el = Elastic {
        youngs_modulus: e,
        poisson_ratio: nu,
        density: 7850.0,
    };
    let (k, assess) = calibrate_checked::<D>(
        &el,
        section,
        a,
        BondModel::Nlbm,
        None,
        TangentialForm::Paper,
        Policy::Warn,
    )
    .map_err(|e| e.to_string())?;
    let m = Model::new(
        Lattice::new(&LatticeSpec::boxed(a, counts)).map_err(|e| e.to_string())?,
        k,
    );
    let bc = uniaxial_bc(&m.lattice, sigma)?;
    let mut s = State::new(&m);
    let r = ctx.relax(
        &format!("{} bar nu={nu}", section.name()),
        &m,
        &bc,
        &mut s,
        &adr_params(),
    );
    Ok(match r {
        Ok(info) => {
            let (ea, na) = apparent(&m.lattice, &s.u, sigma)?;
            PoissonRun {
                converged: true,
                iterations: info.iterations,
                e_app: ea / e,
                nu_app: na,
                error: String::new(),
                warned: !assess.is_clean(),
            }
        }
        Err(err) => {
            let steps = match &err {
                SolveError::Diverged { step, .. } => *step,
                SolveError::NoConvergence { steps, .. } => *steps,
                _ => 0,
            };
            PoissonRun {
                converged: false,
                iterations: steps,
                e_app: f64::NAN,
                nu_app: f64::NAN,
                error: err.to_string(),
                warned: !assess.is_clean(),
            }
        }
    })
}

/// Poisson's ratio at the edges, 3D and both 2D modes.
fn poisson_extremes(ctx: &mut Context) -> Result<(), String> {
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
    // (section, code, in-plane expected (E', nu') factors, tolerances)
    // 3D bar 12x6x6: the free-surface bias of nu is first order, ~0.47/n
    // (poisson-block) -> 0.039 at n = 12; measured 0.034 at nu = 0.4.
    // E is 10-20 % low on so small a bar (surface layer), 20 % at nu = 0.4.
    // 2D 24x12: plane stress nu within 0.003, E within 6 % (measured);
    // plane strain reads the in-plane nu' = nu/(1-nu), E' = E/(1-nu^2),
    // E' 11 % high at nu = 0.45 (near the finite threshold 0.455).
    let sets: [(Section, f64, f64, f64); 3] = [
        (Section::Solid, 3.0, 0.045, 0.25),
        (PS, 1.0, 0.01, 0.08),
        (PE, 2.0, 0.02, 0.15),
    ];
    let mut iters: Vec<(f64, f64, usize)> = Vec::new();
    for (section, code, tol_nu, tol_e) in sets {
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
            let label = format!("{} nu = {nu}", section.name());
            if r.converged {
                iters.push((code, nu, r.iterations));
                ctx.check(Check::near(
                    &format!("{label}: apparent nu"),
                    "-",
                    r.nu_app,
                    nu_exp,
                    "uniaxial stress (plane strain: in-plane nu/(1-nu))",
                    Tolerance::abs(tol_nu),
                    "first-order free-surface bias of a small bar (table comment in the source)",
                ));
                ctx.check(Check::near(
                    &format!("{label}: apparent E / E"),
                    "-",
                    r.e_app,
                    e_exp,
                    "uniaxial stress (plane strain: 1/(1-nu^2))",
                    Tolerance::rel(tol_e),
                    "surface layer of a small bar (table comment in the source)",
                ));
            } else {
                // an error is right only when the input check warned of it
                // and the message says why
                let says = r.error.contains("unstable") || r.error.contains("diverged");
                ctx.check(Check::near(
                    &format!("{label}: stopped with an error the input check predicted"),
                    "-",
                    f64::from(u8::from(r.warned && says)),
                    1.0,
                    "nlbm_core::stability::check_poisson_ratio warning + SolveError message",
                    Tolerance::abs(0.0),
                    "a yes/no: exact",
                ));
                ctx.note(format!(
                    "{label}: {} (after {} steps)",
                    r.error, r.iterations
                ));
            }
        }
    }
    ctx.table(&t)?;
    // iterations against nu: fit log(it) = c - p log(1 - 2 nu) over nu >= 0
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
    Ok(())
}

/// `u E / (sigma L)` of the whole field, solved directly.
fn scaled_field(e: f64, a: f64) -> Result<Vec<[f64; 3]>, String> {
    let el = Elastic {
        youngs_modulus: e,
        poisson_ratio: 0.2,
        density: 1000.0,
    };
    let k = calibrate::<3>(&el, Section::Solid, a, BondModel::Nlbm).map_err(|e| e.to_string())?;
    let m = Model::new(
        Lattice::new(&LatticeSpec::boxed(a, [8, 4, 4])).map_err(|e| e.to_string())?,
        k,
    );
    let sigma = 1e-3 * e;
    let bc = uniaxial_bc(&m.lattice, sigma)?;
    let mut s = State::new(&m);
    nlbm_core::solver::direct::solve(&m, &bc, &mut s).map_err(|e| e.to_string())?;
    let l = 8.0 * a;
    Ok(s.u
        .iter()
        .map(|u| std::array::from_fn(|d| u[d] * e / (sigma * l)))
        .collect())
}

/// The same nondimensional scene from E = 1e3 to 1e12 Pa, spacing 1e-6 to 1 m.
fn scale_extremes(ctx: &mut Context) -> Result<(), String> {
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
    ctx.check(Check::below(
        "scale: max |u E/(sigma L) - reference| / max |reference|, E 1e3..1e12 Pa, spacing 1e-6..1 m",
        "-",
        worst,
        1e-12,
        "exact scale invariance of the model (every stiffness is E times a power of the spacing)",
        "direct LU solve: only the rounding of the scaled products differs, ~cond(K) eps ~ 1e-14",
    ));
    ctx.note(format!(
        "scale invariance (direct solve, 8x4x4, nu = 0.2): worst relative difference {worst:.2e}"
    ));
    Ok(())
}

/// Few particles across a section, one particle, a line.
fn resolution_extremes(ctx: &mut Context) -> Result<(), String> {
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
        let o = resolution_run::<3>(ctx, c)?;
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
        let o = resolution_run::<2>(ctx, c)?;
        t.push(vec![2.0, c[0] as f64, c[1] as f64, 1.0, o.0, o.1, o.2, o.3]);
    }
    ctx.table(&t)
}

/// `(clean, converged, iterations, E/E)` of one resolution run.
fn resolution_run<const D: usize>(
    ctx: &mut Context,
    counts: [usize; D],
) -> Result<(f64, f64, f64, f64), String>
where
    Dim<D>: Space<D>,
{
    let (a, e, sigma) = (1e-3, 200e9, 200e6);
    let section = if D == 3 { Section::Solid } else { PS };
    let label = format!("resolution {D}D {counts:?}");
    let el = Elastic {
        youngs_modulus: e,
        poisson_ratio: 0.2,
        density: 7850.0,
    };
    let outcome: Result<(AdrInfo, Result<f64, String>, bool), String> = (|| {
        let k = calibrate::<D>(&el, section, a, BondModel::Nlbm).map_err(|e| e.to_string())?;
        let m = Model::new(
            Lattice::new(&LatticeSpec::boxed(a, counts)).map_err(|e| e.to_string())?,
            k,
        );
        let bc = uniaxial_bc(&m.lattice, sigma)?;
        let mut s = State::new(&m);
        let info = ctx
            .relax(&label, &m, &bc, &mut s, &adr_params())
            .map_err(|e| e.to_string())?;
        let finite = s.u.iter().flatten().all(|x| x.is_finite());
        let ea = apparent(&m.lattice, &s.u, sigma).map(|x| x.0 / e);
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
                    .unwrap_or_else(|m| !m.is_empty()),
            (1.0, info.iterations as f64, ea.clone().unwrap_or(f64::NAN)),
            match ea {
                Ok(x) => format!("converged in {} steps, E/E = {x:.4}", info.iterations),
                Err(m) => format!("converged in {} steps; {m}", info.iterations),
            },
        ),
        Err(m) => (
            !m.is_empty(),
            (0.0, f64::NAN, f64::NAN),
            format!("error: {m}"),
        ),
    };
    ctx.check(Check::near(
        &format!("{label}: ends cleanly (finite result or an error message)"),
        "-",
        f64::from(u8::from(clean)),
        1.0,
        "issue 7: never NaN, never a hang (step limit 20000)",
        Tolerance::abs(0.0),
        "a yes/no: exact",
    ));
    ctx.note(format!("{label}: {text}"));
    Ok((f64::from(u8::from(clean)), row.0, row.1, row.2))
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

/// A 2D bar driven on x_max at `rate` [m/increment] (value `start`).
fn loading_bar(start: f64, rate: f64) -> Result<(Model<2>, Boundary<2>), String> {
    let a = 1e-3;
    let el = Elastic {
        youngs_modulus: 200e9,
        poisson_ratio: 0.2,
        density: 7850.0,
    };
    let k = calibrate::<2>(&el, PS, a, BondModel::Nlbm).map_err(|e| e.to_string())?;
    let m = Model::new(
        Lattice::new(&LatticeSpec::boxed(a, [16, 6])).map_err(|e| e.to_string())?,
        k,
    );
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    let e = |e: nlbm_core::bc::BoundaryError| e.to_string();
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0])
        .map_err(e)?;
    bc.fix(lat, &Selection::Nearest([0.0, 3e-3]), &[1])
        .map_err(e)?;
    bc.prescribe(lat, &Selection::Face(Face::max(0)), 0, start, rate)
        .map_err(e)?;
    Ok((m, bc))
}

/// Loading at the edges: one huge increment, zero load, reversal, no load path.
fn loading_extremes(ctx: &mut Context) -> Result<(), String> {
    let failure = Failure::from_fracture_energy::<2>(100.0, PS, 1e-3).map_err(|e| e.to_string())?;
    let params = LoadingParams {
        scheme: Scheme::QuasiStatic,
        increments: 20,
        adr: AdrParams {
            tolerance: 1e-7,
            max_steps: 20_000,
            ..AdrParams::default()
        },
        drop_fraction: 0.0,
        ..LoadingParams::default()
    };
    let yes = |b: bool| f64::from(u8::from(b));
    // breaking strain of an axis bond: kn1 (a eps)^2 / 2 = w0
    let (m, _) = loading_bar(0.0, 0.0)?;
    let eps_c = (2.0 * failure.critical_energy / (m.stiffness.kn1 * 1e-6)).sqrt();
    let delta_c = eps_c * 15e-3;
    // 1. an increment of 100 breaking displacements
    let (m, mut bc) = loading_bar(0.0, 100.0 * delta_c)?;
    let mut s = State::new(&m);
    let r = loading::run(&m, &mut bc, &mut s, &failure, &params).map_err(|e| e.to_string())?;
    // measured: the first relaxation after the mass breakage does not
    // converge (residual ~0.12 after 20000 steps: loose fragments), so the
    // run ends as SolverFailed with its message: a clear status. The
    // check accepts a broken or solver-failed end within 2 increments,
    // never Completed (which would be a plausible wrong answer).
    let ok = matches!(
        r.stop,
        Stop::Separated | Stop::Failed { .. } | Stop::SolverFailed(_)
    ) && r.increments <= 2
        && !r.breakages.is_empty()
        && finite_history(&r)
        && s.u.iter().flatten().all(|x| x.is_finite());
    ctx.note(format!("loading, one increment of 100 breaking displacements: {:?} after {} increment(s), {} bonds broken", r.stop, r.increments, r.breakages.len()));
    ctx.check(Check::near(
        "loading: huge increment ends broken or solver-failed within 2 increments, finite",
        "-",
        yes(ok),
        1.0,
        "Stop::Separated, Stop::Failed or Stop::SolverFailed with bonds broken",
        Tolerance::abs(0.0),
        "a yes/no: exact",
    ));
    // 2. zero load
    let (m, mut bc) = loading_bar(0.0, 0.0)?;
    let mut s = State::new(&m);
    let r = loading::run(&m, &mut bc, &mut s, &failure, &params);
    let msg = r.as_ref().err().map(|e| e.to_string()).unwrap_or_default();
    ctx.note(format!("loading, zero rate: {msg}"));
    ctx.check(Check::near(
        "loading: zero load is refused with a message",
        "-",
        yes(msg.contains("nonzero rate")),
        1.0,
        "LoadingError::NoLoading",
        Tolerance::abs(0.0),
        "a yes/no: exact",
    ));
    // 3. reversal: to delta_c / 2 in 2 increments, then back to -delta_c / 2
    let rate = 0.25 * delta_c;
    let (m, mut bc) = loading_bar(0.0, rate)?;
    let mut s = State::new(&m);
    let mut p2 = params.clone();
    p2.increments = 2;
    let up = loading::run(&m, &mut bc, &mut s, &failure, &p2).map_err(|e| e.to_string())?;
    let (_, mut back) = loading_bar(2.0 * rate, -rate)?;
    p2.increments = 4;
    let down = loading::run(&m, &mut back, &mut s, &failure, &p2).map_err(|e| e.to_string())?;
    let r_up = up.history.last().map(|h| h.reaction).unwrap_or(f64::NAN);
    // the reversed run projects on its own (negative) rate: R > 0 means the
    // body resists compression; the force on the grip is -R
    let r_down = down.history.last().map(|h| -h.reaction).unwrap_or(f64::NAN);
    ctx.note(format!("loading reversal: R = {r_up:.4e} N at +delta_c/2, grip force {r_down:.4e} N at -delta_c/2; stops {:?}, {:?}; broken {}", up.stop, down.stop, down.breakages.len()));
    ctx.check(Check::near(
        "loading reversal: grip force at -delta/2 over that at +delta/2",
        "-",
        r_down / r_up,
        -1.0,
        "linear elasticity, nothing broken (compressed bonds hold)",
        Tolerance::abs(1e-4),
        "relaxation tolerance 1e-7 of the force scale, amplified by the conditioning of a 16x6 bar",
    ));
    ctx.check(Check::near(
        "loading reversal: both runs complete with finite histories",
        "-",
        yes(up.stop == Stop::Completed
            && down.stop == Stop::Completed
            && finite_history(&up)
            && finite_history(&down)),
        1.0,
        "Stop::Completed",
        Tolerance::abs(0.0),
        "a yes/no: exact",
    ));
    // 4. a fully broken specimen: no load path
    let (m, mut bc) = loading_bar(0.0, rate)?;
    let mut s = State::new(&m);
    for i in 0..m.len() {
        for k in 0..Dim::<2>::STENCIL.len() {
            if s.bonds.is_intact(i, k) {
                s.bonds.break_bond(&m.lattice, i, k);
            }
        }
    }
    let r = loading::run(&m, &mut bc, &mut s, &failure, &params).map_err(|e| e.to_string())?;
    ctx.note(format!(
        "loading, fully broken specimen: {:?} at increment {}",
        r.stop, r.increments
    ));
    ctx.check(Check::near(
        "loading: a fully broken specimen stops as separated at increment 1",
        "-",
        yes(r.stop == Stop::Separated && r.increments == 1 && finite_history(&r)),
        1.0,
        "Stop::Separated (no load path)",
        Tolerance::abs(0.0),
        "a yes/no: exact",
    ));
    Ok(())
}
