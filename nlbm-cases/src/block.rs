//! The 3D elastic blocks of the paper's Section 3.1: the Poisson block
//! (Figs. 7, 8) and the block with a hole (Figs. 9, 10).
//!
//! A 2 m x 1 m x 1 m block (`x` along the length), E = 200 GPa,
//! rho = 7850 kg/m^3, pulled by a uniform 200 MPa traction on the `x_max`
//! face. The paper fixes the `x_min` face ([`Support::Clamped`]); for the
//! Poisson's ratio sweep the clamp's lateral restraint would bias the
//! measurement at L/W = 2 (model notes), so that sweep uses
//! [`Support::Roller`].

use crate::scene::{
    BoundaryDef, CrackPathDef, LatticeDef, MaterialDef, Scene, SelectDef, ShapeDef,
};
use crate::solver::Solver;
use crate::{Choice, Error, Fidelity, Specimen};
use nlbm_core::failure::Compression;
use nlbm_core::prelude::*;
use nlbm_core::stability::{self, TangentialForm};

/// Block size [m].
pub const SIZE: [f64; 3] = [2.0, 1.0, 1.0];
/// Young's modulus [Pa].
pub const YOUNGS_MODULUS: f64 = 200e9;
/// Density [kg/m^3].
pub const DENSITY: f64 = 7850.0;
/// Traction on `x_max` [Pa].
pub const TRACTION: f64 = 200e6;
/// Poisson's ratio of the Fig. 8 FEM comparison.
pub const NU_FEM: f64 = 0.15;
/// Title of the Poisson block's scene file.
pub const POISSON_TITLE: &str =
    "The Poisson block (paper Section 3.1, Fig. 8: nu = 0.15, x_min clamped)";
/// Title of the block with a hole's scene file.
pub const HOLE_TITLE: &str = "The block with a square hole (paper Section 3.1, Figs. 9-10)";

/// Poisson's ratio of the block with a hole.
pub const NU_HOLE: f64 = 0.2;
/// Half the side of the hole [m]. Fig. 6b is missing from the paper's text:
/// we take a square through-hole along z, 0.5 m x 0.5 m (half the width),
/// on the block's centre. A square hole whose edges fall on cell boundaries
/// is represented exactly at every spacing of the study (`cells_x` a
/// multiple of 8), so the measured convergence is the model's and not that
/// of a staircase circle: with a cylindrical hole of radius 0.2 m, the area
/// removed by the cell-centre rule swings between 0.88 and 1.03 of the
/// circle's over 20..80 cells along x, and the centre-line error against
/// FEM went 12 %, 3.4 %, 1.7 %, 7.3 % at 20, 24, 30, 40 cells (measured).
pub const HOLE_HALF_SIDE: f64 = 0.25;
/// Centre of the hole [m] (the hole runs along z through the whole block).
pub const HOLE_CENTER: [f64; 3] = [1.0, 0.5, 0.5];
/// Radius [m] of the cylindrical hole of the hole-shape sensitivity study
/// (same centre, along z).
pub const CYLINDER_RADIUS: f64 = 0.2;

/// The determinate pins of [`Support::RollerPinned`]: (point [m], components
/// held). The particles nearest these points are the `x_min` layer's
/// corners at `y = z = 0` and at `y = 1 m, z = 0`.
pub const ROLLER_PINS: [([f64; 3], &[usize]); 2] =
    [([0.0, 0.0, 0.0], &[1, 2]), ([0.0, SIZE[1], 0.0], &[2])];

/// The hole of the block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hole {
    /// The square hole of the convergence study ([`HOLE_HALF_SIDE`]).
    Square,
    /// A cylinder of radius [`CYLINDER_RADIUS`], for the sensitivity study:
    /// the cell-centre rule approximates it by a staircase.
    Cylinder,
}

/// The Poisson's ratios of the sweep (Fig. 7).
pub fn nu_sweep() -> Vec<f64> {
    (0..10).map(|k| 0.05 * k as f64).collect()
}

/// Support of the `x_min` face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    /// `u = 0` on the outermost particle layer (the paper's "fixed").
    Clamped,
    /// `u_x = 0` on the outermost layer only. The remaining rigid motions
    /// (translation in y and z, rotation about x) are left free: the load is
    /// symmetric and does not excite them, relaxation does not move them, and
    /// every measurement made on this support is a displacement gradient.
    Roller,
    /// [`Support::Roller`] with the three rigid motions it leaves held by a
    /// statically determinate set ([`ROLLER_PINS`]): `u_y = u_z = 0` at the
    /// particle nearest the corner `(0, 0, 0)` and `u_z = 0` at the one
    /// nearest `(0, 1, 0)` m. The load (x traction) has no y or z resultant
    /// and no moment about x, so the pins carry no reaction and the
    /// deformation is the roller's (the measured nu agree to 4 digits,
    /// `nlbm-cases/tests/block_solvers.rs` to 1e-6); they make the stiffness
    /// non-singular for a static solve. ADR keeps the plain roller: on the
    /// pinned block at nu = 0.35 and 0.40 it needed 8,710 and 25,934 steps
    /// against 1,102 and 1,373 (50 cells, measured).
    RollerPinned,
}

/// One block run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockScene {
    /// Cells along x; the spacing is `2 m / cells_x` and the block has
    /// `cells_x x cells_x/2 x cells_x/2` cells.
    pub cells_x: usize,
    /// Poisson's ratio.
    pub nu: f64,
    /// Support of `x_min`.
    pub support: Support,
    /// The central hole, if any.
    pub hole: Option<Hole>,
    /// NLBM or the classical lattice.
    pub bonds: BondModel,
}

impl BlockScene {
    /// Lattice spacing `2R` [m].
    pub fn spacing(&self) -> f64 {
        SIZE[0] / self.cells_x as f64
    }

    /// The solver of this block in the harness and in its scene file: the
    /// hole study's ([`hole_solver`]) with a hole, the Poisson block's at
    /// this nu ([`poisson_solver`]) without.
    pub fn solver(&self) -> Solver {
        match self.hole {
            Some(_) => hole_solver(),
            None => poisson_solver(self.nu),
        }
    }

    /// The block as a scene (what `nlbm run` reads; `nlbm case
    /// poisson-block` and `block-hole` write it), solved by
    /// [`BlockScene::solver`].
    ///
    /// # Errors
    /// [`Error::Invalid`] when `cells_x` is odd or below 4 (a multiple of
    /// 8 with the square hole, so that its edges fall on cell boundaries).
    pub fn scene(&self) -> Result<Scene, Error> {
        let step = if self.hole == Some(Hole::Square) {
            8
        } else {
            2
        };
        if self.cells_x < 4 || self.cells_x % step != 0 {
            return Err(Error::Invalid(crate::error::InvalidCaseParameter {
                parameter: "cells_x",
                value: self.cells_x as f64,
                allowed: format!(
                    "must be a multiple of {step} and >= 4 (the block is 2 x 1 x 1{})",
                    if step == 8 {
                        "; the hole's edges must fall on cell boundaries"
                    } else {
                        ""
                    }
                ),
            }));
        }
        let n = self.cells_x;
        let mut s = Scene::new(
            "<block>",
            LatticeDef {
                dim: 3,
                spacing: self.spacing(),
                counts: vec![n, n / 2, n / 2],
                origin: vec![0.0; 3],
                section: Section::Solid,
                bonds: self.bonds,
                surface: None,
            },
            MaterialDef {
                elastic: Elastic {
                    youngs_modulus: YOUNGS_MODULUS,
                    poisson_ratio: self.nu,
                    density: DENSITY,
                },
                failure: None,
                compression: Compression::Holds,
                disorder: None,
                crack_path: CrackPathDef::Lattice,
            },
        );
        let (c, h) = (HOLE_CENTER, HOLE_HALF_SIDE);
        match self.hole {
            None => {}
            // z beyond the block: the hole goes through
            Some(Hole::Square) => {
                s.remove.push(ShapeDef::Box {
                    min: vec![c[0] - h, c[1] - h, -1.0],
                    max: vec![c[0] + h, c[1] + h, SIZE[2] + 1.0],
                });
                s.comment(
                    "remove[0]",
                    "the square through-hole along z (nlbm_cases::block::HOLE_*)",
                );
            }
            Some(Hole::Cylinder) => s.remove.push(ShapeDef::Cylinder {
                axis: 2,
                center: c.to_vec(),
                radius: CYLINDER_RADIUS,
            }),
        }
        let x_min = SelectDef::Face {
            axis: 0,
            max: false,
        };
        match self.support {
            Support::Clamped => s.boundary.push(BoundaryDef::fixed(x_min, &[0, 1, 2])),
            Support::Roller => s.boundary.push(BoundaryDef::fixed(x_min, &[0])),
            Support::RollerPinned => {
                s.boundary.push(BoundaryDef::fixed(x_min, &[0]));
                for (p, comps) in ROLLER_PINS {
                    s.boundary
                        .push(BoundaryDef::fixed(SelectDef::Nearest(p.to_vec()), comps));
                }
            }
        }
        s.boundary.push(BoundaryDef {
            traction: Some(vec![TRACTION, 0.0, 0.0]),
            ..BoundaryDef::fixed(SelectDef::Face { axis: 0, max: true }, &[])
        });
        self.solver().configure(&mut s);
        Ok(s)
    }

    /// Builds the block ([`BlockScene::scene`]): model, supports and load,
    /// undeformed.
    ///
    /// # Errors
    /// As [`BlockScene::scene`].
    pub fn build(&self) -> Result<Specimen<3>, Error> {
        Ok(self.scene()?.specimen::<3>()?)
    }
}

/// The central region where moduli are measured: the middle half of every
/// axis [m].
pub fn central_region() -> Selection<3> {
    Selection::Box {
        min: [0.25 * SIZE[0], 0.25 * SIZE[1], 0.25 * SIZE[2]],
        max: [0.75 * SIZE[0], 0.75 * SIZE[1], 0.75 * SIZE[2]],
    }
}

/// Values the paper leaves open, as chosen for the block cases.
pub fn choices(hole: bool) -> Vec<Choice> {
    let mut c = vec![
        Choice {
            name: "particle placement",
            value: "cell centres: particle i at (i + 1/2) 2R".into(),
            why: "the body then spans exactly 2 x 1 x 1 m; tractions act on the outer layer",
        },
        Choice {
            name: "traction",
            value: "body force 200 MPa / 2R on the x_max particle layer".into(),
            why: "the layer's cells carry the face's force: total force = traction x area",
        },
    ];
    if hole {
        c.push(Choice {
            name: "hole",
            value: format!(
                "square through-hole along z, {} m x {} m, centred at x = {} m, y = {} m",
                2.0 * HOLE_HALF_SIDE,
                2.0 * HOLE_HALF_SIDE,
                HOLE_CENTER[0],
                HOLE_CENTER[1]
            ),
            why: "Fig. 6b is missing from the text; a square hole on cell boundaries is exact at every spacing (a staircase circle's area error swings with the spacing and broke monotone convergence: 12, 3.4, 1.7, 7.3 % at 20, 24, 30, 40 cells)",
        });
        c.push(Choice {
            name: "hole-shape sensitivity",
            value: format!("the same study with a cylindrical hole of radius {CYLINDER_RADIUS} m (FEM of that geometry), reported beside the square hole, without a gate"),
            why: "shows how much the open choice of Fig. 6b moves the result",
        });
        c.push(Choice {
            name: "support",
            value: "x_min clamped (u = 0 on the outer layer)".into(),
            why: "the paper's 'left boundary is fixed'",
        });
    } else {
        c.push(Choice {
            name: "support (nu sweep)",
            value: "x_min roller (u_x = 0); for a static solve the remaining rigid motions are held by determinate pins (u_y = u_z = 0 at the corner nearest (0,0,0), u_z = 0 at the one nearest (0,1,0) m) that carry no reaction; ADR leaves them free".into(),
            why: "a clamp restrains the lateral contraction near the measuring region at L/W = 2 (model notes); the pins make the stiffness non-singular for the static solver without changing the deformation",
        });
        c.push(Choice {
            name: "support (FEM comparison, nu = 0.15)",
            value: "x_min clamped (u = 0 on the outer layer)".into(),
            why: "the paper's 'left boundary is fixed'; with a roller the exact field is homogeneous",
        });
        c.push(Choice {
            name: "measuring region",
            value: "middle half of every axis, affine least-squares fit of u".into(),
            why: "away from the loaded face and the free surfaces' first layers",
        });
    }
    c
}

/// Tolerance of ADR where the block cases relax (the paper's method, kept
/// as the reference) [-]: relative residual.
pub const ADR_TOLERANCE: f64 = 1e-8;
/// Step limit of ADR in the block cases.
pub const ADR_MAX_STEPS: usize = 200_000;

/// Iteration limit of the static solves of the block cases. BiCGSTAB +
/// multigrid took 5-19 iterations on every block measured
/// (`reports/solvers`); where it stagnates (the roller block at nu = 0.35:
/// relative residual 2.6e-2 after 100 iterations at 16 and 50 cells,
/// measured, although sparse LU solves the same system: BiCGSTAB needs a
/// better-placed spectrum than the paper's non-symmetric form has there),
/// the case gives up after this many and relaxes with ADR instead.
pub const STATIC_MAX_ITERATIONS: usize = 100;

/// Largest input Poisson's ratio of the sweep solved statically [-]: on the
/// pinned roller block BiCGSTAB + MG stagnates at nu = 0.35 (relative
/// residual 2.6e-2 after 100 iterations at 16 and 50 cells, measured;
/// sparse LU solves the same system at 16 cells), so nu = 0.35 and above
/// relax.
pub const POISSON_STATIC_MAX_NU: f64 = 0.3;

/// Relative Krylov residual of the static solves of the Poisson block [-].
/// The Poisson block's measurements are displacement gradients read to
/// the third digit; at 1e-8 BiCGSTAB + multigrid leaves a displacement
/// error of 0.8-9e-9 against the exact lattice solution at 16..100 cells
/// (ADR at its 1e-8: 2.7-7.1e-8), for 9-11 iterations against 8-10 at
/// 1e-6 (`reports/solvers/report.md`): the tighter tolerance costs one or
/// two iterations, so it is kept.
pub const POISSON_STATIC_TOLERANCE: f64 = 1e-8;

/// Relative Krylov residual of the static solves of the block with a hole
/// [-]. From the measured front (`reports/solvers/hole_pareto.csv`): at
/// every resolution from 16 to 128 cells the centre-line error against
/// FEM at 1e-4 is that at 1e-8 to within 2.6e-4 of itself (the lattice's
/// discretisation error is 2-20 %), and 1e-4 is the cheapest tolerance
/// on the front at every resolution (8-11 iterations against 16-20).
pub const HOLE_STATIC_TOLERANCE: f64 = 1e-4;

/// Lattice (cells along x) of the block with a hole at which the harness
/// solves the same scene with ADR and with the static solver and checks
/// that they agree: the paper's method stays verified at every fidelity.
/// The coarsest resolution of the study where the hole is more than two
/// cells wide (24: 6 cells), cheap enough for the quick run.
pub const SOLVER_CHECK_CELLS: usize = 24;
/// Relative Krylov residual of the static solve of that check [-].
pub const SOLVER_CHECK_TOLERANCE: f64 = 1e-10;

/// Cells along x of the Poisson block. The sweep's gates are set by the
/// surface bias `~0.47/n` of the measured nu, so the resolutions stay as
/// they were (50, 64, 100: the paper's); the static solver makes the
/// standard sweep minutes instead of a quarter of an hour.
pub fn poisson_cells(f: Fidelity) -> usize {
    match f {
        Fidelity::Quick => 50,
        Fidelity::Standard => 64,
        Fidelity::Paper => 100,
    }
}

/// Cells along x of the convergence study of the block with a hole
/// (multiples of 8: the hole's edges fall on cell boundaries). The finest
/// of each fidelity is chosen from the measured front
/// (`reports/solvers/hole_pareto.csv`, BiCGSTAB + MG at 1e-4); see
/// [`HOLE_FRONT_CHOICE`].
pub fn hole_cells(f: Fidelity) -> &'static [usize] {
    match f {
        Fidelity::Quick => &[16, 24, 32, 40, 48, 64],
        // 104 x 52 x 52 is the aligned lattice nearest the paper's 100 x 50 x 50
        Fidelity::Standard => &[16, 24, 32, 40, 48, 64, 80, 104],
        Fidelity::Paper => &[16, 32, 48, 64, 80, 104, 128],
    }
}

/// Why each fidelity of the hole study takes its finest lattice (the front
/// numbers behind [`hole_cells`]). Measured front (`reports/solvers/
/// hole_pareto.csv`, BiCGSTAB + MG at 1e-4, load 9-12 on the shared
/// machine): 16..128 cells give 19.6, 12.0, 8.6, 6.7, 5.5, 4.1, 3.2, 2.5,
/// 2.0 % in 0.07, 0.27, 0.18, 1.3, 0.96, 1.9, 6.8, 14.2, 25.2 s (16, 24,
/// 32, 40, 48, 64, 80, 104, 128). The rule: the cheapest front point whose
/// error is within a budget of the finest measured error (2.0 % at 128).
pub const HOLE_FRONT_CHOICE: &str = "from the measured front (reports/solvers/hole_pareto.csv, BiCGSTAB+MG at 1e-4; 16..128 cells: 19.6, 12.0, 8.6, 6.7, 5.5, 4.1, 3.2, 2.5, 2.0 % in 0.07..25 s at load 9-12): each fidelity takes the cheapest point within a budget of the finest measured error (2.0 % at 128 cells). Quick: within 2.5x (5.0 %): 64 cells, 4.1 %, 1.9 s (48 cells, 5.5 %, misses it). Standard: within 1.25x (2.5 %): 104 cells (the paper's resolution), 2.5 %, 14.2 s (80 cells, 3.2 %, misses it). Paper: the finest, 128 cells, 2.0 %, 25.2 s. Tolerance 1e-4: the cheapest on the front at every resolution, and its error is the 1e-8 error to 2.6e-4 of itself. ADR (1e-8) costs 2.6-3.2x BiCGSTAB+MG at 1e-8 at 16..40 cells and 12x at 250,000 particles, for the same error";

/// The solver of the Poisson block at input Poisson's ratio `nu`: the static
/// solve up to [`POISSON_STATIC_MAX_NU`] (the case falls back to ADR where
/// it does not converge, see [`STATIC_MAX_ITERATIONS`]); ADR above, and where
/// [`stability::check_poisson_ratio`] warns that finite 3D lattices with free
/// surfaces were found unstable (nu > 0.39 for the paper's form). A static
/// solve finds the equilibrium of an unstable lattice as readily as of a
/// stable one (the stiffness is indefinite, not singular); relaxation
/// diverges there, which is the behaviour the report records.
pub fn poisson_solver(nu: f64) -> Solver {
    let warned = stability::check_poisson_ratio::<3>(
        Section::Solid,
        TangentialForm::Paper,
        nu,
        stability::Policy::Warn,
    )
    .map_or(true, |a| !a.warnings.is_empty());
    if warned || nu > POISSON_STATIC_MAX_NU + 1e-9 {
        Solver::relaxation(ADR_TOLERANCE, ADR_MAX_STEPS)
    } else {
        Solver::bicgstab_multigrid(POISSON_STATIC_TOLERANCE, STATIC_MAX_ITERATIONS)
    }
}

/// The solver of the block with a hole (the cylindrical-hole study too).
pub fn hole_solver() -> Solver {
    Solver::bicgstab_multigrid(HOLE_STATIC_TOLERANCE, STATIC_MAX_ITERATIONS)
}

/// The solver settings of the block cases at fidelity `f`, as choices.
pub fn solver_choices(hole: bool, f: Fidelity) -> Vec<Choice> {
    if hole {
        vec![
            Choice {
                name: "solver (hole study)",
                value: format!(
                    "{}, cells along x {:?}",
                    hole_solver().name(),
                    hole_cells(f)
                ),
                why: HOLE_FRONT_CHOICE,
            },
            Choice {
                name: "solver check",
                value: format!(
                    "at {SOLVER_CHECK_CELLS} cells the same scene by ADR to {ADR_TOLERANCE:e} and by {}",
                    Solver::bicgstab_multigrid(SOLVER_CHECK_TOLERANCE, STATIC_MAX_ITERATIONS).name()
                ),
                why: "ADR is the paper's method: it stays the reference, checked against the static solve of the same (paper's) system at every fidelity",
            },
        ]
    } else {
        vec![Choice {
            name: "solver (Poisson block)",
            value: format!(
                "{} up to nu = {POISSON_STATIC_MAX_NU} (ADR where it does not converge in {STATIC_MAX_ITERATIONS} iterations); {} above (BiCGSTAB stagnates at 0.35; stability::check_poisson_ratio warns above 0.39), {} cells along x",
                Solver::bicgstab_multigrid(POISSON_STATIC_TOLERANCE, STATIC_MAX_ITERATIONS).name(),
                Solver::relaxation(ADR_TOLERANCE, ADR_MAX_STEPS).name(),
                poisson_cells(f)
            ),
            why: "the static solve reaches a 10x smaller displacement error than ADR in 1/4-1/12 of its time (reports/solvers/report.md); relaxation diverges on a lattice that is unstable, a static solve does not notice",
        }]
    }
}
