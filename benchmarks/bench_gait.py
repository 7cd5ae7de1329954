"""Predicted gaits at the paper's four speeds at full resolution.

Run: ``python benchmarks/bench_gait.py [--nodes 50] [--speeds 0.9 1.1 1.3 1.5] [--continuation]
[--processes 2] [--json FILE]``.

The speeds are solved by :func:`walkassist.gait.predict_speeds`, as the study does: every speed
from its two normative starts (pelvis tilt tracked, trunk upright or free; the free-pelvis start if
neither converges), all (speed, start) solves in
``--processes`` worker processes, the lower objective kept per speed; with ``--continuation``
also from the nearest speed already solved (nearest to 1.3 m/s first, outwards), speed after
speed. For each speed it prints the kept start and every start's NLP objective ``J``, IPOPT's
status, iterations and time of the kept solve, the exact paper Eq. 2 objective (W, W/kg), the
regularization's share of ``J``, the largest pelvis residual and every metric of
:func:`walkassist.gait.validate` against Bovi et al. (2011); then the total wall time and the
CPU time of all solves. Targets: one speed < 30 s, all four < 2 min, every
validation metric passed. If no start of a speed converges its status is printed.
"""

import argparse
import json
import time

from walkassist import HumanModel
from walkassist.errors import SolverError
from walkassist.gait import (
    CollocationSettings,
    PredictSettings,
    predict_speeds,
    validate,
)

PAPER_SPEEDS = (0.9, 1.1, 1.3, 1.5)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--speeds", type=float, nargs="+", default=list(PAPER_SPEEDS), help="m/s")
    parser.add_argument("--continuation", action="store_true", help="also start from the nearest solved speed")
    parser.add_argument("--processes", type=int, default=2, help="worker processes")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    model = HumanModel()
    settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
    print(f"walkassist gait benchmark: {model.height:.2f} m, {model.mass:.0f} kg, nodes = {args.nodes}, "
          f"continuation = {args.continuation}, processes = {args.processes}")
    rows = {}

    def progress(speed, gait):
        check = validate(gait)
        r = rows[speed] = {
            "status": gait.solver["status"], "iterations": gait.solver["iterations"],
            "ipopt_s": gait.solver["time_s"], "start": gait.solver["start"], "starts": gait.solver["starts"],
            "objective_W": gait.objective, "objective_W_per_kg": gait.objective_per_kg,
            "regularization_share": gait.solver["regularization_share"],
            "max_pelvis_residual": gait.max_pelvis_residual,
            "stride_time_s": gait.stride_time, "stance_fraction": gait.stance_fraction,
            "validation": check.as_dict(),
        }
        print(f"\n=== {speed:.2f} m/s: kept {r['start']} ===")
        print("J of each start: " + ", ".join(f"{k}: {v:.4f}" if isinstance(v, float) else f"{k}: {v}"
                                             for k, v in r["starts"].items()))
        print(f"status {r['status']}, {r['iterations']} iterations, IPOPT {r['ipopt_s']:.1f} s (kept solve)")
        print(f"objective (Eq. 2) {gait.objective:.2f} W = {gait.objective_per_kg:.3f} W/kg, "
              f"regularization share {r['regularization_share']:.1%}, "
              f"max pelvis residual {gait.max_pelvis_residual:.2e} N / N m")
        print(check.table(), flush=True)

    start, cpu = time.perf_counter(), time.process_time()
    try:
        predict_speeds(model, args.speeds, settings=settings, continuation=args.continuation,
                       processes=args.processes, progress=progress)
    except SolverError as error:
        print(f"\n=== FAILED: {error} ===")
    total = time.perf_counter() - start
    print("\n=== summary ===")
    print(f"{'speed':>6} {'status':>16} {'iter':>5} {'W/kg':>6} {'reg %':>6} {'residual':>9} {'valid':>6}  kept start")
    for speed in args.speeds:
        r = rows.get(speed)
        if r is None:
            print(f"{speed:6.2f} {'not solved':>16}")
            continue
        print(f"{speed:6.2f} {r['status']:>16} {r['iterations']:5d} {r['objective_W_per_kg']:6.3f} "
              f"{100 * r['regularization_share']:6.1f} {r['max_pelvis_residual']:9.1e} "
              f"{'PASS' if r['validation']['passed'] else 'FAIL':>6}  {r['start']}")
    print(f"total wall {total:.1f} s for {len(rows)} speeds (target < 120 s), "
          f"{total / max(len(rows), 1):.1f} s per speed (target < 30 s); "
          f"this process's CPU {time.process_time() - cpu:.1f} s (workers not counted)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"nodes": args.nodes, "continuation": args.continuation, "total_s": total,
                       "speeds": {str(k): v for k, v in rows.items()}}, f, indent=1)


if __name__ == "__main__":
    main()
