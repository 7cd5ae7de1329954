"""Dynamic consistency between the collocation nodes of a predicted gait.

Run: ``python benchmarks/check_between_nodes.py [GAIT_DIR] [--nodes 30] [--speed 1.3]``.

The collocation enforces zero pelvis residuals at the nodes only (docs/gait.md). This script
evaluates the inverse dynamics of the collocated motion, the C2 cubic spline of piecewise-linear
accelerations, at every interval's midpoint and prints the pelvis residuals there, and how much
the joint accelerations alternate from node to node (the largest second difference of the
accelerations against the largest acceleration). Without ``GAIT_DIR`` it predicts the default
body's gait at ``--speed`` on ``--nodes`` intervals (the tests' mesh by default).

Measured 2026-12-13 on the 30-node 1.3 m/s test gait: midpoint pelvis force residuals of
median 247 N and up to 460 N, alternating in sign from interval to interval, knee acceleration
second differences up to 249 rad/s^2: the accelerations ring between the nodes while the
friction law balances the alternating inertial forces at the nodes with slip-velocity changes
of a few mm/s. A forward simulation is not affected in mid-stance (the stiff contact holds the
foot), but quantities read between the nodes are not dynamically consistent.
"""

import argparse

import numpy as np

from walkassist import HumanModel
from walkassist.gait import CollocationSettings, Gait, PredictSettings, predict
from walkassist.gait.nlp.collocation import spline_midpoint


def spline_midpoints(gait: Gait):
    """(q, qd, qdd) at the interval midpoints of the spline the collocation integrates exactly."""
    return spline_midpoint(gait.q[:-1], gait.qd[:-1], gait.qdd[:-1], gait.qdd[1:], np.diff(gait.time)[:, None])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("gait_dir", nargs="?", help="a gait folder (Gait.save); default: predict one")
    parser.add_argument("--nodes", type=int, default=30)
    parser.add_argument("--speed", type=float, default=1.3)
    args = parser.parse_args()
    if args.gait_dir:
        gait = Gait.load(args.gait_dir)
    else:
        settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
        gait = predict(HumanModel(), args.speed, settings=settings)
    model = gait.model
    at_nodes = model.inverse_dynamics(gait.q, gait.qd, gait.qdd, ground_contact=True)[:, :3]
    between = model.inverse_dynamics(*spline_midpoints(gait), ground_contact=True)[:, :3]
    force, moment = np.abs(between[:, :2]).max(axis=1), np.abs(between[:, 2])
    print(f"gait at {gait.speed:g} m/s, {len(gait.time) - 1} intervals per cycle, "
          f"body weight {model.mass * model.gravity:.0f} N")
    print(f"pelvis residual at the nodes:     max {np.abs(at_nodes).max():.2e} N / N m")
    print(f"pelvis force residual, midpoints: median {np.median(force):.1f} N, max {force.max():.1f} N")
    print(f"pelvis moment residual, midpoints: median {np.median(moment):.1f} N m, max {moment.max():.1f} N m")
    signs = np.sign(between[:, 0])
    print(f"horizontal residual changes sign in {np.mean(signs[1:] != signs[:-1]) * 100:.0f} % of consecutive intervals")
    print("joint accelerations: largest second difference against largest value (rad/s^2)")
    for j, name in enumerate(model.coordinate_names):
        if j < 3:
            continue
        second = np.abs(np.diff(gait.qdd[:, j], 2)).max()
        print(f"  {name:18s} {second:8.1f}  {np.abs(gait.qdd[:, j]).max():8.1f}")


if __name__ == "__main__":
    main()
