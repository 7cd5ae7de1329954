"""Design optimization: the batched objective, step 1 (placement), step 2 (stiffness), a design
worn on any gait (evaluate), the step-1 design landscape, the transfer of designs between gait
sources, designs for a population, and the co-design of springs and gait."""

from .batch import SMOOTH_WIDTH_M, BatchObjective
from .codesign import CodesignResult, SpeedCodesign, codesign
from .evaluate import DesignEvaluation, evaluate_design, stiffness_with_placement
from .files import gait_fingerprint, load_placement, load_stiffness, save_placement, save_stiffness
from .landscape import PlacementLandscape, placement_landscape
from .placement import (DEFAULT_STIFFNESS_N_PER_M, BandPairOptimum, PlacementResult, StartOptimum,
                        band_pair_table, optimize_placement, placement_at_bounds, placement_table, rank_band_pairs,
                        stiffness_sensitivity)
from .population import PopulationDesign, SizeDesign, optimize_population_design, polish_design
from .stiffness import SpeedDesign, StiffnessResult, designs_at_bounds, optimize_stiffness
from .transfer import transfer_table

__all__ = ["BandPairOptimum", "band_pair_table", "rank_band_pairs", "BatchObjective", "CodesignResult", "SpeedCodesign", "codesign", "DEFAULT_STIFFNESS_N_PER_M", "DesignEvaluation", "PlacementLandscape", "PlacementResult",
           "PopulationDesign", "SMOOTH_WIDTH_M", "SizeDesign", "SpeedDesign", "StartOptimum", "StiffnessResult",
           "designs_at_bounds", "evaluate_design", "gait_fingerprint", "load_placement", "load_stiffness",
           "optimize_placement", "optimize_population_design", "optimize_stiffness", "placement_at_bounds",
           "placement_landscape", "placement_table", "polish_design", "save_placement", "save_stiffness",
           "stiffness_sensitivity", "stiffness_with_placement", "transfer_table"]
