"""The tutorial's Python blocks that need no gait solve run as written (docs/tutorial.md)."""

from pathlib import Path

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device import Attachment, assist
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import optimize_stiffness

from .test_docs_code import python_blocks

TUTORIAL = Path(__file__).parents[1] / "docs" / "tutorial.md"


def python_block(after: str) -> str:
    """The first ```python block of the tutorial after the line containing ``after``."""
    line = next(k for k, text in enumerate(TUTORIAL.read_text(encoding="utf-8").splitlines(), 1) if after in text)
    return next(source for start, source in python_blocks(TUTORIAL) if start > line)


@pytest.fixture(scope="module")
def gaits_and_designs():
    """Step 2 on seeded synthetic gaits at the study's four speeds and a fixed placement (the
    block's inputs; no solve)."""
    model = HumanModel()
    gaits = {v: synthetic_gait(model, v, frames=41, seed=k) for k, v in enumerate((0.9, 1.1, 1.3, 1.5))}
    return gaits, optimize_stiffness(gaits, Attachment(0.4, 0.02, 0.6, 0.05), grid=11, maxfev=60)


def test_the_step_2_design_block_rebuilds_the_designs_it_says(gaits_and_designs):
    """The block "For a step-2 design ..." builds the 1.3 m/s speed-specific and the general design's
    springs from the paper's variables; its last line says their Eq. 2 equals the designs' own."""
    gaits, designs = gaits_and_designs
    namespace = {"gaits": gaits, "designs": designs, "assist": assist}
    block = python_block("For a step-2 design, build its springs")
    *body, last = block.strip().splitlines()
    exec("\n".join(body), namespace)
    assert last.startswith("specific.objective, general.objective")
    specific, general = namespace["specific"], namespace["general"]
    # the same springs on the same gait as the designs' own evaluation: equal to rounding
    assert np.isclose(specific.objective, designs.speed_specific[2].objective, rtol=1e-9, atol=0.0)
    assert np.isclose(general.objective, designs.general[2].objective, rtol=1e-9, atol=0.0)
