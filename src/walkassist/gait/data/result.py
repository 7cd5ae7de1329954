"""The :class:`Gait` result: one full, periodic gait cycle and everything derived from it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...errors import InputError
from ...model import JOINT_NAMES, HumanModel
from ...model.contact import CONTACT_THRESHOLD_N
from ...model.power import positive_power
from .storage import CONTACT_MODEL_SOURCES, SOURCES, read_gait_fields, save_gait

__all__ = ["CONTACT_THRESHOLD_N", "Gait"]


@dataclass
class Gait:
    """One gait cycle on a time grid, from right-foot initial contact (t = 0) to the next (t = T).

    Attributes
    ----------
    model : HumanModel
    speed : float
        Average forward speed, m/s.
    time : ndarray, shape (frames,)
        s; ``time[0] = 0`` and ``time[-1] = stride_time``.
    q, qd, qdd : ndarray, shape (frames, 11)
        Coordinates (m, rad) and derivatives, columns in ``model.coordinate_names``.
    moments : ndarray, shape (frames, 11)
        Generalized forces from the inverse dynamics with the contact model: pelvis residuals
        (N, N, N m) and the 8 joint moments (N m).
    contact_forces : dict of str to ndarray (frames, 2)
        Ground reaction force, ground frame, N: at each contact point of the model (``"r_heel"``
        ...) for the contact-model sources; one resultant per foot (``"r_measured"``,
        ``"l_normative"`` ...) for the others; empty when the ground forces are not known.
    solver : dict
        How the gait was obtained: ``status``, ``iterations``, ``time_s``, ``method``, settings,
        and for data: the files, the cycle, the filter and what was assumed.
    source : str
        One of :data:`SOURCES`.
    ground_moments : dict of str to ndarray (frames,), optional
        For the sources without a contact model: the moment of each foot's ground reaction
        about the ground origin, ``M_O = sum (x F_y - y F_x) + T_z`` (N m), keys ``"r"``, ``"l"``;
        None when the point of application is not known (normative curves, moments-only data).
    """

    model: HumanModel
    speed: float
    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    moments: np.ndarray
    contact_forces: dict
    solver: dict = field(default_factory=dict)
    source: str = "predicted"
    ground_moments: dict | None = None

    def __post_init__(self):
        if self.source not in SOURCES:
            raise InputError("gait.source", self.source, f"one of {', '.join(SOURCES)}")
        if self.ground_moments is not None and sorted(self.ground_moments) != ["l", "r"]:
            raise InputError("gait.ground_moments", sorted(self.ground_moments), "keys 'r' and 'l' (or None)")

    @classmethod
    def from_motion(cls, model: HumanModel, speed: float, time, q, qd, qdd, solver: dict | None = None,
                    source: str = "predicted") -> "Gait":
        """Build a gait from a motion by inverse dynamics with the contact model."""
        time = np.asarray(time, dtype=float)
        if time.ndim != 1 or len(time) < 3 or np.any(np.diff(time) <= 0) or not np.all(np.isfinite(time)):
            raise InputError("time", f"{len(np.atleast_1d(time))} samples", "at least 3 strictly increasing, finite times")
        if time[0] != 0.0:
            raise InputError("time[0]", float(time[0]), "0.0 s (the cycle starts at right-foot initial contact)")
        moments = model.inverse_dynamics(q, qd, qdd, ground_contact=True)
        contact = model.contact_forces(q, qd)
        if source not in CONTACT_MODEL_SOURCES:
            raise InputError("source", source, f"one of {', '.join(CONTACT_MODEL_SOURCES)} (the contact model's forces)")
        return cls(model, float(speed), time, np.asarray(q, float), np.asarray(qd, float),
                   np.asarray(qdd, float), moments, contact, dict(solver or {}), source)

    @property
    def uses_contact_model(self) -> bool:
        """True when the ground forces and moments follow from the model's contact law."""
        return self.source in CONTACT_MODEL_SOURCES

    @property
    def has_ground_forces(self) -> bool:
        """True when the gait carries ground reaction forces of the right foot."""
        return any(k.startswith("r_") for k in self.contact_forces)

    @property
    def has_pelvis_residuals(self) -> bool:
        """False where the pelvis columns are not computed (normative curves, a moments file
        without them): they hold zeros."""
        return self.source != "normative" and self.solver.get("pelvis_residuals") != "unknown"

    # ------------------------------------------------------------------ derived quantities
    @property
    def stride_time(self) -> float:
        """Duration of one gait cycle, s."""
        return float(self.time[-1] - self.time[0])

    @property
    def stride_length(self) -> float:
        """Forward displacement of the pelvis over one cycle, m."""
        return float(self.q[-1, 0] - self.q[0, 0])

    @property
    def cadence(self) -> float:
        """Steps per minute (two steps per stride)."""
        return 120.0 / self.stride_time

    @property
    def joint_moments(self) -> np.ndarray:
        """The 8 actuated joint moments, (frames, 8), N m, columns in ``JOINT_NAMES``."""
        return self.moments[:, list(self.model.joint_columns)]

    @property
    def joint_velocities(self) -> np.ndarray:
        """The 8 actuated joints' angular velocities, (frames, 8), rad/s."""
        return self.qd[:, list(self.model.joint_columns)]

    @property
    def powers(self) -> np.ndarray:
        """Joint powers ``P_i = tau_i omega_i``, (frames, 8), W."""
        return self.joint_moments * self.joint_velocities

    @property
    def objective_per_joint(self) -> dict[str, float]:
        """Time-averaged positive power of each joint (paper Eq. 2 terms), W."""
        return dict(zip(JOINT_NAMES, positive_power(self.time, self.powers).tolist()))

    @property
    def objective(self) -> float:
        """Paper Eq. 2, total positive joint power, W."""
        return float(sum(self.objective_per_joint.values()))

    @property
    def objective_per_kg(self) -> float:
        """Paper Eq. 2 per body mass, W/kg."""
        return self.objective / self.model.mass

    @property
    def max_pelvis_residual(self) -> float:
        """Largest absolute pelvis residual (N or N m) over the cycle; NaN where not computed."""
        if not self.has_pelvis_residuals:
            return float("nan")
        return float(np.max(np.abs(self.moments[:, :3])))

    def foot_force(self, side: str) -> np.ndarray:
        """Total ground reaction force on one foot, (frames, 2), N (zeros if it has no contact points)."""
        return sum((f for k, f in self.contact_forces.items() if k.startswith(f"{side}_")),
                   np.zeros((len(self.time), 2)))

    @property
    def stance_fraction(self) -> float:
        """Fraction of the cycle during which the right foot carries more than 20 N (NaN when the
        gait has no ground forces)."""
        if not self.has_ground_forces:
            return float("nan")
        on = self.foot_force("r")[:, 1] > CONTACT_THRESHOLD_N
        return float(np.trapezoid(on.astype(float), self.time) / self.stride_time)

    def scalars(self) -> dict:
        """The scalar results, SI units in the key names (what ``gait.json`` holds)."""
        residual = self.max_pelvis_residual
        stance = self.stance_fraction
        return {
            "source": self.source,
            "speed_m_s": self.speed,
            "height_m": self.model.height,
            "mass_kg": self.model.mass,
            "stride_time_s": self.stride_time,
            "stride_length_m": self.stride_length,
            "cadence_steps_per_min": self.cadence,
            "stance_fraction": stance if np.isfinite(stance) else None,
            "objective_W": self.objective,
            "objective_W_per_kg": self.objective_per_kg,
            "objective_per_joint_W": self.objective_per_joint,
            "max_pelvis_residual": residual if np.isfinite(residual) else None,
            "solver": self.solver,
        }

    def save(self, directory) -> None:
        """Write this gait to ``directory`` (layout: :mod:`walkassist.gait.data.storage`)."""
        save_gait(self, directory)

    @classmethod
    def load(cls, directory) -> "Gait":
        """Read a gait written by :meth:`save` (see :func:`walkassist.gait.data.storage.read_gait_fields`)."""
        return cls(**read_gait_fields(directory))
