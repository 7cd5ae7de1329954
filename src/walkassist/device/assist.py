"""The device's effect on a fixed motion: each spring's length, force, energy and power over a gait,
and the moments the human must still produce with it (paper Eq. 2 with the device).

Sign conventions
----------------
A spring between ground points ``p1`` (on ``body1``) and ``p2`` (on ``body2``) with length
``l = |p2 - p1|`` and unit vector ``e = (p2 - p1) / l`` pulls its ends together: it applies
``+F e`` at ``p1`` and ``-F e`` at ``p2``. Its generalized force is

    Q = J1^T (F e) - J2^T (F e) = -F (dl/dq)^T,      dl/dq = e^T (J2 - J1),

with ``J1``, ``J2`` the point Jacobians (``HumanModel.point_jacobian``). The inverse dynamics
reads ``tau = M qdd + h - J_c^T F_c - Q``, so for the same motion the human must produce

    tau_human = tau_gait - Q = tau_gait + F dl/dq,

which is exactly ``HumanModel.inverse_dynamics(..., external_forces=[the pair], ground_contact=True)``.
A rigid motion of the whole body does not change ``l``, so ``dl/dq`` vanishes for the three
pelvis coordinates and the pelvis residuals are unchanged. The power the spring delivers to the
body is ``Q . qd = -F dl/dt = -dE/dt`` with the stored energy ``E = k max(0, l - l_s)^2 / 2``.

The gait is any object with ``model``, ``time``, ``q``, ``qd``, ``moments``, ``joint_velocities``
and ``objective`` (a :class:`walkassist.gait.Gait`); the device layer does not import the gait layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import JOINT_NAMES, PointForce
from ..model.power import positive_power
from .design import Design, springs_for_design
from .protocol import Device
from .spring import Spring, SpringState, spring_state

__all__ = ["AssistedGait", "SpringState", "assist", "assist_design", "external_force_pair", "spring_state"]


def external_force_pair(gait, spring: Spring) -> list[PointForce]:
    """The spring as two external point forces (ground frame), for ``HumanModel.inverse_dynamics``."""
    return spring.external_loads(gait)


@dataclass
class AssistedGait:
    """A gait with the device: the moments the human must still produce, and Eq. 2.

    Attributes
    ----------
    gait : Gait
        The unassisted gait (kinematics are assumed unchanged by the device).
    springs : tuple of Device
        The devices as worn (each resolved on the gait, :meth:`~.protocol.Device.on`); bands are
        :class:`Spring`.
    states : tuple of SpringState or DeviceState
    moments : ndarray (frames, 11)
        ``tau_human = tau_gait - sum Q``: pelvis residuals (N, N, N m) and joint moments (N m).
    """

    gait: object
    springs: tuple
    states: tuple
    moments: np.ndarray

    @property
    def time(self) -> np.ndarray:
        return self.gait.time

    @property
    def joint_moments(self) -> np.ndarray:
        """Human joint moments with the device, (frames, 8), N m, columns ``JOINT_NAMES``."""
        return self.moments[:, list(self.gait.model.joint_columns)]

    @property
    def powers(self) -> np.ndarray:
        """Human joint powers with the device, (frames, 8), W."""
        return self.joint_moments * self.gait.joint_velocities

    @property
    def objective_per_joint(self) -> dict[str, float]:
        """Time-averaged positive power per joint with the device, W."""
        return dict(zip(JOINT_NAMES, positive_power(self.gait.time, self.powers).tolist()))

    @property
    def objective(self) -> float:
        """Paper Eq. 2 with the device, W."""
        return float(sum(self.objective_per_joint.values()))

    @property
    def objective_per_kg(self) -> float:
        """Paper Eq. 2 with the device per body mass, W/kg."""
        return self.objective / self.gait.model.mass

    @property
    def reduction_pct(self) -> float:
        """Reduction of Eq. 2 by the device, % of the unassisted value."""
        return 100.0 * (1.0 - self.objective / self.gait.objective)


def assist(gait, springs, width: float | None = None) -> AssistedGait:
    """Add devices to a gait's inverse dynamics.

    Parameters
    ----------
    gait : walkassist.gait.Gait
    springs : sequence of Device
        Bands (:class:`Spring`), clutched bands, rotary springs (:mod:`.protocol`), each worn as
        resolved on ``gait`` (:meth:`~.protocol.Device.on`: a clutch's window from the gait's
        events, its lock from the gait's motion).
    width : float, optional
        None (default): every device's exact law. Otherwise the smooth laws of the gait NLP, the
        bands' softplus with this width (m).

    Notes
    -----
    ``tau_human = tau_gait - sum_s Q_s``; for a band ``Q_s = -F_s (dl_s/dq)^T`` (see module notes).
    """
    springs = tuple(springs)
    for i, s in enumerate(springs):
        if not isinstance(s, Device):
            raise InputError(f"springs[{i}]", s, "a walkassist.device device (Spring, ClutchedBand, RotarySpring)")
    worn = tuple(s.on(gait) for s in springs)
    states = tuple(spring_state(gait, s, width) if isinstance(s, Spring) else s.state(gait, smooth=width is not None)
                   for s in worn)
    moments = gait.moments - sum((st.generalized_forces for st in states), np.zeros_like(gait.moments))
    return AssistedGait(gait, worn, states, moments)


def assist_design(gait, design: Design, free_length: float | None = None,
                  width: float | None = None) -> AssistedGait:
    """:func:`assist` with the two springs of ``design`` (see :func:`springs_for_design`)."""
    return assist(gait, springs_for_design(gait, design, free_length=free_length), width)
