"""Frictionless self-contact of a surface by penalty, small sliding (the closing fold flanks).

The passive FAEs of a bent robot close the folds of their cavities on the inner side of the
bend (docs/robot-fea.md: 1.29 mm gaps at 0.2 mm by 36 kPa on one group). Without contact the
cavity walls pass through each other and the thin walls invert.

Pairs are found once, in the reference state (Abaqus' *small sliding*). The slaves are the
surface's P2 midside nodes: a uniform pressure on a P2 facet loads only them (A/3 each, 0 at
the corners), so a uniform contact pressure stays uniform; with corner slaves too (A/6
each) two pressed blocks tilted. Each slave takes the nearest facet that faces it (normals
opposed by more than 60 deg) and that it projects into orthogonally from the facet's outer
side, within ``search_gap_mm``. The master point keeps its facet coordinates xi on the
curved P2 facet. In the current state the gap is

    g = (x_s - p) . n,   p = sum_j N_j(xi) x_j,   n = t_1 x t_2 / |t_1 x t_2|,

(t_k = dp/dxi_k), positive while open, and the penalty energy is

    Pi_c = sum_s 1/2 k A_s <-g>^2

(k in N/mm^3, A_s the slave's share of its facets' area: both sides of a gap are slaves,
each with half its area, so the two passes give the contact pressure k <-g> once). The
residual is k A <-g> (-dg/dx) and the tangent k A (dg dg^T + g d2g): dg is analytic
(``gap_and_gradient``), d2g the central difference of dg (21 dofs per pair, exact to the
difference's round-off), so the tangent is consistent and Newton keeps its rate. Small
sliding: a slave slides along its master facet, which holds for closing folds (sub-mm
tangential motion); pairs are not searched again.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass

import numpy as np
import skfem
from scipy.spatial import cKDTree

#: normals of a node and its master facet must be opposed by more than this (cos 120 deg)
FACING = -0.5
#: barycentric tolerance of the projection (a node above a facet edge finds one of the two)
EDGE_TOL = 1e-6
#: central-difference step of d2g, relative to the pair's size (mm)
FD_STEP = 1e-6


@dataclass
class Contact:
    """Self-contact of a surface (``fea.contact``).

    boundary: a named boundary or a pattern (``cavity_*``: the union of the cavities, whose
        walls close in a bent FAE), or None for the exterior: every boundary facet in no
        named group.
    search_gap_mm: pairs are found across reference gaps up to this (mm).
    penalty_n_per_mm3: k; None: ``100 mu / search_gap_mm`` (mu = 2 C10 of the softest
        material): 1 % of the gap per mu of contact pressure.
    softening_mm: the clearance at which the pressure starts (``pressure_law``); 0: hard.
    """

    boundary: str | None = None
    search_gap_mm: float = 2.0
    penalty_n_per_mm3: float | None = None
    softening_mm: float = 0.0


def _facet_normals(mesh: skfem.Mesh, facets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(outward unit normals (f, 3), areas (f,)) of boundary facets' corner triangles."""
    p = mesh.p.T
    tri = mesh.facets[:, facets].T
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    m = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(m, axis=1)
    n = m / (2.0 * area[:, None])
    elem = mesh.f2t[0, facets]
    inside = p[mesh.t[:, elem].T].mean(axis=1)  # the element's centroid lies inside
    flip = np.einsum("fk,fk->f", inside - a, n) > 0.0
    n[flip] *= -1.0
    return n, area


def _p2_facet_nodes(mesh: skfem.Mesh, tri: np.ndarray) -> np.ndarray:
    """P2 node numbers (f, 6) of facets with corners ``tri`` (f, 3): the corners a, b, c,
    then the midside nodes of ab, bc, ca (node = vertex, or n_vertices + edge: scikit-fem's
    P2 numbering)."""
    nv = mesh.nvertices  # a quadratic mesh's p also holds its midside nodes, after these
    key = np.sort(mesh.edges, axis=0)
    keys = key[0].astype(np.int64) * nv + key[1]
    order = np.argsort(keys)
    out = [tri]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        lo, hi = np.minimum(tri[:, i], tri[:, j]), np.maximum(tri[:, i], tri[:, j])
        pos = order[np.searchsorted(keys, lo.astype(np.int64) * nv + hi, sorter=order)]
        out.append((nv + pos)[:, None])
    return np.hstack(out)


def p2_shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P2 triangle shape functions N (n, 6) and dN/dxi (n, 6, 2) at xi = (L2, L3) (n, 2),
    in the node order of ``_p2_facet_nodes``."""
    L = np.column_stack([1.0 - xi[:, 0] - xi[:, 1], xi[:, 0], xi[:, 1]])
    dL = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])  # dL_i / dxi_k
    N = np.empty((xi.shape[0], 6))
    dN = np.empty((xi.shape[0], 6, 2))
    N[:, :3] = L * (2.0 * L - 1.0)
    dN[:, :3] = (4.0 * L - 1.0)[:, :, None] * dL[None]
    for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        N[:, 3 + k] = 4.0 * L[:, i] * L[:, j]
        dN[:, 3 + k] = 4.0 * (dL[i][None] * L[:, j, None] + L[:, i, None] * dL[j][None])
    return N, dN


def surface_names(boundaries: dict[str, np.ndarray], boundary: str) -> list[str]:
    """The boundaries a ``Contact.boundary`` names: itself, or those its ``*`` / ``?``
    pattern matches (``cavity_*``: every cavity of the robot)."""
    return sorted(fnmatch.filter(boundaries, boundary)) if any(
        ch in boundary for ch in "*?[") else [b for b in (boundary,) if b in boundaries]


def surface_facets(mesh: skfem.Mesh, boundaries: dict[str, np.ndarray],
                   boundary: str | None) -> np.ndarray:
    """The contact surface's facets: named boundaries (a name or pattern), or the unnamed
    exterior (None)."""
    if boundary is not None:
        return np.unique(np.concatenate([np.asarray(boundaries[b], dtype=np.int64)
                                         for b in surface_names(boundaries, boundary)]))
    named = np.concatenate([np.asarray(v, dtype=np.int64) for v in boundaries.values()]
                           ) if boundaries else np.zeros(0, dtype=np.int64)
    return np.setdiff1d(mesh.boundary_facets(), named)


def find_pairs(mesh: skfem.Mesh, facets: np.ndarray, search_gap_mm: float,
               node_xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(slave node (n,), master facet P2 nodes (n, 6), master point xi (n, 2), slave area
    (n,)) of the reference state (module doc); ``node_xyz``: (nodes, 3) reference positions
    of the P2 nodes (vertices, then midside nodes)."""
    empty = (np.zeros(0, np.int64), np.zeros((0, 6), np.int64), np.zeros((0, 2)), np.zeros(0))
    if facets.size == 0:
        return empty
    p = mesh.p.T
    normals, areas = _facet_normals(mesh, facets)
    tri = mesh.facets[:, facets].T.copy()
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    inward = np.einsum("fk,fk->f", np.cross(b - a, c - a), normals) < 0.0
    tri[inward] = tri[inward][:, [0, 2, 1]]  # (b - a) x (c - a) outward: the gap's sign
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    nodes = _p2_facet_nodes(mesh, tri)
    # slaves: the midside nodes, which carry a P2 facet's whole uniform-pressure load (A/3
    # each, 0 at the corners), so a uniform contact pressure stays uniform
    slave, inv = np.unique(nodes[:, 3:], return_inverse=True)
    inv = inv.reshape(-1, 3)
    x_s = node_xyz[slave]
    centroid = (a + b + c) / 3.0
    radius = np.max(np.linalg.norm(np.stack([a, b, c]) - centroid, axis=2), axis=0)
    s_idx, f_idx = _candidates(x_s, centroid, radius, search_gap_mm)
    # the orthogonal projection on the corner triangle's plane, from its outer side, inside
    xs = x_s[s_idx]
    t = np.einsum("nk,nk->n", xs - a[f_idx], normals[f_idx])
    ok = (t > 0.0) & (t <= search_gap_mm)
    s_idx, f_idx, t = s_idx[ok], f_idx[ok], t[ok]
    proj = x_s[s_idx] - t[:, None] * normals[f_idx]
    lam = _barycentric(proj, a[f_idx], b[f_idx], c[f_idx])
    ok = np.all(lam >= -EDGE_TOL, axis=1)
    ok &= ~np.any(nodes[f_idx] == slave[s_idx][:, None], axis=1)  # not its own facets
    s_idx, f_idx, t, lam = s_idx[ok], f_idx[ok], t[ok], lam[ok]
    # facing: one of the node's own facets opposes the candidate (a node on an edge of the
    # surface also has a facet on the side face)
    by_node = np.argsort(inv.ravel(), kind="stable")
    own = by_node // 3  # facets of each node, grouped by node
    start = np.r_[0, np.cumsum(np.bincount(inv.ravel(), minlength=slave.size))]
    count = start[s_idx + 1] - start[s_idx]
    rows = np.repeat(np.arange(s_idx.size), count)
    entry = own[np.repeat(start[s_idx], count) + _ranks(count)]
    cos = np.einsum("nk,nk->n", normals[entry], normals[f_idx[rows]])
    best = np.full(s_idx.size, np.inf)
    np.minimum.at(best, rows, cos)
    # the node's area: a third of each of its facets that faces the candidate
    area_f = np.bincount(rows, (cos < FACING) * areas[entry] / 3.0, minlength=s_idx.size)
    ok = best < FACING
    s_idx, f_idx, t, lam, area_f = s_idx[ok], f_idx[ok], t[ok], lam[ok], area_f[ok]
    if s_idx.size == 0:
        return empty
    # the nearest facing facet per node
    order = np.lexsort((t, s_idx))
    first = order[np.r_[True, np.diff(s_idx[order]) != 0]]
    s_idx, f_idx, lam, area_f = s_idx[first], f_idx[first], lam[first], area_f[first]
    return slave[s_idx], nodes[f_idx], np.clip(lam[:, 1:], 0.0, 1.0), 0.5 * area_f


def _candidates(x_s: np.ndarray, centroid: np.ndarray, radius: np.ndarray, gap: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """(node, facet) pairs with the node within gap + the facet's radius of its centroid.
    C-level tree joins per radius class (powers of 2): one join at the largest radius found
    ten times the pairs, and a ball query's Python lists took minutes on the robot."""
    tree = cKDTree(x_s)
    out_s, out_f = [], []
    level = np.ceil(np.log2(np.maximum(radius, 1e-3))).astype(int)
    for lv in np.unique(level):
        facets = np.flatnonzero(level == lv)
        near = tree.sparse_distance_matrix(cKDTree(centroid[facets]), gap + 2.0**lv,
                                           output_type="ndarray")
        f = facets[near["j"]]
        keep = near["v"] <= gap + radius[f]
        out_s.append(near["i"][keep].astype(np.int64))
        out_f.append(f[keep])
    return np.concatenate(out_s), np.concatenate(out_f)


def _ranks(count: np.ndarray) -> np.ndarray:
    """0, 1, ..., c - 1 for each c in ``count``, concatenated."""
    return np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)


def _barycentric(x: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (n, 3) of points x in the plane of triangles (a, b, c)."""
    e1, e2, d = b - a, c - a, x - a
    d11, d12, d22 = (np.einsum("nk,nk->n", u, v) for u, v in ((e1, e1), (e1, e2), (e2, e2)))
    d1, d2 = np.einsum("nk,nk->n", d, e1), np.einsum("nk,nk->n", d, e2)
    det = d11 * d22 - d12 * d12
    l1 = (d22 * d1 - d12 * d2) / det
    l2 = (d11 * d2 - d12 * d1) / det
    return np.column_stack([1.0 - l1 - l2, l1, l2])


def gap_and_gradient(x: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g (n,) and dg/dx (n, 7, 3) for positions x (n, 7, 3) = [slave, the master facet's six
    P2 nodes] and the master point xi (n, 2).

    p = sum N_j x_j, t_k = sum dN_j/dxi_k x_j, m = t_1 x t_2, n = m / |m|, v = x_s - p:
    dg/dx_s = n, dg/dx_j = -N_j n + dN_j/dxi_1 (t_2 x q) + dN_j/dxi_2 (q x t_1) with
    q = (I - n n^T) v / |m| (the normal's rotation).
    """
    N, dN = p2_shape(xi)
    xm = x[:, 1:]
    p = np.einsum("nj,njk->nk", N, xm)
    t1 = np.einsum("nj,njk->nk", dN[:, :, 0], xm)
    t2 = np.einsum("nj,njk->nk", dN[:, :, 1], xm)
    m = np.cross(t1, t2)
    mn = np.linalg.norm(m, axis=1)
    n = m / mn[:, None]
    v = x[:, 0] - p
    g = np.einsum("nk,nk->n", v, n)
    q = (v - g[:, None] * n) / mn[:, None]
    dg = np.empty_like(x)
    dg[:, 0] = n
    dg[:, 1:] = (-N[:, :, None] * n[:, None, :]
                 + dN[:, :, 0, None] * np.cross(t2, q)[:, None, :]
                 + dN[:, :, 1, None] * np.cross(q, t1)[:, None, :])
    return g, dg


def pressure_law(g: np.ndarray, softening: np.ndarray | float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(dPi/dg, d2Pi/dg2) per unit k A of the contact energy: the penalty's -p(g).

    softening s = 0: p = -k g for g < 0 (hard penalty). s > 0 (softened, as Abaqus' softened
    pressure-overclosure): p rises from 0 at the clearance g = s as k (s - g)^2 / (4 s) and
    joins -k g at g = -s with the same slope, so p is C1 and Newton does not chatter as
    pairs touch and part.
    """
    s = np.broadcast_to(np.asarray(softening, dtype=float), g.shape)
    de = np.where(g < 0.0, g, 0.0)
    d2e = np.where(g < 0.0, 1.0, 0.0)
    soft = (s > 0.0) & (np.abs(g) < s)
    ss = np.where(soft, s, 1.0)
    de = np.where(soft, -((ss - g) ** 2) / (4.0 * ss), de)
    d2e = np.where(soft, (ss - g) / (2.0 * ss), d2e)
    return de, d2e


class ContactTerms:
    """The pairs of one or more ``Contact`` and their residual and tangent (module doc)."""

    def __init__(self, region, contacts: list[Contact], basis_u: skfem.CellBasis,
                 mu_min: float) -> None:
        mesh = region.mesh
        self.dim = mesh.dim()
        self.n_u = basis_u.N
        xyz = basis_u.doflocs[:, :: self.dim].T  # node k owns dofs dim k .. dim k + dim - 1
        parts = []
        for k, ct in enumerate(contacts):
            f = f"contacts[{k}]"
            if ct.boundary is not None and not surface_names(region.boundaries, ct.boundary):
                raise ValueError(f"{f}.boundary = {ct.boundary!r} is not allowed: a boundary "
                                 f"of the region or a pattern matching some "
                                 f"({sorted(region.boundaries)}), or None")
            if not (np.isfinite(ct.search_gap_mm) and ct.search_gap_mm > 0.0):
                raise ValueError(f"{f}.search_gap_mm = {ct.search_gap_mm!r} is not allowed: "
                                 "a positive number (mm)")
            k_pen = ct.penalty_n_per_mm3
            if k_pen is None:
                k_pen = 100.0 * mu_min / ct.search_gap_mm
            elif not (np.isfinite(k_pen) and k_pen > 0.0):
                raise ValueError(f"{f}.penalty_n_per_mm3 = {k_pen!r} is not allowed: a "
                                 "positive number (N/mm^3) or None")
            if not (np.isfinite(ct.softening_mm) and 0.0 <= ct.softening_mm
                    < ct.search_gap_mm):
                raise ValueError(f"{f}.softening_mm = {ct.softening_mm!r} is not allowed: "
                                 f"0 <= softening_mm < search_gap_mm ({ct.search_gap_mm})")
            facets = surface_facets(mesh, region.boundaries, ct.boundary)
            s, m, w, area = find_pairs(mesh, facets, ct.search_gap_mm, xyz)
            parts.append((s, m, w, area * k_pen, np.full(s.size, ct.softening_mm)))
        self.slave = np.concatenate([p[0] for p in parts])
        self.master = np.concatenate([p[1] for p in parts])  # (n, 6) P2 facet nodes
        self.xi = np.concatenate([p[2] for p in parts])  # (n, 2) master points
        self.stiffness = np.concatenate([p[3] for p in parts])  # k A_s (N/mm)
        self.softening = np.concatenate([p[4] for p in parts])  # (mm) per pair
        self.nodes = np.column_stack([self.slave, self.master])  # (n, 7) pattern nodes
        self.n_pairs = self.slave.size
        d = self.dim
        self.dofs = (d * self.nodes[..., None] + np.arange(d)).reshape(self.n_pairs, 7 * d)
        self.x0 = xyz[self.nodes]  # (n, 7, 3)
        self.gap0 = gap_and_gradient(self.x0, self.xi)[0] if self.n_pairs else np.zeros(0)

    def block(self) -> tuple[np.ndarray, int, np.ndarray, int]:
        """The pattern block (pair nodes, dim) x (pair nodes, dim)."""
        return (self.nodes, self.dim, self.nodes, self.dim)

    def evaluate(self, u: np.ndarray, tangent: bool
                 ) -> tuple[np.ndarray, np.ndarray | None, dict[str, float]]:
        """(r_u (n_u,), tangent or None, state: active pairs, the largest penetration (mm)
        and the total normal contact force (N)). The tangent is (the active pairs, their
        (21, 21) blocks in the dofs order of ``dofs``): inactive pairs add nothing, and on
        the robot a full (pairs, 21, 21) array would be 75 MB per iteration."""
        x = self.x0 + u[self.dofs].reshape(self.x0.shape)
        g, dg = gap_and_gradient(x, self.xi)
        de, d2e = pressure_law(g, self.softening)
        active = de != 0.0
        force = self.stiffness * de  # dPi/dg <= 0
        r = force[:, None, None] * dg  # (pairs, 7, 3): the order of ``dofs``
        r_u = np.bincount(self.dofs.ravel(), r.ravel(), minlength=self.n_u)
        state = {"active_pairs": int(active.sum()), "pairs": int(self.n_pairs),
                 "max_penetration_mm": float(max(0.0, -g.min())) if g.size else 0.0,
                 "normal_force_n": float(-force.sum())}
        if not tangent:
            return r_u, None, state
        size = 7 * self.dim
        idx = np.flatnonzero(active)
        K = np.zeros((idx.size, size, size))
        if idx.size:
            xa, xia = x[idx], self.xi[idx]
            h = FD_STEP * np.linalg.norm(xa[:, 2] - xa[:, 1], axis=1)
            d2g = np.empty((idx.size, size, size))
            for j in range(size):
                e = np.zeros((idx.size, size))
                e[:, j] = h
                gp = gap_and_gradient(xa + e.reshape(xa.shape), xia)[1].reshape(idx.size, -1)
                gm = gap_and_gradient(xa - e.reshape(xa.shape), xia)[1].reshape(idx.size, -1)
                d2g[:, :, j] = (gp - gm) / (2.0 * h[:, None])
            d2g = 0.5 * (d2g + d2g.transpose(0, 2, 1))
            dga = dg[idx].reshape(idx.size, -1)
            K = self.stiffness[idx, None, None] * (
                d2e[idx, None, None] * dga[:, :, None] * dga[:, None, :]
                + de[idx, None, None] * d2g)
        return r_u, (idx, K), state
