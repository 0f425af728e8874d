"""Material fits of the shipped tensile curves: goodness of fit, least squares, stability.

The references are the shipped curves themselves (published data, with their attribution in
``fea/materials/data``) and computations written here from the closed form of the
incompressible Yeoh solid, independent of ``fea``'s fitting code:
``P = 2 (l - l^-m) W1(I1)``, ``W1 = C10 + 2 C20 (I1 - 3) + 3 C30 (I1 - 3)^2`` with m = 2, 5, 3
and I1 = l^2 + 2/l, 2 l^2 + l^-4, l^2 + 1 + l^-2 (uniaxial, equibiaxial, pure shear).
"""

from __future__ import annotations

import numpy as np

from validation.verify import fea_adapter as fa
from validation.verify.core import Check, Measurement

_EXPONENT = {"uniaxial": 2, "equibiaxial": 5, "pure_shear": 3}
_I1 = {
    "uniaxial": lambda lam: lam**2 + 2.0 / lam,
    "equibiaxial": lambda lam: 2.0 * lam**2 + lam**-4,
    "pure_shear": lambda lam: lam**2 + 1.0 + lam**-2,
}
#: Smallest R^2 accepted of a library fit on its own curve (Treloar's three modes jointly
#: with a cubic Yeoh fit: 0.992; the silicones' uniaxial curves: >= 0.997).
MIN_R2 = 0.99


def _basis(mode: str, lam: np.ndarray) -> np.ndarray:
    """Columns d P / d (C10, C20, C30) of the nominal stress (it is linear in them)."""
    x = _I1[mode](lam) - 3.0
    front = 2.0 * (lam - lam ** -_EXPONENT[mode])
    return np.stack([front, front * 2.0 * x, front * 3.0 * x**2], axis=1)


def _design(fit: fa.CurveFit) -> tuple[np.ndarray, np.ndarray]:
    rows = [(_basis(m, fit.data[m][0]), fit.data[m][1]) for m in fit.modes]
    return np.vstack([r[0] for r in rows]), np.concatenate([r[1] for r in rows])


def r2_check(name: str) -> Check:
    def measure() -> Measurement:
        fit = fa.refit_shipped_curve(name)
        a, y = _design(fit)
        predicted = a @ np.array(fit.library)
        r2 = 1.0 - np.sum((y - predicted) ** 2) / np.sum((y - y.mean()) ** 2)
        return Measurement(float(r2), f"strain in (0, {fit.strain_max:g}]",
                           {"points": int(y.size), "modes": list(fit.modes)})
    return Check(f"materials.{name}.r2",
                 f"R^2 of the library's Yeoh coefficients for {name} on its shipped curve, "
                 "recomputed from the closed-form nominal stress", "published data", MIN_R2,
                 measure, compare=">=")


def least_squares_check(name: str) -> Check:
    def measure() -> Measurement:
        fit = fa.refit_shipped_curve(name)
        a, y = _design(fit)
        order = fit.order
        solution = np.zeros(3)
        solution[:order] = np.linalg.lstsq(a[:, :order], y, rcond=None)[0]
        scale = np.abs(solution).max()
        diff = float(np.abs(np.array(fit.library) - solution).max() / scale)
        return Measurement(diff, "", {"numpy_lstsq": solution.tolist(),
                                      "library": list(fit.library)})
    return Check(f"materials.{name}.least_squares",
                 f"the library's coefficients for {name} are the least-squares solution of the "
                 "closed-form model on the curve (numpy lstsq, relative to max |C|)",
                 "independent library", 1e-6, measure)


def reproducible_check(name: str) -> Check:
    def measure() -> Measurement:
        fit = fa.refit_shipped_curve(name)
        scale = max(abs(c) for c in fit.library)
        diff = max(abs(a - b) for a, b in zip(fit.refit, fit.library, strict=True)) / scale
        return Measurement(diff, "", {"refit": list(fit.refit), "library": list(fit.library),
                                      "refit_r2": fit.r2})
    return Check(f"materials.{name}.reproducible",
                 f"fea's fit of {name}'s shipped curve, rerun with the library's settings, "
                 "reproduces the stored coefficients (library.json is up to date)",
                 "round trip", 1e-9, measure)


def drucker_check(name: str, stretch_min: float = 1 / 3, stretch_max: float = 3.0) -> Check:
    """Drucker stability: the energy's Hessian in log strains is positive on the isochoric
    plane, by finite differences on a grid of the three modes, and fea agrees."""
    def measure() -> Measurement:
        c = fa.refit_shipped_curve(name).library
        worst = np.inf
        for mode in _EXPONENT:
            for lam in np.geomspace(stretch_min, stretch_max, 41):
                worst = min(worst, _min_isochoric_stiffness(mode, float(lam), c))
        if not fa.drucker_stable(c, stretch_min, stretch_max):
            worst = min(worst, -1.0)  # fea's own verdict disagrees: fail
        return Measurement(float(worst / (2.0 * c[0])), f"stretch in [{stretch_min:.3g}, "
                           f"{stretch_max:g}], all three modes")
    return Check(f"materials.{name}.drucker",
                 f"Drucker stability of {name}'s fit: smallest eigenvalue of d2W/d(eps)^2 on "
                 "the isochoric plane (finite differences) over 2 C10, and fea's verdict",
                 "finite differences", 0.0, measure, compare=">=")


def _stretches(mode: str, lam: float) -> np.ndarray:
    if mode == "uniaxial":
        return np.array([lam, lam**-0.5, lam**-0.5])
    if mode == "equibiaxial":
        return np.array([lam, lam, lam**-2])
    return np.array([lam, 1.0, 1.0 / lam])


def _min_isochoric_stiffness(mode: str, lam: float, c: tuple[float, float, float]) -> float:
    def energy(eps: np.ndarray) -> float:
        x = float(np.sum(np.exp(2.0 * eps))) - 3.0
        return c[0] * x + c[1] * x**2 + c[2] * x**3

    e0, h = np.log(_stretches(mode, lam)), 1e-4
    hess = np.zeros((3, 3))
    eye = np.eye(3) * h
    for i in range(3):
        for j in range(3):
            hess[i, j] = (energy(e0 + eye[i] + eye[j]) - energy(e0 + eye[i] - eye[j])
                          - energy(e0 - eye[i] + eye[j]) + energy(e0 - eye[i] - eye[j])
                          ) / (4 * h * h)
    plane = np.array([[1, -1, 0], [1, 1, -2]], dtype=float).T
    plane /= np.linalg.norm(plane, axis=0)
    return float(np.linalg.eigvalsh(plane.T @ hess @ plane)[0])


def checks() -> list[Check]:
    """This group's catalogue: four checks per shipped curve."""
    out = []
    for name in fa.shipped_curves():
        out += [r2_check(name), least_squares_check(name), reproducible_check(name),
                drucker_check(name)]
    return out
