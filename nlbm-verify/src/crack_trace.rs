//! Crack paths traced from a damage field in any direction (2D).
//!
//! The SEN plate's path ([`nlbm_cases::sen::CrackPath`]) is read column by
//! column and so only follows a crack that runs along +x. A mixed-mode crack
//! kinks and curves; this tracer follows it from a pre-crack tip wherever it
//! goes:
//!
//! 1. The damaged particles (`D > threshold`) form a graph: two are joined
//!    when they are lattice neighbours (axis or diagonal). Particles the
//!    caller excludes (near the loading pins) and the particles along the
//!    pre-crack itself (within 1.5 spacings of its line, behind the tip) are
//!    left out: the pre-crack damages its own neighbours, and through them
//!    the graph would run from one tip to the other.
//! 2. Seeds: damaged particles within 1.5 spacings of the tip.
//! 3. Shortest paths (Dijkstra, Euclidean steps of `2R` or `2R sqrt 2`) from
//!    the seeds; the crack is the path to the particle farthest along the
//!    graph, from the tip.
//! 4. A crack between two particle rows damages both rows, and the shortest
//!    path zig-zags between them: the polyline is the path smoothed by a
//!    three-point moving average, starting at the tip.
//!
//! Directions are total-least-squares lines through stretches of the
//! polyline, so that a zig-zag of half a spacing does not set them.

use nlbm_core::lattice::Lattice;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A crack traced from one tip.
#[derive(Debug, Clone, PartialEq)]
pub struct CrackTrace {
    /// The tip [m].
    pub tip: [f64; 2],
    /// Unit direction of the pre-crack out of the tip [-].
    pub outward: [f64; 2],
    /// Lattice spacing [m].
    pub spacing: f64,
    /// The polyline from the tip [m] (the tip first).
    pub points: Vec<[f64; 2]>,
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Traces the crack that grew from `tip` of the pre-crack `pre` (its two
/// ends [m]; `tip` is one of them). `damage` holds one value per particle;
/// `excluded(x)` removes particles at reference position `x` [m] from the
/// graph. An empty polyline (only the tip) when nothing grew.
pub fn trace(
    lattice: &Lattice<2>,
    damage: &[f64],
    threshold: f64,
    pre: [[f64; 2]; 2],
    tip: [f64; 2],
    excluded: &dyn Fn([f64; 2]) -> bool,
) -> CrackTrace {
    let a = lattice.spacing();
    let other = if dot(sub(pre[0], tip), sub(pre[0], tip)) > dot(sub(pre[1], tip), sub(pre[1], tip))
    {
        pre[0]
    } else {
        pre[1]
    };
    let back = sub(other, tip);
    let len = dot(back, back).sqrt();
    let outward = [-back[0] / len, -back[1] / len];
    let normal = [-outward[1], outward[0]];
    let n = lattice.len();
    let in_graph: Vec<bool> = (0..n)
        .map(|i| {
            if damage[i] <= threshold {
                return false;
            }
            let x = lattice.position(i);
            if excluded(x) {
                return false;
            }
            let r = sub(x, tip);
            let s = dot(r, outward);
            // along the pre-crack, behind the tip: its own damage (1.5
            // spacings: a crack through a particle row damages the rows
            // one spacing away on both sides)
            !(s < -0.5 * a && s > -len - a && dot(r, normal).abs() < 1.5 * a)
        })
        .collect();
    // Dijkstra on integer lengths (1000 per spacing): deterministic ties
    const AXIS: u64 = 1000;
    const DIAG: u64 = 1414;
    let mut dist = vec![u64::MAX; n];
    let mut prev = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    for i in 0..n {
        if in_graph[i] {
            let r = sub(lattice.position(i), tip);
            if dot(r, r).sqrt() <= 1.5 * a {
                dist[i] = 0;
                heap.push(Reverse((0u64, i)));
            }
        }
    }
    while let Some(Reverse((d, i))) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        let g = lattice.grid(i);
        for dx in -1i64..=1 {
            for dy in -1i64..=1 {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let (gx, gy) = (g[0] as i64 + dx, g[1] as i64 + dy);
                if gx < 0 || gy < 0 {
                    continue;
                }
                let Some(j) = lattice.particle_at([gx as usize, gy as usize]) else {
                    continue;
                };
                if !in_graph[j] {
                    continue;
                }
                let nd = d + if dx != 0 && dy != 0 { DIAG } else { AXIS };
                if nd < dist[j] {
                    dist[j] = nd;
                    prev[j] = i;
                    heap.push(Reverse((nd, j)));
                }
            }
        }
    }
    let far = (0..n)
        .filter(|&i| dist[i] != u64::MAX)
        .max_by_key(|&i| (dist[i], Reverse(i)));
    let mut raw = Vec::new();
    if let Some(mut i) = far {
        loop {
            raw.push(lattice.position(i));
            if prev[i] == usize::MAX {
                break;
            }
            i = prev[i];
        }
        raw.reverse();
    }
    let mut points = vec![tip];
    for k in 0..raw.len() {
        let lo = k.saturating_sub(1);
        let hi = (k + 1).min(raw.len() - 1);
        let m = (hi - lo + 1) as f64;
        let s = raw[lo..=hi]
            .iter()
            .fold([0.0, 0.0], |acc, p| [acc[0] + p[0], acc[1] + p[1]]);
        points.push([s[0] / m, s[1] / m]);
    }
    CrackTrace {
        tip,
        outward,
        spacing: a,
        points,
    }
}

impl CrackTrace {
    /// Arc length of the polyline from the tip to each point [m].
    pub fn arc(&self) -> Vec<f64> {
        let mut s = vec![0.0];
        for w in self.points.windows(2) {
            let d = sub(w[1], w[0]);
            s.push(s.last().copied().unwrap_or(0.0) + dot(d, d).sqrt());
        }
        s
    }

    /// Length of the traced crack [m].
    pub fn length(&self) -> f64 {
        self.arc().last().copied().unwrap_or(0.0)
    }

    /// Total-least-squares direction (unit) of the points with arc length
    /// in `[from, to]` [m], oriented from the first towards the last of
    /// them; `None` with fewer than two points.
    pub fn direction(&self, from: f64, to: f64) -> Option<[f64; 2]> {
        let arc = self.arc();
        let pts: Vec<[f64; 2]> = self
            .points
            .iter()
            .zip(&arc)
            .filter(|(_, &s)| s >= from - 1e-12 && s <= to + 1e-12)
            .map(|(p, _)| *p)
            .collect();
        if pts.len() < 2 {
            return None;
        }
        let m = pts.len() as f64;
        let c = pts
            .iter()
            .fold([0.0, 0.0], |acc, p| [acc[0] + p[0] / m, acc[1] + p[1] / m]);
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in &pts {
            let d = sub(*p, c);
            sxx += d[0] * d[0];
            sxy += d[0] * d[1];
            syy += d[1] * d[1];
        }
        // principal axis of the 2x2 scatter matrix
        let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let mut d = [theta.cos(), theta.sin()];
        let span = sub(pts[pts.len() - 1], pts[0]);
        if dot(d, span) < 0.0 {
            d = [-d[0], -d[1]];
        }
        Some(d)
    }

    /// Initiation angle [deg]: the direction from the tip to the centroid
    /// of the path points at distance `length / 2` to `length` [m] from it
    /// (and at most `2 length` along the path),
    /// against the pre-crack's outward direction, positive counter-clockwise
    /// (from `outward` towards `outward` turned +90 deg, the FEM reference's
    /// tip frame); NaN when no path point lies in that ring. A chord rather
    /// than a fit from the tip: the first path points are the seeds beside
    /// the tip, on either side of the pre-crack line, and would tilt a fit
    /// by up to half a spacing over `length`.
    pub fn initiation_angle(&self, length: f64) -> f64 {
        // the arc bound keeps a crack that curves back past the tip out
        let arc = self.arc();
        let ring: Vec<[f64; 2]> = self
            .points
            .iter()
            .zip(&arc)
            .filter(|(p, &s)| {
                let r = sub(**p, self.tip);
                let r = dot(r, r).sqrt();
                r >= 0.5 * length && r <= length && s <= 2.0 * length
            })
            .map(|(p, _)| *p)
            .collect();
        if ring.is_empty() {
            return f64::NAN;
        }
        let m = ring.len() as f64;
        let c = ring
            .iter()
            .fold([0.0, 0.0], |acc, p| [acc[0] + p[0] / m, acc[1] + p[1] / m]);
        let d = sub(c, self.tip);
        let o = self.outward;
        (o[0] * d[1] - o[1] * d[0]).atan2(dot(o, d)).to_degrees()
    }

    /// Direction (unit) of the last `length` [m] of the path, pointing
    /// away from the tip; `None` when it holds fewer than two points.
    pub fn final_direction(&self, length: f64) -> Option<[f64; 2]> {
        let total = self.length();
        self.direction(total - length, total)
    }
}

/// How far two crack paths from the same tip lie apart, over their
/// common arc length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathDistance {
    /// The shorter path's length [m].
    pub common: f64,
    /// The largest distance of a point of either path, within the common
    /// length from the tip, from the other path [m].
    pub max: f64,
    /// The mean of those distances over both paths' samples [m].
    pub mean: f64,
}

/// The distance between polylines `a` and `b` that start at the same tip
/// (each its first point) [m]: both sampled every `ds` [m] along their arc
/// up to the shorter one's length, each sample's distance taken to the
/// other polyline whole. The measure of the incremental-LEFM path
/// references' convergence study (`reference-data/fem/crack_paths.py`,
/// `compare_paths`). `None` when either path has no length.
pub fn path_distance(a: &[[f64; 2]], b: &[[f64; 2]], ds: f64) -> Option<PathDistance> {
    let length = |p: &[[f64; 2]]| {
        p.windows(2)
            .map(|w| dot(sub(w[1], w[0]), sub(w[1], w[0])).sqrt())
            .sum::<f64>()
    };
    let common = length(a).min(length(b));
    // false for NaN too
    let positive = |v: f64| v > 0.0;
    if !positive(common) || !positive(ds) {
        return None;
    }
    let n = ((common / ds).ceil() as usize).max(1) + 1;
    let (mut max, mut sum) = (0.0_f64, 0.0);
    for (from, to) in [(a, b), (b, a)] {
        for k in 0..n {
            let d = distance_to_polyline(point_at(from, common * k as f64 / (n - 1) as f64), to);
            max = max.max(d);
            sum += d;
        }
    }
    Some(PathDistance {
        common,
        max,
        mean: sum / (2 * n) as f64,
    })
}

/// The point at arc length `s` [m] along `poly` (its last point beyond
/// the end).
fn point_at(poly: &[[f64; 2]], s: f64) -> [f64; 2] {
    let mut left = s;
    for w in poly.windows(2) {
        let d = sub(w[1], w[0]);
        let l = dot(d, d).sqrt();
        if left <= l && l > 0.0 {
            let f = left / l;
            return [w[0][0] + f * d[0], w[0][1] + f * d[1]];
        }
        left -= l;
    }
    poly[poly.len() - 1]
}

/// The distance from `x` to the nearest point of `poly` [m].
fn distance_to_polyline(x: [f64; 2], poly: &[[f64; 2]]) -> f64 {
    let to_point = |p: [f64; 2]| dot(sub(x, p), sub(x, p)).sqrt();
    poly.windows(2).fold(to_point(poly[0]), |best, w| {
        let d = sub(w[1], w[0]);
        let l2 = dot(d, d);
        let t = if l2 > 0.0 {
            (dot(sub(x, w[0]), d) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best.min(to_point([w[0][0] + t * d[0], w[0][1] + t * d[1]]))
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use nlbm_core::lattice::LatticeSpec;

    /// Damage on the particles nearest to a polyline, as a crack leaves it.
    fn damaged_along(lat: &Lattice<2>, line: &[[f64; 2]]) -> Vec<f64> {
        let a = lat.spacing();
        (0..lat.len())
            .map(|i| {
                let x = lat.position(i);
                let near = line.windows(2).any(|w| {
                    let d = sub(w[1], w[0]);
                    let l2 = dot(d, d);
                    let t = (dot(sub(x, w[0]), d) / l2).clamp(0.0, 1.0);
                    let p = [w[0][0] + t * d[0], w[0][1] + t * d[1]];
                    let r = sub(x, p);
                    dot(r, r).sqrt() < 0.75 * a
                });
                if near {
                    0.375
                } else {
                    0.0
                }
            })
            .collect()
    }

    #[test]
    fn follows_a_kinked_crack_in_any_direction() {
        let lat = Lattice::new(&LatticeSpec::boxed(1.0, [80, 80])).unwrap();
        // pre-crack from (20, 40) to (40, 40); growth kinks by -60 deg at
        // the tip (40, 40), then turns to -90 deg (straight down)
        let tip = [40.0, 40.0];
        let k = (-60.0f64).to_radians();
        let bend = [tip[0] + 12.0 * k.cos(), tip[1] + 12.0 * k.sin()];
        let end = [bend[0], bend[1] - 25.0];
        let damage = damaged_along(&lat, &[[20.0, 40.0], tip, bend, end]);
        let t = trace(&lat, &damage, 0.3, [[20.0, 40.0], tip], tip, &|_| false);
        // tolerance: the damaged band is 1.5 spacings wide, so a fit over
        // 8 spacings can tilt by about atan(0.75 / 8) = 5 deg
        let init = t.initiation_angle(8.0);
        assert!((init - -60.0).abs() < 5.0, "initiation {init}");
        let d = t.final_direction(15.0).unwrap();
        let ang = d[1].atan2(d[0]).to_degrees();
        assert!((ang - -90.0).abs() < 5.0, "final direction {ang}");
        // the crack's length is 12 + 25 = 37 spacings; the smoothed
        // zig-zag, the cut corner and the band ends move it by a few
        assert!((t.length() - 37.0).abs() < 5.0, "length {}", t.length());
        // the pre-crack's own damage is not followed backwards
        assert!(t.points.iter().all(|p| p[0] > 38.0), "{:?}", t.points);
    }

    #[test]
    fn both_tips_of_an_inclined_crack_read_in_the_fem_tip_frame() {
        // the aa-plate's frame: a pre-crack along -45 deg through the
        // centre, growth kinked by -30 deg at both tips (point-symmetric,
        // as MTS gives it for K_II > 0 with the tip frame t out of the tip,
        // n = t turned +90 deg: reference-data/aa-plate/sif.meta.toml);
        // each tip must read -30 deg in its own frame, not +30 or 150
        let lat = Lattice::new(&LatticeSpec::boxed(1.0, [80, 80])).unwrap();
        let c = [40.0, 40.0];
        let t = [
            std::f64::consts::FRAC_1_SQRT_2,
            -std::f64::consts::FRAC_1_SQRT_2,
        ];
        let tips = [
            [c[0] + 12.0 * t[0], c[1] + 12.0 * t[1]],
            [c[0] - 12.0 * t[0], c[1] - 12.0 * t[1]],
        ];
        let kink = |tip: [f64; 2], out: [f64; 2]| {
            let (s, co) = (-30.0f64).to_radians().sin_cos();
            let d = [co * out[0] - s * out[1], s * out[0] + co * out[1]];
            [tip[0] + 15.0 * d[0], tip[1] + 15.0 * d[1]]
        };
        let ends = [kink(tips[0], t), kink(tips[1], [-t[0], -t[1]])];
        let damage = damaged_along(&lat, &[ends[1], tips[1], tips[0], ends[0]]);
        for k in 0..2 {
            let tr = trace(&lat, &damage, 0.3, tips, tips[k], &|_| false);
            // tolerance as above: the damaged band is 1.5 spacings wide,
            // a staircase on these diagonal directions
            let init = tr.initiation_angle(8.0);
            assert!((init - -30.0).abs() < 5.0, "tip {k}: initiation {init}");
        }
    }

    #[test]
    fn no_growth_gives_only_the_tip() {
        let lat = Lattice::new(&LatticeSpec::boxed(1.0, [40, 40])).unwrap();
        let damage = damaged_along(&lat, &[[10.0, 20.0], [20.0, 20.0]]);
        let t = trace(
            &lat,
            &damage,
            0.3,
            [[10.0, 20.0], [20.0, 20.0]],
            [20.0, 20.0],
            &|_| false,
        );
        // at most the particles right at the tip (within 1.5 spacings)
        assert!(t.length() < 2.0, "length {}", t.length());
    }

    #[test]
    fn path_distance_of_offset_and_kinked_paths() {
        // a line and its parallel 0.3 away, longer: 0.3 at every sample
        // within the shorter one's length
        let a = [[0.0, 0.0], [10.0, 0.0]];
        let b = [[0.0, 0.3], [12.0, 0.3]];
        let d = path_distance(&a, &b, 0.1).unwrap();
        assert!((d.common - 10.0).abs() < 1e-12, "{d:?}");
        assert!(
            (d.max - 0.3).abs() < 1e-12 && (d.mean - 0.3).abs() < 1e-12,
            "{d:?}"
        );
        // a path kinked by 90 deg after 5 against a straight one: the
        // kinked one's end (5 along the kink) lies 5 from the line, and
        // the line's end (10, 0) lies 5 from the kink's corner
        let k = [[0.0, 0.0], [5.0, 0.0], [5.0, 5.0]];
        let d = path_distance(&a, &k, 0.01).unwrap();
        assert!((d.common - 10.0).abs() < 1e-12, "{d:?}");
        assert!((d.max - 5.0).abs() < 1e-9, "{d:?}");
        // no length, no distance
        assert_eq!(path_distance(&a, &[[0.0, 0.0]], 0.1), None);
    }
}
