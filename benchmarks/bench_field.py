"""walkassist's predicted gait beside the field's tools' 2D predictive walking examples, in one run.

Run: ``python benchmarks/bench_field.py --moco-example DIR --biosym-repo DIR [--speed 1.3]
[--osim-python /work/osim-venv/bin/python] [--biosym-python /work/biosym-venv/bin/python]
[--cpu-limit 1500] [--deadline HH:MM] [--workdir DIR] [--json FILE]``.

Each tool runs in a fresh child process of its own environment, one after the other (never two
solves at once), and is timed from outside: wall time, and CPU time (user + system of the child
and its threads, from ``getrusage(RUSAGE_CHILDREN)``; on a shared machine the CPU time is the
fairer figure), with the load average before and after. A child is stopped at ``--cpu-limit``
seconds of CPU (``RLIMIT_CPU``) or when ``--deadline`` (UTC) comes, and is then reported as not
finished in the time it had.

- walkassist: ``walkassist gait --speed SPEED --out DIR`` (the default path: two normative
  starts solved in two processes, the better kept, validation), IPOPT's iterations and time from
  gait.json.
- OpenSim Moco: ``moco_walking_prediction.py`` (opensim-core's example2DWalking.py): its tracking
  problem (the guess) and then its predictive problem, each in its own process.
- biosym: ``biosym_walking.py`` (the repository's examples/standing2d.yaml then
  examples/walking2d.yaml) in one process.

The problems differ (models, muscles, objective, discretization, tolerance): the ratios are what a
user of each tool waits for its own 2D predictive walking example, not the same NLP solved thrice.
The child's logs are kept in ``--workdir``.
"""

import argparse
import datetime
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def children_cpu() -> float:
    """CPU time of this process's finished children, s."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def seconds_until(deadline: str | None) -> float:
    """Seconds from now to HH:MM UTC today (infinite without a deadline)."""
    if deadline is None:
        return float("inf")
    now = datetime.datetime.now(datetime.UTC)
    hours, minutes = (int(part) for part in deadline.split(":"))
    return (now.replace(hour=hours, minute=minutes, second=0, microsecond=0) - now).total_seconds()


def run_child(name: str, command: list[str], log: Path, cpu_limit: float, deadline: str | None,
              cwd: Path | None = None) -> dict:
    """Run one tool's child process to completion or to its limit; its wall and CPU time and output.

    The child's standard output and error go to ``log``; the CPU limit is the child's
    ``RLIMIT_CPU`` (the kernel stops it there), the wall limit the time left to the deadline.
    """
    def limit_cpu():
        resource.setrlimit(resource.RLIMIT_CPU, (int(cpu_limit), int(cpu_limit) + 5))

    timeout = seconds_until(deadline)
    if timeout <= 60:
        return {"name": name, "finished": False, "why": f"not started: the deadline {deadline} UTC is near"}
    load = os.getloadavg()[0]
    print(f"\n--- {name}: {' '.join(command)} (log {log}; load average {load:.2f})", flush=True)
    wall, cpu = time.perf_counter(), children_cpu()
    with open(log, "w", encoding="utf-8") as out:
        # this process starts no threads, so preexec_fn is safe here
        child = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, cwd=cwd,
                                 preexec_fn=limit_cpu)  # noqa: PLW1509
        try:
            code = child.wait(timeout=None if timeout == float("inf") else timeout)
            why = "" if code == 0 else f"exit {code}" + (" (CPU limit)" if code in (-24, -9) else "")
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
            code, why = None, f"stopped at the deadline {deadline} UTC"
    record = {"name": name, "wall_s": time.perf_counter() - wall, "cpu_s": children_cpu() - cpu,
              "load_before": load, "load_after": os.getloadavg()[0], "exit": code, "finished": code == 0, "why": why}
    record["output"] = log.read_text(encoding="utf-8", errors="replace")
    return record


def json_lines(text: str) -> list[dict]:
    """The JSON objects printed one per line in a child's output."""
    return [json.loads(line) for line in text.splitlines() if line.startswith("{") and line.endswith("}")]


def casadi_t_proc(text: str) -> float:
    """CPU time of the last solve in CasADi's timing table (``total | t_proc ...``), s."""
    total = re.findall(r"^\s*total\s*\|\s*([\d.]+)\s*(ms|s|ks)", text, flags=re.MULTILINE)
    return float(total[-1][0]) * {"ms": 1e-3, "s": 1.0, "ks": 1e3}[total[-1][1]] if total else float("nan")


def ipopt_figures(text: str) -> list[dict]:
    """Iterations and IPOPT's own CPU times (solver and function evaluations) of every solve in a log."""
    solves = []
    for block in text.split("Number of Iterations....:")[1:]:
        figures = {"iterations": int(block.split()[0])}
        for key, label in (("ipopt_cpu_s", "Total CPU secs in IPOPT (w/o function evaluations)"),
                           ("evaluations_cpu_s", "Total CPU secs in NLP function evaluations")):
            found = re.search(re.escape(label) + r"\s*=\s*([\d.]+)", block)
            figures[key] = float(found.group(1)) if found else float("nan")
        exit_line = re.search(r"EXIT: (.*)", block)
        figures["exit"] = exit_line.group(1).strip() if exit_line else "none"
        solves.append(figures)
    return solves


def walkassist_gait(args, work: Path) -> dict:
    """``walkassist gait --speed`` in a fresh process; IPOPT's figures of the kept solve from gait.json."""
    out = work / "walkassist_gait"
    record = run_child("walkassist", [sys.executable, "-m", "walkassist.cli", "gait", "--speed", str(args.speed),
                                      "--out", str(out)], work / "walkassist.log", args.cpu_limit, args.deadline)
    if record["finished"]:
        solver = json.loads((out / "gait.json").read_text(encoding="utf-8"))["scalars"]["solver"]
        record.update({"iterations": solver.get("iterations"), "ipopt_wall_s": solver.get("time_s"),
                       "status": solver.get("status"), "start": solver.get("start")})
    return record


def moco(args, work: Path) -> list[dict]:
    """Moco's tracking (the guess) and predictive problems, each in its own process."""
    script = HERE / "moco_walking_prediction.py"
    records = []
    for stage in ("tracking", "prediction"):
        record = run_child(f"Moco {stage}", [args.osim_python, str(script), "--stage", stage, "--example-dir",
                                             str(args.moco_example.resolve()), "--out", str(work / "moco")],
                           work / f"moco_{stage}.log", args.cpu_limit, args.deadline)
        printed = json_lines(record["output"])
        if printed:
            record.update({key: printed[-1][key] for key in ("iterations", "status", "success", "objective",
                                                            "grid_points", "final_time_s")})
            record["finished"] = record["finished"] and printed[-1]["success"]
        record["ipopt_t_proc_s"] = casadi_t_proc(record["output"])
        records.append(record)
        if not record["finished"]:
            break
    return records


def biosym(args, work: Path) -> dict:
    """biosym's standing then walking examples in one process."""
    home = work / "biosym_home"
    home.mkdir(exist_ok=True)
    record = run_child("biosym", [args.biosym_python, str(HERE / "biosym_walking.py"), "--repo",
                                  str(args.biosym_repo.resolve()), "--home", str(home)],
                       work / "biosym.log", args.cpu_limit, args.deadline)
    record["stages"] = json_lines(record["output"])
    record["solves"] = ipopt_figures(record["output"])
    walking = [stage for stage in record["stages"] if stage["stage"] == "walking"]
    record["finished"] = record["finished"] and bool(walking) and walking[0]["status"] in (0, 1)
    return record


def describe(record: dict) -> str:
    """One line: wall and CPU time, and what became of the run."""
    text = f"{record['wall_s']:.1f} s wall, {record['cpu_s']:.1f} s CPU" if "wall_s" in record else ""
    if not record["finished"]:
        text += f" -- DID NOT FINISH ({record.get('why') or record.get('status', 'failed')})"
    return text


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--speed", type=float, default=1.3, help="walkassist's speed, m/s")
    parser.add_argument("--moco-example", type=Path, help="folder with Moco's example2DWalking files")
    parser.add_argument("--osim-python", default="/work/osim-venv/bin/python", help="the OpenSim environment")
    parser.add_argument("--biosym-repo", type=Path, help="copy of biosym's repository (examples/, tests/models/)")
    parser.add_argument("--biosym-python", default="/work/biosym-venv/bin/python", help="biosym's environment")
    parser.add_argument("--cpu-limit", type=float, default=1500.0, help="CPU seconds allowed to each child")
    parser.add_argument("--deadline", help="HH:MM UTC: children still running then are stopped")
    parser.add_argument("--workdir", type=Path, help="folder for the children's logs and outputs")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    work = args.workdir or Path(tempfile.mkdtemp(prefix="bench_field_"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"field benchmark {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; CPU limit {args.cpu_limit:g} s per child")
    ours = walkassist_gait(args, work)
    print(f"walkassist gait --speed {args.speed:g}: {describe(ours)}; kept {ours.get('start')}: "
          f"{ours.get('iterations')} iterations, IPOPT {ours.get('ipopt_wall_s') or float('nan'):.1f} s wall")
    results = {"walkassist": ours}
    if args.biosym_repo is not None:
        results["biosym"] = found = biosym(args, work)
        for stage, solve in zip(found["stages"], found["solves"]):
            print(f"  biosym {stage['stage']}: {stage['wall_s']:.1f} s wall ({stage['setup_s']:.1f} s setup), "
                  f"{stage['cpu_s']:.1f} s CPU, {solve['iterations']} iterations, IPOPT CPU "
                  f"{solve['ipopt_cpu_s'] + solve['evaluations_cpu_s']:.1f} s, {solve['exit']}")
        print(f"biosym (standing + walking): {describe(found)}")
    if args.moco_example is not None:
        results["moco"] = stages = moco(args, work)
        for stage in stages:
            print(f"{stage['name']}: {describe(stage)}; {stage.get('iterations')} iterations, "
                  f"{stage.get('status')}, IPOPT t_proc {stage['ipopt_t_proc_s']:.1f} s, "
                  f"{stage.get('grid_points')} grid points")
    print("\n=== ratios: tool / walkassist (wall, CPU) ===")
    ratios = {}
    if ours["finished"]:
        rows = []  # (label, the runs it sums, how many there must be)
        if "biosym" in results:
            rows.append(("biosym walking example (standing + walking)", [results["biosym"]], 1))
        if "moco" in results:
            rows.append(("Moco predictive solve alone",
                         [s for s in results["moco"] if s["name"] == "Moco prediction"], 1))
            rows.append(("Moco example (tracking + predictive)", results["moco"], 2))
        for label, parts, expected in rows:
            if not parts:
                continue
            wall, cpu = sum(p["wall_s"] for p in parts), sum(p["cpu_s"] for p in parts)
            done = len(parts) == expected and all(p["finished"] for p in parts)
            ratios[label] = {"wall": wall / ours["wall_s"], "cpu": cpu / ours["cpu_s"], "finished": done}
            print(f"{label}: {wall / ours['wall_s']:.1f} x wall, {cpu / ours['cpu_s']:.1f} x CPU"
                  + ("" if done else " (did not finish: a lower bound)"))
    print(f"load average after {os.getloadavg()[0]:.2f} (above 2 on this 2-core machine: timings under load)")
    if args.json:
        for record in [ours, results.get("biosym", {}), *results.get("moco", [])]:
            record.pop("output", None)
        Path(args.json).write_text(json.dumps({"results": results, "ratios": ratios}, indent=1, default=str) + "\n",
                                   encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
