"""Clutches: when a clutched device carries load, the gait events that time it, and the lock.

Notes
-----
**Phase of a leg.** ``phi = ((t - t_c) / T) mod 1`` with ``T`` the stride time and ``t_c`` the
leg's initial contact: ``t = 0`` for the right leg, ``T/2`` for the left (the package's
convention, :func:`walkassist.device.design.initial_contact_time`).

**Engagement.** A clutch is engaged in a window ``[phi_on, phi_off]`` of its leg's phase, with
smooth transitions of width ``w`` (fractions of the cycle):

    x = (phi - phi_on) mod 1,      L = (phi_off - phi_on) mod 1,
    e(phi) = S(x / w) S((L - x) / w),

``S`` the quintic smoothstep clamped to [0, 1] (:func:`walkassist.core.backend.smoothstep`):
``e = 0`` outside the window, ``e = 1`` in ``[phi_on + w, phi_off - w]``, C2 everywhere. It needs
``0 < w <= L / 2``; a window may wrap past the end of the cycle (``phi_off < phi_on``).

**Lock.** The device locks when its clutch engages, at ``phi_on``: a clutched band's free length
is its length at that instant, a clutched rotary spring's rest angle the joint angle then. So the
device carries no load at the instant of engagement and its force is continuous there, and the
engagement ramp only shapes the release. On a sampled motion the value at ``phi_on`` is the
linear interpolation between the two neighbouring frames (``numpy.interp`` in time).

**Rules.** :class:`PhaseWindow` states the phases. :class:`EventWindow` names gait events of
the same leg, found from the contact forces of a motion (:func:`gait_events`): ``heel_strike``
and ``toe_off`` bound the longest interval in which the foot's vertical force exceeds
:data:`~walkassist.model.contact.CONTACT_THRESHOLD_N` (stance), ``foot_flat`` starts the longest
such interval of the forefoot contact point (``toe``), ``heel_off`` ends that of the heel.
:class:`AngleWindow` engages while a joint angle is above (or below) a threshold: the longest
such interval of the motion. Event and angle rules are resolved on a motion to a
:class:`PhaseWindow` (:meth:`ClutchRule.resolve`); in the gait prediction the resolved window is
a parameter of the NLP, updated from each solution until the motion's events and the window agree
(:mod:`walkassist.gait.problems.predict`).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..core import backend as B
from ..core.periodic import positive_runs
from ..errors import InputError
from ..model.contact import CONTACT_THRESHOLD_N
from .protocol import mirrored_name

#: The gait events a clutch may be timed by (module Notes).
EVENTS = ("heel_strike", "foot_flat", "heel_off", "toe_off")
#: Default width of the engagement transitions, fraction of the cycle (2 %: two node intervals of a
#: 50-interval half cycle, about 22 ms at 1.1 s strides).
DEFAULT_TRANSITION = 0.02
#: Which way a joint-angle rule or a one-sided rotary spring acts: above or below its angle.
ANGLE_SIDES = ("above", "below")
SIDES = ("r", "l")


def leg_offset(side: str) -> float:
    """Phase of leg ``side``'s initial contact in the right leg's cycle: 0 (right) or 0.5 (left)."""
    if side not in SIDES:
        raise InputError("side", side, "'r' or 'l'")
    return 0.0 if side == "r" else 0.5


def engagement(phase, engage, release, width):
    """The clutch's engagement ``e`` in [0, 1] at the leg's phase ``phase`` (module Notes).

    Parameters
    ----------
    phase : array_like or casadi expression
        Phase of the device's leg, fraction of its cycle (any real number; taken mod 1).
    engage, release, width : float or casadi expression
        ``phi_on``, ``phi_off`` and ``w``, fractions of the cycle.
    """
    if not B.is_symbolic(phase):
        phase = np.asarray(phase, dtype=float)
    x = phase - engage
    x = x - B.floor(x)
    span = release - engage
    span = span - B.floor(span)
    return B.smoothstep(x / width) * B.smoothstep((span - x) / width)


def _fraction(field: str, value, low: float, high: float, closed_high: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or not (low <= value < high or (closed_high and value == high)):
        bracket = "]" if closed_high else ")"
        raise InputError(field, value, f"a fraction of the gait cycle in [{low:g}, {high:g}{bracket}")
    return float(value)


class ClutchRule(ABC):
    """When a clutch is engaged (module Notes). Subclasses are frozen dataclasses.

    Attributes
    ----------
    width : float
        Transition width ``w``, fraction of the cycle.
    """

    width: float

    @abstractmethod
    def resolve(self, gait, side: str) -> "PhaseWindow":
        """The window of this rule on ``gait`` for leg ``side``."""

    def mirror(self) -> "ClutchRule":
        """The rule of the other leg's device (phases and events are of the device's own leg)."""
        return self

    @abstractmethod
    def record(self) -> dict:
        """JSON-ready record (units in the keys)."""


def _check_width(width, field: str = "clutch.width") -> float:
    return _fraction(field, width, 1e-4, 0.25, closed_high=True)


@dataclass(frozen=True)
class PhaseWindow(ClutchRule):
    """Engaged from ``engage`` to ``release``, fractions of the device's leg's cycle (0 = its initial contact).

    Raises
    ------
    InputError
        Naming ``clutch.engage`` or ``clutch.release`` for a phase outside [0, 1) (a window
        outside the cycle), ``clutch.width`` for a transition wider than half the window.
    """

    engage: float
    release: float
    width: float = DEFAULT_TRANSITION

    def __post_init__(self):
        object.__setattr__(self, "engage", _fraction("clutch.engage", self.engage, 0.0, 1.0))
        object.__setattr__(self, "release", _fraction("clutch.release", self.release, 0.0, 1.0))
        object.__setattr__(self, "width", _check_width(self.width))
        if self.engage == self.release:
            raise InputError("clutch.release", self.release, "a phase other than clutch.engage (an empty window)")
        if 2.0 * self.width > self.span:
            raise InputError("clutch.width", self.width,
                             f"at most half the window ({self.span:.4g} of the cycle from engage to release)")

    @property
    def span(self) -> float:
        """Window length ``(release - engage) mod 1``, fraction of the cycle."""
        return (self.release - self.engage) % 1.0

    @property
    def numbers(self) -> tuple[float, float, float]:
        """``(engage, release, width)``: the window's numbers in a device's parameters."""
        return self.engage, self.release, self.width

    def resolve(self, gait, side: str) -> "PhaseWindow":
        return self

    def record(self) -> dict:
        return {"rule": "phase", "engage_pct": 100.0 * self.engage, "release_pct": 100.0 * self.release,
                "width_pct": 100.0 * self.width}


@dataclass(frozen=True)
class EventWindow(ClutchRule):
    """Engaged from one gait event of the device's leg to another (:data:`EVENTS`, module Notes)."""

    engage: str = "foot_flat"
    release: str = "toe_off"
    width: float = DEFAULT_TRANSITION

    def __post_init__(self):
        for field in ("engage", "release"):
            if getattr(self, field) not in EVENTS:
                raise InputError(f"clutch.{field}", getattr(self, field), f"one of {', '.join(EVENTS)}")
        if self.engage == self.release:
            raise InputError("clutch.release", self.release, "an event other than clutch.engage")
        object.__setattr__(self, "width", _check_width(self.width))

    def resolve(self, gait, side: str) -> PhaseWindow:
        events = gait_events(gait, side)
        window = (events[self.engage], events[self.release])
        span = (window[1] - window[0]) % 1.0
        if 2.0 * self.width > span:
            raise InputError("clutch", f"{self.engage} at {100 * window[0]:.1f} %, {self.release} at "
                             f"{100 * window[1]:.1f} %", f"a window longer than twice the transition width "
                             f"({100 * self.width:g} % of the cycle) on this motion")
        return PhaseWindow(*window, self.width)

    def record(self) -> dict:
        return {"rule": "events", "engage_event": self.engage, "release_event": self.release,
                "width_pct": 100.0 * self.width}


@dataclass(frozen=True)
class AngleWindow(ClutchRule):
    """Engaged while the joint coordinate ``coordinate`` is above (or below) ``angle`` (rad): on a
    motion, the longest such interval of the cycle."""

    coordinate: str
    angle: float
    when: str = "above"
    width: float = DEFAULT_TRANSITION

    def __post_init__(self):
        if not isinstance(self.coordinate, str):
            raise InputError("clutch.joint", self.coordinate, "a joint coordinate name")
        if isinstance(self.angle, bool) or not isinstance(self.angle, (int, float)) or not abs(self.angle) < math.pi:
            raise InputError("clutch.angle", self.angle, "a finite angle in (-180, 180) deg")
        if self.when not in ANGLE_SIDES:
            raise InputError("clutch.when", self.when, "'above' or 'below'")
        object.__setattr__(self, "angle", float(self.angle))
        object.__setattr__(self, "width", _check_width(self.width))

    def mirror(self) -> "AngleWindow":
        return AngleWindow(mirrored_name(self.coordinate), self.angle, self.when, self.width)

    def resolve(self, gait, side: str) -> PhaseWindow:
        names = gait.model.coordinate_names
        if self.coordinate not in names[3:]:
            raise InputError("clutch.joint", self.coordinate, f"one of {', '.join(names[3:])}")
        sign = 1.0 if self.when == "above" else -1.0
        phase, values = _leg_samples(gait, side, gait.q[:, names.index(self.coordinate)])
        runs = positive_runs(phase, sign * (values - self.angle))
        if not runs:
            raise InputError("clutch.angle", self.angle, f"an angle that {self.coordinate} passes {self.when} on this "
                             f"motion (range {np.degrees(values.min()):.1f} to {np.degrees(values.max()):.1f} deg)")
        start, end = max(runs, key=lambda r: r[1] - r[0])
        if end - start >= 1.0 or 2.0 * self.width > end - start:
            raise InputError("clutch.angle", self.angle, f"an angle that {self.coordinate} passes {self.when} for "
                             f"longer than twice the transition width and not the whole cycle on this motion")
        return PhaseWindow(start % 1.0, end % 1.0, self.width)

    def record(self) -> dict:
        return {"rule": "angle", "joint": self.coordinate, "angle_rad": self.angle, "when": self.when,
                "width_pct": 100.0 * self.width}


def rule_from_record(record: dict, field: str = "clutch") -> ClutchRule:
    """The rule of a :meth:`ClutchRule.record` (as in a gait's files)."""
    kind = record.get("rule") if isinstance(record, dict) else None
    width = 0.01 * record.get("width_pct", 100.0 * DEFAULT_TRANSITION) if isinstance(record, dict) else None
    if kind == "phase":
        return PhaseWindow(0.01 * record["engage_pct"], 0.01 * record["release_pct"], width)
    if kind == "events":
        return EventWindow(record["engage_event"], record["release_event"], width)
    if kind == "angle":
        return AngleWindow(record["joint"], record["angle_rad"], record["when"], width)
    raise InputError(f"{field}.rule", kind, "'phase', 'events' or 'angle'")


# ---------------------------------------------------------------------------- gait events
def _leg_samples(gait, side: str, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``values`` over one cycle of leg ``side``: its phases in [0, 1] (first and last frame are one
    instant) and the values there, interpolated periodically in time for the left leg."""
    time = np.asarray(gait.time, dtype=float)
    period = float(time[-1] - time[0])
    phase = (time - time[0]) / period
    if leg_offset(side) == 0.0:
        return phase, np.asarray(values, dtype=float)
    shifted = time[0] + (phase + 0.5) * period
    return phase, np.interp(shifted, time[:-1], np.asarray(values, dtype=float)[:-1], period=period)


def gait_events(gait, side: str) -> dict[str, float]:
    """Phases of leg ``side``'s gait events on a motion with the contact model's forces (module Notes).

    Parameters
    ----------
    gait : walkassist.gait.Gait
        With ``contact_forces`` per contact point (``"r_heel"``, ``"r_toe"`` ...).
    side : str
        ``"r"`` or ``"l"``.

    Returns
    -------
    dict
        :data:`EVENTS` -> phase of the leg's cycle in [0, 1).

    Raises
    ------
    InputError
        If the gait has no heel and forefoot (``toe``) contact forces of that leg, or the leg is
        never (or always) loaded.
    """
    keys = [f"{side}_heel", f"{side}_toe"]
    forces = getattr(gait, "contact_forces", {}) or {}
    if not all(k in forces for k in keys):
        raise InputError("gait.contact_forces", sorted(forces),
                         f"the contact model's forces at {keys[0]} and {keys[1]} (a predicted or tracked gait) "
                         "to find the gait events of a clutch")
    total = sum(f[:, 1] for k, f in forces.items() if k.startswith(f"{side}_"))
    events = {}
    for name, values, event_start, event_end in (("foot", total, "heel_strike", "toe_off"),
                                                 ("heel", forces[keys[0]][:, 1], None, "heel_off"),
                                                 ("toe", forces[keys[1]][:, 1], "foot_flat", None)):
        phase, samples = _leg_samples(gait, side, values)
        runs = positive_runs(phase, samples - CONTACT_THRESHOLD_N)
        if not runs or runs == [(0.0, 1.0)]:
            raise InputError("gait.contact_forces", f"{side}_{name}",
                             f"a contact that is loaded above {CONTACT_THRESHOLD_N:g} N for part of the cycle only")
        start, end = max(runs, key=lambda r: r[1] - r[0])
        if event_start:
            events[event_start] = start % 1.0
        if event_end:
            events[event_end] = end % 1.0
    return {name: events[name] for name in EVENTS}


def value_at_phase(gait, side: str, phase: float, values: np.ndarray) -> float:
    """``values`` (one per frame) at the phase ``phase`` of leg ``side``: linear interpolation in time."""
    time = np.asarray(gait.time, dtype=float)
    period = float(time[-1] - time[0])
    t = time[0] + ((phase + leg_offset(side)) % 1.0) * period
    return float(np.interp(t, time, np.asarray(values, dtype=float)))
