"""A device for a subject with several trials: designed on the subject's mean gait, worn on each trial.

A lab records several trials of a subject; each is one cycle of that subject's walking, and they
differ (stride to stride, trial to trial). The device is designed once, on the subject's mean gait
(:func:`walkassist.gait.data.trials.mean_gait`), with step 1 of the paper
(:func:`walkassist.optimize.optimize_placement`); then the same design is worn on every trial
(:func:`walkassist.optimize.evaluate_design`, its free length from its ``d_s`` on each trial, paper
Eq. 4). The spread of the reductions over the trials is what the subject can expect from one
device across their own variation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.labels import reduction_words
from ..errors import InputError
from ..gait.data.trials import TrialSet
from ..optimize import evaluate_design, optimize_placement
from ..optimize.evaluate import DesignEvaluation
from ..optimize.placement import PlacementResult


@dataclass(frozen=True)
class TrialsDesign:
    """Step 1 on a subject's mean gait and that design worn on each of the subject's trials.

    Attributes
    ----------
    placement : PlacementResult
        Step 1 on the mean gait.
    names : tuple of str
        The trials.
    worn : tuple of DesignEvaluation
        The design on each trial.
    """

    placement: PlacementResult
    names: tuple[str, ...]
    worn: tuple[DesignEvaluation, ...]

    @property
    def reductions_pct(self) -> np.ndarray:
        """Eq. 2 reduction of each trial, %."""
        return np.array([w.assisted.reduction_pct for w in self.worn])

    def as_dict(self) -> dict:
        """JSON-ready, units in the keys."""
        r = self.reductions_pct
        p = self.placement
        return {"design_on_mean": {"body1": p.body1, "u1": p.u1, "v1_m": p.v1, "body2": p.body2, "u2": p.u2,
                                   "v2_m": p.v2, "d_s": p.d_s, "stiffness_N_per_m": p.stiffness,
                                   "reduction_on_mean_pct": p.reduction_pct},
                "trials": [{"name": n, "objective_W": w.objective_baseline, "objective_with_device_W": w.objective_assisted,
                            "reduction_pct": w.assisted.reduction_pct} for n, w in zip(self.names, self.worn)],
                "reduction_pct": {"mean": float(r.mean()), "sd": float(r.std(ddof=1)) if len(r) > 1 else 0.0,
                                  "min": float(r.min()), "max": float(r.max())}}

    def table(self) -> str:
        """The design and one line per trial."""
        p = self.placement
        r = self.reductions_pct
        lines = [f"design on the mean gait: {p.body1} (u {p.u1:.3f}, v {100 * p.v1:+.1f} cm) - {p.body2} "
                 f"(u {p.u2:.3f}, v {100 * p.v2:+.1f} cm), d_s {p.d_s:+.2f}, {p.stiffness:g} N/m; on the mean "
                 f"{p.objective_baseline:.2f} -> {p.objective_assisted:.2f} W ({reduction_words(p.reduction_pct, 2)})"]
        for name, w in zip(self.names, self.worn):
            lines.append(f"  {name}: {w.objective_baseline:.2f} -> {w.objective_assisted:.2f} W "
                         f"({reduction_words(w.assisted.reduction_pct, 2)})")
        spread = f" +- {r.std(ddof=1):.2f}" if len(r) > 1 else ""
        lines.append(f"worn on the {len(r)} trials: reduction {r.mean():.2f}{spread} % (mean +- SD), "
                     f"{r.min():.2f} to {r.max():.2f} %")
        return "\n".join(lines)


def design_on_mean(trials: TrialSet, *, stiffness: float = 5000.0) -> TrialsDesign:
    """Step 1 on the mean gait of ``trials``, worn on each trial (module docstring).

    Parameters
    ----------
    trials : TrialSet
        From :func:`walkassist.gait.data.trials.mean_gait`.
    stiffness : float
        Step 1's fixed stiffness, N/m (:func:`walkassist.optimize.optimize_placement`, at its defaults).

    Returns
    -------
    TrialsDesign
    """
    if not isinstance(trials, TrialSet):
        raise InputError("trials", trials, "a walkassist.gait.data.trials.TrialSet (mean_gait of the trials)")
    placement = optimize_placement(trials.mean, stiffness=stiffness)
    worn = tuple(evaluate_design(g, placement) for g in trials.trials)
    return TrialsDesign(placement, trials.names, worn)
