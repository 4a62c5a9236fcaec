//! Bond failure (paper Eqs. 19-24; model notes "Failure").
//!
//! # The criterion
//!
//! A bond breaks, irreversibly, when its energy
//!
//! ```text
//! w = kn dl^2 / 2 + ks |t|^2 / 2          [J/m^6]
//! ```
//!
//! ([`Model::bond_failure_energy`]: stretch from the two particles'
//! displacements, tangential part `t` from the **bond strain**, the mean
//! of the two particles' least-squares strains; without the factors of a
//! surface correction, [`crate::surface`]) **exceeds** the critical bond energy
//! `w0`: `w > w0` strictly, as in the paper. `w0` is given directly or from
//! the fracture energy `Gc` by [`crate::material::critical_bond_energy`]
//! (Eqs. 23, 24). The energy of a bond is the same seen from either end (to
//! the last bit: `dl`, `|t|` and `kn` are symmetric), so each bond is
//! examined once, from its end with the lower particle index.
//!
//! # Compression
//!
//! The energy is quadratic: a bond shortened by `dl` stores as much as one
//! stretched by `dl`. The default [`Compression::Holds`] follows bond-based
//! peridynamics: a bond with `dl < 0` never breaks, whatever its energy
//! (the loading pins of the Ayatollahi-Aliha plate crush their neighbours
//! otherwise). A bond with `dl = 0` exactly is not in compression.
//! [`Compression::Breaks`] applies the energy criterion regardless of sign.
//!
//! # When the check runs
//!
//! [`break_overloaded`] reads `state.u` and `state.strain`, so it must follow
//! a force evaluation of the same displacement (the loading drivers call it
//! right after one). Every particle examines its own bonds in parallel (a
//! gather, producing candidate lists per block of particles); then **all**
//! bonds above `w0` in that check break at once, in increasing (particle,
//! stencil bond) order. The forces already computed still contain them;
//! the next force evaluation does not. There is no cap on the number of
//! bonds broken per check.
//!
//! # Energy bookkeeping
//!
//! The total stored energy is `sum_i W_i V` with `W_i = 1/2 sum_k w_k V`,
//! which counts each intact bond once with `w V^2` [J]. A bond broken at
//! energy `w` therefore dissipates `w V^2` ([`BrokenBond::dissipated`];
//! with a surface correction `w` is what the bond stored, its factors
//! included).
//!
//! Against Eq. 22 (`Gc A = w0 V^2 N_c`, `N_c = 10` in 3D and 6 in 2D per
//! cell face of area `A`): a straight crack between two lattice planes cuts
//! 5 bonds per cell face in 3D (1 axis bond through the face, 8 face
//! diagonals through its edges, each shared by two faces) and 3 per cell
//! edge in 2D. The paper's `N_c` is twice that (it counts each cut bond from
//! both of its ends, `c_(i)(j)` and `c_(j)(i)`), so with `w0` from Eqs. 23
//! and 24 a crack of area `A` whose bonds break at `w0` dissipates
//! `Gc A / 2` in this bookkeeping: [`energy_balance`] reads about 1/2 for a
//! clean straight crack, not 1. (The test
//! `a_straight_crack_dissipates_half_of_gc_a` in `tests/fracture.rs`
//! measures it.)
//!
//! # Surface correction
//!
//! The factors of [`crate::surface`] are fixed when the model is built;
//! a broken bond takes its factor with it and the others keep theirs, so
//! the faces of a crack that grows are not corrected. A corrected bond
//! breaks at the same strain as an uncorrected one (the criterion reads the
//! energy without factors), and dissipates its factors' worth.
//!
//! # Disorder
//!
//! [`Disordered`] scales each bond's `w0` by a seeded Weibull factor of
//! unit mean ([`disorder`]): an option, off by default.
//!
//! # Crack paths
//!
//! [`CrackPath::Tracked`] confines breakage near a crack to the bonds that
//! cross its tracked path ([`tracking`]): an option of the event scheme,
//! off by default.

pub(crate) mod criterion;
pub mod disorder;
pub mod tracking;

pub use criterion::{
    BondLoad, BrokenBond, Compression, Critical, Failure, FailureCriterion, ScreenBound,
};
pub use disorder::{Disorder, Disordered};
pub use tracking::{CrackPath, DirectionRule, TrackState, Tracking};

use crate::force::{Model, Screen};
use crate::invalid::{InvalidParameter, Parameter};
use crate::reduce::{collect_in_order, REDUCTION_BLOCK};
use crate::space::{Dim, Space, Tensor, Vector};
use crate::state::State;
use crate::strain::{compute_strain_and_norms, BondState};
use rayon::prelude::*;

impl<const D: usize> Model<D>
where
    Dim<D>: Space<D>,
{
    /// Energy [J] one bond of energy density `w` [J/m^6] holds in the body:
    /// `w V^2` (see the [`crate::failure`] module docs).
    pub fn bond_energy_joules(&self, w: f64) -> f64 {
        let v = self.stiffness.cell_volume;
        w * v * v
    }
}

impl BrokenBond {
    /// Energy this bond took with it [J]: `w V^2` with the model's cell
    /// volume `V`.
    pub fn dissipated<const D: usize>(&self, model: &Model<D>) -> f64
    where
        Dim<D>: Space<D>,
    {
        model.bond_energy_joules(self.energy)
    }
}

/// Every intact bond the criterion breaks, for the displacement and
/// strains of the last force evaluation in `state`, in increasing
/// (particle, stencil bond) order; bonds marked unbreakable
/// ([`crate::strain::BondState::make_unbreakable`]) and bonds the criterion
/// does not allow are never listed. Changes nothing.
pub fn overloaded<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    criterion: &dyn FailureCriterion,
) -> Vec<BrokenBond>
where
    Dim<D>: Space<D>,
{
    collect_in_order(model.len(), |i, found| {
        model.examine(&state.bonds, &state.u, &state.strain, criterion, i, found);
    })
}

/// The force evaluation with the breakage check fused into it: the
/// scratch (one strain norm per particle) of
/// [`FusedCheck::internal_forces`].
#[derive(Debug, Clone, Default)]
pub struct FusedCheck {
    norms: Vec<f64>,
}

impl FusedCheck {
    /// An empty scratch (sized on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// [`Model::internal_forces`] followed by [`overloaded`], in one
    /// evaluation: writes `eps` and `f` exactly as `internal_forces` does
    /// and returns exactly the bonds (order and values) that `overloaded`
    /// would find for `u` and these strains. Changes no bond.
    ///
    /// How: the strain pass also stores each particle's strain norm; the
    /// force pass, which has every bond's stretch in hand, bounds the
    /// energy of each particle's bonds by
    /// `max_class kn dl_max^2 / 2 + ks (|eps_i| + |eps_j|_max)^2 / 8`
    /// (`|eps_j|_max` the largest norm of the body, then, where that bound
    /// reaches `w0`, the largest among the partners) and computes the exact
    /// criterion energies ([`Model::bond_failure_energy`]) only where the bound still
    /// reaches `w0`. A fracturing step then costs little more than an
    /// elastic one (`benches/fracture_step.rs`). `w0` is the criterion's
    /// [`FailureCriterion::screen`]; a criterion without one has every
    /// particle examined.
    pub fn internal_forces<const D: usize>(
        &mut self,
        model: &Model<D>,
        bonds: &BondState<D>,
        u: &[Vector<D>],
        eps: &mut [Tensor<D>],
        f: &mut [Vector<D>],
        criterion: &dyn FailureCriterion,
    ) -> Vec<BrokenBond>
    where
        Dim<D>: Space<D>,
    {
        self.norms.resize(model.len(), 0.0);
        let max_norm = if model.uses_strain() {
            compute_strain_and_norms(&model.lattice, bonds, u, eps, &mut self.norms)
        } else {
            // no strain in the forces or in the criterion
            self.norms.iter_mut().for_each(|x| *x = 0.0);
            0.0
        };
        let screen = Screen {
            norms: &self.norms,
            max_norm,
            bound: criterion.screen(),
            criterion,
        };
        model.force_pass::<true>(bonds, u, eps, f, Some(screen))
    }
}

/// Breaks every bond [`overloaded`] finds, all at once, in its order, and
/// returns them. The strains and forces in `state` still include them until
/// the next force evaluation.
pub fn break_overloaded<const D: usize>(
    model: &Model<D>,
    state: &mut State<D>,
    criterion: &dyn FailureCriterion,
) -> Vec<BrokenBond>
where
    Dim<D>: Space<D>,
{
    let found = overloaded(model, state, criterion);
    break_bonds(model, state, &found);
    found
}

/// Breaks the bonds `found` (from [`overloaded`] or
/// [`FusedCheck::internal_forces`]) in their order.
pub fn break_bonds<const D: usize>(model: &Model<D>, state: &mut State<D>, found: &[BrokenBond])
where
    Dim<D>: Space<D>,
{
    for b in found {
        state.bonds.break_bond(&model.lattice, b.particle, b.bond);
    }
}

/// A bond's critical load on a linear branch (the unit solution `u1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalBond {
    /// Its load under the unit solution (energy `w(u1)` [J/m^6 per m^2],
    /// stretch `dl(u1)` [m per m]).
    pub unit: BondLoad,
    /// The other end.
    pub partner: usize,
    /// Where it breaks [m] ([`Critical::factor`] of the unit load).
    pub factor: f64,
    /// Its criterion energy there [J/m^6] ([`Critical::energy`]).
    pub energy: f64,
    /// What the bond stores over what the criterion reads [-]: its
    /// surface-correction factors' share ([`Model::bond_energy`] over the
    /// criterion energy); exactly 1 without a correction.
    pub stored: f64,
}

impl<const D: usize> Model<D>
where
    Dim<D>: Space<D>,
{
    /// Every bond of particle `i` that `criterion` would break somewhere on
    /// the branch `u1` (strains `eps`), from its lower end, in stencil
    /// order, with where it breaks.
    #[inline]
    pub(crate) fn for_each_critical(
        &self,
        bonds: &BondState<D>,
        u1: &[Vector<D>],
        eps: &[Tensor<D>],
        criterion: &dyn FailureCriterion,
        i: usize,
        mut visit: impl FnMut(CriticalBond),
    ) {
        self.for_each_bond_load(bonds, u1, eps, Some(criterion), i, |unit, partner| {
            if let Some(c) = criterion.critical(&unit) {
                let stored = if self.surface().is_some() {
                    self.bond_energy(u1, eps, i, unit.bond) / unit.energy
                } else {
                    1.0
                };
                visit(CriticalBond {
                    unit,
                    partner,
                    factor: c.factor,
                    energy: c.energy,
                    stored,
                });
            }
        });
    }
}

/// The bond that breaks first on the branch `u1` (strains `eps`): the
/// smallest critical factor, ties to the lower (particle, stencil bond);
/// `None` when no bond breaks on it. Reduced over blocks of particles in a
/// fixed order, so the result does not depend on the thread count.
pub fn first_critical<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    u1: &[Vector<D>],
    eps: &[Tensor<D>],
    criterion: &dyn FailureCriterion,
) -> Option<CriticalBond>
where
    Dim<D>: Space<D>,
{
    let n = model.len();
    let best = |a: Option<CriticalBond>, b: Option<CriticalBond>| match (a, b) {
        (Some(a), Some(b)) => Some(if b.factor < a.factor { b } else { a }),
        (a, None) => a,
        (None, b) => b,
    };
    let blocks: Vec<Option<CriticalBond>> = (0..n.div_ceil(REDUCTION_BLOCK))
        .into_par_iter()
        .map(|blk| {
            let mut found: Option<CriticalBond> = None;
            let end = ((blk + 1) * REDUCTION_BLOCK).min(n);
            for i in blk * REDUCTION_BLOCK..end {
                model.for_each_critical(bonds, u1, eps, criterion, i, |c| {
                    found = best(found, Some(c));
                });
            }
            found
        })
        .collect();
    blocks.into_iter().fold(None, best)
}

/// Largest criterion energy `w` [J/m^6] ([`Model::bond_failure_energy`])
/// of an intact bond (with its stretch `dl` [m])
/// for the state of the last force evaluation, counting only bonds the
/// compression policy lets break and that are not marked unbreakable;
/// `(0, 0)` when there is none.
pub fn max_bond_energy<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    compression: Compression,
) -> (f64, f64)
where
    Dim<D>: Space<D>,
{
    let mut best = (0.0, 0.0);
    for i in 0..model.len() {
        model.for_each_bond_load(&state.bonds, &state.u, &state.strain, None, i, |b, _| {
            let counts = compression == Compression::Breaks || b.stretch >= 0.0;
            if counts && b.energy > best.0 {
                best = (b.energy, b.stretch);
            }
        });
    }
    best
}

/// Energy balance of a fracture run: `dissipated / (Gc A)` [-], the energy
/// the broken bonds took with them [J] over the fracture energy [J/m^2]
/// times the crack area [m^2] the caller measured (in 2D: crack length
/// times thickness). Expect about 1/2 with `w0` from Eqs. 23-24 (module
/// docs).
///
/// # Errors
/// [`InvalidParameter`] naming `dissipated` (finite, >= 0),
/// `fracture_energy` or `crack_area` (finite, > 0).
pub fn energy_balance(dissipated: f64, gc: f64, crack_area: f64) -> Result<f64, InvalidParameter> {
    if !(dissipated.is_finite() && dissipated >= 0.0) {
        return Err(InvalidParameter {
            parameter: Parameter::Dissipated,
            value: dissipated,
            allowed: "must be a finite number >= 0 [J]".into(),
        });
    }
    InvalidParameter::positive(Parameter::FractureEnergy, gc, "J/m^2")?;
    InvalidParameter::positive(Parameter::CrackArea, crack_area, "m^2")?;
    Ok(dissipated / (gc * crack_area))
}
