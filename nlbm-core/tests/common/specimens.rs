//! Small fracture specimens shared by the fracture and event tests.
#![allow(clippy::unwrap_used)]
#![allow(dead_code)]

use super::model;
use nlbm_core::prelude::*;

pub const A: f64 = 1e-3; // spacing [m]
pub const H: f64 = 1e-3; // plate thickness [m]
pub const GC: f64 = 10.0; // J/m^2
pub const NU: f64 = 0.2;

pub fn section_of<const D: usize>() -> Section {
    if D == 3 {
        Section::Solid
    } else {
        Section::PlaneStress { thickness: H }
    }
}

/// Bar along x: `u_x = 0` on x_min, one pin against the lateral rigid
/// motions, `u_x` driven at `rate` [m/increment] on x_max, laterals free.
pub fn bar<const D: usize>(counts: [usize; D], rate: f64) -> (Model<D>, Boundary<D>)
where
    Dim<D>: Space<D>,
{
    let m = model(
        &LatticeSpec::boxed(A, counts),
        NU,
        section_of::<D>(),
        BondModel::Nlbm,
    );
    let lat = &m.lattice;
    let ext: [f64; D] = std::array::from_fn(|d| counts[d] as f64 * A);
    let mut bc = Boundary::new(lat);
    bc.fix(lat, &Selection::Face(Face::min(0)), &[0]).unwrap();
    let mid: [f64; D] = std::array::from_fn(|d| if d == 0 { 0.0 } else { ext[d] / 2.0 });
    let lateral: Vec<usize> = (1..D).collect();
    bc.fix(lat, &Selection::Nearest(mid), &lateral).unwrap();
    if D == 3 {
        let mut p = mid;
        p[2] = ext[2];
        bc.fix(lat, &Selection::Nearest(p), &[1]).unwrap();
    }
    bc.prescribe(lat, &Selection::Face(Face::max(0)), 0, 0.0, rate)
        .unwrap();
    (m, bc)
}

pub fn sen_plate(
    nx: usize,
    ny: usize,
    notch: usize,
    rate: f64,
) -> (Model<2>, Boundary<2>, State<2>) {
    let m = model(
        &LatticeSpec::boxed(A, [nx, ny]),
        0.3,
        section_of::<2>(),
        BondModel::Nlbm,
    );
    let lat = &m.lattice;
    let mut bc = Boundary::new(lat);
    bc.prescribe(lat, &Selection::Face(Face::min(1)), 1, 0.0, -rate)
        .unwrap();
    bc.prescribe(lat, &Selection::Face(Face::max(1)), 1, 0.0, rate)
        .unwrap();
    bc.fix(lat, &Selection::Nearest([nx as f64 * A, 0.0]), &[0])
        .unwrap();
    let mut state = State::new(&m);
    let y = (ny / 2) as f64 * A;
    insert_crack(
        lat,
        &mut state.bonds,
        &Crack::Segment {
            start: [-A, y],
            end: [notch as f64 * A, y],
        },
    )
    .unwrap();
    (m, bc, state)
}

pub fn sen_failure() -> Failure {
    Failure::from_fracture_energy::<2>(GC, section_of::<2>(), A).unwrap()
}
