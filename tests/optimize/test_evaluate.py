"""A given design worn on any gait: Eq. 2 without and with it, the free-length rule, bad inputs."""

import dataclasses
import json

import numpy as np
import pytest
from tests.cli.test_cli import assert_one_line_error, invoke

from walkassist import HumanModel
from walkassist.device import Design, DesignSpace, Spring, assist, springs_for_design
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.model import JOINT_NAMES
from walkassist.optimize import (
    BatchObjective,
    evaluate_design,
    load_placement,
    load_stiffness,
    optimize_placement,
    optimize_stiffness,
    stiffness_with_placement,
)

DESIGN = Design(0.5, 0.04, 0.72, 0.03, -0.3, 6000.0)


@pytest.fixture(scope="module")
def gait():
    return synthetic_gait(HumanModel(), 1.3, frames=81, seed=1)


@pytest.fixture(scope="module")
def slow_gait():
    return synthetic_gait(HumanModel(), 1.1, frames=81, seed=1)


@pytest.fixture(scope="module")
def small_gait():
    """A 1.50 m, 50 kg body at the same speed."""
    return synthetic_gait(HumanModel(1.5, 50.0), 1.3, frames=81, seed=1)


@pytest.fixture(scope="module")
def placement(gait):
    return optimize_placement(gait, resolution=10)


@pytest.fixture(scope="module")
def stiffness(gait, slow_gait, placement):
    return optimize_stiffness([slow_gait, gait], placement, grid=21, maxfev=60)


@pytest.fixture(scope="module")
def files(tmp_path_factory, gait, placement, stiffness):
    """Gait, placement and stiffness folders as the CLI reads them."""
    root = tmp_path_factory.mktemp("evaluate")
    gait.save(root / "gait")
    placement.save(root / "placement")
    stiffness.save(root / "stiffness")
    return root


def test_zero_stiffness_gives_zero_reduction(gait):
    evaluation = evaluate_design(gait, Design(0.5, 0.04, 0.72, 0.03, 0.0, 0.0))
    assert evaluation.reduction_pct == 0.0
    assert evaluation.as_dict()["per_joint_assisted_W"] == gait.objective_per_joint


@pytest.mark.slow
def test_step1_optimum_on_its_own_gait_is_the_placement_result(gait, placement, files):
    for design in (placement, load_placement(files / "placement")):
        evaluation = evaluate_design(gait, design)
        assert evaluation.reduction_pct == placement.reduction_pct
        assert evaluation.objective_assisted == placement.objective_assisted
        assert evaluation.springs == placement.springs()
        assert (evaluation.design_kind, evaluation.free_length_rule, evaluation.design_body) == ("placement", "d_s",
                                                                                                   "same")
        assert evaluation.d_s == pytest.approx((placement.d_s, placement.d_s), abs=1e-12)


def test_agrees_with_the_batched_objective_and_assist(gait):
    objective = BatchObjective(gait)
    rng = np.random.default_rng(3)
    x = rng.uniform([0.0, -0.05, 0.0, -0.05, -1.0], [1.0, 0.05, 1.0, 0.05, 1.0], size=(12, 5))
    for row, stiffness in zip(x, rng.uniform(0.0, 20000.0, 12)):
        design = Design(*row, stiffness)
        evaluation = evaluate_design(gait, design)
        batch = objective.evaluate(*row, stiffness, width=None, per_joint=True)[0]
        per_joint = evaluation.as_dict()["per_joint_assisted_W"]
        np.testing.assert_allclose([per_joint[j] for j in JOINT_NAMES], batch, rtol=1e-10, atol=1e-10)
        assert evaluation.objective_assisted == assist(gait, springs_for_design(gait, design)).objective


@pytest.mark.slow
def test_uv_design_worn_by_a_smaller_body(gait, small_gait, placement):
    worn = evaluate_design(small_gait, placement)
    assert worn.design_body == "different" and worn.free_length_rule == "d_s"
    space = DesignSpace(small_gait.model)
    for spring, side in zip(worn.springs, ("r", "l")):
        assert (spring.body1, spring.point1) == space.point(placement.u1, placement.v1, side)
        assert (spring.body2, spring.point2) == space.point(placement.u2, placement.v2, side)
    # Eq. 4 on the smaller body's own gait: a shorter spring than the one optimized on
    assert worn.d_s == pytest.approx((placement.d_s, placement.d_s), abs=1e-12)
    assert worn.springs[0].resting_length < placement.free_length_r
    expected = BatchObjective(small_gait).evaluate(placement.u1, placement.v1, placement.u2, placement.v2,
                                                   placement.d_s, placement.stiffness)[0]
    assert worn.objective_assisted == pytest.approx(expected, rel=1e-10)
    assert worn.as_dict()["height_m"] == 1.5


@pytest.mark.slow
def test_stiffness_designs_keep_metres_on_the_same_body(gait, placement, stiffness, files):
    loaded = load_stiffness(files / "stiffness")
    with_model = stiffness_with_placement(loaded, load_placement(files / "placement"))
    at_speed = stiffness.speed_specific[1]
    for design, body in ((loaded, "unknown"), (stiffness, "same"), (with_model, "same")):
        specific = evaluate_design(gait, design, design_kind="speed_specific")
        assert (specific.free_length_rule, specific.design_body) == ("metres", body)
        assert [s.resting_length for s in specific.springs] == [at_speed.free_length_r, at_speed.free_length_l]
        assert specific.objective_assisted == pytest.approx(at_speed.objective, rel=1e-9)
        general = evaluate_design(gait, design, design_kind="general")
        assert [s.resting_length for s in general.springs] == [stiffness.general_free_length] * 2
        assert general.objective_assisted == pytest.approx(stiffness.general[1].objective, rel=1e-9)


@pytest.mark.slow
def test_stiffness_designs_on_another_body_keep_d_s(small_gait, stiffness, files):
    design = stiffness_with_placement(load_stiffness(files / "stiffness"), load_placement(files / "placement"))
    specific = evaluate_design(small_gait, design, design_kind="speed_specific")
    assert (specific.free_length_rule, specific.design_body) == ("d_s", "different")
    assert specific.d_s == pytest.approx((stiffness.speed_specific[1].d_s,) * 2, abs=1e-12)
    general = evaluate_design(small_gait, design, design_kind="general")
    assert general.d_s == pytest.approx((stiffness.general[1].d_s,) * 2, abs=1e-12)  # d_s equivalent at 1.3 m/s
    between = synthetic_gait(HumanModel(1.5, 50.0), 1.2, frames=61, seed=1)
    halfway = 0.5 * (stiffness.general[0].d_s + stiffness.general[1].d_s)
    assert evaluate_design(between, design, design_kind="general").d_s == pytest.approx((halfway,) * 2, abs=1e-12)


@pytest.mark.slow
def test_a_pair_of_springs_is_worn_as_given(gait, placement):
    evaluation = evaluate_design(gait, placement.springs())
    assert evaluation.springs == placement.springs() and evaluation.uv is None
    assert evaluation.objective_assisted == placement.objective_assisted
    table = evaluation.table()
    assert "Eq. 2" in table and all(name in table for name in JOINT_NAMES)
    json.dumps(evaluation.as_dict(), allow_nan=False)


@pytest.mark.slow
@pytest.mark.parametrize("make, field", [
    (lambda g, p, s: evaluate_design({"gait": 1}, p), "gait"),
    (lambda g, p, s: evaluate_design(g, 42), "design"),
    (lambda g, p, s: evaluate_design(g, {"u1": 0.5}), "design"),
    (lambda g, p, s: evaluate_design(g, p, design_kind="general"), "design_kind"),
    (lambda g, p, s: evaluate_design(g, s), "design_kind"),
    (lambda g, p, s: evaluate_design(g, s, design_kind="fastest"), "design_kind"),
    (lambda g, p, s: evaluate_design(synthetic_gait(g.model, 1.2, frames=41), s, design_kind="speed_specific"),
     "gait.speed"),
    (lambda g, p, s: evaluate_design(g, p.springs()[::-1]), "design[0]"),
    (lambda g, p, s: evaluate_design(g, (Spring("x", "wing", (0, 0), "pelvis", (0, 0), 1.0, 0.3),) * 2), "body"),
    (lambda g, p, s: stiffness_with_placement(s, dataclasses.replace(p, u1=0.1)), "stiffness.json placement.u1"),
    (lambda g, p, s: stiffness_with_placement(s.as_dict(), p), "stiffness"),
])
def test_bad_input_names_the_field(gait, placement, stiffness, make, field):
    with pytest.raises(InputError) as err:
        make(gait, placement, stiffness)
    assert err.value.field == field


@pytest.mark.slow
def test_a_stiffness_file_with_a_negative_stiffness_is_rejected_naming_it(stiffness, tmp_path):
    record = {"format": "walkassist stiffness", "format_version": 1, **stiffness.as_dict()}
    record["general"]["stiffness_N_per_m"] = -1.0
    (tmp_path / "stiffness.json").write_text(json.dumps(record))
    with pytest.raises(InputError) as err:
        load_stiffness(tmp_path)
    assert err.value.field == f"{tmp_path / 'stiffness.json'}: general.stiffness_N_per_m"


@pytest.mark.slow
def test_the_missing_speed_lists_the_record_speeds(stiffness):
    with pytest.raises(InputError, match=r"\[1.1, 1.3\]"):
        evaluate_design(synthetic_gait(HumanModel(), 1.2, frames=41), stiffness, design_kind="speed_specific")


@pytest.mark.slow
def test_cli_prints_the_table_and_writes_evaluation_json(files, gait, stiffness):
    result = invoke("evaluate", "--gait", str(files / "gait"), "--placement", str(files / "placement"))
    assert result.exit_code == 0, result.output
    assert "Eq. 2" in result.stdout and not (files / "evaluation").exists()
    result = invoke("evaluate", "--gait", str(files / "gait"), "--placement", str(files / "placement" / "placement.json"),
                    "--stiffness", str(files / "stiffness"), "--design", "general", "--out", str(files / "evaluation"))
    assert result.exit_code == 0, result.output
    record = json.loads((files / "evaluation" / "evaluation.json").read_text())
    assert record["format"] == "walkassist evaluation" and record["design_kind"] == "general"
    assert record["design_body"] == "same" and record["free_length_rule"] == "metres"
    assert record["objective_assisted_W"] == pytest.approx(stiffness.general[1].objective, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("case, needles", [
    ("placement not json", ["placement.json line 1", "valid JSON"]),
    ("stiffness value", ["speed_specific[0].stiffness_N_per_m", "-5"]),
    ("stiffness of another placement", ["placement.u1"]),
    ("speed not designed", ["gait.speed", "[1.1, 1.3]"]),
    ("design without stiffness", ["--stiffness"]),
    ("foreign out folder", ["--out"]),
])
def test_cli_bad_input_is_one_line_exit_2(files, tmp_path, case, needles):
    placement = json.loads((files / "placement" / "placement.json").read_text())
    stiffness = json.loads((files / "stiffness" / "stiffness.json").read_text())
    gait = files / "gait"
    args = ["--placement", str(files / "placement")]
    if case == "placement not json":
        (tmp_path / "placement.json").write_text(json.dumps(placement)[:-3])
        args = ["--placement", str(tmp_path / "placement.json")]
    elif case in ("stiffness value", "stiffness of another placement"):
        if case == "stiffness value":
            stiffness["speed_specific"][0]["stiffness_N_per_m"] = -5.0
        else:
            stiffness["placement"]["u1"] = 0.05
        (tmp_path / "stiffness.json").write_text(json.dumps(stiffness))
        args += ["--stiffness", str(tmp_path / "stiffness.json"), "--design", "speed_specific"]
    elif case == "speed not designed":
        synthetic_gait(HumanModel(), 1.2, frames=41, seed=1).save(tmp_path / "gait")
        gait = tmp_path / "gait"
        args += ["--stiffness", str(files / "stiffness"), "--design", "speed_specific"]
    elif case == "design without stiffness":
        args += ["--design", "general"]
    else:
        (tmp_path / "out").mkdir()
        (tmp_path / "out" / "notes.txt").write_text("mine")
        args += ["--out", str(tmp_path / "out")]
    result = invoke("evaluate", "--gait", str(gait), *args)
    assert_one_line_error(result, 2, *needles)
    assert not (tmp_path / "out" / "evaluation.json").exists()
