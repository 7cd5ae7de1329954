"""Muscle metabolic power in smooth, differentiable forms, for NumPy arrays and CasADi expressions.

Two models, per muscle, in W:

* **Bhargava et al. (2004)** (J Biomech 37:81-88), the default, in the smooth form of PredSim
  (KULeuvenNeuromechanics/PredSim ``CasadiFunctions/getMetabolicEnergySmooth2004all.m``, commit
  a50fb31d): activation, maintenance and shortening heat and the positive work of the contractile
  element, the switches between shortening and lengthening and the clamps (total rate >= 0, heat
  rate >= 1 W per kg of muscle) made smooth with ``tanh``.
* **Umberger (2010)** (J R Soc Interface 7:1329-1340; Umberger et al. 2003, Comput Methods Biomech
  Biomed Eng 6:99-111), as OpenSim's ``Umberger2010MuscleMetabolicsProbe`` computes it
  (opensim-core ``OpenSim/Simulation/Model/Umberger2010MuscleMetabolicsProbe.cpp``), its switches
  (excitation above activation, shortening or lengthening, fibre longer than optimal) and clamps
  (shortening heat of the slow fibres <= 100 W/kg, heat rate >= 1 W/kg) made smooth the same way.

The body's total adds a basal rate ``1.2 W/kg x body mass`` (OpenSim's probes and PredSim).
Fibre velocities are positive in lengthening. The smoothing steepness ``b`` (PredSim's
``tanh_b = 10``) acts on fibre velocities in m/s, heat rates in W/kg, and on ``e - a`` and
``l~ - 1`` (dimensionless).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core import backend as bk
from ...errors import InputError
from .dynamics import FiberForces, FiberState
from .parameters import MuscleParameters

#: Bhargava et al. (2004) heat-rate constants, W/kg: activation and maintenance of slow- and
#: fast-twitch fibres.
BHARGAVA_ACTIVATION = (40.0, 133.0)
BHARGAVA_MAINTENANCE = (74.0, 111.0)
#: Umberger (2010): aerobic scale factor, the slow-twitch shortening heat's cap (W/kg) and the ratio
#: of the fast fibres' maximal shortening velocity to the slow fibres'.
UMBERGER_AEROBIC_FACTOR = 1.5
UMBERGER_MAX_SHORTENING_RATE = 100.0
UMBERGER_FAST_TO_SLOW_VELOCITY = 2.5
#: Smallest heat rate per kg of muscle, W/kg (Umberger et al. 2003, p 104).
MIN_HEAT_RATE = 1.0


@dataclass(frozen=True)
class MetabolicPower:
    """One muscle's metabolic power, W (same type and shape as the inputs).

    Attributes
    ----------
    heat : total heat rate (activation, maintenance and shortening, after the clamps).
    work : mechanical work rate of the contractile element (positive work only).
    total : ``heat + work``.
    """

    heat: object
    work: object
    total: object


def _step(x, steepness: float):
    """Smooth step ``0.5 + 0.5 tanh(b x)``: about 0 for ``x << -1/b``, 1 for ``x >> 1/b``."""
    return 0.5 + 0.5 * bk.tanh(steepness * x)


def _at_least(x, floor: float, steepness: float):
    """Smooth ``max(x, floor)`` of PredSim's form: ``x + (floor - x) step(floor - x)``."""
    return x + (floor - x) * _step(floor - x, steepness)


def bhargava2004(p: MuscleParameters, excitation, activation, fiber: FiberState, forces: FiberForces,
                 smoothing: float) -> MetabolicPower:
    """Bhargava et al. (2004) metabolic power of one muscle, smooth form (PredSim).

    Notes
    -----
    With slow-twitch ratio ``r``, muscle mass ``m``, excitation ``e``:
    ``u_s = r sin(pi e / 2)``, ``u_f = (1 - r)(1 - cos(pi e / 2))``;
    activation heat ``A = m (40 u_s + 133 u_f)``; maintenance heat ``M = m l~ (74 u_s + 111 u_f)``;
    shortening heat ``S = -alpha v`` with ``alpha = 0.16 F_iso + 0.18 F`` when shortening and
    ``0.157 F`` when lengthening (``F_iso = a f_L F_max``, ``F`` the total fibre force);
    work ``W = -F_ce v`` when shortening (``F_ce`` active plus damping force), else 0.
    If ``A + M + S + W < 0``, ``S`` is lowered to make it 0; the heat ``A + M + S`` is at least
    ``1 W/kg x m``. Every switch is the smooth step of :func:`_step`.
    """
    b = smoothing
    r = p.slow_twitch_ratio
    m = p.mass
    slow = r * bk.sin(0.5 * math.pi * excitation)
    fast = (1.0 - r) * (1.0 - bk.cos(0.5 * math.pi * excitation))
    a_dot = m * (BHARGAVA_ACTIVATION[0] * slow + BHARGAVA_ACTIVATION[1] * fast)
    m_dot = m * fiber.normalized_fiber_length * (BHARGAVA_MAINTENANCE[0] * slow + BHARGAVA_MAINTENANCE[1] * fast)
    v = fiber.fiber_velocity
    total_force = forces.total
    isometric = activation * forces.active_force_length * p.max_isometric_force
    lengthening = _step(v, b)
    alpha = (1.0 - lengthening) * (0.16 * isometric + 0.18 * total_force) + lengthening * 0.157 * total_force
    s_dot = -alpha * v
    w_dot = -forces.contractile * v * (1.0 - lengthening)
    rate = a_dot + m_dot + s_dot + w_dot
    s_dot = s_dot - rate * _step(-rate, b)
    heat = _at_least((a_dot + m_dot + s_dot) / m, MIN_HEAT_RATE, b) * m
    return MetabolicPower(heat, w_dot, heat + w_dot)


def umberger2010(p: MuscleParameters, excitation, activation, fiber: FiberState, forces: FiberForces,
                 smoothing: float) -> MetabolicPower:
    """Umberger (2010) metabolic power of one muscle, smooth form of OpenSim's probe.

    Notes
    -----
    In W/kg, with ``S = 1.5``, ``v~ = v / l_opt`` (optimal lengths per second), ``V = v_max / l_opt``,
    ``alpha_s = 100 / (V / 2.5)``, ``alpha_f = 153 / V``,
    ``A = e`` if ``e > a`` else ``(e + a) / 2``:
    activation-maintenance heat ``S A^0.6 (128 (1 - r) + 25)``, times ``0.4 + 0.6 f_L`` if ``l~ > 1``;
    shortening heat ``S A^2 (r min(100, -alpha_s v~) - alpha_f v~ (1 - r))`` when shortening,
    ``S A 0.3 alpha_s v~`` when lengthening, times ``f_L`` if ``l~ > 1``;
    work ``-F_active v / m`` when shortening, else 0; heat at least 1 W/kg.
    """
    b = smoothing
    r = p.slow_twitch_ratio
    m = p.mass
    e, a = excitation, activation
    s_ea = _step(e - a, b)
    drive = s_ea * e + (1.0 - s_ea) * 0.5 * (e + a)
    longer = _step(fiber.normalized_fiber_length - 1.0, b)
    f_l = forces.active_force_length
    am_dot = UMBERGER_AEROBIC_FACTOR * bk.power(drive, 0.6) * (128.0 * (1.0 - r) + 25.0) * (
        (1.0 - longer) + longer * (0.4 + 0.6 * f_l))
    v_max = p.max_contraction_velocity / p.optimal_fiber_length
    alpha_slow = 100.0 / (v_max / UMBERGER_FAST_TO_SLOW_VELOCITY)
    alpha_fast = 153.0 / v_max
    v_norm = fiber.fiber_velocity / p.optimal_fiber_length
    slow_rate = -alpha_slow * v_norm
    slow_rate = slow_rate - (slow_rate - UMBERGER_MAX_SHORTENING_RATE) * _step(slow_rate - UMBERGER_MAX_SHORTENING_RATE, b)
    shortening = UMBERGER_AEROBIC_FACTOR * drive * drive * (r * slow_rate - alpha_fast * v_norm * (1.0 - r))
    lengthening_heat = UMBERGER_AEROBIC_FACTOR * drive * 0.3 * alpha_slow * v_norm
    lengthening = _step(fiber.fiber_velocity, b)
    s_dot = ((1.0 - lengthening) * shortening + lengthening * lengthening_heat) * ((1.0 - longer) + longer * f_l)
    w_dot = -forces.active * fiber.fiber_velocity * (1.0 - lengthening)
    heat = _at_least(am_dot + s_dot, MIN_HEAT_RATE, b) * m
    return MetabolicPower(heat, w_dot, heat + w_dot)


METABOLIC_FUNCTIONS = {"bhargava2004": bhargava2004, "umberger2010": umberger2010}


def basal_power(body_mass: float, coefficient: float = 1.2) -> float:
    """Basal metabolic power ``coefficient x body_mass``, W."""
    return coefficient * body_mass


def cost_of_transport(time, power, body_mass: float, distance: float) -> float:
    """Metabolic cost of transport, J/(kg m): the energy over ``time`` per body mass and distance.

    Parameters
    ----------
    time : array_like, shape (frames,)
        s, increasing.
    power : array_like, shape (frames,)
        Metabolic power, W (the body's total for the gross cost, without the basal rate for the net).
    body_mass : float
        kg.
    distance : float
        Distance walked over ``time``, m.

    Notes
    -----
    ``CoT = (integral of P dt) / (m d)``, the integral by the trapezoidal rule.
    """
    t = np.asarray(time, dtype=float)
    p = np.asarray(power, dtype=float)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.diff(t) > 0):
        raise InputError("time", f"array of shape {t.shape}", "at least 2 increasing times, s")
    if p.shape != t.shape or not np.all(np.isfinite(p)):
        raise InputError("power", f"array of shape {p.shape}", f"{len(t)} finite values, W, one per time")
    for name, value in (("body_mass", body_mass), ("distance", distance)):
        if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
            raise InputError(name, value, "a positive number (kg, m)")
    return float(np.trapezoid(p, t) / (body_mass * distance))
