"""Several trials of one subject: each cycle time-normalized, the subject's mean gait and its spread.

Notes
-----
Each trial's cycle is resampled on the phase grid ``s_k = k / (F - 1)``, ``k = 0 .. F - 1``
(:data:`PHASE_FRAMES` = 101, 0-100 % as gait labs plot it), by the periodic cubic spline through
its frames (:class:`walkassist.gait.data.PeriodicFit` without a filter, exact derivatives). With
``T_i`` the trials' stride times and ``T = mean T_i``, the mean gait on ``t = s T`` is

- coordinates ``q(s) = mean_i q_i(s)`` (``pelvis_tx`` from each trial's own start, so that the
  mean advances by the mean stride), velocities ``mean_i T_i qd_i(s) / T`` and accelerations
  ``mean_i T_i^2 qdd_i(s) / T^2``, the exact derivatives of the mean motion on its own time;
- joint moments, pelvis residuals and ground reaction forces: the ensemble mean at each phase;
- each foot's moment about the ground origin: the mean of the moments about the point advancing
  with each trial's pelvis (``M - x_p F_y``), moved back to the mean walk's origin.

The spread is the between-trial standard deviation (``ddof = 1``) at each phase of the angles
(deg), translations (m), joint moments (N m) and powers (W) and the vertical ground reaction of
each foot (N). The trials must share one body (height and mass) and walk at speeds within
:data:`SPEED_SPREAD` of their mean.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ...errors import InputError
from ...formats.tables import TRANSLATIONS
from .lab import PeriodicFit
from .result import Gait

#: Points of the phase grid (0, 1, ..., 100 % of the cycle).
PHASE_FRAMES = 101
#: The trials' speeds may differ from their mean by at most this fraction (one subject, one speed).
SPEED_SPREAD = 0.15


@dataclass(frozen=True)
class TrialSet:
    """The trials of one subject and their mean (module Notes).

    Attributes
    ----------
    mean : Gait
        The mean gait, ``source = "measured"``, on the phase grid times the mean stride time.
    trials : tuple of Gait
        The trials as read.
    names : tuple of str
        A name per trial (its file).
    sd : dict of str to ndarray (PHASE_FRAMES,)
        Between-trial SD per phase: ``q_<coordinate>`` (deg or m), ``moment_<coordinate>`` (N m),
        ``power_<joint>`` (W), ``grf_<side>_vertical`` (N).
    """

    mean: Gait
    trials: tuple[Gait, ...]
    names: tuple[str, ...]
    sd: dict

    @property
    def phase_percent(self) -> np.ndarray:
        """The phase grid, % of the cycle."""
        return np.linspace(0.0, 100.0, PHASE_FRAMES)

    def as_dict(self) -> dict:
        """JSON-ready: the trials (name, stride time, speed, Eq. 2) and the SD curves, units in the keys."""
        units = {"q": "deg_or_m", "moment": "N_m", "power": "W", "grf": "N"}
        return {"trials": [{"name": n, "stride_time_s": g.stride_time, "speed_m_s": g.speed, "objective_W": g.objective}
                           for n, g in zip(self.names, self.trials)],
                "phase_percent": self.phase_percent.tolist(),
                "sd": {f"{key}_{units[key.split('_')[0]]}": values.tolist() for key, values in self.sd.items()}}

    def write(self, folder) -> None:
        """Write each trial's gait folder to ``folder/trials/<name>`` and :meth:`as_dict` to
        ``folder/trials.json`` (into an existing folder, e.g. the mean gait's temporary one)."""
        folder = Path(folder)
        for name, trial in zip(self.names, self.trials):
            trial.save(folder / "trials" / name)
        (folder / "trials.json").write_text(json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n",
                                            encoding="utf-8")


def mean_gait(gaits: Sequence[Gait], names: Sequence[str] | None = None) -> TrialSet:
    """The subject's mean gait and its spread from several trials (module Notes).

    Parameters
    ----------
    gaits : sequence of Gait
        Two or more cycles of one body at about one speed; each with ground forces, or all without.
    names : sequence of str, optional
        One per trial (default ``trial 1``, ...).

    Returns
    -------
    TrialSet

    Raises
    ------
    InputError
        Fewer than two gaits, different bodies, speeds more than :data:`SPEED_SPREAD` apart, or a
        mix of gaits with and without ground reactions.
    """
    gaits = list(gaits)
    if len(gaits) < 2 or not all(isinstance(g, Gait) for g in gaits):
        raise InputError("gaits", len(gaits), "two or more walkassist Gaits (one per trial)")
    names = tuple(names) if names is not None else tuple(f"trial {k + 1}" for k in range(len(gaits)))
    if len(names) != len(gaits):
        raise InputError("names", len(names), f"one name per gait ({len(gaits)})")
    model = gaits[0].model
    for name, g in zip(names, gaits):
        if g.model.to_dict() != model.to_dict():
            raise InputError(f"{name}: body", f"{g.model.height:g} m, {g.model.mass:g} kg",
                             f"the body of the first trial ({model.height:g} m, {model.mass:g} kg): one subject")
    speeds = np.array([g.speed for g in gaits])
    if np.max(np.abs(speeds / speeds.mean() - 1.0)) > SPEED_SPREAD:
        raise InputError("trial speeds", ", ".join(f"{v:.2f}" for v in speeds),
                         f"speeds within {100 * SPEED_SPREAD:g} % of their mean (one subject at one speed)")
    loads = [g.ground_moments is not None for g in gaits]
    if any(loads) and not all(loads):
        raise InputError("gaits", "some with ground reactions and points, some without", "all of one kind")
    phase = np.linspace(0.0, 1.0, PHASE_FRAMES)
    periods = np.array([g.stride_time for g in gaits])
    period = float(periods.mean())
    names_q = list(model.coordinate_names)
    tx = names_q.index("pelvis_tx")
    resampled = [_on_phase(g, phase) for g in gaits]
    q = np.mean([r["q"] for r in resampled], axis=0)
    qd = np.mean([r["qd"] * t for r, t in zip(resampled, periods)], axis=0) / period
    qdd = np.mean([r["qdd"] * t ** 2 for r, t in zip(resampled, periods)], axis=0) / period ** 2
    moments = np.mean([r["moments"] for r in resampled], axis=0)
    time = phase * period
    contact = {}
    for key in gaits[0].contact_forces:
        contact[key] = np.mean([r["contact"][key] for r in resampled], axis=0)
    ground_moments = None
    if all(loads):
        stride = float(q[-1, tx] - q[0, tx])
        point = q[0, tx] + stride * phase
        ground_moments = {s: np.mean([r["moving_moment"][s] for r in resampled], axis=0)
                          + point * np.mean([r["force"][s][:, 1] for r in resampled], axis=0) for s in ("r", "l")}
    solver = {"method": "mean_gait", "status": "data", "trials": list(names),
              "stride_times_s": periods.tolist(), "speeds_m_s": speeds.tolist(),
              "pelvis_residuals": ("unknown" if any(not g.has_pelvis_residuals for g in gaits)
                                   else "the trials' mean"),
              "phase_frames": PHASE_FRAMES}
    events = [g.solver.get("events", {}).get("stance_fraction") for g in gaits]
    if all(e is not None for e in events):
        solver["events"] = {"stance_fraction": float(np.mean(events)), "from": "the trials' mean"}
    mean = Gait(model, float(speeds.mean()), time, q, qd, qdd, moments, contact, solver, "measured", ground_moments)
    sd = {}
    for k, n in enumerate(names_q):
        values = np.array([r["q"][:, k] for r in resampled])
        sd[f"q_{n}"] = np.std(values if n in TRANSLATIONS else np.degrees(values), axis=0, ddof=1)
        sd[f"moment_{n}"] = np.std([r["moments"][:, k] for r in resampled], axis=0, ddof=1)
    for k, n in enumerate(model.joint_names):
        j = model.coordinate_names.index(n)
        sd[f"power_{n}"] = np.std([r["moments"][:, j] * r["qd"][:, j] for r in resampled], axis=0, ddof=1)
    if all(g.has_ground_forces for g in gaits):
        for side in ("r", "l"):
            sd[f"grf_{side}_vertical"] = np.std([r["force"][side][:, 1] for r in resampled], axis=0, ddof=1)
    return TrialSet(mean, tuple(gaits), names, sd)


def _on_phase(gait: Gait, phase: np.ndarray) -> dict:
    """One trial's arrays at the cycle phases ``phase`` (exact spline derivatives; module Notes)."""
    period = gait.stride_time
    samples = len(gait.time) - 1
    names = list(gait.model.coordinate_names)
    tx = names.index("pelvis_tx")
    q0 = gait.q.copy()
    q0[:, tx] -= gait.q[0, tx]
    keep = [n == "pelvis_tx" for n in names]
    series = PeriodicFit.fit(gait.time, q0, 0.0, period, samples, None)
    t = phase * period
    out = {"q": series.evaluate(t, 0, keep), "qd": series.evaluate(t, 1, keep), "qdd": series.evaluate(t, 2, keep)}
    out["q"][-1, tx] = q0[-1, tx]
    out["moments"] = np.array([np.interp(t, gait.time, c) for c in gait.moments.T]).T
    out["contact"] = {k: np.array([np.interp(t, gait.time, c) for c in f.T]).T for k, f in gait.contact_forces.items()}
    out["force"] = {s: np.array([np.interp(t, gait.time, c) for c in gait.foot_force(s).T]).T for s in ("r", "l")}
    if gait.ground_moments is not None:
        stride = gait.stride_length
        point = gait.q[0, tx] + stride * gait.time / period
        out["moving_moment"] = {s: np.interp(t, gait.time, gait.ground_moments[s] - point * gait.foot_force(s)[:, 1])
                                for s in ("r", "l")}
    return out
