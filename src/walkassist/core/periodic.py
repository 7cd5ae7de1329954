"""Where a sampled periodic signal is positive: the runs of one cycle, by linear interpolation.

The one rule of the package for an event that is a threshold crossing of a sampled signal over a
gait cycle: the foot's stance (:attr:`walkassist.gait.Gait.stance_fraction`), the gait events of
a clutch and its joint-angle rule (:mod:`walkassist.device.clutch`). Between two samples the signal
is the straight line through them, so a crossing falls between samples and a run's length does
not snap to the sampling interval.
"""

from __future__ import annotations

import numpy as np


def positive_runs(phase: np.ndarray, signal: np.ndarray) -> list[tuple[float, float]]:
    """Intervals ``(start, end)`` of one periodic cycle where ``signal > 0``.

    Parameters
    ----------
    phase : ndarray (samples,)
        Increasing, the cycle from 0 to 1 (its last sample the first's repetition).
    signal : ndarray (samples,)
        The signal minus its threshold.

    Returns
    -------
    list of (float, float)
        In order of their starts; ``end`` may exceed 1 (a run through the end of the cycle);
        ``[(0, 1)]`` if the signal is positive throughout, ``[]`` if never.

    Notes
    -----
    A crossing between samples ``k`` and ``k + 1`` lies at
    ``phase_k + (0 - s_k) / (s_k+1 - s_k) (phase_k+1 - phase_k)``.
    """
    a, b = signal[:-1], signal[1:]
    t0, t1 = phase[:-1], phase[1:]
    up = np.flatnonzero((a <= 0.0) & (b > 0.0))
    down = np.flatnonzero((a > 0.0) & (b <= 0.0))
    ups = np.sort(t0[up] + (0.0 - a[up]) / (b[up] - a[up]) * (t1[up] - t0[up]))
    downs = np.sort(t0[down] + (0.0 - a[down]) / (b[down] - a[down]) * (t1[down] - t0[down]))
    if not len(ups) and not len(downs):
        return [(0.0, 1.0)] if np.all(signal > 0.0) else []
    runs = []
    for start in ups:
        later = downs[downs > start]
        end = later[0] if len(later) else (downs[0] + 1.0 if len(downs) else start + 1.0)
        runs.append((float(start), float(end)))
    if not len(ups):  # loaded from the cycle's start (its upward crossing on the last sample) to the first down
        runs.append((0.0, float(downs[0])))
    return runs


__all__ = ["positive_runs"]
