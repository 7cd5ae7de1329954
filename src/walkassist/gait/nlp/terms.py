"""The terms of a gait NLP's objective, each a small object with its weight and its expression.

A gait objective is ``J = main + sum_t w_t c_t``: the main term (paper Eq. 2 for prediction, the
tracking error for tracking) plus the regularization terms below, each dimensionless and per unit
body mass so that the weights do not depend on body size. A problem's objective is built by
:func:`regularization` from a sequence of terms (:meth:`walkassist.gait.PredictSettings.terms`), so
a new term (a metabolic cost, an activation term of a muscle actuation) is one more class here and
one more weight in the settings; the transcription (:mod:`.collocation`) is not touched.

Notes
-----
With ``h = T / (2 N)`` the node spacing, ``m`` the body mass, ``g`` gravity and ``H`` the height:

==================  ===============  =================================================================
term                weight field     expression
==================  ===============  =================================================================
:class:`PositivePower`  (main)       ``f / m``, paper Eq. 2 in W/kg with the exact slacks
:class:`Effort`     effort_weight    ``mean_k sum_j (tau_kj / (0.1 m g))^2``
:class:`Acceleration`  acceleration_weight  ``mean_k sum_j (a_kj / 50 s^-2)^2`` (the 8 joint rows)
:class:`TorqueRate`  torque_rate_weight  ``sum_k sum_j ((tau_k+1,j - tau_kj) / (h m g))^2 / N``
:class:`LoadRate`   load_rate_weight  ``sum_k sum_c ((F_k+1,c - F_kc) / (10 h m g))^2 / N`` per contact point
:class:`SupportRate`  support_rate_weight  ``sum_k ((F_k+1 - F_k) / (10 h m g))^2 / N``, total vertical GRF
:class:`MidpointResiduals`  midpoint_weight  ``sum_k |R_k+1/2|^2 / N``, pelvis residuals between nodes
                                     in body weights and body weight x height
:class:`KinematicPrior`  tracking_weight  ``mean_k sum_j (q_kj - r_j(phi_k))^2 + mean_k (theta_trunk^2
                                     + theta_head^2)``: the normative angles and an upright posture
==================  ===============  =================================================================

With a muscle-driven body (:mod:`.muscles`), the main term may be :class:`MetabolicCost`
(metabolic energy per distance, J/(kg m)), and two more terms enter:

==================  ===============  =================================================================
:class:`ActivationCubed`  activation_weight  ``mean_k mean_m a_km^3``
:class:`MuscleRates`  muscle_rate_weight  ``mean_k mean_m ((da_km/dt)^2 + (df_km/dt)^2) / (100 s^-1)^2``
==================  ===============  =================================================================

and :class:`Effort` counts only the joints that keep ideal torques (lumbar, neck).

``mean_k`` is the trapezoidal mean over the half cycle's nodes. Effort and acceleration are
always part of the objective (a zero weight leaves a zero term); the others only with a positive
weight. The reasons for each term and the measurements behind the weights are in docs/gait.md,
"Objective of prediction".
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import casadi as ca
import numpy as np

from ...core.checks import finite_number
from ...errors import InputError
from ...model import COORDINATE_NAMES


def check_weight(name: str, value) -> None:
    """Validate an objective weight (a finite number >= 0) named ``settings.<name>`` in errors."""
    finite_number(f"settings.{name}", value, 0.0, allowed="a finite number >= 0")


class CostTerm(ABC):
    """One weighted term of a gait objective.

    Parameters
    ----------
    weight : float
        ``w >= 0``, dimensionless (the expression is dimensionless).

    Attributes
    ----------
    key : str
        The name of the weight in the settings and in ``Gait.solver["settings"]``.
    always : bool
        Part of the objective even at zero weight.
    """

    key: ClassVar[str]
    always: ClassVar[bool] = False

    def __init__(self, weight: float):
        check_weight(self.key, weight)
        self.weight = weight

    @property
    def included(self) -> bool:
        """Whether the term enters the objective."""
        return self.always or self.weight > 0

    @abstractmethod
    def weighted(self, problem) -> ca.SX:
        """``w c`` on ``problem`` (a :class:`~.collocation.HalfCycleProblem`), a scalar expression."""

    def residuals(self, problem) -> ca.SX | None:
        """For a sum of squares ``w c = r' r``: the column of weighted residuals ``r`` (the form
        a Gauss-Newton Hessian takes); None for another term."""
        return None


def _at_nodes(problem, weight: float, values: ca.SX) -> ca.SX:
    """The weighted residuals of ``weight mean_k sum_j values_kj^2`` (trapezoidal mean over the
    nodes): ``sqrt(weight w_k / N) values_kj``, one column."""
    trapezoid = np.ones(problem.n_nodes)
    trapezoid[0] = trapezoid[-1] = 0.5
    scale = ca.DM(np.sqrt(weight * trapezoid / problem.settings.nodes)).T
    return ca.vec(ca.times(values, ca.repmat(scale, values.shape[0], 1)))


def _rate_spacing(problem):
    """The node spacing ``h = T / (2 N)`` of ``problem``, s (an expression of the half period)."""
    return problem.half / problem.settings.nodes


class Effort(CostTerm):
    """Mean squared joint moment in units of ``0.1 m g`` (N m), over the joints the actuation
    drives with ideal torques (all of them; lumbar and neck with muscles)."""

    key = "effort_weight"
    always = True

    def weighted(self, problem):
        model = problem.model
        joints = [model.coordinate_names.index(n) for n in problem.actuation.torque_joints(model)]
        effort = problem.trapezoid_mean(ca.sum1((problem.tau[joints, :] / (0.1 * model.mass * model.gravity)) ** 2))
        return self.weight * effort

    def residuals(self, problem):
        model = problem.model
        joints = [model.coordinate_names.index(n) for n in problem.actuation.torque_joints(model)]
        return _at_nodes(problem, self.weight, problem.tau[joints, :] / (0.1 * model.mass * model.gravity))


class Acceleration(CostTerm):
    """Mean squared joint acceleration in units of 50 rad/s^2."""

    key = "acceleration_weight"
    always = True

    def weighted(self, problem):
        return self.weight * problem.trapezoid_mean(ca.sum1((problem.a[3:, :] / 50.0) ** 2))

    def residuals(self, problem):
        return _at_nodes(problem, self.weight, problem.a[3:, :] / 50.0)


class TorqueRate(CostTerm):
    """Mean squared rate of change of the joint moments, in units of ``m g`` per second (Doke & Kuo
    2007: removes bang-bang moments)."""

    key = "torque_rate_weight"

    def weighted(self, problem):
        model = problem.model
        joints = list(model.joint_columns)
        rate = (problem.tau[joints, 1:] - problem.tau[joints, :-1]) / (_rate_spacing(problem) * model.mass * model.gravity)
        return self.weight * ca.sum2(ca.sum1(rate**2)) / problem.settings.nodes

    def residuals(self, problem):
        model = problem.model
        joints = list(model.joint_columns)
        rate = (problem.tau[joints, 1:] - problem.tau[joints, :-1]) / (_rate_spacing(problem) * model.mass * model.gravity)
        return np.sqrt(self.weight / problem.settings.nodes) * ca.vec(rate)


class LoadRate(CostTerm):
    """Mean squared rate of change of each contact point's vertical force, in units of ten body
    weights per second (impact transients)."""

    key = "load_rate_weight"

    def weighted(self, problem):
        model = problem.model
        vertical = problem.grf[1::2, :]
        rate = (vertical[:, 1:] - vertical[:, :-1]) / (_rate_spacing(problem) * 10.0 * model.mass * model.gravity)
        return self.weight * ca.sum2(ca.sum1(rate**2)) / problem.settings.nodes

    def residuals(self, problem):
        model = problem.model
        vertical = problem.grf[1::2, :]
        rate = (vertical[:, 1:] - vertical[:, :-1]) / (_rate_spacing(problem) * 10.0 * model.mass * model.gravity)
        return np.sqrt(self.weight / problem.settings.nodes) * ca.vec(rate)


class SupportRate(CostTerm):
    """Mean squared rate of change of the total vertical ground reaction force of both feet, in
    units of ten body weights per second (the vertical jerk of the centre of mass)."""

    key = "support_rate_weight"

    def weighted(self, problem):
        model = problem.model
        support = ca.sum1(problem.grf[1::2, :])
        rate = (support[:, 1:] - support[:, :-1]) / (_rate_spacing(problem) * 10.0 * model.mass * model.gravity)
        return self.weight * ca.sum2(rate**2) / problem.settings.nodes

    def residuals(self, problem):
        model = problem.model
        support = ca.sum1(problem.grf[1::2, :])
        rate = (support[:, 1:] - support[:, :-1]) / (_rate_spacing(problem) * 10.0 * model.mass * model.gravity)
        return np.sqrt(self.weight / problem.settings.nodes) * ca.vec(rate)


class MidpointResiduals(CostTerm):
    """Mean squared pelvis residuals of the collocated spline at the interval midpoints, in body
    weights (forces) and body weight times height (moment)."""

    key = "midpoint_weight"

    def weighted(self, problem):
        residual = problem.midpoint_pelvis_residuals()
        return self.weight * ca.sum2(ca.sum1(residual**2)) / problem.settings.nodes

    def residuals(self, problem):
        return np.sqrt(self.weight / problem.settings.nodes) * ca.vec(problem.midpoint_pelvis_residuals())


class KinematicPrior(CostTerm):
    """The normative-kinematics prior: the mean squared deviation (rad^2) of the coordinates
    ``coordinates`` from curves given as the NLP parameter ``"prior"`` at every solve, plus the
    mean squared ground angle of trunk and head (upright posture, level gaze).

    Parameters
    ----------
    weight : float
    coordinates : tuple of str
        The coordinates of the prior's curves (none: no prior; the term is then left out).
    trunk_lean : float
        Target ground angle of the trunk, rad (positive = backward); 0 = upright.
    """

    key = "tracking_weight"

    def __init__(self, weight: float, coordinates: tuple = (), trunk_lean: float = 0.0):
        super().__init__(weight)
        self.coordinates = tuple(coordinates)
        self.trunk_lean = trunk_lean

    @property
    def included(self) -> bool:
        return self.weight > 0 and bool(self.coordinates)

    def weighted(self, problem):
        deviation = problem.reference_deviation(self.coordinates, "prior")
        posture = upright_posture(problem, lean=self.trunk_lean)
        return self.weight * (deviation + posture)


def regularization(problem, terms) -> ca.SX:
    """The sum of the included ``terms``' weighted expressions on ``problem``, in order."""
    total = None
    for term in terms:
        if term.included:
            value = term.weighted(problem)
            total = value if total is None else total + value
    return ca.SX(0.0) if total is None else total


def least_squares_parts(problem, terms) -> tuple[ca.SX, ca.SX]:
    """``(exact, residuals)`` of the included ``terms``: the sum of the terms that are no sum of
    squares, and one column of the others' weighted residuals, so that ``regularization = exact +
    r' r`` (:meth:`~.collocation.CollocationNLP.least_squares_objective`)."""
    exact, parts = ca.SX(0.0), []
    for term in terms:
        if not term.included:
            continue
        residuals = term.residuals(problem)
        if residuals is None:
            exact = exact + term.weighted(problem)
        else:
            parts.append(residuals)
    return exact, ca.vertcat(*parts) if parts else ca.SX(0, 1)


def weights_record(terms) -> dict:
    """``{term.key: term.weight}`` of ``terms``, for ``Gait.solver["settings"]``."""
    return {term.key: term.weight for term in terms}


class PositivePower:
    """Paper Eq. 2 per unit body mass (W/kg), the main term of prediction, posed exactly with
    slacks (:meth:`~.collocation.HalfCycleProblem.positive_power`)."""

    def expression(self, problem) -> ca.SX:
        return problem.positive_power() / problem.model.mass


def _muscle_expressions(problem, what: str):
    expressions = getattr(problem.actuation, "expressions", None)
    if expressions is None:
        raise InputError("settings.objective" if what == "metabolic" else f"settings.{what}", what,
                         "a muscle-driven body (HumanModel(actuation='muscles')) for this term")
    return expressions


class ActivationCubed(CostTerm):
    """Mean over the half cycle and the units of the cubed muscle activations (Falisse et al.
    2019: activations cubed spread the load over the synergists, as the metabolic cost alone does
    not at low activation)."""

    key = "activation_weight"

    def weighted(self, problem):
        a = _muscle_expressions(problem, self.key).activation
        return self.weight * problem.trapezoid_mean(ca.sum1(a**3) / a.shape[0])


class MuscleRates(CostTerm):
    """Mean over the half cycle and the units of the squared activation and tendon-force rates, in
    units of 100 1/s (PredSim's small ``slack_ctrl`` term on the same two controls)."""

    key = "muscle_rate_weight"

    def weighted(self, problem):
        m = _muscle_expressions(problem, self.key)
        rates = (m.activation_rate / 100.0) ** 2 + (m.tendon_force_rate / 100.0) ** 2
        return self.weight * problem.trapezoid_mean(ca.sum1(rates) / rates.shape[0])


class MetabolicCost:
    """Metabolic energy per distance per unit body mass, J/(kg m) (the gross cost of transport,
    basal rate included), the main term of the metabolic objective; with ``exponent > 1`` each
    unit's power enters raised to it, as in PredSim's objective (``S.weights.E_exp = 2``, Falisse
    et al. 2019, J R Soc Interface 16:20190402).

    Parameters
    ----------
    exponent : int
        ``p``: 1, 2 or 3 (whole, so that the term stays defined where an iterate's smoothed
        power dips below zero); 1 is the cost of transport itself; above 1 a unit's power counts
        the more, the more it exceeds the even share ``P_ref``, so peaks in time and across units
        cost more.

    Notes
    -----
    ``J = (1/(m v)) (P_basal + (1/N) sum_{k<N} sum_u P_ref (P_uk / P_ref)^p)`` with ``P_ref =
    m P_walk / n_units``, ``P_walk`` = :data:`REFERENCE_NET_POWER` (W/kg, the net metabolic power of
    walking at about 1.3 m/s), so that ``J`` is the cost of transport for ``p = 1`` or whenever
    every unit spends the even share. By symmetry the last node's power is the first's, so the
    trapezoidal mean over the half cycle is the plain mean over nodes ``0..N-1``, and over a full
    cycle it is the same; the distance per time is the speed ``v``.
    """

    def __init__(self, exponent: int = 1):
        self.exponent = check_metabolic_exponent(exponent, "exponent")

    def expression(self, problem) -> ca.SX:
        m = _muscle_expressions(problem, "metabolic")
        power = m.metabolic_power
        if self.exponent != 1:
            reference = problem.model.mass * REFERENCE_NET_POWER / power.shape[0]
            power = reference * (power / reference) ** self.exponent
        mean = m.basal_power + ca.sum2(ca.sum1(power)) / power.shape[1]
        return mean / (problem.model.mass * problem.speed_parameter)


#: ``P_walk`` of :class:`MetabolicCost`: the net metabolic power of walking at about 1.3 m/s, W/kg
#: (Ralston 1958's relation, 4.27 W/kg gross, less the basal 1.2 W/kg).
REFERENCE_NET_POWER = 3.0
#: Allowed exponents of :class:`MetabolicCost` (PredSim's default is 2).
METABOLIC_EXPONENTS = (1, 2, 3)


def check_metabolic_exponent(value, field: str) -> int:
    """``value`` as the metabolic cost's exponent, or :class:`InputError` naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value not in METABOLIC_EXPONENTS:
        raise InputError(field, value, "1, 2 or 3 (1 = the cost of transport)")
    return int(value)


def upright_posture(problem, *, trunk: bool = True, head: bool = True, lean: float = 0.0):
    """Mean squared ground angle of the trunk and/or the head, rad^2 (0 = upright, level gaze).

    The positive-power objective hardly depends on the static posture of the upper body, so
    without this term trunk lean and head pitch are left undetermined (several optima).

    Parameters
    ----------
    problem : HalfCycleProblem
    trunk, head : bool
        Which ground angles enter the mean (at least one).
    lean : float
        Target ground angle of the trunk, rad (positive = backward); 0 = upright.
    """
    trunk_body = problem.model.body("trunk")
    head_body = problem.model.body("head")
    tilt = problem.q[COORDINATE_NAMES.index("pelvis_tilt"), :]
    trunk_angle = tilt + trunk_body.axis_sign * problem.q[trunk_body.coordinate, :]
    head_angle = trunk_angle + head_body.axis_sign * problem.q[head_body.coordinate, :]
    trunk_error = trunk_angle - lean if lean else trunk_angle
    squares = [angle**2 for angle, keep in ((trunk_error, trunk), (head_angle, head)) if keep]
    return problem.trapezoid_mean(sum(squares))
