"""A rotary spring at a joint: two-sided or one-sided, optionally clutched -- the ankle
exoskeleton spring and the hip flexion spring of the literature.

Notes
-----
With ``theta`` the joint coordinate (rad, OpenSim's sign conventions: hip flexion, knee extension,
ankle dorsiflexion positive), ``k`` the stiffness (N m/rad) and ``theta_r`` the rest angle, the
spring's generalized force on the coordinate is

    two-sided:          Q = -k (theta - theta_r)
    one-sided, above:   Q = -k max(0, theta - theta_r)     (acts only beyond theta_r, against increasing theta)
    one-sided, below:   Q = +k max(0, theta_r - theta)     (acts only below theta_r, against decreasing theta)

and ``Q = 0`` on every other coordinate; the human's share is ``tau_human = tau - Q``. The smooth
law of the gait NLP replaces ``max(0, s)`` by ``w ln(1 + exp(s / w))`` with
``w = ROTARY_SMOOTH_WIDTH_RAD`` (at most ``k w ln 2`` more torque, at ``s = 0``). A clutched spring
multiplies ``Q`` by the clutch's engagement ``e`` (:mod:`.clutch`) and locks its rest angle at the
joint angle of the instant of engagement. An ankle exoskeleton spring in parallel with the calf
muscles that resists dorsiflexion beyond the angle at which its clutch engaged is
``RotarySpring(..., "ankle_angle_r", k, acts="above", clutch=EventWindow("foot_flat", "toe_off"))``.

As external loads (an evaluation independent of the law's generalized-force form) the spring is a
pair of pure moments ``+m`` on the joint's child body and ``-m`` on its parent, ``m = s Q`` with
``s`` the joint's axis sign: their virtual work is ``m s d theta = Q d theta``.

OpenSim: a two-sided spring is a ``SpringGeneralizedForce`` (``-k (q - rest_length)``), a one-sided
spring an ``ExpressionBasedCoordinateForce`` with the exact law (``max`` in its expression); a
clutched spring has no OpenSim equivalent (OpenSim's coordinate forces depend on the state only,
not on the gait events that time the clutch), so it is exported as an XML comment saying so.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from ..model import PointForce
from ..model.opensim import fmt
from .clutch import ClutchRule, PhaseWindow, engagement, leg_offset, rule_from_record, value_at_phase
from .protocol import Device, DeviceState, Layout, frame_phase, mirrored_name, state_from_share
from .spring import tension

#: Softplus width of the smooth one-sided law, rad (torque error at most ``k w ln 2``: 0.87 N m at
#: 250 N m/rad, 0.3 % of the peak ankle moment of a 70 kg adult).
ROTARY_SMOOTH_WIDTH_RAD = 5e-3
#: Where a rotary spring acts: beyond its rest angle ("above"), below it, or on both sides.
ACTS = ("above", "below", "both")
#: The numbers of an unclutched rotary spring (N m/rad, rad) and the clutch's (fractions of the cycle).
ROTARY_PARAMETERS = ("stiffness", "rest_angle")
CLUTCH_PARAMETERS = ("engage", "release", "width")


def leg_of(name: str) -> str | None:
    """``"r"`` or ``"l"`` for a leg's body or coordinate (``*_r``, ``*_l``), else None."""
    return name[-1] if name.endswith(("_r", "_l")) else None


def rotary_torque(angle, rest, stiffness, acts: str, width: float | None = None):
    """``Q`` of the module Notes (N m), NumPy or CasADi; ``width`` None for the exact law."""
    if acts == "both":
        return -stiffness * (angle - rest)
    if acts == "above":
        return -tension(angle - rest, stiffness, width)
    return tension(rest - angle, stiffness, width)


@dataclass(frozen=True)
class RotaryLayout(Layout):
    """The layout of a rotary spring (:mod:`.protocol`): its coordinate, where it acts, whether it
    is clutched and the leg whose events time the clutch."""

    coordinate: str
    acts: str
    clutched: bool
    leg: str = "r"

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return ROTARY_PARAMETERS + (CLUTCH_PARAMETERS if self.clutched else ())

    @property
    def lock_index(self) -> int | None:
        return 1 if self.clutched else None

    @property
    def side(self) -> str:
        return self.leg

    def _index(self, model) -> int:
        if self.coordinate not in model.coordinate_names[3:]:
            raise InputError("joint", self.coordinate, f"one of {', '.join(model.coordinate_names[3:])}")
        return model.coordinate_names.index(self.coordinate)

    def share(self, model, numbers, q, qd=None, phase=None, smooth: bool = True) -> list:
        j = self._index(model)
        torque = rotary_torque(q[j], numbers[1], numbers[0], self.acts, ROTARY_SMOOTH_WIDTH_RAD if smooth else None)
        if self.clutched:
            torque = torque * engagement(phase - leg_offset(self.leg), numbers[2], numbers[3], numbers[4])
        out = [0.0] * len(q)
        out[j] = -torque
        return out

    def locked_quantity(self, model, numbers, q):
        return q[self._index(model)]

    def mirror(self) -> "RotaryLayout":
        leg = ("l" if self.leg == "r" else "r") if self.clutched else self.leg
        return RotaryLayout(mirrored_name(self.coordinate), self.acts, self.clutched, leg)


@dataclass(frozen=True)
class RotarySpring(Device):
    """A rotary spring at a joint coordinate (module Notes).

    Attributes
    ----------
    name : str
    coordinate : str
        A joint coordinate of the model (``"ankle_angle_r"``, ``"hip_flexion_l"``, ``"lumbar_extension"`` ...).
    stiffness : float
        ``k`` >= 0, N m/rad.
    rest_angle : float or None
        ``theta_r``, rad. For a clutched spring the lock (the angle at engagement): None until the
        spring is worn on a motion (:meth:`on`).
    acts : str
        ``"above"``, ``"below"`` (one-sided) or ``"both"`` (two-sided).
    clutch : ClutchRule or None
        When the spring is engaged (:mod:`.clutch`); None: always.
    leg : str or None
        The leg whose gait events time the clutch; by default the coordinate's (``_r``/``_l``),
        required for a clutched spring at the lumbar or neck joint.
    """

    kind = "rotary"

    name: str
    coordinate: str
    stiffness: float
    rest_angle: float | None = 0.0
    acts: str = "both"
    clutch: ClutchRule | None = None
    leg: str | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", self.name, "a non-empty string")
        if not isinstance(self.coordinate, str):
            raise InputError(f"{self.name}.joint", self.coordinate, "a joint coordinate name")
        if isinstance(self.stiffness, bool) or not isinstance(self.stiffness, (int, float, np.integer, np.floating)) \
                or not (math.isfinite(self.stiffness) and self.stiffness >= 0.0):
            raise InputError(f"{self.name}.stiffness", self.stiffness, "a finite number >= 0 N m/rad")
        object.__setattr__(self, "stiffness", float(self.stiffness))
        if self.acts not in ACTS:
            raise InputError(f"{self.name}.acts", self.acts, f"one of {', '.join(ACTS)}")
        if self.clutch is not None and not isinstance(self.clutch, ClutchRule):
            raise InputError(f"{self.name}.clutch", self.clutch, "a walkassist.device.clutch rule or None")
        if self.rest_angle is None:
            if self.clutch is None:
                raise InputError(f"{self.name}.rest_angle", None, "an angle in rad (None only for a clutched spring)")
        elif isinstance(self.rest_angle, bool) or not isinstance(self.rest_angle, (int, float, np.floating)) \
                or not abs(self.rest_angle) < math.pi:
            raise InputError(f"{self.name}.rest_angle", self.rest_angle, "a finite angle in (-pi, pi) rad")
        else:
            object.__setattr__(self, "rest_angle", float(self.rest_angle))
        leg = self.leg if self.leg is not None else (leg_of(self.coordinate) or ("r" if self.clutch is None else None))
        if leg not in ("r", "l"):
            raise InputError(f"{self.name}.leg", self.leg, "'r' or 'l': the leg whose gait events time the clutch")
        object.__setattr__(self, "leg", leg)

    @property
    def resolved(self) -> bool:
        """Whether the numbers are known (no clutch, or a phase window and a locked rest angle)."""
        return self.clutch is None or (isinstance(self.clutch, PhaseWindow) and self.rest_angle is not None)

    @property
    def layout(self) -> RotaryLayout:
        return RotaryLayout(self.coordinate, self.acts, self.clutch is not None, self.leg)

    @property
    def parameters(self) -> np.ndarray:
        if not self.resolved:
            raise InputError(f"{self.name}.clutch", self.clutch.record(),
                             "a device worn on a motion first (device.on(gait)): its window and lock come from it")
        window = self.clutch.numbers if self.clutch is not None else ()
        return np.array([self.stiffness, self.rest_angle, *window], dtype=float)

    def with_stiffness(self, stiffness: float) -> "RotarySpring":
        return replace(self, stiffness=stiffness)

    def with_numbers(self, numbers) -> "RotarySpring":
        values = [float(x) for x in numbers]
        clutch = PhaseWindow(*values[2:5]) if self.clutch is not None else None
        # IPOPT may end a bound's relaxation (1e-8) below k = 0
        return replace(self, stiffness=max(values[0], 0.0), rest_angle=values[1], clutch=clutch)

    def mirror(self) -> "RotarySpring":
        if self.clutch is None:  # the leg only times a clutch
            return replace(self, name=mirrored_name(self.name), coordinate=mirrored_name(self.coordinate))
        return replace(self, name=mirrored_name(self.name), coordinate=mirrored_name(self.coordinate),
                       clutch=self.clutch.mirror(), leg="l" if self.leg == "r" else "r")

    def on(self, gait) -> "RotarySpring":
        if self.resolved:
            return self
        column = self._column(gait.model)
        window = self.clutch.resolve(gait, self.leg)
        lock = value_at_phase(gait, self.leg, window.engage, gait.q[:, column])
        return replace(self, clutch=window, rest_angle=lock)

    def _column(self, model) -> int:
        if self.coordinate not in model.coordinate_names[3:]:
            raise InputError(f"{self.name}.joint", self.coordinate, f"one of {', '.join(model.coordinate_names[3:])}")
        return model.coordinate_names.index(self.coordinate)

    def _engagement(self, gait) -> np.ndarray:
        if self.clutch is None:
            return np.ones(len(gait.time))
        return engagement(frame_phase(gait) - leg_offset(self.leg), *self.clutch.numbers)

    def state(self, gait, smooth: bool = False) -> DeviceState:
        worn = self.on(gait)
        j = worn._column(gait.model)
        share = worn.layout.share(gait.model, worn.parameters, list(gait.q.T), list(gait.qd.T), frame_phase(gait),
                                  smooth)
        engaged = worn._engagement(gait)
        return state_from_share(worn, gait, share, gait.q[:, j], gait.qd[:, j], -np.asarray(share[j]), engaged)

    def external_loads(self, gait) -> list:
        """``+s Q`` on the joint's child body and ``-s Q`` on its parent (module Notes; exact law)."""
        worn = self.on(gait)
        model = gait.model
        j = worn._column(model)
        child = next(b for b in model.tree.bodies if b.parent >= 0 and b.coordinate == j)
        parent = model.tree.bodies[child.parent]
        angle = gait.q[:, j]
        torque = rotary_torque(angle, worn.rest_angle, worn.stiffness, worn.acts) * worn._engagement(gait)
        moment = child.axis_sign * torque
        zero = np.zeros((len(angle), 2))
        return [PointForce(child.name, (0.0, 0.0), zero, moment), PointForce(parent.name, (0.0, 0.0), zero, -moment)]

    @classmethod
    def from_record(cls, record: dict, field: str = "device") -> "RotarySpring":
        clutch = None if record.get("clutch") is None else rule_from_record(record["clutch"], f"{field}.clutch")
        return cls(record["name"], record["joint"], record["stiffness_N_m_per_rad"], record["rest_angle_rad"],
                   record["acts"], clutch, record.get("leg"))

    def record(self) -> dict:
        return {"kind": self.kind, "name": self.name, "joint": self.coordinate,
                "stiffness_N_m_per_rad": self.stiffness,
                "rest_angle_rad": self.rest_angle, "acts": self.acts, "leg": self.leg,
                "clutch": None if self.clutch is None else self.clutch.record()}

    def opensim_force(self, model, field: str = "device") -> ET.Element:
        """``SpringGeneralizedForce`` (two-sided), ``ExpressionBasedCoordinateForce`` (one-sided,
        exact law), or an XML comment for a clutched spring (module Notes)."""
        self._column(model)
        if self.clutch is not None:
            return ET.Comment(f" {self.name}: clutched rotary spring at {self.coordinate} ({self.stiffness:g} N m/rad, "
                              f"{self.clutch.record()}) not exported: OpenSim's coordinate forces depend on the state "
                              "only, not on the gait events that time a clutch ")
        if self.acts == "both":
            element = ET.Element("SpringGeneralizedForce", name=self.name)
            ET.SubElement(element, "coordinate").text = self.coordinate
            ET.SubElement(element, "stiffness").text = fmt(self.stiffness)
            ET.SubElement(element, "rest_length").text = fmt(self.rest_angle)
            ET.SubElement(element, "viscosity").text = "0"
            return element
        element = ET.Element("ExpressionBasedCoordinateForce", name=self.name)
        ET.SubElement(element, "coordinate").text = self.coordinate
        k, r = fmt(self.stiffness), fmt(self.rest_angle)
        expression = f"-{k}*max(0,q-({r}))" if self.acts == "above" else f"{k}*max(0,({r})-q)"
        ET.SubElement(element, "expression").text = expression
        return element

