"""Design optimization: the batched objective, step 1 (placement), step 2 (stiffness), a design
worn on any gait (evaluate), the step-1 design landscape, the transfer of designs between gait
sources, designs for a population, and the joint design on a fixed motion. (The co-design of
springs and gait, which runs these with the gait problems, is a study: :mod:`walkassist.study.codesign`.)"""

from .batch import SMOOTH_WIDTH_M, BatchObjective
from .evaluate import DesignEvaluation, evaluate_design
from .files import gait_fingerprint, save_placement, save_stiffness
from .landscape import PlacementLandscape, placement_landscape
from .placement import (DEFAULT_STIFFNESS_N_PER_M, BandPairOptimum, PlacementResult, StartOptimum, band_pair_table,
                        load_placement, optimize_placement, placement_at_bounds, placement_table, rank_band_pairs,
                        stiffness_sensitivity)
from .population import PopulationDesign, SizeDesign, optimize_population_design, polish_design
from .stiffness import (SpeedDesign, StiffnessResult, designs_at_bounds, load_stiffness, optimize_stiffness,
                        stiffness_with_placement)
from .transfer import transfer_table

__all__ = ["BandPairOptimum", "BatchObjective", "DEFAULT_STIFFNESS_N_PER_M", "DesignEvaluation", "PlacementLandscape",
           "PlacementResult", "PopulationDesign", "StartOptimum", "SMOOTH_WIDTH_M", "SizeDesign", "SpeedDesign",
           "StiffnessResult", "band_pair_table", "designs_at_bounds", "evaluate_design", "gait_fingerprint",
           "load_placement", "load_stiffness", "optimize_placement", "optimize_population_design", "optimize_stiffness",
           "placement_at_bounds", "placement_landscape", "placement_table", "polish_design", "rank_band_pairs",
           "save_placement", "save_stiffness", "stiffness_sensitivity", "stiffness_with_placement", "transfer_table"]
