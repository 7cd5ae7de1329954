"""The joint design on a fixed motion (placement, stiffness and free length together): against a
brute-force grid, never worse than its starts, and nothing to gain without stiffness.

On the synthetic gait of the device tests (no solve), with the co-design's design map.
"""

from dataclasses import replace

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device import Attachment, Design, assist, springs_for_design
from walkassist.device.variables import design_map, design_values, springs_at
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize.joint import joint_design

#: A hip-flexion spring (front of the thigh to the front of the pelvis).
PLACEMENT = Attachment(0.45, 0.03, 0.7, 0.03)


@pytest.fixture(scope="module")
def problem():
    gait = synthetic_gait(HumanModel(), speed=1.3, seed=1)
    springs = springs_for_design(gait, Design(PLACEMENT.u1, PLACEMENT.v1, PLACEMENT.u2, PLACEMENT.v2,
                                              0.0, 5000.0))
    l0 = springs[0].resting_length
    design = design_map(gait.model, PLACEMENT, (0.0, 5e4), l0)
    start = design_values(PLACEMENT, 5000.0, l0, l0)
    names = [s.name for s in springs]
    bodies = [(s.body1, s.body2) for s in springs]
    return gait, names, bodies, design, start


def test_the_design_map_reproduces_the_springs_of_its_start(problem):
    gait, names, bodies, design, start = problem
    springs = springs_for_design(gait, Design(PLACEMENT.u1, PLACEMENT.v1, PLACEMENT.u2, PLACEMENT.v2,
                                              0.0, 5000.0))
    rebuilt = springs_at(names, bodies, design.values(start))
    assert assist(gait, rebuilt).objective == pytest.approx(assist(gait, springs).objective, rel=1e-9, abs=1e-6)


def test_stiffness_and_free_length_agree_with_a_brute_force_grid(problem):
    """With the placement held (its bounds closed), the two free variables against a 41 x 41
    grid of the exact Eq. 2: the optimizer is at or below the grid's best (within the grid's
    resolution it cannot be far below: 1 % of the reduction)."""
    gait, names, bodies, design, start = problem
    fixed = replace(design, lower=tuple(start[:4]) + design.lower[4:], upper=tuple(start[:4]) + design.upper[4:])
    found = joint_design(gait, names, bodies, fixed, [start])
    kappa = np.linspace(fixed.lower[4], fixed.upper[4], 41)
    ratio = np.linspace(fixed.lower[5], fixed.upper[5], 41)
    grid = min(assist(gait, springs_at(names, bodies, fixed.values(np.r_[start[:4], k, r]))).objective
               for k in kappa for r in ratio)
    assert found.objective_W <= grid + 1e-9
    assert found.objective_W >= grid - 0.01 * (found.baseline_W - grid)
    np.testing.assert_allclose(found.design[:4], start[:4])


@pytest.mark.slow
def test_the_joint_design_is_never_worse_than_its_starts_and_gains_over_the_two_step_start(problem):
    gait, names, bodies, design, start = problem
    other = np.clip(start + np.array([0.3, -0.5, 0.2, 0.4, 1.0, 0.02]), design.lower, design.upper)
    found = joint_design(gait, names, bodies, design, [start, other])
    assert found.objective_W <= min(found.start_objectives_W)
    assert found.objective_W < found.start_objectives_W[0] - 0.1  # the free placement helps (W)
    assert np.all(found.design >= np.array(design.lower)) and np.all(found.design <= np.array(design.upper))
    two = joint_design([gait, gait], names, bodies, design, [start, other])
    assert two.objective_W == pytest.approx(found.objective_W, rel=1e-9)  # the mean of equal gaits


def test_without_stiffness_there_is_nothing_to_gain(problem):
    gait, names, bodies, design, start = problem
    slack = replace(design, upper=design.upper[:4] + (0.0,) + design.upper[5:])
    zero = np.r_[start[:4], 0.0, start[5]]
    found = joint_design(gait, names, bodies, slack, [zero])
    assert found.objective_W == pytest.approx(gait.objective, rel=1e-12)
    assert found.reduction_pct == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("field,kwargs", [("starts", {"starts": []}), ("starts[0]", {"starts": [np.full(6, 9.0)]}),
                                          ("width", {"width": 0.0}), ("gaits", {"gaits": []})])
def test_bad_input_names_the_field(problem, field, kwargs):
    gait, names, bodies, design, start = problem
    arguments = {"gaits": gait, "names": names, "spring_bodies": bodies, "design": design, "starts": [start],
                 **kwargs}
    with pytest.raises(InputError) as caught:
        joint_design(**arguments)
    assert caught.value.field == field
