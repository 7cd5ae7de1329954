"""The mechanics behind a sweep's predictions: where the Eq. 2 saving comes from, per condition.

Run on a sweep folder (``walkassist sweep --out DIR``): ``python benchmarks/sweep_mechanics.py DIR``.

For every condition's gait (``DIR/gaits/``) with the devices as worn (its ``gait.json`` record),
per stride and both legs: the energy the devices take from the body (stored) and give back
(returned), ``int max(0, -P_dev) dt`` and ``int max(0, P_dev) dt`` with ``P_dev = Q . qd``; the
human's positive and negative ankle work, and the change of the whole Eq. 2 work (Eq. 2 times the
stride time) against the unassisted gait; the ankle's dorsiflexion beyond the lock while engaged;
and the human's dorsiflexor moment (the human ankle moment of the opposite sign to the unassisted
plantarflexor moment: a torque-driven body pays nothing for it in Eq. 2 when its power is negative).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from walkassist.device import assist
from walkassist.device.variables import springs_from_record
from walkassist.gait import Gait
from walkassist.model.power import positive_part_integral


def work(time, power) -> tuple[float, float]:
    """Positive and negative work of a power curve over the cycle, J."""
    return float(positive_part_integral(time, power)), float(positive_part_integral(time, -power))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", help="a sweep folder")
    args = parser.parse_args()
    folder = Path(args.sweep)
    record = json.loads((folder / "sweep.json").read_text())
    print(f"{'speed':>5} {'k':>5} {'dev in J':>9} {'dev out J':>9} {'dEq2 work J':>11} {'ankle+ J':>9} {'ankle- J':>9} "
          f"{'dorsi beyond lock deg':>21} {'human DF moment Nm':>18} {'DF impulse Nms':>14}")
    for condition in record["conditions"]:
        v, k = condition["speed"], condition["stiffness"]
        label = f"{v:.2f}_unassisted" if condition["status"] == "unassisted" else f"{v:.2f}_k{k:g}"
        gait = Gait.load(folder / "gaits" / label)
        base = Gait.load(folder / "gaits" / f"{v:.2f}_unassisted")
        devices = springs_from_record(gait.solver["device"]) if "device" in gait.solver else ()
        assisted = assist(gait, devices)
        power = sum((s.power for s in assisted.states), np.zeros(len(gait.time)))
        returned, stored = work(gait.time, power)
        names = gait.model.coordinate_names
        ankle_work = [0.0, 0.0]
        dorsi_moment, dorsi_impulse, beyond = 0.0, 0.0, 0.0
        for side in "rl":
            j = names.index(f"ankle_angle_{side}")
            tau = assisted.moments[:, j]
            p_pos, p_neg = work(gait.time, tau * gait.qd[:, j])
            ankle_work[0] += p_pos
            ankle_work[1] += p_neg
            # the unassisted moment is a plantarflexor one (negative) in stance: the opposite sign
            dorsi = np.maximum(tau, 0.0)
            dorsi_moment = max(dorsi_moment, float(dorsi.max()))
            dorsi_impulse += float(np.trapezoid(dorsi, gait.time))
        for state in assisted.states:
            if getattr(state.device, "rest_angle", None) is not None and state.device.clutch is not None:
                engaged = state.engagement > 0.5
                beyond = max(beyond, float(np.degrees((state.quantity[engaged] - state.device.rest_angle).max())))
        eq2_work = assisted.objective * gait.stride_time - base.objective * base.stride_time
        print(f"{v:5.2f} {k:5g} {stored:9.2f} {returned:9.2f} {eq2_work:11.2f} {ankle_work[0]:9.2f} {ankle_work[1]:9.2f} "
              f"{beyond:21.1f} {dorsi_moment:18.2f} {dorsi_impulse:14.3f}")


if __name__ == "__main__":
    main()
