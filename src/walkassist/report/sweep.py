"""A stiffness sweep's result (typed) and its table, record and figure (``walkassist sweep``).

The study layer (:mod:`walkassist.study.sweep`) computes the conditions; this module renders what
it is handed: ``sweep.csv`` (one row per speed and stiffness, units in the column names),
``sweep.json`` (the same with the settings, every condition's solver summary and the measured
points) and the figure ``sweep.<format>``: the predicted change of Eq. 2, of the metabolic cost
(muscle-driven predictions only), of the device's peak load and of the biological peak joint
moments against stiffness, one line per speed, with the measured points the configuration names.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

from matplotlib.figure import Figure

from .figures import save_figure, speed_colors

#: The leg joints whose biological peak moments a sweep reports.
SWEEP_JOINTS = ("hip", "knee", "ankle")
#: File names of a sweep's result folder; ``sweep.json`` marks a sweep result (replaced by a rerun).
SWEEP_FILE = "sweep.json"
SWEEP_TABLE = "sweep.csv"


@dataclass(frozen=True)
class MeasuredPoint:
    """One measured value of a device experiment (``data/device_experiments/measured.csv``).

    Attributes
    ----------
    study : str
    speed : float
        m/s.
    stiffness : float or None
        In ``unit``; None when the paper's value is not known here.
    unit : str
    quantity : str
        A :class:`SweepRow` value key (``metabolic_change_pct``, ``ankle_peak_moment_change_pct``,
        ``device_peak_torque_N_m_per_kg``).
    value, sd : float or None
    relation : str
        ``"measured"``, ``"not_reduced"`` (no significant reduction; no value) or ``"reference"``.
    source : str
        Where in the paper the value is.
    """

    study: str
    speed: float
    stiffness: float | None
    unit: str
    quantity: str
    value: float | None
    sd: float | None
    relation: str
    source: str


@dataclass
class SweepRow:
    """One condition of a sweep: a speed and a stiffness of the swept device.

    Attributes
    ----------
    speed : float
        m/s.
    stiffness : float
        The swept device's stiffness (N m/rad or N/m).
    status : str
        ``"unassisted"`` (stiffness 0: the unassisted prediction itself), ``"solved"`` or
        ``"failed: <solver status>"`` (no values).
    values : dict
        Quantity -> value (units in the keys; changes in % of the unassisted gait at that speed);
        None where not computed (a metabolic cost of a torque-driven prediction).
    info : dict
        The solve: iterations, time, start, the clutch window's changes, the devices as worn.
    """

    speed: float
    stiffness: float
    status: str
    values: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)


@dataclass
class SweepResult:
    """A stiffness sweep (module docstring).

    Attributes
    ----------
    device : str
        The swept device's name (its ``[[devices]]`` table).
    unit : str
        Its stiffness unit.
    description : dict
        Its ``[[devices]]`` table.
    worn : list of dict
        The further devices worn at their own stiffness (their tables).
    rows : list of SweepRow
        Speed-major, stiffness ascending.
    measured : list of MeasuredPoint
    settings : dict
        Body, mesh, objective and the actuation of the predictions.
    wall_time_s : float
    """

    device: str
    unit: str
    description: dict
    worn: list
    rows: list
    measured: list
    settings: dict
    wall_time_s: float = 0.0

    @property
    def speeds(self) -> list[float]:
        return sorted({r.speed for r in self.rows})

    @property
    def stiffnesses(self) -> list[float]:
        return sorted({r.stiffness for r in self.rows})

    def row(self, speed: float, stiffness: float) -> SweepRow:
        return next(r for r in self.rows if r.speed == speed and r.stiffness == stiffness)

    def columns(self) -> list[str]:
        """The value keys of the table, in order."""
        keys: list[str] = []
        for r in self.rows:
            keys += [k for k in r.values if k not in keys]
        return keys

    def failing_validation(self) -> list[str]:
        """One line per condition whose gait fails the motion validation (:func:`walkassist.gait.validate`),
        the unassisted ones first: ``"1.75 m/s unassisted: cadence ...; stride length ..."``."""
        lines = []
        for r in sorted(self.rows, key=lambda r: r.status != "unassisted"):
            record = r.info.get("validation", {})
            if record.get("passed") is False:
                what = "unassisted" if r.status == "unassisted" else f"stiffness {r.stiffness:g} {self.unit}"
                lines.append(f"{r.speed:g} m/s {what}: {'; '.join(record['failures'])}")
        return lines

    def as_dict(self) -> dict:
        record = {"device": self.device, "stiffness_unit": self.unit, "description": self.description,
                  "worn": self.worn, "settings": self.settings, "wall_time_s": self.wall_time_s,
                  "conditions": [asdict(r) for r in self.rows], "measured": [asdict(m) for m in self.measured]}
        if self.measured and all(not r.status.startswith("failed") for r in self.rows):
            record["comparison"] = {key: measured_comparison(self, key)
                                    for key in ("metabolic_change_pct", "eq2_change_pct")}
        return record

    @classmethod
    def from_dict(cls, record: dict) -> "SweepResult":
        """The result of its :meth:`as_dict` record (``sweep.json``)."""
        rows = [SweepRow(c["speed"], c["stiffness"], c["status"], c["values"], c["info"]) for c in record["conditions"]]
        measured = [MeasuredPoint(**m) for m in record["measured"]]
        return cls(record["device"], record["stiffness_unit"], record["description"], record["worn"], rows, measured,
                   record["settings"], record["wall_time_s"])

    def csv_text(self) -> str:
        """``sweep.csv``: one row per condition, units in the column names."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        keys = self.columns()
        writer.writerow(["speed_m_s", f"stiffness_{_unit_key(self.unit)}", "status", "validation_passed", *keys])
        for r in self.rows:
            passed = r.info.get("validation", {}).get("passed")
            writer.writerow([f"{r.speed:g}", f"{r.stiffness:g}", r.status, "" if passed is None else str(passed).lower(),
                             *("" if r.values.get(k) is None else f"{r.values[k]:.6g}" for k in keys)])
        return buffer.getvalue()

    def table(self, keys=("eq2_change_pct", "eq2_change_same_basin_pct", "metabolic_change_pct",
                          "ankle_peak_moment_change_pct", "device_peak_load_per_kg")) -> str:
        """A text table of the main quantities (for the terminal)."""
        header = f"{'speed':>6} {'k (' + self.unit + ')':>12} " + " ".join(f"{k:>28}" for k in keys)
        lines = [header]
        for r in self.rows:
            cells = []
            for k in keys:
                value = r.values.get(k)
                cells.append(f"{'-' if value is None else f'{value:.2f}':>28}" if not r.status.startswith("failed")
                             else f"{r.status:>28}")
            lines.append(f"{r.speed:6.2f} {r.stiffness:12g} " + " ".join(cells))
        return "\n".join(lines)

    def write(self, folder, formats=("png",)) -> None:
        """Write ``sweep.json``, ``sweep.csv`` and the figure into ``folder`` (an existing directory)."""
        folder = Path(folder)
        (folder / SWEEP_FILE).write_text(json.dumps(self.as_dict(), indent=1, allow_nan=False) + "\n", encoding="utf-8")
        (folder / SWEEP_TABLE).write_text(self.csv_text(), encoding="utf-8")
        save_figure(sweep_figure(self), folder, "sweep", formats)


#: A predicted change within this band (%) counts as "no change": the sign of a condition whose
#: measured change is not a significant reduction (about the standard error of a metabolic
#: measurement on a treadmill).
NO_CHANGE_PCT = 1.0


def measured_comparison(result: SweepResult, key: str = "metabolic_change_pct") -> dict:
    """The prediction ``key`` (a change in %) against the measured metabolic changes: per condition
    with a measured point, whether the signs agree (a measured reduction: predicted below
    ``-NO_CHANGE_PCT``; no significant reduction: predicted above it; the reference: 0), per speed the
    best tested stiffness predicted and measured and the predicted saving at the measured best.

    Returns
    -------
    dict
        ``conditions`` (speed, stiffness, measured relation and value, predicted, agree),
        ``agree`` and ``compared`` counts, ``speeds`` (best measured and predicted, neighbours in
        the tested list, the ratio of the savings at the measured best), ``best_springs`` (a measured
        best saving without its stiffness against the best predicted one), ``quantity``.
    """
    stiffnesses = result.stiffnesses
    conditions, speeds = [], {}
    for m in result.measured:
        if m.quantity != "metabolic_change_pct" or m.stiffness is None or m.speed not in result.speeds \
                or m.stiffness not in stiffnesses:
            continue
        row = result.row(m.speed, m.stiffness)
        predicted = row.values.get(key)
        if m.relation == "reference":
            agree = predicted is not None and abs(predicted) <= NO_CHANGE_PCT
        elif m.relation == "measured":
            agree = predicted is not None and (predicted < -NO_CHANGE_PCT if m.value < 0 else predicted > -NO_CHANGE_PCT)
        else:
            agree = predicted is not None and predicted >= -NO_CHANGE_PCT
        conditions.append({"speed_m_s": m.speed, "stiffness": m.stiffness, "measured": m.relation,
                           "measured_value": m.value, "predicted": predicted, "agree": bool(agree)})
    for v in result.speeds:
        measured = {c["stiffness"]: (c["measured_value"] if c["measured"] == "measured" else 0.0)
                    for c in conditions if c["speed_m_s"] == v}
        predicted = {k: result.row(v, k).values.get(key) for k in stiffnesses}
        if not measured or any(p is None for p in predicted.values()):
            continue
        best_measured = min(measured, key=lambda k: (measured[k], k))
        best_predicted = min(predicted, key=lambda k: (predicted[k], k))
        i, j = stiffnesses.index(best_measured), stiffnesses.index(best_predicted)
        saving = measured[best_measured]
        speeds[f"{v:.2f}"] = {"best_measured": best_measured, "best_predicted": best_predicted,
                              "best_within_neighbour": abs(i - j) <= 1,
                              "predicted_at_measured_best": predicted[best_measured],
                              "ratio_at_measured_best": (predicted[best_measured] / saving if saving < 0 else None)}
    best_springs = []
    for m in result.measured:  # a best spring whose stiffness is not known here: the savings alone
        if m.quantity == "metabolic_change_pct" and m.stiffness is None and m.value is not None \
                and m.speed in result.speeds:
            predicted = {k: result.row(m.speed, k).values.get(key) for k in stiffnesses}
            if all(p is not None for p in predicted.values()):
                best = min(predicted, key=lambda k: (predicted[k], k))
                best_springs.append({"study": m.study, "speed_m_s": m.speed, "measured": m.value, "sd": m.sd,
                                     "best_predicted": best, "predicted_at_best": predicted[best],
                                     "ratio": predicted[best] / m.value if m.value < 0 else None})
    return {"quantity": key, "no_change_band_pct": NO_CHANGE_PCT, "conditions": conditions,
            "agree": sum(c["agree"] for c in conditions), "compared": len(conditions), "speeds": speeds,
            "best_springs": best_springs}


def load_sweep(folder) -> SweepResult:
    """The sweep result of a sweep folder (its ``sweep.json``)."""
    return SweepResult.from_dict(json.loads((Path(folder) / SWEEP_FILE).read_text(encoding="utf-8")))


def _unit_key(unit: str) -> str:
    return unit.replace(" ", "_").replace("/", "_per_")


def _panel(ax, result: SweepResult, key: str, title: str, ylabel: str, colors, style: str = "-o",
           label: str = "predicted", zero: bool = True, mark_invalid: bool = True) -> bool:
    """One quantity against stiffness per speed; False if no condition has it. With ``zero``, the
    unassisted condition's 0 starts every line (a quantity the unassisted gait has not). With
    ``mark_invalid``, a cross marks each condition whose gait fails the motion validation."""
    drawn = False
    invalid_labelled = False
    for v in result.speeds:
        points = [(r.stiffness, r.values.get(key)) for r in result.rows if r.speed == v and r.values.get(key) is not None]
        if zero and points and all(r.stiffness != 0.0 for r in result.rows if r.speed == v and r.values.get(key) is not None):
            points = [(0.0, 0.0)] + points
        if points:
            k, y = zip(*points)
            ax.plot(k, y, style, color=colors[v], markersize=4, label=f"{v:.2f} m/s {label}")
            drawn = True
        failing = [(r.stiffness, r.values[key]) for r in result.rows if r.speed == v and r.values.get(key) is not None
                   and r.info.get("validation", {}).get("passed") is False]
        if mark_invalid and failing:
            k, y = zip(*failing)
            ax.plot(k, y, "x", color="k", markersize=8, markeredgewidth=1.4,
                    label=None if invalid_labelled else "gait fails the validation")
            invalid_labelled = True
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(f"stiffness ({result.unit})")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    return drawn


def _measured(ax, result: SweepResult, quantity: str, colors, label_prefix: str = "measured") -> None:
    """The measured points of ``quantity``: filled markers with error bars (measured), open markers at
    0 (no significant reduction reported), a dashed line with a band for a value without a stiffness."""
    labelled = set()
    for m in result.measured:
        if m.quantity != quantity or m.relation == "reference" or m.speed not in colors:
            continue
        color = colors[m.speed]
        label = f"{label_prefix} {m.study}, {m.speed:.2f} m/s"
        if m.stiffness is None and m.value is not None:
            ax.axhline(m.value, color=color, linestyle="--", linewidth=1.2,
                       label=f"{label} (best spring; stiffness not known here)")
            if m.sd is not None:
                ax.axhspan(m.value - m.sd, m.value + m.sd, color=color, alpha=0.12)
        elif m.relation == "not_reduced" and m.stiffness is not None:
            key = (m.study, m.speed, "open")
            ax.plot([m.stiffness], [0.0], "o", markerfacecolor="none", markeredgecolor=color, markersize=8,
                    label=None if key in labelled else f"{label}: no significant reduction")
            labelled.add(key)
        elif m.value is not None and m.stiffness is not None:
            key = (m.study, m.speed, "filled")
            ax.errorbar([m.stiffness], [m.value], yerr=None if m.sd is None else [m.sd], fmt="s", color=color,
                        markersize=8, markeredgecolor="k", label=None if key in labelled else label)
            labelled.add(key)


def sweep_figure(result: SweepResult) -> Figure:
    """The sweep's figure (module docstring)."""
    colors = speed_colors(result.speeds)
    fig = Figure(figsize=(15, 8.5), constrained_layout=True)
    axes = fig.subplots(2, 3)
    _panel(axes[0, 0], result, "eq2_change_pct", "Eq. 2 (positive joint power), predicted", "change (%)", colors)
    _panel(axes[0, 0], result, "eq2_change_same_basin_pct", "Eq. 2 (positive joint power), predicted", "change (%)",
           colors, ":", "against the unassisted optimum of the same basin", mark_invalid=False)
    _measured(axes[0, 0], result, "metabolic_change_pct", colors, "measured metabolic change,")
    if _panel(axes[0, 1], result, "metabolic_change_pct", "metabolic cost, predicted", "change (%)", colors):
        _measured(axes[0, 1], result, "metabolic_change_pct", colors)
    else:
        axes[0, 1].text(0.5, 0.5, "not predicted: a torque-driven body has no metabolic cost\n"
                                  "(measured points on the Eq. 2 panel)", ha="center", va="center",
                        transform=axes[0, 1].transAxes, fontsize=9, color="0.4")
    load = "device_peak_load_per_kg"
    unit = "N m/kg" if "rad" in result.unit else "N/kg"
    _panel(axes[0, 2], result, load, "device peak torque" if "rad" in result.unit else "device peak force",
           f"peak ({unit})", colors)
    _measured(axes[0, 2], result, "device_peak_torque_N_m_per_kg" if "rad" in result.unit else "device_peak_force_N_per_kg",
              colors)
    for ax, joint in zip(axes[1], SWEEP_JOINTS):
        _panel(ax, result, f"{joint}_peak_moment_change_pct", f"biological peak {joint} moment (right leg)",
               "change (%)", colors)
        _measured(ax, result, f"{joint}_peak_moment_change_pct", colors)
    for ax in axes.ravel():
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    fig.suptitle(f"{result.device}: stiffness sweep with the gait re-predicted ({result.settings.get('actuation', '')})")
    return fig


def finite(value) -> float | None:
    """``value`` as a float, None for a missing or non-finite one (JSON has no NaN)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


