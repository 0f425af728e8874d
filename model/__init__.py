"""Closed-form model of the multi-DOF parallel soft robot (paper sections III and IV).

numpy (pydantic for the specs); depends on nothing else of pasoro. Units inside: mm, N,
MPa, s, radians.

Modules: ``parameters`` (robot parameters), ``kinematics`` (eqs. (1)-(3) and their inverse),
``pose`` (constant-curvature torsion-free platform pose), ``law`` (pressure-elongation law),
``chain`` (forward / inverse chains), ``statics`` (eqs. (6)-(26)), ``workspace``,
``benchmark``; ``spec`` holds the pydantic specs of the ``pasoro model`` flag sets, the only
place kPa and degrees become MPa and radians. docs/model.md has the assumptions and the
paper's deviations.
"""

from model.parameters import DEFAULT_PARAMETERS, PressureLaw, RobotParameters

__all__ = ["DEFAULT_PARAMETERS", "PressureLaw", "RobotParameters"]
