"""How far joint angles determine a gait's kinetics: re-track a predicted gait's own angles.

Run: ``python benchmarks/check_track_kinetics.py [GAIT_DIR] [--nodes 50] [--speed 1.3]``.

Tracking (:func:`walkassist.gait.problems.track`) finds the dynamically consistent gait of the model
closest to given joint angles; the moments, contact forces and powers are then whatever the
model needs to move that way. This script tracks the angles (``kinematics.mot``) of a predicted
gait, whose kinetics are known, and prints, per joint, the RMS angle difference (deg) and the
largest and RMS joint-moment difference (N m) between the tracked and the original gait, and
paper Eq. 2 of both (W). Without ``GAIT_DIR`` it first predicts the default body's gait at
``--speed`` on ``--nodes`` intervals (as ``walkassist gait`` does). The figures are quoted in
docs/gait.md ("Tracking") with the date they were measured.
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from walkassist import HumanModel
from walkassist.gait import CollocationSettings, Gait, PredictSettings, predict, track
from walkassist.model import JOINT_NAMES


def compare(original: Gait, tracked: Gait) -> list[str]:
    """Lines of the comparison, the tracked gait resampled to the original's frames (one cycle)."""
    phase_o, phase_t = original.time / original.stride_time, tracked.time / tracked.stride_time
    names = list(original.model.coordinate_names)
    lines = [f"{'joint':16s} {'angle RMS deg':>13s} {'moment max N m':>15s} {'moment RMS N m':>15s}"]
    for name in JOINT_NAMES:
        column = names.index(name)
        angle = np.interp(phase_o, phase_t, tracked.q[:, column]) - original.q[:, column]
        moment = np.interp(phase_o, phase_t, tracked.moments[:, column]) - original.moments[:, column]
        lines.append(f"{name:16s} {np.degrees(np.sqrt(np.mean(angle**2))):13.2f} {np.abs(moment).max():15.1f} "
                     f"{np.sqrt(np.mean(moment**2)):15.1f}")
    lines.append(f"paper Eq. 2: original {original.objective:.1f} W, tracked {tracked.objective:.1f} W "
                 f"({100 * (tracked.objective / original.objective - 1):+.1f} %)")
    lines.append(f"stride time: original {original.stride_time:.4f} s, tracked {tracked.stride_time:.4f} s")
    return lines


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("gait_dir", nargs="?", help="a predicted gait folder (Gait.save); default: predict one")
    parser.add_argument("--nodes", type=int, default=50)
    parser.add_argument("--speed", type=float, default=1.3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if args.gait_dir:
            folder = Path(args.gait_dir)
        else:
            start = time.perf_counter()
            settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
            folder = Path(tmp) / "gait"
            predict(HumanModel(), args.speed, settings=settings).save(folder)
            print(f"predicted {args.speed:g} m/s on {args.nodes} intervals in {time.perf_counter() - start:.1f} s")
        original = Gait.load(folder)
        start = time.perf_counter()
        tracked = track(original.model, folder / "kinematics.mot")
        print(f"tracked {folder / 'kinematics.mot'} in {time.perf_counter() - start:.1f} s")
        print("\n".join(compare(original, tracked)))


if __name__ == "__main__":
    main()
