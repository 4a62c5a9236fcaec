//! Crack-direction tracking: a path constraint on the failure criterion
//! that makes a crack grow where the stress sends it instead of along the
//! lattice's cheapest directions (the remedy of smeared-crack finite
//! elements and of sequentially linear analysis: Cervera and Chiumenti
//! 2006; Slobbe, Hendriks and Rots, EFM 132, 2014).
//!
//! # Why
//!
//! The energy to cut a straight crack through the lattice has cusps at the
//! lattice directions ([`crate::cut_energy`]); with no loading rate to
//! smear them, the paper's model grows cracks along an axis or a diagonal
//! whatever the stress field asks. Tracking leaves the criterion deciding
//! *when* and *which* bond breaks, and restricts *where*: only bonds that
//! cross a crack's tracked path may break near it.
//!
//! # The rules (2D)
//!
//! - **Tips.** Every end of a pre-crack segment is a tip, heading outward
//!   along the segment, unless it lies at a free surface (no particle
//!   within three quarters of a spacing of the point one spacing beyond
//!   it: the mouth of an edge crack). A tip is the last point of its own
//!   path, a polyline.
//! - **Direction.** On every branch (after every event's solve), each
//!   active tip aims perpendicular to the largest principal stress of the
//!   strain averaged over the particles within [`Tracking::radius`]
//!   spacings of the tip and ahead of it ([`DirectionRule::PrincipalStress`]:
//!   of the two opposite directions the one closer to the heading; an
//!   isotropic average keeps the heading), or at the angle of largest hoop
//!   stress on the circle of that radius
//!   ([`DirectionRule::MaxTangentialStress`], the stress averaged over one
//!   spacing at each of 1 deg steps within 80 deg of the heading), or
//!   turned from the heading by the maximum-tangential-stress kink of the
//!   `K_II / K_I` that the half-disc average gives
//!   ([`DirectionRule::StressIntensity`]).
//! - **Breakable bonds.** A bond may break if it crosses a segment of any
//!   path (bridges left behind a tip), or the look-ahead segment of an
//!   active tip (from the tip [`Tracking::look_ahead`] spacings along its
//!   aim), or if both of its particles are farther than
//!   [`Tracking::radius`] spacings from every path and look-ahead segment
//!   (nucleation away from the cracks). Every other bond holds. The
//!   criterion then picks the event among the breakable bonds exactly as
//!   without tracking, so the event scheme stays exact and deterministic.
//! - **Growth.** A broken bond that crosses a tip's look-ahead segment
//!   moves that tip to the crossing point (the farthest one, when an event
//!   breaks several); the tip's heading becomes the aim it grew along.
//! - **Nucleation.** A broken bond away from every crack starts a crack at
//!   its midpoint with two tips heading both ways perpendicular to the
//!   principal stress averaged over the full disc there.
//! - **Arrest.** A tip stops for good when the end of its next look-ahead
//!   segment lies outside the body (a free surface: its path runs on to
//!   that end, so that the ligament left can break), or when that segment
//!   crosses another crack's path (two cracks meet: the tip joins the
//!   other path at the crossing point).
//! - **Branching** is not allowed: a tip grows one path.
//! - **The end.** When every tip has stopped, the event scheme stops
//!   ([`crate::solver::loading::Stop::Arrested`]): the cracks have run
//!   through, and what a prescribed drive would break after that is not a
//!   crack path.
//!
//! Positions are reference positions; distances on the lattice are in
//! spacings. Only 2D lattices are tracked: a 3D crack front (a curve of
//! tips kept smooth across the thickness) is not built.
//!
//! # Determinism and resuming
//!
//! The aims are recomputed from the branch and the checkpointed state
//! ([`TrackState`]: paths and tips with their headings), so a resumed run
//! aims exactly as the uninterrupted one did.

use crate::invalid::{InvalidParameter, Parameter};
use crate::lattice::Lattice;
use crate::space::{Dim, Space, Tensor};
use crate::strain::BondState;

use super::criterion::{BondLoad, BrokenBond, Critical, FailureCriterion, ScreenBound};

/// Default averaging radius [spacings].
pub const DEFAULT_RADIUS: f64 = 3.0;
/// Default look-ahead [spacings].
pub const DEFAULT_LOOK_AHEAD: f64 = 1.6;
/// Smallest averaging radius [spacings]: below about one and a half
/// spacings the average holds a handful of particles of one side.
pub const MIN_RADIUS: f64 = 1.5;
/// Look-ahead range [spacings]: at least one bond must cross it, and a
/// look-ahead much longer than the averaging radius outruns the direction.
pub const LOOK_AHEAD_RANGE: (f64, f64) = (1.0, 10.0);

/// How crack paths form.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CrackPath {
    /// Wherever the criterion breaks bonds (the paper's model).
    #[default]
    Lattice,
    /// Along tracked crack directions (module docs).
    Tracked(Tracking),
}

/// How a tip takes its direction from the stress field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DirectionRule {
    /// Perpendicular to the largest principal stress averaged over the
    /// half-disc ahead of the tip.
    PrincipalStress,
    /// Along the largest hoop stress on the circle around the tip. The
    /// stress is `mu (lambda_over_mu tr(eps) I + 2 eps)`: `lambda_over_mu`
    /// is `2 nu / (1 - nu)` in plane stress, `2 nu / (1 - 2 nu)` in plane
    /// strain [-].
    MaxTangentialStress {
        /// `lambda / mu` of the in-plane law [-].
        lambda_over_mu: f64,
    },
    /// The maximum-tangential-stress kink of the ratio `K_II / K_I` read
    /// from the stress averaged over the half-disc ahead of the tip: in
    /// the tip's frame (x along the heading) the singular fields average
    /// there to `<s_xy> / <s_yy> = (7 / 13) K_II / K_I` (the odd parts of
    /// each mode cancel; the radial factor is the same for both), and the
    /// kink is `2 atan((1 - sqrt(1 + 8 r^2)) / (4 r))`, `r = K_II / K_I`.
    /// `lambda_over_mu` as for [`DirectionRule::MaxTangentialStress`].
    StressIntensity {
        /// `lambda / mu` of the in-plane law [-].
        lambda_over_mu: f64,
    },
}

/// Settings of crack-direction tracking.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Radius of the stress average around a tip, and the distance from
    /// a crack beyond which bonds may nucleate a new one [spacings].
    pub radius: f64,
    /// Length of the segment ahead of a tip whose crossing bonds may break
    /// [spacings].
    pub look_ahead: f64,
    /// How a tip takes its direction.
    pub rule: DirectionRule,
    /// The pre-cracks, as segments `[start, end]` of reference positions
    /// [m]; their ends are the first tips.
    pub cracks: Vec<[[f64; 2]; 2]>,
}

impl Tracking {
    /// The default radius, look-ahead and rule for these pre-cracks.
    pub fn new(cracks: Vec<[[f64; 2]; 2]>) -> Self {
        Self {
            radius: DEFAULT_RADIUS,
            look_ahead: DEFAULT_LOOK_AHEAD,
            rule: DirectionRule::PrincipalStress,
            cracks,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`InvalidParameter`] naming `tracking_radius` (finite, >=
    /// [`MIN_RADIUS`]), `look_ahead` (in [`LOOK_AHEAD_RANGE`]) or a
    /// pre-crack coordinate that is not finite.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        if !(self.radius.is_finite() && self.radius >= MIN_RADIUS) {
            return Err(InvalidParameter {
                parameter: Parameter::TrackingRadius,
                value: self.radius,
                allowed: format!("must be a finite number >= {MIN_RADIUS} [spacings]"),
            });
        }
        let (lo, hi) = LOOK_AHEAD_RANGE;
        if !(self.look_ahead >= lo && self.look_ahead <= hi) {
            return Err(InvalidParameter {
                parameter: Parameter::LookAhead,
                value: self.look_ahead,
                allowed: format!("must lie in [{lo}, {hi}] [spacings]"),
            });
        }
        if let DirectionRule::MaxTangentialStress { lambda_over_mu }
        | DirectionRule::StressIntensity { lambda_over_mu } = self.rule
        {
            if !(lambda_over_mu.is_finite() && lambda_over_mu > -1.0) {
                return Err(InvalidParameter {
                    parameter: Parameter::PoissonRatio,
                    value: lambda_over_mu,
                    allowed: "lambda / mu of the hoop stress must be finite and > -1".into(),
                });
            }
        }
        if let Some(&v) = self
            .cracks
            .iter()
            .flatten()
            .flatten()
            .find(|v| !v.is_finite())
        {
            return Err(InvalidParameter {
                parameter: Parameter::CrackPath,
                value: v,
                allowed: "pre-crack coordinates must be finite [m]".into(),
            });
        }
        Ok(())
    }
}

/// One crack tip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tip {
    /// Index of its path in [`TrackState::paths`]; the tip is that path's
    /// last point.
    pub path: usize,
    /// The path it started from (the pre-crack, or its sibling's path for
    /// a nucleated crack), which it does not "meet".
    pub origin: usize,
    /// Unit direction of its last growth (of the pre-crack at first) [-].
    pub heading: [f64; 2],
    /// Whether it still grows.
    pub active: bool,
}

/// What tracking carries from one event to the next (the checkpointed
/// part).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackState {
    /// Polylines of reference positions [m]: the pre-cracks first, then one
    /// per tip.
    pub paths: Vec<Vec<[f64; 2]>>,
    /// The tips.
    pub tips: Vec<Tip>,
}

/// Tracking during a run: the settings, the state, and what is derived
/// from the current branch (each tip's aim, the breakable bonds).
#[derive(Debug, Clone)]
pub(crate) struct Tracker {
    params: Tracking,
    spacing: f64,
    origin: [f64; 2],
    counts: [usize; 2],
    state: TrackState,
    /// Unit aim of each tip on the current branch.
    aims: Vec<[f64; 2]>,
    /// Breakable-bond bits per particle, at each bond's lower end.
    mask: Vec<u32>,
}

impl Tracker {
    /// Tracking from the pre-cracks of `params`, or from `resume`.
    ///
    /// # Errors
    /// [`InvalidParameter`] for bad settings or a lattice that is not 2D.
    pub(crate) fn new<const D: usize>(
        params: &Tracking,
        lattice: &Lattice<D>,
        resume: Option<TrackState>,
    ) -> Result<Self, InvalidParameter>
    where
        Dim<D>: Space<D>,
    {
        params.validate()?;
        if D != 2 {
            return Err(InvalidParameter {
                parameter: Parameter::CrackPath,
                value: D as f64,
                allowed: "tracked crack paths are built for 2D lattices only (a 3D crack front \
                          is not implemented): use crack_path = \"lattice\" in 3D"
                    .into(),
            });
        }
        let o = lattice.origin();
        let c = lattice.counts();
        let mut t = Self {
            params: params.clone(),
            spacing: lattice.spacing(),
            origin: [o[0], o[1]],
            counts: [c[0], c[1]],
            state: TrackState::default(),
            aims: Vec::new(),
            mask: vec![0; lattice.len()],
        };
        t.state = match resume {
            Some(s) => s,
            None => t.initial(lattice),
        };
        Ok(t)
    }

    /// Paths and tips of the pre-cracks.
    fn initial<const D: usize>(&self, lattice: &Lattice<D>) -> TrackState
    where
        Dim<D>: Space<D>,
    {
        let mut s = TrackState::default();
        for c in &self.params.cracks {
            s.paths.push(c.to_vec());
        }
        for (k, &[a, b]) in self.params.cracks.iter().enumerate() {
            let Some(e) = unit(sub(b, a)) else { continue };
            for (p, h) in [(b, e), (a, scale(e, -1.0))] {
                let beyond = add(p, scale(h, self.spacing));
                s.paths.push(vec![p]);
                s.tips.push(Tip {
                    path: s.paths.len() - 1,
                    origin: k,
                    heading: h,
                    active: self.inside(lattice, beyond),
                });
            }
        }
        s
    }

    /// The checkpointed state.
    pub(crate) fn state(&self) -> &TrackState {
        &self.state
    }

    /// Whether a particle lies within three quarters of a spacing of `x`
    /// [m]: a point of the body (every point of a cell is within 0.71
    /// spacings of its particle; a point one spacing beyond a free edge is
    /// at least 1.5 from any).
    fn inside<const D: usize>(&self, lattice: &Lattice<D>, x: [f64; 2]) -> bool
    where
        Dim<D>: Space<D>,
    {
        let g = |d: usize| ((x[d] - self.origin[d]) / self.spacing - 0.5).round();
        let (gx, gy) = (g(0), g(1));
        if gx < 0.0 || gy < 0.0 {
            return false;
        }
        let grid: [usize; D] = std::array::from_fn(|d| if d == 0 { gx } else { gy } as usize);
        lattice.particle_at(grid).is_some_and(|p| {
            let y = lattice.position(p);
            (y[0] - x[0]).hypot(y[1] - x[1]) <= 0.75 * self.spacing
        })
    }

    /// The particles whose cells lie within `reach` [m] of the box of the
    /// points `a` and `b`.
    fn near_box<const D: usize>(
        &self,
        lattice: &Lattice<D>,
        a: [f64; 2],
        b: [f64; 2],
        reach: f64,
        mut visit: impl FnMut(usize),
    ) where
        Dim<D>: Space<D>,
    {
        let range = |d: usize| {
            let lo = (a[d].min(b[d]) - reach - self.origin[d]) / self.spacing - 0.5;
            let hi = (a[d].max(b[d]) + reach - self.origin[d]) / self.spacing - 0.5;
            let lo = lo.ceil().max(0.0) as usize;
            let hi = (hi.floor().max(-1.0) + 1.0) as usize;
            lo..hi.min(self.counts[d])
        };
        for gy in range(1) {
            for gx in range(0) {
                let grid: [usize; D] = std::array::from_fn(|d| if d == 0 { gx } else { gy });
                if let Some(p) = lattice.particle_at(grid) {
                    visit(p);
                }
            }
        }
    }

    /// The segments that constrain breakage: every path segment (a
    /// one-point path as a point) and every active tip's look-ahead.
    fn segments(&self) -> Vec<[[f64; 2]; 2]> {
        let mut out = Vec::new();
        for p in &self.state.paths {
            match p.len() {
                0 => {}
                1 => out.push([p[0], p[0]]),
                _ => out.extend(p.windows(2).map(|w| [w[0], w[1]])),
            }
        }
        for (t, aim) in self.state.tips.iter().zip(&self.aims) {
            if t.active {
                let p = self.tip_position(t);
                out.push([
                    p,
                    add(p, scale(*aim, self.params.look_ahead * self.spacing)),
                ]);
            }
        }
        out
    }

    fn tip_position(&self, t: &Tip) -> [f64; 2] {
        *self.state.paths[t.path]
            .last()
            .expect("a tip's path holds its position")
    }

    /// Aims every active tip on the branch of strains `strain` (per m of
    /// applied displacement: only directions are read) and forms the
    /// breakable bonds of `bonds`.
    pub(crate) fn aim<const D: usize>(
        &mut self,
        lattice: &Lattice<D>,
        bonds: &BondState<D>,
        strain: &[Tensor<D>],
    ) where
        Dim<D>: Space<D>,
    {
        self.aims = self
            .state
            .tips
            .iter()
            .map(|t| {
                if !t.active {
                    return t.heading;
                }
                let p = self.tip_position(t);
                match self.params.rule {
                    DirectionRule::PrincipalStress => self
                        .principal_crack_direction(lattice, strain, p, Some(t.heading))
                        .unwrap_or(t.heading),
                    DirectionRule::MaxTangentialStress { lambda_over_mu } => {
                        self.hoop_direction(lattice, strain, p, t.heading, lambda_over_mu)
                    }
                    DirectionRule::StressIntensity { lambda_over_mu } => {
                        self.kink_direction(lattice, strain, p, t.heading, lambda_over_mu)
                    }
                }
            })
            .collect();
        self.form_mask(lattice, bonds);
    }

    /// The strain averaged over the particles within `radius` [m] of `p`
    /// (only those ahead along `ahead`, if given); `None` with none.
    fn mean_strain<const D: usize>(
        &self,
        lattice: &Lattice<D>,
        strain: &[Tensor<D>],
        p: [f64; 2],
        radius: f64,
        ahead: Option<[f64; 2]>,
    ) -> Option<[f64; 3]>
    where
        Dim<D>: Space<D>,
    {
        let (mut sum, mut n) = ([0.0; 3], 0usize);
        self.near_box(lattice, p, p, radius, |i| {
            let x = lattice.position(i);
            let r = [x[0] - p[0], x[1] - p[1]];
            if r[0].hypot(r[1]) > radius || ahead.is_some_and(|h| dot2(r, h) <= 0.0) {
                return;
            }
            let e = &strain[i];
            sum[0] += e[0][0];
            sum[1] += e[1][1];
            sum[2] += 0.5 * (e[0][1] + e[1][0]);
            n += 1;
        });
        (n > 0).then(|| sum.map(|s| s / n as f64))
    }

    /// Perpendicular to the largest principal direction of the strain
    /// averaged within the radius of `p` (ahead along `heading`, if
    /// given), the one closer to `heading`; `None` for an isotropic or
    /// empty average.
    fn principal_crack_direction<const D: usize>(
        &self,
        lattice: &Lattice<D>,
        strain: &[Tensor<D>],
        p: [f64; 2],
        heading: Option<[f64; 2]>,
    ) -> Option<[f64; 2]>
    where
        Dim<D>: Space<D>,
    {
        let [a, c, b] = self.mean_strain(lattice, strain, p, self.radius_m(), heading)?;
        let (diff, shear) = (a - c, 2.0 * b);
        if diff.hypot(shear) <= 1e-12 * (a.abs() + c.abs() + b.abs()) {
            return None;
        }
        // the major axis of [[a, b], [b, c]] is at half the angle of
        // (a - c, 2b); the crack runs perpendicular to it (the principal
        // stress of an isotropic law shares the strain's axes)
        let theta = 0.5 * shear.atan2(diff);
        let d = [-theta.sin(), theta.cos()];
        Some(match heading {
            Some(h) if dot2(d, h) < 0.0 => scale(d, -1.0),
            _ => d,
        })
    }

    /// The direction of largest hoop stress `e_t . sigma . e_t` on the
    /// circle of the radius around `p`, within 80 deg of `heading`, the
    /// stress averaged over one spacing at each point.
    fn hoop_direction<const D: usize>(
        &self,
        lattice: &Lattice<D>,
        strain: &[Tensor<D>],
        p: [f64; 2],
        heading: [f64; 2],
        lambda_over_mu: f64,
    ) -> [f64; 2]
    where
        Dim<D>: Space<D>,
    {
        let base = heading[1].atan2(heading[0]);
        let mut best: Option<(f64, [f64; 2])> = None;
        for step in -80..=80 {
            let phi = base + (step as f64).to_radians();
            let er = [phi.cos(), phi.sin()];
            let q = add(p, scale(er, self.radius_m()));
            let Some([a, c, b]) = self.mean_strain(lattice, strain, q, self.spacing, None) else {
                continue;
            };
            let et = [-er[1], er[0]];
            let tr = lambda_over_mu * (a + c);
            let hoop = tr + 2.0 * (a * et[0] * et[0] + 2.0 * b * et[0] * et[1] + c * et[1] * et[1]);
            if best.is_none_or(|(h, _)| hoop > h) {
                best = Some((hoop, er));
            }
        }
        best.map_or(heading, |(_, d)| d)
    }

    /// The heading turned by the MTS kink of the `K_II / K_I` that the
    /// stress averaged over the half-disc ahead of `p` gives (see
    /// [`DirectionRule::StressIntensity`]); the heading itself when that
    /// average does not open the crack.
    fn kink_direction<const D: usize>(
        &self,
        lattice: &Lattice<D>,
        strain: &[Tensor<D>],
        p: [f64; 2],
        heading: [f64; 2],
        lambda_over_mu: f64,
    ) -> [f64; 2]
    where
        Dim<D>: Space<D>,
    {
        let Some([a, c, b]) = self.mean_strain(lattice, strain, p, self.radius_m(), Some(heading))
        else {
            return heading;
        };
        let (h, n) = (heading, [-heading[1], heading[0]]);
        // stress over mu of the averaged strain
        let tr = lambda_over_mu * (a + c);
        let s = |u: [f64; 2], v: [f64; 2]| {
            tr * dot2(u, v)
                + 2.0 * (a * u[0] * v[0] + b * (u[0] * v[1] + u[1] * v[0]) + c * u[1] * v[1])
        };
        let (opening, shear) = (s(n, n), s(h, n));
        if opening <= 0.0 {
            return heading;
        }
        let (sn, cs) = mts_kink(13.0 / 7.0 * shear / opening).sin_cos();
        [cs * h[0] - sn * h[1], sn * h[0] + cs * h[1]]
    }

    fn radius_m(&self) -> f64 {
        self.params.radius * self.spacing
    }

    /// The breakable bits (module docs) of the current paths and aims.
    fn form_mask<const D: usize>(&mut self, lattice: &Lattice<D>, bonds: &BondState<D>)
    where
        Dim<D>: Space<D>,
    {
        let n = lattice.len();
        let mut mask = vec![0u32; n];
        let mut near = vec![false; n];
        let radius = self.radius_m();
        let reach = radius.max(1.5 * self.spacing);
        let set = |mask: &mut [u32], i: usize, k: usize, j: usize| {
            if i < j {
                mask[i] |= 1 << k;
            } else {
                mask[j] |= 1 << lattice.opposite(k);
            }
        };
        for [a, b] in self.segments() {
            self.near_box(lattice, a, b, reach, |i| {
                let x = lattice.position(i);
                let xi = [x[0], x[1]];
                if distance_to_segment(xi, a, b) < radius {
                    near[i] = true;
                }
                if a == b {
                    return;
                }
                for k in bonds.intact_bonds(i) {
                    let j = lattice.partner(i, k);
                    let y = lattice.position(j);
                    if crossing(a, b, xi, [y[0], y[1]]).is_some() {
                        set(&mut mask, i, k, j);
                    }
                }
            });
        }
        for i in 0..n {
            if near[i] {
                continue;
            }
            for k in bonds.intact_bonds(i) {
                let j = lattice.partner(i, k);
                if !near[j] {
                    set(&mut mask, i, k, j);
                }
            }
        }
        self.mask = mask;
    }

    /// Whether every tip has stopped (and there was one).
    pub(crate) fn arrested(&self) -> bool {
        !self.state.tips.is_empty() && self.state.tips.iter().all(|t| !t.active)
    }

    /// Whether bond `k` of particle `i` (its lower end) may break on the
    /// current branch.
    #[inline]
    pub(crate) fn allows(&self, i: usize, k: usize) -> bool {
        self.mask[i] >> k & 1 == 1
    }

    /// Moves tips, starts cracks and stops tips for the bonds an event
    /// broke (`strain`: the branch they broke on).
    pub(crate) fn advance<const D: usize>(
        &mut self,
        lattice: &Lattice<D>,
        strain: &[Tensor<D>],
        broken: &[BrokenBond],
    ) where
        Dim<D>: Space<D>,
    {
        let ahead = self.params.look_ahead * self.spacing;
        let mut grow: Vec<Option<(f64, [f64; 2])>> = vec![None; self.state.tips.len()];
        for b in broken {
            let (x, y) = (lattice.position(b.particle), lattice.position(b.partner));
            let (x, y) = ([x[0], x[1]], [y[0], y[1]]);
            let mut on_tip = false;
            for (k, t) in self.state.tips.iter().enumerate() {
                if !t.active {
                    continue;
                }
                let p = self.tip_position(t);
                let end = add(p, scale(self.aims[k], ahead));
                if let Some(s) = crossing(p, end, x, y) {
                    on_tip = true;
                    if grow[k].is_none_or(|(f, _)| s > f) {
                        grow[k] = Some((s, lerp(p, end, s)));
                    }
                }
            }
            if on_tip {
                continue;
            }
            let mid = lerp(x, y, 0.5);
            let near = self
                .segments()
                .iter()
                .any(|&[a, c]| distance_to_segment(mid, a, c) < self.radius_m());
            if near {
                // a bridge behind a tip, or beside a crack started in
                // this event
                continue;
            }
            let d = self
                .principal_crack_direction(lattice, strain, mid, None)
                .unwrap_or_else(|| unit(sub(y, x)).map_or([1.0, 0.0], |e| [-e[1], e[0]]));
            let first = self.state.paths.len();
            for (h, origin) in [(d, first + 1), (scale(d, -1.0), first)] {
                self.state.paths.push(vec![mid]);
                self.state.tips.push(Tip {
                    path: self.state.paths.len() - 1,
                    origin,
                    heading: h,
                    active: true,
                });
                self.aims.push(h);
                grow.push(None);
            }
        }
        for (k, g) in grow.into_iter().enumerate() {
            let Some((_, to)) = g else { continue };
            let path = self.state.tips[k].path;
            self.state.paths[path].push(to);
            self.state.tips[k].heading = self.aims[k];
        }
        self.arrest(lattice);
    }

    /// Stops the tips that reached a free surface or another crack.
    fn arrest<const D: usize>(&mut self, lattice: &Lattice<D>)
    where
        Dim<D>: Space<D>,
    {
        let ahead = self.params.look_ahead * self.spacing;
        for k in 0..self.state.tips.len() {
            let t = self.state.tips[k];
            if !t.active {
                continue;
            }
            let p = self.tip_position(&t);
            let end = add(p, scale(t.heading, ahead));
            let mut meet: Option<(f64, [f64; 2])> = None;
            for (m, path) in self.state.paths.iter().enumerate() {
                if m == t.path || m == t.origin {
                    continue;
                }
                for w in path.windows(2) {
                    if let Some(s) = crossing(p, end, w[0], w[1]) {
                        if meet.is_none_or(|(f, _)| s < f) {
                            meet = Some((s, lerp(p, end, s)));
                        }
                    }
                }
            }
            if let Some((_, at)) = meet {
                self.state.paths[t.path].push(at);
                self.state.tips[k].active = false;
            } else if !self.inside(lattice, end) {
                // the bonds between the tip and the surface cross the
                // path's last segment, so the ligament can still break
                self.state.paths[t.path].push(end);
                self.state.tips[k].active = false;
            }
        }
    }
}

/// A failure criterion confined to the bonds a [`Tracker`] allows.
#[derive(Debug)]
pub(crate) struct Along<'a> {
    pub(crate) inner: &'a dyn FailureCriterion,
    /// `None`: no confinement (the inner criterion as it is).
    pub(crate) tracker: Option<&'a Tracker>,
}

impl FailureCriterion for Along<'_> {
    fn breaks(&self, load: &BondLoad) -> bool {
        self.inner.breaks(load)
    }
    fn critical(&self, unit: &BondLoad) -> Option<Critical> {
        self.inner.critical(unit)
    }
    fn screen(&self) -> Option<ScreenBound> {
        self.inner.screen()
    }
    fn allows(&self, particle: usize, bond: usize) -> bool {
        self.tracker.is_none_or(|t| t.allows(particle, bond)) && self.inner.allows(particle, bond)
    }
    fn validate(&self) -> Result<(), InvalidParameter> {
        self.inner.validate()
    }
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}
fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn scale(a: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] * s, a[1] * s]
}
fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn lerp(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    add(a, scale(sub(b, a), s))
}
fn unit(a: [f64; 2]) -> Option<[f64; 2]> {
    let n = a[0].hypot(a[1]);
    (n > 0.0 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

/// The maximum-tangential-stress kink angle [rad] of a tip with `K_II /
/// K_I = r` (Erdogan and Sih): `2 atan((1 - sqrt(1 + 8 r^2)) / (4 r))`,
/// negative for `r > 0` (counterclockwise positive), 0 for `r = 0`.
fn mts_kink(r: f64) -> f64 {
    if r == 0.0 {
        0.0
    } else {
        2.0 * ((1.0 - (1.0 + 8.0 * r * r).sqrt()) / (4.0 * r)).atan()
    }
}

/// Distance from `x` to the segment `a`-`b` [m].
fn distance_to_segment(x: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let e = sub(b, a);
    let l2 = dot2(e, e);
    let s = if l2 > 0.0 {
        (dot2(sub(x, a), e) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = lerp(a, b, s);
    (x[0] - q[0]).hypot(x[1] - q[1])
}

/// Where the segment `a`-`b` meets the segment `x`-`y`, as the fraction
/// along `a`-`b`, ends included (within round-off); `None` when they do
/// not meet or are parallel.
fn crossing(a: [f64; 2], b: [f64; 2], x: [f64; 2], y: [f64; 2]) -> Option<f64> {
    let (e, f) = (sub(b, a), sub(y, x));
    let den = cross2(e, f);
    if den.abs() <= 1e-14 * (dot2(e, e) * dot2(f, f)).sqrt() {
        return None;
    }
    let w = sub(x, a);
    let s = cross2(w, f) / den;
    let r = cross2(w, e) / den;
    const TOL: f64 = 1e-9;
    ((-TOL..=1.0 + TOL).contains(&s) && (-TOL..=1.0 + TOL).contains(&r))
        .then_some(s.clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two segments crossing at a known point, one touching at an end, one
    /// parallel: the fractions are exact geometry.
    #[test]
    fn crossing_fraction_is_the_meeting_point() {
        let s = crossing([0.0, 0.0], [2.0, 0.0], [0.5, -1.0], [0.5, 1.0]);
        assert_eq!(s, Some(0.25));
        let s = crossing([0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 1.0]);
        assert_eq!(s, Some(1.0));
        assert_eq!(
            crossing([0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [2.0, 1.0]),
            None
        );
        assert_eq!(
            crossing([0.0, 0.0], [2.0, 0.0], [3.0, -1.0], [3.0, 1.0]),
            None
        );
    }

    /// Erdogan and Sih's kink: 0 in mode I, -2 atan(1/2) = -53.13 deg at
    /// K_II = K_I, -2 atan(1 / sqrt(2)) = -70.53 deg in pure mode II,
    /// odd in K_II.
    #[test]
    fn the_mts_kink_has_its_textbook_values() {
        assert_eq!(mts_kink(0.0), 0.0);
        assert!((mts_kink(1.0).to_degrees() + 53.130_102).abs() < 1e-5);
        assert!((mts_kink(1e9).to_degrees() + 70.528_779).abs() < 1e-5);
        assert_eq!(mts_kink(-0.3), -mts_kink(0.3));
    }

    #[test]
    fn distance_to_a_segment_and_to_a_point() {
        assert!((distance_to_segment([1.0, 2.0], [0.0, 0.0], [3.0, 0.0]) - 2.0).abs() < 1e-15);
        assert!((distance_to_segment([5.0, 4.0], [0.0, 0.0], [2.0, 0.0]) - 5.0).abs() < 1e-15);
        assert!((distance_to_segment([3.0, 4.0], [0.0, 0.0], [0.0, 0.0]) - 5.0).abs() < 1e-15);
    }

    #[test]
    fn bad_settings_are_named() {
        let mut t = Tracking::new(vec![]);
        t.radius = 1.0;
        assert_eq!(
            t.validate().unwrap_err().parameter,
            Parameter::TrackingRadius
        );
        let mut t = Tracking::new(vec![]);
        t.look_ahead = 0.5;
        assert_eq!(t.validate().unwrap_err().parameter, Parameter::LookAhead);
        let t = Tracking::new(vec![[[0.0, f64::NAN], [1.0, 0.0]]]);
        assert_eq!(t.validate().unwrap_err().parameter, Parameter::CrackPath);
    }
}
