//! The single-edge-notched (SEN) plate of the paper's Section 3.2 (Figs. 11,
//! 12): a 2D plane-stress plate pulled apart on its upper and lower edges
//! until it breaks.
//!
//! The paper gives E = 69 GPa, rho = 2700 kg/m^3, nu = 0.3, the critical
//! bond energy `w0 = 6.07 mJ/mm^6 = 6.07e15 J/m^6`, a 100 x 300 lattice and
//! a loading of 0.002 mm/step on the upper and lower edges along y. Fig. 11
//! (the geometry) is missing from the text: the spacing, the thickness and
//! the notch are chosen here (each constant says why) and listed by
//! [`choices`].
//!
//! Coordinates: `x` across the width (the notch enters from `x = 0`), `y`
//! along the height (the loading axis); particles at cell centres, the body
//! spans `[0, W] x [0, H]`.

use crate::error::{invalid, positive_rate};
use crate::scene::{
    typed, BoundaryDef, CrackDef, LatticeDef, LoadingDef, MaterialDef, Scene, SelectDef,
};
use crate::{Choice, Error, Fidelity, Specimen};
use nlbm_core::material::critical_bond_energy;
use nlbm_core::prelude::*;
use nlbm_core::solver::loading::loading_adr;

/// Lattice spacing `2R` [m] at the paper's 100 x 300 lattice. The paper
/// does not give it; 1 mm makes the plate 100 mm x 300 mm and, with
/// [`THICKNESS`], gives `Gc = 48 R^3 h w0 = 36.4 kJ/m^2` and
/// `K_Ic = sqrt(Gc E) = 50 MPa sqrt(m)`, the order of an aluminium alloy
/// (the paper's E and rho are aluminium's).
pub const PAPER_SPACING: f64 = 1e-3;
/// Cells across the width at the paper's fidelity.
pub const PAPER_CELLS_X: usize = 100;
/// Plate width `W` [m] (x, 100 cells of [`PAPER_SPACING`]).
pub const WIDTH: f64 = PAPER_CELLS_X as f64 * PAPER_SPACING;
/// Plate height [m] (y, 300 cells): `H / W = 3`.
pub const HEIGHT: f64 = 3.0 * WIDTH;
/// Plate thickness `h` [m]. The paper does not give it; 1 mm, one lattice
/// spacing at the paper's resolution. It scales `Gc` (Eq. 24) and the
/// reaction, not the strain field (plane stress).
pub const THICKNESS: f64 = 1e-3;
/// Young's modulus [Pa].
pub const YOUNGS_MODULUS: f64 = 69e9;
/// Poisson's ratio [-].
pub const POISSON_RATIO: f64 = 0.3;
/// Density [kg/m^3].
pub const DENSITY: f64 = 2700.0;
/// Critical bond energy of the paper [J/m^6] (6.07 mJ/mm^6), taken as
/// given at the paper's spacing [`PAPER_SPACING`].
pub const PAPER_W0: f64 = 6.07e15;
/// Notch length `a` [m]: `a / W = 1/2`. Not in the text; half the width is
/// a common SEN geometry, keeps the crack tip far from both grips (150 mm)
/// and the free edge (50 mm), and lies inside the range of the `F(a/W)`
/// fit. With an even number of cells across the width the tip falls on a
/// cell boundary at every fidelity.
pub const NOTCH_LENGTH: f64 = 0.5 * WIDTH;
/// Displacement per step of each loaded edge [m/step] (0.002 mm/step, the
/// paper's "velocity"): the upper edge moves `+y`, the lower `-y`.
pub const RATE: f64 = 2e-6;
/// Stop when, after bonds broke, the reaction falls below this fraction of
/// its peak [-]. 5 %: the ligament is then cut through to its last few
/// bonds (a smaller fraction only waits on the last bonds of the free edge,
/// a larger one may stop while a real ligament still holds).
pub const DROP_FRACTION: f64 = 0.05;
/// Damage threshold of a cracked particle [-]. A particle beside a straight
/// crack between two rows has 3 of its 8 bonds cut (`D = 3/8`); one that
/// only lost a diagonal has `D = 1/8`. `0.3` keeps the first and drops the
/// second.
pub const DAMAGE_THRESHOLD: f64 = 0.3;

/// Particle rows at each loaded edge kept out of the crack path [-]: damage
/// there is the grips tearing off (the loaded row driven ahead of its
/// neighbours), not the crack from the notch; it is counted on its own
/// ([`CrackPath::grip_damaged`]).
pub const GRIP_ROWS: usize = 3;

/// Path points (particle columns ahead of the tip) of the initiation
/// angle [-]: the first three spacings of growth, few enough to see a kink
/// before the crack turns, more than one column so that a single
/// staggered column does not set the angle alone.
pub const INITIATION_COLUMNS: usize = 3;

/// Fracture energy `Gc` [J/m^2] of the plate, from the paper's `w0` at the
/// paper's spacing (Eq. 24 inverted: `Gc = 48 R^3 h w0`). It is held fixed
/// at every fidelity; `w0` follows the spacing through Eq. 24.
pub fn fracture_energy() -> f64 {
    let r = PAPER_SPACING / 2.0;
    // 36420 J/m^2 as a person types it (the product carries noise in its
    // last digit)
    typed(48.0 * r.powi(3) * THICKNESS * PAPER_W0)
}

/// Plane-stress fracture toughness `K_Ic = sqrt(Gc E)` [Pa sqrt(m)].
pub fn toughness() -> f64 {
    (fracture_energy() * YOUNGS_MODULUS).sqrt()
}

/// Geometry factor of an edge crack in a strip under remote uniform
/// tension, `x = a / W` (Tada; model notes "Benchmarks").
pub fn geometry_factor(x: f64) -> f64 {
    1.122 - 0.231 * x + 10.55 * x.powi(2) - 21.71 * x.powi(3) + 30.382 * x.powi(4)
}

/// LEFM failure stress `sigma_c = K_Ic / (sqrt(pi a) F(a/W))` [Pa] of a
/// notch of length `a` [m].
pub fn lefm_failure_stress(a: f64) -> f64 {
    toughness() / ((std::f64::consts::PI * a).sqrt() * geometry_factor(a / WIDTH))
}

/// Cells across the width at each fidelity (the height has three times as
/// many). Even counts put the notch tip and the notch line on cell
/// boundaries.
pub fn cells_x(fidelity: Fidelity) -> usize {
    match fidelity {
        Fidelity::Quick => 24,
        Fidelity::Standard => 50,
        Fidelity::Paper => PAPER_CELLS_X,
    }
}

/// Title of the SEN plate's scene file.
pub const TITLE: &str = "The single-edge-notched plate (paper Section 3.2)";
/// Increments of a SEN plate run at most [-]: a run stops long before on
/// separation or the post-peak drop (at 0.0002 mm/step the slowest run of
/// the harness's table needs about 10^4).
pub const MAX_INCREMENTS: usize = 400_000;
/// ADR tolerance of the SEN plate [-]: the scaled residual of the loading
/// driver (force over the peak reaction); 1e-5 keeps the reaction of the
/// quasi-static scheme to about 1e-5 of its peak (the step-per-increment
/// scheme does not stop on it).
pub const TOLERANCE: f64 = 1e-5;
/// ADR step limit of one relaxation [-].
pub const MAX_STEPS: usize = 200_000;

/// One SEN plate run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SenScene {
    /// Cells across the width (even, >= 4); `3 cells_x` along the height.
    pub cells_x: usize,
    /// Displacement per step of each loaded edge [m/step].
    pub rate: f64,
    /// Notch length [m] asked for; the built notch ends on the nearest cell
    /// boundary ([`SenScene::notch_length`]).
    pub notch: f64,
}

impl SenScene {
    /// The paper's scene at a fidelity.
    pub fn at(fidelity: Fidelity) -> Self {
        Self {
            cells_x: cells_x(fidelity),
            rate: RATE,
            notch: NOTCH_LENGTH,
        }
    }

    /// The notch length as built [m]: [`SenScene::notch`] rounded to a whole
    /// number of cells, so that the tip lies on a cell boundary.
    pub fn notch_length(&self) -> f64 {
        typed((self.notch / self.spacing()).round() * self.spacing())
    }

    /// Lattice spacing `2R` [m].
    pub fn spacing(&self) -> f64 {
        WIDTH / self.cells_x as f64
    }

    /// Cells along the height.
    pub fn cells_y(&self) -> usize {
        3 * self.cells_x
    }

    /// Critical bond energy `w0` [J/m^6] at this spacing (Eq. 24 with the
    /// fixed [`fracture_energy`]; the paper's 6.07e15 at 1 mm).
    ///
    /// # Errors
    /// As [`critical_bond_energy`].
    pub fn critical_energy(&self) -> Result<f64, Error> {
        Ok(critical_bond_energy::<2>(
            fracture_energy(),
            Section::PlaneStress {
                thickness: THICKNESS,
            },
            self.spacing(),
        )
        .map_err(nlbm_core::error::Error::from)?)
    }

    /// The plate as a scene (what `nlbm run` reads; `nlbm case sen-plate`
    /// writes it): lattice, material, notch, grips. The notch is a
    /// zero-width pre-crack segment on the mid-height line `y = H/2` (a
    /// cell boundary), from outside the left edge to `x =`
    /// [`SenScene::notch_length`]: every bond crossing it starts broken.
    ///
    /// Loading: `u_y = -rate n` on the lower particle row and `+rate n` on
    /// the upper one after `n` steps, `u_x` free on both rows (grips that
    /// slide sideways), and one pin `u_x = 0` at the lower right corner
    /// against the rigid translation in x; the paper's scheme, one ADR step
    /// per increment.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `cells_x` is odd or below 4, the notch does
    /// not round to between one cell and the width less one, or the rate is
    /// not a positive finite number.
    pub fn scene(&self) -> Result<Scene, Error> {
        if self.cells_x < 4 || self.cells_x % 2 != 0 {
            return Err(invalid(
                "cells_x",
                self.cells_x as f64,
                "must be even and >= 4 (the notch tip must fall on a cell boundary)",
            ));
        }
        let cells = (self.notch / self.spacing()).round();
        if !(cells >= 1.0 && cells < self.cells_x as f64) {
            return Err(invalid(
                "notch",
                self.notch,
                "must round to between 1 cell and the width less one cell [m]",
            ));
        }
        positive_rate(self.rate)?;
        let mut s = Scene::new(
            "<sen-plate>",
            LatticeDef {
                dim: 2,
                spacing: self.spacing(),
                counts: vec![self.cells_x, self.cells_y()],
                origin: vec![0.0, 0.0],
                section: Section::PlaneStress {
                    thickness: THICKNESS,
                },
                bonds: BondModel::Nlbm,
                surface: None,
            },
            MaterialDef::brittle(YOUNGS_MODULUS, POISSON_RATIO, DENSITY, fracture_energy()),
        );
        let mid = typed(0.5 * HEIGHT);
        s.cracks.push(CrackDef::Segment {
            start: vec![-WIDTH, mid],
            end: vec![self.notch_length(), mid],
        });
        s.comment(
            "crack[0]",
            "the notch: a zero-width pre-crack on the mid-height line",
        );
        for (max, sign) in [(false, -1.0), (true, 1.0)] {
            s.boundary.push(BoundaryDef::driven(
                SelectDef::Face { axis: 1, max },
                &[(1, sign * self.rate)],
            ));
        }
        s.comment(
            "boundary[0]",
            "grips: the lower and upper particle rows pulled apart along y",
        );
        s.boundary.push(BoundaryDef::fixed(
            SelectDef::Nearest(vec![WIDTH, 0.0]),
            &[0],
        ));
        s.comment("boundary[2]", "one pin against the rigid translation in x");
        s.solver = AdrParams {
            tolerance: TOLERANCE,
            max_steps: MAX_STEPS,
            ..loading_adr()
        };
        s.loading = Some(LoadingDef {
            drop_fraction: DROP_FRACTION,
            record_every: 1,
            preload_fraction: None,
            ..LoadingDef::new(Scheme::StepPerIncrement, MAX_INCREMENTS)
        });
        Ok(s)
    }

    /// The plate as the harness gates it: [`SenScene::scene`] loaded
    /// rate-free ([`Scheme::Events`]: one static solve per event, the event
    /// solver's `[solver]`) with the same increments (the event limit),
    /// stop fraction and records. `nlbm case sen-plate` runs it and
    /// `nlbm-cases/scenes/sen-plate.toml` is it written; the paper's scheme
    /// is [`SenScene::scene`].
    ///
    /// # Errors
    /// As [`SenScene::scene`].
    pub fn rate_free(&self) -> Result<Scene, Error> {
        Ok(self.scene()?.into_rate_free("sen-plate"))
    }

    /// Builds the plate ([`SenScene::scene`]): lattice, calibration, notch,
    /// loading, undeformed.
    ///
    /// # Errors
    /// As [`SenScene::scene`].
    pub fn build(&self) -> Result<Specimen<2>, Error> {
        Ok(self.scene()?.specimen::<2>()?)
    }
}

/// Values the paper leaves open, as chosen for the SEN plate.
pub fn choices() -> Vec<Choice> {
    vec![
        Choice {
            name: "spacing and plate size",
            value: format!(
                "2R = {} mm at the paper's 100 x 300 lattice: plate {} mm x {} mm; coarser \
                 lattices keep the plate (2R = W / cells)",
                PAPER_SPACING * 1e3,
                WIDTH * 1e3,
                HEIGHT * 1e3
            ),
            why: "not in the text; with h = 1 mm it gives K_Ic = 50 MPa sqrt(m), an aluminium-like toughness for the paper's aluminium E and rho",
        },
        Choice {
            name: "thickness",
            value: format!("h = {} mm (plane stress)", THICKNESS * 1e3),
            why: "not in the text; one spacing at the paper's lattice; scales Gc and the reaction only",
        },
        Choice {
            name: "fracture energy across resolutions",
            value: format!(
                "Gc = 48 R^3 h w0 = {:.1} J/m^2 from w0 = 6.07e15 J/m^6 at 2R = 1 mm, held fixed; w0 = Gc / (48 R^3 h) at other spacings",
                fracture_energy()
            ),
            why: "fidelity changes the resolution, not the material: a fixed w0 would make Gc scale with R^3",
        },
        Choice {
            name: "notch",
            value: format!(
                "edge pre-crack (zero-width segment, bonds crossing it start broken) from x = 0 at mid-height y = {} mm, length a = {} mm (a/W = 0.5)",
                0.5 * HEIGHT * 1e3,
                NOTCH_LENGTH * 1e3
            ),
            why: "Fig. 11 missing (sensitivity: a/W = 0.25 run beside it, notch_sensitivity.csv); a sharp crack is what the LEFM reference assumes and needs no removed material, whereas a one-cell slot would be 2R wide and change width with the resolution; a/W = 0.5 keeps the tip 150 mm from the grips and 50 mm from the free edge",
        },
        Choice {
            name: "grips",
            value: "u_y = -/+ rate x step on the lower/upper particle rows, u_x free there; one pin u_x = 0 at the lower right corner".into(),
            why: "'velocity on the upper and lower edges in y'; the pin only removes the rigid translation in x. Uniform edge displacement is a fixed-grip loading, not the remote uniform stress of the F(a/W) formula",
        },
        Choice {
            name: "loading scheme",
            value: format!("one ADR step per displacement increment of {} mm per edge (the paper's 'velocity per step')", RATE * 1e3),
            why: "the paper's scheme (model notes 'Solver')",
        },
        Choice {
            name: "stop",
            value: format!("separation of the specimen, or the reaction below {} of its peak after bonds broke", DROP_FRACTION),
            why: "the ligament is then cut to its last bonds",
        },
        Choice {
            name: "crack from damage",
            value: format!("particles with D > {DAMAGE_THRESHOLD}; path = per column ahead of the tip, the mean y of its damaged particles"),
            why: "a particle beside a straight crack has D = 3/8, one that lost a single diagonal D = 1/8",
        },
        Choice {
            name: "compression",
            value: "compressed bonds never break (Compression::Holds, the library default)".into(),
            why: "the model notes' open question; immaterial here (mode I), stated for completeness",
        },
    ]
}

/// The crack path read from a damage field (one value per particle).
#[derive(Debug, Clone, PartialEq)]
pub struct CrackPath {
    /// Lattice spacing [m].
    pub spacing: f64,
    /// Notch length [m] (the tip's x).
    pub notch: f64,
    /// Particle columns of the ligament (ahead of the notch tip) [-].
    pub ligament_columns: usize,
    /// Path points `(x, mean y of the damaged particles)` [m], one per
    /// ligament column holding a damaged particle, in increasing x.
    pub points: Vec<[f64; 2]>,
    /// Ligament columns, counted from the tip, with damage in every column
    /// up to and including them (the crack's continuous extent) [-].
    pub continuous_columns: usize,
    /// Largest `|y - H/2|` of the path points, in spacings [-] (0 for a crack
    /// on the notch line, which lies between two rows).
    pub max_deviation: f64,
    /// Damaged particles in the [`GRIP_ROWS`] rows at either loaded edge
    /// (anywhere across the width) [-].
    pub grip_damaged: usize,
    /// Largest `|y - H/2| - 1/2 spacing` of any damaged particle ahead of
    /// the tip, outside the grip rows, in spacings: how far damage spreads beyond the two rows
    /// beside a straight crack [-].
    pub damage_band: f64,
}

impl CrackPath {
    /// Reads the path from `damage` of the plate's particles (threshold
    /// [`DAMAGE_THRESHOLD`]) for a notch of length `notch` [m].
    pub fn measure(lattice: &Lattice<2>, damage: &[f64], notch: f64) -> Self {
        let a = lattice.spacing();
        let [nx, ny] = lattice.counts();
        let tip_col = (notch / a).round() as usize;
        let mut grip_damaged = 0;
        let mid = 0.5 * HEIGHT;
        let mut band = 0.0f64;
        let in_grip = |g: &[usize; 2]| g[1] < GRIP_ROWS || g[1] + GRIP_ROWS >= ny;
        for (i, &d) in damage.iter().enumerate() {
            let g = lattice.grid(i);
            if d <= DAMAGE_THRESHOLD {
                continue;
            }
            if in_grip(&g) {
                grip_damaged += 1;
            } else if g[0] >= tip_col {
                let y = lattice.position(i)[1];
                band = band.max((y - mid).abs() / a - 0.5);
            }
        }
        // column by column along x from the tip, mean y of the damaged
        // particles outside the grip rows
        let t = crate::path::trace(lattice, damage, DAMAGE_THRESHOLD, 0, 1, tip_col, in_grip);
        let points = t.points;
        let continuous = t.continuous;
        let max_deviation = points
            .iter()
            .map(|p| (p[1] - mid).abs() / a)
            .fold(0.0, f64::max);
        Self {
            notch,
            spacing: a,
            ligament_columns: nx - tip_col,
            points,
            continuous_columns: continuous,
            max_deviation,
            grip_damaged,
            damage_band: band.max(0.0),
        }
    }

    /// Fraction of the ligament the crack crosses continuously from the
    /// tip [-].
    pub fn ligament_fraction(&self) -> f64 {
        self.continuous_columns as f64 / self.ligament_columns as f64
    }

    /// Direction [deg] of the crack over the first `columns` path points
    /// (all when `None`): the slope of the least-squares line `y = c + s x`
    /// through them, as an angle from the notch direction (+x), positive
    /// towards +y; NaN with fewer than two points. The intercept is free,
    /// so a crack running parallel to the notch line one row off reads 0
    /// (its offset is [`CrackPath::max_deviation`]).
    pub fn angle(&self, columns: Option<usize>) -> f64 {
        let n = columns.unwrap_or(self.points.len()).min(self.points.len());
        crate::path::fitted_angle(&self.points[..n])
    }

    /// Length of the continuous crack ahead of the tip [m].
    pub fn length(&self) -> f64 {
        self.continuous_columns as f64 * self.spacing
    }
}
