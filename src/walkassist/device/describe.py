"""Devices described without code: the records of a study configuration's ``[[devices]]`` tables.

Every description is one device on the right leg, mirrored to the left by default
(``legs = "both"``). Keys (SI units in the names; angles in degrees and phases in % of the gait
cycle at this edge, as a user writes them):

===================  =============================================================================
key                  meaning
===================  =============================================================================
``name``             the device's name (unique); the right and left devices are ``<name>_r``, ``<name>_l``
``kind``             ``"band"``, ``"clutched_band"`` or ``"rotary"``
``legs``             ``"both"`` (default), ``"right"`` or ``"left"``
``u1``, ``v1_m``,    a band's ends in the paper's u-v design space (:mod:`.design_space`), or
``u2``, ``v2_m``     ``body1``, ``point1_m``, ``body2``, ``point2_m``: right-leg bodies and body-frame points (m)
``stiffness_N_per_m``  a band's stiffness (>= 0)
``free_length_m``    a band's free length, or ``d_s`` (paper Eq. 4: ``l_initial (1 + 0.1 d_s)`` on the gait)
``joint``            a rotary spring's joint: a leg joint (``"ankle_angle"``, ``"knee_angle"``,
                     ``"hip_flexion"``), or ``"lumbar_extension"``, ``"neck_flexion"``
``stiffness_N_m_per_rad``  a rotary spring's stiffness (>= 0)
``rest_angle_deg``   an unclutched rotary spring's rest angle
``acts``             ``"above"``, ``"below"`` (one-sided: beyond the rest angle in that direction) or ``"both"``
``clutch``           a table: ``engage``/``release`` as gait events (``"foot_flat"`` ...) or
                     ``engage_pct``/``release_pct`` as % of the leg's cycle, or ``joint``,
                     ``angle_deg``, ``when`` (``"above"``/``"below"``); ``width_pct`` (transition, default 2)
===================  =============================================================================

A clutched device locks its free length or rest angle when its clutch engages (:mod:`.clutch`), so
it takes neither ``free_length_m``/``d_s`` nor ``rest_angle_deg``.

Errors are one :class:`~walkassist.errors.InputError` naming the key (``devices[0].joint``), the
value and what is allowed, raised before anything is computed or written.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..errors import InputError
from .clutch import EVENTS, AngleWindow, ClutchRule, EventWindow, PhaseWindow
from .clutched import ClutchedBand
from .design import FREE_LENGTH_SCALE, D_S_RANGE, initial_length
from .design_space import DesignSpace
from .protocol import Device
from .rotary import ACTS, RotarySpring
from .spring import Spring

KINDS = ("band", "clutched_band", "rotary")
LEGS = {"both": ("r", "l"), "right": ("r",), "left": ("l",)}
#: Joints of a rotary spring: the leg joints (described once, on the right leg) and the trunk's.
LEG_JOINTS = ("hip_flexion", "knee_angle", "ankle_angle")
TRUNK_JOINTS = ("lumbar_extension", "neck_flexion")
_COMMON = {"name", "kind", "legs"}
_POINTS_UV = {"u1", "v1_m", "u2", "v2_m"}
_POINTS_BODY = {"body1", "point1_m", "body2", "point2_m"}
ALLOWED_KEYS = {
    "band": _COMMON | _POINTS_UV | _POINTS_BODY | {"stiffness_N_per_m", "free_length_m", "d_s"},
    "clutched_band": _COMMON | _POINTS_UV | _POINTS_BODY | {"stiffness_N_per_m", "clutch"},
    "rotary": _COMMON | {"joint", "stiffness_N_m_per_rad", "rest_angle_deg", "acts", "clutch"},
}
CLUTCH_KEYS = {"engage", "release", "engage_pct", "release_pct", "joint", "angle_deg", "when", "width_pct"}


def _key(field: str | None, key: str) -> str:
    """``field.key``, or ``key`` alone without a prefix."""
    return key if not field else f"{field}.{key}"


def _number(field: str, value, low: float = -math.inf, high: float = math.inf, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not (low <= value <= high):
        bounds = f">= {low:g}" if high == math.inf else f"in {low:g}-{high:g}"
        raise InputError(field, value, f"a finite number {bounds}{unit}")
    return float(value)


def _choice(field: str, value, allowed) -> str:
    if value not in allowed:
        raise InputError(field, value, f"one of {', '.join(repr(a) for a in allowed)}")
    return value


def check_description(record, field: str = "devices[0]") -> dict:
    """Check one description's keys, types and ranges (what needs no body model); returns it.

    Raises
    ------
    InputError
        Naming ``field.<key>``: an unknown kind or key, a negative stiffness, a clutch window outside
        the cycle, an unknown joint, a missing key.
    """
    if not isinstance(record, dict):
        raise InputError(field, record, "a [[devices]] table")
    kind = _choice(_key(field, "kind"), record.get("kind"), KINDS)
    name = record.get("name")
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "_-" for c in name):
        raise InputError(_key(field, "name"), name, "a non-empty name of letters, digits, '_' and '-'")
    for key in record:
        if key not in ALLOWED_KEYS[kind]:
            raise InputError(_key(field, key), record[key],
                             f"not a key of a {kind}; keys allowed: {', '.join(sorted(ALLOWED_KEYS[kind]))}")
    _choice(_key(field, "legs"), record.get("legs", "both"), tuple(LEGS))
    if kind in ("band", "clutched_band"):
        uv, body = _POINTS_UV & set(record), _POINTS_BODY & set(record)
        if uv and body or not (uv == _POINTS_UV or body == _POINTS_BODY):
            missing = sorted((_POINTS_UV if uv or not body else _POINTS_BODY) - set(record))
            raise InputError(_key(field, f"{missing[0] if missing else 'u1'}"), "<missing>" if missing else sorted(body),
                             "the ends as u1, v1_m, u2, v2_m (design space) or as body1, point1_m, body2, point2_m, "
                             "not both")
        if uv:
            for key in ("u1", "u2"):
                _number(_key(field, key), record[key], 0.0, 1.0)
            for key in ("v1_m", "v2_m"):
                _number(_key(field, key), record[key], -0.05, 0.05, " m")
        else:
            for key in ("point1_m", "point2_m"):
                point = record[key]
                if not isinstance(point, list) or len(point) != 2:
                    raise InputError(_key(field, key), point, "two numbers [x, y], m, in the body frame")
                for i, x in enumerate(point):
                    _number(_key(field, f"{key}[{i}]"), x, -1.0, 1.0, " m")
            for key in ("body1", "body2"):
                if not isinstance(record[key], str):
                    raise InputError(_key(field, key), record[key], "a body name (right leg: thigh_r ...)")
        _number(_key(field, "stiffness_N_per_m"), _required(record, "stiffness_N_per_m", field), 0.0, 1e6, " N/m")
    if kind == "band":
        if ("free_length_m" in record) == ("d_s" in record):
            raise InputError(_key(field, "free_length_m"), record.get("free_length_m", "<missing>"),
                             "a free length in m, or d_s (paper Eq. 4), one of the two")
        if "free_length_m" in record:
            _number(_key(field, "free_length_m"), record["free_length_m"], 1e-3, 3.0, " m")
        else:
            _number(_key(field, "d_s"), record["d_s"], *D_S_RANGE)
    if kind == "clutched_band":
        _check_clutch(_required(record, "clutch", field), _key(field, "clutch"))
    if kind == "rotary":
        joint = _required(record, "joint", field)
        if not isinstance(joint, str) or joint not in LEG_JOINTS + TRUNK_JOINTS:
            raise InputError(_key(field, "joint"), joint, f"one of {', '.join(LEG_JOINTS + TRUNK_JOINTS)} "
                             "(a leg joint is described on the right leg, mirrored by legs)")
        _number(_key(field, "stiffness_N_m_per_rad"), _required(record, "stiffness_N_m_per_rad", field), 0.0, 1e5,
                " N m/rad")
        _choice(_key(field, "acts"), record.get("acts", "both"), ACTS)
        if "clutch" in record:
            if "rest_angle_deg" in record:
                raise InputError(_key(field, "rest_angle_deg"), record["rest_angle_deg"],
                                 "no rest angle for a clutched spring (it locks the joint angle at engagement)")
            _check_clutch(record["clutch"], _key(field, "clutch"))
        else:
            _number(_key(field, "rest_angle_deg"), _required(record, "rest_angle_deg", field), -180.0, 180.0, " deg")
    return record


def joint_in_clutch(record: dict) -> str | None:
    """The joint of a description's joint-angle clutch rule, if it has one."""
    clutch = record.get("clutch")
    return clutch.get("joint") if isinstance(clutch, dict) else None


def _required(record: dict, key: str, field: str):
    if key not in record:
        raise InputError(_key(field, key), "<missing>", "a required key of this kind")
    return record[key]


def _check_clutch(table, field: str) -> ClutchRule:
    """The clutch rule of a ``clutch`` table (coordinates of leg joints on the right leg)."""
    if not isinstance(table, dict):
        raise InputError(field, table, "a table with engage/release (events), engage_pct/release_pct, or joint/angle_deg")
    for key in table:
        if key not in CLUTCH_KEYS:
            raise InputError(_key(field, key), table[key], f"one of {', '.join(sorted(CLUTCH_KEYS))}")
    width = 0.01 * _number(_key(field, "width_pct"), table.get("width_pct", 2.0), 0.01, 25.0, " % of the cycle")
    kinds = [k for k, keys in (("events", ("engage", "release")), ("phase", ("engage_pct", "release_pct")),
                               ("angle", ("joint", "angle_deg"))) if any(x in table for x in keys)]
    if len(kinds) != 1:
        raise InputError(field, sorted(table), "one rule: engage and release (gait events), engage_pct and "
                                               "release_pct (% of the cycle), or joint, angle_deg and when")
    if kinds[0] == "events":
        for key in ("engage", "release"):
            _choice(_key(field, key), _required(table, key, field), EVENTS)
        if table["engage"] == table["release"]:
            raise InputError(_key(field, "release"), table["release"], "an event other than engage's")
        return EventWindow(table["engage"], table["release"], width)
    if kinds[0] == "phase":
        values = []
        for key in ("engage_pct", "release_pct"):
            value = _required(table, key, field)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < 100.0:
                raise InputError(_key(field, key), value, "a phase in [0, 100) % of the gait cycle")
            values.append(0.01 * value)
        span = (values[1] - values[0]) % 1.0
        if 2.0 * width > span:
            raise InputError(_key(field, "width_pct"), 100.0 * width, f"at most half the window ({100.0 * span:.3g} % "
                             "of the cycle from engage_pct to release_pct)")
        return PhaseWindow(values[0], values[1], width)
    joint = _required(table, "joint", field)
    if joint not in LEG_JOINTS + TRUNK_JOINTS:
        raise InputError(_key(field, "joint"), joint, f"one of {', '.join(LEG_JOINTS + TRUNK_JOINTS)}")
    angle = _number(_key(field, "angle_deg"), _required(table, "angle_deg", field), -179.0, 179.0, " deg")
    when = _choice(_key(field, "when"), table.get("when", "above"), ("above", "below"))
    return AngleWindow(joint + "_r" if joint in LEG_JOINTS else joint, math.radians(angle), when, width)


def check_descriptions(records, field: str = "devices") -> list[dict]:
    """Check every description (:func:`check_description`) and that the names are distinct."""
    if not isinstance(records, list):
        raise InputError(field, records, "an array of [[devices]] tables")
    names = []
    for i, record in enumerate(records):
        check_description(record, f"{field}[{i}]")
        if record["name"] in names:
            raise InputError(f"{field}[{i}].name", record["name"], "a name no other device has")
        names.append(record["name"])
    return records


def build_devices(model, record: dict, gait=None, field: str = "devices[0]", stiffness: float | None = None) -> tuple:
    """The devices of one description on ``model``: the right leg's and, by default, its mirror.

    Parameters
    ----------
    model : HumanModel
    record : dict
        A description (module docstring).
    gait : walkassist.gait.Gait, optional
        Needed only for a band's ``d_s`` (its ``l_initial``).
    field : str
        The description's key path in error messages.
    stiffness : float, optional
        Replaces the description's stiffness (N/m or N m/rad): a sweep's condition.

    Returns
    -------
    tuple of Device
        One per leg of ``legs`` (right first).
    """
    check_description(record, field)
    kind, name, legs = record["kind"], record["name"], LEGS[record.get("legs", "both")]
    devices: list[Device] = []
    if kind == "rotary":
        joint = record["joint"]
        coordinate = joint + "_r" if joint in LEG_JOINTS else joint
        if coordinate not in model.coordinate_names:
            raise InputError(_key(field, "joint"), joint, f"a joint of this body ({', '.join(model.coordinate_names[3:])})")
        k = record["stiffness_N_m_per_rad"] if stiffness is None else stiffness
        clutch = _check_clutch(record["clutch"], _key(field, "clutch")) if "clutch" in record else None
        rest = None if clutch is not None else math.radians(record["rest_angle_deg"])
        right = RotarySpring(f"{name}_r", coordinate, k, rest, record.get("acts", "both"), clutch,
                             None if joint in LEG_JOINTS else "r")
    else:
        if _POINTS_UV <= set(record):
            space = DesignSpace(model)
            body1, point1 = space.point(record["u1"], record["v1_m"], "r")
            body2, point2 = space.point(record["u2"], record["v2_m"], "r")
        else:
            body1, point1, body2, point2 = (record["body1"], tuple(record["point1_m"]), record["body2"],
                                            tuple(record["point2_m"]))
            for key, body in (("body1", body1), ("body2", body2)):
                if body not in model.body_names or body.endswith("_l"):
                    right_bodies = [b for b in model.body_names if not b.endswith("_l")]
                    raise InputError(_key(field, key), body, f"one of {', '.join(right_bodies)} (the right leg's; "
                                     "mirrored by legs)")
        if body1 == body2:
            raise InputError(_key(field, "body2"), body2, "a body other than body1's (both ends on one body carry no load)")
        k = record["stiffness_N_per_m"] if stiffness is None else stiffness
        if kind == "clutched_band":
            clutch = _check_clutch(record["clutch"], _key(field, "clutch"))
            right = ClutchedBand(f"{name}_r", body1, point1, body2, point2, k, clutch,
                                 leg=None if body1.endswith("_r") or body2.endswith("_r") else "r")
        else:
            if "free_length_m" in record:
                rest = record["free_length_m"]
            elif gait is None:
                raise InputError(_key(field, "d_s"), record["d_s"], "a free_length_m instead, or a gait to take "
                                 "l_initial from (paper Eq. 4)")
            else:
                rest = initial_length(gait, body1, point1, body2, point2, "r") * (1.0 + FREE_LENGTH_SCALE * record["d_s"])
            right = Spring(f"{name}_r", body1, point1, body2, point2, k, rest)
    joint = joint_in_clutch(record)
    if joint is not None and (joint + "_r" if joint in LEG_JOINTS else joint) not in model.coordinate_names:
        raise InputError(_key(field, "clutch.joint"), joint, f"a joint of this body ({', '.join(model.coordinate_names[3:])})")
    left = right.mirror()
    if left.layout == right.layout:  # on the trunk or between pelvis and trunk: its own mirror
        return (replace(right, name=name),)
    if "l" in legs:
        devices.append(left)
    if "r" in legs:
        devices.insert(0, right)
    return tuple(devices)


def stiffness_unit(record: dict) -> str:
    """The unit of a description's stiffness: ``"N/m"`` or ``"N m/rad"``."""
    return "N m/rad" if record["kind"] == "rotary" else "N/m"


