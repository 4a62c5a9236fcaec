//! The scene's input check judges the lattice the scene's solver uses: the
//! stability bounds of `[solver] form` for a static solve, the paper's
//! form (what relaxation uses) otherwise. The bounds are those of
//! `nlbm_core::stability::validity` (Bloch analysis): in plane stress the
//! paper's tangential form is unstable below nu = -0.8777, the variational
//! form has no bound there.

use nlbm_cases::scene::Scene;

/// Memory limit of the built scenes [bytes] (the plate has 200 particles).
const LIMIT: u128 = 100_000_000;

/// A 20 x 10 plane-stress plate at nu = -0.9 with the `[solver]` table
/// `solver`, clamped on x_min and pulled on x_max (an elastic scene).
fn plate(solver: &str) -> String {
    format!(
        r#"
[lattice]
dim = 2
spacing = 1.0e-3
extent = [0.02, 0.01]
plane = "stress"
thickness = 1.0e-3

[material]
youngs_modulus = 70e9
poisson_ratio = -0.9
density = 2700

{solver}

[[boundary]]
select = {{ face = "x_min" }}
fix = ["x", "y"]

[[boundary]]
select = {{ face = "x_max" }}
traction = [100e6, 0.0]
"#
    )
}

fn build(solver: &str) -> Result<(), String> {
    let scene = Scene::parse("plate.toml", &plate(solver)).map_err(|e| e.to_string())?;
    scene.build(LIMIT).map(|_| ()).map_err(|e| e.to_string())
}

#[test]
fn the_input_check_uses_the_solvers_tangential_form() {
    // relaxation and a static solve of the paper's form: refused on the key,
    // with the bound
    for solver in ["", "[solver]\nmethod = \"static\"\nform = \"paper\""] {
        let e = build(solver).expect_err("the paper form is unstable at nu = -0.9");
        assert!(
            e.contains("material.poisson_ratio") && e.contains("unstable below nu = -0.8777"),
            "{solver:?}: {e}"
        );
    }
    // the variational form is stable there: the same scene builds
    build("[solver]\nmethod = \"static\"\nform = \"variational\"")
        .expect("the variational form has no lower bound in plane stress");
}
