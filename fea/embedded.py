"""Embedded reinforcement: a stiff wire (the FAU's spring coil) carried by the host solid.

The technique of Abaqus' ``*EMBEDDED ELEMENT`` and rebar layers: the wire is not meshed; its
points are located once in the host elements (element and reference coordinates), and its
motion is the host's P2 displacement field interpolated there, so it adds no unknowns. Its
strain energy is added to the host's, with the consistent tangent. The wire's volume is not
removed from the host (silicone/steel E ratio ~ 1e-6: the double-counted stiffness is
negligible).

* 3D (``Region.lines[group]``: 2-node ``line`` or 3-node ``line3`` cells along the wire's
  centre line): a truss of cross-section A sampled at Gauss points along each cell, with the
  reference unit tangent t and length weight dS. The stretch is lambda = |F_host t|.
* Axisymmetric (``Region.points[group]``: one (r, z) point per wire section): each point is a
  closed hoop ring of area A at radius R, with lambda = F_33 = (R + u_r) / R and the ring's
  length 2 pi R as its weight. The ring has no stiffness in the (r, z) plane: a helix of pitch
  angle beta carries its wire strain eps = cos^2(beta) eps_theta + sin^2(beta) eps_z, so its
  axial stiffness is E A sin^4(beta) per wire length (3e-7 E A at the FAU's beta = 1.4 deg) and
  its hoop stiffness is cos^3(beta) = 0.9991 of the ring's (docs/coil.md).

Both use a law linear in the stretch: engineering (Biot) strain e = lambda - 1, axial force
N = E A e, energy per reference volume W = E e^2 / 2. With f the stretched unit direction
(lambda = |f|; axisym: the hoop stretch as a 1-vector), g_A = d f / d u_A and
s = E (lambda - 1) / lambda:

    energy   Pi        = sum_q w_q E e_q^2 / 2                          (w_q = A dS_q, N mm)
    residual r_(A,k)   = sum_q w_q s_q f_k g_A
    tangent  K_(Ak,Bl) = sum_q w_q g_A g_B (E f_k f_l / lambda^3 + s_q delta_kl)

The law is linear in the stretch: a ring's hoop stretch is linear in u_r, so its energy is
exactly quadratic in axisymmetry (the Newton iterations see no wire nonlinearity there).

The solver (``fea.system``) assembles the wire in mixed form (:meth:`EmbeddedTerms.mixed`):
the wire stress sigma at each Gauss point is an unknown, with
Pi = sum_q w (sigma (lambda - 1) - sigma^2 / (2 E)); eliminating sigma gives the law above. In
displacement form, a Newton step that rotates a stiff wire leaves a stretch error quadratic in
the rotation, which E = 200 GPa turns into forces that the line search rejects: a 3D tube
with a steel ring needed 15 Newton iterations against 7 for the silicone alone. In mixed form
it needed 6 (docs/coil.md).

For small strain, a ring adds the radial stiffness 2 pi E A / R (N/mm, whole ring), i.e.
E A / R^2 per unit length of circumference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Gauss points per wire cell (2-node / 3-node cells).
GAUSS_POINTS = {2: 2, 3: 3}
#: Largest distance (as a fraction of the host element's longest edge) by which a wire point may
#: lie outside the host mesh (a curved boundary meshed with straight facets) and still be placed.
OUTSIDE_TOLERANCE = 0.25
#: Nearest host elements (by centroid) tried per point.
CANDIDATES = 24


#: Rings on the section's perimeter when an axisymmetric wire section is spread out.
SECTION_POINTS = 8


@dataclass(frozen=True)
class Reinforcement:
    """An embedded wire: the tagged ``group`` of ``Region.lines`` (3D) or ``Region.points``
    (axisymmetric), with the wire's cross-section ``area_mm2`` and ``youngs_modulus_mpa``.

    ``section_radius_mm`` (axisymmetric only; 0: the centre alone): spread each section's
    ring over its centre and ``SECTION_POINTS`` rings on the circle of that radius (the wire's
    radius), each with 1/9 of the area. A wire section is a rigid inclusion in silicone; a
    centre ring alone ties the host at one point and, on the FAU, made it 4-9 % softer than the
    meshed wire (docs/coil.md)."""

    group: str
    area_mm2: float
    youngs_modulus_mpa: float
    section_radius_mm: float = 0.0


@dataclass
class Located:
    """Points located in host elements: ``element`` (n,), reference coordinates ``xi`` (n, dim),
    ``outside_mm`` (n,) distance outside the host element (0 inside; outside: the distance to
    the element point of the clipped barycentric coordinates, an upper bound)."""

    element: np.ndarray
    xi: np.ndarray
    outside_mm: np.ndarray


def _host_element(basis_u):
    return basis_u.elem.elem  # the scalar P2 element of the vector basis


def _element_dofs(basis_u) -> np.ndarray:
    """(e, a, dim) global displacement dofs of the vector P2 basis."""
    dim = basis_u.mesh.dim()
    nbs = basis_u.Nbfun // dim
    return basis_u.element_dofs.reshape(nbs, dim, -1).transpose(2, 0, 1)


def _shape(elem, xi: np.ndarray, na: int) -> tuple[np.ndarray, np.ndarray]:
    """phi (n, a) and dphi/dxi (n, a, dim) of the scalar P2 element at reference points xi."""
    phi, dphi = [], []
    for a in range(na):
        v, g = elem.lbasis(xi.T, a)
        phi.append(np.asarray(v))
        dphi.append(np.asarray(g).T)
    return np.stack(phi, axis=1), np.stack(dphi, axis=1)


def locate(basis_u, points: np.ndarray, label: str = "points") -> Located:
    """Find each point's host element and reference coordinates (once, before the solve).

    Candidates are the ``CANDIDATES`` elements with the nearest centroids; for each, the
    isoparametric P2 map is inverted by Newton's method and the candidate whose barycentric
    coordinates are least negative wins (a point on a shared face takes either neighbour). A
    point outside every element by at most ``OUTSIDE_TOLERANCE`` of the element's longest edge
    (a curved wall meshed with straight facets) is kept with its extrapolated coordinates;
    farther out raises ValueError naming ``label``.
    """
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float)
    mesh = basis_u.mesh
    dim = mesh.dim()
    if points.ndim != 2 or points.shape[0] != dim or not np.isfinite(points).all():
        raise ValueError(f"{label} is not allowed: finite coordinates of shape ({dim}, n)")
    elem = _host_element(basis_u)
    dofs = _element_dofs(basis_u)
    na = dofs.shape[1]
    nodes = basis_u.doflocs[:, dofs[..., 0]].transpose(1, 2, 0)  # (e, a, dim)
    corners = nodes[:, : dim + 1]
    centroid = corners.mean(axis=1)
    edge = np.max(np.linalg.norm(corners[:, :, None] - corners[:, None], axis=-1), axis=(1, 2))
    k = min(CANDIDATES, mesh.nelements)
    _, cand = cKDTree(centroid).query(points.T, k=k)
    cand = np.asarray(cand).reshape(points.shape[1], k)
    n = points.shape[1]
    X = np.repeat(points.T[:, None, :], k, axis=1).reshape(-1, dim)
    Xe = nodes[cand.ravel()]  # (n k, a, dim)
    xi = np.full((n * k, dim), 1.0 / (dim + 1))
    for _ in range(8):  # affine hosts converge in one step; curved P2 hosts in a few
        phi, dphi = _shape(elem, xi, na)
        x = np.einsum("pa,pad->pd", phi, Xe)
        jac = np.einsum("pad,paj->pdj", Xe, dphi)
        step = np.linalg.solve(jac, (X - x)[..., None])[..., 0]
        xi = xi + step
        if np.max(np.abs(step)) < 1e-13:
            break
    bary = np.concatenate([1.0 - xi.sum(axis=1, keepdims=True), xi], axis=1)
    score = bary.min(axis=1).reshape(n, k)
    best = np.argmax(score, axis=1)
    pick = np.arange(n) * k + best
    element = cand[np.arange(n), best]
    xi = xi[pick]
    # distance outside: to the nearest point of the element (clipped barycentrics, mapped)
    clipped = np.clip(bary[pick], 0.0, None)
    clipped /= clipped.sum(axis=1, keepdims=True)
    phi, _ = _shape(elem, clipped[:, 1:], na)
    nearest = np.einsum("pa,pad->pd", phi, nodes[element])
    outside = np.where(score[np.arange(n), best] >= -1e-10, 0.0,
                       np.linalg.norm(points.T - nearest, axis=1))
    far = outside > OUTSIDE_TOLERANCE * edge[element]
    if far.any():
        i = int(np.flatnonzero(far)[0])
        raise ValueError(
            f"{label} is not allowed: {int(far.sum())} points lie outside the host mesh, e.g. "
            f"point {i} at {np.round(points[:, i], 4).tolist()} mm, {outside[i]:.3g} mm from "
            f"the nearest element (allowed: {OUTSIDE_TOLERANCE} of its edge, "
            f"{OUTSIDE_TOLERANCE * edge[element[i]]:.3g} mm)"
        )
    return Located(element, xi, outside)


def _line_shape(cells: np.ndarray, label: str):
    """Gauss weights (g,) and shape-function derivatives dN/ds (g, n) of the line cells
    (rows: node indices in meshio order, ``line3``: end, end, middle), s in [-1, 1]."""
    if cells.ndim != 2 or cells.shape[1] not in GAUSS_POINTS or cells.size == 0:
        raise ValueError(f"{label} is not allowed: line cells with 2 or 3 nodes")
    s, gw = np.polynomial.legendre.leggauss(GAUSS_POINTS[cells.shape[1]])
    if cells.shape[1] == 2:
        dN = np.stack([-0.5 + 0 * s, 0.5 + 0 * s], axis=1)
    else:
        dN = np.stack([s - 0.5, s + 0.5, -2 * s], axis=1)
    return gw, dN


@dataclass
class EmbeddedTerms:
    """The wire cells of all reinforcements of a problem, ready to evaluate.

    Per cell c (a truss cell in 3D, a ring in axisymmetry) with its Gauss points q:
    ``dofs`` (c, A, dim) the host dofs of the cell's nodes (A = nodes x host element nodes);
    ``g`` (c, q, A) d(f)/d(u_A); ``t`` (c, q, m) the reference unit direction (m = dim in 3D;
    1 in axisymmetry: the hoop stretch, coupled to u_r only); ``weight`` (c, q) = A dS (mm^3);
    ``modulus`` (c, q) E (MPa).
    """

    dofs: np.ndarray
    g: np.ndarray
    t: np.ndarray
    weight: np.ndarray
    modulus: np.ndarray
    dim: int
    n_u: int

    @property
    def components(self) -> int:
        return self.t.shape[-1]

    def blocks(self) -> list[tuple[np.ndarray, int, np.ndarray, int]]:
        """Sparse-pattern block of the cells (host nodes x host nodes, dim x dim)."""
        nodes = self.dofs[..., 0] // self.dim
        return [(nodes, self.dim, nodes, self.dim)]

    def _stretch(self, u: np.ndarray) -> np.ndarray:
        m = self.components
        return self.t + np.einsum("cqa,cak->cqk", self.g, u[self.dofs[..., :m]])

    def strain(self, u: np.ndarray) -> np.ndarray:
        """Engineering (Biot) strain lambda - 1 (c, q): axial, or hoop in axisymmetry."""
        f = self._stretch(u)
        return np.sqrt(np.einsum("cqk,cqk->cq", f, f)) - 1.0

    def energy(self, u: np.ndarray) -> float:
        """Strain energy of the wires (N mm)."""
        e = self.strain(u)
        return float(np.sum(0.5 * self.weight * self.modulus * e * e))

    def evaluate(self, u: np.ndarray, tangent: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Internal force on the u dofs (n_u,) and the per-cell tangent values laid out
        (c, A, dim, A, dim) for :meth:`blocks` (None without ``tangent``)."""
        m, d = self.components, self.dim
        f = self._stretch(u)
        lam = np.sqrt(np.einsum("cqk,cqk->cq", f, f))
        s = self.modulus * (lam - 1.0) / lam  # dW/df = s f
        r = np.einsum("cq,cqa,cqk->cak", self.weight * s, self.g, f)
        force = np.bincount(self.dofs[..., :m].ravel(), r.ravel(), minlength=self.n_u)
        if not tangent:
            return force, None
        nc, _, na = self.g.shape
        K = np.zeros((nc, na, d, na, d))
        # d2W/df2 = (E / lambda^3) f f^T + s I: the material and the geometric part
        gf = self.g[..., None] * f[:, :, None, :]  # (c, q, A, m)
        wgf = (self.weight * self.modulus / lam**3)[..., None, None] * gf
        K[:, :, :m, :, :m] = np.einsum("cqak,cqbl->cakbl", gf, wgf)
        geo = np.einsum("cqa,cqb->cab", (self.weight * s)[..., None] * self.g, self.g)
        for k in range(m):
            K[:, :, k, :, k] += geo
        return force, K


    # -- mixed form: the wire stress as an unknown (used by fea.system) ----------------------
    @property
    def weight_norm(self) -> float:
        """||w||: the scale of the stretch residual (a relative strain error)."""
        return float(np.linalg.norm(self.weight))

    @property
    def n_stress(self) -> int:
        """Number of wire-stress unknowns (one per Gauss point)."""
        return self.weight.size

    def stress_blocks(self, first_node: int) -> list[tuple[np.ndarray, int, np.ndarray, int]]:
        """Pattern blocks of the mixed form: (u, u), (u, sigma), (sigma, u), (sigma, sigma);
        the stress unknowns are pattern nodes ``first_node + (c q)``."""
        nodes = self.dofs[..., 0] // self.dim
        sn = first_node + np.arange(self.n_stress).reshape(self.weight.shape)
        return [(nodes, self.dim, nodes, self.dim), (nodes, self.dim, sn, 1),
                (sn, 1, nodes, self.dim), (sn, 1, sn, 1)]

    def mixed(self, u: np.ndarray, sigma: np.ndarray, tangent: bool):
        """Perturbed-Lagrangian wire: Pi = sum_q w (sigma (lambda - 1) - sigma^2 / (2 E)).

        Eliminating sigma gives the Biot wire of :meth:`evaluate` (sigma = E (lambda - 1)). As
        an unknown, sigma follows the Newton update of the linearised stretch, so a step that
        rotates a stiff wire (its stretch error is quadratic in the rotation) does not turn
        that error into E-sized forces: it stays in the stretch residual (like the u/p
        pressure of an incompressible solid). Returns (r_u (n_u,), r_sigma (c q,) = w (lambda
        - 1 - sigma / E), tangent values of :meth:`stress_blocks` or None).
        """
        m, d = self.components, self.dim
        f = self._stretch(u)
        lam = np.sqrt(np.einsum("cqk,cqk->cq", f, f))
        sig = sigma.reshape(self.weight.shape)
        n = f / lam[..., None]  # d lambda / d f
        r = np.einsum("cq,cqa,cqk->cak", self.weight * sig, self.g, n)
        r_u = np.bincount(self.dofs[..., :m].ravel(), r.ravel(), minlength=self.n_u)
        r_s = (self.weight * (lam - 1.0 - sig / self.modulus)).ravel()
        if not tangent:
            return r_u, r_s, None
        nc, nq, na = self.g.shape
        # K_uu = w sigma g g (I - n n) / lambda: the geometric part only
        c = self.weight * sig / lam
        K = np.zeros((nc, na, d, na, d))
        gg = np.einsum("cqa,cqb,cq->cqab", self.g, self.g, c)
        K[:, :, :m, :, :m] = -np.einsum("cqab,cqk,cql->cakbl", gg, n, n)
        geo = gg.sum(axis=1)
        for k in range(m):
            K[:, :, k, :, k] += geo
        K_us = np.zeros((nc, na, d, nq))
        K_us[:, :, :m, :] = np.einsum("cq,cqa,cqk->cakq", self.weight, self.g, n)
        eye = np.eye(nq)
        K_ss = -(self.weight / self.modulus)[:, :, None] * eye  # (c, q, q)
        return r_u, r_s, [K, K_us, K_us.transpose(0, 3, 1, 2), K_ss]


def _truss_cells(basis_u, pts: np.ndarray, cells: np.ndarray, label: str):
    """3D truss cells: the cell nodes are located in host elements and move with them; the
    stretch at a Gauss point is |dx/ds| / |dX/ds| from the interpolated node positions (so
    consecutive cells share their nodes' motion: the wire is continuous)."""
    cells = np.asarray(cells, dtype=np.int64)
    gw, dN = _line_shape(cells, label)
    if cells.min() < 0 or cells.max() >= pts.shape[1]:
        raise ValueError(f"{label} is not allowed: cell node indices out of range")
    used, inverse = np.unique(cells, return_inverse=True)
    cells = inverse.reshape(cells.shape)
    where = locate(basis_u, pts[:, used], label)
    elem = _host_element(basis_u)
    all_dofs = _element_dofs(basis_u)
    na = all_dofs.shape[1]
    phi, _ = _shape(elem, where.xi, na)  # (node, a)
    Xc = pts[:, used].T[cells]  # (c, n, dim)
    dX = np.einsum("qn,cnd->cqd", dN, Xc)
    length = np.linalg.norm(dX, axis=-1)  # |dX/ds| (c, q)
    if not np.all(length > 0):
        raise ValueError(f"{label} is not allowed: a line cell of zero length")
    t = dX / length[..., None]
    nc, nn = cells.shape
    # g[c, q, (n, a)] = dN_n(s_q) phi_a(xi_n) / |dX/ds|
    g = (dN[None, :, :, None] * phi[cells][:, None, :, :]) / length[..., None, None]
    g = g.reshape(nc, dN.shape[0], nn * na)
    dofs = all_dofs[where.element][cells].reshape(nc, nn * na, -1)
    return dofs, g, t, length * gw


def _spread(x: np.ndarray, rf: Reinforcement, label: str) -> tuple[np.ndarray, float]:
    """Ring points of the sections (centres, or centres + perimeter rings) and their area."""
    rs = rf.section_radius_mm
    if not (isinstance(rs, int | float) and np.isfinite(rs) and 0.0 <= rs < x[0].min()):
        raise ValueError(f"{label} is not allowed with section_radius_mm = {rs!r}: a number "
                         f">= 0 and below the smallest ring radius {x[0].min():g} mm")
    if rs == 0.0:
        return x, rf.area_mm2
    ang = 2.0 * np.pi * np.arange(SECTION_POINTS) / SECTION_POINTS
    ring = rs * np.stack([np.cos(ang), np.sin(ang)])
    pts = np.concatenate([x, *(x + ring[:, k : k + 1] for k in range(SECTION_POINTS))], axis=1)
    return pts, rf.area_mm2 / (SECTION_POINTS + 1)


def embedded_terms(region, reinforcements, basis_u) -> EmbeddedTerms | None:
    """Locate the wires of ``reinforcements`` in ``region``'s host mesh (ValueError naming
    ``reinforcements[i]`` for a bad entry); None without reinforcement."""
    if not reinforcements:
        return None
    dim = basis_u.mesh.dim()
    elem = _host_element(basis_u)
    all_dofs = _element_dofs(basis_u)
    na = all_dofs.shape[1]
    parts = []
    for i, rf in enumerate(reinforcements):
        key = f"reinforcements[{i}]"
        if not isinstance(rf, Reinforcement):
            raise ValueError(f"{key} = {rf!r} is not allowed: a Reinforcement")
        for name in ("area_mm2", "youngs_modulus_mpa"):
            v = getattr(rf, name)
            if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
                raise ValueError(f"{key}.{name} = {v!r} is not allowed: a number > 0")
        label = f"{key}.group = {rf.group!r}"
        if region.analysis == "3d":
            lines = getattr(region, "lines", {})
            if rf.group not in lines:
                raise ValueError(
                    f"{label} is not allowed: not a line group of the mesh "
                    f"(available: {sorted(lines)})")
            pts, cells = lines[rf.group]
            pts = np.asarray(pts, float)
            if pts.ndim != 2 or pts.shape[0] != 3:
                raise ValueError(f"{label} is not allowed: line points of shape (3, n)")
            dofs, g, t, ds = _truss_cells(basis_u, pts, cells, label)
            weight = rf.area_mm2 * ds
        elif region.analysis == "axisymmetric":
            groups = getattr(region, "points", {})
            if rf.group not in groups:
                raise ValueError(
                    f"{label} is not allowed: not a point group of the mesh "
                    f"(available: {sorted(groups)})")
            x = np.asarray(groups[rf.group], float)
            if x.ndim != 2 or x.shape[0] != 2 or x.shape[1] == 0 or not np.all(x[0] > 0):
                raise ValueError(f"{label} is not allowed: ring centres (2, n) with r > 0")
            x, area = _spread(x, rf, label)
            where = locate(basis_u, x, label)
            phi, _ = _shape(elem, where.xi, na)
            R = x[0]
            dofs = all_dofs[where.element]
            g = (phi / R[:, None])[:, None, :]
            t = np.ones((x.shape[1], 1, 1))
            weight = (2.0 * np.pi * R * area)[:, None]
        else:
            raise ValueError(
                f"{key} is not allowed for a {region.analysis!r} analysis: embedded wires need "
                "'3d' (line groups) or 'axisymmetric' (ring points)")
        parts.append((dofs, g, t, weight, np.full(weight.shape, float(rf.youngs_modulus_mpa))))
    widths = {p[1].shape[1:] for p in parts}
    if len(widths) > 1:  # cells of different node counts: one term per shape
        raise ValueError("reinforcements is not allowed: mix of 2-node and 3-node line cells")
    cat = [np.concatenate([p[j] for p in parts]) for j in range(5)]
    return EmbeddedTerms(*cat, dim=dim, n_u=basis_u.N)
