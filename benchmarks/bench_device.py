"""Designs per second of the batched device objective (single thread), and optimization wall times.

Run: ``python benchmarks/bench_device.py [--gait DIR] [--frames 101] [--designs 100000] [--optimize]``.
Uses a saved gait folder if ``--gait`` is given, else the seeded synthetic Fourier-series gait of
:mod:`walkassist.gait.data.synthetic` with ``--frames`` frames. Prints designs per wall-clock second
and per CPU second of this process (one thread; the CPU figure is the per-core rate and is less
disturbed by other processes on a shared machine), best of three runs.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from walkassist import HumanModel  # noqa: E402
from walkassist.gait import Gait  # noqa: E402
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import BatchObjective, optimize_placement, optimize_stiffness  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--gait", default=None, help="a gait folder (Gait.save); default: synthetic gait")
    parser.add_argument("--frames", type=int, default=101)
    parser.add_argument("--designs", type=int, default=100_000)
    parser.add_argument("--optimize", action="store_true", help="also time step 1 and step 2")
    args = parser.parse_args()
    model = HumanModel()
    gait = Gait.load(args.gait) if args.gait else synthetic_gait(model, 1.3, frames=args.frames, seed=0)
    frames = len(gait.time)
    objective = BatchObjective(gait)
    rng = np.random.default_rng(0)
    n = args.designs
    x = rng.uniform([0, -0.05, 0, -0.05, -1], [1, 0.05, 1, 0.05, 1], size=(n, 5))
    objective(x[:1000], 5000.0)  # warm the per-body-pair caches
    for label, width in (("exact", None), ("smooth", 1e-3)):
        wall = cpu = np.inf
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            objective(x, 5000.0, width=width)
            wall = min(wall, time.perf_counter() - t0)
            cpu = min(cpu, time.process_time() - c0)
        print(f"batched objective ({label} law), {frames} frames, {n} random designs, 1 thread: "
              f"{n / wall:,.0f} designs/s wall ({wall:.3f} s), {n / cpu:,.0f} designs per CPU second")
    if args.optimize:
        t0 = time.perf_counter()
        placement = optimize_placement(gait, seed=0)
        print(f"optimize_placement: {time.perf_counter() - t0:.2f} s wall, {placement.evaluations} evaluations, "
              f"reduction {placement.reduction_pct:.2f} %")
        gaits = [gait] if args.gait else [synthetic_gait(model, s, frames=args.frames, seed=0)
                                          for s in (0.9, 1.1, 1.3, 1.5)]
        t0 = time.perf_counter()
        result = optimize_stiffness(gaits, placement)
        print(f"optimize_stiffness ({len(gaits)} gaits): {time.perf_counter() - t0:.2f} s wall, {result.evaluations} evaluations")


if __name__ == "__main__":
    main()
