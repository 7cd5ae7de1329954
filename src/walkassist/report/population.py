"""Report of a population study: figures and ``report.md`` from its rows and summary.

Input is plain data, one dict per body x speed (the columns of ``population.csv``) and the
study's ``summary.json``, so the report can be redrawn from the files alone. Figures (matplotlib
Figure objects, no pyplot): the bodies and the distribution of reductions per design (``distributions``), the
reduction against height and against mass (``reduction_vs_body``), and each person's loss
against their own optimum (``loss_vs_own``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..device.objective import PAPER_LABEL as PAPER_OBJECTIVE
from .figures import save_figure

#: The designs compared, their row keys and labels.
DESIGNS = (("own", "own_reduction_pct", "own optimum, paper's steps 1 + 2"),
           ("own_joint", "own_joint_reduction_pct", "own optimum, joint search"),
           ("general", "general_reduction_pct", "one design for everyone"),
           ("sizes", "size_reduction_pct", "K sizes by height"))
_COLORS = {"own": "0.25", "own_joint": "tab:green", "general": "tab:orange", "sizes": "tab:blue"}
#: Rows of the report's table: the designs, with the own optimum every loss is taken against.
TABLE = DESIGNS[:2] + (("own_best", "own_best_reduction_pct", "own optimum, best of the searches (losses against it)"),) \
    + DESIGNS[2:]


def _converged(rows) -> list[dict]:
    return [r for r in rows if r["status"] == "converged" and r.get("general_reduction_pct") is not None]


def _objective_label(summary: dict) -> str:
    """What the study's designs reduce (``summary["design_objective"]["label"]``; paper Eq. 2 without it)."""
    return summary.get("design_objective", {}).get("label", PAPER_OBJECTIVE)


def _short(objective: str) -> str:
    """The objective's name on an axis: ``Eq. 2`` for the paper's, else ``the design objective``."""
    return "Eq. 2" if objective == PAPER_OBJECTIVE else "the design objective"


def fig_distributions(rows, objective: str = PAPER_OBJECTIVE):
    """Bodies (height against mass, by size) and the histogram of reductions per design (``objective``:
    what the designs reduce, in words, :meth:`walkassist.device.objective.Objective.label`)."""
    fig = Figure(figsize=(10, 4))
    (ax_b, ax_r) = fig.subplots(1, 2)
    bodies = {r["body"]: r for r in rows}
    for size in sorted({r["size"] for r in bodies.values()}):
        members = [r for r in bodies.values() if r["size"] == size]
        ax_b.scatter([r["height_m"] for r in members], [r["mass_kg"] for r in members], s=14, label=f"size {size}")
    ax_b.set_xlabel("standing height (m)")
    ax_b.set_ylabel("body mass (kg)")
    ax_b.set_title(f"{len(bodies)} bodies")
    ax_b.legend(fontsize=8)
    done = _converged(rows)
    values = [v for _, key, _ in DESIGNS for v in (r[key] for r in done)]
    bins = np.linspace(min(values, default=0.0), max(values, default=1.0), 21)
    for name, key, label in DESIGNS:
        ax_r.hist([r[key] for r in done], bins=bins, histtype="step", linewidth=1.6, color=_COLORS[name], label=label)
    ax_r.set_xlabel(f"reduction of {_short(objective)} (%)")
    ax_r.set_ylabel("body x speed")
    ax_r.set_title(f"reduction of {objective}", fontsize=10)
    ax_r.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_reduction_vs_body(rows, objective: str = PAPER_OBJECTIVE):
    """Reduction of ``objective`` with each design against standing height and against body mass."""
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2, sharey=True)
    done = _converged(rows)
    for ax, key, label in zip(axes, ("height_m", "mass_kg"), ("standing height (m)", "body mass (kg)")):
        for name, column, design_label in DESIGNS:
            ax.scatter([r[key] for r in done], [r[column] for r in done], s=12, color=_COLORS[name],
                       label=design_label, alpha=0.8)
        ax.set_xlabel(label)
    axes[0].set_ylabel(f"reduction of {_short(objective)} (%)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_loss_vs_own(rows, objective: str = PAPER_OBJECTIVE):
    """Reduction of ``objective`` with the population designs against each person's own optimum (loss =
    distance below the diagonal)."""
    fig = Figure(figsize=(5, 4.5))
    ax = fig.subplots()
    done = _converged(rows)
    own = [r["own_best_reduction_pct"] for r in done]
    for name, column, label in DESIGNS[2:]:
        ax.scatter(own, [r[column] for r in done], s=12, color=_COLORS[name], label=label, alpha=0.8)
    if own:
        line = [min(own + [0.0]), max(own)]
        ax.plot(line, line, color="0.5", linewidth=1.0, label="no loss")
    ax.set_xlabel("own optimum (the better of the two searches): reduction (%)")
    ax.set_ylabel("population design: reduction (%)")
    ax.set_title(f"reduction of {_short(objective)}", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


FIGURES = {"distributions": fig_distributions, "reduction_vs_body": fig_reduction_vs_body, "loss_vs_own": fig_loss_vs_own}


def _fmt(value, digits: int = 1) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def render_population_report(summary: dict, figures: dict[str, list[str]]) -> str:
    """``report.md`` of a population study from its summary and the written figure files."""
    red, loss = summary["reduction_pct"], summary["loss_pp"]
    objective = _objective_label(summary)
    paper = objective == PAPER_OBJECTIVE
    counts = ", ".join(f"{n} {status}" for status, n in summary["status_counts"].items())
    lines = ["# Population study", "",
             f"{summary['bodies']} bodies (height {summary['height_m']['min']:.2f}–{summary['height_m']['max']:.2f} m, "
             f"mass {summary['mass_kg']['min']:.1f}–{summary['mass_kg']['max']:.1f} kg) × "
             f"{len(summary['speeds_m_s'])} speeds ({', '.join(f'{v:g}' for v in summary['speeds_m_s'])} m/s), "
             f"{summary['gait_source']} gaits: {summary['tasks']} tasks, {counts}; "
             f"{summary['validation_passed']} gaits pass the validation against Bovi et al. (2011).", "",
             f"## Reduction of {objective} against each person's own optimum", "",
             *([] if paper else [
                 "Every design here minimizes this objective relative to its value without a device "
                 "(walkassist.device.objective), on each gait; its reduction is in the columns below.", ""]),
             "| design | gaits | median % | 10th percentile % | worst % | median loss (points) | worst loss (points) |",
             "|---|---|---|---|---|---|---|"]
    for name, _, label in TABLE:
        stats = red[name]
        lost = loss.get(name, {})
        lines.append(f"| {label} | {stats['n']} | {_fmt(stats['median'])} | {_fmt(stats['p10'])} | "
                     f"{_fmt(stats['worst'])} | {_fmt(lost.get('median'))} | "
                     f"{_fmt(lost.get('worst'))} |")
    lines += ["", "Own optimum: the paper's steps 1 (placement at a fixed stiffness) and 2 (stiffness and free "
              "length) on that body's gait at that speed, a joint search over placement, stiffness and free "
              "length on the same gait (the population designs' family), and a local polish on that gait from "
              "each population design the person wears; the best of them is the own optimum. Loss = its "
              "reduction minus the population design's, percentage points, per body and speed.", ""]
    if summary.get("tasks_failed"):
        lines += [f"{len(summary['tasks_failed'])} tasks failed on the cluster and are not in the designs or the "
                  f"statistics (a rerun tries them again): {', '.join(summary['tasks_failed'])}.", ""]
    designs = summary["designs"]
    if designs:
        lines += ["## Designs", "",
                  "Attachment points are u–v coordinates (they scale with the body); each size's free length is "
                  "`l_s = l_initial (1 + 0.1 d_s)` on each wearer.", "",
                  "| design | size | u1 | v1 cm | u2 | v2 cm | k kN/m | d_s | bodies | gaits | "
                  + ("mean Eq. 2 W |" if paper else "mean J f_0 W (objective relative to its unassisted value × "
                                                    "unassisted Eq. 2) |"),
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for key, label in (("general", "everyone"), ("sizes", "sizes")):
            d = designs[key]
            for s in d["sizes"]:
                lines.append(f"| {label} | {s['name']} | {d['u1']:.3f} | {100 * d['v1_m']:+.2f} | {d['u2']:.3f} | "
                             f"{100 * d['v2_m']:+.2f} | {s['stiffness_N_per_m'] / 1000:.2f} | {s['d_s']:+.2f} | "
                             f"{s['bodies']} | {s['gaits']} | {s['mean_objective_W']:.2f} |")
        if designs["sizes_without_bodies"]:
            lines += ["", f"Sizes nobody in this population wears (not designed): "
                          f"{', '.join(designs['sizes_without_bodies'])}."]
        lines.append("")
    lines += ["## Figures", ""]
    for name, files in figures.items():
        lines.append(f"![{name}]({files[0]})")
    timing = summary["timing_s"]
    lines += ["", f"Tasks: {summary['tasks_ran']} solved in this run, {summary['tasks_skipped']} finished earlier; "
              f"wall time of the tasks {timing['tasks_wall']:.1f} s, of the population designs "
              f"{timing['designs_wall']:.1f} s; per task {_fmt(timing['solve_mean'], 2)} s gait and "
              f"{_fmt(timing['own_design_mean'], 2)} s own optimum on average.", ""]
    return "\n".join(lines)


def write_population_report(rows, summary: dict, directory, formats=("png",)) -> dict[str, list[str]]:
    """Write the figures and ``report.md`` of a population study into ``directory``.

    Parameters
    ----------
    rows : list of dict
        One per body x speed (the columns of ``population.csv``).
    summary : dict
        The study's ``summary.json`` (its ``design_objective.label`` names what the designs reduce;
        paper Eq. 2 without it).
    directory : path
        Existing folder.
    formats : tuple of str
        Figure formats (``png``, ``pdf``, ``svg``).

    Returns
    -------
    dict
        Figure name -> files written.
    """
    directory = Path(directory)
    objective = _objective_label(summary)
    figures = {name: save_figure(make(rows, objective), directory, name, formats) for name, make in FIGURES.items()}
    (directory / "report.md").write_text(render_population_report(summary, figures), encoding="utf-8")
    return figures


__all__ = ["DESIGNS", "FIGURES", "TABLE", "fig_distributions", "fig_loss_vs_own", "fig_reduction_vs_body",
           "render_population_report", "write_population_report"]
