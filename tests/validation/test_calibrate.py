"""pasoro fea calibrate: the objective by hand, a stiffness-scale round trip against the
closed-form thick cylinder, the [part] geometry tables, the TOML writer, CSV and flag errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fea import closed_form
from validation import cli
from validation.calibrate.evaluate import Evaluator, plain_parse_case
from validation.calibrate.fit import calibrate
from validation.calibrate.objective import score
from validation.calibrate.output import calibrated_case, dumps_toml
from validation.calibrate.parameters import FreeParameter, free_parameters
from validation.calibrate.target import Target, paper_target, target_from_rows
from validation.cli.calibrate import parse_target_csv
from validation.edge.files import parse_toml

# ------------------------------------------------------------------ target and objective


def test_paper_target_is_the_law_without_offset():
    t = paper_target()
    p = t.pressures_kpa
    assert p[0] == 5.0 and p[-1] == 45.0 and p.size == 9
    np.testing.assert_allclose(t.elongation_mm, -0.0161 * p**2 + 2.1458 * p, rtol=1e-12)
    assert t.range_mm == pytest.approx(2.1458 * 45 - 0.0161 * 45**2)  # 63.9585 mm
    third = paper_target(1 / 3)
    np.testing.assert_allclose(third.elongation_mm, t.elongation_mm / 3)
    assert third.range_mm == pytest.approx(t.range_mm / 3)


def test_objective_against_a_hand_computation():
    # target dL = P at 10, 20, 30 kPa (range 20 mm); FEA steps (10, 12), (20, 18), (30, 33)
    target = target_from_rows([(10, 10), (20, 20), (30, 30)])
    s = score([10, 20, 30], [12, 18, 33], target)
    np.testing.assert_allclose(s.residuals_mm, [2, -2, 3])
    assert s.rms_mm == pytest.approx(math.sqrt((4 + 4 + 9) / 3))
    assert s.rms_percent == pytest.approx(100 * math.sqrt(17 / 3) / 20)
    assert s.complete
    # steps at 5 and 25 kPa: linear interpolation, (0, 0) in front
    s = score([5, 25], [4, 24], target)  # FEA(10) = 9, FEA(20) = 19, FEA(30) continues: 29
    np.testing.assert_allclose(s.residuals_mm, [-1, -1, -1])
    assert not s.complete  # stopped at 25 kPa, below the 30 kPa target point
    # no converged step at all: the FEA curve is dL = 0
    np.testing.assert_allclose(score([], [], target).residuals_mm, [-10, -20, -30])


def test_target_rows_are_checked():
    with pytest.raises(ValueError, match="appears twice"):
        target_from_rows([(1, 1), (1, 2)])
    with pytest.raises(ValueError, match="need >= 2"):
        target_from_rows([(1, 1)])
    with pytest.raises(ValueError, match="range_mm"):
        target_from_rows([(1, 1), (2, 1)])  # flat: no range to be a percentage of


def test_unit_coordinates_round_trip():
    p = FreeParameter("material.stiffness_scale", 0.5, 8.0, log=True)
    assert p.from_unit(p.to_unit(2.0)) == pytest.approx(2.0)
    assert p.from_unit(0.5) == pytest.approx(2.0)  # geometric mean of 0.5 and 8
    with pytest.raises(ValueError, match=r"'part\.fau\.colour' is not allowed"):
        free_parameters(["part.fau.colour"])


# ------------------------------------------------ round trip: a known stiffness scale


CYLINDER = {
    "geometry": {"kind": "thick_cylinder", "inner_radius_mm": 5.0, "outer_radius_mm": 10.0},
    "mesh": {"size_mm": 2.0, "order": 2},
    "material": {"model": "yeoh", "c10_mpa": 0.011, "c20_mpa": 0.0002, "incompressible": True},
    "load": {"steps": 3},
}


def _inner_displacement_curve(case, base_dir, cache_dir):
    """FEA curve of the plane-strain quarter ring: inner radius change (mm) from the cavity's
    area, a - A = A (sqrt(V / V0) - 1)."""
    from fea import solve
    from fea.run import build_job, build_problem
    from validation.fea_run import case_region

    parsed = plain_parse_case(case, base_dir)
    solution = solve(build_problem(parsed, case_region(parsed)), build_job(parsed, None))
    v0 = math.pi * 5.0**2 / 4
    p = [st.pressures_mpa["inner"] * 1000 for st in solution.steps]
    e = [5.0 * (math.sqrt(st.cavity_volumes_mm3["inner"] / v0) - 1) for st in solution.steps]
    return p, e, {"converged": solution.converged, "message": solution.message}


def test_optimizer_recovers_a_known_stiffness_scale(tmp_path):
    # target: the Rivlin closed form (an independent reference) of the same wall with every
    # Yeoh coefficient x 1.7; the FEA case starts from the unscaled silicone
    scale = 1.7
    material = closed_form.YeohCoefficients(0.011 * scale, 0.0002 * scale)
    pressures = np.array([1 / 3, 2 / 3, 1.0]) * 9.53 * scale
    rows = [(p, 5.0 * (closed_form.inner_stretch("cylinder", p / 1000, material, 5, 10) - 1))
            for p in pressures]
    target = Target("closed form x 1.7", pressures, np.array([r[1] for r in rows]),
                    rows[-1][1])
    case = {**CYLINDER, "load": {**CYLINDER["load"], "cavity_pressure_kpa": float(pressures[-1])}}
    free = [FreeParameter("material.stiffness_scale", 0.5, 8.0, log=True)]
    log = tmp_path / "log.jsonl"
    ev = Evaluator(case, ".", target, log_path=log, budget=25, curve=_inner_displacement_curve)
    result = calibrate(ev, free, seed_points=2)
    assert result.best is not None
    assert result.best.params["material.stiffness_scale"] == pytest.approx(scale, rel=0.01)
    assert result.best.rms_percent < 0.5
    assert result.default.rms_percent > 10  # the unscaled silicone is far off
    lines = log.read_text().splitlines()
    assert len(lines) == len(result.evaluations)  # every evaluation logged as it was made
    assert json.loads(lines[0])["stage"] == "default"


# ------------------------------------------------------- the [part] tables and the outputs


def test_part_fau_table_merges_over_the_defaults(tmp_path):
    from geometry.parameters import DEFAULT_GEOMETRY
    from validation.parts import PartSpec, part_parameters

    spec = PartSpec(kind="fau", analysis="axisymmetric", fau={"fold_depth_mm": 1.1})
    geo = part_parameters(spec, tmp_path)
    assert geo.fae.fau.fold_depth_mm == 1.1
    assert geo.fae.fau.height_mm == DEFAULT_GEOMETRY.fae.fau.height_mm
    (tmp_path / "g.toml").write_text("[fau]\nfold_depth_mm = 1.3\nheight_mm = 26.0\n")
    spec = PartSpec(kind="fau", analysis="axisymmetric", config="g.toml",
                    fau={"fold_depth_mm": 0.9})
    geo = part_parameters(spec, tmp_path)
    assert (geo.fae.fau.fold_depth_mm, geo.fae.fau.height_mm) == (0.9, 26.0)
    with pytest.raises(ValueError, match=r"part: .*fold_colour"):
        part_parameters(PartSpec(kind="fau", analysis="axisymmetric",
                                 fau={"fold_colour": 1}), tmp_path)


def test_calibrated_case_writes_geometry_and_explicit_material(tmp_path):
    base = {"part": {"kind": "fau", "analysis": "axisymmetric"},
            "material": {"name": "dragon-skin-10-medium", "incompressible": True},
            "load": {"steps": 9, "cavity": [{"boundary": "cavity_L1", "pressure_kpa": 45.0}]}}
    case, geometry = calibrated_case(base, {"material.stiffness_scale": 2.0,
                                            "part.fau.fold_depth_mm": 1.1}, str(tmp_path))
    assert case["part"] == {"kind": "fau", "analysis": "axisymmetric", "config": "geometry.toml"}
    assert geometry["fau"]["fold_depth_mm"] == 1.1
    from fea.materials.library import get_material

    assert case["material"]["c10_mpa"] == pytest.approx(
        2 * get_material("dragon-skin-10-medium").c10_mpa)
    # the TOML writer round-trips through the one TOML reader
    assert parse_toml(dumps_toml(case)) == case
    assert parse_toml(dumps_toml(geometry)) == geometry


# ------------------------------------------------------------------ CSV and flag errors


def test_target_csv_parsing():
    assert parse_target_csv("pressure_kpa,elongation_mm\n0,0\n10, 5.5\n\n") == [(0, 0), (10, 5.5)]
    with pytest.raises(ValueError, match="row 2 has 3 columns"):
        parse_target_csv("1,2\n3,4,5\n")
    with pytest.raises(ValueError, match="row 1 = 'a,b' is not allowed"):
        parse_target_csv("a,b\n")
    with pytest.raises(ValueError, match="must be finite and >= 0"):
        parse_target_csv("-1,2\n")


def _run(argv, capsys):
    code = cli.run(argv)
    captured = capsys.readouterr()
    return code, captured.out + captured.err


@pytest.fixture()
def case_file(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(dumps_toml(CYLINDER))
    return path


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--params", "part.fau.colour_mm"], "--params"),
        (["--params", ""], "--params"),
        (["--target", "missing.csv"], "--target"),
        (["--method", "bfgs"], "--method"),
        (["--seed-points", "-1"], "--seed-points"),
    ],
)
def test_bad_flags_exit_2_naming_the_flag(case_file, tmp_path, capsys, extra, needle):
    flags = {"--target": "paper", "--params": "material.stiffness_scale",
             "--out": str(tmp_path / "out"), **dict(zip(extra[::2], extra[1::2], strict=True))}
    argv = ["fea", "calibrate", str(case_file), "--no-progress",
            *[x for kv in flags.items() for x in kv]]
    code, text = _run(argv, capsys)
    assert code == 2
    assert needle in text
    assert "Traceback" not in text


def test_bad_target_csv_exits_2_naming_the_flag_and_row(case_file, tmp_path, capsys):
    bad = tmp_path / "t.csv"
    bad.write_text("pressure_kpa,elongation_mm\n0,0\n10,x\n")
    code, text = _run(["fea", "calibrate", str(case_file), "--target", str(bad), "--params",
                       "material.stiffness_scale", "--out", str(tmp_path / "o"),
                       "--no-progress"], capsys)
    assert code == 2
    assert "--target" in text and "row 3" in text


# ------------------------------------------------------------ hardening and the loop


def test_hardening_scale_multiplies_c20_only():
    from fea.materials.library import get_material
    from validation.calibrate.evaluate import apply_params

    base = {"material": {"name": "dragon-skin-10-medium", "incompressible": True}}
    out = apply_params(base, {"material.stiffness_scale": 2.0, "material.hardening_scale": 5.0})
    ds10 = get_material("dragon-skin-10-medium")
    assert out["material"]["c10_mpa"] == pytest.approx(2 * ds10.c10_mpa)
    assert out["material"]["c20_mpa"] == pytest.approx(10 * ds10.c20_mpa)
    assert base["material"] == {"name": "dragon-skin-10-medium", "incompressible": True}
    with pytest.raises(ValueError, match="must be > 0"):
        apply_params(base, {"material.hardening_scale": 0.0})


def test_loop_law_fitted_to_the_paper_law_reproduces_its_angles():
    from validation.calibrate.loop import compare, fea_law, load_cases

    p = np.arange(5.0, 46.0, 5.0)
    fit = fea_law(p, -0.0161 * p**2 + 2.1458 * p)  # samples of the law itself: a round trip
    np.testing.assert_allclose(fit.law.coefficients_mm, [0.0, 2.1458, -0.0161], atol=1e-9)
    rows = compare(fit)
    assert len(rows) == len(load_cases()) == 20
    for row in rows:
        assert row.alpha_fea_law_deg == pytest.approx(row.alpha_paper_deg, abs=1e-9)
    # the closed-form model bends equally for one group and for two groups at one pressure
    one = {r.pressures_kpa[0]: r.alpha_paper_deg for r in rows if r.case.startswith("one")}
    two = {r.pressures_kpa[0]: r.alpha_paper_deg for r in rows if r.case.startswith("two")}
    for pressure, alpha in one.items():
        assert two[pressure] == pytest.approx(alpha, rel=1e-9)


def test_robot_fea_alpha_picks_the_fig19_steps_of_robot_runs():
    from validation.calibrate.loop import robot_fea_alpha

    def step(p1, p2, alpha):
        cavities = {f"cavity_E1_L{j}": p1 for j in (1, 2, 3)}
        cavities |= {f"cavity_E2_L{j}": p2 for j in (1, 2, 3)}
        return {"pressure_kpa": cavities,
                "rigid_bodies": {"platform_moving": {"alpha_deg": alpha, "theta_deg": 0.0}}}

    one = {"steps": [step(5.0, 0.0, 7.0), step(10.0, 0.0, 15.0), step(15.0, 0.0, 21.0)]}
    hold = {"steps": [step(10.0, 20.0, 30.5), step(10.0, 25.0, 33.0)]}  # group 1 held
    found = robot_fea_alpha([one, hold])
    # (10, 20) is "hold 20 / sweep 10" as it stands and "hold 10 / sweep 20" mirrored
    assert found == {"one group 10": 15.0, "hold 10 / sweep 20": 30.5,
                     "hold 20 / sweep 10": 30.5}
    # a step without the platform's pose is not an angle
    assert robot_fea_alpha([{"steps": [{"pressure_kpa": {"cavity_E1_L1": 10.0}}]}]) == {}


def test_fea_run_meshes_a_part_case(tmp_path, monkeypatch):
    # `pasoro fea run` reads a [part] case: the mesh is built (into the cache) and the case
    # comes back as a mesh case whose groups the shipped case's boundaries name
    from pathlib import Path

    from validation.cli.fea import load_case

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    shipped = Path(__file__).resolve().parents[2] / "validation" / "cases" / "fau_axisym.toml"
    case = load_case(shipped)
    assert case.geometry.kind == "mesh"
    assert Path(case.mesh_file).is_file()
    assert str(tmp_path / "cache") in str(case.mesh_file)
