"""The headline figures of README.md and docs/tutorial.md, generated from a study's summary.json.

A figure in the text is written between markers naming it::

    step 1 <!--n:step1_bodies-->pelvis → shank_r<!--/n-->, <!--n:step1_reduction-->−7.8 %<!--/n-->

This script computes every named figure from the reference run kept in the repository
(``docs/reference/summary.json``, the default study computed with the locked versions of
``requirements.lock``) and rewrites the spans; ``--check`` only compares and exits 1 on a
difference (``tests/test_readme_numbers.py`` does the same). After a change that moves the
numbers::

    walkassist reproduce --out runs/paper            # with requirements.lock installed
    python tools/readme_numbers.py --summary runs/paper/summary.json --wall-time-s 152

copies the run's summary into ``docs/reference/`` and regenerates the text.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "docs" / "reference" / "summary.json"
TEXTS = (ROOT / "README.md", ROOT / "docs" / "tutorial.md")
SPAN = re.compile(r"<!--n:(?P<key>[a-z0-9_]+)-->(?P<value>.*?)<!--/n-->", re.S)
VERDICTS = ("agree", "partly", "differ", "n/a")


def _percent(value: float, digits: int = 1) -> str:
    return f"{value:.{digits}f} %".replace("-", "−")


def _range(values) -> str:
    values = list(values)
    low, high = min(values), max(values)
    return f"{low:.0f}–{high:.0f} %"


def figures(summary: dict) -> dict[str, str]:
    """Every named figure of the texts, as it is printed, from a study's ``summary.json``."""
    placement = summary["placement"]
    transfer = summary.get("transfer") or {}
    counts = {v: sum(f["verdict"] == v for f in summary["findings"].values()) for v in VERDICTS}
    found = {
        "step1_bodies": f"{placement['body1']} → {placement['body2']}",
        "step1_reduction": _percent(-placement["reduction_pct"]),
        # what the tutorial's one-line reading of summary.json prints
        "step1_print": f"`{placement['body1']} {placement['body2']} {placement['reduction_pct']!r}`",
        "speed_specific_stiffness": ", ".join(f"{summary['speed_specific'][k]['stiffness_N_per_m'] / 1000:.1f}"
                                              for k in sorted(summary["speed_specific"])) + " kN/m",
        "general_stiffness": f"{summary['general']['stiffness_N_per_m'] / 1000:.1f} kN/m",
        "findings": ", ".join(f"{counts[v]} {v}" for v in VERDICTS if counts[v]),
        "study_time": f"{summary['wall_time_s']:.0f} s" if "wall_time_s" in summary else "-",
        "version": summary["version"],
    }
    if transfer:
        found["transfer_step1"] = f"{transfer['step1']['predicted_on_normative']['transfer_pct']:.0f} %"
        found["transfer_speed_specific"] = _range(e["predicted_on_normative"]["transfer_pct"]
                                                  for e in transfer["speed_specific"].values())
    return found


def spans(text: str) -> list[tuple[str, str]]:
    """``(key, value)`` of every marked figure of a text."""
    return [(m["key"], m["value"]) for m in SPAN.finditer(text)]


def rewrite(text: str, values: dict[str, str]) -> str:
    def replace(match):
        key = match["key"]
        if key not in values:
            raise KeyError(f"no figure named {key!r}; known: {', '.join(sorted(values))}")
        return f"<!--n:{key}-->{values[key]}<!--/n-->"

    return SPAN.sub(replace, text)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--summary", type=Path, help="a fresh run's summary.json: copied to docs/reference/ first")
    parser.add_argument("--wall-time-s", type=float, help="the run's wall time, s (recorded with the summary)")
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 on a difference")
    args = parser.parse_args(argv)
    if args.summary is not None:
        if args.check:
            parser.error("--check compares with the reference run; give --summary without it")
        REFERENCE.parent.mkdir(parents=True, exist_ok=True)
        summary = json.loads(args.summary.read_text(encoding="utf-8"))
        if args.wall_time_s is not None:
            summary["wall_time_s"] = args.wall_time_s
        REFERENCE.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    values = figures(json.loads(REFERENCE.read_text(encoding="utf-8")))
    stale = []
    for path in TEXTS:
        text = path.read_text(encoding="utf-8")
        new = rewrite(text, values)
        if new != text:
            stale.append(path.name)
            if not args.check:
                path.write_text(new, encoding="utf-8")
    if args.check and stale:
        print(f"figures differ from {REFERENCE.relative_to(ROOT)} in: {', '.join(stale)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
