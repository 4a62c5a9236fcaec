//! From a checked [`Scene`] to the nlbm-core objects, through their public
//! constructors; what they refuse is reported on the scene key it came
//! from.

use super::keys::scene_key;
use super::read::fmt_num;
use super::write::select_text;
use super::*;
use nlbm_core::bc::{BoundaryError, Face};
use nlbm_core::crack::CrackError;
use nlbm_core::failure::{CrackPath, DirectionRule, Disordered, FailureCriterion, Tracking};
use nlbm_core::invalid::InvalidParameter;
use nlbm_core::lattice::LatticeError;
use nlbm_core::material::{BondStiffness, MaterialError};
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::LoadingParams;
use nlbm_core::solver::preload::{elastic_start, Preload};
use nlbm_core::solver::statics::StaticParams;
use nlbm_core::stability::{calibrate_checked, Assessment, Policy, StabilityError, TangentialForm};
use nlbm_core::surface::BondFactors;

/// Load of the unit solve of an elastic start, in increments [-] (any
/// positive value: the problem is linear).
pub const PRELOAD_UNIT_INCREMENTS: f64 = 1.0;

/// Estimated peak memory per particle of a 2D run [bytes]: the model,
/// state and solver arrays (about 150 B: displacement, velocity, force,
/// strain, bond masks, least-squares basis, fictitious density, old force)
/// plus the output buffers (particles.csv and particles.vtu text, about
/// 400 B). An estimate, not a measurement.
pub const BYTES_PER_PARTICLE_2D: u128 = 600;
/// As [`BYTES_PER_PARTICLE_2D`] for 3D (about 300 B of arrays, 900 B of
/// output text).
pub const BYTES_PER_PARTICLE_3D: u128 = 1200;

/// Estimated peak memory [bytes] of a run on `cells` cells in `dim`
/// dimensions (every cell counted as a particle: removed shapes are not
/// subtracted, so the estimate is an upper bound of the arrays).
pub fn memory_estimate(dim: usize, cells: u128) -> u128 {
    let per = if dim == 2 {
        BYTES_PER_PARTICLE_2D
    } else {
        BYTES_PER_PARTICLE_3D
    };
    cells.saturating_mul(per)
}

/// A scene built for a lattice of dimension `D`: the specimen as it runs
/// (what the case builders return too).
#[derive(Debug, Clone)]
pub struct Specimen<const D: usize> {
    /// The model.
    pub model: Model<D>,
    /// Supports and loads.
    pub bc: Boundary<D>,
    /// Undeformed state with the pre-cracks' bonds broken.
    pub state: State<D>,
    /// The failure criterion, `None` for an elastic scene.
    pub failure: Option<Failure>,
    /// `failure` with each bond's `w0` scaled by its disorder factor, when
    /// the scene has a strength disorder; [`Specimen::criterion`] is the
    /// one that runs.
    pub disorder: Option<Disordered>,
    /// The material.
    pub elastic: Elastic,
    /// Solid, plane stress or plane strain.
    pub section: Section,
    /// Warnings of the stability check of nu (possibly none).
    pub warnings: Vec<String>,
    /// Bonds the pre-cracks cut [-].
    pub crack_bonds: usize,
    /// Relaxation parameters.
    pub adr: AdrParams,
    /// The static solver's parameters when the scene asks for it
    /// (`[solver] method = "static"`; elastic scenes only).
    pub statics: Option<StaticParams>,
    /// The loading schedule of a loaded scene.
    pub loading: Option<LoadingParams>,
    /// The elastic start of `[loading] preload_fraction`, once applied
    /// ([`Scene::build`]; `None` at rest).
    pub preload: Option<Preload>,
}

impl<const D: usize> Specimen<D>
where
    Dim<D>: Space<D>,
{
    /// An elastic specimen made in code from a model and its supports and
    /// loads (no scene: a lattice of a study, not of a scene file),
    /// undeformed, relaxed with the default [`AdrParams`]; `elastic` and
    /// `section` are the material and section `model` was calibrated for
    /// (the stresses of its output).
    pub fn elastic(model: Model<D>, bc: Boundary<D>, elastic: Elastic, section: Section) -> Self {
        let state = State::new(&model);
        Self {
            model,
            bc,
            state,
            failure: None,
            disorder: None,
            elastic,
            section,
            warnings: Vec::new(),
            crack_bonds: 0,
            adr: AdrParams::default(),
            statics: None,
            loading: None,
            preload: None,
        }
    }

    /// The failure criterion that runs: the disordered one if the scene
    /// has a strength disorder, else the paper's; `None` for an elastic
    /// specimen.
    pub fn criterion(&self) -> Option<&dyn FailureCriterion> {
        criterion(&self.failure, &self.disorder)
    }
}

/// [`Specimen::criterion`] of its two fields, for a caller that borrows
/// the specimen's other fields mutably meanwhile.
pub fn criterion<'a>(
    failure: &'a Option<Failure>,
    disorder: &'a Option<Disordered>,
) -> Option<&'a dyn FailureCriterion> {
    match (disorder, failure) {
        (Some(d), _) => Some(d),
        (None, Some(f)) => Some(f),
        (None, None) => None,
    }
}

/// A built scene of either dimension.
#[derive(Debug, Clone)]
pub enum BuiltScene {
    /// 2D.
    Two(Specimen<2>),
    /// 3D.
    Three(Specimen<3>),
}

fn arr<const D: usize>(v: &[f64]) -> [f64; D] {
    std::array::from_fn(|d| v.get(d).copied().unwrap_or(0.0))
}

impl Scene {
    /// Builds the model, boundary conditions, initial state and failure
    /// criterion, and applies the elastic start of `[loading]
    /// preload_fraction` if the scene has one ([`nlbm_core::solver::preload`]): the
    /// scene as it runs. A lattice whose estimated memory
    /// ([`memory_estimate`]) exceeds `memory_limit` [bytes] is refused
    /// before anything is allocated.
    ///
    /// # Errors
    /// [`SceneError`] on the key responsible: memory, a shape or crack that
    /// misses the body, nu outside the lattice's valid range (with the
    /// reason), a selection matching no particle, two conditions on one
    /// component of one particle, an elastic start that cannot be made.
    pub fn build(&self, memory_limit: u128) -> Result<BuiltScene, SceneError> {
        self.build_with(memory_limit, true)
    }

    /// As [`Scene::build`] without the elastic start: the undeformed state
    /// the case builders produce.
    ///
    /// # Errors
    /// As [`Scene::build`].
    pub fn build_at_rest(&self, memory_limit: u128) -> Result<BuiltScene, SceneError> {
        self.build_with(memory_limit, false)
    }

    /// As [`Scene::build_at_rest`] for a scene of dimension `D`, without a
    /// memory limit: the undeformed specimen a case builder returns.
    ///
    /// # Errors
    /// As [`Scene::build`]; a scene of another dimension on `lattice.dim`.
    pub fn specimen<const D: usize>(&self) -> Result<Specimen<D>, SceneError>
    where
        Dim<D>: Space<D>,
    {
        if self.lattice.dim != D {
            return Err(self.error(
                "lattice.dim",
                Problem::OutOfRange {
                    value: self.lattice.dim.to_string(),
                    allowed: format!("{D} (a {D}D specimen)"),
                },
            ));
        }
        self.build_d::<D>(false)
    }

    fn build_with(&self, memory_limit: u128, start: bool) -> Result<BuiltScene, SceneError> {
        let cells: u128 = self.lattice.counts.iter().map(|&n| n as u128).product();
        let estimate = memory_estimate(self.lattice.dim, cells);
        if estimate > memory_limit {
            return Err(self.error(
                "lattice.spacing",
                Problem::TooLarge {
                    particles: cells,
                    estimate,
                    limit: memory_limit,
                },
            ));
        }
        if self.lattice.dim == 2 {
            Ok(BuiltScene::Two(self.build_d::<2>(start)?))
        } else {
            Ok(BuiltScene::Three(self.build_d::<3>(start)?))
        }
    }

    fn model_error(&self, key: &str, e: impl std::fmt::Display) -> SceneError {
        self.error(key, Problem::Model(e.to_string()))
    }

    fn invalid(&self, e: &InvalidParameter) -> SceneError {
        self.error(
            &scene_key(e.parameter).path(),
            Problem::OutOfRange {
                value: fmt_num(e.value),
                allowed: e.allowed.clone(),
            },
        )
    }

    fn build_d<const D: usize>(&self, start: bool) -> Result<Specimen<D>, SceneError>
    where
        Dim<D>: Space<D>,
    {
        let l = &self.lattice;
        let spec = self.lattice_spec::<D>()?;
        let lattice = Lattice::new(&spec).map_err(|e| match e {
            LatticeError::Empty => self.error(
                "remove",
                Problem::OutsideBody {
                    detail: "the removed shapes leave no particle, allowed: shapes that leave \
                             material"
                        .into(),
                },
            ),
            LatticeError::Invalid(p) => self.invalid(&p),
            other => self.model_error("lattice", other),
        })?;
        let (k, assessment) = self.calibration::<D>()?;
        let model = self.corrected(Model::new(lattice, k))?;
        let lat = &model.lattice;
        let mut bc = Boundary::new(lat);
        for (i, b) in self.boundary.iter().enumerate() {
            self.apply_boundary(i, b, lat, &mut bc)?;
        }
        let mut state = State::new(&model);
        self.mark_unbreakable(lat, &mut state)?;
        let crack_bonds = self.pre_crack(lat, &mut state, &spec)?;
        let failure = self.failure_criterion::<D>()?;
        let disorder = match (failure, self.material.disorder) {
            (Some(f), Some(d)) => {
                // every breakable bond, from its lower-index end: their
                // smallest factor bounds the fused check's screen
                let bonds = (0..lat.len()).flat_map(|i| {
                    let bonds = &state.bonds;
                    bonds
                        .breakable_bonds(i)
                        .filter(move |&k| lat.partner(i, k) > i)
                        .map(move |k| (i, k))
                });
                Some(Disordered::new(f, d, bonds).map_err(|p| self.invalid(&p))?)
            }
            _ => None,
        };
        let preload = match (start, &self.loading, criterion(&failure, &disorder)) {
            (true, Some(ld), Some(f)) => match ld.preload_fraction {
                Some(fraction) => Some(
                    elastic_start(
                        &model,
                        &mut bc,
                        &mut state,
                        f,
                        fraction,
                        PRELOAD_UNIT_INCREMENTS,
                    )
                    .map_err(|e| self.model_error("loading.preload_fraction", e))?,
                ),
                None => None,
            },
            _ => None,
        };
        let mut loading = self
            .loading
            .as_ref()
            .map(|ld| ld.params(&self.solver, self.statics.as_ref()));
        if let Some(SchemeParams::Events(e)) = loading.as_mut().map(|l| &mut l.scheme) {
            e.crack_path = self.crack_path();
        }
        Ok(Specimen {
            model,
            bc,
            state,
            failure,
            disorder,
            elastic: self.material.elastic,
            section: l.section,
            warnings: assessment.warnings,
            crack_bonds,
            adr: self.solver.clone(),
            statics: self.statics.clone(),
            loading,
            preload,
        })
    }

    /// The lattice box less the removed shapes (each must hold a particle
    /// centre).
    fn lattice_spec<const D: usize>(&self) -> Result<LatticeSpec<D>, SceneError>
    where
        Dim<D>: Space<D>,
    {
        let l = &self.lattice;
        let a = l.spacing;
        let counts: [usize; D] = std::array::from_fn(|d| l.counts[d]);
        let origin: [f64; D] = arr(&l.origin);
        let mut spec = LatticeSpec::boxed(a, counts);
        spec.origin = origin;
        for (i, s) in self.remove.iter().enumerate() {
            let shape = match s {
                ShapeDef::Ball { center, radius } => Shape::Ball {
                    center: arr(center),
                    radius: *radius,
                },
                ShapeDef::Box { min, max } => Shape::Box {
                    min: arr(min),
                    max: arr(max),
                },
                ShapeDef::Cylinder {
                    axis,
                    center,
                    radius,
                } => Shape::Cylinder {
                    axis: *axis,
                    center: arr(center),
                    radius: *radius,
                },
                ShapeDef::HalfSpace { point, normal } => {
                    let bad = |key: &str, (value, allowed): (String, String)| {
                        self.error(
                            &format!("remove[{i}].{key}"),
                            Problem::OutOfRange { value, allowed },
                        )
                    };
                    check_normal(normal, D).map_err(|e| bad("normal", e))?;
                    if point.len() != D || !point.iter().all(|c| c.is_finite()) {
                        return Err(bad(
                            "point",
                            (format!("{point:?}"), format!("{D} finite numbers [m]")),
                        ));
                    }
                    Shape::HalfSpace {
                        point: arr(point),
                        normal: arr(normal),
                    }
                }
            };
            if !holds_a_centre(&spec, &shape) {
                return Err(self.error(
                    &format!("remove[{i}]"),
                    Problem::OutsideBody {
                        detail: format!(
                            "the removed {} holds no particle centre, allowed: a shape that \
                             overlaps the body [{}] m (particles at cell centres \
                             origin + (i + 1/2) spacing)",
                            match s {
                                ShapeDef::Ball { .. } if D == 2 => "circle",
                                ShapeDef::Ball { .. } => "sphere",
                                ShapeDef::Box { .. } => "box",
                                ShapeDef::Cylinder { .. } => "cylinder",
                                ShapeDef::HalfSpace { .. } if D == 2 => "half-plane",
                                ShapeDef::HalfSpace { .. } => "half-space",
                            },
                            body(&spec)
                        ),
                    },
                ));
            }
            spec = spec.remove(shape);
        }
        Ok(spec)
    }

    /// `model` with the surface correction of `[lattice] surface`: the
    /// factors of the lattice's own bonds (its faces and removed shapes;
    /// pre-cracks, cut afterwards, keep uncorrected faces like the cracks
    /// that grow later: `nlbm_core::surface`).
    fn corrected<const D: usize>(&self, model: Model<D>) -> Result<Model<D>, SceneError>
    where
        Dim<D>: Space<D>,
    {
        let Some(method) = self.lattice.surface else {
            return Ok(model);
        };
        let lat = &model.lattice;
        let factors = BondFactors::compute(lat, lat.bonds(), &model.stiffness, method)
            .map_err(|e| self.model_error("lattice.surface", e))?;
        model
            .with_surface(factors)
            .map_err(|e| self.model_error("lattice.surface", e))
    }

    /// The bond stiffnesses, checked against calibration and stability of
    /// the tangential form the scene's solver uses: `[solver] form` for a
    /// static solve or the event scheme's solves, the paper's form (what
    /// ADR relaxes) otherwise.
    fn calibration<const D: usize>(&self) -> Result<(BondStiffness, Assessment), SceneError>
    where
        Dim<D>: Space<D>,
    {
        let l = &self.lattice;
        let a = l.spacing;
        let form = self
            .statics
            .as_ref()
            .map_or(TangentialForm::Paper, |s| s.form.into());
        calibrate_checked::<D>(
            &self.material.elastic,
            l.section,
            a,
            l.bonds,
            l.surface,
            form,
            Policy::Reject,
        )
        .map_err(|e| match e {
            StabilityError::Material(MaterialError::Invalid(p)) | StabilityError::Invalid(p) => {
                self.invalid(&p)
            }
            StabilityError::Unstable { nu, .. } => self.error(
                "material.poisson_ratio",
                Problem::OutOfRange {
                    value: fmt_num(nu),
                    allowed: e.to_string(),
                },
            ),
            other => self.model_error("material", other),
        })
    }

    /// `[[boundary]]` entry `i`, applied to `bc`; what the model refuses is
    /// reported on the entry's key.
    fn apply_boundary<const D: usize>(
        &self,
        i: usize,
        b: &BoundaryDef,
        lat: &Lattice<D>,
        bc: &mut Boundary<D>,
    ) -> Result<(), SceneError>
    where
        Dim<D>: Space<D>,
    {
        let sel = selection(&b.select);
        let here = format!("boundary[{i}]");
        let map = |e: BoundaryError, what: &str| match e {
            BoundaryError::EmptySelection { .. } => self.error(
                &format!("{here}.select"),
                Problem::EmptySelection {
                    selection: describe(&b.select),
                },
            ),
            BoundaryError::Conflict {
                particle,
                position,
                component,
            } => self.error(
                &if what == "prescribe" {
                    // the key of the component that collided
                    let rate = b.prescribe.iter().any(|p| p.0 == component && p.2 != 0.0);
                    format!("{here}.{}", if rate { "rate" } else { "displacement" })
                } else {
                    format!("{here}.{what}")
                },
                Problem::Conflict {
                    detail: format!(
                        "component `{}` of particle {particle} at {:?} m already has a \
                         condition from an earlier [[boundary]]",
                        ["x", "y", "z"][component.min(2)],
                        position
                    ),
                },
            ),
            BoundaryError::Invalid(p) => self.error(
                &format!("{here}.{what}"),
                Problem::OutOfRange {
                    value: fmt_num(p.value),
                    allowed: p.allowed,
                },
            ),
            other => self.model_error(&here, other),
        };
        if !b.fix.is_empty() {
            bc.fix(lat, &sel, &b.fix).map_err(|e| map(e, "fix"))?;
        }
        if !b.prescribe.is_empty() {
            // particle by particle, components in axis order
            let mut comps = b.prescribe.clone();
            comps.sort_by_key(|p| p.0);
            bc.prescribe_each(lat, &sel, &comps)
                .map_err(|e| map(e, "prescribe"))?;
        }
        if let (Some(t), SelectDef::Face { axis, max }) = (&b.traction, &b.select) {
            bc.traction(
                lat,
                Face {
                    axis: *axis,
                    max: *max,
                },
                arr(t),
            )
            .map_err(|e| map(e, "traction"))?;
        }
        if let Some(f) = &b.body_force {
            bc.body_force(lat, &sel, arr(f))
                .map_err(|e| map(e, "body_force"))?;
        }
        Ok(())
    }

    /// Bonds with an end in an `[[unbreakable]]` selection never break.
    fn mark_unbreakable<const D: usize>(
        &self,
        lat: &Lattice<D>,
        state: &mut State<D>,
    ) -> Result<(), SceneError>
    where
        Dim<D>: Space<D>,
    {
        for (i, z) in self.unbreakable.iter().enumerate() {
            let picked = Boundary::select(lat, &selection(z)).map_err(|e| match e {
                BoundaryError::EmptySelection { .. } => self.error(
                    &format!("unbreakable[{i}].select"),
                    Problem::EmptySelection {
                        selection: describe(z),
                    },
                ),
                BoundaryError::Invalid(p) => self.error(
                    &format!("unbreakable[{i}].select"),
                    Problem::OutOfRange {
                        value: fmt_num(p.value),
                        allowed: p.allowed,
                    },
                ),
                other => self.model_error(&format!("unbreakable[{i}]"), other),
            })?;
            for p in picked {
                for k in 0..<Dim<D> as Space<D>>::STENCIL.len() {
                    state.bonds.make_unbreakable(lat, p, k);
                }
            }
        }
        Ok(())
    }

    /// Breaks the bonds the `[[crack]]`s cross; the number broken.
    fn pre_crack<const D: usize>(
        &self,
        lat: &Lattice<D>,
        state: &mut State<D>,
        spec: &LatticeSpec<D>,
    ) -> Result<usize, SceneError>
    where
        Dim<D>: Space<D>,
    {
        let mut crack_bonds = 0;
        for (i, c) in self.cracks.iter().enumerate() {
            let crack = match c {
                CrackDef::Segment { start, end } => Crack::Segment {
                    start: arr(start),
                    end: arr(end),
                },
                CrackDef::Parallelogram {
                    corner,
                    edge_a,
                    edge_b,
                } => Crack::Parallelogram {
                    corner: arr(corner),
                    edge_a: arr(edge_a),
                    edge_b: arr(edge_b),
                },
            };
            let key = format!("crack[{i}]");
            let cut = insert_crack(lat, &mut state.bonds, &crack).map_err(|e| match e {
                CrackError::Degenerate { reason } => self.error(
                    &key,
                    Problem::OutOfRange {
                        value: "a degenerate crack".into(),
                        allowed: format!("a crack with extent ({reason})"),
                    },
                ),
                other => self.model_error(&key, other),
            })?;
            if cut == 0 {
                return Err(self.error(
                    &key,
                    Problem::OutsideBody {
                        detail: format!(
                            "the crack cuts no intact bond, allowed: a crack that crosses bonds \
                             of the body [{}] m",
                            body(spec)
                        ),
                    },
                ));
            }
            crack_bonds += cut;
        }
        Ok(crack_bonds)
    }

    /// How the event scheme forms crack paths: tracking starts from the
    /// `[[crack]]` segments, and the hoop-stress rule reads the in-plane
    /// law of the section.
    pub fn crack_path(&self) -> CrackPath {
        let CrackPathDef::Tracked {
            radius,
            look_ahead,
            rule,
        } = self.material.crack_path
        else {
            return CrackPath::Lattice;
        };
        let cracks = self
            .cracks
            .iter()
            .filter_map(|c| match c {
                CrackDef::Segment { start, end } if start.len() == 2 && end.len() == 2 => {
                    Some([[start[0], start[1]], [end[0], end[1]]])
                }
                _ => None,
            })
            .collect();
        let nu = self.material.elastic.poisson_ratio;
        let lambda_over_mu = match self.lattice.section {
            Section::PlaneStrain { .. } => 2.0 * nu / (1.0 - 2.0 * nu),
            _ => 2.0 * nu / (1.0 - nu),
        };
        let rule = match rule {
            TrackingRuleDef::PrincipalStress => DirectionRule::PrincipalStress,
            TrackingRuleDef::MaxTangentialStress => {
                DirectionRule::MaxTangentialStress { lambda_over_mu }
            }
            TrackingRuleDef::StressIntensity => DirectionRule::StressIntensity { lambda_over_mu },
        };
        CrackPath::Tracked(Tracking {
            radius,
            look_ahead,
            rule,
            cracks,
        })
    }

    /// The failure criterion of `[material]`, if any.
    fn failure_criterion<const D: usize>(&self) -> Result<Option<Failure>, SceneError>
    where
        Dim<D>: Space<D>,
    {
        let l = &self.lattice;
        let a = l.spacing;
        let failure = match self.material.failure {
            None => None,
            Some(FailureDef::FractureEnergy(gc)) => Some(
                Failure::from_fracture_energy::<D>(gc, l.section, a).map_err(|e| match e {
                    MaterialError::Invalid(p) => self.invalid(&p),
                    other => self.model_error("material.fracture_energy", other),
                })?,
            ),
            Some(FailureDef::CriticalEnergy(w0)) => {
                Some(Failure::new(w0).map_err(|p| self.invalid(&p))?)
            }
        }
        .map(|mut f| {
            f.compression = self.material.compression;
            f
        });
        Ok(failure)
    }
}

/// The body's box, printed.
fn body<const D: usize>(spec: &LatticeSpec<D>) -> String {
    (0..D)
        .map(|d| {
            format!(
                "{}..{}",
                fmt_num(spec.origin[d]),
                fmt_num(spec.origin[d] + spec.counts[d] as f64 * spec.spacing)
            )
        })
        .collect::<Vec<_>>()
        .join(" x ")
}

/// Whether any cell centre of the box lies inside `shape`, scanning only
/// the cells of the shape's bounding box.
fn holds_a_centre<const D: usize>(spec: &LatticeSpec<D>, shape: &Shape<D>) -> bool
where
    Dim<D>: Space<D>,
{
    let a = spec.spacing;
    let (lo, hi): ([f64; D], [f64; D]) = match shape {
        Shape::Ball { center, radius } => (
            std::array::from_fn(|d| center[d] - radius),
            std::array::from_fn(|d| center[d] + radius),
        ),
        Shape::Cylinder {
            axis,
            center,
            radius,
        } => (
            std::array::from_fn(|d| {
                if d == *axis {
                    f64::MIN
                } else {
                    center[d] - radius
                }
            }),
            std::array::from_fn(|d| {
                if d == *axis {
                    f64::MAX
                } else {
                    center[d] + radius
                }
            }),
        ),
        Shape::Box { min, max } => (*min, *max),
        Shape::HalfSpace { .. } => ([f64::MIN; D], [f64::MAX; D]),
    };
    // cell index range whose centres may fall in [lo, hi]
    let mut first = [0usize; D];
    let mut last = [0usize; D];
    for d in 0..D {
        let n = spec.counts[d];
        let f = ((lo[d] - spec.origin[d]) / a - 0.5).ceil().max(0.0);
        let l = ((hi[d] - spec.origin[d]) / a - 0.5).floor();
        if l < 0.0 || f > (n - 1) as f64 {
            return false;
        }
        first[d] = f as usize;
        last[d] = (l.min((n - 1) as f64)) as usize;
        if first[d] > last[d] {
            return false;
        }
    }
    let mut g = first;
    loop {
        let x: [f64; D] = std::array::from_fn(|d| spec.origin[d] + (g[d] as f64 + 0.5) * a);
        if shape.contains(&x) {
            return true;
        }
        let mut d = 0;
        loop {
            if d == D {
                return false;
            }
            if g[d] < last[d] {
                g[d] += 1;
                break;
            }
            g[d] = first[d];
            d += 1;
        }
    }
}

/// The core selection of a scene selection.
fn selection<const D: usize>(s: &SelectDef) -> Selection<D> {
    match s {
        SelectDef::All => Selection::All,
        SelectDef::Face { axis, max } => Selection::Face(Face {
            axis: *axis,
            max: *max,
        }),
        SelectDef::Box { min, max } => Selection::Box {
            min: arr(min),
            max: arr(max),
        },
        SelectDef::Nearest(p) => Selection::Nearest(arr(p)),
        SelectDef::Ball { center, radius } => Selection::Ball {
            center: arr(center),
            radius: *radius,
        },
    }
}

fn describe(s: &SelectDef) -> String {
    select_text(s, fmt_num)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    /// The cells of `spec`'s box whose centres `p` have `(p - point) .
    /// normal > 0`, as core boxes: one per run of such cells along a lattice
    /// row (axis 0), a half spacing thick about the row's centres, and one for
    /// each stack of neighbouring rows along axis 1 with the same run. The
    /// reference the core half-space is checked against, cell by cell.
    fn half_space_rows<const D: usize>(
        spec: &LatticeSpec<D>,
        point: &[f64; D],
        normal: &[f64; D],
    ) -> Vec<Shape<D>>
    where
        Dim<D>: Space<D>,
    {
        let (a, o, n) = (spec.spacing, spec.origin, spec.counts);
        let largest = normal.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        // (clamped: 2^1024 is not a number)
        let scale = 2f64.powi((-(largest.log2().floor() as i32)).clamp(-1000, 1000));
        let dir: [f64; D] = std::array::from_fn(|d| normal[d] * scale);
        let centre = |g: &[usize; D]| -> [f64; D] {
            std::array::from_fn(|d| o[d] + (g[d] as f64 + 0.5) * a)
        };
        let removed = |x: &[f64; D]| (0..D).map(|d| (x[d] - point[d]) * dir[d]).sum::<f64>() > 0.0;
        // a box about the centres of cells lo..=hi (per axis), a quarter
        // spacing beyond them: it holds those centres and no other
        let boxed = |lo: &[usize; D], hi: &[usize; D]| Shape::Box {
            min: std::array::from_fn(|d| o[d] + (lo[d] as f64 + 0.25) * a),
            max: std::array::from_fn(|d| o[d] + (hi[d] as f64 + 0.75) * a),
        };
        // the runs of the row `g` (axis 0 from 0)
        let runs = |mut g: [usize; D]| -> Vec<(usize, usize)> {
            let mut out = Vec::new();
            let mut start = None;
            for i in 0..=n[0] {
                g[0] = i;
                match (i < n[0] && removed(&centre(&g)), start) {
                    (true, None) => start = Some(i),
                    (false, Some(s)) => {
                        out.push((s, i - 1));
                        start = None;
                    }
                    _ => {}
                }
            }
            out
        };
        let mut boxes = Vec::new();
        let mut close = |stack: Option<Stack<D>>| {
            if let Some(st) = stack {
                for (s, e) in st.runs {
                    let (mut lo, mut hi) = (st.first, st.last);
                    lo[0] = s;
                    hi[0] = e;
                    boxes.push(boxed(&lo, &hi));
                }
            }
        };
        let mut stack: Option<Stack<D>> = None;
        let rows: usize = n.iter().skip(1).product();
        for r in 0..rows {
            // the row's indices on axes 1.., axis 1 fastest
            let mut g = [0usize; D];
            let mut rest = r;
            for d in 1..D {
                g[d] = rest % n[d];
                rest /= n[d];
            }
            let here = runs(g);
            match &mut stack {
                Some(st)
                    if st.runs == here
                        && D > 1
                        && g[1] == st.last[1] + 1
                        && g[2..] == st.last[2..] =>
                {
                    st.last = g;
                }
                _ => close(stack.replace(Stack {
                    runs: here,
                    first: g,
                    last: g,
                })),
            }
        }
        close(stack);
        boxes
    }

    /// Neighbouring rows along axis 1 with the same runs of removed cells
    /// ([`half_space_rows`]).
    struct Stack<const D: usize> {
        /// First and last cell along axis 0 of each run.
        runs: Vec<(usize, usize)>,
        /// The first row's cell indices (axis 0 unused).
        first: [usize; D],
        /// The last row's.
        last: [usize; D],
    }

    /// The cells and bonds of the lattice of `spec` less `extra` (a
    /// lattice with at least one particle).
    fn cells_and_bonds<const D: usize>(
        spec: &LatticeSpec<D>,
        extra: Vec<Shape<D>>,
    ) -> (Vec<[usize; D]>, Vec<u32>)
    where
        Dim<D>: Space<D>,
    {
        let mut s = spec.clone();
        s.removed.extend(extra);
        let l = Lattice::new(&s).unwrap();
        assert!(l.len() < spec.counts.iter().product(), "the plane cuts");
        (
            (0..l.len()).map(|i| l.grid(i)).collect(),
            l.bonds().to_vec(),
        )
    }

    /// The core half-space removes the cells the row boxes remove, for
    /// planes at angles to every axis, through centres and between them, on
    /// spacings and origins that are not round in binary.
    #[test]
    fn the_core_half_space_removes_the_cells_of_the_row_boxes() {
        let mut checked = 0;
        for (spacing, origin) in [(1.0, 0.0), (0.001, -0.0123), (0.37, 1.1)] {
            let spec2 = LatticeSpec {
                origin: [origin, 0.5 * origin],
                ..LatticeSpec::boxed(spacing, [13, 11])
            };
            let spec3 = LatticeSpec {
                origin: [origin, -origin, 0.25 * origin],
                ..LatticeSpec::boxed(spacing, [7, 6, 5])
            };
            for (p, n) in [
                ([4.0, 3.0, 2.0], [1.0, 1.0, 1.0]),
                ([4.5, 2.5, 2.5], [1.0, -2.0, 1.0]),
                ([3.2, 2.1, 1.7], [-0.3, 0.7, 1e-3]),
                ([6.0, 1.0, 2.0], [1e-300, -2e-300, 3e-300]),
                ([2.0, 5.0, 3.5], [1e300, 1e300, -1e300]),
                ([3.5, 3.5, 2.5], [0.0, 1.0, 1.0]),
            ] {
                let at = |k: usize, o: f64| o + p[k] * spacing;
                let point2 = [at(0, spec2.origin[0]), at(1, spec2.origin[1])];
                let normal2 = [n[0], n[1]];
                assert_eq!(
                    cells_and_bonds(&spec2, half_space_rows(&spec2, &point2, &normal2)),
                    cells_and_bonds(
                        &spec2,
                        vec![Shape::HalfSpace {
                            point: point2,
                            normal: normal2,
                        }]
                    ),
                    "2D {p:?} {n:?} at {spacing} m"
                );
                let point3 = std::array::from_fn(|k| at(k, spec3.origin[k]));
                assert_eq!(
                    cells_and_bonds(&spec3, half_space_rows(&spec3, &point3, &n)),
                    cells_and_bonds(
                        &spec3,
                        vec![Shape::HalfSpace {
                            point: point3,
                            normal: n,
                        }]
                    ),
                    "3D {p:?} {n:?} at {spacing} m"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 18);
    }
}
