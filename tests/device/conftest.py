"""Fixtures of the device tests: the default body and a seeded synthetic walking motion on it."""

import pytest

from walkassist import HumanModel
from walkassist.gait.data.synthetic import synthetic_gait


@pytest.fixture(scope="module")
def model():
    return HumanModel()


@pytest.fixture(scope="module")
def gait(model):
    return synthetic_gait(model, 1.3, frames=121, seed=3)
