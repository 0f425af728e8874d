"""Rig loop: a short step protocol on the simulated rig, recorded and compared with its command.

The simulator (``python -m hardware.simulator.serve``, its own process so its real-time loop does
not share a GIL with the host) is driven through a pty by ``hardware``'s protocol runner into
a run database in a temporary directory. The settled means of each point are compared with
what was commanded: pressures with the set-points, the attitude with the simulator's response
(the model's chain) at the recorded pressures. Every call into ``hardware`` is in this module.
"""

from __future__ import annotations

import math
import tempfile
from functools import cache
from pathlib import Path

from validation.verify.core import Check, Measurement

#: Pressure sensor noise of the simulated rig (kPa, white, per sample).
PRESSURE_NOISE_KPA = 0.1
#: Settled means of >= 10 samples: 5 sample sigmas cover noise plus the residual of the slew.
PRESSURE_TOLERANCE_KPA = 5 * PRESSURE_NOISE_KPA
#: Uncalibrated accelerometer bias up to 0.05 m/s^2 per axis (up to 0.4 deg of tilt) plus the
#: attitude filter's lag inside the settled window (docs/verification.md has the measured
#: spread under load).
ALPHA_TOLERANCE_DEG = 2.0
#: How long the simulator may take to start, and to stop on SIGTERM (s).
START_TIMEOUT_S = 30.0
STOP_TIMEOUT_S = 20.0


#: The blocked-force check's fixture: group 1's base (kPa) and its increments' top (kPa).
FIXTURE_BASE_KPA = 7.4
FIXTURE_TOP_KPA = 25.0
#: The simulated sensors' cubic calibration is off by up to 0.7 N above 5 N (1.0 N near
#: 1 N), plus 0.1 N of sensor play and the platform's lag inside the settled window.
FORCE_TOLERANCE_N = 1.5


def _simulated_run(protocol: str, params, seed: int,
                   fixture_base_kpa: list[float] | None = None, **options) -> dict:
    """``protocol`` on the simulator in its own process, recorded in a temporary directory
    (with the simulator's stderr); the runner's summary. ``options`` go to the runner."""
    from hardware.plans.runner import run_protocol
    from hardware.simulator.process import simulator_process

    spec: dict = {"seed": seed}  # hardware.spec.SimulateSpec fields
    if fixture_base_kpa is not None:
        spec["fixture_base_kpa"] = fixture_base_kpa
    with tempfile.TemporaryDirectory(prefix=f"pasoro-verify-{protocol}-") as tmp:
        directory = Path(tmp)
        with simulator_process(directory / "port.txt", directory / "sim-stderr.log", spec,
                               name="the rig-loop checks' simulator",
                               start_timeout_s=START_TIMEOUT_S,
                               stop_timeout_s=STOP_TIMEOUT_S) as port_file:
            result = run_protocol(protocol, None, directory / "run.db", params,
                                  port_file=port_file, progress=False, note="pasoro verify",
                                  **options)
    if result.get("exit_status") != "success":
        raise RuntimeError(f"the simulated {protocol} run failed: {result.get('detail')}")
    return result


@cache
def step_run(max_kpa: float = 20.0, dwell_s: float = 1.5, seed: int = 7) -> dict:
    """Run the ``step`` protocol (groups 1 and 3) on the simulator; the runner's summary."""
    from hardware.plans import PlanParameters, build_plan

    params = PlanParameters(max_kpa=max_kpa, dwell_s=dwell_s, groups=(1, 3))
    result = _simulated_run("step", params, seed)
    result["targets_kpa"] = [list(p.targets_kpa) for p in build_plan("step", params)]
    return result


def pressures_check() -> Check:
    def measure() -> Measurement:
        run = step_run()
        worst = 0.0
        for point, target in zip(run["points"], run["targets_kpa"], strict=True):
            measured = (point["p1_kpa"], point["p2_kpa"], point["p3_kpa"])
            worst = max(worst, *(abs(m - t) for m, t in zip(measured, target, strict=True)))
        return Measurement(worst, f"0-{max(max(t) for t in run['targets_kpa']):g} kPa",
                           {"points": len(run["points"])})
    return Check("rig.step.pressures",
                 "simulated rig, step protocol (groups 1, 3 to 20 kPa, 1.5 s dwell): settled "
                 "recorded pressures vs the set-points (kPa; sensor noise "
                 f"{PRESSURE_NOISE_KPA} kPa)",
                 "commanded", PRESSURE_TOLERANCE_KPA, measure, unit="kPa")


def attitude_check() -> Check:
    def measure() -> Measurement:
        from hardware.simulator.response import ModelResponse

        run, response = step_run(), ModelResponse()
        deviations = []
        for point in run["points"]:
            measured = (point["p1_kpa"], point["p2_kpa"], point["p3_kpa"])
            truth = math.degrees(response.evaluate(measured).alpha_rad)
            deviations.append(point["alpha_deg"] - truth)
        return Measurement(max(abs(d) for d in deviations), "alpha 0-40 deg",
                           {"points": len(deviations), "deviations_deg": deviations})
    return Check("rig.step.attitude",
                 "simulated rig: recorded bending angle (IMU chain) vs the commanded response "
                 "(model chain at the recorded pressures), deg", "commanded",
                 ALPHA_TOLERANCE_DEG, measure, unit="deg")


@cache
def fixture_run(seed: int = 7) -> dict:
    """The ``blocked-force`` protocol (increments on group 1 only) on the simulated fixture,
    with the simulated force sensors calibrated on known loads; the runner's summary."""
    from hardware.plans import PlanParameters
    from validation.report.rig_source import simulated_force_calibration

    params = PlanParameters(max_kpa=FIXTURE_BASE_KPA + FIXTURE_TOP_KPA, step_kpa=5.0,
                            dwell_s=0.6, base_kpa=FIXTURE_BASE_KPA, base_group=1,
                            group_sets=((1,),), fixture_s=1.0)
    return _simulated_run("blocked-force", params, seed, [FIXTURE_BASE_KPA, 0.0, 0.0],
                          calibration=simulated_force_calibration())


def blocked_force_check() -> Check:
    def measure() -> Measurement:
        from hardware.simulator.response import ModelResponse
        from model.parameters import DEFAULT_PARAMETERS
        from model.statics import normal_force_per_pressure

        run = fixture_run()
        alpha = ModelResponse().evaluate((FIXTURE_BASE_KPA, 0.0, 0.0)).alpha_rad
        per_mpa = float(normal_force_per_pressure(alpha, DEFAULT_PARAMETERS.fae_diameter_mm))
        deviations = []
        for point in run["points"]:
            if not str(point.get("label", "")).startswith("groups 1 +"):
                continue
            dp_mpa = (point["targets_kpa"][0] - FIXTURE_BASE_KPA) / 1000.0
            total = sum(point.get(f"force{k}_n") or 0.0 for k in (1, 2, 3))
            deviations.append(total - dp_mpa * per_mpa)
        if not deviations:
            raise RuntimeError("the run recorded no increment point")
        return Measurement(max(abs(d) for d in deviations),
                           f"dP 5-{FIXTURE_TOP_KPA:g} kPa at alpha {math.degrees(alpha):.1f} deg",
                           {"points": len(deviations), "deviations_n": deviations})
    return Check("rig.fixture.force",
                 "simulated blocked-force fixture (Figs. 21-24): the recorded sum of the three "
                 "calibrated force sensors vs eq. (20)'s F1 = dP (pi D^2/4) cos(alpha), N",
                 "closed form", FORCE_TOLERANCE_N, measure, unit="N")


def checks() -> list[Check]:
    """This group's catalogue."""
    return [pressures_check(), attitude_check(), blocked_force_check()]
