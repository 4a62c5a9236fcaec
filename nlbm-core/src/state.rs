//! The evolving state of a run: displacements, velocities, bond state and
//! the fields derived from them.

use crate::force::Model;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::strain::{compute_strain, BondState};

/// Everything that changes during a run.
#[derive(Debug, Clone)]
pub struct State<const D: usize> {
    /// Displacement of every particle [m].
    pub u: Vec<Vector<D>>,
    /// Relaxation velocity [m/step] (fictitious time of dynamic relaxation).
    pub v: Vec<Vector<D>>,
    /// Intact bonds.
    pub bonds: BondState<D>,
    /// Particle strains of the last force evaluation [-].
    pub strain: Vec<Tensor<D>>,
    /// Internal force density of the last force evaluation [N/m^3].
    pub force: Vec<Vector<D>>,
}

impl<const D: usize> State<D>
where
    Dim<D>: Space<D>,
{
    /// Undeformed, at rest, every bond intact.
    pub fn new(model: &Model<D>) -> Self {
        let n = model.len();
        Self {
            u: vec![[0.0; D]; n],
            v: vec![[0.0; D]; n],
            bonds: BondState::new(&model.lattice),
            strain: vec![[[0.0; D]; D]; n],
            force: vec![[0.0; D]; n],
        }
    }

    /// Recomputes [`State::strain`] and [`State::force`] from [`State::u`].
    pub fn update_fields(&mut self, model: &Model<D>) {
        model.internal_forces(&self.bonds, &self.u, &mut self.strain, &mut self.force);
        if !model.uses_strain() {
            // the kernel skips the strain pass without tangential bonds;
            // outputs still want the strain
            compute_strain(&model.lattice, &self.bonds, &self.u, &mut self.strain);
        }
    }

    /// Damage of particle `i` (Eq. 20): the fraction of its bonds that are
    /// broken, 0 for an intact particle.
    pub fn damage(&self, model: &Model<D>, i: usize) -> f64 {
        let all = model.lattice.bonds()[i].count_ones();
        if all == 0 {
            return 0.0;
        }
        1.0 - f64::from(self.bonds.intact()[i].count_ones()) / f64::from(all)
    }
}
