"""Device in the loop: the paper's design with the gait re-predicted, and spring and gait co-designed.

Method
------
Per speed, three designs are compared against the same unassisted predicted gait (Eq. 2 ``f0``):

1. **Fixed motion** (the paper's method): step 1 placement (:func:`~.placement.optimize_placement`
   on the gait nearest ``placement_speed``, or a given placement) and step 2 speed-specific stiffness
   and free length (:func:`~.stiffness.optimize_stiffness`), worn on the unassisted motion.
2. **Re-predicted**: the same springs worn during a new prediction
   (:func:`walkassist.gait.predict` with ``device=``), started from the unassisted gait.
3. **Co-designed**: the gait and the design in one NLP (:func:`walkassist.gait.problems.codesign.predict_codesign`),
   started from the re-predicted gait and the two-step design, so the search contains that point.

And, to tell the co-design's two sources of gain apart, the **joint design on the fixed motion**:
the co-design's variables optimized on the unassisted motion (:func:`~.joint.joint_design`, from the
two-step and the co-designed designs): what designing placement, stiffness and free length
together gives without any change of the gait.

Each reduction is ``100 (1 - f / f0)`` with ``f`` Eq. 2 of the human's net joint moments with the
exact spring law.

With ``shared``, one device for all speeds: the paper's general design (Eq. 5) on the fixed and on
re-predicted motions, and one design co-designed with the gaits of all speeds in one NLP
(:func:`walkassist.gait.problems.codesign.predict_codesign_shared`, the mean of the speeds' objectives).
With ``band_pairs = N``, the per-speed co-design is repeated in the ``N - 1`` best other band pairs
of :func:`~.placement.rank_band_pairs`.

Co-design variables (one set per speed; both legs' springs share them, mirror images)
----------------------------------------------------------------------------------------
Within the u bands of the placement (an end stays on its body): ``s_i = (u_i - u_b) / 0.2`` in
[0, 1] and ``w_i = v_i / 0.05 m`` in [-1, 1]; the stiffness ``k = 10^4 N/m x kappa`` within
``stiffness_bounds``; the free length ``l_s = l_0 lambda`` with ``lambda`` in [0.9, 1.1], ``l_0``
the spring length at initial contact on the unassisted gait (paper Eq. 4's range on the gait the
two-step design was made on). The body-frame point is affine in ``(s, w)`` within a band
(:mod:`walkassist.device.design_space`), so the springs' numbers are ``M d + c``.

Both legs wear the right leg's free length (the paper's per-leg rule gives the left leg's
length at its own initial contact, which on a symmetric predicted gait equals it to the solver's
tolerance), so that every stage wears a mirror-symmetric device.
"""

from __future__ import annotations

import json
import time as _time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..core.atomic import replace_directory
from ..core.labels import speed_key, speed_label
from ..core.workers import map_in_workers
from ..device.assist import assist
from ..device.design import FREE_LENGTH_SCALE, Attachment, initial_length
from ..device.design_space import DesignSpace, band_of
from ..device.spring import Spring, mirrored_body
from ..device.variables import DESIGN_VARIABLES, design_map, design_of, design_values
from ..errors import InputError, SolverError
from ..gait import Gait, NLPCache, PredictSettings, normative, predict, predict_speeds
from ..gait.data.speeds import distinct_speeds, gait_per_speed
from ..gait.data.validation import verdict
from ..gait.problems.codesign import predict_codesign, predict_codesign_shared
from ..model import HumanModel
from ..optimize.joint import joint_design
from ..optimize.placement import BAND_PAIRS, BANDS, optimize_placement, rank_band_pairs
from ..optimize.stiffness import STIFFNESS_BOUNDS_N_PER_M, optimize_stiffness

#: Phase samples over the cycle for the angle and moment changes (RMS).
PHASE_SAMPLES = 101
#: Name of the result file of :meth:`CodesignResult.save`.
CODESIGN_FILE = "codesign.json"


def changes(gait: Gait, reference: Gait, springs=(), reference_springs=()) -> dict:
    """How much a gait's joint angles and the human's joint moments differ from a reference's.

    Both are sampled at :data:`PHASE_SAMPLES` phases of the cycle (linear interpolation); the
    moments are the human's share with the springs worn (exact law), per body mass.

    Returns
    -------
    dict
        ``angles_rms_deg`` and ``moments_rms_N_m_per_kg``: RMS over phases and the 8 joints.
    """
    phase = np.linspace(0.0, 1.0, PHASE_SAMPLES)

    def sampled(g: Gait, values: np.ndarray) -> np.ndarray:
        t = g.time / g.stride_time
        return np.column_stack([np.interp(phase, t, values[:, j]) for j in range(values.shape[1])])

    def moments(g: Gait, s) -> np.ndarray:
        return assist(g, s).joint_moments if s else g.joint_moments

    joints = list(gait.model.joint_columns)
    angles = np.degrees(sampled(gait, gait.q[:, joints]) - sampled(reference, reference.q[:, joints]))
    torque = (sampled(gait, moments(gait, springs)) - sampled(reference, moments(reference, reference_springs)))
    return {"angles_rms_deg": float(np.sqrt(np.mean(angles**2))),
            "moments_rms_N_m_per_kg": float(np.sqrt(np.mean(torque**2)) / gait.model.mass)}


@dataclass
class SpeedCodesign:
    """The three designs at one speed (module Method).

    Attributes
    ----------
    speed : float
        m/s.
    baseline : Gait
        The unassisted predicted gait; Eq. 2 ``f0``.
    two_step : dict
        The paper's design: u1, v1_m, u2, v2_m, stiffness_N_per_m, free_length_m, d_s.
    two_step_springs : tuple of Spring
    fixed_motion_W : float
        Eq. 2 of the two-step springs on the unassisted motion, W.
    repredicted : Gait
        The gait predicted with the two-step springs on.
    repredicted_W : float
        Its Eq. 2 with the springs, W.
    codesigned : Gait
        The co-designed gait.
    codesigned_W : float
        Its Eq. 2 with the co-designed springs, W.
    codesign : dict
        The co-designed design (as ``two_step``, ``d_s`` on the co-designed gait) and its design variables.
    codesign_springs : tuple of Spring
    normative : dict, optional
        The devices worn by the normative adult at this speed (:func:`on_normative`); None when
        the speed is outside the normative data's range for the body.
    joint : dict, optional
        The design of placement, stiffness and free length optimized together on the unassisted
        motion (:func:`~.joint.joint_design`, as ``codesign``), the gait's share of the co-design's
        gain apart; None if not computed.
    joint_W : float, optional
        Its Eq. 2 on the unassisted motion, W.
    joint_springs : tuple of Spring
    """

    speed: float
    baseline: Gait
    two_step: dict
    two_step_springs: tuple
    fixed_motion_W: float
    repredicted: Gait
    repredicted_W: float
    codesigned: Gait
    codesigned_W: float
    codesign: dict
    codesign_springs: tuple
    normative: dict | None = None
    joint: dict | None = None
    joint_W: float | None = None
    joint_springs: tuple = ()

    def reduction(self, objective: float) -> float:
        """``100 (1 - objective / f0)``, %."""
        return 100.0 * (1.0 - objective / self.baseline.objective)

    def as_dict(self) -> dict:
        """JSON-ready summary (SI units in the keys)."""
        rows = {}
        stages = [("fixed_motion", self.baseline, self.two_step_springs),
                  ("repredicted", self.repredicted, self.two_step_springs),
                  ("codesign", self.codesigned, self.codesign_springs)]
        if self.joint is not None:
            stages.insert(1, ("joint_fixed_motion", self.baseline, self.joint_springs))
        for name, gait, springs in stages:
            row = {"objective_W": assist(gait, springs).objective,
                   **changes(gait, self.baseline, springs), "validation_passed": _passes(gait)}
            if gait is not self.baseline:
                row.update({"objective_nlp": gait.solver["objective_nlp"], "iterations": gait.solver["iterations"],
                            "time_s": gait.solver["time_s"], "stride_time_s": gait.stride_time})
            if gait.cost_of_transport is not None:
                row.update({"cost_of_transport_J_per_kg_m": gait.cost_of_transport,
                            "net_cost_of_transport_J_per_kg_m": gait.net_cost_of_transport})
            rows[name] = row
        record = {
            "speed_m_s": self.speed,
            "baseline_objective_W": self.baseline.objective,
            "baseline_objective_nlp": self.baseline.solver.get("objective_nlp"),
            "fixed_motion_reduction_pct": self.reduction(self.fixed_motion_W),
            "repredicted_reduction_pct": self.reduction(self.repredicted_W),
            "codesign_reduction_pct": self.reduction(self.codesigned_W),
            "two_step_design": self.two_step,
            "codesign_design": self.codesign,
            "stages": rows,
            "normative": self.normative,
        }
        if self.joint is not None:
            record.update({"joint_fixed_motion_reduction_pct": self.reduction(self.joint_W), "joint_design": self.joint})
        record.update(self.metabolic_reductions() or {})
        return record

    def metabolic_reductions(self) -> dict | None:
        """With a muscle-driven body, the device's effect on the metabolic cost (the gait re-predicted
        with it, and co-designed with it): the unassisted cost of transport, J/(kg m), and the
        reductions ``100 (1 - CoT / CoT_0)`` of the gross and the net (basal rate removed) cost, %;
        None for a torque-driven body (at fixed motion the metabolic cost is not defined: the
        muscles' states belong to the unassisted motion's solution)."""
        base = self.baseline
        if base.cost_of_transport is None:
            return None
        record = {"baseline_cost_of_transport_J_per_kg_m": base.cost_of_transport,
                  "baseline_net_cost_of_transport_J_per_kg_m": base.net_cost_of_transport}
        for name, gait in (("repredicted", self.repredicted), ("codesign", self.codesigned)):
            record[f"{name}_metabolic_reduction_pct"] = 100.0 * (1.0 - gait.cost_of_transport / base.cost_of_transport)
            record[f"{name}_net_metabolic_reduction_pct"] = 100.0 * (
                1.0 - gait.net_cost_of_transport / base.net_cost_of_transport)
        return record


def _passes(gait: Gait) -> bool | None:
    """Whether ``gait`` passes :func:`walkassist.gait.validate` (None outside its range)."""
    judged = verdict(gait)
    return None if judged is None else bool(judged.passed)


@dataclass
class CodesignResult:
    """The co-design over speeds.

    Attributes
    ----------
    model : HumanModel
    placement : Attachment
        Step 1's ends (u1, v1, u2, v2).
    placement_source : dict
        Where step 1 came from (``source``, and ``speed_m_s`` when it was optimized).
    speeds : dict of float to SpeedCodesign
    wall_time_s : float
    settings : dict
    prior_sweep : dict, optional
        Prior weight (``f"{w:g}"``) -> :func:`sweep_rows` of the co-design at that weight
        (:func:`prior_sweep`); None without a sweep.
    shared : dict of float to SpeedCodesign, optional
        One design for all speeds (``codesign(shared=True)``): per speed the general design
        (paper Eq. 5) on the fixed motion, with the gait re-predicted, and the design co-designed
        with the gaits of all speeds at once; None without.
    band_search : dict, optional
        The co-design in other band pairs (``codesign(band_pairs=N)``, N > 1): ``ranking`` (every
        band pair's step 1 on the placement gait, best first, :func:`~.placement.rank_band_pairs`)
        and ``pairs`` (pair label, e.g. ``"thigh-pelvis"`` -> ``(Attachment, source dict, {speed:
        SpeedCodesign or SolverError})``); None without.
    """

    model: HumanModel
    placement: Attachment
    placement_source: dict
    speeds: dict
    wall_time_s: float
    settings: dict = field(default_factory=dict)
    prior_sweep: dict | None = None
    shared: dict | None = None
    band_search: dict | None = None

    def shared_summary(self) -> dict | None:
        """The one-design-for-all-speeds rows: the general and the co-designed design, the mean
        reductions over the speeds (the mean of Eq. 2 over the speeds, paper Eq. 5, against the
        mean unassisted Eq. 2) and per speed (``speed_key``) :meth:`SpeedCodesign.as_dict`."""
        if self.shared is None:
            return None
        rows = list(self.shared.values())
        baseline = np.mean([r.baseline.objective for r in rows])

        def mean_reduction(attribute):
            return float(100.0 * (1.0 - np.mean([getattr(r, attribute) for r in rows]) / baseline))

        first = rows[0].as_dict()
        codesigned = {k: v for k, v in first["codesign_design"].items() if k != "d_s"}
        return {"general_design": {k: v for k, v in first["two_step_design"].items() if k != "d_s"},
                "codesign_design": codesigned,
                "mean_baseline_objective_W": float(baseline),
                "fixed_motion_mean_reduction_pct": mean_reduction("fixed_motion_W"),
                "repredicted_mean_reduction_pct": mean_reduction("repredicted_W"),
                "codesign_mean_reduction_pct": mean_reduction("codesigned_W"),
                "joint_fixed_motion_mean_reduction_pct": mean_reduction("joint_W"),
                "joint_design": {k: v for k, v in first["joint_design"].items() if k != "d_s"},
                "speeds": {speed_key(v): r.as_dict() for v, r in self.shared.items()}}

    def as_dict(self) -> dict:
        """What ``codesign.json`` holds: per speed (keys as in ``summary.json``) the three reductions,
        the designs and the stages' Eq. 2, changes and validation."""
        record = {"model": self.model.to_dict(), "placement": {**self.placement.as_record(), **self.placement_source},
                  "speeds": {speed_key(v): r.as_dict() for v, r in self.speeds.items()},
                  "wall_time_s": self.wall_time_s, "settings": self.settings}
        if self.prior_sweep is not None:
            record["prior_sweep"] = self.prior_sweep
        if self.shared is not None:
            record["shared"] = self.shared_summary()
        if self.band_search is not None:
            record["band_search"] = self.band_search_summary()
        return record

    def band_search_summary(self) -> dict | None:
        """The band-pair search: the ranking, each searched pair's rows per speed (a failed solve
        as ``{"status": "failed", "error": ...}``) and per speed the pair of the lowest co-designed
        Eq. 2 (step 1's pair included)."""
        if self.band_search is None:
            return None
        pairs = {pair_label(_bands_of(self.placement)): (self.placement, self.placement_source, self.speeds),
                 **self.band_search["pairs"]}
        record, best = {}, {}
        for label, (placement, source, rows) in pairs.items():
            record[label] = {"placement": {**placement.as_record(), **source}, "speeds": {
                speed_key(v): (r.as_dict() if isinstance(r, SpeedCodesign) else {"status": "failed", "error": str(r)})
                for v, r in rows.items()}}
        for v in self.speeds:
            done = {label: rows[v] for label, (_, _, rows) in pairs.items() if isinstance(rows.get(v), SpeedCodesign)}
            label = min(done, key=lambda k: done[k].codesigned_W)
            best[speed_key(v)] = {"pair": label, "codesign_reduction_pct": done[label].reduction(done[label].codesigned_W)}
        return {"ranking": [e.as_dict() for e in self.band_search["ranking"]], "pairs": record, "best": best}

    def table(self) -> str:
        """Per speed: Eq. 2 unassisted and the three reductions, the co-designed springs."""
        lines = [f"{'speed':>6} {'Eq.2 W':>7} {'fixed %':>8} {'joint %':>8} {'re-pred %':>9} {'co-design %':>11}  "
                 "co-designed (u1, v1 cm, u2, v2 cm, k N/m, l_s m)"]
        for v, r in self.speeds.items():
            d = r.codesign
            joint = f"{r.reduction(r.joint_W):8.2f}" if r.joint_W is not None else f"{'-':>8}"
            lines.append(f"{v:6.2f} {r.baseline.objective:7.2f} {r.reduction(r.fixed_motion_W):8.2f} {joint} "
                         f"{r.reduction(r.repredicted_W):9.2f} {r.reduction(r.codesigned_W):11.2f}  "
                         f"{d['u1']:.3f}, {100 * d['v1_m']:.1f}, {d['u2']:.3f}, {100 * d['v2_m']:.1f}, "
                         f"{d['stiffness_N_per_m']:.0f}, {d['free_length_m']:.4f}")
        for v, r in self.speeds.items():
            metabolic = r.metabolic_reductions()
            if metabolic:
                lines.append(f"{v:6.2f} m/s metabolic cost of transport unassisted "
                             f"{metabolic['baseline_cost_of_transport_J_per_kg_m']:.3f} J/(kg m): re-predicted with "
                             f"the paper's design {metabolic['repredicted_metabolic_reduction_pct']:.2f} % less (net "
                             f"{metabolic['repredicted_net_metabolic_reduction_pct']:.2f} %), co-designed "
                             f"{metabolic['codesign_metabolic_reduction_pct']:.2f} % less (net "
                             f"{metabolic['codesign_net_metabolic_reduction_pct']:.2f} %)")
        for v, r in self.speeds.items():
            if r.normative:
                joint = (f"joint design {r.normative['joint_reduction_pct']:.2f} %, "
                         if "joint_reduction_pct" in r.normative else "")
                lines.append(f"{v:6.2f} m/s worn by the normative adult: paper's design "
                             f"{r.normative['two_step_reduction_pct']:.2f} %, {joint}co-designed "
                             f"{r.normative['codesign_reduction_pct']:.2f} % (the adult's own design "
                             f"{r.normative['own_reduction_pct']:.2f} %)")
        shared = self.shared_summary()
        if shared is not None:
            d = shared["codesign_design"]
            lines.append(f"one design for all speeds: mean reduction fixed {shared['fixed_motion_mean_reduction_pct']:.2f} %, "
                         f"joint design on the fixed motions {shared['joint_fixed_motion_mean_reduction_pct']:.2f} %, "
                         f"re-predicted {shared['repredicted_mean_reduction_pct']:.2f} %, co-designed "
                         f"{shared['codesign_mean_reduction_pct']:.2f} % ({d['u1']:.3f}, {100 * d['v1_m']:.1f}, "
                         f"{d['u2']:.3f}, {100 * d['v2_m']:.1f}, {d['stiffness_N_per_m']:.0f}, {d['free_length_m']:.4f})")
        search = self.band_search_summary()
        if search is not None:
            for key, row in search["best"].items():
                lines.append(f"{key} m/s: best co-design over the searched band pairs {row['pair']}, "
                             f"{row['codesign_reduction_pct']:.2f} %")
        return "\n".join(lines)

    def write(self, directory) -> None:
        """Write ``codesign.json`` and every stage's gait (``gaits/<speed>/<stage>``) into an existing
        (e.g. temporary) folder; :meth:`save` does it atomically."""
        directory = Path(directory)
        for v, r in self.speeds.items():
            for stage, gait in (("unassisted", r.baseline), ("repredicted", r.repredicted), ("codesign", r.codesigned)):
                gait.save(directory / "gaits" / speed_label(v) / stage)
        for v, r in (self.shared or {}).items():
            for stage, gait in (("shared_repredicted", r.repredicted), ("shared_codesign", r.codesigned)):
                gait.save(directory / "gaits" / speed_label(v) / stage)
        for label, (_, _, rows) in ((self.band_search or {}).get("pairs") or {}).items():
            for v, r in rows.items():
                if isinstance(r, SpeedCodesign):
                    for stage, gait in (("repredicted", r.repredicted), ("codesign", r.codesigned)):
                        gait.save(directory / "gaits" / speed_label(v) / f"{label}_{stage}")
        (directory / CODESIGN_FILE).write_text(json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n",
                                               encoding="utf-8")

    def save(self, directory, extra=None):
        """Write :meth:`write`'s files, and ``extra(folder)``'s if given, to ``directory`` atomically
        (:func:`walkassist.core.atomic.replace_directory`)."""
        def write(tmp):
            self.write(tmp)
            if extra is not None:
                extra(tmp)

        return replace_directory(directory, CODESIGN_FILE, write, "co-design result")


def pair_label(bands) -> str:
    """``"thigh-pelvis"``: the body stems of a band pair, distal first (a spring is the same
    from either end)."""
    return "-".join(BANDS[b][0] for b in sorted(bands))


def _bands_of(placement: Attachment) -> tuple[int, int]:
    return int(band_of(placement.u1)), int(band_of(placement.u2))


def _one_speed(cache, model, speed, gait, placement, stiffness, free_length, stiffness_bounds, settings):
    """The three designs at one speed (:class:`SpeedCodesign`), or the SolverError of a failed solve."""
    space = DesignSpace(model)
    body1, point1 = space.point(placement.u1, placement.v1, "r")
    body2, point2 = space.point(placement.u2, placement.v2, "r")
    free_length_0 = initial_length(gait, body1, point1, body2, point2, "r")
    springs = placement.springs(space, stiffness, (free_length, free_length))
    two_step = {**placement.as_record(), "stiffness_N_per_m": stiffness, "free_length_m": free_length,
                "d_s": (free_length / free_length_0 - 1.0) / FREE_LENGTH_SCALE}
    try:
        repredicted = predict(model, speed, settings=settings, initial_guess=gait, device=springs, cache=cache)
        design = design_map(model, placement, stiffness_bounds, free_length_0)
        # a step-2 optimum on a bound (d_s = 1, k at its limit) maps onto the bound up to rounding
        start = np.clip(design_values(placement, stiffness, free_length, free_length_0), design.lower, design.upper)
        codesigned, d = predict_codesign(model, speed, springs, design, start, initial_guess=repredicted,
                                         settings=settings, cache=cache)
    except SolverError as error:
        return error
    chosen, co_springs = _codesigned(model, d, placement, free_length_0, codesigned)
    joint = _joint(gait, springs, design, [start, d], placement, free_length_0, model)
    return SpeedCodesign(speed, gait, two_step, springs, assist(gait, springs).objective, repredicted,
                         assist(repredicted, springs).objective, codesigned, assist(codesigned, co_springs).objective,
                         chosen, co_springs, None, *joint)


def _joint(gait, springs, design, starts, placement, free_length_0, model) -> tuple[dict, float, tuple]:
    """The joint design on the fixed motion ``gait`` (:func:`~.joint.joint_design`) from ``starts``:
    its design record (as :func:`_codesigned`), Eq. 2 on ``gait`` (W) and its springs."""
    found = joint_design(gait, [s.name for s in springs], [(s.body1, s.body2) for s in springs], design,
                         [np.clip(x, design.lower, design.upper) for x in starts])
    chosen, joint_springs = _codesigned(model, found.design, placement, free_length_0, gait)
    return chosen, found.objective_W, joint_springs


def _codesigned(model, d, placement, free_length_0, gait) -> tuple[dict, tuple]:
    """The design (:func:`design_of`, ``d_s`` on ``gait``, the variables) and both springs of
    co-design variables ``d``."""
    chosen = design_of(d, placement, free_length_0, model)
    springs = tuple(Spring(f"device_{side}", mirrored_body(chosen["body1"]) if side == "l" else chosen["body1"],
                           tuple(chosen["point1_m"]),
                           mirrored_body(chosen["body2"]) if side == "l" else chosen["body2"],
                           tuple(chosen["point2_m"]), chosen["stiffness_N_per_m"], chosen["free_length_m"])
                    for side in ("r", "l"))
    chosen["d_s"] = _d_s(gait, springs[0])
    chosen["variables"] = dict(zip(DESIGN_VARIABLES, (float(x) for x in d)))
    return chosen, springs


def _d_s(gait: Gait, spring: Spring) -> float:
    """Paper Eq. 4's ``d_s`` of ``spring``'s free length on ``gait`` (the right leg's initial length)."""
    l_initial = initial_length(gait, spring.body1, spring.point1, spring.body2, spring.point2, "r")
    return (spring.resting_length / l_initial - 1.0) / FREE_LENGTH_SCALE


def _shared(cache, model, speeds, gaits, placement, step2, stiffness_bounds, settings, processes) -> dict:
    """The general design (paper Eq. 5) worn on the unassisted motions, with the gaits
    re-predicted, and one design co-designed with the gaits of all speeds (module Method):
    :class:`SpeedCodesign` per speed."""
    stiffness, length = step2.general_stiffness, step2.general_free_length
    springs = placement.springs(DesignSpace(model), stiffness, (length, length))
    jobs = [(model, v, settings, gaits[v], springs) for v in speeds]
    repredicted = dict(zip(speeds, map_in_workers(_continued, jobs, processes, cache)))
    for outcome in repredicted.values():
        if isinstance(outcome, SolverError):
            raise outcome
    l_low, l_high = step2.settings["general_free_length_bounds_m"]
    design = design_map(model, placement, stiffness_bounds, length, (l_low / length, l_high / length))
    start = np.clip(design_values(placement, stiffness, length, length), design.lower, design.upper)
    codesigned, d = predict_codesign_shared(model, speeds, springs, design, start, initial_guesses=repredicted,
                                            settings=settings, cache=cache)
    general = {**placement.as_record(), "stiffness_N_per_m": stiffness, "free_length_m": length}
    order = [gaits[v] for v in speeds]
    found = joint_design(order, [s.name for s in springs], [(s.body1, s.body2) for s in springs], design,
                         [start, np.clip(d, design.lower, design.upper)])
    rows = {}
    for v in speeds:
        chosen, co_springs = _codesigned(model, d, placement, length, codesigned[v])
        joint, joint_springs = _codesigned(model, found.design, placement, length, gaits[v])
        rows[v] = SpeedCodesign(v, gaits[v], {**general, "d_s": _d_s(gaits[v], springs[0])}, springs,
                                assist(gaits[v], springs).objective, repredicted[v],
                                assist(repredicted[v], springs).objective, codesigned[v],
                                assist(codesigned[v], co_springs).objective, chosen, co_springs, None,
                                joint, assist(gaits[v], joint_springs).objective, joint_springs)
    return rows


def normative_designs(model: HumanModel, speeds, placement_speed: float):
    """The normative adult's gaits at ``speeds`` and its own two-step design (steps 1 and 2 on
    them, step 1 at the speed nearest ``placement_speed``): ``(gaits, StiffnessResult)``, or None
    when a speed is outside the normative data's range for the body."""
    try:
        gaits = {v: normative(model, v) for v in speeds}
    except InputError:
        return None
    nearest = min(speeds, key=lambda v: (abs(v - placement_speed), v))
    own = optimize_stiffness([gaits[v] for v in speeds], optimize_placement(gaits[nearest]))
    return gaits, own


def on_normative(row: SpeedCodesign, gait: Gait, own_reduction_pct: float) -> dict:
    """The devices of ``row`` worn by the normative adult's ``gait`` at its speed.

    The devices are the same physical springs (points, stiffness and free length in m) on the same
    body; each reduction is Eq. 2 (exact law) against the normative gait's own, and its transfer
    ``100 R / R_own`` against the reduction of the normative adult's own two-step design
    (``own_reduction_pct``), as :mod:`.transfer` defines it.

    Returns
    -------
    dict
        ``baseline_objective_W``, ``own_reduction_pct``, and for ``two_step``, ``joint`` (when
        computed) and ``codesign`` ``*_reduction_pct`` and ``*_transfer_pct`` (None if the own
        reduction is not positive).
    """
    baseline = gait.objective
    record = {"baseline_objective_W": baseline, "own_reduction_pct": own_reduction_pct}
    devices = [("two_step", row.two_step_springs), ("codesign", row.codesign_springs)]
    if row.joint_springs:
        devices.insert(1, ("joint", row.joint_springs))
    for name, springs in devices:
        reduction = 100.0 * (1.0 - assist(gait, springs).objective / baseline)
        record[f"{name}_reduction_pct"] = reduction
        record[f"{name}_transfer_pct"] = 100.0 * reduction / own_reduction_pct if own_reduction_pct > 0 else None
    return record


def _worn_by_normative(rows: dict, designs, kind: str) -> None:
    """Set each :class:`SpeedCodesign`'s ``normative`` (``kind``: the own design it is compared
    with, ``"speed_specific"`` or ``"general"``)."""
    if designs is None:
        return
    gaits, own = designs
    reference = dict(zip(gaits, own.speed_specific if kind == "speed_specific" else own.general))
    for v, row in rows.items():
        if isinstance(row, SpeedCodesign):
            row.normative = on_normative(row, gaits[v], reference[v].reduction_pct)


def _continued(cache, model, speed, settings, start, device=None):
    """:func:`walkassist.gait.predict` from ``start`` (with ``device`` on), or its SolverError."""
    try:
        return predict(model, speed, settings=settings, initial_guess=start, device=device, cache=cache)
    except SolverError as error:
        return error


def codesign(model: HumanModel, speeds, *, settings: PredictSettings | None = None, gaits=None, placement=None,
             placement_speed: float = 1.3, stiffness_bounds=STIFFNESS_BOUNDS_N_PER_M, processes: int = 2,
             shared: bool = False, band_pairs: int = 1, progress=None, cache: NLPCache | None = None) -> CodesignResult:
    """The paper's two-step design with fixed and re-predicted motion, and the co-design, per speed
    (and with ``shared`` for all speeds at once).

    Parameters
    ----------
    model : HumanModel
    speeds : sequence of float
        m/s, each 0.7-1.8.
    settings : PredictSettings, optional
        Of every prediction (unassisted, re-predicted, co-designed).
    gaits : mapping of float to Gait, optional
        The unassisted gaits (predicted with ``settings``), one per speed; predicted by
        :func:`walkassist.gait.predict_speeds` otherwise.
    placement : PlacementResult, Attachment, Design or placement.json record, optional
        Step 1's ends (u1, v1 in m, u2, v2 in m); by default
        :func:`~walkassist.optimize.placement.optimize_placement` on the gait at the speed nearest
        ``placement_speed``.
    placement_speed : float
        m/s.
    stiffness_bounds : pair of float
        Range of the stiffness, N/m, of step 2 and of the co-design.
    processes : int
        Worker processes (fork) over the speeds; 1 solves in this process.
    shared : bool
        Also design one device for all speeds (:attr:`CodesignResult.shared`): the paper's general
        design (Eq. 5) on the fixed motions and with the gaits re-predicted, and one design
        co-designed with the gaits of all speeds in one NLP (:func:`~walkassist.gait.problems.codesign.predict_codesign_shared`;
        the free length within step 2's general range), started from the general design and the
        re-predicted gaits.
    band_pairs : int
        In how many band pairs to co-design (1-10): step 1's, and with N > 1 also the N - 1 best
        other pairs of :func:`~.placement.rank_band_pairs` on the placement gait, each with its
        own restricted step 1 and step 2 (:attr:`CodesignResult.band_search`; a failed solve of
        another pair is recorded as failed, not raised).
    progress : callable, optional
        Called as ``progress(message)`` between the stages.
    cache : NLPCache, optional
        The gait NLPs built so far in this process, shared by every solve (a new one if None).

    Returns
    -------
    CodesignResult

    Raises
    ------
    SolverError
        If a prediction does not converge (the first speed's error; nothing is returned).
    """
    start = _time.perf_counter()
    settings = settings or PredictSettings()
    if not isinstance(settings, PredictSettings):
        raise InputError("settings", settings, "a walkassist.gait.PredictSettings")
    cache = NLPCache() if cache is None else cache
    speeds = distinct_speeds(speeds)
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise InputError("processes", processes, "an integer >= 1")
    if not isinstance(shared, bool):
        raise InputError("shared", shared, "True or False")
    if isinstance(band_pairs, bool) or not isinstance(band_pairs, int) or not 1 <= band_pairs <= len(BAND_PAIRS):
        raise InputError("band_pairs", band_pairs, "an integer 1-10 (the number of band pairs to co-design in)")
    say = progress or (lambda message: None)
    if gaits is None:
        say("unassisted gaits")
        gaits = predict_speeds(model, speeds, settings=settings, processes=processes, cache=cache)
    gaits = gait_per_speed("gaits", gaits, speeds)
    nearest = min(speeds, key=lambda v: (abs(v - placement_speed), v))
    if placement is None:
        say(f"step 1 placement at {nearest:g} m/s")
        found = optimize_placement(gaits[nearest])
        where = {"source": "optimize_placement", "speed_m_s": nearest}
    else:
        found, where = placement, {"source": "given"}
    uv = Attachment.of(found)
    say("step 2 stiffness; re-predicted and co-designed gaits")
    step2, outcomes = _in_pair(cache, model, speeds, gaits, uv, tuple(stiffness_bounds), settings, processes)
    for outcome in outcomes.values():
        if isinstance(outcome, SolverError):
            raise outcome
    rows = None
    if shared:
        say("one design for all speeds: general design re-predicted and co-designed")
        rows = _shared(cache, model, speeds, gaits, uv, step2, tuple(stiffness_bounds), settings, processes)
    search = None
    if band_pairs > 1:
        say(f"step 1 in every band pair at {nearest:g} m/s")
        ranking = rank_band_pairs(gaits[nearest], processes=processes)
        others = [e for e in ranking if frozenset(e.bands) != frozenset(_bands_of(uv))][:band_pairs - 1]
        search = {"ranking": ranking, "pairs": {}}
        for entry in others:
            label = pair_label(entry.bands)
            say(f"co-design in the band pair {label}")
            pair_uv = Attachment.of(entry.placement)
            _, pair_rows = _in_pair(cache, model, speeds, gaits, pair_uv, tuple(stiffness_bounds), settings, processes)
            search["pairs"][label] = (pair_uv, {"source": "rank_band_pairs", "speed_m_s": nearest}, pair_rows)
    say("the devices worn by the normative adult")
    designs = normative_designs(model, speeds, placement_speed)
    _worn_by_normative(outcomes, designs, "speed_specific")
    _worn_by_normative(rows or {}, designs, "general")
    for _, _, pair_rows in ((search or {}).get("pairs") or {}).values():
        _worn_by_normative(pair_rows, designs, "speed_specific")
    return CodesignResult(model, uv, where, outcomes, _time.perf_counter() - start,
                          {"nodes": settings.collocation.nodes, "tracking_weight": settings.tracking_weight,
                           "stiffness_bounds_N_per_m": list(stiffness_bounds), "processes": processes,
                           "shared": shared, "band_pairs": band_pairs}, shared=rows, band_search=search)


def _in_pair(cache, model, speeds, gaits, placement, stiffness_bounds, settings, processes):
    """Step 2 at ``placement`` and the three designs per speed: ``(StiffnessResult, {speed:
    SpeedCodesign or SolverError})``."""
    step2 = optimize_stiffness([gaits[v] for v in speeds], placement, stiffness_bounds)
    jobs = [(model, v, gaits[v], placement, d.stiffness, d.free_length_r, stiffness_bounds, settings)
            for v, d in zip(speeds, step2.speed_specific)]
    return step2, dict(zip(speeds, map_in_workers(_one_speed, jobs, processes, cache)))


def sweep_rows(result: CodesignResult) -> dict:
    """Per speed (``speed_key``): the three reductions, the unassisted Eq. 2, the re-predicted and
    co-designed gaits' angle changes and every stage's validation, for a prior sweep."""
    rows = {}
    for v, r in result.speeds.items():
        record = r.as_dict()
        stages = record["stages"]
        rows[speed_key(v)] = {
            "baseline_objective_W": record["baseline_objective_W"],
            "baseline_validation_passed": _passes(r.baseline),
            **{k: record[k] for k in ("fixed_motion_reduction_pct", "joint_fixed_motion_reduction_pct",
                                      "repredicted_reduction_pct", "codesign_reduction_pct") if k in record},
            **{f"{stage}_angles_rms_deg": stages[stage]["angles_rms_deg"] for stage in ("repredicted", "codesign")},
            **{f"{stage}_validation_passed": stages[stage]["validation_passed"] for stage in ("repredicted", "codesign")},
            "codesign_stiffness_N_per_m": record["codesign_design"]["stiffness_N_per_m"],
        }
    return rows


def prior_sweep(model: HumanModel, speeds, weights=(1000.0, 100.0, 10.0), *, settings: PredictSettings | None = None,
                gaits=None, placement=None, stiffness_bounds=STIFFNESS_BOUNDS_N_PER_M, processes: int = 2,
                shared: bool = False, band_pairs: int = 1, progress=None) -> CodesignResult:
    """:func:`codesign` at several weights of the normative-kinematics prior.

    The first weight's co-design is the result; every weight's rows are in its ``prior_sweep``.
    Every weight has its own unassisted gaits (the baseline of its reductions), each predicted
    from the first weight's unassisted gait at the same speed (a continuation in the weight: one
    solve per speed, the optimum nearest the first weight's; not a multi-start search), and its
    own step 2; the step-1 placement is the first weight's (or ``placement``) at every weight, so
    that the weights differ only in how far the gaits may move from the prior.

    Parameters
    ----------
    weights : sequence of float
        ``tracking_weight`` values (>= 0), distinct; the first is the one reported in full.
    gaits : mapping of float to Gait, optional
        The unassisted gaits at the first weight (predicted otherwise); the other weights continue from them.

    shared, band_pairs : bool, int
        As :func:`codesign`, at the first weight only (the sweep's rows are per speed in step 1's pair).

    Other parameters are those of :func:`codesign`.
    """
    weights = [float(w) for w in weights]
    if not weights or len(set(weights)) != len(weights) or any(not np.isfinite(w) or w < 0 for w in weights):
        raise InputError("weights", weights, "distinct finite prior weights >= 0, at least one")
    settings = settings or PredictSettings()
    say = progress or (lambda message: None)
    cache = NLPCache()  # one for every weight's solves
    sweep, first = {}, None
    for w in weights:
        say(f"prior weight {w:g}")
        weighted = replace(settings, tracking_weight=w)
        if first is not None:
            say("unassisted gaits from the first weight's")
            jobs = [(model, v, weighted, r.baseline) for v, r in first.speeds.items()]
            gaits = dict(zip(first.speeds, map_in_workers(_continued, jobs, processes, cache)))
            for outcome in gaits.values():
                if isinstance(outcome, SolverError):
                    raise outcome
        result = codesign(model, speeds, settings=weighted, gaits=gaits,
                          placement=placement if first is None else first.placement,
                          stiffness_bounds=stiffness_bounds, processes=processes, progress=progress,
                          shared=shared if first is None else False, band_pairs=band_pairs if first is None else 1,
                          cache=cache)
        first = first or result
        sweep[f"{w:g}"] = sweep_rows(result)
    first.prior_sweep = sweep
    return first
