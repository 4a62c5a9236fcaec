//! Fragments: the connected components of a lattice's intact bond graph,
//! and which of them their constraints hold.
//!
//! A crack that closes on itself, or two that meet, cuts a piece off the
//! lattice. The linear lattice has no stiffness against a rigid motion of
//! a piece (a rigid translation or rotation stretches no bond and, the
//! particle strains being least-squares fits, leaves every strain at
//! zero), so a piece whose constraints do not pin each of its rigid
//! motions makes the stiffness singular. This module finds such pieces on
//! any lattice: the body itself, and each multigrid coarse level, whose
//! coarse bonds a crack cuts in its own way
//! ([`crate::solver::multigrid`]).
//!
//! What is done with them is the solvers' choice, documented there:
//! the static solver holds a free piece at rest and drops it from the
//! solve ([`crate::solver::statics::StaticSolver`]); the coarsest
//! multigrid level pins every piece its constraints do not hold
//! ([`crate::solver::multigrid`]); the relaxation schemes need nothing
//! (their damping brings a free piece to rest).

use crate::lattice::Lattice;
use crate::space::{Dim, Space};
use crate::strain::MaskBits;

/// The connected components of a bond graph (particles joined by the
/// bonds of per-particle stencil masks): component `label[i]` of particle
/// `i`, numbered in the order of their lowest particle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// The component of every particle.
    pub label: Vec<u32>,
    /// Number of components.
    pub count: usize,
}

impl Components {
    /// The components of `lattice` joined by the bonds of `masks` (one
    /// stencil mask per particle, as [`crate::strain::BondState::intact`]).
    /// An isolated particle is a component of its own.
    pub fn of<const D: usize>(lattice: &Lattice<D>, masks: &[u32]) -> Self
    where
        Dim<D>: Space<D>,
    {
        let n = lattice.len();
        let mut label = vec![u32::MAX; n];
        let mut stack = Vec::new();
        let mut count = 0u32;
        for start in 0..n {
            if label[start] != u32::MAX {
                continue;
            }
            label[start] = count;
            stack.push(start);
            while let Some(i) = stack.pop() {
                for k in MaskBits(masks[i]) {
                    let j = lattice.partner(i, k);
                    if label[j] == u32::MAX {
                        label[j] = count;
                        stack.push(j);
                    }
                }
            }
            count += 1;
        }
        Self {
            label,
            count: count as usize,
        }
    }

    /// The particles of every component, each list increasing.
    pub fn members(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.count];
        for (i, &c) in self.label.iter().enumerate() {
            out[c as usize].push(i);
        }
        out
    }
}

/// How far a piece's constraints hold it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hold {
    /// No component of any of its particles is constrained: every rigid
    /// motion is free.
    Free,
    /// Some of its components are constrained, but not enough to pin every
    /// rigid motion it has (one pinned particle of a piece that can turn
    /// about it).
    Partial,
}

/// A piece of the lattice its constraints do not hold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unheld {
    /// Its particles, increasing.
    pub particles: Vec<usize>,
    /// Which rigid motions are free.
    pub hold: Hold,
}

/// What a loading run did with a piece its constraints do not hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handling {
    /// Held at rest and dropped from the static solve (the event scheme;
    /// [`crate::solver::statics::StaticSolver`]): displacement, strain and
    /// force zero.
    HeldAtRest,
    /// Kept in the static solve (a [`Hold::Partial`] piece: its free rigid
    /// motions stretch no bond, the Krylov method solves the consistent
    /// system).
    InSolve,
    /// Left to the relaxation (the relaxation schemes): no bond joins it to
    /// the rest, so no force of the rest reaches it, and the damping brings
    /// it to rest.
    Relaxed,
}

impl Handling {
    /// The word of result files: `held_at_rest`, `in_solve`, `relaxed`.
    pub fn name(&self) -> &'static str {
        match self {
            Handling::HeldAtRest => "held_at_rest",
            Handling::InSolve => "in_solve",
            Handling::Relaxed => "relaxed",
        }
    }
}

impl Hold {
    /// The word of result files: `free`, `partial`.
    pub fn name(&self) -> &'static str {
        match self {
            Hold::Free => "free",
            Hold::Partial => "partial",
        }
    }
}

/// A piece of the final lattice of a loading run that its constraints do
/// not hold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Piece {
    /// Its particles, increasing.
    pub particles: Vec<usize>,
    /// Which rigid motions are free.
    pub hold: Hold,
    /// The increment (event) whose breaks cut it off: the last one that
    /// broke a bond with one end in it; 0 when the pre-cracks did.
    pub since: usize,
    /// What the run did with it.
    pub handling: Handling,
}

/// The fragments of a loading run, read at its end.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FragmentReport {
    /// The pieces of the final bonds that the constraints do not hold, in
    /// the order of their lowest particle.
    pub pieces: Vec<Piece>,
    /// Coarse particles the multigrid coarsest level of the event
    /// scheme's solver pins at the end (coarse pieces its constraints do
    /// not hold, isolated coarse particles included; see
    /// [`crate::solver::multigrid`]); 0 otherwise.
    pub coarse_pinned: usize,
}

impl FragmentReport {
    /// Particles in all pieces.
    pub fn particles(&self) -> usize {
        self.pieces.iter().map(|p| p.particles.len()).sum()
    }
}

/// The pieces of `lattice` (components of the bonds `masks`) with no
/// component constrained in the masks `cons` ([`Hold::Free`]), each as its
/// particles (increasing), in the order of their lowest particle: what
/// [`unheld`] lists as free, without the rank tests of the others (one walk
/// over the bonds, cheap enough for every event of a run).
pub fn free<const D: usize>(lattice: &Lattice<D>, masks: &[u32], cons: &[u8]) -> Vec<Vec<usize>>
where
    Dim<D>: Space<D>,
{
    let comps = Components::of(lattice, masks);
    let mut held = vec![false; comps.count];
    for (i, &c) in cons.iter().enumerate() {
        if c != 0 {
            held[comps.label[i] as usize] = true;
        }
    }
    if held.iter().all(|&h| h) {
        return Vec::new();
    }
    comps
        .members()
        .into_iter()
        .zip(held)
        .filter_map(|(p, h)| (!h).then_some(p))
        .collect()
}

/// The pieces of `lattice` (components of the bonds `masks`) whose
/// constraint masks `cons` (bit `d`: component `d` constrained) do not pin
/// every rigid motion they have, in the order of their lowest particle.
/// An isolated particle counts when some component of it is free (it has
/// no stiffness at all). A piece is held when its constrained components
/// span the same rigid motions as all its components do: the rank of the
/// rigid modes restricted to the constrained components (translations and
/// rotations about its first particle, on grid coordinates) equals their
/// rank on the whole piece (a line of particles has no rotation about
/// itself).
pub fn unheld<const D: usize>(lattice: &Lattice<D>, masks: &[u32], cons: &[u8]) -> Vec<Unheld>
where
    Dim<D>: Space<D>,
{
    let comps = Components::of(lattice, masks);
    let all = (1u8 << D) - 1;
    comps
        .members()
        .into_iter()
        .filter_map(|particles| {
            let constrained = particles.iter().filter(|&&i| cons[i] != 0).count();
            if constrained == 0 {
                return Some(Unheld {
                    particles,
                    hold: Hold::Free,
                });
            }
            if particles.iter().all(|&i| cons[i] == all) {
                return None;
            }
            let whole = rigid_rank(lattice, &particles, |_, _| true);
            let held = rigid_rank(lattice, &particles, |i, d| cons[i] >> d & 1 == 1);
            (held < whole).then_some(Unheld {
                particles,
                hold: Hold::Partial,
            })
        })
        .collect()
}

/// The rank of the rigid modes of the piece `particles` on the components
/// `keep` accepts.
fn rigid_rank<const D: usize>(
    lattice: &Lattice<D>,
    particles: &[usize],
    keep: impl Fn(usize, usize) -> bool,
) -> usize
where
    Dim<D>: Space<D>,
{
    let modes = D + D * (D - 1) / 2;
    let g0 = lattice.grid(particles[0]);
    let mut gram = [[0.0f64; 6]; 6];
    let mut m = [0.0f64; 6];
    for &i in particles {
        let g = lattice.grid(i);
        let x: [f64; D] = std::array::from_fn(|d| g[d] as f64 - g0[d] as f64);
        for d in 0..D {
            if !keep(i, d) {
                continue;
            }
            // the d-th component of each mode at x: translations, then
            // rotations (2D: about z; 3D: about x, y, z)
            m[..modes].iter_mut().for_each(|v| *v = 0.0);
            m[d] = 1.0;
            if D == 2 {
                m[2] = if d == 0 { -x[1] } else { x[0] };
            } else {
                for (a, slot) in m[3..6].iter_mut().enumerate() {
                    // (e_a x x)_d
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    *slot = if d == b {
                        -x[c]
                    } else if d == c {
                        x[b]
                    } else {
                        0.0
                    };
                }
            }
            for a in 0..modes {
                for b in 0..modes {
                    gram[a][b] += m[a] * m[b];
                }
            }
        }
    }
    rank(&mut gram, modes)
}

/// Rank of the leading `n x n` block of the symmetric positive
/// semi-definite `a` (Gaussian elimination with full pivoting; a pivot
/// below 1e-9 of the largest diagonal entry counts as zero: the entries are
/// sums of products of grid offsets, exact in floating point for any
/// lattice that fits in memory).
fn rank(a: &mut [[f64; 6]; 6], n: usize) -> usize {
    let scale = (0..n).map(|i| a[i][i]).fold(0.0f64, f64::max);
    if scale == 0.0 {
        return 0;
    }
    let mut used = [false; 6];
    let mut r = 0;
    for _ in 0..n {
        let mut best = (0.0, 0);
        for i in (0..n).filter(|&i| !used[i]) {
            if a[i][i].abs() > best.0 {
                best = (a[i][i].abs(), i);
            }
        }
        if best.0 <= 1e-9 * scale {
            break;
        }
        let p = best.1;
        used[p] = true;
        r += 1;
        let pivot = a[p][p];
        for i in (0..n).filter(|&i| !used[i]) {
            let f = a[i][p] / pivot;
            for j in 0..n {
                a[i][j] -= f * a[p][j];
            }
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::LatticeSpec;
    use crate::strain::BondState;

    fn plate(n: usize) -> Lattice<2> {
        Lattice::new(&LatticeSpec::boxed(1.0, [n, n])).expect("a box lattice")
    }

    /// Breaks every bond between the particles left of grid column `x` and
    /// the others.
    fn cut_at(lat: &Lattice<2>, bonds: &mut BondState<2>, x: usize) {
        for i in 0..lat.len() {
            for k in bonds.intact_bonds(i) {
                let j = lat.partner(i, k);
                if (lat.grid(i)[0] < x) != (lat.grid(j)[0] < x) {
                    bonds.break_bond(lat, i, k);
                }
            }
        }
    }

    #[test]
    fn a_cut_plate_has_two_components_numbered_by_lowest_particle() {
        let lat = plate(6);
        let mut bonds = BondState::new(&lat);
        assert_eq!(Components::of(&lat, bonds.intact()).count, 1);
        cut_at(&lat, &mut bonds, 2);
        let c = Components::of(&lat, bonds.intact());
        assert_eq!(c.count, 2);
        let m = c.members();
        assert_eq!(m[0].len(), 12, "the two columns left of the cut");
        assert_eq!(m[1].len(), 24);
        assert_eq!(c.label[0], 0);
    }

    #[test]
    fn held_partial_and_free_pieces() {
        let lat = plate(6);
        let mut bonds = BondState::new(&lat);
        cut_at(&lat, &mut bonds, 2);
        let all = 3u8;
        // the right piece clamped on its right column: held; the left free
        let mut cons = vec![0u8; lat.len()];
        for i in 0..lat.len() {
            if lat.grid(i)[0] == 5 {
                cons[i] = all;
            }
        }
        let u = unheld(&lat, bonds.intact(), &cons);
        assert_eq!(u.len(), 1);
        assert_eq!(u[0].hold, Hold::Free);
        assert_eq!(u[0].particles.len(), 12);
        assert_eq!(
            free(&lat, bonds.intact(), &cons),
            vec![u[0].particles.clone()]
        );
        // one pinned particle of the left piece: it can turn about it
        cons[lat.particle_at([0, 0]).expect("a corner")] = all;
        let u = unheld(&lat, bonds.intact(), &cons);
        assert_eq!(u.len(), 1);
        assert_eq!(u[0].hold, Hold::Partial);
        assert!(free(&lat, bonds.intact(), &cons).is_empty());
        // and a second one in x elsewhere holds the rotation
        cons[lat.particle_at([0, 3]).expect("a particle")] = 1;
        assert!(unheld(&lat, bonds.intact(), &cons).is_empty());
    }

    #[test]
    fn an_isolated_particle_is_unheld_unless_fully_constrained() {
        let lat = plate(3);
        let mut bonds = BondState::new(&lat);
        let c = lat.particle_at([1, 1]).expect("the centre");
        for k in 0..8 {
            if bonds.is_intact(c, k) {
                bonds.break_bond(&lat, c, k);
            }
        }
        let mut cons = vec![0u8; lat.len()];
        for i in 0..lat.len() {
            if lat.grid(i)[0] == 0 {
                cons[i] = 3;
            }
        }
        let u = unheld(&lat, bonds.intact(), &cons);
        assert_eq!(u.len(), 1);
        assert_eq!(u[0].particles, vec![c]);
        cons[c] = 1;
        assert_eq!(unheld(&lat, bonds.intact(), &cons)[0].hold, Hold::Partial);
        cons[c] = 3;
        assert!(unheld(&lat, bonds.intact(), &cons).is_empty());
    }
}
