"""Check a walkassist placement folder (the assisted gait) against OpenSim's inverse dynamics.

Runs in the separate OpenSim virtual environment (imports neither walkassist nor casadi)::

    walkassist optimize-placement --gait GAIT --out PLACEMENT          # main environment
    /work/osim-venv/bin/python benchmarks/check_opensim_device.py GAIT PLACEMENT

For every frame of ``GAIT/states.csv`` (lossless SI q, qd, qdd) the state of
``PLACEMENT/model_with_device.osim`` is set exactly and ``opensim.InverseDynamicsSolver`` solves
for the 11 generalized forces, with the ground reactions of ``GAIT/grf.mot`` applied through
``GAIT/external_loads.xml``. Those are compared with ``PLACEMENT/moments.csv`` (our human
moments with the device).

Does the solver include the PathSpring? ``InverseDynamicsSolver::solve(state, udot)`` returns
``M udot + C - (applied mobility forces + applied body forces)``, where the applied forces are
realized from every *enabled* force of the model's ForceSet (PathSprings, ExternalLoads,
gravity) at ``Stage::Dynamics``; so an enabled PathSpring is included without any extra step.
The script demonstrates it rather than assuming it: it solves a second time with the two
PathSprings disabled (``appliesForce = false``) and compares with ``GAIT/moments.csv`` (the
unassisted moments); and it compares OpenSim's PathSpring length and tension with our
``PLACEMENT/device.csv``.

Each comparison prints, per coordinate, max |ours|, max |difference| and the relative
difference ``max_t |tau_osim - tau_ours| / max(max_t |tau_ours|, floor)``; the floor (``--floor``,
default 1 N, N m or m) matters only for columns that are nearly zero throughout, such as the
pelvis residuals of a predicted gait (about 1e-8 N), whose agreement is then judged against a
physical unit instead of their own rounding noise. The exit status is non-zero if any relative
difference exceeds ``--tolerance`` (default 1e-8).
"""

from __future__ import annotations

import argparse
import csv
import os
import sys

import numpy as np
import opensim as osim
from check_opensim import (
    speed_index_map,  # same folder: the exact-state helper is shared
)


def read_csv_table(path: str) -> dict[str, np.ndarray]:
    """Columns of a walkassist CSV table (``#`` comment lines first), by label."""
    with open(path, encoding="utf-8") as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    values = np.array(rows[1:], dtype=float)
    return {label: values[:, k] for k, label in enumerate(rows[0])}


def path_springs(model: osim.Model) -> list:
    """The model's PathSpring forces."""
    forces = model.getForceSet()
    springs = [osim.PathSpring.safeDownCast(forces.get(i)) for i in range(forces.getSize())]
    return [s for s in springs if s is not None]


def solve(gait_dir: str, model_file: str, springs_on: bool):
    """Coordinate names, generalized forces (frames x 11), per-spring length (m) and tension (N), and
    per spring (name, stiffness N/m, resting length m, dissipation)."""
    states = read_csv_table(os.path.join(gait_dir, "states.csv"))
    model = osim.Model(model_file)
    cwd = os.getcwd()
    os.chdir(gait_dir)  # the ExternalLoads data file is named relative to the XML's folder
    try:
        loads = osim.ExternalLoads("external_loads.xml", True)  # keep the Python proxy alive with the model
        model.addModelComponent(loads)
        state = model.initSystem()
    finally:
        os.chdir(cwd)
    springs = path_springs(model)
    if not springs:
        raise RuntimeError(f"{model_file} has no PathSpring")
    for s in springs:
        s.setAppliesForce(state, springs_on)
    coords = model.getCoordinateSet()
    names = [coords.get(i).getName() for i in range(coords.getSize())]
    u_index = speed_index_map(model, state)
    solver = osim.InverseDynamicsSolver(model)
    frames = len(states["time"])
    tau = np.zeros((frames, len(names)))
    length = {s.getName(): np.zeros(frames) for s in springs}
    tension = {s.getName(): np.zeros(frames) for s in springs}
    udot = osim.Vector(state.getNU(), 0.0)
    for f in range(frames):
        state.setTime(states["time"][f])
        for name in names:
            c = coords.get(name)
            c.setValue(state, states[f"q_{name}"][f], False)
            c.setSpeedValue(state, states[f"qd_{name}"][f])
            udot.set(u_index[name], states[f"qdd_{name}"][f])
        model.realizeVelocity(state)
        out = solver.solve(state, udot)
        for j, name in enumerate(names):
            tau[f, j] = out.get(u_index[name])
        for s in springs:
            length[s.getName()][f] = s.getLength(state)
            tension[s.getName()][f] = s.getTension(state)
    # plain values only: the component proxies die with the model
    info = [(s.getName(), s.getStiffness(), s.getRestingLength(), s.getDissipation()) for s in springs]
    return names, tau, length, tension, info


def compare(title: str, names, theirs: np.ndarray, ours: dict[str, np.ndarray], floor: float) -> float:
    """Print per-column differences; return the largest relative one, ``max|diff| / max(max|ours|, floor)``."""
    print(f"\n{title}")
    print(f"{'column':<22} {'max |ours|':>12} {'max |diff|':>12} {'relative':>10}")
    worst = 0.0
    for j, name in enumerate(names):
        ref = ours[name]
        diff = np.abs(theirs[:, j] - ref).max()
        rel = diff / max(np.abs(ref).max(), floor)
        worst = max(worst, rel)
        print(f"{name:<22} {np.abs(ref).max():12.6g} {diff:12.3e} {rel:10.2e}")
    print(f"largest relative difference: {worst:.2e}")
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(description="Compare walkassist's assisted moments with OpenSim's inverse dynamics.")
    parser.add_argument("gait", help="gait folder (Gait.save): states.csv, grf.mot, external_loads.xml, moments.csv")
    parser.add_argument("placement", help="placement folder (PlacementResult.save): model_with_device.osim, moments.csv")
    parser.add_argument("--tolerance", type=float, default=1e-8, help="relative tolerance")
    parser.add_argument("--floor", type=float, default=1.0,
                        help="smallest denominator of the relative difference (N, N m, m): the pelvis residuals "
                             "of a dynamically consistent gait are ~1e-8, so their difference is taken relative to this")
    args = parser.parse_args()
    print(osim.GetVersionAndDate())
    model_file = os.path.join(args.placement, "model_with_device.osim")
    assisted = read_csv_table(os.path.join(args.placement, "moments.csv"))
    unassisted = read_csv_table(os.path.join(args.gait, "moments.csv"))
    device = read_csv_table(os.path.join(args.placement, "device.csv"))
    names, tau, length, tension, springs = solve(args.gait, model_file, springs_on=True)
    for name, stiffness, rest, dissipation in springs:
        print(f"{name}: stiffness {stiffness:.6g} N/m, resting length {rest:.6g} m, dissipation {dissipation:g}")
    effect = max(np.abs(assisted[n] - unassisted[n]).max() for n in names)
    print(f"largest change of a generalized force due to the device (ours): {effect:.4g}")
    worst = compare(f"InverseDynamicsSolver, exact states, PathSprings enabled ({len(tau)} frames) "
                    "vs placement moments.csv", names, tau, assisted, args.floor)
    keys = [f"{s[0]}_{q}" for s in springs for q in ("length", "force")]
    theirs = np.column_stack([length[s[0]] if q == "length" else tension[s[0]] for s in springs
                              for q in ("length", "force")])
    worst = max(worst, compare("PathSpring getLength / getTension vs device.csv", keys, theirs, device,
                               args.floor))
    _, tau_off, _, _, _ = solve(args.gait, model_file, springs_on=False)
    worst = max(worst, compare("InverseDynamicsSolver, exact states, PathSprings disabled vs gait moments.csv "
                               "(unassisted)", names, tau_off, unassisted, args.floor))
    ok = worst <= args.tolerance
    print(f"\nagreement {'within' if ok else 'OUTSIDE'} {args.tolerance:g} relative")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
