#!/usr/bin/env python3
"""Crack paths by incremental LEFM: the reference paths of nlbm's crack-path cases, by FEM.

Each crack grows in straight steps of length `da` along the maximum-tangential-stress (MTS,
Erdogan-Sih) kink angle
    theta_c = 2 atan((K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II))
in the tip frame (t = the direction of the crack's last segment out of the tip, n = t rotated
+90 deg; theta_c > 0 turns from t towards n, and K_II > 0 gives theta_c < 0). After every step
the plate is remeshed with the crack as a polyline of slit segments (gmsh; the mesh cut along
the crack by slit_fem.mesh_with_cut) and solved again (scikit-fem P2 triangles, plane stress,
direct solve); K_I and K_II come from the interaction integral on an annulus inside the last
segment (slit_fem.interaction_integral, radii in units of da), checked per step against a
second annulus and against displacement correlation (the meta file's sif_quality). The growth
stops before a step that would bring a tip within the specimen's end margin of its boundary
(or into its load or pin zone, see each specimen), or when K_I <= 0 at a tip.

Two-tip cracks (the central cracks of the AA plate and the orientation plate) grow at both
tips in every step, each tip along its own MTS angle: the specimens are point-symmetric, so
the two paths are each other's image under the 180 deg turn about the centre; their distance
from it is recorded as a check. The growth is quasi-static LEFM: at each crack state the load
is scaled so that the larger MTS equivalent factor K_eq = K_I cos^3(theta_c/2) - 1.5 K_II
cos(theta_c/2) sin(theta_c) equals K_Ic = sqrt(Gc E) (plane stress); the CSVs give K_I, K_II
at that critical load, and the load and load-point displacement themselves (the LEFM
load-displacement curve of the growth).

Specimens (SI units; the constants must match the Rust cases, each names its source):
  aa-plate      the Ayatollahi-Aliha diagonally loaded square plate (nlbm-cases/src/aa_plate.rs)
                at its five crack angles beta, rigid bonded pins; plate coordinates (edges on
                the axes, the load along (1, 1)/sqrt 2): the gated lattice plate is the same
                plate turned +45 deg about its centre (Orientation::LoadOnAxis);
  jenq-shah     the Jenq-Shah offset-notch beam's 2D section x-z (nlbm-cases/src/jenq_shah.rs)
                in three-point bending, plane stress, at the case's notch offset and at the
                offsets of its sensitivity study; written with y = z (up the depth);
  orientation   the inclined mode-I plate of the lattice-orientation case
                (nlbm-cases/src/orientation.rs) at the case's seven angles phi: the boundary on
                the affine field of uniaxial strain along n; the crack must grow straight (the
                script asserts it, ORIENTATION_* tolerances).

Mesh convergence of the path: every specimen configuration runs at two step lengths (DA_M and
DA_M / 2) and two mesh levels (MESH_LEVELS), four runs; the CSV is the finest (da / 2, fine)
and its meta file records, for each of the other three, the largest distance between its path
and the CSV's over their common arc length and the chord angles over the first CHORD_LENGTHS_M
of path (see `compare_paths`).

Usage: reference-data/fem/.venv/bin/python reference-data/fem/crack_paths.py [--specimen NAME]
       [--quick] [--out DIR]
(the venv as made by reference-data/fem/generate.sh; `bash reference-data/fem/generate.sh
crack-paths` runs all). Writes reference-data/<case>/crack_path_<config>.csv and
crack_path_<config>.meta.toml (atomically); --quick runs only the coarsest run of each
configuration and writes nothing unless --out is given (a trial).
"""

import argparse
import math
import os
import sys
import time

import numpy as np

import gmsh
from skfem import Basis, ElementTriP2, ElementVector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from generate import atomic_write, toml_text  # noqa: E402  (shared helpers)
from slit_fem import (components, displacement_correlation, embed_polylines,  # noqa: E402
                      gmsh_session, interaction_integral, mesh_with_cut, meta_header,
                      point_tags, solve_condensed, stiffness)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)  # reference-data/
SCRIPT = "reference-data/fem/crack_paths.py"

# --- growth and discretisation (shared by the specimens)
# Step lengths [m]: DA_M and DA_M / 2. 2 mm is the AA plate's standard lattice spacing and
# about two spacings of the orientation plate and the beam at their standard fidelities, so
# the finest run (1 mm) resolves each path at about a lattice spacing.
DA_M = 0.002
DA_FACTORS = [1.0, 0.5]
# Mesh levels: h_tip [da] within R_FINE [da] of every tip, growing by `grade` [m per m] to
# h_far [fraction of the specimen's size]; the fit window is in units of da, so a level is
# the same relative resolution at both step lengths.
MESH_LEVELS = {
    "coarse": {"h_tip_da": 1 / 8, "grade": 0.3, "h_far_size": 1 / 25},
    "fine": {"h_tip_da": 1 / 16, "grade": 0.2, "h_far_size": 1 / 40},
}
R_FINE = 0.5  # radius of the uniformly fine zone around a tip [da]
# K_I, K_II by the interaction integral on the annulus M_DOMAIN [da] about the tip: inside
# the last segment (it is da long; its start is a kink), so the faces in it are straight. It
# is the path's K; M_DOMAIN_CHECK (a second annulus) and displacement correlation on the
# last segment's face nodes (fit window R_*_FIT [da]) are recorded beside it as checks
# (domain independence; the independent extraction, which converges to it from below).
M_DOMAIN = (0.2, 0.6)
M_DOMAIN_CHECK = (0.1, 0.4)
R_MIN_FIT = 0.05
R_MAX_FIT = 0.4
MAX_STEPS = 400  # a guard against a run that never stops [-]
DELTA = 1e-6  # the prescribed unit displacement of each load [m] (linear problem)
GEOM_TOL = 1e-9  # [m]
# Chord lengths of the convergence record [m]: the path's direction over its first 5, 10 and
# 20 mm (about the first few lattice spacings, and the lattice's fit lengths).
CHORD_LENGTHS_M = [0.005, 0.010, 0.020]


def log(*a):
    print(*a, flush=True)


def rot90(t):
    return np.array([-t[1], t[0]])


def rotate(t, theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * t[0] - s * t[1], s * t[0] + c * t[1]])


def signed_angle(a, b):
    """Angle [rad] from direction a to direction b, positive counter-clockwise."""
    return math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])


def mts(kI, kII):
    """MTS kink angle theta_c [rad] (tip frame) and the equivalent mode-I factor K_eq (units of
    K). K_I <= 0 has no MTS kink (the tip is closed): NaNs."""
    if kI <= 0:
        return float("nan"), float("nan")
    if abs(kII) < 1e-12 * abs(kI):
        th = 0.0
    else:
        th = 2 * math.atan((kI - math.sqrt(kI ** 2 + 8 * kII ** 2)) / (4 * kII))
    keq = kI * math.cos(th / 2) ** 3 - 1.5 * kII * math.cos(th / 2) * math.sin(th)
    return th, keq


def threshold(fld, in_field, h_min, h_max, d_min, grade):
    """A gmsh Threshold field: h_min within d_min of in_field's set, growing by `grade` [m/m]."""
    ft = fld.add("Threshold")
    fld.setNumber(ft, "InField", in_field)
    fld.setNumber(ft, "SizeMin", h_min)
    fld.setNumber(ft, "SizeMax", h_max)
    fld.setNumber(ft, "DistMin", d_min)
    fld.setNumber(ft, "DistMax", d_min + (h_max - h_min) / grade)
    return ft


def point_distance_field(fld, pts):
    fd = fld.add("Distance")
    fld.setNumbers(fd, "PointsList", pts)
    return fd


def curve_distance_field(fld, curves):
    fd = fld.add("Distance")
    fld.setNumbers(fd, "CurvesList", curves)
    fld.setNumber(fd, "Sampling", 100)
    return fd


def polyline_distance(p, poly):
    """Distance [m] of point p to the polyline poly (k x 2)."""
    best = math.inf
    for a, b in zip(poly[:-1], poly[1:]):
        ab = b - a
        L2 = float(ab @ ab)
        s = 0.0 if L2 == 0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
        best = min(best, float(np.linalg.norm(p - (a + s * ab))))
    return best


def polyline_distances(x, poly):
    """Distances [m] of the points x (2 x n) to the polyline poly (k x 2), vectorised."""
    best = np.full(x.shape[1], np.inf)
    for a, b in zip(poly[:-1], poly[1:]):
        ab = b - a
        L2 = float(ab @ ab)
        s = np.clip(((x[0] - a[0]) * ab[0] + (x[1] - a[1]) * ab[1]) / L2, 0.0, 1.0)
        best = np.minimum(best, np.hypot(x[0] - a[0] - s * ab[0], x[1] - a[1] - s * ab[1]))
    return best


def arc_lengths(poly):
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])


def point_at(poly, s):
    """The point [m] at arc length s along poly (NaN beyond its end)."""
    sl = arc_lengths(poly)
    if s > sl[-1] + 1e-12:
        return np.array([np.nan, np.nan])
    k = min(int(np.searchsorted(sl, s, side="right")) - 1, len(poly) - 2)
    f = (s - sl[k]) / (sl[k + 1] - sl[k])
    return poly[k] + f * (poly[k + 1] - poly[k])


def resample(poly, s_max, ds):
    """Points every ds [m] along poly up to arc length s_max."""
    n = max(2, int(math.ceil(s_max / ds)) + 1)
    return np.array([point_at(poly, s) for s in np.linspace(0.0, s_max, n)])


# ----------------------------------------------------------------------------- specimens
class Specimen:
    """A plate with a crack that grows. Subclasses give the geometry, the loads, the tips and
    the stop rule; coordinates [m]."""

    case = ""          # reference-data/<case>/
    config = ""        # crack_path_<config>.csv
    e_mod = nu = thickness = gc = 0.0
    size = 0.0         # the specimen's size [m] that h_far is a fraction of
    end_margin = 0.0   # stop before a tip comes this close to the boundary [m]

    def kic(self):
        """Plane-stress toughness K_Ic = sqrt(Gc E) [Pa sqrt(m)]."""
        return math.sqrt(self.gc * self.e_mod)

    def crack_polyline(self, paths):
        """The crack as one polyline from the tip paths (each a list of points from its
        initial tip)."""
        raise NotImplementedError

    def outline(self, occ):
        """Builds the plate (without the crack); returns its surface as [(2, tag)]."""
        raise NotImplementedError

    def extra_size_fields(self, fld, h_far, grade):
        return []

    def loads(self, basis):
        """(u with the prescribed values, the prescribed dofs, load(f) -> P [N] of the unit
        solve from the nodal forces f per unit thickness, the unit load-point displacement [m])."""
        raise NotImplementedError

    def on_outline(self, x):
        """Whether x [m] (a boundary facet's midpoint) lies on the plate's outline."""
        raise NotImplementedError

    def stop_reason(self, x):
        """Why a tip at x [m] may not be reached, or None."""
        raise NotImplementedError


class AaPlate(Specimen):
    """The DLSP of nlbm-cases/src/aa_plate.rs in plate coordinates."""

    case = "aa-plate"
    W = 0.150             # WIDTH [m]
    T = 0.005             # THICKNESS [m]
    A = 0.0225            # HALF_CRACK [m]
    D_H = 0.010           # HOLE_DIAMETER [m]
    C = 0.020             # HOLE_OFFSET [m]
    PROTECT = 2 * 0.010   # PROTECT_RADIUS [m]: no bond within it of a hole centre breaks
    E_MOD = 2940e6        # YOUNGS_MODULUS [Pa]
    NU = 0.3              # POISSON_RATIO [-]
    GC = 601.7            # FRACTURE_ENERGY [J/m^2]
    BETAS_DEG = [0.0, 15.0, 30.0, 45.0, 62.5]  # BETAS_DEG [deg]
    # Stop 4 mm (two standard lattice spacings) before the plate edge: the ligament left must
    # hold the tip's fine zone and fit window, and the lattice's last particle rows.
    END_MARGIN = 0.004
    # The final direction's chord length [m]: the lattice case's FINAL_SPACINGS = 8 spacings at
    # the standard fidelity (2 mm).
    FINAL_LENGTH = 8 * 0.002

    def __init__(self, beta_deg):
        self.beta = beta_deg
        self.config = f"beta{beta_deg:g}"
        self.e_mod, self.nu, self.thickness, self.gc = self.E_MOD, self.NU, self.T, self.GC
        self.size = self.W
        self.end_margin = self.END_MARGIN
        phi = math.radians(-45.0 + beta_deg)
        self.t = np.array([math.cos(phi), math.sin(phi)])
        c = np.array([self.W / 2, self.W / 2])
        # tip 1 = centre + a t (out of it along +t), tip 2 = centre - a t (along -t)
        self.tips0 = [c + self.A * self.t, c - self.A * self.t]
        self.dirs0 = [self.t.copy(), -self.t]
        self.holes = [np.array([self.C, self.C]), np.array([self.W - self.C, self.W - self.C])]
        self.e_l = np.array([1.0, 1.0]) / math.sqrt(2)

    def crack_polyline(self, paths):
        return list(reversed(paths[1])) + list(paths[0])

    def outline(self, occ):
        sq = occ.addRectangle(0, 0, 0, self.W, self.W)
        h = [occ.addDisk(x, y, 0, self.D_H / 2, self.D_H / 2) for (x, y) in self.holes]
        plate, _ = occ.cut([(2, sq)], [(2, t) for t in h])
        return plate

    def extra_size_fields(self, fld, h_far, grade):
        # the hole boundaries carry the pin load: D_H / 16 there (as aa_plate_sif.py)
        occ_curves = []
        for (d, tag) in gmsh.model.getEntities(1):
            xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(d, tag)
            mid = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2])
            if min(np.linalg.norm(mid - hc) for hc in self.holes) < self.D_H:
                occ_curves.append(tag)
        fd = curve_distance_field(fld, occ_curves)
        return [threshold(fld, fd, min(h_far, self.D_H / 16), h_far, 0.0, grade)]

    def loads(self, basis):
        locs = basis.doflocs
        comp = components(basis)
        u = np.zeros(basis.N)
        on = [np.hypot(locs[0] - hc[0], locs[1] - hc[1]) < self.D_H / 2 + 1e-9 for hc in self.holes]
        u[on[0]] = -DELTA * self.e_l[comp[on[0]]]
        u[on[1]] = DELTA * self.e_l[comp[on[1]]]
        D = np.nonzero(on[0] | on[1])[0]

        def load(f):
            # pin load: the upper-right pin's force on the plate along e_L times the thickness
            return self.T * float(np.sum(f[on[1]] * self.e_l[comp[on[1]]]))

        # load-point displacement: the pins' relative displacement along e_L
        return u, D, load, 2 * DELTA

    def on_outline(self, x):
        # a hole's chords lie inside the circle by their sagitta, below 0.1 mm here
        return (min(x[0], x[1], self.W - x[0], self.W - x[1]) < GEOM_TOL
                or min(abs(np.linalg.norm(x - hc) - self.D_H / 2) for hc in self.holes) < 1e-4)

    def stop_reason(self, x):
        d_edge = min(x[0], x[1], self.W - x[0], self.W - x[1])
        if d_edge < self.end_margin:
            return f"within {self.end_margin} m of the plate edge"
        if min(np.linalg.norm(x - hc) for hc in self.holes) < self.PROTECT:
            return f"in a pin zone (within {self.PROTECT} m of a hole centre)"
        return None

    def summary(self, rows):
        tip1 = [r for r in rows if r["tip"] == 1]
        poly = np.array([[r["x_m"], r["y_m"]] for r in tip1])
        d_last = poly[-1] - poly[-2]
        d_last /= np.linalg.norm(d_last)
        out = {"initial_kink_deg": tip1[0]["kink_deg"]}
        for L in CHORD_LENGTHS_M[:2]:
            out[f"chord_{L*1e3:g}mm_deg"] = chord_angle(poly, self.dirs0[0], L)
        out["final_to_axis_deg"] = math.degrees(math.acos(min(1.0, abs(float(d_last @ self.e_l)))))
        # the chord over the path's last FINAL_LENGTH (the lattice case's 8 spacings at the
        # standard fidelity), to the loading axis
        s = arc_lengths(poly)
        if s[-1] > self.FINAL_LENGTH:
            ch = poly[-1] - point_at(poly, s[-1] - self.FINAL_LENGTH)
            ch /= np.linalg.norm(ch)
            out["final_16mm_to_axis_deg"] = math.degrees(math.acos(min(1.0, abs(float(ch @ self.e_l)))))
        out["sif_csv_theta0_deg"] = self.sif_csv_theta0()
        return out

    def sif_csv_theta0(self):
        """The MTS kink angle [deg] of reference-data/aa-plate/sif.csv at this beta (the
        straight crack by aa_plate_sif.py's displacement correlation on finer meshes), to
        compare with this script's first kink; NaN without the file."""
        path = os.path.join(ROOT, "aa-plate", "sif.csv")
        if not os.path.exists(path):
            return float("nan")
        for line in open(path).read().splitlines()[1:]:
            f = line.split(",")
            if abs(float(f[0]) - self.beta) < 1e-9:
                return float(f[3])
        return float("nan")


class JenqShahBeam(Specimen):
    """The 2D section x-z of nlbm-cases/src/jenq_shah.rs, written (x, y) with y = z."""

    case = "jenq-shah-beam"
    L = 0.3048            # LENGTH [m]
    H = 0.0702            # DEPTH [m]
    B = 0.0286            # THICKNESS [m]: the plane-stress thickness of the section
    A0 = 0.0351           # NOTCH_DEPTH [m]
    SPAN = 0.254          # SPAN [m]
    LOAD_X = 0.5 * 0.3048  # LOAD_X [m]
    NOTCH_OFFSET = 0.0254  # NOTCH_OFFSET [m] (the case's)
    OFFSETS = [0.0127, 0.0254, 0.0508]  # OFFSET_SENSITIVITY [m]
    E_MOD = 30e9          # YOUNGS_MODULUS [Pa]
    NU = 0.2              # POISSON_RATIO [-]
    GC = 20.7368          # FRACTURE_ENERGY [J/m^2]
    LOAD_ZONE = 0.0702 / 8  # LOAD_ZONE_DEPTH [m]: the lattice's crack path ends below it
    # The supports and the load line are one particle column wide in the lattice; here each is
    # a patch of that width at the standard fidelity's spacing (H / 24 = 2.925 mm): a point
    # load or support has no finite stiffness in 2D.
    PATCH = 0.0702 / 24
    END_MARGIN = 0.004  # as the AA plate: stop 4 mm before a free edge (the sides)

    def __init__(self, offset):
        self.offset = offset
        self.config = f"offset{offset*1e3:g}mm"
        self.e_mod, self.nu, self.thickness, self.gc = self.E_MOD, self.NU, self.B, self.GC
        self.size = self.H
        self.end_margin = self.END_MARGIN
        self.x_n = self.LOAD_X - offset
        self.mouth = np.array([self.x_n, 0.0])
        self.tips0 = [np.array([self.x_n, self.A0])]
        self.dirs0 = [np.array([0.0, 1.0])]
        self.supports = [self.LOAD_X - 0.5 * self.SPAN, self.LOAD_X + 0.5 * self.SPAN]

    def crack_polyline(self, paths):
        return [self.mouth] + list(paths[0])

    def outline(self, occ):
        # the bottom edge holds the two support patches and the crack mouth, the top edge the
        # load patch: their ends are corner points of the outline, so the patches are exact
        w = 0.5 * self.PATCH
        xs_bot = sorted([0.0, self.L, self.x_n] + [s + d for s in self.supports for d in (-w, 0.0, w)])
        xs_top = sorted([self.L, 0.0, self.LOAD_X - w, self.LOAD_X + w], reverse=True)
        pts = [(x, 0.0) for x in xs_bot] + [(x, self.H) for x in xs_top]
        tags = [occ.addPoint(x, y, 0) for (x, y) in pts]
        lines = [occ.addLine(a, b) for a, b in zip(tags, tags[1:] + tags[:1])]
        loop = occ.addCurveLoop(lines)
        return [(2, occ.addPlaneSurface([loop]))]

    def extra_size_fields(self, fld, h_far, grade):
        pts = point_tags([np.array([s + d * 0.5 * self.PATCH, 0.0]) for s in self.supports
                          for d in (-1, 1)]
                         + [np.array([self.LOAD_X + d * 0.5 * self.PATCH, self.H]) for d in (-1, 1)])
        assert len(pts) == 6, pts
        fd = point_distance_field(fld, pts)
        return [threshold(fld, fd, min(h_far, self.PATCH / 6), h_far, 0.0, grade)]

    def loads(self, basis):
        locs = basis.doflocs
        comp = components(basis)
        w = 0.5 * self.PATCH + 1e-9
        bot = np.abs(locs[1]) < GEOM_TOL
        top = np.abs(locs[1] - self.H) < GEOM_TOL
        left = bot & (np.abs(locs[0] - self.supports[0]) < w)
        right = bot & (np.abs(locs[0] - self.supports[1]) < w)
        load_p = top & (np.abs(locs[0] - self.LOAD_X) < w)
        # left support: u_z = 0 over the patch and u_x = 0 at its middle node (a pin); right
        # support: u_z = 0 (a roller); load patch: u_z = -delta, u_x free (a frictionless flat
        # punch, the lattice's driven line with u_x free)
        mid_left = np.nonzero(left & (comp == 0) & (np.abs(locs[0] - self.supports[0]) < GEOM_TOL))[0]
        assert len(mid_left) == 1, mid_left
        u = np.zeros(basis.N)
        dl = np.nonzero(load_p & (comp == 1))[0]
        u[dl] = -DELTA
        D = np.concatenate([np.nonzero((left | right) & (comp == 1))[0], mid_left, dl])

        def load(f):
            # the load: the patch's downward force on the beam times the thickness
            return -self.B * float(np.sum(f[dl]))

        return u, D, load, DELTA

    def on_outline(self, x):
        return min(x[0], x[1], self.L - x[0], self.H - x[1]) < GEOM_TOL

    def stop_reason(self, x):
        if x[1] > self.H - self.LOAD_ZONE:
            return f"in the load zone (within H/8 = {self.LOAD_ZONE} m of the top face)"
        if min(x[0], self.L - x[0], x[1]) < self.end_margin:
            return f"within {self.end_margin} m of a free edge"
        return None

    def summary(self, rows):
        poly = np.array([[r["x_m"], r["y_m"]] for r in rows])
        end = poly[-1]
        out = {"initial_kink_deg": rows[0]["kink_deg"]}
        for L in CHORD_LENGTHS_M[:2]:
            out[f"chord_{L*1e3:g}mm_deg"] = chord_angle(poly, self.dirs0[0], L)
        # the case's failure angle: the chord from the notch tip to the path's highest point,
        # from the vertical, positive towards +x (the load line)
        out["failure_angle_deg"] = math.degrees(math.atan2(end[0] - self.x_n, end[1] - self.A0))
        out["end_height_m"] = float(end[1])
        out["miss_distance_m"] = float(end[0] - self.LOAD_X)
        return out


class OrientationPlate(Specimen):
    """The plate of nlbm-cases/src/orientation.rs with the SEN plate's material."""

    case = "lattice-orientation"
    SIDE = 0.1            # SIDE [m]
    CRACK_FRACTION = 0.3  # CRACK_FRACTION [-]: 2a / L
    ANGLES = [0.0, 7.5, 15.0, 22.5, 30.0, 37.5, 45.0]  # ANGLES [deg]
    E_MOD = 69e9          # sen::YOUNGS_MODULUS [Pa]
    NU = 0.3              # sen::POISSON_RATIO [-]
    T = 1e-3              # sen::THICKNESS [m]
    GC = 48.0 * (1e-3 / 2) ** 3 * 1e-3 * 6.07e15  # sen::fracture_energy() [J/m^2]
    # Stop 4 mm before the driven boundary: the lattice leaves the particles within 2 spacings
    # of the outer edge out of its trace (1-1.7 mm at its 60-100 cells), and the ligament must
    # hold the tip's fine zone.
    END_MARGIN = 0.004
    # The straightness check's path length [m]: the lattice case fits each tip's direction
    # over 0.25 L of path (FIT_TO_SIDE in nlbm-verify's orientation case).
    CHECK_LENGTH = 0.25 * 0.1

    def __init__(self, phi_deg):
        self.phi = phi_deg
        self.config = f"phi{phi_deg:g}"
        self.e_mod, self.nu, self.thickness, self.gc = self.E_MOD, self.NU, self.T, self.GC
        self.size = self.SIDE
        self.end_margin = self.END_MARGIN
        p = math.radians(phi_deg)
        self.n = np.array([math.cos(p), math.sin(p)])
        t = rot90(self.n)
        a = 0.5 * self.CRACK_FRACTION * self.SIDE
        c = np.array([self.SIDE / 2, self.SIDE / 2])
        self.c = c
        self.tips0 = [c + a * t, c - a * t]
        self.dirs0 = [t, -t]

    def check_name(self):
        """The summary keys' name of the first CHECK_LENGTH of path (no dots: TOML keys)."""
        return f"first_{self.CHECK_LENGTH * 1e3:g}mm"

    def crack_polyline(self, paths):
        return list(reversed(paths[1])) + list(paths[0])

    def outline(self, occ):
        return [(2, occ.addRectangle(0, 0, 0, self.SIDE, self.SIDE))]

    def loads(self, basis):
        # u = delta (n . (x - c)) n / (L/2) on the whole outer boundary, both components
        locs = basis.doflocs
        comp = components(basis)
        bnd = np.zeros(basis.N, dtype=bool)
        bnd[basis.get_dofs().flatten()] = True  # every boundary dof, the crack faces too
        outer = bnd & ((np.abs(locs[0]) < GEOM_TOL) | (np.abs(locs[0] - self.SIDE) < GEOM_TOL)
                       | (np.abs(locs[1]) < GEOM_TOL) | (np.abs(locs[1] - self.SIDE) < GEOM_TOL))
        s = (self.n[0] * (locs[0] - self.c[0]) + self.n[1] * (locs[1] - self.c[1])) / (self.SIDE / 2)
        u = np.zeros(basis.N)
        u[outer] = DELTA * s[outer] * self.n[comp[outer]]
        D = np.nonzero(outer)[0]
        far = outer & (s > 0)

        def load(f):
            # the force of the boundary half ahead along n on the plate, along n, times T
            return self.T * float(np.sum(f[far] * self.n[comp[far]]))

        # load-point displacement: the farthest points' relative displacement along n
        return u, D, load, 2 * DELTA

    def on_outline(self, x):
        return min(x[0], x[1], self.SIDE - x[0], self.SIDE - x[1]) < GEOM_TOL

    def stop_reason(self, x):
        if min(x[0], x[1], self.SIDE - x[0], self.SIDE - x[1]) < self.end_margin:
            return f"within {self.end_margin} m of the driven boundary"
        return None

    def summary(self, rows):
        """Straightness of both tips' paths: over the first CHECK_LENGTH of growth (the
        lattice's fit length) and over the whole path (whose last steps feel the driven
        boundary, which is not symmetric about the crack)."""
        out = {"initial_kink_deg": [r["kink_deg"] for r in rows if r["step"] == 0]}
        for name, s_max in ((self.check_name(), self.CHECK_LENGTH), ("whole", math.inf)):
            seg, dev, chord = 0.0, 0.0, []
            for k in sorted({r["tip"] for r in rows}):
                t0, x0 = self.dirs0[k - 1], self.tips0[k - 1]
                mine = [r for r in rows if r["tip"] == k and r["arc_length_m"] <= s_max + 1e-12]
                seg = max([seg] + [abs(r["segment_angle_deg"]) for r in mine])
                for r in mine:
                    d = np.array([r["x_m"], r["y_m"]]) - x0
                    dev = max(dev, abs(float(d @ rot90(t0))))
                chord.append(mine[-1]["chord_angle_deg"])
            out[f"max_abs_segment_angle_{name}_deg"] = seg
            out[f"max_lateral_deviation_{name}_m"] = dev
            out[f"end_chord_{name}_deg"] = chord
        out["max_abs_kink_deg"] = max(abs(r["kink_deg"]) for r in rows if not math.isnan(r["kink_deg"]))
        return out


# Orientation check. At phi = 0 and 45 deg the plate is mirror-symmetric about the crack, so
# the path must be straight up to the discretisation's noise (measured: segments within 0.13
# deg on the coarsest run and 0.02 deg on the finest, tips within 0.01 mm of the crack line):
# SYMMETRIC_* allow twice the coarsest. At the other angles the square's edges are not
# symmetric about the crack: a small K_II (K_II/K_I ~ -0.004 at the initial crack) turns the
# path by up to 1.2 deg over its first 25 mm (5.7 deg in the last steps before the boundary,
# phi = 37.5), yet it stays within 0.31 mm of the crack line and its chord over the lattice's
# fit length 0.25 L within 0.1 deg: MAX_* bound these at half the standard fidelity's finest
# spacing (1 mm at 100 cells) and a tenth of the lattice gate's 5 deg. A path outside them is
# a fault of the script (a sign, a frame, a mesh), and the script stops without writing.
ORIENTATION_SYMMETRIC_PHI_DEG = (0.0, 45.0)
ORIENTATION_SYMMETRIC_MAX_SEGMENT_DEG = 0.25
ORIENTATION_SYMMETRIC_MAX_DEVIATION_M = 2e-5
ORIENTATION_MAX_CHORD_DEG = 0.5
ORIENTATION_MAX_DEVIATION_M = 5e-4


def chord_angle(poly, t0, length):
    """Angle [deg] of the chord from poly[0] to the point at arc length `length` along poly,
    against the direction t0 (positive counter-clockwise); NaN for a shorter path."""
    p = point_at(poly, length)
    if np.isnan(p[0]):
        return float("nan")
    return math.degrees(signed_angle(t0, p - poly[0]))


# ----------------------------------------------------------------------------- one crack state
def solve_state(spec, paths, dirs, da, level):
    """Meshes and solves the specimen with the crack of `paths`; returns per tip (K_I, K_II)
    [Pa sqrt(m) per N of load], the unit load P [N], the unit displacement [m] and mesh data."""
    lv = MESH_LEVELS[level]
    h_tip = lv["h_tip_da"] * da
    h_far = lv["h_far_size"] * spec.size
    grade = lv["grade"]
    tips = [p[-1] for p in paths]
    with gmsh_session() as occ:
        surf = spec.outline(occ)
        crack_group = embed_polylines(surf, [spec.crack_polyline(paths)])
        tip_tags = point_tags(tips)
        assert len(tip_tags) == len(tips), tip_tags
        fld = gmsh.model.mesh.field
        fields = [threshold(fld, point_distance_field(fld, tip_tags), h_tip, h_far,
                            R_FINE * da, grade)]
        fields += spec.extra_size_fields(fld, h_far, grade)
        fm = fld.add("Min")
        fld.setNumbers(fm, "FieldsList", fields)
        mesh = mesh_with_cut(fm, crack_group)
    check_cut(spec, mesh, np.array(spec.crack_polyline(paths)), tips)
    # order 2 integrates the P2 stiffness exactly (straight-sided triangles); the interaction
    # integral uses its own order-4 rule on the elements about each tip
    basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=2)
    K = stiffness(basis, spec.e_mod, spec.nu)  # plane stress, unit thickness
    u0, D, load, disp = spec.loads(basis)
    u = solve_condensed(K, np.zeros(basis.N), u0, D, symmetric=True)
    P = load(K @ u)
    ks = []
    for tip, tt in zip(tips, dirs):
        tip = np.asarray(tip)
        kI, kII = interaction_integral(basis, u, tip, tt, spec.e_mod, spec.nu,
                                       M_DOMAIN[0] * da, M_DOMAIN[1] * da)
        kI2, kII2 = interaction_integral(basis, u, tip, tt, spec.e_mod, spec.nu,
                                         M_DOMAIN_CHECK[0] * da, M_DOMAIN_CHECK[1] * da)
        dI, dII, _ = displacement_correlation(basis, u, tip, tt, R_MAX_FIT * da, spec.e_mod,
                                              R_MIN_FIT * da, R_MAX_FIT * da)
        k = math.hypot(kI, kII)
        ks.append({"KI": kI / P, "KII": kII / P,
                   "domain_change": math.hypot(kI2 - kI, kII2 - kII) / k,
                   "dc_change": math.hypot(dI - kI, dII - kII) / k})
    return ks, P, disp, {"n_dofs": int(basis.N), "n_elements": int(mesh.t.shape[1]),
                         "h_tip_m": h_tip, "h_far_m": h_far}


def check_cut(spec, mesh, poly, tips):
    """The mesh is cut exactly along the crack: one node at each tip, two at every other
    vertex of the polyline (kinks, and a mouth on the outer boundary), crack-face boundary
    facets of twice the crack's length, and every other boundary facet on the specimen's
    outline."""
    for k, v in enumerate(poly):
        n = int(np.sum(np.hypot(mesh.p[0] - v[0], mesh.p[1] - v[1]) < GEOM_TOL))
        is_tip = any(np.linalg.norm(v - np.asarray(tp)) < GEOM_TOL for tp in tips)
        assert n == (1 if is_tip else 2), f"crack vertex {k} at {v}: {n} nodes"
    bf = mesh.boundary_facets()
    a, b = mesh.p[:, mesh.facets[0, bf]], mesh.p[:, mesh.facets[1, bf]]
    mid = 0.5 * (a + b)
    length = np.linalg.norm(b - a, axis=0)
    on_crack = polyline_distances(mid, poly) < GEOM_TOL
    crack_len = float(arc_lengths(poly)[-1])
    assert abs(length[on_crack].sum() - 2 * crack_len) < 1e-9 * crack_len, \
        (length[on_crack].sum(), 2 * crack_len)
    off = [mid[:, j] for j in np.nonzero(~on_crack)[0] if not spec.on_outline(mid[:, j])]
    assert not off, f"boundary facets off the crack and the outline: {off[:4]}"


def grow(spec, da, level):
    """Grows the crack of `spec` by MTS steps of da [m] on mesh `level` until it stops; returns
    the CSV rows, the stop reason and per-step mesh data."""
    paths = [[np.array(p, dtype=float)] for p in spec.tips0]
    dirs = [np.array(d, dtype=float) for d in spec.dirs0]
    kic = spec.kic()
    rows, meshes = [], []
    reason = None
    for step in range(MAX_STEPS + 1):
        t0 = time.time()
        ks, P, disp, minfo = solve_state(spec, paths, dirs, da, level)
        kinks, keqs = [], []
        for kk in ks:
            th, keq = mts(kk["KI"], kk["KII"])
            kinks.append(th)
            keqs.append(keq)
        # the critical load: the first tip to reach K_Ic (both at once for the symmetric plates)
        p_c = kic / max(keqs) if all(k > 0 for k in keqs) else float("nan")
        new = []
        for k, th in enumerate(kinks):
            if math.isnan(th):
                reason = reason or f"K_I <= 0 at tip {k + 1}"
                continue
            d = rotate(dirs[k], th)
            new.append((paths[k][-1] + da * d, d))
            r = spec.stop_reason(new[-1][0])
            if r and not reason:
                reason = f"tip {k + 1}: the next step would end {r}"
        for k, kk in enumerate(ks):
            kI, kII = kk["KI"], kk["KII"]
            poly = np.array(paths[k])
            x = poly[-1]
            s = float(arc_lengths(poly)[-1])
            seg = math.degrees(signed_angle(spec.dirs0[k], dirs[k]))
            chord = math.degrees(signed_angle(spec.dirs0[k], x - poly[0])) if step else 0.0
            rows.append({"tip": k + 1, "step": step, "x_m": float(x[0]), "y_m": float(x[1]),
                         "arc_length_m": s, "KI_Pa_sqrt_m": kI * p_c, "KII_Pa_sqrt_m": kII * p_c,
                         "kink_deg": math.degrees(kinks[k]), "segment_angle_deg": seg,
                         "chord_angle_deg": chord, "critical_load_N": p_c,
                         "critical_displacement_m": disp * p_c / P,
                         "domain_change": kk["domain_change"], "dc_change": kk["dc_change"]})
        meshes.append(minfo)
        log(f"  {spec.case} {spec.config} da {da*1e3:g} mm {level} step {step}: "
            + ", ".join(f"tip {k+1} ({paths[k][-1][0]*1e3:.2f}, {paths[k][-1][1]*1e3:.2f}) mm "
                        f"KII/KI {ks[k]['KII']/ks[k]['KI']:+.4f} kink {math.degrees(kinks[k]):+.2f} deg"
                        for k in range(len(ks)))
            + f", P_c {p_c:.4g} N, {minfo['n_dofs']} dofs, {time.time() - t0:.1f} s")
        if reason:
            break
        for k, (x, d) in enumerate(new):
            paths[k].append(x)
            dirs[k] = d
    else:
        reason = f"MAX_STEPS = {MAX_STEPS} reached"
    return rows, reason, meshes


# ----------------------------------------------------------------------------- comparison
def tip_path(rows, tip=1):
    return np.array([[r["x_m"], r["y_m"]] for r in rows if r["tip"] == tip])


def compare_paths(ref, other, t0):
    """Distance between two paths from the same initial tip over their common arc length:
    the largest distance of a point of either (sampled every 0.1 mm) from the other polyline
    [m], and the chord angles [deg] of both over CHORD_LENGTHS_M."""
    s_common = min(arc_lengths(ref)[-1], arc_lengths(other)[-1])
    ds = 1e-4
    a = resample(ref, s_common, ds)
    b = resample(other, s_common, ds)
    dmax = max(polyline_distances(a.T, other).max(), polyline_distances(b.T, ref).max())
    out = {"common_arc_length_m": float(s_common), "max_distance_m": float(dmax)}
    for L in CHORD_LENGTHS_M:
        out[f"chord_{L*1e3:g}mm_deg"] = chord_angle(other, t0, L)
        out[f"chord_{L*1e3:g}mm_minus_reference_deg"] = chord_angle(other, t0, L) - chord_angle(ref, t0, L)
    return out


def symmetry_distance(spec, rows):
    """Two-tip plates: the largest distance [m] between tip 2's path and the image of tip 1's
    under the 180 deg turn about the plate centre (the specimens' point symmetry)."""
    if len({r["tip"] for r in rows}) < 2:
        return None
    p1, p2 = tip_path(rows, 1), tip_path(rows, 2)
    c = 0.5 * (spec.tips0[0] + spec.tips0[1])
    img = 2 * c - p1
    return float(max(np.linalg.norm(img - p2, axis=1)))


# ----------------------------------------------------------------------------- output
COLUMNS = [
    ("tip", "tip", "the tip [-] (two-tip cracks: 1 grows from centre + a t, 2 from centre - a t)", "d"),
    ("step", "step", "growth steps taken [-]; row 0 is the initial crack", "d"),
    ("x_m", "x_m", "tip position x [m]", ".9e"),
    ("y_m", "y_m", "tip position y [m]", ".9e"),
    ("arc_length_m", "arc_length_m", "path length grown from the initial tip [m]", ".9e"),
    ("KI_Pa_sqrt_m", "KI_Pa_sqrt_m", "K_I at the critical load [Pa m^0.5]", ".8e"),
    ("KII_Pa_sqrt_m", "KII_Pa_sqrt_m", "K_II at the critical load [Pa m^0.5] (tip frame)", ".8e"),
    ("kink_deg", "kink_deg", "MTS kink angle theta_c at this tip [deg] (tip frame; the next "
     "step's turn)", ".6f"),
    ("segment_angle_deg", "segment_angle_deg", "direction of the crack's last segment at this "
     "tip against the initial crack direction at the tip [deg], counter-clockwise positive", ".6f"),
    ("chord_angle_deg", "chord_angle_deg", "direction of the chord from the initial tip to this "
     "tip against the initial crack direction [deg], counter-clockwise positive", ".6f"),
    ("critical_load_N", "critical_load_N", "load at which the larger MTS K_eq reaches K_Ic [N]", ".8e"),
    ("critical_displacement_m", "critical_displacement_m", "load-point displacement at that "
     "load [m]", ".8e"),
]


def csv_text(rows):
    lines = [",".join(c[1] for c in COLUMNS)]
    for r in rows:
        lines.append(",".join(format(r[c[0]], c[3]) for c in COLUMNS))
    return "\n".join(lines) + "\n"


def clean(v):
    """A TOML-able value (None -> "none", numpy scalars -> float)."""
    if v is None:
        return "none"
    if isinstance(v, (list, tuple)):
        return [clean(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        return float(v)
    return v


def write_outputs(spec, runs, out_root, t_start, command):
    """Writes the finest run's CSV and the meta file with the convergence record."""
    ref_key = (min(DA_FACTORS), "fine")
    ref = runs[ref_key]
    rows = ref["rows"]
    out_dir = os.path.join(out_root, spec.case)
    name = f"crack_path_{spec.config}"
    atomic_write(os.path.join(out_dir, name + ".csv"), csv_text(rows))
    lv = {k: dict(v) for k, v in MESH_LEVELS.items()}
    doc = meta_header(
        f"Crack path by incremental LEFM (MTS kinks, remeshed slit crack) of nlbm's {spec.case} "
        f"case, {spec.config}", spec.case, len(rows), SCRIPT,
        "gmsh (Python API, OCC kernel), the crack a polyline of slit segments embedded in the "
        "mesh and cut by slit_fem.split_along_edges (each crack node duplicated per fan of "
        "triangles the crack separates), remeshed every step", t_start, data_file=name + ".csv",
        regenerate=command, run_wall_time_s=round(sum(r["wall_s"] for r in runs.values()), 1))
    problem = spec_problem(spec)
    doc += [("problem", problem, False), ("growth", {
        "criterion": "maximum tangential stress (Erdogan-Sih): theta_c = 2 atan((K_I - "
                     "sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)) in the tip frame (t = the last "
                     "segment's direction out of the tip, n = t rotated +90 deg, theta_c > 0 "
                     "from t towards n); every tip grows one straight step of da along it per "
                     "step",
        "critical_load": "the load scaled so that max over the tips of K_eq = K_I cos^3(theta_c/2)"
                         " - 1.5 K_II cos(theta_c/2) sin(theta_c) equals K_Ic = sqrt(Gc E) "
                         "(plane stress)",
        "K_Ic_Pa_sqrt_m": spec.kic(),
        "sif_method": f"interaction (M-) integral, domain form with the plane-stress Williams "
                      f"fields of unit K_I and K_II as auxiliary fields, q a cosine ramp over the "
                      f"annulus r in [{M_DOMAIN[0]}, {M_DOMAIN[1]}] da about the tip (inside the "
                      f"last straight segment), K = E M / 2",
        "sif_checks": f"per step and tip: the M-integral on a second annulus [{M_DOMAIN_CHECK[0]}, "
                      f"{M_DOMAIN_CHECK[1]}] da, and displacement correlation on the last "
                      f"segment's P2 face nodes (plane stress K = E/8 sqrt(2 pi / r) [u], "
                      f"straight-line fit over r in [{R_MIN_FIT}, {R_MAX_FIT}] da); their "
                      f"largest distance from the path's K, |dK| / |K|, is in sif_quality",
        "stop": "before a step that would end a tip within the specimen's end margin of its "
                "boundary or in its excluded zone (see problem.stop_rule), or with K_I <= 0; "
                "two-tip cracks stop at both tips when one must",
        "da_m": ref["da"], "mesh_level": "fine",
        "h_tip_m": MESH_LEVELS["fine"]["h_tip_da"] * ref["da"],
        "h_far_m": MESH_LEVELS["fine"]["h_far_size"] * spec.size,
        "fine_zone_radius_m": R_FINE * ref["da"],
        "mesh_levels": str(lv) + " (h_tip in da, h_far in the specimen's size "
                       f"{spec.size} m, grade: growth of the size per unit distance)",
        "steps": max(r["step"] for r in rows),
        "stop_reason": ref["reason"],
        "n_dofs_first_last": [ref["meshes"][0]["n_dofs"], ref["meshes"][-1]["n_dofs"]],
        "contact": "none: linear LEFM, the crack faces may overlap where K_I is small (not "
                   "modelled)",
    }, False), ("columns", {c[1]: c[2] for c in COLUMNS}, False)]
    summ = {k: clean(v) for k, v in spec.summary(rows).items()}
    sym = symmetry_distance(spec, rows)
    if sym is not None:
        summ["point_symmetry_distance_m"] = sym
    doc.append(("summary", summ, False))
    doc.append(("sif_quality", {
        "max_rel_change_second_domain": max(r["domain_change"] for r in rows),
        "max_rel_change_displacement_correlation": max(r["dc_change"] for r in rows),
        "note": "|dK| / |K| over every step and tip of this file's run; displacement "
                "correlation on non-singular P2 elements converges to the M-integral from below",
    }, False))
    ref_path = tip_path(rows)
    doc.append(("convergence", {
        "description": "the path of tip 1 of every other run against this file's (da = "
                       f"{ref['da']} m, fine mesh): max_distance_m = the largest distance of "
                       "either path from the other over their common arc length (sampled every "
                       "0.1 mm); chord_*_deg = the chord from the initial tip to the point that "
                       "far along the path, against the initial crack direction",
        "reference_chords_deg": [chord_angle(ref_path, spec.dirs0[0], L) for L in CHORD_LENGTHS_M],
        "chord_lengths_m": CHORD_LENGTHS_M,
    }, False))
    for (fac, level), run in sorted(runs.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        if (fac, level) == ref_key:
            continue
        cmp = compare_paths(ref_path, tip_path(run["rows"]), spec.dirs0[0])
        rec = {"da_m": run["da"], "mesh_level": level, "steps": max(r["step"] for r in run["rows"]),
               "stop_reason": run["reason"]}
        rec.update(cmp)
        rec.update({"summary_" + k: clean(v) for k, v in spec.summary(run["rows"]).items()})
        rec["n_dofs_first_last"] = [run["meshes"][0]["n_dofs"], run["meshes"][-1]["n_dofs"]]
        rec["wall_s"] = round(run["wall_s"], 1)
        doc.append(("convergence.run", rec, True))
    atomic_write(os.path.join(out_dir, name + ".meta.toml"), toml_text(doc))
    return summ


def spec_problem(spec):
    if isinstance(spec, AaPlate):
        return {
            "source": "nlbm-cases/src/aa_plate.rs (WIDTH, THICKNESS, HALF_CRACK, HOLE_DIAMETER, "
                      "HOLE_OFFSET, PROTECT_RADIUS, material)",
            "geometry": f"plate coordinates: square [0, {spec.W}] x [0, {spec.W}] m, thickness "
                        f"{spec.T} m; central slit crack 2a = {2*spec.A} m through the centre at "
                        f"direction angle -45 + beta = {-45 + spec.beta:g} deg from +x; holes of "
                        f"diameter {spec.D_H} m at ({spec.C}, {spec.C}) and ({spec.W-spec.C}, "
                        f"{spec.W-spec.C}) m. The gated lattice plate (LoadOnAxis) is this plate "
                        f"turned +45 deg about its centre",
            "beta_deg": spec.beta, "E_Pa": spec.E_MOD, "nu": spec.NU, "Gc_J_per_m2": spec.GC,
            "analysis": "static linear elasticity, plane stress, small strain",
            "load": "rigid bonded pins: the hole boundaries displaced by -/+ delta (1, 1)/sqrt(2) "
                    "(both components); load = the pin load (thickness x the upper-right hole's "
                    "reaction along (1, 1)/sqrt(2)); displacement = the pins' relative "
                    "displacement along (1, 1)/sqrt(2)",
            "stop_rule": f"a tip within {spec.END_MARGIN} m of the plate edge or within "
                         f"PROTECT_RADIUS = {spec.PROTECT} m of a hole centre (the lattice's "
                         f"unbreakable pin zone)",
            "tips": "tip 1 grows from centre + a t, tip 2 from centre - a t, t = (cos, sin)(-45 "
                    "deg + beta)",
        }
    if isinstance(spec, JenqShahBeam):
        return {
            "source": "nlbm-cases/src/jenq_shah.rs (LENGTH, DEPTH, THICKNESS, NOTCH_DEPTH, SPAN, "
                      "LOAD_X, NOTCH_OFFSET / OFFSET_SENSITIVITY, LOAD_ZONE_DEPTH, material)",
            "geometry": f"2D section x-z written (x, y), y = z up the depth: [0, {spec.L}] x "
                        f"[0, {spec.H}] m, plane-stress thickness {spec.B} m; edge notch (a slit) "
                        f"x = {spec.x_n:.6g} m from y = 0 to y = {spec.A0} m (offset "
                        f"{spec.offset} m from the load line towards -x); supports at x = "
                        f"{spec.supports[0]:.6g}, {spec.supports[1]:.6g} m (span {spec.SPAN} m), "
                        f"load at x = {spec.LOAD_X} m. Nominal geometry: the lattice builds the "
                        f"notch, load and support columns on its grid (BeamScene::built_offset "
                        f"etc.), within half a spacing of these",
            "offset_m": spec.offset, "E_Pa": spec.E_MOD, "nu": spec.NU, "Gc_J_per_m2": spec.GC,
            "analysis": "static linear elasticity, plane stress (the case's lattice is 3D; the "
                        "case's toughness() is the plane-strain K_Ic, this file's K_Ic the "
                        "plane-stress sqrt(Gc E), which only scales the critical load)",
            "load": f"patches of width {spec.PATCH:.6g} m (the standard fidelity's spacing H/24, "
                    f"one particle column): load patch on y = H, u_y = -delta, u_x free; left "
                    f"support u_y = 0 on its patch and u_x = 0 at its middle node; right support "
                    f"u_y = 0 on its patch. load = thickness x the load patch's downward force, "
                    f"displacement = the load patch's",
            "stop_rule": f"a tip above y = H - H/8 = {spec.H - spec.LOAD_ZONE:.6g} m (the lattice's "
                         f"load zone, excluded from its path) or within {spec.END_MARGIN} m of a "
                         f"free edge",
            "failure_angle": "summary.failure_angle_deg: the case's failure angle, the chord from "
                             "the notch tip to the path's last point against the vertical, "
                             "positive towards +x (the load line); = -chord_angle_deg of the "
                             "last row",
        }
    return {
        "source": "nlbm-cases/src/orientation.rs (SIDE, CRACK_FRACTION, ANGLES) and "
                  "nlbm-cases/src/sen.rs (material, thickness, fracture_energy())",
        "geometry": f"square [0, {spec.SIDE}] x [0, {spec.SIDE}] m, thickness {spec.T} m; central "
                    f"slit crack 2a = {spec.CRACK_FRACTION * spec.SIDE:.6g} m perpendicular to n = "
                    f"(cos phi, sin phi), phi = {spec.phi:g} deg",
        "phi_deg": spec.phi, "E_Pa": spec.E_MOD, "nu": spec.NU, "Gc_J_per_m2": spec.GC,
        "analysis": "static linear elasticity, plane stress, small strain",
        "load": "the whole outer boundary on u = delta (n . (x - c)) n / (L/2), both components "
                "(the lattice's driven outer layer); load = thickness x the force of the "
                "boundary half with n . (x - c) > 0 along n; displacement = 2 delta, the "
                "farthest points' relative displacement along n",
        "stop_rule": f"a tip within {spec.END_MARGIN} m of the boundary",
        "check": f"both tips' paths within {ORIENTATION_MAX_DEVIATION_M} m of the initial "
                 f"crack line and their chords over the first {spec.CHECK_LENGTH} m of path "
                 f"within {ORIENTATION_MAX_CHORD_DEG} deg of it; at the mirror-symmetric phi = "
                 f"{ORIENTATION_SYMMETRIC_PHI_DEG} deg every segment within "
                 f"{ORIENTATION_SYMMETRIC_MAX_SEGMENT_DEG} deg and every tip within "
                 f"{ORIENTATION_SYMMETRIC_MAX_DEVIATION_M} m (the script stops without writing "
                 f"otherwise). Off the symmetric angles the square's edges are not symmetric "
                 f"about the crack and the path bends slightly (summary)",
        "tips": "tip 1 grows from centre + a t, tip 2 from centre - a t, t = n rotated +90 deg",
    }


# ----------------------------------------------------------------------------- driver
def specimens(name):
    out = []
    if name in ("aa-plate", "all"):
        out += [AaPlate(b) for b in AaPlate.BETAS_DEG]
    if name in ("jenq-shah", "all"):
        out += [JenqShahBeam(o) for o in JenqShahBeam.OFFSETS]
    if name in ("orientation", "all"):
        out += [OrientationPlate(p) for p in OrientationPlate.ANGLES]
    return out


def check_orientation(spec, rows):
    """Asserts the orientation plate's straightness (the tolerances ORIENTATION_*)."""
    s = spec.summary(rows)
    dev = s["max_lateral_deviation_whole_m"]
    assert dev <= ORIENTATION_MAX_DEVIATION_M, f"phi {spec.phi}: a tip left the crack line by {dev} m"
    chord = max(abs(c) for c in s[f"end_chord_{spec.check_name()}_deg"])
    assert chord <= ORIENTATION_MAX_CHORD_DEG, f"phi {spec.phi}: chord over 0.25 L at {chord} deg"
    if spec.phi in ORIENTATION_SYMMETRIC_PHI_DEG:
        seg = s["max_abs_segment_angle_whole_deg"]
        assert seg <= ORIENTATION_SYMMETRIC_MAX_SEGMENT_DEG, \
            f"phi {spec.phi} (mirror-symmetric): a segment turned by {seg} deg"
        assert dev <= ORIENTATION_SYMMETRIC_MAX_DEVIATION_M, \
            f"phi {spec.phi} (mirror-symmetric): a tip left the crack line by {dev} m"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--specimen", default="all", choices=["all", "aa-plate", "jenq-shah", "orientation"])
    ap.add_argument("--config", default=None, help="only this configuration (e.g. beta62.5)")
    ap.add_argument("--quick", action="store_true", help="the coarsest run only (da, coarse)")
    ap.add_argument("--out", default=None, help="write under DIR instead of reference-data/")
    ap.add_argument("--no-check", action="store_true",
                    help="skip the orientation plate's straightness check (trials only)")
    args = ap.parse_args()
    t_start = time.time()
    command = "reference-data/fem/.venv/bin/python " + SCRIPT + (
        f" --specimen {args.specimen}" if args.specimen != "all" else "")
    out_root = args.out or ROOT
    report = []
    for spec in specimens(args.specimen):
        if args.config and spec.config != args.config:
            continue
        t_spec = time.time()
        runs = {}
        keys = [(1.0, "coarse")] if args.quick else [(f, lv) for f in DA_FACTORS for lv in MESH_LEVELS]
        for (fac, level) in keys:
            t0 = time.time()
            da = DA_M * fac
            rows, reason, meshes = grow(spec, da, level)
            runs[(fac, level)] = {"rows": rows, "reason": reason, "meshes": meshes, "da": da,
                                  "wall_s": time.time() - t0}
            log(f"{spec.case} {spec.config} da {da*1e3:g} mm {level}: {max(r['step'] for r in rows)} "
                f"steps, stop: {reason}; {spec.summary(rows)}; {time.time() - t0:.0f} s")
            if isinstance(spec, OrientationPlate) and not args.no_check:
                check_orientation(spec, rows)
        if args.quick:
            if args.out:
                # a trial: the single run stands in for the reference
                runs = {(min(DA_FACTORS), "fine"): runs[(1.0, "coarse")]}
                write_outputs(spec, runs, out_root, t_spec, command + " --quick")
            continue
        summ = write_outputs(spec, runs, out_root, t_spec, command)
        report.append((spec, summ))
    for spec, summ in report:
        log(f"{spec.case} {spec.config}: {summ}")
    log(f"total {time.time() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
