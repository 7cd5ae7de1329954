"""OpenSim Moco's 2D predictive walking example, timed (run in the OpenSim environment).

The two problems of opensim-core's ``Bindings/Python/examples/Moco/example2DWalking/example2DWalking.py``
(after Falisse et al. 2019; model ``2D_gait.osim``: the gait10dof18musc muscles as
DeGrooteFregly2016Muscle with rigid tendons, two smooth contact spheres per foot, a lumbar
coordinate actuator), set up here with Moco's Python API without visualization:

``--stage tracking``
    the guess generator: MocoTrack of the example's reference coordinates (low-pass 6 Hz, global
    weight 1) and of its ground reactions (``referenceGRF.xml``, weight 1), control effort weight
    10, left/right periodicity of the half cycle (0 to 0.470089 s), the example's coordinate bounds,
    MocoTrack's default mesh and solver settings. The solution is written to
    ``OUT/gaitTracking_solution.sto``.
``--stage prediction``
    the predictive problem: average speed 1.2 m/s (MocoAverageSpeedGoal), the cubed controls per
    distance (weight 10), the same periodicity and bounds, the half cycle's duration free in
    [0.4, 0.6] s, 50 mesh intervals (MocoCasADiSolver's default Hermite-Simpson), IPOPT tolerances
    1e-4, at most 1000 iterations, started from the tracking solution in ``OUT``.

Never import this module where CasADi is imported (OpenSim bundles its own CasADi).

Usage::

    /work/osim-venv/bin/python benchmarks/moco_walking_prediction.py --stage tracking|prediction \\
        --example-dir DIR --out OUT

with DIR holding the example's ``2D_gait.osim``, ``referenceCoordinates.sto``,
``referenceGRF.sto`` and ``referenceGRF.xml`` (the script runs there: the loads file names the
data file relative to it). Prints one JSON line: ``{"stage": ..., "wall_s": ..., "cpu_s": ...,
"iterations": ..., "status": ..., "success": ..., "objective": ...}``; ``cpu_s`` is this process's
user + system time over all its threads.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import time

import opensim as osim

DEG = math.pi / 180.0
# the example's bounds on the coordinates' values (rad, or m for pelvis_tx/ty)
BOUNDS = (("groundPelvis/pelvis_tilt", [-20 * DEG, -10 * DEG]), ("groundPelvis/pelvis_tx", [0, 1]),
          ("groundPelvis/pelvis_ty", [0.75, 1.25]), ("hip_l/hip_flexion_l", [-10 * DEG, 60 * DEG]),
          ("hip_r/hip_flexion_r", [-10 * DEG, 60 * DEG]), ("knee_l/knee_angle_l", [-50 * DEG, 0]),
          ("knee_r/knee_angle_r", [-50 * DEG, 0]), ("ankle_l/ankle_angle_l", [-15 * DEG, 25 * DEG]),
          ("ankle_r/ankle_angle_r", [-15 * DEG, 25 * DEG]), ("lumbar/lumbar", [0, 20 * DEG]))
GUESS = "gaitTracking_solution.sto"


def cpu_seconds() -> float:
    """User + system CPU time of this process (all threads), s."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def mirrored(name: str) -> str:
    """The other side's state of a right or left state (``_r`` and ``_l`` swapped)."""
    return name.replace("_r", "_l") if "_r" in name else name.replace("_l", "_r")


def add_symmetry(problem, processor) -> None:
    """The example's periodicity of a half cycle: each side's final state is the other's initial.

    Coordinates and speeds of one side pair with the other side's; the pelvis and lumbar states
    (except pelvis_tx's value, which advances) with themselves; muscle activations across sides;
    and the lumbar actuator's control with itself.
    """
    symmetry = osim.MocoPeriodicityGoal("symmetryGoal")
    problem.addGoal(symmetry)
    model = processor.process()
    model.initSystem()
    names = model.getStateVariableNames()
    for i in range(model.getNumStateVariables()):
        state = names.getitem(i)
        sided = "_r" in state or "_l" in state
        if state.startswith("/jointset"):
            if sided:
                symmetry.addStatePair(osim.MocoPeriodicityGoalPair(state, mirrored(state)))
            elif "pelvis_tx/value" not in state:
                symmetry.addStatePair(osim.MocoPeriodicityGoalPair(state))
        elif state.endswith("/activation") and sided:
            symmetry.addStatePair(osim.MocoPeriodicityGoalPair(state, mirrored(state)))
    symmetry.addControlPair(osim.MocoPeriodicityGoalPair("/lumbarAct"))


def set_example_solver(solver, verbosity: int, max_iterations: int) -> None:
    """The examples' MocoCasADiSolver settings: 50 mesh intervals, IPOPT, tolerances 1e-4."""
    solver.set_num_mesh_intervals(50)
    solver.set_verbosity(verbosity)
    solver.set_optim_solver("ipopt")
    solver.set_optim_convergence_tolerance(1e-4)
    solver.set_optim_constraint_tolerance(1e-4)
    solver.set_optim_max_iterations(max_iterations)


def set_bounds(problem) -> None:
    """The example's bounds on the coordinates' values."""
    for path, bounds in BOUNDS:
        problem.setStateInfo(f"/jointset/{path}/value", bounds)


def tracking_study():
    """The example's tracking problem (states and ground reactions), MocoTrack's default solver."""
    track = osim.MocoTrack()
    track.setName("gaitTracking")
    reference = osim.TableProcessor("referenceCoordinates.sto")
    reference.append(osim.TabOpLowPassFilter(6))
    processor = osim.ModelProcessor("2D_gait.osim")
    track.setModel(processor)
    track.setStatesReference(reference)
    track.set_states_global_tracking_weight(1)
    track.set_allow_unused_references(True)
    track.set_track_reference_position_derivatives(True)
    track.set_apply_tracked_states_to_guess(True)
    track.set_initial_time(0.0)
    track.set_final_time(0.470089)
    study = track.initialize()
    problem = study.updProblem()
    add_symmetry(problem, processor)
    osim.MocoControlGoal.safeDownCast(problem.updGoal("control_effort")).setWeight(10)
    contact = osim.MocoContactTrackingGoal("contact", 1)
    contact.setExternalLoadsFile("referenceGRF.xml")
    for side in "rl":
        spheres = osim.StdVectorString()
        spheres.append(f"contactHeel_{side}")
        spheres.append(f"contactFront_{side}")
        contact.addContactGroup(spheres, "Right_GRF" if side == "r" else "Left_GRF")
    contact.setProjection("plane")
    contact.setProjectionVector(osim.Vec3(0, 0, 1))
    problem.addGoal(contact)
    set_bounds(problem)
    return study


def prediction_study(guess_file: str):
    """The example's predictive problem, started from the tracking solution."""
    study = osim.MocoStudy()
    study.setName("gaitPrediction")
    problem = study.updProblem()
    processor = osim.ModelProcessor("2D_gait.osim")
    problem.setModelProcessor(processor)
    add_symmetry(problem, processor)
    speed = osim.MocoAverageSpeedGoal("speed")
    problem.addGoal(speed)
    speed.set_desired_average_speed(1.2)
    effort = osim.MocoControlGoal("effort", 10)
    problem.addGoal(effort)
    effort.setExponent(3)
    effort.setDivideByDisplacement(True)
    problem.setTimeBounds(0, [0.4, 0.6])
    set_bounds(problem)
    solver = study.initCasADiSolver()
    set_example_solver(solver, verbosity=2, max_iterations=1000)
    solver.setGuessFile(guess_file)
    return study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stage", choices=("tracking", "prediction"), required=True)
    parser.add_argument("--example-dir", required=True)
    parser.add_argument("--out", required=True, help="folder of the tracking solution (written, then read)")
    args = parser.parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    os.chdir(args.example_dir)
    start, cpu = time.perf_counter(), cpu_seconds()
    study = tracking_study() if args.stage == "tracking" else prediction_study(os.path.join(out, GUESS))
    solution = study.solve()
    wall, cpu = time.perf_counter() - start, cpu_seconds() - cpu
    success = solution.success()
    solution.unseal()
    if args.stage == "tracking" and success:
        solution.write(os.path.join(out, GUESS))
    print(json.dumps({"stage": args.stage, "wall_s": wall, "cpu_s": cpu, "iterations": solution.getNumIterations(),
                      "status": solution.getStatus(), "success": success, "objective": solution.getObjective(),
                      "grid_points": solution.getNumTimes(), "final_time_s": solution.getFinalTime()}))


if __name__ == "__main__":
    main()
