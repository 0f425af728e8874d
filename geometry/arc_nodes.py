"""Midside nodes of quadratic tetrahedra on arcs about the FAE axes.

gmsh's straight-sided quadratic elements (``Mesh.SecondOrderLinear``) turn every circle about
an FAE axis into a polygon: at a 6 mm ring size the FAE's top cavity loses 7.6 % of its
volume (docs/fea-meshes.md). gmsh's own curved placement (``SecondOrderLinear = 0``) moves
only the nodes on the CAD surfaces, and in the 0.5 mm membrane layers that inverts thousands
of elements.

Here every midside node, boundary or interior, moves to the midpoint of its edge in
cylindrical coordinates about its FAE's axis: ``r``, ``theta`` and ``z`` each the mean of the
two corners'. A hoop edge then lies on its circle, a meridional edge stays straight (as in the
axisymmetric mesh's straight-sided triangles), and, the map being smooth, the layers of a
thin wall curve together. Edges near the axis or spanning a large angle stay straight, and an
element whose Jacobian the move would make small (:data:`MIN_JACOBIAN_RATIO`) keeps its
straight midside nodes.
"""

from __future__ import annotations

import numpy as np

#: gmsh's tetra10: midside node k (4..9) sits on the edge between these corners.
TET10_EDGES = ((0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1))
#: An edge is curved only if it spans less than this angle about its axis (radians) ...
MAX_EDGE_ANGLE_RAD = 0.6
#: ... and both corners lie at least this share of the edge length away from the axis.
MIN_RADIUS_RATIO = 1.0
#: An element keeps straight midside nodes where the curved det J, at any sample point,
#: would fall below this share of its straight (constant) det J.
MIN_JACOBIAN_RATIO = 0.2

# sample points (barycentric): corners, edge midpoints, face centres, centroid
_SAMPLES = np.array(
    [np.eye(4)[i] for i in range(4)]
    + [(np.eye(4)[i] + np.eye(4)[j]) / 2 for i, j in TET10_EDGES]
    + [np.insert(np.full(3, 1 / 3), k, 0.0) for k in range(4)]
    + [np.full(4, 0.25)]
)


def arc_midpoints(a: np.ndarray, b: np.ndarray, axes_xy: np.ndarray) -> np.ndarray:
    """Midpoints ``(n, 3)`` of the edges ``a``-``b`` in cylindrical coordinates about the
    vertical axes through ``axes_xy`` ``(n, 2)`` (mm); straight midpoints for edges that
    span ``MAX_EDGE_ANGLE_RAD`` or more, or come closer to the axis than
    ``MIN_RADIUS_RATIO`` edge lengths."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    mid = 0.5 * (a + b)
    da = a[:, :2] - axes_xy
    db = b[:, :2] - axes_xy
    ra = np.hypot(da[:, 0], da[:, 1])
    rb = np.hypot(db[:, 0], db[:, 1])
    ta = np.arctan2(da[:, 1], da[:, 0])
    span = (np.arctan2(db[:, 1], db[:, 0]) - ta + np.pi) % (2 * np.pi) - np.pi
    length = np.linalg.norm(b - a, axis=1)
    ok = (np.abs(span) < MAX_EDGE_ANGLE_RAD) & (np.minimum(ra, rb) >= MIN_RADIUS_RATIO * length)
    r = 0.5 * (ra + rb)
    t = ta + 0.5 * span
    out = mid.copy()
    out[ok, 0] = axes_xy[ok, 0] + r[ok] * np.cos(t[ok])
    out[ok, 1] = axes_xy[ok, 1] + r[ok] * np.sin(t[ok])
    return out


def det_j(x10: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """det J ``(nel,)`` of the quadratic tetrahedra ``x10`` ``(nel, 10, 3)`` (gmsh order) at
    the barycentric point ``bary`` (4,) (mm^3 per unit reference volume)."""
    # dN_a / dL_k of the quadratic shape functions, then d/dxi_m = d/dL_m - d/dL_0
    dn = np.zeros((10, 4))
    for i in range(4):
        dn[i, i] = 4 * bary[i] - 1
    for k, (i, j) in enumerate(TET10_EDGES, start=4):
        dn[k, i] = 4 * bary[j]
        dn[k, j] = 4 * bary[i]
    dxi = dn[:, 1:] - dn[:, :1]  # (10, 3)
    return np.linalg.det(np.einsum("eai,am->eim", np.asarray(x10, dtype=float), dxi))


def jacobian_ratio(x10: np.ndarray) -> np.ndarray:
    """Per element ``(nel,)``: the smallest det J of the quadratic tetrahedra ``x10``
    ``(nel, 10, 3)`` (gmsh order) at 15 sample points, over the det J of their straight
    corner tetrahedra (1 for straight-sided elements, <= 0 inverted)."""
    x10 = np.asarray(x10, dtype=float)
    worst = np.min([det_j(x10, L) for L in _SAMPLES], axis=0)
    c = x10[:, :4]
    straight = np.linalg.det(np.stack([c[:, 1] - c[:, 0], c[:, 2] - c[:, 0],
                                       c[:, 3] - c[:, 0]], axis=-1))
    return worst / straight


def volume_mm3(x10: np.ndarray) -> float:
    """Volume of the quadratic tetrahedra ``x10`` (gmsh order): det J (a cubic) integrated
    exactly by a degree-3 rule."""
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    points, weights = get_quadrature(RefTet, 3)
    total = 0.0
    for X, w in zip(points.T, weights, strict=True):
        total += w * float(np.abs(det_j(x10, np.array([1 - X.sum(), *X]))).sum())
    return total


def curved_midside_nodes(
    cells: np.ndarray, xyz: np.ndarray, axes_xy: np.ndarray, element_axis: np.ndarray
) -> tuple[np.ndarray, int]:
    """New coordinates of all nodes ``(n_nodes, 3)`` with the midside nodes of the tetra10
    ``cells`` ``(nel, 10)`` (indices into ``xyz``, gmsh order) on arcs about their element's
    axis (``axes_xy[element_axis]``), and the number of elements kept straight.

    ``xyz`` must hold the straight mesh (midside nodes at their edges' midpoints). A node
    of a kept element stays straight for all its elements; the check repeats until every
    element passes (the straight mesh does).
    """
    out = np.array(xyz, dtype=float)
    edges = np.array(TET10_EDGES)
    mids = cells[:, 4:]  # (nel, 6)
    a = xyz[cells[:, edges[:, 0]]].reshape(-1, 3)
    b = xyz[cells[:, edges[:, 1]]].reshape(-1, 3)
    axis = np.repeat(axes_xy[element_axis], 6, axis=0)
    curved = arc_midpoints(a, b, axis)
    node = mids.ravel()
    out[node] = curved
    straight = np.zeros(len(cells), dtype=bool)
    while True:
        bad = jacobian_ratio(out[cells]) < MIN_JACOBIAN_RATIO
        bad &= ~straight
        if not bad.any():
            return out, int(straight.sum())
        straight |= bad
        reset = np.unique(mids[bad])
        out[reset] = xyz[reset]
