"""gmsh/OCC solids: volumes and areas against Pappus and closed forms, tags, channel check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geometry import profile, solids
from geometry.parameters import FAEParameters, FAUParameters, RobotGeometryParameters
from model import kinematics

FAU = FAUParameters()


def test_revolved_tube_and_disc_volumes_closed_form():
    with solids.gmsh_session() as gmsh:
        tube = solids.revolve_polygon(np.array([[2.0, 0.0], [5.0, 0.0], [5.0, 7.5], [2.0, 7.5]]))
        disc = solids.revolve_polygon(np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]))
        gmsh.model.occ.synchronize()
        assert gmsh.model.occ.getMass(3, tube) == pytest.approx(math.pi * 21 * 7.5, rel=1e-9)
        assert gmsh.model.occ.getMass(3, disc) == pytest.approx(math.pi * 16 * 3, rel=1e-9)


@pytest.fixture(scope="module")
def fau_cad():
    with solids.gmsh_session():
        built = solids.build_fau_model(FAU)
        return {
            "built": built,
            "silicone": solids.physical_volume_mm3(built, "silicone"),
            "coil": solids.physical_volume_mm3(built, "coil"),
            "areas": {k: solids.physical_area_mm2(built, k) for k in built.surfaces},
        }


def test_fau_cad_volumes_match_pappus(fau_cad):
    assert fau_cad["silicone"] == pytest.approx(profile.silicone_volume_mm3(FAU), rel=1e-4)
    # the helix is an interpolating spline through 16 points per turn
    assert fau_cad["coil"] == pytest.approx(profile.coil_volume_mm3(FAU), rel=1e-3)
    cavity = fau_cad["built"].cavity_volumes_mm3["L1"]
    assert cavity == pytest.approx(profile.cavity_volume_mm3(FAU, include_inlet=True), rel=1e-6)


def test_fau_tags_and_areas(fau_cad):
    built = fau_cad["built"]
    assert set(built.volumes) == {"silicone", "coil"}
    assert set(built.surfaces) == {"cavity_L1", "base", "top"}
    R, rin = FAU.outer_radius_mm, FAU.inlet_diameter_mm / 2
    assert fau_cad["areas"]["top"] == pytest.approx(math.pi * R * R, rel=1e-9)
    assert fau_cad["areas"]["base"] == pytest.approx(math.pi * (R * R - rin * rin), rel=1e-9)
    assert fau_cad["areas"]["cavity_L1"] == pytest.approx(
        profile.cavity_surface_area_mm2(FAU), rel=1e-9
    )


@pytest.fixture(scope="module")
def fae_cad():
    fae = FAEParameters()
    with solids.gmsh_session():
        built = solids.build_fae_model(fae)
    return fae, built  # plain data only: one gmsh session at a time


def test_fae_tags_and_channels_clear(fae_cad):
    _fae, built = fae_cad
    assert set(built.surfaces) == {"cavity_L1", "cavity_L2", "cavity_L3", "base", "top"}
    assert set(built.volumes) == {"silicone", "coil"}
    assert len(built.volumes["coil"]) == 3
    assert built.channel_clearance and max(built.channel_clearance.values()) < 1e-6
    solids.require_clear_channels(built.channel_clearance)


def test_top_layer_air_is_cavity_plus_channel(fae_cad):
    fae, built = fae_cad
    # layer 3 has no ribs: its air = Pappus cavity + the channel below the cavity floor
    z_floor = 2 * FAU.height_mm + FAU.plate_thickness_mm
    channel = math.pi * (fae.channel_diameter_mm / 2) ** 2 * z_floor
    expected = profile.cavity_volume_mm3(FAU) + channel
    assert built.cavity_volumes_mm3["L3"] == pytest.approx(expected, rel=1e-6)


def test_channels_without_ribs_cross_lower_cavities():
    # the check is real: without the ribs the channel of layer 3 runs through layer 1 and 2
    clearance = solids.channel_clearances(FAEParameters(), ribs=False)
    assert clearance["L3_in_L1"] > 1.0 and clearance["L3_in_L2"] > 1.0
    assert clearance["L2_in_L1"] > 1.0
    assert clearance["L2_in_L3"] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(RuntimeError, match="L3_in_L1"):
        solids.require_clear_channels(clearance)


def test_robot_tags_and_fae_positions():
    params = RobotGeometryParameters()
    with solids.gmsh_session() as gmsh:
        built = solids.build_robot_model(params)
        names = set(built.surfaces)
        for i in (1, 2, 3):
            for j in (1, 2, 3):
                assert f"cavity_E{i}_L{j}" in names
        assert {"base", "top"} <= names
        assert {"silicone", "coil", "platform_fixed", "platform_moving"} == set(built.volumes)
        R = params.robot.radius_mm
        # each FAE stands where the model's eqs. (1)-(3) make it shortest when the platform
        # bends towards it (an independent reference for the numbering)
        for i in (1, 2, 3):
            lengths = [kinematics.lengths_from_attitude(math.radians(a), 0.5, 80.0, R)
                       for a in range(360)]
            phi = math.radians(int(np.argmin([L[i - 1] for L in lengths])))
            boxes = np.array(
                [gmsh.model.getBoundingBox(2, s) for s in built.surfaces[f"cavity_E{i}_L2"]]
            )
            cx = 0.5 * (boxes[:, 0].min() + boxes[:, 3].max())
            cy = 0.5 * (boxes[:, 1].min() + boxes[:, 4].max())
            assert math.hypot(cx - R * math.cos(phi), cy - R * math.sin(phi)) < 0.6
        _, _, zmin, _, _, zmax = gmsh.model.getBoundingBox(-1, -1)
        assert zmin == pytest.approx(-params.platform_thickness_mm, abs=1e-5)
        assert zmax == pytest.approx(75.0 + params.platform_thickness_mm, abs=1e-5)


def test_gmsh_session_keeps_the_python_sigterm_handler():
    """gmsh's initialisation resets SIGTERM to the C default; after a session a SIGTERM still
    reaches Python's handler (in a child process: the broken case would kill it)."""
    import subprocess
    import sys

    code = (
        "import os, signal, time\n"
        "def stop(*_): raise KeyboardInterrupt\n"
        "signal.signal(signal.SIGTERM, stop)\n"
        "from geometry.solids import gmsh_session\n"
        "with gmsh_session():\n"
        "    pass\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    time.sleep(5)\n"
        "except KeyboardInterrupt:\n"
        "    print('handled')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0 and proc.stdout.strip() == "handled", proc.stderr
