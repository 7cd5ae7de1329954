"""How much do the predicted gait's numbers depend on the mesh? The same speed on several meshes.

Run: ``python benchmarks/check_mesh.py [--speed 1.3] [--nodes 30 40 50 60 80] [--processes 2]
[--json FILE]``.

For each mesh (intervals per half cycle) the gait is predicted as the CLI does
(:func:`walkassist.gait.predict_best` from the two normative starts, the free-pelvis fallback
and the restarts on a failed validation, the lowest NLP objective ``J`` kept; the starts' trackings are on at most 25 intervals, so every
mesh starts from the same tracked motions) and checked for the second-order sufficient
conditions. Printed per mesh: the kept start, ``J``, paper Eq. 2 (W/kg), cadence, stride length,
the vertical GRF peaks, the positive work of hip, knee and ankle against Bovi et al. (2011),
whether every realism target passes, the second-order verdict and the wall time. Differences
between meshes mix discretization error with the choice among nearby local optima (docs/gait.md,
"Strict local minima"); the kept start and ``J`` of each start tell which.
"""

import argparse
import importlib
import json
import time

from walkassist import HumanModel
from walkassist.errors import SolverError
from walkassist.gait import CollocationSettings, PredictSettings, predict_best, validate

predict_module = importlib.import_module("walkassist.gait.problems.multistart")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--speed", type=float, default=1.3, help="m/s")
    parser.add_argument("--nodes", type=int, nargs="+", default=[30, 40, 50, 60, 80],
                        help="meshes: intervals per half cycle")
    parser.add_argument("--processes", type=int, default=2, help="worker processes")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    model = HumanModel()
    print(f"walkassist mesh check: {model.height:.2f} m, {model.mass:.0f} kg, {args.speed:g} m/s, meshes {args.nodes}")
    head = (f"{'nodes':>5} {'J':>7} {'Eq.2':>6} {'cadence':>7} {'stride':>6} {'GRF1':>5} {'GRF2':>5} "
            f"{'work %':>7} {'valid':>5} {'2nd order':>10} {'wall s':>6}  kept start")
    print(head)
    figures = {}
    for nodes in args.nodes:
        settings = PredictSettings(collocation=CollocationSettings(nodes=nodes))
        start = time.perf_counter()
        try:
            gait = predict_best(model, args.speed, predict_module.DEFAULT_STARTS,
                                fallback=predict_module.FALLBACK_STARTS,
                                fallback_restarts=predict_module.FALLBACK_RESTARTS, settings=settings,
                                processes=args.processes, second_order=True)
        except SolverError as error:
            print(f"{nodes:5d} FAILED: {error}")
            figures[nodes] = {"failed": str(error)}
            continue
        wall = time.perf_counter() - start
        check = validate(gait)
        metric = {m.key: m for m in check.metrics}
        second = gait.solver["second_order"]
        row = {"J": gait.solver["objective_nlp"], "starts": gait.solver["starts"], "start": gait.solver["start"],
               "objective_W_per_kg": gait.objective_per_kg, "cadence_steps_per_min": gait.cadence,
               "stride_length_m": gait.stride_length, "validation": check.as_dict(), "second_order": second,
               "wall_s": wall}
        figures[nodes] = row
        print(f"{nodes:5d} {row['J']:7.4f} {gait.objective_per_kg:6.3f} {gait.cadence:7.1f} {gait.stride_length:6.3f} "
              f"{metric['grf_first_peak_BW'].value:5.2f} {metric['grf_second_peak_BW'].value:5.2f} "
              f"{metric['positive_power_W_per_kg'].relative_error_percent:+7.1f} "
              f"{'PASS' if check.passed else 'FAIL':>5} {'strict' if second['passed'] else 'NOT':>10} {wall:6.1f}  "
              f"{row['start']} (J of each: " + ", ".join(f"{v:.4f}" if isinstance(v, float) else str(v)
                                                     for v in row["starts"].values()) + ")", flush=True)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump({"speed_m_s": args.speed, "meshes": {str(k): v for k, v in figures.items()}}, out, indent=1)


if __name__ == "__main__":
    main()
