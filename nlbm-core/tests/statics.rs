//! Gates of the static solver ([`nlbm_core::solver::statics`]): every
//! method solves the same system to its tolerance (checked against the
//! existing sparse LU of the paper's form and against each other), a
//! prescribed displacement enters as it should, the multigrid iteration
//! count does not grow with the lattice, and the failures are reported as
//! errors.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
mod common;
use common::*;
use nlbm_core::prelude::*;
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams};

/// Clamped `x_min`, traction with shear on `x_max`, a body force, and a
/// prescribed displacement on a patch of `x_max` (so that `K_fc u_c`
/// enters the right-hand side); a hole for a free inner surface.
fn scene<const D: usize>(counts: [usize; D]) -> (Model<D>, Boundary<D>)
where
    Dim<D>: Space<D>,
{
    let spec = LatticeSpec::boxed(0.02, counts).remove(Shape::Ball {
        center: std::array::from_fn(|d| counts[d] as f64 * 0.01),
        radius: 0.025,
    });
    // nu = 0.2: in 3D nu = 0.25 gives ks = 0 (Eq. 12), where the forms coincide
    let m = model(&spec, 0.2, section::<D>(), BondModel::Nlbm);
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    let all: Vec<usize> = (0..D).collect();
    bc.fix(lat, &Selection::Face(Face::min(0)), &all).unwrap();
    let mut t = [0.0; D];
    t[0] = 50e6;
    t[1] = 20e6;
    bc.traction(lat, Face::max(0), t).unwrap();
    let mut g = [0.0; D];
    g[D - 1] = -1e6;
    bc.body_force(lat, &Selection::All, g).unwrap();
    let corner: [f64; D] = std::array::from_fn(|d| counts[d] as f64 * 0.02);
    bc.prescribe(lat, &Selection::Nearest(corner), 1, 2e-5, 0.0)
        .unwrap();
    (m, bc)
}

fn max_rel_diff<const D: usize>(a: &State<D>, b: &State<D>) -> f64 {
    let umax =
        b.u.iter()
            .flat_map(|u| u.iter().map(|c| c.abs()))
            .fold(0.0, f64::max);
    a.u.iter()
        .zip(&b.u)
        .flat_map(|(x, y)| (0..D).map(move |d| (x[d] - y[d]).abs()))
        .fold(0.0, f64::max)
        / umax
}

fn solve<const D: usize>(
    m: &Model<D>,
    bc: &Boundary<D>,
    form: Form,
    method: Method,
    pre: Preconditioner,
) -> (State<D>, statics::StaticInfo)
where
    Dim<D>: Space<D>,
{
    let mut s = State::new(m);
    let p = StaticParams {
        form,
        method,
        preconditioner: pre,
        tolerance: 1e-11,
        // small lattices: one coarsening at least
        coarsest: 60,
        ..StaticParams::default()
    };
    let info = statics::solve(m, bc, &mut s, &p).unwrap();
    (s, info)
}

fn methods_agree<const D: usize>(counts: [usize; D])
where
    Dim<D>: Space<D>,
{
    let (m, bc) = scene(counts);
    // the paper's form: the existing sparse LU is the reference
    let mut exact = State::new(&m);
    direct::solve(&m, &bc, &mut exact).unwrap();
    for (method, pre) in [
        (Method::BiCgStab, Preconditioner::Multigrid),
        (Method::BiCgStab, Preconditioner::Jacobi),
        (Method::Direct, Preconditioner::Identity),
    ] {
        let (s, info) = solve(&m, &bc, Form::Paper, method, pre);
        let err = max_rel_diff(&s, &exact);
        println!("{D}D paper {method:?} {pre:?}: {} it, levels {:?}, residual {:e}, max |u - u_LU| / max |u| = {err:e}", info.iterations, info.levels, info.residual);
        // a Krylov residual of 1e-11 bounds the error by cond(K) 1e-11; the
        // lattices here have cond ~1e3-1e4 (measured errors ~1e-10): 1e-7
        assert!(err < 1e-7, "{method:?} {pre:?}: {err:e}");
        assert!(
            info.residual < 1e-9,
            "{method:?}: residual {:e}",
            info.residual
        );
        if pre == Preconditioner::Multigrid {
            assert!(info.levels.len() >= 2, "no coarse level: {:?}", info.levels);
        }
    }
    // the variational form: Cholesky is the reference
    let (chol, _) = solve(
        &m,
        &bc,
        Form::Variational,
        Method::Direct,
        Preconditioner::Identity,
    );
    for (method, pre) in [
        (Method::Cg, Preconditioner::Multigrid),
        (Method::Cg, Preconditioner::Jacobi),
        (Method::Cg, Preconditioner::Identity),
        (Method::BiCgStab, Preconditioner::Multigrid),
    ] {
        let (s, info) = solve(&m, &bc, Form::Variational, method, pre);
        let err = max_rel_diff(&s, &chol);
        println!("{D}D variational {method:?} {pre:?}: {} it, residual {:e}, max |u - u_chol| / max |u| = {err:e}", info.iterations, info.residual);
        assert!(err < 1e-7, "{method:?} {pre:?}: {err:e}");
    }
    // the two forms are different models: their solutions differ, at the
    // surfaces, by far more than the solver tolerance (measured 1-3 %)
    let diff = max_rel_diff(&chol, &exact);
    println!("{D}D: variational vs paper solution: {diff:e}");
    assert!(diff > 1e-4 && diff < 0.1, "forms differ by {diff:e}");
}

#[test]
fn every_method_solves_the_same_system() {
    methods_agree([16, 9]);
    methods_agree([8, 5, 5]);
}

#[test]
fn multigrid_iterations_do_not_grow_with_size() {
    // the 2D plate of reports/solvers: CG + multigrid took 14, 15, 16, 16
    // iterations from 80x40 to 640x320 (CG + Jacobi: 277 at 80x40, 564 at
    // 160x80: doubling per refinement). Gate: the finer lattice needs at
    // most 1.3x the iterations of the coarser, where Jacobi needs ~2x.
    let its = |n: usize, pre: Preconditioner| {
        let lattice = Lattice::new(&LatticeSpec::boxed(2.0 / n as f64, [n, n / 2])).unwrap();
        let k = calibrate::<2>(
            &elastic(0.15),
            section::<2>(),
            2.0 / n as f64,
            BondModel::Nlbm,
        )
        .unwrap();
        let m = Model::new(lattice, k);
        let mut bc = Boundary::new(&m.lattice);
        bc.fix(&m.lattice, &Selection::Face(Face::min(0)), &[0, 1])
            .unwrap();
        bc.traction(&m.lattice, Face::max(0), [200e6, 0.0]).unwrap();
        let mut s = State::new(&m);
        let p = StaticParams {
            preconditioner: pre,
            ..StaticParams::default()
        };
        statics::solve(&m, &bc, &mut s, &p).unwrap().iterations
    };
    let (mg1, mg2) = (
        its(80, Preconditioner::Multigrid),
        its(160, Preconditioner::Multigrid),
    );
    let (j1, j2) = (
        its(80, Preconditioner::Jacobi),
        its(160, Preconditioner::Jacobi),
    );
    println!("CG+MG {mg1} -> {mg2}, CG+Jacobi {j1} -> {j2}");
    assert!(mg2 as f64 <= 1.3 * mg1 as f64, "multigrid {mg1} -> {mg2}");
    // the control: without a coarse grid the count does grow
    assert!(j2 as f64 >= 1.6 * j1 as f64, "Jacobi {j1} -> {j2}");
}

#[test]
fn failures_are_errors() {
    let (m, bc) = scene([10, 6]);
    let mut s = State::new(&m);
    // too few iterations
    let p = StaticParams {
        preconditioner: Preconditioner::Jacobi,
        max_iterations: 3,
        ..StaticParams::default()
    };
    match statics::solve(&m, &bc, &mut s, &p) {
        Err(SolveError::NoConvergence {
            steps,
            residual,
            tolerance,
        }) => {
            assert_eq!(steps, 3);
            assert!(residual > tolerance);
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
    // CG on the non-symmetric form is refused
    let p = StaticParams {
        form: Form::Paper,
        ..StaticParams::default()
    };
    assert!(matches!(
        statics::solve(&m, &bc, &mut s, &p),
        Err(SolveError::Invalid(_))
    ));
    // a floating body: K is singular
    let mut free = Boundary::new(&m.lattice);
    free.traction(&m.lattice, Face::max(0), [1e6, 0.0]).unwrap();
    for form in [Form::Variational, Form::Paper] {
        let p = StaticParams {
            form,
            method: Method::Direct,
            ..StaticParams::default()
        };
        let mut s = State::new(&m);
        let r = statics::solve(&m, &free, &mut s, &p);
        assert!(
            matches!(r, Err(SolveError::Singular { .. })),
            "{form:?}: {r:?}"
        );
        assert!(s.u.iter().all(|u| u.iter().all(|c| c.is_finite())));
    }
}
