"""The device layer: every kind of passive device, its law for NumPy and CasADi, its geometry,
its design space and its design variables for the gait NLP.

The kinds follow one protocol (:mod:`.protocol`): the paper's band, a tension-only linear spring
per leg between two body-fixed points (:mod:`.spring`), placed in the u-v design space
(:mod:`.design_space`) by a :class:`Design` (:mod:`.design`); rotary springs at a joint
(:mod:`.rotary`) and clutched bands (:mod:`.clutched`), with clutches timed by phase, gait events or
a joint angle (:mod:`.clutch`); described without code (:mod:`.describe`). Any of them is worn on a
fixed motion (:mod:`.assist`) or carried by the gait NLP (:mod:`.variables`); what a design should
reduce is an :class:`Objective` (:mod:`.objective`).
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
from .clutch import AngleWindow, EventWindow, PhaseWindow, gait_events
from .clutched import ClutchedBand
from .design_space import BANDS, DesignSpace
from .objective import Objective, ObjectiveTerm
from .protocol import Device, DeviceState
from .rotary import RotarySpring
from .spring import SMOOTH_WIDTH_M, Spring, tension

__all__ = ["BANDS", "AngleWindow", "AssistedGait", "Attachment", "ClutchedBand", "D_S_RANGE", "Design", "DesignSpace",
           "Device", "DeviceState", "EventWindow", "FREE_LENGTH_SCALE", "Objective", "ObjectiveTerm", "PhaseWindow",
           "RotarySpring", "SMOOTH_WIDTH_M", "Spring", "SpringState", "assist", "assist_design", "external_force_pair",
           "gait_events", "initial_length", "spring_pair", "spring_state", "springs_for_design", "tension"]
