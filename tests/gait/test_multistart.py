"""The optima of a gait prediction without IPOPT: which converged solutions count as distinct optima,
which are kept (margin, validation), and that predict_optima solves exactly what predict_best solves.

The IPOPT solve (``solve_prediction``) is replaced by a stand-in that returns synthetic gaits with a
chosen NLP objective ``J``; the validation by one that fails chosen gaits.
"""

import importlib
from types import SimpleNamespace

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError, SolverError
from walkassist.gait import Gait, predict_best, predict_optima
from walkassist.gait.data.synthetic import synthetic_gait

SPEED = 1.3
module = importlib.import_module("walkassist.gait.problems.multistart")


def _with_objective(gait: Gait, objective: float) -> Gait:
    gait.solver.update({"objective_nlp": objective, "status": "Solve_Succeeded"})
    return gait


# ------------------------------------------------------------------------ the distinct-optimum rule
def test_angle_difference_is_the_rms_over_the_angles_at_equal_phase():
    """A constant offset of d deg in one of the 9 angles (pelvis tilt and 8 joints) is an RMS of d / 3;
    the pelvis translations do not count; the same motion sampled at another stride time and frame
    count is the same curve in phase (difference at the interpolation error only)."""
    model = HumanModel()
    base = synthetic_gait(model, speed=SPEED, frames=201, seed=3, stride_time=1.1)
    names = list(model.coordinate_names)
    for name, expected in (("knee_angle_r", 0.3 / 3), ("pelvis_tilt", 0.3 / 3), ("pelvis_ty", 0.0)):
        q = base.q.copy()
        q[:, names.index(name)] += np.radians(0.3) if name != "pelvis_ty" else 0.05
        moved = Gait.from_motion(model, SPEED, base.time, q, base.qd, base.qdd)
        assert module.angle_rms_difference_deg(base, moved) == pytest.approx(expected, abs=1e-12)
    slower = synthetic_gait(model, speed=SPEED, frames=2001, seed=3, stride_time=1.3)
    assert module.angle_rms_difference_deg(base, slower) < 1e-3


def test_same_optimum_needs_equal_objective_and_equal_angles():
    """Same iff J agrees to a relative 1e-6 and the angles to 0.1 deg RMS."""
    model = HumanModel()
    gait = _with_objective(synthetic_gait(model, speed=SPEED, seed=1), 2.0)
    twin = _with_objective(synthetic_gait(model, speed=SPEED, seed=1), 2.0 * (1 + 0.9e-6))
    assert module.same_optimum(gait, twin) and module.same_optimum(twin, gait)
    assert not module.same_optimum(gait, _with_objective(synthetic_gait(model, speed=SPEED, seed=1), 2.0 * (1 + 2e-6)))
    q = gait.q.copy()
    q[:, list(model.coordinate_names).index("hip_flexion_r")] += np.radians(0.2 * 3)  # 0.2 deg RMS
    moved = _with_objective(Gait.from_motion(model, SPEED, gait.time, q, gait.qd, gait.qdd), 2.0)
    assert not module.same_optimum(gait, moved)
    q[:, list(model.coordinate_names).index("hip_flexion_r")] -= np.radians(0.2 * 3 - 0.05 * 3)  # 0.05 deg RMS
    near = _with_objective(Gait.from_motion(model, SPEED, gait.time, q, gait.qd, gait.qdd), 2.0)
    assert module.same_optimum(gait, near)


# ------------------------------------------------------------------------ the optimum filter
#: (J, seed of the synthetic motion) of each solve, in the order predict_best solves them: the two
#: default starts, then five restarts; None: the solve fails.
SOLVES = [
    (1.0, 1),              # normative tracking: the best
    (1.0 * (1 + 5e-7), 1),  # free trunk: the same optimum (J within 1e-6, same motion)
    (1.01, 2),             # restart 1: +1 %, distinct
    (1.03, 3),             # restart 2: +3 %, beyond a 2 % margin
    (1.005, 4),            # restart 3: +0.5 %, fails validation
    None,                  # restart 4: IPOPT fails
    (1.0, 5),              # restart 5: the best's J with another motion, distinct
]
#: Seeds of the synthetic gaits the stand-in validation fails.
UNREALISTIC = {4}


@pytest.fixture
def stand_in(monkeypatch):
    """solve_prediction returns the synthetic gaits of SOLVES in call order; validate fails UNREALISTIC."""
    calls = []
    solves = list(SOLVES)

    def solve(model, speed, initial_guess, *, settings=None, second_order=False, device=None, cache=None):
        outcome = solves[len(calls) % len(solves)]
        calls.append(initial_guess)
        if outcome is None:
            raise SolverError("restart", "Restoration_Failed", "hint")
        objective, seed = outcome
        return _with_objective(synthetic_gait(model, speed=speed, seed=seed), objective)

    monkeypatch.setattr(module, "solve_prediction", solve)
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=gait.solver["seed"] not in UNREALISTIC))
    return calls


def _optima(calls, **kwargs):
    calls.clear()
    return predict_optima(HumanModel(), SPEED, processes=1, restarts=5, **kwargs)


def test_every_distinct_validated_optimum_within_the_margin_is_kept(stand_in):
    labels = ["normative tracking", "normative tracking, free trunk",
              *(f"restart {k} from normative tracking" for k in range(1, 6))]
    every = _optima(stand_in)
    assert len(stand_in) == 7
    assert [o.start for o in every.optima] == [labels[0], labels[6], labels[2], labels[3]]  # increasing J, ties in order
    assert [o.gait.solver["seed"] for o in every.optima] == [1, 5, 2, 3]
    assert every.optima[0].reached_from == (labels[0], labels[1])
    assert [o.objective_gap_pct for o in every.optima] == pytest.approx([0.0, 0.0, 1.0, 3.0])
    assert all(o.validation_passed for o in every.optima)
    assert every.dropped == {labels[1]: f"same optimum as {labels[0]}", labels[4]: "fails validation",
                             labels[5]: "failed: Restoration_Failed"}
    assert [o.start for o in every.within(2.0)] == [labels[0], labels[6], labels[2]]
    assert [o.start for o in every.within(0.0)] == [labels[0], labels[6]]  # an equal J is within any margin

    two = _optima(stand_in, margin_pct=2.0)
    assert [o.start for o in two.optima] == [o.start for o in every.within(2.0)]
    assert two.dropped[labels[3]].startswith("J +3 % above the best")
    assert [o.start for o in _optima(stand_in, margin_pct=0.0).optima] == [labels[0], labels[6]]
    for bad in (-0.1, 100.5, float("nan"), True, "2"):
        with pytest.raises(InputError, match="margin_pct"):
            predict_optima(HumanModel(), SPEED, processes=1, margin_pct=bad)


def test_the_best_optimum_is_predict_best_gait_from_the_same_solves(stand_in):
    """predict_optima solves what predict_best solves, no more, and its best is predict_best's gait
    with the same record of every start."""
    best = predict_best(HumanModel(), SPEED, processes=1, restarts=5)
    solved = len(stand_in)
    optima = _optima(stand_in)
    assert len(stand_in) == solved
    assert optima.best.solver["starts"] == best.solver["starts"]
    assert optima.best.solver["start"] == best.solver["start"] == "normative tracking"
    assert np.array_equal(optima.best.q, best.q)
    assert optima.best.solver["start_objectives_W_per_kg"] == best.solver["start_objectives_W_per_kg"]


def test_an_unrealistic_best_is_kept_first_and_flagged(stand_in, monkeypatch):
    """The best is the study's gait whatever its validation; only the other optima must pass it."""
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=gait.solver["seed"] not in {1, 4}))
    optima = _optima(stand_in, fallback=(), fallback_restarts=0)
    assert optima.optima[0].start == "normative tracking" and not optima.optima[0].validation_passed
    assert all(o.validation_passed for o in optima.optima[1:]) and len(optima.optima) == 4


def test_no_converged_start_raises_the_first_error(monkeypatch):
    def fail(model, speed, initial_guess, **kwargs):
        raise SolverError(f"start {initial_guess}", "Maximum_Iterations_Exceeded", "hint")

    monkeypatch.setattr(module, "solve_prediction", fail)
    with pytest.raises(SolverError, match="start normative"):
        predict_optima(HumanModel(), SPEED, processes=1, fallback=())


def test_optima_are_saved_and_read_back(stand_in, tmp_path, monkeypatch):
    """Optima.save writes the best into the folder, the others into optima/<k>/, and optima.json;
    load_optima reads the same optima back (motions, J, labels, gaps, validation)."""
    from walkassist.gait import validate

    optima = _optima(stand_in, margin_pct=2.0)
    monkeypatch.setattr(module, "validate", validate)  # the real validation files
    optima.save(tmp_path / "gait")
    assert (tmp_path / "gait" / "gait.json").is_file() and (tmp_path / "gait" / "validation.json").is_file()
    assert sorted(p.name for p in (tmp_path / "gait" / "optima").iterdir()) == ["1", "2"]
    back = module.load_optima(tmp_path / "gait")
    assert [o.reached_from for o in back.optima] == [o.reached_from for o in optima.optima]
    assert [o.objective_gap_pct for o in back.optima] == [o.objective_gap_pct for o in optima.optima]
    assert [o.objective_nlp for o in back.optima] == [o.objective_nlp for o in optima.optima]
    assert [o.validation_passed for o in back.optima] == [o.validation_passed for o in optima.optima]
    for a, b in zip(back.optima, optima.optima):
        assert np.allclose(a.gait.q, b.gait.q, rtol=0, atol=1e-9)
    assert back.dropped == optima.dropped
    with pytest.raises(InputError, match="optima.json"):
        module.load_optima(tmp_path / "gait" / "optima" / "1")
