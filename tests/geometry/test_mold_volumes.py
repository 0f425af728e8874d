"""Mold volumes against closed forms (plain tube) and conservation on the real FAU / FAE."""

from __future__ import annotations

import numpy as np
import pytest

from geometry import profile
from geometry.mold.build import build_outer_mold, core_with_prints
from geometry.mold.features import EMBED_MM, key_band_mm, key_pair
from geometry.mold.from_profile import fae_cast, fau_cast, rib_volume_mm3
from geometry.mold.moldset import build_mold_set
from geometry.mold.settings import MoldSettings
from geometry.mold.solids import box, polygon_circle_area, union_all
from geometry.parameters import FAEParameters, FAUParameters
from tests.geometry._mold_shapes import TUBE_H, TUBE_R, TUBE_r, tube_cast

SEG = 96


def ngon(radius: float, n: int) -> float:
    """Area of the regular n-gon inscribed in a circle of ``radius`` (what manifold3d builds)."""
    return polygon_circle_area(radius, n)


@pytest.fixture(scope="module")
def fau_set():
    settings = MoldSettings()
    return build_mold_set(fau_cast(FAUParameters(), settings), settings), settings


@pytest.fixture(scope="module")
def fae_set():
    settings = MoldSettings()
    return build_mold_set(fae_cast(FAEParameters(), settings), settings), settings


def test_ngon_area_closed_form():
    assert polygon_circle_area(1.0, 4) == pytest.approx(2.0)  # the square in the unit circle
    assert polygon_circle_area(2.0, 6) == pytest.approx(6 * np.sqrt(3))  # six triangles


def test_key_socket_exceeds_pin_by_the_clearance():
    """Socket = pin radius + c, depth + c: V_socket - V_pin from the n-gon areas."""
    for c in (0.1, 0.2, 0.4):
        s = MoldSettings(clearance_mm=c)
        pin, socket = key_pair((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), s)
        n, r, L = s.segments // 2, s.key_diameter_mm / 2, s.key_length_mm
        assert pin.volume() == pytest.approx(ngon(r, n) * (L + EMBED_MM), rel=1e-9)
        expected = ngon(r + c, n) * (L + c + EMBED_MM) - ngon(r, n) * (L + EMBED_MM)
        assert socket.volume() - pin.volume() == pytest.approx(expected, rel=1e-9)
        # against the exact circles: the 48-gon has 0.29 % less area
        circles = np.pi * ((r + c) ** 2 * (L + c + EMBED_MM) - r**2 * (L + EMBED_MM))
        assert socket.volume() - pin.volume() == pytest.approx(circles, rel=4e-3)


def test_tube_mold_parts_are_block_minus_tube_minus_features():
    """Plain tube: halves + base = block - envelope - sprue/vents - print socket - key gaps."""
    s = MoldSettings()
    cast = tube_cast(SEG)
    outer = build_outer_mold(cast, s)
    m, band = s.mold_margin_mm, key_band_mm(s)
    hx, hy = TUBE_R + m + band, TUBE_R + m
    block = (2 * hx) * (2 * hy) * (TUBE_H + 2 * m)
    envelope = ngon(TUBE_R, SEG) * TUBE_H
    pour = (
        ngon(s.sprue_diameter_mm / 2, 48) + len(outer.vents) * ngon(s.vent_diameter_mm / 2, 24)
    ) * m
    socket = ngon(4.0 / 2, 32) * s.core_print_length_mm
    c, r, L = s.clearance_mm, s.key_diameter_mm / 2, s.key_length_mm
    gaps = outer.key_count * (ngon(r + c, SEG // 2) * (L + c) - ngon(r, SEG // 2) * L)
    parts = sum(p.solid.volume() for p in outer.parts)
    assert outer.key_count == 8  # 4 between the halves, 4 from the base
    assert len(outer.vents) >= 1
    assert parts == pytest.approx(block - envelope - pour - socket - gaps, rel=1e-9)
    assert outer.sprue_and_vents.volume() == pytest.approx(pour, rel=1e-9)
    assert outer.key_gap_volume_mm3 == pytest.approx(gaps, rel=1e-9)


def test_tube_cast_volume_is_the_annulus():
    s = MoldSettings()
    mold_set = build_mold_set(tube_cast(SEG), s)
    annulus = (ngon(TUBE_R, SEG) - ngon(TUBE_r, SEG)) * TUBE_H
    assert mold_set.volume.cast_volume_mm3 == pytest.approx(annulus, rel=1e-9)
    # against the exact circles: the 96-gon is 0.07 % short
    exact = np.pi * (TUBE_R**2 - TUBE_r**2) * TUBE_H
    assert mold_set.volume.error_vs_analytic == pytest.approx(annulus / exact - 1, abs=1e-9)
    assert abs(mold_set.volume.error_vs_analytic) < 1e-3


def test_fau_cast_volume_matches_analytic_and_boolean_silicone(fau_set):
    mold_set, _ = fau_set
    v = mold_set.volume
    fau = FAUParameters()
    assert v.silicone_volume_mm3 == pytest.approx(profile.silicone_volume_mm3(fau, 1), rel=1e-12)
    assert abs(v.error_vs_analytic) < 0.01
    # the coil seats are the only silicone the mold leaves out: with them it is exact
    assert abs(v.error_vs_solid) < 1e-3
    assert abs((v.cast_volume_mm3 + v.seat_volume_mm3) / v.silicone_volume_mm3 - 1) < 2e-3
    assert v.as_dict()["within_tolerance"]


def test_fae_rib_volume_closed_form_matches_boolean_slot(fae_set):
    mold_set, _ = fae_set
    slot = mold_set.cast.cores[0].slot_solids[0].volume()
    assert rib_volume_mm3(FAEParameters(), 1) == pytest.approx(slot, rel=5e-3)


def test_fae_cast_volume_matches_analytic_and_boolean_silicone(fae_set):
    mold_set, _ = fae_set
    v = mold_set.volume
    assert abs(v.error_vs_analytic) < 0.01
    assert abs(v.error_vs_solid) < 1e-3
    assert v.silicone_solid_volume_mm3 == pytest.approx(v.silicone_volume_mm3, rel=1e-3)


@pytest.mark.parametrize("which", ["fau_set", "fae_set"])
def test_mold_parts_cast_core_coil_fill_the_block(which, request):
    """Conservation: every mm^3 of the mold block is mold, silicone, wax, steel, sprue/vent
    or key clearance."""
    mold_set, settings = request.getfixturevalue(which)
    outer, cast = mold_set.outer, mold_set.cast
    (xl, yl, zl, xh, yh, zh) = outer.box.bounding_box()
    mold = sum(p.solid.volume() for p in outer.parts)
    cores = union_all([core_with_prints(c, settings) for c in cast.cores]) ^ outer.box
    total = (
        mold
        + mold_set.volume.cast_volume_mm3
        + cores.volume()
        + cast.coil_solid.volume()
        + outer.sprue_and_vents.volume()
        + outer.key_gap_volume_mm3
    )
    block = (xh - xl) * (yh - yl) * (zh - zl)
    assert total == pytest.approx(block, rel=1e-7)


def test_halves_split_on_the_parting_plane(fau_set):
    mold_set, _ = fau_set
    parts = {p.name: p.solid for p in mold_set.parts}
    a = parts["mold_half_a"].bounding_box()
    b = parts["mold_half_b"].bounding_box()
    # half A lies in y >= 0 except its pins, half B in y <= 0
    assert b[4] == pytest.approx(0.0, abs=1e-9)
    assert (parts["mold_half_a"] ^ box((-100, -100, -100), (100, -1e-6, 100))).volume() > 0
    assert a[4] > 0 and b[1] < 0
    # the halves and the base do not overlap
    assert (parts["mold_half_a"] ^ parts["mold_half_b"]).volume() < 1e-9
    assert (parts["mold_half_a"] ^ parts["mold_base"]).volume() < 1e-9


def test_every_part_watertight(fau_set, fae_set):
    from geometry.mold.moldset import part_report

    for mold_set, settings in (fau_set, fae_set):
        for part in mold_set.parts:
            report = part_report(part, None, settings, printability=False)
            assert report["watertight"], part.name
            assert report["volume_mm3"] > 0


def test_coil_seats_hold_the_coil_in_the_parting_plane(fau_set):
    mold_set, _settings = fau_set
    cast = mold_set.cast
    assert mold_set.outer.seat_count == 2
    # the wire touches the seats' cradle: seats minus the coil overlap nothing of the coil,
    # but grown seats do
    seats = mold_set.outer.seats_in_cast
    assert (seats ^ cast.coil_solid).volume() < 1e-6
    assert seats.volume() == pytest.approx(mold_set.volume.seat_volume_mm3)
    assert 0 < seats.volume() < 0.01 * mold_set.volume.silicone_volume_mm3


def test_wax_core_is_the_cavity_positive(fau_set):
    """FAU core inside the cast = revolved cavity (with the inlet bore), Pappus closed form."""
    mold_set, _ = fau_set
    core = mold_set.cast.cores[0]
    cavity = profile.pappus_volume_mm3(profile.cavity_outline(FAUParameters(), 1, True))
    # a 96-gon revolve keeps sin(2 pi/96) 96/(2 pi) = 99.93 % of the volume
    factor = SEG * np.sin(2 * np.pi / SEG) / (2 * np.pi)
    assert core.solid.volume() == pytest.approx(cavity * factor, rel=1e-6)
    # with its print the wax core reaches core_print_length_mm below the base
    wax = next(p for p in mold_set.parts if p.name == "core_L1").solid
    assert wax.bounding_box()[2] == pytest.approx(-MoldSettings().core_print_length_mm)


def test_core_mold_halves_leave_the_core_free_and_do_not_overlap(fae_set):
    """Each core mold: the whole core (with print) is void of the closed mold, the halves
    are disjoint, and the rest of the void is exactly sprue, vents and key gaps."""
    from geometry.mold.build import build_core_mold

    mold_set, settings = fae_set
    for core in mold_set.cast.cores:
        cm = build_core_mold(core, settings)
        a, b = (p.solid for p in cm.parts)
        (xl, _, zl, xh, yh, zh) = a.bounding_box()
        (_, yl_b, _, _, _, _) = b.bounding_box()
        block_box = box((xl, yl_b, zl), (xh, yh, zh))
        void = block_box - (a + b)
        assert (void ^ cm.cavity).volume() == pytest.approx(cm.cavity.volume(), rel=1e-9)
        assert (a ^ b).volume() < 1e-9
        m, c = settings.mold_margin_mm, settings.clearance_mm
        r, L = settings.key_diameter_mm / 2, settings.key_length_mm
        features = (
            ngon(settings.sprue_diameter_mm / 2, 48) * m
            + cm.vent_count * ngon(settings.vent_diameter_mm / 2, 24) * m
            + cm.key_count * (ngon(r + c, SEG // 2) * (L + c) - ngon(r, SEG // 2) * L)
        )
        assert void.volume() - cm.cavity.volume() == pytest.approx(features, rel=1e-4)


def test_core_mold_forms_slots_that_pull_straight_and_lists_the_others(fae_set):
    """Layer 1 (axial inlet) is split perpendicular to its rib slots: molded. Layer 2's slot
    lies in the plane of its own channel: it would lock the halves, so it is listed to cut."""
    from geometry.mold.build import build_core_mold

    mold_set, settings = fae_set
    cores = {c.name: c for c in mold_set.cast.cores}
    assert build_core_mold(cores["core_L1"], settings).slots_to_cut == []
    todo = build_core_mold(cores["core_L2"], settings).slots_to_cut
    assert len(todo) == 1 and "core_L2" in todo[0]
    assert build_core_mold(cores["core_L3"], settings).slots_to_cut == []


def test_vents_and_sprue_leave_the_cast_top(fau_set):
    mold_set, settings = fau_set
    z_top = mold_set.cast.z_range_mm[1]
    assert mold_set.outer.vents and all(z == pytest.approx(z_top) for _, z in mold_set.outer.vents)
    # the sprue enters over the side wall, within the top face
    x = mold_set.outer.sprue_x_mm
    assert abs(x) + settings.sprue_diameter_mm / 2 <= mold_set.cast.radius_mm


def test_helix_wire_volume_is_cross_section_times_length():
    from geometry.mold.cast import CoilHelix, helix_tube

    coil = CoilHelix(13.25, 1.0, 9.0, 2.0, 3.5)
    tube = helix_tube(coil, around=16)
    expected = ngon(0.5, 16) * coil.length_mm()
    assert tube.volume() == pytest.approx(expected, rel=5e-3)
    assert coil.length_mm() == pytest.approx(3.5 * np.hypot(np.pi * 26.5, 2.0))


def test_user_fae_of_four_layers_is_watertight_and_conserves_volume():
    """A user's geometry (D 40 mm, 3 folds, 4 layers: three ribs per lower cavity whose boxes
    end on fold vertices) must still give clean solids and the 1 % volume identity."""
    from geometry.mold.moldset import part_report
    from geometry.spec import parameters_from_dict

    params = parameters_from_dict(
        {
            "fau": {
                "outer_diameter_mm": 40.0,
                "height_mm": 30.0,
                "side_wall_thickness_mm": 8.0,
                "coil_diameter_mm": 35.0,
                "coil_pitch_mm": 3.0,
                "wire_diameter_mm": 1.2,
                "fold_count": 3,
            },
            "fae": {"layers": 4},
        }
    )
    settings = MoldSettings(clearance_mm=0.3, mold_margin_mm=10.0)
    mold_set = build_mold_set(fae_cast(params.fae, settings), settings)
    assert len(mold_set.cast.cores) == 4
    for part in mold_set.parts:
        assert part_report(part, None, settings, printability=False)["watertight"], part.name
    assert abs(mold_set.volume.error_vs_analytic) < 0.01
    assert abs(mold_set.volume.error_vs_solid) < 1e-6


def test_mold_halves_print_parting_face_up_with_little_overhang(fau_set):
    """Printed on the back face, a half's cavity is an open trough (< 1 % overhang); turned
    over onto its parting face the cavity becomes an arch (> 3 % overhang)."""
    from geometry.mold.solids import to_trimesh
    from geometry.printability import overhang_report

    mold_set, _ = fau_set
    for part in mold_set.parts[:2]:
        mesh = to_trimesh(part.solid)
        up = np.asarray(part.up)
        assert overhang_report(mesh.vertices, mesh.faces, up)["overhang_share"] < 0.01
        assert overhang_report(mesh.vertices, mesh.faces, -up)["overhang_share"] > 0.03
