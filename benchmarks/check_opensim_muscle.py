"""Compare walkassist's muscle dynamics with OpenSim's DeGrooteFregly2016Muscle.

Runs in walkassist's environment and calls OpenSim in its separate one::

    PYTHONPATH=src python3 benchmarks/check_opensim_muscle.py --osim-python /work/osim-venv/bin/python

For the nine right-leg units of the default body (1.70 m, 70 kg; their own parameters, tendon
stiffness and pennation), with the default settings (fibre damping 0.01, time constants 15/60 ms,
activation smoothing 10):

1. **pointwise**: the force-length, force-velocity and tendon curves on grids, the Hill
   equilibrium residual at 200 seeded random states (length, velocity, activation, tendon force
   and its rate) and the activation derivative at 50 random excitation/activation pairs;
2. **isometric equilibrium**: the tendon force at fixed lengths (fibre at 0.7, 1.0, 1.3 optimal
   lengths for a tendon force 0.3) and activations 0.1, 0.5, 1: our bisection against OpenSim's
   ``equilibrateMuscles``;
3. **isometric contraction**: fixed length, an excitation pulse (0.01 -> 1 -> 0.01 over 0.3 s);
4. **isokinetic contractions**: full activation, the length changing at -0.25 and +0.25 maximal
   contraction velocities for 0.1 s.

In 3 and 4 our implicit formulation is integrated by SciPy (the tendon force rate solved from
the residual at every step) and OpenSim's explicit one by its Manager, from the same state, both
without fibre damping (OpenSim's explicit form inverts the force-velocity curve without it).
Prints the largest differences and exits non-zero if any exceeds its limit (:data:`LIMITS`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import asdict, replace

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from walkassist import HumanModel
from walkassist.model.muscles import MuscleActuation
from walkassist.model.muscles import dynamics as dyn

HERE = os.path.dirname(os.path.abspath(__file__))
SEED = 11
PULSE = ([0.0, 0.02, 0.10, 0.12, 0.30], [0.01, 1.0, 1.0, 0.01, 0.01])
#: Largest allowed differences: curves and residuals (relative to the maximal isometric force),
#: activation rate (1/s), equilibrium tendon force and simulated tendon force and activation
#: (normalized). The simulations differ by integration error (both adaptive, tolerances 1e-10).
LIMITS = {"curves": 1e-12, "residual": 1e-10, "activation_rate": 1e-9, "equilibrium": 1e-9, "simulation": 1e-7}


def length_for(p, fiber_length: float, tendon_force: float) -> float:
    """Muscle-tendon length with the fibre at ``fiber_length`` optimal lengths under ``tendon_force``."""
    along = np.sqrt((fiber_length * p.optimal_fiber_length) ** 2 - p.fiber_width ** 2)
    return float(p.tendon_slack_length * dyn.tendon_length(tendon_force, p.tendon_stiffness) + along)


def residual(p, settings, length, velocity, activation, force, rate):
    fiber = dyn.fiber_state(p, length, velocity, force, rate)
    return dyn.equilibrium_residual(p, fiber, dyn.fiber_forces(p, activation, fiber, settings.fiber_damping), force)


def simulate(p, settings, length0: float, velocity: float, excitation, a0: float, f0: float, duration: float):
    """Our implicit dynamics integrated: ``da/dt = f(e, a)``, ``df/dt`` from the residual."""

    def rhs(t, y):
        a, f = y
        e = np.interp(t, *excitation)
        length = length0 + velocity * t
        rate = brentq(lambda df: residual(p, settings, length, velocity, a, f, df), -1e4, 1e4, xtol=1e-13, rtol=1e-14)
        return [dyn.activation_rate(e, a, settings.activation_time_constant, settings.deactivation_time_constant,
                                    settings.activation_smoothing), rate]

    return solve_ivp(rhs, (0.0, duration), [a0, f0], method="LSODA", rtol=1e-10, atol=1e-12, dense_output=True,
                     max_step=1e-3)


def cases(actuation: MuscleActuation, rng) -> tuple[dict, dict]:
    """The cases for OpenSim and our own results."""
    settings = actuation.settings
    # OpenSim's explicit tendon dynamics (its time-stepping form) leave the fibre damping out of
    # the force-velocity inversion, so the simulations compare the undamped model.
    undamped = replace(settings, fiber_damping=0.0)
    to_osim, ours = {}, {}
    for p in actuation.parameters[:9]:
        n = 200
        fiber = rng.uniform(0.5, 1.5, n)
        force = rng.uniform(0.02, 1.5, n)
        inputs = {"length": [length_for(p, lf, f) for lf, f in zip(fiber, force)],
                  "velocity": (rng.uniform(-0.6, 0.6, n) * p.max_contraction_velocity).tolist(),
                  "activation": rng.uniform(0.01, 1.0, n).tolist(), "tendon_force": force.tolist(),
                  "tendon_force_rate": rng.uniform(-20.0, 20.0, n).tolist()}
        res = [float(residual(p, settings, *args)) for args in zip(*inputs.values())]
        grid_l, grid_v = np.linspace(0.2, 1.8, 161), np.linspace(-1.0, 1.0, 201)
        grid_t = np.linspace(0.99, 1.0 + 2.0 * np.log(6.0) / p.tendon_stiffness, 101)
        grid_f = np.linspace(0.0, 3.0, 101)
        curves = {"fiber_length": grid_l.tolist(), "fiber_velocity": grid_v.tolist(), "tendon_length": grid_t.tolist(),
                  "tendon_force": grid_f.tolist()}
        our_curves = {"active_force_length": dyn.active_force_length(grid_l), "passive_force_length":
                      dyn.passive_force_length(grid_l), "force_velocity": dyn.force_velocity(grid_v),
                      "tendon_force_length": dyn.tendon_force_length(grid_t, p.tendon_stiffness),
                      "tendon_length": dyn.tendon_length(grid_f, p.tendon_stiffness)}
        e, a = rng.uniform(0.01, 1.0, 50), rng.uniform(0.01, 1.0, 50)
        rates = dyn.activation_rate(e, a, settings.activation_time_constant, settings.deactivation_time_constant,
                                    settings.activation_smoothing)
        lengths = [length_for(p, lf, 0.3) for lf in (0.7, 1.0, 1.3) for _ in range(3)]
        activations = [0.1, 0.5, 1.0] * 3
        equilibria = dyn.equilibrium_tendon_force(p, np.array(lengths), 0.0, np.array(activations), settings.fiber_damping)

        sims_in, sims_out = {}, {}
        l_opt_length = length_for(p, 1.0, 0.3)
        specs = {"isometric_pulse": (l_opt_length, 0.0, PULSE, 0.01, 0.30),
                 "isokinetic_shortening": (length_for(p, 1.15, 0.5), -0.25 * p.max_contraction_velocity,
                                           ([0.0, 1.0], [1.0, 1.0]), 1.0, 0.10),
                 "isokinetic_lengthening": (length_for(p, 0.85, 0.5), 0.25 * p.max_contraction_velocity,
                                            ([0.0, 1.0], [1.0, 1.0]), 1.0, 0.10)}
        for key, (l0, v, excitation, a0, duration) in specs.items():
            f0 = float(dyn.equilibrium_tendon_force(p, l0, v, a0, 0.0))
            sims_in[key] = {"length_at_0": l0, "velocity": v, "excitation_times": excitation[0],
                            "excitation_values": excitation[1], "activation_at_0": a0, "tendon_force_at_0": f0,
                            "duration": duration}
            sims_out[key] = simulate(p, undamped, l0, v, excitation, a0, f0, duration)
        to_osim[p.name] = {"parameters": asdict(p), "pointwise": {"inputs": inputs, "curves": curves,
                           "activation_rate": {"excitation": e.tolist(), "activation": a.tolist()}},
                           "isometric_equilibrium": {"length": lengths, "activation": activations},
                           "simulations": sims_in}
        ours[p.name] = {"residual": np.array(res), "curves": our_curves, "activation_rate": rates,
                        "equilibrium": equilibria, "simulations": sims_out}
    return {"settings": asdict(settings), "muscles": to_osim}, ours


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--osim-python", required=True)
    args = parser.parse_args()
    actuation = MuscleActuation(HumanModel())
    to_osim, ours = cases(actuation, np.random.default_rng(SEED))
    with tempfile.TemporaryDirectory() as workdir:
        cases_file, results_file = os.path.join(workdir, "cases.json"), os.path.join(workdir, "results.json")
        with open(cases_file, "w", encoding="utf-8") as f:
            json.dump(to_osim, f)
        subprocess.run([args.osim_python, os.path.join(HERE, "opensim_muscle_cases.py"), cases_file, results_file],
                       check=True, capture_output=True, text=True)
        with open(results_file, encoding="utf-8") as f:
            theirs = json.load(f)
    worst = dict.fromkeys(LIMITS, 0.0)
    print(f"walkassist vs OpenSim {theirs['opensim_version']} DeGrooteFregly2016Muscle "
          "(largest absolute differences)")
    print(f"{'muscle':12s} {'curves':>9s} {'residual/Fmax':>14s} {'da/dt 1/s':>10s} {'equil. fT':>10s} "
          f"{'pulse fT':>9s} {'pulse a':>9s} {'short. fT':>10s} {'length. fT':>10s}")
    for p in actuation.parameters[:9]:
        o, t = ours[p.name], theirs["muscles"][p.name]
        curves = max(float(np.max(np.abs(o["curves"][k] - np.array(v)))) for k, v in t["pointwise"]["curves"].items())
        res = float(np.max(np.abs(o["residual"] - np.array(t["pointwise"]["equilibrium_residual"]))))
        rate = float(np.max(np.abs(o["activation_rate"] - np.array(t["pointwise"]["activation_rate"]))))
        equilibrium = float(np.max(np.abs(o["equilibrium"] - np.array(t["isometric_equilibrium"]))))
        sims = {}
        for key, sim in t["simulations"].items():
            time = np.array(sim["time"])
            mine = o["simulations"][key].sol(time)
            sims[key] = (float(np.max(np.abs(mine[1] - np.array(sim["tendon_force"])))),
                         float(np.max(np.abs(mine[0] - np.array(sim["activation"])))))
        print(f"{p.name:12s} {curves:9.1e} {res:14.1e} {rate:10.1e} {equilibrium:10.1e} {sims['isometric_pulse'][0]:9.1e} "
              f"{sims['isometric_pulse'][1]:9.1e} {sims['isokinetic_shortening'][0]:10.1e} "
              f"{sims['isokinetic_lengthening'][0]:10.1e}")
        worst["curves"] = max(worst["curves"], curves)
        worst["residual"] = max(worst["residual"], res)
        worst["activation_rate"] = max(worst["activation_rate"], rate)
        worst["equilibrium"] = max(worst["equilibrium"], equilibrium)
        worst["simulation"] = max([worst["simulation"]] + [x for pair in sims.values() for x in pair])
    failed = [k for k, v in worst.items() if v > LIMITS[k]]
    print("largest: " + ", ".join(f"{k} {v:.1e} (limit {LIMITS[k]:g})" for k, v in worst.items()))
    print("result:", "FAILED: " + ", ".join(failed) if failed else "ok")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
