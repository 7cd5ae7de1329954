"""Lab files made from a gait: an overground trial over force plates, as a gait lab records it.

A predicted gait is one exact, periodic cycle with its ground reactions. A lab has something
else: a few strides walked over a walkway with two (or a few) force plates, each plate measuring
the one foot that lands on it, written by its software as OpenSim files or as C3D. These
functions make such trials from a gait, so that the data route (:func:`walkassist.gait.from_data`,
:func:`walkassist.gait.data.c3d.from_c3d`) can be checked against a gait whose true kinetics are known,
and so that a lab can try the route before its own files are ready.

Notes
-----
**The walk.** The cycle is repeated periodically: every coordinate is the periodic cubic spline
through the gait's frames (exact for our collocation's motions), ``pelvis_tx`` advancing by one
stride length ``L`` per cycle; trial time ``t`` is phase ``first_phase + t / T`` of the gait
(phase 0 the right heel strike). Each foot's ground reaction (force and moment about the ground
origin, from the gait's per-foot resultants) is interpolated linearly in time, its moment about
the point that advances with the walk (``M - x_p F_y``, ``x_p = x_0 + L phase``) so that it is
periodic.

**The plates.** A plate is a window ``[x_0, x_1]`` of the walkway (m, along the walk); it measures
a foot's stance when the foot's centre of pressure lies in the window over the whole stance, and
nothing otherwise. :func:`overground_trial` puts each plate under the stance that starts at a given
phase (its window centred on that stance's centre-of-pressure path); the other stances are off
the plates. A stance that is partly on a plate, or two feet on one plate, is an error (a lab
discards such trials).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...formats import write_mot
from ...formats.tables import TRANSLATIONS
from .markers import load_marker_set
from .result import CONTACT_THRESHOLD_N, Gait
from .storage import foot_loads, resultant_loads

#: Length of a plate along the walk, m (AMTI's OR6 and Kistler's 9281 are 0.46-0.60 m long).
PLATE_LENGTH_M = 0.5
#: A plate records no vertical force below this (its noise), N.
PLATE_NOISE_N = 1.0
#: The plates' channel prefixes in an OpenSim GRF file (as OpenSim's example trials name them).
PLATE_PREFIXES = ("", "1_", "2_", "3_")


@dataclass(frozen=True)
class Plate:
    """One force plate of a trial.

    Attributes
    ----------
    x_range_m : (float, float)
        The window along the walk, m.
    side : {"r", "l"}
        The foot it measures.
    force : ndarray (samples, 2)
        The ground reaction on that foot while it stands on the plate (zero otherwise), N.
    moment : ndarray (samples,)
        Its moment about the ground origin, N m.
    """
    x_range_m: tuple[float, float]
    side: str
    force: np.ndarray
    moment: np.ndarray


@dataclass(frozen=True)
class OvergroundTrial:
    """A trial made from a gait (module Notes).

    Attributes
    ----------
    gait : Gait
        The source.
    time : ndarray (frames,)
        Kinematics' times, s, from 0.
    q : ndarray (frames, coordinates)
        m and rad.
    force_time : ndarray (samples,)
        The plates' times, s, from 0.
    plates : tuple of Plate
    first_phase : float
        Phase of the gait at ``t = 0`` (cycles; 0 is a right heel strike).
    """
    gait: Gait
    time: np.ndarray
    q: np.ndarray
    force_time: np.ndarray
    plates: tuple[Plate, ...]
    first_phase: float

    def heel_strike_time(self, phase: float) -> float:
        """Trial time (s) of the gait phase ``phase`` (cycles)."""
        return (phase - self.first_phase) * self.gait.stride_time


def overground_trial(gait: Gait, *, first_phase: float = -0.3, duration_cycles: float = 1.8,
                     plates=(("r", 0.0), ("l", 0.5)), kinematics_rate_hz: float = 100.0,
                     force_rate_hz: float = 1000.0, plate_length_m: float = PLATE_LENGTH_M) -> OvergroundTrial:
    """An overground trial over force plates made from ``gait`` (module Notes).

    Parameters
    ----------
    gait : Gait
        One cycle with per-foot ground reactions and their points (a predicted gait, or a measured
        one with loads).
    first_phase : float
        Gait phase at the trial's first sample, cycles.
    duration_cycles : float
        Length of the trial, cycles.
    plates : sequence of (side, phase)
        One plate under the stance of foot ``side`` that starts at gait phase ``phase`` (cycles).
    kinematics_rate_hz, force_rate_hz : float
        Sampling rates of the kinematics and the plates.
    plate_length_m : float
        Each plate's length along the walk.

    Returns
    -------
    OvergroundTrial
    """
    if not isinstance(gait, Gait) or not gait.has_ground_forces or (
            not gait.uses_contact_model and gait.ground_moments is None):
        raise InputError("gait", gait, "a walkassist Gait with both feet's ground reactions and their points")
    period, stride = gait.stride_time, gait.stride_length
    duration = duration_cycles * period
    time = np.arange(int(np.floor(duration * kinematics_rate_hz)) + 1) / kinematics_rate_hz
    force_time = np.arange(int(np.floor(duration * force_rate_hz)) + 1) / force_rate_hz
    q = _coordinates_at(gait, first_phase + time / period)
    phase = first_phase + force_time / period
    progression = gait.q[0, 0] + stride * phase
    loads = _foot_loads_at(gait, phase, progression)
    windows = []
    for side, start_phase in plates:
        force, moment = loads[side]
        stance = _stance_starting_at(force[:, 1], phase, start_phase, side)
        cop = moment[stance] / force[stance, 1]
        middle = 0.5 * (cop.min() + cop.max())
        windows.append((side, (middle - 0.5 * plate_length_m, middle + 0.5 * plate_length_m)))
    out = []
    for side, window in windows:
        other = _other(side)
        if (_measured(*loads[other], window, other) & (loads[other][0][:, 1] > CONTACT_THRESHOLD_N)).any():
            raise InputError("plates", f"both feet on the plate {window[0]:.3f}-{window[1]:.3f} m",
                             "one foot per plate")
        force, moment = loads[side]
        on = _measured(force, moment, window, side)
        out.append(Plate(window, side, force * on[:, None], moment * on))
    return OvergroundTrial(gait, time, q, force_time, tuple(out), float(first_phase))


def _coordinates_at(gait: Gait, phase: np.ndarray) -> np.ndarray:
    """Every coordinate at gait phases ``phase`` (cycles): the periodic cubic spline through the
    gait's frames, ``pelvis_tx`` advancing a stride per cycle."""
    from scipy.interpolate import CubicSpline  # here: importing it costs every prediction 0.4 s

    names = gait.model.coordinate_names
    local = np.mod(phase, 1.0) * gait.stride_time
    q = np.empty((len(phase), len(names)))
    for k, name in enumerate(names):
        values = gait.q[:, k].copy()
        if name == "pelvis_tx":
            values = values - gait.stride_length * gait.time / gait.stride_time
        values[-1] = values[0]
        q[:, k] = CubicSpline(gait.time, values, bc_type="periodic")(local)
        if name == "pelvis_tx":
            q[:, k] += gait.stride_length * phase
    return q


def _foot_loads_at(gait: Gait, phase: np.ndarray, progression: np.ndarray) -> dict:
    """Each foot's (force, moment about the origin) at gait phases ``phase``, interpolated
    linearly with the moment taken about the advancing point (module Notes)."""
    if gait.uses_contact_model:
        columns = foot_loads(gait.model, gait.q, gait.contact_forces)
        forces = {s: np.column_stack([columns[f"ground_force_{s}_vx"], columns[f"ground_force_{s}_vy"]])
                  for s in ("r", "l")}
        moments = {s: columns[f"ground_force_{s}_px"] * columns[f"ground_force_{s}_vy"]
                   + columns[f"ground_torque_{s}_z"] for s in ("r", "l")}
    else:
        forces = {s: gait.foot_force(s) for s in ("r", "l")}
        moments = dict(gait.ground_moments)
    frames = gait.time / gait.stride_time
    point = gait.q[0, 0] + gait.stride_length * frames
    local = np.mod(phase, 1.0)
    out = {}
    for side in ("r", "l"):
        f = np.column_stack([np.interp(local, frames, forces[side][:, a]) for a in (0, 1)])
        about_point = np.interp(local, frames, moments[side] - point * forces[side][:, 1])
        out[side] = (f, about_point + progression * f[:, 1])
    return out


def _stance_starting_at(vertical: np.ndarray, phase: np.ndarray, start_phase: float, side: str) -> np.ndarray:
    """The samples of the stance (vertical force above the contact threshold) of foot ``side``
    whose heel strike is nearest gait phase ``start_phase``."""
    loaded = vertical > CONTACT_THRESHOLD_N
    starts = np.flatnonzero(loaded[1:] & ~loaded[:-1]) + 1
    if len(starts) == 0:
        raise InputError("plates", (side, start_phase), "a stance of that foot starting inside the trial")
    k = int(starts[np.argmin(np.abs(phase[starts] - start_phase))])
    if abs(phase[k] - start_phase) > 0.25:
        raise InputError("plates", (side, start_phase), "the phase of a heel strike of that foot inside the trial")
    ends = np.flatnonzero(~loaded[k:])
    if len(ends) == 0:
        raise InputError("plates", (side, start_phase), "a stance that ends inside the trial")
    return np.arange(k, k + int(ends[0]))


def _measured(force: np.ndarray, moment: np.ndarray, window: tuple[float, float], side: str) -> np.ndarray:
    """The samples at which a plate over ``window`` measures the foot: wherever its centre of
    pressure lies in the window and it carries more than :data:`PLATE_NOISE_N`; a stance (above the
    contact threshold) partly on it is an error."""
    loaded = force[:, 1] > PLATE_NOISE_N
    cop = np.where(loaded, moment / np.where(loaded, force[:, 1], 1.0), np.nan)
    on = loaded & (cop >= window[0]) & (cop <= window[1])
    stance = force[:, 1] > CONTACT_THRESHOLD_N
    edges = np.flatnonzero(np.diff(stance.astype(int)))
    bounds = np.concatenate([[0], edges + 1, [len(stance)]])
    for a, b in zip(bounds[:-1], bounds[1:]):
        if stance[a] and on[a:b].any() and not on[a:b].all():
            raise InputError("plates", f"foot_{side} stance partly on the plate {window[0]:.3f}-{window[1]:.3f} m",
                             "plate windows that hold whole stances")
    return on


def write_opensim_trial(trial: OvergroundTrial, folder, *, hip_in_pelvis=None, datafile: str | None = None,
                        trailing_tabs: bool = False, line_ending: str = "\n") -> dict[str, Path]:
    """The trial as OpenSim files: ``ik.mot`` (degrees), ``grf.mot`` (one set of columns per plate)
    and ``external_loads.xml`` (each plate's channels on its foot's ``calcn``).

    Parameters
    ----------
    trial : OvergroundTrial
    folder : str or path-like
        Created if needed.
    hip_in_pelvis : (float, float), optional
        Write ``pelvis_tx, pelvis_ty`` as the pelvis origin of a model whose hip centre is at this
        point of its pelvis frame (m), as OpenSim's gait models have it: ``p_origin = p_hip - R h``.
    datafile : str, optional
        The ``<datafile>`` text of the XML (default ``grf.mot``), e.g. the Windows path of another
        machine.
    trailing_tabs : bool
        End every header and data line of ``grf.mot`` with a tab, as some writers do.
    line_ending : str
        ``"\\n"`` or ``"\\r\\n"`` for all three files.

    Returns
    -------
    dict of str to Path
        ``kinematics``, ``grf``, ``external_loads``.
    """
    out = Path(os.fspath(folder))
    out.mkdir(parents=True, exist_ok=True)
    names = trial.gait.model.coordinate_names
    q = trial.q.copy()
    if hip_in_pelvis is not None:
        tilt = q[:, names.index("pelvis_tilt")]
        hx, hy = hip_in_pelvis
        q[:, names.index("pelvis_tx")] -= np.cos(tilt) * hx - np.sin(tilt) * hy
        q[:, names.index("pelvis_ty")] -= np.sin(tilt) * hx + np.cos(tilt) * hy
    angles = {n: q[:, k] if n in TRANSLATIONS else np.degrees(q[:, k]) for k, n in enumerate(names)}
    files = {"kinematics": out / "ik.mot", "grf": out / "grf.mot", "external_loads": out / "external_loads.xml"}
    write_mot(files["kinematics"], trial.time, angles, in_degrees=True, name="Coordinates")
    columns = {}
    for prefix, plate in zip(PLATE_PREFIXES, trial.plates):
        for label, values in _plate_columns(plate).items():
            columns[f"{prefix}{label}"] = values
    write_mot(files["grf"], trial.force_time, columns, in_degrees=False, name="GRF")
    _write_external_loads(files["external_loads"], trial.plates, datafile or "grf.mot")
    for path in files.values():
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        if trailing_tabs and path == files["grf"]:
            lines = [line + "\t" for line in lines]
        path.write_bytes((line_ending.join(lines) + line_ending).encode("utf-8"))
    return files


def _plate_columns(plate: Plate) -> dict[str, np.ndarray]:
    """One plate's nine OpenSim columns: force, centre of pressure on the ground line, free torque."""
    side = plate.side
    columns = resultant_loads({side: plate.force, _other(side): np.zeros_like(plate.force)},
                              {side: plate.moment, _other(side): np.zeros_like(plate.moment)})
    suffix = {f"ground_force_{side}_v{a}": f"ground_force_v{a}" for a in "xyz"}
    suffix.update({f"ground_force_{side}_p{a}": f"ground_force_p{a}" for a in "xyz"})
    suffix.update({f"ground_torque_{side}_{a}": f"ground_torque_{a}" for a in "xyz"})
    return {short: columns[long] for long, short in suffix.items()}


def _other(side: str) -> str:
    return "l" if side == "r" else "r"


def _write_external_loads(path: Path, plates, datafile: str) -> None:
    """ExternalLoads with one ExternalForce per plate on its foot's calcn, as OpenSim's examples."""

    doc = ET.Element("OpenSimDocument", Version="40000")
    loads = ET.SubElement(doc, "ExternalLoads", name="externalloads")
    objects = ET.SubElement(loads, "objects")
    for prefix, plate in zip(PLATE_PREFIXES, plates):
        ef = ET.SubElement(objects, "ExternalForce", name=f"plate{prefix.rstrip('_') or '0'}_{plate.side}")
        for tag, text in (("applied_to_body", f"calcn_{plate.side}"), ("force_expressed_in_body", "ground"),
                          ("point_expressed_in_body", "ground"), ("force_identifier", f"{prefix}ground_force_v"),
                          ("point_identifier", f"{prefix}ground_force_p"),
                          ("torque_identifier", f"{prefix}ground_torque_")):
            ET.SubElement(ef, tag).text = text
    ET.SubElement(loads, "datafile").text = datafile
    ET.indent(doc, space="\t")
    ET.ElementTree(doc).write(os.fspath(path), encoding="UTF-8", xml_declaration=True)


#: Half-width of a synthetic plate across the walk, m, and the depth of its sensor origin below the
#: working surface (the C3D ``FORCE_PLATFORM:ORIGIN``, as AMTI's plates have it), m.
PLATE_HALF_WIDTH_M = 0.25
PLATE_ORIGIN_DEPTH_M = 0.04


def write_c3d_trial(trial: OvergroundTrial, path, marker_set=None) -> Path:
    """The trial as a C3D file: the markers of ``marker_set`` at 100 Hz (mm) and each plate as six
    analog channels of a type-2 force platform (Fx, Fy, Fz, Mx, My, Mz at the sensor origin, N and
    N mm, 10 samples per marker frame).

    Parameters
    ----------
    trial : OvergroundTrial
    path : str or path-like
    marker_set : MarkerSet, optional
        Default: :func:`walkassist.gait.data.markers.load_marker_set`.

    Returns
    -------
    Path

    Notes
    -----
    Lab frame: X along the walk, Y to the subject's left, Z up (walking along +X). A marker at
    ``(x, y)`` in the model's plane, ``lateral_m`` to the right, is at ``(x, -lateral_m, y)``. Each
    plate is ``2 PLATE_HALF_WIDTH_M`` wide across the walk, its frame x along X and z down (y = -Y),
    its sensor origin :data:`PLATE_ORIGIN_DEPTH_M` below the surface; the channels hold the
    reaction on the subject (``Fz`` negative under load, as AMTI's). The wrench of each sample acts
    at the centre of pressure ``(M_O / F_y, Y_foot, 0)`` on the surface (``Y_foot`` the mean lateral
    position of that foot's markers), plus the couple about the lateral axis that keeps the
    sagittal moment exact where the foot carries under 1 N; so the moment about the lateral axis
    of every sample is the trial's, to the C3D file's single precision.
    """
    import ezc3d  # heavy compiled dependency: imported only where C3D files are read or written


    marker_set = marker_set or load_marker_set()
    model = trial.gait.model
    frames = len(trial.time)
    rate = 1.0 / float(np.median(np.diff(trial.time)))
    per_frame = 10
    analog_time = np.arange(frames * per_frame) / (rate * per_frame)
    poses = model.body_poses(trial.q)
    points = np.zeros((4, len(marker_set.markers), frames))
    for j, spec in enumerate(marker_set.markers):
        x, y, theta = poses[spec.body].T
        px, py = spec.point(model)
        points[0, j] = x + np.cos(theta) * px - np.sin(theta) * py
        points[1, j] = -spec.lateral_m
        points[2, j] = y + np.sin(theta) * px + np.cos(theta) * py
    points[:3] *= 1000.0
    points[3] = 1.0
    rotation = np.diag([1.0, -1.0, -1.0])
    origin = np.array([0.0, 0.0, PLATE_ORIGIN_DEPTH_M])
    analogs, labels, corners_all, origins = [], [], [], []
    for k, plate in enumerate(trial.plates):
        x0, x1 = plate.x_range_m
        corners = np.array([[x1, -PLATE_HALF_WIDTH_M, 0.0], [x0, -PLATE_HALF_WIDTH_M, 0.0],
                            [x0, PLATE_HALF_WIDTH_M, 0.0], [x1, PLATE_HALF_WIDTH_M, 0.0]])
        centre = corners.mean(axis=0)
        feet = [m.lateral_m for m in marker_set.on_body(f"foot_{plate.side}")]
        lateral = -float(np.mean(feet)) if feet else 0.0
        fx, fy = (np.interp(analog_time, trial.force_time, plate.force[:, a]) for a in (0, 1))
        sagittal = np.interp(analog_time, trial.force_time, plate.moment)
        force = np.column_stack([fx, np.zeros_like(fx), fy])
        loaded = fy > 1.0
        cop = np.column_stack([np.where(loaded, sagittal / np.where(loaded, fy, 1.0), centre[0]),
                               np.full_like(fx, lateral), np.zeros_like(fx)])
        right = np.array([0.0, -1.0, 0.0])
        moment_origin = np.cross(cop, force)
        moment_origin += np.outer(sagittal - moment_origin @ right, right)
        about_centre = moment_origin - np.cross(centre, force)
        force_raw = force @ rotation  # rotation is its own transpose
        surface_raw = about_centre @ rotation
        sensor_raw = surface_raw - np.cross(force_raw, -origin)
        analogs += [force_raw[:, 0], force_raw[:, 1], force_raw[:, 2], 1000.0 * sensor_raw[:, 0],
                    1000.0 * sensor_raw[:, 1], 1000.0 * sensor_raw[:, 2]]
        labels += [f"{c}{k + 1}" for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
        corners_all.append(1000.0 * corners.T)
        origins.append(1000.0 * origin)
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(marker_set.names)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c3d["data"]["points"] = points
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [rate * per_frame]
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = labels
    c3d["parameters"]["ANALOG"]["UNITS"]["value"] = ["N", "N", "N", "Nmm", "Nmm", "Nmm"] * len(trial.plates)
    c3d["data"]["analogs"] = np.array(analogs)[None, :, :]
    n = len(trial.plates)
    plates = c3d["parameters"]["FORCE_PLATFORM"]  # the empty file's group: INT and FLOAT parameters, kept
    plates["USED"]["value"] = np.array([n])
    plates["TYPE"]["value"] = np.array([2] * n)
    plates["ZERO"]["value"] = np.array([1, 0])
    plates["CORNERS"]["value"] = np.stack(corners_all, axis=-1)
    plates["ORIGIN"]["value"] = np.stack(origins, axis=-1)
    plates["CHANNEL"]["value"] = np.arange(1, 6 * n + 1).reshape(n, 6).T
    out = Path(os.fspath(path))
    out.parent.mkdir(parents=True, exist_ok=True)
    c3d.write(str(out))
    return out
