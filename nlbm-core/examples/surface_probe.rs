//! Measures the surface corrections of `nlbm_core::surface`:
//! apparent moduli of a bar in uniaxial tension, the energy of a whole body
//! under random homogeneous strains, and the force patch test, each with
//! every correction method and without.
//!
//! `cargo run --release -p nlbm-core --example surface_probe -- bar 20 0.2`
//! `cargo run --release -p nlbm-core --example surface_probe -- energy 20 0.2`

#![allow(clippy::unwrap_used, clippy::expect_used)] // a probe: a failure is a message

use nlbm_core::material::hooke_stress;
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method as Krylov, Preconditioner, StaticParams};
use nlbm_core::strain::BondState;
use nlbm_core::surface::{BondFactors, FitParams, Method};
use rand::{Rng, SeedableRng};

#[path = "../benches/common/cputime.rs"]
#[allow(dead_code)]
mod cputime;

// the integration tests' bar, material and energy check
#[path = "../tests/common/mod.rs"]
mod common;
use common::{affine, body_energy_error, elastic, random_strain, E};

fn methods(args: &[String]) -> Vec<Option<Method>> {
    let mut p = FitParams::default();
    for a in args {
        if let Some(v) = a.strip_prefix("reg=") {
            p.regularisation = v.parse().expect("reg=NUMBER");
        }
        if let Some(v) = a.strip_prefix("depth=") {
            p.depth = v.parse().expect("depth=N");
        }
    }
    let all = vec![
        None,
        Some(Method::Volume),
        Some(Method::EnergyProbe),
        Some(Method::LineEnd),
        Some(Method::EnergyFit(p)),
        Some(Method::ForceFit(p)),
    ];
    let pick: Vec<&String> = args.iter().filter(|a| a.starts_with("m=")).collect();
    if pick.is_empty() {
        return all;
    }
    all.into_iter()
        .filter(|m| {
            let name = m.map_or("none", |m| m.name());
            pick.iter().any(|a| &a[2..] == name)
        })
        .collect()
}

fn corrected<const D: usize>(model: Model<D>, method: Option<Method>) -> Model<D>
where
    Dim<D>: Space<D>,
{
    match method {
        None => model,
        Some(m) => {
            let t = std::time::Instant::now();
            let f =
                BondFactors::compute(&model.lattice, model.lattice.bonds(), &model.stiffness, m)
                    .expect("factors");
            let r = f.range(&model.lattice);
            eprintln!(
                "  {}: {} particles corrected, g_n {:.3}..{:.3}, g_t {:.3}..{:.3} ({:.2} s)",
                m.name(),
                f.corrected_particles(),
                r.0,
                r.1,
                r.2,
                r.3,
                t.elapsed().as_secs_f64()
            );
            model.with_surface(f).expect("same lattice")
        }
    }
}

fn build<const D: usize>(counts: [usize; D], nu: f64, bonds: BondModel) -> Model<D>
where
    Dim<D>: Space<D>,
{
    common::model(
        &LatticeSpec::boxed(0.02, counts),
        nu,
        common::section::<D>(),
        bonds,
    )
}

/// The bar of the integration tests (`common::uniaxial`), solved
/// statically: `(E, nu, iterations)`.
fn uniaxial<const D: usize>(model: &Model<D>, form: Form) -> (f64, f64, usize)
where
    Dim<D>: Space<D>,
{
    let a = common::uniaxial_with(model, |m, bc, state| {
        let params = StaticParams {
            form,
            method: Krylov::BiCgStab,
            preconditioner: Preconditioner::Multigrid,
            tolerance: 1e-10,
            max_iterations: 500,
            ..StaticParams::default()
        };
        match statics::solve(m, bc, state, &params) {
            Ok(i) => i.iterations,
            Err(e) => {
                println!("    solve failed: {e}");
                0
            }
        }
    });
    (a.youngs, a.poisson, a.iterations)
}

/// Whole-body energy under random homogeneous strains against
/// `1/2 eps:C:eps V` (V the cells' volume), and the force patch test.
fn energy<const D: usize>(model: &Model<D>, nu: f64, samples: usize)
where
    Dim<D>: Space<D>,
{
    let (rms, worst) = body_energy_error(model, nu, samples);
    let lat = &model.lattice;
    let bonds = BondState::new(lat);
    let n = model.len();
    let a = lat.spacing();
    let mut rng = rand::rngs::StdRng::seed_from_u64(15);
    let mut worst_f: f64 = 0.0;
    let mut sum_f2 = 0.0;
    for _ in 0..samples {
        let e = random_strain::<D>(&mut rng);
        let u = affine(lat, &e);
        let s = hooke_stress(&elastic(nu), common::section::<D>(), &e);
        // force patch test: internal force + sigma N / a on exposed faces
        let mut eps = vec![[[0.0; D]; D]; n];
        let mut f = vec![[0.0; D]; n];
        model.internal_forces(&bonds, &u, &mut eps, &mut f);
        let scale: f64 = (0..D).map(|p| s[p][0] * s[p][0]).sum::<f64>().sqrt() / a;
        for i in 0..n {
            let mut r = f[i];
            for k in 0..<Dim<D> as Space<D>>::FIRST_NEIGHBOURS {
                if lat.bonds()[i] >> k & 1 == 0 {
                    let o = <Dim<D> as Space<D>>::STENCIL[k];
                    for p in 0..D {
                        let sn: f64 = (0..D).map(|q| s[p][q] * f64::from(o[q])).sum();
                        r[p] += sn / a;
                    }
                }
            }
            let m = (0..D).map(|p| r[p] * r[p]).sum::<f64>().sqrt() / scale;
            worst_f = worst_f.max(m);
            sum_f2 += m * m;
        }
    }
    println!(
        "    energy / (W V_cells) - 1: rms {rms:.3e}, worst {worst:.3e}; force patch test misfit / (|sigma|/a): rms {:.3e}, worst {worst_f:.3e}",
        (sum_f2 / (n * samples) as f64).sqrt(),
    );
}

fn force_time<const D: usize>(model: &Model<D>, reps: usize) -> f64
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let bonds = BondState::new(&model.lattice);
    let mut rng = rand::rngs::StdRng::seed_from_u64(16);
    let u: Vec<Vector<D>> = (0..n)
        .map(|_| std::array::from_fn(|_| 1e-6 * rng.random_range(-1.0..1.0)))
        .collect();
    let mut eps = vec![[[0.0; D]; D]; n];
    let mut f = vec![[0.0; D]; n];
    model.internal_forces(&bonds, &u, &mut eps, &mut f);
    let t0 = cputime::process_cpu_ns();
    for _ in 0..reps {
        model.internal_forces(&bonds, &u, &mut eps, &mut f);
    }
    (cputime::process_cpu_ns() - t0) as f64 * 1e-9
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map(String::as_str).unwrap_or("bar");
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let nu: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.2);
    let classical = args.iter().any(|a| a == "classical");
    let variational = args.iter().any(|a| a == "variational");
    let two_d = args.iter().any(|a| a == "2d");
    let bonds = if classical {
        BondModel::Classical
    } else if args.iter().any(|a| a == "dilatation") {
        BondModel::NlbmDilatation
    } else {
        BondModel::Nlbm
    };
    let form = if variational {
        Form::Variational
    } else {
        Form::Paper
    };
    for m in methods(&args) {
        let name = m.map_or("none", |m| m.name());
        match (what, two_d) {
            ("bar", false) => {
                let model = corrected(build::<3>([n, n / 2, n / 2], nu, bonds), m);
                let (e, nr, it) = uniaxial(&model, form);
                println!(
                    "3D {n}x{}x{} {bonds:?} {form} nu_in={nu} {name:>12}: E/E0 = {:.5}, nu = {:.5} ({it} it)",
                    n / 2,
                    n / 2,
                    e / E,
                    nr
                );
            }
            ("bar", true) => {
                let model = corrected(build::<2>([n, n / 2], nu, bonds), m);
                let (e, nr, it) = uniaxial(&model, form);
                println!(
                    "2D ps {n}x{} {bonds:?} {form} nu_in={nu} {name:>12}: E/E0 = {:.5}, nu = {:.5} ({it} it)",
                    n / 2,
                    e / E,
                    nr
                );
            }
            ("energy", false) => {
                let model = corrected(build::<3>([n, n / 2, n / 2], nu, bonds), m);
                println!("3D {n}x{}x{} nu={nu} {name}:", n / 2, n / 2);
                energy(&model, if classical { 0.25 } else { nu }, 20);
            }
            ("energy", true) => {
                let model = corrected(build::<2>([n, n / 2], nu, bonds), m);
                println!("2D ps {n}x{} nu={nu} {name}:", n / 2);
                energy(&model, if classical { 1.0 / 3.0 } else { nu }, 20);
            }
            ("time", false) => {
                let model = corrected(build::<3>([n, n / 2, n / 2], nu, bonds), m);
                let reps = 20;
                let t = force_time(&model, reps);
                println!(
                    "3D {n}x{}x{} {bonds:?} nu={nu} {name:>12}: {:.3} ms CPU per force evaluation, {:.2} M particle updates per CPU-second ({} particles, {} corrected)",
                    n / 2,
                    n / 2,
                    1e3 * t / reps as f64,
                    (model.len() * reps) as f64 / t * 1e-6,
                    model.len(),
                    model.surface().map_or(0, |s| s.corrected_particles())
                );
            }
            _ => eprintln!("usage: surface_probe bar|energy|time N NU [classical] [variational] [2d] [m=METHOD]"),
        }
    }
}
