"""Markers on the body and planar inverse kinematics: the coordinates that put the model's markers
where a motion-capture system saw them.

Notes
-----
**Marker set.** A small TOML file (:data:`DEFAULT_MARKER_SET`, the Plug-in Gait / Helen Hayes
markers; :func:`load_marker_set`) says for every marker the body it rides on and its point there:
``from`` + ``fraction`` (``to`` - ``from``) + ``offset_m`` (h / 1.70 m), with ``from``, ``to``
landmarks of the body (``HumanModel.landmarks``), ``h`` the model's height, and ``lateral_m`` its
distance from the sagittal plane (positive to the right); also the lab's vertical axis and the
walking direction.

**Sagittal projection.** With ``e_u`` the lab's up axis and ``e_f`` the walking direction
(horizontal), a marker at ``p`` (lab, m) is at ``(p . e_f, p . e_u)`` in the model's plane, and at
``p . e_r`` to the right of it, ``e_r = e_f x e_u`` (OpenSim's x forward, y up, z right).

**Inverse kinematics.** Frame by frame, the coordinates ``q`` minimise
``sum_m |x_m(q) - y_m|^2`` over the markers seen in that frame (``x_m`` the model's marker, ``y_m``
the projected measurement): nonlinear least squares (``scipy.optimize.least_squares``,
Levenberg-Marquardt, the Jacobian of the marker positions by central differences), each frame started from the
previous frame's solution and the first from standing upright at the pelvis markers. The
residual of every marker in every frame is reported (:class:`IKResult`): the distance between model
and measurement in the plane.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...model import HumanModel

#: The marker set shipped with walkassist (Plug-in Gait / Helen Hayes, sagittal).
DEFAULT_MARKER_SET = "plug_in_gait_sagittal.toml"
#: Height at which the marker offsets are given, m.
REFERENCE_HEIGHT_M = 1.70
#: Step of the central differences of the marker positions (m or rad): their error, about
#: step^2 times the third derivative, is under 1e-9 m per unit of coordinate.
JACOBIAN_STEP = 1e-5
#: Fewest markers a frame needs (two per segment chain suffice in the plane; fewer leave the pose open).
MIN_MARKERS = 8
_AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
_KEYS = {"body", "from", "to", "fraction", "offset_m", "lateral_m"}


@dataclass(frozen=True)
class MarkerSpec:
    """One marker of a marker set (module Notes)."""

    name: str
    body: str
    start: str
    end: str
    fraction: float
    offset_m: tuple[float, float]
    lateral_m: float

    def point(self, model: HumanModel) -> tuple[float, float]:
        """The marker in its body's frame on ``model``, m."""
        marks = model.landmarks[self.body]
        a, b = np.asarray(marks[self.start]), np.asarray(marks[self.end])
        scale = model.height / REFERENCE_HEIGHT_M
        p = a + self.fraction * (b - a) + scale * np.asarray(self.offset_m)
        return float(p[0]), float(p[1])


@dataclass(frozen=True)
class MarkerSet:
    """A marker set and the lab's axes (module Notes)."""

    name: str
    vertical_axis: str
    forward_axis: str
    markers: tuple[MarkerSpec, ...]
    path: str

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.markers)

    def marker(self, name: str) -> MarkerSpec:
        return self.markers[self.names.index(name)]

    def on_body(self, body: str) -> tuple[MarkerSpec, ...]:
        return tuple(m for m in self.markers if m.body == body)


def load_marker_set(path=None, model: HumanModel | None = None) -> MarkerSet:
    """Read and check a marker-set TOML file (module Notes); default: :data:`DEFAULT_MARKER_SET`.

    Parameters
    ----------
    path : str or path-like, optional
    model : HumanModel, optional
        Bodies and landmarks to check the markers against (default: the 9-body model).

    Raises
    ------
    InputError
        Unreadable TOML (line and column), an unknown axis, body or landmark, a fraction outside
        0-1, an offset that is not two numbers, or a body chain the markers leave undetermined.
    """
    if path is None:
        text = resources.files("walkassist").joinpath("data", "markers", DEFAULT_MARKER_SET).read_text(encoding="utf-8")
        name = f"walkassist/data/markers/{DEFAULT_MARKER_SET}"
    else:
        name = os.fspath(path)
        if not Path(name).is_file():
            raise InputError(name, "missing file", "a marker-set .toml file (see walkassist/data/markers)")
        text = Path(name).read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(name, str(err), "valid TOML") from None
    model = model or HumanModel()
    axes = {}
    for key, allowed in (("vertical_axis", tuple(_AXES)), ("forward_axis", ("auto", *_AXES))):
        value = data.get(key, "+z" if key == "vertical_axis" else "auto")
        if value not in allowed:
            raise InputError(f"{name}: {key}", value, f"one of {', '.join(allowed)}")
        axes[key] = value
    if axes["forward_axis"] != "auto" and axes["forward_axis"][1] == axes["vertical_axis"][1]:
        raise InputError(f"{name}: forward_axis", axes["forward_axis"], "a horizontal axis (not the vertical one)")
    entries = data.get("markers")
    if not isinstance(entries, dict) or not entries:
        raise InputError(f"{name}: markers", entries, "a [markers.NAME] table per marker")
    specs = []
    for marker, entry in entries.items():
        field = f"{name}: markers.{marker}"
        if not isinstance(entry, dict):
            raise InputError(field, entry, "a table with body, from, ...")
        unknown = sorted(set(entry) - _KEYS)
        if unknown:
            raise InputError(f"{field}", ", ".join(unknown), f"keys among {', '.join(sorted(_KEYS))}")
        body = entry.get("body")
        if body not in model.landmarks:
            raise InputError(f"{field}.body", body, f"one of {', '.join(model.landmarks)}")
        marks = [m for m in model.landmarks[body] if not m.startswith("contact_")]
        start = entry.get("from")
        end = entry.get("to", start)
        for key, value in (("from", start), ("to", end)):
            if value not in marks:
                raise InputError(f"{field}.{key}", value, f"a landmark of {body}: {', '.join(marks)}")
        fraction = entry.get("fraction", 0.0)
        if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) or not 0.0 <= fraction <= 1.0:
            raise InputError(f"{field}.fraction", fraction, "a number in 0-1")
        offset = entry.get("offset_m", [0.0, 0.0])
        if (not isinstance(offset, list) or len(offset) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or abs(v) > 0.5 for v in offset)):
            raise InputError(f"{field}.offset_m", offset, "two numbers in m (x forward, y up), each within 0.5 m")
        lateral = entry.get("lateral_m", 0.0)
        if isinstance(lateral, bool) or not isinstance(lateral, (int, float)) or abs(lateral) > 0.5:
            raise InputError(f"{field}.lateral_m", lateral, "a number in m within 0.5 m")
        specs.append(MarkerSpec(marker, body, start, end, float(fraction), (float(offset[0]), float(offset[1])),
                                float(lateral)))
    marker_set = MarkerSet(str(data.get("name", name)), axes["vertical_axis"], axes["forward_axis"], tuple(specs),
                           name)
    _check_determined(marker_set, model)
    return marker_set


def _check_determined(marker_set: MarkerSet, model: HumanModel) -> None:
    """Every body carries two distinct marker points, or one and its joint to a body that does."""
    for body in model.body_names:
        points = {m.point(model) for m in marker_set.on_body(body)}
        if len(points) < 2 and not (body != "pelvis" and len(points) == 1):
            raise InputError(f"{marker_set.path}: markers on {body}", len(points),
                             "at least two markers at distinct points on the pelvis, and one on every other body")


def lab_axes(marker_set: MarkerSet, markers: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(e_f, e_u, e_r)``: the walking direction, up and right in lab coordinates (module Notes).

    ``forward_axis = "auto"``: the horizontal lab axis along which the mean of the pelvis markers
    advances most between the trial's first and last frames where they are all seen, signed by
    that advance."""
    up = np.asarray(_AXES[marker_set.vertical_axis], dtype=float)
    if marker_set.forward_axis != "auto":
        forward = np.asarray(_AXES[marker_set.forward_axis], dtype=float)
    else:
        pelvis = [markers[m.name] for m in marker_set.on_body("pelvis") if m.name in markers]
        if not pelvis:
            raise InputError(f"{marker_set.path}: forward_axis", "auto", "pelvis markers in the trial, or an axis")
        centre = np.mean(pelvis, axis=0)
        seen = np.flatnonzero(np.all(np.isfinite(centre), axis=1))
        if len(seen) < 2:
            raise InputError("markers", "pelvis markers seen in fewer than two frames", "a walking trial")
        advance = centre[seen[-1]] - centre[seen[0]]
        advance = advance - (advance @ up) * up
        k = int(np.argmax(np.abs(advance)))
        forward = np.zeros(3)
        forward[k] = math.copysign(1.0, advance[k])
    return forward, up, np.cross(forward, up)


@dataclass(frozen=True)
class IKResult:
    """Planar inverse kinematics of a marker trajectory (module Notes).

    Attributes
    ----------
    time : ndarray (frames,)
        s.
    q : ndarray (frames, coordinates)
        m and rad, columns in the model's ``coordinate_names``.
    residuals : dict of str to ndarray (frames,)
        Every marker's distance from the model's, m (NaN where it was not seen).
    markers_used : ndarray (frames,)
        How many markers each frame was solved with.
    """

    time: np.ndarray
    q: np.ndarray
    residuals: dict
    markers_used: np.ndarray

    def summary(self) -> dict:
        """RMS and largest residual over all markers and frames, and the RMS of each marker, m."""
        stacked = np.array(list(self.residuals.values()))
        seen = np.isfinite(stacked)
        return {"rms_marker_error_m": float(np.sqrt(np.mean(stacked[seen] ** 2))),
                "max_marker_error_m": float(np.max(stacked[seen])),
                "per_marker_rms_m": {n: float(np.sqrt(np.nanmean(r ** 2))) for n, r in self.residuals.items()
                                     if np.isfinite(r).any()},
                "frames": int(len(self.time)), "fewest_markers_in_a_frame": int(self.markers_used.min())}


def inverse_kinematics(model: HumanModel, marker_set: MarkerSet, time: np.ndarray,
                       plane: dict[str, np.ndarray]) -> IKResult:
    """Planar inverse kinematics (module Notes).

    Parameters
    ----------
    model : HumanModel
    marker_set : MarkerSet
    time : ndarray (frames,)
        s.
    plane : dict of str to ndarray (frames, 2)
        Each marker of the set seen in the trial, projected on the sagittal plane (forward, up),
        m; NaN where it is not seen.

    Returns
    -------
    IKResult

    Raises
    ------
    InputError
        A frame with fewer than :data:`MIN_MARKERS` markers seen.
    """
    names = [m.name for m in marker_set.markers if m.name in plane]
    specs = [marker_set.marker(n) for n in names]
    points = np.array([s.point(model) for s in specs])
    bodies = sorted({s.body for s in specs}, key=model.body_names.index)
    rows = {b: [k for k, s in enumerate(specs) if s.body == b] for b in bodies}
    measured = np.stack([plane[n] for n in names], axis=1)  # (frames, markers, 2)
    frames, count = measured.shape[0], len(names)
    nq = len(model.coordinate_names)
    q = np.zeros((frames, nq))
    residuals = np.full((frames, count), np.nan)

    def many(states):
        """The markers at each row of ``states`` (rows, nq): (rows, markers, 2), one kinematics pass."""
        out = np.empty((len(states), count, 2))
        poses = model.body_poses(states)
        for body, ks in rows.items():
            px, py, theta = (poses[body][:, i][:, None] for i in range(3))
            c, s = np.cos(theta), np.sin(theta)
            out[:, ks, 0] = px + c * points[ks, 0] - s * points[ks, 1]
            out[:, ks, 1] = py + s * points[ks, 0] + c * points[ks, 1]
        return out

    steps = np.eye(nq) * JACOBIAN_STEP

    def positions(x, seen):
        return many(x[None, :])[0][seen]

    def jacobian(x, seen):
        # central differences of the exact positions, all 2 nq perturbed poses in one kinematics pass
        around = many(np.vstack([x + steps, x - steps]))
        return ((around[:nq] - around[nq:]) / (2.0 * JACOBIAN_STEP))[:, seen].transpose(1, 2, 0).reshape(-1, nq)

    seen_all = np.all(np.isfinite(measured), axis=2)
    used = seen_all.sum(axis=1)
    if used.min() < MIN_MARKERS:
        k = int(np.argmin(used))
        raise InputError(f"markers at t = {time[k]:.3f} s", f"{used[k]} of the marker set seen",
                         f"at least {MIN_MARKERS} markers in every frame (fill gaps in the capture software)")
    from scipy.optimize import least_squares  # here: importing it costs every prediction 0.2 s

    starts = _batched_start(model, specs, points, measured, seen_all, many)
    for k in range(frames):
        seen = seen_all[k]
        target = measured[k][seen].ravel()
        fit = least_squares(lambda x: positions(x, seen).ravel() - target, starts[k],
                            jac=lambda x: jacobian(x, seen), method="lm", xtol=1e-12, ftol=1e-12)
        q[k] = fit.x
        residuals[k, seen] = np.linalg.norm(positions(fit.x, seen) - measured[k][seen], axis=1)
    return IKResult(np.asarray(time, dtype=float), q, {n: residuals[:, j] for j, n in enumerate(names)}, used)


def _batched_start(model: HumanModel, specs, points: np.ndarray, measured: np.ndarray, seen: np.ndarray, many,
                   iterations: int = 40) -> np.ndarray:
    """Starting poses of every frame at once: damped Gauss-Newton (Levenberg-Marquardt) on all frames
    together from upright standing at each frame's pelvis markers, each frame's step accepted only
    where it lowers that frame's residual; :func:`inverse_kinematics` then solves each frame from it."""
    frames, count, _ = measured.shape
    nq = len(model.coordinate_names)
    x = np.zeros((frames, nq))
    pelvis = [k for k, s in enumerate(specs) if s.body == "pelvis"]
    centre = np.nanmean(measured[:, pelvis], axis=1) if pelvis else np.nanmean(measured, axis=1)
    x[:, 0:2] = centre - (np.mean(points[pelvis], axis=0) if pelvis else 0.0)
    weight = seen[:, :, None].astype(float)
    target = np.where(seen[:, :, None], measured, 0.0)

    def residual(states):
        return ((many(states) - target) * weight).reshape(frames, -1)

    r = residual(x)
    cost = np.sum(r ** 2, axis=1)
    damping = np.full(frames, 1e-3)
    for _ in range(iterations):
        around = many(np.concatenate([x[:, None, :] + np.eye(nq) * JACOBIAN_STEP,
                                      x[:, None, :] - np.eye(nq) * JACOBIAN_STEP], axis=1).reshape(-1, nq))
        around = around.reshape(frames, 2 * nq, count, 2)
        jac = ((around[:, :nq] - around[:, nq:]) / (2.0 * JACOBIAN_STEP) * weight[:, None]).reshape(frames, nq, -1)
        normal = jac @ jac.transpose(0, 2, 1)
        gradient = jac @ r[:, :, None]
        diagonal = np.einsum("fii->fi", normal)
        damped = normal + damping[:, None, None] * (np.eye(nq) * diagonal[:, None, :] + np.eye(nq) * 1e-9)
        step = -np.linalg.solve(damped, gradient)[:, :, 0]
        trial = x + step
        r_trial = residual(trial)
        cost_trial = np.sum(r_trial ** 2, axis=1)
        better = cost_trial < cost
        x[better], r[better], cost[better] = trial[better], r_trial[better], cost_trial[better]
        damping = np.where(better, damping / 3.0, damping * 4.0)
        if np.max(np.abs(step[better]), initial=0.0) < 1e-10:
            break
    return x
