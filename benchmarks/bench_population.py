"""Benchmark of a population study on Dask (not a test): wall time, tasks per second, the 1 -> 2
worker speed-up and Dask's overhead per task against a bare task in this process.

    python3 benchmarks/bench_population.py                       # 24 bodies x 4 speeds, normative gaits
    python3 benchmarks/bench_population.py --source predicted --nodes 30 --bodies 4 --speeds 1.1,1.3

For every worker count a fresh output folder is written with a LocalCluster of that many
processes; "tasks" is the wall time from the first submission to the last task written, "study"
the whole :func:`walkassist.study.population.run_population` call (cluster start, tasks,
population designs, files). The bare cost is :func:`walkassist.study.population.solve_task` run
in this process on the first ``--bare`` tasks; overhead per task = tasks wall time on one worker
/ tasks - the bare mean (and, less sensitive to other load on the machine, minus the task's own time measured on
the worker). The 10 000 x 4 projection divides the bare cost of all those tasks over
100 nodes of ``--cores-per-node`` cores and adds the overhead per task.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from walkassist.gait import normative
from walkassist.optimize import BatchObjective
from walkassist.optimize.population import (
    LocalShards,
    optimize_population_design,
    polish_design,
)
from walkassist.study.population import (
    DaskShards,
    dask_client,
    population_bodies,
    run_population,
    solve_task,
    task_tables,
)
from walkassist.study.population_config import (
    default_population_config_text,
    parse_population_config,
)


class PerGaitShards:
    """The population objective evaluated gait by gait with one BatchObjective each (the design
    step's implementation before PopulationObjective), in the shards protocol, for comparison."""

    def __init__(self, gaits):
        self.objectives = [BatchObjective(g) for g in gaits]
        self.slices = [slice(0, len(gaits))]
        self.baseline = np.array([o.baseline for o in self.objectives])

    def map(self, method, args):
        (x, sizes), = args
        k, d = x[4::2], x[5::2]
        flat = x.ndim == 1
        x = x[:, None] if flat else x
        k, d = (k[:, None], d[:, None]) if flat else (k, d)
        values = np.array([o.evaluate(x[0], x[1], x[2], x[3], d[s], k[s]) for o, s in zip(self.objectives, sizes)])
        return [values[:, 0] if flat else values.sum(axis=0)] if method == "values" else [values.sum(axis=0)]


def bench_designs(config, speeds, workers: int) -> dict:
    """Per-gait cost of the population designs (one for everyone, then the sizes) and of each
    person's polish from them, on normative gaits of the configuration's bodies: gait by gait
    (before), vectorized over gaits in this process, and on Dask workers."""
    bodies = population_bodies(config)
    gaits = [normative(config.model.human_model(b.height_m, b.mass_kg), v) for b in bodies for v in speeds]
    present = [n for n in config.sizes.names if any(b.size == n for b in bodies)]
    index = [present.index(b.size) for b in bodies for _ in speeds]
    options = {"stiffness_bounds": tuple(config.stiffness.bounds_N_per_m), "seed": config.design.seed,
               "restarts": config.design.population_restarts, "generations": config.design.generations}
    figures = {"gaits": len(gaits)}

    def search(shards, label):
        start, cpu = time.perf_counter(), time.process_time()
        general = optimize_population_design(shards, [0] * len(gaits), ["all"], **options)
        sized = optimize_population_design(shards, index, present, start=general, **options)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        figures[label] = {"search_s_per_gait": wall / len(gaits), "search_cpu_s_per_gait": cpu / len(gaits),
                          "general_W": general.mean_objective, "sizes_W": sized.mean_objective}
        print(f"  {label}: {wall / len(gaits):.4f} s per gait, {cpu / len(gaits):.4f} s of this process's CPU "
              f"(one design {general.mean_objective:.4f} W, sizes {sized.mean_objective:.4f} W)")
        return general

    def polish(shards_or_gaits, label, start):
        began, cpu = time.perf_counter(), time.process_time()
        if label == "per_gait":
            for gait in shards_or_gaits:
                polish_design(gait, start, options["stiffness_bounds"])
        else:
            vector = np.array([start.u1, start.v1, start.u2, start.v2, start.d_s, start.stiffness])
            bounds = [(0.0, 1.0), (-0.05, 0.05), (0.0, 1.0), (-0.05, 0.05), (-1.0, 1.0), options["stiffness_bounds"]]
            shards_or_gaits.map("polish", [(np.tile(vector, (s.stop - s.start, 1, 1)), bounds, 400)
                                           for s in shards_or_gaits.slices])
        wall, cpu = time.perf_counter() - began, time.process_time() - cpu
        figures[label]["polish_s_per_gait_and_design"] = wall / len(gaits)
        figures[label]["polish_cpu_s_per_gait_and_design"] = cpu / len(gaits)
        print(f"  {label}: polish {wall / len(gaits):.4f} s per gait and design, {cpu / len(gaits):.4f} s CPU")

    print(f"population designs on {len(gaits)} normative gaits:")
    general = search(PerGaitShards(gaits), "per_gait")
    polish(gaits, "per_gait", general.design("all"))
    shards = LocalShards(gaits)
    general = search(shards, "vectorized")
    polish(shards, "vectorized", general.design("all"))
    with dask_client(None, workers) as client:
        shards = DaskShards(client, gaits)
        search(shards, f"dask_{workers}_workers")
        shards.close()
        # the round trip of one objective call (one design) against the number of shard tasks in it
        design = np.array([[0.5], [0.0], [0.3], [0.0], [5000.0], [0.0]])
        figures["dask_call_s"] = {}
        for shard_gaits in (48, 12, 3):
            shards = DaskShards(client, gaits, shard_gaits=shard_gaits)
            calls = 100
            start = time.perf_counter()
            for _ in range(calls):
                shards.map("total", [(design, np.zeros(s.stop - s.start, dtype=int)) for s in shards.slices])
            figures["dask_call_s"][len(shards.slices)] = (time.perf_counter() - start) / calls
            print(f"  one objective call on the workers (one design, {len(shards.slices)} shard tasks): "
                  f"{1e3 * figures['dask_call_s'][len(shards.slices)]:.1f} ms")
            shards.close()
        counts = sorted(figures["dask_call_s"])
        slope = np.polyfit(counts, [figures["dask_call_s"][c] for c in counts], 1)[0]
        figures["dask_s_per_shard_task"] = float(slope)
        print(f"  marginal cost of one more shard task in a call: {1e3 * slope:.2f} ms")
    return figures


def config_text(source: str, bodies: int, speeds: list[float], nodes: int) -> str:
    text = default_population_config_text()
    for old, new in {'source = "predicted"': f'source = "{source}"', "count = 24": f"count = {bodies}",
                     "speeds_m_s = [0.9, 1.1, 1.3, 1.5]": f"speeds_m_s = {speeds}", "nodes = 50": f"nodes = {nodes}"}.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source", choices=("normative", "predicted"), default="normative")
    parser.add_argument("--bodies", type=int, default=24)
    parser.add_argument("--speeds", default="0.9,1.1,1.3,1.5")
    parser.add_argument("--nodes", type=int, default=50, help="collocation nodes of predicted gaits")
    parser.add_argument("--workers", default="1,2", help="worker counts to time, comma-separated")
    parser.add_argument("--bare", type=int, default=4, help="tasks solved bare in this process")
    parser.add_argument("--cores-per-node", type=int, default=32)
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    parser.add_argument("--designs-only", action="store_true",
                        help="only time the population designs per gait (before / vectorized / on Dask)")
    args = parser.parse_args()
    speeds = [float(v) for v in args.speeds.split(",")]
    config = parse_population_config(config_text(args.source, args.bodies, speeds, args.nodes))
    if args.designs_only:
        figures = bench_designs(config, speeds, max(int(w) for w in args.workers.split(",")))
        if args.json is not None:
            args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
        return
    bodies = population_bodies(config)
    n_tasks = len(bodies) * len(speeds)
    tables = task_tables(config)
    bare = []
    for body in bodies[:args.bare]:
        spec = {"height_m": body.height_m, "mass_kg": body.mass_kg, "speed_m_s": speeds[0], **tables}
        start = time.perf_counter()
        solve_task(spec)
        bare.append(time.perf_counter() - start)
    bare_mean = sum(bare) / len(bare)
    print(f"{args.source} gaits, {len(bodies)} bodies x {len(speeds)} speeds = {n_tasks} tasks"
          + (f", {args.nodes} nodes" if args.source == "predicted" else ""))
    print(f"bare task in this process: {bare_mean:.3f} s (mean of {len(bare)})")
    results = {"source": args.source, "bodies": len(bodies), "speeds_m_s": speeds, "tasks": n_tasks,
               "nodes": args.nodes, "bare_task_s": bare, "bare_task_mean_s": bare_mean, "runs": {}}
    for workers in (int(w) for w in args.workers.split(",")):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            summary = run_population(config, Path(tmp) / "out", workers=workers, quiet=True)
            study = time.perf_counter() - start
        tasks_wall = summary["timing_s"]["tasks_wall"]
        run = {"study_wall_s": study, "tasks_wall_s": tasks_wall, "tasks_per_s": n_tasks / tasks_wall,
               "designs_wall_s": summary["timing_s"]["designs_wall"], "task_mean_s": summary["timing_s"]["solve_mean"]
               + summary["timing_s"]["own_design_mean"], "status_counts": summary["status_counts"],
               "reduction_pct": summary["reduction_pct"], "loss_pp": summary["loss_pp"]}
        results["runs"][workers] = run
        print(f"{workers} worker(s): study {study:.1f} s, tasks {tasks_wall:.1f} s ({run['tasks_per_s']:.3f} tasks/s), "
              f"population designs {run['designs_wall_s']:.1f} s, task mean on the workers {run['task_mean_s']:.3f} s, "
              f"{summary['status_counts']}")
    runs = results["runs"]
    if 1 in runs:
        overhead = runs[1]["tasks_wall_s"] / n_tasks - bare_mean
        in_worker = runs[1]["tasks_wall_s"] / n_tasks - runs[1]["task_mean_s"]
        results["overhead_per_task_s"] = overhead
        results["overhead_per_task_vs_worker_time_s"] = in_worker
        print(f"Dask overhead per task (1 worker): {overhead:.3f} s against the bare task "
              f"({100 * overhead / bare_mean:.1f} %), {in_worker:.3f} s against the task's own time on the worker "
              "(scheduling, transfer, writing; insensitive to the machine's load changing between the two)")
        if 2 in runs:
            results["speedup_1_to_2"] = runs[1]["tasks_wall_s"] / runs[2]["tasks_wall_s"]
            print(f"speed-up 1 -> 2 workers: {results['speedup_1_to_2']:.2f}x")
        cores = 100 * args.cores_per_node
        projected = 10_000 * len(speeds) * (bare_mean + max(overhead, 0.0)) / cores
        results["projected_10000x4_on_100_nodes_h"] = projected / 3600
        print(f"10 000 bodies x {len(speeds)} speeds on 100 nodes x {args.cores_per_node} cores: "
              f"{projected / 3600:.2f} h of tasks (plus the population designs on the client)")
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
