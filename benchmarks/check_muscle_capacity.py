"""Can the muscles produce normative walking moments? Fibre lengths and isometric capacity on Bovi's motion.

    PYTHONPATH=src python3 benchmarks/check_muscle_capacity.py [--speed 1.3] [--height 1.70] [--mass 70]

On Bovi et al.'s (2011) mean right-leg angles at ``--speed`` (static: joint velocities zero):

* each unit's normalized fibre length with a slack tendon (f_T = 0) and at half its maximal force
  (f_T = 0.5), the range over the cycle;
* for hip, knee and ankle, the largest moment the muscles crossing it can produce in each
  direction, every unit fully activated and isometric in equilibrium with its tendon (each unit's
  contribution taken with its own sign), against Bovi's mean moment at that instant (our
  coordinate signs); the smallest margin over the cycle.

The capacity ignores the force-velocity curve (shortening lowers it, lengthening raises it) and the
coupling of two-joint units, so it is a plausibility check, not a proof of feasibility.
"""

from __future__ import annotations

import argparse

import numpy as np

from walkassist import HumanModel
from walkassist.gait.data.reference import MOMENT_SIGNS, bovi_coordinates, reference_at
from walkassist.model.muscles import MuscleActuation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--speed", type=float, default=1.3)
    parser.add_argument("--height", type=float, default=1.70)
    parser.add_argument("--mass", type=float, default=70.0)
    args = parser.parse_args()
    model = HumanModel(args.height, args.mass)
    actuation = MuscleActuation(model)
    reference = reference_at(args.speed, args.height)
    angles = bovi_coordinates(reference)
    frames = len(angles["hip_flexion_r"])
    q = np.zeros((len(model.coordinate_names), frames))
    for name in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        q[model.coordinate_names.index(name)] = angles[name]
    n = len(actuation.muscle_names)
    print(f"Bovi 2011 mean angles at {args.speed} m/s, body {args.height} m, {args.mass} kg")
    lengths = {}
    for force in (0.0, 0.5):
        out = actuation.evaluate(q, np.zeros_like(q), np.full((n, frames), 0.5), np.full((n, frames), force),
                                 np.zeros((n, frames)))
        lengths[force] = out.normalized_fiber_lengths
    print("normalized fibre length over the cycle: f_T = 0 | f_T = 0.5")
    for i, name in enumerate(actuation.muscle_names[:9]):
        print(f"  {name:12s} {lengths[0.0][i].min():.2f}-{lengths[0.0][i].max():.2f} | "
              f"{lengths[0.5][i].min():.2f}-{lengths[0.5][i].max():.2f}")
    force = actuation.equilibrium_tendon_force(q, np.ones((n, frames)))
    arms = actuation.moment_arms(q)
    print("isometric capacity at full activation (N m) against Bovi's moment")
    for coordinate, (curve, sign) in MOMENT_SIGNS.items():
        positive, negative = np.zeros(frames), np.zeros(frames)
        for (muscle, crossed), arm in arms.items():
            if crossed == coordinate:
                i = actuation.muscle_names.index(muscle)
                moment = arm * force[i] * actuation.parameters[i].max_isometric_force
                positive += np.maximum(moment, 0.0)
                negative += np.minimum(moment, 0.0)
        need = sign * reference.mean[curve] * args.mass
        margin = np.where(need > 0, positive - need, need - negative)
        k = int(np.argmin(margin))
        print(f"  {coordinate:14s} capacity +{positive.min():.0f}..{positive.max():.0f} / {negative.max():.0f}.."
              f"{negative.min():.0f}; Bovi {need.min():.0f}..{need.max():.0f}; smallest margin {margin[k]:.0f} "
              f"at {reference.pct[k]:.0f} % of the cycle (moment {need[k]:.0f})")


if __name__ == "__main__":
    main()
