//! The SEN plate (paper Section 3.2) at small sizes: the crack path gate and
//! thread invariance of a fracture run.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nlbm_cases::sen::{self, CrackPath, SenScene};
use nlbm_cases::Fidelity;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingReport;

fn params() -> LoadingParams {
    LoadingParams {
        scheme: SchemeParams::defaults(Scheme::StepPerIncrement),
        increments: 100_000,
        drop_fraction: sen::DROP_FRACTION,
        ..LoadingParams::default()
    }
}

fn run(scene: SenScene) -> (LoadingReport<2>, State<2>, CrackPath) {
    let mut p = scene.build().unwrap();
    let f = p.failure.unwrap();
    let r = loading::run(&p.model, &mut p.bc, &mut p.state, &f, &params()).unwrap();
    let damage: Vec<f64> = (0..p.model.len())
        .map(|i| p.state.damage(&p.model, i))
        .collect();
    let path = CrackPath::measure(&p.model.lattice, &damage, scene.notch_length());
    (r, p.state, path)
}

/// The acceptance gate at the quick size (24 x 72, the paper's 0.002 mm/step):
/// the crack runs from the notch tip through every column of the ligament,
/// and its path stays within two spacings of the notch line. Tolerance: the
/// gate's two spacings; measured 0.00 (the crack runs between the two
/// rows beside the notch line), so the gate has margin for a crack that
/// wanders by a row.
#[test]
fn the_sen_crack_crosses_the_ligament_along_the_notch_line() {
    let scene = SenScene::at(Fidelity::Quick);
    let (r, _, path) = run(scene);
    println!(
        "SEN {}x{}: stop {:?} after {} increments, {} broken; path: {} of {} columns, max \
         deviation {:.3} spacings, band {:.3}, initiation {:.2} deg, overall {:.2} deg",
        scene.cells_x,
        scene.cells_y(),
        r.stop,
        r.increments,
        r.breakages.len(),
        path.continuous_columns,
        path.ligament_columns,
        path.max_deviation,
        path.damage_band,
        path.angle(Some(sen::INITIATION_COLUMNS)),
        path.angle(None)
    );
    assert!(
        matches!(r.stop, Stop::Separated | Stop::Fractured { .. }),
        "{:?}",
        r.stop
    );
    assert_eq!(path.continuous_columns, path.ligament_columns);
    assert!(path.max_deviation <= 2.0, "{}", path.max_deviation);
    // and the grips hold at this size (measured: no damaged particle in
    // the grip rows; at 100 x 300 and the same rate they tear, see the
    // report)
    assert_eq!(path.grip_damaged, 0);
}

fn bits(x: &[[f64; 2]]) -> Vec<u64> {
    x.iter()
        .flat_map(|v| v.iter().map(|c| c.to_bits()))
        .collect()
}

/// One and two threads give the same bits: displacements, bond states,
/// report (history, breakages, stop). Tolerance: none (bit equality), the
/// reductions are blocked in a fixed order. 20 x 60 = 1200 particles, more
/// than one reduction block (1024).
#[test]
fn a_sen_fracture_run_is_bit_identical_on_one_and_two_threads() {
    let scene = SenScene {
        cells_x: 20,
        ..SenScene::at(Fidelity::Quick)
    };
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(scene))
    };
    let (r1, s1, p1) = on(1);
    let (r2, s2, p2) = on(2);
    assert!(!r1.breakages.is_empty(), "nothing broke");
    assert_eq!(bits(&s1.u), bits(&s2.u));
    assert_eq!(s1.bonds.intact(), s2.bonds.intact());
    assert_eq!(r1, r2);
    let hb = |r: &LoadingReport<2>| -> Vec<u64> {
        r.history
            .iter()
            .flat_map(|h| [h.reaction, h.stored_energy, h.dissipated_energy].map(f64::to_bits))
            .collect()
    };
    assert_eq!(hb(&r1), hb(&r2));
    assert_eq!(p1, p2);
}

/// The scene's fixed numbers: `w0` is the paper's at 1 mm and follows Eq. 24
/// elsewhere; the notch cuts `3 L` bonds from the edge (crack.rs counts);
/// odd cell counts are refused.
#[test]
fn the_sen_scene_keeps_gc_and_cuts_the_notch() {
    let paper = SenScene::at(Fidelity::Paper);
    let w0 = paper.critical_energy().unwrap();
    assert!((w0 / sen::PAPER_W0 - 1.0).abs() < 1e-12, "{w0}");
    let quick = SenScene::at(Fidelity::Quick);
    let r = quick.spacing() / 2.0;
    let gc = 48.0 * r.powi(3) * sen::THICKNESS * quick.critical_energy().unwrap();
    assert!((gc / sen::fracture_energy() - 1.0).abs() < 1e-12);
    let p = quick.build().unwrap();
    assert_eq!(p.crack_bonds, 3 * quick.cells_x / 2);
    assert!(SenScene {
        cells_x: 25,
        ..quick
    }
    .build()
    .is_err());
    assert!(SenScene {
        notch: 0.0,
        ..quick
    }
    .build()
    .is_err());
    // LEFM by hand: K_Ic = sqrt(36420 * 69e9) = 50.13 MPa sqrt(m), F(0.5) = 2.829
    let s = sen::lefm_failure_stress(sen::NOTCH_LENGTH);
    assert!((s / 44.708e6 - 1.0).abs() < 1e-4, "{s}");
}
