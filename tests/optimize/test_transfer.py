"""The transfer of designs between gait sources (walkassist.optimize.transfer)."""

import dataclasses

import pytest

from walkassist import HumanModel
from walkassist.device import Attachment
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import (
    load_placement,
    load_stiffness,
    optimize_placement,
    optimize_stiffness,
)
from walkassist.optimize.transfer import transfer_table

SPEEDS = (1.1, 1.3)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """Seeded synthetic gaits at two speeds and their step-1 and step-2 records, as on disk."""
    model = HumanModel()
    gaits = {v: synthetic_gait(model, v, seed=3) for v in SPEEDS}
    folder = tmp_path_factory.mktemp("designs")
    placement = optimize_placement(gaits[1.3], stiffness=5000.0)
    placement.save(folder / "placement")
    stiffness = optimize_stiffness([gaits[v] for v in SPEEDS], placement, grid=21)
    stiffness.save(folder / "stiffness")
    return gaits, (load_placement(folder / "placement"), load_stiffness(folder / "stiffness" / "stiffness.json"))


@pytest.mark.slow
def test_a_source_transfers_to_itself_completely(source):
    """Worn on its own gaits, a source's designs reach exactly their own reductions: 100 %."""
    gaits, designs = source
    table = transfer_table({"predicted": gaits, "normative": gaits}, {"predicted": designs, "normative": designs}, 1.3)
    entries = [table["step1"]] + [e for kind in ("speed_specific", "general") for e in table[kind].values()]
    for entry in entries:
        for direction in ("predicted_on_normative", "normative_on_predicted"):
            assert entry[direction]["transfer_pct"] == pytest.approx(100.0, abs=1e-9)
    assert table["step1"]["same_bodies"] and table["step1"]["same_v_signs"]
    assert table["step1"]["predicted_on_normative"]["own_reduction_pct"] == pytest.approx(
        designs[0].reduction_pct, rel=1e-9)


@pytest.mark.slow
def test_swapped_ends_are_the_same_bodies(source):
    """Swapping a spring's two ends is the same spring: the bodies and v signs still match."""
    gaits, (placement, stiffness) = source
    swapped = dataclasses.replace(placement, u1=placement.u2, u2=placement.u1, v1=placement.v2, v2=placement.v1,
                                  body1=placement.body2, body2=placement.body1, point1=placement.point2,
                                  point2=placement.point1)
    swapped_stiffness = dataclasses.replace(stiffness, placement=Attachment(
        stiffness.placement.u2, stiffness.placement.v2, stiffness.placement.u1, stiffness.placement.v1))
    v1 = -placement.v1 if placement.v1 else 0.01
    flipped = dataclasses.replace(placement, v1=v1)
    flipped_stiffness = dataclasses.replace(stiffness, placement=dataclasses.replace(stiffness.placement, v1=v1))
    designs = {"predicted": (swapped, swapped_stiffness), "normative": (placement, stiffness)}
    table = transfer_table({"predicted": gaits, "normative": gaits}, designs, 1.3)
    assert table["step1"]["same_bodies"] and table["step1"]["same_v_signs"]
    table = transfer_table({"predicted": gaits, "normative": gaits},
                           {"predicted": (flipped, flipped_stiffness), "normative": (placement, stiffness)}, 1.3)
    assert table["step1"]["same_bodies"] and not table["step1"]["same_v_signs"]


@pytest.mark.slow
def test_bad_inputs_are_named(source):
    gaits, designs = source
    with pytest.raises(InputError, match="gaits"):
        transfer_table({"predicted": gaits}, {"predicted": designs}, 1.3)
    with pytest.raises(InputError, match="placement_speed"):
        transfer_table({"predicted": gaits, "normative": gaits}, {"predicted": designs, "normative": designs}, 0.9)
    with pytest.raises(InputError, match="normative"):
        transfer_table({"predicted": gaits, "normative": {1.3: gaits[1.3]}}, {"predicted": designs, "normative": designs},
                       1.3)
