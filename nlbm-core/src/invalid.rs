//! The error of a number out of range: [`InvalidParameter`], naming the
//! parameter by a typed id ([`Parameter`]) so that a front end (the scene
//! reader) can map it to its own key without matching strings.

use thiserror::Error;

/// A parameter of this crate that can be rejected. [`Parameter::name`] is
/// the name the messages show (the struct field, with its struct's prefix
/// where two share a field name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parameter {
    /// Young's modulus E [Pa].
    YoungsModulus,
    /// Poisson's ratio nu [-].
    PoissonRatio,
    /// Mass density [kg/m^3].
    Density,
    /// Lattice spacing 2R [m].
    Spacing,
    /// 2D section thickness [m].
    Thickness,
    /// A lattice's lower corner [m].
    Origin,
    /// Fracture energy Gc [J/m^2].
    FractureEnergy,
    /// Critical bond energy density w0 [J/m^6].
    CriticalEnergy,
    /// The Weibull modulus of the bonds' strength disorder [-].
    WeibullModulus,
    /// The averaging radius of crack-direction tracking [spacings].
    TrackingRadius,
    /// The look-ahead of crack-direction tracking [spacings].
    LookAhead,
    /// How crack paths form (tracking's dimension, a pre-crack point).
    CrackPath,
    /// The crack area a dissipated energy is divided by [m^2].
    CrackArea,
    /// A dissipated energy [J].
    Dissipated,
    /// A surface fit's regularisation [-].
    FitRegularisation,
    /// A surface fit's tolerance [-].
    FitTolerance,
    /// ADR's relative residual tolerance [-].
    AdrTolerance,
    /// ADR's divergence limit [-].
    AdrDivergenceLimit,
    /// ADR's cap on the damping coefficient [-].
    AdrDampingCap,
    /// ADR's safety factor on the fictitious density [-].
    AdrDensitySafety,
    /// ADR's residual-history interval [steps].
    AdrHistoryEvery,
    /// The number of ADR fictitious densities (one per particle and axis).
    AdrDensityLen,
    /// An ADR fictitious density [N/m^4 step^2].
    AdrDensity,
    /// The length of an ADR state given to resume.
    AdrStateLen,
    /// The static solver's relative residual tolerance [-].
    StaticTolerance,
    /// The static solver's tangential form.
    StaticForm,
    /// The static solver's Krylov method with its form.
    StaticMethod,
    /// The static solver's iteration limit.
    StaticMaxIterations,
    /// The multigrid smoother's polynomial degree.
    StaticSmootherDegree,
    /// The multigrid's coarsest level size [particles].
    StaticCoarsest,
    /// A user-supplied linear backend (its operator's constraints).
    StaticBackend,
    /// The event scheme's group tolerance [-].
    LoadingGroupTolerance,
    /// The post-peak stop's fraction of the peak reaction [-].
    LoadingDropFraction,
    /// The history interval of a loading run [increments].
    LoadingRecordEvery,
    /// A checkpoint given to resume a loading run.
    Checkpoint,
    /// A selection box's corners [m].
    SelectBox,
    /// A nearest-particle selection's point [m].
    SelectNearest,
    /// A ball selection's centre [m].
    SelectCenter,
    /// A ball selection's radius [m].
    SelectRadius,
    /// A prescribed displacement [m].
    Displacement,
    /// A prescribed displacement rate [m/step].
    Rate,
    /// A traction [Pa].
    Traction,
    /// A body force [N/m^3].
    BodyForce,
    /// A segment crack's first tip [m].
    CrackStart,
    /// A segment crack's second tip [m].
    CrackEnd,
    /// A parallelogram crack's corner [m].
    CrackCorner,
    /// A parallelogram crack's first edge [m].
    CrackEdgeA,
    /// A parallelogram crack's second edge [m].
    CrackEdgeB,
    /// The zero tolerance of a finite lattice's eigenvalues [-].
    ZeroTolerance,
    /// The Bloch-wave scan's grid size.
    Grid,
    /// The Bloch-wave scan's ray halvings.
    RayHalvings,
    /// The Bloch-wave scan's tolerance [-].
    BlochTolerance,
}

impl Parameter {
    /// The name the messages show.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::YoungsModulus => "youngs_modulus",
            Parameter::PoissonRatio => "poisson_ratio",
            Parameter::Density => "density",
            Parameter::Spacing => "spacing",
            Parameter::Thickness => "thickness",
            Parameter::Origin => "origin",
            Parameter::FractureEnergy => "fracture_energy",
            Parameter::CriticalEnergy => "critical_energy",
            Parameter::WeibullModulus => "weibull_modulus",
            Parameter::TrackingRadius => "tracking_radius",
            Parameter::LookAhead => "look_ahead",
            Parameter::CrackPath => "crack_path",
            Parameter::CrackArea => "crack_area",
            Parameter::Dissipated => "dissipated",
            Parameter::FitRegularisation => "regularisation",
            Parameter::FitTolerance => "tolerance",
            Parameter::AdrTolerance => "adr.tolerance",
            Parameter::AdrDivergenceLimit => "adr.divergence_limit",
            Parameter::AdrDampingCap => "adr.damping_cap",
            Parameter::AdrDensitySafety => "adr.density_safety",
            Parameter::AdrHistoryEvery => "adr.history_every",
            Parameter::AdrDensityLen => "adr.density.len",
            Parameter::AdrDensity => "adr.density",
            Parameter::AdrStateLen => "adr.state.len",
            Parameter::StaticTolerance => "static.tolerance",
            Parameter::StaticForm => "static.form",
            Parameter::StaticMethod => "static.method",
            Parameter::StaticMaxIterations => "static.max_iterations",
            Parameter::StaticSmootherDegree => "static.smoother.degree",
            Parameter::StaticCoarsest => "static.coarsest",
            Parameter::StaticBackend => "static.backend",
            Parameter::LoadingGroupTolerance => "loading.group_tolerance",
            Parameter::LoadingDropFraction => "loading.drop_fraction",
            Parameter::LoadingRecordEvery => "loading.record_every",
            Parameter::Checkpoint => "checkpoint",
            Parameter::SelectBox => "select.box",
            Parameter::SelectNearest => "select.nearest",
            Parameter::SelectCenter => "select.center",
            Parameter::SelectRadius => "select.radius",
            Parameter::Displacement => "displacement",
            Parameter::Rate => "rate",
            Parameter::Traction => "traction",
            Parameter::BodyForce => "body_force",
            Parameter::CrackStart => "crack.start",
            Parameter::CrackEnd => "crack.end",
            Parameter::CrackCorner => "crack.corner",
            Parameter::CrackEdgeA => "crack.edge_a",
            Parameter::CrackEdgeB => "crack.edge_b",
            Parameter::ZeroTolerance => "zero_tolerance",
            Parameter::Grid => "grid",
            Parameter::RayHalvings => "ray_halvings",
            Parameter::BlochTolerance => "tolerance",
        }
    }
}

impl std::fmt::Display for Parameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A parameter that is not a finite number or lies outside its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{parameter} = {value:e} is not allowed: {allowed}")]
pub struct InvalidParameter {
    /// Which parameter.
    pub parameter: Parameter,
    /// The rejected value.
    pub value: f64,
    /// The allowed range and why, in words.
    pub allowed: String,
}

impl InvalidParameter {
    /// Checks that `value` is finite and strictly positive.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming `parameter` when it is not.
    pub fn positive(parameter: Parameter, value: f64, unit: &str) -> Result<f64, Self> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(Self {
                parameter,
                value,
                allowed: Self::positive_range(unit),
            })
        }
    }

    /// What [`InvalidParameter::positive`] allows, in words, for a number
    /// in `unit`.
    pub fn positive_range(unit: &str) -> String {
        format!("must be a finite number > 0 [{unit}]")
    }

    /// Checks that `value` is finite.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming `parameter` when it is NaN or infinite.
    pub fn finite(parameter: Parameter, value: f64, unit: &str) -> Result<f64, Self> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(Self {
                parameter,
                value,
                allowed: format!("must be a finite number [{unit}]"),
            })
        }
    }
}
