#!/usr/bin/env python3
"""Stress intensity factor of nlbm's single-edge-notched (SEN) plate under fixed grips, by FEM,
and the LEFM fracture load that follows from it (the `sen-plate` case, nlbm-cases/src/sen.rs).

Geometry (SI units; every constant must match sen.rs):
  plate [0, W] x [0, H], W = 0.1 m (100 cells of 2R = 1 mm), H = 3 W = 0.3 m,
  thickness T = 1 mm (plane stress), E = 69 GPa, nu = 0.3;
  edge crack (a slit) from x = 0 along y = H/2 to x = a, a/W = 0.5 (the case) and
  a/W = 0.25 (its notch-sensitivity run).
Loading "as the lattice is loaded" (SenScene::build): fixed grips that slide sideways,
  u_y = -delta on the lower edge y = 0 and u_y = +delta on the upper edge y = H, u_x free on
  both, one pin u_x = 0 at the lower right corner (W, 0) against the rigid translation;
  delta = 1e-6 m (linear problem: every result is per unit delta, delta being the displacement
  of EACH grip, so the grips open by 2 delta, as the lattice's per-edge displacement).
  The reaction P is the force of the upper grip on the plate along +y times T [N] (the lattice
  report's "specimen force", half its summed grip reaction).
Check load, "remote uniform tension": traction +sigma e_y on y = H and -sigma e_y on y = 0,
  sigma = 1 MPa, the rigid motion removed by u = 0 at (W, 0) and u_x = 0 at (W, H) (statically
  determinate: no reaction for the balanced load). Its K is compared with the model notes' Tada
  formula K = sigma sqrt(pi a) F(a/W), F = 1.122 - 0.231 x + 10.55 x^2 - 21.71 x^3 + 30.382 x^4,
  which is for a long strip (here H/W = 3).

Discretisation as aa_plate_sif.py: gmsh (OCC) triangles, the crack an embedded curve whose nodes
gmsh's Crack plugin duplicates (a slit; the tip stays shared, the mouth node on x = 0 is
duplicated too: OpenBoundaryPhysicalGroup), scikit-fem ElementTriP2 (vector, quadratic,
straight-sided), direct sparse solve (scipy spsolve). Mesh size h_far away from the tip, h_tip
within R_FINE a of the tip (gmsh Threshold field), growing linearly to h_far over 20 h_far;
h_tip is a fixed fraction of a on each level.

K_I by displacement correlation, as in aa_plate_sif.py: for the P2 crack-face nodes at distance
r behind the tip, K_I(r) = E / 8 sqrt(2 pi / r) [u_y] (plane stress, [u_y] = u_y(upper face) -
u_y(lower face)), K_I = the r -> 0 intercept of a straight-line fit of K_I(r) over
r in [R_MIN_FIT, R_MAX_FIT] a. K_II the same with [u_x] (mode I by symmetry: it must vanish).
Independent check of the extraction: the J-integral in its domain form,
J = int (sigma_ij u_i,1 - w delta_1j) q_,j dA, q = 1 within R_J_IN and 0 beyond R_J_OUT of the
tip (smooth cosine ramp between), K_J = sqrt(E J) (plane stress), on two domains.

LEFM fracture load: K_Ic = sqrt(Gc E), Gc = 48 R^3 T w0 (sen.rs fracture_energy(): the paper's
w0 = 6.07e15 J/m^6 at 2R = 1 mm, 36.42 kJ/m^2); critical grip displacement
delta_c = K_Ic / (K_I / delta), critical reaction P_c = (P / delta) delta_c.

Usage: reference-data/fem/.venv/bin/python reference-data/fem/sen_plate_sif.py
(the venv as made by reference-data/fem/generate.sh). Writes reference-data/sen-plate/sif.csv
and sif.meta.toml (atomically); --out DIR writes them elsewhere (trial runs).
"""

import argparse
import math
import os
import sys
import time

import numpy as np

import gmsh
from skfem import Basis, ElementTriP2, ElementVector, FacetBasis, Functional, LinearForm, asm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from generate import atomic_write, toml_text  # noqa: E402  (shared helpers)
from slit_fem import (components, displacement_correlation, embed_crack, gmsh_session,  # noqa: E402
                      lame_plane_stress, mesh_with_slit, meta_header, point_tags,
                      solve_condensed, stiffness, tip_size_field)

# --- the specimen (nlbm-cases/src/sen.rs)
PAPER_SPACING = 1e-3  # 2R [m] at the paper's 100 x 300 lattice
W = 100 * PAPER_SPACING  # WIDTH [m]
H = 3.0 * W  # HEIGHT [m]
T = 1e-3  # THICKNESS [m]
E_MOD = 69e9  # YOUNGS_MODULUS [Pa]
NU = 0.3  # POISSON_RATIO [-]
PAPER_W0 = 6.07e15  # critical bond energy at PAPER_SPACING [J/m^6]
GC = 48.0 * (PAPER_SPACING / 2) ** 3 * T * PAPER_W0  # fracture_energy() [J/m^2]
KIC = math.sqrt(GC * E_MOD)  # toughness() [Pa sqrt(m)]
A_OVER_W = [0.5, 0.25]  # NOTCH_LENGTH / W, and the notch-sensitivity run (nlbm-verify sen.rs)

# --- the computation
DELTA = 1e-6  # grip displacement of each edge [m]
SIGMA = 1e6  # remote traction of the check load [Pa]
# mesh levels: (h_far [m], h_tip [a]); h_tip scales with a like the fit window and the fine
# zone, so that both notches are resolved alike near the tip (a/W = 0.5: 0.4, 0.2, 0.1 mm)
LEVELS = [(0.004, 0.008), (0.003, 0.004), (0.002, 0.002)]
R_FINE = 0.1  # radius of the uniformly fine zone around the tip [a]
R_MIN_FIT = 0.01  # [a]
R_MAX_FIT = 0.08  # [a]
# J-integral domains (inner, outer radius of the q ramp) [a]
J_DOMAINS = [(0.05, 0.2), (0.1, 0.4)]
GEOM_TOL = 1e-9  # [m]
# The script refuses to write data whose remote-tension K misses Tada's F(a/W) by more than
# this [-]: the formula claims 0.5 % for a long strip, the plate's H/W = 3 and the displacement
# correlation's own discretisation error (about 1 %, see the J check) take the rest.
TADA_TOL = 0.03
# ... or whose displacement-correlation K differs from the J-integral's by more than this [-]
# on the finest mesh (it converges to it from below: 2-3 % on the coarsest level).
DC_J_TOL = 0.02

# the per-level quantities of the mesh-convergence record: (name in the meta file, result key)
LEVEL_SERIES = [("h_far_m", "h_far"), ("h_tip_m", "h_tip"), ("n_dofs", "n_dofs"),
                ("n_elements", "n_elements"), ("fit_points", "fit_points"),
                ("KI_per_m", "KI_per_m"), ("KI_J_per_m_by_domain", "KJ_per_m"),
                ("KII_over_KI", "KII_over_KI"), ("reaction_per_m", "P_per_m"),
                ("F_tension_fem", "F_tension"), ("F_tension_J_by_domain", "F_tension_J")]

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(os.path.dirname(HERE), "sen-plate")


def log(*a):
    print(*a, flush=True)


def tada_f(x):
    """Geometry factor F(a/W) of an edge crack in a long strip under remote tension [-]."""
    return 1.122 - 0.231 * x + 10.55 * x ** 2 - 21.71 * x ** 3 + 30.382 * x ** 4


def build_mesh(a, h_far, h_tip):
    """The plate with the slit [0, a] x {H/2}, graded to h_tip at the tip (a, H/2)."""
    yc = H / 2
    with gmsh_session() as occ:
        plate = occ.addRectangle(0, 0, 0, W, H)
        mouth, tip = (0.0, yc), (a, yc)
        crack_group = embed_crack([(2, plate)], mouth, tip)
        tip_pts, mouth_pts = point_tags([tip]), point_tags([mouth])
        assert len(tip_pts) == 1 and len(mouth_pts) == 1, (tip_pts, mouth_pts)
        # the mouth lies on the free edge x = 0: its node is duplicated like the crack's interior
        mouth_group = gmsh.model.addPhysicalGroup(0, mouth_pts, 3)
        ft = tip_size_field(tip_pts, h_tip, h_far, R_FINE * a)
        mesh = mesh_with_slit(ft, crack_group, open_boundary_group=mouth_group)
    check_slit(mesh, a)
    return mesh


def check_slit(mesh, a):
    """The slit is open along its whole length, mouth included, and closed at the tip."""
    yc = H / 2
    x, y = mesh.p
    on = np.abs(y - yc) < GEOM_TOL
    behind = on & (x < a - GEOM_TOL)
    at_tip = on & (np.abs(x - a) < GEOM_TOL)
    at_mouth = on & (x < GEOM_TOL)
    assert at_tip.sum() == 1, f"tip nodes: {at_tip.sum()} (want 1, shared)"
    assert at_mouth.sum() == 2, f"mouth nodes: {at_mouth.sum()} (want 2, duplicated)"
    xs = np.sort(x[behind])
    assert len(xs) % 2 == 0 and np.allclose(xs[0::2], xs[1::2], atol=GEOM_TOL), \
        "crack-face nodes are not in pairs"
    # the crack faces are boundary: every facet on the slit has one element
    bf = mesh.boundary_facets()
    fx = mesh.p[:, mesh.facets[:, bf]]  # (2, 2, nbf)
    slit = (np.abs(fx[1] - yc) < GEOM_TOL).all(axis=0)
    n_slit = int(slit.sum())
    assert n_slit == len(xs), f"boundary facets on the slit: {n_slit}, want {len(xs)}"


def solve(a_over_w, h_far, h_tip):
    t0 = time.time()
    a = a_over_w * W
    tip = np.array([a, H / 2])
    mesh = build_mesh(a, h_far, h_tip)
    e = ElementVector(ElementTriP2())
    basis = Basis(mesh, e, intorder=4)
    K = stiffness(basis, E_MOD, NU)  # plane stress, unit thickness
    locs = basis.doflocs
    nd = basis.N
    comp = components(basis)
    bottom = np.abs(locs[1]) < GEOM_TOL
    top = np.abs(locs[1] - H) < GEOM_TOL
    corner_lo = (np.abs(locs[0] - W) < GEOM_TOL) & bottom
    corner_hi = (np.abs(locs[0] - W) < GEOM_TOL) & top
    assert corner_lo.sum() == 2 and corner_hi.sum() == 2, "corner nodes not found"
    res = {"a_over_W": a_over_w, "a_m": a, "h_far": h_far, "h_tip": h_tip, "n_dofs": int(nd),
           "n_elements": int(mesh.t.shape[1])}

    # fixed grips
    u = np.zeros(nd)
    y_bot = np.nonzero(bottom & (comp == 1))[0]
    y_top = np.nonzero(top & (comp == 1))[0]
    pin = np.nonzero(corner_lo & (comp == 0))[0]
    u[y_bot] = -DELTA
    u[y_top] = DELTA
    u = solve_condensed(K, np.zeros(nd), u, np.concatenate([y_bot, y_top, pin]))
    f = K @ u  # nodal forces the supports exert on the plate, per unit thickness [N/m]
    p_top = float(np.sum(f[y_top]))
    p_bot = float(np.sum(f[y_bot]))
    res["P_per_m"] = T * p_top / DELTA
    res["grip_balance_bottom_over_top"] = -p_bot / p_top
    res["pin_reaction_over_P"] = float(f[pin].sum()) / p_top
    kI, kII, fit_pts = sif_dc(basis, u, tip, a)
    res["KI_per_m"] = kI / DELTA
    res["KII_per_m"] = kII / DELTA
    res["KII_over_KI"] = kII / kI
    res["fit_points"] = fit_pts
    res["KJ_per_m"] = [k / DELTA for k in j_integral(basis, u, tip, a)]

    # remote uniform tension (the check)
    fb = FacetBasis(mesh, e, intorder=4, facets=mesh.facets_satisfying(
        lambda x: (np.abs(x[1]) < GEOM_TOL) | (np.abs(x[1] - H) < GEOM_TOL), boundaries_only=True))

    @LinearForm
    def traction(v, w):
        # +sigma e_y on y = H, -sigma e_y on y = 0 (the outward normal's y component)
        return SIGMA * w.n[1] * v[1]

    rhs = asm(traction, fb)
    assert abs(rhs.sum()) < 1e-9 * SIGMA * W and abs(rhs[comp == 1].clip(min=0).sum() / (SIGMA * W) - 1) < 1e-12
    fix = np.concatenate([np.nonzero(corner_lo)[0], np.nonzero(corner_hi & (comp == 0))[0]])
    ut = solve_condensed(K, rhs, np.zeros(nd), fix)
    rfix = (K @ ut - rhs)[fix]
    res["tension_support_reaction_over_load"] = float(np.abs(rfix).max() / (SIGMA * W))
    kIt, kIIt, _ = sif_dc(basis, ut, tip, a)
    res["F_tension"] = kIt / (SIGMA * math.sqrt(math.pi * a))
    res["KII_tension_over_KI"] = kIIt / kIt
    res["F_tension_J"] = [k / (SIGMA * math.sqrt(math.pi * a)) for k in j_integral(basis, ut, tip, a)]
    res["solve_s"] = time.time() - t0
    return res


def sif_dc(basis, u, tip, a):
    """K_I, K_II [Pa sqrt(m)] by displacement correlation (crack along +x, faces x in [0, a))
    and the number of face-node pairs fitted."""
    return displacement_correlation(basis, u, tip, np.array([1.0, 0.0]), a, E_MOD,
                                    R_MIN_FIT * a, R_MAX_FIT * a)


def j_integral(basis, u, tip, a):
    """K = sqrt(E J) [Pa sqrt(m)] from the domain J-integral on each of J_DOMAINS."""
    lam, mu = lame_plane_stress(E_MOD, NU)
    uh = basis.interpolate(u)
    out = []
    for (r_in, r_out) in J_DOMAINS:
        r1, r2 = r_in * a, r_out * a

        @Functional
        def jdom(w):
            g = w["u"].grad  # g[i, j] = du_i / dx_j
            eps = 0.5 * (g + np.swapaxes(g, 0, 1))
            tr = eps[0, 0] + eps[1, 1]
            sig = 2 * mu * eps
            sig[0, 0] = sig[0, 0] + lam * tr
            sig[1, 1] = sig[1, 1] + lam * tr
            wd = 0.5 * (sig * eps).sum(axis=(0, 1))
            dx, dy = w.x[0] - tip[0], w.x[1] - tip[1]
            r = np.sqrt(dx ** 2 + dy ** 2)
            ramp = (r > r1) & (r < r2)
            # q = (1 + cos(pi (r - r1) / (r2 - r1))) / 2 on the ramp
            dq = np.where(ramp, -0.5 * math.pi / (r2 - r1) * np.sin(math.pi * (r - r1) / (r2 - r1)), 0.0)
            rs = np.where(r > 0, r, 1.0)
            qx, qy = dq * dx / rs, dq * dy / rs
            # sigma_ij u_i,1 q_,j - w q_,1
            return ((sig[0, 0] * g[0, 0] + sig[1, 0] * g[1, 0]) * qx
                    + (sig[0, 1] * g[0, 0] + sig[1, 1] * g[1, 0]) * qy - wd * qx)

        j = jdom.assemble(basis, u=uh)
        out.append(math.copysign(math.sqrt(E_MOD * abs(j)), j))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=OUT, help="output directory (default reference-data/sen-plate)")
    ap.add_argument("--levels", type=int, default=len(LEVELS), help="mesh levels to run (coarsest first)")
    args = ap.parse_args(argv)
    levels_used = LEVELS[:args.levels]
    t_start = time.time()
    rows, conv = [], []
    for a_w in A_OVER_W:
        levels = []
        for (hf, ht_a) in levels_used:
            ht = ht_a * a_w * W
            r = solve(a_w, hf, ht)
            log(f"a/W {a_w:.2f} h_tip {ht*1e3:.3f} mm: {r['n_dofs']} dofs, P/delta {r['P_per_m']:.6e} N/m, "
                f"KI/delta {r['KI_per_m']:.6e} (J: {', '.join(f'{k:.6e}' for k in r['KJ_per_m'])}) "
                f"Pa sqrt(m)/m, KII/KI {r['KII_per_m']/r['KI_per_m']:.1e}; tension F {r['F_tension']:.5f} "
                f"(J: {', '.join(f'{k:.5f}' for k in r['F_tension_J'])}), Tada {tada_f(a_w):.5f}; "
                f"{r['solve_s']:.1f} s")
            levels.append(r)
        conv.append(levels)
        fin = levels[-1]
        for name, got, want, tol in (
                ("remote-tension F against Tada", fin["F_tension"], tada_f(a_w), TADA_TOL),
                ("grip K_I, displacement correlation against J", fin["KI_per_m"], fin["KJ_per_m"][-1], DC_J_TOL)):
            if not abs(got / want - 1) <= tol:
                sys.exit(f"sen_plate_sif.py: a/W = {a_w}: {name}: {got:.6e} vs {want:.6e}, "
                         f"ratio {got / want:.5f} outside 1 +/- {tol}; nothing written")
        rows.append(fin)
    os.makedirs(args.out, exist_ok=True)
    cols = ["a_over_W", "a_m", "KI_per_m", "KI_J_per_m", "reaction_per_m", "nominal_stress_per_m", "F_grips",
            "critical_grip_displacement_m", "critical_reaction_N", "F_tension_fem", "F_tension_tada"]
    lines = [",".join(cols)]
    for r in rows:
        a = r["a_m"]
        kI, P = r["KI_per_m"], r["P_per_m"]
        s_nom = P / (W * T)
        d_c = KIC / kI
        lines.append(",".join([f"{r['a_over_W']:.2f}", f"{a:.4f}", f"{kI:.8e}",
                               f"{r['KJ_per_m'][-1]:.8e}", f"{P:.8e}", f"{s_nom:.8e}",
                               f"{kI / (s_nom * math.sqrt(math.pi * a)):.6f}", f"{d_c:.8e}", f"{P * d_c:.8e}",
                               f"{r['F_tension']:.6f}", f"{tada_f(r['a_over_W']):.6f}"]))
    atomic_write(os.path.join(args.out, "sif.csv"), "\n".join(lines) + "\n")
    doc = meta_header(
        "K_I per unit grip displacement, grip reaction and LEFM fracture load of nlbm's "
        "SEN plate (sen-plate case) under fixed grips, by FEM", "sen-plate", len(rows),
        "reference-data/fem/sen_plate_sif.py",
        "gmsh (Python API, OCC kernel), crack nodes duplicated by gmsh's Crack plugin "
        "(mouth node on the free edge included, the tip shared)", t_start,
        regenerate_with_venv="bash reference-data/fem/generate.sh sen-plate (makes the venv if "
                             "missing, then runs this script only)",
        element="ElementVector(ElementTriP2): 6-node quadratic triangles, straight-sided; "
                "quadrature order 4",
        solver="scipy.sparse.linalg.spsolve (direct) on the condensed system")
    doc += [("problem", {
        "geometry": f"plate [0, {W}] x [0, {H}] m, thickness {T} m; edge slit crack from (0, {H/2}) "
                    f"to (a, {H/2}) m, a = a_over_W x {W} m",
        "E_Pa": E_MOD, "nu": NU,
        "analysis": "static linear elasticity, plane stress, small strain",
        "load": f"fixed grips that slide sideways: u_y = -delta on y = 0 and +delta on y = {H} m, "
                f"u_x free on both, u_x = 0 at the corner ({W}, 0) m; delta = {DELTA} m is the "
                "displacement of each grip (the grips open by 2 delta), results per unit delta",
        "reaction": "force of the upper grip on the plate along +y times the thickness (the lattice "
                    "report's specimen force, half its summed grip reaction)",
        "Gc_J_per_m2": GC, "K_Ic_Pa_sqrt_m": KIC,
        "Gc_source": "nlbm-cases/src/sen.rs fracture_energy(): Gc = 48 R^3 h w0, w0 = 6.07e15 J/m^6 "
                     "at 2R = 1 mm, h = 1 mm; K_Ic = sqrt(Gc E)",
        "sif_method": f"displacement correlation on the P2 crack-face nodes, plane stress "
                      f"K_I = E/8 sqrt(2 pi / r) [u_y], straight-line fit of K_I(r) over r in "
                      f"[{R_MIN_FIT}, {R_MAX_FIT}] a, intercept at r = 0",
        "sif_check": f"domain J-integral, K = sqrt(E J), q ramps from 1 to 0 (cosine) between "
                     f"the radii {J_DOMAINS} a around the tip; see mesh_convergence",
        "mesh": f"gmsh Frontal-Delaunay triangles, size h_tip within {R_FINE} a of the tip, growing "
                f"linearly to h_far over 20 h_far; levels (h_far [m], h_tip [a]) = {levels_used}",
        "lattice_note": "the lattice drives its outer particle rows, at y = 2R/2 and H - 2R/2, and "
                        "its notch is cut between two rows; the FEM drives the edges y = 0, H",
    }, False), ("columns", {
        "a_over_W": "notch length over width [-]",
        "a_m": "notch length a [m]",
        "KI_per_m": "mode-I stress intensity factor per unit grip displacement [Pa sqrt(m) / m]",
        "KI_J_per_m": "the same from the domain J-integral, K = sqrt(E J), on the outer domain "
                      f"{J_DOMAINS[-1]} a (the check of the extraction) [Pa sqrt(m) / m]",
        "reaction_per_m": "upper grip reaction (1 mm plate) per unit grip displacement [N / m]",
        "nominal_stress_per_m": "gross-section stress reaction / (W T) per unit grip displacement [Pa / m]",
        "F_grips": "K_I / (nominal stress sqrt(pi a)): the fixed-grip geometry factor on the gross "
                   "section [-]",
        "critical_grip_displacement_m": "grip displacement (each grip) at K_I = K_Ic [m]",
        "critical_reaction_N": "upper grip reaction of the 1 mm plate at K_I = K_Ic [N]",
        "F_tension_fem": "K_I / (sigma sqrt(pi a)) of the same plate under remote uniform tension "
                         "sigma (the check load), FEM [-]",
        "F_tension_tada": "the model notes' Tada F(a/W) for a long strip [-]",
    }, False), ("tada_check", {
        "description": "K_I under remote uniform tension on the same plate and meshes against "
                       "K = sigma sqrt(pi a) F(a/W) (model notes 'Benchmarks', a long strip; "
                       "here H/W = 3): validates the K extraction; finest mesh",
        "tolerance": TADA_TOL,
        "tolerance_reason": "the formula's own 0.5 % for a long strip, H/W = 3, and the "
                            "displacement correlation's discretisation error; the script writes "
                            "nothing outside it",
    }, False)]
    for r in rows:
        f_tada = tada_f(r["a_over_W"])
        doc.append(("tada_check.a_over_W", {
            "a_over_W": r["a_over_W"], "F_tada": f_tada,
            "F_fem": r["F_tension"], "fem_over_tada": r["F_tension"] / f_tada,
            "F_fem_J_by_domain": r["F_tension_J"], "fem_J_over_tada": r["F_tension_J"][-1] / f_tada,
            "KII_over_KI": r["KII_tension_over_KI"],
            "support_reaction_over_load": r["tension_support_reaction_over_load"],
        }, True))
    doc += [("mesh_convergence", {
        "description": "each a/W on the mesh levels (h_far [m], h_tip [a]) = " + str(levels_used) + "; "
                       "the CSV is from the finest; rel_change = |fine - mid| / fine",
    }, False)]
    for levels in conv:
        fin = levels[-1]
        mid = levels[-2] if len(levels) > 1 else fin
        table = {"a_over_W": fin["a_over_W"]}
        # one list per quantity, coarsest level first
        table.update({name: [r[key] for r in levels] for name, key in LEVEL_SERIES})
        table.update({
            "KI_rel_change_last_refinement": abs(fin["KI_per_m"] - mid["KI_per_m"]) / fin["KI_per_m"],
            "reaction_rel_change_last_refinement": abs(fin["P_per_m"] - mid["P_per_m"]) / fin["P_per_m"],
            "KI_DC_over_J_finest": [fin["KI_per_m"] / k for k in fin["KJ_per_m"]],
            "grip_balance_bottom_over_top": fin["grip_balance_bottom_over_top"],
            "pin_reaction_over_P": fin["pin_reaction_over_P"],
            "solve_s": [round(r["solve_s"], 2) for r in levels],
        })
        doc.append(("mesh_convergence.a_over_W", table, True))
    atomic_write(os.path.join(args.out, "sif.meta.toml"), toml_text(doc))
    for line in lines:
        log(line)
    log(f"total {time.time() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
