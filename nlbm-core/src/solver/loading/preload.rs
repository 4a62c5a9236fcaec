//! Elastic start of a loading run: instead of stepping through the linear
//! range increment by increment, the run starts from the relaxed elastic
//! state at a fraction of the load at which the first bond reaches `w0`.
//!
//! Up to the first break the lattice is linear, so its equilibrium at any
//! load is the equilibrium at a unit load scaled: one direct solve
//! ([`crate::solver::direct::solve`], sparse LU) at `unit_increments`
//! increments gives every bond's unit load, and the criterion's critical
//! factor ([`FailureCriterion::critical`]: `sqrt(w0 / w1)` for the bond
//! energy) says at how many unit loads the first bond breaks. The start
//! advances the prescribed values to `fraction` of that and sets the
//! displacement to the unit solution scaled. The Ayatollahi-Aliha plate
//! case and scenes with `[loading] preload_fraction` use it.

use crate::bc::Boundary;
use crate::failure::{first_critical, FailureCriterion};
use crate::force::Model;
use crate::solver::{direct, SolveError};
use crate::space::{Dim, Space};
use crate::state::State;
use thiserror::Error;

/// What an elastic start did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preload {
    /// First-break load in units of the unit solve [-]: the first bond
    /// reaches `w0` after `scale * unit_increments` increments.
    pub scale: f64,
    /// Increments the start stands for [-] (`fraction * scale *
    /// unit_increments`, not a whole number).
    pub increments: f64,
    /// Applied displacement of the start [m]: `increments` times the
    /// largest `|rate|` (the loading driver's displacement measure).
    pub displacement: f64,
}

/// Why an elastic start cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PreloadError {
    /// A fraction outside `(0, 1)` or a unit that is not positive.
    #[error(
        "{what} = {value}: the fraction of the first-break load must lie in (0, 1) and the unit \
         solve's increments must be > 0"
    )]
    Invalid {
        /// Which argument.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// Not a load proportional to the increments.
    #[error(
        "an elastic start scales the solution at a unit load, so it needs a load proportional to \
         the increments: {0}"
    )]
    NotProportional(String),
    /// The unit solve failed.
    #[error("the unit elastic solve failed: {0}")]
    Solve(#[from] SolveError),
    /// Nothing is strained.
    #[error(
        "no breakable bond carries energy under the unit load (the rates move the body rigidly, or \
         every bond is unbreakable or compressed): start at rest instead"
    )]
    NoEnergy,
}

/// Moves `bc` and `state` (an undeformed state, as built) to the elastic
/// equilibrium at `fraction` of the first-break load (module docs);
/// `unit_increments` is the load of the unit solve in increments (any
/// positive value: the problem is linear; the result depends on it only
/// through round-off).
///
/// # Errors
/// [`PreloadError`]: `fraction` outside `(0, 1)`, a non-positive unit, a
/// nonzero prescribed value or body force (the load would not scale), no
/// prescribed rate, a singular unit problem, or no bond strained by it.
pub fn elastic_start<const D: usize>(
    model: &Model<D>,
    bc: &mut Boundary<D>,
    state: &mut State<D>,
    criterion: &dyn FailureCriterion,
    fraction: f64,
    unit_increments: f64,
) -> Result<Preload, PreloadError>
where
    Dim<D>: Space<D>,
{
    if !(fraction > 0.0 && fraction < 1.0) {
        return Err(PreloadError::Invalid {
            what: "fraction",
            value: fraction,
        });
    }
    if !(unit_increments.is_finite() && unit_increments > 0.0) {
        return Err(PreloadError::Invalid {
            what: "unit_increments",
            value: unit_increments,
        });
    }
    if let Some(p) = bc.prescribed().iter().find(|p| p.value != 0.0) {
        return Err(PreloadError::NotProportional(format!(
            "particle {} has a prescribed displacement {:e} m before the first increment (give \
             the loaded particles a rate only)",
            p.particle, p.value
        )));
    }
    if bc.body_forces().iter().flatten().any(|&b| b != 0.0) {
        return Err(PreloadError::NotProportional(
            "a traction or body force does not grow with the increments (drive the load by a \
             rate only)"
                .into(),
        ));
    }
    let r_ref = bc.reference_rate();
    if r_ref == 0.0 {
        return Err(PreloadError::NotProportional(
            "no prescribed displacement has a rate".into(),
        ));
    }
    let n1 = unit_increments;
    let mut unit_bc = bc.clone();
    unit_bc.advance(n1);
    let mut unit = state.clone();
    direct::solve(model, &unit_bc, &mut unit)?;
    unit.update_fields(model);
    let first = first_critical(model, &unit.bonds, &unit.u, &unit.strain, criterion);
    let scale = first.ok_or(PreloadError::NoEnergy)?.factor;
    let n0 = fraction * scale * n1;
    bc.advance(n0);
    let s = n0 / n1;
    for (u, v) in state.u.iter_mut().zip(&unit.u) {
        *u = std::array::from_fn(|d| v[d] * s);
    }
    bc.impose(&mut state.u);
    state.update_fields(model);
    Ok(Preload {
        scale,
        increments: n0,
        displacement: n0 * r_ref,
    })
}
