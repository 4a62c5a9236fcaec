//! Measures the surface corrections of `nlbm_core::surface` (issue 15):
//! apparent moduli of a bar in uniaxial tension, the energy of a whole body
//! under random homogeneous strains, and the force patch test, each with
//! every correction method and without.
//!
//! `cargo run --release -p nlbm-core --example surface_probe -- bar 20 0.2`
//! `cargo run --release -p nlbm-core --example surface_probe -- energy 20 0.2`

#![allow(clippy::unwrap_used, clippy::expect_used)] // a probe: a failure is a message

use nlbm_core::analysis::affine_gradient;
use nlbm_core::prelude::*;
use nlbm_core::solver::statics::{self, Method as Krylov, Preconditioner, StaticParams};
use nlbm_core::stability::TangentialForm;
use nlbm_core::strain::{compute_strain, BondState};
use nlbm_core::surface::{BondFactors, FitParams, Method};
use rand::{Rng, SeedableRng};

#[path = "../benches/common/cputime.rs"]
#[allow(dead_code)]
mod cputime;

const E: f64 = 200e9;

fn elastic(nu: f64) -> Elastic {
    Elastic {
        youngs_modulus: E,
        poisson_ratio: nu,
        density: 7850.0,
    }
}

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
    let a = 0.02;
    let lat = Lattice::new(&LatticeSpec::boxed(a, counts)).unwrap();
    let section = if D == 3 {
        Section::Solid
    } else {
        Section::PlaneStress { thickness: a }
    };
    let k = calibrate::<D>(&elastic(nu), section, a, bonds).unwrap();
    Model::new(lat, k)
}

/// Uniaxial tension: traction on x_max, roller on x_min, pins; moduli from
/// the affine fit over the central half (as nlbm-core/tests/common).
fn uniaxial<const D: usize>(model: &Model<D>, form: TangentialForm) -> (f64, f64, usize)
where
    Dim<D>: Space<D>,
{
    let sigma = 200e6;
    let lat = &model.lattice;
    let a = lat.spacing();
    let ext: [f64; D] = std::array::from_fn(|d| lat.counts()[d] as f64 * a);
    let mut bc = Boundary::new(lat);
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0]).unwrap();
    let mut t = [0.0; D];
    t[0] = sigma;
    bc.traction(lat, Face::max(0), t).unwrap();
    let mid: [f64; D] = std::array::from_fn(|d| if d == 0 { 0.0 } else { ext[d] / 2.0 });
    let lateral: Vec<usize> = (1..D).collect();
    bc.fix(lat, &Selection::Nearest(mid), &lateral).unwrap();
    if D == 3 {
        let mut p = mid;
        p[2] = ext[2];
        bc.fix(lat, &Selection::Nearest(p), &[1]).unwrap();
    }
    let mut state = State::new(model);
    let params = StaticParams {
        form,
        method: Krylov::BiCgStab,
        preconditioner: Preconditioner::Multigrid,
        tolerance: 1e-10,
        max_iterations: 500,
        ..StaticParams::default()
    };
    let info = match statics::solve(model, &bc, &mut state, &params) {
        Ok(i) => i,
        Err(e) => {
            println!("    solve failed: {e}");
            return (f64::NAN, f64::NAN, 0);
        }
    };
    let region = Selection::Box {
        min: std::array::from_fn(|d| 0.25 * ext[d]),
        max: std::array::from_fn(|d| 0.75 * ext[d]),
    };
    let g = affine_gradient(lat, &state.u, &region).unwrap();
    let exx = g[0][0];
    let lat_strain: f64 = (1..D).map(|d| g[d][d]).sum::<f64>() / (D - 1) as f64;
    (sigma / exx, -lat_strain / exx, info.iterations)
}

fn hooke<const D: usize>(eps: &Tensor<D>, nu: f64, plane_stress: bool) -> (f64, Tensor<D>) {
    let mu = E / (2.0 * (1.0 + nu));
    let lambda = if plane_stress {
        E * nu / (1.0 - nu * nu)
    } else {
        E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    };
    let tr: f64 = (0..D).map(|d| eps[d][d]).sum();
    let s: Tensor<D> = std::array::from_fn(|p| {
        std::array::from_fn(|q| 2.0 * mu * eps[p][q] + if p == q { lambda * tr } else { 0.0 })
    });
    let w: f64 = (0..D)
        .flat_map(|p| (0..D).map(move |q| (p, q)))
        .map(|(p, q)| 0.5 * s[p][q] * eps[p][q])
        .sum();
    (w, s)
}

/// Whole-body energy under random homogeneous strains against
/// `1/2 eps:C:eps V` (V the cells' volume), and the force patch test.
fn energy<const D: usize>(model: &Model<D>, nu: f64, samples: usize)
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let bonds = BondState::new(lat);
    let n = model.len();
    let a = lat.spacing();
    let vol = n as f64 * model.stiffness.cell_volume;
    let mut rng = rand::rngs::StdRng::seed_from_u64(15);
    let mut worst: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut worst_f: f64 = 0.0;
    let mut sum_f2 = 0.0;
    let mut nf = 0usize;
    let plane_stress = D == 2;
    for _ in 0..samples {
        let e: Tensor<D> = {
            let mut m = [[0.0; D]; D];
            for p in 0..D {
                for q in p..D {
                    let x = 1e-3 * rng.random_range(-1.0..1.0);
                    m[p][q] = x;
                    m[q][p] = x;
                }
            }
            m
        };
        let u: Vec<Vector<D>> = (0..n)
            .map(|i| {
                let x = lat.position(i);
                std::array::from_fn(|p| (0..D).map(|q| e[p][q] * x[q]).sum())
            })
            .collect();
        let mut eps = vec![[[0.0; D]; D]; n];
        compute_strain(lat, &bonds, &u, &mut eps);
        let got = model.stored_energy(&bonds, &u, &eps);
        let (w, s) = hooke(&e, nu, plane_stress);
        let want = w * vol;
        let rel = got / want - 1.0;
        worst = worst.max(rel.abs());
        sum2 += rel * rel;
        // force patch test: internal force + sigma N / a on exposed faces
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
            nf += 1;
        }
    }
    println!(
        "    energy / (W V_cells) - 1: rms {:.3e}, worst {:.3e}; force patch test misfit / (|sigma|/a): rms {:.3e}, worst {:.3e}",
        (sum2 / samples as f64).sqrt(),
        worst,
        (sum_f2 / nf as f64).sqrt(),
        worst_f
    );
}

/// Process CPU time [s] of `reps` force evaluations of a random field.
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
        TangentialForm::Variational
    } else {
        TangentialForm::Paper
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
