"""gait10dof18musc's muscle paths mapped onto the bodies of a :class:`~walkassist.model.HumanModel`.

The paths (``walkassist/data/muscles/gait10dof18musc.json``, see :mod:`.parameters` for the source)
are defined in the frames of gait10dof18musc's bodies. Each is carried onto our body of the same
segment by that segment's length ratio, the rule of OpenSim's Scale tool for a uniformly scaled
segment:

=================  ============  ===================================================================
gait10dof18musc    ours          scale factor and origin
=================  ============  ===================================================================
pelvis             pelvis        hip-to-lumbar joint distance (ours / theirs), about the hip centre
femur              thigh         hip-to-knee joint distance, about the hip
tibia              shank         knee-to-ankle joint distance, about the knee
calcn              foot          heel-to-metatarsophalangeal distance along the sole (ours: the
                                 toe segment's joint, 0.7 foot lengths; theirs: the calcaneus
                                 origin to the MTP joint), about the ankle
=================  ============  ===================================================================

Both models have the body frames' axes parallel at the default pose (x forward, y up), their hip,
ankle and (at zero knee angle) knee centres at the frames' origins, and the lumbar joint in the
same direction from the hips (11.5 deg behind the vertical), so no rotation is needed. The knee of
gait10dof18musc translates with the knee angle (its centre moves by about 1 cm over the range of
walking); ours is a pin at the femur's knee centre at zero knee angle. The z coordinates (lateral
offsets) are kept, scaled with the segment, so that path lengths are those of the 3D paths;
the left leg mirrors the right one in z. All our segment lengths are proportional to height, so
every mapped point and spline value is proportional to height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .parameters import MUSCLE_NAMES, SIDES, read_data

if TYPE_CHECKING:  # typing only: the muscle package sits below the human model's module
    from ..human import HumanModel

#: gait10dof18musc body to our body kind.
BODY_MAP = {"pelvis": "pelvis", "femur": "thigh", "tibia": "shank", "calcn": "foot"}


@dataclass(frozen=True)
class PathPoint:
    """One point of a muscle path, in the frame of one of our bodies.

    Attributes
    ----------
    name : str
    body : str
        One of ``HumanModel.body_names``.
    kind : str
        ``"fixed"``, ``"conditional"`` (in the path only while ``coordinate`` is within ``range``) or
        ``"moving"`` (its x, y, z are splines of ``coordinate``).
    location : tuple of 3 float
        m (fixed and conditional points).
    coordinate : str or None
        One of ``HumanModel.coordinate_names``.
    range : tuple of 2 float or None
        rad (conditional points).
    splines : tuple of 3 (knots, values) or None
        Moving points: knots in rad, values in m, for x, y and z (OpenSim ``SimmSpline`` data).
    """

    name: str
    body: str
    kind: str
    location: tuple[float, float, float] = (0.0, 0.0, 0.0)
    coordinate: str | None = None
    range: tuple[float, float] | None = None
    splines: tuple | None = None


def segment_maps(model: "HumanModel") -> dict[str, tuple[float, tuple[float, float, float]]]:
    """Scale factor and origin (in the gait10dof18musc body frame, m) of each mapped body."""
    marks = read_data("gait10dof18musc.json")["landmarks_m"]
    ours = model.landmarks
    hip, lumbar = marks["pelvis"]["hip"], marks["pelvis"]["lumbar"]
    pelvis_length = math.dist(ours["pelvis"]["hip"], ours["pelvis"]["lumbar"])
    thigh_length = math.dist(ours["thigh_r"]["hip"], ours["thigh_r"]["knee"])
    shank_length = math.dist(ours["shank_r"]["knee"], ours["shank_r"]["ankle"])
    heel_to_mtp = 0.7 * model.anthropometry.foot.length
    calcn, mtp = marks["talus"]["calcn_origin"], marks["talus"]["mtp"]
    return {
        "pelvis": (pelvis_length / math.dist(hip[:2], lumbar[:2]), tuple(hip)),
        "femur": (thigh_length / math.hypot(*marks["femur"]["knee"][:2]), (0.0, 0.0, 0.0)),
        "tibia": (shank_length / math.hypot(*marks["tibia"]["ankle"][:2]), (0.0, 0.0, 0.0)),
        # calcn points are first moved into the talus (ankle) frame, then scaled about the ankle
        "calcn": (heel_to_mtp / (mtp[0] - calcn[0]), tuple(-c for c in calcn)),
    }


def muscle_paths(model: "HumanModel") -> dict[str, tuple[PathPoint, ...]]:
    """The path of every unit (``"soleus_r"`` ...) on ``model``'s bodies.

    Notes
    -----
    A point ``p`` of gait10dof18musc's body ``B`` maps to ``s_B (p - o_B)`` in our body (``s_B`` and
    ``o_B`` from :func:`segment_maps`); on the left leg ``z`` changes sign. Moving points' spline
    values scale the same way (their knots are angles and stay).
    """
    data = read_data("gait10dof18musc.json")["muscles"]
    maps = segment_maps(model)
    out = {}
    for side in SIDES:
        mirror = 1.0 if side == "r" else -1.0
        for kind in MUSCLE_NAMES:
            points = []
            for p in data[kind]["path"]:
                scale, origin = maps[p["body"]]
                body = BODY_MAP[p["body"]]
                body = body if body == "pelvis" else f"{body}_{side}"
                name = p["name"].replace("_r-", f"_{side}-")
                if p["kind"] == "moving":
                    splines = []
                    for axis, o, sign in zip("xyz", origin, (1.0, 1.0, mirror)):
                        s = p[f"{axis}_location"]
                        splines.append((tuple(s["knots_rad"]), tuple(sign * (v - o) * scale for v in s["values_m"])))
                    points.append(PathPoint(name, body, "moving", coordinate=f"{p['coordinate']}_{side}",
                                            splines=tuple(splines)))
                elif p["kind"] == "conditional":
                    points.append(PathPoint(name, body, "conditional", _place(p["location_m"], scale, origin, mirror),
                                            f"{p['coordinate']}_{side}", tuple(p["range_rad"])))
                else:
                    points.append(PathPoint(name, body, "fixed", _place(p["location_m"], scale, origin, mirror)))
            out[f"{kind}_{side}"] = tuple(points)
    return out


def _place(xyz, scale: float, origin, mirror: float) -> tuple[float, float, float]:
    """``scale (p - origin)`` with z times ``mirror``."""
    x, y, z = ((v - o) * scale for v, o in zip(xyz, origin))
    return (x, y, mirror * z)
