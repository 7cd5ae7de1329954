"""The whole study pipeline (`walkassist reproduce`): stages, continuation, summary, resume, --force.

The end-to-end tests run the real pipeline once on a coarse configuration (25 nodes per half
cycle, 1.3 and 1.5 m/s, coarse design searches, PNG only) and once more in child processes (interrupted,
then resumed with another job count); the other tests check the stage graph and fingerprints
without solving anything.
"""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest

import walkassist
from walkassist.errors import InputError
from walkassist.formats import read_table
from walkassist.model import JOINT_NAMES
from walkassist.model.power import positive_power
from walkassist.optimize.stiffness import designs_at_bounds
from walkassist.report import PAPER_FINDINGS
from walkassist.study import (
    build_stages,
    continuation_plan,
    default_config,
    gait_stage_name,
    load_config,
    predict_settings,
    run,
    speed_key,
    validate_config,
)
from walkassist.study.stages import MARKER, fingerprint, read_marker

#: The coarsest setting found to converge at both speeds (IPOPT Solve_Succeeded) in about 40 s;
#: with continuation, so that the end-to-end run covers both kinds of gait stage; a single optimum per
#: speed (the design over the optima has its own study in test_spread.py).
COARSE = {"speeds_m_s": [1.3, 1.5], "nodes": 25, "continuation": True, "optima_margin_pct": 0.0}
#: Cells per u axis of the coarse study's step 1 and design landscapes: two cells per band. The stages,
#: files and the report's figures are covered; the searches themselves are checked against brute force
#: at their own resolutions in tests/optimize (with step 1 at 20 and landscapes computed apart at 40, step 1
#: and the landscapes on both gait sources took ~75 % of this study's CPU time, measured 2026-12-24; at equal
#: resolutions the landscapes are read off step 1).
COARSE_DESIGN_RESOLUTION = 10


def coarse_config(**gait):
    data = default_config().model_dump(mode="json")
    data["gait"].update({**COARSE, **gait})
    data["placement"].update({"resolution": COARSE_DESIGN_RESOLUTION, "landscape_resolution": COARSE_DESIGN_RESOLUTION})
    data["report"]["formats"] = ["png"]
    return validate_config(data)


def fingerprints(config) -> dict[str, str]:
    """Every stage's fingerprint, chained through the upstream stages as run_stages does."""
    data = config.model_dump(mode="json")
    out: dict[str, str] = {}
    for stage in build_stages(config):
        out[stage.name] = fingerprint(stage, data, {u: out[u] for u in stage.upstream}, walkassist.__version__)
    return out


# ------------------------------------------------------------------------------ no solving
def test_continuation_starts_nearest_1_3_and_continues_from_nearest_solved():
    assert continuation_plan([0.9, 1.1, 1.3, 1.5]) == [(1.3, None), (1.1, 1.3), (1.5, 1.3), (0.9, 1.1)]
    # visited in order of |v - 1.3|: 1.0 (0.3), 1.7 (0.4), 0.8 (0.5)
    assert continuation_plan([0.8, 1.0, 1.7]) == [(1.0, None), (1.7, 1.0), (0.8, 1.0)]
    # a tie in distance from 1.3 goes to the lower speed, and each source is solved before its user
    plan = continuation_plan([1.4, 1.2, 1.6])
    assert plan[0] == (1.2, None)
    solved = set()
    for speed, source in plan:
        assert source is None or source in solved
        solved.add(speed)


def test_stage_graph_of_the_default_study():
    config = default_config()
    stages = {s.name: s for s in build_stages(config)}
    assert list(stages) == ["model", "gait_1.30", "gait_0.90", "gait_1.10", "gait_1.50", "placement",
                            "design_spread_placement", "landscape", "stiffness", "normative_gaits",
                            "normative_placement", "normative_stiffness", "transfer", "normative_landscape",
                            "design_spread", "figures", "figure_bovi_0.90", "figure_bovi_1.10", "figure_bovi_1.30",
                            "figure_bovi_1.50", "animation", "report"]
    assert all(stages[f"gait_{v}"].upstream == ("model",) for v in ("1.30", "1.10", "1.50", "0.90"))
    # the placement speed first (step 1 waits for it), then the slowest walk, the longest to predict
    data = default_config().model_dump(mode="json")
    data["placement"]["speed_m_s"] = 1.1
    assert [s.name for s in build_stages(validate_config(data))][1:5] == ["gait_1.10", "gait_0.90", "gait_1.30",
                                                                          "gait_1.50"]
    data["gait"]["continuation"] = True  # with continuation the solve order: each continues from a solved one
    assert [s.name for s in build_stages(validate_config(data))][1:5] == ["gait_1.30", "gait_1.10", "gait_1.50",
                                                                          "gait_0.90"]
    assert stages["placement"].upstream == ("gait_1.30",)
    assert stages["gait_0.90"].label == "gait 0.90 m/s (two normative starts)"
    assert stages["placement"].label == "step 1: placement at 1.30 m/s"
    assert stages["animation"].upstream == ("gait_1.30", "placement")
    assert stages["figure_bovi_0.90"].upstream == ("gait_0.90",)
    assert set(stages["figures"].upstream) == {"gait_0.90", "gait_1.10", "gait_1.30", "gait_1.50", "placement",
                                               "stiffness"}
    assert {"figure_bovi_0.90", "figure_bovi_1.50"} <= set(stages["report"].upstream)
    assert set(stages["stiffness"].upstream) == {"gait_0.90", "gait_1.10", "gait_1.30", "gait_1.50", "placement"}
    assert stages["normative_placement"].upstream == ("normative_gaits",)
    assert set(stages["transfer"].upstream) >= {"placement", "stiffness", "normative_placement", "normative_stiffness"}
    assert {"transfer", "landscape", "normative_landscape"} <= set(stages["report"].upstream)


def test_the_transfer_stages_follow_the_gait_source_and_the_switch():
    """Normative gaits have nothing to transfer to; switching [transfer] off leaves the paper's stages."""
    data = default_config().model_dump(mode="json")
    data["gait"]["source"] = "normative"
    names = [s.name for s in build_stages(validate_config(data))]
    assert "transfer" not in names and "normative_gaits" not in names and "gait_1.30" in names
    data["gait"]["source"] = "predicted"
    data["transfer"]["enabled"] = False
    data["placement"]["landscape_resolution"] = 0
    names = [s.name for s in build_stages(validate_config(data))]
    assert names == ["model", "gait_1.30", "gait_0.90", "gait_1.10", "gait_1.50", "placement",
                     "design_spread_placement", "stiffness", "design_spread", "figures", "figure_bovi_0.90",
                     "figure_bovi_1.10", "figure_bovi_1.30", "figure_bovi_1.50", "animation", "report"]
    # one text per speed: summary keys, stage labels and folders
    assert speed_key(1.3) == "1.30" and speed_key(1) == "1.00" and speed_key(1.255) == "1.255"
    assert gait_stage_name(0.9) == "gait_0.90" and gait_stage_name(1.25) == "gait_1.25"
    assert gait_stage_name(1) == "gait_1.00"


def test_stage_graph_with_continuation():
    data = default_config().model_dump(mode="json")
    data["gait"]["continuation"] = True
    stages = {s.name: s for s in build_stages(validate_config(data))}
    assert stages["gait_1.30"].upstream == ("model",)
    assert stages["gait_1.10"].upstream == ("model", "gait_1.30")
    assert stages["gait_1.50"].upstream == ("model", "gait_1.30")
    assert stages["gait_0.90"].upstream == ("model", "gait_1.10")
    # the first gait is the same solve as without continuation (not recomputed)
    plain = fingerprints(default_config())
    with_continuation = fingerprints(validate_config(data))
    assert with_continuation["gait_1.30"] == plain["gait_1.30"]
    assert with_continuation["gait_1.10"] != plain["gait_1.10"]


def test_fingerprints_follow_the_inputs_each_stage_reads():
    base = fingerprints(default_config())
    data = default_config().model_dump(mode="json")
    data["gait"]["nodes"] = 40
    nodes = fingerprints(validate_config(data))
    normative = ("normative_gaits", "normative_placement", "normative_stiffness", "normative_landscape")  # no solve
    assert all(nodes[n] != base[n] for n in base if n not in ("model", *normative))
    assert all(nodes[n] == base[n] for n in ("model", *normative))

    data = default_config().model_dump(mode="json")
    data["placement"]["stiffness_N_per_m"] = 6000.0
    stiffness = fingerprints(validate_config(data))
    assert [n for n in base if stiffness[n] != base[n]] == ["placement", "design_spread_placement", "landscape",
                                                       "stiffness", "normative_placement", "normative_stiffness",
                                                       "transfer", "normative_landscape", "design_spread",
                                                       "figures", "animation", "report"]

    # adding a speed leaves the gaits already solved (and their chain) unchanged
    data = default_config().model_dump(mode="json")
    data["gait"]["continuation"] = True
    base = fingerprints(validate_config(data))
    data["gait"]["speeds_m_s"] = [0.9, 1.1, 1.3, 1.5, 1.7]
    more = fingerprints(validate_config(data))
    assert all(more[g] == base[g] for g in ("gait_0.90", "gait_1.10", "gait_1.30", "gait_1.50"))
    assert more["stiffness"] != base["stiffness"]


def test_gait_settings_are_mapped_by_field_name():
    settings = predict_settings(coarse_config(max_iterations=123, tolerance=1e-5).gait)
    assert (settings.collocation.nodes, settings.collocation.max_iterations, settings.collocation.tolerance) == \
        (25, 123, 1e-5)

    class Extra:
        def model_dump(self):
            return {"speeds_m_s": [1.3], "nodes": 30, "not_a_setting": 1.0}

    with pytest.raises(InputError, match="gait.not_a_setting"):
        predict_settings(Extra())


# ------------------------------------------------------------------------------ end to end
@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    config = coarse_config()
    summary = run(config, out, quiet=True)
    return out, config, summary


def _json(path: Path):
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.mark.slow  # runs a whole (coarse) study
def test_folder_layout_and_config_copy(study):
    out, config, summary = study
    for name in ("model", "gait_1.30", "gait_1.50", "placement", "stiffness", "animation", "report"):
        assert (out / name / MARKER).is_file(), name
    # the continued speed kept the best of its three starts
    solver = _json(out / "gait_1.50" / "gait.json")["scalars"]["solver"]
    assert set(solver["starts"]) == {"gait at 1.3 m/s", "normative tracking", "normative tracking, free trunk"}
    assert solver["objective_nlp"] == min(j for j in solver["starts"].values() if isinstance(j, float))
    for name in ("gait.json", "kinematics.mot", "moments.csv", "validation.json", "validation.txt"):
        assert (out / "gait_1.30" / name).stat().st_size > 0
    for name in ("placement.json", "moments.csv", "powers.csv", "device.csv", "model_with_device.osim",
                 "sensitivity.json"):
        assert (out / "placement" / name).stat().st_size > 0
    assert (out / "report" / "report.md").stat().st_size > 0
    assert load_config(out / "config.toml") == config
    assert summary["version"] == walkassist.__version__
    assert _json(out / "summary.json") == summary


@pytest.mark.slow  # runs a whole (coarse) study
def test_summary_agrees_with_the_stage_files(study):
    out, config, summary = study
    model = _json(out / "model" / "model.json")
    assert summary["model"]["height_m"] == model["height_m"] == config.model.height_m
    assert summary["model"]["mass_kg"] == model["mass_kg"] == config.model.mass_kg

    assert sorted(summary["gaits"]) == ["1.30", "1.50"]
    for key, entry in summary["gaits"].items():
        folder = out / gait_stage_name(float(key))
        scalars = _json(folder / "gait.json")["scalars"]
        for name in ("stride_time_s", "stride_length_m", "cadence_steps_per_min", "objective_W",
                     "objective_W_per_kg"):
            assert entry[name] == scalars[name], (key, name)
        assert entry["cadence_steps_per_min"] == pytest.approx(120.0 / entry["stride_time_s"], rel=1e-12)
        assert entry["validation_passed"] == _json(folder / "validation.json")["passed"]
        assert entry["solver_status"] == "Solve_Succeeded"

    placement = _json(out / "placement" / "placement.json")
    for name in ("speed_m_s", "stiffness_N_per_m", "u1", "v1_m", "u2", "v2_m", "d_s", "body1", "body2",
                 "free_length_m", "objective_baseline_W", "objective_assisted_W", "reduction_pct", "evaluations"):
        assert summary["placement"][name] == placement[name], name
    assert placement["objective_baseline_W"] == summary["gaits"]["1.30"]["objective_W"]
    assert set(summary["placement"]["sensitivity"]) == {"0.5", "2"}

    stiffness = _json(out / "stiffness" / "stiffness.json")
    for design in stiffness["speed_specific"]:
        entry = summary["speed_specific"][speed_key(design["speed_m_s"])]
        for name in ("stiffness_N_per_m", "free_length_m", "objective_W", "reduction_pct"):
            assert entry[name] == design[name]
    assert summary["stiffness_on_search_bound"] == designs_at_bounds(stiffness)
    general = stiffness["general"]
    assert summary["general"]["stiffness_N_per_m"] == general["stiffness_N_per_m"]
    assert summary["general"]["free_length_m"] == general["free_length_m"]
    for entry in general["per_speed"]:
        mine = summary["general"]["per_speed"][speed_key(entry["speed_m_s"])]
        assert (mine["objective_W"], mine["reduction_pct"]) == (entry["objective_W"], entry["reduction_pct"])
        # The speed-specific design is optimal at its own speed over its family (one d_s for both
        # legs' free lengths relative to their initial lengths, paper Eq. 4); the general design has
        # one physical free length for both legs, not always in that family, so it can be better by a
        # little (measured 2026-12-13 on this coarse study: 67.0512 against 67.0570 W, 0.009 %). A
        # failed speed-specific search would lose far more than 0.1 % of the unassisted objective.
        specific = summary["speed_specific"][speed_key(entry["speed_m_s"])]
        assert specific["objective_W"] <= entry["objective_W"] + 1e-3 * specific["objective_baseline_W"]

    assert list(summary["timing_s"]) == [s.name for s in build_stages(config)]
    for name, seconds in summary["timing_s"].items():
        assert seconds == read_marker(out / name)["compute_s"] > 0.0
    assert list(summary["findings"]) == [f[0] for f in PAPER_FINDINGS]


@pytest.mark.slow  # runs a whole (coarse) study
def test_step2_files_reproduce_the_optimizer_objective(study):
    """Eq. 2 recomputed from the written assisted powers equals the optimizer's recorded value.

    This checks that the springs rebuilt from stiffness.json (placement, stiffness, free length
    per leg) are the optimizer's design; the only difference is CSV round-off (repr: exact).
    """
    out, _, summary = study
    for key, entry in summary["speed_specific"].items():
        label = gait_stage_name(float(key)).removeprefix("gait_")
        for design, expected in (("speed_specific", entry["objective_W"]),
                                 ("general", summary["general"]["per_speed"][key]["objective_W"])):
            table = read_table(out / "stiffness" / f"{design}_{label}_powers.csv")
            joints = table.columns(JOINT_NAMES)
            assert positive_power(table.time, joints).sum() == pytest.approx(expected, rel=1e-9)


@pytest.mark.slow  # runs a whole (coarse) study
def test_rerun_skips_every_stage_and_gives_the_same_summary(study, capsys):
    out, config, summary = study
    before = {name: read_marker(out / name)["finished_utc"] for name in summary["timing_s"]}
    capsys.readouterr()
    again = run(config, out)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[stage")]
    finished = [line for line in lines if "..." in line and not line.endswith("...")]
    assert len(finished) == len(summary["timing_s"])
    assert all(line.endswith("up to date, skipped") for line in finished)
    assert again == summary
    assert {name: read_marker(out / name)["finished_utc"] for name in summary["timing_s"]} == before


@pytest.mark.slow  # runs a whole (coarse) study
def test_force_recomputes_every_stage(study, monkeypatch):
    """--force runs every stage again; the gait solver is replaced by the stored solutions (the solve
    itself is covered by the fixture), which also checks the starts of each speed: the two
    normative starts for the first, those and the continuation for the others (one job, so that
    the replaced solver is the one that runs)."""
    import importlib

    from walkassist.gait import Gait

    multistart = importlib.import_module("walkassist.gait.problems.multistart")

    out, config, summary = study
    stored = {v: Gait.load(out / gait_stage_name(v)) for v in config.gait.speeds_m_s}
    calls = []

    def solved(model, speed, initial_guess, *, settings=None, second_order=False, device=None, cache=None):
        calls.append((speed, initial_guess if isinstance(initial_guess, str) else initial_guess.speed,
                      settings.collocation.nodes))
        return stored[speed]

    monkeypatch.setattr(multistart, "solve_prediction", solved)
    before = {name: read_marker(out / name)["finished_utc"] for name in summary["timing_s"]}
    marker_before = {name: read_marker(out / name)["compute_s"] for name in summary["timing_s"]}
    again = run(config, out, force=True, quiet=True, jobs=1)
    assert calls == [(1.3, "normative", 25), (1.3, "normative_free_trunk", 25), (1.5, 1.3, 25),
                     (1.5, "normative", 25), (1.5, "normative_free_trunk", 25)]
    for name in summary["timing_s"]:
        marker = read_marker(out / name)
        assert marker["finished_utc"] >= before[name]
        assert marker["compute_s"] != marker_before[name], name
    assert {k: v for k, v in again.items() if k != "timing_s"} == {k: v for k, v in summary.items() if k != "timing_s"}


def _reproduce_command(config, tmp_path: Path) -> list[str]:
    """The CLI command that runs ``config`` into ``tmp_path / "run"`` (the config written as TOML)."""
    import sys

    from walkassist.study.config import to_toml

    path = tmp_path / "study.toml"
    path.write_text(to_toml(config), encoding="utf-8")
    return [sys.executable, "-m", "walkassist.cli", "reproduce", "--config", str(path), "--out", str(tmp_path / "run"),
            "--quiet"]


def _interrupt_after(command: list[str], marker: Path, signum: int, interruptible, seconds: float):
    """Run ``command`` (two jobs), send ``signum`` ``seconds`` after ``marker`` appears; the finished process."""
    import subprocess
    import time

    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=interruptible)
    deadline = time.monotonic() + 300
    while not marker.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert marker.exists() and process.poll() is None, f"{marker.parent.name} did not finish in time"
    time.sleep(seconds)
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=120)
    return process, stderr


@pytest.mark.slow  # runs the first stages of a (coarse) study in a child process
@pytest.mark.parametrize("signum,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_study_exits_with_the_signals_code_and_keeps_the_finished_stages(tmp_path, interruptible,
                                                                                     signum, code):
    """Ctrl-C (SIGINT) or SIGTERM while the first gait stage solves: the CLI exits with 130 / 143 after one
    line, keeps the finished model stage and leaves neither the gait stage nor its temporary folder."""
    command = _reproduce_command(coarse_config(), tmp_path)
    run_dir = tmp_path / "run"
    process, stderr = _interrupt_after(command, run_dir / "model" / MARKER, signum, interruptible, 1.0)
    assert process.returncode == code, stderr
    assert stderr.strip().splitlines()[-1] == "interrupted"
    assert read_marker(run_dir / "model")["compute_s"] >= 0.0
    assert not (run_dir / "summary.json").exists()
    assert not (run_dir / gait_stage_name(1.3) / MARKER).exists()
    assert not list(run_dir.glob(".*tmp-*")), "an interrupted stage left its temporary folder"


@pytest.mark.slow  # runs a whole (coarse) study in child processes
def test_a_study_interrupted_in_a_gait_stage_resumes_in_a_fresh_process_to_the_same_summary(study, tmp_path,
                                                                                            interruptible):
    """SIGTERM while the second gait stage runs in a real run (two jobs), then the same command with one
    job: the finished stages are kept, and the study completed in these other processes (where the BLAS
    thread count could differ, and with another job count than the fixture's one per CPU) reproduces
    every number of the fixture's summary exactly; only the timing fields may differ (the placement
    search is deterministic)."""
    import subprocess

    out, config, summary = study
    command = _reproduce_command(config, tmp_path)
    run_dir = tmp_path / "run"
    process, stderr = _interrupt_after(command, run_dir / gait_stage_name(1.3) / MARKER, signal.SIGTERM,
                                       interruptible, 2.0)  # inside the second gait stage's solves
    assert process.returncode == 143, stderr
    assert stderr.strip().splitlines()[-1] == "interrupted"
    assert not (run_dir / "summary.json").exists()
    assert not (run_dir / gait_stage_name(1.5) / MARKER).exists()
    assert not list(run_dir.glob(".*tmp-*")), "an interrupted stage left its temporary folder"
    finished = read_marker(run_dir / gait_stage_name(1.3))["finished_utc"]
    result = subprocess.run([*command, "--jobs", "1"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    assert read_marker(run_dir / gait_stage_name(1.3))["finished_utc"] == finished
    again = _json(run_dir / "summary.json")
    assert {k: v for k, v in again.items() if k != "timing_s"} == {k: v for k, v in summary.items() if k != "timing_s"}
