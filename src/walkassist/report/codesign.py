"""The co-design's report: per speed the paper's design on the fixed motion, with the gait
re-predicted, and the co-designed device and gait (``codesign.md`` and a figure per speed).

Notes
-----
What the numbers mean: every reduction is against the same unassisted *predicted* gait, and
every predicted gait is held near the normative kinematics by the prior (``tracking_weight``,
:mod:`walkassist.gait.predict`). The prior bounds how far the motion can adapt to the device:
the re-predicted and co-designed gaits change little at the default weight, and more at lighter
ones. The numbers are what the model's optimality criterion (Eq. 2 plus the regularization)
prefers; they are not measurements of how people adapt, and a lighter prior trades realism (the
validation column) for freedom to adapt.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from ..core.labels import speed_key, speed_label
from ..device import assist
from .figures import LEG_JOINTS, _cycle_axis, joint_angle_deg, joint_moment, save_figure

#: The three stages (label in tables and legends, line style).
STAGES = {"fixed_motion": ("paper's design, fixed motion", {"color": "0.15", "linestyle": "-", "linewidth": 2.4}),
          "joint_fixed_motion": ("joint design, fixed motion", {"color": "tab:green", "linestyle": ":",
                                                                "linewidth": 1.6}),
          "repredicted": ("paper's design, gait re-predicted", {"color": "tab:blue", "linestyle": "--",
                                                                 "linewidth": 1.6}),
          "codesign": ("co-designed device and gait", {"color": "tab:red", "linestyle": "-", "linewidth": 1.4})}


def codesign_figure(row):
    """Right-leg angles and the human's internal joint moments (N m/kg) of the three stages at one speed."""
    fig = Figure(figsize=(11, 6))
    axes = fig.subplots(2, 3, sharex=True)
    cases = (("fixed_motion", row.baseline, row.two_step_springs), ("repredicted", row.repredicted, row.two_step_springs),
             ("codesign", row.codesigned, row.codesign_springs))
    for key, gait, springs in cases:
        label, style = STAGES[key]
        percent = 100.0 * gait.time / gait.stride_time
        moments = assist(gait, springs).moments
        for column, joint in enumerate(LEG_JOINTS):
            axes[0, column].plot(percent, joint_angle_deg(gait, joint), label=label, **style)
            axes[1, column].plot(percent, joint_moment(moments, gait.model, joint) / gait.model.mass, **style)
    for column, joint in enumerate(LEG_JOINTS):
        _cycle_axis(axes[0, column], f"{joint} angle (deg)")
        _cycle_axis(axes[1, column], f"{joint} moment, human (N m/kg)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{row.speed:.2f} m/s: unassisted motion with the paper's springs, re-predicted, co-designed")
    fig.tight_layout()
    return fig


def _design_cell(design: dict) -> str:
    return (f"u1 {design['u1']:.3f}, v1 {100 * design['v1_m']:.1f} cm, u2 {design['u2']:.3f}, "
            f"v2 {100 * design['v2_m']:.1f} cm, k {design['stiffness_N_per_m']:.0f} N/m, "
            f"l_s {design['free_length_m']:.4f} m")


def codesign_markdown(record: dict, files: dict | None = None) -> str:
    """``codesign.md`` from a ``codesign.json`` record (:meth:`~walkassist.optimize.CodesignResult.as_dict`).

    Parameters
    ----------
    record : dict
    files : dict, optional
        Speed label -> figure file names, linked under each table.
    """
    files = files or {}
    settings = record.get("settings", {})
    lines = ["# Device in the loop", "",
             f"Prior weight (tracking_weight) {settings.get('tracking_weight')}, {settings.get('nodes')} mesh "
             "intervals per half cycle. Reductions of paper Eq. 2 (the human's net joint moments, exact spring "
             "law) against the same unassisted predicted gait; changes are RMS over the cycle and the 8 joints "
             "against that gait.", ""]
    for key, row in record["speeds"].items():
        lines += [f"## {key} m/s", "",
                  f"Unassisted Eq. 2: {row['baseline_objective_W']:.2f} W.", "",
                  "| method | Eq. 2 (W) | reduction (%) | design | angles (RMS deg) | moments (RMS N m/kg) | validation |",
                  "|---|---|---|---|---|---|---|"]
        designs = {"codesign": row["codesign_design"], "joint_fixed_motion": row.get("joint_design")}
        for stage, (label, _) in STAGES.items():
            if stage not in row["stages"]:
                continue
            s = row["stages"][stage]
            design = designs.get(stage) or row["two_step_design"]
            reduction = row[f"{stage}_reduction_pct"]
            verdict = {True: "passed", False: "failed", None: "n/a"}[s["validation_passed"]]
            lines.append(f"| {label} | {s['objective_W']:.2f} | {reduction:.2f} | {_design_cell(design)} | "
                         f"{s['angles_rms_deg']:.2f} | {s['moments_rms_N_m_per_kg']:.3f} | {verdict} |")
        lines += _metabolic_lines(row)
        lines += _normative_lines(row.get("normative"))
        for name in files.get(key, []):
            if name.endswith(".png"):
                lines += ["", f"![{key} m/s]({name})"]
        lines.append("")
    if record.get("prior_sweep"):
        lines += ["## The prior's weight", "",
                  "Each weight with its own unassisted gaits (the baseline of its reductions) and step 2; the same "
                  "step-1 placement. Angle changes: RMS against that weight's unassisted gait.", "",
                  "| prior weight | speed (m/s) | unassisted Eq. 2 (W) | fixed motion (%) | re-predicted (%) | "
                  "co-designed (%) | angles re-predicted / co-designed (RMS deg) | validation unassisted / "
                  "co-designed |", "|---|---|---|---|---|---|---|---|"]
        verdict = {True: "passed", False: "failed", None: "n/a"}
        for weight, rows in record["prior_sweep"].items():
            for key, r in rows.items():
                lines.append(f"| {weight} | {key} | {r['baseline_objective_W']:.2f} | "
                             f"{r['fixed_motion_reduction_pct']:.2f} | {r['repredicted_reduction_pct']:.2f} | "
                             f"{r['codesign_reduction_pct']:.2f} | {r['repredicted_angles_rms_deg']:.2f} / "
                             f"{r['codesign_angles_rms_deg']:.2f} | {verdict[r['baseline_validation_passed']]} / "
                             f"{verdict[r['codesign_validation_passed']]} |")
        lines.append("")
    lines += _shared_lines(record.get("shared")) + _band_search_lines(record.get("band_search"))
    lines += ["## What the numbers can and cannot mean", "",
              "Every gait here is a prediction held near the normative kinematics by the prior; the prior bounds "
              "how much the motion can adapt to the device. The re-predicted and co-designed rows say which "
              "motion and device the model's criterion (Eq. 2 plus the regularization) prefers within that bound, "
              "not how people adapt; a lighter prior lets the motion adapt more and weakens the realism that the "
              "validation column checks. The co-design starts at the paper's design with the gait re-predicted, "
              "so its objective (Eq. 2 plus the regularization) can only be lower or equal; Eq. 2 alone usually "
              "follows. Its points stay in the step-1 bands of their pair.", ""]
    return "\n".join(lines)


def _metabolic_lines(row: dict) -> list[str]:
    """The device's effect on the metabolic cost (muscle-driven body): with the gait re-predicted and
    co-designed; at fixed motion the muscles keep the unassisted solution, so no number there."""
    if "baseline_cost_of_transport_J_per_kg_m" not in row:
        return []
    stages = row["stages"]
    return ["", f"Metabolic cost of transport (muscle-driven body), unassisted "
                f"{row['baseline_cost_of_transport_J_per_kg_m']:.3f} J/(kg m) (net "
                f"{row['baseline_net_cost_of_transport_J_per_kg_m']:.3f}): with the paper's design and the gait "
                f"re-predicted {stages['repredicted']['cost_of_transport_J_per_kg_m']:.3f} J/(kg m), "
                f"**{row['repredicted_metabolic_reduction_pct']:.2f} %** less (net "
                f"{row['repredicted_net_metabolic_reduction_pct']:.2f} %); co-designed "
                f"{stages['codesign']['cost_of_transport_J_per_kg_m']:.3f} J/(kg m), "
                f"**{row['codesign_metabolic_reduction_pct']:.2f} %** less (net "
                f"{row['codesign_net_metabolic_reduction_pct']:.2f} %). The Eq. 2 rows above are the paper's "
                "measure on the same motions."]


def _percent(value) -> str:
    return "n/a" if value is None else f"{value:.0f} %"


def _normative_lines(worn: dict | None) -> list[str]:
    """The devices worn by the normative adult (:func:`~walkassist.study.codesign.on_normative`)."""
    if not worn:
        return []
    joint = (f"the joint design {worn['joint_reduction_pct']:.2f} % (transfer {_percent(worn['joint_transfer_pct'])}), "
             if "joint_reduction_pct" in worn else "")
    return ["", f"Worn by the normative adult (Bovi et al. 2011, the data's moments; Eq. 2 "
                f"{worn['baseline_objective_W']:.2f} W): the paper's design {worn['two_step_reduction_pct']:.2f} % "
                f"(transfer {_percent(worn['two_step_transfer_pct'])}), {joint}the co-designed device "
                f"{worn['codesign_reduction_pct']:.2f} % (transfer {_percent(worn['codesign_transfer_pct'])}), "
                f"against {worn['own_reduction_pct']:.2f} % of the adult's own two-step design."]


def _shared_lines(shared: dict | None) -> list[str]:
    """The one-device-for-all-speeds section (:meth:`~walkassist.optimize.CodesignResult.shared_summary`)."""
    if not shared:
        return []
    verdict = {True: "passed", False: "failed", None: "n/a"}
    lines = ["## One device for all speeds", "",
             "The paper's general design (Eq. 5: one stiffness and free length for all speeds) on the fixed "
             "motions and with the gaits re-predicted, and one device co-designed with the gaits of all speeds in "
             "one optimization (the mean of the speeds' objectives). Mean reduction: the mean Eq. 2 over the "
             "speeds against the mean unassisted Eq. 2.", "",
             f"- general design: {_design_cell(shared['general_design'])}",
             f"- co-designed: {_design_cell(shared['codesign_design'])}", "",
             "| speed (m/s) | fixed motion (%) | re-predicted (%) | co-designed (%) | angles re-predicted / "
             "co-designed (RMS deg) | validation co-designed | normative adult: general / co-designed (%) |",
             "|---|---|---|---|---|---|---|"]
    for key, row in shared["speeds"].items():
        stages = row["stages"]
        worn = row.get("normative")
        on_adult = "n/a" if not worn else f"{worn['two_step_reduction_pct']:.2f} / {worn['codesign_reduction_pct']:.2f}"
        lines.append(f"| {key} | {row['fixed_motion_reduction_pct']:.2f} | {row['repredicted_reduction_pct']:.2f} | "
                     f"{row['codesign_reduction_pct']:.2f} | {stages['repredicted']['angles_rms_deg']:.2f} / "
                     f"{stages['codesign']['angles_rms_deg']:.2f} | "
                     f"{verdict[stages['codesign']['validation_passed']]} | {on_adult} |")
    lines += [f"| mean | {shared['fixed_motion_mean_reduction_pct']:.2f} | "
              f"{shared['repredicted_mean_reduction_pct']:.2f} | {shared['codesign_mean_reduction_pct']:.2f} | | | |", "",
              f"The same variables optimized together on the fixed motions (no change of the gaits): mean "
              f"reduction {shared['joint_fixed_motion_mean_reduction_pct']:.2f} % "
              f"({_design_cell(shared['joint_design'])}).", ""]
    return lines


def _band_search_lines(search: dict | None) -> list[str]:
    """The band-pair section (:meth:`~walkassist.optimize.CodesignResult.band_search_summary`)."""
    if not search:
        return []
    lines = ["## Other band pairs", "",
             "Step 1 restricted to each pair of bands on the placement gait (Eq. 2 reduction at its fixed "
             "stiffness), and the co-design in the searched pairs, each from its own step 1 and step 2.", "",
             "| band pair | step 1 reduction (%) |", "|---|---|"]
    lines += [f"| {'-'.join(e['bodies'])} | {e['reduction_pct']:.2f} |" for e in search["ranking"]]
    lines += ["", "| band pair | speed (m/s) | fixed motion (%) | re-predicted (%) | co-designed (%) |",
              "|---|---|---|---|---|"]
    for label, pair in search["pairs"].items():
        for key, row in pair["speeds"].items():
            if row.get("status") == "failed":
                lines.append(f"| {label} | {key} | failed: {row['error']} | | |")
            else:
                lines.append(f"| {label} | {key} | {row['fixed_motion_reduction_pct']:.2f} | "
                             f"{row['repredicted_reduction_pct']:.2f} | {row['codesign_reduction_pct']:.2f} |")
    lines += [""] + [f"- {key} m/s: lowest co-designed Eq. 2 in {best['pair']} ({best['codesign_reduction_pct']:.2f} %)"
                     for key, best in search["best"].items()] + [""]
    return lines


def write_codesign_report(result, directory, formats=("png",)) -> dict:
    """Write a figure per speed and ``codesign.md`` into ``directory``; returns speed label -> files."""
    directory = Path(directory)
    files = {}
    for v, row in result.speeds.items():
        files[speed_key(v)] = save_figure(codesign_figure(row), directory, f"codesign_{speed_label(v)}", formats)
    (directory / "codesign.md").write_text(codesign_markdown(result.as_dict(), files), encoding="utf-8")
    return files

