"""One condition of a device sweep: the gait re-predicted with a clutched ankle exoskeleton spring.

Run: ``python benchmarks/bench_device_condition.py [--nodes 50] [--speed 1.25] [--stiffness 50]
[--config examples/nuckols2020.toml]``.

The unassisted gait is predicted first (the sweep's, :func:`walkassist.gait.predict`, not timed as
part of the condition). Then the condition as ``walkassist sweep`` solves it, in this process:
building the device NLP (the prediction NLP with the spring's law in the dynamics, its lock
variables and IPOPT's functions), and the solve from the unassisted gait with the clutch window
re-solved until it agrees with the solution's gait events. Printed: each part's wall time, IPOPT's
iterations and time, the window's rounds, and a second condition on the built NLP (another
stiffness: what every further condition of a sweep costs). The body and its actuation are the
configuration's (``examples/nuckols2020_muscles.toml``: muscle-driven, metabolic objective).
Target (issue): one muscle-driven condition <= 60 s on an idle machine.
"""

import argparse
import time
from pathlib import Path

from walkassist.device.describe import build_devices
from walkassist.gait import NLPCache, predict
from walkassist.gait.problems.predict import prepare_solver, with_nodes
from walkassist.study import load_config
from walkassist.study.pipeline import predict_settings

ROOT = Path(__file__).resolve().parents[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nodes", type=int, default=50)
    parser.add_argument("--speed", type=float, default=1.25)
    parser.add_argument("--stiffness", type=float, default=50.0, help="N m/rad")
    parser.add_argument("--config", default=str(ROOT / "examples" / "nuckols2020.toml"))
    args = parser.parse_args()
    config = load_config(args.config)
    model = config.model.human_model()
    settings = with_nodes(predict_settings(config.gait), args.nodes)
    record = next(d for d in config.devices if d["name"] == config.sweep.device)
    cache = NLPCache()
    t = time.perf_counter()
    baseline = predict(model, args.speed, settings=settings, processes=1, cache=cache)
    print(f"unassisted gait at {args.speed} m/s ({args.nodes} intervals): {time.perf_counter() - t:.1f} s "
          f"(default starts, both in this process), Eq. 2 {baseline.objective:.2f} W")
    devices = build_devices(model, record, baseline, stiffness=args.stiffness)
    t = time.perf_counter()
    prepare_solver(model, args.speed, settings, cache, devices)
    build = time.perf_counter() - t
    t = time.perf_counter()
    gait = predict(model, args.speed, settings=settings, initial_guess=baseline, device=devices, cache=cache)
    solve = time.perf_counter() - t
    rounds = gait.solver.get("clutch_window_changes", [])
    print(f"condition k = {args.stiffness:g} N m/rad: build {build:.1f} s + solve {solve:.1f} s = {build + solve:.1f} s; "
          f"IPOPT {gait.solver['iterations']} it (last solve), {gait.solver['time_s']:.1f} s; "
          f"clutch window re-solves {len(rounds)} (changes {', '.join(f'{c:.1e}' for c in rounds)})")
    print(f"  Eq. 2 with the device {gait.solver['objective_with_device_W']:.2f} W "
          f"({100 * (gait.solver['objective_with_device_W'] / baseline.objective - 1):+.1f} %)")
    other = build_devices(model, record, baseline, stiffness=2 * args.stiffness)
    t = time.perf_counter()
    second = predict(model, args.speed, settings=settings, initial_guess=baseline, device=other, cache=cache)
    print(f"a further condition on the built NLP (k = {2 * args.stiffness:g} N m/rad): {time.perf_counter() - t:.1f} s, "
          f"IPOPT {second.solver['iterations']} it")


if __name__ == "__main__":
    main()
