"""Input checks shared by the model's public functions (one place, one message style).

Every check raises ``ValueError`` naming the parameter, the first offending value and the
allowed range, before any real work is done.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _first_bad(values: NDArray[np.float64], bad: NDArray[np.bool_]) -> float:
    return float(values[bad].flat[0])


def as_float_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``value`` as a float64 array; every entry must be finite."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} = {value!r} is not allowed: must be numeric") from exc
    finite = np.isfinite(array)
    if not finite.all():
        raise ValueError(
            f"{name} = {_first_bad(array, ~finite)} is not allowed: must be a finite number"
        )
    return array


def positive(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Finite and > 0."""
    array = as_float_array(name, value)
    bad = array <= 0.0
    if bad.any():
        raise ValueError(f"{name} = {_first_bad(array, bad)} is not allowed: must be > 0")
    return array


def nonnegative(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Finite and >= 0."""
    array = as_float_array(name, value)
    bad = array < 0.0
    if bad.any():
        raise ValueError(f"{name} = {_first_bad(array, bad)} is not allowed: must be >= 0")
    return array


def in_range(
    name: str, value: ArrayLike, low: float, high: float, unit: str = "", high_open: bool = False
) -> NDArray[np.float64]:
    """Finite and inside ``[low, high]`` (or ``[low, high)`` with ``high_open``)."""
    array = as_float_array(name, value)
    bad = (array < low) | ((array >= high) if high_open else (array > high))
    if bad.any():
        closing = ")" if high_open else "]"
        raise ValueError(
            f"{name} = {_first_bad(array, bad):g} {unit}".rstrip()
            + f" is not allowed: must be in [{low:g}, {high:g}{closing} {unit}".rstrip()
        )
    return array


def triplets(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Finite array of shape (..., 3): one value per FAE group (1, 2, 3)."""
    array = as_float_array(name, value)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise ValueError(
            f"{name} with shape {array.shape} is not allowed: need shape (..., 3), "
            "one value per FAE group 1, 2, 3"
        )
    return array
