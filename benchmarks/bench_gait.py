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

``--further V2``: instead, the path of ``walkassist gait --speed V`` (``predict`` with its two starts in
``--processes`` workers, then ``validate``) at the first of ``--speeds``, then at ``V2`` in the same
process with the same :class:`~walkassist.gait.nlp.cache.NLPCache` (the NLPs built for the first
speed reused: speed and prior curves are parameters). Prints, for each, wall time, the CPU time of
this process and of its workers (``os.times``) and the kept solve's IPOPT
iterations and time; the time to import walkassist's solver first. Then the further speed in one
solve from the first speed's gait (``predict(..., initial_guess=gait)``, continuation, as
``predict_speeds(..., continuation=True)`` does). Target: the further speed at most 2 s wall on
the idle 2-core machine.
"""

import argparse
import json
import os
import time

_IMPORT_START = time.perf_counter()
from walkassist import HumanModel  # noqa: E402  (timed: the import is part of a fresh process's cost)
from walkassist.errors import SolverError
from walkassist.gait import (  # noqa: E402
    CollocationSettings,
    PredictSettings,
    predict,
    predict_speeds,
    validate,
)
from walkassist.gait.nlp.cache import NLPCache  # noqa: E402

_IMPORT_S = time.perf_counter() - _IMPORT_START

PAPER_SPEEDS = (0.9, 1.1, 1.3, 1.5)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--speeds", type=float, nargs="+", default=list(PAPER_SPEEDS), help="m/s")
    parser.add_argument("--continuation", action="store_true", help="also start from the nearest solved speed")
    parser.add_argument("--processes", type=int, default=2, help="worker processes")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    parser.add_argument("--further", type=float, metavar="V2",
                        help="time the gait command's path at the first speed, then at V2 in the same process")
    args = parser.parse_args()
    model = HumanModel()
    settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
    if args.further is not None:
        further_speed(model, settings, args.speeds[0], args.further, args.processes, args.json)
        return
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


def further_speed(model, settings, first: float, further: float, processes: int, json_path: str | None) -> None:
    """The gait command's path at ``first``, then at ``further`` with the same NLP cache (``--further``)."""
    print(f"walkassist gait benchmark, one process: {model.height:.2f} m, {model.mass:.0f} kg, "
          f"nodes = {settings.collocation.nodes}, processes = {processes}; importing walkassist.gait took "
          f"{_IMPORT_S:.2f} s wall; load average {os.getloadavg()[0]:.2f}")
    cache = NLPCache()
    rows = {}
    for label, speed in (("first", first), ("further", further)):
        before, start = os.times(), time.perf_counter()
        gait = predict(model, speed, settings=settings, processes=processes, cache=cache)
        check = validate(gait)
        if label == "first":
            first_gait = gait
        wall, after = time.perf_counter() - start, os.times()
        cpu = (after.user - before.user) + (after.system - before.system)
        workers = (after.children_user - before.children_user) + (after.children_system - before.children_system)
        rows[label] = {"speed_m_s": speed, "wall_s": wall, "cpu_s": cpu, "workers_cpu_s": workers,
                       "kept_start": gait.solver["start"], "iterations": gait.solver["iterations"],
                       "ipopt_s": gait.solver["time_s"], "objective_nlp": gait.solver["objective_nlp"],
                       "validation_passed": check.passed}
        print(f"{label} speed {speed:.2f} m/s: {wall:.2f} s wall, CPU {cpu:.2f} s here + {workers:.2f} s in workers; "
              f"kept {gait.solver['start']} ({gait.solver['iterations']} iterations, IPOPT "
              f"{gait.solver['time_s']:.2f} s), J {gait.solver['objective_nlp']:.6f}, validation "
              f"{'passed' if check.passed else 'FAILED'}", flush=True)
    before, start = os.times(), time.perf_counter()
    gait = predict(model, further, settings=settings, initial_guess=first_gait, cache=cache)
    wall, after = time.perf_counter() - start, os.times()
    rows["further_from_first"] = {"speed_m_s": further, "wall_s": wall,
                                  "cpu_s": (after.user - before.user) + (after.system - before.system),
                                  "iterations": gait.solver["iterations"], "ipopt_s": gait.solver["time_s"],
                                  "objective_nlp": gait.solver["objective_nlp"],
                                  "validation_passed": validate(gait).passed}
    print(f"further speed {further:.2f} m/s in one solve from the first speed's gait (continuation): {wall:.2f} s "
          f"wall ({gait.solver['iterations']} iterations), J {gait.solver['objective_nlp']:.6f}")
    print(f"target: the further speed at most 2 s wall idle; measured {rows['further']['wall_s']:.2f} s "
          f"with the default starts, {wall:.2f} s in one solve from the first speed's gait "
          f"(load average {os.getloadavg()[0]:.2f})")
    if json_path:
        with open(json_path, "w", encoding="utf-8") as f:
            json.dump({"import_s": _IMPORT_S, "processes": processes, **rows}, f, indent=1)


if __name__ == "__main__":
    main()
