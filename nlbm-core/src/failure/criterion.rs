//! The failure criterion as a trait: what a bond's load must be for it to
//! break, written once and read by every check (the breakage check after a
//! relaxation, the check fused into the force evaluation, the event
//! scheme's exact scan, the elastic start).
//!
//! A criterion sees each intact, breakable bond through a [`BondLoad`]:
//! its criterion energy `w` [J/m^6] ([`crate::force::Model::bond_failure_energy`])
//! and its stretch `dl` [m]. Three questions:
//!
//! - [`FailureCriterion::breaks`]: does the bond break under this load?
//! - [`FailureCriterion::critical`]: on a linear branch, where the load at
//!   an applied displacement `delta` is `delta` times the unit load (the
//!   energy `delta^2 w1`, the stretch `delta dl1`), at which `delta > 0`
//!   does it break? This is the event scheme's exact scan.
//! - [`FailureCriterion::screen`]: an energy below which no bond breaks,
//!   if the criterion has one; the fused check skips a particle whose
//!   bound on its bonds' energies stays below it. A criterion without one
//!   is examined bond by bond everywhere (correct, slower).
//!
//! and one constraint, [`FailureCriterion::allows`]: whether a bond may
//! break at all (a crack path that confines breakage to a band of bonds is
//! this constraint); a bond it refuses is never examined.
//!
//! [`Failure`], the paper's critical bond energy, is the criterion every
//! scene uses.

use crate::invalid::{InvalidParameter, Parameter};
use crate::material::{critical_bond_energy, MaterialError, Section};
use crate::space::{Dim, Space};

/// Whether bonds in compression can break.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// A bond with stretch `dl < 0` never breaks (bond-based peridynamics
    /// convention; the default).
    #[default]
    Holds,
    /// The energy criterion applies whatever the sign of the stretch.
    Breaks,
}

/// The failure criterion of the bonds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// Critical bond energy `w0` [J/m^6]: a bond breaks when `w > w0`.
    pub critical_energy: f64,
    /// Whether compressed bonds can break.
    pub compression: Compression,
}

impl Failure {
    /// The criterion with critical bond energy `w0` [J/m^6] and the default
    /// compression policy ([`Compression::Holds`]).
    ///
    /// # Errors
    /// [`InvalidParameter`] naming `critical_energy` when `w0` is not a
    /// positive finite number.
    pub fn new(critical_energy: f64) -> Result<Self, InvalidParameter> {
        InvalidParameter::positive(Parameter::CriticalEnergy, critical_energy, "J/m^6")?;
        Ok(Self {
            critical_energy,
            compression: Compression::default(),
        })
    }

    /// The criterion from the critical energy release rate `Gc` [J/m^2] of a
    /// lattice of dimension `D` and spacing `2R = spacing` [m]
    /// ([`critical_bond_energy`], Eqs. 23 and 24), default compression
    /// policy.
    ///
    /// # Errors
    /// [`MaterialError`] when `Gc`, the spacing or the thickness is not a
    /// positive finite number, or the section does not fit `D`.
    pub fn from_fracture_energy<const D: usize>(
        gc: f64,
        section: Section,
        spacing: f64,
    ) -> Result<Self, MaterialError>
    where
        Dim<D>: Space<D>,
    {
        let w0 = critical_bond_energy::<D>(gc, section, spacing)?;
        Ok(Self::new(w0)?)
    }

    /// Checks the fields.
    ///
    /// # Errors
    /// As [`Failure::new`].
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        InvalidParameter::positive(Parameter::CriticalEnergy, self.critical_energy, "J/m^6")?;
        Ok(())
    }
}

/// A bond found above the critical energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrokenBond {
    /// The end with the lower particle index.
    pub particle: usize,
    /// Stencil index of the bond at `particle`.
    pub bond: usize,
    /// The other end.
    pub partner: usize,
    /// Energy `w` the bond held when it broke [J/m^6]
    /// ([`Model::bond_energy`]: with a surface correction, its factors
    /// times the energy the criterion compared with `w0`).
    pub energy: f64,
    /// Bond stretch `dl` when it broke [m].
    pub stretch: f64,
}

/// One bond's load as a criterion reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondLoad {
    /// The end with the lower particle index.
    pub particle: usize,
    /// Stencil index of the bond at `particle`.
    pub bond: usize,
    /// Reference length `l0` of the bond [m].
    pub length: f64,
    /// Criterion energy `w` [J/m^6] (without surface-correction factors).
    pub energy: f64,
    /// Stretch `dl` [m]; negative in compression.
    pub stretch: f64,
}

/// Where a bond breaks on a linear branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Critical {
    /// The applied displacement at which it breaks, in units of the
    /// branch's unit load [-] (`delta_b` for a unit of 1 m).
    pub factor: f64,
    /// Its criterion energy there [J/m^6].
    pub energy: f64,
}

/// An energy below which a criterion breaks no bond, for the fused check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenBound {
    /// No bond whose criterion energy is at most this breaks [J/m^6].
    pub energy: f64,
    /// Whether only stretched bonds (`dl >= 0`) can break.
    pub tension_only: bool,
}

/// A rule deciding when a bond breaks (module docs).
///
/// Implementations must be consistent: on a linear branch, a bond for which
/// `critical` gives `factor` breaks (`breaks` is true) for every applied
/// displacement above `factor` and for none below it. The scans examine
/// bonds in parallel, hence `Sync`.
pub trait FailureCriterion: Sync + std::fmt::Debug {
    /// Whether a bond under `load` breaks.
    fn breaks(&self, load: &BondLoad) -> bool;

    /// Where a bond whose unit load is `unit` breaks on its linear branch;
    /// `None` when it never does (unloaded, or compressed under a criterion
    /// that lets compressed bonds hold).
    fn critical(&self, unit: &BondLoad) -> Option<Critical>;

    /// An energy below which no bond breaks, if there is one.
    fn screen(&self) -> Option<ScreenBound> {
        None
    }

    /// Whether bond `bond` of particle `particle` (its lower end) may break
    /// at all.
    fn allows(&self, particle: usize, bond: usize) -> bool {
        let _ = (particle, bond);
        true
    }

    /// Checks the criterion's parameters.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first one out of range.
    fn validate(&self) -> Result<(), InvalidParameter> {
        Ok(())
    }
}

impl FailureCriterion for Failure {
    #[inline]
    fn breaks(&self, load: &BondLoad) -> bool {
        load.energy > self.critical_energy
            && (self.compression == Compression::Breaks || load.stretch >= 0.0)
    }

    /// The energy grows with the square of the load: `delta_b =
    /// sqrt(w0 / w1)`, where the bond holds exactly `w0`.
    #[inline]
    fn critical(&self, unit: &BondLoad) -> Option<Critical> {
        if self.compression == Compression::Holds && unit.stretch < 0.0 {
            return None;
        }
        (unit.energy > 0.0).then(|| Critical {
            factor: (self.critical_energy / unit.energy).sqrt(),
            energy: self.critical_energy,
        })
    }

    fn screen(&self) -> Option<ScreenBound> {
        Some(ScreenBound {
            energy: self.critical_energy,
            tension_only: self.compression == Compression::Holds,
        })
    }

    fn validate(&self) -> Result<(), InvalidParameter> {
        Failure::validate(self)
    }
}
