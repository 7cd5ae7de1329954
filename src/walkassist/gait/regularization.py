"""Prediction's settings and regularization terms, shared by prediction (:mod:`.predict`) and
tracking (:mod:`.track`).

The terms and the reason for each are in the Notes of :mod:`.predict`; their weights are the
fields of :class:`PredictSettings`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import InputError
from ..model import COORDINATE_NAMES
from .collocation import CollocationSettings, HalfCycleProblem
from .result import Gait

#: Speeds users may ask for, m/s.
SPEED_RANGE_M_S = (0.7, 1.8)


@dataclass(frozen=True)
class PredictSettings:
    """Settings of gait prediction.

    Attributes
    ----------
    collocation : CollocationSettings
        Mesh, bounds and IPOPT options.
    effort_weight : float
        ``w_tau``: weight of the mean squared joint moment, in units of ``0.1 m g`` (N m).
    acceleration_weight : float
        ``w_a``: weight of the mean squared joint acceleration, in units of 50 rad/s^2.
    torque_rate_weight : float
        ``w_r``: weight of the mean squared rate of change of the joint moments, in units of
        ``0.1 m g`` per 0.1 s.
    tracking_weight : float
        ``w_q``: weight of the normative-kinematics prior: the mean squared deviation (rad^2) of
        the leg joint angles and the pelvis tilt from the normative curves at the same phase of
        the cycle, plus the
        mean squared ground angle of trunk and head (upright posture). 0 = pure prediction.
    load_rate_weight : float
        ``w_F``: weight of the mean squared rate of change of each contact point's vertical
        force, in units of body weight per 0.1 s (penalizes impact transients).
    support_rate_weight : float
        ``w_S``: weight of the mean squared rate of change of the total vertical ground reaction
        force of both feet, in units of body weight per 0.1 s (the vertical jerk of the centre of
        mass; smooths the weight transfer between the legs).
    midpoint_weight : float
        ``w_m``: weight of the mean squared pelvis residuals at the interval midpoints of the
        collocated spline, in body weights (forces) and body weight times height (moment).
    prior_pelvis_offset_deg : float
        Added to the prior's pelvis tilt curve and subtracted from its hip flexion curves, deg
        (-30 to 30): the thighs' ground angles of the prior are kept, the pelvis (and with it the
        lumbar joint on the hip-lumbar axis) is rotated; positive = posterior. 0 = Bovi's tilt.
    trunk_lean_deg : float
        Ground angle of the trunk that the upright-posture term of the prior aims at, deg (-20 to
        20; positive = backward lean). 0 = upright. The head's target stays level.
    prior_ankle_zero : str
        Zero of the prior's ankle curve: ``"initial_contact"`` (Bovi's dorsiflexion re-zeroed at
        initial contact) or ``"foot_flat"`` (shifted so that the prior's foot ground angle, pelvis
        tilt + hip + knee + ankle, averages 0, the sole level, over 10-30 % of the cycle).
    """

    collocation: CollocationSettings = field(default_factory=CollocationSettings)
    effort_weight: float = 0.1
    acceleration_weight: float = 1e-3
    torque_rate_weight: float = 0.01
    tracking_weight: float = 1000.0
    load_rate_weight: float = 1.0
    support_rate_weight: float = 10.0
    midpoint_weight: float = 100.0
    prior_pelvis_offset_deg: float = 0.0
    trunk_lean_deg: float = 0.0
    prior_ankle_zero: str = "initial_contact"

    def __post_init__(self):
        if not isinstance(self.collocation, CollocationSettings):
            raise InputError("settings.collocation", self.collocation, "a walkassist.gait.CollocationSettings")
        for name in ("effort_weight", "acceleration_weight", "torque_rate_weight", "tracking_weight",
                     "load_rate_weight", "support_rate_weight", "midpoint_weight"):
            check_weight(name, getattr(self, name))
        for name, limit in (("prior_pelvis_offset_deg", 30.0), ("trunk_lean_deg", 20.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and abs(value) <= limit):
                raise InputError(f"settings.{name}", value, f"a number in -{limit:g} to {limit:g} deg")
        if self.prior_ankle_zero not in PRIOR_ANKLE_ZEROS:
            raise InputError("settings.prior_ankle_zero", self.prior_ankle_zero, f"one of {PRIOR_ANKLE_ZEROS}")


#: The prior's options and their defaults (recorded in ``Gait.solver["settings"]`` when not default).
PRIOR_OPTION_DEFAULTS = {"prior_pelvis_offset_deg": 0.0, "trunk_lean_deg": 0.0, "prior_ankle_zero": "initial_contact"}
#: Zeros of the prior's ankle curve (:attr:`PredictSettings.prior_ankle_zero`).
PRIOR_ANKLE_ZEROS = ("initial_contact", "foot_flat")
#: Phases (fractions of the cycle) over which the foot is flat for ``prior_ankle_zero = "foot_flat"``.
FOOT_FLAT_PHASE = (0.10, 0.30)


def check_weight(name: str, value) -> None:
    """Validate an objective weight (a finite number >= 0) named ``settings.<name>`` in errors."""
    if isinstance(value, bool) or not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
        raise InputError(f"settings.{name}", value, "a finite number >= 0")


def check_speed(speed) -> float:
    """Validate a walking speed (m/s) against :data:`SPEED_RANGE_M_S`."""
    low, high = SPEED_RANGE_M_S
    if isinstance(speed, bool) or not isinstance(speed, (int, float, np.floating)) or not (low <= speed <= high):
        raise InputError("speed", speed, f"a walking speed in {low}-{high} m/s")
    return float(speed)


def distinct_speeds(speeds) -> list[float]:
    """Validate walking speeds (m/s, :func:`check_speed` each): at least one, each once."""
    speeds = [check_speed(v) for v in speeds]
    if not speeds or len(set(speeds)) != len(speeds):
        raise InputError("speeds", speeds, "at least one speed, each once")
    return speeds


def gait_per_speed(field: str, gaits, speeds) -> dict:
    """``gaits`` (a mapping of speed, m/s, to Gait) keyed by float speed, checked to hold a Gait
    for every one of ``speeds``; ``field`` names the argument in the error."""
    gaits = {float(v): g for v, g in dict(gaits).items()}
    for v in speeds:
        if not isinstance(gaits.get(v), Gait):
            raise InputError(field, sorted(gaits), f"a Gait for every speed ({v:g} m/s missing)")
    return gaits


def regularization_terms(problem: HalfCycleProblem, settings: PredictSettings):
    """The regularization terms of the module Notes other than the prior (dimensionless)."""
    model = problem.model
    joints = list(model.joint_columns)
    effort = problem.trapezoid_mean(ca.sum1((problem.tau[joints, :] / (0.1 * model.mass * model.gravity)) ** 2))
    acceleration = problem.trapezoid_mean(ca.sum1((problem.a[3:, :] / 50.0) ** 2))
    terms = settings.effort_weight * effort + settings.acceleration_weight * acceleration
    if settings.torque_rate_weight > 0:
        h = problem.half / problem.settings.nodes
        rate = (problem.tau[joints, 1:] - problem.tau[joints, :-1]) / (h * model.mass * model.gravity)
        terms = terms + settings.torque_rate_weight * ca.sum2(ca.sum1(rate**2)) / problem.settings.nodes
    if settings.load_rate_weight > 0:
        h = problem.half / problem.settings.nodes
        vertical = problem.grf[1::2, :]
        rate = (vertical[:, 1:] - vertical[:, :-1]) / (h * 10.0 * model.mass * model.gravity)
        terms = terms + settings.load_rate_weight * ca.sum2(ca.sum1(rate**2)) / problem.settings.nodes
    if settings.support_rate_weight > 0:
        h = problem.half / problem.settings.nodes
        support = ca.sum1(problem.grf[1::2, :])
        rate = (support[:, 1:] - support[:, :-1]) / (h * 10.0 * model.mass * model.gravity)
        terms = terms + settings.support_rate_weight * ca.sum2(rate**2) / problem.settings.nodes
    if settings.midpoint_weight > 0:
        residual = problem.midpoint_pelvis_residuals()
        terms = terms + settings.midpoint_weight * ca.sum2(ca.sum1(residual**2)) / problem.settings.nodes
    return terms


def upright_posture(problem: HalfCycleProblem, *, trunk: bool = True, head: bool = True, lean: float = 0.0):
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
