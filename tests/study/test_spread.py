"""The design over the gait optima: the recommendation rule against brute force, the [gait] keys of
the spread (hash, errors, stages), and a whole two-speed study whose margin keeps two optima.
"""

from __future__ import annotations

import hashlib
import json
import shutil

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.gait.problems.multistart import Optimum, load_optima
from walkassist.optimize import load_placement, optimize_placement, optimize_stiffness
from walkassist.optimize.evaluate import evaluate_design
from walkassist.study import (
    ConfigError,
    build_stages,
    config_hash,
    default_config,
    default_config_text,
    parse_config,
    run,
    validate_config,
)
from walkassist.study.config import HASH_NEUTRAL_DEFAULTS
from walkassist.study.spread import design_spread, robust_choice


# ------------------------------------------------------------------------------ the rule
def _brute_force(matrix: np.ndarray) -> int:
    """The max-min row by thresholds: the largest value t that some row reaches on every column, then
    among the rows reaching it the largest row sum, then the first such row."""
    for t in sorted(set(matrix.ravel()), reverse=True):
        rows = [i for i in range(len(matrix)) if all(x >= t for x in matrix[i])]
        if rows:
            best_sum = max(sum(matrix[i]) for i in rows)
            return next(i for i in rows if sum(matrix[i]) == best_sum)
    raise AssertionError("no row")


def test_the_recommended_design_is_the_max_min_row_of_brute_force(rng):
    """Seeded small integer matrices (ties in the worst case and in the mean happen often)."""
    ties = 0
    for _ in range(300):
        designs, optima = rng.integers(1, 5, size=2)
        matrix = rng.integers(-3, 4, size=(designs, optima)).astype(float)
        choice, worst, mean = robust_choice(matrix)
        assert choice == _brute_force(matrix)
        assert worst == matrix[choice].min() and mean == pytest.approx(matrix[choice].mean())
        ties += sum(matrix[i].min() == worst for i in range(designs)) > 1
    assert ties > 20  # the tie-breaks were exercised


def test_ties_go_to_the_best_mean_then_to_the_lower_optimum():
    assert robust_choice([[1.0, 5.0], [1.0, 6.0], [0.5, 9.0]])[0] == 1
    assert robust_choice([[2.0, 3.0], [3.0, 2.0]])[0] == 0
    assert robust_choice([[7.0]]) == (0, 7.0, 7.0)
    for bad in ([], [[]], [1.0, 2.0], [[1.0, np.nan]]):
        with pytest.raises(InputError, match="reductions"):
            robust_choice(bad)


# ------------------------------------------------------------------------------ on stand-in optima
@pytest.fixture(scope="module")
def stand_ins():
    """Seeded Fourier-series gaits as the optima: two at 1.3 m/s, one at 1.5 m/s; step 1 on the second
    1.3 m/s gait restricted to the shank and pelvis bands, so that its design lies on other bodies."""
    model = HumanModel(1.70, 70.0)
    gaits = {1.3: [synthetic_gait(model, speed=1.3, seed=s) for s in (1, 2)], 1.5: [synthetic_gait(model, 1.5, seed=3)]}
    for k, gait in enumerate(gaits[1.3] + gaits[1.5]):
        gait.solver.update({"objective_nlp": 3.0 + 0.01 * k, "start": f"start {k}"})
    optima = {v: [Optimum(g, (g.solver["start"],), 0.5 * k, True) for k, g in enumerate(gs)] for v, gs in gaits.items()}
    placements = [optimize_placement(gaits[1.3][0], stiffness=5000.0, resolution=5, refine=False),
                  optimize_placement(gaits[1.3][1], stiffness=5000.0, resolution=5, refine=False, bands=(1, 3))]
    stiffness = optimize_stiffness([gaits[1.3][0], gaits[1.5][0]], placements[0], grid=9, maxfev=40)
    spread = design_spread(optima, placements, stiffness, stiffness_bounds=(1000.0, 50000.0))
    return gaits, placements, stiffness, spread


def test_the_spread_wears_every_design_on_every_optimum(stand_ins):
    gaits, placements, stiffness, spread = stand_ins
    json.dumps(spread, allow_nan=False)
    record = spread["speeds"]["1.30"]
    r1 = record["step1_reductions_pct"]
    assert r1 == [[evaluate_design(g, p).reduction_pct for g in gaits[1.3]] for p in placements]
    assert [e["step1"]["reduction_pct"] for e in record["optima"]] == [r1[0][0], r1[1][1]]
    assert [e["step1"]["worst_case_reduction_pct"] for e in record["optima"]] == [min(r1[0]), min(r1[1])]
    # optimum 0's step 2 is the study's; the other optimum's is step 2 on it alone, with the study's placement
    ss = record["optima"][0]["speed_specific"]
    assert ss["stiffness_N_per_m"] == next(d.stiffness for d in stiffness.speed_specific if d.speed == 1.3)
    r2 = record["speed_specific_reductions_pct"]
    assert r2[0] == [evaluate_design(g, stiffness, design_kind="speed_specific").reduction_pct for g in gaits[1.3]]
    assert r2[1][1] == record["optima"][1]["speed_specific"]["reduction_pct"] >= r2[0][1] - 1e-9
    # one optimum at 1.5 m/s: a 1 x 1 matrix and no step 1 (only at the placement speed); no normative gaits
    single = spread["speeds"]["1.50"]
    assert len(single["speed_specific_reductions_pct"]) == 1 and "step1_reductions_pct" not in single
    assert all(e["speed_specific"]["transfer"] is None for r in spread["speeds"].values() for e in r["optima"])
    # the second design is on other bodies: the design changes, and the recommendation follows the rule
    assert {placements[0].body1, placements[0].body2} != {placements[1].body1, placements[1].body2}
    assert spread["design_changes"] and spread["optima_changing_bodies"] == 1
    assert record["optima"][1]["step1"]["same_bodies_as_optimum_0"] is False
    choice, worst, _ = robust_choice(r1)
    recommended = spread["recommended"]
    assert (recommended["optimum"], recommended["worst_case_reduction_pct"]) == (choice, worst)
    assert recommended["body1"] == placements[choice].body1 and recommended["single_optimum_design"] == (choice == 0)
    assert recommended["single_optimum_worst_case_reduction_pct"] == min(r1[0])
    with pytest.raises(InputError, match="placements"):
        design_spread({1.3: [Optimum(gaits[1.3][0], ("a",), 0.0, True)]}, placements, stiffness,
                      stiffness_bounds=(1000.0, 50000.0))


# ------------------------------------------------------------------------------ configuration
def test_a_configuration_without_the_spread_keys_keeps_its_hash():
    """The keys default to the shipped values; at those values they stay out of config_hash, so a file
    written before them (the same text without the two lines) hashes as before; another value changes it."""
    text = default_config_text()
    without = parse_config("\n".join(line for line in text.splitlines()
                                      if not line.startswith(("optima_margin_pct", "restarts"))))
    assert without == default_config()
    assert config_hash(without) == config_hash(default_config())
    data = default_config().model_dump(mode="json")
    for section, defaults in HASH_NEUTRAL_DEFAULTS.items():
        for key in defaults:
            del data[section][key]
    for optional in ("devices", "sweep"):  # absent optional sections
        data.pop(optional)
    canonical = json.dumps(data, sort_keys=True, separators=(",", ":"))
    assert config_hash(without) == hashlib.sha256(canonical.encode()).hexdigest()
    for key, value in (("optima_margin_pct", 0.0), ("restarts", 2)):
        changed = default_config().model_dump(mode="json")
        changed["gait"][key] = value
        assert config_hash(validate_config(changed)) != config_hash(default_config())


def test_a_population_task_does_not_depend_on_the_spread_keys():
    """A population task solves one gait with predict: the spread keys leave its fingerprint alone."""
    from walkassist.study.population import population_bodies, task_fingerprint
    from walkassist.study.population_config import default_population_config, validate_population_config

    config = default_population_config()
    data = config.model_dump(mode="json")
    data["gait"].update({"optima_margin_pct": 0.0, "restarts": 3})
    body = population_bodies(config)[0]
    assert task_fingerprint(validate_population_config(data), body, 1.1, "v") == task_fingerprint(config, body, 1.1, "v")


@pytest.mark.parametrize("line, key", [("optima_margin_pct = -1.0", "gait.optima_margin_pct"),
                                       ("optima_margin_pct = 150", "gait.optima_margin_pct"),
                                       ('optima_margin_pct = "2"', "gait.optima_margin_pct"),
                                       ("restarts = 2.5", "gait.restarts"), ("restarts = 101", "gait.restarts"),
                                       ("restarts = true", "gait.restarts")])
def test_bad_spread_keys_are_one_line_errors_naming_the_key(line, key):
    text = default_config_text().replace("optima_margin_pct = 2.0", line) if "optima" in line else \
        default_config_text().replace("restarts = 0", line)
    with pytest.raises(ConfigError) as error:
        parse_config(text, "study.toml")
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"study.toml: {key} = ")


def test_zero_margin_leaves_the_stages_of_a_single_optimum():
    """Margin 0: no spread stage and the gait stages save no optima (their parameters as before);
    normative gaits have no optima either."""
    data = default_config().model_dump(mode="json")
    data["gait"]["optima_margin_pct"] = 0.0
    stages = {s.name: s for s in build_stages(validate_config(data))}
    assert "design_spread" not in stages and "design_spread_placement" not in stages
    assert "design_spread" not in stages["report"].upstream
    assert stages["gait_1.30"].params == {"speed_m_s": 1.3, "initial_guess": "normative (Bovi 2011 tracking)"}
    assert not any(key.startswith("gait.optima") or key == "gait.restarts" for key in stages["gait_1.30"].sections)
    data["gait"]["restarts"] = 1
    assert "gait.restarts" in {s.name: s for s in build_stages(validate_config(data))}["gait_1.30"].sections
    data["gait"]["restarts"] = 0
    spread = {s.name: s for s in build_stages(default_config())}
    assert spread["gait_1.30"].params["optima"] is True
    assert spread["design_spread_placement"].upstream == ("gait_1.30",)
    assert "design_spread" in spread["report"].upstream
    # the margin is read by the spread stages only: changing a positive margin solves no gait again
    assert "gait.optima_margin_pct" not in spread["gait_1.30"].sections
    data["gait"]["source"] = "normative"
    data["gait"]["optima_margin_pct"] = 2.0
    assert not any(s.name.startswith("design_spread") for s in build_stages(validate_config(data)))


# ------------------------------------------------------------------------------ a whole study
#: Two speeds on the coarsest mesh that walks, the margin wide enough for both starts at 1.3 m/s.
SPREAD = {"speeds_m_s": [1.3, 1.5], "nodes": 20, "optima_margin_pct": 5.0}


def _config(**gait):
    data = default_config().model_dump(mode="json")
    data["gait"].update({**SPREAD, **gait})
    data["placement"]["landscape_resolution"] = 0
    data["report"]["formats"] = ["png"]
    return validate_config(data)


@pytest.fixture(scope="module")
def spread_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("spread")
    return out, run(_config(), out, quiet=True, jobs=2)


@pytest.mark.slow  # runs a whole (coarse) study
def test_the_spread_keeps_two_optima_and_designs_on_each(spread_study):
    out, summary = spread_study
    spread = summary["design_spread"]
    record = spread["speeds"]["1.30"]
    kept = record["optima"]
    assert len(kept) >= 2, record["dropped"]
    optima = load_optima(out / "gait_1.30")
    assert [o.start for o in optima.within(5.0)] == [e["start"] for e in kept]
    # optimum 0 is the study's gait, its designs the study's step 1 and step 2 and its transfer the study's
    assert kept[0]["folder"] == "." and kept[0]["objective_W"] == summary["gaits"]["1.30"]["objective_W"]
    assert kept[0]["step1"]["reduction_pct"] == pytest.approx(summary["placement"]["reduction_pct"], rel=1e-12)
    assert kept[0]["step1"]["u1"] == summary["placement"]["u1"]
    assert kept[0]["step1"]["transfer"]["transfer_pct"] == pytest.approx(
        summary["transfer"]["step1"]["predicted_on_normative"]["transfer_pct"], rel=1e-12)
    for key in ("1.30", "1.50"):
        first = spread["speeds"][key]["optima"][0]["speed_specific"]
        assert first["reduction_pct"] == pytest.approx(summary["speed_specific"][key]["reduction_pct"], rel=1e-9)
        assert first["transfer"]["transfer_pct"] == pytest.approx(
            summary["transfer"]["speed_specific"][key]["predicted_on_normative"]["transfer_pct"], rel=1e-9)
    # the matrices: the diagonal is each design on its own optimum; an entry re-evaluated from the files
    r1 = record["step1_reductions_pct"]
    assert len(r1) == len(kept) and all(len(row) == len(kept) for row in r1)
    assert [r1[i][i] for i in range(len(kept))] == [e["step1"]["reduction_pct"] for e in kept]
    other = load_placement(out / "design_spread_placement" / "optimum_1")
    assert evaluate_design(optima.optima[0].gait, other).reduction_pct == pytest.approx(r1[1][0], rel=1e-12)
    # each step-1 optimum is the best of its own gait: no other kept design does better on it (up to the
    # resolution of step 1's search, 0.05 percentage points)
    for j in range(len(kept)):
        assert r1[j][j] >= max(r1[i][j] for i in range(len(kept))) - 0.05
    # the recommendation follows the stated rule, and the changes are counted from the bodies
    choice = robust_choice(r1)
    assert spread["recommended"]["optimum"] == choice[0]
    assert spread["recommended"]["single_optimum_design"] == (choice[0] == 0)
    changing = [e for e in kept[1:] if not e["step1"]["same_bodies_as_optimum_0"]]
    assert spread["optima_changing_bodies"] == len(changing) and spread["design_changes"] == bool(changing)
    report = (out / "report" / "report.md").read_text(encoding="utf-8")
    assert "The design over the gait optima" in report
    assert ("the design depends on the optimum" in report) == spread["design_changes"]


@pytest.mark.slow  # runs a whole (coarse) study
def test_zero_margin_gives_the_single_optimum_study(spread_study, tmp_path):
    """The same study at margin 0 (its gaits solved again by predict_best, the path without optima;
    the normative stages reused) has every summary entry of the spread study but the spread, and no
    spread stage: keeping the optima changes none of the single-optimum results."""
    out, summary = spread_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    single = run(_config(optima_margin_pct=0.0), copy, quiet=True, jobs=2)
    assert "design_spread" not in single
    same = {k: v for k, v in summary.items() if k not in ("design_spread", "timing_s", "config_sha256")}
    assert {k: v for k, v in single.items() if k not in ("timing_s", "config_sha256")} == same
    assert "design_spread" not in single["timing_s"]
