//! # nlbm-core
//!
//! The non-local lattice bond model (NLBM) of brittle solids in 2D and 3D:
//! regular lattices ([`lattice`]), calibration of bond stiffnesses from
//! elastic constants ([`material`]), the non-local strain ([`strain`]), bond
//! forces ([`force`]), boundary conditions ([`bc`]), quasi-static solvers
//! ([`solver`]), bond failure ([`failure`]), pre-existing cracks ([`crack`])
//! and displacement-controlled loading to failure ([`solver::loading`]);
//! the energy to cut a straight crack through the lattice
//! ([`cut_energy`]). One code path serves both dimensions: types are generic over
//! `const D: usize` and what differs lives in [`space`].
//!
//! Units are SI throughout: positions and displacements in m, stresses in Pa,
//! force densities in N/m^3, bond stiffnesses as documented on
//! [`material::BondStiffness`].
//!
//! ```
//! use nlbm_core::prelude::*;
//! let lattice = Lattice::<2>::new(&LatticeSpec::boxed(1e-3, [20, 10])).unwrap();
//! let elastic = Elastic { youngs_modulus: 70e9, poisson_ratio: 0.3, density: 2700.0 };
//! let k = calibrate::<2>(&elastic, Section::PlaneStress { thickness: 1e-3 }, 1e-3,
//!                        BondModel::Nlbm).unwrap();
//! let model = Model::new(lattice, k);
//! let mut bc = Boundary::new(&model.lattice);
//! bc.fix(&model.lattice, &Selection::Face(Face::min(0)), &[0, 1]).unwrap();
//! bc.traction(&model.lattice, Face::max(0), [10e6, 0.0]).unwrap();
//! let mut state = State::new(&model);
//! let info = adr::solve(&model, &bc, &mut state, &AdrParams::default()).unwrap();
//! assert!(info.residual <= 1e-8);
//! ```

pub mod analysis;
pub mod bc;
pub mod cputime;
pub mod crack;
pub mod cut_energy;
pub mod error;
pub mod failure;
pub mod force;
pub mod fragments;
pub mod invalid;
pub mod lattice;
pub mod material;
mod reduce;
pub mod solver;
pub mod space;
pub mod stability;
pub mod state;
pub mod strain;
pub mod surface;
pub mod variational;
pub mod vector_units;

/// The names most programs need.
pub mod prelude {
    pub use crate::bc::{Boundary, Face, Selection};
    pub use crate::crack::{insert_crack, Crack};
    pub use crate::error::Error;
    pub use crate::failure::{Compression, Failure};
    pub use crate::force::Model;
    pub use crate::lattice::{Lattice, LatticeSpec, Shape};
    pub use crate::material::{calibrate, BondModel, BondStiffness, Elastic, Section};
    pub use crate::solver::adr::{self, Adr, AdrInfo, AdrParams, StepInfo};
    pub use crate::solver::direct;
    pub use crate::solver::loading::{
        self, Equilibrium, LoadingParams, Scheme, SchemeParams, Stop,
    };
    pub use crate::solver::SolveError;
    pub use crate::space::{Dim, Space, Tensor, Vector};
    pub use crate::state::State;
}
