"""Prediction's settings (the weights of its cost terms, :mod:`walkassist.gait.nlp.terms`) and
the checks of walking speeds shared by every gait problem.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...device.objective import Objective
from ...errors import InputError
from ..nlp.collocation import CollocationSettings
from ..nlp.terms import (
    Acceleration,
    ActivationCubed,
    Effort,
    KinematicPrior,
    LoadRate,
    MidpointResiduals,
    MuscleRates,
    SupportRate,
    TorqueRate,
    check_metabolic_exponent,
)

#: The objectives of prediction: paper Eq. 2 (total positive joint power of the net joint
#: moments, any body) and the metabolic energy per distance (a muscle-driven body).
OBJECTIVES = ("eq2", "metabolic")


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
    objective : str
        The human's cost, the main term: ``"eq2"`` (paper Eq. 2 in W/kg, the net joint moments'
        positive power; any body) or ``"metabolic"`` (metabolic energy per distance, J/(kg m); a
        muscle-driven body, ``HumanModel(actuation="muscles")``).
    design_objective : Objective
        A device design objective (:mod:`walkassist.device.objective`) in place of the main term:
        paper Eq. 2 by default (the main term is then ``objective``'s); another design objective
        enters relative to its value on the start (:mod:`walkassist.gait.nlp.objectives`), with
        ``objective="eq2"``. Term records (``[{"kind": "positive_power", "joints":
        ["ankle_angle"]}]``) are accepted.
    activation_weight : float
        ``w_act``: weight of the mean cubed muscle activation (muscle-driven bodies only).
    muscle_rate_weight : float
        ``w_rate``: weight of the mean squared activation and tendon-force rates, in units of
        100 1/s (muscle-driven bodies only).
    metabolic_exponent : int
        Exponent of each unit's metabolic power in the ``"metabolic"`` objective, 1, 2 or 3
        (:class:`~..nlp.terms.MetabolicCost`; 1 = the cost of transport, PredSim uses 2).

    The muscle-driven body's recommended weights are :data:`MUSCLE_DEFAULTS`
    (:meth:`for_muscles`).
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
    objective: str = "eq2"
    design_objective: Objective = field(default_factory=Objective)
    activation_weight: float = 1.0
    muscle_rate_weight: float = 1e-3
    metabolic_exponent: int = 1

    @classmethod
    def for_muscles(cls, **fields) -> "PredictSettings":
        """Settings with the muscle-driven body's defaults (:data:`MUSCLE_DEFAULTS`), ``fields``
        overriding them."""
        return cls(**{**MUSCLE_DEFAULTS, **fields})

    def __post_init__(self):
        object.__setattr__(self, "design_objective", Objective.of(self.design_objective, "settings.design_objective"))
        if not isinstance(self.collocation, CollocationSettings):
            raise InputError("settings.collocation", self.collocation, "a walkassist.gait.CollocationSettings")
        self.terms(actuation="muscles")  # validates the weights
        for name, limit in (("prior_pelvis_offset_deg", 30.0), ("trunk_lean_deg", 20.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and abs(value) <= limit):
                raise InputError(f"settings.{name}", value, f"a number in -{limit:g} to {limit:g} deg")
        if self.prior_ankle_zero not in PRIOR_ANKLE_ZEROS:
            raise InputError("settings.prior_ankle_zero", self.prior_ankle_zero, f"one of {PRIOR_ANKLE_ZEROS}")
        object.__setattr__(self, "metabolic_exponent",
                           check_metabolic_exponent(self.metabolic_exponent, "settings.metabolic_exponent"))
        if self.objective not in OBJECTIVES:
            raise InputError("settings.objective", self.objective, f"one of {', '.join(OBJECTIVES)}")
        if self.objective != "eq2" and not self.design_objective.is_paper:
            raise InputError("settings.design_objective", self.design_objective.records(),
                             f"paper Eq. 2 with objective={self.objective!r} (a design objective replaces "
                             "the main term: give it with objective='eq2')")

    def terms(self, prior: tuple = (), actuation: str = "torques") -> tuple:
        """The regularization terms of prediction in the order they enter the objective
        (:mod:`walkassist.gait.nlp.terms`), the prior over the coordinates ``prior``; with
        ``actuation = "muscles"`` also the muscle terms."""
        terms = (Effort(self.effort_weight), Acceleration(self.acceleration_weight), TorqueRate(self.torque_rate_weight),
                 LoadRate(self.load_rate_weight), SupportRate(self.support_rate_weight),
                 MidpointResiduals(self.midpoint_weight),
                 KinematicPrior(self.tracking_weight, prior, float(np.radians(self.trunk_lean_deg))))
        muscle_terms = (ActivationCubed(self.activation_weight), MuscleRates(self.muscle_rate_weight))
        return terms + muscle_terms if actuation == "muscles" else terms


#: The weights of a muscle-driven prediction (:meth:`PredictSettings.for_muscles`): the kinematic
#: prior and the contact load-rate and support-rate terms at a tenth of the torque-driven body's
#: (docs/muscles.md, "Why the contact-rate terms are light": at the torque body's 1 and 10 the
#: support-rate term held the 1.5 m/s gait to short fast steps, 868 IPOPT iterations; at 0.1 and
#: 1, 173, measured 2026-12-24).
MUSCLE_DEFAULTS = {"objective": "metabolic", "tracking_weight": 100.0, "effort_weight": 0.1,
                   "acceleration_weight": 1e-3, "torque_rate_weight": 0.0, "load_rate_weight": 0.1,
                   "support_rate_weight": 1.0, "midpoint_weight": 100.0, "activation_weight": 1.0,
                   "muscle_rate_weight": 1e-3}
#: Options recorded in ``Gait.solver["settings"]`` only when not at these defaults: the prior's and
#: the metabolic objective's exponent.
OPTION_DEFAULTS = {"prior_pelvis_offset_deg": 0.0, "trunk_lean_deg": 0.0, "prior_ankle_zero": "initial_contact",
                   "metabolic_exponent": 1}
#: Zeros of the prior's ankle curve (:attr:`PredictSettings.prior_ankle_zero`).
PRIOR_ANKLE_ZEROS = ("initial_contact", "foot_flat")
#: Phases (fractions of the cycle) over which the foot is flat for ``prior_ankle_zero = "foot_flat"``.
FOOT_FLAT_PHASE = (0.10, 0.30)
