"""The report's section on the design over the gait optima, on hand-made ``design_spread`` records
(the schema of docs/outputs.md): the verdict says plainly when the design depends on the optimum."""

from __future__ import annotations

import pytest

from walkassist.report.markdown import spread_section, spread_verdict

ENDS = {"thigh_r": ("thigh_r", "pelvis"), "shank_r": ("shank_r", "pelvis")}


def _design(body1: str) -> dict:
    return {"body1": ENDS[body1][0], "body2": ENDS[body1][1], "u1": 0.4, "v1_m": 0.03, "u2": 0.6, "v2_m": 0.05,
            "d_s": 0.2}


def _record(bodies: list[str], r1: list[list[float]], choice: int) -> dict:
    """A spread of ``len(bodies)`` kept optima at 1.3 m/s, step 1 of optimum k on ``bodies[k]``."""
    optima = []
    for k, body in enumerate(bodies):
        transfer = {"reduction_pct": 8.0, "own_reduction_pct": 10.0, "transfer_pct": 80.0}
        optima.append({
            "optimum": k, "folder": "." if k == 0 else f"optima/{k}", "start": f"start {k}",
            "reached_from": [f"start {k}"], "objective_nlp": 3.0 + 0.01 * k, "objective_gap_pct": 0.33 * k,
            "objective_W": 70.0 + k, "objective_W_per_kg": 1.0 + 0.01 * k, "validation_passed": True,
            "speed_specific": {"stiffness_N_per_m": 9000.0 + k, "free_length_m": 0.41, "free_length_left_m": 0.41,
                               "d_s": 0.5, "reduction_pct": 11.0, "worst_case_reduction_pct": 9.0,
                               "transfer": transfer},
            "step1": {**_design(body), "reduction_pct": r1[k][k], "worst_case_reduction_pct": min(r1[k]),
                      "same_bodies_as_optimum_0": ENDS[body] == ENDS[bodies[0]], "transfer": None}})
    changing = sum(ENDS[b] != ENDS[bodies[0]] for b in bodies[1:])
    return {"optima_margin_pct": 2.0, "restarts": 0, "distinct_rule": "the rule", "placement_speed_m_s": 1.3,
            "speeds": {"1.30": {"optima": optima, "speed_specific_reductions_pct": r1, "step1_reductions_pct": r1,
                                "dropped": {}}},
            "design_changes": changing > 0, "optima_changing_bodies": changing,
            "recommended": {"rule": "max-min", "optimum": choice, "single_optimum_design": choice == 0,
                            **_design(bodies[choice]), "worst_case_reduction_pct": min(r1[choice]),
                            "mean_reduction_pct": sum(r1[choice]) / len(r1[choice]),
                            "single_optimum_worst_case_reduction_pct": min(r1[0]),
                            "single_optimum_mean_reduction_pct": sum(r1[0]) / len(r1[0]),
                            "speed_specific": {"1.30": {"stiffness_N_per_m": 9500.0, "free_length_m": 0.41,
                                                        "reductions_on_optima_pct": [10.0] * len(bodies)}},
                            "general": {"stiffness_N_per_m": 9400.0, "free_length_m": 0.41,
                                        "reductions_on_optima_pct": {"1.30": [9.5] * len(bodies)}}}}


@pytest.mark.parametrize("bodies, changes", [(["shank_r", "shank_r", "shank_r"], False),
                                             (["shank_r", "thigh_r", "shank_r"], True)])
def test_the_verdict_says_when_the_design_depends_on_the_optimum(bodies, changes):
    r1 = [[9.0, 6.5, 7.0], [8.0, 7.5, 7.2], [8.5, 6.0, 8.0]]
    spread = _record(bodies, r1, choice=1)
    verdict = spread_verdict(spread)
    assert ("the design depends on the optimum" in verdict) == changes
    assert "optimum 1" in verdict and "not the single-optimum design" in verdict and "7.20 %" in verdict
    if changes:
        assert "on 1 of the 2 other kept optima" in verdict
    section = spread_section(spread, 6)
    text = "\n".join(section)
    lines = text.splitlines()
    assert lines[0] == "## 6. The design over the gait optima"
    # one row per kept optimum, and one matrix row per step-1 design with its worst case and mean
    assert [k for k in range(3) for line in lines if line.startswith(f"| 1.30 | {k} | start {k} | ")] == [0, 1, 2]
    assert "| optimum 1 | 8.00 | 7.50 | 7.20 | 7.20 | 7.57 |" in lines
    assert "Step 2 of the recommended placement" in text  # shown when it is not the single-optimum design


def test_a_single_kept_optimum_has_nothing_to_compare():
    spread = _record(["shank_r"], [[9.0]], choice=0)
    verdict = spread_verdict(spread)
    assert "one gait optimum within 2 %" in verdict and "the single-optimum design" in verdict
    assert "depends on the optimum" not in verdict
    assert "Step 2 of the recommended placement" not in "\n".join(spread_section(spread, 5))
