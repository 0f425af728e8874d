"""Cavity-volume control traces the pressure maximum of a balloon-like thick sphere.

Reference: incompressible neo-Hooke (Yeoh with C20 = C30 = 0) sphere A <= R <= B,
p(l_a) = integral_a^b 4 C10 (l^2 - l^-4) / r dr (see test_pressure); for B/A = 1.1 it has a
maximum near l_a ~ 1.4, which pressure control cannot pass.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from fea import Fixed, Job, Pressure, Problem, VolumeControl, solve
from fea.materials import YeohMaterial
from tests.fea._core_meshes import ring_region
from tests.fea.test_pressure import _sphere_pressure

A, B, C10 = 10.0, 11.0, 0.011
MAT = YeohMaterial(C10)
CONS = [Fixed("axis", (0,)), Fixed("z0", (1,))]


def _p(la: float) -> float:
    return _sphere_pressure(la, A, B, C10, 0.0)


def _peak() -> tuple[float, float]:
    res = minimize_scalar(lambda la: -_p(la), bounds=(1.05, 2.5), method="bounded",
                          options={"xatol": 1e-10})
    return float(res.x), -float(res.fun)


def _region():
    return ring_region(A, B, 2, 12, "axisymmetric")


def test_volume_control_passes_the_pressure_maximum():
    la_end = 2.2
    v_end = 2 / 3 * np.pi * (la_end * A) ** 3  # hemisphere cavity
    problem = Problem(_region(), {"*": MAT}, CONS, volume_control=VolumeControl("inner", v_end))
    sol = solve(problem, Job(steps=12))
    assert sol.converged, sol.message
    la_peak, p_peak = _peak()
    pressures, stretches = [], []
    for step in sol.steps:
        v = step.cavity_volumes_mm3["inner"]
        la = (3 * v / (2 * np.pi)) ** (1 / 3) / A
        p = step.pressures_mpa["inner"]
        assert p == pytest.approx(_p(la), rel=2e-3)
        pressures.append(p)
        stretches.append(la)
    assert stretches[-1] == pytest.approx(la_end, rel=1e-8)
    k = int(np.argmax(pressures))
    assert 0 < k < len(pressures) - 1  # rises, then falls
    assert stretches[0] < la_peak < stretches[-1]
    assert max(pressures) == pytest.approx(p_peak, rel=5e-3)
    assert pressures[-1] < 0.9 * p_peak


def test_pressure_control_stops_below_the_maximum_and_keeps_the_last_converged_step():
    _, p_peak = _peak()
    problem = Problem(_region(), {"*": MAT}, CONS, [Pressure("inner", 1.2 * p_peak)])
    sol = solve(problem, Job(steps=6, max_newton_iterations=10))
    assert not sol.converged
    assert sol.message.startswith("max step cuts")
    assert sol.steps, "the converged steps are kept"
    last = sol.steps[-1]
    assert last.load_factor < 1.0 and last.pressures_mpa["inner"] <= p_peak * (1 + 1e-3)
    la = (3 * last.cavity_volumes_mm3["inner"] / (2 * np.pi)) ** (1 / 3) / A
    assert last.pressures_mpa["inner"] == pytest.approx(_p(la), rel=2e-3)
    assert np.isfinite(last.u).all()
