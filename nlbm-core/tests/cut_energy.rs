//! Gates: the cut energy of `nlbm_core::cut_energy` against an independent
//! count of the bonds a long straight cut crosses in a real lattice, the
//! calibration of `w0` from `Gc` (the cut along an axis costs `Gc`), the
//! values of the design notes ("Crack paths on a regular lattice") and the
//! extremes against a fine search over all normals.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use nlbm_core::cut_energy::*;
use nlbm_core::material::critical_bond_energy;
use nlbm_core::prelude::*;

/// Bonds of `lattice` (each once) whose segment crosses the cut: the
/// points `x` with `(x - c) . m = 0` and `|x - c| <= radius` (a segment of
/// a line in 2D, a disk in 3D). Bonds touching the plane are not met: the
/// caller offsets `c` off every lattice plane.
fn crossings<const D: usize>(lattice: &Lattice<D>, c: [f64; D], m: [f64; D], radius: f64) -> usize
where
    Dim<D>: Space<D>,
{
    let side = |x: &[f64; D]| (0..D).map(|d| (x[d] - c[d]) * m[d]).sum::<f64>();
    let mut n = 0;
    for i in 0..lattice.len() {
        let p = lattice.position(i);
        for k in 0..Dim::<D>::STENCIL.len() {
            if lattice.bonds()[i] >> k & 1 == 0 {
                continue;
            }
            let j = lattice.partner(i, k);
            if j < i {
                continue;
            }
            let q = lattice.position(j);
            let (sp, sq) = (side(&p), side(&q));
            assert!(sp != 0.0 && sq != 0.0, "a particle on the cut");
            if (sp > 0.0) == (sq > 0.0) {
                continue;
            }
            let t = sp / (sp - sq);
            let r2: f64 = (0..D)
                .map(|d| (p[d] + t * (q[d] - p[d]) - c[d]).powi(2))
                .sum();
            if r2 <= radius * radius {
                n += 1;
            }
        }
    }
    n
}

/// 2D: a 400 x 400 lattice cut by a line 300 spacings long through its
/// middle. The count misses or adds at most the bonds that pass within a
/// bond length of the line's two ends, fewer than 4 at each (a line of
/// normal m crosses S(m) < 3.2 bonds per spacing): within 8 bonds of
/// S L / a, 0.9 % of the 900 counted.
#[test]
fn a_long_cut_in_2d_crosses_the_closed_form_count() {
    let a = 1e-3;
    let lattice = Lattice::<2>::new(&LatticeSpec::boxed(a, [400, 400])).unwrap();
    // off every row, column and diagonal of particle centres
    let c = [(200.0 + 0.1234) * a, (200.0 + 0.0567) * a];
    let half = 150.0 * a;
    for theta in [
        0.0, 7.5, 15.0, 18.4349, 22.5, 30.0, 33.3, 45.0, 60.0, 90.0, 123.0,
    ] {
        let m = normal_2d(theta);
        let counted = crossings(&lattice, c, m, half) as f64;
        let expected = bonds_cut::<2>(&m).unwrap() * 2.0 * half / a;
        println!("normal {theta:>8} deg: counted {counted}, closed form {expected:.2}");
        assert!(
            (counted - expected).abs() <= 8.0,
            "normal {theta} deg: counted {counted}, closed form {expected}"
        );
    }
}

/// 3D: a 48^3 lattice cut by a disk of radius 18 spacings through its
/// middle. The count misses or adds bonds near the rim only: about 900 of
/// the 6000 counted cross within a bond length of it (a band of 2 pi r
/// sqrt(2) a^2), and their count fluctuates by about sqrt(900) = 30, 0.5 %:
/// bound 1 %.
#[test]
fn a_wide_cut_in_3d_crosses_the_closed_form_count() {
    let lattice = Lattice::<3>::new(&LatticeSpec::boxed(1.0, [48, 48, 48])).unwrap();
    let c = [24.0 + 0.1234, 24.0 + 0.0567, 24.0 + 0.0311];
    let r = 18.0;
    for v in [
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [5.0, 3.0, 1.0],
        [2.0, 1.0, 0.0],
        [0.3, -0.7, 0.2],
    ] {
        let l: f64 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let m = v.map(|x: f64| x / l.sqrt());
        let counted = crossings(&lattice, c, m, r) as f64;
        let expected = bonds_cut::<3>(&m).unwrap() * std::f64::consts::PI * r * r;
        let rel = counted / expected - 1.0;
        println!("normal {v:?}: counted {counted}, closed form {expected:.1} ({rel:+.4})");
        assert!(rel.abs() <= 0.01, "normal {v:?}: {rel}");
    }
}

/// The paper's calibration of `w0` (Eqs. 23-24) is the cut along a
/// lattice axis: bond energy at break `w0 V^2`, each cut bond counted from
/// both ends, `S(axis)` bonds per cell cross-section `V / 2R`, gives `Gc`.
#[test]
fn the_calibration_is_the_cut_along_an_axis() {
    let elastic = Elastic {
        youngs_modulus: 70e9,
        poisson_ratio: 0.25,
        density: 2700.0,
    };
    let gc = 12.3;
    for (dim, section, a) in [
        (2, Section::PlaneStress { thickness: 2e-3 }, 1e-3),
        (3, Section::Solid, 2e-3),
    ] {
        let (w0, v, s_axis) = if dim == 2 {
            let k = calibrate::<2>(&elastic, section, a, BondModel::Nlbm).unwrap();
            let w0 = critical_bond_energy::<2>(gc, section, a).unwrap();
            (w0, k.cell_volume, bonds_cut::<2>(&[1.0, 0.0]).unwrap())
        } else {
            let k = calibrate::<3>(&elastic, section, a, BondModel::Nlbm).unwrap();
            let w0 = critical_bond_energy::<3>(gc, section, a).unwrap();
            (w0, k.cell_volume, bonds_cut::<3>(&[1.0, 0.0, 0.0]).unwrap())
        };
        assert_eq!(s_axis, if dim == 2 { 3.0 } else { 5.0 });
        let cross_section = v / a;
        let gamma_axis = 2.0 * w0 * v * v * s_axis / cross_section;
        assert!(
            (gamma_axis / gc - 1.0).abs() < 1e-14,
            "{dim}D: {gamma_axis}"
        );
    }
    assert_eq!(cut_energy::<2>(gc, &[0.0, 1.0]).unwrap(), gc);
    assert_eq!(cut_energy::<3>(gc, &[0.0, 0.0, 1.0]).unwrap(), gc);
}

/// The design notes' 2D values, in units of `w0 / 2R` (bonds per
/// spacing): 3.0, 3.154 and 2.83 at normals of 0, 22.5 and 45 deg, and
/// max/min about 1.12; the 3D {100} planes cut 5 and are the cheapest, and
/// max/min is at least 1.16.
#[test]
fn the_design_notes_values() {
    let s = |deg: f64| bonds_cut::<2>(&normal_2d(deg)).unwrap();
    assert!((s(0.0) - 3.0).abs() < 1e-15);
    assert!((s(22.5) - 3.154).abs() < 5e-4, "{}", s(22.5));
    assert!((s(45.0) - 2.0 * 2f64.sqrt()).abs() < 1e-15);
    let e2 = extremes::<2>();
    println!("2D: {e2:?}, max/min {}", e2.ratio());
    assert_eq!(e2.min.direction, [1, 1]);
    assert_eq!(e2.max.direction, [3, 1]);
    assert!((e2.max.bonds_cut - 10f64.sqrt()).abs() < 1e-14);
    assert!((e2.ratio() - 1.118).abs() < 1e-3, "{}", e2.ratio());

    let e3 = extremes::<3>();
    println!("3D: {e3:?}, max/min {}", e3.ratio());
    let named = named::<3>();
    let names: Vec<String> = named.iter().map(Cut::name).collect();
    assert_eq!(names, ["{100}", "{110}", "{111}"]);
    assert_eq!(named[0].bonds_cut, 5.0);
    assert!((named[1].bonds_cut - 4.0 * 2f64.sqrt()).abs() < 1e-14);
    assert!((named[2].bonds_cut - 3.0 * 3f64.sqrt()).abs() < 1e-14);
    assert_eq!(e3.min.direction, [1, 0, 0]);
    assert_eq!(e3.min.bonds_cut, 5.0);
    assert_eq!(e3.max.direction, [5, 3, 1]);
    assert!((e3.max.bonds_cut - 35f64.sqrt()).abs() < 1e-14);
    // the acceptance bound "at least 1.16": measured 1.183
    assert!(e3.ratio() >= 1.16);
    assert!((e3.ratio() - 35f64.sqrt() / 5.0).abs() < 1e-14);
}

/// The exact extremes bound a fine search: 2D every 0.001 deg over
/// [0, 90]; 3D 400 000 Fibonacci points on the sphere (about 0.2 deg
/// apart), whose minimum lies within the cusp's slope times that
/// distance of the exact one (S changes by at most sqrt(35) per radian).
#[test]
fn the_extremes_bound_a_fine_search() {
    let e2 = extremes::<2>();
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for k in 0..=90_000 {
        let (sn, cs) = (k as f64 * 1e-3).to_radians().sin_cos();
        let v = bonds_cut::<2>(&[cs, sn]).unwrap();
        lo = lo.min(v);
        hi = hi.max(v);
    }
    assert!(lo >= e2.min.bonds_cut - 1e-12 && lo <= e2.min.bonds_cut + 1e-12);
    assert!(hi <= e2.max.bonds_cut + 1e-12 && hi >= e2.max.bonds_cut - 1e-9);

    let e3 = extremes::<3>();
    let n = 400_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let step = (4.0 * std::f64::consts::PI / n as f64).sqrt();
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let (s, c) = (golden * i as f64).sin_cos();
        let m = [r * c, r * s, z];
        let len = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
        let v = bonds_cut::<3>(&m.map(|x| x / len)).unwrap();
        lo = lo.min(v);
        hi = hi.max(v);
    }
    println!("3D search: min {lo}, max {hi}; exact {e3:?}");
    let slope = 35f64.sqrt();
    assert!(lo >= e3.min.bonds_cut - 1e-12 && lo <= e3.min.bonds_cut + slope * step);
    assert!(hi <= e3.max.bonds_cut + 1e-12 && hi >= e3.max.bonds_cut - slope * step);
}
