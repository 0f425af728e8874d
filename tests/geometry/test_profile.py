"""The axisymmetric profile: Pappus identities against closed forms, wall thickness, areas."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from geometry import profile
from geometry.parameters import FAUParameters

FAU = FAUParameters()


def _rect(a: float, b: float, h: float) -> np.ndarray:
    return np.array([[a, 0.0], [b, 0.0], [b, h], [a, h]])


@pytest.mark.parametrize(("a", "b", "h"), [(0.0, 4.0, 3.0), (2.0, 5.0, 7.5), (9.0, 15.0, 25.0)])
def test_pappus_volume_of_tube_and_disc(a, b, h):
    assert profile.pappus_volume_mm3(_rect(a, b, h)) == pytest.approx(math.pi * (b * b - a * a) * h)


def test_pappus_volume_of_cone_and_orientation():
    tri = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    assert profile.pappus_volume_mm3(tri) == pytest.approx(math.pi * 9 * 4 / 3)
    assert profile.pappus_volume_mm3(tri[::-1]) == pytest.approx(-math.pi * 9 * 4 / 3)
    assert profile.polygon_area_mm2(tri) == pytest.approx(6.0)


def test_pappus_area_of_cylinder_disc_and_annulus():
    assert profile.pappus_area_mm2(np.array([[5.0, 0.0], [5.0, 2.0]])) == pytest.approx(
        2 * math.pi * 5 * 2
    )
    assert profile.pappus_area_mm2(np.array([[0.0, 1.0], [4.0, 1.0]])) == pytest.approx(
        math.pi * 16
    )
    assert profile.pappus_area_mm2(np.array([[2.0, 0.0], [3.0, 0.0]])) == pytest.approx(
        math.pi * (9 - 4)
    )


def _segments_intersect(p, q) -> bool:
    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    a, b = p
    c, d = q
    return orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


@pytest.mark.parametrize("layers", [1, 3])
def test_outlines_are_simple_and_counter_clockwise(layers):
    for poly in (
        profile.silicone_outline(FAU, layers),
        profile.envelope_outline(FAU, layers),
        profile.cavity_outline(FAU, 1),
    ):
        assert profile.polygon_area_mm2(poly) > 0
        edges = [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]
        for i in range(len(edges)):
            for j in range(i + 2, len(edges)):
                if i == 0 and j == len(edges) - 1:
                    continue
                assert not _segments_intersect(edges[i], edges[j]), (i, j)


def test_envelope_volume_closed_form():
    # cylinder minus 2n V grooves per FAU; a groove is a triangle (depth d, width p)
    # revolved about z with its centroid at R - d/3 (Pappus)
    R, h, n, d = 15.0, 25.0, FAU.fold_count, FAU.fold_depth_mm
    p = FAU.expansion_zone_height_mm / n
    groove = 2 * math.pi * (R - d / 3) * (d * p / 2)
    expected = math.pi * R * R * h - 2 * n * groove
    assert profile.pappus_volume_mm3(profile.envelope_outline(FAU)) == pytest.approx(expected)


def test_cavity_volume_closed_form():
    R, n, d, w = 15.0, FAU.fold_count, FAU.fold_depth_mm, FAU.fold_wall_width_mm
    p, he = FAU.expansion_zone_height_mm / n, FAU.expansion_zone_height_mm
    ri, (z0, z1) = FAU.side_wall_inner_radius_mm, FAU.side_wall_z_range_mm
    zone = math.pi * (R - w) ** 2 * he - n * 2 * math.pi * (R - w - d / 3) * (d * p / 2)
    expected = 2 * zone + math.pi * ri * ri * (z1 - z0)
    assert profile.cavity_volume_mm3(FAU) == pytest.approx(expected)
    inlet = math.pi * (FAU.inlet_diameter_mm / 2) ** 2 * FAU.plate_thickness_mm
    assert profile.cavity_volume_mm3(FAU, include_inlet=True) == pytest.approx(expected + inlet)


@pytest.mark.parametrize("layers", [1, 2, 3])
def test_volume_conservation_envelope_equals_silicone_plus_air(layers):
    air = profile.pappus_volume_mm3(profile.cavity_outline(FAU, 1, include_inlet=True))
    air += (layers - 1) * profile.cavity_volume_mm3(FAU)
    silicone_region = profile.pappus_volume_mm3(profile.silicone_outline(FAU, layers))
    env = profile.pappus_volume_mm3(profile.envelope_outline(FAU, layers))
    assert silicone_region + air == pytest.approx(env, rel=1e-12)


def test_membrane_normal_thickness_equals_parameter():
    outer = profile._fold_outer(FAU, FAU.plate_thickness_mm)
    inner = outer - [FAU.fold_wall_width_mm, 0.0]
    for k in range(len(outer) - 1):
        a, b = outer[k], outer[k + 1]
        t = (b - a) / np.linalg.norm(b - a)
        normal = np.array([-t[1], t[0]])
        for q in (inner[k], inner[k + 1]):
            assert abs(np.dot(q - a, normal)) == pytest.approx(FAU.expansion_wall_thickness_mm)


def _distance_to_polygon(point, poly) -> float:
    best = np.inf
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        t = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0, 1)
        best = min(best, float(np.linalg.norm(a + t * (b - a) - point)))
    return best


def test_coil_sections_have_castable_silicone_around():
    poly = profile.silicone_outline(FAU, 3)
    rw, m = FAU.wire_diameter_mm / 2, FAU.min_wall_mm
    sections = profile.coil_sections(FAU, 3)
    assert len(sections) == 3 * (math.floor(FAU.coil_turns) + 1)
    for c in sections:
        assert _distance_to_polygon(c, poly) >= rw + m - 1e-9


def test_cavity_surface_area_matches_hand_sum():
    seg = next(s for s in profile.stack_segments(FAU) if s.name == "cavity_L1")
    # hand sum over the polyline's frusta: pi (r_a + r_b) * slant length
    d = np.diff(seg.points, axis=0)
    expected = sum(
        math.pi * (a[0] + b[0]) * math.hypot(*dd)
        for a, b, dd in zip(seg.points[:-1], seg.points[1:], d, strict=True)
    )
    assert profile.cavity_surface_area_mm2(FAU) == pytest.approx(expected)
    # it contains the inlet bore's wall, 2 pi r_in t_p
    assert seg.points[-1].tolist() == [FAU.inlet_diameter_mm / 2, 0.0]


def test_segments_cover_the_polygon_with_expected_names():
    names = [s.name for s in profile.stack_segments(FAU, 3)]
    assert names[:3] == ["base", "outer", "top"]
    assert [n for n in names if n.startswith("cavity")] == ["cavity_L3", "cavity_L2", "cavity_L1"]
    segs = profile.stack_segments(FAU, 3)
    for a, b in itertools.pairwise(segs):
        assert np.allclose(a.points[-1], b.points[0])
    assert np.allclose(segs[-1].points[-1], segs[0].points[0])


def test_bonding_area_plane_vs_ring_connection():
    R, t = 15.0, FAU.expansion_wall_thickness_mm
    assert profile.plane_connection_area_mm2(FAU) == pytest.approx(math.pi * R * R)
    assert profile.ring_connection_area_mm2(FAU) == pytest.approx(math.pi * (2 * R * t - t * t))
    # the paper's Fig. 2 argument: the plane connection bonds a much larger area
    assert profile.plane_connection_area_mm2(FAU) > 6 * profile.ring_connection_area_mm2(FAU)
    with pytest.raises(ValueError, match="ring_width_mm"):
        profile.ring_connection_area_mm2(FAU, 0.0)


def test_coil_volume_pappus_for_pipe():
    fau = FAUParameters()
    length = fau.coil_turns * math.sqrt((math.pi * 26.5) ** 2 + 2.0**2)
    assert profile.coil_volume_mm3(fau) == pytest.approx(math.pi * 0.25 * length)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    D=st.floats(20.0, 50.0), h=st.floats(18.0, 40.0), tp=st.floats(1.0, 4.0),
    ts=st.floats(3.0, 9.0), he=st.floats(3.0, 7.0), te=st.floats(1.0, 2.0),
    n=st.integers(1, 3), d=st.floats(0.3, 2.5), layers=st.integers(1, 4),
)
def test_profile_identities_hold_for_any_valid_parameters(D, h, tp, ts, he, te, n, d, layers):
    try:
        fau = FAUParameters(
            outer_diameter_mm=D, height_mm=h, plate_thickness_mm=tp, side_wall_thickness_mm=ts,
            expansion_zone_height_mm=he, expansion_wall_thickness_mm=te, fold_count=n,
            fold_depth_mm=d, coil_diameter_mm=D - ts, wire_diameter_mm=0.8,
            coil_pitch_mm=1.9,
        )
    except ValueError:
        assume(False)
        return
    sil = profile.silicone_outline(fau, layers)
    assert profile.polygon_area_mm2(sil) > 0
    air = profile.pappus_volume_mm3(profile.cavity_outline(fau, 1, include_inlet=True))
    air += (layers - 1) * profile.cavity_volume_mm3(fau)
    env = profile.pappus_volume_mm3(profile.envelope_outline(fau, layers))
    assert profile.pappus_volume_mm3(sil) + air == pytest.approx(env, rel=1e-10)
    R = D / 2
    groove = 2 * math.pi * (R - d / 3) * (d * he / n / 2)
    assert env == pytest.approx(layers * (math.pi * R * R * h - 2 * n * groove), rel=1e-10)
    # cavity surface area is at least the area of its floor + ceiling discs
    r_floor = R - fau.fold_wall_width_mm
    assert profile.cavity_surface_area_mm2(fau) > 2 * math.pi * r_floor**2 - 1e-6
