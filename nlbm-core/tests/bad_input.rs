//! Gate: every input the model cannot represent is an error whose message
//! names the parameter and the allowed range; nothing panics.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;

fn material_err<const D: usize>(e: Elastic, section: Section, spacing: f64) -> String
where
    Dim<D>: Space<D>,
{
    calibrate::<D>(&e, section, spacing, BondModel::Nlbm)
        .expect_err("must be rejected")
        .to_string()
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message `{msg}` should mention `{p}`");
    }
}

#[test]
fn material_out_of_range_is_rejected_with_reason() {
    let ps = Section::PlaneStress { thickness: 0.01 };
    let pe = Section::PlaneStrain { thickness: 0.01 };
    let with = |f: &dyn Fn(&mut Elastic)| {
        let mut e = elastic(0.2);
        f(&mut e);
        e
    };
    // Young's modulus
    for bad in [0.0, -1e9, f64::NAN, f64::INFINITY] {
        let m = material_err::<3>(with(&|e| e.youngs_modulus = bad), Section::Solid, 0.02);
        assert_names(&m, &["youngs_modulus", "> 0", "Pa"]);
    }
    // Poisson's ratio: 3D needs -1/2 < nu < 1/2
    for bad in [0.5, 0.7, -0.5, -0.6, f64::NAN] {
        let m = material_err::<3>(with(&|e| e.poisson_ratio = bad), Section::Solid, 0.02);
        assert_names(&m, &["poisson_ratio", "-0.5 < nu < 0.5", "kn2"]);
    }
    // 2D: -1 < nu < 1/2 in both plane modes
    for section in [ps, pe] {
        for bad in [0.5, -1.0, -1.5, f64::NEG_INFINITY] {
            let m = material_err::<2>(with(&|e| e.poisson_ratio = bad), section, 0.02);
            assert_names(&m, &["poisson_ratio", "-1 < nu < 0.5"]);
        }
    }
    // 3D accepts what 2D accepts only inside its own range
    assert!(calibrate::<2>(&elastic(-0.7), ps, 0.02, BondModel::Nlbm).is_ok());
    // density, spacing, thickness
    let m = material_err::<3>(with(&|e| e.density = 0.0), Section::Solid, 0.02);
    assert_names(&m, &["density", "kg/m^3"]);
    for bad in [0.0, -0.02, f64::NAN] {
        let m = material_err::<3>(elastic(0.2), Section::Solid, bad);
        assert_names(&m, &["spacing", "> 0", "m"]);
    }
    for bad in [0.0, -1.0, f64::NAN] {
        let m = material_err::<2>(elastic(0.2), Section::PlaneStress { thickness: bad }, 0.02);
        assert_names(&m, &["thickness", "> 0"]);
    }
    // a section that does not fit the dimension
    let m = material_err::<3>(elastic(0.2), ps, 0.02);
    assert_names(&m, &["3D", "Solid"]);
    let m = material_err::<2>(elastic(0.2), Section::Solid, 0.02);
    assert_names(&m, &["2D", "PlaneStress"]);
    // fracture energy
    let m = nlbm_core::material::critical_bond_energy::<2>(-1.0, ps, 0.02)
        .unwrap_err()
        .to_string();
    assert_names(&m, &["fracture_energy", "J/m^2"]);
}

#[test]
fn boundary_conditions_reject_empty_and_conflicting_input() {
    let m = model(
        &LatticeSpec::boxed(0.02, [6, 4]),
        0.2,
        section::<2>(),
        BondModel::Nlbm,
    );
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    // a box outside the body selects nothing
    let far = Selection::Box {
        min: [1.0, 1.0],
        max: [2.0, 2.0],
    };
    let e = bc.fix(lat, &far, &[0]).unwrap_err().to_string();
    assert_names(&e, &["matches no particle"]);
    let e = bc
        .body_force(lat, &far, [1.0, 0.0])
        .unwrap_err()
        .to_string();
    assert_names(&e, &["matches no particle"]);
    // a component that does not exist in 2D
    let e = bc.fix(lat, &Selection::All, &[2]).unwrap_err().to_string();
    assert_names(&e, &["component 2", "2D"]);
    // two conditions on the same component
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0]).unwrap();
    let e = bc
        .prescribe(lat, &Selection::Face(Face::min(0)), 0, 1e-3, 0.0)
        .unwrap_err()
        .to_string();
    assert_names(&e, &["already has a condition", "component 0"]);
    // non-finite loads
    let e = bc
        .traction(lat, Face::max(0), [f64::NAN, 0.0])
        .unwrap_err()
        .to_string();
    assert_names(&e, &["traction", "finite"]);
    // face names
    let e = Face::parse::<2>("z_max").unwrap_err().to_string();
    assert_names(&e, &["z_max", "x_min", "y_max"]);
    assert_eq!(Face::parse::<3>("z_max").unwrap(), Face::max(2));
}

#[test]
fn solver_parameters_and_singular_systems_are_errors() {
    let m = model(
        &LatticeSpec::boxed(0.02, [6, 4]),
        0.2,
        section::<2>(),
        BondModel::Nlbm,
    );
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    bc.traction(lat, Face::max(0), [1e6, 0.0]).unwrap();
    let mut s = State::new(&m);
    for (p, name) in [
        (
            AdrParams {
                tolerance: 0.0,
                ..Default::default()
            },
            "adr.tolerance",
        ),
        (
            AdrParams {
                damping_cap: 2.5,
                ..Default::default()
            },
            "adr.damping_cap",
        ),
        (
            AdrParams {
                density_safety: 0.5,
                ..Default::default()
            },
            "adr.density_safety",
        ),
    ] {
        let e = adr::solve(&m, &bc, &mut s, &p).unwrap_err().to_string();
        assert_names(&e, &[name]);
    }
    // no support at all: the direct solve reports a singular system, ADR
    // runs out of steps (rigid drift never balances) with a clear message
    let e = direct::solve(&m, &bc, &mut s).unwrap_err();
    assert!(
        matches!(e, SolveError::Singular { .. } | SolveError::Diverged { .. }),
        "{e}"
    );
    let p = AdrParams {
        max_steps: 50,
        ..Default::default()
    };
    let e = adr::solve(&m, &bc, &mut State::new(&m), &p)
        .unwrap_err()
        .to_string();
    assert_names(&e, &["no convergence after 50 steps", "max_steps"]);
}

#[test]
fn an_unstable_lattice_diverges_with_step_and_particle_named() {
    // negative normal stiffness: every mode grows; ADR must stop with an
    // error, not return NaN or loop to the step limit
    let spec = LatticeSpec::boxed(0.02, [8, 4]);
    let lattice = Lattice::<2>::new(&spec).unwrap();
    let mut k = calibrate::<2>(&elastic(0.2), section::<2>(), 0.02, BondModel::Nlbm).unwrap();
    k.kn1 = -k.kn1;
    k.kn2 = -k.kn2;
    let m = Model::new(lattice, k);
    let mut bc = Boundary::new(&m.lattice);
    bc.fix(&m.lattice, &Selection::Face(Face::min(0)), &[0, 1])
        .unwrap();
    bc.traction(&m.lattice, Face::max(0), [1e6, 0.0]).unwrap();
    let mut s = State::new(&m);
    let e = adr::solve(&m, &bc, &mut s, &AdrParams::default()).unwrap_err();
    match &e {
        SolveError::Diverged { step, particle, .. } => {
            assert!(*step > 0 && *particle < m.len());
        }
        other => panic!("expected divergence, got {other}"),
    }
    assert_names(&e.to_string(), &["diverged at step", "particle"]);
    assert!(
        s.u.iter().flatten().all(|c| c.is_finite()),
        "state holds a non-finite value"
    );
}
