//! The scene keys and what they set.
//!
//! [`scene_key`] maps every parameter id of nlbm-core
//! ([`nlbm_core::invalid::Parameter`]) to the key of a scene file that
//! sets it, so that a core error is reported on the user's key; the match
//! is exhaustive, so a new core parameter cannot go unmapped.

use nlbm_core::invalid::Parameter;

/// Where a core parameter comes from in a scene file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SceneKey {
    /// The table (`lattice`, `material`, `solver`, ...; `boundary` and
    /// `crack` are arrays of tables, whose index the caller knows).
    pub table: &'static str,
    /// The key in the table; `None` for a parameter that no key sets (the
    /// library's own choice, reported on the table that leads to it).
    pub key: Option<&'static str>,
}

impl SceneKey {
    /// `table.key`, or the table alone.
    pub fn path(self) -> String {
        match self.key {
            Some(k) => format!("{}.{k}", self.table),
            None => self.table.to_string(),
        }
    }
}

/// The scene key that sets core parameter `p`.
pub(crate) fn scene_key(p: Parameter) -> SceneKey {
    use Parameter as P;
    let (table, key) = match p {
        P::YoungsModulus => ("material", Some("youngs_modulus")),
        P::PoissonRatio => ("material", Some("poisson_ratio")),
        P::Density => ("material", Some("density")),
        P::FractureEnergy => ("material", Some("fracture_energy")),
        P::CriticalEnergy => ("material", Some("critical_energy")),
        // the measured fracture energy of a run, not an input
        P::CrackArea | P::Dissipated => ("material", None),
        P::Spacing => ("lattice", Some("spacing")),
        P::Thickness => ("lattice", Some("thickness")),
        P::Origin => ("lattice", Some("origin")),
        // the fitted corrections, which no scene selects
        P::FitRegularisation | P::FitTolerance => ("lattice", Some("surface")),
        // the stability analysis of the lattice's calibration
        P::ZeroTolerance | P::Grid | P::RayHalvings | P::BlochTolerance => ("lattice", None),
        P::AdrTolerance | P::StaticTolerance => ("solver", Some("tolerance")),
        P::AdrDivergenceLimit => ("solver", Some("divergence_limit")),
        P::AdrDampingCap => ("solver", Some("damping_cap")),
        P::AdrDensitySafety => ("solver", Some("density_safety")),
        P::AdrHistoryEvery | P::AdrDensityLen | P::AdrDensity | P::AdrStateLen => ("solver", None),
        P::StaticForm => ("solver", Some("form")),
        P::StaticMethod => ("solver", Some("krylov")),
        P::StaticMaxIterations => ("solver", Some("max_iterations")),
        // the multigrid's own settings
        P::StaticSmootherDegree | P::StaticCoarsest => ("solver", Some("preconditioner")),
        P::LoadingGroupTolerance => ("loading", Some("group_tolerance")),
        P::LoadingDropFraction => ("loading", Some("drop_fraction")),
        P::LoadingRecordEvery => ("loading", Some("record_every")),
        // `nlbm run --resume`'s checkpoint of a loading run
        P::Checkpoint => ("loading", None),
        P::SelectBox | P::SelectNearest | P::SelectCenter | P::SelectRadius => {
            ("boundary", Some("select"))
        }
        P::Displacement => ("boundary", Some("displacement")),
        P::Rate => ("boundary", Some("rate")),
        P::Traction => ("boundary", Some("traction")),
        P::BodyForce => ("boundary", Some("body_force")),
        P::CrackStart => ("crack", Some("start")),
        P::CrackEnd => ("crack", Some("end")),
        P::CrackCorner => ("crack", Some("corner")),
        P::CrackEdgeA => ("crack", Some("edge_a")),
        P::CrackEdgeB => ("crack", Some("edge_b")),
    };
    SceneKey { table, key }
}
