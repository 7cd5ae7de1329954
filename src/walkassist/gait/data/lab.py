"""Gaits from data: a lab's OpenSim files (:func:`from_data`) and the normative adult (:func:`normative`).

A predicted gait's kinetics are what the model and the optimizer make of the motion; a device
designed on them is only as good as they are. These two entry points give the device study
kinetics that come from people instead: a subject's measured joint moments, or the moments our
model needs for the subject's measured motion and ground reactions, or the average adult's.

Notes
-----
**Cycle.** One gait cycle from right-foot initial contact to the next. With ground reactions
the contacts are the right foot's heel strikes on the plates, the rises of its raw vertical force
through :data:`CONTACT_THRESHOLD_N` (interpolated linearly between samples;
:mod:`walkassist.gait.data.events`), at or after ``start`` when it is given: the first two that lie
0.5-2.5 s apart within the kinematics, or, with one heel strike in the trial (two plates), that
heel strike and the end found from the kinematics; without a right heel strike, ``start`` (else
an error). Without ground reactions the cycle starts at ``start`` or the first frame (then a
warning says a contact was assumed there). The end from the kinematics is the first frame,
0.5-2.5 s after the start, where the right hip, knee and ankle angles and velocities return to
their starting values: the first minimum of
``d(t) = sqrt(mean_j [(theta_j(t) - theta_j(t_0))^2 + tau^2 (omega_j(t) - omega_j(t_0))^2])``
(``tau`` = :data:`STATE_TIME_SCALE_S`, ``omega`` by finite differences) that is the lowest within
``+-tau`` and below :data:`KINEMATIC_MATCH_DEG`, refined between frames by the vertex of the
parabola through ``d^2`` at it and its two neighbours.

**Periodic filter.** On the cycle ``[t_0, t_0 + T]`` each column ``y`` is resampled linearly onto
``M`` uniform samples (``M`` from the file's own sampling interval), made periodic by removing
the ramp ``(y(t_0 + T) - y(t_0)) (t - t_0) / T`` (the mismatch ``y(t_0 + T) - y(t_0)`` is
reported; ``pelvis_tx`` keeps its ramp, the walking progression; the ramp is centred,
``drift ((t - t_0)/T - 1/2)``, so that half the mismatch is taken from each end: with the ramp
from ``t_0`` a 5 deg lumbar mismatch of a real trial tilted the trunk progressively and left the
lumbar moment 4.6 N m RMS off OpenSim's, 2.7 with the centred one) and expanded in its discrete
Fourier series. Harmonic ``n`` (frequency ``f_n = n / T``) is weighted by
``H(f) = 1 / (1 + (f / f_c)^4)``, the gain of a second-order Butterworth low-pass run forward and
backward (zero phase, as ``filtfilt``), here applied exactly on the periodic cycle, so that the
filter has no start-up transient; ``f_c = cutoff_hz`` (6 Hz by default, a common choice for
walking kinematics; OpenSim's ID tool is usually run with a 6 Hz coordinate filter). Velocities
and accelerations are the series' exact derivatives. ``cutoff_hz = None`` applies no filter: the
periodic cubic spline through the samples, with its exact derivatives (exact for motions that
are cubic splines, as our collocation's are: a predicted gait's ``kinematics.mot`` gives back its
accelerations to rounding). The same filter
is applied to the ground reactions (force and moment about the ground origin, at the force
file's own rate), as matched filtering of kinematics and forces recommends (Kristianslund,
Krosshaug & van den Bogert 2012, J Biomech 45:666-671); with ``cutoff_hz = None`` the forces are
interpolated linearly.

**Plates.** A foot on the ground but on no plate during the cycle (where its own stance on a plate
one stride away says it must be) is completed from that stance, its point of application moved by
the stride (:func:`walkassist.gait.data.events.complete_uncovered`; recorded as ``completed``, and a
warning); a foot on the ground that no plate completes (the measured feet carry under
:data:`walkassist.gait.data.events.NO_FLIGHT_FRACTION` of body weight together) is an error naming the
interval, unless ``only_leg`` analyses the covered leg alone. After the periodic filter a foot's
loads are set to zero where it is off the ground (outside its measured and completed stances):
the filter spreads a stance's loads into the swing, where the fast-moving foot turns them into
joint power (measured 2026-12-23 on a predicted gait read back through its own files at 6 Hz:
Eq. 2 +2.4 % without this, -0.3 % with it). The stance fraction of the gait is that of the raw
events (``events``), not of the filtered forces.

**Ground reactions.** Each ``ExternalForce`` of the ExternalLoads file acts on a foot (OpenSim's
``calcn``, ``talus`` and ``toes`` bodies are our ``foot``), force and point expressed in ground;
its sagittal part is the force ``(F_x, F_y)`` and the moment about the ground origin
``M_O = p_x F_y - p_y F_x + T_z`` (exact for the moment about z whatever ``p_z``). Inverse dynamics
applies each foot's ``(F, M_O)`` on that foot; the pelvis residuals that remain are the model's and
the data's disagreement, reported, not hidden.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...errors import InputError
from ...formats import Table, read_external_loads, read_mot, read_motion, read_xml_root, resolve_datafile
from ...formats.tables import TRANSLATIONS
from ...model import HumanModel, PointForce
from .events import (FootEvents, NO_FLIGHT_FRACTION, Uncovered, complete_uncovered, foot_events, in_stance, uncovered_intervals, unsupported_intervals)
from .plausibility import (RESIDUAL_MOMENT_FRACTION, hip_centre_warning, mass_warning, residual_warnings, typical_hip_in_pelvis)
from .reference import MOMENT_SIGNS, bovi_coordinates, reference_at
from .result import CONTACT_THRESHOLD_N, Gait
from .speeds import SPEED_RANGE_M_S

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline

#: Default low-pass cut-off of measured kinematics and ground reactions, Hz.
CUTOFF_HZ = 6.0
#: Right-leg state distance (deg RMS, module Notes) within which a frame starts the next cycle.
KINEMATIC_MATCH_DEG = 10.0
#: Time scale (s) weighting the angular velocities in that distance, and the half-width of the
#: neighbourhood in which its minimum must be lowest.
STATE_TIME_SCALE_S = 0.1
#: Shortest and longest gait cycle accepted, s.
CYCLE_RANGE_S = (0.5, 2.5)
#: The right leg's joints; a file must have these.
RIGHT_LEG = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")
#: OpenSim body names that are part of our rigid foot.
FOOT_BODIES = {f"{name}_{side}": f"foot_{side}" for side in ("r", "l") for name in ("foot", "calcn", "talus", "toes")}
#: Fewest frames of a kinematics file.
MIN_FRAMES = 11


def check_joint_angles(name: str, labels, values: np.ndarray) -> None:
    """Reject angles that are degrees declared as radians, and knee flexion of the wrong sign.

    Parameters
    ----------
    name : str
        The file, for messages.
    labels : sequence of str
        The coordinate of each column of ``values``.
    values : ndarray (frames, columns)
        Angles, rad.
    """
    labels = list(labels)
    beyond = np.abs(values) > np.pi
    if beyond.any():
        row, col = (int(i) for i in np.argwhere(beyond)[0])
        raise InputError(f"{name}, column {labels[col]!r}, data row {row + 1}", f"{values[row, col]:.4g} rad",
                         "a joint angle within +-pi rad (this looks like degrees: declare them with inDegrees=yes "
                         "in a .mot, or unit deg in the '# units:' line of a CSV)")
    if "knee_angle_r" in labels:
        knee = values[:, labels.index("knee_angle_r")]
        if np.mean(knee) > 0.1:
            raise InputError(f"{name}: knee_angle_r", f"mean {np.degrees(np.mean(knee)):.1f} deg",
                             "knee_angle negative in flexion (OpenSim convention); negate knee flexion data")


# ------------------------------------------------------------------------------ periodic filter
@dataclass(frozen=True)
class PeriodicFit:
    """Columns over one cycle, made periodic and filtered or interpolated (module Notes, "Periodic filter").

    Attributes
    ----------
    start, period : float
        ``t_0`` and ``T``, s.
    drift : ndarray (columns,)
        ``y(t_0 + T) - y(t_0)`` of the data, removed as a ramp before the fit.
    coefficients : ndarray (harmonics, columns), complex, or None
        Filtered Fourier coefficients, ``y_p(t) = Re sum_n c_n exp(i 2 pi n (t - t_0)/T)``.
    spline : scipy.interpolate.CubicSpline or None
        Without a cut-off: the periodic cubic spline through the samples.
    """
    start: float
    period: float
    drift: np.ndarray
    coefficients: np.ndarray | None
    spline: CubicSpline | None

    @classmethod
    def fit(cls, time: np.ndarray, values: np.ndarray, start: float, period: float, samples: int,
            cutoff_hz: float | None) -> "PeriodicFit":
        """Fit ``values`` (frames, columns) sampled at ``time`` (s) on ``[start, start + period]``
        from ``samples`` uniform samples; ``cutoff_hz`` None: no filter (periodic cubic spline)."""
        grid = start + period * np.arange(samples + 1) / samples
        columns = values.T
        on_grid = np.array([np.interp(grid, time, c) for c in columns]).T
        drift = on_grid[-1] - on_grid[0]
        periodic = on_grid - np.outer(_centred_ramp(grid, start, period), drift)
        if cutoff_hz is None:
            from scipy.interpolate import CubicSpline  # here: importing it costs every prediction 0.4 s

            periodic[-1] = periodic[0]
            return cls(float(start), float(period), drift, None, CubicSpline(grid, periodic, bc_type="periodic"))
        c = np.fft.rfft(periodic[:-1], axis=0) / samples
        n = np.arange(len(c))
        weight = np.where(n == 0, 1.0, 2.0) / (1.0 + (n / period / cutoff_hz) ** 4)
        if samples % 2 == 0:
            weight[-1] = 0.0  # the Nyquist term has no well-defined derivative
        return cls(float(start), float(period), drift, c * weight[:, None], None)

    def evaluate(self, time: np.ndarray, order: int = 0, keep_drift=False) -> np.ndarray:
        """Value (``order`` 0), first or second time derivative at ``time`` (s), (frames, columns).

        ``keep_drift`` (bool or a bool per column) adds the ramp back (``pelvis_tx``).
        """
        time = np.asarray(time, dtype=float)
        if self.spline is not None:
            out = self.spline(self.start + np.mod(time - self.start, self.period), order)
        else:
            omega = 2.0 * np.pi * np.arange(len(self.coefficients)) / self.period
            phase = np.exp(1j * np.outer(time - self.start, omega))
            out = np.real(phase @ (self.coefficients * ((1j * omega) ** order)[:, None]))
        ramp = np.broadcast_to(np.asarray(keep_drift, dtype=float), self.drift.shape) * self.drift
        if order == 0:
            out = out + np.outer(_centred_ramp(time, self.start, self.period), ramp)
        elif order == 1:
            out = out + ramp / self.period
        return out


def _centred_ramp(time: np.ndarray, start: float, period: float) -> np.ndarray:
    """``(t - t_0) / T - 1/2``: the ramp removed to make a cycle periodic, centred so that the
    correction is split between the cycle's two ends rather than all put on its end."""
    return (np.asarray(time) - start) / period - 0.5


def _samples(time: np.ndarray, start: float, period: float) -> int:
    """Samples of the periodic fit: the file's own sampling interval (median) over the cycle."""
    inside = time[(time >= start - 1e-12) & (time <= start + period + 1e-12)]
    step = float(np.median(np.diff(inside))) if len(inside) > 1 else float(np.median(np.diff(time)))
    return max(int(round(period / step)), MIN_FRAMES - 1)


# ------------------------------------------------------------------------------------ inputs
@dataclass(frozen=True)
class GroundLoads:
    """Per-foot sagittal ground reactions at the force file's (or the plates') samples, raw.

    Attributes
    ----------
    time : ndarray (samples,)
        s.
    force : dict of {"r", "l"} to ndarray (samples, 2)
        Ground reaction on the foot, ground frame (x forward, y up), N.
    moment : dict of {"r", "l"} to ndarray (samples,)
        Its moment about the ground origin, ``M_O = p_x F_y - p_y F_x + T_z``, N m.
    path : str
        Where they were read from, for messages.
    notes : tuple of str
        What was done to read them (a datafile found by its name, a sign turned ...).
    """
    time: np.ndarray
    force: dict
    moment: dict
    path: str
    notes: tuple[str, ...] = ()


#: Knee coordinates of the OpenSim models whose ``knee_angle`` is positive in flexion (Rajagopal
#: et al. 2015 and Lai, Arnold et al. 2017: the knee flexion of their walker knee runs 0 to 2.09 rad,
#: as the interpolation table of their knee in gurchiek/nms-dyn, rajagopalKnee.m, shows); a file
#: with one of these columns comes from such a model.
FLEXION_POSITIVE_KNEE_MARKERS = ("knee_angle_r_beta", "knee_angle_l_beta")
#: The OpenSim gait models whose coordinate names files are read by: gait2354, gait2392,
#: gait10dof18musc, Rajagopal 2015, Lai-Arnold 2017 (pelvis_tilt, pelvis_tx, pelvis_ty,
#: lumbar_extension, hip_flexion_r, knee_angle_r, ankle_angle_r and the left leg's, with
#: 3D models' further coordinates ignored).
OPENSIM_MODELS = "gait2354, gait2392, gait10dof18musc, Rajagopal 2015 and Lai-Arnold 2017"


def _read_kinematics(path, names) -> tuple[Table, dict[str, np.ndarray], bool, list[str]]:
    """The kinematics file, its coordinates ``names`` (SI) by name, whether it holds exact states,
    and what was done to read it."""
    name = str(path)
    if isinstance(path, Table):
        table = path
    else:
        table = read_motion(Path(path), min_frames=MIN_FRAMES,
                            angle_columns=[n for n in names if n not in TRANSLATIONS])
    name = table.path or name
    states = [f"{p}_{n}" for p in ("q", "qd", "qdd") for n in names]
    if all(s in table.labels for s in states):
        return table, {s: table.column(s) for s in states}, True, []
    present = [n for n in names if n in table.labels]
    missing = [n for n in RIGHT_LEG if n not in present]
    if missing:
        joints = {n.split("_")[0] for n in missing}
        alike = [label for label in table.labels[1:] if any(j in label.lower() for j in joints)]
        found = f"; found {', '.join(alike)}" if alike else ""
        raise InputError(f"{name}: columns", ", ".join(missing) + f" missing{found}",
                         "OpenSim coordinate columns with at least hip_flexion_r, knee_angle_r, ankle_angle_r, "
                         f"the names of {OPENSIM_MODELS} (rename other columns to these), or a walkassist "
                         "states.csv with q_, qd_, qdd_ columns")
    values = table.coordinates(present)
    notes = []
    knees = [k for k, n in enumerate(present) if n.startswith("knee_angle_")]
    if any(m in table.labels for m in FLEXION_POSITIVE_KNEE_MARKERS) and np.mean(values[:, knees[0]]) > 0.0:
        values[:, knees] *= -1.0
        notes.append(f"knee_angle positive in flexion (a Rajagopal or Lai-Arnold model: {name} has "
                     f"{', '.join(m for m in FLEXION_POSITIVE_KNEE_MARKERS if m in table.labels)}): negated to "
                     "OpenSim's gait2392 convention, negative in flexion")
    angles = [k for k, n in enumerate(present) if n not in TRANSLATIONS]
    check_joint_angles(name, [present[k] for k in angles], values[:, angles])
    return table, {n: values[:, k] for k, n in enumerate(present)}, False, notes


def _read_ground_loads(grf, external_loads) -> GroundLoads:
    """Per-foot force and moment about the ground origin from a GRF file and its ExternalLoads."""
    xml = str(external_loads)
    datafile, specs = read_external_loads(external_loads)
    notes = []
    if grf is None:
        grf, note = resolve_datafile(xml, datafile)
        if note:
            notes.append(note)
    columns = []
    for spec in specs:
        field = f"{xml}: ExternalForce {spec.name!r}"
        if spec.applied_to_body not in FOOT_BODIES:
            raise InputError(f"{field} applied_to_body", spec.applied_to_body,
                             f"a foot body: one of {', '.join(FOOT_BODIES)}")
        for tag in ("force_expressed_in_body", "point_expressed_in_body"):
            if getattr(spec, tag) != "ground":
                raise InputError(f"{field} {tag}", getattr(spec, tag), "'ground' (loads expressed in the ground frame)")
        if not spec.point_identifier:
            raise InputError(f"{field} point_identifier", "empty", "the prefix of the point columns (e.g. ground_force_p)")
        columns += [f"{spec.force_identifier}{a}" for a in "xy"] + [f"{spec.point_identifier}{a}" for a in "xy"]
        if spec.torque_identifier:
            columns.append(f"{spec.torque_identifier}z")
    table = read_mot(grf, columns, MIN_FRAMES, check_degrees=False)
    force = {side: np.zeros((len(table.time), 2)) for side in ("r", "l")}
    moment = {side: np.zeros(len(table.time)) for side in ("r", "l")}
    for spec in specs:
        side = FOOT_BODIES[spec.applied_to_body][-1]
        fx, fy = (table.column(f"{spec.force_identifier}{a}") for a in "xy")
        px, py = (table.column(f"{spec.point_identifier}{a}") for a in "xy")
        tz = table.column(f"{spec.torque_identifier}z") if spec.torque_identifier else 0.0
        force[side] += np.column_stack([fx, fy])
        moment[side] += px * fy - py * fx + tz
    check_loaded(table.path, force)
    return GroundLoads(table.time.copy(), force, moment, table.path, tuple(notes))


def check_loaded(name: str, force: dict) -> None:
    """Reject loads in which neither foot ever carries more than the contact threshold."""
    if not any(np.any(force[side][:, 1] > CONTACT_THRESHOLD_N) for side in ("r", "l")):
        peak = max(float(force[side][:, 1].max()) for side in ("r", "l"))
        raise InputError(f"{name}: vertical force", f"at most {peak:.3g} N on either foot",
                         f"a stance with more than {CONTACT_THRESHOLD_N:g} N (check applied_to_body, and that "
                         "the y axis points up)")


def _kinematic_cycle_end(name: str, time: np.ndarray, coordinates: dict, start: float) -> float:
    """End of the cycle starting at ``start``: where the right leg's state comes back (module Notes)."""
    low, high = CYCLE_RANGE_S
    legs = np.column_stack([coordinates[n] for n in RIGHT_LEG])
    state = np.hstack([legs, STATE_TIME_SCALE_S * np.gradient(legs, time, axis=0)])
    origin = np.array([np.interp(start, time, c) for c in state.T])
    inside = np.flatnonzero((time >= start + low) & (time <= start + high))
    if len(inside) == 0:
        raise InputError(f"{name}: time span", f"{time[-1] - start:.3g} s from the cycle start {start:g} s",
                         f"at least one gait cycle ({low:g}-{high:g} s)")
    distance = np.degrees(np.sqrt(np.mean((state[inside] - origin) ** 2, axis=1)))
    step = float(np.median(np.diff(time)))
    half_width = max(1, int(round(STATE_TIME_SCALE_S / step)))
    for i, k in enumerate(inside):
        neighbours = distance[max(0, i - half_width):i + half_width + 1]
        if distance[i] <= neighbours.min() and distance[i] < KINEMATIC_MATCH_DEG:
            return _refined_minimum(time, distance ** 2, inside, i)
    raise InputError(f"{name}: end of the gait cycle", f"right-leg state {distance.min():.1f} deg RMS from t = "
                     f"{start:g} s at best", f"a return within {KINEMATIC_MATCH_DEG:g} deg "
                     f"{low:g}-{high:g} s later (a recording of a whole cycle, ground reactions with the next "
                     "right-foot heel strike, or a file of one cycle)")


def _refined_minimum(time: np.ndarray, squared: np.ndarray, inside: np.ndarray, i: int) -> float:
    """The time of the minimum of the squared state distance near sample ``inside[i]``: the vertex
    of the parabola through it and its two neighbours (the distance is sampled at the file's
    frames; the squared distance is smooth and quadratic near its minimum)."""
    k = int(inside[i])
    if i == 0 or i == len(inside) - 1:
        return float(time[k])
    a, b, c = squared[i - 1], squared[i], squared[i + 1]
    curvature = a - 2.0 * b + c
    if curvature <= 0.0:
        return float(time[k])
    offset = float(np.clip(0.5 * (a - c) / curvature, -0.5, 0.5))
    step = time[k + 1] - time[k] if offset > 0 else time[k] - time[k - 1]
    return float(time[k] + offset * step)


def _cycle(name: str, time: np.ndarray, coordinates: dict, right: FootEvents | None,
           start: float | None) -> tuple[float, float, str, bool]:
    """``(t_0, t_0 + T, how, assumed)`` of the first full cycle (module Notes, "Cycle");
    ``assumed``: the start is neither a measured heel strike nor the given ``start``."""
    if start is not None:
        if not (isinstance(start, (int, float)) and not isinstance(start, bool) and math.isfinite(start)) \
                or not time[0] <= start < time[-1]:
            raise InputError("start", start, f"a time within the kinematics, {time[0]:g}-{time[-1]:g} s")
    low, high = CYCLE_RANGE_S
    if right is None:
        begin = float(time[0]) if start is None else float(start)
        how = "the given start" if start is not None else "the first frame"
        return (begin, _kinematic_cycle_end(name, time, coordinates, begin),
                f"{how}; end where the right leg's angles return (kinematics)", start is None)
    first = time[0] if start is None else start
    strikes = [h for h in right.heel_strikes if first - 1e-9 <= h <= time[-1] - low]
    for a, b in zip(strikes[:-1], strikes[1:]):
        if low <= b - a <= high and b <= time[-1] + 1e-9:
            return float(a), float(b), "ground reaction forces (right-foot heel strikes)", False
    failure = None
    for a in strikes:
        try:
            return (float(a), _kinematic_cycle_end(name, time, coordinates, float(a)),
                    "ground reaction forces (right-foot heel strike); end where the right leg's angles return "
                    "(kinematics)", False)
        except InputError as err:
            failure = failure or err
    if failure is not None:
        raise failure
    if start is not None:
        return (float(start), _kinematic_cycle_end(name, time, coordinates, float(start)),
                "the given start (no right-foot heel strike on a plate after it); end where the right leg's "
                "angles return (kinematics)", False)
    seen = ", ".join(f"{h:.3f}" for h in right.heel_strikes) or "none"
    raise InputError("ground reactions: right-foot heel strikes", f"{seen} s, kinematics {time[0]:g}-{time[-1]:g} s",
                     f"a right-foot heel strike on a plate (the foot_r vertical force rising through "
                     f"{right.threshold_N:g} N) at least {low:g} s before the kinematics end, or --start SECONDS "
                     "(start=) at a right-foot initial contact")


def _check_covers(name: str, time: np.ndarray, start: float, end: float, what: str) -> None:
    if time[0] > start + 1e-9 or time[-1] < end - 1e-9:
        raise InputError(f"{name}: time span", f"{time[0]:g}-{time[-1]:g} s",
                         f"{what} covering the gait cycle {start:g}-{end:g} s")


def _moment_label(name: str) -> str:
    return f"{name}_force" if name in TRANSLATIONS else f"{name}_moment"


#: A recording whose pelvis advances at under this fraction of the given speed is a treadmill trial.
TREADMILL_FRACTION = 0.5


def _on_a_treadmill(time: np.ndarray, coordinates: dict, speed: float) -> bool:
    """True when ``pelvis_tx`` exists and advances at under :data:`TREADMILL_FRACTION` of ``speed``."""
    if "pelvis_tx" not in coordinates:
        return False
    tx = coordinates["pelvis_tx"]
    return abs(tx[-1] - tx[0]) < TREADMILL_FRACTION * abs(speed) * (time[-1] - time[0])


def _overground(time: np.ndarray, coordinates: dict, loads: GroundLoads | None, speed: float):
    """A treadmill trial in the frame of the ground walked over: every x plus ``v (t - t_first)``.

    The frame moves at constant velocity, so accelerations, forces and the inverse dynamics are
    unchanged (Galilean invariance); the points of the loads move with it, which adds
    ``v (t - t_first) F_y`` to each foot's moment about the origin.
    """
    out = dict(coordinates)
    out["pelvis_tx"] = coordinates["pelvis_tx"] + speed * (time - time[0])
    if loads is None:
        return out, None
    shift = speed * (loads.time - time[0])
    moment = {side: loads.moment[side] + shift * loads.force[side][:, 1] for side in loads.moment}
    return out, GroundLoads(loads.time, loads.force, moment, loads.path)


def _check_speed(speed, field: str) -> float:

    low, high = SPEED_RANGE_M_S
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not math.isfinite(speed) \
            or not low <= speed <= high:
        raise InputError(field, speed, f"a walking speed in {low}-{high} m/s")
    return float(speed)


# ------------------------------------------------------------------------------- entry points
def hip_in_pelvis_of_osim(path) -> tuple[float, float]:
    """Where an OpenSim model puts the right hip joint centre in its pelvis frame, m (x forward, y up).

    Parameters
    ----------
    path : str or Path
        An OpenSim 4 ``.osim`` (the ``hip_r`` joint's parent offset frame on the pelvis) or an
        OpenSim 3 one (``location_in_parent`` of ``hip_r``), e.g. the scaled model of the trial.

    Returns
    -------
    (float, float)
        The sagittal components of the translation, m; for :func:`from_data`'s ``hip_in_pelvis``.
    """
    name = str(path)
    root = read_xml_root(name, "an existing OpenSim .osim model")
    for joint in root.iter():
        if joint.get("name") != "hip_r" or not joint.tag.endswith("Joint"):
            continue
        texts = [frame.findtext("translation") for frame in joint.iter("PhysicalOffsetFrame")
                 if (frame.findtext("socket_parent") or "").rstrip("/").endswith("pelvis")]
        texts.append(joint.findtext("location_in_parent"))
        for text in texts:
            try:
                x, y = (float(v) for v in (text or "").split()[:2])
            except ValueError:
                continue
            return x, y
    raise InputError(f"{name}: joint 'hip_r'", "no translation in the pelvis frame found",
                     "an OpenSim gait model with a hip_r joint whose parent frame is on the pelvis")


def _pair_of_numbers(field: str, value) -> tuple[float, float]:
    """``value`` as two floats (a tuple, list or array of two real numbers; not a string)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list, np.ndarray)) or len(value) != 2 \
            or any(isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) for v in value):
        raise InputError(field, value, "two numbers (m): the hip centre in the pelvis frame")
    return float(value[0]), float(value[1])


def _hips_centred(coordinates: dict, hip_in_pelvis: tuple[float, float], name: str) -> dict:
    """``pelvis_tx/ty`` moved from the data model's pelvis origin to the hip centres (our pelvis origin).

    ``p_hip = p_origin + R(pelvis_tilt) h`` with ``h`` the hip centre in the data's pelvis frame.
    """
    hx, hy = hip_in_pelvis
    if not (math.isfinite(hx) and math.isfinite(hy)) or math.hypot(hx, hy) > 0.3:
        raise InputError("hip_in_pelvis", hip_in_pelvis, "a hip centre within 0.3 m of the pelvis origin, m")
    lacking = [n for n in ("pelvis_tx", "pelvis_ty") if n not in coordinates]
    if lacking:
        raise InputError(f"{name}: columns", ", ".join(lacking) + " missing", "pelvis_tx and pelvis_ty to move")
    tilt = coordinates.get("pelvis_tilt", 0.0)
    out = dict(coordinates)
    out["pelvis_tx"] = coordinates["pelvis_tx"] + np.cos(tilt) * hx - np.sin(tilt) * hy
    out["pelvis_ty"] = coordinates["pelvis_ty"] + np.sin(tilt) * hx + np.cos(tilt) * hy
    return out


def from_data(model: HumanModel, kinematics, *, moments=None, grf=None, external_loads=None,
              speed: float | None = None, start: float | None = None,
              cutoff_hz: float | None = CUTOFF_HZ, hip_in_pelvis=None, only_leg: str | None = None) -> Gait:
    """A gait from a lab's files: measured kinematics with measured moments or ground reactions.

    Parameters
    ----------
    model : HumanModel
        The body the data are put on (its height and mass should be the subject's).
    kinematics : str, Path or walkassist.formats.Table
        OpenSim ``.mot``/``.sto`` (as InverseKinematicsTool writes it; degrees or radians per its
        ``inDegrees`` header; a 3D model's extra columns are ignored) or a walkassist CSV, with
        the coordinate names of OpenSim's gait models (:data:`OPENSIM_MODELS`; at least
        ``hip_flexion_r``, ``knee_angle_r``, ``ankle_angle_r``; a Rajagopal or Lai-Arnold knee,
        positive in flexion, is recognised by its ``knee_angle_r_beta`` column and negated); or a
        walkassist ``states.csv`` (``q_``, ``qd_``, ``qdd_`` columns), taken as exactly one cycle
        with exact derivatives (no filter).
    moments : str or Path, optional
        OpenSim InverseDynamicsTool output (``hip_flexion_r_moment``, ``pelvis_tx_force``, ...),
        N m and N, used as they are (interpolated to the gait's frames).
    grf, external_loads : str or Path, optional
        Ground reactions (``.mot``) and the OpenSim ExternalLoads ``.xml`` that names their
        columns and bodies; ``grf`` defaults to the XML's ``<datafile>`` (a path that does not
        exist on this machine, such as the Windows path of the machine that wrote the XML, is
        looked for by its file name next to the XML). Without ``moments`` the joint moments are
        our model's inverse dynamics with these loads.
    speed : float, optional
        Walking speed, m/s; default from ``pelvis_tx`` (required when the file has none, or on a
        treadmill: a trial whose pelvis advances at under half this speed is moved into the frame
        of the ground walked over, ``x + v t``, which leaves the dynamics unchanged).
    start : float, optional
        Time (s) of a right-foot initial contact to start the cycle at, when the loads have no
        right-foot heel strike (a plate's heel strike at or after it is used when there is one).
    cutoff_hz : float or None
        Low-pass cut-off of kinematics and loads, Hz (module Notes); None for no filter.
    hip_in_pelvis : (float, float), optional
        The hip joint centre in the pelvis frame of the model the kinematics were computed on, m
        (:func:`hip_in_pelvis_of_osim` reads it from its ``.osim``). Our ``pelvis_tx/ty`` are the
        hip centres' position; OpenSim's gait models put the pelvis origin about 7 cm in front of
        and above them, so their ``pelvis_tx/ty`` must be moved. Needed for the ground-reaction
        route on such files (measured on OpenSim's gait10dof18musc trial, 2026-12-17: without it the
        pelvis-moment residual was 51.8 instead of 9.5 N m RMS and the right hip and knee moments
        30.3 and 34.5 N m RMS off OpenSim's, instead of 4.4 and 5.4); default: the file's pelvis origin is the
        hip centre (walkassist's own files). Without it, a warning says when the residuals point to
        a missing hip centre (:mod:`walkassist.gait.data.plausibility`).
    only_leg : {"r", "l"}, optional
        Analyse only this leg, whose stances the plates hold: its moments come from its own loads
        (a leg's joint moments depend on no other load), and the other leg is this one half a
        cycle later (angles, loads and moments). Default: both legs, the stances off the plates
        completed from the same foot's stance a stride away (module Notes, "Plates").

    Returns
    -------
    Gait
        ``source = "measured"``; ``solver`` records the files, the cycle and how it was found,
        the filter, the periodicity mismatch of every coordinate (deg or m), the coordinates held
        at 0 or taken from the other leg, where the pelvis residuals come from, and with loads
        the plates' events (``events``), the completed stances (``completed``) and the
        plausibility warnings (``warnings``, one line each).

    Raises
    ------
    InputError
        A file that fails its reader's checks (named by file, line and column), missing
        columns, angles in the wrong unit or sign, a recording shorter than one cycle, loads or
        moments that do not cover the cycle, an ExternalForce on a body that is not a foot, loads
        with no right-foot heel strike (and no ``start``), a foot on the ground off the plates that
        no stance of it on a plate completes (the interval named), a speed outside 0.7-1.8 m/s,
        or neither ``moments`` nor the loads (with both, the moments are used as given and the
        loads give the cycle and the ground forces).

    Notes
    -----
    Cycle detection, the filter and the loads are described in the module Notes. Coordinates our
    model has and the file lacks are held at 0 (``lumbar_extension``, ``neck_flexion``,
    ``pelvis_tilt``), a missing left leg is the right leg half a cycle later, a missing
    ``pelvis_tx`` is ``speed t``; the ground-reaction route needs ``pelvis_tx`` and ``pelvis_ty``
    (the loads' points are in the lab frame).
    """
    if not isinstance(model, HumanModel):
        raise InputError("model", model, "a walkassist.HumanModel")
    if grf is not None and external_loads is None:
        raise InputError("external_loads", None, "the ExternalLoads .xml that goes with the GRF file")
    if moments is None and external_loads is None:
        raise InputError("moments / external_loads", None,
                         "an InverseDynamicsTool .sto of moments, or ground reactions with their ExternalLoads .xml "
                         "(angles alone leave the kinetics open: use walkassist.gait.problems.track for those)")
    table, coordinates, exact, notes = _read_kinematics(kinematics, model.coordinate_names)
    loads = _read_ground_loads(grf, external_loads) if external_loads is not None else None
    record = {"kinematics": table.path or "kinematics", "moments": None if moments is None else str(moments),
              "grf": None if loads is None else loads.path,
              "external_loads": None if external_loads is None else str(external_loads)}
    return gait_from_measurements(model, table.time, coordinates, exact=exact, loads=loads, moments=moments,
                                  speed=speed, start=start, cutoff_hz=cutoff_hz, hip_in_pelvis=hip_in_pelvis,
                                  only_leg=only_leg, name=table.path or "kinematics", record=record,
                                  read_notes=notes)


def gait_from_measurements(model: HumanModel, time: np.ndarray, coordinates: dict, *, exact: bool = False,
                           loads: GroundLoads | None = None, moments=None, speed: float | None = None,
                           start: float | None = None, cutoff_hz: float | None = CUTOFF_HZ, hip_in_pelvis=None,
                           only_leg: str | None = None, name: str = "kinematics", record: dict | None = None,
                           read_notes=(), check_hip_centre: bool = True) -> Gait:
    """The measured gait of :func:`from_data` from kinematics and loads already read.

    Parameters
    ----------
    model : HumanModel
    time : ndarray (frames,)
        s, of the kinematics.
    coordinates : dict of str to ndarray (frames,)
        Coordinates by name, m and rad (``q_``, ``qd_``, ``qdd_`` states with ``exact``).
    exact : bool
        ``coordinates`` are exact states of one cycle.
    loads : GroundLoads, optional
    moments, speed, start, cutoff_hz, hip_in_pelvis, only_leg
        As :func:`from_data`.
    name : str
        The kinematics' source, for messages.
    record : dict, optional
        Where the inputs came from, copied into ``solver``.
    read_notes : sequence of str
        What was done to read the inputs (recorded as ``read``).
    check_hip_centre : bool
        Run the hip-centre plausibility check (module :mod:`walkassist.gait.data.plausibility`).

    Returns
    -------
    Gait
    """
    if cutoff_hz is not None and (isinstance(cutoff_hz, bool) or not isinstance(cutoff_hz, (int, float))
                                  or not math.isfinite(cutoff_hz) or cutoff_hz <= 0):
        raise InputError("cutoff_hz", cutoff_hz, "a positive cut-off frequency in Hz, or None for no filter")
    if only_leg not in (None, "r", "l"):
        raise InputError("only_leg", only_leg, "'r' or 'l' (the leg whose stances the plates hold), or None")
    if only_leg is not None and (loads is None or moments is not None or exact):
        raise InputError("only_leg", only_leg, "None unless the moments come from the ground reactions of a "
                         "kinematics file (it chooses which foot's plates to use)")
    original, raw_loads = coordinates, loads
    if hip_in_pelvis is not None:
        hip_in_pelvis = _pair_of_numbers("hip_in_pelvis", hip_in_pelvis)
        if exact:
            raise InputError("hip_in_pelvis", hip_in_pelvis, "None with a walkassist states file (already at the hips)")
        coordinates = _hips_centred(coordinates, hip_in_pelvis, name)
    notes: dict = {}
    warnings: list[str] = []
    if read_notes:
        notes["read"] = list(read_notes)
    if loads is not None and loads.notes:
        notes.setdefault("read", []).extend(loads.notes)
    if not exact and speed is not None and _on_a_treadmill(time, coordinates, speed):
        coordinates, loads = _overground(time, coordinates, loads, speed)
        notes["treadmill"] = (f"pelvis_tx advances at under {TREADMILL_FRACTION:g} x the speed: moved to the ground "
                              "frame, x + v (t - t_first) for the pelvis and the loads' points")
        notes["treadmill_frame_speed_m_s"] = float(speed)
    events = None if loads is None else {s: foot_events(loads.time, loads.force[s][:, 1]) for s in ("r", "l")}
    if exact:
        t0, t1, how, assumed_start = float(time[0]), float(time[-1]), "the states file (one cycle)", False
        if not CYCLE_RANGE_S[0] <= t1 - t0 <= CYCLE_RANGE_S[1]:
            raise InputError(f"{name}: time span", t1 - t0, f"one gait cycle of {CYCLE_RANGE_S[0]:g}-{CYCLE_RANGE_S[1]:g} s")
        grid = time - t0
        q, qd, qdd = (np.column_stack([coordinates[f"{p}_{n}"] for n in model.coordinate_names])
                      for p in ("q", "qd", "qdd"))
        notes["filter"] = "none (exact states)"
    else:
        t0, t1, how, assumed_start = _cycle(name, time, coordinates, None if events is None else events["r"], start)
        period = t1 - t0
        samples = _samples(time, t0, period)
        grid = period * np.arange(samples + 1) / samples
        q, qd, qdd, assumed = _coordinates_on_cycle(coordinates, time, t0, period, samples, cutoff_hz, speed, name,
                                                    needs_pelvis=loads is not None and moments is None,
                                                    names=model.coordinate_names, only_leg=only_leg)
        notes.update(assumed)
        notes["filter"] = ("none (periodic cubic spline)" if cutoff_hz is None else
                           f"periodic zero-phase Butterworth gain 1/(1+(f/fc)^4), fc = {cutoff_hz:g} Hz")
    if assumed_start:
        warnings.append(f"no ground reactions: assumed a right-foot initial contact at {t0:.4f} s, the first frame "
                        "(the cycle's t = 0); give --start SECONDS (start=) at one, or the GRF")
    period = t1 - t0
    tx = q[:, model.coordinate_names.index("pelvis_tx")]
    if speed is None:
        speed = float((tx[-1] - tx[0]) / period)
        field = f"{name}: speed from pelvis_tx (on a treadmill, give the belt speed)"
    else:
        field = "speed"
    speed = _check_speed(speed, field)

    contact, ground_moments = {}, None
    if loads is not None:
        _check_covers(loads.path, loads.time, t0, t1, "ground reactions")
        stride = float(tx[-1] - tx[0])
        loads, gaps = _covered_loads(loads, events, t0, period, stride, only_leg, model.mass * model.gravity)
        on_ground = {s: _on_ground(events[s], [g for g in gaps if g.side == s], t0 + grid) for s in ("r", "l")}
        filtered = not exact and cutoff_hz is not None
        forces, ground_moments = _loads_on_cycle(loads, t0, period, grid, cutoff_hz if filtered else None,
                                                 (tx[0], tx[-1]), on_ground if filtered else None)
        covered = only_leg or "r"
        notes["events"] = {"threshold_N": CONTACT_THRESHOLD_N, "from": "the raw (unfiltered) vertical forces",
                           "r": events["r"].as_dict(), "l": events["l"].as_dict(),
                           "stance_fraction": _stance_share(events[covered], gaps, covered, t0, period)}
        if gaps:
            notes["completed"] = [{"foot": f"foot_{g.side}", "start_s": max(g.start, t0), "end_s": min(g.end, t1),
                                   "from_strides": g.strides} for g in gaps]
            warnings.append("completed from periodicity (each from the same foot's stance on a plate one stride "
                            "away, its centre of pressure moved by the stride): "
                            + "; ".join(f"{g.describe(t0, period)} from {g.strides:+d} stride" for g in gaps))
        if only_leg is not None:
            other = "l" if only_leg == "r" else "r"
            forces[other], ground_moments[other] = _half_cycle_later(grid, forces[only_leg], ground_moments[only_leg],
                                                                     stride)
            notes["only_leg"] = (f"foot_{only_leg}'s loads only; foot_{other}'s are foot_{only_leg}'s half a cycle "
                                 "later")
        contact = {f"{s}_measured": forces[s] for s in ("r", "l")}
    if moments is not None:
        generalized, residual_note = _moments_on_cycle(moments, t0, grid, model.coordinate_names)
        notes["moments_from"] = "the moments file, as given"
    else:
        generalized = model.inverse_dynamics(q, qd, qdd, external_forces=_foot_forces(model, q, forces, ground_moments))
        residual_note = "inverse dynamics of the model with the measured ground reactions"
        if only_leg is not None:
            generalized = _mirror_leg_moments(generalized, model.coordinate_names, only_leg, grid)
            residual_note += f" (the other foot's loads mirrored from foot_{only_leg})"
        notes["moments_from"] = residual_note
    solver = {"method": "from_data", "status": "data", **(record or {"kinematics": name}),
              "cycle": {"start_s": t0, "end_s": t1, "found_from": how}, "pelvis_residuals": residual_note,
              "hip_in_pelvis_m": None if hip_in_pelvis is None else list(hip_in_pelvis), **notes}
    gait = Gait(model, speed, grid, q, qd, qdd, generalized, contact, solver, "measured", ground_moments)
    if loads is not None and moments is None:
        warnings += residual_warnings(gait)
        mass = mass_warning(gait)
        if mass:
            warnings.append(mass)
        hip = gait.moments[:, 2]
        if (check_hip_centre and hip_in_pelvis is None and not exact
                and np.sqrt(np.mean(hip ** 2)) > RESIDUAL_MOMENT_FRACTION * model.mass * model.gravity * model.height):
            try:
                alternative = gait_from_measurements(model, time, original, loads=raw_loads, speed=speed, start=start,
                                                     cutoff_hz=cutoff_hz, only_leg=only_leg, name=name,
                                                     hip_in_pelvis=typical_hip_in_pelvis(model.height),
                                                     check_hip_centre=False)
            except InputError:
                alternative = None
            line = None if alternative is None else hip_centre_warning(gait, alternative)
            if line:
                warnings.append(line)
    if warnings:
        solver["warnings"] = warnings
    return gait


def _covered_loads(loads: GroundLoads, events: dict, t0: float, period: float, stride: float, only_leg: str | None,
                   weight: float) -> tuple[GroundLoads, list[Uncovered]]:
    """The loads with each foot's stances off the plates completed (module Notes, "Plates"), and
    those stances; refuses a foot on the ground that no stance on a plate completes."""
    sides = ("r", "l") if only_leg is None else (only_leg,)
    step = float(np.median(np.diff(loads.time)))
    gaps = uncovered_intervals({s: events[s] for s in sides}, t0, period, margin=2.0 * step)
    force, moment = dict(loads.force), dict(loads.moment)
    for side in sides:
        force[side], moment[side] = complete_uncovered(loads.time, loads.force[side], loads.moment[side],
                                                       [g for g in gaps if g.side == side], period, stride)
    if only_leg is None:
        inside = (loads.time >= t0 - 1e-9) & (loads.time <= t0 + period + 1e-9)
        vertical = {s: force[s][inside, 1] for s in ("r", "l")}
        holes = unsupported_intervals(loads.time[inside], vertical["r"] + vertical["l"], weight)
        if holes:
            a, b = max(holes, key=lambda hole: hole[1] - hole[0])
            where = (loads.time[inside] >= a) & (loads.time[inside] <= b)
            off = [f"foot_{s}" for s in ("r", "l") if np.max(vertical[s][where]) <= CONTACT_THRESHOLD_N] or ["a foot"]
            lowest = float(np.min(vertical["r"][where] + vertical["l"][where]))
            raise InputError(f"{loads.path}: {' or '.join(off)} on the ground off the plates at {a:.3f}-{b:.3f} s "
                             f"({100 * (a - t0) / period:.0f}-{100 * (b - t0) / period:.0f} % of the cycle)",
                             f"{lowest:.0f} N on both feet",
                             f"at least {NO_FLIGHT_FRACTION:g} body weight on the feet at every instant (walking has "
                             "no flight phase), each foot on a plate or completed from its stance on a plate a "
                             "stride away, which this trial does not hold; or --only-leg r|l (only_leg=) to analyse "
                             "the leg whose stances the plates hold")
    return GroundLoads(loads.time, force, moment, loads.path, loads.notes), gaps


def _on_ground(events: FootEvents, gaps: list[Uncovered], times: np.ndarray) -> np.ndarray:
    """Whether the foot is on the ground at ``times`` (s): in a measured or completed stance."""
    mask = in_stance(events, times)
    for g in gaps:
        mask |= (times >= g.start) & (times <= g.end)
    return mask


def _stance_share(events: FootEvents, gaps: list[Uncovered], side: str, t0: float, period: float) -> float:
    """The fraction of ``[t0, t0 + period]`` in which the foot is in a measured or completed stance."""
    intervals = sorted([(s.start, s.end) for s in events.stances] + [(g.start, g.end) for g in gaps if g.side == side])
    total, reach = 0.0, t0
    for a, b in intervals:
        a, b = max(a, reach), min(b, t0 + period)
        if b > a:
            total += b - a
            reach = b
    return total / period


def _half_cycle_later(grid: np.ndarray, force: np.ndarray, moment: np.ndarray, stride: float):
    """The other foot's force and moment about the ground origin on the gait grid: this foot's half
    a cycle later, half a stride back: ``F_o(t) = F(t + T/2)``, ``M_o(t) = M(t + T/2) - (L/2) F_y(t + T/2)``,
    with ``M(t + T) = M(t) + L F_y(t)`` past the cycle's end (the same stance a stride on)."""
    period = grid[-1]
    later = grid + 0.5 * period
    wrapped = later > period
    tau = np.where(wrapped, later - period, later)
    f = np.column_stack([np.interp(tau, grid, force[:, a]) for a in (0, 1)])
    m = np.interp(tau, grid, moment) + (np.where(wrapped, stride, 0.0) - 0.5 * stride) * f[:, 1]
    return f, m


def _mirror_leg_moments(moments: np.ndarray, names, leg: str, grid: np.ndarray) -> np.ndarray:
    """``moments`` with the other leg's joint moments replaced by ``leg``'s half a cycle later."""
    out = moments.copy()
    period = grid[-1]
    tau = np.mod(grid + 0.5 * period, period)
    other = "l" if leg == "r" else "r"
    for joint in ("hip_flexion", "knee_angle", "ankle_angle"):
        out[:, names.index(f"{joint}_{other}")] = np.interp(tau, grid, moments[:, names.index(f"{joint}_{leg}")])
    return out


def _coordinates_on_cycle(coordinates: dict, time: np.ndarray, t0: float, period: float, samples: int,
                          cutoff_hz: float | None, speed: float | None, name: str, needs_pelvis: bool, names,
                          only_leg: str | None = None):
    """``q, qd, qdd`` (frames, coordinates ``names``) on the uniform cycle grid, and what was assumed;
    with ``only_leg`` the other leg's angles are that leg's half a cycle later."""
    source = only_leg or "r"
    other = "l" if source == "r" else "r"
    present = [n for n in coordinates if only_leg is None or not n.endswith(f"_{other}") or n.startswith("pelvis")]
    values = np.column_stack([coordinates[n] for n in present])
    series = PeriodicFit.fit(time, values, t0, period, samples, cutoff_hz)
    grid = t0 + period * np.arange(samples + 1) / samples
    keep = [n == "pelvis_tx" for n in present]
    fitted = [series.evaluate(grid, order, keep) for order in (0, 1, 2)]
    out = [np.zeros((samples + 1, len(names))) for _ in range(3)]
    for k, n in enumerate(present):
        for array, f in zip(out, fitted):
            array[:, names.index(n)] = f[:, k]
    mismatch = {n: float(series.drift[k] if n in TRANSLATIONS else np.degrees(series.drift[k]))
                for k, n in enumerate(present) if n != "pelvis_tx"}
    assumed = {"periodicity_mismatch": mismatch, "periodicity_mismatch_units": "m for pelvis_ty, deg for angles"}
    if needs_pelvis:
        lacking = [n for n in ("pelvis_tx", "pelvis_ty") if n not in present]
        if lacking:
            raise InputError(f"{name}: columns", ", ".join(lacking) + " missing",
                             "pelvis_tx and pelvis_ty (the ground reactions' points are in the lab frame)")
    mirrored = []
    for joint in RIGHT_LEG:
        own, target = f"{joint[:-2]}_{source}", f"{joint[:-2]}_{other}"
        if target not in present and own in present:
            shifted = [series.evaluate(grid + 0.5 * period, order)[:, present.index(own)] for order in (0, 1, 2)]
            for array, f in zip(out, shifted):
                array[:, names.index(target)] = f
            mirrored.append(target)
    if mirrored:
        side = {"r": "right", "l": "left"}[source]
        assumed[f"from_the_{side}_leg_half_a_cycle_later"] = mirrored
    held = [n for n in ("pelvis_tilt", "lumbar_extension", "neck_flexion") if n not in present]
    if held:
        assumed["held_at_zero"] = held
    if "pelvis_tx" not in present:
        if speed is None:
            raise InputError("speed", None, f"a walking speed in m/s ({name} has no pelvis_tx column)")
        j = names.index("pelvis_tx")
        out[0][:, j], out[1][:, j] = speed * (grid - t0), speed
        assumed["pelvis_tx"] = "speed times time"
    return out[0], out[1], out[2], assumed


def _loads_on_cycle(loads: GroundLoads, t0: float, period: float, grid: np.ndarray, cutoff_hz: float | None,
                    progression: np.ndarray, on_ground: dict | None = None):
    """Per-foot force (frames, 2) and moment about the ground origin (frames,) on the gait grid.

    The moment is filtered about the point ``(x_p(t), 0)`` that moves with the walking progression
    (``x_p = progression[0] + (progression[1] - progression[0]) (t - t0) / T``, the pelvis's mean
    advance): about it each foot's moment is periodic over the cycle (a foot's next stance is one
    stride further on, and so is the point), so the periodic filter sees no jump. ``on_ground``
    (side -> bool per grid frame): the filtered loads are zero where the foot is off the ground
    (module Notes, "Plates")."""
    forces, moments = {}, {}
    start, end = progression
    for side in ("r", "l"):
        fx, fy = loads.force[side].T
        moving = start + (end - start) * (loads.time - t0) / period
        values = np.column_stack([fx, fy, loads.moment[side] - moving * fy])
        if cutoff_hz is None:
            fitted = np.array([np.interp(t0 + grid, loads.time, c) for c in values.T]).T
        else:
            series = PeriodicFit.fit(loads.time, values, t0, period, _samples(loads.time, t0, period), cutoff_hz)
            fitted = series.evaluate(t0 + grid, 0, True)
        on = np.ones(len(grid)) if on_ground is None else on_ground[side].astype(float)
        forces[side] = fitted[:, :2] * on[:, None]
        moments[side] = (fitted[:, 2] + (start + (end - start) * grid / period) * fitted[:, 1]) * on
    return forces, moments


def _foot_forces(model: HumanModel, q: np.ndarray, forces: dict, ground_moments: dict) -> list[PointForce]:
    """Each foot's ``(F, M_O)`` as a force at the foot origin (the ankle) plus a moment."""
    poses = model.body_poses(q)
    out = []
    for side in ("r", "l"):
        ankle = poses[f"foot_{side}"][:, :2]
        f = forces[side]
        moment = ground_moments[side] - (ankle[:, 0] * f[:, 1] - ankle[:, 1] * f[:, 0])
        out.append(PointForce(f"foot_{side}", np.zeros((len(q), 2)), f, moment))
    return out


def _moments_on_cycle(path, t0: float, grid: np.ndarray, names) -> tuple[np.ndarray, str]:
    """The generalized forces ``names`` of an ID ``.sto`` at ``t0 + grid``, and where the residuals come from."""
    # an InverseDynamicsTool .sto: <coordinate>_moment / <coordinate>_force columns
    table = read_mot(path, [f"{n}_moment" for n in RIGHT_LEG], MIN_FRAMES, check_degrees=False)
    _check_covers(table.path, table.time, t0, t0 + grid[-1], "moments")
    period = grid[-1]
    out = np.zeros((len(grid), len(names)))
    for j, n in enumerate(names):
        label = _moment_label(n)
        if label in table.labels:
            out[:, j] = np.interp(t0 + grid, table.time, table.column(label))
        elif n.endswith("_l") and _moment_label(n[:-2] + "_r") in table.labels:
            shifted = t0 + np.mod(grid + 0.5 * period, period)
            out[:, j] = np.interp(shifted, table.time, table.column(_moment_label(n[:-2] + "_r")))
    pelvis = [_moment_label(n) for n in names[:3]]
    note = "from the moments file" if all(p in table.labels for p in pelvis) else "unknown"
    return out, note


def normative(model: HumanModel, speed: float) -> Gait:
    """The average adult's gait (Bovi et al. 2011) at ``speed``, scaled to the model's height and mass.

    Parameters
    ----------
    model : HumanModel
    speed : float
        m/s, within :func:`walkassist.gait.data.reference.speed_range` of the model's height.

    Returns
    -------
    Gait
        ``source = "normative"``: 101 frames over the reference's stride time; the reference's
        mean angles as our coordinates; its mean hip, knee and ankle moments times the mass as the
        joint moments (left leg: the right half a cycle later); its mean vertical and
        antero-posterior ground reaction per foot.

    Notes
    -----
    This is the kinematics and kinetics of the average adult, not a motion our model's dynamics
    produce: the moments are the data's, not our inverse dynamics, so the pelvis residuals are
    not computed (zeros, :attr:`Gait.has_pelvis_residuals` false), lumbar and neck moments are 0
    (the data have none; Eq. 2 then counts hip, knee and ankle), and the ground reactions have no
    point of application. Angles: :func:`walkassist.gait.data.reference.bovi_coordinates` (knee
    negated, ankle re-zeroed at initial contact, the data's pelvis tilt), trunk upright
    (``lumbar_extension = -pelvis_tilt``) and head level (``neck_flexion = 0``), each the
    periodic cubic spline through the 101 samples (:class:`PeriodicFit`, no filter) with exact
    derivatives; ``pelvis_tx = v t``; ``pelvis_ty`` the height that keeps the lowest contact point
    on the ground, smoothed by the same series at 6 Hz. Moment signs: :data:`MOMENT_SIGNS`.
    Interpolation in speed and scaling to height: :func:`walkassist.gait.reference_at`.
    """
    if not isinstance(model, HumanModel):
        raise InputError("model", model, "a walkassist.HumanModel")
    ref = reference_at(speed, model.height)
    period = ref.stride_time
    frames = len(ref.pct)
    time = period * ref.pct / 100.0
    angles = bovi_coordinates(ref)
    angles["lumbar_extension"] = -angles["pelvis_tilt"]
    for joint in RIGHT_LEG:
        angles[joint[:-2] + "_l"] = angles[joint]
    curves = list(angles)
    series = PeriodicFit.fit(time, np.column_stack([angles[n] for n in curves]), 0.0, period, frames - 1, None)
    q, qd, qdd = (np.zeros((frames, len(model.coordinate_names))) for _ in range(3))
    for k, n in enumerate(curves):
        at = time + 0.5 * period if n.endswith("_l") else time
        for array, order in ((q, 0), (qd, 1), (qdd, 2)):
            array[:, model.coordinate_names.index(n)] = series.evaluate(at, order)[:, k]
    tx = model.coordinate_names.index("pelvis_tx")
    q[:, tx], qd[:, tx] = speed * time, speed
    lowest = np.min([model.point_kinematics(model.contact_body(side, name), point, q)[0][:, 1]
                     for side, name, point in model.contact_points], axis=0)
    height = PeriodicFit.fit(time, -lowest[:, None], 0.0, period, frames - 1, CUTOFF_HZ)
    ty = model.coordinate_names.index("pelvis_ty")
    for array, order in ((q, 0), (qd, 1), (qdd, 2)):
        array[:, ty] = height.evaluate(time, order)[:, 0]
    moments = np.zeros((frames, len(model.coordinate_names)))
    half = (np.arange(frames) + (frames - 1) // 2) % (frames - 1)
    for joint, (curve, sign) in MOMENT_SIGNS.items():
        right = sign * ref.mean[curve] * model.mass
        moments[:, model.coordinate_names.index(joint)] = right
        moments[:, model.coordinate_names.index(joint[:-2] + "_l")] = right[half]
    weight = model.mass * model.gravity
    right_force = np.column_stack([ref.mean["grf_ap_BW"], ref.mean["grf_vertical_BW"]]) * weight
    contact = {"r_normative": right_force, "l_normative": right_force[half]}
    solver = {"method": "normative", "status": "data",
              "reference": "Bovi et al. 2011, Gait & Posture 33:6-13 (adults), mean curves",
              "reference_speed_m_s": ref.reference_speed, "extrapolated": ref.extrapolated,
              "pelvis_residuals": "unknown", "held_at_zero": ["neck_flexion"],
              "assumed": "trunk upright (lumbar_extension = -pelvis_tilt); lumbar and neck moments 0"}
    return Gait(model, float(speed), time, q, qd, qdd, moments, contact, solver, "normative", None)
