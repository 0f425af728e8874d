"""Forward and inverse chains: group pressures <-> FAE lengths <-> attitude <-> platform pose.

Forward (section III): ``P_i`` (MPa) -> ``dL_i`` (law) -> ``L_i = fae_rest_length_mm + dL_i``
-> ``(theta, alpha, L)`` (inverse of eqs. (1)-(3)) -> platform position and rotation.

Inverse: target attitude (or a target platform position) -> lengths by eqs. (1)-(3) ->
required elongations -> pressures by the inverted law. Nothing is clamped: a group whose
elongation leaves the law's range gets NaN pressure, ``feasible`` is False and ``reasons``
says which group and why.

:func:`forward` and :func:`inverse` are the core (MPa). :func:`forward_chain` is the same chain
named in kPa, the lab's unit, for callers that speak it (the rig simulator).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from model import _checks, kinematics, law, pose
from model.parameters import DEFAULT_PARAMETERS, KPA_PER_MPA, RobotParameters

#: Per-group status codes of :class:`InverseResult`.
OK, NEGATIVE_ELONGATION, BELOW_MIN, ABOVE_MAX = 0, 1, 2, 3


class ForwardResult(NamedTuple):
    """Everything the forward chain computes (arrays of the batch shape, mm and rad)."""

    lengths_mm: NDArray[np.float64]
    elongations_mm: NDArray[np.float64]
    theta_rad: NDArray[np.float64]
    alpha_rad: NDArray[np.float64]
    length_mm: NDArray[np.float64]
    theta_defined: NDArray[np.bool_]
    position_mm: NDArray[np.float64]
    rotation: NDArray[np.float64]


def forward(
    pressures_mpa: ArrayLike, params: RobotParameters = DEFAULT_PARAMETERS
) -> ForwardResult:
    """Platform attitude and pose for group pressures (..., 3) in MPa (groups 1, 2, 3).

    Every pressure must lie in the law's valid range (``ValueError`` otherwise).
    """
    pressures = _checks.triplets("pressures_mpa", pressures_mpa)
    pressures = law.check_pressures_mpa("pressures_mpa", pressures, params.law)
    return _forward_kpa(pressures * KPA_PER_MPA, params)


def forward_chain(
    pressures_kpa: ArrayLike, params: RobotParameters = DEFAULT_PARAMETERS
) -> ForwardResult:
    """:func:`forward` with the pressures (..., 3) in kPa."""
    pressures = _checks.triplets("pressures_kpa", pressures_kpa)
    return _forward_kpa(law.check_pressures("pressures_kpa", pressures, params.law), params)


def _forward_kpa(pressures_kpa: NDArray[np.float64], params: RobotParameters) -> ForwardResult:
    # The law's coefficients are per kPa (published data): evaluate it in its own unit.
    elongations = law.elongation_unchecked(params.law, pressures_kpa)
    lengths = params.fae_rest_length_mm + elongations
    if not (lengths > 0.0).all():
        raise ValueError(
            f"law {params.law.coefficients_mm} with fae_rest_length_mm = "
            f"{params.fae_rest_length_mm} gives FAE lengths <= 0: need a longer rest length"
        )
    attitude = kinematics.attitude_unchecked(lengths, np.asarray(params.radius_mm, dtype=float))
    position, rotation = pose.pose_unchecked(
        attitude.theta_rad, attitude.alpha_rad, attitude.length_mm
    )
    return ForwardResult(lengths, elongations, *attitude, position, rotation)


@dataclass(frozen=True)
class InverseResult:
    """Pressures for a target attitude, with feasibility (arrays of the batch shape).

    pressures_mpa: (..., 3) group pressures; NaN for a group that cannot reach its length
        (``pressures_kpa``: the same in kPa).
    feasible: True where all three groups are inside the law's range.
    status: (..., 3) per group: OK, NEGATIVE_ELONGATION, BELOW_MIN or ABOVE_MAX.
    elongations_mm: (..., 3) elongations the target needs.
    lengths_mm: (..., 3) lengths the target needs (eqs. (1)-(3)).
    params: the parameters used (for the reasons' numbers).
    """

    pressures_mpa: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    status: NDArray[np.int8]
    elongations_mm: NDArray[np.float64]
    lengths_mm: NDArray[np.float64]
    params: RobotParameters

    @property
    def pressures_kpa(self) -> NDArray[np.float64]:
        """The group pressures in kPa."""
        return self.pressures_mpa * KPA_PER_MPA

    @property
    def reasons(self) -> list[str] | NDArray[np.object_]:
        """Why the target is infeasible: a list of strings (empty if feasible).

        For a batch, an object array of such lists with the batch shape. Built on access
        (string formatting is far slower than the chain itself).
        """
        if self.status.ndim == 1:
            return self._reasons_one(self.status, self.elongations_mm)
        out = np.empty(self.status.shape[:-1], dtype=object)
        for index in np.ndindex(out.shape):
            out[index] = self._reasons_one(self.status[index], self.elongations_mm[index])
        return out

    def _reasons_one(self, status: NDArray[np.int8], elongations: NDArray[np.float64]) -> list[str]:
        the_law = self.params.law
        lo, hi = the_law.min_pressure_kpa, the_law.max_pressure_kpa
        y_hi = law.elongation_range_mm(the_law)[1]
        reasons = []
        for group, (code, e) in enumerate(zip(status, elongations, strict=True), start=1):
            if code == NEGATIVE_ELONGATION:
                reasons.append(
                    f"group {group} needs negative elongation ({e:.3g} mm); FAEs only extend"
                )
            elif code == BELOW_MIN:
                p = law.extended_pressure_kpa(the_law, e)
                needed = f"{p:.4g} kPa" if p is not None else f"elongation {e:.4g} mm"
                reasons.append(f"group {group} needs {needed} < min {lo:g} kPa")
            elif code == ABOVE_MAX:
                p = law.extended_pressure_kpa(the_law, e)
                if p is not None and p > hi:
                    reasons.append(f"group {group} needs {p:.4g} kPa > max {hi:.2f} kPa")
                else:
                    reasons.append(
                        f"group {group} needs elongation {e:.4g} mm > {y_hi:.4g} mm, the most "
                        f"the law gives (at its max {hi:.2f} kPa)"
                    )
        return reasons


def inverse(
    theta_rad: ArrayLike,
    alpha_rad: ArrayLike,
    length_mm: ArrayLike,
    params: RobotParameters = DEFAULT_PARAMETERS,
) -> InverseResult:
    """Group pressures (MPa) that give a target attitude (theta, alpha in rad, L in mm)."""
    lengths = kinematics.lengths_from_attitude(theta_rad, alpha_rad, length_mm, params.radius_mm)
    elongations = lengths - params.fae_rest_length_mm
    inversion = law.invert(params.law, elongations)
    status = np.zeros(lengths.shape, dtype=np.int8)
    status[inversion.below] = BELOW_MIN
    status[inversion.below & (elongations < -law.ROUNDOFF_MM)] = NEGATIVE_ELONGATION
    status[inversion.above] = ABOVE_MAX
    feasible = ~(inversion.below | inversion.above).any(axis=-1)
    return InverseResult(
        inversion.pressure_mpa, feasible, status, elongations, lengths, params
    )


#: The inverse chain under its earlier name (the result carries both units).
inverse_chain = inverse


def length_at_lowest_pressure(
    theta_rad: ArrayLike, alpha_rad: ArrayLike, params: RobotParameters = DEFAULT_PARAMETERS
) -> NDArray[np.float64]:
    """Central length L (mm) of the bend (theta, alpha) whose shortest FAE is at the law's
    lowest pressure: the attitude one or two inflated groups reach (section VI).

    From eqs. (1)-(3): ``min_i L_i = L - R alpha max_i cos(theta + phi_i)``.
    """
    theta = _checks.as_float_array("theta_rad", theta_rad)
    alpha = _checks.nonnegative("alpha_rad", alpha_rad)
    lowest = params.fae_rest_length_mm + law.elongation_range_mm(params.law)[0]
    return lowest + kinematics.shortest_fae_shortening_mm(theta, alpha, params.radius_mm)


def inverse_chain_from_position(
    position_mm: ArrayLike, params: RobotParameters = DEFAULT_PARAMETERS
) -> tuple[kinematics.Attitude, InverseResult]:
    """Pressures for a target platform centre position (..., 3) in mm.

    Under constant curvature without torsion a position fixes the attitude
    (:func:`model.pose.attitude_from_position`); returns that attitude and the pressures.
    """
    theta, alpha, length = pose.attitude_from_position(position_mm)
    result = inverse(theta, alpha, length, params)
    return kinematics.Attitude(theta, alpha, length, alpha > 0.0), result
