"""Check the muscle geometry polynomials against OpenSim on the exported skeleton.

Runs in walkassist's environment and calls OpenSim in its separate one::

    PYTHONPATH=src python3 benchmarks/check_muscle_geometry.py --osim-python /work/osim-venv/bin/python
    PYTHONPATH=src python3 benchmarks/check_muscle_geometry.py --osim-python ... --height 1.55

For the body of ``--height`` (the polynomials are fitted at 1.70 m and scaled with height):

1. fresh seeded random joint angles in :data:`WALKING_RANGE_DEG` (the angles of walking, with a
   margin), both legs: OpenSim's ``Muscle.getLength`` and ``Muscle.computeMomentArm`` against
   the polynomials;
2. Bovi et al.'s mean walking angles at 0.9, 1.1, 1.3 and 1.5 m/s as a motion file through OpenSim's
   AnalyzeTool with a MuscleAnalysis, against the polynomials;
3. the polynomials' moment arms against ``-dl/dq`` of the length polynomials by CasADi's exact
   derivative, and the gastrocnemius knee moment arm's sign (a knee flexor: negative, OpenSim's
   knee angle being positive in extension).

Prints the largest errors per unit and exits non-zero beyond 1 mm (lengths) or 2 mm (moment arms).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

import casadi as ca
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from fit_muscle_geometry import TOOLS, export_model, opensim_samples  # noqa: E402

from walkassist import HumanModel  # noqa: E402
from walkassist.formats.mot import read_mot, write_mot  # noqa: E402
from walkassist.gait.data.reference import bovi_coordinates, reference_at
from walkassist.model.muscles.geometry import muscle_geometry  # noqa: E402
from walkassist.model.muscles.parameters import MUSCLE_NAMES, SIDES  # noqa: E402

WALKING_RANGE_DEG = {"hip_flexion": (-30.0, 40.0), "knee_angle": (-75.0, 5.0), "ankle_angle": (-30.0, 25.0)}
SAMPLES = 3000
SEED = 7
SPEEDS = (0.9, 1.1, 1.3, 1.5)
LIMITS_M = (1e-3, 2e-3)


def polynomial_values(geometry, kind: str, angles: dict[str, np.ndarray], side: str):
    unit = geometry.units[kind]
    variables = [angles[f"{c}_{side}"] for c in unit.coordinates]
    return unit.length(variables), {c: r(variables) for c, r in zip(unit.coordinates, unit.moment_arms)}


def compare(geometry, angles, osim: dict, sides, label: str, key) -> tuple[float, float]:
    """Print and return the largest length and moment-arm errors, m."""
    print(f"\n{label}: max |polynomial - OpenSim|, mm (moment arms per crossed coordinate)")
    worst_l = worst_r = 0.0
    for kind in MUSCLE_NAMES:
        parts = []
        for side in sides:
            length, arms = polynomial_values(geometry, kind, angles, side)
            el = float(np.max(np.abs(length - osim[key(kind, side, None)])))
            worst_l = max(worst_l, el)
            arm_errors = []
            for c, r in arms.items():
                er = float(np.max(np.abs(r - osim[key(kind, side, f"{c}_{side}")])))
                worst_r = max(worst_r, er)
                arm_errors.append(f"{c.split('_')[0]} {er * 1e3:.3f}")
            parts.append(f"{side}: length {el * 1e3:.3f}, arm " + ", ".join(arm_errors))
        print(f"  {kind:11s} " + " | ".join(parts))
    return worst_l, worst_r


def derivative_check(geometry) -> float:
    """Largest |moment arm polynomial + dl/dq| (CasADi's exact derivative), m, on a grid."""
    worst = 0.0
    rng = np.random.default_rng(SEED + 1)
    for kind in MUSCLE_NAMES:
        unit = geometry.units[kind]
        x = ca.SX.sym("q", len(unit.coordinates))
        variables = [x[j] for j in range(x.shape[0])]
        f = ca.Function("f", [x], [ca.jacobian(unit.length(variables), x), ca.vertcat(*[r(variables) for r in unit.moment_arms])])
        for _ in range(200):
            q = [np.radians(rng.uniform(*WALKING_RANGE_DEG[c])) for c in unit.coordinates]
            jac, arms = (np.asarray(v).ravel() for v in f(q))
            worst = max(worst, float(np.max(np.abs(arms + jac))))
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--osim-python", required=True)
    parser.add_argument("--height", type=float, default=1.70)
    args = parser.parse_args()
    model = HumanModel(height=args.height)
    geometry = muscle_geometry(args.height)
    rng = np.random.default_rng(SEED)
    angles = {f"{k}_{s}": np.radians(rng.uniform(*WALKING_RANGE_DEG[k], SAMPLES))
              for s in SIDES for k in WALKING_RANGE_DEG}
    muscles = [f"{m}_{s}" for s in SIDES for m in MUSCLE_NAMES]
    failures = []
    with tempfile.TemporaryDirectory() as workdir:
        model_file = os.path.join(workdir, "model.osim")
        export_model(model, model_file)
        osim = opensim_samples(args.osim_python, model_file, angles, muscles, list(angles), workdir)
        worst = compare(geometry, angles, osim, SIDES, f"{SAMPLES} random angles in {WALKING_RANGE_DEG} deg, "
                        f"height {args.height} m", lambda m, s, c: f"{m}_{s}:" + ("length" if c is None else c))
        failures += [w > lim for w, lim in zip(worst, LIMITS_M)]

        # Bovi's mean walking angles through AnalyzeTool + MuscleAnalysis.
        frames = {name: [] for name in model.coordinate_names}
        for speed in SPEEDS:
            coords = bovi_coordinates(reference_at(speed, args.height))
            for name in model.coordinate_names:
                frames[name].append(coords.get(name, np.zeros_like(coords["hip_flexion_r"])))
        columns = {n: np.degrees(np.concatenate(v)) if n not in ("pelvis_tx", "pelvis_ty") else np.concatenate(v)
                   for n, v in frames.items()}
        time = 0.01 * np.arange(len(columns["hip_flexion_r"]))
        motion = os.path.join(workdir, "bovi.mot")
        write_mot(motion, time, columns, in_degrees=True)
        out_dir = os.path.join(workdir, "analysis")
        subprocess.run([args.osim_python, os.path.join(TOOLS, "opensim_muscle_geometry.py"), "analyze", model_file,
                        motion, out_dir], check=True, capture_output=True, text=True)
        stored = {}
        for kind in ("Length", "MomentArm_hip_flexion_r", "MomentArm_knee_angle_r", "MomentArm_ankle_angle_r"):
            table = read_mot(os.path.join(out_dir, f"walkassist_MuscleAnalysis_{kind}.sto"), check_degrees=False)
            for label in table.labels[1:]:
                stored[f"{label}:{'length' if kind == 'Length' else kind[len('MomentArm_'):]}"] = table.column(label)
        rad = {n: np.radians(columns[n]) for n in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")}
        worst = compare(geometry, rad, stored, ("r",), f"Bovi 2011 mean angles at {SPEEDS} m/s, AnalyzeTool + "
                        "MuscleAnalysis", lambda m, s, c: f"{m}_{s}:" + ("length" if c is None else c))
        failures += [w > lim for w, lim in zip(worst, LIMITS_M)]
        print("  walking ranges of that motion (deg): " + ", ".join(
            f"{n} {np.degrees(v.min()):.1f}..{np.degrees(v.max()):.1f}" for n, v in rad.items()))

    d = derivative_check(geometry)
    print(f"\nmoment-arm polynomials vs -dl/dq (CasADi), max |difference| {d:.2e} m")
    failures.append(d > 1e-10)
    knee = np.radians(np.linspace(*WALKING_RANGE_DEG["knee_angle"], 161))
    ankle = np.radians(np.linspace(*WALKING_RANGE_DEG["ankle_angle"], 111))
    kk, aa = np.meshgrid(knee, ankle)
    gastroc_knee = geometry.units["gastroc"].moment_arms[0]([kk, aa])
    print(f"gastrocnemius knee moment arm over the walking range: {gastroc_knee.min() * 1e3:.1f} to "
          f"{gastroc_knee.max() * 1e3:.1f} mm (a flexor: negative)")
    failures.append(gastroc_knee.max() >= 0.0)
    print("\nresult:", "FAILED" if any(failures) else "ok")
    return 1 if any(failures) else 0


if __name__ == "__main__":
    sys.exit(main())
