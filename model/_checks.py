"""The model's one validation idiom: an :class:`Interval` and checks built on it.

The core's array checks and the flag spec (:mod:`model.spec`) both state an allowed range as
an ``Interval``, so a range is defined once and its message reads the same everywhere. Every
check raises ``ValueError`` naming the parameter, the first offending value and the allowed
range, before any real work is done.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray


class Interval(NamedTuple):
    """An allowed range ``[low, high]`` (either end open or absent), with its unit."""

    low: float | None = None
    high: float | None = None
    unit: str = ""
    low_open: bool = False
    high_open: bool = False

    def text(self) -> str:
        """``[0.001, 10000] mm``, ``[0, 90) deg``, ``(-inf, inf)``."""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        left = "(" if self.low_open or self.low is None else "["
        right = ")" if self.high_open or self.high is None else "]"
        return f"{left}{lo}, {hi}{right} {self.unit}".rstrip()

    def outside(self, values: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Where ``values`` (finite) leave the interval."""
        bad = np.zeros(np.shape(values), dtype=bool)
        if self.low is not None:
            bad |= (values <= self.low) if self.low_open else (values < self.low)
        if self.high is not None:
            bad |= (values >= self.high) if self.high_open else (values > self.high)
        return bad

    def scalar(self, value: float) -> float:
        """``value`` if finite and inside, else ``ValueError("must be finite, in ...")``."""
        if not (math.isfinite(value) and not self.outside(np.asarray(value))):
            raise ValueError(f"must be finite, in {self.text()}")
        return value

    def scaled(self, factor: float, unit: str) -> Interval:
        """The same interval in another unit (``factor`` > 0 per unit of this one)."""
        return Interval(None if self.low is None else self.low * factor,
                        None if self.high is None else self.high * factor,
                        unit, self.low_open, self.high_open)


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


def within(name: str, value: ArrayLike, interval: Interval) -> NDArray[np.float64]:
    """Finite and inside ``interval``."""
    array = as_float_array(name, value)
    bad = interval.outside(array)
    if bad.any():
        unit = f" {interval.unit}" if interval.unit else ""
        raise ValueError(
            f"{name} = {_first_bad(array, bad):g}{unit} is not allowed: must be in "
            f"{interval.text()}"
        )
    return array


def in_range(
    name: str, value: ArrayLike, low: float, high: float, unit: str = "", high_open: bool = False
) -> NDArray[np.float64]:
    """Finite and inside ``[low, high]`` (or ``[low, high)`` with ``high_open``)."""
    return within(name, value, Interval(low, high, unit, high_open=high_open))


def triplets(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Finite array of shape (..., 3): one value per FAE group (1, 2, 3)."""
    array = as_float_array(name, value)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise ValueError(
            f"{name} with shape {array.shape} is not allowed: need shape (..., 3), "
            "one value per FAE group 1, 2, 3"
        )
    return array
