"""Conditioning of the gait NLP: IPOPT's own statistics per prediction solve, and the time outside IPOPT.

Run: ``python benchmarks/bench_conditioning.py [--speeds 0.9 1.1 1.3 1.5] [--nodes 50]
[--starts normative normative_free_trunk] [--ipopt NAME=VALUE ...] [--json FILE]``.

For every speed and start, in this one process (no workers, so every time is this process's):
the normative start's tracking (:func:`walkassist.gait.problems.starts.normative_start`), the prediction NLP's
build (IPOPT's solver, once per process), the prediction solve from the tracked start, the
post-processing (:func:`predict`'s result, then :func:`walkassist.gait.validate`). IPOPT's
iteration log and timing statistics (print level 5, ``print_timing_statistics``; the numerics
are those of the default solver) are captured and parsed per solve:

- problem size: variables, equality / inequality constraints, Hessian non-zeros;
- iterations, iterations with an inertia correction (IPOPT's ``lg(rg)`` column is ``-`` when the
  KKT matrix needed none), the largest ``lg(rg)``, restoration phases (runs of iterations marked
  ``r``), the largest dual infeasibility ``inf_du``;
- IPOPT CPU in function evaluations against the rest (search directions: factorizations and
  back-solves);

and per speed the motion validation and the kinetic rows of :func:`walkassist.gait.validate`.
Then a table over the speeds and the total wall time split into inside / outside IPOPT.
Targets: at most 100 iterations, at least 90 % of them without an inertia correction, no
restoration phase.
"""

import argparse
import contextlib
import io
import json
import re
import time
from pathlib import Path

import numpy as np

from walkassist import HumanModel
from walkassist.errors import SolverError
from walkassist.gait import CollocationSettings, NLPCache, PredictSettings, validate
from walkassist.gait.problems.predict import prediction, solve_prediction
from walkassist.gait.problems.starts import normative_start

PAPER_SPEEDS = (0.9, 1.1, 1.3, 1.5)
_ITERATION = re.compile(r"^\s*(\d+)(r?)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)")
_SIZES = {
    "variables": r"Total number of variables\.*:\s*(\d+)",
    "equality": r"Total number of equality constraints\.*:\s*(\d+)",
    "inequality": r"Total number of inequality constraints\.*:\s*(\d+)",
    "hessian_nnz": r"Number of nonzeros in Lagrangian Hessian\.*:\s*(\d+)",
    "jacobian_nnz": r"Number of nonzeros in equality constraint Jacobian\.*:\s*(\d+)",
}
_TIMES = {
    "cpu_total": "OverallAlgorithm",
    "cpu_search_direction": "ComputeSearchDirection",
    "cpu_backsolve": "LinearSystemBackSolve",
    "cpu_functions": "Function Evaluations",
}


def parse_ipopt_log(text: str) -> dict:
    """Figures of a solve from its IPOPT log (print level 5 with timing statistics): of its one
    IPOPT run, or summed over its runs (a Gauss-Newton stage, then the exact one), with each run's
    figures in ``"runs"``."""
    runs = [part for part in re.split(r"(?=Number of nonzeros in equality constraint Jacobian)", text)
            if "Number of nonzeros in equality constraint Jacobian" in part]
    if len(runs) <= 1:
        return _parse_run(text)
    figures = [_parse_run(run) for run in runs]
    out = dict(figures[-1])
    for key in ("log_iterations", "inertia_corrected", "restorations", *_TIMES):
        out[key] = sum(f[key] or 0 for f in figures)
    for key in ("max_lg_rg", "max_inf_du"):
        values = [f[key] for f in figures if f[key] is not None]
        out[key] = max(values) if values else None
    out["runs"] = figures
    return out


def _parse_run(text: str) -> dict:
    """Figures of one IPOPT run from its log."""
    out = {}
    for key, pattern in _SIZES.items():
        match = re.search(pattern, text)
        out[key] = int(match.group(1)) if match else None
    iterations, corrected, regularization, restorations, inf_du = 0, 0, [], 0, []
    restoring = False
    for line in text.splitlines():
        match = _ITERATION.match(line)
        if not match:
            continue
        try:
            float(match.group(3))
        except ValueError:
            continue  # the header
        iterations += 1
        in_restoration = match.group(2) == "r"
        if in_restoration and not restoring:
            restorations += 1
        restoring = in_restoration
        inf_du.append(float(match.group(5)))
        if match.group(8) != "-":
            corrected += 1
            regularization.append(float(match.group(8)))
    out.update({"log_iterations": max(iterations - 1, 0),  # iteration 0 is the start
                "inertia_corrected": corrected, "max_lg_rg": max(regularization) if regularization else None,
                "restorations": restorations, "max_inf_du": max(inf_du) if inf_du else None})
    for key, label in _TIMES.items():
        match = re.search(re.escape(label) + r"\.*:\s*([0-9.]+)", text)
        out[key] = float(match.group(1)) if match else None
    return out


def _options(pairs) -> dict:
    options = {}
    for pair in pairs:
        name, _, value = pair.partition("=")
        for cast in (int, float):
            try:
                value = cast(value)
                break
            except ValueError:
                continue
        options[name] = value
    return options


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--speeds", type=float, nargs="+", default=list(PAPER_SPEEDS), help="m/s")
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--starts", nargs="+", default=["normative", "normative_free_trunk"],
                        help="normative starts solved at every speed")
    parser.add_argument("--ipopt", nargs="*", default=[], metavar="NAME=VALUE", help="further IPOPT options")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    parser.add_argument("--logs", help="also write every IPOPT log to this folder")
    args = parser.parse_args()
    extra = {**_options(args.ipopt), "print_timing_statistics": "yes"}
    settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes, print_level=5, extra_ipopt=extra))
    model = HumanModel()
    print(f"walkassist conditioning benchmark: nodes = {args.nodes}, starts = {args.starts}, "
          f"extra IPOPT options {_options(args.ipopt) or 'none'}")
    rows, cache = [], NLPCache()
    wall_start = time.perf_counter()
    for speed in args.speeds:
        for start in args.starts:
            row = {"speed": speed, "start": start}
            log = io.StringIO()
            t = time.perf_counter()
            with contextlib.redirect_stdout(log):  # CasADi prints IPOPT's log through Python's stdout
                try:
                    tracked = normative_start(model, speed, settings.collocation, start, cache)
                except SolverError as error:
                    tracked = error
            row["tracking_s"] = time.perf_counter() - t
            if isinstance(tracked, SolverError):
                print(f"{speed:.2f} m/s {start}: tracking failed ({tracked.status})")
                continue
            row["tracking"] = parse_ipopt_log(log.getvalue())
            _keep_log(args.logs, f"track_{speed:g}_{start}.log", log.getvalue())
            row["tracking"]["iterations"] = tracked.solver["iterations"]
            row["tracking"]["ipopt_s"] = tracked.solver["time_s"]
            t = time.perf_counter()
            problem, objective, _, _ = prediction(model, speed, settings, cache)
            problem.prepare(objective)
            row["build_s"] = time.perf_counter() - t
            log = io.StringIO()
            t = time.perf_counter()
            with contextlib.redirect_stdout(log):  # CasADi prints IPOPT's log through Python's stdout
                try:
                    gait = solve_prediction(model, speed, tracked, settings=settings, cache=cache)
                except SolverError as error:
                    gait, row["status"] = None, error.status
            row["predict_s"] = time.perf_counter() - t
            row.update(parse_ipopt_log(log.getvalue()))
            _keep_log(args.logs, f"predict_{speed:g}_{start}.log", log.getvalue())
            if gait is not None:
                row.update(status=gait.solver["status"], iterations=gait.solver["iterations"],
                           ipopt_s=gait.solver["time_s"], J=gait.solver["objective_nlp"])
                t = time.perf_counter()
                check = validate(gait)
                row["validate_s"] = time.perf_counter() - t
                row.update(objective_W_per_kg=gait.objective_per_kg, cadence=gait.cadence,
                           stride_m=gait.stride_length, passed=check.passed, kinetics_passed=check.kinetics_passed,
                           kinetics={m.key: m.value for m in check.metrics if m.group == "kinetics"})
            rows.append(row)
            _print_row(row)
    total = time.perf_counter() - wall_start
    print("\n=== summary ===")
    print(f"{'speed':>5} {'start':>20} {'iter':>5} {'corr':>5} {'%free':>6} {'rg max':>6} {'resto':>5} "
          f"{'inf_du max':>10} {'cpu f':>6} {'cpu rest':>8} {'J':>7} {'W/kg':>6} {'valid':>5}")
    for r in rows:
        free = 100.0 * (1 - r["inertia_corrected"] / max(r["log_iterations"], 1))
        functions = r["cpu_functions"] or 0.0
        print(f"{r['speed']:5.2f} {r['start']:>20} {r.get('iterations', -1):5d} {r['inertia_corrected']:5d} "
              f"{free:6.1f} {r['max_lg_rg'] if r['max_lg_rg'] is not None else '-':>6} {r['restorations']:5d} "
              f"{r['max_inf_du']:10.2e} {functions:6.2f} {(r['cpu_total'] or 0) - functions:8.2f} "
              f"{r.get('J', float('nan')):7.4f} {r.get('objective_W_per_kg', float('nan')):6.3f} "
              f"{'PASS' if r.get('passed') else 'FAIL':>5}")
    inside = sum(r.get("ipopt_s", 0.0) for r in rows)
    print(f"total wall {total:.1f} s: IPOPT {inside:.1f} s, outside {total - inside:.1f} s "
          f"(tracking {sum(r['tracking_s'] for r in rows):.1f} s, build {sum(r['build_s'] for r in rows):.1f} s, "
          f"post-processing {sum(r['predict_s'] - r.get('ipopt_s', 0.0) for r in rows):.1f} s, "
          f"validation {sum(r.get('validate_s', 0.0) for r in rows):.1f} s)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"nodes": args.nodes, "ipopt": _options(args.ipopt), "total_s": total, "rows": rows}, f,
                      indent=1, default=float)


def _keep_log(folder, name: str, text: str) -> None:
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_text(text, encoding="utf-8")


def _print_row(r: dict) -> None:
    print(f"\n=== {r['speed']:.2f} m/s from {r['start']}: {r.get('status')} ===")
    print(f"NLP: {r['variables']} variables, {r['equality']} equality and {r['inequality']} inequality "
          f"constraints, {r['hessian_nnz']} Hessian non-zeros, {r['jacobian_nnz']} equality-Jacobian non-zeros")
    print(f"iterations {r.get('iterations')}, with inertia correction {r['inertia_corrected']} "
          f"(max lg(rg) {r['max_lg_rg']}), restoration phases {r['restorations']}, max inf_du {r['max_inf_du']:.2e}")
    if "runs" in r:
        print("stages (Gauss-Newton, exact): " + "; ".join(
            f"{run['log_iterations']} iterations, {run['inertia_corrected']} corrected" for run in r["runs"]))
    functions = r["cpu_functions"] or 0.0
    print(f"IPOPT CPU {r['cpu_total']:.2f} s: function evaluations {functions:.2f} s, search directions "
          f"{r['cpu_search_direction']:.2f} s (MUMPS factorizes and solves in one call; back-solves timed apart "
          f"{r['cpu_backsolve']:.2f} s)")
    tr = r["tracking"]
    print(f"tracking start: {tr['iterations']} iterations, {tr['inertia_corrected']} with inertia correction, "
          f"{tr['restorations']} restoration phases, IPOPT {tr['ipopt_s']:.1f} s"
          + ("; stages (Gauss-Newton, exact): " + "; ".join(
              f"{run['log_iterations']} iterations, {run['inertia_corrected']} corrected" for run in tr["runs"])
             if "runs" in tr else ""))
    print(f"wall: tracking {r['tracking_s']:.1f} s, build {r['build_s']:.1f} s, "
          f"predict {r['predict_s']:.1f} s (IPOPT {r.get('ipopt_s', float('nan')):.1f} s), "
          f"validation {r.get('validate_s', float('nan')):.2f} s")
    if "J" in r:
        print(f"J {r['J']:.4f}, Eq. 2 {r['objective_W_per_kg']:.3f} W/kg, cadence {r['cadence']:.1f} steps/min, "
              f"stride {r['stride_m']:.3f} m, motion {'PASS' if r['passed'] else 'FAIL'}, kinetics "
              f"{'PASS' if r['kinetics_passed'] else 'FAIL'}: "
              + ", ".join(f"{k} {v:.3g}" for k, v in r["kinetics"].items() if v is not None and np.isfinite(v)))


if __name__ == "__main__":
    main()
