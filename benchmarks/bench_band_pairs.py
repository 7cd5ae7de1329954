"""Step 1 restricted to each pair of u bands: time per pair and the ranking, on the predicted gait.

Run: ``python benchmarks/bench_band_pairs.py [--gait DIR] [--nodes 50] [--speed 1.3] [--processes 2]
[--restarts 4 1]``.

Predicts the gait once (:func:`walkassist.gait.predict` on the default body, ``--nodes`` mesh
intervals), unless ``--gait`` names a saved gait folder; then runs the unrestricted step 1
(:func:`walkassist.optimize.optimize_placement`, default settings, 5 kN/m, seed 0) and
:func:`walkassist.optimize.rank_band_pairs` over all 10 band pairs for each ``--restarts`` value
(default DE settings otherwise), in this process and in ``--processes`` workers. Prints the wall
time of each ranking, the time of each pair (in its process), the ranking table, and whether the
best pair is step 1's optimum (bands and Eq. 2).
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

from walkassist import HumanModel  # noqa: E402
from walkassist.device.design_space import band_of  # noqa: E402
from walkassist.gait import CollocationSettings, Gait, PredictSettings, predict  # noqa: E402
from walkassist.optimize import band_pair_table, optimize_placement, rank_band_pairs  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gait", default=None, help="a saved gait folder (Gait.save); default: predict one")
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle of the prediction")
    parser.add_argument("--speed", type=float, default=1.3, help="m/s")
    parser.add_argument("--processes", type=int, default=2, help="worker processes of the parallel ranking")
    parser.add_argument("--restarts", type=int, nargs="+", default=[4, 1], help="global runs per pair")
    args = parser.parse_args()
    if args.gait:
        gait = Gait.load(args.gait)
        print(f"gait {args.gait}: {gait.speed:.2f} m/s, {len(gait.time)} frames, Eq. 2 {gait.objective:.3f} W")
    else:
        t = time.perf_counter()
        settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
        gait = predict(HumanModel(), args.speed, settings=settings)
        print(f"predicted gait: {args.speed:.2f} m/s, nodes {args.nodes}, {len(gait.time)} frames, "
              f"Eq. 2 {gait.objective:.3f} W, {time.perf_counter() - t:.1f} s")
    t = time.perf_counter()
    step1 = optimize_placement(gait, seed=0)
    step1_bands = sorted((int(band_of(step1.u1)), int(band_of(step1.u2))))
    print(f"unrestricted step 1 (restarts 4): {time.perf_counter() - t:.2f} s, {step1.body1}-{step1.body2} "
          f"bands {step1_bands}, Eq. 2 {step1.objective_assisted:.4f} W, reduction {step1.reduction_pct:.2f} %")
    for restarts in args.restarts:
        for processes in (1, args.processes):
            t = time.perf_counter()
            ranking = rank_band_pairs(gait, seed=0, restarts=restarts, processes=processes)
            wall = time.perf_counter() - t
            times = [e.wall_time_s for e in ranking]
            best = ranking[0]
            print(f"\nrank_band_pairs restarts={restarts} processes={processes}: {wall:.2f} s wall for 10 pairs, "
                  f"per pair {min(times):.2f}-{max(times):.2f} s (mean {sum(times) / len(times):.2f} s); best "
                  f"{'-'.join(best.stems)} ({'same bands as' if sorted(best.bands) == step1_bands else 'differs from'} "
                  f"step 1), Eq. 2 - step 1's = {best.objective_W - step1.objective_assisted:+.2e} W")
            if processes == 1:
                print(band_pair_table(ranking))


if __name__ == "__main__":
    main()
