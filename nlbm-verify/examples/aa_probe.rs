//! Controlled runs of the Ayatollahi-Aliha plate outside the harness, to
//! separate the causes of its crack-angle misses (loading rate, lattice
//! orientation, resolution, damage threshold / tracer):
//!
//! `cargo run --release -p nlbm-verify --example aa_probe -- CELLS BETA_DEG
//! ORIENT SCHEME [RATE_FACTOR]`
//!
//! - `CELLS`: lattice cells along the plate's side (40 quick, 75 standard);
//! - `ORIENT`: `diag` is the `aa-plate` case itself (lattice along the
//!   plate's edges, load along the lattice diagonal, built by
//!   `AaScene::build`); `axis` is `Orientation::LoadOnAxis`, the same
//!   physical plate at the same spacing turned by +45 deg on the lattice,
//!   so that the loading axis is the lattice's y axis (a diamond cut from
//!   a larger box: its edges are staircases, far from the pre-crack's
//!   tips);
//! - `SCHEME`: `step` (one ADR step per increment at `RATE_FACTOR` x the
//!   paper's 1.7e-9 m/step, default 10, the gated runs' rate) or `qs`
//!   (relaxed to 1e-4 after every increment of 2 % of the elastic
//!   first-break displacement and after every breakage).
//!
//! Prints, per tip: the case's initiation angle (tracer, D > 0.3, chord
//! 2-4 spacings) and final direction to the loading axis (last 8
//! spacings); the same with other damage thresholds; an initiation angle
//! from the broken bonds themselves (no damage field, no tracer); the
//! broken bonds by lattice family; the first breakages; where the largest
//! unbalanced forces sit when a relaxation failed; and an ASCII damage map.
//!
//! Environment: `AA_PROBE_DAMAGE=FILE` writes the final damage
//! (`x_mm,y_mm,damage`); `AA_PROBE_MAX_STEPS=N` caps each relaxation
//! (default 500,000 ADR steps).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]
use nlbm_cases::aa_plate::{self, AaScene, Orientation};
use nlbm_cases::Specimen;
use nlbm_core::failure::max_bond_energy;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;
use nlbm_verify::crack_trace::trace;
use std::time::Instant;

/// A plate of the probe: its scene (where its pins, tips and holes sit),
/// the specimen built from it, its pin particles and its criterion.
struct AaPlate {
    scene: AaScene,
    sp: Specimen<2>,
    pins: [Vec<usize>; 2],
    failure: Failure,
}

/// The case's plate (`diag`) or the same plate turned on the lattice
/// (`axis`), both built by `AaScene::build`.
fn build(scene: &AaScene, orient: &str) -> AaPlate {
    let orientation = match orient {
        "diag" => Orientation::EdgesOnAxes,
        "axis" => Orientation::LoadOnAxis,
        o => panic!("ORIENT must be diag or axis, not {o}"),
    };
    let scene = AaScene {
        orientation,
        ..*scene
    };
    let sp = scene.build().unwrap();
    AaPlate {
        scene,
        pins: scene.pins(&sp.model.lattice),
        failure: sp.failure.unwrap(),
        sp,
    }
}

/// Elastic first-break pin displacement along the axis [m] and the
/// plate preloaded to `aa_plate::PRELOAD_FRACTION` of it (as the case).
fn preload(p: &mut AaPlate, rate: f64) -> (f64, f64) {
    let unit_d = 1e-5;
    let n1 = unit_d / rate;
    let mut bc = p.sp.bc.clone();
    bc.advance(n1);
    let mut unit = p.sp.state.clone();
    direct::solve(&p.sp.model, &bc, &mut unit).unwrap();
    unit.update_fields(&p.sp.model);
    let (w1, _) = max_bond_energy(&p.sp.model, &unit, p.failure.compression);
    let factor = (p.failure.critical_energy / w1).sqrt();
    let n0 = aa_plate::PRELOAD_FRACTION * factor * n1;
    p.sp.bc.advance(n0);
    let s = n0 / n1;
    for (u, v) in p.sp.state.u.iter_mut().zip(&unit.u) {
        *u = [v[0] * s, v[1] * s];
    }
    p.sp.bc.impose(&mut p.sp.state.u);
    p.sp.state.update_fields(&p.sp.model);
    (unit_d * factor, n0)
}

fn angle_to_axis(d: [f64; 2], e: [f64; 2]) -> f64 {
    (d[0] * e[0] + d[1] * e[1])
        .abs()
        .min(1.0)
        .acos()
        .to_degrees()
}

/// Initiation angle from the broken bonds near `tip` [deg], in the case's
/// tip frame (CCW from the pre-crack's outward direction): direction from
/// the tip to the centroid of the midpoints of bonds broken by the load
/// at distance 2-4 spacings from the tip, ahead of it (outward component
/// > 0.5 spacing, so the pre-crack's neighbours do not count).
fn bond_initiation(p: &AaPlate, r: &LoadingReport<2>, k: usize) -> f64 {
    let lat = &p.sp.model.lattice;
    let a = lat.spacing();
    let tip = p.scene.tips()[k];
    let other = p.scene.tips()[1 - k];
    let len = ((tip[0] - other[0]).powi(2) + (tip[1] - other[1]).powi(2)).sqrt();
    let o = [(tip[0] - other[0]) / len, (tip[1] - other[1]) / len];
    let (mut sx, mut sy, mut m) = (0.0, 0.0, 0.0);
    for b in &r.breakages {
        let x = lat.position(b.bond.particle);
        let y = lat.position(b.bond.partner);
        let c = [0.5 * (x[0] + y[0]) - tip[0], 0.5 * (x[1] + y[1]) - tip[1]];
        let d = (c[0] * c[0] + c[1] * c[1]).sqrt();
        // ahead of the tip, or turned sideways, but not back along the pre-crack
        let along = c[0] * o[0] + c[1] * o[1];
        if d >= 2.0 * a && d <= 4.0 * a && along > -0.5 * a {
            sx += c[0];
            sy += c[1];
            m += 1.0;
        }
    }
    if m == 0.0 {
        return f64::NAN;
    }
    let d = [sx / m, sy / m];
    (o[0] * d[1] - o[1] * d[0])
        .atan2(o[0] * d[0] + o[1] * d[1])
        .to_degrees()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cells: usize = args[1].parse().unwrap();
    let beta: f64 = args[2].parse().unwrap();
    let orient = args[3].as_str();
    let qs = match args[4].as_str() {
        "qs" => true,
        "step" => false,
        s => panic!("SCHEME must be step or qs, not {s}"),
    };
    let factor: f64 = args.get(5).map_or(10.0, |s| s.parse().unwrap());
    let step_rate = factor * aa_plate::RATE;
    let mut probe_scene = AaScene {
        cells,
        beta_deg: beta,
        rate: step_rate,
        orientation: Orientation::EdgesOnAxes,
    };
    let rate = if qs {
        let mut p = build(&probe_scene, orient);
        let (fb, _) = preload(&mut p, step_rate);
        0.02 * fb
    } else {
        step_rate
    };
    probe_scene.rate = rate;
    let mut p = build(&probe_scene, orient);
    let (first_break, n0) = preload(&mut p, rate);
    let adr = AdrParams {
        tolerance: 1e-4,
        // per relaxation; AA_PROBE_MAX_STEPS lowers it to cut a
        // stalled quasi-static run short
        max_steps: std::env::var("AA_PROBE_MAX_STEPS").map_or(500_000, |s| s.parse().unwrap()),
        ..AdrParams::default()
    };
    let params = LoadingParams {
        scheme: if qs {
            SchemeParams::QuasiStatic(Equilibrium::Relaxation(adr))
        } else {
            SchemeParams::StepPerIncrement(adr)
        },
        increments: 600_000,
        drop_fraction: aa_plate::DROP_FRACTION,
        record_every: if qs { 1 } else { 50 },
        snapshots: vec![],
    };
    let t = Instant::now();
    let r = loading::run(
        &p.sp.model,
        &mut p.sp.bc,
        &mut p.sp.state,
        &p.failure,
        &params,
    )
    .unwrap();
    let secs = t.elapsed().as_secs_f64();
    let m = &p.sp.model;
    let lat = &m.lattice;
    let a = lat.spacing();
    if matches!(r.stop, Stop::SolverFailed(_)) {
        // where the unbalanced force of the stalled relaxation sits
        let pinned = |i: usize| p.pins.iter().any(|v| v.contains(&i));
        let mut idx: Vec<usize> = (0..m.len()).filter(|&i| !pinned(i)).collect();
        let f = &p.sp.state.force;
        let norm = |i: usize| (f[i][0] * f[i][0] + f[i][1] * f[i][1]).sqrt();
        idx.sort_by(|&x, &y| norm(y).total_cmp(&norm(x)));
        for &i in idx.iter().take(5) {
            let x = lat.position(i);
            println!(
                "  largest free force: {:.3e} N/m^3 at ({:.1}, {:.1}) mm, intact bonds {:08b}",
                norm(i),
                x[0] * 1e3,
                x[1] * 1e3,
                p.sp.state.bonds.intact()[i]
            );
        }
    }
    println!(
        "{cells} cells ({} particles), beta {beta} deg, orient {orient}, {}: stop {}, {} increments, {} ADR steps, wall {secs:.1} s",
        m.len(),
        if qs {
            format!("quasi-static {:.3e} mm/increment", rate * 1e3)
        } else {
            format!("{:.2e} mm/step", rate * 1e3)
        },
        r.stop,
        r.increments,
        r.steps
    );
    let peak = r
        .history
        .iter()
        .max_by(|x, y| x.reaction.total_cmp(&y.reaction))
        .unwrap();
    let axial = |inc: usize| (n0 + inc as f64) * rate;
    println!(
        "peak pin load {:.3} kN at {:.4} mm (first break elastic {:.4} mm); broken {} bonds; pre-crack {} bonds",
        p.scene.pin_load(r.peak_reaction) * 1e-3,
        axial(peak.increment) * 1e3,
        first_break * 1e3,
        r.breakages.len(),
        p.sp.crack_bonds
    );
    let damage: Vec<f64> = (0..m.len()).map(|i| p.sp.state.damage(m, i)).collect();
    let holes = p.scene.holes();
    let excl = move |x: [f64; 2]| {
        holes.iter().any(|c| {
            ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt() < aa_plate::PROTECT_RADIUS
        })
    };
    for thr in [0.1, 0.2, aa_plate::DAMAGE_THRESHOLD, 0.45] {
        let mut line = format!("D > {thr:.2}:");
        for k in 0..2 {
            let t = trace(lat, &damage, thr, p.scene.tips(), p.scene.tips()[k], &excl);
            let init4 = t.initiation_angle(4.0 * a);
            let init8 = t.initiation_angle(8.0 * a);
            let fin = t
                .final_direction(8.0 * a)
                .map_or(f64::NAN, |d| angle_to_axis(d, p.scene.axis()));
            // the stretch before the last 8 spacings: the path's end
            // without its last turn at the free edge
            let total = t.length();
            let fin2 = t
                .direction(total - 16.0 * a, total - 8.0 * a)
                .map_or(f64::NAN, |d| angle_to_axis(d, p.scene.axis()));
            line += &format!(
                "  tip {}: init(2-4) {init4:6.1} init(4-8) {init8:6.1} final-to-axis {fin:5.1} (8-16 before the end {fin2:5.1}) length {:5.1} mm",
                k + 1,
                t.length() * 1e3
            );
        }
        println!("{line}");
    }
    println!(
        "broken-bond initiation (2-4 spacings, no tracer): tip 1 {:.1} deg, tip 2 {:.1} deg",
        bond_initiation(&p, &r, 0),
        bond_initiation(&p, &r, 1)
    );
    if let Ok(path) = std::env::var("AA_PROBE_DAMAGE") {
        let mut out = String::from("x_mm,y_mm,damage\n");
        for (i, d) in damage.iter().enumerate() {
            let x = lat.position(i);
            out += &format!("{},{},{d}\n", x[0] * 1e3, x[1] * 1e3);
        }
        std::fs::write(&path, out).unwrap();
    }
    // broken bonds by family (outside the pin zones)
    let mut fam = [0usize; 4];
    for b in &r.breakages {
        let n = lat.normals()[b.bond.bond];
        let f = if n[1].abs() < 1e-9 {
            0
        } else if n[0].abs() < 1e-9 {
            1
        } else if n[0] * n[1] > 0.0 {
            2
        } else {
            3
        };
        fam[f] += 1;
    }
    println!(
        "broken bonds by family: x {} y {} (1,1) {} (1,-1) {}",
        fam[0], fam[1], fam[2], fam[3]
    );
    // the first 6 breakages: where and which family
    for b in r.breakages.iter().take(6) {
        let x = lat.position(b.bond.particle);
        let n = lat.normals()[b.bond.bond];
        println!(
            "  first breaks: inc {} at ({:.1}, {:.1}) mm normal ({:.2}, {:.2})",
            b.increment,
            x[0] * 1e3,
            x[1] * 1e3,
            n[0],
            n[1]
        );
    }
    // ASCII map: '#' D > 0.3, '+' D > 0.1, '.' material, 'o' pin
    let c = lat.counts();
    let step = if c[0] > 80 { 2 } else { 1 };
    for gy in (0..c[1]).rev().step_by(step) {
        let mut s = String::new();
        for gx in (0..c[0]).step_by(step) {
            s.push(match lat.particle_at([gx, gy]) {
                None => ' ',
                Some(i) => {
                    if p.pins.iter().any(|v| v.contains(&i)) {
                        'o'
                    } else if damage[i] > 0.3 {
                        '#'
                    } else if damage[i] > 0.1 {
                        '+'
                    } else {
                        '.'
                    }
                }
            });
        }
        println!("{s}");
    }
}
