"""Material parameter objects consumed by the solver's constitution (``fea.constitution``).

Yeoh (paper section V, ref. [29]): ``W = C10 (I1bar-3) + C20 (I1bar-3)^2 + C30 (I1bar-3)^3``
plus a volumetric part ``U(J) = K/2 (J-1)^2`` (compressible, displacement or mixed
formulation), or exact incompressibility through the mixed u/p formulation when
``bulk_modulus_mpa is None``. Small-strain shear modulus ``mu0 = 2 C10``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fea.materials.stability import StabilityReport


def _check(name: str, value: float | None, low: float, allow_equal: bool, what: str) -> None:
    if value is None:
        return
    ok = isinstance(value, int | float) and math.isfinite(value)
    ok = ok and (value >= low if allow_equal else value > low)
    if not ok:
        raise ValueError(f"{name} = {value!r} is not allowed: {what}")


@dataclass(frozen=True)
class YeohMaterial:
    """Second-order (optionally third-order) Yeoh hyperelastic material.

    Attributes:
        c10_mpa: C10 (MPa), > 0.
        c20_mpa: C20 (MPa).
        c30_mpa: C30 (MPa), 0 for the second-order model of the paper.
        bulk_modulus_mpa: K (MPa), or ``None`` for incompressible (mixed u/p required).
        name: label for reports.
    """

    c10_mpa: float
    c20_mpa: float = 0.0
    c30_mpa: float = 0.0
    bulk_modulus_mpa: float | None = None
    name: str = "yeoh"

    def __post_init__(self) -> None:
        _check("c10_mpa", self.c10_mpa, 0.0, False, "must be a finite number > 0")
        _check("c20_mpa", self.c20_mpa, -math.inf, False, "must be a finite number")
        _check("c30_mpa", self.c30_mpa, -math.inf, False, "must be a finite number")
        _check("bulk_modulus_mpa", self.bulk_modulus_mpa, 0.0, False, "must be > 0 or omitted")

    @property
    def incompressible(self) -> bool:
        return self.bulk_modulus_mpa is None

    @property
    def shear_modulus_mpa(self) -> float:
        """Initial shear modulus mu0 = 2 C10 (MPa)."""
        return 2.0 * self.c10_mpa

    @property
    def youngs_modulus_mpa(self) -> float:
        """Small-strain Young's modulus E = 6 C10 (MPa), incompressible (nu = 1/2)."""
        return 6.0 * self.c10_mpa

    def check_stability(
        self, stretch_min: float = 0.5, stretch_max: float = 3.0
    ) -> StabilityReport:
        """Drucker and tangent stability over ``[stretch_min, stretch_max]`` (all test modes).

        See :func:`fea.materials.stability.check_stability`; call ``.raise_if_unstable()`` on
        the result to turn an instability into a ValueError naming the mode and stretch.
        """
        from fea.materials.stability import check_stability

        return check_stability(
            self.c10_mpa, self.c20_mpa, self.c30_mpa, stretch_min, stretch_max, name=self.name
        )


@dataclass(frozen=True)
class LinearElasticMaterial:
    """Stiff isotropic material (steel spring coil), used as St. Venant-Kirchhoff / neo-Hooke.

    Attributes:
        youngs_modulus_mpa: E (MPa), > 0 (steel: 2.0e5).
        poisson_ratio: nu, in (-1, 0.5).
    """

    youngs_modulus_mpa: float
    poisson_ratio: float = 0.3
    name: str = "linear-elastic"

    def __post_init__(self) -> None:
        _check("youngs_modulus_mpa", self.youngs_modulus_mpa, 0.0, False, "must be > 0")
        if not (-1.0 < self.poisson_ratio < 0.5):
            raise ValueError(
                f"poisson_ratio = {self.poisson_ratio!r} is not allowed: must be in (-1, 0.5)"
            )

    @property
    def shear_modulus_mpa(self) -> float:
        return self.youngs_modulus_mpa / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def bulk_modulus_mpa(self) -> float:
        return self.youngs_modulus_mpa / (3.0 * (1.0 - 2.0 * self.poisson_ratio))


Material = YeohMaterial | LinearElasticMaterial
