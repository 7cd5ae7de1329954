"""The computations behind the explorer's page, as JSON-ready dicts (no web code here).

Every number the page shows for a design comes from :func:`walkassist.optimize.evaluate_design`
on the current gait, the exact spring law ``F = k max(0, l - l_s)``: Eq. 2 without and with the
device, its reduction, the per-joint positive power, the springs' length and force and the
moments. Values from the page are checked as the command line checks them
(:class:`walkassist.device.Design`, :func:`walkassist.device.design_space.validate_scalar`); a bad
one raises :class:`walkassist.errors.InputError`, which the server returns as a message.

A page design (:class:`PageDesign`) is the paper's ``(u1, v1, u2, v2)`` and stiffness ``k`` with the
free length given one of two ways:

* ``d_s`` in [-1, 1]: ``l_s = l_initial (1 + 0.1 d_s)`` per leg on the gait it is worn on (paper
  Eq. 4; a placement, as ``walkassist evaluate --placement`` wears it);
* ``free_length_m`` > 0: one physical length for both legs on every gait (a step-2 general
  design, as ``walkassist evaluate --stiffness --design general`` wears it on the body it was made
  for).
"""

from __future__ import annotations

import json
import math
import os
import threading
import time as _time
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np

from ...device import Attachment, Design
from ...device.design_space import BAND_WIDTH, BANDS, SIDES, V_RANGE, DesignSpace, body_name
from ...core.checks import validate_scalar
from ...device.design import D_S_RANGE
from ...errors import InputError
from ...gait.data.storage import foot_loads, resultant_loads
from ...model import JOINT_NAMES
from ...optimize import (DEFAULT_STIFFNESS_N_PER_M, PlacementResult, evaluate_design, gait_fingerprint, load_placement,
                         load_stiffness, placement_landscape, save_placement, save_stiffness)
from ...optimize.stiffness import STIFFNESS_BOUNDS_N_PER_M, SpeedDesign, StiffnessResult
from ...report.figures import LEG_JOINTS, joint_moment, stick_segments
from ...core.atomic import replace_directory
from .catalogue import FREE_LENGTH_MODES, Catalogue, check_design_name

#: The design the page starts with when the folders hold none: thigh middle to pelvis middle
#: (a hip band), d_s = 0, the step-1 stiffness.
START_DESIGN = {"u1": 0.5, "v1_m": 0.0, "u2": 0.7, "v2_m": 0.0, "d_s": 0.0}
#: Cells per u axis of the landscapes the page computes: a quarter of the evaluations of the study's
#: 40 (0.31 against 1.07 million on a predicted gait; 2026-12-23), so that a new gait's landscape
#: follows in seconds; a study's stored landscapes are shown at their own resolution.
PAGE_LANDSCAPE_RESOLUTION = 20
#: Landscapes kept per explorer (each a few tens of kB); the oldest is dropped beyond this.
LANDSCAPES_KEPT = 16
#: A dragged end on a band's proximal edge stays this far inside the band (u), as in the landscape.
_INSIDE_BAND = 1e-9
#: Decimals of the curves sent to draw (m, N, N m: 1 micrometre, 1 micronewton); the numbers stay exact.
CURVE_DECIMALS = 6
#: How a saved design's placement.json says where it came from.
_SAVED_METHOD = "chosen in walkassist explore"


@dataclass(frozen=True)
class PageDesign:
    """A design as the page holds it (module Notes).

    Attributes
    ----------
    u1, u2 : float
        In [0, 1].
    v1, v2 : float
        m, in [-0.05, 0.05].
    stiffness : float
        N/m, >= 0.
    free_length_mode : str
        ``"d_s"`` or ``"metres"``.
    d_s : float or None
        In [-1, 1] (``"d_s"`` mode).
    free_length : float or None
        m, > 0 (``"metres"`` mode).
    """

    u1: float
    v1: float
    u2: float
    v2: float
    stiffness: float
    free_length_mode: str
    d_s: float | None = None
    free_length: float | None = None

    @classmethod
    def from_json(cls, payload) -> "PageDesign":
        """Check a design sent by the page: ``u1, v1_m, u2, v2_m, stiffness_N_per_m`` and exactly one
        of ``d_s``, ``free_length_m`` (JSON numbers)."""
        if not isinstance(payload, dict):
            raise InputError("design", type(payload).__name__, "a JSON object")
        keys = ("u1", "v1_m", "u2", "v2_m", "stiffness_N_per_m")
        missing = [k for k in keys if k not in payload]
        if missing:
            raise InputError("design", sorted(payload), f"the keys {', '.join(keys)} (missing {', '.join(missing)})")
        has_d_s, has_length = payload.get("d_s") is not None, payload.get("free_length_m") is not None
        if has_d_s == has_length:
            raise InputError("design", "d_s and free_length_m" if has_d_s else "neither d_s nor free_length_m",
                             "exactly one of d_s (in [-1, 1]) and free_length_m (m, > 0)")
        u1, v1, u2, v2, k = (payload[key] for key in keys)
        # Design checks u, v, d_s and the stiffness exactly as the command line and the API do
        Design(u1, v1, u2, v2, payload["d_s"] if has_d_s else 0.0, _stiffness(k))
        if has_d_s:
            return cls(float(u1), float(v1), float(u2), float(v2), float(k), "d_s", d_s=float(payload["d_s"]))
        return cls(float(u1), float(v1), float(u2), float(v2), float(k), "metres",
                   free_length=_positive_length("free_length_m", payload["free_length_m"]))

    def as_json(self) -> dict:
        return {"u1": self.u1, "v1_m": self.v1, "u2": self.u2, "v2_m": self.v2, "stiffness_N_per_m": self.stiffness,
                "d_s": self.d_s, "free_length_m": self.free_length}

    def with_end(self, end: int, u: float, v: float) -> "PageDesign":
        """The same design with end ``end`` (1 or 2) at ``(u, v)``."""
        return replace(self, u1=u, v1=v) if end == 1 else replace(self, u2=u, v2=v)

    @property
    def placement(self) -> Attachment:
        """The two ends, ``u1, v1, u2, v2``."""
        return Attachment(self.u1, self.v1, self.u2, self.v2)

    def worn_on(self, gait):
        """What :func:`evaluate_design` wears: a :class:`Design` (``d_s``), or the right and left springs
        with the free length in m."""
        if self.free_length_mode == "d_s":
            return Design(self.u1, self.v1, self.u2, self.v2, self.d_s, self.stiffness)
        return self.placement.springs(DesignSpace(gait.model), self.stiffness, (self.free_length, self.free_length))


def _stiffness(value) -> float:
    return validate_scalar("stiffness_N_per_m", value, 0.0, math.inf, " N/m")


def _positive_length(field: str, value) -> float:
    length = validate_scalar(field, value, 0.0, math.inf, " m")
    if length <= 0.0:
        raise InputError(field, value, "a finite length > 0 m")
    return length


def _integer(field: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise InputError(field, value, f"an integer in [{low}, {high}]")
    return value


def _ground(pose: np.ndarray, point) -> np.ndarray:
    """Ground positions (frames, 2) of a body-fixed point, m, from the body's poses ``(x, y, theta)`` (frames, 3)."""
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    return np.column_stack([pose[:, 0] + c * point[0] - s * point[1], pose[:, 1] + s * point[0] + c * point[1]])


def _jsonable(array) -> list:
    """A float array as nested lists, NaN as None (JSON has no NaN)."""
    array = np.asarray(array, dtype=float)
    return np.where(np.isfinite(array), array, None).tolist()


def _curve(array) -> list:
    """A curve to draw, rounded to :data:`CURVE_DECIMALS` (halves the time to encode an answer)."""
    return _jsonable(np.round(np.asarray(array, dtype=float), CURVE_DECIMALS))


class Explorer:
    """The page's computations over the gaits and designs of a :class:`~.catalogue.Catalogue`.

    Parameters
    ----------
    catalogue : Catalogue
    landscape_resolution : int
        Cells per u axis of the landscapes computed here (a multiple of 5, 5-200, as
        ``[placement] landscape_resolution``); stored study landscapes are shown as they are.

    Notes
    -----
    Gait drawings are computed once per gait when the explorer is made; landscapes when first
    asked for, one at a time per gait and stiffness, and the last :data:`LANDSCAPES_KEPT` kept.
    Everything else is computed per request and kept nowhere, so requests from several pages
    are independent and the memory does not grow with them.
    """

    def __init__(self, catalogue: Catalogue, landscape_resolution: int = PAGE_LANDSCAPE_RESOLUTION):
        if isinstance(landscape_resolution, bool) or not isinstance(landscape_resolution, int) \
                or not 5 <= landscape_resolution <= 200 or landscape_resolution % len(BANDS):
            raise InputError("--landscape-resolution", landscape_resolution, "a multiple of 5 in [5, 200]")
        self.catalogue = catalogue
        self.landscape_resolution = landscape_resolution
        self.step1_stiffness = catalogue.step1_stiffness or DEFAULT_STIFFNESS_N_PER_M
        self._spaces = {e.id: DesignSpace(e.gait.model) for e in catalogue.gaits}
        self._poses = {e.id: e.gait.model.body_poses(e.gait.q) for e in catalogue.gaits}
        self._views = {e.id: self._draw_gait(e) for e in catalogue.gaits}
        self._landscapes: OrderedDict = OrderedDict()
        self._landscape_lock = threading.Lock()
        self._computing: dict = {}
        self._save_lock = threading.Lock()

    # ------------------------------------------------------------------ catalogue and gaits
    def catalogue_view(self) -> dict:
        """The gaits and designs, the limits of the design variables, the start design and gait."""
        design, gait_id = self._start()
        return {**self.catalogue.as_dict(), "start_design": design.as_json(), "start_gait": gait_id,
                "step1_stiffness_N_per_m": self.step1_stiffness, "landscape_resolution": self.landscape_resolution,
                "limits": {"u": [0.0, 1.0], "v_m": list(V_RANGE), "d_s": list(D_S_RANGE),
                           "band_width": BAND_WIDTH, "bands": [stem for stem, _, _ in BANDS]},
                "free_length_modes": list(FREE_LENGTH_MODES), "joints": list(JOINT_NAMES)}

    def _start(self) -> tuple[PageDesign, str]:
        """The first study's step-1 design on the gait it was optimized on (same fingerprint), if the
        folders hold one; else :data:`START_DESIGN` on the first gait."""
        first_gait = self.catalogue.gaits[0].id
        for entry in self.catalogue.designs:
            if entry.kind == "placement":
                fingerprint = load_placement(entry.folder).gait_fingerprint
                gait_id = next((g.id for g in self.catalogue.gaits if gait_fingerprint(g.gait) == fingerprint),
                               first_gait)
                return self.load_design(entry.id, gait_id), gait_id
        return PageDesign.from_json({**START_DESIGN, "stiffness_N_per_m": self.step1_stiffness}), first_gait

    def gait_view(self, gait_id) -> dict:
        """The drawing of a gait: stick figure and ground forces per frame, the joints' own moments
        and Eq. 2 without the device."""
        return self._views[self.catalogue.gait(gait_id).id]

    def _draw_gait(self, entry) -> dict:
        gait = entry.gait
        model = gait.model
        frames = len(gait.time)
        segments = [stick_segments(model, gait.q[k]) for k in range(frames)]
        lines = [{"side": side, "points": _curve(np.array([segments[k][i][1] for k in range(frames)]))}
                 for i, (side, _) in enumerate(segments[0])]
        forces = {side: gait.foot_force(side) for side in SIDES}
        if gait.uses_contact_model:
            loads, known = foot_loads(model, gait.q, gait.contact_forces), True
        elif gait.ground_moments is not None:
            loads, known = resultant_loads(forces, gait.ground_moments), True
        else:
            loads, known = None, False
        feet = []
        for side in SIDES:
            if loads is not None:
                x = loads[f"ground_force_{side}_px"]
            else:  # no point of application (normative curves): under the middle of the sole
                points = [model.point_kinematics(model.contact_body(s, name), p, gait.q)[0][:, 0]
                          for s, name, p in model.contact_points if s == side]
                x = np.mean(points, axis=0)
            feet.append({"side": side, "x_m": _curve(x), "force_N": _curve(forces[side]),
                         "point_known": known})
        own = {joint: _curve(joint_moment(gait.moments, model, joint)) for joint in LEG_JOINTS}
        tx = model.coordinate_names.index("pelvis_tx")
        return {"id": entry.id, "label": entry.label, "speed_m_s": float(gait.speed), "source": gait.source,
                "folder": None if entry.folder is None else str(entry.folder),
                "height_m": model.height, "mass_kg": model.mass, "frames": frames,
                "time_s": _jsonable(gait.time), "cycle_pct": _jsonable(100.0 * (gait.time - gait.time[0])
                                                                      / gait.stride_time),
                "pelvis_x_m": _curve(gait.q[:, tx]), "segments": lines, "feet": feet,
                "has_ground_forces": bool(gait.has_ground_forces), "body_weight_N": model.mass * model.gravity,
                "joint_moments_Nm": own, "objective_baseline_W": gait.objective,
                "per_joint_baseline_W": gait.objective_per_joint}

    # ------------------------------------------------------------------ one design
    def evaluate(self, gait_id, design, drag=None) -> dict:
        """Eq. 2 and the curves of ``design`` (a page design's JSON) on a gait.

        Parameters
        ----------
        gait_id : str
        design : dict
            :meth:`PageDesign.from_json`.
        drag : dict, optional
            ``end`` (1 or 2), ``leg`` (``"r"``, ``"l"``), ``frame`` and the ground point ``x_m``,
            ``y_m`` (m): that end moves to the design-space point nearest to it at that frame
            (:meth:`locate`) before the evaluation.

        Returns
        -------
        dict
            ``design`` (as evaluated), Eq. 2 without and with the device (W, W/kg), the reduction (%),
            per joint (W), and per leg the bodies, ``l_initial``, ``l_s``, ``d_s`` and the spring's
            ground ends, length (m) and force (N) at every frame; right-leg hip, knee and ankle
            moments of the human with the device and the device's share (N m, extension and
            plantarflexion positive). The curves are rounded to :data:`CURVE_DECIMALS`, the
            numbers are evaluate_design's.
        """
        entry = self.catalogue.gait(gait_id)
        page = PageDesign.from_json(design)
        if drag is not None:
            page = self._dragged(entry, page, drag)
        gait = entry.gait
        model = gait.model
        evaluation = evaluate_design(gait, page.worn_on(gait))
        assisted = evaluation.assisted
        poses = self._poses[entry.id]
        legs = []
        for spring, state, l0, d_s in zip(assisted.springs, assisted.states, evaluation.initial_lengths,
                                          evaluation.d_s):
            legs.append({"name": spring.name, "body1": spring.body1, "body2": spring.body2,
                         "initial_length_m": l0, "free_length_m": spring.resting_length, "d_s": d_s,
                         "end1_m": _curve(_ground(poses[spring.body1], spring.point1)),
                         "end2_m": _curve(_ground(poses[spring.body2], spring.point2)),
                         "length_m": _curve(state.length), "force_N": _curve(state.force)})
        human = {joint: joint_moment(assisted.moments, model, joint) for joint in LEG_JOINTS}
        device = {joint: joint_moment(gait.moments, model, joint) - human[joint] for joint in LEG_JOINTS}
        baseline = self._views[entry.id]["objective_baseline_W"]
        assisted_w = evaluation.objective_assisted
        return {"gait": entry.id, "design": page.as_json(),
                "objective_baseline_W": baseline, "objective_assisted_W": assisted_w,
                "objective_baseline_W_per_kg": baseline / model.mass,
                "objective_assisted_W_per_kg": assisted_w / model.mass, "reduction_pct": evaluation.reduction_pct,
                "per_joint_baseline_W": self._views[entry.id]["per_joint_baseline_W"],
                "per_joint_assisted_W": assisted.objective_per_joint,
                "free_length_rule": evaluation.free_length_rule, "springs": legs,
                "human_moments_Nm": {j: _curve(m) for j, m in human.items()},
                "device_moments_Nm": {j: _curve(m) for j, m in device.items()}}

    def _dragged(self, entry, page: PageDesign, drag) -> PageDesign:
        if not isinstance(drag, dict):
            raise InputError("drag", type(drag).__name__, "a JSON object with end, leg, frame, x_m, y_m")
        end = _integer("drag.end", drag.get("end"), 1, 2)
        leg = drag.get("leg")
        if leg not in SIDES:
            raise InputError("drag.leg", leg, "'r' or 'l'")
        frame = _integer("drag.frame", drag.get("frame"), 0, len(entry.gait.time) - 1)
        point = np.array([validate_scalar("drag.x_m", drag.get("x_m"), -1e3, 1e3, " m"),
                          validate_scalar("drag.y_m", drag.get("y_m"), -1e3, 1e3, " m")])
        u, v = self.locate(entry.id, leg, frame, point)
        return page.with_end(end, u, v)

    def locate(self, gait_id, leg: str, frame: int, point) -> tuple[float, float]:
        """The design-space point ``(u, v)`` (v in m) of leg ``leg`` nearest to a ground point at a frame.

        Notes
        -----
        Per band ``b`` with body pose ``(O, R)``: the point in the body frame ``p = R^T (X - O)``,
        its projection ``(u, v)`` (:meth:`DesignSpace.uv`), clipped to the band (``u`` within
        ``[0.2 b, 0.2 (b + 1))``, the trunk's up to 1) and to ``|v| <= 0.05`` m; the band whose
        clipped point lies nearest to ``X`` in the ground wins.
        """
        space, poses = self._spaces[gait_id], self._poses[gait_id]
        best = (math.inf, 0.0, 0.0)
        for band in range(len(BANDS)):
            body = body_name(band, leg)
            x, y, theta = poses[body][frame]
            c, s = math.cos(theta), math.sin(theta)
            dx, dy = point[0] - x, point[1] - y
            u, v = space.uv(body, (c * dx + s * dy, -s * dx + c * dy))
            top = 1.0 if band == len(BANDS) - 1 else (band + 1) * BAND_WIDTH - _INSIDE_BAND
            u = min(max(u, band * BAND_WIDTH), top)
            v = min(max(v, V_RANGE[0]), V_RANGE[1])
            _, p, _, _ = space.map(u, v)
            distance = math.hypot(x + c * p[0] - s * p[1] - point[0], y + s * p[0] + c * p[1] - point[1])
            if distance < best[0]:
                best = (distance, u, v)
        return best[1], best[2]

    # ------------------------------------------------------------------ landscape
    def landscape(self, gait_id, stiffness=None) -> dict:
        """The step-1 landscape of a gait at a stiffness (N/m; default the step-1 stiffness).

        The study's stored ``landscape.json`` when it is of this gait and stiffness, else computed
        (:func:`walkassist.optimize.placement_landscape` at ``landscape_resolution``; seconds).
        Concurrent requests for the same landscape wait for one computation.
        """
        entry = self.catalogue.gait(gait_id)
        k = self.step1_stiffness if stiffness is None else _stiffness(stiffness)
        key = (entry.id, k)
        with self._landscape_lock:
            if key in self._landscapes:
                self._landscapes.move_to_end(key)
                return self._landscapes[key]
            lock = self._computing.setdefault(key, threading.Lock())
        with lock:
            with self._landscape_lock:
                if key in self._landscapes:
                    return self._landscapes[key]
            try:
                view = self._stored_landscape(entry, k) or self._computed_landscape(entry, k)
            finally:
                with self._landscape_lock:
                    self._computing.pop(key, None)
            with self._landscape_lock:
                self._landscapes[key] = view
                while len(self._landscapes) > LANDSCAPES_KEPT:
                    self._landscapes.popitem(last=False)
        return view

    @staticmethod
    def _stored_landscape(entry, stiffness: float) -> dict | None:
        if entry.landscape is None:
            return None
        try:
            record = json.loads(entry.landscape.read_text(encoding="utf-8"))
            same = math.isclose(float(record["stiffness_N_per_m"]), stiffness, rel_tol=1e-12)
            grids = {key: record[key] for key in ("edges", "reduction_pct", "u1", "v1_m", "u2", "v2_m", "d_s")}
        except (OSError, ValueError, KeyError, TypeError):
            return None  # unreadable: computed instead
        if not same:
            return None
        return {"gait": entry.id, "stiffness_N_per_m": stiffness, **grids, "origin": f"stored: {entry.landscape}"}

    def _computed_landscape(self, entry, stiffness: float) -> dict:
        start = _time.perf_counter()
        landscape = placement_landscape(entry.gait, stiffness, resolution=self.landscape_resolution)
        record = landscape.as_dict()
        grids = {key: record[key] for key in ("edges", "reduction_pct", "u1", "v1_m", "u2", "v2_m", "d_s")}
        return {"gait": entry.id, "stiffness_N_per_m": stiffness, **grids,
                "origin": f"computed at resolution {landscape.resolution} in {_time.perf_counter() - start:.1f} s"}

    # ------------------------------------------------------------------ load and save
    def load_design(self, design_id, gait_id) -> PageDesign:
        """A design of the catalogue as a page design (a step-2 speed-specific one: at the gait's speed)."""
        entry = self.catalogue.design(design_id)
        gait = self.catalogue.gait(gait_id).gait
        in_metres = entry.kind == "general" or (entry.kind == "saved" and (entry.folder / "stiffness.json").is_file())
        if not in_metres and entry.kind != "speed_specific":
            placement = load_placement(entry.folder)
            return PageDesign(placement.u1, placement.v1, placement.u2, placement.v2, placement.stiffness, "d_s",
                              d_s=placement.d_s)
        result = load_stiffness(entry.folder)
        p = result.placement
        if entry.kind == "speed_specific":
            specific = next((d for d in result.speed_specific if d.speed == gait.speed), None)
            if specific is None:
                raise InputError("gait speed", gait.speed, "a speed of the speed-specific designs, "
                                 f"{[d.speed for d in result.speed_specific]} m/s (or the general design)")
            return PageDesign(p.u1, p.v1, p.u2, p.v2, specific.stiffness, "d_s", d_s=specific.d_s)
        return PageDesign(p.u1, p.v1, p.u2, p.v2, result.general_stiffness, "metres",
                          free_length=result.general_free_length)

    def save(self, gait_id, design, name, overwrite=False) -> dict:
        """Save a design worn on a gait as ``DESIGNS/name``, atomically; never over an existing
        folder unless ``overwrite`` (and then only over a design folder).

        The folder is a placement folder (:func:`walkassist.optimize.save_placement`: the design on
        this gait, its ``d_s``) that ``walkassist evaluate --placement`` reads; a design whose free
        length is in metres also gets ``stiffness.json`` with that length as its general design
        (``walkassist evaluate --stiffness --design general``), and its placement.json the
        ``d_s`` of the right leg's free length on this gait, clipped to [-1, 1].

        Returns
        -------
        dict
            ``folder``, ``files``, ``reduction_pct`` (the design on this gait) and ``command``,
            the ``walkassist evaluate`` line that reproduces it (None for a gait without a folder).
        """
        entry = self.catalogue.gait(gait_id)
        page = PageDesign.from_json(design)
        name = check_design_name(name)
        if not isinstance(overwrite, bool):
            raise InputError("overwrite", overwrite, "true or false")
        gait = entry.gait
        evaluation = evaluate_design(gait, page.worn_on(gait))
        in_metres = page.free_length_mode == "metres"
        d_s = min(max(evaluation.d_s[0], D_S_RANGE[0]), D_S_RANGE[1]) if in_metres else page.d_s
        placement = _placement_result(gait, Design(page.u1, page.v1, page.u2, page.v2, d_s, page.stiffness))
        stiffness = _stiffness_result(page, evaluation) if in_metres else None
        target = self.catalogue.designs_folder / name

        def write(out) -> None:
            save_placement(placement, out)
            if stiffness is not None:  # beside placement.json, in the same atomic write
                staging = out / ".stiffness"
                save_stiffness(stiffness, staging)
                os.replace(staging / "stiffness.json", out / "stiffness.json")
                staging.rmdir()

        with self._save_lock:
            if target.exists() and not overwrite:
                raise InputError("name", name, f"a name not used yet in {self.catalogue.designs_folder} "
                                 "(or tick 'overwrite' to replace that design)")
            replace_directory(target, "placement.json", write, kind="saved design (with placement.json)")
        command = None
        if entry.folder is not None:
            command = f"walkassist evaluate --gait {entry.folder} --placement {target}"
            if in_metres:
                command += f" --stiffness {target} --design general"
        return {"name": name, "folder": str(target), "files": sorted(p.name for p in target.iterdir()),
                "reduction_pct": evaluation.reduction_pct, "command": command, "design": page.as_json()}


def _placement_result(gait, design: Design) -> PlacementResult:
    """A :class:`PlacementResult` (what ``save_placement`` writes) of a design chosen by hand, on ``gait``."""
    evaluation = evaluate_design(gait, design)
    right, left = evaluation.springs
    return PlacementResult(
        speed=float(gait.speed), mass=float(gait.model.mass), stiffness=design.stiffness,
        u1=design.u1, v1=design.v1, u2=design.u2, v2=design.v2, d_s=design.d_s,
        body1=right.body1, point1=right.point1, body2=right.body2, point2=right.point2,
        free_length_r=right.resting_length, free_length_l=left.resting_length,
        objective_baseline=evaluation.objective_baseline, objective_assisted=evaluation.objective_assisted,
        per_joint_baseline=gait.objective_per_joint, per_joint_assisted=evaluation.assisted.objective_per_joint,
        evaluations=1, wall_time_s=0.0, settings={"method": _SAVED_METHOD}, gait=gait, model=gait.model)


def _stiffness_result(page: PageDesign, evaluation) -> StiffnessResult:
    """The ``stiffness.json`` of a design with its free length in m: that length as the general design."""
    gait = evaluation.gait
    worn = SpeedDesign(float(gait.speed), page.stiffness, evaluation.d_s[0], page.free_length, page.free_length,
                       evaluation.objective_baseline, evaluation.objective_assisted, float(gait.model.mass))
    return StiffnessResult(page.placement, [], page.stiffness, page.free_length, [worn], 1, 0.0,
                           {"method": _SAVED_METHOD,  # the default range, for stiffness.json's on_search_bound
                            "stiffness_bounds_N_per_m": list(STIFFNESS_BOUNDS_N_PER_M)}, model=gait.model)


__all__ = ["Explorer", "LANDSCAPES_KEPT", "PAGE_LANDSCAPE_RESOLUTION", "PageDesign", "START_DESIGN"]
