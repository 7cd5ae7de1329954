"""Elementwise math that works on NumPy arrays and CasADi symbols alike.

The model equations are written once, in terms of these functions and the arithmetic
operators, and evaluated either on NumPy arrays (one entry per frame) or on CasADi ``SX``/``MX``
expressions (for the trajectory optimization). This is what keeps the two paths identical.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

_SYMBOLIC = (ca.SX, ca.MX, ca.DM)


def is_symbolic(x) -> bool:
    """True if ``x`` is a CasADi expression."""
    return isinstance(x, _SYMBOLIC)


def sin(x):
    return ca.sin(x) if is_symbolic(x) else np.sin(x)


def cos(x):
    return ca.cos(x) if is_symbolic(x) else np.cos(x)


def sqrt(x):
    return ca.sqrt(x) if is_symbolic(x) else np.sqrt(x)


def tanh(x):
    return ca.tanh(x) if is_symbolic(x) else np.tanh(x)


def exp(x):
    return ca.exp(x) if is_symbolic(x) else np.exp(x)


def log(x):
    return ca.log(x) if is_symbolic(x) else np.log(x)


def power(x, e):
    return x**e if is_symbolic(x) else np.power(x, e)


def floor(x):
    return ca.floor(x) if is_symbolic(x) else np.floor(x)


def fmin(x, y):
    return ca.fmin(x, y) if (is_symbolic(x) or is_symbolic(y)) else np.minimum(x, y)


def fmax(x, y):
    return ca.fmax(x, y) if (is_symbolic(x) or is_symbolic(y)) else np.maximum(x, y)


def smooth_max0(x, eps):
    """Smooth approximation of ``max(0, x)``: ``(x + sqrt(x**2 + eps**2)) / 2``.

    Notes
    -----
    The error is largest at ``x = 0`` where it equals ``eps / 2``; it is always positive and
    decays as ``eps**2 / (4|x|)`` for ``|x| >> eps``. The function is C-infinity.
    """
    return 0.5 * (x + sqrt(x * x + eps * eps))


def smoothstep(x):
    """Quintic step ``6x^5 - 15x^4 + 10x^3`` clamped to [0, 1].

    C2 at both ends, so exact Hessians (IPOPT) stay continuous across them.
    """
    xc = fmin(fmax(x, 0.0), 1.0)
    return xc * xc * xc * (10.0 + xc * (6.0 * xc - 15.0))


#: Above this argument :func:`softplus` of an expression continues as ``x`` (their difference,
#: ``ln(1 + exp(-50))``, is 2e-22): keeps ``exp`` finite without a kink where it matters.
_SOFTPLUS_LINEAR_FROM = 50.0


def softplus(x):
    """``ln(1 + exp(x))``, without overflow.

    Notes
    -----
    NumPy: ``logaddexp(0, x)``. CasADi: ``ln(1 + exp(min(x, 50))) + max(x - 50, 0)``, whose first
    two derivatives are those of the exact function to double precision everywhere (a form with
    ``|x|`` would give CasADi's derivative of ``|x|`` at 0, a wrong second derivative there).
    """
    if is_symbolic(x):
        return ca.log1p(ca.exp(ca.fmin(x, _SOFTPLUS_LINEAR_FROM))) + ca.fmax(x - _SOFTPLUS_LINEAR_FROM, 0.0)
    return np.logaddexp(0.0, x)
