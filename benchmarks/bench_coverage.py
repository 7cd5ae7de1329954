"""Coverage of the users' range: predicted gait over heights x masses x speeds.

Run: ``python benchmarks/bench_coverage.py [--heights 1.5 1.7 1.9] [--masses 50 70 100]
[--speeds 0.8 1.0 1.2 1.4 1.6] [--nodes 50] [--processes 2] [--continuation | --restarts N]
[--results FILE]``.

Without ``--continuation`` every case is what a user gets from ``walkassist gait --speed V
--height H --mass M``: :func:`walkassist.gait.predict_best` from the two normative starts
(pelvis tilt tracked with the trunk upright or free; the free-pelvis start if neither
converges or the better one fails validation) in two worker processes, the lower objective
kept, and four smooth perturbations of the best if that still fails validation
(``FALLBACK_RESTARTS``); with ``--restarts N`` also from N smooth perturbations of the best
(``walkassist gait --restarts N``). With
``--continuation`` each body's speeds are solved together by
:func:`walkassist.gait.predict_speeds` (what a study with ``[gait] continuation = true`` does:
each speed from its normative starts and from the nearest solved speed, the lowest objective
kept; the wall time of a case is then that of its speed's solves). Every gait is validated by
:func:`walkassist.gait.validate` against Bovi et al. (2011) scaled to the height (Froude
speed, Hof's rules). Per case it prints convergence, wall time, cadence, stride length,
positive power and both vertical GRF peaks against the scaled reference, and the failed
targets. Each finished case is appended to ``--results`` (JSON lines) at once, so an
interrupted run resumes where it stopped (cases already in the file are not solved again).
Target: every case converges and passes every validation target.
"""

import argparse
import itertools
import json
import time
from pathlib import Path

from walkassist import HumanModel
from walkassist.errors import SolverError
from walkassist.gait import (
    CollocationSettings,
    PredictSettings,
    predict_best,
    predict_speeds,
    validate,
)
from walkassist.gait.problems.multistart import FALLBACK_RESTARTS
from walkassist.gait.problems.starts import DEFAULT_STARTS, FALLBACK_STARTS


def solve_case(case, processes, restarts=0):
    """Predict and validate one (height m, mass kg, speed m/s) case; a JSON-ready row."""
    height, mass, speed, nodes = case
    settings = PredictSettings(collocation=CollocationSettings(nodes=nodes))
    start = time.perf_counter()
    try:
        gait = predict_best(HumanModel(height=height, mass=mass), speed, DEFAULT_STARTS, fallback=FALLBACK_STARTS,
                            settings=settings, processes=processes, restarts=restarts,
                            fallback_restarts=FALLBACK_RESTARTS)
    except SolverError as error:
        return {**failed_row(case, error, time.perf_counter() - start), "restarts": restarts}
    return {**gait_row(case, gait, time.perf_counter() - start), "restarts": restarts}


def solve_body(body, processes):
    """All speeds of one (height m, mass kg) body by continuation with a second start; rows."""
    height, mass, speeds, nodes = body
    settings = PredictSettings(collocation=CollocationSettings(nodes=nodes))
    clock = {"last": time.perf_counter()}
    rows = {}

    def progress(speed, gait):
        now = time.perf_counter()
        rows[speed] = gait_row((height, mass, speed, nodes), gait, now - clock["last"], continuation=True)
        clock["last"] = now

    try:
        predict_speeds(HumanModel(height=height, mass=mass), speeds, settings=settings, continuation=True,
                       processes=processes, progress=progress)
    except SolverError as error:
        for speed in speeds:
            if speed not in rows:
                rows[speed] = failed_row((height, mass, speed, nodes), error, time.perf_counter() - clock["last"],
                                         continuation=True)
    return [rows[v] for v in speeds]


def failed_row(case, error, wall, continuation=False):
    height, mass, speed, nodes = case
    return {"height_m": height, "mass_kg": mass, "speed_m_s": speed, "nodes": nodes, "continuation": continuation,
            "converged": False, "status": error.status, "wall_s": wall}


def gait_row(case, gait, wall, continuation=False):
    height, mass, speed, nodes = case
    row = {"height_m": height, "mass_kg": mass, "speed_m_s": speed, "nodes": nodes, "continuation": continuation,
           "start": gait.solver["start"], "starts": gait.solver["starts"]}
    check = validate(gait)
    metrics = check.as_dict()["metrics"]
    row.update(
        converged=True, status=gait.solver["status"], iterations=gait.solver["iterations"],
        wall_s=wall, max_pelvis_residual=gait.max_pelvis_residual, objective_nlp=gait.solver["objective_nlp"],
        objective_W_per_kg=gait.objective_per_kg, passed=check.passed, failures=check.failures,
        **{f"{key}_{part}": metrics[key][part]
           for key in ("cadence_steps_per_min", "stride_length_m", "positive_power_W_per_kg",
                       "grf_first_peak_BW", "grf_second_peak_BW")
           for part in ("value", "reference")})
    return row


def print_row(r):
    if not r["converged"]:
        print(f"{r['height_m']:5.2f} {r['mass_kg']:5.0f} {r['speed_m_s']:5.2f}  FAILED: {r['status']}", flush=True)
        return

    def rel(key):
        value, ref = r[f"{key}_value"], r[f"{key}_reference"]
        return f"{value:7.3f} ({100 * (value - ref) / ref:+5.1f} %)"

    print(f"{r['height_m']:5.2f} {r['mass_kg']:5.0f} {r['speed_m_s']:5.2f} {r['iterations']:5d} {r['wall_s']:6.1f} "
          f"{rel('cadence_steps_per_min')} {rel('stride_length_m')} {rel('positive_power_W_per_kg')} "
          f"{r['grf_first_peak_BW_value']:5.2f} {r['grf_second_peak_BW_value']:5.2f} "
          f"{'pass' if r['passed'] else 'FAIL'}  (kept: {r['start']})", flush=True)
    for line in r["failures"]:
        print(f"{'':19}- {line}", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--heights", type=float, nargs="+", default=[1.5, 1.7, 1.9], help="m")
    parser.add_argument("--masses", type=float, nargs="+", default=[50.0, 70.0, 100.0], help="kg")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.8, 1.0, 1.2, 1.4, 1.6], help="m/s")
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--processes", type=int, default=2, help="worker processes for the starts of each case")
    parser.add_argument("--continuation", action="store_true",
                        help="solve each body's speeds together by predict_speeds (continuation + normative start)")
    parser.add_argument("--restarts", type=int, default=0,
                        help="also solve from this many perturbations of each case's best (not with --continuation)")
    parser.add_argument("--results", default="coverage.jsonl", help="JSON-lines file of finished cases")
    args = parser.parse_args()
    if args.continuation and args.restarts:
        parser.error("--restarts is for cases solved one by one, not with --continuation")

    results = Path(args.results)
    done = {}
    if results.exists():
        for line in results.read_text().splitlines():
            r = json.loads(line)
            if (r.get("nodes") == args.nodes and r.get("continuation", False) == args.continuation
                    and r.get("restarts", 0) == args.restarts):
                done[(r["height_m"], r["mass_kg"], r["speed_m_s"])] = r
    cases = [(h, m, v, args.nodes) for h, m, v in itertools.product(args.heights, args.masses, args.speeds)
             if (h, m, v) not in done]
    mode = ("continuation + normative starts per speed" if args.continuation else
            f"two normative starts per case, {args.restarts} restarts")
    print(f"walkassist coverage benchmark ({mode}): {len(cases)} cases to solve, {len(done)} already in {results}")
    print(f"{'H m':>5} {'kg':>5} {'m/s':>5} {'iter':>5} {'wall s':>6} {'cadence (err)':>18} "
          f"{'stride m (err)':>18} {'P+ W/kg (err)':>18} {'GRF1':>5} {'GRF2':>5} result")
    for r in done.values():
        print_row(r)
    start = time.perf_counter()

    def record(r, out):
        out.write(json.dumps(r) + "\n")
        out.flush()
        done[(r["height_m"], r["mass_kg"], r["speed_m_s"])] = r
        print_row(r)

    with results.open("a") as out:
        if args.continuation:
            # a body is solved as a whole (its speeds continue from each other; an unfinished body
            # is solved again whole)
            for h, m in sorted({(h, m) for h, m, _, _ in cases}):
                for r in solve_body((h, m, list(args.speeds), args.nodes), args.processes):
                    record(r, out)
        else:
            for case in cases:
                record(solve_case(case, args.processes, args.restarts), out)
    rows = list(done.values())
    converged = [r for r in rows if r["converged"]]
    passed = [r for r in converged if r["passed"]]
    print(f"\n{len(converged)}/{len(rows)} converged, {len(passed)}/{len(rows)} pass every target; "
          f"wall {time.perf_counter() - start:.0f} s for {len(cases)} new cases")
    if converged:
        times = sorted(r["wall_s"] for r in converged)
        print(f"time per case: median {times[len(times) // 2]:.1f} s, max {times[-1]:.1f} s")
        counts = {}
        for r in converged:
            for line in r["failures"]:
                name = line.split(":")[0]
                counts[name] = counts.get(name, 0) + 1
        for name, count in sorted(counts.items(), key=lambda kv: -kv[1]):
            print(f"  {count:2d} cases miss: {name}")


if __name__ == "__main__":
    main()
