"""The gait layer: gait problems transcribed into NLPs and their data.

- :mod:`.nlp` — the transcription: the half-cycle collocation NLP built from cost terms
  (:mod:`.nlp.terms`) and an actuation (:mod:`.nlp.actuation`), its exact Hessian, the coupling
  of several speeds, the second-order check and the cache of built NLPs.
- :mod:`.problems` — the problems: prediction (one solve, :mod:`.problems.predict`; the
  multi-start policy, :mod:`.problems.multistart`), tracking, co-design with the device.
- :mod:`.data` — the :class:`Gait` result and its files, gaits from lab files (OpenSim files, C3D,
  several trials) and the normative adult, the reference data and the validation against them.
"""

from .data.c3d import from_c3d
from .data.lab import from_data, hip_in_pelvis_of_osim, normative
from .data.reference import reference_at
from .data.result import Gait
from .data.synthetic import synthetic_gait
from .data.trials import TrialSet, mean_gait
from .data.validation import validate
from .nlp.cache import NLPCache
from .nlp.collocation import CollocationSettings
from .problems.multistart import (FALLBACK_RESTARTS, Optima, Optimum, load_optima, predict, predict_best,
                                  predict_optima, predict_speeds)
from .problems.settings import PredictSettings
from .problems.starts import (DEFAULT_STARTS, FALLBACK_STARTS, MUSCLE_DEFAULT_STARTS, MUSCLE_FALLBACK_STARTS,
                              NAMED_STARTS, NORMATIVE_STARTS, perturbed_start)
from .problems.track import TrackSettings, track, track_reference

__all__ = ["CollocationSettings", "DEFAULT_STARTS", "FALLBACK_RESTARTS", "FALLBACK_STARTS", "Gait", "NLPCache",
           "MUSCLE_DEFAULT_STARTS", "MUSCLE_FALLBACK_STARTS", "NAMED_STARTS", "NORMATIVE_STARTS", "Optima", "Optimum",
           "PredictSettings", "TrackSettings", "TrialSet", "from_c3d", "from_data", "hip_in_pelvis_of_osim",
           "load_optima", "mean_gait", "normative", "perturbed_start", "predict", "predict_best", "predict_optima",
           "predict_speeds", "reference_at", "synthetic_gait", "track", "track_reference", "validate"]
