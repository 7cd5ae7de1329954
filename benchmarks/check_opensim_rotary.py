"""Check walkassist's rotary springs (and a band with them) against OpenSim's inverse dynamics.

Runs in the OpenSim virtual environment (imports neither walkassist nor casadi)::

    python benchmarks/make_opensim_rotary_case.py --out /tmp/osim_rotary      # main environment
    /work/osim-venv/bin/python benchmarks/check_opensim_rotary.py /tmp/osim_rotary

For every ``model_<case>.osim`` of the folder, ``opensim.InverseDynamicsSolver`` solves at the exact
states of ``states.csv`` with the ground reactions of ``external_loads.xml`` and every enabled force
of the model (``SpringGeneralizedForce``, ``ExpressionBasedCoordinateForce``, ``PathSpring``); the
result must equal ``moments_<case>.csv``, our human moments with the devices. The exit status is
non-zero if a relative difference exceeds ``--tolerance`` (default 1e-8), relative to
``max(max |ours|, --floor)`` per coordinate (the floor for the near-zero pelvis residuals).
"""

from __future__ import annotations

import argparse
import glob
import os
import sys

import numpy as np
import opensim as osim
from check_opensim import compare, exact_state_id, read_csv_table  # same folder: the shared helpers


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", help="folder written by make_opensim_rotary_case.py")
    parser.add_argument("--tolerance", type=float, default=1e-8)
    parser.add_argument("--floor", type=float, default=1.0)
    args = parser.parse_args()
    print(osim.GetVersionAndDate())
    labels, moments = read_csv_table(os.path.join(args.directory, "moments.csv"))
    plain = {label: moments[:, k] for k, label in enumerate(labels) if label != "time"}
    worst = 0.0
    models = sorted(glob.glob(os.path.join(args.directory, "model_*.osim")))
    if not models:
        raise SystemExit(f"{args.directory} has no model_<case>.osim")
    for path in models:
        case = os.path.basename(path)[len("model_"):-len(".osim")]
        labels, moments = read_csv_table(os.path.join(args.directory, f"moments_{case}.csv"))
        ours = {label: moments[:, k] for k, label in enumerate(labels) if label != "time"}
        effect = max(np.abs(ours[n] - plain[n]).max() for n in ours)
        names, tau = exact_state_id(args.directory, os.path.basename(path))
        worst = max(worst, compare(f"{case}: InverseDynamicsSolver with the devices' forces (largest change due to "
                                   f"the devices {effect:.4g})", names, tau, ours, args.floor))
    ok = worst <= args.tolerance
    print(f"\nagreement {'within' if ok else 'OUTSIDE'} {args.tolerance:g} relative")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
