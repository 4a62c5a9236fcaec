#![allow(clippy::unwrap_used, clippy::expect_used)]
//! The Ayatollahi-Aliha plate in both orientations on the lattice
//! (`nlbm_cases::aa_plate::Orientation`): the turned plate holds exactly the
//! cell centres inside it, its pins, crack and loading axis are the case's
//! turned by 45 deg, and both orientations carry the same pin load at the
//! same pin displacement (a check of `AaPlate::pin_load`'s factor, which
//! differs by sqrt 2 between them).
use nlbm_cases::aa_plate::{self, AaScene, Orientation};
use nlbm_cases::Specimen;
use nlbm_core::prelude::*;

fn scene(cells: usize, beta_deg: f64, orientation: Orientation) -> AaScene {
    AaScene {
        cells,
        beta_deg,
        rate: aa_plate::RATE,
        orientation,
    }
}

/// Lattice point `x` [m] of a turned plate back in plate coordinates [m]:
/// the crack centre (midway between the tips) is the plate's centre.
fn to_plate(p: &AaScene, x: [f64; 2]) -> [f64; 2] {
    let tips = p.tips();
    let c = [
        0.5 * (tips[0][0] + tips[1][0]),
        0.5 * (tips[0][1] + tips[1][1]),
    ];
    let (s, co) = (-std::f64::consts::FRAC_PI_4).sin_cos();
    let d = [x[0] - c[0], x[1] - c[1]];
    let h = 0.5 * aa_plate::WIDTH;
    [co * d[0] - s * d[1] + h, s * d[0] + co * d[1] + h]
}

fn inside(u: [f64; 2]) -> bool {
    let w = aa_plate::WIDTH;
    u[0] > 0.0 && u[0] < w && u[1] > 0.0 && u[1] < w
}

#[test]
fn the_turned_plate_holds_exactly_the_cell_centres_inside_it() {
    for cells in [40, 75] {
        let s = scene(cells, 30.0, Orientation::LoadOnAxis);
        let p = s.build().unwrap();
        let lat = &p.model.lattice;
        let a = lat.spacing();
        // every particle inside the plate, to round-off of the turn
        for i in 0..lat.len() {
            let u = to_plate(&s, lat.position(i));
            let w = aa_plate::WIDTH;
            assert!(
                u[0] > -1e-12 && u[0] < w + 1e-12 && u[1] > -1e-12 && u[1] < w + 1e-12,
                "{cells} cells: particle {i} at {:?} m is outside the plate ({u:?} m in plate coordinates)",
                lat.position(i)
            );
        }
        // and every cell centre inside it a particle: count them on a grid
        // that covers the turned plate
        let n = (aa_plate::WIDTH * std::f64::consts::SQRT_2 / a).ceil() as usize + 4;
        let expected = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|&(i, j)| inside(to_plate(&s, [(i as f64 + 0.5) * a, (j as f64 + 0.5) * a])))
            .count();
        assert_eq!(
            lat.len(),
            expected,
            "{cells} cells: particles of the turned plate"
        );
        // area: the staircase edges lose or gain at most a cell per row end
        let area = lat.len() as f64 * a * a / aa_plate::WIDTH.powi(2);
        assert!(
            (area - 1.0).abs() < 4.0 * std::f64::consts::SQRT_2 / cells as f64,
            "{cells} cells: particle area {area} of the plate's"
        );
    }
}

#[test]
fn the_turned_plate_is_the_case_turned_by_45_degrees() {
    let beta = 30.0;
    let d = scene(40, beta, Orientation::EdgesOnAxes);
    let t = scene(40, beta, Orientation::LoadOnAxis);
    assert_eq!(d.axis(), aa_plate::LOAD_AXIS);
    assert_eq!(t.axis(), [0.0, 1.0]);
    assert_eq!(d.holes(), aa_plate::hole_centres());
    // the case's tips as the scene holds them (typed: to round-off)
    for (x, y) in d.tips().iter().zip(aa_plate::crack_tips(beta)) {
        assert!((x[0] - y[0]).abs() < 1e-15 && (x[1] - y[1]).abs() < 1e-15);
    }
    // holes and tips map back onto the case's (plate) points
    for (x, y) in t.holes().iter().zip(aa_plate::hole_centres()) {
        let u = to_plate(&t, *x);
        assert!(
            (u[0] - y[0]).abs() < 1e-12 && (u[1] - y[1]).abs() < 1e-12,
            "{u:?} vs {y:?}"
        );
    }
    for (x, y) in t.tips().iter().zip(aa_plate::crack_tips(beta)) {
        let u = to_plate(&t, *x);
        assert!(
            (u[0] - y[0]).abs() < 1e-12 && (u[1] - y[1]).abs() < 1e-12,
            "{u:?} vs {y:?}"
        );
    }
    // the holes lie on the lattice's y axis through the centre, the lower
    // one first (it moves along -e_L)
    let holes = t.holes();
    assert!((holes[0][0] - holes[1][0]).abs() < 1e-12);
    assert!(holes[0][1] < holes[1][1]);
    // the crack at -45 + beta from +x in the plate, beta from +x on the lattice
    let tips = t.tips();
    let dir = [tips[0][0] - tips[1][0], tips[0][1] - tips[1][1]];
    assert!((dir[1].atan2(dir[0]).to_degrees() - beta).abs() < 1e-9);
    // both pins hold particles; the crack cuts bonds in both
    for s in [&d, &t] {
        let p: Specimen<2> = s.build().unwrap();
        assert!(s.pins(&p.model.lattice).iter().all(|v| !v.is_empty()));
        assert!(p.crack_bonds > 0);
    }
}

/// Pin load [N] at pin displacement `delta` [m] along the loading axis,
/// from the loading driver's reaction through `AaPlate::pin_load`, and the
/// same from the pin particles' forces projected on the axis.
fn pin_loads(cells: usize, orientation: Orientation, delta: f64) -> (f64, f64, f64) {
    // one quasi-static increment of `delta`, far below the first break
    let s = AaScene {
        rate: delta,
        ..scene(cells, 0.0, orientation)
    };
    let mut p = s.build().unwrap();
    let params = LoadingParams {
        scheme: SchemeParams::QuasiStatic(Equilibrium::Relaxation(AdrParams {
            tolerance: 1e-9,
            max_steps: 2_000_000,
            ..AdrParams::default()
        })),
        increments: 1,
        ..LoadingParams::default()
    };
    let f = p.failure.unwrap();
    let r = loading::run(&p.model, &mut p.bc, &mut p.state, &f, &params).unwrap();
    assert!(r.breakages.is_empty(), "no bond may break at {delta} m");
    let h = r.history.last().unwrap();
    let v = p.model.stiffness.cell_volume;
    // both pins pull outwards along +/- e_L: P is the mean of the two
    let mut by_force = 0.0;
    for (pin, sign) in s.pins(&p.model.lattice).iter().zip([-1.0, 1.0]) {
        for &i in pin {
            let f = p.state.force[i];
            by_force -= 0.5 * sign * v * (f[0] * s.axis()[0] + f[1] * s.axis()[1]);
        }
    }
    (
        s.pin_load(h.reaction),
        by_force,
        s.pin_displacement(h.displacement),
    )
}

#[test]
fn both_orientations_carry_the_same_pin_load() {
    let delta = 1e-5;
    let (pd, fd, ud) = pin_loads(75, Orientation::EdgesOnAxes, delta);
    let (pt, ft, ut) = pin_loads(75, Orientation::LoadOnAxis, delta);
    // the driver's reaction through pin_load equals the pins' forces: the
    // same sum, to the relaxation's tolerance
    for (p, f) in [(pd, fd), (pt, ft)] {
        assert!(
            (p - f).abs() < 1e-6 * f.abs(),
            "pin_load {p} N against the pin forces {f} N"
        );
    }
    // and pin_displacement gives back the pins' displacement along the axis
    for u in [ud, ut] {
        assert!(
            (u - delta).abs() < 1e-12 * delta,
            "pin displacement {u} m, applied {delta} m"
        );
    }
    // the same plate at the same spacing: the loads differ by the two
    // discretisations of the plate and the pin discs (about 20 particles
    // each at 2 mm), not by the factor sqrt 2 between the drivers'
    // reactions; tolerance 5 %
    let rel = (pd - pt).abs() / pd;
    println!("pin load at {delta} m: edges on axes {pd:.6e} N, load on axis {pt:.6e} N, difference {rel:.4}");
    assert!(
        pd > 0.0 && rel < 0.05,
        "pin loads {pd} N and {pt} N differ by {rel}"
    );
}
