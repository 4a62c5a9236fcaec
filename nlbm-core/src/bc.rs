//! Boundary conditions: particle selections, fixed and prescribed
//! displacement components, tractions and body forces.
//!
//! Selections are made in reference coordinates. A selection that matches
//! no particle is an error, never a silent no-op, and so is a second
//! condition on a component that is already constrained.

use crate::invalid::{InvalidParameter, Parameter};
use crate::lattice::Lattice;
use crate::space::{Dim, Space, Vector};
use thiserror::Error;

/// A face of the lattice's bounding box: the outermost layer of present
/// particles along an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Face {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// `false` for the `*_min` face, `true` for `*_max`.
    pub max: bool,
}

impl Face {
    /// The `*_min` face along `axis`.
    pub fn min(axis: usize) -> Self {
        Self { axis, max: false }
    }

    /// The `*_max` face along `axis`.
    pub fn max(axis: usize) -> Self {
        Self { axis, max: true }
    }

    /// Parses `x_min`, `y_max`, ... for a lattice of dimension `D`.
    ///
    /// # Errors
    /// [`BoundaryError::UnknownFace`] listing the valid names.
    pub fn parse<const D: usize>(name: &str) -> Result<Self, BoundaryError>
    where
        Dim<D>: Space<D>,
    {
        let axes = <Dim<D> as Space<D>>::AXES;
        for (axis, a) in axes.iter().enumerate() {
            if name == format!("{a}_min") {
                return Ok(Self::min(axis));
            }
            if name == format!("{a}_max") {
                return Ok(Self::max(axis));
            }
        }
        Err(BoundaryError::UnknownFace {
            name: name.to_string(),
            valid: axes
                .iter()
                .flat_map(|a| [format!("{a}_min"), format!("{a}_max")])
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

/// A set of particles, described in reference coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Selection<const D: usize> {
    /// Every particle.
    All,
    /// The outermost particle layer on a face of the bounding box.
    Face(Face),
    /// Particles whose reference position lies in the closed box
    /// `[min, max]` [m] (widened by 1e-9 spacings against round-off).
    Box {
        /// Lower corner [m].
        min: Vector<D>,
        /// Upper corner [m].
        max: Vector<D>,
    },
    /// The particle nearest to a point [m] (lowest index on ties).
    Nearest(Vector<D>),
    /// Particles whose reference position lies strictly inside the disc
    /// (2D) or sphere (3D) of `radius` [m] about `center` [m]
    /// (`|x - center|^2 < radius^2`): a pin hole, a load pad.
    Ball {
        /// Centre [m].
        center: Vector<D>,
        /// Radius [m], > 0.
        radius: f64,
    },
}

/// Why a boundary condition cannot be applied.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BoundaryError {
    /// The selection matched no particle.
    #[error("selection {selection} matches no particle: check its coordinates against the body")]
    EmptySelection {
        /// The selection, printed.
        selection: String,
    },
    /// Unknown face name.
    #[error("unknown face `{name}`: expected one of {valid}")]
    UnknownFace {
        /// The name given.
        name: String,
        /// Valid names.
        valid: String,
    },
    /// Component index out of range.
    #[error("displacement component {component} does not exist in {dim}D (use 0..{dim})")]
    BadComponent {
        /// Component given.
        component: usize,
        /// Dimension.
        dim: usize,
    },
    /// A face axis out of range.
    #[error("face axis {axis} does not exist in {dim}D")]
    BadAxis {
        /// Axis given.
        axis: usize,
        /// Dimension.
        dim: usize,
    },
    /// Two conditions on one component of one particle.
    #[error(
        "particle {particle} at {position:?} m already has a condition on component {component}: \
         each component takes at most one fixed or prescribed value"
    )]
    Conflict {
        /// Particle index.
        particle: usize,
        /// Its reference position [m].
        position: Vec<f64>,
        /// Component.
        component: usize,
    },
    /// A non-finite number.
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
}

/// One prescribed displacement component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prescribed {
    /// Particle index.
    pub particle: usize,
    /// Component (0 = x, ...).
    pub component: usize,
    /// Current prescribed value [m].
    pub value: f64,
    /// Increment added per loading step by [`Boundary::advance`] [m/step].
    pub rate: f64,
}

/// The boundary conditions of a lattice: constrained components with their
/// values, and the external body force density on every particle.
#[derive(Debug, Clone)]
pub struct Boundary<const D: usize> {
    constrained: Vec<u8>,
    prescribed: Vec<Prescribed>,
    body_force: Vec<Vector<D>>,
}

impl<const D: usize> Boundary<D>
where
    Dim<D>: Space<D>,
{
    /// No constraints and no loads.
    pub fn new(lattice: &Lattice<D>) -> Self {
        Self {
            constrained: vec![0; lattice.len()],
            prescribed: Vec::new(),
            body_force: vec![[0.0; D]; lattice.len()],
        }
    }

    /// Resolves a selection to particle indices, in increasing order.
    ///
    /// # Errors
    /// [`BoundaryError::EmptySelection`] when nothing matches,
    /// [`BoundaryError::BadAxis`] for a face axis `>= D`.
    pub fn select(lattice: &Lattice<D>, sel: &Selection<D>) -> Result<Vec<usize>, BoundaryError> {
        let n = lattice.len();
        let picked: Vec<usize> = match sel {
            Selection::All => (0..n).collect(),
            Selection::Face(f) => {
                if f.axis >= D {
                    return Err(BoundaryError::BadAxis {
                        axis: f.axis,
                        dim: D,
                    });
                }
                let coord = |i: usize| lattice.grid(i)[f.axis];
                let target = if f.max {
                    (0..n).map(coord).max()
                } else {
                    (0..n).map(coord).min()
                };
                (0..n).filter(|&i| Some(coord(i)) == target).collect()
            }
            Selection::Box { min, max } => {
                for &c in min.iter().chain(max.iter()) {
                    InvalidParameter::finite(Parameter::SelectBox, c, "m")?;
                }
                let tol = 1e-9 * lattice.spacing();
                (0..n)
                    .filter(|&i| {
                        let x = lattice.position(i);
                        (0..D).all(|d| x[d] >= min[d] - tol && x[d] <= max[d] + tol)
                    })
                    .collect()
            }
            Selection::Nearest(p) => {
                for &c in p {
                    InvalidParameter::finite(Parameter::SelectNearest, c, "m")?;
                }
                let d2 = |i: usize| {
                    let x = lattice.position(i);
                    (0..D).map(|d| (x[d] - p[d]).powi(2)).sum::<f64>()
                };
                let best = (0..n).min_by(|&a, &b| d2(a).total_cmp(&d2(b)));
                best.into_iter().collect()
            }
            Selection::Ball { center, radius } => {
                for &c in center {
                    InvalidParameter::finite(Parameter::SelectCenter, c, "m")?;
                }
                InvalidParameter::positive(Parameter::SelectRadius, *radius, "m")?;
                let r2 = radius * radius;
                (0..n)
                    .filter(|&i| {
                        let x = lattice.position(i);
                        (0..D).map(|d| (x[d] - center[d]).powi(2)).sum::<f64>() < r2
                    })
                    .collect()
            }
        };
        if picked.is_empty() {
            return Err(BoundaryError::EmptySelection {
                selection: format!("{sel:?}"),
            });
        }
        Ok(picked)
    }

    /// Fixes `components` of the selected particles at zero displacement.
    /// Returns the number of particles selected.
    ///
    /// # Errors
    /// As [`Boundary::prescribe`].
    pub fn fix(
        &mut self,
        lattice: &Lattice<D>,
        sel: &Selection<D>,
        components: &[usize],
    ) -> Result<usize, BoundaryError> {
        let mut count = 0;
        for &c in components {
            count = self.prescribe(lattice, sel, c, 0.0, 0.0)?;
        }
        Ok(count)
    }

    /// Prescribes displacement `value` [m] of `component` on the selected
    /// particles, growing by `rate` [m/step] at each [`Boundary::advance`].
    /// Returns the number of particles selected.
    ///
    /// # Errors
    /// An empty selection, a component `>= D`, a non-finite value or rate,
    /// or a component that already carries a condition.
    pub fn prescribe(
        &mut self,
        lattice: &Lattice<D>,
        sel: &Selection<D>,
        component: usize,
        value: f64,
        rate: f64,
    ) -> Result<usize, BoundaryError> {
        self.prescribe_each(lattice, sel, &[(component, value, rate)])
    }

    /// Prescribes several components on the selected particles, particle
    /// by particle: for each selected particle (in increasing index) each
    /// `(component, value [m], rate [m/step])` of `components` in turn, as
    /// [`Boundary::prescribe`] one particle at a time would. The order of
    /// [`Boundary::prescribed`] is that of a loop over particles, then
    /// components (the loading driver sums reactions in this order).
    /// Returns the number of particles selected.
    ///
    /// # Errors
    /// As [`Boundary::prescribe`]; nothing is prescribed on error.
    pub fn prescribe_each(
        &mut self,
        lattice: &Lattice<D>,
        sel: &Selection<D>,
        components: &[(usize, f64, f64)],
    ) -> Result<usize, BoundaryError> {
        for &(component, value, rate) in components {
            if component >= D {
                return Err(BoundaryError::BadComponent { component, dim: D });
            }
            InvalidParameter::finite(Parameter::Displacement, value, "m")?;
            InvalidParameter::finite(Parameter::Rate, rate, "m/step")?;
        }
        let picked = Self::select(lattice, sel)?;
        let mut mask = 0u8;
        for &(component, ..) in components {
            if mask >> component & 1 == 1 {
                return Err(BoundaryError::Conflict {
                    particle: picked[0],
                    position: lattice.position(picked[0]).to_vec(),
                    component,
                });
            }
            mask |= 1 << component;
        }
        for &p in &picked {
            if let Some(&(component, ..)) = components
                .iter()
                .find(|c| self.constrained[p] >> c.0 & 1 == 1)
            {
                return Err(BoundaryError::Conflict {
                    particle: p,
                    position: lattice.position(p).to_vec(),
                    component,
                });
            }
        }
        for &p in &picked {
            for &(component, value, rate) in components {
                self.constrained[p] |= 1 << component;
                self.prescribed.push(Prescribed {
                    particle: p,
                    component,
                    value,
                    rate,
                });
            }
        }
        Ok(picked.len())
    }

    /// Applies traction `traction` [Pa] on a face, as the body force density
    /// `traction / spacing` [N/m^3] on its outermost particle layer (each
    /// face particle stands for a cell of depth `spacing`, so the total force
    /// is the traction times the face area). Returns the particles loaded.
    ///
    /// # Errors
    /// An empty face or a non-finite traction.
    pub fn traction(
        &mut self,
        lattice: &Lattice<D>,
        face: Face,
        traction: Vector<D>,
    ) -> Result<usize, BoundaryError> {
        let b: Vector<D> = std::array::from_fn(|d| traction[d] / lattice.spacing());
        for &t in &traction {
            InvalidParameter::finite(Parameter::Traction, t, "Pa")?;
        }
        self.body_force(lattice, &Selection::Face(face), b)
    }

    /// Adds body force density `b` [N/m^3] on the selected particles.
    /// Returns the particles loaded.
    ///
    /// # Errors
    /// An empty selection or a non-finite force.
    pub fn body_force(
        &mut self,
        lattice: &Lattice<D>,
        sel: &Selection<D>,
        b: Vector<D>,
    ) -> Result<usize, BoundaryError> {
        for &c in &b {
            InvalidParameter::finite(Parameter::BodyForce, c, "N/m^3")?;
        }
        let picked = Self::select(lattice, sel)?;
        for &p in &picked {
            for d in 0..D {
                self.body_force[p][d] += b[d];
            }
        }
        Ok(picked.len())
    }

    /// Advances every prescribed value by `steps` times its rate.
    pub fn advance(&mut self, steps: f64) {
        for p in &mut self.prescribed {
            p.value += p.rate * steps;
        }
    }

    /// The largest `|rate|` of the prescribed components [m/step] (0 when
    /// nothing moves): the loading driver's applied displacement is the
    /// increment count times it.
    pub fn reference_rate(&self) -> f64 {
        self.prescribed
            .iter()
            .map(|p| p.rate.abs())
            .fold(0.0, f64::max)
    }

    /// Bit `d` set when component `d` of the particle is constrained.
    pub fn constrained(&self) -> &[u8] {
        &self.constrained
    }

    /// Prescribed components with their values.
    pub fn prescribed(&self) -> &[Prescribed] {
        &self.prescribed
    }

    /// External body force density [N/m^3] on every particle.
    pub fn body_forces(&self) -> &[Vector<D>] {
        &self.body_force
    }

    /// Writes the prescribed values into `u` [m].
    pub fn impose(&self, u: &mut [Vector<D>]) {
        for p in &self.prescribed {
            u[p.particle][p.component] = p.value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::LatticeSpec;

    #[test]
    fn a_ball_selects_the_centres_strictly_inside() {
        let lat = Lattice::new(&LatticeSpec::boxed(1.0, [10, 10])).unwrap();
        // the four centres (4.5 | 5.5, 4.5 | 5.5) lie sqrt(1/2) from (5, 5);
        // the next ones sqrt(5/2) > 1
        let sel = Selection::Ball {
            center: [5.0, 5.0],
            radius: 1.0,
        };
        let p = Boundary::select(&lat, &sel).unwrap();
        assert_eq!(p.len(), 4);
        // a centre exactly on the circle is outside: about the centre
        // (4.5, 5.5), its four axis neighbours lie exactly 1 away
        let on = |radius: f64| Selection::Ball {
            center: [4.5, 5.5],
            radius,
        };
        assert_eq!(Boundary::select(&lat, &on(1.0)).unwrap().len(), 1);
        assert_eq!(Boundary::select(&lat, &on(1.0 + 1e-12)).unwrap().len(), 5);
        let bad = Selection::Ball {
            center: [5.0, 5.0],
            radius: 0.0,
        };
        assert!(matches!(
            Boundary::select(&lat, &bad),
            Err(BoundaryError::Invalid(_))
        ));
    }

    #[test]
    fn prescribe_each_orders_particles_then_components() {
        let lat = Lattice::new(&LatticeSpec::boxed(1.0, [4, 4])).unwrap();
        let sel = Selection::Face(Face::min(0));
        let comps = [(0, 0.0, 1.0), (1, 0.5, -1.0)];
        let mut a = Boundary::new(&lat);
        assert_eq!(a.prescribe_each(&lat, &sel, &comps).unwrap(), 4);
        // the same as prescribing one particle at a time
        let mut b = Boundary::new(&lat);
        for p in Boundary::select(&lat, &sel).unwrap() {
            for &(c, v, r) in &comps {
                b.prescribe(&lat, &Selection::Nearest(lat.position(p)), c, v, r)
                    .unwrap();
            }
        }
        assert_eq!(a.prescribed(), b.prescribed());
        assert_eq!(a.constrained(), b.constrained());
        // a second condition on a component is refused, and nothing is added
        let n = a.prescribed().len();
        assert!(matches!(
            a.prescribe_each(&lat, &sel, &[(1, 0.0, 0.0)]),
            Err(BoundaryError::Conflict { component: 1, .. })
        ));
        assert_eq!(a.prescribed().len(), n);
    }
}
