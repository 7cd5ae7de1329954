"""The device layer: every kind of passive device, its law for NumPy and CasADi, its geometry,
its design space and its design variables for the gait NLP.

Today's device is the paper's: a tension-only linear spring per leg between two body-fixed points
(:mod:`.spring`), placed in the u-v design space (:mod:`.design_space`) by a :class:`Design`
(:mod:`.design`), worn on a fixed motion (:mod:`.assist`) or carried by the gait NLP
(:mod:`.variables`).
"""

from .assist import (
           AssistedGait,
           SpringState,
           assist,
           assist_design,
           external_force_pair,
           spring_state,
)
from .design import (
           D_S_RANGE,
           FREE_LENGTH_SCALE,
           Attachment,
           Design,
           initial_length,
           spring_pair,
           springs_for_design,
)
from .design_space import BANDS, DesignSpace
from .spring import SMOOTH_WIDTH_M, Spring, tension

__all__ = ["BANDS", "AssistedGait", "Attachment", "D_S_RANGE", "Design", "DesignSpace", "FREE_LENGTH_SCALE", "SMOOTH_WIDTH_M",
           "Spring", "SpringState", "assist", "assist_design", "external_force_pair", "initial_length",
           "spring_pair", "spring_state", "springs_for_design", "tension"]
