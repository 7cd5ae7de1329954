"""The paper's objective (Eq. 2): total time-averaged positive joint power.

Notes
-----
For joint ``i`` with power ``P_i(t) = tau_i(t) omega_i(t)`` over a cycle of duration ``T``,

    f = sum_i (1/T) integral_0^T max(0, P_i(t)) dt      [W]

Between samples the power is taken as linear, and the integral of its positive part is exact
for that interpolation: on a step ``[t_k, t_k+1]`` with end values ``a``, ``b``,
``dt (a + b) / 2`` if both are >= 0, ``0`` if both are <= 0, and ``dt max(a, b)^2 / (2 |b - a|)``
when the sign changes (the area of the positive triangle).
"""

from __future__ import annotations

import numpy as np


def positive_part_integral(time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Exact integral of ``max(0, v(t))`` for piecewise-linear ``v``.

    Parameters
    ----------
    time : ndarray, shape (frames,)
        Strictly increasing sample times, s.
    values : ndarray, shape (..., frames)
        Samples; the last axis is time.

    Returns
    -------
    ndarray, shape (...)
        Integral in units of ``values`` times seconds (J for powers in W).
    """
    dt = np.diff(time)
    a = values[..., :-1]
    b = values[..., 1:]
    pa = np.maximum(a, 0.0)
    pb = np.maximum(b, 0.0)
    same_sign = (a >= 0.0) == (b >= 0.0)
    span = np.abs(b - a)
    crossing = np.where(span > 0.0, np.maximum(pa, pb) ** 2 / (2.0 * np.where(span > 0.0, span, 1.0)), 0.0)
    area = np.where(same_sign, 0.5 * (pa + pb), crossing)
    return np.sum(area * dt, axis=-1)


def positive_power(time: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """Time-averaged positive power of each joint, W.

    Parameters
    ----------
    time : ndarray, shape (frames,)
        One full cycle, s (first sample at t = 0, last at t = T).
    powers : ndarray, shape (..., frames, joints)
        Joint powers, W.

    Returns
    -------
    ndarray, shape (..., joints)
        ``(1/T) integral max(0, P_i) dt`` per joint.
    """
    period = time[-1] - time[0]
    return positive_part_integral(time, np.moveaxis(powers, -1, -2)) / period


def total_positive_power(time: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """Paper Eq. 2: the sum over joints of :func:`positive_power`, W."""
    return positive_power(time, powers).sum(axis=-1)
