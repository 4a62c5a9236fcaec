//! What a loading run is asked to do: the scheme, its limits and its
//! solvers' settings, and why a run cannot start.

use crate::failure::CrackPath;
use crate::invalid::{InvalidParameter, Parameter};
use crate::solver::adr::AdrParams;
use crate::solver::operator::Form;
use crate::solver::statics::StaticParams;
use crate::solver::SolveError;
use thiserror::Error;

/// Which scheme a run uses, without its settings: a label for reports,
/// tables and comparisons ([`SchemeParams::kind`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// One ADR step per displacement increment (the paper's scheme).
    StepPerIncrement,
    /// Equilibrium after every increment and after every breakage.
    QuasiStatic,
    /// Rate-free, event by event: a linear solve per break, the load scaled
    /// to the next bond's critical load ([`events`]). Displacement
    /// loads only; [`LoadingParams::increments`] counts events.
    Events,
}

/// How an increment's equilibrium is found in [`SchemeParams::QuasiStatic`].
#[derive(Debug, Clone, PartialEq)]
pub enum Equilibrium {
    /// Adaptive dynamic relaxation from rest to its tolerance, restarted
    /// after every increment and every breakage.
    Relaxation(AdrParams),
    /// A linear static solve of the current bonds (with its bonds fixed the
    /// lattice is linear), warm-started from the last equilibrium: the
    /// same breakage rule as the relaxation, with no transient and the
    /// solve's tolerance in place of the relaxation's. For the system the
    /// relaxation relaxes, solve the paper's form:
    /// [`StaticParams::krylov`]`(Form::Paper, tolerance)` (BiCGSTAB +
    /// multigrid; [`StaticParams::default`] is CG on the variational form).
    Static(StaticParams),
}

/// A scheme with the settings of the equilibrium method it uses. Only the
/// pairs that make sense exist: the paper's scheme is one step of a
/// relaxation, so it takes ADR settings; the event scheme's equilibria are
/// linear solves of unit loads; the quasi-static scheme takes either.
#[derive(Debug, Clone, PartialEq)]
pub enum SchemeParams {
    /// One ADR step per increment, relaxation and loading running together:
    /// damping cap, density safety and divergence limit apply (the
    /// tolerance and step limit do not: no relaxation is ever finished).
    StepPerIncrement(AdrParams),
    /// Equilibrium after every increment; if bonds broke, equilibrium again,
    /// until a check breaks nothing.
    QuasiStatic(Equilibrium),
    /// Rate-free, event by event.
    Events(EventParams),
}

impl SchemeParams {
    /// The scheme's label.
    pub fn kind(&self) -> Scheme {
        match self {
            Self::StepPerIncrement(_) => Scheme::StepPerIncrement,
            Self::QuasiStatic(_) => Scheme::QuasiStatic,
            Self::Events(_) => Scheme::Events,
        }
    }

    /// The relaxation's settings, when the scheme relaxes.
    pub fn adr(&self) -> Option<&AdrParams> {
        match self {
            Self::StepPerIncrement(a) | Self::QuasiStatic(Equilibrium::Relaxation(a)) => Some(a),
            _ => None,
        }
    }

    /// The linear solves' settings, when the scheme solves statically.
    pub fn statics(&self) -> Option<&StaticParams> {
        match self {
            Self::QuasiStatic(Equilibrium::Static(s)) => Some(s),
            Self::Events(e) => Some(&e.solver),
            _ => None,
        }
    }

    /// The scheme `kind` with the loading defaults: [`loading_adr`] for a
    /// relaxation (the quasi-static scheme relaxes), [`EventParams::default`].
    pub fn defaults(kind: Scheme) -> Self {
        Self::QuasiStatic(Equilibrium::Relaxation(loading_adr())).as_kind(kind)
    }

    /// The scheme `kind` with this one's settings where they carry over (the
    /// relaxation's ADR settings, the equilibrium of a quasi-static scheme,
    /// the event scheme's), the loading defaults otherwise ([`loading_adr`],
    /// [`EventParams::default`]; a quasi-static scheme made from another
    /// relaxes): one specimen's loading run under another scheme.
    pub fn as_kind(&self, kind: Scheme) -> SchemeParams {
        let adr = || self.adr().cloned().unwrap_or_else(loading_adr);
        match (kind, self) {
            (Scheme::StepPerIncrement, _) => Self::StepPerIncrement(adr()),
            (Scheme::QuasiStatic, Self::QuasiStatic(e)) => Self::QuasiStatic(e.clone()),
            (Scheme::QuasiStatic, _) => Self::QuasiStatic(Equilibrium::Relaxation(adr())),
            (Scheme::Events, Self::Events(e)) => Self::Events(e.clone()),
            (Scheme::Events, _) => Self::Events(EventParams::default()),
        }
    }

    /// Checks the settings of the equilibrium method.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        match self {
            Self::StepPerIncrement(a) | Self::QuasiStatic(Equilibrium::Relaxation(a)) => {
                a.validate()
            }
            Self::QuasiStatic(Equilibrium::Static(s)) => s.validate(),
            Self::Events(e) => e.validate(),
        }
    }
}

/// Parameters of a loading run.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadingParams {
    /// How loading and equilibrium interleave, and how equilibrium is found.
    pub scheme: SchemeParams,
    /// Stop after this many increments [-].
    pub increments: usize,
    /// Stop with [`Stop::Fractured`] when, after bonds have broken, the reaction
    /// falls below this fraction of its peak [-]; `0` disables. In `[0, 1)`.
    pub drop_fraction: f64,
    /// Record a history row every this many increments (>= 1); the last
    /// increment is always recorded.
    pub record_every: usize,
    /// Increments after which to keep displacement and damage fields.
    pub snapshots: Vec<usize>,
}

/// The relaxation settings of a loading run by default: a looser tolerance
/// than an elastic solve's (every increment relaxes again) and half its
/// step limit.
pub fn loading_adr() -> AdrParams {
    AdrParams {
        tolerance: 1e-6,
        max_steps: 100_000,
        ..AdrParams::default()
    }
}

impl Default for LoadingParams {
    fn default() -> Self {
        Self {
            scheme: SchemeParams::QuasiStatic(Equilibrium::Relaxation(loading_adr())),
            increments: 1000,
            drop_fraction: 0.1,
            record_every: 1,
            snapshots: Vec::new(),
        }
    }
}

impl LoadingParams {
    /// The defaults with `scheme`.
    pub fn with_scheme(scheme: SchemeParams) -> Self {
        Self {
            scheme,
            ..Self::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.scheme.validate()?;
        if !(self.drop_fraction.is_finite() && (0.0..1.0).contains(&self.drop_fraction)) {
            return Err(InvalidParameter {
                parameter: Parameter::LoadingDropFraction,
                value: self.drop_fraction,
                allowed: "must lie in [0, 1) (0 disables the post-peak stop)".into(),
            });
        }
        if self.record_every == 0 {
            return Err(InvalidParameter {
                parameter: Parameter::LoadingRecordEvery,
                value: 0.0,
                allowed: "must be >= 1 [increments]".into(),
            });
        }
        Ok(())
    }
}

/// Why a loading run cannot start.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LoadingError {
    /// A parameter out of range.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// No prescribed component has a nonzero rate.
    #[error(
        "no prescribed displacement has a nonzero rate: give the loaded particles a rate \
         [m/increment] with Boundary::prescribe"
    )]
    NoLoading,
    /// The relaxation (or the first linear solve) could not be set up.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// [`Scheme::Events`] was given a load it cannot scale.
    #[error("the event-driven scheme needs a proportional displacement load: {0}")]
    NotProportional(String),
    /// [`Scheme::Events`] without a failure criterion.
    #[error(
        "the event-driven scheme breaks bonds event by event and needs a failure criterion \
         (a critical energy w0 or a fracture energy Gc); load an elastic body with a \
         relaxation scheme or solve it statically"
    )]
    NoFailure,
}

/// How the bonds overloaded after a break (an avalanche) are broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Avalanche {
    /// Every bond above `w0` at the applied displacement breaks at once,
    /// then the lattice is solved again (the rule of the relaxation-based
    /// [`super::Scheme::QuasiStatic`]); the default.
    #[default]
    AllOverloaded,
    /// Only the most overloaded bond breaks per solve (Eliáš et al. 2010):
    /// one solve per broken bond, slower, and it dissipates less in the
    /// unstable phase.
    MostOverloaded,
}

/// Default [`EventParams::group_tolerance`] [-]: critical displacements
/// closer than this (relative) are ties. Two orders of magnitude above the
/// spread the default solve tolerance (1e-8) leaves between mirror-image
/// bonds of the SEN plate (1.1e-8), and far below the spacing of genuinely
/// different bonds' critical displacements (1e-4 and more).
pub const TIE_TOLERANCE: f64 = 1e-6;

/// Settings of the event-driven scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct EventParams {
    /// The linear solve of every event. Its tolerance must be tight enough
    /// that the order of the events does not depend on it.
    pub solver: StaticParams,
    /// In a stable event, also break every bond whose critical displacement
    /// lies within this relative distance of the smallest one [-], at the
    /// smallest one. The default, [`TIE_TOLERANCE`], groups only ties:
    /// bonds the solve cannot tell apart, such as the mirror images of a
    /// symmetric specimen, whose critical displacements differ by the
    /// solve's error (measured 1e-8 relative at tolerance 1e-8); breaking
    /// one of them first would let round-off choose the crack's side. `0`
    /// breaks exactly one bond per stable event; a value well above the
    /// default trades accuracy for fewer solves. In `[0, 0.1]`.
    pub group_tolerance: f64,
    /// The avalanche rule.
    pub avalanche: Avalanche,
    /// How crack paths form: the paper's model, or tracked crack
    /// directions ([`crate::failure::tracking`]).
    pub crack_path: CrackPath,
}

impl Default for EventParams {
    fn default() -> Self {
        Self {
            solver: StaticParams {
                form: Form::Paper,
                method: crate::solver::statics::Method::BiCgStab,
                tolerance: 1e-8,
                // a cheaper smoother and a larger direct coarsest level cost fewer CPU
                // seconds per event on cracked lattices, with the same events and loads
                // (measured with the event_speed example of nlbm-cases)
                smoother: crate::solver::multigrid::Smoother { degree: 2 },
                coarsest: 600,
                ..StaticParams::default()
            },
            group_tolerance: TIE_TOLERANCE,
            avalanche: Avalanche::AllOverloaded,
            crack_path: CrackPath::Lattice,
        }
    }
}

impl EventParams {
    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.solver.validate()?;
        if !(self.group_tolerance.is_finite() && (0.0..=0.1).contains(&self.group_tolerance)) {
            return Err(InvalidParameter {
                parameter: Parameter::LoadingGroupTolerance,
                value: self.group_tolerance,
                allowed: "must lie in [0, 0.1] (a relative distance of critical \
                          displacements; 0 breaks one bond per event)"
                    .into(),
            });
        }
        if let CrackPath::Tracked(t) = &self.crack_path {
            t.validate()?;
        }
        Ok(())
    }
}
