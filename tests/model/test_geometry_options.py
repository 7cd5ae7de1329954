"""Pelvis/trunk geometry options of HumanModel and the prior's options of PredictSettings (no solves)."""

import json
import math

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.gait.problems.predict import prior_targets
from walkassist.gait.problems.settings import PredictSettings


def test_zero_angles_give_the_simple_chain_and_records_without_them_mean_zero():
    """0 and 0: the lumbar joint straight above the hips, the trunk's centre of mass on its axis;
    a model record written before the options existed rebuilds that chain."""
    model = HumanModel(lumbar_angle_deg=0.0, trunk_com_angle_deg=0.0)
    assert model.landmarks["pelvis"]["lumbar"][0] == 0.0
    assert model.body("trunk").joint_in_parent[0] == 0.0 and model.body("trunk").com[0] == 0.0
    record = model.to_dict()
    assert record["lumbar_angle_deg"] == 0.0 and record["trunk_com_angle_deg"] == 0.0
    old = {k: v for k, v in record.items() if k not in ("lumbar_angle_deg", "trunk_com_angle_deg")}
    rebuilt = HumanModel.from_dict(json.loads(json.dumps(old)))
    assert rebuilt.lumbar_angle_deg == 0.0 and rebuilt.trunk_com_angle_deg == 0.0


def test_the_defaults_are_opensims_gait_model_geometry():
    model = HumanModel()
    assert (model.lumbar_angle_deg, model.trunk_com_angle_deg) == (11.5, 5.4)
    assert repr(model) == "HumanModel(height=1.7, mass=70.0, lumbar_angle_deg=11.5, trunk_com_angle_deg=5.4)"


def test_lumbar_angle_rotates_the_hip_lumbar_axis_backward():
    plain, moved = HumanModel(lumbar_angle_deg=0.0), HumanModel(lumbar_angle_deg=11.5)
    length = plain.landmarks["pelvis"]["lumbar"][1]
    x, y = moved.landmarks["pelvis"]["lumbar"]
    assert x < 0 and math.hypot(x, y) == pytest.approx(length)
    assert math.degrees(math.atan2(-x, y)) == pytest.approx(11.5)
    assert moved.body("trunk").joint_in_parent == pytest.approx((x, y))
    cx, cy = moved.body("pelvis").com
    assert math.hypot(cx, cy) == pytest.approx(plain.body("pelvis").com[1])
    assert math.degrees(math.atan2(-cx, cy)) == pytest.approx(11.5)
    # the same masses; the standing model's total height is unchanged up to the axis's cosine
    assert moved.body_masses == plain.body_masses


def test_trunk_com_angle_moves_only_the_trunk_centre_of_mass():
    plain, moved = HumanModel(trunk_com_angle_deg=0.0), HumanModel(trunk_com_angle_deg=5.4)
    cx, cy = moved.body("trunk").com
    assert cx < 0 and math.hypot(cx, cy) == pytest.approx(plain.body("trunk").com[1])
    assert moved.body("head").joint_in_parent == plain.body("head").joint_in_parent
    assert moved.landmarks == plain.landmarks


@pytest.mark.parametrize("options", [{"lumbar_angle_deg": 11.5}, {"trunk_com_angle_deg": -3.0},
                                     {"lumbar_angle_deg": 11.5, "trunk_com_angle_deg": 5.4}])
def test_options_survive_model_json(options):
    model = HumanModel(1.8, 80.0, **options)
    rebuilt = HumanModel.from_dict(json.loads(json.dumps(model.to_dict())))
    assert rebuilt.to_dict() == model.to_dict()
    assert rebuilt.body("trunk").com == model.body("trunk").com


@pytest.mark.parametrize("name", ["lumbar_angle_deg", "trunk_com_angle_deg"])
def test_geometry_options_are_checked(name):
    with pytest.raises(InputError, match=name):
        HumanModel(**{name: 45.0})


def test_prior_pelvis_offset_keeps_the_thighs_ground_angles():
    model = HumanModel()
    plain = prior_targets(model, 1.3, 20)
    moved = prior_targets(model, 1.3, 20, PredictSettings(prior_pelvis_offset_deg=9.0))
    assert np.allclose(moved["pelvis_tilt"] - plain["pelvis_tilt"], math.radians(9.0))
    for side in ("r", "l"):
        assert np.allclose(moved["pelvis_tilt"] + moved[f"hip_flexion_{side}"],
                           plain["pelvis_tilt"] + plain[f"hip_flexion_{side}"])
        assert np.array_equal(moved[f"knee_angle_{side}"], plain[f"knee_angle_{side}"])


def test_default_prior_options_give_the_default_prior():
    model = HumanModel()
    plain = prior_targets(model, 1.1, 20)
    same = prior_targets(model, 1.1, 20, PredictSettings())
    assert plain.keys() == same.keys() and all(np.array_equal(plain[k], same[k]) for k in plain)


def test_foot_flat_shifts_the_ankle_by_a_constant():
    model = HumanModel()
    plain = prior_targets(model, 1.3, 20)
    flat = prior_targets(model, 1.3, 20, PredictSettings(prior_ankle_zero="foot_flat"))
    shift = flat["ankle_angle_r"] - plain["ankle_angle_r"]
    assert np.allclose(shift, shift[0]) and 0 < abs(shift[0]) < math.radians(3)


@pytest.mark.parametrize("field, value", [("prior_pelvis_offset_deg", 31.0), ("trunk_lean_deg", -25.0),
                                          ("trunk_lean_deg", True), ("prior_ankle_zero", "heel")])
def test_prior_options_are_checked(field, value):
    with pytest.raises(InputError, match=field):
        PredictSettings(**{field: value})
