//! Gates: a bar in uniaxial tension reads the Young's modulus and Poisson's
//! ratio it was calibrated for, the classical lattice reads its fixed
//! Poisson's ratio, and the free-surface error falls as the lattice is
//! refined. Traction on `x_max`, roller on `x_min`, moduli from an affine
//! fit over the central half of every axis (see `common::uniaxial`).
//!
//! Values measured when the gates were set (ADR, tolerance 1e-8; the same
//! to six digits at 1e-10):
//!
//! | lattice | model | nu in | E/E0 | nu read |
//! |---|---|---|---|---|
//! | 2D ps 20x10 | NLBM | 0.2 | 0.96301 | 0.19675 |
//! | 2D ps 40x20 | NLBM | 0.2 | 0.98169 | 0.19815 |
//! | 2D ps 80x40 | NLBM | 0.2 | 0.99087 | 0.19904 |
//! | 2D ps 80x40 | NLBM | 0.3 | 0.99267 | 0.29958 |
//! | 3D 20x10x10 | NLBM | 0.2 | 0.93155 | 0.20683 |
//! | 3D 40x20x20 | NLBM | 0.2 | 0.96580 | 0.20310 |
//! | 2D ps 40x20 | classical | any | 0.98675 | 0.33292 |
//! | 3D 20x10x10 | classical | any | 0.92833 | 0.26044 |
//! | 3D 40x20x20 | classical | any | 0.96395 | 0.25490 |

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;

fn params() -> AdrParams {
    AdrParams {
        tolerance: 1e-8,
        ..AdrParams::default()
    }
}

fn plate(n: usize, nu: f64, bonds: BondModel) -> Apparent {
    let m = model(
        &LatticeSpec::boxed(0.02, [n, n / 2]),
        nu,
        section::<2>(),
        bonds,
    );
    report(
        &format!("2D plane stress {n}x{}", n / 2),
        bonds,
        nu,
        uniaxial(&m, &params()),
    )
}

/// Prints the measured moduli, so that `cargo test --release --test
/// uniaxial -- --nocapture` reproduces the table above.
fn report(lattice: &str, bonds: BondModel, nu: f64, a: Apparent) -> Apparent {
    println!(
        "{lattice} {bonds:?} nu_in={nu}: E/E0 = {:.5}, nu = {:.5} ({} ADR steps)",
        a.youngs / E,
        a.poisson,
        a.iterations
    );
    a
}

fn block(n: usize, nu: f64, bonds: BondModel) -> Apparent {
    let m = model(
        &LatticeSpec::boxed(0.02, [n, n / 2, n / 2]),
        nu,
        Section::Solid,
        bonds,
    );
    report(
        &format!("3D {n}x{}x{}", n / 2, n / 2),
        bonds,
        nu,
        uniaxial(&m, &params()),
    )
}

#[test]
fn plane_stress_plate_reads_its_moduli_and_converges() {
    for nu in [0.2, 0.3] {
        let fine = plate(80, nu, BondModel::Nlbm);
        // acceptance gate: 1.5 % at 80x40 (measured 0.9 % in E; the model
        // notes predict 0.9 % for the free-surface softening at this size)
        assert!(
            rel(fine.youngs, E) < 0.015,
            "nu={nu}: E/E0 = {}",
            fine.youngs / E
        );
        assert!(
            rel(fine.poisson, nu) < 0.015,
            "nu={nu}: nu read {}",
            fine.poisson
        );
        // mixing the paper's 2D ks with the 3D-form energy reads 0.263 at
        // nu = 0.2: far outside this gate
    }
    // refinement: the error in E halves with each doubling (first order,
    // a surface effect); assert it falls monotonically
    let errs: Vec<f64> = [20, 40, 80]
        .iter()
        .map(|&n| rel(plate(n, 0.2, BondModel::Nlbm).youngs, E))
        .collect();
    assert!(
        errs[0] > errs[1] && errs[1] > errs[2],
        "E errors {errs:?} do not fall"
    );
}

#[test]
fn block_3d_reads_its_moduli_and_converges() {
    let nu = 0.2;
    let coarse = block(20, nu, BondModel::Nlbm);
    let fine = block(40, nu, BondModel::Nlbm);
    // acceptance gates at 40x20x20: nu within 3 % (measured 1.6 %), E
    // within 5 % (measured 3.4 %: free surfaces soften a coarse lattice)
    assert!(rel(fine.poisson, nu) < 0.03, "nu read {}", fine.poisson);
    assert!(rel(fine.youngs, E) < 0.05, "E/E0 = {}", fine.youngs / E);
    // the errors fall on refinement ...
    assert!(rel(fine.youngs, E) < rel(coarse.youngs, E));
    assert!(rel(fine.poisson, nu) < rel(coarse.poisson, nu));
    // ... at first order: Richardson extrapolation of the two sizes lands on
    // the input (measured: E 1.0000, nu 0.1994); 1 % leaves room for the
    // second-order remainder
    let e_inf = 2.0 * fine.youngs - coarse.youngs;
    let nu_inf = 2.0 * fine.poisson - coarse.poisson;
    assert!(rel(e_inf, E) < 0.01, "extrapolated E/E0 = {}", e_inf / E);
    assert!(rel(nu_inf, nu) < 0.01, "extrapolated nu = {nu_inf}");
}

#[test]
fn classical_lattice_has_a_fixed_poisson_ratio() {
    // plane stress, whatever nu is asked for: 1/3 (measured 0.33292 at
    // 40x20; gate 1 %)
    for nu in [0.0, 0.2] {
        let p = plate(40, nu, BondModel::Classical);
        assert!(
            rel(p.poisson, 1.0 / 3.0) < 0.01,
            "asked {nu}: read {}",
            p.poisson
        );
    }
    // 3D: 1/4. The free surfaces bias a coarse block (0.2604 at 20x10x10,
    // 0.2549 at 40x20x20: first order in the spacing), so the 1 % gate is
    // applied to the Richardson extrapolation of the two sizes (measured
    // 0.2494); the 40x20x20 value itself is gated at 3 %.
    let coarse = block(20, 0.2, BondModel::Classical);
    let fine = block(40, 0.2, BondModel::Classical);
    assert!(
        rel(fine.poisson, 0.25) < 0.03,
        "40x20x20 reads {}",
        fine.poisson
    );
    let nu_inf = 2.0 * fine.poisson - coarse.poisson;
    assert!(rel(nu_inf, 0.25) < 0.01, "extrapolated nu = {nu_inf}");
}
