"""OpenSim's DeGrooteFregly2016Muscle on the cases of ``check_opensim_muscle.py``.

Runs in the separate OpenSim environment (imports OpenSim and NumPy, never walkassist or casadi)::

    /work/osim-venv/bin/python benchmarks/opensim_muscle_cases.py CASES.json RESULTS.json

For every muscle of CASES.json a one-muscle model (ground to a body on a slider whose coordinate is
the muscle-tendon length) is built with the case's parameters, then:

* the curves and the Hill equilibrium residual (``calcEquilibriumResidual``, in maximal isometric
  forces) at the given inputs;
* the activation derivative (``computeStateVariableDerivatives`` with the excitation as control);
* isometric equilibria (``equilibrateMuscles`` at fixed lengths and activations);
* an isometric contraction (fixed length, an excitation pulse) and an isokinetic one (length
  prescribed as a linear function of time, constant activation), integrated by OpenSim's Manager
  with the muscle's explicit tendon dynamics.
"""

from __future__ import annotations

import json
import os
import sys

import numpy as np
import opensim as osim

# OpenSim would otherwise append to opensim.log in the working directory.
osim.Logger.removeFileSink()


def build(p: dict, settings: dict, prescribed=None, excitation=None):
    """One-muscle model; ``prescribed`` = (length at t=0, velocity) for an isokinetic slide,
    ``excitation`` = (times, values) of a piecewise-linear control."""
    model = osim.Model()
    model.setGravity(osim.Vec3(0))
    body = osim.Body("slider_body", 1.0, osim.Vec3(0), osim.Inertia(1.0))
    model.addBody(body)
    joint = osim.SliderJoint("slider", model.getGround(), body)
    coordinate = joint.updCoordinate()
    coordinate.setName("length")
    coordinate.setRangeMin(0.0)
    coordinate.setRangeMax(5.0)
    model.addJoint(joint)
    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.setName(p["name"])
    muscle.set_max_isometric_force(p["max_isometric_force"])
    muscle.set_optimal_fiber_length(p["optimal_fiber_length"])
    muscle.set_tendon_slack_length(p["tendon_slack_length"])
    muscle.set_pennation_angle_at_optimal(p["pennation_angle"])
    muscle.set_max_contraction_velocity(p["max_contraction_velocity"] / p["optimal_fiber_length"])
    muscle.set_tendon_strain_at_one_norm_force(np.log(6.0) / p["tendon_stiffness"])
    muscle.set_fiber_damping(settings["fiber_damping"])
    muscle.set_activation_time_constant(settings["activation_time_constant"])
    muscle.set_deactivation_time_constant(settings["deactivation_time_constant"])
    muscle.set_activation_dynamics_smoothing(settings["activation_smoothing"])
    muscle.set_tendon_compliance_dynamics_mode("explicit")
    muscle.addNewPathPoint("origin", model.getGround(), osim.Vec3(0))
    muscle.addNewPathPoint("insertion", body, osim.Vec3(0))
    model.addForce(muscle)
    controller = osim.PrescribedController()
    controller.addActuator(muscle)
    function = osim.PiecewiseLinearFunction()
    times, values = excitation if excitation is not None else ([0.0, 10.0], [0.5, 0.5])
    for t, v in zip(times, values):
        function.addPoint(t, v)
    controller.prescribeControlForActuator(p["name"], function)
    model.addController(controller)
    if prescribed is not None:
        coordinate.setPrescribedFunction(osim.LinearFunction(prescribed[1], prescribed[0]))
        coordinate.setDefaultIsPrescribed(True)
    state = model.initSystem()
    muscle = osim.DeGrooteFregly2016Muscle.safeDownCast(model.getMuscles().get(p["name"]))
    return model, state, muscle


def pointwise(p, settings, case) -> dict:
    model, state, muscle = build(p, settings)
    x = case["inputs"]
    residual = [muscle.calcEquilibriumResidual(l, v, a, f, df) for l, v, a, f, df in
                zip(x["length"], x["velocity"], x["activation"], x["tendon_force"], x["tendon_force_rate"])]
    c = case["curves"]
    curves = {
        "active_force_length": [muscle.calcActiveForceLengthMultiplier(v) for v in c["fiber_length"]],
        "passive_force_length": [muscle.calcPassiveForceMultiplier(v) for v in c["fiber_length"]],
        "force_velocity": [muscle.calcForceVelocityMultiplier(v) for v in c["fiber_velocity"]],
        "tendon_force_length": [muscle.calcTendonForceMultiplier(v) for v in c["tendon_length"]],
        "tendon_length": [muscle.calcTendonForceLengthInverseCurve(v) for v in c["tendon_force"]],
    }
    rates = []
    for e, a in zip(case["activation_rate"]["excitation"], case["activation_rate"]["activation"]):
        controls = model.updControls(state)
        controls.set(0, e)
        model.setControls(state, controls)
        muscle.setActivation(state, a)
        model.realizeAcceleration(state)
        rates.append(muscle.getStateVariableDerivativeValue(state, "activation"))
    return {"equilibrium_residual": residual, "curves": curves, "activation_rate": rates}


def equilibria(p, settings, case) -> list[float]:
    out = []
    for length, a in zip(case["length"], case["activation"]):
        model, state, muscle = build(p, settings, excitation=([0.0, 10.0], [a, a]))
        model.getCoordinateSet().get("length").setValue(state, length)
        muscle.setActivation(state, a)
        model.equilibrateMuscles(state)
        out.append(muscle.getNormalizedTendonForce(state))
    return out


def simulate(p, settings, case) -> dict:
    settings = {**settings, "fiber_damping": 0.0}  # see check_opensim_muscle.py
    prescribed = (case["length_at_0"], case["velocity"])
    model, state, muscle = build(p, settings, prescribed=prescribed,
                                 excitation=(case["excitation_times"], case["excitation_values"]))
    model.getCoordinateSet().get("length").setValue(state, case["length_at_0"])
    muscle.setActivation(state, case["activation_at_0"])
    muscle.setNormalizedTendonForce(state, case["tendon_force_at_0"])
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-10)
    manager.setIntegratorMaximumStepSize(1e-3)
    manager.initialize(state)
    manager.integrate(case["duration"])
    table = manager.getStatesTable()
    time = np.array(table.getIndependentColumn())
    labels = list(table.getColumnLabels())
    column = lambda suffix: table.getDependentColumn(next(l for l in labels if l.endswith(suffix))).to_numpy()
    return {"time": time.tolist(), "activation": column("/activation").tolist(),
            "tendon_force": column("/normalized_tendon_force").tolist()}


def main() -> None:
    cases_file, results_file = sys.argv[1:3]
    with open(cases_file, encoding="utf-8") as f:
        cases = json.load(f)
    settings = cases["settings"]
    results = {"opensim_version": osim.GetVersion(), "muscles": {}}
    for name, case in cases["muscles"].items():
        p = case["parameters"]
        results["muscles"][name] = {
            "pointwise": pointwise(p, settings, case["pointwise"]),
            "isometric_equilibrium": equilibria(p, settings, case["isometric_equilibrium"]),
            "simulations": {k: simulate(p, settings, c) for k, c in case["simulations"].items()},
        }
    tmp = f"{results_file}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(results, f)
    os.replace(tmp, results_file)


if __name__ == "__main__":
    main()
