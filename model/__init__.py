"""Closed-form model of the multi-DOF parallel soft robot (paper sections III and IV).

numpy only; depends on nothing else of pasoro. Units inside: mm, N, MPa, s, radians.
"""

from model.parameters import DEFAULT_PARAMETERS, PressureLaw, RobotParameters

__all__ = ["DEFAULT_PARAMETERS", "PressureLaw", "RobotParameters"]
