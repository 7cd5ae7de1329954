"""The checks of scalar inputs every layer uses: each raises a one-line
:class:`~walkassist.errors.InputError` naming the field, the value and what is allowed."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError


def is_real(value) -> bool:
    """Whether ``value`` is a real number (a Python or NumPy int or float, not a bool)."""
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


def finite_number(field: str, value, low: float = -math.inf, high: float = math.inf, allowed: str | None = None, *,
                  open_low: bool = False) -> float:
    """``value`` as a float if it is a finite real number in ``[low, high]`` (``(low, high]`` with
    ``open_low``), else :class:`InputError` naming ``field`` with ``allowed`` (default: the interval)."""
    ok = is_real(value) and math.isfinite(value) and (low < value if open_low else low <= value) and value <= high
    if not ok:
        if allowed is None:
            allowed = f"a finite number in {'(' if open_low else '['}{low}, {high}]"
        raise InputError(field, value, allowed)
    return float(value)


def validate_scalar(field: str, value, low: float = -math.inf, high: float = math.inf, unit: str = "") -> float:
    """A finite real number within [low, high], else :class:`InputError` naming ``field``."""
    return finite_number(field, value, low, high, f"a finite number in [{low}, {high}]{unit}")


def check_integer(field: str, value, low: int, high: int | None = None) -> None:
    """Raise :class:`InputError` naming ``field`` unless ``value`` is an integer (not a bool) in
    ``low``-``high`` (``high`` None: no upper bound)."""
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low
            or (high is not None and value > high)):
        raise InputError(field, value, f"an integer >= {low}" if high is None else f"an integer in {low}-{high}")


def check_flag(field: str, value) -> None:
    """Raise :class:`InputError` naming ``field`` unless ``value`` is True or False."""
    if not isinstance(value, bool):
        raise InputError(field, value, "True or False")
