"""Cost of the muscle model's CasADi function, per collocation node.

    PYTHONPATH=src python3 benchmarks/bench_muscles.py [--nodes 100]

Prints the size of :meth:`MuscleActuation.casadi_function` (SX instructions), the time to build
it, and per node the time of one evaluation, of its Jacobian, and of the Hessian of a scalar
combination of its outputs (what IPOPT's exact Hessian needs), mapped over ``--nodes`` nodes,
best of 5 repetitions.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

from walkassist import HumanModel
from walkassist.model.muscles import MuscleActuation, MuscleSettings


def best_of(fn, *args, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--nodes", type=int, default=100)
    args = parser.parse_args()
    n = args.nodes
    for metabolic in ("bhargava2004", "umberger2010"):
        actuation = MuscleActuation(HumanModel(), MuscleSettings(metabolic_model=metabolic))
        t = time.perf_counter()
        fn = actuation.casadi_function()
        build = time.perf_counter() - t
        rng = np.random.default_rng(1)
        sizes = [fn.size_in(i)[0] for i in range(fn.n_in())]
        inputs = [rng.uniform(0.1, 0.5, (s, n)) for s in sizes]
        mapped = fn.map(n)
        x = ca.vertcat(*[ca.SX.sym(f"x{i}", s) for i, s in enumerate(sizes)])
        parts = ca.vertsplit(x, list(np.cumsum([0] + sizes)))
        outputs = fn(*parts)
        weights = ca.vertcat(*[ca.SX.sym(f"w{k}", o.shape[0]) for k, o in enumerate(outputs)])
        scalar = ca.dot(weights, ca.vertcat(*outputs))
        jac = ca.Function("muscles_jacobian", [x], [ca.jacobian(ca.vertcat(*outputs), x)]).map(n)
        hess = ca.Function("muscles_hessian", [x, weights], [ca.hessian(scalar, x)[0]]).map(n)
        xs = np.vstack(inputs)
        ws = rng.uniform(-1, 1, (weights.shape[0], n))
        print(f"{metabolic}: {fn.n_instructions()} SX instructions, built in {build:.2f} s; per node: "
              f"evaluation {best_of(mapped, *inputs) / n * 1e6:.1f} us, Jacobian {best_of(jac, xs) / n * 1e6:.1f} us, "
              f"Hessian {best_of(hess, xs, ws) / n * 1e6:.1f} us (over {n} nodes)")


if __name__ == "__main__":
    main()
