//! The loaded set and the separation test, shared by every scheme.

use super::report::Breakage;
use crate::bc::Boundary;
use crate::force::Model;
use crate::fragments::{unheld, Components, FragmentReport, Handling, Hold, Piece};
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
    let comps = Components::of(&model.lattice, state.bonds.intact());
    let mut rate = vec![FREE; comps.count * D];
    for (i, key) in keys.iter().enumerate() {
        let Some(k) = key else { continue };
        let c = comps.label[i] as usize;
        for d in 0..D {
            if k[d] == FREE {
                continue;
            }
            let r = &mut rate[c * D + d];
            if *r == FREE {
                *r = k[d];
            } else if *r != k[d] {
                return false;
            }
        }
    }
    true
}

/// The pieces of `state`'s bonds that the constraints of `bc` do not hold
/// ([`unheld`]), each with the increment that cut it off (the last of
/// `breakages` with one end in it) and what `handling` says the scheme did
/// with it.
pub(crate) fn fragment_report<const D: usize>(
    model: &Model<D>,
    bc: &Boundary<D>,
    state: &State<D>,
    breakages: &[Breakage],
    handling: impl Fn(Hold, &[usize]) -> Handling,
) -> FragmentReport
where
    Dim<D>: Space<D>,
{
    let pieces = unheld(&model.lattice, state.bonds.intact(), bc.constrained());
    if pieces.is_empty() {
        return FragmentReport::default();
    }
    let mut piece_of = vec![usize::MAX; model.len()];
    for (p, piece) in pieces.iter().enumerate() {
        for &i in &piece.particles {
            piece_of[i] = p;
        }
    }
    let mut since = vec![0; pieces.len()];
    for b in breakages {
        let (a, c) = (piece_of[b.bond.particle], piece_of[b.bond.partner]);
        if a != c {
            for p in [a, c] {
                if p != usize::MAX {
                    since[p] = since[p].max(b.increment);
                }
            }
        }
    }
    FragmentReport {
        pieces: pieces
            .into_iter()
            .zip(since)
            .map(|(p, since)| Piece {
                handling: handling(p.hold, &p.particles),
                particles: p.particles,
                hold: p.hold,
                since,
            })
            .collect(),
        coarse_pinned: 0,
    }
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
