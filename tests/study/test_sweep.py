"""``walkassist sweep``: bad device descriptions and sweep values are one-line errors naming the key,
with nothing written; the measured data sets; one small sweep end to end (slow)."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from walkassist.cli import cli
from walkassist.errors import InputError
from walkassist.gait import Gait, validate
from walkassist.study import load_config
from walkassist.study.measured import measured_points, measured_studies

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _run(*args):
    return CliRunner().invoke(cli, ["sweep", *args], catch_exceptions=False)


def _config(tmp_path, replacements=(), extra=""):
    text = (EXAMPLES / "nuckols2020.toml").read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "sweep.toml"
    path.write_text(text + extra)
    return path


@pytest.mark.parametrize("replacements, field", [
    ((('kind = "rotary"', 'kind = "torsion"'),), "devices[0].kind"),
    ((("stiffness_N_m_per_rad = 50.0", "stiffness_N_m_per_rad = -50.0"),), "devices[0].stiffness_N_m_per_rad"),
    ((('joint = "ankle_angle"', 'joint = "wrist"'),), "devices[0].joint"),
    ((('clutch = {engage = "foot_flat", release = "toe_off", width_pct = 2.0}',
       'clutch = {engage_pct = 105.0, release_pct = 60.0}'),), "devices[0].clutch.engage_pct"),
    ((('device = "ankle_exo"', 'device = "knee_exo"'),), "sweep.device"),
    ((("stiffness = [0.0, 50.0, 100.0, 150.0, 250.0]", "stiffness = [0.0, -50.0]"),), "sweep.stiffness[1]"),
    ((('measured = "nuckols2020"', 'measured = "smith2030"'),), "sweep.measured"),
])
def test_bad_descriptions_are_one_line_errors_and_nothing_is_written(tmp_path, replacements, field):
    out = tmp_path / "out"
    result = _run("--config", str(_config(tmp_path, replacements)), "--out", str(out))
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and field in lines[0], result.stderr
    assert not out.exists()


def test_bad_options_are_errors_before_any_solve(tmp_path):
    config = _config(tmp_path)
    for args, field in ((("--stiffness", "0,fifty"), "--stiffness"), (("--speeds", "1.25,3.0"), "speed"),
                        (("--device", "hip"), "--device"), (("--stiffness", "0,-1"), "--stiffness")):
        out = tmp_path / "out"
        result = _run("--config", str(config), *args, "--out", str(out))
        assert result.exit_code == 2 and field in result.stderr, (args, result.stderr)
        assert not out.exists()
    occupied = tmp_path / "occupied"
    occupied.mkdir()
    (occupied / "notes.txt").write_text("mine")
    result = _run("--config", str(config), "--out", str(occupied))
    assert result.exit_code == 2 and "sweep.json" in result.stderr
    assert sorted(p.name for p in occupied.iterdir()) == ["notes.txt"]


def test_the_examples_and_the_measured_data_sets():
    assert measured_studies() == ["collins2015", "nuckols2020"]
    for name in ("nuckols2020", "collins2015"):
        config = load_config(EXAMPLES / f"{name}.toml")
        assert config.sweep.measured == name
        points = measured_points(name)
        assert points and all(p.source for p in points)
    nuckols = measured_points("nuckols2020")
    measured = {(p.speed, p.stiffness): p.value for p in nuckols
                if p.quantity == "metabolic_change_pct" and p.relation == "measured"}
    assert measured == {(1.25, 50.0): -4.2, (1.75, 50.0): -4.7}  # DESIGN.md and the paper's abstract
    assert len([p for p in nuckols if p.quantity == "metabolic_change_pct"]) == 15
    with pytest.raises(InputError) as caught:
        measured_points("missing.csv", EXAMPLES)
    assert caught.value.field == "sweep.measured"


@pytest.mark.slow
def test_a_small_sweep_end_to_end(tmp_path):
    """One speed, stiffness 0 and 100 N m/rad, 30 intervals: the table, the figure, the gaits; the
    condition at 0 is the unassisted gait, the clutched spring carries load and takes ankle moment
    off the human."""
    out = tmp_path / "sweep"
    result = _run("--config", str(EXAMPLES / "nuckols2020.toml"), "--stiffness", "0,100", "--speeds", "1.25",
                  "--nodes", "30", "--out", str(out), "--quiet")
    assert result.exit_code == 0, result.output
    record = json.loads((out / "sweep.json").read_text())
    rows = {r["stiffness"]: r for r in record["conditions"]}
    assert rows[0.0]["status"] == "unassisted" and rows[0.0]["values"]["eq2_change_pct"] == 0.0
    assisted = rows[100.0]
    assert assisted["status"] == "solved"
    assert assisted["values"]["device_peak_load_per_kg"] > 0.1
    assert assisted["values"]["ankle_peak_moment_change_pct"] < -5.0
    assert assisted["values"]["metabolic_change_pct"] is None  # torque-driven
    assert (out / "sweep.csv").read_text().count("\n") == 3
    assert sorted(p.name for p in (out / "gaits").iterdir()) == ["1.25_k100", "1.25_unassisted"]
    # each condition's verdict is that of its saved gait, in sweep.json and sweep.csv
    table = list(csv.DictReader((out / "sweep.csv").read_text().splitlines()))
    for folder, k in (("1.25_unassisted", 0.0), ("1.25_k100", 100.0)):
        verdict = validate(Gait.load(out / "gaits" / folder))
        assert rows[k]["info"]["validation"] == {"passed": verdict.passed, "failures": verdict.failures}
        assert next(r for r in table if float(r["stiffness_N_m_per_rad"]) == k)["validation_passed"] == \
            str(verdict.passed).lower()
    assert any((out / f"sweep.{f}").is_file() for f in ("png", "pdf"))
    assert np.isfinite(record["wall_time_s"])


def _result(values):
    """A sweep result with Eq. 2 changes ``values[(speed, stiffness)]`` and the Nuckols points."""
    from walkassist.report.sweep import SweepResult, SweepRow

    rows = [SweepRow(v, k, "unassisted" if k == 0 else "solved", {"eq2_change_pct": change, "metabolic_change_pct": None,
                                                                   "ankle_peak_moment_change_pct": change,
                                                                   "device_peak_load_per_kg": k / 250.0})
            for (v, k), change in sorted(values.items())]
    return SweepResult("ankle_exo", "N m/rad", {}, [], rows, measured_points("nuckols2020"), {"actuation": "torques"})


def test_conditions_failing_the_validation_are_listed_unassisted_first():
    from walkassist.report.sweep import SweepResult, SweepRow, sweep_figure

    fail = {"passed": False, "failures": ["cadence 14.5 % above", "stride length 12.6 % below"]}
    rows = [SweepRow(1.25, 0.0, "unassisted", {}, {"validation": {"passed": True, "failures": []}}),
            SweepRow(1.25, 50.0, "solved", {}, {"validation": {"passed": None, "failures": []}}),
            SweepRow(1.75, 0.0, "unassisted", {}, {"validation": fail}),
            SweepRow(1.75, 50.0, "solved", {}, {"validation": fail}),
            SweepRow(1.75, 100.0, "failed: Infeasible_Problem_Detected", {}, {"error": "..."})]
    result = SweepResult("ankle_exo", "N m/rad", {}, [], rows, [], {"actuation": "muscles"})
    assert result.failing_validation() == [
        "1.75 m/s unassisted: cadence 14.5 % above; stride length 12.6 % below",
        "1.75 m/s stiffness 50 N m/rad: cadence 14.5 % above; stride length 12.6 % below"]
    table = list(csv.DictReader(result.csv_text().splitlines()))
    assert [r["validation_passed"] for r in table] == ["true", "", "false", "false", ""]
    # the figure marks the failing conditions that have a value: here the two 1.75 m/s rows
    for row in rows:
        row.values.update({"eq2_change_pct": -row.stiffness / 50.0} if row.status != "failed: Infeasible_Problem_Detected"
                          else {})
    figure = sweep_figure(result)
    crosses = [line for line in figure.axes[0].get_lines() if line.get_marker() == "x"]
    assert len(crosses) == 1 and list(crosses[0].get_xdata()) == [0.0, 50.0]


def test_the_comparison_with_the_measured_changes(tmp_path):
    from walkassist.report.sweep import measured_comparison, sweep_figure

    stiffness = (0.0, 50.0, 100.0, 150.0, 250.0)
    # 1.25 and 1.75: best at 50 then worse; 1.50: no reduction anywhere (the measured pattern)
    shape = {0.0: 0.0, 50.0: -4.0, 100.0: -2.0, 150.0: 0.5, 250.0: 3.0}
    values = {(v, k): (shape[k] if v != 1.5 else abs(shape[k])) for v in (1.25, 1.5, 1.75) for k in stiffness}
    comparison = measured_comparison(_result(values), "eq2_change_pct")
    assert comparison["compared"] == 15
    # -2 % at 100 N m/rad counts as a reduction where none was significant: 2 of 15 disagree
    assert comparison["agree"] == 13
    for speed in ("1.25", "1.75"):
        entry = comparison["speeds"][speed]
        assert entry["best_measured"] == entry["best_predicted"] == 50.0
        assert entry["ratio_at_measured_best"] == pytest.approx(4.0 / (4.2 if speed == "1.25" else 4.7))
    assert comparison["speeds"]["1.50"]["best_measured"] == 0.0
    monotonic = {(v, k): -k / 10.0 for v in (1.25, 1.5, 1.75) for k in stiffness}
    worse = measured_comparison(_result(monotonic), "eq2_change_pct")
    assert worse["speeds"]["1.25"]["best_predicted"] == 250.0 and not worse["speeds"]["1.25"]["best_within_neighbour"]
    figure = sweep_figure(_result(values))
    assert len(figure.axes) == 6
    figure.savefig(tmp_path / "sweep.png")
