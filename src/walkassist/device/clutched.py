"""A clutched band: a tension spring between two body-fixed points whose free length is locked when
its clutch engages, and that carries no force while the clutch is disengaged.

Notes
-----
With the band's length ``l``, its lock ``l_c`` (the length at the instant of engagement, :mod:`.clutch`),
the clutch's engagement ``e`` in [0, 1] and the stiffness ``k`` (N/m), the tension is

    F = e k max(0, l - l_c),

smoothed in the gait NLP as the band's (softplus of width ``SMOOTH_WIDTH_M``), and it acts like
the band's (:mod:`.spring`): ``Q = -F (dl/dq)^T``. The band stores energy while the clutch holds
it and the motion stretches it, and returns it as the motion shortens it again before release --
the quasi-passive exosuits and clutch-spring exoskeletons of the literature.

OpenSim: ``ClutchedPathSpring`` is the nearest element, but its clutch is a control signal and its
stretch a state integrated from the path's lengthening speed, so a fixed-motion check would need
the controls and the initial stretch set by hand; the band is exported as an XML comment saying so.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from ..model import PointForce
from .clutch import ClutchRule, PhaseWindow, engagement, leg_offset, rule_from_record, value_at_phase
from .protocol import Device, DeviceState, Layout, frame_phase, mirrored_name, state_from_share
from .rotary import CLUTCH_PARAMETERS, leg_of
from .spring import SMOOTH_WIDTH_M, spring_geometry, tension

#: The numbers of a clutched band (m, N/m, m, fractions of the cycle).
CLUTCHED_BAND_PARAMETERS = ("point1_x", "point1_y", "point2_x", "point2_y", "stiffness", "lock_length",
                            *CLUTCH_PARAMETERS)


@dataclass(frozen=True)
class ClutchedBandLayout(Layout):
    """The layout of a clutched band: its two bodies and the leg whose events time the clutch."""

    body1: str
    body2: str
    leg: str = "r"

    parameter_names = CLUTCHED_BAND_PARAMETERS

    @property
    def lock_index(self) -> int:
        return 5

    @property
    def side(self) -> str:
        return self.leg

    def share(self, model, numbers, q, qd=None, phase=None, smooth: bool = True) -> list:
        p1x, p1y, p2x, p2y, stiffness, lock, engage, release, width = (numbers[i] for i in range(9))
        length, _, dl_dq = spring_geometry(model, self.body1, (p1x, p1y), self.body2, (p2x, p2y), q)
        force = tension(length - lock, stiffness, SMOOTH_WIDTH_M if smooth else None)
        force = force * engagement(phase - leg_offset(self.leg), engage, release, width)
        return [force * d for d in dl_dq]

    def locked_quantity(self, model, numbers, q):
        """The band's length at ``q`` (columns), m."""
        length, _, _ = spring_geometry(model, self.body1, (numbers[0], numbers[1]), self.body2,
                                       (numbers[2], numbers[3]), q)
        return length

    def mirror(self) -> "ClutchedBandLayout":
        return ClutchedBandLayout(mirrored_name(self.body1), mirrored_name(self.body2), "l" if self.leg == "r" else "r")


@dataclass(frozen=True)
class ClutchedBand(Device):
    """A clutched band (module Notes).

    Attributes
    ----------
    name : str
    body1, body2 : str
        Bodies of the two ends.
    point1, point2 : tuple of float
        Attachment points in the body frames, m.
    stiffness : float
        ``k`` >= 0, N/m.
    clutch : ClutchRule
        When the band is engaged (:mod:`.clutch`).
    lock_length : float or None
        ``l_c``, m: the length at engagement, None until the band is worn on a motion (:meth:`on`).
    leg : str or None
        The leg whose gait events time the clutch; by default the first leg body's
        (``thigh_r`` -> ``"r"``), required for a band between pelvis and trunk.
    """

    kind = "clutched_band"

    name: str
    body1: str
    point1: tuple
    body2: str
    point2: tuple
    stiffness: float
    clutch: ClutchRule
    lock_length: float | None = None
    leg: str | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InputError("name", self.name, "a non-empty string")
        if isinstance(self.stiffness, bool) or not isinstance(self.stiffness, (int, float, np.integer, np.floating)) \
                or not (math.isfinite(self.stiffness) and self.stiffness >= 0.0):
            raise InputError(f"{self.name}.stiffness", self.stiffness, "a finite number >= 0 N/m")
        object.__setattr__(self, "stiffness", float(self.stiffness))
        for field in ("point1", "point2"):
            p = np.asarray(getattr(self, field), dtype=float)
            if p.shape != (2,) or not np.all(np.isfinite(p)):
                raise InputError(f"{self.name}.{field}", getattr(self, field), "two finite numbers (m)")
            object.__setattr__(self, field, (float(p[0]), float(p[1])))
        if not isinstance(self.clutch, ClutchRule):
            raise InputError(f"{self.name}.clutch", self.clutch, "a walkassist.device.clutch rule")
        if self.lock_length is not None:
            if isinstance(self.lock_length, bool) or not (isinstance(self.lock_length, (int, float, np.floating))
                                                          and math.isfinite(self.lock_length) and self.lock_length > 0):
                raise InputError(f"{self.name}.lock_length", self.lock_length, "a finite length > 0 m or None")
            object.__setattr__(self, "lock_length", float(self.lock_length))
        leg = self.leg if self.leg is not None else (leg_of(self.body1) or leg_of(self.body2))
        if leg not in ("r", "l"):
            raise InputError(f"{self.name}.leg", self.leg, "'r' or 'l': the leg whose gait events time the clutch")
        object.__setattr__(self, "leg", leg)

    @property
    def resolved(self) -> bool:
        """Whether the numbers are known (a phase window and a lock)."""
        return isinstance(self.clutch, PhaseWindow) and self.lock_length is not None

    @property
    def layout(self) -> ClutchedBandLayout:
        return ClutchedBandLayout(self.body1, self.body2, self.leg)

    @property
    def parameters(self) -> np.ndarray:
        if not self.resolved:
            raise InputError(f"{self.name}.clutch", self.clutch.record(),
                             "a device worn on a motion first (device.on(gait)): its window and lock come from it")
        return np.array([*self.point1, *self.point2, self.stiffness, self.lock_length, *self.clutch.numbers])

    def with_stiffness(self, stiffness: float) -> "ClutchedBand":
        return replace(self, stiffness=stiffness)

    def with_numbers(self, numbers) -> "ClutchedBand":
        v = [float(x) for x in numbers]
        # IPOPT may end a bound's relaxation (1e-8) below k = 0
        return replace(self, point1=(v[0], v[1]), point2=(v[2], v[3]), stiffness=max(v[4], 0.0), lock_length=v[5],
                       clutch=PhaseWindow(*v[6:9]))

    def mirror(self) -> "ClutchedBand":
        return replace(self, name=mirrored_name(self.name), body1=mirrored_name(self.body1),
                       body2=mirrored_name(self.body2), clutch=self.clutch.mirror(),
                       leg="l" if self.leg == "r" else "r")

    def _length(self, gait, qd: bool = False):
        for field, body in (("body1", self.body1), ("body2", self.body2)):
            if body not in gait.model.body_names:
                raise InputError(f"{self.name}.{field}", body, f"one of {', '.join(gait.model.body_names)}")
        return spring_geometry(gait.model, self.body1, self.point1, self.body2, self.point2, list(gait.q.T),
                               list(gait.qd.T) if qd else None)

    def on(self, gait) -> "ClutchedBand":
        if self.resolved:
            return self
        window = self.clutch.resolve(gait, self.leg)
        length, _, _ = self._length(gait)
        return replace(self, clutch=window, lock_length=value_at_phase(gait, self.leg, window.engage, length))

    def _engagement(self, gait) -> np.ndarray:
        return engagement(frame_phase(gait) - leg_offset(self.leg), *self.clutch.numbers)

    def state(self, gait, smooth: bool = False) -> DeviceState:
        worn = self.on(gait)
        length, speed, _ = worn._length(gait, qd=True)
        share = worn.layout.share(gait.model, worn.parameters, list(gait.q.T), list(gait.qd.T), frame_phase(gait),
                                  smooth)
        engaged = worn._engagement(gait)
        force = engaged * tension(length - worn.lock_length, worn.stiffness, SMOOTH_WIDTH_M if smooth else None)
        return state_from_share(worn, gait, share, length, speed, force, engaged)

    def external_loads(self, gait) -> list:
        """``+F e`` at ``point1`` and ``-F e`` at ``point2`` (ground frame, exact law)."""
        worn = self.on(gait)
        p1, _, _ = gait.model.point_kinematics(worn.body1, worn.point1, gait.q)
        p2, _, _ = gait.model.point_kinematics(worn.body2, worn.point2, gait.q)
        d = p2 - p1
        length = np.linalg.norm(d, axis=1)
        force = worn._engagement(gait) * tension(length - worn.lock_length, worn.stiffness)
        f = force[:, None] * d / length[:, None]
        return [PointForce(worn.body1, worn.point1, f), PointForce(worn.body2, worn.point2, -f)]

    @classmethod
    def from_record(cls, record: dict, field: str = "device") -> "ClutchedBand":
        return cls(record["name"], record["body1"], tuple(record["point1_m"]), record["body2"],
                   tuple(record["point2_m"]), record["stiffness_N_per_m"],
                   rule_from_record(record["clutch"], f"{field}.clutch"), record["lock_length_m"], record.get("leg"))

    def record(self) -> dict:
        return {"kind": self.kind, "name": self.name, "body1": self.body1, "point1_m": list(self.point1),
                "body2": self.body2, "point2_m": list(self.point2), "stiffness_N_per_m": self.stiffness,
                "lock_length_m": self.lock_length, "leg": self.leg, "clutch": self.clutch.record()}

    def opensim_force(self, model, field: str = "device") -> ET.Element:
        for attr in ("body1", "body2"):
            if getattr(self, attr) not in model.body_names:
                raise InputError(f"{field}.{attr}", getattr(self, attr), f"one of {', '.join(model.body_names)}")
        return ET.Comment(f" {self.name}: clutched band {self.body1} -> {self.body2} ({self.stiffness:g} N/m, "
                          f"{self.clutch.record()}) not exported: OpenSim's ClutchedPathSpring engages by a control "
                          "signal and integrates its stretch as a state, not by the gait events and lock used here ")
