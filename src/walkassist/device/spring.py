"""The tension spring: a linear, tension-only spring between two body-fixed points, its law and
geometry written once for NumPy and CasADi, and its OpenSim equivalent (``PathSpring``).

A spring between ground points ``p1`` (on ``body1``) and ``p2`` (on ``body2``) with length
``l = |p2 - p1|`` and unit vector ``e = (p2 - p1) / l`` pulls its ends together: it applies
``+F e`` at ``p1`` and ``-F e`` at ``p2``. Its generalized force is

    Q = J1^T (F e) - J2^T (F e) = -F (dl/dq)^T,      dl/dq = e^T (J2 - J1),

with ``J1``, ``J2`` the point Jacobians. The human's share of the inverse dynamics of a motion
with springs is ``tau_human = tau - sum Q = tau + sum F dl/dq``. A rigid motion of the whole
body does not change ``l``, so ``dl/dq`` vanishes for the three pelvis coordinates.

The functions here are written once on :mod:`walkassist.core.backend` and the multibody recursion,
so the device's evaluation on a fixed motion (:mod:`walkassist.device.assist`, NumPy columns over
frames) and the gait prediction with springs (:mod:`walkassist.gait.nlp`, CasADi symbols)
evaluate the same equations.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace

import numpy as np

from ..core import backend as B
from ..core.checks import finite_number
from ..errors import InputError
from ..model import PointForce
from ..model import multibody as mb
from ..model.opensim import fmt, vec
from .protocol import Device, Layout, mirrored_name

#: The other leg's body (``thigh_r`` <-> ``thigh_l``); pelvis, trunk and head are their own.
mirrored_body = mirrored_name

#: Default softplus width of the smooth spring law, m (force error at most k w ln 2).
SMOOTH_WIDTH_M = 1e-3
#: The numbers that describe one spring given its two bodies, in this order (units m, m, m, m,
#: N/m, m): :func:`spring_parameters`.
SPRING_PARAMETERS = ("point1_x", "point1_y", "point2_x", "point2_y", "stiffness", "free_length")


class BandLayout(tuple, Layout):
    """The layout of a band (:mod:`.protocol`): ``(body1, body2)``, a tuple (equal to the plain pair
    of body names that gait NLPs were built for before there were other kinds)."""

    __slots__ = ()
    parameter_names = SPRING_PARAMETERS

    def __new__(cls, body1: str, body2: str):
        return super().__new__(cls, (str(body1), str(body2)))

    def __getnewargs__(self):
        return tuple(self)

    @property
    def body1(self) -> str:
        return self[0]

    @property
    def body2(self) -> str:
        return self[1]

    def share(self, model, numbers, q, qd=None, phase=None, smooth: bool = True) -> list:
        """``F dl/dq`` (:func:`spring_share` of this one spring; the smooth law's width :data:`SMOOTH_WIDTH_M`)."""
        p1x, p1y, p2x, p2y, stiffness, free_length = (numbers[i] for i in range(len(SPRING_PARAMETERS)))
        length, _, dl_dq = spring_geometry(model, self[0], (p1x, p1y), self[1], (p2x, p2y), q)
        force = tension(length - free_length, stiffness, SMOOTH_WIDTH_M if smooth else None)
        return [force * d for d in dl_dq]

    def mirror(self) -> "BandLayout":
        return BandLayout(mirrored_body(self[0]), mirrored_body(self[1]))


@dataclass(frozen=True)
class Spring(Device):
    """One spring, as OpenSim's PathSpring sees it (``model.to_opensim(path, devices=[...])``): the
    paper's band, kind ``"band"`` of the device protocol (:mod:`.protocol`).

    Attributes
    ----------
    name : str
    body1, body2 : str
        Model bodies of the two ends.
    point1, point2 : tuple of float
        Attachment points in the body frames, m.
    stiffness : float
        ``k``, N/m.
    resting_length : float
        Free length ``l_s``, m (OpenSim: tension = k max(0, l - l_s)).
    """

    name: str
    body1: str
    point1: tuple[float, float]
    body2: str
    point2: tuple[float, float]
    stiffness: float
    resting_length: float

    def __post_init__(self):
        finite_number(f"{self.name}.stiffness", self.stiffness, 0.0, allowed="a finite number >= 0 N/m")
        finite_number(f"{self.name}.resting_length", self.resting_length, 0.0, allowed="a finite number >= 0 m")
        for field in ("point1", "point2"):
            p = np.asarray(getattr(self, field), dtype=float)
            if p.shape != (2,) or not np.all(np.isfinite(p)):
                raise InputError(f"{self.name}.{field}", getattr(self, field), "two finite numbers (m)")

    kind = "band"

    @property
    def parameters(self) -> np.ndarray:
        """The spring's numbers in the order of :data:`SPRING_PARAMETERS` (m, N/m)."""
        return np.array([*self.point1, *self.point2, self.stiffness, self.resting_length], dtype=float)

    @property
    def layout(self) -> BandLayout:
        return BandLayout(self.body1, self.body2)

    def with_stiffness(self, stiffness: float) -> "Spring":
        return replace(self, stiffness=stiffness)

    def with_numbers(self, numbers) -> "Spring":
        p1x, p1y, p2x, p2y, stiffness, free_length = (float(x) for x in numbers)
        # IPOPT may end a bound's relaxation (1e-8) below k = 0
        return replace(self, point1=(p1x, p1y), point2=(p2x, p2y), stiffness=max(stiffness, 0.0),
                       resting_length=free_length)

    def mirror(self) -> "Spring":
        return replace(self, name=mirrored_name(self.name), body1=mirrored_body(self.body1),
                       body2=mirrored_body(self.body2))

    def state(self, gait, smooth: bool = False) -> "SpringState":
        """:func:`spring_state` with the exact law, or the smooth law's width :data:`SMOOTH_WIDTH_M`."""
        return spring_state(gait, self, SMOOTH_WIDTH_M if smooth else None)

    def external_loads(self, gait) -> list:
        """``+F e`` at ``point1`` and ``-F e`` at ``point2`` (ground frame, exact law)."""
        p1, _, _ = gait.model.point_kinematics(self.body1, self.point1, gait.q)
        p2, _, _ = gait.model.point_kinematics(self.body2, self.point2, gait.q)
        d = p2 - p1
        length = np.linalg.norm(d, axis=1)
        f = tension(length - self.resting_length, self.stiffness)[:, None] * d / length[:, None]
        return [PointForce(self.body1, self.point1, f), PointForce(self.body2, self.point2, -f)]

    @classmethod
    def from_record(cls, record: dict, field: str = "device") -> "Spring":
        return cls(record["name"], record["body1"], tuple(record["point1_m"]), record["body2"],
                   tuple(record["point2_m"]), record["stiffness_N_per_m"], record["free_length_m"])

    def record(self) -> dict:
        return {"kind": self.kind, "name": self.name, "body1": self.body1, "point1_m": [float(x) for x in self.point1],
                "body2": self.body2, "point2_m": [float(x) for x in self.point2],
                "stiffness_N_per_m": float(self.stiffness), "free_length_m": float(self.resting_length)}

    def opensim_force(self, model, field: str = "spring") -> ET.Element:
        """The spring as an OpenSim ``PathSpring`` on ``model``'s bodies: tension
        ``K max(0, l - l0)``, dissipation 0 (:func:`walkassist.model.opensim.write_osim`).

        Raises
        ------
        InputError
            Naming ``field``, if a body is not one of ``model``'s or the free length is not > 0.
        """
        for attr in ("body1", "body2"):
            if getattr(self, attr) not in model.body_names:
                raise InputError(f"{field}.{attr}", getattr(self, attr), f"one of {', '.join(model.body_names)}")
        if not self.resting_length > 0.0:
            raise InputError(f"{field}.resting_length", self.resting_length, "a finite length > 0 m")
        element = ET.Element("PathSpring", name=self.name)
        path = ET.SubElement(element, "GeometryPath", name="path")
        point_set = ET.SubElement(path, "PathPointSet")
        points = ET.SubElement(point_set, "objects")
        for k, (body, p) in enumerate(((self.body1, self.point1), (self.body2, self.point2)), start=1):
            point = ET.SubElement(points, "PathPoint", name=f"{self.name}_point{k}")
            ET.SubElement(point, "socket_parent_frame").text = f"/bodyset/{body}"
            ET.SubElement(point, "location").text = vec(p[0], p[1], 0.0)
        ET.SubElement(point_set, "groups")
        ET.SubElement(element, "resting_length").text = fmt(self.resting_length)
        ET.SubElement(element, "stiffness").text = fmt(self.stiffness)
        ET.SubElement(element, "dissipation").text = "0"
        return element


def tension(stretch, stiffness, width: float | None = None):
    """Spring force for a stretch ``l - l_s``, N (NumPy arrays or CasADi expressions).

    Parameters
    ----------
    stretch : array_like or casadi expression
        ``l - l_s``, m.
    stiffness : float, array_like or casadi expression
        ``k``, N/m.
    width : float, optional
        Smoothing width ``w`` (m) of the smooth law; None for the exact law.

    Notes
    -----
    Exact: ``F = k max(0, s)``. Smooth: ``F = k w ln(1 + exp(s / w))`` (softplus), which is
    C-infinity, exceeds the exact force by at most ``k w ln 2`` (at ``s = 0``) and has
    ``dF/ds = k sigmoid(s / w)``.
    """
    if not B.is_symbolic(stretch):
        stretch = np.asarray(stretch, dtype=float)
    if width is None:
        return stiffness * B.fmax(stretch, 0.0)
    return stiffness * width * B.softplus(stretch / width)


def spring_geometry(model, body1: str, point1, body2: str, point2, q, qd=None):
    """Length, lengthening speed and ``dl/dq`` of the line between two body-fixed points.

    Parameters
    ----------
    model : HumanModel
    body1, body2 : str
        Bodies of the two ends.
    point1, point2 : pair of float, array or expression
        Points in the body frames, m (may be CasADi expressions, e.g. design variables).
    q : sequence of columns
        The 11 coordinates (m, rad), each a NumPy array over frames or a CasADi expression.
    qd : sequence of columns, optional
        Their rates; without them the speed is None.

    Returns
    -------
    length : column
        ``l``, m.
    speed : column or None
        ``dl/dt = e . (v2 - v1)``, m/s.
    dl_dq : list of columns
        ``e^T (J2 - J1)`` per coordinate (0.0 where neither end depends on it), m per m or rad.
    """
    for field, name in (("body1", body1), ("body2", body2)):
        if name not in model.body_names:
            raise InputError(field, name, f"one of {', '.join(model.body_names)}")
    states = mb.forward_kinematics(model.tree, q, qd)
    i1, i2 = model.body_names.index(body1), model.body_names.index(body2)
    pos1, vel1, _ = mb.point_kinematics(states[i1], point1)
    pos2, vel2, _ = mb.point_kinematics(states[i2], point2)
    dx, dy = pos2[0] - pos1[0], pos2[1] - pos1[1]
    length = B.sqrt(dx * dx + dy * dy)
    ex, ey = dx / length, dy / length
    speed = None if qd is None else ex * (vel2[0] - vel1[0]) + ey * (vel2[1] - vel1[1])
    jac1, _ = mb.point_jacobian(model.tree, states, i1, point1)
    jac2, _ = mb.point_jacobian(model.tree, states, i2, point2)
    dl_dq = [ex * (b[0] - a[0]) + ey * (b[1] - a[1]) for a, b in zip(jac1, jac2)]
    return length, speed, dl_dq


def spring_share(model, bodies, parameters, q, width: float | None = SMOOTH_WIDTH_M) -> list:
    """``sum_s F_s dl_s/dq``: what springs take off the generalized forces of a motion.

    ``tau_human = tau + spring_share(...)`` (module Notes), per coordinate.

    Parameters
    ----------
    model : HumanModel
    bodies : sequence of (str, str)
        ``(body1, body2)`` of each spring.
    parameters : sequence
        The numbers of :data:`SPRING_PARAMETERS`, six per spring in the order of ``bodies``
        (NumPy values or CasADi expressions).
    q : sequence of columns
        The 11 coordinates (m, rad).
    width : float, optional
        Softplus width, m; None for the exact law.

    Returns
    -------
    list of columns
        One per coordinate, N or N m.
    """
    total = [0.0] * len(q)
    n = len(SPRING_PARAMETERS)
    for s, (body1, body2) in enumerate(bodies):
        p1x, p1y, p2x, p2y, stiffness, free_length = (parameters[n * s + i] for i in range(n))
        length, _, dl_dq = spring_geometry(model, body1, (p1x, p1y), body2, (p2x, p2y), q)
        force = tension(length - free_length, stiffness, width)
        total = [t + force * d for t, d in zip(total, dl_dq)]
    return total


@dataclass
class SpringState:
    """A spring over a gait cycle (arrays over the gait's frames); the band's
    :class:`~.protocol.DeviceState` (``quantity``, ``rate``, ``load``, ``engagement`` are its length,
    lengthening speed, force and ones).

    Attributes
    ----------
    length : ndarray (frames,)
        ``l``, m.
    lengthening_speed : ndarray (frames,)
        ``dl/dt``, m/s.
    force : ndarray (frames,)
        Tension ``F`` >= 0, N.
    energy : ndarray (frames,)
        Stored energy ``k max(0, l - l_s)^2 / 2``, J.
    power : ndarray (frames,)
        Power the spring delivers to the body, ``-F dl/dt``, W.
    dl_dq : ndarray (frames, 11)
        ``e^T (J2 - J1)``, m per unit coordinate.
    generalized_forces : ndarray (frames, 11)
        ``Q = -F dl/dq``, N or N m per coordinate.
    """

    spring: Spring
    length: np.ndarray
    lengthening_speed: np.ndarray
    force: np.ndarray
    energy: np.ndarray
    power: np.ndarray
    dl_dq: np.ndarray
    generalized_forces: np.ndarray

    @property
    def device(self) -> Spring:
        return self.spring

    @property
    def quantity(self) -> np.ndarray:
        return self.length

    @property
    def rate(self) -> np.ndarray:
        return self.lengthening_speed

    @property
    def load(self) -> np.ndarray:
        return self.force

    @property
    def engagement(self) -> np.ndarray:
        return np.ones_like(self.length)


def spring_state(gait, spring: Spring, width: float | None = None) -> SpringState:
    """Length, force, energy, power and generalized forces of ``spring`` over ``gait``.

    Parameters
    ----------
    gait : walkassist.gait.Gait
    spring : Spring
    width : float, optional
        Softplus width (m) for the smooth law; None (default) for the exact law.
    """
    length, speed, dl_dq = spring_geometry(gait.model, spring.body1, spring.point1, spring.body2, spring.point2,
                                           list(gait.q.T), list(gait.qd.T))
    frames = len(gait.time)
    dl_dq = np.column_stack([np.broadcast_to(d, (frames,)) for d in dl_dq])
    stretch = length - spring.resting_length
    force = tension(stretch, spring.stiffness, width)
    energy = 0.5 * spring.stiffness * np.maximum(stretch, 0.0) ** 2
    return SpringState(spring, length, speed, force, energy, -force * speed, dl_dq, -force[:, None] * dl_dq)
