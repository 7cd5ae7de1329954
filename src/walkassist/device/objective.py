"""Design objectives beyond paper Eq. 2: what a device should reduce, as a weighted combination of terms.

Notes
-----
An objective is ``J = sum_i w_i t_i / t_i,0`` over its terms ``t_i`` with weights ``w_i > 0``,
each relative to its value ``t_i,0`` on the unassisted gait, divided by ``sum_i w_i``: ``J = 1``
without a device, ``100 (1 - J)`` is the reduction in %, and terms of different units combine.
The paper's objective is one term, the positive power of all joints (Eq. 2), for which
minimizing ``J`` is minimizing Eq. 2 itself. Terms (``joints`` a subset of the joint
coordinates, or of leg joints by kind: ``"ankle_angle"`` is both ankles; empty: all joints):

=====================  ==========================================================  ===============
kind                   term                                                        needs
=====================  ==========================================================  ===============
``positive_power``     ``sum_{j in joints} (1/T) int max(0, tau_j w_j) dt``, W       (Eq. 2: all)
``positive_work``      ``sum_{j in joints} int max(0, tau_j w_j) dt``, J per stride  --
``peak_moment``        ``max_{j in joints} max_t |tau_j(t)|``, N m                    --
``metabolic``          metabolic rate, W/kg                                         muscles
``muscle_force``       ``sum_{m in muscles} (1/T) int F_m dt``, N                   muscles
``muscle_activation``  ``sum_{m in muscles} (1/T) int a_m^2 dt``                    muscles
=====================  ==========================================================  ===============

``tau`` is the human's share of the joint moments with the device. The muscle terms need the
muscle-driven body's quantities (an evaluation that provides them, :meth:`Objective.value`'s
``muscles``; in the gait NLP, the actuation's variables): without them they are an
:class:`~walkassist.errors.InputError` naming the term.

On a fixed motion the stride time is fixed, so positive power and positive work are the same
term relative to their unassisted values, and every positive-power or -work objective is a
weighted sum of the per-joint terms of Eq. 2 (:meth:`Objective.joint_weights`): the batched
steps 1 and 2 take it as weights on the joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model import JOINT_NAMES
from .assist import assist

#: Every kind of term, and the ones that need the muscle-driven body.
KINDS = ("positive_power", "positive_work", "peak_moment", "metabolic", "muscle_force", "muscle_activation")
MUSCLE_KINDS = ("metabolic", "muscle_force", "muscle_activation")
#: :meth:`Objective.label` of paper Eq. 2.
PAPER_LABEL = "total positive joint power (paper Eq. 2)"
#: Joint kinds that name both legs' joints.
LEG_JOINT_KINDS = ("hip_flexion", "knee_angle", "ankle_angle")


def joint_names(joints, field: str = "joints") -> tuple[str, ...]:
    """The joint coordinates of ``joints`` (names or leg joint kinds; empty: all of :data:`JOINT_NAMES`)."""
    if isinstance(joints, str) or not isinstance(joints, (tuple, list)):
        raise InputError(field, joints, "a list of joint names (e.g. ['ankle_angle'] for both ankles)")
    out: list[str] = []
    for i, name in enumerate(joints):
        names = [f"{name}_r", f"{name}_l"] if name in LEG_JOINT_KINDS else [name]
        for n in names:
            if n not in JOINT_NAMES:
                raise InputError(f"{field}[{i}]", name, f"a joint ({', '.join(JOINT_NAMES)}) or a leg joint kind "
                                 f"({', '.join(LEG_JOINT_KINDS)})")
            if n not in out:
                out.append(n)
    return tuple(out) if out else JOINT_NAMES


@dataclass(frozen=True)
class ObjectiveTerm:
    """One term of an :class:`Objective` (module Notes).

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    joints : tuple of str
        The joints of a joint term (resolved to coordinate names; all joints when given empty).
    muscles : tuple of str
        The muscle group of a muscle term (the muscle-driven body's names, both legs).
    weight : float
        ``w > 0``.
    """

    kind: str = "positive_power"
    joints: tuple = ()
    muscles: tuple = ()
    weight: float = 1.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise InputError("objective.kind", self.kind, f"one of {', '.join(KINDS)}")
        if isinstance(self.weight, bool) or not isinstance(self.weight, (int, float)) or \
                not (math.isfinite(self.weight) and self.weight > 0):
            raise InputError("objective.weight", self.weight, "a finite number > 0")
        object.__setattr__(self, "weight", float(self.weight))
        if self.kind in MUSCLE_KINDS:
            if self.joints:
                raise InputError("objective.joints", self.joints, f"none for a {self.kind} term")
            if self.kind != "metabolic" and not self.muscles:
                raise InputError("objective.muscles", self.muscles, "one or more muscle names")
            object.__setattr__(self, "muscles", tuple(self.muscles))
        else:
            if self.muscles:
                raise InputError("objective.muscles", self.muscles, f"none for a {self.kind} term")
            object.__setattr__(self, "joints", joint_names(tuple(self.joints), "objective.joints"))

    @property
    def needs_muscles(self) -> bool:
        return self.kind in MUSCLE_KINDS

    def record(self) -> dict:
        return {"kind": self.kind, "joints": list(self.joints), "muscles": list(self.muscles), "weight": self.weight}


@dataclass(frozen=True)
class Objective:
    """A design objective (module Notes): a tuple of :class:`ObjectiveTerm`; by default paper Eq. 2."""

    terms: tuple = field(default_factory=lambda: (ObjectiveTerm(),))

    def __post_init__(self):
        terms = tuple(self.terms)
        if not terms or not all(isinstance(t, ObjectiveTerm) for t in terms):
            raise InputError("objective.terms", self.terms, "one or more walkassist.device.objective.ObjectiveTerm")
        object.__setattr__(self, "terms", terms)

    @classmethod
    def of(cls, value, field: str = "objective") -> "Objective":
        """An objective from itself, None (Eq. 2), or records ``[{"kind": ..., "joints": [...], "weight": ...}]``."""
        if value is None:
            return cls()
        if isinstance(value, Objective):
            return value
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, (list, tuple)) or not value:
            raise InputError(field, value, "a list of terms {kind, joints, muscles, weight}")
        terms = []
        for i, record in enumerate(value):
            if not isinstance(record, dict) or set(record) - {"kind", "joints", "muscles", "weight"}:
                raise InputError(f"{field}[{i}]", record, "a table with kind, and joints, muscles or weight")
            try:
                terms.append(ObjectiveTerm(record.get("kind", "positive_power"), tuple(record.get("joints", ())),
                                           tuple(record.get("muscles", ())), record.get("weight", 1.0)))
            except InputError as error:
                raise InputError(f"{field}[{i}].{error.field.split('.')[-1]}", error.value, error.allowed) from None
        return cls(tuple(terms))

    @property
    def is_paper(self) -> bool:
        """Whether this is paper Eq. 2 (one positive-power term of all joints)."""
        return len(self.terms) == 1 and self.terms[0].kind == "positive_power" and self.terms[0].joints == JOINT_NAMES

    @property
    def linear_in_joint_power(self) -> bool:
        """Whether every term is a positive power or work (a weighted sum of Eq. 2's per-joint terms
        on a fixed motion)."""
        return all(t.kind in ("positive_power", "positive_work") for t in self.terms)

    def records(self) -> list[dict]:
        return [t.record() for t in self.terms]

    def label(self) -> str:
        """What the objective measures, in words: ``"total positive joint power (paper Eq. 2)"``, or its
        terms with their weights (``"positive power of ankle_angle_r, ankle_angle_l"``)."""
        if self.is_paper:
            return PAPER_LABEL

        def words(t: ObjectiveTerm) -> str:
            what = {"metabolic": "metabolic rate"}.get(t.kind, t.kind.replace("_", " "))
            if t.kind == "metabolic":
                return what
            group = t.muscles if t.kind in MUSCLE_KINDS else ("all joints",) if t.joints == JOINT_NAMES else t.joints
            return f"{what} of {', '.join(group)}"

        if len(self.terms) == 1:
            return words(self.terms[0])
        return " + ".join(f"{t.weight:g} × {words(t)}" for t in self.terms)

    def joint_weights(self, baseline_per_joint) -> np.ndarray:
        """Per-joint weights ``c_j`` (in the order of :data:`JOINT_NAMES`) with ``J = sum_j c_j f_j`` on a
        fixed motion, ``f_j`` the per-joint terms of Eq. 2 (W) and ``baseline_per_joint`` their unassisted
        values: ``c_j = sum_{i: j in joints_i} w_i / (t_i,0 sum w)``.

        Raises
        ------
        InputError
            Naming ``objective`` if a term is not a positive power or work, or its unassisted value is 0.
        """
        if not self.linear_in_joint_power:
            kinds = sorted({t.kind for t in self.terms} - {"positive_power", "positive_work"})
            raise InputError("objective", kinds, "positive_power or positive_work terms in the batched steps 1 and 2 "
                             "(other terms: the gait prediction and co-design)")
        base = np.asarray(baseline_per_joint, dtype=float)
        total = sum(t.weight for t in self.terms)
        weights = np.zeros(len(JOINT_NAMES))
        for t in self.terms:
            index = [JOINT_NAMES.index(j) for j in t.joints]
            reference = float(base[index].sum())
            if not reference > 0.0:
                raise InputError("objective.joints", list(t.joints), "joints with positive power on the unassisted gait")
            weights[index] += t.weight / (reference * total)
        return weights

    def term_values(self, assisted, muscles=None) -> list[float]:
        """Each term's value on an assisted gait (``walkassist.device.assist``), in its unit.

        ``muscles``, for muscle terms: a callable ``muscles(kind, names) -> float`` of the
        evaluation (the muscle-driven prediction's quantities).
        """
        gait = assisted.gait
        per_joint = assisted.objective_per_joint
        values = []
        for i, t in enumerate(self.terms):
            if t.kind == "positive_power":
                values.append(sum(per_joint[j] for j in t.joints))
            elif t.kind == "positive_work":
                values.append(sum(per_joint[j] for j in t.joints) * gait.stride_time)
            elif t.kind == "peak_moment":
                moments = assisted.joint_moments
                values.append(float(max(np.abs(moments[:, JOINT_NAMES.index(j)]).max() for j in t.joints)))
            elif muscles is None:
                raise InputError(f"objective[{i}].kind", t.kind, "a term of the muscle-driven body's quantities: "
                                 "evaluate it on a muscle-driven prediction")
            else:
                values.append(float(muscles(t.kind, t.muscles)))
        return values

    def value(self, assisted, baseline, muscles=None, baseline_muscles=None) -> float:
        """``J`` of the module Notes: ``assisted`` (``walkassist.device.assist``) against the unassisted
        ``baseline`` (a gait, whose moments are the human's own, or an assisted gait)."""
        if not hasattr(baseline, "gait"):
            baseline = assist(baseline, ())
        ours = self.term_values(assisted, muscles)
        theirs = self.term_values(baseline, baseline_muscles)
        total = sum(t.weight for t in self.terms)
        return sum(t.weight * a / b for t, a, b in zip(self.terms, ours, theirs)) / total

    def reduction_pct(self, assisted, baseline, **muscle_quantities) -> float:
        """``100 (1 - J)``, %."""
        return 100.0 * (1.0 - self.value(assisted, baseline, **muscle_quantities))

