"""Several trials of one subject: the mean gait and its spread (fast, on seeded walking-like
cycles), and a device designed on the mean and worn on each trial (slow: step 1's global search).
"""

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.errors import InputError
from walkassist.gait.data.trials import PHASE_FRAMES, mean_gait


def test_the_mean_of_one_motion_at_two_paces_is_that_motion_at_the_mean_pace():
    """Two trials that are the same motion at stride times 1.0 and 1.2 s: their mean is the motion
    at 1.1 s, velocities and accelerations included (the derivatives scale with the stride time;
    to the periodic cubic spline's resampling of 241 frames: 1e-5, 1e-4 and 1e-3 of each column's
    range, its error growing with each derivative), and every angle's SD is zero."""
    model = HumanModel()
    trials = [synthetic_gait(model, frames=241, seed=3, stride_time=t, noise=0.0) for t in (1.0, 1.2)]
    expected = synthetic_gait(model, frames=PHASE_FRAMES, seed=3, stride_time=1.1, noise=0.0)
    result = mean_gait(trials, ["slow", "fast"])
    mean = result.mean
    assert mean.stride_time == pytest.approx(1.1) and mean.source == "measured"
    angles = slice(2, None)
    for name, tolerance in (("q", 1e-5), ("qd", 1e-4), ("qdd", 1e-3)):
        ours, theirs = getattr(mean, name)[:, angles], getattr(expected, name)[:, angles]
        assert np.max(np.abs(ours - theirs) / np.ptp(theirs, axis=0)) < tolerance, name
    assert max(np.max(result.sd[f"q_{n}"]) for n in model.coordinate_names[2:]) < 1e-9
    assert result.as_dict()["trials"][1]["name"] == "fast"


def test_the_spread_is_the_between_trial_sd_at_each_phase():
    """Three seeded trials: the SD curves are numpy's SD (ddof 1) of the trials resampled at each
    phase, checked at the frames the trials share (0, 50, 100 %), and the mean moment is the mean."""
    model = HumanModel()
    trials = [synthetic_gait(model, frames=101, seed=s, noise=0.05) for s in (1, 2, 3)]
    result = mean_gait(trials)
    k = model.coordinate_names.index("knee_angle_r")
    for frame in (0, 50, 100):
        values = np.degrees([g.q[frame, k] for g in trials])
        assert result.sd["q_knee_angle_r"][frame] == pytest.approx(np.std(values, ddof=1), rel=1e-9)
        assert result.mean.moments[frame, k] == pytest.approx(np.mean([g.moments[frame, k] for g in trials]))


def test_trials_of_different_bodies_or_speeds_are_refused():
    a = synthetic_gait(HumanModel(), seed=1)
    with pytest.raises(InputError, match="one subject"):
        mean_gait([a, synthetic_gait(HumanModel(1.80, 80.0), seed=1)])
    with pytest.raises(InputError, match="one subject at one speed"):
        mean_gait([a, synthetic_gait(HumanModel(), speed=1.8, seed=1)])
    with pytest.raises(InputError, match="two or more"):
        mean_gait([a])


@pytest.mark.slow
def test_a_design_on_the_mean_worn_on_each_trial():
    """Step 1 on the mean of three seeded trials, worn on each: each trial's Eq. 2 with the design is
    evaluate_design's on that trial, and the spread is over those reductions."""
    from walkassist.optimize import evaluate_design
    from walkassist.study.trials import design_on_mean

    model = HumanModel()
    trials = mean_gait([synthetic_gait(model, frames=101, seed=s, noise=0.03) for s in (1, 2, 3)])
    result = design_on_mean(trials)
    for trial, worn in zip(trials.trials, result.worn):
        direct = evaluate_design(trial, result.placement)
        assert worn.assisted.objective == pytest.approx(direct.assisted.objective, rel=1e-12)
    summary = result.as_dict()["reduction_pct"]
    assert summary["min"] <= summary["mean"] <= summary["max"]
    assert summary["sd"] == pytest.approx(np.std(result.reductions_pct, ddof=1))
    assert result.table().splitlines()[-1].startswith("worn on the 3 trials")
