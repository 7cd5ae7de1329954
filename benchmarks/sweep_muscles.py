"""The muscles behind a muscle-driven sweep's metabolic predictions, per condition.

Run on the folder of a muscle-driven sweep (``walkassist sweep --config
examples/nuckols2020_muscles.toml --out DIR``): ``python benchmarks/sweep_muscles.py DIR``.

For every condition's gait (``DIR/gaits/``), from its muscle states
(:meth:`walkassist.gait.Gait.muscle_outputs`): the cycle-mean metabolic power of each muscle
group, both legs, W/kg, and its change against the speed's unassisted gait; and at the ankle,
over the right leg's stance (right foot load above 20 N, as ``Gait.stance_fraction``), the soleus's force-weighted mean
normalized fibre length ``sum(F_T l~_M) / sum(F_T)`` (the plateau of the active force-length
curve is at 1; a fibre working shorter needs more activation per newton) and its peak tendon force
in maximal isometric forces, and the tibialis anterior's mean activation in stance (its
co-contraction against the spring). Nuckols & Sawicki (2020) attribute the lost benefit of stiff
ankle springs to the soleus fibres' operating lengths and to dorsiflexor co-contraction: these are
the model's versions of those quantities.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from walkassist.gait import Gait
from walkassist.model.contact import CONTACT_THRESHOLD_N

#: Muscle groups of the nine units per leg (both legs summed).
GROUPS = {"soleus": ("soleus",), "gastroc": ("gastroc",), "tib_ant": ("tib_ant",), "vasti": ("vasti",),
          "hamstrings": ("hamstrings", "bifemsh"), "glut_max": ("glut_max",), "hip flexors": ("iliopsoas", "rect_fem")}


def cycle_mean(time: np.ndarray, values: np.ndarray) -> float:
    """The mean of a periodic curve over the cycle (trapezoid rule), in the curve's unit."""
    return float(np.trapezoid(values, time) / (time[-1] - time[0]))


def muscle_figures(gait: Gait) -> dict[str, float]:
    """The figures of the module docstring for one muscle-driven gait."""
    outputs = gait.muscle_outputs()
    names = list(gait.model.muscles.muscle_names)
    mass = gait.model.mass
    power = np.asarray(outputs.metabolic_power, float)
    figures = {}
    for group, units in GROUPS.items():
        rows = [names.index(f"{unit}_{side}") for unit in units for side in "rl"]
        figures[f"{group}_W_per_kg"] = cycle_mean(gait.time, power[rows].sum(axis=0)) / mass
    stance = gait.foot_force("r")[:, 1] > CONTACT_THRESHOLD_N  # as Gait.stance_fraction
    soleus = names.index("soleus_r")
    force = np.asarray(outputs.tendon_forces, float)[soleus]
    length = np.asarray(outputs.normalized_fiber_lengths, float)[soleus]
    weight = np.where(stance, force, 0.0)
    figures["soleus_fiber_length"] = float((weight * length).sum() / weight.sum())
    max_force = gait.model.muscles.parameters[soleus].max_isometric_force
    figures["soleus_peak_force"] = float(force.max() / max_force)
    activation = np.asarray(gait.muscle_states["activation"], float)[:, names.index("tib_ant_r")]
    figures["tib_ant_stance_activation"] = float(activation[stance].mean())
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", help="the folder of a muscle-driven sweep")
    args = parser.parse_args()
    folder = Path(args.sweep)
    record = json.loads((folder / "sweep.json").read_text(encoding="utf-8"))
    header = ["speed", "k"] + [f"d{group}" for group in GROUPS] + ["sol l~M", "sol F/Fmax", "TA a stance"]
    print("metabolic power change per group, W/kg (both legs, cycle mean) against the unassisted gait; "
          "soleus fibre length (force-weighted in stance), peak force; tibialis anterior activation in stance")
    print(" ".join(f"{h:>11}" for h in header))
    for condition in record["conditions"]:
        v, k = condition["speed"], condition["stiffness"]
        if condition["status"] not in ("unassisted", "solved"):
            print(f"{v:11.2f} {k:11g} {condition['status']}")
            continue
        label = f"{v:.2f}_unassisted" if condition["status"] == "unassisted" else f"{v:.2f}_k{k:g}"
        figures = muscle_figures(Gait.load(folder / "gaits" / label))
        base = muscle_figures(Gait.load(folder / "gaits" / f"{v:.2f}_unassisted"))
        changes = [figures[f"{g}_W_per_kg"] - base[f"{g}_W_per_kg"] for g in GROUPS]
        print(" ".join(f"{x:11.3f}" for x in [v, k, *changes, figures["soleus_fiber_length"],
                                              figures["soleus_peak_force"], figures["tib_ant_stance_activation"]]))


if __name__ == "__main__":
    main()
