"""Markdown table of the candidates in runs/results.jsonl (benchmarks/kinetics_experiments.py).

Usage: python3 benchmarks/kinetics_table.py [runs/results.jsonl] [--speeds 1.3]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

#: The single-support window of the closure in DESIGN.md ("Where the moments come from"), % of the cycle.
WINDOW = (15.0, 48.0)


def midstance_offsets(folder: Path) -> tuple[float, float, float]:
    """Mean of (ours - Bovi) over 15-48 % of the cycle of the hip, knee and ankle moments, N m/kg
    (extension / plantarflexion positive), of the gait saved in ``folder``, and its largest pelvis
    residual (N or N m)."""
    import numpy as np

    from walkassist.gait import Gait, validate

    gait = Gait.load(folder)
    check = validate(gait)
    pct = check.reference.pct
    window = (pct >= WINDOW[0]) & (pct <= WINDOW[1])
    return tuple(float(np.mean((check.curves[c] - check.reference.mean[c])[window]))
                 for c in ("hip_moment_N_m_per_kg", "knee_moment_N_m_per_kg", "ankle_moment_N_m_per_kg")), \
        float(gait.max_pelvis_residual)


def hat_com(speed: float, model_options: dict, settings: dict) -> float:
    """Fore-aft position of the centre of mass of pelvis, trunk and head relative to the hip centres,
    cm (forward positive), in the posture the prior aims at: Bovi's mean pelvis tilt at ``speed``
    (+ the prior's pelvis offset), the trunk at the upright term's target, the head level."""
    import numpy as np

    from walkassist import HumanModel
    from walkassist.gait.data.reference import reference_at
    from walkassist.model import COORDINATE_NAMES

    options = {k: v for k, v in model_options.items() if k != "contact"}
    model = HumanModel(**options)
    tilt = np.radians(np.mean(reference_at(speed, model.height).mean["pelvis_tilt_deg"][:-1])
                      + settings.get("prior_pelvis_offset_deg", 0.0))
    lean = np.radians(settings.get("trunk_lean_deg", 0.0))
    q = np.zeros((1, len(COORDINATE_NAMES)))
    q[0, COORDINATE_NAMES.index("pelvis_tilt")] = tilt
    q[0, COORDINATE_NAMES.index("lumbar_extension")] = lean - tilt
    q[0, COORDINATE_NAMES.index("neck_flexion")] = lean  # neck_flexion turns about -z: head level
    poses = model.body_poses(q)
    x = mass = 0.0
    for name in ("pelvis", "trunk", "head"):
        body = model.body(name)
        px, py, theta = poses[name][0]
        x += body.mass * (px + np.cos(theta) * body.com[0] - np.sin(theta) * body.com[1])
        mass += body.mass
    return 100.0 * x / mass


KEYS = ("hip_moment_correlation", "knee_moment_correlation", "ankle_moment_correlation",
        "hip_power_correlation", "knee_power_correlation", "ankle_power_correlation")


def _f(value, spec=".2f"):
    return "–" if value is None else format(value, spec)


def rows(path: Path, speeds=None, offsets=True):
    out = []
    for line in path.read_text().splitlines():
        r = json.loads(line)
        options = {**r["settings"], **{f"model.{k}": v for k, v in r["model"].items()}}
        label = ", ".join(f"{k}={v}" for k, v in options.items()) or "defaults"
        transfer = r.get("transfer", {})
        for speed, s in r["speeds"].items():
            if speeds and float(speed) not in speeds:
                continue
            m, ref = s["metrics"], s["references"]
            work = 100.0 * m["hip_negative_work_20_55_J_per_kg"] / ref["hip_negative_work_20_55_J_per_kg"]
            ss = transfer.get("speed_specific", {}).get(speed)
            step1 = transfer.get("step1") if speed == "1.3" else None
            folder = path.parent / r["name"] / f"gait_{float(speed):.2f}"
            off, residual = "–", None
            if offsets and folder.exists():
                values, residual = midstance_offsets(folder)
                off = " / ".join(f"{x:+.2f}" for x in values)
            out.append("| " + " | ".join([
                r["name"], label, speed, f"{hat_com(float(speed), r['model'], r['settings']):+.1f}", _f(s["J"], ".3f"), _f(m["cadence_steps_per_min"], ".1f"),
                " / ".join(_f(m[k]) for k in KEYS[:3]), off, " / ".join(_f(m[k]) for k in KEYS[3:]),
                _f(work, ".0f"), f"{m['stance_percent']:.0f} ({ref['stance_percent']:.0f})",
                _f(m["positive_power_W_per_kg"], ".2f"), _f(m["grf_first_peak_BW"], ".2f"),
                "pass" if s["motion_passed"] else "FAIL: " + "; ".join(s["failures"]),
                _f(residual, ".0e"), _f(step1, ".0f"), _f(ss, ".0f"), _f(s["time_s"], ".0f")]) + " |")
    return out


HEADER = ("| candidate | options | speed | HAT CoM cm | J | cadence | moment r hip/knee/ankle "
          "| mean moment offset 15-48 % hip/knee/ankle N m/kg | power r hip/knee/ankle "
          "| hip neg. work 20-55 % (% of Bovi) | stance % (Bovi) | pos. power W/kg | GRF 1st peak BW | motion "
          "| max pelvis residual | transfer step 1 % | transfer speed-specific % | solve s |\n|" + "---|" * 18)


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("path", nargs="?", default=str(Path(__file__).resolve().parents[1] / "runs" / "results.jsonl"))
    parser.add_argument("--speeds", type=float, nargs="*")
    args = parser.parse_args(argv)
    print(HEADER)
    print("\n".join(rows(Path(args.path), args.speeds)))


if __name__ == "__main__":
    main()
