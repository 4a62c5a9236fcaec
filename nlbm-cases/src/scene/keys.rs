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
        P::WeibullModulus => ("material", Some("weibull_modulus")),
        P::TrackingRadius => ("material", Some("tracking_radius")),
        P::LookAhead => ("material", Some("look_ahead")),
        P::CrackPath => ("material", Some("crack_path")),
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
        // a backend is given in code, never by a scene
        P::StaticBackend => ("solver", None),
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

/// One key of a scene file's tables: the reader's allowed keys, units and
/// range messages come from here, and `docs/scenes.md`'s key tables show
/// the same units and defaults (checked by a test).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyDoc {
    /// The table: `lattice`, `material`, `boundary` (each `[[boundary]]`),
    /// `solver`, `loading` or `output`.
    pub table: &'static str,
    /// The key.
    pub key: &'static str,
    /// Its unit as the messages print it in brackets (`-`: none; empty
    /// for a selection).
    pub unit: &'static str,
    /// The allowed range or values, in words.
    pub range: &'static str,
    /// The default as the documentation states it (`required`, or what an
    /// absent key means); empty where the documentation gives none.
    pub default: &'static str,
    /// What the key sets, in a few words.
    pub help: &'static str,
}

const fn k(
    table: &'static str,
    key: &'static str,
    unit: &'static str,
    range: &'static str,
    default: &'static str,
    help: &'static str,
) -> KeyDoc {
    KeyDoc {
        table,
        key,
        unit,
        range,
        default,
        help,
    }
}

/// Every key of the tables `[lattice]`, `[material]`, `[[boundary]]`,
/// `[solver]`, `[loading]` and `[output]`, in the order the messages list
/// them. (`[[remove]]`, `[[crack]]` and the selections take keys by shape;
/// their tables in `docs/scenes.md` are by shape, not by key.)
pub const KEYS: &[KeyDoc] = &[
    k("lattice", "dim", "-", "2 or 3", "required", "the dimension"),
    k(
        "lattice",
        "spacing",
        "m",
        "> 0",
        "required",
        "the lattice spacing 2R",
    ),
    k(
        "lattice",
        "extent",
        "m",
        "dim numbers, each a whole number (>= 2) of spacings",
        "required",
        "the body size per axis",
    ),
    k(
        "lattice",
        "origin",
        "m",
        "dim numbers",
        "`[0, 0(, 0)]`",
        "the lower corner",
    ),
    k(
        "lattice",
        "plane",
        "-",
        "\"stress\" or \"strain\" (2D)",
        "required in 2D, refused in 3D",
        "the 2D plane mode",
    ),
    k(
        "lattice",
        "thickness",
        "m",
        "> 0 (2D)",
        "required in 2D, refused in 3D",
        "the plate thickness",
    ),
    k(
        "lattice",
        "bonds",
        "-",
        "\"nlbm\", \"classical\" or \"nlbm-dilatation\"",
        "`\"nlbm\"`",
        "the bond model",
    ),
    k(
        "lattice",
        "surface",
        "-",
        "\"none\" or \"line-end\"",
        "`\"none\"`",
        "the free-surface correction",
    ),
    k(
        "material",
        "youngs_modulus",
        "Pa",
        "> 0",
        "required",
        "Young's modulus E",
    ),
    k(
        "material",
        "poisson_ratio",
        "-",
        "checked against calibration and stability when built",
        "required",
        "Poisson's ratio nu",
    ),
    k(
        "material",
        "density",
        "kg/m^3",
        "> 0",
        "required",
        "the mass density",
    ),
    k(
        "material",
        "fracture_energy",
        "J/m^2",
        "> 0",
        "absent: no fracture",
        "the fracture energy Gc",
    ),
    k(
        "material",
        "critical_energy",
        "J/m^6",
        "> 0",
        "absent: no fracture",
        "the critical bond energy density w0, instead of Gc",
    ),
    k(
        "material",
        "compression",
        "-",
        "\"holds\" or \"breaks\"",
        "`\"holds\"`",
        "whether compressed bonds can break",
    ),
    k(
        "material",
        "weibull_modulus",
        "-",
        ">= 1; with disorder_seed, only with fracture_energy or critical_energy",
        "absent: every bond at `w0`",
        "strength disorder: each bond's w0 times a Weibull factor of this modulus and unit mean",
    ),
    k(
        "material",
        "disorder_seed",
        "-",
        "a whole number from 0 to 4294967295; with weibull_modulus",
        "absent: no disorder",
        "the seed of the disorder's factors (the same seed, the same factors)",
    ),
    k(
        "material",
        "crack_path",
        "-",
        "\"lattice\" or \"tracked\"; \"tracked\" only in 2D with scheme = \"event_driven\"",
        "`\"lattice\"`",
        "how crack paths form: where the criterion breaks bonds, or along tracked crack directions",
    ),
    k(
        "material",
        "tracking_radius",
        "spacings",
        ">= 1.5; with crack_path = \"tracked\"",
        "3",
        "radius of the stress average that gives a tip its direction; nucleation only farther from a crack",
    ),
    k(
        "material",
        "look_ahead",
        "spacings",
        "1 to 10; with crack_path = \"tracked\"",
        "1.6",
        "length of the segment ahead of a tip whose crossing bonds may break",
    ),
    k(
        "material",
        "tracking_rule",
        "-",
        "\"principal_stress\", \"max_tangential_stress\" or \"stress_intensity\"; with crack_path = \"tracked\"",
        "`\"principal_stress\"`",
        "how a tip takes its direction from the stress field",
    ),
    k(
        "boundary",
        "select",
        "",
        "one selection",
        "",
        "which particles",
    ),
    k(
        "boundary",
        "fix",
        "-",
        "component names",
        "",
        "components held at zero",
    ),
    k(
        "boundary",
        "displacement",
        "m",
        "values by component",
        "",
        "prescribed displacements",
    ),
    k(
        "boundary",
        "rate",
        "m/increment",
        "values by component",
        "",
        "prescribed increments per loading step",
    ),
    k(
        "boundary",
        "traction",
        "Pa",
        "dim numbers (face selections)",
        "",
        "a traction",
    ),
    k(
        "boundary",
        "body_force",
        "N/m^3",
        "dim numbers",
        "",
        "a body force",
    ),
    k(
        "solver",
        "method",
        "-",
        "\"adr\" or \"static\"",
        "`\"adr\"`; `\"static\"` with `scheme = \"event_driven\"`",
        "the equilibrium method",
    ),
    k(
        "solver",
        "tolerance",
        "-",
        "> 0",
        "ADR 1e-8, in a loading run 1e-6; static 1e-8",
        "the relative residual",
    ),
    k(
        "solver",
        "max_steps",
        "steps",
        ">= 1",
        "200000; in a loading run 100000",
        "ADR's step limit",
    ),
    k(
        "solver",
        "damping_cap",
        "-",
        "0 < c < 2",
        "1.9",
        "ADR's damping cap",
    ),
    k(
        "solver",
        "density_safety",
        "-",
        ">= 1",
        "1.0",
        "ADR's density safety factor",
    ),
    k(
        "solver",
        "divergence_limit",
        "-",
        "> 0",
        "1e8",
        "ADR's divergence limit",
    ),
    k(
        "solver",
        "krylov",
        "-",
        "\"bicgstab\", \"cg\" or \"direct\"",
        "`\"bicgstab\"`",
        "the static solver's method",
    ),
    k(
        "solver",
        "preconditioner",
        "-",
        "\"multigrid\", \"jacobi\" or \"none\"",
        "`\"multigrid\"`",
        "the static solver's preconditioner",
    ),
    k(
        "solver",
        "form",
        "-",
        "\"paper\" or \"variational\"",
        "`\"paper\"`",
        "the tangential form of the static solve",
    ),
    k(
        "solver",
        "max_iterations",
        "iterations",
        ">= 1",
        "2000",
        "the static solver's iteration limit",
    ),
    k(
        "loading",
        "scheme",
        "-",
        "\"event_driven\", \"quasi_static\" or \"step_per_increment\"",
        "required",
        "the loading scheme",
    ),
    k(
        "loading",
        "increments",
        "increments",
        ">= 1",
        "required",
        "the number of load increments at most",
    ),
    k(
        "loading",
        "drop_fraction",
        "-",
        "must lie in [0, 1) (0 disables the post-peak stop)",
        "0.1",
        "the post-peak stop",
    ),
    k(
        "loading",
        "record_every",
        "increments",
        ">= 1",
        "1",
        "the history interval",
    ),
    k(
        "loading",
        "preload_fraction",
        "-",
        "0 < preload_fraction < 1 (a fraction of the first-break load; remove the key to \
         start at rest)",
        "absent: start at rest",
        "the elastic start",
    ),
    k(
        "loading",
        "group_tolerance",
        "-",
        "0 <= group_tolerance <= 0.1 (a relative distance of critical displacements; 0 \
         breaks only exact ties together)",
        "1e-6",
        "the event scheme's grouping of breaks",
    ),
    k(
        "loading",
        "avalanche",
        "-",
        "\"all_overloaded\" or \"most_overloaded\"",
        "`\"all_overloaded\"`",
        "the event scheme's avalanche rule",
    ),
    k(
        "output",
        "fields",
        "-",
        "\"displacement\", \"damage\", \"strain\", \"stress\"",
        "all four",
        "the columns of particles.csv",
    ),
    k(
        "output",
        "vtk",
        "-",
        "true or false",
        "`true`",
        "whether to write particles.vtu",
    ),
    k(
        "output",
        "checkpoint_every",
        "increments",
        ">= 0",
        "0",
        "the checkpoint interval",
    ),
    k(
        "output",
        "checkpoint_minutes",
        "min",
        "> 0",
        "unset: by count only",
        "the checkpoint interval in wall time",
    ),
    k(
        "output",
        "series_every",
        "increments",
        ">= 0",
        "0: none",
        "the ParaView series interval",
    ),
];

/// The keys of `table`, in the table's order.
pub(crate) fn keys_of(table: &str) -> Vec<&'static str> {
    KEYS.iter()
        .filter(|d| d.table == table)
        .map(|d| d.key)
        .collect()
}

/// The entry of `key` in `table` (the table name without an array index).
pub(crate) fn doc(table: &str, key: &str) -> Option<&'static KeyDoc> {
    KEYS.iter().find(|d| d.table == table && d.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every core parameter that a key sets names a key of the table.
    #[test]
    fn every_mapped_key_is_in_the_table() {
        use Parameter as P;
        for p in [
            P::YoungsModulus,
            P::PoissonRatio,
            P::Density,
            P::FractureEnergy,
            P::CriticalEnergy,
            P::Spacing,
            P::Thickness,
            P::Origin,
            P::FitRegularisation,
            P::AdrTolerance,
            P::AdrDivergenceLimit,
            P::AdrDampingCap,
            P::AdrDensitySafety,
            P::StaticTolerance,
            P::StaticForm,
            P::StaticMethod,
            P::StaticMaxIterations,
            P::StaticSmootherDegree,
            P::LoadingGroupTolerance,
            P::LoadingDropFraction,
            P::LoadingRecordEvery,
            P::SelectBox,
            P::Displacement,
            P::Rate,
            P::Traction,
            P::BodyForce,
        ] {
            let s = scene_key(p);
            let key = s.key.unwrap_or_default();
            assert!(doc(s.table, key).is_some(), "{p}: {}", s.path());
        }
        // the crack keys are by shape, not in the table
        assert_eq!(scene_key(P::CrackEdgeA).path(), "crack.edge_a");
        assert_eq!(scene_key(P::Checkpoint).path(), "loading");
    }
}
