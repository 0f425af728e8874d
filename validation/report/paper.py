"""The paper's published values and claims, each with where it is printed.

*Modeling and Experimental Study of a Novel Multi-DOF Parallel Soft Robot*, IEEE Access 8
(2020). Its figures are lost, so only the numbers printed in the text are available: the
FAE's pressure-elongation law (section III, after eq. (4)) and the bending angles of
section VI.B. The force figures 21-24 have no numbers in the text.
"""

from __future__ import annotations

import numpy as np

from model.parameters import PressureLaw

#: The law exactly as printed: dL = -0.0161 P^2 + 2.1458 P + 1.1636 (mm, kPa).
LAW_COEFFICIENTS_MM = (1.1636, 2.1458, -0.0161)
LAW_PROVENANCE = ("paper, section III after eq. (4): dL = -0.0161 P^2 + 2.1458 P + 1.1636 "
                  "(mm, kPa), 'through experimental test'")
ONE_GROUP_DEG = 60.0
TWO_GROUPS_DEG = 67.0
ANGLE_PROVENANCE = ("paper, section VI.B: 'the bending angle of the prototype can reach 60 "
                    "degrees when inflating a single group of FAE, and 67 degrees when "
                    "inflating two groups'")
#: The pressure of those claims is not printed; the robot cases end at 40 kPa (assumption).
CLAIM_PRESSURE_KPA = 40.0
FORCE_NOTE = ("paper, section VI.C (Figs. 21-24): blocked force at alpha = 15 and 30 deg "
              "against pressure increments; the figures are lost and the text gives no "
              "numbers, only that 'the output force increases linearly with the increase of "
              "pressure increment' and is largest with three groups")
HOLD_NOTE = ("paper, section VI.B (Fig. 19(b)): one group held at 10, 20 and 30 kPa while "
             "the other is swept; the figure is lost, no numbers in the text")


def printed_law() -> PressureLaw:
    """The paper's law with its printed constant (dL(0) = 1.1636 mm)."""
    return PressureLaw(LAW_COEFFICIENTS_MM, zero_offset=False)


def law_elongation_mm(pressure_kpa: np.ndarray) -> np.ndarray:
    """The printed law evaluated (mm) at pressures (kPa)."""
    return np.polynomial.polynomial.polyval(np.asarray(pressure_kpa, float), LAW_COEFFICIENTS_MM)
