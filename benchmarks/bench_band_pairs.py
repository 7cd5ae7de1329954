"""Step 1 (the exhaustive band-pair search) and the band-pair ranking: time, optimum, checks.

Run: ``python benchmarks/bench_band_pairs.py [--gait DIR | --synthetic SEED] [--nodes 50] [--speed 1.3]
[--processes 2] [--de] [--brute]``.

Predicts the gait once (:func:`walkassist.gait.predict` on the default body, ``--nodes`` mesh
intervals), unless ``--gait`` names a saved gait folder or ``--synthetic SEED`` asks for the
seeded synthetic gait of :mod:`walkassist.gait.data.synthetic` (81 frames, 1.3 m/s, the gait of
``tests/optimize/test_band_pairs.py`` for seed 1). One thread. Prints:

* step 1 (:func:`walkassist.optimize.optimize_placement`, defaults, 5 kN/m): wall and CPU time,
  evaluations, the optimum, and the time of its coarse stage alone (``refine=False``);
* :func:`walkassist.optimize.rank_band_pairs` in this process and in ``--processes`` workers:
  wall time, time per pair, the table, and whether the best pair's optimum is step 1's (it is
  by construction);
* ``--de``: the former search for comparison, differential evolution on the exact objective
  (four runs seeded 0-3, population 30 x 5, 100 generations, Latin-hypercube start), each run's
  best polished by Nelder-Mead on the exact objective (500 evaluations); its optimum and the
  difference to step 1 in W and percentage points;
* ``--brute``: a brute force over every band pair (``u`` every 0.025, ``v`` every 1.25 cm,
  ``d_s`` every 1/16: 9 x 9 x 9 x 9 x 33 designs per pair), then Nelder-Mead on the exact
  objective from the best grid point of each pair; per pair and overall, how far step 1's
  optimum lies below (negative) or above it.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import differential_evolution, minimize  # noqa: E402

from walkassist import HumanModel  # noqa: E402
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.gait import CollocationSettings, Gait, PredictSettings, predict  # noqa: E402
from walkassist.optimize import BatchObjective, band_pair_table, optimize_placement, rank_band_pairs  # noqa: E402
from walkassist.optimize.cells import band_bounds  # noqa: E402
from walkassist.optimize.placement import BAND_PAIRS, BOUNDS, DEFAULT_STIFFNESS_N_PER_M, VARIABLES  # noqa: E402

STIFFNESS = DEFAULT_STIFFNESS_N_PER_M
#: Brute-force grid per band pair: u1, v1, u2, v2, d_s.
BRUTE_POINTS = (9, 9, 9, 9, 33)
#: Nelder-Mead options of the polish after the differential evolution and the brute force.
POLISH = {"xatol": 1e-7, "fatol": 1e-9, "maxfev": 500}


def timed(function, *args, **kwargs):
    """``function(*args, **kwargs)``, its wall time and its CPU time (s)."""
    wall, cpu = time.perf_counter(), time.process_time()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - wall, time.process_time() - cpu


def exact(objective, x) -> float:
    return float(objective.evaluate(*x, STIFFNESS)[0])


def differential_evolution_reference(objective) -> tuple[float, np.ndarray]:
    """The former step-1 search (module notes, ``--de``): the lowest Eq. 2 (W) and its design."""
    bounds = [BOUNDS[name] for name in VARIABLES]
    best = (np.inf, None)
    for seed in range(4):
        de = differential_evolution(lambda x: objective.evaluate(*x, STIFFNESS), bounds, seed=seed, popsize=30,
                                    maxiter=100, tol=1e-10, atol=0.0, init="latinhypercube", polish=False,
                                    vectorized=True, updating="deferred")
        polish = minimize(lambda x: exact(objective, x), de.x, method="Nelder-Mead", bounds=bounds, options=POLISH)
        for value, x in ((exact(objective, de.x), de.x), (float(polish.fun), polish.x)):
            if value < best[0]:
                best = (value, x)
    return best


def brute_force(objective) -> dict:
    """Per band pair: the lowest Eq. 2 (W) of the grid (``BRUTE_POINTS``) and after Nelder-Mead from its best."""
    out = {}
    for pair in BAND_PAIRS:
        ranges = [band_bounds(pair[0]), BOUNDS["v1"], band_bounds(pair[1]), BOUNDS["v2"], BOUNDS["d_s"]]
        axes = [np.linspace(*r, n) for r, n in zip(ranges, BRUTE_POINTS)]
        designs = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")])
        values = objective.evaluate(*designs, STIFFNESS)
        k = int(np.argmin(values))
        polish = minimize(lambda x: exact(objective, x), designs[:, k], method="Nelder-Mead", bounds=ranges,
                          options=POLISH)
        out[pair] = (float(values[k]), min(float(values[k]), float(polish.fun)))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gait", default=None, help="a saved gait folder (Gait.save); default: predict one")
    parser.add_argument("--synthetic", type=int, default=None, metavar="SEED", help="the seeded synthetic gait")
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle of the prediction")
    parser.add_argument("--speed", type=float, default=1.3, help="m/s")
    parser.add_argument("--processes", type=int, default=2, help="worker processes of the parallel ranking")
    parser.add_argument("--de", action="store_true", help="also run the former differential-evolution search")
    parser.add_argument("--brute", action="store_true", help="also run the brute force over every band pair")
    args = parser.parse_args()
    if args.gait:
        gait = Gait.load(args.gait)
        label = args.gait
    elif args.synthetic is not None:
        gait = synthetic_gait(HumanModel(), args.speed, frames=81, seed=args.synthetic)
        label = f"synthetic, seed {args.synthetic}"
    else:
        settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
        gait, wall, _ = timed(predict, HumanModel(), args.speed, settings=settings)
        label = f"predicted, nodes {args.nodes}, {wall:.1f} s"
    print(f"gait ({label}): {gait.speed:.2f} m/s, {len(gait.time)} frames, Eq. 2 {gait.objective:.4f} W")

    coarse, wall, cpu = timed(optimize_placement, gait, STIFFNESS, refine=False)
    print(f"step 1 coarse stage alone: {wall:.2f} s wall, {cpu:.2f} CPU s, {coarse.evaluations} evaluations, "
          f"Eq. 2 {coarse.objective_assisted:.5f} W")
    step1, wall, cpu = timed(optimize_placement, gait, STIFFNESS)
    print(f"step 1 (resolution {step1.settings['resolution']}, {step1.settings['starts']} starts per pair): "
          f"{wall:.2f} s wall, {cpu:.2f} CPU s, {step1.evaluations} evaluations; {step1.body1} - {step1.body2}, "
          f"u1 {step1.u1:.4f}, v1 {100 * step1.v1:+.2f} cm, u2 {step1.u2:.4f}, v2 {100 * step1.v2:+.2f} cm, "
          f"d_s {step1.d_s:+.4f}: Eq. 2 {step1.objective_assisted:.5f} W, reduction {step1.reduction_pct:.3f} %")

    for processes in (1, args.processes):
        ranking, wall, _ = timed(rank_band_pairs, gait, stiffness=STIFFNESS, processes=processes)
        times = [e.wall_time_s for e in ranking]
        same = ranking[0].placement.design == step1.design and ranking[0].objective_W == step1.objective_assisted
        print(f"\nrank_band_pairs processes={processes}: {wall:.2f} s wall for 10 pairs, per pair "
              f"{min(times):.2f}-{max(times):.2f} s; best {'-'.join(ranking[0].stems)}, "
              f"{'the same design and Eq. 2 as step 1' if same else 'DIFFERS from step 1'}")
        if processes == 1:
            print(band_pair_table(ranking))

    objective = BatchObjective(gait)
    found = exact(objective, [step1.u1, step1.v1, step1.u2, step1.v2, step1.d_s])
    if args.de:
        (value, x), wall, cpu = timed(differential_evolution_reference, objective)
        print(f"\nformer search (4 DE runs + Nelder-Mead): {wall:.2f} s wall, {cpu:.2f} CPU s; u1 {x[0]:.4f}, "
              f"v1 {100 * x[1]:+.2f} cm, u2 {x[2]:.4f}, v2 {100 * x[3]:+.2f} cm, d_s {x[4]:+.4f}: Eq. 2 {value:.5f} W, "
              f"reduction {100 * (1 - value / objective.baseline):.3f} %; step 1 - it = {found - value:+.5f} W "
              f"({100 * (value - found) / objective.baseline:+.3f} pp of reduction for step 1)")
    if args.brute:
        per_pair, wall, cpu = timed(brute_force, objective)
        n = int(np.prod(BRUTE_POINTS)) * len(BAND_PAIRS)
        print(f"\nbrute force ({n} designs + Nelder-Mead per pair): {wall:.1f} s wall, {cpu:.1f} CPU s")
        print(f"{'bands':>8} {'grid W':>10} {'polished W':>11} {'step 1 W':>10} {'step 1 - best W':>16}")
        for pair, (grid, polished) in per_pair.items():
            mine = min(start.objective_W for start in step1.starts if start.bands == pair)
            print(f"{str(pair):>8} {grid:10.5f} {polished:11.5f} {mine:10.5f} {mine - polished:+16.2e}")
        best = min(polished for _, polished in per_pair.values())
        print(f"overall: brute force {best:.5f} W, step 1 {found:.5f} W, step 1 - brute force = {found - best:+.2e} W")


if __name__ == "__main__":
    main()
