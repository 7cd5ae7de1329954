"""Is the predicted gait a real optimum at full resolution? Perturbed restarts at each speed.

Run: ``python benchmarks/check_restarts.py [--nodes 50] [--speeds 0.9 1.1 1.3 1.5]
[--seeds 3 4 5 6 7 8 9 10] [--degrees 2] [--smooth] [--second-order] [--tolerance 1e-6]
[--search N] [--processes 2] [--json FILE]``.

For each speed the gait is predicted as the CLI and the study do (:func:`walkassist.gait.predict_best`
from the two normative starts, the lower NLP objective ``J`` kept; with ``--search N`` also from N
smooth perturbations of the best, ``restarts=N``, the lowest kept). Then, for every seed, every
joint angle of that gait at every node is moved by a seeded uniform ``+-degrees`` (velocities
and accelerations left as they are, so the start is not even kinematically consistent) and the
prediction is solved again from there; with ``--smooth`` the angles are moved by smooth curves
instead, velocities and accelerations with them (:func:`walkassist.gait.predict.perturbed_start`).
Printed per restart: IPOPT's status and iterations, the
change of paper Eq. 2 (the objective the issue asks to be reproduced within 1 %) and of ``J``;
with ``--second-order`` also whether the kept gait and every restart's optimum satisfy the
second-order sufficient conditions of a strict local minimum (:mod:`walkassist.gait.nlp.optimality`),
with the smallest eigenvalue of the reduced Hessian.
The test suite runs the same check on a 30-interval mesh (``tests/gait/test_gait.py``); this script is
the full-resolution figure. The restarts of a speed run in ``--processes`` workers forked after
the solver was built, so none builds it again.
"""

import argparse
import importlib
import json
import time

import numpy as np

from walkassist import HumanModel
from walkassist.core.workers import map_in_workers
from walkassist.gait import CollocationSettings, Gait, PredictSettings, predict_best

predict_module = importlib.import_module("walkassist.gait.problems.multistart")

PAPER_SPEEDS = (0.9, 1.1, 1.3, 1.5)
JOINTS = [name for name in HumanModel().coordinate_names[3:]]


def perturbed(gait: Gait, seed: int, degrees: float) -> Gait:
    """``gait`` with every joint angle at every frame moved by a seeded uniform +-``degrees``."""
    rng = np.random.default_rng(seed)
    names = list(gait.model.coordinate_names)
    columns = [names.index(n) for n in JOINTS]
    q = gait.q.copy()
    q[:, columns] += np.radians(rng.uniform(-degrees, degrees, size=(len(q), len(columns))))
    return Gait.from_motion(gait.model, gait.speed, gait.time, q, gait.qd, gait.qdd)


def second_order_text(gait: Gait) -> str:
    """``"; strict local minimum (min eig 4.6e-05 on 307)"`` or ``""`` without the check."""
    check = gait.solver.get("second_order")
    if check is None:
        return ""
    verdict = "strict local minimum" if check["passed"] else "NOT a strict local minimum"
    return f"; {verdict} (min eig {check['min_eigenvalue']:.2g} on {check['null_space_dimension']})"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--speeds", type=float, nargs="+", default=list(PAPER_SPEEDS), help="m/s")
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(3, 11)), help="perturbation seeds")
    parser.add_argument("--degrees", type=float, default=2.0, help="largest perturbation of a joint angle, deg")
    parser.add_argument("--smooth", action="store_true",
                        help="perturb by smooth curves instead (walkassist.gait.predict.perturbed_start: 3 harmonics of "
                             "the stride, exact derivatives; what predict_best(restarts=N) uses)")
    parser.add_argument("--second-order", action="store_true",
                        help="check the second-order sufficient conditions of every optimum (about 5 s each)")
    parser.add_argument("--tolerance", type=float, default=CollocationSettings().tolerance, help="IPOPT tol")
    parser.add_argument("--search", type=int, default=0,
                        help="restarts of predict_best (seeds 1..N) before the check: is the best of a local search "
                             "reproduced?")
    parser.add_argument("--processes", type=int, default=2, help="worker processes")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    model = HumanModel()
    settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes, tolerance=args.tolerance))
    print(f"walkassist restart check: {model.height:.2f} m, {model.mass:.0f} kg, nodes = {args.nodes}, "
          f"tol = {args.tolerance:g}, "
          f"perturbation +-{args.degrees:g} deg ({'smooth' if args.smooth else 'per node'}), seeds {args.seeds}, "
          f"search restarts {args.search}")
    figures = {}
    for speed in args.speeds:
        start = time.perf_counter()
        gait = predict_best(model, speed, predict_module.DEFAULT_STARTS, fallback=predict_module.FALLBACK_STARTS,
                            settings=settings, processes=args.processes, restarts=args.search,
                            second_order=args.second_order)
        perturb = predict_module.perturbed_start if args.smooth else perturbed
        jobs = [(model, speed, settings, perturb(gait, seed, args.degrees), args.second_order) for seed in args.seeds]
        outcomes = map_in_workers(predict_module.predict_or_error, jobs, args.processes)
        rows = []
        print(f"\n=== {speed:.2f} m/s: Eq. 2 {gait.objective_per_kg:.4f} W/kg, J {gait.solver['objective_nlp']:.4f} "
              f"(kept {gait.solver['start']}){second_order_text(gait)} ===")
        print(f"{'seed':>5} {'status':>28} {'iter':>5} {'Eq. 2 %':>8} {'J %':>8}")
        for seed, outcome in zip(args.seeds, outcomes):
            if isinstance(outcome, Gait):
                row = {"seed": seed, "status": outcome.solver["status"], "iterations": outcome.solver["iterations"],
                       "objective_change_percent": 100 * (outcome.objective / gait.objective - 1),
                       "J_change_percent": 100 * (outcome.solver["objective_nlp"] / gait.solver["objective_nlp"] - 1)}
                row["second_order"] = outcome.solver.get("second_order")
                print(f"{seed:5d} {row['status']:>28} {row['iterations']:5d} {row['objective_change_percent']:+8.2f} "
                      f"{row['J_change_percent']:+8.2f}{second_order_text(outcome)}")
            else:
                row = {"seed": seed, "status": outcome.status}
                print(f"{seed:5d} {outcome.status:>28}")
            rows.append(row)
        within = sum(abs(r.get("objective_change_percent", np.inf)) <= 1.0 for r in rows)
        better = sum(r.get("J_change_percent", 0.0) < -1.0 for r in rows)
        print(f"within 1 % of Eq. 2: {within} of {len(rows)}; J lower by more than 1 %: {better}; "
              f"{time.perf_counter() - start:.1f} s")
        figures[speed] = {"objective_W_per_kg": gait.objective_per_kg, "J": gait.solver["objective_nlp"],
                          "second_order": gait.solver.get("second_order"), "restarts": rows, "within_1_percent": within,
                          "J_lower_by_more_than_1_percent": better}
    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump(figures, out, indent=2)


if __name__ == "__main__":
    main()
