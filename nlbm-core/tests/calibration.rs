//! Gate: the lattice strain energy density of an interior particle under a
//! homogeneous strain equals the continuum `1/2 eps:C:eps` (model notes,
//! "Calibration"), through the real lattice: affine displacements, the
//! least-squares strain and the bond energies of the force module; for
//! the NLBM and for its dilatation variant (`BondModel::NlbmDilatation`,
//! which above the Cauchy value trades the negative `ks` for a dilatation
//! term of the non-local strain).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test
use crate::common;
use common::*;
use nlbm_core::prelude::*;
use rand::SeedableRng;

const NUS: [f64; 6] = [-0.4, 0.0, 0.2, 0.25, 0.3, 0.45];

/// Poisson's ratios of the dilatation variant: both sides of the Cauchy
/// values (1/4; plane stress 1/3) and up to nu -> 1/2.
const NUS_DILATATION: [f64; 8] = [0.0, 0.2, 0.26, 0.3, 0.34, 0.45, 0.49, 0.499];

fn check<const D: usize>(section: Section, nu: f64, rng: &mut rand::rngs::StdRng)
where
    Dim<D>: Space<D>,
{
    check_bonds::<D>(section, nu, BondModel::Nlbm, rng);
}

fn check_bonds<const D: usize>(
    section: Section,
    nu: f64,
    bonds: BondModel,
    rng: &mut rand::rngs::StdRng,
) where
    Dim<D>: Space<D>,
{
    let m = model(&LatticeSpec::boxed(0.02, [5; D]), nu, section, bonds);
    let centre = m.lattice.particle_at([2; D]).unwrap();
    let mut state = State::new(&m);
    for trial in 0..200 {
        let eps = random_strain::<D>(rng);
        state.u = affine(&m.lattice, &eps);
        state.update_fields(&m);
        let w = m.energy_density(&state.bonds, &state.u, &state.strain, centre);
        let want = hooke_energy(&eps, nu, section);
        // the match is exact algebra (three constants, three cubic moduli);
        // 1e-12 leaves room for round-off in sums of 18 bond terms
        assert!(
            rel(w, want) < 1e-12,
            "{} nu={nu} trial {trial}: lattice W = {w:e}, Hooke = {want:e}, rel {:e}",
            section.name(),
            rel(w, want)
        );
    }
}

#[test]
fn energy_density_matches_hooke_in_3d() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    for nu in NUS {
        check::<3>(Section::Solid, nu, &mut rng);
    }
}

#[test]
fn energy_density_matches_hooke_in_plane_stress() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(2);
    for nu in NUS {
        check::<2>(Section::PlaneStress { thickness: 0.01 }, nu, &mut rng);
    }
}

#[test]
fn energy_density_matches_hooke_in_plane_strain() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    for nu in NUS {
        check::<2>(Section::PlaneStrain { thickness: 0.01 }, nu, &mut rng);
    }
}

#[test]
fn the_dilatation_variant_matches_hooke_in_every_section() {
    // the same exact algebra: above the Cauchy value the classical
    // lattice's bonds give lambda = mu and the dilatation modulus
    // kv = lambda - mu the rest (the energy density then also holds the
    // particle's kv (tr eps)^2 / 2); 1e-12 as above (at 0.499 kv is 250
    // times mu, still one rounding per term)
    let mut rng = rand::rngs::StdRng::seed_from_u64(4);
    for nu in NUS_DILATATION {
        check_bonds::<3>(Section::Solid, nu, BondModel::NlbmDilatation, &mut rng);
        check_bonds::<2>(
            Section::PlaneStress { thickness: 0.01 },
            nu,
            BondModel::NlbmDilatation,
            &mut rng,
        );
        check_bonds::<2>(
            Section::PlaneStrain { thickness: 0.01 },
            nu,
            BondModel::NlbmDilatation,
            &mut rng,
        );
    }
    // below the Cauchy value it is the NLBM itself, constant for constant;
    // the inputs are hidden from the optimiser, which may otherwise fold
    // `powi` of a known spacing at compile time in one call and not in the
    // other (a last-bit difference of the folding, not of the model)
    let e = std::hint::black_box(elastic(0.2));
    let spacing = std::hint::black_box(0.02);
    for (a, b) in [
        (
            calibrate::<3>(&e, Section::Solid, spacing, BondModel::Nlbm),
            calibrate::<3>(&e, Section::Solid, spacing, BondModel::NlbmDilatation),
        ),
        (
            calibrate::<2>(
                &std::hint::black_box(elastic(0.3)),
                Section::PlaneStress { thickness: 0.01 },
                spacing,
                BondModel::Nlbm,
            ),
            calibrate::<2>(
                &std::hint::black_box(elastic(0.3)),
                Section::PlaneStress { thickness: 0.01 },
                spacing,
                BondModel::NlbmDilatation,
            ),
        ),
    ] {
        assert_eq!(a.unwrap(), b.unwrap());
    }
    // above it: no tangential bond, a positive dilatation modulus
    let k = calibrate::<3>(
        &elastic(0.45),
        Section::Solid,
        0.02,
        BondModel::NlbmDilatation,
    )
    .unwrap();
    assert_eq!(k.ks, 0.0);
    assert!(k.kv > 0.0 && k.kn1 > 0.0 && k.kn2 > 0.0, "{k:?}");
}

/// The trap the model notes warn about: the paper's 2D `ks` (half ours) with
/// the 3D-form energy gives the wrong continuum. This test feeds exactly
/// that mix and expects the energy to be wrong by more than round-off, so
/// the factor of two above cannot be dropped silently.
#[test]
fn the_papers_2d_ks_with_the_3d_form_energy_is_wrong() {
    let section = Section::PlaneStress { thickness: 0.01 };
    let spec = LatticeSpec::boxed(0.02, [5, 5]);
    let lattice = Lattice::<2>::new(&spec).unwrap();
    let mut k = calibrate::<2>(&elastic(0.2), section, 0.02, BondModel::Nlbm).unwrap();
    k.ks *= 0.5;
    let m = Model::new(lattice, k);
    let mut state = State::new(&m);
    let eps = [[0.0, 1e-3], [1e-3, 0.0]]; // pure shear
    for i in 0..m.len() {
        let x = m.lattice.position(i);
        state.u[i] = [eps[0][1] * x[1], eps[1][0] * x[0]];
    }
    state.update_fields(&m);
    let c = m.lattice.particle_at([2, 2]).unwrap();
    let w = m.energy_density(&state.bonds, &state.u, &state.strain, c);
    let want = hooke_energy(&eps, 0.2, section);
    assert!(
        rel(w, want) > 0.01,
        "halved ks should be visibly wrong: {}",
        rel(w, want)
    );
}
