//! The loaded set and the separation test, shared by every scheme.

use crate::bc::Boundary;
use crate::force::Model;
use crate::space::{Dim, Space, Vector};
use crate::state::State;

/// The loaded set: `(particle, component, rate / r_ref)`.
pub(crate) struct Grip {
    entries: Vec<(usize, usize, f64)>,
    /// The largest `|rate|` [m/increment].
    pub r_ref: f64,
}

impl Grip {
    pub(crate) fn new<const D: usize>(bc: &Boundary<D>) -> Option<Self>
    where
        Dim<D>: Space<D>,
    {
        let r_ref = bc.reference_rate();
        if r_ref == 0.0 {
            return None;
        }
        let entries = bc
            .prescribed()
            .iter()
            .filter(|p| p.rate != 0.0)
            .map(|p| (p.particle, p.component, p.rate / r_ref))
            .collect();
        Some(Self { entries, r_ref })
    }

    pub(crate) fn reaction<const D: usize>(&self, model: &Model<D>, state: &State<D>) -> f64
    where
        Dim<D>: Space<D>,
    {
        self.reaction_of(model, &state.force)
    }

    /// `R` [N] of the internal force density `force` [N/m^3].
    pub(crate) fn reaction_of<const D: usize>(&self, model: &Model<D>, force: &[Vector<D>]) -> f64
    where
        Dim<D>: Space<D>,
    {
        let v = model.stiffness.cell_volume;
        self.entries
            .iter()
            .map(|&(p, c, w)| -force[p][c] * v * w)
            .sum()
    }
}

/// Whether every fragment (particles joined by intact bonds) can follow
/// its constraints by a rigid translation: for each displacement component,
/// all of its particles constrained in that component are driven at the
/// same rate. No fragment is then strained at equilibrium, so no load path
/// is left. (A set of constraints only a rotation could satisfy counts as a
/// load path: the test never claims a separation that is not one.)
pub(crate) fn separated<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    keys: &[Option<Vec<u64>>],
) -> bool
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let n = model.len();
    let mut seen = vec![false; n];
    let mut stack = Vec::new();
    for start in 0..n {
        if seen[start] || keys[start].is_none() {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut rate = vec![FREE; D];
        while let Some(i) = stack.pop() {
            if let Some(k) = &keys[i] {
                for d in 0..D {
                    if k[d] == FREE {
                        continue;
                    }
                    if rate[d] == FREE {
                        rate[d] = k[d];
                    } else if rate[d] != k[d] {
                        return false;
                    }
                }
            }
            let mut mask = state.bonds.intact()[i];
            while mask != 0 {
                let k = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let j = lat.partner(i, k);
                if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    true
}

/// Marks a free component in a constraint key (no finite rate has these
/// bits).
const FREE: u64 = u64::MAX;

/// Constraint key of every particle: per component the rate's bits, with
/// [`FREE`] for a free component (and 0 for a zero rate of either sign);
/// `None` for an unconstrained particle.
pub(crate) fn constraint_keys<const D: usize>(bc: &Boundary<D>, n: usize) -> Vec<Option<Vec<u64>>>
where
    Dim<D>: Space<D>,
{
    let mut keys: Vec<Option<Vec<u64>>> = vec![None; n];
    for p in bc.prescribed() {
        let k = keys[p.particle].get_or_insert_with(|| vec![FREE; D]);
        k[p.component] = if p.rate == 0.0 { 0 } else { p.rate.to_bits() };
    }
    keys
}
