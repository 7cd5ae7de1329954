"""biosym's 2D predictive walking example, timed (run in biosym's own environment).

biosym (PyPI ``biosym``, biomac-group/biosym; models built with SymPy, derivatives by JAX, IPOPT
through cyipopt) ships its walking example as two YAML files in its repository's ``examples/``
(they are not in the PyPI package, nor are the models under ``tests/models/``):
``standing2d.yaml`` solves one node of standing, and ``walking2d.yaml`` starts from that posture
and predicts walking at 1.3 m/s on 50 nodes (backward Euler) with the ``gait2d`` model (the
7-segment 2D model of Ackermann & van den Bogert with 16 Hill muscles, constant moment arms and
compliant tendons, and a smooth ground-contact model), minimizing effort (cubed, weight 1e3) and
jerk (2e-2) under left/right symmetry, duration in [0.4, 0.7] s, IPOPT tolerance 1e-3. This is
what ``examples/gait2d.py`` of the repository runs, without the plots.

The repository's examples were written for biosym 0.1.5; biosym 0.1.12 (the PyPI release) refuses
them twice: it rejects the weight ``"1/BW"`` ("Weight '1/BW' is deprecated and no longer supported:
constraints that need body-weight normalization (e.g. 'dynamics') now apply it internally in
Newtons ... Use a plain weight of 1.0 instead.") and has no constraint classes ``ground_contact`` and
``actuators`` ("Constraint class 'ground_contact' not found."): its ``dynamics`` constraint now runs
the contact and actuator models and holds their constraints (``biosym/constraints/dynamics.py``,
``calc_forces`` and ``get_n_constraints``). The script runs copies of the two files ported so: the
``"1/BW"`` weights 1.0, the two constraints left out; nothing else changed.

Never import this module where walkassist's CasADi is imported (each tool in its own environment).

Usage::

    /work/biosym-venv/bin/python benchmarks/biosym_walking.py --repo DIR [--home DIR]

with DIR a copy of the repository (its ``examples/`` and ``tests/models/``; the YAML files name
the models relative to it, so the script runs there). The examples write their solutions to
``~/.biosym/``: ``--home`` points ``~`` elsewhere. Prints one JSON line per stage, the last
``{"stage": "walking", "wall_s": ..., "cpu_s": ..., "setup_s": ..., "solve_s": ..., "status": ...}``;
CPU time is this process's user + system time over all its threads (JAX's included).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time


def cpu_seconds() -> float:
    """User + system CPU time of this process (all threads), s."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def run_stage(name: str, yaml_path: str, force_rebuild: bool) -> dict:
    """Build (load the model, set the NLP up) and solve one of the example's problems."""
    from biosym.ocp import collocation  # in biosym's environment only

    wall, cpu = time.perf_counter(), cpu_seconds()
    ocp = collocation.Collocation(yaml_path, force_rebuild=force_rebuild)
    setup_wall = time.perf_counter() - wall
    solution = ocp.solve(visualize=False)
    info = solution.info
    return {"stage": name, "wall_s": time.perf_counter() - wall, "cpu_s": cpu_seconds() - cpu,
            "setup_s": setup_wall, "solve_s": float(info.get("wall_time_solve", float("nan"))),
            "status": int(info.get("status", -99)), "status_msg": str(info.get("status_msg", b""), "utf-8")
            if isinstance(info.get("status_msg"), bytes) else str(info.get("status_msg")),
            "objective": float(info.get("obj_val", float("nan")))}


def current_yaml(example: str, folder: str) -> str:
    """A copy of the example's YAML in ``folder`` ported to biosym 0.1.12 (see the module docstring)."""
    import yaml  # in biosym's environment (one of biosym's dependencies)

    with open(example, encoding="utf-8") as source:
        config = yaml.safe_load(source)
    kept = []
    for constraint in config["collocation"]["constraints"]:
        if constraint["name"] in ("ground_contact", "actuators"):
            continue
        if constraint.get("weight") == "1/BW":
            constraint["weight"] = 1.0
        kept.append(constraint)
    config["collocation"]["constraints"] = kept
    copy = os.path.join(folder, os.path.basename(example))
    with open(copy, "w", encoding="utf-8") as target:
        yaml.safe_dump(config, target)
    return copy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repo", required=True, help="copy of biosym's repository (examples/, tests/models/)")
    parser.add_argument("--home", help="folder that stands for ~ (the examples write ~/.biosym/*.pkl)")
    args = parser.parse_args()
    if args.home:
        os.environ["HOME"] = os.path.abspath(args.home)
    os.chdir(args.repo)
    # the first load builds the model's functions from the SymPy source; the walking stage reuses them
    with tempfile.TemporaryDirectory() as folder:
        for name, force in (("standing", True), ("walking", False)):
            example = current_yaml(os.path.join("examples", f"{name}2d.yaml"), folder)
            print(json.dumps(run_stage(name, example, force)), flush=True)


if __name__ == "__main__":
    main()
