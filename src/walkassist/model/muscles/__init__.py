"""Muscle-driven body: nine muscle-tendon units per leg and a metabolic energy model.

(The interface documentation follows in this docstring once the package is complete.)
"""

from .actuation import MuscleActuation, MuscleBounds, MuscleOutputs, VariableBounds
from .metabolics import cost_of_transport
from .parameters import MUSCLE_NAMES, MuscleParameters, MuscleSettings

__all__ = ["MUSCLE_NAMES", "MuscleActuation", "MuscleBounds", "MuscleOutputs", "MuscleParameters",
           "MuscleSettings", "VariableBounds", "cost_of_transport"]
