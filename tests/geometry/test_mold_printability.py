"""Wall thickness, overhangs, process warnings and ceiling high points on closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from geometry.mold.highpoints import ceiling_high_points, in_region
from geometry.mold.solids import box, revolve_polygons, to_trimesh
from geometry.printability import (
    MOLD_MATERIALS,
    overhang_report,
    process_warnings,
    wall_report,
    wall_thickness_samples_mm,
)


def mesh_of(solid):
    m = to_trimesh(solid)
    return m.vertices, m.faces


@pytest.mark.parametrize("t", [0.8, 1.2, 2.5])
def test_tube_wall_thickness_is_its_radial_wall(t):
    """A tube of wall t: every ray is a chord across the wall, shortest = t (radial)."""
    r_out = 10.0
    tube = revolve_polygons(
        [np.array([[r_out - t, 0.0], [r_out, 0.0], [r_out, 30.0], [r_out - t, 30.0]])], 192
    )
    v, f = mesh_of(tube)
    thickness = wall_thickness_samples_mm(v, f, samples=400)
    # the end faces' rays run along the 30 mm length; the side rays cross the wall
    side = thickness[thickness < 5.0]
    assert side.min() == pytest.approx(t, rel=0.01)
    assert np.median(side) == pytest.approx(t, rel=0.02)
    report = wall_report(v, f, min_wall_mm=1.2)
    assert report["min_wall_ok"] is (t >= 1.2 - 1e-9)


def test_plate_thinner_than_fdm_minimum_is_flagged():
    v, f = mesh_of(box((0, 0, 0), (40, 40, 1.0)))
    report = wall_report(v, f, min_wall_mm=1.2)
    assert report["min_wall_mm"] == pytest.approx(1.0, abs=1e-5)
    assert report["thin_area_share"] > 0.9
    assert not report["min_wall_ok"]


def test_sharp_tooth_is_not_a_thin_wall():
    """A V tooth (80 deg) on a thick block: its flanks are not parallel, so no wall is thin."""
    import manifold3d as mf

    tooth = mf.CrossSection([np.array([[0.0, 0.0], [2.5, 0.0], [1.25, 1.5]])]).extrude(20.0)
    block = box((-5, -5, 0), (7.5, 0.0, 20.0)) + tooth
    v, f = mesh_of(block)
    assert wall_report(v, f)["min_wall_ok"]


def test_overhang_of_a_mushroom_is_its_cap_underside():
    """Stem r = 5 under a cap r = 10: the cap's underside annulus is the whole overhang."""
    n = 192
    poly = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 10.0], [10.0, 10.0], [10.0, 14.0], [0.0, 14.0]])
    v, f = mesh_of(revolve_polygons([poly], n))
    report = overhang_report(v, f, np.array([0.0, 0.0, 1.0]))
    annulus = 0.5 * n * np.sin(2 * np.pi / n) * (10.0**2 - 5.0**2)
    assert report["overhang_area_mm2"] == pytest.approx(annulus, rel=1e-6)
    # the same part upside down stands on its cap: only the stem's foot faces down
    flipped = overhang_report(v, f, np.array([0.0, 0.0, -1.0]))
    assert flipped["overhang_area_mm2"] == pytest.approx(0.0, abs=1e-9)


def test_overhang_limit_angle():
    """A leaning slab's underside overhangs when flatter than 45 deg to the plate."""
    import manifold3d as mf

    for slope_deg, expect in ((30.0, True), (44.0, True), (46.0, False), (60.0, False)):
        run = 10.0 / np.tan(np.radians(slope_deg))
        section = mf.CrossSection(
            [np.array([[0.0, 0.0], [5.0, 0.0], [5.0 + run, 10.0], [run, 10.0]])]
        )
        # extrude along z, then turn the section's y axis up: x-z is the leaning plane
        v, f = mesh_of(section.extrude(8.0).rotate((90.0, 0.0, 0.0)))
        report = overhang_report(v, f, np.array([0.0, 0.0, 1.0]))
        underside = 8.0 * 10.0 / np.sin(np.radians(slope_deg))
        expected = underside if expect else 0.0
        assert report["overhang_area_mm2"] == pytest.approx(expected, rel=1e-5, abs=1e-6)


def test_wax_in_pla_warns_and_petg_does_not():
    warned = process_warnings("PLA", "PLA", "casting_wax")
    assert any("PLA" in w and "85" in w for w in warned)
    assert process_warnings("PLA", "PETG", "casting_wax") == []
    assert process_warnings("PLA", "silicone", "casting_wax") == []
    # paraffin is poured cooler (70 C) but still above PLA's 55 C
    assert process_warnings("PLA", "PLA", "paraffin")
    assert all(m.softening_c > 0 for m in MOLD_MATERIALS.values())


def test_high_points_of_a_cup_and_a_dome():
    """A closed box has one high run (its top); a ceiling with a bump traps air there."""
    outer = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    highs = ceiling_high_points([outer], in_region(outer, []))
    assert len(highs) == 1 and highs[0].z_mm == 10.0
    assert (highs[0].r_lo_mm, highs[0].r_hi_mm) == (0.0, 10.0)
    # a shoulder: the outer ring r in [6, 10] tops out at z = 6, below the centre's z = 10
    stepped = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [6.0, 6.0], [6.0, 10.0], [0.0, 10.0]])
    highs = ceiling_high_points([stepped], in_region(stepped, []))
    assert [h.z_mm for h in highs] == [10.0]
    # the ring r in [6, 10] rises to z = 12: air under the centre (z = 10) escapes into it
    ring = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 12.0], [6.0, 12.0], [6.0, 10.0], [0.0, 10.0]])
    assert [h.z_mm for h in ceiling_high_points([ring], in_region(ring, []))] == [12.0]
    # ... unless the centre has a peak of its own (r < 3 up to z = 11): two high points
    two = np.array(
        [
            [0.0, 0.0],
            [10.0, 0.0],
            [10.0, 12.0],
            [6.0, 12.0],
            [6.0, 10.0],
            [3.0, 10.0],
            [3.0, 11.0],
            [0.0, 11.0],
        ]
    )
    assert sorted(h.z_mm for h in ceiling_high_points([two], in_region(two, []))) == [11.0, 12.0]
    # a cavity's floor is a ceiling for the silicone under it only if it is a dome
    cavity = np.array([[0.0, 2.0], [5.0, 2.0], [5.0, 8.0], [0.0, 8.0]])
    highs = ceiling_high_points([outer, cavity], in_region(outer, [cavity]))
    assert [h.z_mm for h in highs] == [10.0]


def test_outer_mold_finds_the_air_trap_under_a_core():
    """A core whose underside has an upward notch (r 2..3 mm up to z = 8 over a floor at
    z = 5) leaves a ring of silicone under wax: the outer mold must see it (the envelope
    alone has only its top), and, with the core above it, report it as a trap."""
    import manifold3d as mf

    from geometry.mold.build import build_outer_mold
    from geometry.mold.cast import CastModel, CorePrint, CoreSpec
    from geometry.mold.settings import MoldSettings

    envelope = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 20.0], [0.0, 20.0]])
    core_polygon = np.array(
        [[0.0, 5.0], [2.0, 5.0], [2.0, 8.0], [3.0, 8.0], [3.0, 5.0], [5.0, 5.0], [5.0, 20.0],
         [0.0, 20.0]]
    )
    core = revolve_polygons([core_polygon], 32)
    spec = CoreSpec("core", core, core, (CorePrint((0.0, 0.0, 20.0), (0.0, 0.0, 1.0), 4.0, 4.0),),
                    core_polygon)
    cast = CastModel("notched", revolve_polygons([envelope], 32), envelope, (spec,), (),
                     mf.Manifold(), 0.0)
    outer = build_outer_mold(cast, MoldSettings(segments=32))
    traps = [w for w in outer.warnings if w.startswith("air trap")]
    assert traps == ["air trap at r = 2.00..3.00 mm, z = 8.00 mm cannot be vented vertically: "
                     "degas the silicone in vacuum or tilt while pouring"]
    assert all(z == 20.0 for _, z in outer.vents)
