//! The stiffness `K = -d f_int / d u` of the (linear) lattice, found by
//! probing the force kernel itself, so that it is exactly the operator the
//! relaxation solver iterates on.
//!
//! The force on a particle depends on displacements at most two grid steps
//! away along every axis (its partners, and the partners' partners through
//! their strains). Particles whose grid coordinates agree modulo 5 on every
//! axis are therefore never within reach of the same particle: displacing
//! all of them at once and reading the forces gives one column of `K` per
//! displaced particle without interference. `5^D * D` force evaluations
//! (50 in 2D, 375 in 3D) recover the whole matrix at any lattice size.

use crate::force::Model;
use crate::space::{Dim, Space, Tensor, Vector};
use crate::strain::{particle_strain, BondState};

const COLOURS: usize = 5;
const REACH: i64 = 2;

/// Calls `visit(row_particle, row_component, col_particle, col_component,
/// value)` for every nonzero entry of the stiffness [N/m^4 per particle
/// pair: force density per unit displacement].
pub fn for_each_entry<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    visit: impl FnMut(usize, usize, usize, usize, f64),
) where
    Dim<D>: Space<D>,
{
    let mut eps: Vec<Tensor<D>> = vec![[[0.0; D]; D]; model.len()];
    for_each_entry_of(
        model,
        REACH as usize,
        |u, f| model.internal_forces(bonds, u, &mut eps, f),
        visit,
    );
}

/// [`for_each_entry`] of any linear force kernel `forces(u, f)` [N/m^3] of
/// the lattice of `model` in which the force on a particle depends on
/// displacements at most `reach` grid steps away along every axis: 2 for
/// the paper's form, 3 for the variational one ([`crate::variational`]:
/// force, dual stress of the partners, their partners' strains). Costs
/// `(2 reach + 1)^D D` force evaluations.
pub fn for_each_entry_of<const D: usize>(
    model: &Model<D>,
    reach: usize,
    mut forces: impl FnMut(&[Vector<D>], &mut [Vector<D>]),
    mut visit: impl FnMut(usize, usize, usize, usize, f64),
) where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let n = lat.len();
    let grids: Vec<[usize; D]> = (0..n).map(|i| lat.grid(i)).collect();
    let mut u: Vec<Vector<D>> = vec![[0.0; D]; n];
    let mut f: Vec<Vector<D>> = vec![[0.0; D]; n];
    let ncol = 2 * reach + 1;
    let colours = ncol.pow(D as u32);
    for colour in 0..colours {
        let digit: [usize; D] = std::array::from_fn(|d| (colour / ncol.pow(d as u32)) % ncol);
        let members: Vec<usize> = (0..n)
            .filter(|&i| (0..D).all(|d| grids[i][d] % ncol == digit[d]))
            .collect();
        if members.is_empty() {
            continue;
        }
        for comp in 0..D {
            for &m in &members {
                u[m][comp] = 1.0;
            }
            forces(&u, &mut f);
            for (i, fi) in f.iter().enumerate() {
                if fi.iter().all(|&x| x == 0.0) {
                    continue;
                }
                // the unique displaced particle within reach of i
                let Some(m) = source_in_reach(lat, grids[i], digit, reach as i64) else {
                    debug_assert!(false, "force at {i} with no displaced particle in reach");
                    continue;
                };
                for (r, &val) in fi.iter().enumerate() {
                    if val != 0.0 {
                        visit(i, r, m, comp, -val);
                    }
                }
            }
            for &m in &members {
                u[m][comp] = 0.0;
            }
        }
    }
}

/// The particle of colour `digit` within reach of grid point `g`, if any:
/// there is at most one, because `2 REACH + 1 = COLOURS`.
fn source_in_reach<const D: usize>(
    lat: &crate::lattice::Lattice<D>,
    g: [usize; D],
    digit: [usize; D],
    reach: i64,
) -> Option<usize>
where
    Dim<D>: Space<D>,
{
    let mut src = [0usize; D];
    for d in 0..D {
        let delta = (-reach..=reach)
            .find(|&dl| (g[d] as i64 + dl).rem_euclid(2 * reach + 1) as usize == digit[d]);
        match delta.map(|dl| g[d] as i64 + dl) {
            Some(q) if q >= 0 => src[d] = q as usize,
            _ => return None,
        }
    }
    lat.particle_at(src)
}

/// Scratch fields for [`local_row_abs_sum`]: all zero between calls.
#[derive(Debug, Clone)]
pub(crate) struct Probe<const D: usize> {
    u: Vec<Vector<D>>,
    eps: Vec<Tensor<D>>,
}

impl<const D: usize> Probe<D> {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            u: vec![[0.0; D]; n],
            eps: vec![[[0.0; D]; D]; n],
        }
    }
}

/// The row sum of [`row_abs_sums`] for one particle `p`, by probing only the
/// force on `p`: one unit displacement per column within reach, the strains
/// of `p` and its intact partners recomputed, the force on `p` read. Columns
/// are visited in the colour order of [`for_each_entry`], so the result is
/// bit-identical to the global probe's row. Cost: `5^D D` probes of at most
/// `1 + stencil` strains each, independent of the lattice size.
pub(crate) fn local_row_abs_sum<const D: usize>(
    model: &Model<D>,
    bonds: &BondState<D>,
    p: usize,
    probe: &mut Probe<D>,
) -> f64
where
    Dim<D>: Space<D>,
{
    let lat = &model.lattice;
    let g = lat.grid(p);
    let mut strained = vec![p];
    for k in bonds.intact_bonds(p) {
        strained.push(lat.partner(p, k));
    }
    let mut row = [0.0f64; D];
    for colour in 0..COLOURS.pow(D as u32) {
        let digit: [usize; D] = std::array::from_fn(|d| (colour / COLOURS.pow(d as u32)) % COLOURS);
        let Some(m) = source_in_reach(lat, g, digit, REACH) else {
            continue;
        };
        for comp in 0..D {
            probe.u[m][comp] = 1.0;
            if model.uses_strain() {
                for &s in &strained {
                    probe.eps[s] = particle_strain(lat, bonds, &probe.u, s);
                }
            }
            let f = model.particle_force(bonds, &probe.u, &probe.eps, p);
            for (r, &val) in f.iter().enumerate() {
                if val != 0.0 {
                    row[r] += (-val).abs();
                }
            }
            probe.u[m][comp] = 0.0;
        }
    }
    for &s in &strained {
        probe.eps[s] = [[0.0; D]; D];
    }
    row.iter().copied().fold(0.0, f64::max)
}

/// `max over components r of sum_(m, c) |K_(i r),(m c)|` for every particle
/// `i`: the stiffness row sums that bound the fictitious density of dynamic
/// relaxation [N/m^4].
pub fn row_abs_sums<const D: usize>(model: &Model<D>, bonds: &BondState<D>) -> Vec<f64>
where
    Dim<D>: Space<D>,
{
    let mut rows = vec![[0.0f64; D]; model.len()];
    for_each_entry(model, bonds, |i, r, _, _, v| rows[i][r] += v.abs());
    rows.iter()
        .map(|r| r.iter().copied().fold(0.0, f64::max))
        .collect()
}
