"""The study's design landscape: read off step 1's coarse stage at step 1's resolution, computed at another."""

from walkassist.optimize.placement import DEFAULT_RESOLUTION
from walkassist.study import default_config, validate_config
from walkassist.study.pipeline import landscape_from_placement, landscape_stages, placement_stages


def _config(resolution: int):
    data = default_config().model_dump(mode="json")
    data["placement"]["landscape_resolution"] = resolution
    return validate_config(data)


def test_the_default_landscape_is_step_1s_coarse_stage():
    config = default_config()
    assert config.placement.landscape_resolution == DEFAULT_RESOLUTION and landscape_from_placement(config)
    for gaits, prefix in (("study", ""), ("normative", "normative_")):
        (placement,), (landscape,) = placement_stages(config, gaits), landscape_stages(config, gaits)
        assert placement.params["landscape"] and landscape.params["placement"] == f"{prefix}placement"
        assert f"{prefix}placement" in landscape.upstream


def test_another_resolution_is_computed_by_the_landscape_stage():
    config = _config(2 * DEFAULT_RESOLUTION)
    assert not landscape_from_placement(config)
    (placement,), (landscape,) = placement_stages(config), landscape_stages(config)
    assert "landscape" not in placement.params and "placement" not in landscape.params
    assert "placement" not in landscape.upstream
