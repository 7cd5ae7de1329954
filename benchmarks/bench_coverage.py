"""Coverage of the users' range: predicted gait over heights x masses x speeds (issue 6).

Run: ``python benchmarks/bench_coverage.py [--heights 1.5 1.7 1.9] [--masses 50 70 100]
[--speeds 0.8 1.0 1.2 1.4 1.6] [--nodes 50] [--processes 2] [--results FILE]``.

Every case is what a user gets from ``walkassist gait --speed V --height H --mass M``: one
:func:`walkassist.gait.predict` from the normative start (no continuation), validated by
:func:`walkassist.gait.validate` against Bovi et al. (2011) scaled to the height (Froude
speed, Hof's rules). Per case it prints convergence, wall time, cadence, stride length,
positive power and both vertical GRF peaks against the scaled reference, and the failed
targets. Each finished case is appended to ``--results`` (JSON lines) at once, so an
interrupted run resumes where it stopped (cases already in the file are not solved again).
Target (issue 6): every case converges and passes every validation target.
"""

import argparse
import itertools
import json
import multiprocessing
import signal
import time
from pathlib import Path

from walkassist import HumanModel
from walkassist.errors import SolverError
from walkassist.gait import CollocationSettings, PredictSettings, predict, validate


def solve_case(case):
    """Predict and validate one (height m, mass kg, speed m/s) case; a JSON-ready row."""
    height, mass, speed, nodes = case
    settings = PredictSettings(collocation=CollocationSettings(nodes=nodes))
    start = time.perf_counter()
    row = {"height_m": height, "mass_kg": mass, "speed_m_s": speed, "nodes": nodes}
    try:
        gait = predict(HumanModel(height=height, mass=mass), speed, settings=settings)
    except SolverError as error:
        row.update(converged=False, status=error.status, wall_s=time.perf_counter() - start)
        return row
    check = validate(gait)
    metrics = check.as_dict()["metrics"]
    row.update(
        converged=True, status=gait.solver["status"], iterations=gait.solver["iterations"],
        wall_s=time.perf_counter() - start, max_pelvis_residual=gait.max_pelvis_residual,
        objective_W_per_kg=gait.objective_per_kg, passed=check.passed, failures=check.failures,
        **{f"{key}_{part}": metrics[key][part]
           for key in ("cadence_steps_per_min", "stride_length_m", "positive_power_W_per_kg",
                       "grf_first_peak_BW", "grf_second_peak_BW")
           for part in ("value", "reference")})
    return row


def _quiet():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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
          f"{'pass' if r['passed'] else 'FAIL'}", flush=True)
    for line in r["failures"]:
        print(f"{'':19}- {line}", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--heights", type=float, nargs="+", default=[1.5, 1.7, 1.9], help="m")
    parser.add_argument("--masses", type=float, nargs="+", default=[50.0, 70.0, 100.0], help="kg")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.8, 1.0, 1.2, 1.4, 1.6], help="m/s")
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--processes", type=int, default=2, help="cases solved in parallel")
    parser.add_argument("--results", default="coverage.jsonl", help="JSON-lines file of finished cases")
    args = parser.parse_args()

    results = Path(args.results)
    done = {}
    if results.exists():
        for line in results.read_text().splitlines():
            r = json.loads(line)
            if r.get("nodes") == args.nodes:
                done[(r["height_m"], r["mass_kg"], r["speed_m_s"])] = r
    cases = [(h, m, v, args.nodes) for h, m, v in itertools.product(args.heights, args.masses, args.speeds)
             if (h, m, v) not in done]
    print(f"walkassist coverage benchmark: {len(cases)} cases to solve, {len(done)} already in {results}")
    print(f"{'H m':>5} {'kg':>5} {'m/s':>5} {'iter':>5} {'wall s':>6} {'cadence (err)':>18} "
          f"{'stride m (err)':>18} {'P+ W/kg (err)':>18} {'GRF1':>5} {'GRF2':>5} result")
    for r in done.values():
        print_row(r)
    start = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(args.processes, _quiet) as pool, results.open("a") as out:
        for r in pool.imap_unordered(solve_case, cases):
            out.write(json.dumps(r) + "\n")
            out.flush()
            done[(r["height_m"], r["mass_kg"], r["speed_m_s"])] = r
            print_row(r)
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
