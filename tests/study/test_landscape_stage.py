"""The study's design landscape: read off step 1's coarse stage at step 1's resolution, computed at another."""

import pytest

from walkassist.study import default_config, validate_config
from walkassist.study.pipeline import landscape_from_placement, landscape_stages, placement_stages


def _config(landscape_resolution: int, resolution: int = 20):
    data = default_config().model_dump(mode="json")
    data["placement"].update(landscape_resolution=landscape_resolution, resolution=resolution)
    return validate_config(data)


@pytest.mark.parametrize("config", [default_config(), _config(10, resolution=10)], ids=["default", "both 10"])
def test_a_landscape_at_step_1s_resolution_is_step_1s_coarse_stage(config):
    assert config.placement.landscape_resolution == config.placement.resolution and landscape_from_placement(config)
    for gaits, prefix in (("study", ""), ("normative", "normative_")):
        (placement,), (landscape,) = placement_stages(config, gaits), landscape_stages(config, gaits)
        assert placement.params["landscape"] and landscape.params["placement"] == f"{prefix}placement"
        assert f"{prefix}placement" in landscape.upstream


def test_another_resolution_is_computed_by_the_landscape_stage():
    config = _config(40)
    assert not landscape_from_placement(config)
    (placement,), (landscape,) = placement_stages(config), landscape_stages(config)
    assert "landscape" not in placement.params and "placement" not in landscape.params
    assert "placement" not in landscape.upstream
