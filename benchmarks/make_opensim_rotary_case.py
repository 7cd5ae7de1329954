"""Write a gait directory with rotary springs for checking the device export against OpenSim.

Run in the main environment, then ``check_opensim_rotary.py`` in the OpenSim virtual environment::

    python benchmarks/make_opensim_rotary_case.py --out /tmp/osim_rotary
    /work/osim-venv/bin/python benchmarks/check_opensim_rotary.py /tmp/osim_rotary

The motion is ``make_opensim_case.py``'s seeded sum of sines (feet on the ground, contact forces of
the order of body weight). Three cases, each a model with the devices' OpenSim forces
(``model_<case>.osim``, :meth:`walkassist.device.RotarySpring.opensim_force`) and our human moments
with the devices (``moments_<case>.csv``: ``walkassist.device.assist`` with the exact laws, through
the device protocol's share of the generalized forces):

* ``two_sided``: a hip spring on both legs, ``SpringGeneralizedForce``;
* ``one_sided``: ankle springs acting above (resisting dorsiflexion beyond) their rest angle and
  knee springs acting below theirs, ``ExpressionBasedCoordinateForce`` with ``max``;
* ``mixed``: a band (``PathSpring``) with the one-sided ankle springs.

Each rest angle is the median of its coordinate over the motion, so every one-sided spring is
slack half the time and its kink is crossed.
"""

from __future__ import annotations

import argparse
import os

import numpy as np
from make_opensim_case import test_motion  # same folder: the shared test motion

from walkassist import HumanModel
from walkassist.device import Spring, assist
from walkassist.device.rotary import RotarySpring
from walkassist.formats import write_table
from walkassist.gait import Gait
from walkassist.gait.data.storage import save_gait
from walkassist.model.opensim import write_osim


def cases(model: HumanModel, gait: Gait) -> dict[str, list]:
    """The devices of each case (module docstring)."""
    names = model.coordinate_names

    def median(coordinate: str) -> float:
        return float(np.median(gait.q[:, names.index(coordinate)]))

    hip = [RotarySpring(f"hip_{s}", f"hip_flexion_{s}", 80.0, median(f"hip_flexion_{s}"), "both") for s in "rl"]
    ankle = [RotarySpring(f"ankle_{s}", f"ankle_angle_{s}", 250.0, median(f"ankle_angle_{s}"), "above") for s in "rl"]
    knee = [RotarySpring(f"knee_{s}", f"knee_angle_{s}", 40.0, median(f"knee_angle_{s}"), "below") for s in "rl"]
    p1 = model.point_kinematics("pelvis", (0.06, 0.05), gait.q)[0]
    p2 = model.point_kinematics("thigh_r", (0.04, -0.2), gait.q)[0]
    band = Spring("band_r", "pelvis", (0.06, 0.05), "thigh_r", (0.04, -0.2), 3000.0,
                  float(np.median(np.linalg.norm(p2 - p1, axis=1))))
    return {"two_sided": hip, "one_sided": ankle + knee, "mixed": [band] + ankle}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="gait directory to write")
    parser.add_argument("--frames", type=int, default=501)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    model = HumanModel()
    t, q, qd, qdd = test_motion(model, args.frames, seed=args.seed)
    gait = Gait.from_motion(model, 1.3, t, q, qd, qdd, solver={"method": "test motion (sum of sines)"})
    save_gait(gait, args.out)
    names = model.coordinate_names
    units = {n: "N" if n in ("pelvis_tx", "pelvis_ty") else "N m" for n in names}
    for case, devices in cases(model, gait).items():
        assisted = assist(gait, devices)
        write_osim(model, os.path.join(args.out, f"model_{case}.osim"), devices=devices)
        write_table(os.path.join(args.out, f"moments_{case}.csv"), gait.time, dict(zip(names, assisted.moments.T)),
                    units, f"human generalized forces with {', '.join(d.name for d in devices)}")
        change = np.abs(assisted.moments - gait.moments).max()
        print(f"{case}: {len(devices)} devices, largest change of a generalized force {change:.1f}")


if __name__ == "__main__":
    main()
