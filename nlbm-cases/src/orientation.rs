//! The lattice-orientation study: how far the square lattice
//! bends a crack that continuum fracture mechanics says grows straight.
//!
//! A square plate whose outer particle layer follows the affine field of a
//! uniaxial strain along a unit direction `n` at angle `phi` to the lattice
//! x axis, `u(x) = delta (n . (x - c)) n / (L / 2)` (`delta` the
//! displacement of the layer's points farthest along `n`, `c` the plate's
//! centre), with a central pre-crack perpendicular to `n`. The load is pure
//! mode I at both tips (the stress ahead of a crack under remote uniaxial
//! strain along its normal), so the crack grows straight on, along the
//! pre-crack, at `phi + 90 deg` from x. Any turn is the lattice's.
//!
//! The drive varies from particle to particle, which a scene file cannot
//! say (a `rate` is one value per selection): [`OrientationScene::build`]
//! builds the scene of the plate and the pre-crack and adds the drive to
//! the specimen's boundary.

use crate::error::invalid;
use crate::scene::{CrackDef, CrackPathDef, LatticeDef, MaterialDef, Scene, Specimen};
use crate::{sen, Choice, Error, Fidelity};
use nlbm_core::bc::Selection;
use nlbm_core::failure::{CrackPath, Disorder};
use nlbm_core::material::{BondModel, Section};
use nlbm_core::solver::events::EventParams;
use nlbm_core::solver::loading::{LoadingParams, SchemeParams};

/// Plate side `L` [m].
pub const SIDE: f64 = 0.1;
/// Pre-crack length over the side, `2a / L` [-]: long enough that the tips
/// concentrate the stress well above the rest of the plate, short enough
/// to leave each tip `0.35 L` of straight path to the driven layer.
pub const CRACK_FRACTION: f64 = 0.3;
/// Stop when the reaction falls below this fraction of its peak [-]: the
/// crack has then run through most of the plate.
pub const DROP_FRACTION: f64 = 0.3;
/// Event limit [-] (the run normally stops by the drop first).
pub const MAX_EVENTS: usize = 20_000;
/// Event limit of a tracked run per cell along the side [-]: the tracked
/// crack crosses the plate in about 1.3 events per cell (55-125 events
/// at 40-100 cells); after that the drive on the separated halves keeps
/// nucleating cracks, which the direction fitted near the tip does not
/// read, and the run would go on until the drive's layer breaks.
pub const TRACKED_EVENTS_PER_CELL: usize = 3;
/// Displacement rate of the layer's farthest points [m/increment]: with
/// the event scheme only the direction of the load counts; this sets the
/// unit of the recorded displacement.
pub const RATE: f64 = 1e-6;
/// Angles of the study [deg]: 0 to 45 in steps of 7.5 (the square
/// lattice is symmetric about 0 and 45).
pub const ANGLES: [f64; 7] = [0.0, 7.5, 15.0, 22.5, 30.0, 37.5, 45.0];

/// Cells along each side at a fidelity: the study's two resolutions, one
/// at quick (the CI budget: the gated angles only).
pub fn cells(fidelity: Fidelity) -> Vec<usize> {
    match fidelity {
        Fidelity::Quick => vec![40],
        Fidelity::Standard => vec![60, 100],
        Fidelity::Paper => vec![100, 200],
    }
}

/// Cells along the side of the disorder ensemble's plates [-]: the
/// smallest size at which a 5 deg direction is resolved (about
/// atan(1 / extension) at 0.35 L of path).
pub const ENSEMBLE_CELLS: usize = 80;
/// Seeds of the disorder ensemble: 1 to this [-] (two tips each).
pub const ENSEMBLE_SEEDS: u64 = 16;
/// Weibull modulus of the disorder ensemble [-]: the value of the
/// independent 2D lattice study in the design notes, a mid-range brittle
/// solid's.
pub const ENSEMBLE_WEIBULL_MODULUS: f64 = 6.0;

/// One plate of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationScene {
    /// Cells along each side [-].
    pub cells: usize,
    /// Angle of the load direction `n` to the lattice x axis [deg].
    pub phi_deg: f64,
    /// A strength disorder of the bonds (`None`: the paper's model).
    pub disorder: Option<Disorder>,
    /// How crack paths form ([`CrackPathDef::Lattice`]: the paper's
    /// model).
    pub crack_path: CrackPathDef,
}

impl OrientationScene {
    /// Load direction `n` (unit).
    pub fn normal(&self) -> [f64; 2] {
        let (s, c) = self.phi_deg.to_radians().sin_cos();
        [c, s]
    }

    /// The pre-crack's ends [m], perpendicular to `n` through the centre.
    pub fn tips(&self) -> [[f64; 2]; 2] {
        let n = self.normal();
        let t = [-n[1], n[0]];
        let a = 0.5 * CRACK_FRACTION * SIDE;
        let c = 0.5 * SIDE;
        [[c + a * t[0], c + a * t[1]], [c - a * t[0], c - a * t[1]]]
    }

    /// The plate and its pre-crack as a scene, without the drive (see the
    /// module docs): the SEN plate's material (plane stress, 1 mm thick).
    ///
    /// # Errors
    /// [`Error::Invalid`] for fewer than 8 cells or an angle outside
    /// [0, 90] deg.
    pub fn scene(&self) -> Result<Scene, Error> {
        if self.cells < 8 {
            return Err(invalid(
                "cells",
                self.cells as f64,
                "at least 8 cells along the side",
            ));
        }
        if !(0.0..=90.0).contains(&self.phi_deg) {
            return Err(invalid("phi", self.phi_deg, "must lie in [0, 90] deg"));
        }
        let mut s = Scene::new(
            "<lattice-orientation>",
            LatticeDef {
                dim: 2,
                spacing: SIDE / self.cells as f64,
                counts: vec![self.cells; 2],
                origin: vec![0.0, 0.0],
                section: Section::PlaneStress {
                    thickness: sen::THICKNESS,
                },
                bonds: BondModel::Nlbm,
                surface: None,
            },
            MaterialDef::brittle(
                sen::YOUNGS_MODULUS,
                sen::POISSON_RATIO,
                sen::DENSITY,
                sen::fracture_energy(),
            ),
        );
        s.material.disorder = self.disorder;
        s.material.crack_path = self.crack_path;
        let [a, b] = self.tips();
        s.cracks.push(CrackDef::Segment {
            start: a.to_vec(),
            end: b.to_vec(),
        });
        Ok(s)
    }

    /// The plate with the affine drive on its outer particle layer.
    ///
    /// # Errors
    /// As [`OrientationScene::scene`], and a scene or boundary error.
    pub fn build(&self) -> Result<Specimen<2>, Error> {
        let mut p = self.scene()?.specimen::<2>()?;
        let n = self.normal();
        let lat = &p.model.lattice;
        let counts = lat.counts();
        let c = 0.5 * SIDE;
        for i in 0..lat.len() {
            let g = lat.grid(i);
            let outer = (0..2).any(|d| g[d] == 0 || g[d] + 1 == counts[d]);
            if !outer {
                continue;
            }
            let x = lat.position(i);
            let s = (n[0] * (x[0] - c) + n[1] * (x[1] - c)) / c;
            let rates = [(0, 0.0, RATE * s * n[0]), (1, 0.0, RATE * s * n[1])];
            p.bc.prescribe_each(lat, &Selection::Nearest(x), &rates)
                .map_err(nlbm_core::error::Error::from)?;
        }
        Ok(p)
    }

    /// The loading run: event-driven, to [`DROP_FRACTION`] of the peak,
    /// with the scene's crack paths (tracked: at most
    /// [`TRACKED_EVENTS_PER_CELL`] events per cell).
    ///
    /// # Errors
    /// As [`OrientationScene::scene`].
    pub fn loading(&self) -> Result<LoadingParams, Error> {
        let crack_path = self.scene()?.crack_path();
        let increments = match crack_path {
            CrackPath::Lattice => MAX_EVENTS,
            CrackPath::Tracked(_) => TRACKED_EVENTS_PER_CELL * self.cells,
        };
        Ok(LoadingParams {
            scheme: SchemeParams::Events(EventParams {
                crack_path,
                ..EventParams::default()
            }),
            increments,
            drop_fraction: DROP_FRACTION,
            record_every: 1,
            ..LoadingParams::default()
        })
    }
}

/// Values the study's specification leaves open, as chosen.
pub fn choices() -> Vec<Choice> {
    vec![
        Choice {
            name: "plate and pre-crack",
            value: format!(
                "square {} mm, central pre-crack 2a = {} L perpendicular to the load, the SEN plate's material (E 69 GPa, nu 0.3, Gc 36.42 kJ/m^2, plane stress, 1 mm)",
                SIDE * 1e3,
                CRACK_FRACTION
            ),
            why: "pure mode I under uniaxial strain along the crack normal; 0.35 L of straight path left to each tip",
        },
        Choice {
            name: "drive",
            value: "outer particle layer on the affine field of uniaxial strain along n, u = delta (n.(x - c)) n / (L/2); rate-free (event-driven) loading to 30 % of the peak reaction".into(),
            why: "mode I along n with no shear on the crack line, whatever phi; the drop stops the run once the crack has crossed most of the plate",
        },
        Choice {
            name: "direction measured",
            value: "total-least-squares direction of each tip's traced path (damage > 0.3) from 2 spacings off the tip to 0.25 L, or to where the path ends, against the pre-crack's direction".into(),
            why: "near the tip, where the lattice decides the direction and the driven layer is still far",
        },
        Choice {
            name: "tracked runs",
            value: format!(
                "crack_path = \"tracked\" with the default principal-stress rule, radius 3 and look-ahead 1.6 spacings; at most {TRACKED_EVENTS_PER_CELL} events per cell along the side"
            ),
            why: "the crack crosses the plate in about 1.3 events per cell; after that the drive on the separated halves nucleates cracks that the direction near the tip does not depend on",
        },
        Choice {
            name: "disorder ensemble (standard fidelity and up)",
            value: format!(
                "{ENSEMBLE_CELLS} cells, seeds 1 to {ENSEMBLE_SEEDS} (two tips each), Weibull modulus {ENSEMBLE_WEIBULL_MODULUS} on each bond's critical energy, unit mean"
            ),
            why: "16 seeds give 32 tips per angle, enough for a 2 sd / sqrt(n) bound below the 5 deg resolution; m = 6 as in the independent lattice study the design notes quote",
        },
    ]
}
