"""Gait: predictive gait generation, tracking of users' data, gaits from lab files (OpenSim files,
C3D, several trials) and the normative adult, the Gait result and its validation."""

from .c3d import from_c3d
from .collocation import CollocationSettings
from .data import from_data, hip_in_pelvis_of_osim, normative
from .predict import (DEFAULT_STARTS, FALLBACK_RESTARTS, FALLBACK_STARTS, NORMATIVE_STARTS, PredictSettings,
                      perturbed_start, predict, predict_best, predict_speeds)
from .reference import reference_at
from .result import Gait
from .track import TrackSettings, track, track_reference
from .trials import TrialSet, mean_gait
from .validation import validate

__all__ = ["CollocationSettings", "DEFAULT_STARTS", "FALLBACK_RESTARTS", "FALLBACK_STARTS", "Gait",
           "NORMATIVE_STARTS", "PredictSettings", "TrackSettings", "TrialSet", "from_c3d", "from_data",
           "hip_in_pelvis_of_osim", "mean_gait", "normative", "perturbed_start", "predict", "predict_best",
           "predict_speeds", "reference_at", "track", "track_reference", "validate"]
