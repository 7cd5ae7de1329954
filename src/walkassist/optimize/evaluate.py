"""Wear a given device design on any gait: paper Eq. 2 without and with it.

A design found on one gait (or one body) can be evaluated on another: its attachment points are
u-v coordinates (:mod:`walkassist.device.design_space`), so they are mapped onto the *evaluated*
gait's model, whatever its height and mass. What remains to decide is the free length.

Free-length rule
----------------
* **Placement** (a :class:`~walkassist.optimize.PlacementResult`, e.g. read by
  :func:`~walkassist.optimize.load_placement`, or a :class:`~walkassist.device.Design`): the
  design's ``d_s`` re-derives the free length from the
  evaluated gait, per leg (paper Eq. 4),

      l_s = l_initial (1 + 0.1 d_s),

  ``l_initial`` being that leg's spring length at its own initial contact on this gait. On the
  gait the placement was optimized on this reproduces its free lengths and its Eq. 2 exactly.
* **Stiffness design** (a :class:`~walkassist.optimize.StiffnessResult`, e.g. read by
  :func:`~walkassist.optimize.load_stiffness`): its free lengths are physical lengths in m,
  what a real device has. Worn by the body it was designed for, they are kept in m. Worn by
  another body (the result's ``model``, which :func:`~.stiffness.stiffness_with_placement` takes
  from the placement file, differs from the gait's model), a spring cut for a 1.80 m adult does not fit a
  1.50 m one, so the free length is carried over as a fraction of the spring's length at initial
  contact instead: the speed-specific design's stored ``d_s``, or for the general design the
  ``d_s_equivalent`` of its free length at the gait's speed (linearly interpolated between the
  design speeds, held constant beyond them), and then Eq. 4 on the evaluated gait. A result
  without ``model`` is taken as made for the gait's body.
* **A pair of** :class:`~walkassist.device.Spring`: worn as given (body-frame points in m, free
  lengths in m); the first is the right leg's, the second the left leg's.

Every number uses the exact spring law ``F = k max(0, l - l_s)`` (:func:`walkassist.device.assist`),
as every reported result does.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..device.assist import AssistedGait, assist
from ..device.design import FREE_LENGTH_SCALE, Attachment, Design, initial_length, springs_for_design
from ..core.labels import reduction_words
from ..device.design_space import SIDES
from ..device.spring import Spring
from ..errors import InputError
from ..gait import Gait
from ..model import JOINT_NAMES
from .files import same_model, save_evaluation
from .placement import PlacementResult
from .stiffness import StiffnessResult

#: The designs of a stiffness.json record: one per speed, or one for all speeds (paper Eq. 5).
DESIGN_KINDS = ("speed_specific", "general")
#: How the free length of the worn springs was obtained (module Notes).
FREE_LENGTH_RULES = {
    "d_s": "l_s = l_initial (1 + 0.1 d_s) on this gait (paper Eq. 4)",
    "metres": "the design's free lengths in m",
}
@dataclass(frozen=True)
class DesignEvaluation:
    """A design worn on a gait: the springs as worn and Eq. 2 without and with them.

    Attributes
    ----------
    assisted : AssistedGait
        The gait with the springs (exact spring law): moments, powers, Eq. 2.
    design_kind : str
        ``"placement"``, ``"design"``, ``"springs"``, ``"speed_specific"`` or ``"general"``.
    free_length_rule : str
        ``"d_s"`` or ``"metres"`` (see :data:`FREE_LENGTH_RULES` and the module Notes).
    design_body : str
        ``"same"`` or ``"different"``: whether the design was made for this gait's body (model
        parameters equal); ``"unknown"`` when the design does not say.
    uv : Attachment or None
        ``u1, v1 (m), u2, v2 (m)`` of the design; None for a pair of springs.
    initial_lengths : tuple of float
        ``l_initial`` of the right and left spring on this gait, m.
    """

    assisted: AssistedGait
    design_kind: str
    free_length_rule: str
    design_body: str
    uv: Attachment | None
    initial_lengths: tuple

    @property
    def gait(self) -> Gait:
        return self.assisted.gait

    @property
    def springs(self) -> tuple[Spring, Spring]:
        """Right and left spring as worn (body-frame points in m, stiffness N/m, free length m)."""
        return self.assisted.springs

    @property
    def d_s(self) -> tuple[float, float]:
        """Free length of each spring as ``d_s = (l_s / l_initial - 1) / 0.1`` on this gait."""
        return tuple(float((s.resting_length / l0 - 1.0) / FREE_LENGTH_SCALE)
                     for s, l0 in zip(self.springs, self.initial_lengths))

    @property
    def objective_baseline(self) -> float:
        """Paper Eq. 2 without the device, W."""
        return self.gait.objective

    @property
    def objective_assisted(self) -> float:
        """Paper Eq. 2 with the device, W."""
        return self.assisted.objective

    @property
    def reduction_pct(self) -> float:
        """Reduction of Eq. 2 by the device, % of the value without it."""
        return self.assisted.reduction_pct

    @property
    def gait_source(self) -> str | None:
        """Where the gait comes from (``Gait.source``: predicted, tracked, normative, measured)."""
        return getattr(self.gait, "source", None)

    @property
    def gait_method(self) -> str | None:
        """How the gait was obtained (``gait.solver["method"]``), if it says."""
        return getattr(self.gait, "solver", {}).get("method")

    def as_dict(self) -> dict:
        """JSON-ready record (SI units in the key names; ``evaluation.json`` holds it)."""
        model = self.gait.model
        uv = self.uv.as_record() if self.uv is not None else dict.fromkeys(("u1", "v1_m", "u2", "v2_m"))
        return {
            "speed_m_s": float(self.gait.speed), "height_m": model.height, "mass_kg": model.mass,
            "gait_source": self.gait_source, "gait_method": self.gait_method,
            "design_kind": self.design_kind, "design_body": self.design_body,
            "free_length_rule": self.free_length_rule,
            **uv,
            "springs": [{"name": s.name, "body1": s.body1, "point1_m": list(s.point1), "body2": s.body2,
                         "point2_m": list(s.point2), "stiffness_N_per_m": s.stiffness,
                         "free_length_m": s.resting_length, "initial_length_m": l0, "d_s": d_s}
                        for s, l0, d_s in zip(self.springs, self.initial_lengths, self.d_s)],
            "objective_baseline_W": self.objective_baseline,
            "objective_assisted_W": self.objective_assisted,
            "objective_baseline_W_per_kg": self.objective_baseline / model.mass,
            "objective_assisted_W_per_kg": self.objective_assisted / model.mass,
            "reduction_pct": self.reduction_pct,
            "per_joint_baseline_W": self.gait.objective_per_joint,
            "per_joint_assisted_W": self.assisted.objective_per_joint,
        }

    def table(self) -> str:
        """A readable summary: the design as worn, then Eq. 2 per joint without and with it."""
        model = self.gait.model
        source = f"gait source {self.gait_source or 'unknown'}"
        if self.gait_method and self.gait_method != self.gait_source:
            source += f", made by {self.gait_method}"
        body = {"same": "the design was made for this body", "different": "the design was made for another body",
                "unknown": "the design does not say which body it was made for"}[self.design_body]
        lines = [f"{self.design_kind} design on a {model.height:.2f} m, {model.mass:.1f} kg body at "
                 f"{self.gait.speed:.2f} m/s ({source}); {body}",
                 f"free length: {FREE_LENGTH_RULES[self.free_length_rule]}"]
        if self.uv is not None:
            lines.append(f"u1 {self.uv.u1:.3f}, v1 {100 * self.uv.v1:+.2f} cm; "
                         f"u2 {self.uv.u2:.3f}, v2 {100 * self.uv.v2:+.2f} cm")
        lines.append(f"{'spring':<10} {'ends':<18} {'k kN/m':>7} {'l_s m':>7} {'l_init m':>8} {'d_s':>6}")
        for s, l0, d_s in zip(self.springs, self.initial_lengths, self.d_s):
            lines.append(f"{s.name:<10} {s.body1 + ' - ' + s.body2:<18} {s.stiffness / 1000:7.2f} "
                         f"{s.resting_length:7.4f} {l0:8.4f} {d_s:6.2f}")
        lines.append(f"{'joint':<18} {'without W':>10} {'with W':>10} {'change W':>10}")
        base, with_device = self.gait.objective_per_joint, self.assisted.objective_per_joint
        for name in JOINT_NAMES:
            lines.append(f"{name:<18} {base[name]:10.3f} {with_device[name]:10.3f} "
                         f"{with_device[name] - base[name]:+10.3f}")
        lines.append(f"Eq. 2: {self.objective_baseline:.2f} W ({self.objective_baseline / model.mass:.3f} W/kg) "
                     f"-> {self.objective_assisted:.2f} W ({self.objective_assisted / model.mass:.3f} W/kg), "
                     f"{reduction_words(self.reduction_pct, 2)}")
        return "\n".join(lines)

    def save(self, directory) -> Path:
        """Write ``directory/evaluation.json`` atomically (:func:`walkassist.optimize.files.save_evaluation`)."""
        return save_evaluation(self, directory)


def evaluate_design(gait, design, *, design_kind: str | None = None) -> DesignEvaluation:
    """Paper Eq. 2 of ``gait`` without and with a given device design.

    Parameters
    ----------
    gait : walkassist.gait.Gait
        Any gait: predicted, tracked, normative or measured, any body and speed (m/s).
    design : PlacementResult, StiffnessResult, Design or pair of Spring
        A step-1 result (:func:`~walkassist.optimize.optimize_placement`, or read by
        :func:`~walkassist.optimize.load_placement`); a step-2 result
        (:func:`~walkassist.optimize.optimize_stiffness`, or read by
        :func:`~walkassist.optimize.load_stiffness`, optionally with its body,
        :func:`~.stiffness.stiffness_with_placement`); a :class:`~walkassist.device.Design` (``v``
        in m, stiffness in N/m); or the right and left :class:`~walkassist.device.Spring`
        (body-frame points and free lengths in m).
    design_kind : {"speed_specific", "general"}, optional
        Which design of a step-2 result: the speed-specific one at the gait's speed (which must be
        one of the result's speeds exactly) or the general one. Only for step-2 results.

    Returns
    -------
    DesignEvaluation

    Raises
    ------
    InputError
        ``gait`` not a Gait; ``design`` none of the above; ``design_kind`` missing for a step-2
        result, given for another design, or not one of :data:`DESIGN_KINDS`; a speed-specific
        design at a speed the result lacks (the message lists its speeds); springs on bodies the
        model does not have.

    Notes
    -----
    The attachment points ``(u, v)`` are mapped on ``gait.model``; the free length follows the
    rule of the module Notes. With ``tau_human = tau_gait + sum_s F_s (dl_s/dq)^T``,
    ``F = k max(0, l - l_s)``,

        f = sum_{i=1..8} (1/T) integral_0^T max(0, tau_human,i qd_i) dt     [W]

    and the reduction is ``100 (1 - f_with / f_without)`` %.
    """
    if not isinstance(gait, Gait):
        raise InputError("gait", type(gait).__name__, "a walkassist.gait.Gait (e.g. Gait.load(folder))")
    if isinstance(design, StiffnessResult):
        if design_kind not in DESIGN_KINDS:
            raise InputError("design_kind", design_kind, f"one of {', '.join(DESIGN_KINDS)} for a stiffness design")
        return _evaluate_stiffness_design(gait, design, design_kind)
    if design_kind is not None:
        raise InputError("design_kind", design_kind, "None unless the design is a StiffnessResult")
    if isinstance(design, PlacementResult):
        body = "unknown" if design.model is None else _body_relation(gait, design.model)
        return _scaled(gait, design.design, design.d_s, "placement", body)
    if isinstance(design, Design):
        return _scaled(gait, design, design.d_s, "design", "unknown")
    if isinstance(design, (tuple, list)) and len(design) == 2 and all(isinstance(s, Spring) for s in design):
        return _evaluate_springs(gait, tuple(design))
    raise InputError("design", type(design).__name__, "a PlacementResult, a StiffnessResult, a walkassist.device.Design "
                     "or a (right, left) pair of Spring")


def _body_relation(gait, model) -> str:
    """``"same"`` if ``model`` has the gait's model parameters, else ``"different"``."""
    return "same" if same_model(model.to_dict(), gait.model) else "different"


def _scaled(gait, design: Design, d_s: float, kind: str, body: str) -> DesignEvaluation:
    """Springs of ``design`` with ``l_s = l_initial (1 + 0.1 d_s)`` per leg (``d_s`` may leave [-1, 1])."""
    base = springs_for_design(gait, replace(design, d_s=0.0))  # l_s = l_initial
    initial = tuple(s.resting_length for s in base)
    springs = tuple(replace(s, resting_length=l0 * (1.0 + FREE_LENGTH_SCALE * d_s)) for s, l0 in zip(base, initial))
    return DesignEvaluation(assist(gait, springs), kind, "d_s", body, design.attachment, initial)


def _evaluate_stiffness_design(gait, result: StiffnessResult, kind: str) -> DesignEvaluation:
    """The speed-specific (at the gait's speed) or general design of a step-2 result."""
    body = "unknown" if result.model is None else _body_relation(gait, result.model)
    stiffness, _ = result.design(kind, gait.speed)
    placement = result.placement
    design = Design(placement.u1, placement.v1, placement.u2, placement.v2, 0.0, stiffness)
    if body == "different":
        if kind == "speed_specific":
            d_s = next(e.d_s for e in result.speed_specific if e.speed == gait.speed)
        else:
            d_s = _general_d_s(result, gait.speed)
        return _scaled(gait, design, d_s, kind, body)
    return _as_worn(gait, result.springs(gait.model, kind, gait.speed), kind, body, placement)


def _general_d_s(result: StiffnessResult, speed: float) -> float:
    """The general design's ``d_s_equivalent`` at ``speed`` (m/s), interpolated linearly between its
    design speeds and held constant beyond them."""
    per_speed = sorted(result.general, key=lambda e: e.speed)
    if not per_speed:
        raise InputError("stiffness.json general.per_speed", [], "the d_s_equivalent at one speed at least "
                         "(needed to wear the general design on another body)")
    return float(np.interp(speed, [e.speed for e in per_speed], [e.d_s for e in per_speed]))


def _evaluate_springs(gait, springs: tuple[Spring, Spring]) -> DesignEvaluation:
    """A (right, left) pair of springs, worn as given."""
    for i, (spring, other) in enumerate(zip(springs, ("_l", "_r"))):
        if any(body.endswith(other) for body in (spring.body1, spring.body2)):
            leg = "right" if i == 0 else "left"
            raise InputError(f"design[{i}]", f"{spring.name}: {spring.body1} - {spring.body2}",
                             f"the {leg} leg's spring (no {other} body): pairs are (right, left)")
    return _as_worn(gait, springs, "springs", "unknown", None)


def _as_worn(gait, springs, kind: str, body: str, uv: dict | None) -> DesignEvaluation:
    """Springs worn with their own free lengths in m (free-length rule ``"metres"``)."""
    initial = tuple(initial_length(gait, s.body1, s.point1, s.body2, s.point2, side)
                    for s, side in zip(springs, SIDES))
    return DesignEvaluation(assist(gait, springs), kind, "metres", body, uv, initial)


__all__ = ["DESIGN_KINDS", "FREE_LENGTH_RULES", "DesignEvaluation", "evaluate_design"]
