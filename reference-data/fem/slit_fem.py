"""Plane-stress FEM of plates with slit cracks, shared by aa_plate_sif.py and sen_plate_sif.py.

The pieces that do not depend on the specimen: meshing a gmsh model whose crack curves are in a
physical group (gmsh's Crack plugin duplicates their nodes, so the crack is a slit), the P2
stiffness of a plane-stress plate per unit thickness, the condensed direct solve and the
displacement-correlation K_I, K_II at a tip. SI units throughout.
"""

import contextlib
import time

import numpy as np
import scipy.sparse.linalg as spla

import gmsh
from skfem import BilinearForm, MeshTri1, asm, condense
from skfem.helpers import ddot, sym_grad, trace

from generate import versions


@contextlib.contextmanager
def gmsh_session():
    """An initialised, quiet, single-threaded gmsh session; yields its OCC kernel."""
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        yield gmsh.model.occ
    finally:
        gmsh.finalize()


def embed_crack(surface, start, end):
    """Adds the crack segment start -> end [m] to the OCC model and embeds it in `surface` (a
    list of (2, tag)), which must stay one surface: physical group 1 is the surface, 2 the
    crack curves (for mesh_with_slit). Call inside an initialised gmsh session."""
    occ = gmsh.model.occ
    p1 = occ.addPoint(start[0], start[1], 0)
    p2 = occ.addPoint(end[0], end[1], 0)
    crack = occ.addLine(p1, p2)
    occ.fragment(surface, [(1, crack)])
    occ.synchronize()
    surfs = [tag for (d, tag) in gmsh.model.getEntities(2)]
    assert len(surfs) == 1, surfs
    gmsh.model.addPhysicalGroup(2, surfs, 1)
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    c = 0.5 * (start + end)
    half = 0.5 * np.linalg.norm(end - start)
    t = (end - start) / (2 * half)
    n = np.array([-t[1], t[0]])
    # crack curves: the middle of their bounding box on the crack line, inside the segment
    # (OCC pads bounding boxes by its tolerance, the same on both sides)
    crack_curves = []
    for (d, tag) in gmsh.model.getEntities(1):
        xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(d, tag)
        mid = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2])
        if abs(np.dot(mid - c, n)) < 1e-9 and abs(np.dot(mid - c, t)) < half:
            crack_curves.append(tag)
    assert crack_curves, "crack curve not found"
    gmsh.model.addPhysicalGroup(1, crack_curves, 2)
    return 2


def point_tags(targets):
    """Tags of the model's points within 1e-9 m of any of `targets` [m], in model order."""
    tags = []
    for (d, tag) in gmsh.model.getEntities(0):
        x = np.array(gmsh.model.getValue(0, tag, [])[:2])
        if min(np.linalg.norm(x - np.asarray(p)) for p in targets) < 1e-9:
            tags.append(tag)
    return tags


def tip_size_field(tip_pts, h_tip, h_far, dist_min):
    """A gmsh size field [m]: h_tip within dist_min of the points tip_pts, growing linearly to
    h_far over the next 20 h_far."""
    fld = gmsh.model.mesh.field
    fd = fld.add("Distance")
    fld.setNumbers(fd, "PointsList", tip_pts)
    ft = fld.add("Threshold")
    fld.setNumber(ft, "InField", fd)
    fld.setNumber(ft, "SizeMin", h_tip)
    fld.setNumber(ft, "SizeMax", h_far)
    fld.setNumber(ft, "DistMin", dist_min)
    fld.setNumber(ft, "DistMax", dist_min + 20 * h_far)
    return ft


def mesh_with_slit(size_field, crack_group, open_boundary_group=None):
    """Meshes the current gmsh model with the background size field `size_field`, duplicates
    the nodes of the curves in physical group `crack_group` (and of the points in
    `open_boundary_group`, a crack mouth on the outer boundary; the other crack ends, the tips,
    stay shared) and returns the triangles as a counter-clockwise MeshTri1 [m]. Call inside an
    initialised gmsh session."""
    gmsh.model.mesh.field.setAsBackgroundMesh(size_field)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.model.mesh.generate(2)
    gmsh.plugin.setNumber("Crack", "Dimension", 1)
    gmsh.plugin.setNumber("Crack", "PhysicalGroup", crack_group)
    if open_boundary_group is not None:
        gmsh.plugin.setNumber("Crack", "OpenBoundaryPhysicalGroup", open_boundary_group)
    gmsh.plugin.run("Crack")
    tags, coords, _ = gmsh.model.mesh.getNodes()
    etypes, _, enodes = gmsh.model.mesh.getElements(2)
    assert list(etypes) == [2], etypes
    tri = np.asarray(enodes[0], dtype=np.int64).reshape(-1, 3)
    tags = np.asarray(tags, dtype=np.int64)
    pts = np.asarray(coords).reshape(-1, 3)[:, :2]
    used = np.unique(tri)
    lut = np.full(tags.max() + 1, -1, dtype=np.int64)
    lut[tags] = np.arange(len(tags))
    remap = np.full(tags.max() + 1, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    p = pts[lut[used]]
    t_ = remap[tri]
    a, b, cc = p[t_[:, 0]], p[t_[:, 1]], p[t_[:, 2]]
    area2 = (b[:, 0] - a[:, 0]) * (cc[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (cc[:, 0] - a[:, 0])
    flip = area2 < 0
    t_[flip, 1], t_[flip, 2] = t_[flip, 2].copy(), t_[flip, 1].copy()
    return MeshTri1(p.T.copy(), t_.T.copy())


def lame_plane_stress(e_mod, nu):
    """Plane-stress Lame constants (lambda*, mu) [Pa] of the 2D stiffness per unit thickness."""
    return e_mod * nu / (1 - nu ** 2), e_mod / (2 * (1 + nu))


def stiffness(basis, e_mod, nu):
    """Plane-stress stiffness matrix per unit thickness [N/m^2 per m of displacement]."""
    lam, mu = lame_plane_stress(e_mod, nu)

    @BilinearForm
    def stiff(u, v, w):
        eps_u = sym_grad(u)
        return 2 * mu * ddot(eps_u, sym_grad(v)) + lam * trace(eps_u) * trace(sym_grad(v))

    return asm(stiff, basis)


def components(basis):
    """The component (0 = x, 1 = y) of every dof of a 2D ElementVector basis."""
    comp = np.arange(basis.N) % 2  # ElementVector interleaves components (x, y, x, y, ...)
    nodal = basis.nodal_dofs
    assert np.all(comp[nodal[0]] == 0) and np.all(comp[nodal[1]] == 1)
    return comp


def solve_condensed(K, f, u, D):
    """Solves K u = f for the dofs not in D, u[D] prescribed (direct sparse solve)."""
    Kc, fc, _, I = condense(K, f, x=u, D=D)
    u = u.copy()
    u[I] = spla.spsolve(Kc.tocsc(), fc)
    return u


def displacement_correlation(basis, u, tip, tt, s_max, e_mod, r_min, r_max):
    """K_I, K_II [Pa sqrt(m)] at one tip and the number of face-node pairs fitted.

    tt: the unit crack direction out of the tip; n = tt rotated +90 deg. The crack faces are
    the P2 nodes on the crack line at distance 0 < s <= s_max [m] behind the tip, the face of
    each from the element that holds it. Plane stress K(r) = E/8 sqrt(2 pi / r) [u] with
    [u] = u(+n face) - u(-n face), normal for K_I and tangential for K_II; K = the r -> 0
    intercept of a straight-line fit of K(r) over r in [r_min, r_max] [m]."""
    locs = basis.doflocs
    comp = components(basis)
    n = np.array([-tt[1], tt[0]])
    rel = locs - tip[:, None]
    s = -(rel[0] * tt[0] + rel[1] * tt[1])  # distance behind the tip
    dn = rel[0] * n[0] + rel[1] * n[1]
    on = (np.abs(dn) < 1e-9) & (s > 1e-12) & (s < s_max + 1e-9)
    side = np.zeros(basis.N)
    m = basis.mesh
    centroid = m.p[:, m.t].mean(axis=1)  # (2, nelems)
    csign = np.sign((centroid[0] - tip[0]) * n[0] + (centroid[1] - tip[1]) * n[1])
    for k in range(basis.element_dofs.shape[0]):
        dofs = basis.element_dofs[k]
        side[dofs] = np.where(on[dofs], csign, side[dofs])
    # pair the two faces: x-component dofs, same location
    sel = np.nonzero(on & (comp == 0))[0]
    up = sel[side[sel] > 0]
    lo = sel[side[sel] < 0]
    su, sl = s[up], s[lo]
    ou, ol = np.argsort(su), np.argsort(sl)
    up, lo, su, sl = up[ou], lo[ol], su[ou], sl[ol]
    assert len(up) == len(lo) and len(up) + len(lo) == len(sel) and np.allclose(su, sl, atol=1e-12), \
        (len(up), len(lo), len(sel))
    du = np.stack([u[up] - u[lo], u[up + 1] - u[lo + 1]])  # (2, k) jump, x and y
    jn = du[0] * n[0] + du[1] * n[1]
    jt = du[0] * tt[0] + du[1] * tt[1]
    r = su
    fit = (r >= r_min) & (r <= r_max)
    assert fit.sum() >= 4, fit.sum()
    scale = e_mod / 8.0 * np.sqrt(2 * np.pi / r[fit])
    kI = np.polyfit(r[fit], scale * jn[fit], 1)[1]
    kII = np.polyfit(r[fit], scale * jt[fit], 1)[1]
    return kI, kII, int(fit.sum())


def meta_header(title, case, n_rows, script, mesher, t_start, **code_extra):
    """The first two tables of a reference's meta file: what it is, and the code that made it
    (versions, the regenerate command, code_extra, the wall time since t_start [s])."""
    v = versions()
    code = {
        "fem": "scikit-fem", "scikit_fem_version": v["scikit-fem"], "mesher": mesher,
        "gmsh_version": v["gmsh"], "scipy_version": v["scipy"], "numpy_version": v["numpy"],
        "python_version": v["python"], "script": script,
        "regenerate_this": "reference-data/fem/.venv/bin/python " + script,
    }
    code.update(code_extra)
    code["wall_time_s"] = round(time.time() - t_start, 1)
    return [(None, {
        "title": title, "case": case, "data_file": "sif.csv", "n_rows": n_rows,
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }, False), ("code", code, False)]
