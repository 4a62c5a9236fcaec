//! Scene files: one TOML file describes one run completely (lattice,
//! material, removed shapes, pre-cracks, boundary conditions, solver,
//! loading schedule and outputs), in SI units.
//!
//! [`Scene::parse`] reads and checks the file; [`Scene::build`] builds the
//! nlbm-core objects through their public constructors; [`Scene::to_toml`]
//! writes a scene (a case builder's) as the text that reads back to it. Every error is a
//! [`SceneError`] whose message reads
//! `FILE:LINE: key `x`: value ..., allowed ...`.
//!
//! # Keys (units in brackets)
//!
//! The keys of each table, their units, ranges and defaults: [`KEYS`]
//! (the reader's source for key names, units and range messages).
//!
//! ```toml
//! [lattice]
//! dim = 2                    # 2 or 3
//! spacing = 1.0e-3           # 2R [m], > 0
//! extent = [0.08, 0.04]      # body size per axis [m], a whole number >= 2 of spacings
//! origin = [0.0, 0.0]        # lower corner [m] (default 0)
//! plane = "stress"           # 2D only: "stress" or "strain"
//! thickness = 1.0e-3         # 2D only [m]
//! bonds = "nlbm"             # "nlbm" (default), "classical" (normal bonds only) or
//!                            # "nlbm-dilatation" (above nu = 1/4, plane stress 1/3: normal bonds and a
//!                            # dilatation term instead of ks < 0; stable on free bodies up to 0.499)
//! surface = "none"           # free-surface correction: "none" (default) or "line-end" (per-bond
//!                            # factors from the lattice after [[remove]]; pre-cracks and bonds broken
//!                            # later leave uncorrected faces: nlbm_core::surface)
//!
//! [material]
//! youngs_modulus = 70e9      # E [Pa]
//! poisson_ratio = 0.3        # nu [-], checked against calibration and stability
//! density = 2700             # [kg/m^3]
//! fracture_energy = 36.4e3   # optional: Gc [J/m^2] (w0 from Eqs. 23-24)
//! critical_energy = 6.07e15  # optional, instead of Gc: w0 [J/m^6]
//! compression = "holds"      # with Gc or w0: "holds" (default) or "breaks"
//!
//! [[remove]]                 # material removed (particles whose centre is inside)
//! shape = "circle"           # circle (2D) / sphere (3D): center [m], radius [m]
//! center = [0.04, 0.02]      # box: min, max [m]; cylinder (3D): axis "x"|"y"|"z", center, radius
//! radius = 0.005             # half_space (2D and 3D): point [m], normal [-] (any nonzero length):
//!                            # removes centres p with (p - point) . normal > 0, keeps those on the plane
//!
//! [[crack]]                  # pre-crack: bonds crossing it start broken
//! shape = "segment"          # 2D: start, end [m]; 3D: "parallelogram" corner, edge_a, edge_b [m]
//! start = [0.0, 0.02]
//! end = [0.02, 0.02]
//!
//! [[boundary]]
//! select = { face = "x_min" }   # or { min = [..], max = [..] } (box [m]), { center = [..], radius = .. }
//!                               # (disc / sphere [m]: centres with |x - center| < radius), { nearest = [..] } [m], { all = true }
//! fix = ["x"]                   # components held at zero
//! displacement = { y = 0.0 }    # prescribed value [m]
//! rate = { y = 2e-6 }           # increment per loading step [m/increment]
//! traction = [100e6, 0.0]       # face selections only [Pa]
//! body_force = [0.0, -9.81e3]   # [N/m^3]
//!                               # displacement and rate are prescribed particle by particle (x, y, z of
//!                               # each selected particle in turn), fix component by component
//!
//! [[unbreakable]]               # with Gc or w0 only: bonds with an end in the selection never break
//! select = { center = [0.02, 0.02], radius = 0.02 }   # any selection of [[boundary]]; pre-cracks still cut them
//!
//! [solver]                      # adaptive dynamic relaxation (defaults of AdrParams)
//! method = "adr"                # or "static" (elastic scenes, and the solves of
//!                               # scheme = "event_driven", where it is the default)
//! tolerance = 1e-8              # relative residual [-] (static: of the Krylov method)
//! max_steps = 200000            # ADR only
//! damping_cap = 1.9             # ADR only
//! density_safety = 1.0          # ADR only
//! divergence_limit = 1e8        # ADR only
//! # method = "static" only (solver::statics; defaults shown):
//! # krylov = "bicgstab"         # "bicgstab", "cg" (variational form only), "direct" (sparse LU / Cholesky)
//! # preconditioner = "multigrid" # "multigrid", "jacobi", "none"
//! # form = "paper"              # tangential form: "paper" (what ADR relaxes) or "variational"
//! # max_iterations = 2000
//!
//! [loading]                     # required with a `rate`, refused without
//! scheme = "quasi_static"       # or "step_per_increment" (the paper's), or "event_driven"
//!                               # (rate-free, sequentially linear: one static solve per event;
//!                               # the rates give the direction of a proportional load, their
//!                               # size only the unit; [solver] is then the static solver's)
//! increments = 1000             # event_driven: the event limit
//! drop_fraction = 0.1           # stop below this fraction of the peak reaction after breakage
//! record_every = 1              # history row every N increments
//! preload_fraction = 0.9        # optional, with Gc or w0: start from the relaxed elastic state at this
//!                               # fraction (0 < f < 1) of the load at which the first bond reaches w0
//!                               # (one direct solve, scaled; needs every prescribed value 0 before the
//!                               # first increment and no traction or body force); absent: start at rest.
//!                               # history.csv's displacement counts the preload.
//!                               # Not with event_driven (its first event is exact).
//! # event_driven only (defaults shown):
//! # group_tolerance = 1e-6       # critical displacements within this relative distance of the
//!                               # smallest break in one event [-], 0 ..= 0.1
//! # avalanche = "all_overloaded" # or "most_overloaded" (one bond per solve while any is over w0)
//!
//! [output]
//! fields = ["displacement", "damage", "strain", "stress"]   # columns of particles.csv
//! vtk = true                    # particles.vtu
//! checkpoint_every = 0          # loading runs: checkpoint every N increments (0: never)
//! checkpoint_minutes = 30.0     # loading runs, optional: also one this many minutes [min] of
//!                               # wall time after the last (checked after every increment), > 0
//! series_every = 0              # loading runs: a ParaView series (series.pvd + series/*.vtu,
//!                               # displacement and damage, time = applied displacement [m])
//!                               # with a frame every N increments and the last (0: none)
//! ```

mod build;
pub mod builtin;
mod error;
mod keys;
mod read;
mod write;

pub use build::{criterion, memory_estimate, BuiltScene, Specimen, PRELOAD_UNIT_INCREMENTS};
pub use error::{Loc, Problem, SceneError};
pub use keys::{KeyDoc, KEYS};
pub use write::typed;

use nlbm_core::failure::{Compression, CrackPath, Disorder};
use nlbm_core::material::{BondModel, Elastic, Section};
use nlbm_core::solver::adr::AdrParams;
use nlbm_core::solver::events::{Avalanche, EventParams};
use nlbm_core::solver::loading::{Equilibrium, LoadingParams, Scheme, SchemeParams};
use nlbm_core::solver::operator::Form;
use nlbm_core::solver::statics::{Method, Preconditioner, StaticParams};
use nlbm_core::surface::Method as SurfaceMethod;
use std::collections::BTreeMap;
use std::path::Path;

/// The loading schemes by their scene name (`[loading] scheme`): the one
/// place a scheme of [`nlbm_core::solver::loading`] gets its name; the
/// reader, the writer and the run summary read it from here.
pub const SCHEMES: [(&str, Scheme); 3] = [
    ("quasi_static", Scheme::QuasiStatic),
    ("step_per_increment", Scheme::StepPerIncrement),
    ("event_driven", Scheme::Events),
];
/// The event scheme's avalanche rules by their scene name (`[loading]
/// avalanche`).
pub const AVALANCHES: [(&str, Avalanche); 2] = [
    ("all_overloaded", Avalanche::AllOverloaded),
    ("most_overloaded", Avalanche::MostOverloaded),
];
/// The static solver's methods by their scene name (`[solver] krylov`).
pub const KRYLOV: [(&str, Method); 3] = [
    ("bicgstab", Method::BiCgStab),
    ("cg", Method::Cg),
    ("direct", Method::Direct),
];
/// The static solver's preconditioners by their scene name
/// (`[solver] preconditioner`).
pub const PRECONDITIONERS: [(&str, Preconditioner); 3] = [
    ("multigrid", Preconditioner::Multigrid),
    ("jacobi", Preconditioner::Jacobi),
    ("none", Preconditioner::Identity),
];
/// The tangential forms a static solve takes, by their scene name
/// (`[solver] form`).
pub const FORMS: [(&str, Form); 2] = [("paper", Form::Paper), ("variational", Form::Variational)];

/// The bond models by their scene name (`[lattice] bonds`).
pub const BONDS: [(&str, BondModel); 3] = [
    ("nlbm", BondModel::Nlbm),
    ("classical", BondModel::Classical),
    ("nlbm-dilatation", BondModel::NlbmDilatation),
];
/// The surface corrections by their scene name (`[lattice] surface`):
/// none, or the line-end factors (the one measured to meet the
/// surface-correction targets of `nlbm_core::surface`; the other methods of [`nlbm_core::surface`] are for studies).
pub const SURFACES: [(&str, Option<SurfaceMethod>); 2] =
    [("none", None), ("line-end", Some(SurfaceMethod::LineEnd))];

/// The scene name of `value` in one of the tables above (`?` when it has
/// none: a value no scene file can hold).
pub fn name_of<T: PartialEq>(table: &[(&'static str, T)], value: &T) -> &'static str {
    table
        .iter()
        .find(|(_, v)| v == value)
        .map_or("?", |(n, _)| n)
}

/// The lattice of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeDef {
    /// 2 or 3.
    pub dim: usize,
    /// Spacing `2R` [m].
    pub spacing: f64,
    /// Cells per axis (extent / spacing).
    pub counts: Vec<usize>,
    /// Lower corner [m].
    pub origin: Vec<f64>,
    /// 3D solid, or the 2D plane mode with its thickness.
    pub section: Section,
    /// NLBM, the classical lattice or the dilatation variant.
    pub bonds: BondModel,
    /// The free-surface correction (`None`: every bond at its calibrated
    /// stiffness), computed from the lattice's bonds after the removed
    /// shapes.
    pub surface: Option<SurfaceMethod>,
}

/// How bonds fail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailureDef {
    /// From `Gc` [J/m^2].
    FractureEnergy(f64),
    /// `w0` [J/m^6] directly.
    CriticalEnergy(f64),
}

/// The material of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialDef {
    /// E, nu, density.
    pub elastic: Elastic,
    /// The failure criterion; `None`: elastic only, no failure bookkeeping.
    pub failure: Option<FailureDef>,
    /// Whether compressed bonds may break.
    pub compression: Compression,
    /// Seeded Weibull scatter of the bonds' critical energies (`None`:
    /// every bond at `w0`, the paper's model).
    pub disorder: Option<Disorder>,
    /// How crack paths form (the event scheme's option).
    pub crack_path: CrackPathDef,
}

/// How crack paths form, as a scene writes it
/// ([`nlbm_core::failure::tracking`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum CrackPathDef {
    /// Wherever the criterion breaks bonds (the paper's model).
    #[default]
    Lattice,
    /// Along tracked crack directions (2D, event-driven scheme).
    Tracked {
        /// Averaging radius [spacings].
        radius: f64,
        /// Look-ahead [spacings].
        look_ahead: f64,
        /// How a tip takes its direction.
        rule: TrackingRuleDef,
    },
}

impl CrackPathDef {
    /// Tracking with the default radius, look-ahead and rule.
    pub fn tracked() -> Self {
        Self::Tracked {
            radius: nlbm_core::failure::tracking::DEFAULT_RADIUS,
            look_ahead: nlbm_core::failure::tracking::DEFAULT_LOOK_AHEAD,
            rule: TrackingRuleDef::PrincipalStress,
        }
    }
}

/// How a tracked tip takes its direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrackingRuleDef {
    /// Perpendicular to the averaged largest principal stress.
    #[default]
    PrincipalStress,
    /// Along the largest hoop stress around the tip.
    MaxTangentialStress,
    /// The MTS kink of the stress-intensity ratio read from the averaged
    /// stress ahead of the tip.
    StressIntensity,
}

impl TrackingRuleDef {
    /// Its name in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            Self::PrincipalStress => "principal_stress",
            Self::MaxTangentialStress => "max_tangential_stress",
            Self::StressIntensity => "stress_intensity",
        }
    }
}

impl MaterialDef {
    /// A brittle material of Young's modulus `e` [Pa], Poisson's ratio
    /// `nu` [-], density `rho` [kg/m^3] and fracture energy `gc` [J/m^2]
    /// (Gc), whose compressed bonds hold.
    pub fn brittle(e: f64, nu: f64, rho: f64, gc: f64) -> Self {
        Self {
            elastic: Elastic {
                youngs_modulus: e,
                poisson_ratio: nu,
                density: rho,
            },
            failure: Some(FailureDef::FractureEnergy(gc)),
            compression: Compression::Holds,
            disorder: None,
            crack_path: CrackPathDef::Lattice,
        }
    }
}

/// A removed shape [m].
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeDef {
    /// Circle (2D) or sphere (3D).
    Ball {
        /// Centre [m].
        center: Vec<f64>,
        /// Radius [m].
        radius: f64,
    },
    /// Axis-aligned box.
    Box {
        /// Lower corner [m].
        min: Vec<f64>,
        /// Upper corner [m].
        max: Vec<f64>,
    },
    /// Cylinder along an axis (3D).
    Cylinder {
        /// 0, 1, 2.
        axis: usize,
        /// A point on the axis [m].
        center: Vec<f64>,
        /// Radius [m].
        radius: f64,
    },
    /// Half-plane (2D) or half-space (3D): every particle whose centre `p`
    /// has `(p - point) . normal > 0` is removed; a centre exactly on the
    /// plane (the sum `sum_d (p_d - point_d) normal_d` equal to 0 in
    /// floating point) is kept. A convex body is the box less one
    /// half-space per face ([`crate::aa_plate`]'s turned plate).
    HalfSpace {
        /// A point on the plane [m].
        point: Vec<f64>,
        /// Normal of the plane, pointing out of the kept material [-]:
        /// only its direction counts (any nonzero length, checked by
        /// [`check_normal`]).
        normal: Vec<f64>,
    },
}

/// What a half-space's normal must be: `dim` finite numbers, not all zero.
/// `Err((value, allowed))` for a message on the `normal` key.
///
/// # Errors
/// The normal as written and the allowed range, when it has the wrong
/// length, a non-finite component or zero length.
pub fn check_normal(normal: &[f64], dim: usize) -> Result<(), (String, String)> {
    let allowed = format!(
        "{dim} finite numbers, not all 0 (the direction out of the kept material; any length)"
    );
    let shown = format!("{normal:?}");
    if normal.len() != dim || !normal.iter().all(|c| c.is_finite()) {
        return Err((shown, allowed));
    }
    if normal.iter().all(|&c| c == 0.0) {
        return Err((format!("{shown} (length 0)"), allowed));
    }
    Ok(())
}

/// A pre-crack [m].
#[derive(Debug, Clone, PartialEq)]
pub enum CrackDef {
    /// 2D segment.
    Segment {
        /// One tip [m].
        start: Vec<f64>,
        /// The other tip [m].
        end: Vec<f64>,
    },
    /// 3D parallelogram `corner + s edge_a + r edge_b`.
    Parallelogram {
        /// A corner [m].
        corner: Vec<f64>,
        /// First edge [m].
        edge_a: Vec<f64>,
        /// Second edge [m].
        edge_b: Vec<f64>,
    },
}

/// A particle selection in reference coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum SelectDef {
    /// Every particle.
    All,
    /// Axis and side of a face.
    Face {
        /// 0, 1, 2.
        axis: usize,
        /// The `*_max` face.
        max: bool,
    },
    /// Closed box [m].
    Box {
        /// Lower corner [m].
        min: Vec<f64>,
        /// Upper corner [m].
        max: Vec<f64>,
    },
    /// The particle nearest to a point [m].
    Nearest(Vec<f64>),
    /// Centres strictly inside a disc (2D) or sphere (3D).
    Ball {
        /// Centre [m].
        center: Vec<f64>,
        /// Radius [m].
        radius: f64,
    },
}

/// One `[[boundary]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryDef {
    /// Which particles.
    pub select: SelectDef,
    /// Components held at zero.
    pub fix: Vec<usize>,
    /// `(component, value [m], rate [m/increment])` prescribed.
    pub prescribe: Vec<(usize, f64, f64)>,
    /// Traction [Pa] (face selections only).
    pub traction: Option<Vec<f64>>,
    /// Body force density [N/m^3].
    pub body_force: Option<Vec<f64>>,
}

impl BoundaryDef {
    /// Components `fix` of `select` held at zero.
    pub fn fixed(select: SelectDef, fix: &[usize]) -> Self {
        Self {
            select,
            fix: fix.to_vec(),
            prescribe: Vec::new(),
            traction: None,
            body_force: None,
        }
    }

    /// `(component, rate [m/increment])` of `select` prescribed from zero.
    pub fn driven(select: SelectDef, rates: &[(usize, f64)]) -> Self {
        Self {
            prescribe: rates.iter().map(|&(c, r)| (c, 0.0, r)).collect(),
            ..Self::fixed(select, &[])
        }
    }
}

/// The `[loading]` schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadingDef {
    /// How loading and relaxation interleave.
    pub scheme: Scheme,
    /// Increments to apply at most [-].
    pub increments: usize,
    /// Post-peak stop fraction [-].
    pub drop_fraction: f64,
    /// History row every N increments [-].
    pub record_every: usize,
    /// Start from the elastic state at this fraction of the first-break
    /// load [-] ([`nlbm_core::solver::preload`]); `None`: start at rest.
    pub preload_fraction: Option<f64>,
    /// Event scheme only: critical displacements within this relative
    /// distance of the smallest break in one event [-]
    /// ([`EventParams::group_tolerance`]).
    pub group_tolerance: f64,
    /// Event scheme only: which overloaded bonds break per solve.
    pub avalanche: Avalanche,
}

impl LoadingDef {
    /// A schedule of `scheme` with at most `increments` increments
    /// (events, for [`Scheme::Events`]), the core's defaults otherwise:
    /// drop fraction, a row per increment, a start at rest, the event
    /// solver's grouping and avalanche rule.
    pub fn new(scheme: Scheme, increments: usize) -> Self {
        let d = LoadingParams::default();
        let e = EventParams::default();
        Self {
            scheme,
            increments,
            drop_fraction: d.drop_fraction,
            record_every: 1,
            preload_fraction: None,
            group_tolerance: e.group_tolerance,
            avalanche: e.avalanche,
        }
    }

    /// The loading run this table describes, with the equilibrium method of
    /// the scene's `[solver]`: relaxed with `adr`, or, with `method =
    /// "static"` (`statics`), solved statically (the quasi-static scheme)
    /// or by the event scheme's solves (`None`: the event solver's
    /// defaults). The one place a `[loading]` table becomes the core's
    /// [`LoadingParams`] ([`LoadingDef::of`] is the way back). The reader
    /// refuses the pair it cannot express (the paper's scheme is one ADR
    /// step per increment: `statics` is not read for it).
    pub fn params(&self, adr: &AdrParams, statics: Option<&StaticParams>) -> LoadingParams {
        let scheme = match self.scheme {
            Scheme::StepPerIncrement => SchemeParams::StepPerIncrement(adr.clone()),
            Scheme::QuasiStatic => SchemeParams::QuasiStatic(match statics {
                Some(s) => Equilibrium::Static(s.clone()),
                None => Equilibrium::Relaxation(adr.clone()),
            }),
            Scheme::Events => SchemeParams::Events(EventParams {
                solver: statics.cloned().unwrap_or(EventParams::default().solver),
                group_tolerance: self.group_tolerance,
                avalanche: self.avalanche,
                // a [material] key: set where the scene is built
                crack_path: CrackPath::Lattice,
            }),
        };
        LoadingParams {
            scheme,
            increments: self.increments,
            drop_fraction: self.drop_fraction,
            record_every: self.record_every,
            snapshots: Vec::new(),
        }
    }

    /// The `[loading]` table of the loading run `p`, starting at rest or
    /// from the elastic state at `preload_fraction` of the first-break
    /// load (the fields a scene cannot hold, such as the snapshots, are
    /// left out).
    pub fn of(p: &LoadingParams, preload_fraction: Option<f64>) -> Self {
        let e = match &p.scheme {
            SchemeParams::Events(e) => e.clone(),
            _ => EventParams::default(),
        };
        Self {
            scheme: p.scheme.kind(),
            increments: p.increments,
            drop_fraction: p.drop_fraction,
            record_every: p.record_every,
            preload_fraction,
            group_tolerance: e.group_tolerance,
            avalanche: e.avalanche,
        }
    }
}

/// A field of `particles.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// `u*` [m].
    Displacement,
    /// `damage` [-].
    Damage,
    /// `exx`.. [-].
    Strain,
    /// `sxx`.. [Pa].
    Stress,
}

/// The `[output]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputDef {
    /// Columns of `particles.csv` after the positions.
    pub fields: Vec<Field>,
    /// Write `particles.vtu`.
    pub vtk: bool,
    /// Checkpoint every N increments of a loading run (0: never) [-].
    pub checkpoint_every: usize,
    /// Also checkpoint a loading run when this much wall time has passed
    /// since the last checkpoint (or the start) [min]; `None`: by count only.
    pub checkpoint_minutes: Option<f64>,
    /// A `.vtu` frame of a loading run every N increments, and of its last
    /// state, listed by `series.pvd` (0: no series) [-].
    pub series_every: usize,
}

impl Default for OutputDef {
    /// Every field, a `.vtu` file, no checkpoints by count, no series.
    fn default() -> Self {
        Self {
            fields: vec![
                Field::Displacement,
                Field::Damage,
                Field::Strain,
                Field::Stress,
            ],
            vtk: true,
            checkpoint_every: 0,
            checkpoint_minutes: None,
            series_every: 0,
        }
    }
}

/// A scene, read and checked, or described in code by a case builder.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file name as given (for messages).
    pub file: String,
    /// The scene text as read (a run keeps a copy beside its results);
    /// empty for a scene described in code, whose text is
    /// [`Scene::to_toml`].
    pub source: String,
    /// Comments the writer puts above a table, by key path (`""`: the
    /// head of the file, `"lattice"`, `"crack[0]"`, `"boundary[2]"`, ...);
    /// one line per `\n`. Not read from files.
    pub comments: BTreeMap<String, String>,
    /// `[lattice]`.
    pub lattice: LatticeDef,
    /// `[material]`.
    pub material: MaterialDef,
    /// `[[remove]]`.
    pub remove: Vec<ShapeDef>,
    /// `[[crack]]`.
    pub cracks: Vec<CrackDef>,
    /// `[[boundary]]`.
    pub boundary: Vec<BoundaryDef>,
    /// `[[unbreakable]]`: selections whose bonds never break.
    pub unbreakable: Vec<SelectDef>,
    /// `[solver]`: ADR's parameters (the defaults with `method = "static"`).
    pub solver: AdrParams,
    /// `[solver]` with `method = "static"`: the static solver's parameters
    /// (`None`: ADR).
    pub statics: Option<StaticParams>,
    /// `[loading]`, present exactly when a boundary has a `rate`.
    pub loading: Option<LoadingDef>,
    /// `[output]`.
    pub output: OutputDef,
    /// Line of every key path, for errors found while building.
    lines: BTreeMap<String, usize>,
}

/// The description of a scene: every table, without the file name, the
/// text and the comments ([`Scene::description`]).
pub type Description<'a> = (
    &'a LatticeDef,
    &'a MaterialDef,
    &'a [ShapeDef],
    &'a [CrackDef],
    &'a [BoundaryDef],
    &'a [SelectDef],
    &'a AdrParams,
    &'a Option<StaticParams>,
    &'a Option<LoadingDef>,
    &'a OutputDef,
);

impl Scene {
    /// A scene described in code (a case builder), named `file` in
    /// messages: the lattice and the material, nothing removed, cracked,
    /// supported or loaded yet, relaxed with the default [`AdrParams`],
    /// the default output. The builder fills in the rest.
    pub fn new(file: &str, lattice: LatticeDef, material: MaterialDef) -> Self {
        Self {
            file: file.to_string(),
            source: String::new(),
            comments: BTreeMap::new(),
            lattice,
            material,
            remove: Vec::new(),
            cracks: Vec::new(),
            boundary: Vec::new(),
            unbreakable: Vec::new(),
            solver: AdrParams::default(),
            statics: None,
            loading: None,
            output: OutputDef::default(),
            lines: BTreeMap::new(),
        }
    }

    /// What the scene describes, for comparing two scenes (a scene and
    /// its file read back): every table, not the file name, the text or
    /// the comments.
    pub fn description(&self) -> Description<'_> {
        (
            &self.lattice,
            &self.material,
            &self.remove,
            &self.cracks,
            &self.boundary,
            &self.unbreakable,
            &self.solver,
            &self.statics,
            &self.loading,
            &self.output,
        )
    }

    /// The scene run rate-free, as the harness gates the fracture cases:
    /// the event scheme with its static solver (the default
    /// [`EventParams`] solve) in
    /// place of the loading rate's relaxation, the increments (now the
    /// event limit), stop fraction and records kept. `case` names the
    /// harness case in the comment written above `[loading]`.
    pub fn into_rate_free(mut self, case: &str) -> Self {
        use nlbm_core::solver::events::EventParams;
        use nlbm_core::solver::loading::{loading_adr, Scheme};
        self.solver = loading_adr();
        self.statics = Some(EventParams::default().solver);
        if let Some(l) = self.loading.as_mut() {
            l.scheme = Scheme::Events;
        }
        self.comment(
            "loading",
            format!(
                "rate-free: one static solve per event, as the harness's gated runs (nlbm-verify \
                 {case}); the paper's scheme: docs/scenes.md, built-in scenes"
            ),
        );
        self
    }

    /// Sets the comment above the table at key path `key` (module docs of
    /// [`Scene::comments`]).
    pub fn comment(&mut self, key: &str, text: impl Into<String>) {
        self.comments.insert(key.to_string(), text.into());
    }

    /// Reads and checks a scene file.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: file.clone(),
            loc: Loc::default(),
            problem: Box::new(Problem::Io(e.to_string())),
        })?;
        Self::parse(&file, &text)
    }

    /// Parses and checks scene text; `file` names it in messages.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn parse(file: &str, text: &str) -> Result<Self, SceneError> {
        read::parse(file, text)
    }

    /// Line of a key path (0 when unknown).
    pub fn line(&self, key: &str) -> usize {
        self.lines.get(key).copied().unwrap_or(0)
    }

    pub(crate) fn error(&self, key: &str, problem: Problem) -> SceneError {
        // a key absent from the file (a default) reports its table's line
        let line = self.lines.get(key).copied().unwrap_or_else(|| {
            key.rsplit_once('.')
                .and_then(|(t, _)| self.lines.get(t).copied())
                .unwrap_or(0)
        });
        SceneError {
            file: self.file.clone(),
            loc: Loc {
                line,
                key: key.to_string(),
            },
            problem: Box::new(problem),
        }
    }

    /// Whether the scene fractures (`Gc` or `w0` given).
    pub fn fractures(&self) -> bool {
        self.material.failure.is_some()
    }
}
