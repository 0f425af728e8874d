"""Tangents against finite differences: the material law and the assembled system.

A wrong tangent does not give a wrong answer, only a slow or stalled Newton iteration; these
checks catch it directly. Central differences with h = 1e-6 have a truncation error of about
h^2 and a round-off error of about eps/h, so agreement to 1e-6 is the expected floor.
"""

from __future__ import annotations

from validation.verify import fea_adapter as fa
from validation.verify.core import Check, Measurement

TOLERANCE = 1e-6


def _check(name: str, verifies: str, measure) -> Check:
    return Check(name, verifies, "finite differences", TOLERANCE,
                 lambda: Measurement(float(measure())))


def checks() -> list[Check]:
    """This group's catalogue."""
    return [
        _check("tangent.material.stress",
               "Yeoh first Piola-Kirchhoff stress P = dW/dF at random F (|F - I| ~ 0.3), "
               "relative to max |P|", fa.material_stress_fd_error),
        _check("tangent.material.tangent",
               "Yeoh material tangent dP/dF at random F, relative to max |A|",
               fa.material_tangent_fd_error),
        _check("tangent.system.3d_follower_pressure_mixed",
               "assembled 3D tangent (incompressible, mixed u/p) with open follower pressures "
               "vs central differences of the residual", lambda:
               fa.follower_pressure_tangent_fd_error("3d")),
        _check("tangent.system.3d_follower_pressure_compressible",
               "assembled 3D tangent (compressible, K = 0.5 MPa) with follower pressures",
               lambda: fa.follower_pressure_tangent_fd_error("3d", 0.5)),
        _check("tangent.system.plane_strain_follower_pressure",
               "assembled plane-strain tangent with cavity follower pressure",
               lambda: fa.follower_pressure_tangent_fd_error("plane_strain")),
        _check("tangent.system.axisymmetric_follower_pressure",
               "assembled axisymmetric tangent with cavity follower pressure",
               lambda: fa.follower_pressure_tangent_fd_error("axisymmetric")),
        _check("tangent.system.volume_control",
               "assembled plane-strain tangent with the cavity volume prescribed (the pressure "
               "an unknown)", fa.volume_control_tangent_fd_error),
    ]
