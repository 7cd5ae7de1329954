"""Fit the muscle-tendon length polynomials of walkassist's muscle-driven body to OpenSim.

Runs in walkassist's environment and calls OpenSim in its separate one (``--osim-python``, a
python with ``opensim`` and ``numpy``) through ``tools/opensim_muscle_geometry.py``::

    PYTHONPATH=src python3 tools/fit_muscle_geometry.py --osim-python /work/osim-venv/bin/python \\
        --out src/walkassist/data/muscles/geometry_polynomials.json

Steps:

1. Export ``HumanModel(height=1.70)`` with gait10dof18musc's paths mapped onto its bodies
   (:mod:`walkassist.model.muscles.paths`) as an ``.osim`` file.
2. OpenSim computes, at seeded uniformly random joint angles in :data:`FIT_RANGE_DEG` (right leg,
   ``FIT_SAMPLES`` of them) and at the default pose, every unit's muscle-tendon length and its
   moment arms about the coordinates it crosses (the quantities of OpenSim's MuscleAnalysis).
3. For each unit, a polynomial ``l(q)`` in the crossed angles is fitted by linear least squares to
   the lengths and, through ``-dl/dq``, to the moment arms at once, each residual weighted by its
   tolerance (1 mm for lengths, 2 mm for moment arms). Candidates: total degree ``D`` from 3 to
   :data:`MAX_DEGREE`, for two-joint units also with one angle's degree capped at
   :data:`SECONDARY_DEGREE` (the patella's moving path point makes the knee dependence of rectus
   femoris and vasti wavy, their hip dependence is smooth). Of the candidates whose largest errors
   on the fit samples are within :data:`FIT_TARGET_M` the one with the fewest terms is taken, else
   the one with the smallest largest error relative to the targets.
4. The coefficients, the default-pose lengths, the ranges and the fit errors go to ``--out``.

``benchmarks/check_muscle_geometry.py`` checks the result on fresh angles and on walking motions.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import itertools
import json
import os
import platform
import subprocess
import sys
import tempfile
from types import SimpleNamespace

import numpy as np

from walkassist import HumanModel
from walkassist.model.muscles.parameters import (CROSSED_COORDINATES, MUSCLE_NAMES, SIDES, MuscleParameters,
                                                 MuscleSettings, read_data)
from walkassist.model.muscles.paths import muscle_paths
from walkassist.model.opensim import write_osim

#: Joint-angle box of the fit, deg. Its edges stay inside the conditional path points' switches of
#: gait10dof18musc (iliopsoas at 45 deg hip flexion, rectus femoris and vasti at 81-84 deg knee
#: flexion, gastrocnemius at 10 deg knee hyperextension), where OpenSim's lengths have kinks or
#: steps that no smooth function follows.
FIT_RANGE_DEG = {"hip_flexion": (-40.0, 44.0), "knee_angle": (-80.0, 8.0), "ankle_angle": (-40.0, 35.0)}
FIT_SAMPLES = 4000
FIT_SEED = 20261223
MAX_DEGREE = 12
SECONDARY_DEGREE = 4
#: Tolerances that weight the residuals (length, moment arm), m.
TOLERANCE_M = (1e-3, 2e-3)
#: Largest fit errors at which a degree is taken (length, moment arm), m.
FIT_TARGET_M = (0.5e-3, 1.0e-3)
REFERENCE_HEIGHT_M = 1.70
TOOLS = os.path.dirname(os.path.abspath(__file__))


def generic_parameters() -> tuple[MuscleParameters, ...]:
    """gait10dof18musc's own parameters (the export needs some; the geometry does not use them)."""
    data = read_data("gait10dof18musc.json")["muscles"]
    return tuple(MuscleParameters(f"{k}_{s}", d["max_isometric_force_N"], d["optimal_fiber_length_m"],
                                  d["tendon_slack_length_m"], d["pennation_angle_at_optimal_rad"],
                                  d["max_contraction_velocity_optimal_lengths_per_s"] * d["optimal_fiber_length_m"],
                                  35.0, d["ratio_slow_twitch_fibers"], 1.0)
                 for s in SIDES for k, d in ((k, data[k]) for k in MUSCLE_NAMES))


def export_model(model: HumanModel, path: str) -> None:
    """``model`` with the mapped muscle paths as an ``.osim`` file."""
    write_osim(model, path, muscles=SimpleNamespace(parameters=generic_parameters(), paths=muscle_paths(model),
                                                      settings=MuscleSettings()))


def opensim_samples(osim_python: str, model_file: str, angles: dict[str, np.ndarray], muscles: list[str],
                    coordinates: list[str], workdir: str) -> dict[str, np.ndarray]:
    """OpenSim's lengths (``"m:length"``) and moment arms (``"m:c"``) at the given angles (rad)."""
    angles_file = os.path.join(workdir, "angles.csv")
    out_file = os.path.join(workdir, "geometry.csv")
    names = list(angles)
    with open(angles_file, "w", encoding="utf-8", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        writer.writerows(np.column_stack([angles[n] for n in names]).tolist())
    subprocess.run([osim_python, os.path.join(TOOLS, "opensim_muscle_geometry.py"), "samples", model_file, angles_file,
                    out_file, "--muscles", ",".join(muscles), "--coordinates", ",".join(coordinates)],
                   check=True, capture_output=True, text=True)
    with open(out_file, encoding="utf-8") as f:
        rows = list(csv.reader(f))
    values = np.array(rows[1:], dtype=float)
    return {label: values[:, k] for k, label in enumerate(rows[0])}


def design(exponents, q: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Monomials (samples x terms) and their derivatives along each variable."""
    e = np.asarray(exponents)
    values = np.prod(q[:, None, :] ** e[None, :, :], axis=2)
    derivatives = []
    for j in range(q.shape[1]):
        lowered = e.copy()
        lowered[:, j] = np.maximum(e[:, j] - 1, 0)
        derivatives.append(e[None, :, j] * np.prod(q[:, None, :] ** lowered[None, :, :], axis=2))
    return values, derivatives


def exponents(degree: int, caps: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Monomials of total degree <= ``degree`` and degree <= ``caps[j]`` in variable ``j``, by degree."""
    out = [e for e in itertools.product(*(range(c + 1) for c in caps)) if sum(e) <= degree]
    return sorted(out, key=lambda e: (sum(e), tuple(-k for k in e)))


def candidates(variables: int):
    for degree in range(3, MAX_DEGREE + 1):
        yield degree, (degree,) * variables
        if variables == 2 and degree > SECONDARY_DEGREE:
            yield degree, (SECONDARY_DEGREE, degree)
            yield degree, (degree, SECONDARY_DEGREE)


def fit_unit(q: np.ndarray, length: np.ndarray, arms: list[np.ndarray]) -> dict:
    """The smallest polynomial meeting :data:`FIT_TARGET_M` (see the module docstring)."""
    best, chosen = None, None
    for degree, caps in candidates(q.shape[1]):
        terms = exponents(degree, caps)
        phi, dphi = design(terms, q)
        a = np.vstack([phi / TOLERANCE_M[0]] + [-d / TOLERANCE_M[1] for d in dphi])
        b = np.concatenate([length / TOLERANCE_M[0]] + [r / TOLERANCE_M[1] for r in arms])
        coefficients = np.linalg.lstsq(a, b, rcond=None)[0]
        length_error = float(np.max(np.abs(phi @ coefficients - length)))
        arm_error = float(max(np.max(np.abs(-d @ coefficients - r)) for d, r in zip(dphi, arms)))
        score = max(length_error / FIT_TARGET_M[0], arm_error / FIT_TARGET_M[1])
        entry = {"degree": degree, "degree_caps": list(caps), "exponents": [list(x) for x in terms],
                 "coefficients_m": coefficients.tolist(), "fit_max_length_error_m": length_error,
                 "fit_max_moment_arm_error_m": arm_error}
        if score <= 1.0 and (chosen is None or len(terms) < len(chosen["exponents"])):
            chosen = entry
        if best is None or score < best[0]:
            best = (score, entry)
    return chosen if chosen is not None else best[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--osim-python", required=True, help="python of the OpenSim environment")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    model = HumanModel(height=REFERENCE_HEIGHT_M)
    rng = np.random.default_rng(FIT_SEED)
    kinds = ("hip_flexion", "knee_angle", "ankle_angle")
    angles = {f"{k}_r": np.radians(rng.uniform(*FIT_RANGE_DEG[k], FIT_SAMPLES)) for k in kinds}
    muscles = [f"{m}_r" for m in MUSCLE_NAMES]
    coordinates = [f"{k}_r" for k in kinds]
    with tempfile.TemporaryDirectory() as workdir:
        model_file = os.path.join(workdir, "model.osim")
        export_model(model, model_file)
        samples = opensim_samples(args.osim_python, model_file, angles, muscles, coordinates, workdir)
        default = opensim_samples(args.osim_python, model_file, {c: np.zeros(1) for c in coordinates}, muscles,
                                  coordinates, workdir)
    units = {}
    for kind in MUSCLE_NAMES:
        crossed = CROSSED_COORDINATES[kind]
        q = np.column_stack([angles[f"{c}_r"] for c in crossed])
        entry = fit_unit(q, samples[f"{kind}_r:length"], [samples[f"{kind}_r:{c}_r"] for c in crossed])
        units[kind] = {"coordinates": list(crossed), "length_at_default_pose_m": float(default[f"{kind}_r:length"][0]),
                       **entry}
        print(f"{kind:11s} degree {entry['degree']} (caps {entry['degree_caps']}, {len(entry['exponents'])} terms)  fit max error: length {entry['fit_max_length_error_m'] * 1e3:.3f} mm,"
              f" moment arm {entry['fit_max_moment_arm_error_m'] * 1e3:.3f} mm")
    data = {
        "reference_height_m": REFERENCE_HEIGHT_M,
        "fit": {
            "tool": "tools/fit_muscle_geometry.py", "date": datetime.date.today().isoformat(),
            "machine": platform.node() or "unknown",
            "skeleton": f"HumanModel(height={REFERENCE_HEIGHT_M}) with gait10dof18musc's paths mapped onto it "
                        "(walkassist.model.muscles.paths); lengths and moment arms from OpenSim (Muscle.getLength, "
                        "Muscle.computeMomentArm, as in its MuscleAnalysis)",
            "range_deg": FIT_RANGE_DEG, "samples": FIT_SAMPLES, "seed": FIT_SEED,
            "weights_m": {"length": TOLERANCE_M[0], "moment_arm": TOLERANCE_M[1]},
            "targets_m": {"length": FIT_TARGET_M[0], "moment_arm": FIT_TARGET_M[1]},
            "variables": "joint angles in rad (OpenSim signs: hip flexion, knee extension, ankle dorsiflexion "
                         "positive); polynomial of total degree 'degree', per-angle degrees at most 'degree_caps', "
                         "terms 'exponents'",
        },
        "muscles": units,
    }
    tmp = f"{args.out}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1)
        f.write("\n")
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    sys.exit(main())
