//! Gates of the static solver ([`nlbm_core::solver::statics`]): every
//! method solves the same system to its tolerance (checked against the
//! existing sparse LU of the paper's form and against each other), a
//! prescribed displacement enters as it should, the multigrid iteration
//! count does not grow with the lattice, and the failures are reported as
//! errors.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;
use nlbm_core::solver::backend::{LinearBackend, LinearSolve};
use nlbm_core::solver::operator::{Form, Operator};
use nlbm_core::solver::sparse::CsrMatrix;
use nlbm_core::solver::statics::{self, Method, Preconditioner, StaticParams, StaticSolver};
use nlbm_core::stability::TangentialForm;
use nlbm_core::strain::BondState;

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

/// A test-only backend on the assembled matrix: dense LU with partial
/// pivoting of `K_ff` ([`CsrMatrix`]), the way a PETSc or hypre backend
/// would take the matrix and the free-DOF map.
struct DenseLu<const D: usize> {
    op: Operator<D>,
    matrix: Option<CsrMatrix>,
    /// Row-major `L U` of the row-permuted `K_ff`, and the row permutation.
    lu: Option<(Vec<f64>, Vec<usize>)>,
}

impl<const D: usize> DenseLu<D> {
    fn new(op: Operator<D>) -> Self {
        Self {
            op,
            matrix: None,
            lu: None,
        }
    }
}

fn dense_lu(k: &CsrMatrix) -> Result<(Vec<f64>, Vec<usize>), SolveError> {
    let n = k.rows();
    let mut a = vec![0.0; n * n];
    for (r, c, v) in k.entries() {
        a[r * n + c] = v;
    }
    let mut perm: Vec<usize> = (0..n).collect();
    for j in 0..n {
        let p = (j..n)
            .max_by(|&x, &y| a[x * n + j].abs().total_cmp(&a[y * n + j].abs()))
            .unwrap();
        if a[p * n + j] == 0.0 {
            return Err(SolveError::Singular {
                detail: format!("dense LU: zero pivot in column {j}"),
            });
        }
        if p != j {
            for c in 0..n {
                a.swap(p * n + c, j * n + c);
            }
            perm.swap(p, j);
        }
        for r in j + 1..n {
            let l = a[r * n + j] / a[j * n + j];
            a[r * n + j] = l;
            if l != 0.0 {
                for c in j + 1..n {
                    a[r * n + c] -= l * a[j * n + c];
                }
            }
        }
    }
    Ok((a, perm))
}

impl<const D: usize> LinearBackend<D> for DenseLu<D>
where
    Dim<D>: Space<D>,
{
    fn operator(&self) -> &Operator<D> {
        &self.op
    }

    fn operator_mut(&mut self) -> &mut Operator<D> {
        &mut self.op
    }

    fn break_bonds(
        &mut self,
        model: &Model<D>,
        broken: &[(usize, usize)],
    ) -> Result<(), SolveError> {
        if !self.op.break_bonds(model, broken).is_empty() {
            self.matrix = None;
            self.lu = None;
        }
        Ok(())
    }

    fn prepare(&mut self, model: &Model<D>) -> Result<(), SolveError> {
        if self.matrix.is_none() {
            let k = self.op.assemble(model);
            self.lu = Some(dense_lu(&k)?);
            self.matrix = Some(k);
        }
        Ok(())
    }

    fn matrix(&self) -> Option<&CsrMatrix> {
        self.matrix.as_ref()
    }

    fn is_direct(&self) -> bool {
        true
    }

    fn solve(
        &mut self,
        model: &Model<D>,
        rhs: &[Vector<D>],
        x: &mut [Vector<D>],
    ) -> Result<LinearSolve, SolveError> {
        self.prepare(model)?;
        let (a, perm) = self.lu.as_ref().unwrap();
        let b = self.op.dofs().to_unknowns(rhs);
        let n = b.len();
        let mut y: Vec<f64> = perm.iter().map(|&p| b[p]).collect();
        for r in 0..n {
            for c in 0..r {
                y[r] -= a[r * n + c] * y[c];
            }
        }
        for r in (0..n).rev() {
            for c in r + 1..n {
                y[r] -= a[r * n + c] * y[c];
            }
            y[r] /= a[r * n + r];
        }
        self.op.dofs().to_field(&y, x);
        Ok(LinearSolve {
            iterations: 0,
            krylov_residual: f64::NAN,
            history: Vec::new(),
            setup_seconds: 0.0,
        })
    }
}

fn max_rel_field<const D: usize>(a: &[Vector<D>], b: &[Vector<D>]) -> f64 {
    let scale = b
        .iter()
        .flat_map(|v| v.iter().map(|c| c.abs()))
        .fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..D).map(move |d| (x[d] - y[d]).abs()))
        .fold(0.0, f64::max)
        / scale
}

/// A backend supplied by the user solves a 3D block through the static
/// solver, before and after bonds break, and matches the built-in direct
/// solve (sparse LU of the paper's form, sparse Cholesky of the
/// variational one) to 1e-12 of the largest displacement: both factor the
/// same `K_ff` with the same right-hand side exactly, in another
/// elimination order, so they differ by round-off of order
/// `cond(K_ff) * eps` (measured: 2.3e-14 at most, both forms, before and
/// after the cut). The assembled matrix is `K` of the matrix-free operator:
/// `K x` of both agree to 1e-13 of its largest entry (measured 1e-15; the
/// sums differ only in order).
#[test]
fn a_user_backend_solves_a_block() {
    let (m, bc) = scene([8, 5, 4]);
    let bonds = BondState::new(&m.lattice);
    for form in [Form::Paper, Form::Variational] {
        let builtin = StaticParams {
            form,
            method: Method::Direct,
            ..StaticParams::default()
        };
        let mut reference = State::new(&m);
        let ri = statics::solve(&m, &bc, &mut reference, &builtin).unwrap();
        let op = Operator::new(&m, &bonds, bc.constrained(), form);
        let mut mine = State::new(&m);
        let info =
            statics::solve_with_backend(&m, &bc, &mut mine, Box::new(DenseLu::new(op))).unwrap();
        let diff = max_rel_diff(&mine, &reference);
        assert!(diff < 1e-12, "{form}: relative difference {diff:e}");
        assert_eq!(info.unknowns, ri.unknowns);
        assert_eq!(info.nonzeros, ri.nonzeros);
        assert!(
            info.residual < 1e-10,
            "{form}: residual {:e}",
            info.residual
        );

        // the CSR matrix is the operator: K x from both agree to round-off
        let mut op = Operator::new(&m, &bonds, bc.constrained(), form);
        let k = op.assemble(&m);
        assert_eq!(k.rows(), op.dofs().unknowns());
        for j in 0..k.rows() {
            let (i, c) = k.dof(j);
            assert_eq!(op.dofs().of(i, c), Some(j));
        }
        let x: Vec<Vector<3>> = (0..m.len())
            .map(|i| {
                std::array::from_fn(|d| {
                    if bc.constrained()[i] >> d & 1 == 1 {
                        0.0
                    } else {
                        ((i * 7 + d * 3) % 11) as f64 * 1e-6 - 5e-6
                    }
                })
            })
            .collect();
        let mut y_free = vec![[0.0; 3]; m.len()];
        op.apply(&m, &x, &mut y_free);
        let mut y = vec![0.0; k.rows()];
        k.mul(&op.dofs().to_unknowns(&x), &mut y);
        let mut y_csr = vec![[0.0; 3]; m.len()];
        op.dofs().to_field(&y, &mut y_csr);
        let diff = max_rel_field(&y_csr, &y_free);
        assert!(diff < 1e-13, "{form}: K x differs by {diff:e}");

        // through a kept solver, after bonds break: the same cut in both
        let mut builtin = StaticSolver::new(&m, &bonds, bc.constrained(), &builtin).unwrap();
        let op = Operator::new(&m, &bonds, bc.constrained(), form);
        let mut user = StaticSolver::with_backend(Box::new(DenseLu::new(op)));
        let centre = m.len() / 2;
        let cut: Vec<(usize, usize)> = (0..26)
            .filter(|&k| bonds.is_intact(centre, k))
            .take(4)
            .map(|k| (centre, k))
            .collect();
        assert!(!cut.is_empty());
        let mut uc = vec![[0.0; 3]; m.len()];
        bc.impose(&mut uc);
        for solver in [&mut builtin, &mut user] {
            solver.break_bonds(&m, &cut).unwrap();
        }
        let mut xs = Vec::new();
        for solver in [&mut builtin, &mut user] {
            let rhs = solver.rhs(&m, &uc, bc.body_forces()).unwrap();
            let mut x = vec![[0.0; 3]; m.len()];
            solver.solve(&m, &rhs, &mut x).unwrap();
            xs.push(x);
        }
        let diff = max_rel_field(&xs[1], &xs[0]);
        assert!(diff < 1e-12, "{form}, cut: relative difference {diff:e}");
        assert_eq!(user.bonds().intact(), builtin.bonds().intact());
    }
}

/// The analysis forms map to the solver's: the pairwise one has no kernel.
#[test]
fn solver_forms_of_analysis_forms() {
    assert_eq!(Form::try_from(TangentialForm::Paper), Ok(Form::Paper));
    assert_eq!(
        Form::try_from(TangentialForm::Variational),
        Ok(Form::Variational)
    );
    assert!(Form::try_from(TangentialForm::Pairwise).is_err());
    for f in [Form::Paper, Form::Variational] {
        assert_eq!(TangentialForm::from(f).name(), f.name());
    }
}

/// Galerkin coarse operators (with the interpolation that stays linear up
/// to the last layer) precondition the same solve: on the 3D scene with a
/// hole, a clamped face and a prescribed patch, at even counts (every axis
/// extrapolates its last layer), BiCGSTAB on the paper's form and CG on the
/// variational one reach the sparse LU's displacements to the tolerance of
/// [`methods_agree`], over three levels.
#[test]
fn galerkin_coarse_levels_solve_the_same_system() {
    use nlbm_core::solver::multigrid::CoarseOperator;
    let (m, bc) = scene([12, 8, 10]);
    for (form, method) in [
        (Form::Paper, Method::BiCgStab),
        (Form::Variational, Method::Cg),
    ] {
        let mut exact = State::new(&m);
        let direct = StaticParams {
            form,
            method: Method::Direct,
            ..StaticParams::default()
        };
        statics::solve(&m, &bc, &mut exact, &direct).unwrap();
        let mut s = State::new(&m);
        let p = StaticParams {
            form,
            method,
            tolerance: 1e-11,
            coarsest: 60,
            coarse_operator: CoarseOperator::Galerkin,
            ..StaticParams::default()
        };
        let info = statics::solve(&m, &bc, &mut s, &p).unwrap();
        let err = max_rel_diff(&s, &exact);
        println!(
            "3D {form} {method:?} Galerkin: {} it, levels {:?}, max |u - u_LU| / max |u| = {err:e}",
            info.iterations, info.levels
        );
        assert!(info.levels.len() >= 3, "levels {:?}", info.levels);
        assert!(err < 1e-7, "{form}: {err:e}");
    }
}
