//! The benchmark lattice: an `n^D` box of spacing `spacing` [m], steel-like
//! elastic constants, plane stress of thickness `spacing` in 2D.

use nlbm_core::prelude::*;

/// The NLBM model of the `n^D` box (module docs); `youngs_modulus` [Pa],
/// `poisson_ratio` [-].
pub fn block<const D: usize>(
    n: usize,
    spacing: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
) -> Model<D>
where
    Dim<D>: Space<D>,
{
    let lattice = Lattice::new(&LatticeSpec::boxed(spacing, [n; D])).unwrap();
    let section = if D == 3 {
        Section::Solid
    } else {
        Section::PlaneStress { thickness: spacing }
    };
    let elastic = Elastic {
        youngs_modulus,
        poisson_ratio,
        density: 7850.0,
    };
    let k = calibrate::<D>(&elastic, section, spacing, BondModel::Nlbm).unwrap();
    Model::new(lattice, k)
}
