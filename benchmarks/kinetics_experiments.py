"""Kinetic realism of predicted gaits under changes of the model and of the objective.

One candidate = prediction settings (PredictSettings fields) + model options (HumanModel keyword
arguments). For every speed asked: the study's gait solve (``predict_best`` from the default
normative starts with the fallback, one process), ``validate`` (motion and kinetic metrics) and the
solve time; with ``--transfer``, steps 1 and 2 on the predicted gaits and on the normative adult's
gaits of the same body (the study's settings) and the transfer table of
:func:`walkassist.optimize.transfer.transfer_table`. One JSON line per candidate is appended to
``OUT/results.jsonl``; gaits are saved under ``OUT/NAME/``.

Usage::

    python3 benchmarks/kinetics_experiments.py NAME [--speeds 1.3 ...] [--transfer]
        [--set tracking_weight=100 ...] [--model lumbar_angle_deg=11.5 ...] [--toe 1.0] [--out DIR]

docs/kinetics_experiments.md holds the measurements.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from walkassist import HumanModel
from walkassist.gait import Gait, normative, validate
from walkassist.gait.problems.multistart import FALLBACK_RESTARTS, predict_best
from walkassist.gait.problems.settings import PredictSettings
from walkassist.gait.problems.starts import DEFAULT_STARTS, FALLBACK_STARTS
from walkassist.optimize import optimize_placement, optimize_stiffness
from walkassist.optimize.transfer import transfer_table

PLACEMENT_SPEED = 1.3
PLACEMENT = {"stiffness": 5000.0, "seed": 2023, "restarts": 4}
STIFFNESS_BOUNDS = (0.0, 50000.0)


def _value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _options(pairs) -> dict:
    return {k: _value(v) for k, v in (p.split("=", 1) for p in pairs or [])}


def designs(gaits: dict, out: Path) -> tuple[dict, dict]:
    """Step 1 at 1.3 m/s and step 2 on ``gaits`` (the study's settings), as the JSON records."""
    out.mkdir(parents=True, exist_ok=True)
    placement = optimize_placement(gaits[PLACEMENT_SPEED], **PLACEMENT)
    placement.save(out / "placement")
    record = json.loads((out / "placement" / "placement.json").read_text())
    stiffness = optimize_stiffness([gaits[v] for v in sorted(gaits)],
                                   {"u1": record["u1"], "v1": record["v1_m"], "u2": record["u2"],
                                    "v2": record["v2_m"]}, stiffness_bounds=STIFFNESS_BOUNDS)
    stiffness.save(out / "stiffness")
    return record, json.loads((out / "stiffness" / "stiffness.json").read_text())


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name")
    parser.add_argument("--speeds", type=float, nargs="+", default=[PLACEMENT_SPEED])
    parser.add_argument("--transfer", action="store_true")
    parser.add_argument("--set", nargs="*", help="PredictSettings field=value")
    parser.add_argument("--model", nargs="*", help="HumanModel keyword=value")
    parser.add_argument("--restarts", type=int, default=0, help="perturbed restarts of predict_best")
    parser.add_argument("--toe", type=float, help="toe contact point, fraction of foot length from the heel")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "runs"))
    args = parser.parse_args(argv)
    settings_options, model_options = _options(args.set), _options(args.model)
    settings = PredictSettings(**settings_options)
    if args.toe is not None:
        from walkassist.model import ContactParameters

        model_options["contact"] = ContactParameters(points=(("heel", 0.0), ("toe", args.toe)))
    model = HumanModel(**model_options)
    if args.toe is not None:
        model_options["contact"] = {"toe": args.toe}
    out = Path(args.out)
    folder = out / args.name
    row = {"name": args.name, "settings": settings_options, "model": model_options, "speeds": {}}
    gaits = {}
    for speed in sorted(args.speeds):
        start = time.perf_counter()
        gait = predict_best(model, speed, DEFAULT_STARTS, fallback=FALLBACK_STARTS,
                            fallback_restarts=FALLBACK_RESTARTS, settings=settings, processes=1,
                            restarts=args.restarts)
        elapsed = time.perf_counter() - start
        gait.save(folder / f"gait_{speed:.2f}")
        gaits[speed] = Gait.load(folder / f"gait_{speed:.2f}")
        check = validate(gaits[speed])
        row["speeds"][f"{speed:g}"] = {
            "J": gait.solver["objective_nlp"], "objective_W_per_kg": gait.objective_per_kg,
            "start": gait.solver["start"], "time_s": elapsed, "starts": gait.solver["starts"],
            "motion_passed": check.passed, "kinetics_passed": check.kinetics_passed,
            "failures": check.failures,
            "metrics": {m.key: m.value for m in check.metrics},
            "references": {m.key: m.reference for m in check.metrics if m.reference is not None},
        }
        print(json.dumps({"speed": speed, **{k: v for k, v in row["speeds"][f"{speed:g}"].items()
                                              if k not in ("references",)}}), flush=True)
    if args.transfer:
        key = json.dumps(model.to_dict(), sort_keys=True)
        cache = out / "normative_designs.json"
        known = json.loads(cache.read_text()) if cache.exists() else {}
        speeds_key = key + json.dumps(sorted(gaits))
        normative_gaits = {v: normative(model, v) for v in gaits}
        if speeds_key not in known:
            known[speeds_key] = designs(normative_gaits, folder / "normative")
            cache.write_text(json.dumps(known))
        table = transfer_table({"predicted": gaits, "normative": normative_gaits},
                               {"predicted": designs(gaits, folder / "designs"), "normative": known[speeds_key]},
                               PLACEMENT_SPEED)
        (folder / "transfer.json").write_text(json.dumps(table, indent=2))
        row["transfer"] = {
            "step1": table["step1"]["predicted_on_normative"]["transfer_pct"],
            "speed_specific": {k: v["predicted_on_normative"]["transfer_pct"]
                               for k, v in table["speed_specific"].items()},
            "general": {k: v["predicted_on_normative"]["transfer_pct"] for k, v in table["general"].items()},
            "same_bodies": table["step1"]["same_bodies"], "same_v_signs": table["step1"]["same_v_signs"],
        }
        print(json.dumps(row["transfer"]), flush=True)
    with open(out / "results.jsonl", "a") as f:
        f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
