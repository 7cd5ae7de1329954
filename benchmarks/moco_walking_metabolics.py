"""OpenSim Moco's 2D muscle-driven metabolic walking example, timed (run in the OpenSim environment).

The problem of opensim-core's ``example2DWalkingMetabolics`` (OpenSim/Examples/Moco/example2DWalking,
Falisse et al. 2019's 2D model ``2D_gait.osim``: the gait10dof18musc muscles as
DeGrooteFregly2016Muscle with rigid tendons, four smooth contact spheres): half a gait cycle on
50 mesh intervals (Hermite-Simpson), tracking the example's reference coordinates (weight 30),
control effort (0.1) and the Bhargava et al. (2004) smoothed metabolic cost per distance and mass
(0.1), left/right periodicity, IPOPT tolerances 1e-4. This script sets the same problem up with
Moco's Python API (no visualization) and prints its wall time, iterations and cost of transport,
so that ``bench_muscle_gait.py`` reports walkassist's muscle-driven prediction beside it.

Never import this module where CasADi is imported (OpenSim bundles its own CasADi).

Usage::

    /work/osim-venv/bin/python benchmarks/moco_walking_metabolics.py --example-dir DIR

with DIR holding the example's ``2D_gait.osim`` and ``referenceCoordinates.sto`` (from an
opensim-core checkout). Prints one JSON line: ``{"wall_s": ..., "cpu_s": ..., "iterations": ...,
"status": ..., "cost_of_transport_J_per_kg_m": ...}``; ``cpu_s`` is this process's user + system
time over all its threads (Moco evaluates the NLP's functions in parallel threads).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import opensim as osim

# the example's periodicity, bounds and solver settings, shared with its predictive problem (this folder)
from moco_walking_prediction import add_symmetry, cpu_seconds, set_bounds, set_example_solver

MUSCLES = ("hamstrings", "bifemsh", "glut_max", "iliopsoas", "rect_fem", "vasti", "gastroc", "soleus", "tib_ant")


def build(example_dir: str):
    """The example's MocoStudy (see the module docstring)."""
    track = osim.MocoTrack()
    track.setName("walking_metabolics")
    model = osim.Model(os.path.join(example_dir, "2D_gait.osim"))
    metabolics = osim.Bhargava2004SmoothedMuscleMetabolics()
    metabolics.setName("metabolic_cost")
    metabolics.set_use_smoothing(True)
    for kind in MUSCLES:
        for side in "rl":
            name = f"{kind}_{side}"
            metabolics.addMuscle(name, osim.Muscle.safeDownCast(model.getComponent(name)))
    model.addComponent(metabolics)
    model.finalizeConnections()
    processor = osim.ModelProcessor(model)
    track.setModel(processor)
    reference = osim.TableProcessor(os.path.join(example_dir, "referenceCoordinates.sto"))
    reference.append(osim.TabOpLowPassFilter(6))
    track.setStatesReference(reference)
    track.set_states_global_tracking_weight(30)
    track.set_allow_unused_references(True)
    track.set_track_reference_position_derivatives(True)
    track.set_apply_tracked_states_to_guess(True)
    track.set_initial_time(0.0)
    # the example's 0.47008941 s, less 1e-7 s: with the C++ example's copy of the reference the
    # low-pass filter's resampling ends the states 7e-8 s earlier, which MocoTrack refuses
    track.set_final_time(0.47008941 - 1e-7)
    study = track.initialize()
    problem = study.updProblem()
    add_symmetry(problem, processor)
    osim.MocoControlGoal.safeDownCast(problem.updGoal("control_effort")).setWeight(0.1)
    metabolic_goal = osim.MocoOutputGoal("met", 0.1)
    problem.addGoal(metabolic_goal)
    metabolic_goal.setOutputPath("/metabolic_cost|total_metabolic_rate")
    metabolic_goal.setDivideByDisplacement(True)
    metabolic_goal.setDivideByMass(True)
    set_bounds(problem)
    solver = osim.MocoCasADiSolver.safeDownCast(study.updSolver())
    solver.resetProblem(problem)
    set_example_solver(solver, verbosity=0, max_iterations=10000)
    return study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example-dir", required=True)
    args = parser.parse_args()
    start, cpu = time.perf_counter(), cpu_seconds()
    study = build(args.example_dir)
    solution = study.solve()
    wall, cpu = time.perf_counter() - start, cpu_seconds() - cpu
    solution.unseal()
    print(json.dumps({"wall_s": wall, "cpu_s": cpu, "iterations": solution.getNumIterations(), "status": solution.getStatus(),
                      "success": solution.success(),
                      # the goal's weight is 0.1: the cost of transport is ten times its term
                      "cost_of_transport_J_per_kg_m": 10.0 * solution.getObjectiveTerm("met")}))


if __name__ == "__main__":
    main()
