"""Speed and accuracy of the step-1 design landscape (:func:`walkassist.optimize.placement_landscape`).

Run: ``python benchmarks/bench_landscape.py [--gait DIR] [--resolution 40] [--cells 35] [--compare]``.
Uses a saved gait folder if ``--gait`` is given, else the seeded synthetic Fourier-series gait of
:mod:`walkassist.gait.data.synthetic`. One thread. Prints the wall and CPU time, evaluations per CPU
second and the best design; ``--cells N`` compares the maximum of N random cells and of the best
cell with a brute force (a grid of 5 x 5 points of (u1, u2) in the cell, edges included, times
21 x 21 x 41 of (v1, v2, d_s), then Nelder-Mead on the exact objective from five of its best 200
points and from the landscape's point);
``--compare`` runs :func:`walkassist.optimize.optimize_placement` and prints how far the best
design lies from its optimum (in grid steps, and in percentage points of reduction); at step 1's
resolution (the default, 20) also the time of the landscape read off step 1's coarse stage
(:func:`walkassist.optimize.landscape.landscape_of_placement`, as the study makes it) and whether it
equals the landscape computed alone, bit for bit.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from walkassist import HumanModel  # noqa: E402
from walkassist.device.design_space import V_RANGE  # noqa: E402
from walkassist.gait import Gait  # noqa: E402
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import BatchObjective, optimize_placement, placement_landscape  # noqa: E402
from walkassist.optimize.landscape import DEFAULT_RESOLUTION, landscape_of_placement  # noqa: E402

#: Brute-force grid per cell: u1, u2 within the cell (edges included), v1, v2, d_s over their bounds.
BRUTE_POINTS = (5, 5, 21, 21, 41)


def brute_force_best(objective, cell_low, cell_high, stiffness, start):
    """Lowest Eq. 2 (W) of the designs with (u1, u2) in the cell: a grid, then Nelder-Mead from five
    of its best 200 points and from ``start`` (normalized to the cell and the bounds)."""
    low = np.array([*cell_low, V_RANGE[0], V_RANGE[0], -1.0])
    size = np.array([*cell_high, V_RANGE[1], V_RANGE[1], 1.0]) - low

    def f(z):
        u1, u2, v1, v2, d_s = (low + np.atleast_2d(z) * size).T
        return objective.evaluate(u1, v1, u2, v2, d_s, stiffness)

    axes = [np.linspace(0.0, 1.0, n) for n in BRUTE_POINTS]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 5)
    values = f(grid)
    best = float(values.min())
    for x0 in [grid[k] for k in np.argsort(values)[:200:40]] + [np.clip(start, 0.0, 1.0)]:
        res = minimize(lambda z: float(f(z)[0]), x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * 5,
                       options={"xatol": 1e-6, "fatol": 1e-9, "maxfev": 2500})
        best = min(best, float(res.fun))
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--gait", default=None, help="a gait folder (Gait.save); default: synthetic gait")
    parser.add_argument("--resolution", type=int, default=DEFAULT_RESOLUTION)
    parser.add_argument("--stiffness", type=float, default=5000.0, help="N/m")
    parser.add_argument("--cells", type=int, default=0, help="random cells to check against a brute force")
    parser.add_argument("--compare", action="store_true", help="also run optimize_placement")
    args = parser.parse_args()
    gait = Gait.load(args.gait) if args.gait else synthetic_gait(HumanModel(), 1.3, seed=0)
    wall, cpu = time.perf_counter(), time.process_time()
    landscape = placement_landscape(gait, args.stiffness, resolution=args.resolution)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    best = landscape.best
    print(f"placement_landscape, resolution {args.resolution}, {len(gait.time)} frames, 1 thread: {wall:.2f} s wall, "
          f"{cpu:.2f} CPU s, {landscape.evaluations} evaluations, {landscape.evaluations / cpu:,.0f} per CPU second")
    print(f"best design: u1 {best['u1']:.3f}, v1 {100 * best['v1']:+.2f} cm, u2 {best['u2']:.3f}, "
          f"v2 {100 * best['v2']:+.2f} cm, d_s {best['d_s']:+.3f}: {best['reduction_pct']:.3f} %")
    if args.cells:
        objective = BatchObjective(gait)
        edges = landscape.edges
        rows, cols = np.nonzero(np.isfinite(landscape.d_s))
        pick = np.random.default_rng(5).choice(len(rows), args.cells, replace=False)
        cells = [(rows[k], cols[k]) for k in pick]
        cells.append(np.unravel_index(int(np.nanargmax(landscape.reduction_pct)), landscape.reduction_pct.shape))
        misses = []
        for i, j in cells:
            cell_low = (edges[i], edges[j])
            cell_high = (edges[i + 1] - 1e-9, edges[j + 1] - 1e-9)  # inside the bands, as the landscape
            start = np.array([(landscape.u1[i, j] - edges[i]) / (cell_high[0] - edges[i]),
                              (landscape.u2[i, j] - edges[j]) / (cell_high[1] - edges[j]),
                              (landscape.v1[i, j] - V_RANGE[0]) / (V_RANGE[1] - V_RANGE[0]),
                              (landscape.v2[i, j] - V_RANGE[0]) / (V_RANGE[1] - V_RANGE[0]),
                              (landscape.d_s[i, j] + 1.0) / 2.0])
            reference = min(brute_force_best(objective, cell_low, cell_high, args.stiffness, start),
                            landscape.objective_W[i, j])
            misses.append(100.0 * (landscape.objective_W[i, j] - reference) / objective.baseline)
        print(f"cell maximum vs brute force on {len(cells)} cells: largest miss {max(misses):.3f} pp, "
              f"mean {np.mean(misses):.4f} pp")
    if args.compare:
        t0 = time.perf_counter()
        result = optimize_placement(gait, args.stiffness)
        (u1, v1), (u2, v2) = sorted([(result.u1, result.v1), (result.u2, result.v2)])
        step = 1.0 / args.resolution
        print(f"optimize_placement ({time.perf_counter() - t0:.1f} s): u1 {u1:.3f}, v1 {100 * v1:+.2f} cm, "
              f"u2 {u2:.3f}, v2 {100 * v2:+.2f} cm, d_s {result.d_s:+.3f}: {result.reduction_pct:.3f} %; "
              f"the landscape's best {abs(best['u1'] - u1) / step:.2f} and {abs(best['u2'] - u2) / step:.2f} grid "
              f"steps away, {best['reduction_pct'] - result.reduction_pct:+.3f} pp")
        if args.resolution == result.settings["resolution"]:
            t0 = time.perf_counter()
            reused = landscape_of_placement(result)
            same = all(np.array_equal(getattr(reused, name), getattr(landscape, name), equal_nan=True)
                       for name in ("u1", "v1", "u2", "v2", "d_s", "objective_W", "reduction_pct"))
            print(f"landscape_of_placement (step 1's coarse stage, as the study makes it): "
                  f"{time.perf_counter() - t0:.3f} s wall, no evaluation; equal to placement_landscape bit for bit: "
                  f"{same}")


if __name__ == "__main__":
    main()
