//! The linear operator of a static solve: the tangential form whose force
//! kernel defines `K` ([`Form`]) and the [`Operator`] a linear backend
//! ([`super::backend`]) solves with: a bond state, the kernel of the form
//! on it and the free degrees of freedom of the constraints. `K = -d f_int
//! / d u` is linear in `u`, so the kernel applied to `x` is `-K x`, and
//! probing it ([`super::stiffness`]) gives the assembled matrix
//! ([`CsrMatrix`]).

use super::sparse::{assemble, CsrMatrix, FreeDofs};
use crate::force::Model;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::stability::form::TangentialForm;
use crate::strain::BondState;
use crate::variational::VariationalForces;
use std::fmt;
use thiserror::Error;

/// The tangential form a static solve uses: the two that have a force
/// kernel. The stability analysis has a third, pairwise form
/// ([`TangentialForm`]), which is an analysis model only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Form {
    /// The paper's pair force with the least-squares strain
    /// ([`Model::internal_forces`]): non-symmetric `K`.
    Paper,
    /// The gradient of the lattice energy of the least-squares strain
    /// ([`VariationalForces`]): symmetric `K`, positive definite when the
    /// lattice is stable and the rigid-body motions are held.
    Variational,
}

impl Form {
    /// `paper`, `variational`: the names of [`TangentialForm::name`].
    pub fn name(&self) -> &'static str {
        TangentialForm::from(*self).name()
    }

    /// Whether `K` of this form is symmetric.
    pub fn is_symmetric(&self) -> bool {
        *self == Form::Variational
    }
}

impl fmt::Display for Form {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl From<Form> for TangentialForm {
    fn from(form: Form) -> Self {
        match form {
            Form::Paper => TangentialForm::Paper,
            Form::Variational => TangentialForm::Variational,
        }
    }
}

/// An analysis form that has no force kernel, so no static solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error(
    "the {0} tangential form has no force kernel and cannot be solved; solve the paper's or \
     the variational form"
)]
pub struct NoKernel(pub TangentialForm);

impl TryFrom<TangentialForm> for Form {
    type Error = NoKernel;

    /// The solver form of an analysis form.
    ///
    /// # Errors
    /// [`NoKernel`] for [`TangentialForm::Pairwise`].
    fn try_from(form: TangentialForm) -> Result<Self, NoKernel> {
        match form {
            TangentialForm::Paper => Ok(Form::Paper),
            TangentialForm::Variational => Ok(Form::Variational),
            TangentialForm::Pairwise => Err(NoKernel(form)),
        }
    }
}

/// The force kernel of one form.
pub(crate) enum Kernel<const D: usize> {
    /// [`Model::internal_forces`], with its strain scratch.
    Paper(Vec<Tensor<D>>),
    /// [`VariationalForces`].
    Variational(VariationalForces<D>),
}

impl<const D: usize> Kernel<D>
where
    Dim<D>: Space<D>,
{
    pub fn new(model: &Model<D>, bonds: &BondState<D>, form: Form) -> Self {
        match form {
            Form::Variational => Self::Variational(VariationalForces::new(model, bonds)),
            Form::Paper => Self::Paper(vec![[[0.0; D]; D]; model.len()]),
        }
    }

    /// Internal force density [N/m^3] for displacements `u` [m].
    pub fn forces(
        &mut self,
        model: &Model<D>,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        f: &mut [Vector<D>],
    ) {
        match self {
            Self::Paper(eps) => model.internal_forces(bonds, u, eps, f),
            Self::Variational(v) => v.forces(model, bonds, u, f),
        }
    }

    /// Grid steps along each axis within which displacements move the
    /// force on a particle (see [`super::stiffness::for_each_entry_of`]).
    pub fn reach(&self) -> usize {
        match self {
            Self::Paper(_) => 2,
            Self::Variational(_) => 3,
        }
    }

    /// The particle strains [-] of the last [`Kernel::forces`].
    pub fn strain(&self) -> &[Tensor<D>] {
        match self {
            Self::Paper(eps) => eps,
            Self::Variational(v) => v.strain(),
        }
    }

    /// Brings the kernel up to date after the bonds of `touched` (sorted,
    /// distinct particles) changed in `bonds`.
    pub fn refresh(&mut self, model: &Model<D>, bonds: &BondState<D>, touched: &[usize]) {
        if let Self::Variational(v) = self {
            v.refresh(model, bonds, touched);
        }
    }
}

/// The operator of a static solve on one lattice: its bond state, the
/// force kernel of a [`Form`] on it, and the free degrees of freedom of the
/// constraint masks. Built for a [`Model`], which every call takes again
/// (the operator keeps no copy of it).
pub struct Operator<const D: usize> {
    form: Form,
    bonds: BondState<D>,
    kernel: Kernel<D>,
    cons: Vec<u8>,
    dofs: FreeDofs<D>,
}

impl<const D: usize> Operator<D>
where
    Dim<D>: Space<D>,
{
    /// The operator of `form` for `model` with bond state `bonds` and the
    /// constraint masks `cons` (bit `d` set: component `d` of the particle
    /// prescribed; one mask per particle).
    pub fn new(model: &Model<D>, bonds: &BondState<D>, cons: &[u8], form: Form) -> Self {
        Self {
            form,
            bonds: bonds.clone(),
            kernel: Kernel::new(model, bonds, form),
            cons: cons.to_vec(),
            dofs: FreeDofs::new(cons),
        }
    }

    /// [`Operator::new`] taking ownership of the bond state and the masks.
    pub(crate) fn from_parts(
        model: &Model<D>,
        bonds: BondState<D>,
        cons: Vec<u8>,
        form: Form,
    ) -> Self {
        Self {
            form,
            kernel: Kernel::new(model, &bonds, form),
            dofs: FreeDofs::new(&cons),
            bonds,
            cons,
        }
    }

    /// Its tangential form.
    pub fn form(&self) -> Form {
        self.form
    }

    /// Its bond state.
    pub fn bonds(&self) -> &BondState<D> {
        &self.bonds
    }

    /// The constraint masks it was built with, and the particles held at
    /// rest since ([`Operator::hold_at_rest`]).
    pub fn constraints(&self) -> &[u8] {
        &self.cons
    }

    /// Holds `particles` at rest: every component of each becomes
    /// constrained at zero, so none takes an unknown. For a piece with no
    /// bond to the rest of the lattice (a free fragment) this leaves the
    /// equations of the rest unchanged. Returns whether a mask changed.
    pub fn hold_at_rest(&mut self, particles: &[usize]) -> bool {
        let all = (1u8 << D) - 1;
        let mut changed = false;
        for &i in particles {
            if self.cons[i] != all {
                self.cons[i] = all;
                changed = true;
            }
        }
        if changed {
            self.dofs = FreeDofs::new(&self.cons);
        }
        changed
    }

    /// The numbering of its free degrees of freedom (the unknowns).
    pub fn dofs(&self) -> &FreeDofs<D> {
        &self.dofs
    }

    /// Internal force density [N/m^3] of its bond state and form for
    /// displacements `u` [m] (every component, constrained ones too);
    /// [`Operator::strain`] then holds the particle strains.
    pub fn forces(&mut self, model: &Model<D>, u: &[Vector<D>], f: &mut [Vector<D>]) {
        self.kernel.forces(model, &self.bonds, u, f);
    }

    /// `y = K x = -f_int(x)` [N/m^3 for `x` in m] with the constrained
    /// components of `y` zeroed (`x` must be zero there).
    pub fn apply(&mut self, model: &Model<D>, x: &[Vector<D>], y: &mut [Vector<D>]) {
        use rayon::prelude::*;
        self.forces(model, x, y);
        let cons = &self.cons;
        y.par_iter_mut()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, y)| {
                for d in 0..D {
                    y[d] = if cons[i] >> d & 1 == 1 { 0.0 } else { -y[d] };
                }
            });
    }

    /// The particle strains [-] of the last [`Operator::forces`] (for a
    /// lattice without tangential bonds the paper's kernel skips them and
    /// they are zero).
    pub fn strain(&self) -> &[Tensor<D>] {
        self.kernel.strain()
    }

    /// Breaks `broken` (particle, stencil bond) in its bond state and
    /// brings the kernel up to date; bonds already broken are skipped.
    /// Returns the particles that lost a bond, sorted and distinct (empty
    /// when nothing changed).
    pub fn break_bonds(&mut self, model: &Model<D>, broken: &[(usize, usize)]) -> Vec<usize> {
        let lat = &model.lattice;
        let mut touched = Vec::with_capacity(2 * broken.len());
        for &(i, k) in broken {
            if self.bonds.is_intact(i, k) {
                self.bonds.break_bond(lat, i, k);
                touched.push(i);
                touched.push(lat.partner(i, k));
            }
        }
        touched.sort_unstable();
        touched.dedup();
        if !touched.is_empty() {
            self.kernel.refresh(model, &self.bonds, &touched);
        }
        touched
    }

    /// The assembled `K_ff` on its free degrees of freedom, with the
    /// entries of the constrained columns, probed from the kernel
    /// ([`super::stiffness::for_each_entry_of`]: `(2 reach + 1)^D D` force
    /// evaluations, `reach` 2 for the paper's form and 3 for the
    /// variational one).
    pub fn assemble(&mut self, model: &Model<D>) -> CsrMatrix {
        let Self {
            bonds,
            kernel,
            dofs,
            ..
        } = self;
        let reach = kernel.reach();
        assemble(model, reach, dofs, |u, f| kernel.forces(model, bonds, u, f))
    }

    /// [`Operator::assemble`] on the unknowns of other masks `cons`.
    pub(crate) fn assemble_on(&mut self, model: &Model<D>, dofs: &FreeDofs<D>) -> CsrMatrix {
        let Self { bonds, kernel, .. } = self;
        let reach = kernel.reach();
        assemble(model, reach, dofs, |u, f| kernel.forces(model, bonds, u, f))
    }
}
