"""Gait events from force plates, and the stances a trial's plates did not measure.

Notes
-----
**Events.** A foot's stances are the intervals where its raw (unfiltered) vertical ground
reaction exceeds :data:`walkassist.gait.data.result.CONTACT_THRESHOLD_N` (20 N, the threshold of the
predicted gaits' stance), the crossings interpolated linearly between samples. Intervals closer
than :data:`MERGE_GAP_S` are one stance (noise around the threshold), and loaded intervals shorter
than :data:`MIN_STANCE_S` are not stances (a plate's noise or a touch). A stance's start is a heel
strike and its end a toe-off only where the force crosses the threshold inside the file; a stance
cut by the file's first or last sample has no measured event there, unless the force there is
within :data:`ONSET_TOLERANCE_N` of the threshold and rising (falling) into it: the file then starts
(ends) at the event itself, as a predicted gait's files do (their cycle starts where the right
foot's force equals the threshold, to the solver's tolerance).

**Coverage.** A trial walked over two force plates measures one stance of each foot; the cycle,
from a right heel strike to the next, also holds the left foot's push-off of the stance before its
plate (the first 10 % or so of the cycle) and, on a longer trial, stances off the plates. A
periodic gait is in stance where it was one stride earlier or later, so a foot's expected stances
in the cycle ``[t_0, t_0 + T]`` are its measured stances shifted by whole strides ``k T``; the
parts of them where its measured force is below the threshold are *uncovered*: on the ground but
on no plate. Each is completed (:func:`complete_uncovered`) from the same foot's measured stance
``k`` strides away, its point of application moved back by ``k`` stride lengths: force
``F(t) = F(t + k T)`` and moment about the ground origin ``M(t) = M(t + k T) - k L F_y(t + k T)``
(``L`` the stride length), which is the periodicity the device analysis assumes anyway.
Fragments shorter than :data:`MIN_UNCOVERED_FRACTION` of the cycle are ignored: a real trial is not
exactly periodic, and its shifted events miss the measured ones by a few milliseconds.

Where the trial holds no measured stance of a foot to shift, the other foot's forces still imply
the missing one: walking has no flight phase, so wherever the measured vertical forces of both
feet sum to less than :data:`NO_FLIGHT_FRACTION` of body weight, a foot is on the ground off the
plates (:func:`unsupported_intervals`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .result import CONTACT_THRESHOLD_N

#: Loaded intervals separated by less than this (s) are one stance.
MERGE_GAP_S = 0.05
#: Loaded intervals shorter than this (s) are not stances.
MIN_STANCE_S = 0.1
#: Uncovered parts of a stance shorter than this fraction of the cycle are ignored.
MIN_UNCOVERED_FRACTION = 0.01
#: A file's first (last) sample within this (N) of the threshold, the force rising (falling), is an event.
ONSET_TOLERANCE_N = 1e-3
#: Walking has no flight phase: both feet together carry at least this fraction of body weight.
NO_FLIGHT_FRACTION = 0.25


@dataclass(frozen=True)
class Stance:
    """One stance of a foot on a plate.

    Attributes
    ----------
    start, end : float
        s: the heel strike and the toe-off (or the file's first / last sample where the force is
        above the threshold there).
    heel_strike_measured, toe_off_measured : bool
        Whether the force crosses the threshold inside the file at ``start`` / ``end``.
    """

    start: float
    end: float
    heel_strike_measured: bool
    toe_off_measured: bool

    @property
    def complete(self) -> bool:
        """Both events measured: the whole stance is in the file."""
        return self.heel_strike_measured and self.toe_off_measured


@dataclass(frozen=True)
class FootEvents:
    """The stances of one foot in a force file (module Notes, "Events").

    Attributes
    ----------
    stances : tuple of Stance
        In time order.
    threshold_N : float
        The vertical force threshold, N.
    """

    stances: tuple[Stance, ...]
    threshold_N: float = CONTACT_THRESHOLD_N

    @property
    def heel_strikes(self) -> tuple[float, ...]:
        """Measured heel strikes, s."""
        return tuple(s.start for s in self.stances if s.heel_strike_measured)

    @property
    def toe_offs(self) -> tuple[float, ...]:
        """Measured toe-offs, s."""
        return tuple(s.end for s in self.stances if s.toe_off_measured)

    def as_dict(self) -> dict:
        """JSON-ready, units in the keys."""
        return {"heel_strikes_s": list(self.heel_strikes), "toe_offs_s": list(self.toe_offs),
                "stances_s": [[s.start, s.end] for s in self.stances]}


def foot_events(time: np.ndarray, vertical_force: np.ndarray, threshold: float = CONTACT_THRESHOLD_N) -> FootEvents:
    """A foot's stances from its raw vertical ground reaction (module Notes, "Events").

    Parameters
    ----------
    time : ndarray (samples,)
        s, increasing.
    vertical_force : ndarray (samples,)
        N, upward positive, unfiltered.
    threshold : float
        N.

    Returns
    -------
    FootEvents
    """
    time = np.asarray(time, dtype=float)
    above = np.asarray(vertical_force, dtype=float) - threshold
    loaded = above > 0.0
    if not loaded.any():
        return FootEvents((), threshold)
    edges = np.flatnonzero(np.diff(loaded.astype(int)))
    starts = [0] if loaded[0] else []
    ends = []
    for k in edges:
        (starts if loaded[k + 1] else ends).append(k)
    if loaded[-1]:
        ends.append(len(time) - 1)

    def crossing(k: int) -> float:
        return float(time[k] + (time[k + 1] - time[k]) * (-above[k]) / (above[k + 1] - above[k]))

    # a file that starts (ends) on the threshold, rising into (falling out of) a stance, starts (ends) at the event
    onset = len(time) > 1 and above[0] <= ONSET_TOLERANCE_N and above[1] > above[0]
    offset = len(time) > 1 and above[-1] <= ONSET_TOLERANCE_N and above[-2] > above[-1]
    intervals = []
    for a, b in zip(starts, ends):
        cut_start, cut_end = a == 0 and loaded[0], b == len(time) - 1 and loaded[-1]
        start = float(time[0]) if cut_start else crossing(a)
        end = float(time[-1]) if cut_end else crossing(b)
        intervals.append([start, end, not cut_start or onset, not cut_end or offset])
    merged = [intervals[0]]
    for item in intervals[1:]:
        if item[0] - merged[-1][1] < MERGE_GAP_S:
            merged[-1][1], merged[-1][3] = item[1], item[3]
        else:
            merged.append(item)
    stances = tuple(Stance(*item) for item in merged
                    if item[1] - item[0] >= MIN_STANCE_S or not (item[2] and item[3]))
    return FootEvents(stances, threshold)


def in_stance(events: FootEvents, time: np.ndarray) -> np.ndarray:
    """Whether each time (s) lies in one of the foot's stances."""
    time = np.asarray(time, dtype=float)
    mask = np.zeros(time.shape, dtype=bool)
    for s in events.stances:
        mask |= (time >= s.start) & (time <= s.end)
    return mask


@dataclass(frozen=True)
class Uncovered:
    """A part of the cycle where a foot is on the ground but on no plate (module Notes, "Coverage").

    Attributes
    ----------
    side : {"r", "l"}
    start, end : float
        s, in the trial's time.
    strides : int
        ``k``: the same foot's measured stance ``k`` strides later (``k > 0``) or earlier that
        holds it.
    """

    side: str
    start: float
    end: float
    strides: int

    def describe(self, t0: float, period: float) -> str:
        """The interval (within the cycle) in trial seconds and in % of the cycle, for messages."""
        a, b = max(self.start, t0), min(self.end, t0 + period)
        share = [100.0 * (x - t0) / period for x in (a, b)]
        return f"foot_{self.side} {a:.3f}-{b:.3f} s ({share[0]:.0f}-{share[1]:.0f} % of the cycle)"


def uncovered_intervals(events: dict[str, FootEvents], t0: float, period: float,
                        margin: float = 0.0) -> list[Uncovered]:
    """Each foot's stances in ``[t0, t0 + period]`` that no plate measured (module Notes, "Coverage").

    Parameters
    ----------
    events : dict of {"r", "l"} to FootEvents
    t0, period : float
        The cycle, s.
    margin : float
        The intervals reach this far (s) beyond the cycle's ends, so that the samples on either
        side of an end are completed too (a value at the end is interpolated between them).

    Returns
    -------
    list of Uncovered
        With the shift ``k`` of the measured stance that holds each one.
    """
    out = []
    begin, end = t0 - margin, t0 + period + margin
    for side, foot in events.items():
        measured = [(s.start, s.end) for s in foot.stances]
        for s in foot.stances:
            for k in (-3, -2, -1, 1, 2, 3):
                a, b = max(s.start - k * period, begin), min(s.end - k * period, end)
                for lo, hi in _subtract((a, b), measured) if b > a else ():
                    if min(hi, t0 + period) - max(lo, t0) >= MIN_UNCOVERED_FRACTION * period:
                        out.append(Uncovered(side, lo, hi, k))
    return _merged(out)


def _subtract(interval: tuple[float, float], others: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """``interval`` less the union of ``others``."""
    pieces = [interval]
    for a, b in others:
        nxt = []
        for lo, hi in pieces:
            if b <= lo or a >= hi:
                nxt.append((lo, hi))
                continue
            if a > lo:
                nxt.append((lo, a))
            if b < hi:
                nxt.append((b, hi))
        pieces = nxt
    return pieces


def _merged(items: list[Uncovered]) -> list[Uncovered]:
    """One entry per side and interval (the same gap found from two shifted stances is one)."""
    out: list[Uncovered] = []
    for item in sorted(items, key=lambda u: (u.side, u.start, abs(u.strides))):
        if any(u.side == item.side and u.start <= item.start + 1e-9 and item.end <= u.end + 1e-9 for u in out):
            continue
        out.append(item)
    return out


def complete_uncovered(time: np.ndarray, force: np.ndarray, moment: np.ndarray, gaps: list[Uncovered],
                       period: float, stride_length: float,
                       threshold: float = CONTACT_THRESHOLD_N) -> tuple[np.ndarray, np.ndarray]:
    """A foot's force and moment about the ground origin with its uncovered stances completed.

    Parameters
    ----------
    time : ndarray (samples,)
        The force file's times, s.
    force : ndarray (samples, 2)
        N, ground frame.
    moment : ndarray (samples,)
        N m about the ground origin.
    gaps : list of Uncovered
        This foot's, each with its shift ``k``.
    period, stride_length : float
        s and m.
    threshold : float
        N: within :data:`MERGE_GAP_S` of a gap, the samples below it are completed too (the
        stance's ends, where the force rises from and falls to zero below the event threshold).

    Returns
    -------
    force, moment : ndarray
        Copies, completed inside the gaps (module Notes, "Coverage").
    """
    force, moment = force.copy(), moment.copy()
    for gap in gaps:
        # the stance's ends below the threshold (the force rising from and falling to zero) too
        tails = (time >= gap.start - MERGE_GAP_S) & (time <= gap.end + MERGE_GAP_S) & (force[:, 1] < threshold)
        inside = ((time >= gap.start) & (time <= gap.end)) | tails
        source = time[inside] + gap.strides * period
        fx, fy = (np.interp(source, time, force[:, a]) for a in (0, 1))
        force[inside] = np.column_stack([fx, fy])
        moment[inside] = np.interp(source, time, moment) - gap.strides * stride_length * fy
    return force, moment


def unsupported_intervals(time: np.ndarray, total_vertical: np.ndarray, weight: float) -> list[tuple[float, float]]:
    """Intervals (s) where the measured vertical forces of both feet sum to under
    :data:`NO_FLIGHT_FRACTION` of the body weight ``weight`` (N): a foot on the ground, off the plates."""
    low = np.asarray(total_vertical) < NO_FLIGHT_FRACTION * weight
    if not low.any():
        return []
    edges = np.flatnonzero(np.diff(low.astype(int)))
    bounds = np.concatenate([[0] if low[0] else [], edges + 1, [len(low)] if low[-1] else []]).astype(int)
    return [(float(time[a]), float(time[b - 1])) for a, b in zip(bounds[::2], bounds[1::2])]
