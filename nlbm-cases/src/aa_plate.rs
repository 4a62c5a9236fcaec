//! The diagonally loaded square plate (DLSP) of Ayatollahi and Aliha (2009),
//! the paper's Section 3.4 (Figs. 15-17): a 2D plane-stress PMMA plate with
//! a central crack at angle `beta`, pulled apart by two pins on its
//! diagonal until it breaks.
//!
//! The paper gives the plate (150 mm x 150 mm x 5 mm, a 150 x 150 lattice),
//! E = 2940 MPa, nu = 0.3, rho = 1180 kg/m^3, Gc = 601.7 J/m^2, the crack
//! 2a = 45 mm at beta = 0, 15, 30, 45, 62.5 deg, and 0.17e-5 mm/step on
//! "the lattices confined to the two holes in the y direction". Fig. 15 (the
//! geometry) is missing: the holes, the sense of `beta` and the pin model
//! are chosen here (each constant says why) and listed by [`choices`].
//!
//! Plate coordinates: the plate spans `[0, W] x [0, W]`; the loaded diagonal
//! runs from the lower-left to the upper-right corner, and the loading axis
//! is `e_L = (1, 1) / sqrt(2)` (the "y" of the paper's Fig. 15, which draws
//! the specimen with its loaded diagonal vertical). The crack runs through
//! the centre at direction angle `-45 deg + beta` from +x: at `beta = 0` it
//! lies on the unloaded diagonal, perpendicular to `e_L` (pure mode I), and
//! `beta` turns it towards the loading axis.
//!
//! How the plate sits on the lattice is an [`Orientation`]: with
//! [`Orientation::EdgesOnAxes`] the plate's edges lie on the lattice axes,
//! so the load runs along the lattice diagonal (the rate study's plate);
//! [`Orientation::LoadOnAxis`] turns the same plate by 45 deg so that the
//! load runs along the lattice's y axis (the gated plate and the scene
//! files, [`AaScene::rate_free`]). The free functions below
//! ([`crack_tips`], [`hole_centres`], ...) are in plate coordinates, which
//! are the lattice's with the edges on the axes; an [`AaScene`] gives its
//! own in lattice coordinates.

use crate::error::{invalid, positive_rate};
use crate::scene::{
    typed, BoundaryDef, CrackDef, LatticeDef, LoadingDef, MaterialDef, Scene, SelectDef, ShapeDef,
};
use crate::{Choice, Error, Fidelity, Specimen};
use nlbm_core::material::critical_bond_energy;
use nlbm_core::prelude::*;
use nlbm_core::solver::events::EventParams;
use nlbm_core::solver::loading::loading_adr;

/// Plate side `W` [m] (the paper's 150 mm).
pub const WIDTH: f64 = 0.150;
/// Plate thickness [m] (the paper's 5 mm; plane stress).
pub const THICKNESS: f64 = 0.005;
/// Young's modulus [Pa] (PMMA, the paper's 2940 MPa).
pub const YOUNGS_MODULUS: f64 = 2940e6;
/// Poisson's ratio [-].
pub const POISSON_RATIO: f64 = 0.3;
/// Density [kg/m^3].
pub const DENSITY: f64 = 1180.0;
/// Critical energy release rate `Gc` [J/m^2] (the paper's 601.7 J/m^2),
/// held fixed at every fidelity; `w0` follows the spacing (Eq. 24).
pub const FRACTURE_ENERGY: f64 = 601.7;
/// Half crack length `a` [m] (the paper's 2a = 45 mm, a / W = 0.15).
pub const HALF_CRACK: f64 = 0.0225;
/// Crack angles `beta` of the paper [deg], measured from the unloaded
/// diagonal (the normal to the loading axis) towards the loading axis.
pub const BETAS_DEG: [f64; 5] = [0.0, 15.0, 30.0, 45.0, 62.5];
/// Hole diameter [m]. Not in the text (Fig. 15 missing); 10 mm, a pin size
/// of the order Ayatollahi and Aliha's fixture uses for a 150 mm plate: large
/// enough to hold several particles at the quick spacing, small against the
/// 78 mm from each hole centre to the crack centre.
pub const HOLE_DIAMETER: f64 = 0.010;
/// Distance of each hole centre from the two plate edges at its corner [m]:
/// centres at `(C, C)` and `(W - C, W - C)`, on the loaded diagonal. Not in
/// the text; 20 mm leaves a 15 mm ligament between the hole and each edge.
/// With it the FEM finds pure mode II (K_I = 0) at beta = 62.5 deg, the
/// paper's largest angle, as Ayatollahi and Aliha's DLSP gives for
/// a / W = 0.3 (their `a` is the full crack over `W`).
pub const HOLE_OFFSET: f64 = 0.020;
/// Displacement per step of each pin along the loading axis [m/step] (the
/// paper's 0.17e-5 mm/step): the upper-right pin moves `+e_L`, the
/// lower-left one `-e_L`.
pub const RATE: f64 = 1.7e-9;
/// Stop when, after bonds broke, the reaction falls below this fraction of
/// its peak [-] (as the SEN plate: the plate is then cut through).
pub const DROP_FRACTION: f64 = 0.05;
/// Damage threshold of a cracked particle [-] (as the SEN plate: a particle
/// beside a straight crack between two rows has `D = 3/8`, one that lost a
/// single diagonal `D = 1/8`).
pub const DAMAGE_THRESHOLD: f64 = crate::sen::DAMAGE_THRESHOLD;
/// Title of the plate's scene files.
pub const TITLE: &str = "The Ayatollahi-Aliha diagonally loaded square plate (paper Section 3.4)";
/// Increments of a plate run at most [-]: at the paper's rate the runs of
/// the standard fidelity need a few 10^4 after the preload; the run stops
/// on separation or the post-peak drop.
pub const MAX_INCREMENTS: usize = 600_000;
/// History row every N increments of the step-per-increment scheme [-].
pub const RECORD_EVERY: usize = 50;
/// ADR tolerance of the plate [-] (as the SEN plate; the step-per-increment
/// scheme does not stop on it).
pub const TOLERANCE: f64 = 1e-5;

/// Fraction of the elastic first-break pin displacement at which the loading
/// run starts [-]. Up to the first break the lattice is linear, so its
/// state at any pin displacement is the relaxed state at a unit
/// displacement scaled; the run starts from that scaled equilibrium at 0.9
/// of the displacement at which the first bond reaches `w0` (a margin for
/// the dynamic overshoot of the step-per-increment scheme) instead of
/// stepping ~10^5 increments through the elastic range.
pub const PRELOAD_FRACTION: f64 = 0.9;

/// Radius around each hole centre inside which bonds cannot break [m]
/// (every bond with an end this close is marked unbreakable): twice the
/// hole diameter, which takes in the whole pin-bearing zone and the 15 mm
/// ligaments to the two edges. The lattice's strength at a smooth stress
/// concentration is set by `Gc` and the spacing (a few tens of MPa at these
/// spacings, against about 70 MPa for PMMA), so without it the lattice
/// tears the corner off at the pin before the crack grows: measured at
/// 40x40, both corners tore off at 1.57 kN (beta = 0) with no growth at
/// the crack tips, and still at 1.98 kN with the holes 35 mm from the
/// edges. The specimens of the experiment break from the crack.
pub const PROTECT_RADIUS: f64 = 2.0 * HOLE_DIAMETER;

/// Loading axis `e_L` (unit vector, the loaded diagonal).
pub const LOAD_AXIS: [f64; 2] = [
    std::f64::consts::FRAC_1_SQRT_2,
    std::f64::consts::FRAC_1_SQRT_2,
];

/// How the plate sits on the square lattice. Fig. 15 is missing; the
/// paper applies the pins' velocity "in the y direction" on a "150 x 150"
/// lattice, which fits either reading. The cracks follow the lattice's
/// rows (`reports/standard/aa-plate/analysis.md`), so the choice moves the
/// crack angles: both are built here so that the difference can be
/// measured (`nlbm-verify --example aa_probe`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Orientation {
    /// The plate's edges along the lattice axes (a `cells x cells` box),
    /// the load along the lattice diagonal `(1, 1) / sqrt 2`: the rate
    /// study's plate and the lattice-orientation record.
    #[default]
    EdgesOnAxes,
    /// The same plate at the same spacing turned by +45 deg about its
    /// centre, so that the load runs along the lattice's +y axis: a diamond
    /// cut from a larger box by four half-planes (one per plate edge), its
    /// edges staircases (far from the crack tips). The gated plate and the
    /// scene files' (the paper loads the pins along y).
    LoadOnAxis,
}

impl Orientation {
    /// Loading axis `e_L` in lattice coordinates (unit vector).
    pub fn load_axis(self) -> [f64; 2] {
        match self {
            Self::EdgesOnAxes => LOAD_AXIS,
            Self::LoadOnAxis => [0.0, 1.0],
        }
    }

    /// Angle of the plate on the lattice [rad].
    fn angle(self) -> f64 {
        match self {
            Self::EdgesOnAxes => 0.0,
            Self::LoadOnAxis => std::f64::consts::FRAC_PI_4,
        }
    }
}

/// Plane-stress fracture toughness `K_Ic = sqrt(Gc E)` [Pa sqrt(m)].
pub fn toughness() -> f64 {
    (FRACTURE_ENERGY * YOUNGS_MODULUS).sqrt()
}

/// Cells along each side at a fidelity. Quick: 40 (3.75 mm, 7 particles
/// per pin); standard: 75 (2 mm); paper: 150 (1 mm).
pub fn cells(fidelity: Fidelity) -> usize {
    match fidelity {
        Fidelity::Quick => 40,
        Fidelity::Standard => 75,
        Fidelity::Paper => 150,
    }
}

/// Crack direction `t` (unit vector) at angle `beta` [deg].
pub fn crack_direction(beta_deg: f64) -> [f64; 2] {
    let phi = (beta_deg - 45.0).to_radians();
    [phi.cos(), phi.sin()]
}

/// The two crack tips [m]: `centre + a t` and `centre - a t`.
pub fn crack_tips(beta_deg: f64) -> [[f64; 2]; 2] {
    let t = crack_direction(beta_deg);
    let c = 0.5 * WIDTH;
    [
        [c + HALF_CRACK * t[0], c + HALF_CRACK * t[1]],
        [c - HALF_CRACK * t[0], c - HALF_CRACK * t[1]],
    ]
}

/// Hole centres [m]: lower-left, upper-right.
pub fn hole_centres() -> [[f64; 2]; 2] {
    [
        [HOLE_OFFSET, HOLE_OFFSET],
        [WIDTH - HOLE_OFFSET, WIDTH - HOLE_OFFSET],
    ]
}

/// One plate run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AaScene {
    /// Cells along each side (>= 20: a pin needs particles).
    pub cells: usize,
    /// Crack angle `beta` [deg], in `[0, 90]`.
    pub beta_deg: f64,
    /// Displacement per step of each pin along the loading axis [m/step].
    pub rate: f64,
    /// How the plate sits on the lattice.
    pub orientation: Orientation,
}

impl AaScene {
    /// The paper's scene at a fidelity and crack angle.
    pub fn at(fidelity: Fidelity, beta_deg: f64) -> Self {
        Self {
            cells: cells(fidelity),
            beta_deg,
            rate: RATE,
            orientation: Orientation::EdgesOnAxes,
        }
    }

    /// Lattice spacing `2R` [m].
    pub fn spacing(&self) -> f64 {
        WIDTH / self.cells as f64
    }

    /// Critical bond energy `w0` [J/m^6] at this spacing (Eq. 24 with
    /// [`FRACTURE_ENERGY`]).
    ///
    /// # Errors
    /// As [`critical_bond_energy`].
    pub fn critical_energy(&self) -> Result<f64, Error> {
        Ok(critical_bond_energy::<2>(
            FRACTURE_ENERGY,
            Section::PlaneStress {
                thickness: THICKNESS,
            },
            self.spacing(),
        )
        .map_err(nlbm_core::error::Error::from)?)
    }

    fn placement(&self) -> Placement {
        Placement::new(self.orientation, self.cells, self.spacing())
    }

    /// A point of the plate's own frame (the plate on `[0, WIDTH]^2`, the
    /// frame of [`crack_tips`] and of the FEM references) in lattice
    /// coordinates [m].
    pub fn to_lattice(&self, x: [f64; 2]) -> [f64; 2] {
        self.placement().map(x)
    }

    /// The crack tips [m] ([`crack_tips`], in lattice coordinates).
    pub fn tips(&self) -> [[f64; 2]; 2] {
        let place = self.placement();
        crack_tips(self.beta_deg).map(|x| place.map(x).map(typed))
    }

    /// Hole centres [m] ([`hole_centres`], in lattice coordinates).
    pub fn holes(&self) -> [[f64; 2]; 2] {
        let place = self.placement();
        hole_centres().map(|x| place.map(x).map(typed))
    }

    /// Loading axis `e_L` in lattice coordinates (unit vector): the
    /// upper-right pin moves along `+e_L`.
    pub fn axis(&self) -> [f64; 2] {
        self.orientation.load_axis()
    }

    /// Particles of the lower-left and the upper-right pin on `lattice`
    /// (the plate's): centres strictly inside a hole.
    pub fn pins(&self, lattice: &Lattice<2>) -> [Vec<usize>; 2] {
        let r = 0.5 * HOLE_DIAMETER;
        self.holes().map(|c| {
            (0..lattice.len())
                .filter(|&i| {
                    let x = lattice.position(i);
                    (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) < r * r
                })
                .collect()
        })
    }

    /// Whether `x` [m] lies in one of the plate's unbreakable pin zones
    /// ([`PROTECT_RADIUS`] about a hole centre).
    pub fn near_pin(&self, x: [f64; 2]) -> bool {
        self.holes()
            .iter()
            .any(|c| ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt() < PROTECT_RADIUS)
    }

    /// Pin load `P` [N] from the loading driver's reaction `R` [N]. The
    /// driver sums the forces on the driven components weighted by their
    /// rate over its reference rate, the largest component's: with the
    /// edges on the lattice axes both components move at `rate / sqrt 2`,
    /// so `R = sqrt 2` times the sum of both pin forces along `e_L`,
    /// `2 sqrt 2 P`; with the load on the y axis `R = 2 P`.
    pub fn pin_load(&self, reaction: f64) -> f64 {
        match self.orientation {
            Orientation::EdgesOnAxes => reaction / (2.0 * std::f64::consts::SQRT_2),
            Orientation::LoadOnAxis => 0.5 * reaction,
        }
    }

    /// Pin displacement along the loading axis [m] from the driver's
    /// applied displacement `delta` [m] (its largest component: `1/sqrt 2`
    /// of the axial one with the edges on the lattice axes, all of it with
    /// the load on the y axis).
    pub fn pin_displacement(&self, delta: f64) -> f64 {
        match self.orientation {
            Orientation::EdgesOnAxes => delta * std::f64::consts::SQRT_2,
            Orientation::LoadOnAxis => delta,
        }
    }

    /// The plate as a scene, loaded by the paper's scheme (the harness
    /// builds its runs from it and sets their scheme; [`AaScene::rate_free`]
    /// is the scene files'): lattice (the turned plate cut from its box by
    /// four half-planes), material, pre-crack, pins, pin zones.
    ///
    /// Pins: every particle whose centre lies inside a hole is driven
    /// rigidly, both components, `u = -/+ rate n e_L` (lower-left /
    /// upper-right) after `n` steps: a rigid pin bonded to the plate, the
    /// model the FEM reference uses. No other support: the two pins fix
    /// every rigid motion. Bonds with an end within [`PROTECT_RADIUS`] of a
    /// hole centre never break. The paper's scheme, one ADR step per
    /// increment, from the elastic state at [`PRELOAD_FRACTION`] of the
    /// first-break load.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `cells < 20`, `beta` is outside `[0, 90]`
    /// deg or the rate is not a positive finite number.
    pub fn scene(&self) -> Result<Scene, Error> {
        if self.cells < 20 {
            return Err(invalid(
                "cells",
                self.cells as f64,
                "must be >= 20 (each 10 mm pin needs particles)",
            ));
        }
        if !(0.0..=90.0).contains(&self.beta_deg) {
            return Err(invalid("beta", self.beta_deg, "must lie in [0, 90] deg"));
        }
        positive_rate(self.rate)?;
        let place = self.placement();
        let mut s = Scene::new(
            "<aa-plate>",
            LatticeDef {
                dim: 2,
                spacing: self.spacing(),
                counts: vec![place.box_cells; 2],
                origin: vec![0.0, 0.0],
                section: Section::PlaneStress {
                    thickness: THICKNESS,
                },
                bonds: BondModel::Nlbm,
                surface: None,
            },
            MaterialDef::brittle(YOUNGS_MODULUS, POISSON_RATIO, DENSITY, FRACTURE_ENERGY),
        );
        s.remove = place.outside();
        if !s.remove.is_empty() {
            s.comment(
                "remove[0]",
                "the box outside the plate: one half-plane beyond each edge, its normal out of the plate",
            );
        }
        let tips = self.tips();
        s.cracks.push(CrackDef::Segment {
            start: tips[1].to_vec(),
            end: tips[0].to_vec(),
        });
        s.comment(
            "crack[0]",
            format!(
                "the central crack, 2a = {} m: a zero-width pre-crack",
                typed(2.0 * HALF_CRACK)
            ),
        );
        let axis = self.axis();
        let r = 0.5 * HOLE_DIAMETER;
        for (k, (c, sign)) in self.holes().iter().zip([-1.0, 1.0]).enumerate() {
            // the drive, sign * rate * e_L per component, particle by particle
            let rates: Vec<(usize, f64)> =
                (0..2).map(|d| (d, sign * self.rate * axis[d])).collect();
            s.boundary.push(BoundaryDef::driven(
                SelectDef::Ball {
                    center: c.to_vec(),
                    radius: r,
                },
                &rates,
            ));
            s.comment(
                &format!("boundary[{k}]"),
                format!(
                    "the {} pin: every particle inside the hole driven rigidly along {}e_L",
                    match (k, self.orientation) {
                        (0, Orientation::EdgesOnAxes) => "lower-left",
                        (_, Orientation::EdgesOnAxes) => "upper-right",
                        (0, Orientation::LoadOnAxis) => "lower",
                        (_, Orientation::LoadOnAxis) => "upper",
                    },
                    if k == 0 { "-" } else { "+" }
                ),
            );
            s.unbreakable.push(SelectDef::Ball {
                center: c.to_vec(),
                radius: PROTECT_RADIUS,
            });
        }
        s.comment(
            "unbreakable[0]",
            format!(
                "the pin zones: bonds with an end within {PROTECT_RADIUS} m of a hole centre never break\n\
                 (the lattice's strength at a pin is below PMMA's: nlbm_cases::aa_plate::PROTECT_RADIUS)"
            ),
        );
        s.solver = AdrParams {
            tolerance: TOLERANCE,
            ..AdrParams::default()
        };
        s.loading = Some(LoadingDef {
            drop_fraction: DROP_FRACTION,
            record_every: RECORD_EVERY,
            preload_fraction: Some(PRELOAD_FRACTION),
            ..LoadingDef::new(Scheme::StepPerIncrement, MAX_INCREMENTS)
        });
        s.comment(
            "loading",
            "from the elastic state at preload_fraction of the first-break load (aa_plate::PRELOAD_FRACTION)",
        );
        Ok(s)
    }

    /// The plate as the harness's gated runs load it, rate-free: the
    /// scene of [`AaScene::scene`] with `[loading] scheme =
    /// "event_driven"` (at most [`MAX_INCREMENTS`] events, the stop at
    /// [`DROP_FRACTION`] of the peak, a history row per event), the event
    /// solver's static solves in `[solver]`, and no elastic start (the
    /// first event is the exact first break). The rates give the pins'
    /// directions; their size is only the unit of the load. What `nlbm
    /// case aa-plate-beta-BETA` writes, with the load on the lattice's y
    /// axis ([`Orientation::LoadOnAxis`]).
    ///
    /// # Errors
    /// As [`AaScene::scene`].
    pub fn rate_free(&self) -> Result<Scene, Error> {
        let mut s = self.scene()?;
        s.solver = loading_adr();
        s.statics = Some(EventParams::default().solver);
        s.loading = Some(LoadingDef {
            drop_fraction: DROP_FRACTION,
            ..LoadingDef::new(Scheme::Events, MAX_INCREMENTS)
        });
        s.comment(
            "loading",
            "rate-free: one static solve per event, as the harness's gated runs (nlbm-verify aa-plate)",
        );
        Ok(s)
    }

    /// Builds the plate ([`AaScene::scene`]), undeformed (without the
    /// elastic start: [`nlbm_core::solver::preload`]).
    ///
    /// # Errors
    /// As [`AaScene::scene`].
    pub fn build(&self) -> Result<Specimen<2>, Error> {
        Ok(self.scene()?.specimen::<2>()?)
    }
}

/// Where the plate's points sit on the lattice.
struct Placement {
    orientation: Orientation,
    /// Lattice spacing [m].
    spacing: f64,
    /// Cells along each side of the lattice box [-].
    box_cells: usize,
}

impl Placement {
    fn new(orientation: Orientation, cells: usize, spacing: f64) -> Self {
        let box_cells = match orientation {
            Orientation::EdgesOnAxes => cells,
            Orientation::LoadOnAxis => {
                // the turned plate's diagonal, plus a cell; even, so that
                // the box centre is a cell corner
                let n = (cells as f64 * std::f64::consts::SQRT_2).ceil() as usize + 1;
                n + n % 2
            }
        };
        Self {
            orientation,
            spacing,
            box_cells,
        }
    }

    /// Plate point [m] to lattice point [m]: turned about the plate's
    /// centre, which goes to the box centre.
    fn map(&self, x: [f64; 2]) -> [f64; 2] {
        if self.orientation == Orientation::EdgesOnAxes {
            return x;
        }
        let (c, h) = (0.5 * WIDTH, 0.5 * self.box_cells as f64 * self.spacing);
        let r = rotate([x[0] - c, x[1] - c], self.orientation.angle());
        [r[0] + h, r[1] + h]
    }

    /// Whether lattice point `x` [m] lies inside the plate.
    #[cfg(test)]
    fn inside(&self, x: [f64; 2]) -> bool {
        let (c, h) = (0.5 * WIDTH, 0.5 * self.box_cells as f64 * self.spacing);
        let r = rotate([x[0] - h, x[1] - h], -self.orientation.angle());
        let (u, v) = (r[0] + c, r[1] + c);
        u > 0.0 && u < WIDTH && v > 0.0 && v < WIDTH
    }

    /// The box outside the turned plate, as one half-plane per plate edge
    /// (a point: the edge's first corner, counter-clockwise; the normal:
    /// the edge's outward normal, scaled to components of at most 1);
    /// none for the plate on the axes, whose box is the plate. The cell
    /// centres nearest to an edge lie 0.023 spacings from it at 75 cells
    /// (0.20 at 40, 0.047 at 150: `|m - cells / sqrt 2| / sqrt 2` for the
    /// nearest integer `m`), so round-off decides no particle.
    fn outside(&self) -> Vec<ShapeDef> {
        if self.orientation == Orientation::EdgesOnAxes {
            return Vec::new();
        }
        let corners = [[0.0, 0.0], [WIDTH, 0.0], [WIDTH, WIDTH], [0.0, WIDTH]];
        let outward = [[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]];
        corners
            .iter()
            .zip(outward)
            .map(|(&c, n)| {
                let n = rotate(n, self.orientation.angle());
                let big = n[0].abs().max(n[1].abs());
                ShapeDef::HalfSpace {
                    point: self.map(c).map(typed).to_vec(),
                    normal: n.map(|x| typed(x / big)).to_vec(),
                }
            })
            .collect()
    }

    /// The cells of the box outside the turned plate as removed boxes row
    /// by row, from [`Placement::inside`]: an independent construction, to
    /// test that the half-planes remove the same particles.
    #[cfg(test)]
    fn outside_rows(&self) -> Vec<ShapeDef> {
        let (a, nb) = (self.spacing, self.box_cells);
        let mut removed = Vec::new();
        if self.orientation == Orientation::EdgesOnAxes {
            return removed;
        }
        let lbox = nb as f64 * a;
        for j in 0..nb {
            let y = (j as f64 + 0.5) * a;
            let kept: Vec<usize> = (0..nb)
                .filter(|&i| self.inside([(i as f64 + 0.5) * a, y]))
                .collect();
            let (lo, hi) = match (kept.first(), kept.last()) {
                (Some(&f), Some(&l)) => (f as f64 * a, (l + 1) as f64 * a),
                _ => (lbox, lbox),
            };
            // a box a half spacing high about the row's centres
            let (y0, y1) = (j as f64 * a + 0.25 * a, (j + 1) as f64 * a - 0.25 * a);
            let mut cut = |x0: f64, x1: f64| {
                removed.push(ShapeDef::Box {
                    min: vec![typed(x0), typed(y0)],
                    max: vec![typed(x1), typed(y1)],
                });
            };
            if lo > 0.0 {
                cut(0.0, lo);
            }
            if hi < lbox {
                cut(hi, lbox);
            }
        }
        removed
    }
}

/// `p` turned counter-clockwise by `phi` [rad].
fn rotate(p: [f64; 2], phi: f64) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Values the paper leaves open, as chosen for the plate.
pub fn choices() -> Vec<Choice> {
    vec![
        Choice {
            name: "loading axis",
            value: "the plate's diagonal through both holes, along the lattice's y axis: the plate is turned 45 deg on the lattice (Orientation::LoadOnAxis, a diamond cut from a larger box by four half-planes, staircase edges), 2R = 1 mm at the paper's fidelity (150 particles along each edge). The gates judge this plate, and the scene files hold it; the plate with its edges on the lattice axes (Orientation::EdgesOnAxes, the load along the lattice diagonal) is the rate study's and the lattice-orientation record".into(),
            why: "the paper: 'the velocity ... is applied to the lattices confined to the two holes in the y direction'. With the edges on the lattice axes the cracks follow the lattice rows, 45 deg off the perpendicular to the load (analysis.md, the aa_probe example), so the orientation moves the angles",
        },
        Choice {
            name: "holes",
            value: format!(
                "diameter {} mm, centres on the loaded diagonal {} mm from both edges at their corner: ({c}, {c}) mm and ({d}, {d}) mm",
                HOLE_DIAMETER * 1e3,
                HOLE_OFFSET * 1e3,
                c = HOLE_OFFSET * 1e3,
                d = (WIDTH - HOLE_OFFSET) * 1e3
            ),
            why: "Fig. 15 missing and the 2009 paper's drawing not found by search; with these the FEM gives K_I = 0 (pure mode II) at beta = 62.5 deg, the paper's largest angle, as the DLSP is designed to",
        },
        Choice {
            name: "pins",
            value: format!("every particle inside a hole driven rigidly, both components, -/+ {} mm/step along e_L (lower-left / upper-right); no other support", RATE * 1e3),
            why: "'velocity on the lattices confined to the two holes'; the rigid bonded pin is also the FEM reference's load",
        },
        Choice {
            name: "crack angle",
            value: "beta measured from the unloaded diagonal (the normal to e_L) towards e_L; crack direction angle -45 deg + beta from +x, a zero-width segment through the centre, 2a = 45 mm".into(),
            why: "Ayatollahi and Aliha's convention: beta = 0 is pure mode I; the mirror image (-beta) is the same specimen",
        },
        Choice {
            name: "unbreakable pin zones",
            value: format!("bonds with an end within {} mm of a hole centre never break", PROTECT_RADIUS * 1e3),
            why: "the lattice's strength at the pin (set by Gc and the spacing, tens of MPa) is below PMMA's (~70 MPa): without it the quick lattice tore both corners off at 1.57 kN before any crack growth (measured); the experiment's specimens break from the crack",
        },
        Choice {
            name: "compression",
            value: "compressed bonds never break (Compression::Holds, the library default)".into(),
            why: "the model notes' open question; the mixed-mode crack faces (beta > 0) press on each other where K_I is small, and crushing of PMMA there is not what the experiment shows",
        },
        Choice {
            name: "fracture energy across resolutions",
            value: format!("Gc = {FRACTURE_ENERGY} J/m^2 fixed, w0 = Gc / (48 R^3 h) at each spacing; K_Ic = sqrt(Gc E) = {:.3} MPa sqrt(m)", toughness() * 1e-6),
            why: "fidelity changes the resolution, not the material",
        },
        Choice {
            name: "elastic preload",
            value: format!("the run starts from the relaxed elastic state at {PRELOAD_FRACTION} of the pin displacement at which the first bond reaches w0 (unit-load solution scaled)"),
            why: "below the first break the lattice is linear: the start state is exact, and ~10^5 elastic steps at the paper's rate are skipped",
        },
        Choice {
            name: "stop",
            value: format!("separation, or the reaction below {DROP_FRACTION} of its peak after bonds broke"),
            why: "the plate is then cut through",
        },
        Choice {
            name: "crack from damage",
            value: format!("particles with D > {DAMAGE_THRESHOLD}, traced from each pre-crack tip (nlbm-verify crack_trace); pin zones excluded"),
            why: "as the SEN plate",
        },
    ]
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // a failed unwrap is a failed test
    use super::*;

    /// The turned plate by its four half-planes and by the row boxes of
    /// the construction before them ([`Placement::outside_rows`]): the
    /// same particles (positions bit for bit, in the same order), bonds,
    /// pins, pin zones and pre-crack, at every fidelity's size and crack
    /// angle. The harness's long runs were made with the row boxes; they
    /// stay valid only if nothing differs.
    #[test]
    fn the_half_planes_cut_the_same_plate_as_the_row_boxes() {
        for f in [Fidelity::Quick, Fidelity::Standard, Fidelity::Paper] {
            for beta in BETAS_DEG {
                let p = AaScene {
                    orientation: Orientation::LoadOnAxis,
                    ..AaScene::at(f, beta)
                };
                let new = p.scene().unwrap();
                assert_eq!(new.remove.len(), 4, "one half-plane per edge");
                let mut old = new.clone();
                old.remove = p.placement().outside_rows();
                let (a, b) = (new.specimen::<2>().unwrap(), old.specimen::<2>().unwrap());
                let (la, lb) = (&a.model.lattice, &b.model.lattice);
                let at = |l: &Lattice<2>| (0..l.len()).map(|i| l.position(i)).collect::<Vec<_>>();
                let what = format!("{} cells, beta {beta}", p.cells);
                assert_eq!(la.len(), lb.len(), "{what}: particle count");
                assert!(at(la) == at(lb), "{what}: positions");
                assert_eq!(la.bonds(), lb.bonds(), "{what}: bonds");
                assert_eq!(
                    a.state.bonds.intact(),
                    b.state.bonds.intact(),
                    "{what}: pre-crack"
                );
                assert_eq!(a.crack_bonds, b.crack_bonds, "{what}: crack bonds");
                assert_eq!(
                    a.state.bonds.unbreakable(),
                    b.state.bonds.unbreakable(),
                    "{what}: pin zones"
                );
                assert_eq!(a.bc.prescribed(), b.bc.prescribed(), "{what}: pins");
                assert_eq!(p.pins(la), p.pins(lb), "{what}: pin particles");
            }
        }
    }

    /// The half-planes as a person would type them: normals of +-1, the
    /// points on the plate's corners.
    #[test]
    fn the_half_planes_are_the_plate_edges() {
        let p = AaScene {
            orientation: Orientation::LoadOnAxis,
            ..AaScene::at(Fidelity::Quick, 0.0)
        };
        let place = p.placement();
        let h = 0.5 * place.box_cells as f64 * p.spacing();
        let d = WIDTH * std::f64::consts::FRAC_1_SQRT_2;
        // bottom, right, top and left corner of the diamond; the edges
        // from each counter-clockwise and their outward normals
        let want = [
            ([h, h - d], [1.0, -1.0]),
            ([h + d, h], [1.0, 1.0]),
            ([h, h + d], [-1.0, 1.0]),
            ([h - d, h], [-1.0, -1.0]),
        ];
        for (s, (point, normal)) in place.outside().iter().zip(want) {
            let ShapeDef::HalfSpace {
                point: x,
                normal: n,
            } = s
            else {
                panic!("{s:?} is not a half-plane");
            };
            assert_eq!(n, &normal.to_vec());
            // the corners to round-off of the turn (1e-15 m)
            assert!(
                (x[0] - point[0]).abs() < 1e-15 && (x[1] - point[1]).abs() < 1e-15,
                "{x:?} vs {point:?}"
            );
        }
        assert!(Placement::new(Orientation::EdgesOnAxes, 40, p.spacing())
            .outside()
            .is_empty());
    }
}
