"""Muscle-tendon dynamics of De Groote et al. (2016), for NumPy arrays and CasADi expressions alike.

De Groote F, Kinney AL, Rao AV, Fregly BJ (2016) Evaluation of direct collocation optimal control
problem formulations for solving the muscle redundancy problem. Ann Biomed Eng 44:2922-2936
(supplementary material: the curves and the activation dynamics).

The curves carry OpenSim's small corrections of the published constants (opensim-org/opensim-core
``OpenSim/Actuators/DeGrooteFregly2016Muscle.h``, commit 07984b6f), so that they pass through the
points that define the normalizations and so that this model and OpenSim's
DeGrooteFregly2016Muscle give the same numbers:

* active force-length: three Gaussian-like terms, ``b11`` adjusted so that ``f_L(1) = 1``;
* passive force-length: ``kPE = 4``, ``e0 = 0.6``, shifted to be zero at ``l = 0.2`` (the published
  form is zero at 1 and negative below);
* force-velocity: ``d1``, ``d4`` adjusted so that ``f_V(0) = 1`` and ``f_V(-1) = 0``;
* tendon: ``f_T = c1 exp(kT (l_T - c2)) - c3`` with ``c1 = 0.2``, ``c2 = 1``, ``c3 = 0.2``, so that
  ``f_T(1) = 0`` for every ``kT`` (the published ``c2 = 0.995``, ``c3 = 0.25`` are ``-0.012`` at
  slack length with ``kT = 35``, which PredSim compensates with a stiffness-dependent shift).

Every function is elementwise: the inputs may be NumPy arrays of any shape or CasADi ``SX``/``MX``
(rows and columns alike), parameters are floats of one muscle (:class:`MuscleParameters`).
Velocities are positive in lengthening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core import backend as bk
from .parameters import MuscleParameters

#: Active force-length curve: (b1, b2, b3, b4) of each Gaussian-like term.
ACTIVE_FORCE_LENGTH_TERMS = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0),
)
#: Passive force-length curve: exponential shape, strain at one maximal isometric force, and the
#: normalized fibre length where it is zero.
PASSIVE_SHAPE = 4.0
PASSIVE_STRAIN_AT_ONE = 0.6
MIN_NORMALIZED_FIBER_LENGTH = 0.2
MAX_NORMALIZED_FIBER_LENGTH = 1.8
#: Force-velocity curve constants.
FV_D1, FV_D2, FV_D3, FV_D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912
#: Tendon force-length curve constants.
TENDON_C1, TENDON_C2, TENDON_C3 = 0.2, 1.0, 0.2
#: Bounds of the normalized tendon force (OpenSim's DeGrooteFregly2016Muscle).
MIN_NORMALIZED_TENDON_FORCE, MAX_NORMALIZED_TENDON_FORCE = 0.0, 5.0

_PASSIVE_OFFSET = math.exp(PASSIVE_SHAPE * (MIN_NORMALIZED_FIBER_LENGTH - 1.0) / PASSIVE_STRAIN_AT_ONE)
_PASSIVE_DENOMINATOR = math.exp(PASSIVE_SHAPE) - _PASSIVE_OFFSET


def active_force_length(normalized_fiber_length):
    """Active force-length multiplier ``f_L(l)``.

    Notes
    -----
    ``f_L = sum_i b1i exp(-(l - b2i)^2 / (2 (b3i + b4i l)^2))``.
    """
    total = 0.0
    for b1, b2, b3, b4 in ACTIVE_FORCE_LENGTH_TERMS:
        width = b3 + b4 * normalized_fiber_length
        total = total + b1 * bk.exp(-0.5 * (normalized_fiber_length - b2) ** 2 / (width * width))
    return total


def passive_force_length(normalized_fiber_length):
    """Passive fibre force, in maximal isometric forces.

    Notes
    -----
    ``f_P = (exp(kPE (l - 1) / e0) - exp(kPE (0.2 - 1) / e0)) / (exp(kPE) - exp(kPE (0.2 - 1) / e0))``.
    """
    return (bk.exp(PASSIVE_SHAPE * (normalized_fiber_length - 1.0) / PASSIVE_STRAIN_AT_ONE)
            - _PASSIVE_OFFSET) / _PASSIVE_DENOMINATOR


def force_velocity(normalized_fiber_velocity):
    """Force-velocity multiplier ``f_V(v)``, ``v`` in maximal contraction velocities (shortening < 0).

    Notes
    -----
    ``f_V = d1 ln(d2 v + d3 + sqrt((d2 v + d3)^2 + 1)) + d4``.
    """
    x = FV_D2 * normalized_fiber_velocity + FV_D3
    return FV_D1 * bk.log(x + bk.sqrt(x * x + 1.0)) + FV_D4


def tendon_force_length(normalized_tendon_length, stiffness: float):
    """Tendon force in maximal isometric forces: ``c1 exp(kT (l_T - c2)) - c3``."""
    return TENDON_C1 * bk.exp(stiffness * (normalized_tendon_length - TENDON_C2)) - TENDON_C3


def tendon_length(normalized_tendon_force, stiffness: float):
    """Normalized tendon length of a normalized tendon force: ``ln((f_T + c3) / c1) / kT + c2``."""
    return bk.log((normalized_tendon_force + TENDON_C3) / TENDON_C1) / stiffness + TENDON_C2


@dataclass(frozen=True)
class FiberState:
    """Fibre and tendon kinematics of a unit (same type and shape as the inputs).

    Attributes
    ----------
    fiber_length : m.
    normalized_fiber_length : in optimal fibre lengths.
    fiber_velocity : m/s, positive in lengthening.
    normalized_fiber_velocity : in maximal contraction velocities.
    cos_pennation : cosine of the pennation angle.
    tendon_length : m.
    tendon_velocity : m/s.
    """

    fiber_length: object
    normalized_fiber_length: object
    fiber_velocity: object
    normalized_fiber_velocity: object
    cos_pennation: object
    tendon_length: object
    tendon_velocity: object


def fiber_state(p: MuscleParameters, length, velocity, tendon_force, tendon_force_rate) -> FiberState:
    """Fibre kinematics from the muscle-tendon length and velocity and the tendon force state.

    Parameters
    ----------
    p : MuscleParameters
    length, velocity : muscle-tendon length (m) and lengthening velocity (m/s).
    tendon_force, tendon_force_rate : normalized tendon force and its time derivative (1/s).

    Notes
    -----
    Tendon: ``l_T = l_s l~_T(f_T)`` and, differentiating the tendon law,
    ``v_T = l_s (df_T/dt) / (kT (f_T + c3))``. Fibre with a constant width
    ``w = l_opt sin(alpha_opt)``: ``l_M = sqrt((l_MT - l_T)^2 + w^2)``,
    ``cos(alpha) = (l_MT - l_T) / l_M`` and ``v_M = (v_MT - v_T) cos(alpha)``.
    """
    l_t = p.tendon_slack_length * tendon_length(tendon_force, p.tendon_stiffness)
    v_t = p.tendon_slack_length * tendon_force_rate / (p.tendon_stiffness * (tendon_force + TENDON_C3))
    along = length - l_t
    l_m = bk.sqrt(along * along + p.fiber_width ** 2)
    cos_alpha = along / l_m
    v_m = (velocity - v_t) * cos_alpha
    return FiberState(l_m, l_m / p.optimal_fiber_length, v_m, v_m / p.max_contraction_velocity, cos_alpha, l_t, v_t)


@dataclass(frozen=True)
class FiberForces:
    """Fibre forces of a unit, N (same type and shape as the inputs).

    Attributes
    ----------
    active : ``F_max a f_L f_V``.
    damping : ``F_max beta v~``.
    passive : ``F_max f_P``.
    active_force_length : the multiplier ``f_L``.
    """

    active: object
    damping: object
    passive: object
    active_force_length: object

    @property
    def contractile(self):
        """Active plus damping force (the contractile element of the metabolic models)."""
        return self.active + self.damping

    @property
    def total(self):
        return self.active + self.damping + self.passive


def fiber_forces(p: MuscleParameters, activation, fiber: FiberState, damping: float) -> FiberForces:
    """Forces along the fibre for ``activation`` and the fibre state."""
    f_l = active_force_length(fiber.normalized_fiber_length)
    active = p.max_isometric_force * activation * f_l * force_velocity(fiber.normalized_fiber_velocity)
    return FiberForces(active, p.max_isometric_force * damping * fiber.normalized_fiber_velocity,
                       p.max_isometric_force * passive_force_length(fiber.normalized_fiber_length), f_l)


def equilibrium_residual(p: MuscleParameters, fiber: FiberState, forces: FiberForces, tendon_force):
    """Hill equilibrium between tendon and fibre, in maximal isometric forces.

    Notes
    -----
    ``f_T - (a f_L(l~_M) f_V(v~_M) + f_P(l~_M) + beta v~_M) cos(alpha)``, zero when the tendon
    carries the fibre's force (De Groote et al. 2016, formulation with the normalized tendon force
    as state and its derivative as control).
    """
    return tendon_force - forces.total / p.max_isometric_force * fiber.cos_pennation


def activation_rate(excitation, activation, activation_time_constant: float, deactivation_time_constant: float,
                    smoothing: float):
    """First-order activation dynamics ``da/dt`` of De Groote et al. (2016), 1/s.

    Notes
    -----
    With ``z = 0.5 + 1.5 a`` and ``s = 0.5 + 0.5 tanh(b (e - a))``:
    ``da/dt = (s / (tau_a z) + (1 - s) z / tau_d) (e - a)``. Activating, the rate constant
    ``1 / (tau_a z)`` falls as activation rises; deactivating, ``z / tau_d`` rises with it.
    """
    z = 0.5 + 1.5 * activation
    s = 0.5 + 0.5 * bk.tanh(smoothing * (excitation - activation))
    return (s / (activation_time_constant * z) + (1.0 - s) * z / deactivation_time_constant) * (excitation - activation)


def equilibrium_tendon_force(p: MuscleParameters, length, velocity, activation, damping: float) -> np.ndarray:
    """Normalized tendon force satisfying the Hill equilibrium with ``df_T/dt = 0`` (NumPy).

    The whole muscle-tendon velocity goes to the fibre (the initial state OpenSim's
    ``computeInitialFiberEquilibrium`` also finds). Arrays broadcast together.

    Notes
    -----
    Bisection on [0, 5] (60 halvings) of :func:`equilibrium_residual`, which increases with the
    tendon force on and short of the ascending limb of the force-length curve; where it has no
    sign change on [0, 5], the end with the smaller residual is returned.
    """
    length, velocity, activation = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in
                                                         (length, velocity, activation)))

    def residual(force):
        fiber = fiber_state(p, length, velocity, force, 0.0)
        return equilibrium_residual(p, fiber, fiber_forces(p, activation, fiber, damping), force)

    lo = np.full(length.shape, MIN_NORMALIZED_TENDON_FORCE)
    hi = np.full(length.shape, MAX_NORMALIZED_TENDON_FORCE)
    r_lo, r_hi = residual(lo), residual(hi)
    bracket = (r_lo <= 0.0) & (r_hi >= 0.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        up = residual(mid) < 0.0
        lo = np.where(bracket & up, mid, lo)
        hi = np.where(bracket & ~up, mid, hi)
    return np.where(bracket, 0.5 * (lo + hi), np.where(np.abs(r_lo) <= np.abs(r_hi), lo, hi))
