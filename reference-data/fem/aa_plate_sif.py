#!/usr/bin/env python3
"""Stress intensity factors of the diagonally loaded square plate (DLSP) of Ayatollahi and
Aliha (2009), the geometry of nlbm's `aa-plate` case (nlbm-cases/src/aa_plate.rs), by FEM.

Geometry (SI units, the constants must match aa_plate.rs):
  square plate [0, W] x [0, W], W = 0.150 m, thickness T = 0.005 m (plane stress);
  central crack of length 2a = 0.045 m through the plate centre, direction angle
  phi = -45 deg + beta from +x (beta = 0: the crack lies on the unloaded diagonal,
  perpendicular to the loading axis);
  two loading holes of diameter D_H = 0.010 m centred on the loaded diagonal at (C, C) and
  (W - C, W - C), C = 0.020 m;
  loading axis e_L = (1, 1) / sqrt(2).
Loading "as in the lattice model": each hole is a rigid pin bonded to the plate, i.e. the
whole hole boundary gets a prescribed displacement, u = -delta e_L on the lower-left hole and
u = +delta e_L on the upper-right one (both components), delta = 1e-6 m (linear problem, the
result is per unit load). The reaction P on the upper-right hole, projected on e_L and times
T, is the pin load [N]; K / P [Pa sqrt(m) / N] is independent of delta.

Discretisation: gmsh (OCC) triangles, the crack an embedded curve whose nodes gmsh's Crack
plugin duplicates (a slit; the tips stay shared), scikit-fem ElementTriP2 (vector, quadratic
triangles, straight-sided), direct sparse solve (scipy spsolve). Mesh size h_far away from the
tips, graded down to h_tip within 0.1 a of each tip (Threshold field on the tip points).

K_I, K_II by displacement correlation: for P2 crack-face nodes at distance r behind a tip,
  K_I(r) = E / 8 sqrt(2 pi / r) [u_n],  K_II(r) = E / 8 sqrt(2 pi / r) [u_t]
(plane stress, [u] = u(+n face) - u(-n face), t the crack direction pointing out of the tip,
n = t rotated +90 deg), and K = the r -> 0 intercept of a straight-line fit of K(r) over
r in [R_MIN_FIT, R_MAX_FIT] a. Both tips are computed; the specimen is point-symmetric, so
they must agree (the CSV has both).

MTS (Erdogan-Sih, model notes "DLSP"): theta0 = 2 atan((K_I - sqrt(K_I^2 + 8 K_II^2)) /
(4 K_II)) in the tip frame (positive from t towards n), fracture when
K_I cos^3(theta0/2) - 1.5 K_II cos(theta0/2) sin(theta0) = K_Ic, K_Ic = sqrt(Gc E) with
Gc = 601.7 J/m^2, E = 2940 MPa.

Usage: reference-data/fem/.venv/bin/python reference-data/fem/aa_plate_sif.py
Writes reference-data/aa-plate/sif.csv and sif.meta.toml.
"""

import math
import os
import sys
import time

import numpy as np

import gmsh
from skfem import Basis, ElementTriP2, ElementVector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from generate import atomic_write, toml_text  # noqa: E402  (shared helpers)
from slit_fem import (components, displacement_correlation, embed_crack, gmsh_session,  # noqa: E402
                      mesh_with_slit, meta_header, point_tags, solve_condensed, stiffness,
                      tip_size_field)

W = 0.150
T = 0.005
A = 0.0225
D_H = 0.010
C = 0.020
E_MOD = 2940e6
NU = 0.3
GC = 601.7
BETAS_DEG = [0.0, 15.0, 30.0, 45.0, 62.5]
DELTA = 1e-6
# mesh levels: (h_far, h_tip) [m]
LEVELS = [(0.006, 0.0004), (0.004, 0.0002), (0.003, 0.0001)]
R_MIN_FIT = 0.01  # [a]
R_MAX_FIT = 0.08  # [a]

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(os.path.dirname(HERE), "aa-plate")


def log(*a):
    print(*a, flush=True)


def geometry(beta_deg):
    phi = math.radians(-45.0 + beta_deg)
    t = np.array([math.cos(phi), math.sin(phi)])
    c = np.array([W / 2, W / 2])
    return c, t, c + A * t, c - A * t


def build_mesh(beta_deg, h_far, h_tip):
    c, t, tip1, tip2 = geometry(beta_deg)
    with gmsh_session() as occ:
        sq = occ.addRectangle(0, 0, 0, W, W)
        h1 = occ.addDisk(C, C, 0, D_H / 2, D_H / 2)
        h2 = occ.addDisk(W - C, W - C, 0, D_H / 2, D_H / 2)
        plate, _ = occ.cut([(2, sq)], [(2, h1), (2, h2)])
        crack_group = embed_crack(plate, tip1, tip2)
        tip_pts = point_tags([tip1, tip2])
        assert len(tip_pts) == 2, tip_pts
        ft = tip_size_field(tip_pts, h_tip, h_far, 0.1 * A)
        crack_curves = [int(tag) for tag in gmsh.model.getEntitiesForPhysicalGroup(1, crack_group)]
        fld = gmsh.model.mesh.field
        fh = fld.add("Distance")
        fld.setNumbers(fh, "CurvesList", [tag for (d, tag) in gmsh.model.getEntities(1)
                                          if tag not in crack_curves])
        fth = fld.add("Threshold")
        fld.setNumber(fth, "InField", fh)
        fld.setNumber(fth, "SizeMin", min(h_far, D_H / 16))
        fld.setNumber(fth, "SizeMax", h_far)
        fld.setNumber(fth, "DistMin", 0.0)
        fld.setNumber(fth, "DistMax", 0.02)
        fm = fld.add("Min")
        fld.setNumbers(fm, "FieldsList", [ft, fth])
        return mesh_with_slit(fm, crack_group)


def solve(beta_deg, h_far, h_tip):
    t0 = time.time()
    mesh = build_mesh(beta_deg, h_far, h_tip)
    c, tdir, tip1, tip2 = geometry(beta_deg)
    e = ElementVector(ElementTriP2())
    basis = Basis(mesh, e, intorder=4)
    K = stiffness(basis, E_MOD, NU)  # plane stress, unit thickness
    locs = basis.doflocs  # (2, ndofs) location of every dof
    nd = basis.N
    u = np.zeros(nd)
    eL = np.array([1.0, 1.0]) / math.sqrt(2)
    d1 = np.hypot(locs[0] - C, locs[1] - C)
    d2 = np.hypot(locs[0] - (W - C), locs[1] - (W - C))
    on1 = d1 < D_H / 2 + 1e-9
    on2 = d2 < D_H / 2 + 1e-9
    comp = components(basis)
    u[on1] = -DELTA * eL[comp[on1]]
    u[on2] = DELTA * eL[comp[on2]]
    D = np.nonzero(on1 | on2)[0]
    u = solve_condensed(K, np.zeros(nd), u, D)
    f = K @ u
    # pin load: force the upper-right pin exerts on the plate along e_L, times the thickness
    P2 = float(np.sum(f[on2] * eL[comp[on2]]))
    P1 = float(np.sum(f[on1] * -eL[comp[on1]]))
    P = T * P2
    res = {"beta_deg": beta_deg, "h_far": h_far, "h_tip": h_tip, "n_dofs": int(nd),
           "n_elements": int(mesh.t.shape[1]), "P_N": P, "P_lowerleft_over_upperright": P1 / P2}
    for name, tip, sgn in (("tip1", tip1, 1.0), ("tip2", tip2, -1.0)):
        tt = sgn * tdir
        kI, kII, _ = displacement_correlation(basis, u, tip, tt, A, E_MOD,
                                              R_MIN_FIT * A, R_MAX_FIT * A)
        res[f"KI_{name}"] = kI / P
        res[f"KII_{name}"] = kII / P
    res["solve_s"] = time.time() - t0
    return res


def mts(kI, kII):
    """Kink angle theta0 [rad] and the equivalent mode-I factor (MTS), same units as K."""
    if abs(kII) < 1e-12 * abs(kI):
        th = 0.0
    else:
        th = 2 * math.atan((kI - math.sqrt(kI ** 2 + 8 * kII ** 2)) / (4 * kII))
    keq = kI * math.cos(th / 2) ** 3 - 1.5 * kII * math.cos(th / 2) * math.sin(th)
    return th, keq


def main():
    t_start = time.time()
    kic = math.sqrt(GC * E_MOD)
    rows, conv = [], []
    for beta in BETAS_DEG:
        levels = []
        for (hf, ht) in LEVELS:
            r = solve(beta, hf, ht)
            log(f"beta {beta:5.1f} h_tip {ht*1e3:.2f} mm: {r['n_dofs']} dofs, P {r['P_N']:.4e} N, "
                f"KI/P {r['KI_tip1']:.5e} / {r['KI_tip2']:.5e}, KII/P {r['KII_tip1']:.5e} / "
                f"{r['KII_tip2']:.5e} [Pa sqrt(m)/N], {r['solve_s']:.1f} s")
            levels.append(r)
        conv.append(levels)
        fin = levels[-1]
        kI = 0.5 * (fin["KI_tip1"] + fin["KI_tip2"])
        kII = 0.5 * (fin["KII_tip1"] + fin["KII_tip2"])
        th, keq = mts(kI, kII)
        rows.append((beta, kI, kII, math.degrees(th), kic / keq, fin))
    os.makedirs(OUT, exist_ok=True)
    lines = ["beta_deg,KI_per_N,KII_per_N,theta0_deg,fracture_load_N"]
    for beta, kI, kII, th, pc, _ in rows:
        lines.append(f"{beta:.1f},{kI:.8e},{kII:.8e},{th:.6f},{pc:.8e}")
    atomic_write(os.path.join(OUT, "sif.csv"), "\n".join(lines) + "\n")
    doc = meta_header(
        "K_I, K_II per unit pin load, MTS kink angle and fracture load of the DLSP "
        "(Ayatollahi-Aliha plate) of nlbm's aa-plate case", "aa-plate", len(rows),
        "reference-data/fem/aa_plate_sif.py",
        "gmsh (Python API, OCC kernel), crack nodes duplicated by gmsh's Crack plugin", t_start)
    doc += [("problem", {
        "geometry": f"square plate [0, {W}] x [0, {W}] m, thickness {T} m; central slit crack "
                    f"2a = {2*A} m through ({W/2}, {W/2}), direction angle -45 deg + beta from +x "
                    f"(beta measured from the unloaded diagonal, i.e. from the normal to the "
                    f"loading axis); holes of diameter {D_H} m centred at ({C}, {C}) and "
                    f"({W-C}, {W-C}) m",
        "E_Pa": E_MOD, "nu": NU, "Gc_J_per_m2": GC, "K_Ic_Pa_sqrt_m": kic,
        "analysis": "static linear elasticity, plane stress, small strain",
        "load": "rigid bonded pins: the hole boundaries displaced by -/+ delta (1, 1)/sqrt(2) "
                "(both components prescribed), lower-left / upper-right; pin load P = "
                "thickness x the reaction on the upper-right hole along (1, 1)/sqrt(2)",
        "sif_method": f"displacement correlation on the P2 crack-face nodes, plane stress "
                      f"K = E/8 sqrt(2 pi / r) [u], straight-line fit of K(r) over r in "
                      f"[{R_MIN_FIT}, {R_MAX_FIT}] a, intercept at r = 0; the two tips averaged "
                      f"(point symmetry: they agree, see mesh_convergence)",
        "mts": "theta0 = 2 atan((K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)), fracture load "
               "P_c = K_Ic / (K_I cos^3(theta0/2) - 1.5 K_II cos(theta0/2) sin(theta0)) with "
               "K per unit load, K_Ic = sqrt(Gc E)",
        "theta0_sign": "tip frame: t = crack direction out of the tip, n = t rotated +90 deg; "
                       "theta0 > 0 turns from t towards n; with K_II > 0 theta0 < 0",
    }, False), ("columns", {
        "beta_deg": "crack angle beta [deg] from the unloaded diagonal",
        "KI_per_N": "mode-I stress intensity factor per unit pin load [Pa sqrt(m) / N]",
        "KII_per_N": "mode-II stress intensity factor per unit pin load [Pa sqrt(m) / N] "
                     "(tip frame above)",
        "theta0_deg": "MTS kink angle [deg] in the tip frame",
        "fracture_load_N": "MTS fracture load [N] of the 5 mm plate",
    }, False), ("mesh_convergence", {
        "description": "each beta on three meshes (h_far, h_tip) = " + str(LEVELS) + " m; "
                       "the CSV is from the finest; rel_change = |K_fine - K_mid| / sqrt(K_I^2 + K_II^2) "
                       "of the finest (tip 1)",
    }, False)]
    for levels in conv:
        fin, mid = levels[-1], levels[-2]
        kref = math.hypot(fin["KI_tip1"], fin["KII_tip1"])
        doc.append(("mesh_convergence.beta", {
            "beta_deg": fin["beta_deg"],
            "h_tip_m": [r["h_tip"] for r in levels],
            "n_dofs": [r["n_dofs"] for r in levels],
            "P_N_at_delta_1e-6_m": [r["P_N"] for r in levels],
            "KI_tip1_per_N": [r["KI_tip1"] for r in levels],
            "KI_tip2_per_N": [r["KI_tip2"] for r in levels],
            "KII_tip1_per_N": [r["KII_tip1"] for r in levels],
            "KII_tip2_per_N": [r["KII_tip2"] for r in levels],
            "KI_rel_change_last_refinement": abs(fin["KI_tip1"] - mid["KI_tip1"]) / kref,
            "KII_rel_change_last_refinement": abs(fin["KII_tip1"] - mid["KII_tip1"]) / kref,
            "pin_load_balance_lowerleft_over_upperright": fin["P_lowerleft_over_upperright"],
            "solve_s": [round(r["solve_s"], 2) for r in levels],
        }, True))
    atomic_write(os.path.join(OUT, "sif.meta.toml"), toml_text(doc))
    for beta, kI, kII, th, pc, _ in rows:
        log(f"beta {beta:5.1f}: KI/P {kI:.5e}, KII/P {kII:.5e}, theta0 {th:.2f} deg, P_c {pc:.1f} N")
    log(f"total {time.time() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
