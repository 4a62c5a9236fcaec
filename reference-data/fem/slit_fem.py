"""Plane-stress FEM of plates with slit cracks, shared by aa_plate_sif.py, sen_plate_sif.py and
crack_paths.py.

The pieces that do not depend on the specimen: meshing a gmsh model whose crack curves are in a
physical group (gmsh's Crack plugin duplicates their nodes, so the crack is a slit:
mesh_with_slit, for straight cracks), or a polyline crack of any kinks cut by the mesh's
topology (embed_polylines, mesh_with_cut), the P2 stiffness of a plane-stress plate per unit
thickness, the condensed direct solve, and K_I, K_II at a tip by displacement correlation or by
the interaction integral. SI units throughout.
"""

import contextlib
import time

import numpy as np
import scipy.sparse.linalg as spla

import gmsh
from skfem import Basis, BilinearForm, MeshTri1, asm, condense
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


def embed_polylines(surface, polylines):
    """Adds the crack polylines (each a list of >= 2 points [m], one straight slit segment
    between consecutive points) to the OCC model and embeds them in `surface` (a list of
    (2, tag)), which must stay one surface: physical group 1 is the surface, 2 the crack
    curves (for mesh_with_slit). A polyline may end on the outer boundary (an edge crack's
    mouth), but must not cut the surface in two. The crack curves are the pieces the fragment
    makes of the added lines (its output map), so kinked and curved paths need no geometric
    search. Call inside an initialised gmsh session."""
    occ = gmsh.model.occ
    lines = []
    for pl in polylines:
        assert len(pl) >= 2, pl
        pts = [occ.addPoint(float(x), float(y), 0) for (x, y) in pl]
        lines += [occ.addLine(a, b) for a, b in zip(pts[:-1], pts[1:])]
    _, outmap = occ.fragment(surface, [(1, c) for c in lines])
    occ.synchronize()
    surfs = [tag for (d, tag) in gmsh.model.getEntities(2)]
    assert len(surfs) == 1, f"the crack splits the surface: {surfs}"
    gmsh.model.addPhysicalGroup(2, surfs, 1)
    crack_curves = sorted({tag for m in outmap[len(surface):] for (d, tag) in m if d == 1})
    assert crack_curves, "crack curves not found"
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


def split_along_edges(t, n_nodes, crack_edges):
    """Cuts a triangulation along `crack_edges` (pairs of node indices): every node on them is
    duplicated once per fan of its triangles that the cut edges separate (triangles around the
    node joined through an edge that is not cut form one fan). A crack tip, whose fan the cut
    only enters, keeps one node; a node inside the crack gets two; a mouth on the outer
    boundary gets two. Purely topological, so kinks of any angle are cut correctly (gmsh's
    Crack plugin assigns the elements around a sharp kink by the crack normal and can open a
    spurious slit there). Returns the new triangles (3, n) and, per new node, the index of the
    node it copies (the first n_nodes map to themselves)."""
    t = np.array(t, dtype=np.int64, copy=True)
    cut = {tuple(sorted(e)) for e in np.asarray(crack_edges, dtype=np.int64).tolist()}
    on = sorted({v for e in cut for v in e})
    # triangles around each crack node
    fans = {v: [] for v in on}
    onset = set(on)
    for k in range(t.shape[1]):
        for v in t[:, k]:
            if int(v) in onset:
                fans[int(v)].append(k)
    source = list(range(n_nodes))
    for v in on:
        tris = fans[v]
        parent = {k: k for k in tris}

        def find(k):
            while parent[k] != k:
                parent[k] = parent[parent[k]]
                k = parent[k]
            return k

        by_edge = {}
        for k in tris:
            for w in t[:, k]:
                w = int(w)
                if w != v:
                    by_edge.setdefault(w, []).append(k)
        for w, ks in by_edge.items():
            if (min(v, w), max(v, w)) in cut:
                continue
            for k in ks[1:]:
                parent[find(k)] = find(ks[0])
        comps = {}
        for k in tris:
            comps.setdefault(find(k), []).append(k)
        for extra in list(comps.values())[1:]:
            new = len(source)
            source.append(v)
            for k in extra:
                t[t[:, k] == v, k] = new
    return t, np.asarray(source, dtype=np.int64)


def mesh_with_cut(size_field, crack_group):
    """As mesh_with_slit, but the slit is cut by split_along_edges instead of gmsh's Crack
    plugin: for kinked polyline cracks. Open ends on the outer boundary (mouths) are found by
    the topology, no group needed. Returns a counter-clockwise MeshTri1 [m]. Call inside an
    initialised gmsh session."""
    gmsh.model.mesh.field.setAsBackgroundMesh(size_field)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.model.mesh.generate(2)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    etypes, _, enodes = gmsh.model.mesh.getElements(2)
    assert list(etypes) == [2], etypes
    tags = np.asarray(tags, dtype=np.int64)
    lut = np.full(tags.max() + 1, -1, dtype=np.int64)
    lut[tags] = np.arange(len(tags))
    pts = np.asarray(coords).reshape(-1, 3)[:, :2]
    tri = lut[np.asarray(enodes[0], dtype=np.int64).reshape(-1, 3)].T
    edges = []
    for c in gmsh.model.getEntitiesForPhysicalGroup(1, crack_group):
        ct, _, cn = gmsh.model.mesh.getElements(1, int(c))
        assert list(ct) == [1], ct
        edges.append(lut[np.asarray(cn[0], dtype=np.int64).reshape(-1, 2)])
    used = np.unique(tri)
    remap = np.full(len(tags), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    t_, src = split_along_edges(remap[tri], len(used), remap[np.concatenate(edges)])
    p = pts[used][src]
    a, b, cc = p[t_[0]], p[t_[1]], p[t_[2]]
    area2 = (b[:, 0] - a[:, 0]) * (cc[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (cc[:, 0] - a[:, 0])
    flip = area2 < 0
    t_[1, flip], t_[2, flip] = t_[2, flip].copy(), t_[1, flip].copy()
    return MeshTri1(p.T.copy(), t_.copy())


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


def solve_condensed(K, f, u, D, symmetric=False):
    """Solves K u = f for the dofs not in D, u[D] prescribed (direct sparse solve). With
    `symmetric` (K symmetric) SuperLU orders A^T + A by minimum degree and pivots on the
    diagonal: about twice as fast on the 2D plates, the same solution to round-off."""
    Kc, fc, _, I = condense(K, f, x=u, D=D)
    u = u.copy()
    if symmetric:
        lu = spla.splu(Kc.tocsc(), permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
        u[I] = lu.solve(fc)
    else:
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


def williams_fields(x1, x2, mode, e_mod, nu):
    """The plane-stress near-tip (Williams) field of unit K_I (mode 1) or K_II (mode 2) in the
    tip frame (x1 ahead of the tip, x2 = x1 rotated +90 deg, crack faces at theta = +/- pi):
    (stress s[i, j] [Pa / (Pa sqrt(m))], displacement u[i] [m / (Pa sqrt(m))]) at x (arrays)."""
    mu = e_mod / (2 * (1 + nu))
    kappa = (3 - nu) / (1 + nu)
    r = np.hypot(x1, x2)
    th = np.arctan2(x2, x1)
    c, s = np.cos(th / 2), np.sin(th / 2)
    c3, s3 = np.cos(1.5 * th), np.sin(1.5 * th)
    f = 1 / np.sqrt(2 * np.pi * r)
    g = np.sqrt(r / (2 * np.pi)) / (2 * mu)
    if mode == 1:
        s11, s22, s12 = f * c * (1 - s * s3), f * c * (1 + s * s3), f * c * s * c3
        u1, u2 = g * c * (kappa - 1 + 2 * s ** 2), g * s * (kappa + 1 - 2 * c ** 2)
    else:
        s11, s22, s12 = -f * s * (2 + c * c3), f * s * c * c3, f * c * (1 - s * s3)
        u1, u2 = g * s * (kappa + 1 + 2 * c ** 2), -g * c * (kappa - 1 - 2 * s ** 2)
    return np.array([[s11, s12], [s12, s22]]), np.array([u1, u2])


def interaction_integral(basis, u, tip, tt, e_mod, nu, r_in, r_out):
    """K_I, K_II [Pa sqrt(m)] at one tip by the interaction (M-) integral in its domain form,
    M = int (sigma_ij u^aux_i,1 + sigma^aux_ij u_i,1 - sigma_ik eps^aux_ik delta_1j) q_,j dA
    in the tip frame (tt = the unit crack direction out of the tip, x2 = tt rotated +90 deg),
    q = 1 within r_in and 0 beyond r_out [m] of the tip (a cosine ramp between), and
    K = E M / 2 (plane stress) with the auxiliary Williams field of unit K_I, then K_II. The
    crack faces inside r_out must be straight and traction-free (for a kinked crack: r_out
    below the last segment's length), and no other crack may enter it."""
    lam, mu = lame_plane_stress(e_mod, nu)
    tt = np.asarray(tt, dtype=float)
    R = np.array([tt, [-tt[1], tt[0]]])  # rows: the tip frame's axes
    # the elements on the ramp (q_,j = 0 elsewhere): a vertex within r_out + the longest edge
    m = basis.mesh
    dv = np.hypot(m.p[0] - tip[0], m.p[1] - tip[1])[m.t]  # (3, nel)
    edge = max(float(np.max(np.hypot(*(m.p[:, m.t[i]] - m.p[:, m.t[(i + 1) % 3]])))) for i in range(3))
    sel = np.nonzero((dv.min(axis=0) < r_out) & (dv.max(axis=0) > r_in - edge))[0]
    rb = Basis(m, basis.elem, intorder=4, elements=sel)
    xq = rb.global_coordinates().value  # (2, nsel, nqp)
    rel = xq - np.asarray(tip, dtype=float)[:, None, None]
    r = np.hypot(rel[0], rel[1])
    dx = rb.dx
    grad = rb.interpolate(u).grad  # g[i, j] = du_i / dx_j, global frame
    g = np.einsum("ai,ij...,bj->ab...", R, grad, R)  # tip frame
    eps = 0.5 * (g + np.swapaxes(g, 0, 1))
    sig = 2 * mu * eps
    tr = eps[0, 0] + eps[1, 1]
    sig[0, 0] = sig[0, 0] + lam * tr
    sig[1, 1] = sig[1, 1] + lam * tr
    x1 = R[0, 0] * rel[0] + R[0, 1] * rel[1]
    x2 = R[1, 0] * rel[0] + R[1, 1] * rel[1]
    ramp = (r > r_in) & (r < r_out)
    rs = np.where(r > 0, r, 1.0)
    dq = np.where(ramp, -0.5 * np.pi / (r_out - r_in) * np.sin(np.pi * (r - r_in) / (r_out - r_in)), 0.0)
    q1, q2 = dq * x1 / rs, dq * x2 / rs
    out = []
    for mode in (1, 2):
        sa, ua = williams_fields(x1, x2, mode, e_mod, nu)
        # d u^aux / d x1 by a central difference (the field is smooth off the tip and the faces)
        hx = 1e-6 * rs
        _, up = williams_fields(x1 + hx, x2, mode, e_mod, nu)
        _, um = williams_fields(x1 - hx, x2, mode, e_mod, nu)
        ua1 = (up - um) / (2 * hx)
        ea = np.empty_like(sa)  # auxiliary strain from its stress (plane stress compliance)
        ea[0, 0] = (sa[0, 0] - nu * sa[1, 1]) / e_mod
        ea[1, 1] = (sa[1, 1] - nu * sa[0, 0]) / e_mod
        ea[0, 1] = ea[1, 0] = sa[0, 1] / (2 * mu)
        w12 = (sig * ea).sum(axis=(0, 1))
        term1 = (sig[0, 0] * ua1[0] + sig[1, 0] * ua1[1] + sa[0, 0] * g[0, 0] + sa[1, 0] * g[1, 0]
                 - w12) * q1
        term2 = (sig[0, 1] * ua1[0] + sig[1, 1] * ua1[1] + sa[0, 1] * g[0, 0] + sa[1, 1] * g[1, 0]) * q2
        out.append(0.5 * e_mod * float(np.sum((term1 + term2) * dx)))
    return out[0], out[1]


def meta_header(title, case, n_rows, script, mesher, t_start, data_file="sif.csv",
                regenerate=None, **code_extra):
    """The first two tables of a reference's meta file: what it is (data_file, the CSV it
    describes), and the code that made it (versions, the regenerate command: `regenerate`, by
    default the script run by the venv's python; code_extra; the wall time since t_start
    [s])."""
    v = versions()
    code = {
        "fem": "scikit-fem", "scikit_fem_version": v["scikit-fem"], "mesher": mesher,
        "gmsh_version": v["gmsh"], "scipy_version": v["scipy"], "numpy_version": v["numpy"],
        "python_version": v["python"], "script": script,
        "regenerate_this": regenerate or "reference-data/fem/.venv/bin/python " + script,
    }
    code.update(code_extra)
    code["wall_time_s"] = round(time.time() - t_start, 1)
    return [(None, {
        "title": title, "case": case, "data_file": data_file, "n_rows": n_rows,
        "generated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }, False), ("code", code, False)]
