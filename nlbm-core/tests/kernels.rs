#![allow(clippy::unwrap_used)]
//! The hot kernels against their references: the force
//! evaluation compiled for the machine's vector units against the same code
//! built for the x86-64 baseline (`nlbm_core::vector_units`), and the
//! breakage check fused into the force evaluation (`FusedCheck`) against
//! the separate check (`failure::overloaded`).

use crate::common;

use nlbm_core::failure::{overloaded, FusedCheck};
use nlbm_core::prelude::*;
use nlbm_core::vector_units::{self, Isa};

/// Which model the kernels run: the paper's, with the line-end surface
/// correction (its corrected particles take the dense path), or
/// the dilatation variant at nu = 0.45 (every particle takes it).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Plain,
    Corrected,
    Dilatation,
}

/// A block with a hole, every 5th particle missing one bond (partial
/// masks, including rank-deficient ones at the hole), under a rough field
/// on top of a 1 mm translation and a stretch along x of 1e-3.
fn setup<const D: usize>(n: usize, kind: Kind) -> (Model<D>, State<D>)
where
    Dim<D>: Space<D>,
{
    let spacing = 0.01;
    let centre = [0.5 * n as f64 * spacing; D];
    let spec = LatticeSpec::boxed(spacing, [n; D]).remove(Shape::Ball {
        center: centre,
        radius: 0.2 * n as f64 * spacing,
    });
    let m = match kind {
        Kind::Plain => common::model(&spec, 0.2, common::section::<D>(), BondModel::Nlbm),
        Kind::Corrected => {
            let m = common::model(&spec, 0.2, common::section::<D>(), BondModel::Nlbm);
            let g = nlbm_core::surface::BondFactors::compute(
                &m.lattice,
                m.lattice.bonds(),
                &m.stiffness,
                nlbm_core::surface::Method::LineEnd,
            )
            .unwrap();
            m.with_surface(g).unwrap()
        }
        Kind::Dilatation => common::model(
            &spec,
            0.45,
            common::section::<D>(),
            BondModel::NlbmDilatation,
        ),
    };
    let mut state = State::new(&m);
    let nb = Dim::<D>::STENCIL.len();
    for i in (0..m.len()).step_by(5) {
        state.bonds.break_bond(&m.lattice, i, (i / 5) % nb);
    }
    for i in (0..m.len()).step_by(11) {
        let k = (i / 11) % nb;
        state.bonds.make_unbreakable(&m.lattice, i, k);
    }
    for i in 0..m.len() {
        let x = m.lattice.position(i);
        state.u[i] = std::array::from_fn(|p| {
            let stretch = if p == 0 { 1e-3 * x[0] } else { 0.0 };
            1e-3 + stretch + 2e-6 * ((i * (p + 3)) as f64 * 0.37).sin()
        });
    }
    (m, state)
}

fn bits<const N: usize>(x: &[[f64; N]]) -> Vec<u64> {
    x.iter().flatten().map(|v| v.to_bits()).collect()
}

fn vector_and_baseline_agree<const D: usize>(n: usize, kind: Kind)
where
    Dim<D>: Space<D>,
{
    let (m, state) = setup::<D>(n, kind);
    let run = |isa| {
        vector_units::set_isa(isa);
        let mut eps = vec![[[0.0; D]; D]; m.len()];
        let mut f = vec![[0.0; D]; m.len()];
        m.internal_forces(&state.bonds, &state.u, &mut eps, &mut f);
        let strain: Vec<f64> = eps.iter().flatten().flatten().copied().collect();
        (strain, f)
    };
    let (e_base, f_base) = run(Isa::Baseline);
    let (e_vec, f_vec) = run(Isa::Native);
    vector_units::set_isa(Isa::Native);
    // the same IEEE operations in the same order (no fused multiply-add
    // is requested in either build): bit-identical, round-off bound 0
    assert_eq!(
        bits(&f_base),
        bits(&f_vec),
        "{D}D forces ({})",
        vector_units::native_name()
    );
    let eb: Vec<u64> = e_base.iter().map(|v| v.to_bits()).collect();
    let ev: Vec<u64> = e_vec.iter().map(|v| v.to_bits()).collect();
    assert_eq!(eb, ev, "{D}D strains");
    assert!(
        f_vec.iter().flatten().any(|v| *v != 0.0),
        "a field that exercises the kernel"
    );
}

#[test]
fn the_vector_units_give_the_baseline_result_bit_for_bit() {
    for kind in [Kind::Plain, Kind::Corrected, Kind::Dilatation] {
        vector_and_baseline_agree::<2>(24, kind);
        vector_and_baseline_agree::<3>(10, kind);
    }
}

fn fused_check_is_the_separate_check<const D: usize>(n: usize, compression: Compression, kind: Kind)
where
    Dim<D>: Space<D>,
{
    let (m, mut state) = setup::<D>(n, kind);
    state.update_fields(&m);
    // the critical energy at the 90th percentile of the bond energies, so
    // that about a tenth of the bonds break and most particles are screened
    let mut energies = Vec::new();
    for i in 0..m.len() {
        for k in 0..Dim::<D>::STENCIL.len() {
            if state.bonds.is_intact(i, k) {
                energies.push(m.bond_failure_energy(&state.u, &state.strain, i, k));
            }
        }
    }
    energies.sort_by(f64::total_cmp);
    let w0 = energies[energies.len() * 9 / 10];
    let failure = Failure {
        critical_energy: w0,
        compression,
    };
    let want = overloaded(&m, &state, &failure);
    let mut eps = vec![[[0.0; D]; D]; m.len()];
    let mut f = vec![[0.0; D]; m.len()];
    let got =
        FusedCheck::new().internal_forces(&m, &state.bonds, &state.u, &mut eps, &mut f, &failure);
    // the same bonds in the same order with the same energies and stretches,
    // and the forces and strains of internal_forces, exactly
    assert_eq!(got, want, "{D}D, {compression:?}, {kind:?}");
    assert!(
        want.len() > energies.len() / 40,
        "{D}D: {} bonds break",
        want.len()
    );
    assert_eq!(bits(&f), bits(&state.force), "{D}D fused forces");
    let eb: Vec<u64> = eps
        .iter()
        .flatten()
        .flatten()
        .map(|v| v.to_bits())
        .collect();
    let sb: Vec<u64> = state
        .strain
        .iter()
        .flatten()
        .flatten()
        .map(|v| v.to_bits())
        .collect();
    assert_eq!(eb, sb, "{D}D fused strains");
}

#[test]
fn the_fused_breakage_check_finds_exactly_what_the_separate_one_does() {
    for c in [Compression::Holds, Compression::Breaks] {
        fused_check_is_the_separate_check::<2>(30, c, Kind::Plain);
        fused_check_is_the_separate_check::<3>(12, c, Kind::Plain);
    }
}

#[test]
fn the_fused_check_is_exact_with_a_surface_correction_and_the_dilatation_term() {
    // the dense path of the force kernel gathers the stretches the fused
    // check's bound reads; the bound is on the criterion energy, which has
    // no factors, so the same bonds must be found as by the separate check
    for kind in [Kind::Corrected, Kind::Dilatation] {
        for c in [Compression::Holds, Compression::Breaks] {
            fused_check_is_the_separate_check::<2>(30, c, kind);
            fused_check_is_the_separate_check::<3>(12, c, kind);
        }
    }
}
