"""The :class:`Gait` result: one full, periodic gait cycle and everything derived from it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.periodic import positive_runs
from ...errors import InputError
from ...model import JOINT_NAMES, HumanModel
from ...model.contact import CONTACT_THRESHOLD_N
from ...model.muscles import cost_of_transport
from ...model.power import positive_power
from .storage import CONTACT_MODEL_SOURCES, MUSCLE_STATES, SOURCES, read_gait_fields, save_gait

#: The metabolic scalars of :meth:`Gait.scalars` (None for a gait without muscle states).
METABOLIC_SCALARS = ("cost_of_transport_J_per_kg_m", "net_cost_of_transport_J_per_kg_m", "metabolic_power_W_per_kg",
                     "net_metabolic_power_W_per_kg")

__all__ = ["CONTACT_THRESHOLD_N", "METABOLIC_SCALARS", "Gait"]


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
    muscle_states : dict of str to ndarray (frames, units), optional
        For a muscle-driven gait (``model.muscles``), the muscle variables of its solution, by
        name (:data:`~.storage.MUSCLE_STATES`: activation, normalized tendon force and its rate
        1/s, excitation, activation rate 1/s), columns in ``model.muscles.muscle_names``; None
        otherwise. The tendon forces, metabolic power and cost of transport follow from them
        (:meth:`muscle_outputs`, :attr:`cost_of_transport`).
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
    muscle_states: dict | None = None

    def __post_init__(self):
        if self.source not in SOURCES:
            raise InputError("gait.source", self.source, f"one of {', '.join(SOURCES)}")
        if self.ground_moments is not None and sorted(self.ground_moments) != ["l", "r"]:
            raise InputError("gait.ground_moments", sorted(self.ground_moments), "keys 'r' and 'l' (or None)")
        if self.muscle_states is not None:
            if self.model.muscles is None:
                raise InputError("gait.muscle_states", "given", "None for a torque-driven model (no muscles)")
            shape = (len(self.time), len(self.model.muscles.muscle_names))
            if sorted(self.muscle_states) != sorted(MUSCLE_STATES) or any(
                    np.shape(v) != shape for v in self.muscle_states.values()):
                raise InputError("gait.muscle_states", {k: np.shape(v) for k, v in self.muscle_states.items()},
                                 f"{', '.join(MUSCLE_STATES)}, each of shape {shape}")

    @classmethod
    def from_motion(cls, model: HumanModel, speed: float, time, q, qd, qdd, solver: dict | None = None,
                    source: str = "predicted", muscle_states: dict | None = None) -> "Gait":
        """Build a gait from a motion by inverse dynamics with the contact model (and, for a
        muscle-driven body, the muscle variables of the solution)."""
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
                   np.asarray(qdd, float), moments, contact, dict(solver or {}), source,
                   muscle_states=None if muscle_states is None else {k: np.asarray(v, float)
                                                                      for k, v in muscle_states.items()})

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

    def muscle_outputs(self):
        """The muscles' outputs over the cycle (:class:`walkassist.model.muscles.MuscleOutputs`,
        rows = units or coordinates, columns = frames), None without muscle states."""
        if self.muscle_states is None:
            return None
        states = {k: np.asarray(v, float).T for k, v in self.muscle_states.items()}
        return self.model.muscles.evaluate(self.q.T, self.qd.T, states["activation"], states["tendon_force"],
                                           states["tendon_force_rate"], states["excitation"],
                                           states["activation_rate"])

    @property
    def metabolic_power(self) -> np.ndarray | None:
        """The body's metabolic power (basal rate plus every muscle's), (frames,), W; None
        without muscle states."""
        outputs = self.muscle_outputs()
        return None if outputs is None else np.asarray(outputs.metabolic_power_total, float).ravel()

    @property
    def basal_power(self) -> float | None:
        """The basal metabolic rate of the muscle model, W; None without muscles."""
        muscles = self.model.muscles
        return None if muscles is None else muscles.settings.basal_coefficient * muscles.body_mass

    @property
    def cost_of_transport(self) -> float | None:
        """Gross metabolic cost of transport (basal rate included), J/(kg m): the metabolic
        energy of the cycle per body mass and stride length; None without muscle states."""
        power = self.metabolic_power
        return None if power is None else cost_of_transport(self.time, power, self.model.mass, self.stride_length)

    @property
    def net_cost_of_transport(self) -> float | None:
        """Net metabolic cost of transport (the muscles' alone, basal rate removed), J/(kg m)."""
        power = self.metabolic_power
        if power is None:
            return None
        return cost_of_transport(self.time, power - self.basal_power, self.model.mass, self.stride_length)

    def foot_force(self, side: str) -> np.ndarray:
        """Total ground reaction force on one foot, (frames, 2), N (zeros if it has no contact points)."""
        return sum((f for k, f in self.contact_forces.items() if k.startswith(f"{side}_")),
                   np.zeros((len(self.time), 2)))

    @property
    def stance_fraction(self) -> float:
        """Fraction of the cycle during which the right foot carries more than 20 N (NaN when the
        gait has no ground forces): the crossings of 20 N interpolated linearly between frames
        (:func:`walkassist.core.periodic.positive_runs`, the rule of the clutches' gait events and
        of the force plates' events), so that the stance does not snap to the mesh.

        A measured gait whose ``solver`` records the force plates' events (``events``, from the raw
        vertical forces: :mod:`walkassist.gait.data.events`) takes the stance from them, not from its
        low-pass filtered forces, whose ringing around the contacts shifts the 20 N crossings."""
        recorded = self.solver.get("events", {}).get("stance_fraction")
        if recorded is not None:
            return float(recorded)
        if not self.has_ground_forces:
            return float("nan")
        phase = (self.time - self.time[0]) / self.stride_time
        runs = positive_runs(phase, self.foot_force("r")[:, 1] - CONTACT_THRESHOLD_N)
        return float(sum(end - start for start, end in runs))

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
            "actuation": self.model.actuation,
            **self.metabolic_scalars(),
            "solver": self.solver,
        }

    def metabolic_scalars(self) -> dict:
        """Metabolic cost of a muscle-driven gait (None for the others): gross and net cost of
        transport, J/(kg m), and mean metabolic power, W/kg (gross, net of the basal rate)."""
        power = self.metabolic_power
        if power is None:
            return dict.fromkeys(METABOLIC_SCALARS)
        mean = float(np.trapezoid(power, self.time) / self.stride_time) / self.model.mass
        return {"cost_of_transport_J_per_kg_m": self.cost_of_transport,
                "net_cost_of_transport_J_per_kg_m": self.net_cost_of_transport,
                "metabolic_power_W_per_kg": mean,
                "net_metabolic_power_W_per_kg": mean - self.basal_power / self.model.mass}

    def save(self, directory) -> None:
        """Write this gait to ``directory`` (layout: :mod:`walkassist.gait.data.storage`)."""
        save_gait(self, directory)

    @classmethod
    def load(cls, directory) -> "Gait":
        """Read a gait written by :meth:`save` (see :func:`walkassist.gait.data.storage.read_gait_fields`)."""
        return cls(**read_gait_fields(directory))
