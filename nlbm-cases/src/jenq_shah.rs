//! The Jenq-Shah beam of the paper's Section 3.3 (Figs. 13, 14): a 3D
//! concrete beam with an offset edge notch in three-point bending, loaded by
//! a prescribed displacement at the top until it breaks.
//!
//! The paper gives the beam `L x B x H = 304.8 x 28.6 x 70.2 mm` (length x
//! thickness x depth), a notch 35.1 mm deep, E = 30 GPa, nu = 0.2,
//! rho = 3000 kg/m^3, `Gc = 20.7368 J/m^2`, a 202 x 20 x 48 lattice and
//! 1e-5 mm/step on the upper edge along -z; it reports a failure angle of
//! 28 degrees. Fig. 13 (the geometry) is missing from the text: the support
//! span, the load position and the notch offset are chosen here (each
//! constant says why) and listed by [`choices`].
//!
//! Coordinates: `x` along the length, `y` across the thickness, `z` up the
//! depth; the body spans `[0, nx a] x [0, ny a] x [0, H]` with particles at
//! cell centres. The notch enters from the bottom face `z = 0`, on the `-x`
//! side of the load line; the supports are line supports along `y` on the
//! bottom face, the load a line along `y` on the top face.

use crate::error::{invalid, positive_rate};
use crate::scene::{
    typed, BoundaryDef, CrackDef, LatticeDef, LoadingDef, MaterialDef, Scene, SelectDef,
};
use crate::{Choice, Error, Fidelity, Specimen};
use nlbm_core::material::critical_bond_energy;
use nlbm_core::prelude::*;

/// Beam length `L` [m] (the paper's 304.8 mm, 12 in).
pub const LENGTH: f64 = 0.3048;
/// Beam thickness `B` [m] (y; the paper's 28.6 mm).
pub const THICKNESS: f64 = 0.0286;
/// Beam depth `H` [m] (z; the paper's 70.2 mm).
pub const DEPTH: f64 = 0.0702;
/// Notch depth `a0` [m] (the paper's 35.1 mm, `a0 / H = 1/2`).
pub const NOTCH_DEPTH: f64 = 0.0351;
/// Young's modulus [Pa].
pub const YOUNGS_MODULUS: f64 = 30e9;
/// Poisson's ratio [-].
pub const POISSON_RATIO: f64 = 0.2;
/// Density [kg/m^3].
pub const DENSITY: f64 = 3000.0;
/// Critical energy release rate `Gc` [J/m^2], held fixed at every
/// resolution (`w0 = Gc / (160 R^4)`, Eq. 24).
pub const FRACTURE_ENERGY: f64 = 20.7368;
/// Displacement per step of the loaded line [m/step] (the paper's
/// 1e-5 mm/step), along -z.
pub const RATE: f64 = 1e-8;
/// The paper's lattice (202 x 20 x 48 cells over 304.8 x 28.6 x 70.2 mm:
/// 1.51, 1.43 and 1.46 mm, not cubic).
pub const PAPER_CELLS: [usize; 3] = [202, 20, 48];
/// Support span `S` [m]: 254 mm (10 in), the supports 25.4 mm inside each
/// end of the 12 in (304.8 mm) beam. Fig. 13 is missing; a 10 in span under
/// a 12 in beam is the offset-notch beam series of Jenq and Shah (1988) and
/// John and Shah (1990) as we recall it. The search tool could not confirm
/// it (no copy of either paper was found): an unverified choice.
pub const SPAN: f64 = 0.254;
/// Load line position [m]: midspan, the centre of the beam (three-point
/// bending with the load above the span's middle, model notes
/// "Jenq-Shah"). Built at the particle column nearest to it.
pub const LOAD_X: f64 = 0.5 * LENGTH;
/// Distance of the notch from the load line, towards -x [m]: 25.4 mm
/// (1 in, `gamma = offset / (S/2) = 0.2`). Not in the text and not
/// confirmed by the search tool for the 1988 series; the sensitivity study
/// runs [`OFFSET_SENSITIVITY`] beside it. Built on the cell boundary nearest
/// to it ([`BeamScene::offset`]).
pub const NOTCH_OFFSET: f64 = 0.0254;
/// Notch offsets of the sensitivity study [m]: 0.5, 1 and 2 in
/// (`gamma` = 0.1, 0.2, 0.4).
pub const OFFSET_SENSITIVITY: [f64; 3] = [0.0127, 0.0254, 0.0508];
/// Stop when, after bonds broke, the reaction falls below this fraction of
/// its peak [-]: the two halves then turn about the supports as a
/// mechanism (in three-point bending no separation is ever detected: each
/// half keeps a support and a share of the load line).
pub const DROP_FRACTION: f64 = 0.05;
/// Damage threshold of a cracked particle [-]. A particle beside a plane
/// crack between two lattice planes has 5 of its 18 bonds cut (1 axis bond
/// and 4 face diagonals: `D = 5/18 = 0.28`); one that lost one to three
/// diagonals has `D <= 3/18 = 0.17`. `0.2` keeps the first and drops the
/// second.
pub const DAMAGE_THRESHOLD: f64 = 0.2;
/// Depth below the top face kept out of the crack path [m]: `H / 8`
/// (8.8 mm; whole layers, at least one: 2 at 12 cells over the depth, 3 at
/// 24, 6 at 48). Damage there is the load line indenting the beam and the
/// compressed zone under it, not the crack from the notch; it is counted on
/// its own ([`BeamPath::load_zone_damaged`]).
pub const LOAD_ZONE_DEPTH: f64 = DEPTH / 8.0;

/// Particle layers of the load zone at spacing `a` [m]: `ceil(LOAD_ZONE_DEPTH / a)`.
pub fn load_zone_layers(a: f64) -> usize {
    ((LOAD_ZONE_DEPTH / a - 1e-9).ceil() as usize).max(1)
}
/// Path points (layers above the tip) of the initiation angle [-]: the
/// first three spacings of growth.
pub const INITIATION_LAYERS: usize = 3;
/// The failure angle the paper reports [deg] (Section 3.3).
pub const PAPER_FAILURE_ANGLE: f64 = 28.0;

/// Title of the beam's scene file.
pub const TITLE: &str =
    "The Jenq-Shah offset-notch beam in three-point bending (paper Section 3.3)";
/// Increments of a beam run at most [-]: 1 mm of load-line travel at the
/// paper's 1e-5 mm/step; the runs measured stop (reaction below 5 % of
/// the peak) after 0.1-0.2 mm.
pub const MAX_INCREMENTS: usize = 100_000;
/// History row every N increments [-]: the stored energy of a row costs a
/// pass over the lattice, and 10 increments (1e-4 mm at the paper's rate)
/// resolve the load-displacement curve finely enough.
pub const RECORD_EVERY: usize = 10;

/// Cells over the depth at each fidelity (the paper's 48 at paper
/// fidelity); the cubic spacing is `H / cells_z`.
pub fn cells_z(fidelity: Fidelity) -> usize {
    match fidelity {
        Fidelity::Quick => 12,
        Fidelity::Standard => 24,
        Fidelity::Paper => PAPER_CELLS[2],
    }
}

/// Plane-strain toughness `K_Ic = sqrt(Gc E / (1 - nu^2))` [Pa sqrt(m)]
/// (0.81 MPa sqrt(m)).
pub fn toughness() -> f64 {
    (FRACTURE_ENERGY * YOUNGS_MODULUS / (1.0 - POISSON_RATIO * POISSON_RATIO)).sqrt()
}

/// One beam run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamScene {
    /// Cells over the depth (even, >= 4); the spacing is `H / cells_z`.
    pub cells_z: usize,
    /// Displacement per step of the load line [m/step].
    pub rate: f64,
    /// Distance of the notch from the load line asked for [m] (towards -x).
    pub offset: f64,
}

impl BeamScene {
    /// The paper's scene at a fidelity.
    pub fn at(fidelity: Fidelity) -> Self {
        Self {
            cells_z: cells_z(fidelity),
            rate: RATE,
            offset: NOTCH_OFFSET,
        }
    }

    /// Lattice spacing `2R = H / cells_z` [m]: the depth carries the notch
    /// (exactly half of it) and the crack path, so it is resolved exactly.
    pub fn spacing(&self) -> f64 {
        DEPTH / self.cells_z as f64
    }

    /// Cells `[x, y, z]`: `cells_z` over the depth; along the length the
    /// odd count nearest to `L / 2R` (odd, so that a particle column lies
    /// on the middle of the beam), across the thickness the nearest count
    /// to `B / 2R` (at least 1). At the paper's 48 cells over the depth:
    /// 209 x 20 x 48 cells of 1.4625 mm, a 305.7 x 29.3 x 70.2 mm body.
    pub fn cells(&self) -> [usize; 3] {
        let a = self.spacing();
        let nx = (LENGTH / a - 1.0) / 2.0;
        let nx = 2 * (nx.round() as usize) + 1;
        let ny = ((THICKNESS / a).round() as usize).max(1);
        [nx, ny, self.cells_z]
    }

    /// Load line `x` [m]: the middle particle column.
    pub fn load_x(&self) -> f64 {
        let nx = self.cells()[0];
        typed((nx / 2) as f64 * self.spacing() + 0.5 * self.spacing())
    }

    /// Notch offset as built [m]: the asked offset rounded so that the notch
    /// plane lies on a cell boundary (`(k + 1/2)` spacings from the load
    /// column).
    pub fn built_offset(&self) -> f64 {
        let a = self.spacing();
        ((self.offset / a - 0.5).round() + 0.5) * a
    }

    /// Support lines `x` [m]: the particle columns nearest to the load
    /// line -/+ S/2.
    pub fn supports_x(&self) -> [f64; 2] {
        let a = self.spacing();
        let load_x = self.load_x();
        // a support at the particle column nearest to load_x -/+ S/2
        let column = |x: f64| typed(((x / a - 0.5).round() + 0.5) * a);
        [column(load_x - 0.5 * SPAN), column(load_x + 0.5 * SPAN)]
    }

    /// Body width across the thickness `ny 2R` [m].
    pub fn width(&self) -> f64 {
        self.cells()[1] as f64 * self.spacing()
    }

    /// Notch plane `x` [m] (a cell boundary): [`BeamScene::built_offset`]
    /// from the load line towards -x.
    pub fn notch_x(&self) -> f64 {
        typed(self.load_x() - self.built_offset())
    }

    /// A line of particles along `y` at `x` [m] in the particle layer at
    /// height `z` [m] (a box a quarter spacing either side in x and z,
    /// beyond the body in y): a support or the load line.
    pub fn line(&self, x: f64, z: f64) -> SelectDef {
        let a = self.spacing();
        let width = self.width();
        SelectDef::Box {
            min: [x - 0.25 * a, -a, z - 0.25 * a].map(typed).to_vec(),
            max: [x + 0.25 * a, width + a, z + 0.25 * a].map(typed).to_vec(),
        }
    }

    /// Critical bond energy `w0` [J/m^6] at this spacing (Eq. 24).
    ///
    /// # Errors
    /// As [`critical_bond_energy`].
    pub fn critical_energy(&self) -> Result<f64, Error> {
        Ok(
            critical_bond_energy::<3>(FRACTURE_ENERGY, Section::Solid, self.spacing())
                .map_err(nlbm_core::error::Error::from)?,
        )
    }

    /// The beam as a scene (what `nlbm run` reads; `nlbm case
    /// jenq-shah-beam` writes it): lattice, material, notch, supports, load
    /// line.
    ///
    /// Supports (bottom particle layer, the particle column nearest to
    /// `LOAD_X -/+ S/2`, every particle across the thickness): `u_z = 0`
    /// on both lines, `u_x = 0` on the left one (a pin line; the right is
    /// a roller), and `u_y = 0` on the left line's particle nearest to
    /// mid-thickness (against the rigid translation along y). Load: `u_z =
    /// -rate n` after `n` steps on the top particle layer of the load
    /// column, `u_x`, `u_y` free; the paper's scheme, one ADR step per
    /// increment. The notch: a zero-width pre-crack, the plane `x =`
    /// [`BeamScene::notch_x`] (a cell boundary) from below the bottom face
    /// to `z = NOTCH_DEPTH` (a cell boundary), through the whole thickness
    /// and beyond: every bond crossing it starts broken.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `cells_z` is odd or below 4, the offset puts
    /// the notch outside the span or closer than one spacing to the load
    /// column, or the rate is not a positive finite number.
    pub fn scene(&self) -> Result<Scene, Error> {
        if self.cells_z < 4 || self.cells_z % 2 != 0 {
            return Err(invalid(
                "cells_z",
                self.cells_z as f64,
                "must be even and >= 4 (the notch tip, at half the depth, must fall on a cell boundary)",
            ));
        }
        positive_rate(self.rate)?;
        let a = self.spacing();
        if !(self.offset.is_finite() && self.offset >= 0.5 * a && self.offset < 0.5 * SPAN - a) {
            return Err(invalid(
                "offset",
                self.offset,
                "must lie between half a spacing and S/2 less one spacing [m] (the notch between the load line and the support)",
            ));
        }
        let mut s = Scene::new(
            "<jenq-shah-beam>",
            LatticeDef {
                dim: 3,
                spacing: a,
                counts: self.cells().to_vec(),
                origin: vec![0.0; 3],
                section: Section::Solid,
                bonds: BondModel::Nlbm,
                surface: None,
            },
            MaterialDef::brittle(YOUNGS_MODULUS, POISSON_RATIO, DENSITY, FRACTURE_ENERGY),
        );
        s.comment(
            "lattice",
            "x along the length, y across the thickness, z up the depth",
        );
        let width = self.width();
        s.cracks.push(CrackDef::Parallelogram {
            corner: [self.notch_x(), -width, -DEPTH].map(typed).to_vec(),
            edge_a: vec![0.0, typed(3.0 * width), 0.0],
            edge_b: vec![0.0, 0.0, typed(DEPTH + NOTCH_DEPTH)],
        });
        s.comment(
            "crack[0]",
            format!(
                "the notch: a zero-width pre-crack, the plane x = {} m from below the bottom face \
                 to z = {NOTCH_DEPTH} m",
                self.notch_x()
            ),
        );
        let [left, right] = self.supports_x();
        let (bottom, top) = (typed(0.5 * a), typed(DEPTH - 0.5 * a));
        s.boundary
            .push(BoundaryDef::fixed(self.line(left, bottom), &[0, 2]));
        s.comment(
            "boundary[0]",
            format!("left support line (pin): u_x = u_z = 0 on the bottom particle layer at x = {left} m"),
        );
        s.boundary
            .push(BoundaryDef::fixed(self.line(right, bottom), &[2]));
        s.comment(
            "boundary[1]",
            format!("right support line (roller): u_z = 0 at x = {right} m"),
        );
        s.boundary.push(BoundaryDef::fixed(
            SelectDef::Nearest([left, 0.5 * width, bottom].map(typed).to_vec()),
            &[1],
        ));
        s.comment(
            "boundary[2]",
            "against the rigid translation along y: one particle of the left line",
        );
        let load_x = self.load_x();
        s.boundary.push(BoundaryDef::driven(
            self.line(load_x, top),
            &[(2, -self.rate)],
        ));
        s.comment(
            "boundary[3]",
            format!("the load line: the top particle layer at x = {load_x} m pushed down"),
        );
        s.solver = AdrParams::default();
        s.loading = Some(LoadingDef {
            drop_fraction: DROP_FRACTION,
            record_every: RECORD_EVERY,
            preload_fraction: None,
            ..LoadingDef::new(Scheme::StepPerIncrement, MAX_INCREMENTS)
        });
        Ok(s)
    }

    /// The beam as the harness gates it: [`BeamScene::scene`] loaded
    /// rate-free ([`Scheme::Events`]: one static solve per event, the event
    /// solver's `[solver]`) with the same increments (the event limit),
    /// stop fraction and records. `nlbm case jenq-shah-beam` runs it and
    /// `nlbm-cases/scenes/jenq-shah-beam.toml` is it written; the paper's scheme
    /// is [`BeamScene::scene`].
    ///
    /// # Errors
    /// As [`BeamScene::scene`].
    pub fn rate_free(&self) -> Result<Scene, Error> {
        Ok(self.scene()?.into_rate_free("jenq-shah-beam"))
    }

    /// Builds the beam ([`BeamScene::scene`]), undeformed.
    ///
    /// # Errors
    /// As [`BeamScene::scene`].
    pub fn build(&self) -> Result<Specimen<3>, Error> {
        Ok(self.scene()?.specimen::<3>()?)
    }
}

/// Values the paper leaves open, as chosen for the beam.
pub fn choices() -> Vec<Choice> {
    vec![
        Choice {
            name: "cubic lattice",
            value: format!(
                "2R = H / cells_z (the depth resolved exactly: 48 cells give 2R = {:.4} mm), odd cells along the length nearest to L / 2R, cells across the thickness nearest to B / 2R: 209 x 20 x 48 at the paper's 48 over the depth (body 305.7 x 29.3 x 70.2 mm)",
                1e3 * DEPTH / 48.0
            ),
            why: "the paper's 202 x 20 x 48 over 304.8 x 28.6 x 70.2 mm is not cubic (1.51, 1.43, 1.46 mm); the depth carries the notch (half of it) and the crack path, so it keeps its size exactly; the length and thickness change by less than one spacing",
        },
        Choice {
            name: "support span",
            value: format!(
                "S = {} mm (10 in), supports {} mm inside each end; line supports along y on the bottom particle layer at the particle columns nearest to the load line -/+ S/2",
                SPAN * 1e3,
                0.5 * (LENGTH - SPAN) * 1e3
            ),
            why: "Fig. 13 missing; a 10 in span under a 12 in beam is the offset-notch beam series of Jenq and Shah (1988) / John and Shah (1990) as recalled, NOT confirmed by the search tool (no copy of the papers found)",
        },
        Choice {
            name: "supports",
            value: "u_z = 0 on both support lines, u_x = 0 on the left line (pin), right line free in x (roller), u_y = 0 on one particle of the left line (mid-thickness)".into(),
            why: "simply supported three-point bending; the pin and the one u_y pin only remove the rigid motions",
        },
        Choice {
            name: "load",
            value: format!(
                "u_z = -rate x step on the top particle layer of the middle column (a line along y at x = {} mm, the beam's centre), u_x and u_y free there; load P = the reaction of that line",
                LOAD_X * 1e3
            ),
            why: "'velocity on the upper edge, -z' at the span's middle (model notes 'Jenq-Shah'); a line load across the thickness like the test's loading nose",
        },
        Choice {
            name: "notch offset",
            value: format!(
                "notch plane {} mm from the load line towards -x (gamma = offset / (S/2) = {:.2}), built on the nearest cell boundary; sensitivity at {:?} mm",
                NOTCH_OFFSET * 1e3,
                NOTCH_OFFSET / (0.5 * SPAN),
                OFFSET_SENSITIVITY.map(|o| o * 1e3)
            ),
            why: "not in the text; the Jenq-Shah offset values could not be confirmed by the search tool. 1 in is a round value of the imperial series; the sensitivity study shows how the failure angle follows it",
        },
        Choice {
            name: "notch",
            value: format!(
                "zero-width pre-crack (bonds crossing the plane start broken) from the bottom face to z = {} mm through the whole thickness",
                NOTCH_DEPTH * 1e3
            ),
            why: "a sawn notch a few mm wide is below or near one spacing at every fidelity; a removed slot would be 2R wide and change width with the resolution, whereas the pre-crack is exact on the lattice and resolution-independent (as for the SEN plate)",
        },
        Choice {
            name: "fracture energy across resolutions",
            value: format!("Gc = {FRACTURE_ENERGY} J/m^2 fixed, w0 = Gc / (160 R^4) at each spacing (Eq. 24)"),
            why: "the paper gives Gc; fidelity changes the resolution, not the material",
        },
        Choice {
            name: "stop",
            value: format!("the reaction below {DROP_FRACTION} of its peak after bonds broke"),
            why: "the cracked beam is a mechanism of two halves; no separation is detected in three-point bending (each half keeps a support and part of the load line)",
        },
        Choice {
            name: "crack from damage",
            value: format!(
                "particles with D > {DAMAGE_THRESHOLD}, thickness-averaged: per particle layer above the notch tip (along z), the mean x of its damaged particles; the top H/8 = {:.1} mm (load zone, whole layers) excluded", LOAD_ZONE_DEPTH * 1e3
            ),
            why: "a particle beside a plane crack has D = 5/18, one that lost one to three diagonals D <= 3/18",
        },
        Choice {
            name: "failure angle",
            value: "beta = angle between the vertical and the straight line from the notch tip to the highest point of the continuous crack path (its last layer below the load zone), positive towards the load line".into(),
            why: "Section 3.3: the crack runs 'from the tip of the pre-existing flaw ... to the middle of the beam' and the failure angle is 28 deg; the figure is missing, so the angle is read as the chord of that path from the vertical notch",
        },
        Choice {
            name: "compression",
            value: "compressed bonds never break (Compression::Holds, the library default)".into(),
            why: "the model notes' open question; it keeps the supports and the load line from crushing their neighbours",
        },
    ]
}

/// The crack path of the beam, read from a damage field.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamPath {
    /// Lattice spacing [m].
    pub spacing: f64,
    /// Notch tip `(x, z)` [m].
    pub tip: [f64; 2],
    /// Load line `x` [m].
    pub load_x: f64,
    /// Path points `(z, mean x of the damaged particles)` [m], one per layer
    /// above the tip holding a damaged particle (outside the load zone), in
    /// increasing z.
    pub points: Vec<[f64; 2]>,
    /// Layers above the tip, counted from it, with damage in every layer up
    /// to and including them [-].
    pub continuous_layers: usize,
    /// Layers from the tip to the bottom of the load zone [-].
    pub ligament_layers: usize,
    /// Damaged particles in the load zone ([`load_zone_layers`]) [-].
    pub load_zone_damaged: usize,
}

impl BeamPath {
    /// Reads the path from `damage` of the beam's particles (threshold
    /// [`DAMAGE_THRESHOLD`]) for a notch at `notch_x` [m] and a load line at
    /// `load_x` [m].
    pub fn measure(lattice: &Lattice<3>, damage: &[f64], notch_x: f64, load_x: f64) -> Self {
        let a = lattice.spacing();
        let nz = lattice.counts()[2];
        let tip_layer = (NOTCH_DEPTH / a).round() as usize;
        let zone = load_zone_layers(a);
        let in_load_zone = |g: &[usize; 3]| g[2] + zone >= nz;
        let load_zone_damaged = damage
            .iter()
            .enumerate()
            .filter(|&(i, &d)| d > DAMAGE_THRESHOLD && in_load_zone(&lattice.grid(i)))
            .count();
        let t = crate::path::trace(
            lattice,
            damage,
            DAMAGE_THRESHOLD,
            2,
            0,
            tip_layer,
            in_load_zone,
        );
        Self {
            spacing: a,
            tip: [notch_x, NOTCH_DEPTH],
            load_x,
            points: t.points,
            continuous_layers: t.continuous,
            ligament_layers: t.layers.saturating_sub(zone),
            load_zone_damaged,
        }
    }

    /// The continuous part of the path.
    fn continuous(&self) -> &[[f64; 2]] {
        &self.points[..self.continuous_layers.min(self.points.len())]
    }

    /// The continuous path as a polyline `(x, z)` [m] from the notch tip
    /// (the tip first), the frame of a 2D section's path.
    pub fn polyline(&self) -> Vec<[f64; 2]> {
        std::iter::once(self.tip)
            .chain(self.continuous().iter().map(|p| [p[1], p[0]]))
            .collect()
    }

    /// Failure angle [deg]: between the vertical and the chord from the
    /// notch tip to the highest point of the continuous path, positive
    /// towards the load line (+x); NaN without a path.
    pub fn failure_angle(&self) -> f64 {
        match self.continuous().last() {
            Some(p) => (p[1] - self.tip[0]).atan2(p[0] - self.tip[1]).to_degrees(),
            None => f64::NAN,
        }
    }

    /// Angle [deg] from the vertical of the least-squares line through the
    /// first `layers` points of the continuous path (all when `None`),
    /// positive towards +x; NaN with fewer than two points.
    pub fn fitted_angle(&self, layers: Option<usize>) -> f64 {
        let c = self.continuous();
        let n = layers.unwrap_or(c.len()).min(c.len());
        crate::path::fitted_angle(&c[..n])
    }

    /// Fraction of the ligament (tip to load zone) the crack crosses
    /// continuously [-].
    pub fn ligament_fraction(&self) -> f64 {
        if self.ligament_layers == 0 {
            return 0.0;
        }
        self.continuous_layers as f64 / self.ligament_layers as f64
    }

    /// Length of the continuous path as a polyline from the tip [m].
    pub fn length(&self) -> f64 {
        let mut prev = [self.tip[1], self.tip[0]];
        let mut s = 0.0;
        for p in self.continuous() {
            s += ((p[0] - prev[0]).powi(2) + (p[1] - prev[1]).powi(2)).sqrt();
            prev = *p;
        }
        s
    }

    /// Horizontal distance [m] of the path's highest continuous point from
    /// the load line (negative on the notch side); NaN without a path.
    pub fn miss_distance(&self) -> f64 {
        self.continuous()
            .last()
            .map_or(f64::NAN, |p| p[1] - self.load_x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The notch cuts the bonds a plane crack between two lattice planes
    /// must cut: over `k` cell layers from the bottom face (a free edge) and
    /// `ny` cells across the thickness, 5 bonds per cell face plus the face
    /// diagonals through the tip edge line, less those that would leave the
    /// body.
    #[test]
    fn notch_cuts_the_expected_bonds() {
        let s = BeamScene {
            cells_z: 8,
            rate: RATE,
            offset: NOTCH_OFFSET,
        };
        let b = s.build().unwrap();
        let [_, ny, nz] = s.cells();
        let k = nz / 2;
        // axis bonds through the notch: ny k; xy diagonals: 2 (ny - 1) k;
        // xz diagonals crossing at each z boundary up to and including the
        // tip (the crack is closed): 2 ny per internal boundary of z
        // (k of them, z = a .. k a), the bottom face has none
        let expected = ny * k + 2 * (ny - 1) * k + 2 * ny * k;
        assert_eq!(b.crack_bonds, expected);
        // the load line spans the thickness
        assert_eq!(
            b.bc.prescribed().iter().filter(|p| p.rate != 0.0).count(),
            ny
        );
        // notch a half-odd number of spacings from the load column
        let off = (s.load_x() - s.notch_x()) / s.spacing();
        assert!((off - off.floor() - 0.5).abs() < 1e-9, "{off}");
    }
}
