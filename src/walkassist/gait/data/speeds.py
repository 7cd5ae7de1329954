"""Walking speeds: the range users may ask for and the checks every gait problem shares."""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from .result import Gait

#: Speeds users may ask for, m/s.
SPEED_RANGE_M_S = (0.7, 1.8)


def check_speed(speed) -> float:
    """Validate a walking speed (m/s) against :data:`SPEED_RANGE_M_S`."""
    low, high = SPEED_RANGE_M_S
    if isinstance(speed, bool) or not isinstance(speed, (int, float, np.floating)) or not (low <= speed <= high):
        raise InputError("speed", speed, f"a walking speed in {low}-{high} m/s")
    return float(speed)


def distinct_speeds(speeds) -> list[float]:
    """Validate walking speeds (m/s, :func:`check_speed` each): at least one, each once."""
    speeds = [check_speed(v) for v in speeds]
    if not speeds or len(set(speeds)) != len(speeds):
        raise InputError("speeds", speeds, "at least one speed, each once")
    return speeds


def gait_per_speed(field: str, gaits, speeds) -> dict:
    """``gaits`` (a mapping of speed, m/s, to Gait) keyed by float speed, checked to hold a Gait
    for every one of ``speeds``; ``field`` names the argument in the error."""
    gaits = {float(v): g for v, g in dict(gaits).items()}
    for v in speeds:
        if not isinstance(gaits.get(v), Gait):
            raise InputError(field, sorted(gaits), f"a Gait for every speed ({v:g} m/s missing)")
    return gaits
