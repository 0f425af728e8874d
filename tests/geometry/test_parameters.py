"""Parameter validation, defaults consistent with model/, the TOML spec (geometry.spec)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from geometry import spec
from geometry.parameters import FAEParameters, FAUParameters, RobotGeometryParameters
from model.parameters import RobotParameters
from validation.edge.errors import validate
from validation.edge.files import read_toml


def parameters_from_dict(data):
    """The file's tables through the spec, with the edge's one-line error."""
    return validate(spec.GeometrySpec, data).parameters()


def load_config(path):
    return parameters_from_dict(read_toml("CONFIG", path))

EXAMPLE = Path(__file__).resolve().parents[2] / "geometry" / "examples" / "fau.toml"


def test_defaults_match_model_parameters():
    fau, fae, robot = FAUParameters(), FAEParameters(), RobotParameters()
    assert robot.fae_diameter_mm == fau.outer_diameter_mm == 30.0
    assert robot.fae_rest_length_mm == fae.layers * fau.height_mm == 75.0
    assert robot.faus_per_fae == fae.layers == 3
    RobotGeometryParameters()  # the default set is mutually consistent


def test_derived_sizes_of_defaults():
    fau = FAUParameters()
    # membrane width t / cos(phi), phi = atan(depth / half pitch)
    phi = math.atan(0.94 / 1.25)  # the calibrated defaults (docs/calibration.md)
    assert fau.fold_wall_width_mm == pytest.approx(1.07 / math.cos(phi))
    assert fau.coil_turns == pytest.approx((17.5 - 7.5 - 2 * 1.5) / 2.0)
    fae = FAEParameters()
    assert fae.channel_angles_deg == (0.0, 180.0)
    assert 9.0 + 0.6 + 1.0 <= fae.channel_radius_mm <= 13.25 - 0.5 - 1.0 - 0.6


FAU_ERRORS = [
    ({"outer_diameter_mm": 0.0}, "outer_diameter_mm = 0.0"),
    ({"outer_diameter_mm": -30.0}, "outer_diameter_mm"),
    ({"height_mm": float("nan")}, "height_mm"),
    ({"height_mm": "25"}, "height_mm"),
    ({"fold_depth_mm": True}, "fold_depth_mm"),
    ({"side_wall_thickness_mm": 14.5}, "side_wall_thickness_mm = 14.5"),
    ({"expansion_wall_thickness_mm": 0.8}, "castable"),
    ({"plate_thickness_mm": 0.5}, "plate_thickness_mm"),
    ({"side_wall_thickness_mm": 0.9}, "castable"),
    ({"coil_diameter_mm": 29.5}, "coil_diameter_mm = 29.5"),
    ({"coil_diameter_mm": 19.0}, "coil_diameter_mm = 19.0"),
    ({"wire_diameter_mm": 3.5}, "coil_diameter_mm"),
    ({"coil_pitch_mm": 1.5}, "coil_pitch_mm"),
    ({"coil_pitch_mm": 8.0}, "at least one turn"),
    ({"height_mm": 15.0}, "height_mm = 15.0"),
    ({"fold_count": 0}, "fold_count"),
    ({"fold_count": 2.5}, "fold_count"),
    ({"fold_depth_mm": 4.0, "side_wall_thickness_mm": 3.0, "coil_diameter_mm": 27.0,
      "wire_diameter_mm": 0.6, "coil_pitch_mm": 1.6}, "folded membrane"),
    ({"inlet_diameter_mm": 17.0}, "inlet_diameter_mm"),
    ({"min_wall_mm": 0.0}, "min_wall_mm"),
]


@pytest.mark.parametrize(("kwargs", "fragment"), FAU_ERRORS)
def test_fau_errors_name_the_parameter(kwargs, fragment):
    with pytest.raises(ValueError) as info:
        FAUParameters(**kwargs)
    assert fragment in str(info.value)
    assert "allowed" in str(info.value) or "must" in str(info.value)


FAE_ERRORS = [
    ({"layers": 0}, "layers"),
    ({"channel_radius_mm": 9.5}, "cross a cavity"),
    ({"channel_radius_mm": 12.6}, "channel_radius_mm = 12.6"),
    ({"channel_diameter_mm": 0.0}, "channel_diameter_mm"),
    ({"channel_angles_deg": (0.0, 10.0)}, "too close"),
    ({"channel_angles_deg": (0.0,)}, "need layers - 1 = 2"),
    ({"channel_angles_deg": ("a", "b")}, "channel_angles_deg"),
    ({"rib_width_mm": 2.0}, "rib_width_mm = 2"),
    # accepted before: the channel at r = 10.875 came within 0.125 mm of the fold valley
    ({"fau": FAUParameters(fold_depth_mm=3.4)}, "fold_depth_mm = 3.4"),
    ({"fau": FAUParameters(fold_depth_mm=3.4)}, "allowed fold_depth_mm <= 2.525"),
]


@pytest.mark.parametrize(("kwargs", "fragment"), FAE_ERRORS)
def test_fae_errors_name_the_parameter(kwargs, fragment):
    with pytest.raises(ValueError) as info:
        FAEParameters(**kwargs)
    assert fragment in str(info.value)


def test_channel_to_fold_valley_limit_is_the_castable_wall():
    """At the limit (valley - channel edge == min wall) the FAE is accepted, just past it not."""
    fae = FAEParameters()
    edge = fae.channel_radius_mm + fae.channel_diameter_mm / 2 + fae.fau.min_wall_mm
    depth = fae.fau.outer_radius_mm - edge
    FAEParameters(fau=FAUParameters(fold_depth_mm=depth))
    with pytest.raises(ValueError, match="outer fold valley"):
        FAEParameters(fau=FAUParameters(fold_depth_mm=depth + 0.01))
    FAEParameters(fau=FAUParameters(fold_depth_mm=depth + 0.01), layers=1)  # no channel


ROBOT_ERRORS = [
    ({"robot": RobotParameters(fae_rest_length_mm=80.0)}, "fae_rest_length_mm = 80.0"),
    ({"robot": RobotParameters(faus_per_fae=2)}, "faus_per_fae = 2"),
    ({"robot": RobotParameters(fae_diameter_mm=28.0)}, "fae_diameter_mm = 28.0"),
    ({"platform_diameter_mm": 90.0}, "platform_diameter_mm = 90"),
    ({"platform_thickness_mm": 0.5}, "platform_thickness_mm"),
]


@pytest.mark.parametrize(("kwargs", "fragment"), ROBOT_ERRORS)
def test_robot_errors_name_the_parameter(kwargs, fragment):
    with pytest.raises(ValueError) as info:
        RobotGeometryParameters(**kwargs)
    assert fragment in str(info.value)


def test_example_config_loads_to_defaults():
    p = load_config(EXAMPLE)
    assert p == RobotGeometryParameters()


def test_partial_config_derives_model_values():
    p = parameters_from_dict({"fau": {"height_mm": 20.0}, "fae": {"layers": 2}})
    assert p.robot.fae_rest_length_mm == 40.0
    assert p.robot.faus_per_fae == 2
    assert p.fae.channel_angles_deg == (0.0,)
    assert p.robot.radius_mm == 38.0


@pytest.mark.parametrize(
    ("data", "fragment"),
    [
        ({"fau": {"outer_diameter": 30}}, "fau.outer_diameter = 30 is not allowed: unknown key"),
        ({"fae": {"layer": 3}}, "fae.layer = 3 is not allowed: unknown key"),
        ({"robot": {"law": 1}}, "robot.law = 1 is not allowed: unknown key"),
        ({"platform": {"thick_mm": 5}}, "thickness_mm, diameter_mm"),
        ({"molds": {}}, "molds = {} is not allowed: unknown key; allowed tables: fau, fae"),
        ({"mold": {"clearence_mm": 0.2}}, "mold.clearence_mm = 0.2 is not allowed"),
        ({"mold": {"clearance_mm": 2.0}}, "mold.clearance_mm = 2.0 is not allowed: (0, 1] mm"),
        ({"mold": 3}, "mold = 3 is not allowed"),
        ({"fau": 3}, "fau = 3 is not allowed"),
        # a core invariant is reported at the key the core field came from
        ({"fae": {"layers": 3}, "fau": {"fold_depth_mm": 3.4}}, "fau.fold_depth_mm = 3.4"),
        ({"platform": {"thickness_mm": 0.5}}, "platform.thickness_mm = 0.5 is not allowed"),
        ({"robot": {"faus_per_fae": 2}}, "robot.faus_per_fae = 2 is not allowed"),
        ({"mesh": {"size_mm": -1.0}}, "mesh.size_mm = -1.0 is not allowed"),
        # a key of two tables is blamed in the table that holds the bad value
        ({"mold": {"min_wall_mm": 0.5}}, "mold.min_wall_mm = 0.5 is not allowed: [1.2, 20] mm"),
        # the model package's own check, also located at its [robot] key
        ({"robot": {"radius_mm": -1.0}}, "robot.radius_mm = -1.0 is not allowed: must be"),
    ],
)
def test_unknown_keys_are_errors(data, fragment):
    with pytest.raises(ValueError) as info:
        parameters_from_dict(data)
    assert fragment in str(info.value)


def test_one_file_serves_build_and_mold():
    """``build`` reads the ``[mold]`` table a user file carries for ``mold`` (and checks it)."""
    data = {"fau": {"height_mm": 24.0}, "mold": {"clearance_mm": 0.3, "mold_material": "PETG"}}
    p = parameters_from_dict(data)
    assert p.fae.fau.height_mm == 24.0
    assert p == parameters_from_dict({"fau": {"height_mm": 24.0}})


def test_unknown_key_lists_allowed_keys(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[fau]\nheigth_mm = 25.0\n")
    with pytest.raises(ValueError) as info:
        load_config(cfg)
    msg = str(info.value)
    assert "fau.heigth_mm" in msg and "height_mm" in msg and "outer_diameter_mm" in msg


def test_bad_toml_and_missing_file(tmp_path):
    cfg = tmp_path / "broken.toml"
    cfg.write_text("[fau\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_config(cfg)
    with pytest.raises(ValueError, match="no such file"):
        load_config(tmp_path / "missing.toml")


def test_parameters_are_immutable():
    fau = FAUParameters()
    with pytest.raises(AttributeError):
        fau.height_mm = 30.0  # type: ignore[misc]
    assert replace(fau, height_mm=30.0).height_mm == 30.0


def test_model_diameter_is_the_outer_not_the_pressurized_diameter():
    # The paper's statics use pi P D^2 / 4 with "the FAE's diameter" D; the model takes
    # D = 30 mm = the outer diameter. The plates of this FAU are pushed apart only over the
    # cavity floor, 2 (R - membrane width) = 27.32 mm (calibrated defaults): the model's
    # pressure force is (30 / 27.32)^2 = 1.21 times larger. Kept as a documented inconsistency
    # (the paper does not say which diameter it means).
    fau, robot = FAUParameters(), RobotParameters()
    assert robot.fae_diameter_mm == fau.outer_diameter_mm
    assert fau.pressurized_diameter_mm == pytest.approx(2 * (15.0 - 1.07 / math.cos(
        math.atan(0.94 / 1.25))))
    assert (robot.fae_diameter_mm / fau.pressurized_diameter_mm) ** 2 == pytest.approx(
        1.206, abs=1e-3)
