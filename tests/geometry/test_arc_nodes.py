"""Midside nodes on arcs about the FAE axis: the arc midpoint against the circle, the
quadratic tetrahedron's Jacobian against the quarter-point rule, its volume against the
shape-function integral, and a meshed thick tube's volume against pi (b^2 - a^2) h."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import arc_nodes
from geometry.arc_nodes import TET10_EDGES, arc_midpoints, jacobian_ratio, volume_mm3

UNIT = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])


def _straight(corners: np.ndarray) -> np.ndarray:
    return np.vstack([corners] + [0.5 * (corners[i] + corners[j]) for i, j in TET10_EDGES])


def test_a_hoop_edge_midpoint_lies_on_its_circle_and_a_meridional_one_stays_straight():
    R, half, z = 20.0, 0.15, 3.0
    axis = np.array([[5.0, -2.0]] * 4)
    a = np.array([[5 + R * math.cos(-half), -2 + R * math.sin(-half), z],  # hoop
                  [5 + R, -2.0, 0.0],                                       # meridional
                  [5 + 1.0, -2.0, 0.0],                                     # near the axis
                  [5 + R, -2.0, 0.0]])                                      # 40 degrees
    b = np.array([[5 + R * math.cos(half), -2 + R * math.sin(half), z],
                  [5 + R + 2.0, -2.0, 1.5],
                  [5 + 1.0, -2.0 + 1.5, 0.0],
                  [5 + R * math.cos(0.7), -2 + R * math.sin(0.7), 0.0]])
    mid = arc_midpoints(a, b, axis)
    assert mid[0] == pytest.approx([5 + R, -2.0, z], abs=1e-12)
    # the straight chord's midpoint is R cos(half) from the axis: the sagitta it corrects
    assert np.linalg.norm(mid[0] - 0.5 * (a[0] + b[0])) == pytest.approx(
        R * (1 - math.cos(half)), rel=1e-12)
    for k in (1, 2, 3):
        assert mid[k] == pytest.approx(0.5 * (a[k] + b[k]), abs=1e-12)


@pytest.mark.parametrize("shift", [0.1, 0.25])
def test_jacobian_ratio_follows_the_quarter_point_rule(shift):
    """Moving edge (0, 1)'s midside node by s along the edge gives det J = 1 -/+ 4 s at the
    edge's ends: zero at the quarter point."""
    x = _straight(UNIT)
    assert jacobian_ratio(x[None])[0] == pytest.approx(1.0, abs=1e-12)
    x[4, 0] += shift
    assert jacobian_ratio(x[None])[0] == pytest.approx(1.0 - 4.0 * shift, abs=1e-12)


def test_volume_of_a_curved_tetrahedron_is_the_shape_function_integral():
    """A midside node of face z = 0 moved out by d adds d * integral N dA = d * A / 3."""
    x = _straight(UNIT)
    assert volume_mm3(x[None]) == pytest.approx(1 / 6, abs=1e-14)
    d = 0.08
    x[4, 2] -= d
    assert volume_mm3(x[None]) == pytest.approx(1 / 6 + d * 0.5 / 3, abs=1e-14)


def test_thick_tube_volume_with_arc_nodes_against_the_exact_one():
    gmsh = pytest.importorskip("gmsh")
    a, b, h = 10.0, 12.0, 6.0
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        outer = gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, h, b)
        inner = gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, h, a)
        gmsh.model.occ.cut([(3, outer)], [(3, inner)])
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", 3.0)
        gmsh.model.mesh.generate(3)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
        gmsh.model.mesh.setOrder(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        where = np.zeros(int(tags.max()) + 1, dtype=np.int64)
        where[tags.astype(np.int64)] = np.arange(len(tags))
        _, conn = gmsh.model.mesh.getElementsByType(11)
        cells = where[np.asarray(conn, dtype=np.int64)].reshape(-1, 10)
        xyz = coords.reshape(-1, 3)
    finally:
        gmsh.finalize()
    exact = math.pi * (b**2 - a**2) * h
    straight = volume_mm3(xyz[cells])
    curved_xyz, kept = arc_nodes.curved_midside_nodes(
        cells, xyz, np.zeros((1, 2)), np.zeros(len(cells), dtype=np.int64))
    curved = volume_mm3(curved_xyz[cells])
    assert kept == 0
    assert abs(curved / exact - 1) < 2e-4
    assert abs(straight / exact - 1) > 20 * abs(curved / exact - 1)
    assert jacobian_ratio(curved_xyz[cells]).min() > arc_nodes.MIN_JACOBIAN_RATIO
