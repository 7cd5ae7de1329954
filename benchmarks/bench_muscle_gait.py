"""One muscle-driven gait prediction at 50 nodes, timed, beside OpenSim Moco's 2D metabolic walking example.

Run: ``python benchmarks/bench_muscle_gait.py [--speed 1.3] [--nodes 50] [--processes 2]
[--moco-example DIR --osim-python /work/osim-venv/bin/python] [--json FILE]``.

walkassist: ``walkassist.gait.predict(HumanModel(actuation="muscles"), speed,
settings=PredictSettings.for_muscles())`` in this fresh process, the default path of ``walkassist
gait --actuation muscles``: the two normative starts (torque-driven trackings of Bovi's angles,
muscle states by static optimization) solved in ``--processes`` workers while this process builds
the muscle-driven NLP, the lower objective kept. Printed: the wall and CPU time of the whole call
(NLP build, trackings, solves), IPOPT's iterations and time of every start, the cost of transport
and the validation against Bovi et al. (2011). Target: at most 60 s on this 2-core machine when
idle.

With ``--moco-example`` (a folder with opensim-core's ``OpenSim/Examples/Moco/example2DWalking``
files) the same run then times ``benchmarks/moco_walking_metabolics.py`` in the OpenSim
environment (a separate process: OpenSim and this CasADi never share one) and prints the ratios
of the wall and of the CPU times (user + system of the process and its threads, from
``getrusage``; on a shared machine the CPU ratio is the fairer one) and Moco's IPOPT ``t_proc``.
Moco's problem is not ours (a tracking problem with rigid tendons and Hermite-Simpson on its own
2D model, tolerance 1e-4, from the reference motion): the ratio is what a user of either waits for
one muscle-driven metabolic gait at 50 mesh intervals.
"""

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

from walkassist import HumanModel
from walkassist.gait import CollocationSettings, PredictSettings, predict, validate


def cpu_seconds() -> float:
    """CPU time of this process and its finished children, s."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_moco(osim_python: str, example_dir: Path) -> dict:
    """Moco's example in the OpenSim environment: its JSON line, IPOPT's t_proc and the child's CPU time.

    Raises ``RuntimeError`` with the end of the child's output if it fails.
    """
    script = Path(__file__).resolve().with_name("moco_walking_metabolics.py")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run([osim_python, str(script), "--example-dir", str(example_dir)],
                          cwd=example_dir, capture_output=True, text=True, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"Moco's example failed (exit {done.returncode}): {(done.stdout + done.stderr)[-2000:]}")
    moco = json.loads(done.stdout.strip().splitlines()[-1])
    moco["child_cpu_s"] = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    # CasADi's timing table, printed by Moco after the solve: "total  |  655.02 s (...)  1.61ks (...)"
    total = re.findall(r"^\s*total\s*\|\s*([\d.]+)\s*(ms|s|ks)", done.stdout, flags=re.MULTILINE)
    scale = {"ms": 1e-3, "s": 1.0, "ks": 1e3}
    moco["ipopt_t_proc_s"] = float(total[-1][0]) * scale[total[-1][1]] if total else float("nan")
    return moco


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--speed", type=float, default=1.3, help="m/s")
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--processes", type=int, default=2, help="worker processes of the starts")
    parser.add_argument("--moco-example", type=Path, help="folder with Moco's example2DWalking files")
    parser.add_argument("--osim-python", default="/work/osim-venv/bin/python", help="the OpenSim environment")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"walkassist muscle-driven gait benchmark: 1.70 m, 70 kg, {args.speed:g} m/s, nodes = {args.nodes}, "
          f"processes = {args.processes}; load average before {load[0]:.2f}")
    settings = PredictSettings.for_muscles(collocation=CollocationSettings(nodes=args.nodes))
    wall, cpu = time.perf_counter(), cpu_seconds()
    gait = predict(HumanModel(actuation="muscles"), args.speed, settings=settings, processes=args.processes)
    wall, cpu = time.perf_counter() - wall, cpu_seconds() - cpu
    check = validate(gait)
    record = {"wall_s": wall, "cpu_s": cpu, "start": gait.solver["start"], "starts": gait.solver["starts"],
              "iterations": gait.solver["iterations"], "ipopt_s": gait.solver["time_s"],
              "cost_of_transport_J_per_kg_m": gait.cost_of_transport,
              "net_cost_of_transport_J_per_kg_m": gait.net_cost_of_transport, "stance_fraction": gait.stance_fraction,
              "validation_passed": check.passed, "kinetics_failures": check.kinetics_failures,
              "load_average_before": load[0]}
    print(f"walkassist: {wall:.1f} s wall, {cpu:.1f} s CPU (this process and its workers); kept {record['start']}: "
          f"{record['iterations']} IPOPT iterations in {record['ipopt_s']:.1f} s; every start's J: {record['starts']}")
    print(f"  cost of transport {gait.cost_of_transport:.3f} J/(kg m) (net {gait.net_cost_of_transport:.3f}), "
          f"stance {100 * gait.stance_fraction:.1f} %, validation {'passed' if check.passed else 'FAILED'}; "
          f"kinetics misses: {'; '.join(check.kinetics_failures) or 'none'}")
    if args.moco_example is not None:
        record["moco"] = run_moco(args.osim_python, args.moco_example.resolve())
        moco = record["moco"]
        record["moco_wall_ratio"] = moco["wall_s"] / wall
        record["moco_cpu_ratio"] = moco["cpu_s"] / cpu
        print(f"OpenSim Moco example2DWalkingMetabolics: {moco['wall_s']:.1f} s wall, {moco['cpu_s']:.1f} s CPU "
              f"(IPOPT t_proc {moco['ipopt_t_proc_s']:.1f} s), {moco['iterations']} iterations, {moco['status']}, "
              f"cost of transport {moco['cost_of_transport_J_per_kg_m']:.3f} J/(kg m)")
        print(f"  Moco / walkassist: wall {record['moco_wall_ratio']:.1f}, CPU {record['moco_cpu_ratio']:.1f}")
    print(f"load average after {os.getloadavg()[0]:.2f} (above 2 on this 2-core machine: timings under load)")
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=2, default=str) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
