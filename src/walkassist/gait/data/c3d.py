"""A gait from a C3D file: markers through planar inverse kinematics, force plates to each foot.

Notes
-----
1. **Read** (:func:`walkassist.formats.c3d.read_c3d`, ezc3d): the markers (m, lab frame) and each
   force platform's force and moment about the lab origin.
2. **Lab axes and projection** (:mod:`walkassist.gait.data.markers`): up from the marker set, the
   walking direction ``e_f`` from the pelvis markers' advance (or the marker set), right
   ``e_r = e_f x e_u``; each marker projected on the sagittal plane.
3. **Planar inverse kinematics** of our body, frame by frame (:func:`walkassist.gait.data.markers.inverse_kinematics`),
   its marker residuals recorded in the gait (``solver["inverse_kinematics"]``).
4. **Plates to feet.** Each plate's sagittal load is its force ``(F . e_f, F . e_u)`` and its moment
   about the lab origin about the right axis, ``M_O . e_r`` (exact whatever the lateral position of
   the centre of pressure). A plate whose vertical force is mostly downward stored the force on
   the plate: its sign is turned (said in one line). Each stance on a plate (its events,
   :func:`walkassist.gait.data.events.foot_events`) goes to the foot whose markers are nearest, in the
   horizontal plane, to the plate's centre of pressure over the stance; each sample between
   stances to the foot of the nearest stance in time.
5. **The gait**, as :func:`walkassist.gait.from_data` makes it from kinematics and loads: the cycle
   from a right heel strike on a plate, the stances off the plates completed from periodicity, the
   6 Hz periodic filter, our inverse dynamics, the plausibility warnings.
"""

from __future__ import annotations

import os

import numpy as np

from ...errors import InputError
from ...formats.c3d import read_c3d
from ...model import HumanModel
from .lab import CUTOFF_HZ, GroundLoads, check_loaded, gait_from_measurements
from .events import foot_events
from .markers import MarkerSet, inverse_kinematics, lab_axes, load_marker_set
from .result import Gait


def from_c3d(model: HumanModel, path, *, marker_set=None, speed: float | None = None, start: float | None = None,
             cutoff_hz: float | None = CUTOFF_HZ, only_leg: str | None = None) -> Gait:
    """A gait from a C3D trial (module Notes).

    Parameters
    ----------
    model : HumanModel
        The body (the subject's height and mass).
    path : str or path-like
        The C3D file: marker trajectories of ``marker_set`` and force platforms (types 1-4).
    marker_set : MarkerSet, str or path-like, optional
        The markers' placement on the body and the lab's axes
        (:func:`walkassist.gait.data.markers.load_marker_set`); default the Plug-in Gait set shipped with
        walkassist.
    speed, start, cutoff_hz, only_leg
        As :func:`walkassist.gait.from_data`.

    Returns
    -------
    Gait
        ``source = "measured"``; ``solver`` as :func:`walkassist.gait.from_data`'s, with the file,
        the marker set, the inverse kinematics' residuals (``inverse_kinematics``: RMS and largest
        marker error, each marker's RMS, m) and which plate stances went to which foot (``plates``).

    Raises
    ------
    InputError
        As :func:`walkassist.gait.from_data`; also a file without the marker set's markers (named),
        a frame with too few markers, or a trial without force platforms.
    """
    if not isinstance(model, HumanModel):
        raise InputError("model", model, "a walkassist.HumanModel")
    markers = marker_set if isinstance(marker_set, MarkerSet) else load_marker_set(marker_set, model)
    recording = read_c3d(path)
    name = recording.path
    missing = [m for m in markers.names if m not in recording.markers]
    if len(missing) > len(markers.names) // 2:
        found = ", ".join(sorted(recording.markers)[:12])
        raise InputError(f"{name}: markers", f"{len(missing)} of the marker set's {len(markers.names)} missing "
                         f"({', '.join(missing[:6])} ...; the file has {found} ...)",
                         f"the markers of {markers.path} (give --markers MARKERS.toml for another set)")
    if not recording.plates:
        raise InputError(f"{name}: force platforms", "none", "a trial with force platforms (FORCE_PLATFORM group)")
    forward, up, right = lab_axes(markers, recording.markers)
    plane = {n: np.column_stack([recording.markers[n] @ forward, recording.markers[n] @ up])
             for n in markers.names if n in recording.markers}
    ik = inverse_kinematics(model, markers, recording.marker_time, plane)
    coordinates = {n: ik.q[:, k] for k, n in enumerate(model.coordinate_names)}
    loads, assigned = _plate_loads(recording, markers, forward, up, right)
    record = {"kinematics": name, "c3d": name, "moments": None, "grf": name, "external_loads": None,
              "marker_set": markers.path, "lab_axes": {"forward": forward.tolist(), "up": up.tolist()}}
    gait = gait_from_measurements(model, ik.time, coordinates, loads=loads, speed=speed, start=start,
                                  cutoff_hz=cutoff_hz, only_leg=only_leg, name=name, record=record,
                                  check_hip_centre=False)
    gait.solver["inverse_kinematics"] = ik.summary()
    gait.solver["plates"] = assigned
    return gait


def _plate_loads(recording, markers: MarkerSet, forward: np.ndarray, up: np.ndarray, right: np.ndarray):
    """Each foot's sagittal load from the plates (module Notes, step 4), what went where, and notes."""
    time = recording.analog_time
    feet = {side: [m.name for m in markers.on_body(f"foot_{side}") if m.name in recording.markers]
            for side in ("r", "l")}
    if not feet["r"] or not feet["l"]:
        raise InputError(f"{markers.path}: foot markers", feet, "markers on foot_r and on foot_l (to tell the feet "
                         "apart on the plates)")
    centres = {side: np.nanmean([recording.markers[n] for n in names], axis=0) for side, names in feet.items()}
    force = {s: np.zeros((len(time), 2)) for s in ("r", "l")}
    moment = {s: np.zeros(len(time)) for s in ("r", "l")}
    notes, assigned = [], []
    for k, plate in enumerate(recording.plates, start=1):
        vertical = plate.force @ up
        if np.sum(np.minimum(vertical, 0.0)) < -np.sum(np.maximum(vertical, 0.0)):
            plate_force, plate_moment, vertical = -plate.force, -plate.moment, -vertical
            notes.append(f"force platform {k} stores the force on the plate (downward while loaded): its sign turned "
                         "to the reaction on the subject")
        else:
            plate_force, plate_moment = plate.force, plate.moment
        events = foot_events(time, vertical)
        if not events.stances:
            continue
        sides = []
        for stance in events.stances:
            inside = (time >= stance.start) & (time <= stance.end)
            cop = np.nanmean(plate.centre_of_pressure[inside], axis=0)
            frames = (recording.marker_time >= stance.start) & (recording.marker_time <= stance.end)
            distance = {}
            for side, centre in centres.items():
                offset = np.nanmean(centre[frames], axis=0) - cop
                distance[side] = float(np.linalg.norm(offset - (offset @ up) * up))
            side = min(distance, key=distance.get)
            sides.append(side)
            assigned.append({"plate": k, "foot": f"foot_{side}", "start_s": stance.start, "end_s": stance.end,
                             "distance_m": distance[side]})
        middles = np.array([0.5 * (s.start + s.end) for s in events.stances])
        nearest = np.argmin(np.abs(time[:, None] - middles[None, :]), axis=1)
        for j, side in enumerate(sides):
            mask = nearest == j
            force[side][mask] += np.column_stack([plate_force[mask] @ forward, vertical[mask]])
            moment[side][mask] += plate_moment[mask] @ right
    check_loaded(recording.path, force)
    return GroundLoads(time, force, moment, os.fspath(recording.path), tuple(notes)), assigned
