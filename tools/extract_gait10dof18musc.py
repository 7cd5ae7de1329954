"""Read the muscle facts of OpenSim's gait10dof18musc model into walkassist's data file.

Runs in the separate OpenSim environment (it imports OpenSim, never walkassist or casadi)::

    /work/osim-venv/bin/python tools/extract_gait10dof18musc.py \\
        --model opensim-models/Models/Gait10dof18musc/gait10dof18musc.osim \\
        --metabolics opensim-models/Models/Gait10dof18musc/subject01_metabolics.osim \\
        --commit <opensim-models commit> \\
        --out src/walkassist/data/muscles/gait10dof18musc.json

What it records, for the nine right-leg muscle-tendon units (the left leg's are their mirror
images in z):

* the muscle-tendon parameters as the model file states them (maximal isometric force, optimal
  fibre length, tendon slack length, pennation angle at optimal fibre length, maximal contraction
  velocity) and the ratio of slow-twitch fibres of the Umberger2010 probe of
  ``subject01_metabolics.osim``;
* the path points as the file defines them: fixed, conditional (active within a range of one
  coordinate) and moving (position splines of one coordinate), in the frames of the model's
  bodies (pelvis, femur, tibia, calcn);
* computed by OpenSim at the default pose (every coordinate 0): each muscle-tendon length, and the
  landmarks walkassist maps the paths with (hip and lumbar joint centres in the pelvis frame, the
  knee joint centre in the femur frame, the ankle in the tibia frame, the calcaneus origin and the
  metatarsophalangeal joint in the talus frame);
* the model's total mass.

The text is a fact sheet of the model file; nothing of OpenSim's code is copied.
"""

from __future__ import annotations

import argparse
import json
import os
import xml.etree.ElementTree as ET

import opensim as osim

# OpenSim would otherwise append to opensim.log in the working directory.
osim.Logger.removeFileSink()

#: The nine muscle-tendon units of a leg, in walkassist's order.
MUSCLES = ("hamstrings", "bifemsh", "glut_max", "iliopsoas", "rect_fem", "vasti", "gastroc", "soleus", "tib_ant")
BODIES = {"pelvis": "pelvis", "femur_r": "femur", "tibia_r": "tibia", "calcn_r": "calcn"}


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split()]


def _coordinate(socket: str) -> str:
    """``/jointset/knee_r/knee_angle_r`` -> ``knee_angle``."""
    name = socket.rsplit("/", 1)[-1]
    assert name.endswith("_r"), name
    return name[:-2]


def _spline(element: ET.Element) -> dict:
    spline = element.find("SimmSpline")
    return {"knots_rad": _floats(spline.find("x").text), "values_m": _floats(spline.find("y").text)}


def path_points(muscle: ET.Element) -> list[dict]:
    """The path points of a muscle element as the file defines them."""
    out = []
    for point in muscle.find("GeometryPath/PathPointSet/objects"):
        body = BODIES[point.find("socket_parent_frame").text.rsplit("/", 1)[-1]]
        entry = {"name": point.get("name"), "body": body}
        if point.tag == "PathPoint":
            entry |= {"kind": "fixed", "location_m": _floats(point.find("location").text)}
        elif point.tag == "ConditionalPathPoint":
            entry |= {"kind": "conditional", "location_m": _floats(point.find("location").text),
                      "coordinate": _coordinate(point.find("socket_coordinate").text),
                      "range_rad": _floats(point.find("range").text)}
        elif point.tag == "MovingPathPoint":
            coords = {_coordinate(point.find(f"socket_{a}_coordinate").text) for a in "xyz"}
            assert len(coords) == 1, coords
            entry |= {"kind": "moving", "coordinate": coords.pop(),
                      **{f"{a}_location": _spline(point.find(f"{a}_location")) for a in "xyz"}}
        else:
            raise ValueError(f"unsupported path point {point.tag}")
        out.append(entry)
    if muscle.find("GeometryPath/PathWrapSet/objects") is not None and len(muscle.find("GeometryPath/PathWrapSet/objects")):
        raise ValueError(f"{muscle.get('name')}: wrapping is not supported")
    return out


def slow_twitch_ratios(path: str) -> dict[str, float]:
    root = ET.parse(path).getroot()
    out = {}
    for p in root.iter("Umberger2010MuscleMetabolicsProbe_MetabolicMuscleParameter"):
        if p.get("name").endswith("_r"):
            out[p.get("name")[:-2]] = float(p.find("ratio_slow_twitch_fibers").text)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", required=True)
    parser.add_argument("--metabolics", required=True)
    parser.add_argument("--commit", required=True, help="opensim-models commit the files come from")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    root = ET.parse(args.model).getroot()
    elements = {m.get("name"): m for m in root.find("Model/ForceSet/objects")}
    ratios = slow_twitch_ratios(args.metabolics)

    model = osim.Model(args.model)
    state = model.initSystem()
    for coordinate in model.getCoordinateSet():
        coordinate.setValue(state, 0.0, False)
    model.realizePosition(state)
    bodies = {n: model.getBodySet().get(n) for n in ("pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "torso", "toes_r")}

    def station(body: str, point, frame: str) -> list[float]:
        v = bodies[body].findStationLocationInAnotherFrame(state, osim.Vec3(*point), bodies[frame])
        return [v.get(0), v.get(1), v.get(2)]

    landmarks = {
        "pelvis": {"hip": station("femur_r", (0, 0, 0), "pelvis"), "lumbar": station("torso", (0, 0, 0), "pelvis")},
        "femur": {"knee": station("tibia_r", (0, 0, 0), "femur_r")},
        "tibia": {"ankle": station("talus_r", (0, 0, 0), "tibia_r")},
        "talus": {"calcn_origin": station("calcn_r", (0, 0, 0), "talus_r"),
                  "mtp": station("toes_r", (0, 0, 0), "talus_r")},
    }
    muscles = {}
    for name in MUSCLES:
        element = elements[f"{name}_r"]
        muscle = model.getMuscles().get(f"{name}_r")
        left = elements[f"{name}_l"]
        for tag in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                    "pennation_angle_at_optimal", "max_contraction_velocity"):
            if element.find(tag).text != left.find(tag).text:
                raise ValueError(f"{name}: {tag} differs between the legs")
        muscles[name] = {
            "max_isometric_force_N": float(element.find("max_isometric_force").text),
            "optimal_fiber_length_m": float(element.find("optimal_fiber_length").text),
            "tendon_slack_length_m": float(element.find("tendon_slack_length").text),
            "pennation_angle_at_optimal_rad": float(element.find("pennation_angle_at_optimal").text),
            "max_contraction_velocity_optimal_lengths_per_s": float(element.find("max_contraction_velocity").text),
            "ratio_slow_twitch_fibers": ratios[name],
            "length_at_default_pose_m": muscle.getLength(state),
            "path": path_points(element),
        }
    total_mass = sum(b.getMass() for b in model.getBodySet())
    data = {
        "source": {
            "repository": "opensim-org/opensim-models", "commit": args.commit,
            "model_file": "Models/Gait10dof18musc/gait10dof18musc.osim",
            "slow_twitch_file": "Models/Gait10dof18musc/subject01_metabolics.osim (Umberger2010 probe)",
            "read_with": f"OpenSim {osim.GetVersion()}, tools/extract_gait10dof18musc.py",
            "note": "Right-leg muscles; the left leg mirrors them in z. Frames are the model's bodies "
                    "(pelvis, femur, tibia, calcn) at the default pose (every coordinate 0).",
        },
        "model_mass_kg": total_mass,
        "landmarks_m": landmarks,
        "muscles": muscles,
    }
    tmp = f"{args.out}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1)
        f.write("\n")
    os.replace(tmp, args.out)
    print(f"wrote {args.out}: {len(muscles)} muscles, model mass {total_mass:.3f} kg")


if __name__ == "__main__":
    main()
