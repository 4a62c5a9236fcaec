//! Finite-lattice spectra toward incompressibility: for
//! small free lattices (cube, thin plate, bar, a block with a hole, an
//! edge-cracked block; plane-strain plates), the lowest Poisson's ratio at
//! which the stiffness has a negative eigenvalue, for the paper's and the
//! variational form, the NLBM and its dilatation variant, with and without
//! the line-end surface correction; and the Bloch minimum of the variant.
//!
//! `cargo run --release -p nlbm-core --example surface_stability`

#![allow(clippy::unwrap_used)] // a probe: a failure is a message

use nlbm_core::prelude::*;
use nlbm_core::stability::{
    bloch_with_bonds, spectrum, BlochParams, FiniteParams, Spectrum, TangentialForm,
};
use nlbm_core::strain::BondState;
use nlbm_core::surface::{BondFactors, Method};

const A: f64 = 2e-3;
const E: f64 = 70e9;

fn model<const D: usize>(
    spec: &LatticeSpec<D>,
    section: Section,
    nu: f64,
    bonds: BondModel,
    line_end: bool,
) -> Model<D>
where
    Dim<D>: Space<D>,
{
    let el = Elastic {
        youngs_modulus: E,
        poisson_ratio: nu,
        density: 2700.0,
    };
    let k = calibrate::<D>(&el, section, spec.spacing, bonds).unwrap();
    let m = Model::new(Lattice::new(spec).unwrap(), k);
    if line_end {
        let f = BondFactors::compute(&m.lattice, m.lattice.bonds(), &m.stiffness, Method::LineEnd)
            .unwrap();
        m.with_surface(f).unwrap()
    } else {
        m
    }
}

/// Breaks the bonds crossing `x = at` below `y < below` (an edge crack).
fn cracked<const D: usize>(m: &Model<D>, at: f64, below: f64) -> BondState<D>
where
    Dim<D>: Space<D>,
{
    let lat = &m.lattice;
    let mut b = BondState::new(lat);
    for i in 0..m.len() {
        for k in 0..Dim::<D>::STENCIL.len() {
            if b.is_intact(i, k) {
                let (xi, xj) = (lat.position(i), lat.position(lat.partner(i, k)));
                if (xi[0] - at) * (xj[0] - at) < 0.0 && xi[1].max(xj[1]) < below {
                    b.break_bond(lat, i, k);
                }
            }
        }
    }
    b
}

fn spec_of<const D: usize>(kind: &str) -> (LatticeSpec<D>, bool)
where
    Dim<D>: Space<D>,
{
    let c = |v: &[f64]| -> [f64; D] { std::array::from_fn(|d| v[d] * A) };
    let counts = |v: &[usize]| -> [usize; D] { std::array::from_fn(|d| v[d]) };
    match (D, kind) {
        (3, "cube") => (LatticeSpec::boxed(A, counts(&[5, 5, 5])), false),
        (3, "plate") => (LatticeSpec::boxed(A, counts(&[10, 10, 2])), false),
        (3, "bar") => (LatticeSpec::boxed(A, counts(&[12, 3, 3])), false),
        (3, "hole") => (
            LatticeSpec::boxed(A, counts(&[7, 7, 4])).remove(Shape::Cylinder {
                axis: 2,
                center: c(&[3.5, 3.5, 0.0]),
                radius: 1.6 * A,
            }),
            false,
        ),
        (3, "crack") => (LatticeSpec::boxed(A, counts(&[6, 6, 4])), true),
        (2, "plate") => (LatticeSpec::boxed(A, counts(&[12, 12])), false),
        (2, "hole") => (
            LatticeSpec::boxed(A, counts(&[14, 14])).remove(Shape::Ball {
                center: c(&[7.0, 7.0]),
                radius: 3.0 * A,
            }),
            false,
        ),
        (2, "crack") => (LatticeSpec::boxed(A, counts(&[12, 12])), true),
        _ => unreachable!("unknown lattice {kind}"),
    }
}

#[allow(clippy::too_many_arguments)]
fn spec_spectrum<const D: usize>(
    kind: &str,
    section: Section,
    nu: f64,
    bonds: BondModel,
    form: TangentialForm,
    line_end: bool,
) -> Spectrum
where
    Dim<D>: Space<D>,
{
    let (spec, crack) = spec_of::<D>(kind);
    let m = model(&spec, section, nu, bonds, line_end);
    let b = if crack {
        let at = (spec.counts[0] / 2) as f64 * A;
        cracked(&m, at, 0.5 * spec.counts[1] as f64 * A)
    } else {
        BondState::new(&m.lattice)
    };
    spectrum(&m, &b, form, E, &FiniteParams::default()).unwrap()
}

fn main() {
    let nus = [
        0.3, 0.35, 0.38, 0.39, 0.40, 0.41, 0.42, 0.43, 0.44, 0.45, 0.46, 0.47, 0.48, 0.49, 0.495,
        0.499,
    ];
    let args: Vec<String> = std::env::args().skip(1).collect();
    let only = |k: &str| args.is_empty() || args.iter().any(|a| a == k);
    println!("lattice, section, bonds, form, correction: first nu with a negative eigenvalue (of {nus:?}); smallest nonzero lambda a^2/E at 0.45 and 0.49");
    let cases3 = ["cube", "plate", "bar", "hole", "crack"];
    let cases2 = ["plate", "hole", "crack"];
    for bonds in [BondModel::Nlbm, BondModel::NlbmDilatation] {
        for form in [TangentialForm::Paper, TangentialForm::Variational] {
            for line_end in [false, true] {
                let corr = if line_end { "line-end" } else { "none" };
                for kind in cases3 {
                    if !only(kind) && !only("3d") {
                        continue;
                    }
                    let first = nus.iter().copied().find(|&nu| {
                        spec_spectrum::<3>(kind, Section::Solid, nu, bonds, form, line_end)
                            .negative_modes
                            > 0
                    });
                    let at = |nu| {
                        spec_spectrum::<3>(kind, Section::Solid, nu, bonds, form, line_end)
                            .smallest_nonzero
                    };
                    println!(
                        "3D {kind:>6} solid        {:>16} {form:>12} {corr:>9}: first unstable {:>6}  min at 0.45 {:+.3e}, 0.49 {:+.3e}",
                        bonds.name(),
                        first.map_or("none".into(), |x| format!("{x}")),
                        at(0.45),
                        at(0.49)
                    );
                }
                let pe = Section::PlaneStrain { thickness: A };
                for kind in cases2 {
                    if !only(kind) && !only("2d") {
                        continue;
                    }
                    let first = nus.iter().copied().find(|&nu| {
                        spec_spectrum::<2>(kind, pe, nu, bonds, form, line_end).negative_modes > 0
                    });
                    let at = |nu| {
                        spec_spectrum::<2>(kind, pe, nu, bonds, form, line_end).smallest_nonzero
                    };
                    println!(
                        "2D {kind:>6} plane strain {:>16} {form:>12} {corr:>9}: first unstable {:>6}  min at 0.45 {:+.3e}, 0.49 {:+.3e}",
                        bonds.name(),
                        first.map_or("none".into(), |x| format!("{x}")),
                        at(0.45),
                        at(0.49)
                    );
                }
            }
        }
    }
    if only("bloch") {
        let p = BlochParams::default();
        for nu in [0.26, 0.3, 0.4, 0.45, 0.49, 0.499] {
            let r = bloch_with_bonds::<3>(
                Section::Solid,
                nu,
                BondModel::NlbmDilatation,
                TangentialForm::Paper,
                &p,
            )
            .unwrap();
            println!("Bloch 3D nlbm-dilatation {r}");
            for s in [
                Section::PlaneStrain { thickness: A },
                Section::PlaneStress { thickness: A },
            ] {
                let r = bloch_with_bonds::<2>(
                    s,
                    nu,
                    BondModel::NlbmDilatation,
                    TangentialForm::Paper,
                    &p,
                )
                .unwrap();
                println!("Bloch 2D nlbm-dilatation {r}");
            }
        }
    }
}
