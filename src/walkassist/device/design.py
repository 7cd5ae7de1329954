"""A device design in the paper's variables (u1, v1, u2, v2, d_s, k) and the one builder of its
left/right pair of springs.

Notes
-----
The two ends sit at design-space points ``(u1, v1)`` and ``(u2, v2)`` (:mod:`.design_space`), the
same on both legs (mirrored by body, not by sign). Each leg's free length follows the paper's
Eq. 4, ``l_s = l_initial (1 + 0.1 d_s)``, with ``l_initial`` that leg's spring length at its own
initial contact (t = 0 for the right leg, T/2 for the left), or is given in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .design_space import SIDES, DesignSpace, check_uv
from ..core.checks import validate_scalar
from .spring import Spring

#: Free length range of the paper's Eq. 4: l_s = l_initial (1 + FREE_LENGTH_SCALE d_s), d_s in [-1, 1].
FREE_LENGTH_SCALE = 0.1
D_S_RANGE = (-1.0, 1.0)


@dataclass(frozen=True)
class Attachment:
    """Where a spring's two ends sit in the u-v design space (the same on both legs).

    Attributes
    ----------
    u1, u2 : float
        Design-space coordinate of each end, in [0, 1].
    v1, v2 : float
        Perpendicular offsets, m, in [-0.05, 0.05].
    """

    u1: float
    v1: float
    u2: float
    v2: float

    def __post_init__(self):
        for end in ("1", "2"):
            u = validate_scalar(f"u{end}", getattr(self, f"u{end}"))
            v = validate_scalar(f"v{end}", getattr(self, f"v{end}"))
            check_uv(u, v, f"u{end}", f"v{end}")
            object.__setattr__(self, f"u{end}", u)
            object.__setattr__(self, f"v{end}", v)

    @classmethod
    def of(cls, placement, field: str = "placement") -> "Attachment":
        """The attachment of any object with ``u1, v1, u2, v2`` attributes (a :class:`Design`, a
        step-1 result), or of a file record with ``u1, v1_m, u2, v2_m`` (m)."""
        if isinstance(placement, Attachment):
            return placement
        if isinstance(placement, dict):
            missing = [k for k in ("u1", "v1_m", "u2", "v2_m") if k not in placement]
            if missing:
                raise InputError(field, sorted(placement), f"a record with u1, v1_m, u2, v2_m (missing {', '.join(missing)})")
            return cls(placement["u1"], placement["v1_m"], placement["u2"], placement["v2_m"])
        if all(hasattr(placement, name) for name in ("u1", "v1", "u2", "v2")):
            return cls(placement.u1, placement.v1, placement.u2, placement.v2)
        raise InputError(field, placement, "a placement with u1, v1, u2, v2 (e.g. a Design or a step-1 result)")

    def springs(self, space: DesignSpace, stiffness: float, free_lengths) -> tuple[Spring, Spring]:
        """The right and left springs of this attachment (:func:`spring_pair`)."""
        return spring_pair(space, self.u1, self.v1, self.u2, self.v2, stiffness, free_lengths)

    def as_record(self) -> dict:
        """``u1, v1_m, u2, v2_m`` for a file."""
        return {"u1": self.u1, "v1_m": self.v1, "u2": self.u2, "v2_m": self.v2}


@dataclass(frozen=True)
class Design:
    """A device design in the paper's variables.

    Attributes
    ----------
    u1, u2 : float
        Design-space coordinate of each end, in [0, 1].
    v1, v2 : float
        Perpendicular offsets, m, in [-0.05, 0.05].
    d_s : float
        Free-length variable in [-1, 1]: ``l_s = l_initial (1 + 0.1 d_s)`` (paper Eq. 4).
    stiffness : float
        ``k`` >= 0, N/m.
    """

    u1: float
    v1: float
    u2: float
    v2: float
    d_s: float
    stiffness: float

    def __post_init__(self):
        check_uv(validate_scalar("u1", self.u1), validate_scalar("v1", self.v1), "u1", "v1")
        check_uv(validate_scalar("u2", self.u2), validate_scalar("v2", self.v2), "u2", "v2")
        validate_scalar("d_s", self.d_s, *D_S_RANGE)
        validate_scalar("stiffness", self.stiffness, 0.0, np.inf, " N/m")

    @property
    def attachment(self) -> Attachment:
        """The two ends, ``(u1, v1, u2, v2)``."""
        return Attachment(self.u1, self.v1, self.u2, self.v2)


def initial_contact_time(gait, side: str) -> float:
    """Initial contact of leg ``side``: t = 0 (right) or T/2 (left, half a cycle later), s."""
    if side not in SIDES:
        raise InputError("side", side, "'r' or 'l'")
    return float(gait.time[0]) if side == "r" else float(gait.time[0] + 0.5 * gait.stride_time)


def spring_length(gait, body1: str, point1, body2: str, point2) -> np.ndarray:
    """Distance between two body-fixed points over the gait, (frames,), m."""
    p1, _, _ = gait.model.point_kinematics(body1, point1, gait.q)
    p2, _, _ = gait.model.point_kinematics(body2, point2, gait.q)
    return np.linalg.norm(p2 - p1, axis=1)


def initial_length(gait, body1: str, point1, body2: str, point2, side: str) -> float:
    """``l_initial``: the spring length at leg ``side``'s initial contact, m.

    The left leg's contact at T/2 may fall between frames; the length is then interpolated
    linearly in time between the two neighbouring frames.
    """
    length = spring_length(gait, body1, point1, body2, point2)
    return float(np.interp(initial_contact_time(gait, side), gait.time, length))


def spring_pair(space: DesignSpace, u1: float, v1: float, u2: float, v2: float, stiffness: float,
                free_lengths) -> tuple[Spring, Spring]:
    """The right and left springs with ends at ``(u1, v1)`` and ``(u2, v2)``: the one builder of a pair.

    Parameters
    ----------
    space : DesignSpace
        The u-v map of the body that wears the springs.
    u1, u2 : float
        Design-space coordinates, in [0, 1].
    v1, v2 : float
        Offsets, m.
    stiffness : float
        N/m.
    free_lengths : pair of float
        Right and left free lengths, m.

    Returns
    -------
    tuple of Spring
        ``device_r`` on the right leg's bodies, ``device_l`` on the left leg's.
    """
    springs = []
    for side, rest in zip(SIDES, free_lengths):
        body1, point1 = space.point(u1, v1, side)
        body2, point2 = space.point(u2, v2, side)
        springs.append(Spring(f"device_{side}", body1, point1, body2, point2, float(stiffness), float(rest)))
    return springs[0], springs[1]


def springs_for_design(gait, design: Design, space: DesignSpace | None = None,
                       free_length: float | None = None) -> tuple[Spring, Spring]:
    """The right and left springs of ``design`` on ``gait``'s model.

    Parameters
    ----------
    gait : walkassist.gait.Gait
    design : Design
    space : DesignSpace, optional
        Reused if given (built from ``gait.model`` otherwise).
    free_length : float, optional
        One physical free length (m) for both legs, overriding ``design.d_s``; by default each
        leg has ``l_s = l_initial (1 + 0.1 d_s)`` with its own ``l_initial``.
    """
    space = space or DesignSpace(gait.model)
    if free_length is None:
        lengths = [initial_length(gait, *space.point(design.u1, design.v1, side), *space.point(design.u2, design.v2, side),
                                  side) * (1.0 + FREE_LENGTH_SCALE * design.d_s) for side in SIDES]
    else:
        lengths = [validate_scalar("free_length", free_length, 0.0, np.inf, " m")] * 2
    return spring_pair(space, design.u1, design.v1, design.u2, design.v2, design.stiffness, lengths)
