"""Step 2 of the paper: stiffness and free length per speed, and one design for all speeds (Eq. 5).

With the placement ``(u1, v1, u2, v2)`` fixed:

* speed-specific design: for each gait, ``min_{k, d_s} f_v(k, d_s)`` with
  ``l_s = l_initial,v (1 + 0.1 d_s)`` (``l_initial`` of that gait and leg);
* general design (paper Eq. 5): ``min_{k, L} (1/n) sum_v f_v(k, L)`` with one *physical* free
  length ``L`` (m) for every speed and both legs, which is what a real device has. Because
  ``l_initial`` differs between gaits, its equivalent ``d_s = (L / l_initial - 1) / 0.1`` is
  reported per speed (it may fall slightly outside [-1, 1]); ``L`` is searched over the union
  of the per-speed intervals ``l_initial (1 +- 0.1)``.

Method: a global grid (``grid`` x ``grid`` points, batched) over the normalized box, then
Nelder-Mead on the exact objective from the best grid point, within the box.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import minimize

from ..device.design import D_S_RANGE, FREE_LENGTH_SCALE, Attachment, initial_length
from ..device.design_space import SIDES, DesignSpace
from ..core.checks import validate_scalar
from ..device.spring import Spring
from ..errors import InputError
from ..gait.data.result import Gait
from ..model import HumanModel
from .batch import BatchObjective, one_blas_thread
from .files import STIFFNESS_FORMAT, STIFFNESS_KEYS, check_model, check_stiffness_record, read_record, save_stiffness

#: Default stiffness search range, N/m (0 to 10 x the step-1 default).
STIFFNESS_BOUNDS_N_PER_M = (0.0, 50_000.0)


def designs_at_bounds(record: dict, relative: float = 1e-3) -> list[str]:
    """Designs of a ``stiffness.json`` record whose stiffness, speed-specific ``d_s`` or general free
    length lies on a bound of its search range (there the optimum may lie outside the range).

    Parameters
    ----------
    record : dict
        The record (``settings.stiffness_bounds_N_per_m``, ``speed_specific``, ``general``).
    relative : float
        Distance to a bound, as a fraction of the range, that counts as on it.

    Returns
    -------
    list of str
        One line per design and variable on a bound, e.g. ``"speed-specific 0.9 m/s: 50.00 kN/m =
        upper bound"``, ``"speed-specific 1.5 m/s: d_s = -1.00 = lower bound"``.
    """
    low, high = record["settings"]["stiffness_bounds_N_per_m"]
    margin = relative * (high - low)
    designs = [(f"speed-specific {d['speed_m_s']:g} m/s", d["stiffness_N_per_m"]) for d in record["speed_specific"]]
    designs.append(("general", record["general"]["stiffness_N_per_m"]))
    lines = []
    for label, k in designs:
        for bound, name in ((high, "upper"), (low, "lower")):
            if abs(k - bound) <= margin:
                lines.append(f"{label}: {k / 1000:.2f} kN/m = {name} bound")
    d_low, d_high = D_S_RANGE
    for d in record["speed_specific"]:
        for bound, name in ((d_high, "upper"), (d_low, "lower")):
            if abs(d["d_s"] - bound) <= relative * (d_high - d_low):
                lines.append(f"speed-specific {d['speed_m_s']:g} m/s: d_s = {d['d_s']:+.2f} = {name} bound")
    if "general_free_length_bounds_m" in record["settings"]:
        l_low, l_high = record["settings"]["general_free_length_bounds_m"]
        length = record["general"]["free_length_m"]
        for bound, name in ((l_high, "upper"), (l_low, "lower")):
            if abs(length - bound) <= relative * (l_high - l_low):
                lines.append(f"general: free length {100 * length:.2f} cm = {name} bound")
    return lines


@dataclass
class SpeedDesign:
    """One gait's result: a speed-specific design, or the general design evaluated at that speed.

    Attributes
    ----------
    speed : float
        m/s.
    stiffness : float
        N/m.
    d_s : float
        Free-length variable relative to this gait's right-leg ``l_initial``.
    free_length_r, free_length_l : float
        m.
    objective_baseline, objective : float
        Eq. 2 without and with the device, W.
    mass : float
        kg (of the gait's body).
    """

    speed: float
    stiffness: float
    d_s: float
    free_length_r: float
    free_length_l: float
    objective_baseline: float
    objective: float
    mass: float

    @property
    def reduction_pct(self) -> float:
        return 100.0 * (1.0 - self.objective / self.objective_baseline)

    def as_dict(self) -> dict:
        return {"speed_m_s": self.speed, "stiffness_N_per_m": self.stiffness, "d_s": self.d_s,
                "free_length_m": self.free_length_r, "free_length_left_m": self.free_length_l,
                "objective_baseline_W": self.objective_baseline, "objective_W": self.objective,
                "objective_W_per_kg": self.objective / self.mass, "reduction_pct": self.reduction_pct,
                "mass_kg": self.mass}


@dataclass
class StiffnessResult:
    """Speed-specific and general designs at a fixed placement.

    Attributes
    ----------
    placement : Attachment
        The step-1 ends ``u1, v1 (m), u2, v2 (m)``.
    speed_specific : list of SpeedDesign
    general_stiffness : float
        N/m.
    general_free_length : float
        m, the same for every speed and both legs.
    general : list of SpeedDesign
        The general design evaluated at each speed.
    evaluations : int
    wall_time_s : float
    settings : dict
    model : HumanModel or None
        The body the designs were made for (the gaits' model; for a result read from a file, the
        placement's, :func:`stiffness_with_placement`; None if unknown).
    """

    placement: Attachment
    speed_specific: list
    general_stiffness: float
    general_free_length: float
    general: list
    evaluations: int
    wall_time_s: float
    settings: dict = field(default_factory=dict)
    model: HumanModel | None = field(default=None, repr=False, compare=False)

    @property
    def general_mean_objective(self) -> float:
        """Paper Eq. 5: mean Eq. 2 over the gaits with the general design, W."""
        return float(np.mean([g.objective for g in self.general]))

    def save(self, directory):
        """Write ``directory/stiffness.json`` atomically (:func:`walkassist.optimize.files.save_stiffness`)."""
        return save_stiffness(self, directory)

    def design(self, kind: str, speed: float | None = None) -> tuple[float, tuple[float, float]]:
        """Stiffness (N/m) and the right and left free lengths (m) of the ``"speed_specific"`` design
        at ``speed`` (m/s, one of the designs' speeds exactly) or of the ``"general"`` one."""
        if kind == "general":
            return self.general_stiffness, (self.general_free_length, self.general_free_length)
        if kind != "speed_specific":
            raise InputError("design", kind, '"speed_specific" or "general"')
        for entry in self.speed_specific:
            if entry.speed == speed:
                return entry.stiffness, (entry.free_length_r, entry.free_length_l)
        raise InputError("gait.speed", speed, "one of the speeds of the speed-specific designs, "
                         f"{[e.speed for e in self.speed_specific]} m/s (or the general design)")

    def springs(self, model: HumanModel, kind: str, speed: float | None = None) -> tuple[Spring, Spring]:
        """The right and left springs of a design (:meth:`design`) on ``model``'s bodies."""
        stiffness, lengths = self.design(kind, speed)
        return self.placement.springs(DesignSpace(model), stiffness, lengths)

    @property
    def on_search_bound(self) -> list[str]:
        """The designs on a bound of their search range (:func:`designs_at_bounds`)."""
        return self.as_dict()["on_search_bound"]

    def as_dict(self) -> dict:
        """JSON-ready record (SI units in the key names); ``on_search_bound`` lists the designs on a
        bound of their search range (:func:`designs_at_bounds`)."""
        record = {
            "placement": self.placement.as_record(),
            "speed_specific": [d.as_dict() for d in self.speed_specific],
            "general": {"stiffness_N_per_m": self.general_stiffness, "free_length_m": self.general_free_length,
                        "mean_objective_W": self.general_mean_objective,
                        "per_speed": [{"speed_m_s": d.speed, "d_s_equivalent": d.d_s, "objective_W": d.objective,
                                       "objective_W_per_kg": d.objective / d.mass,
                                       "objective_baseline_W": d.objective_baseline,
                                       "reduction_pct": d.reduction_pct, "mass_kg": d.mass} for d in self.general]},
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
            "settings": self.settings,
        }
        record["on_search_bound"] = designs_at_bounds(record)
        return record


def _gait_list(gaits) -> list:
    """The gaits of ``optimize_stiffness`` as a list: a sequence as given, a mapping's values.

    Raises
    ------
    InputError
        For no gait, or an entry that is not a Gait (naming its index or key).
    """
    if isinstance(gaits, Mapping):
        items = list(gaits.items())
    else:
        try:
            items = list(enumerate(gaits))
        except TypeError:  # not iterable, e.g. one Gait
            items = []
    if not items:
        raise InputError("gaits", gaits, "a non-empty sequence of walkassist.gait.Gait, or a mapping of speed to Gait "
                         "(as predict_speeds returns)")
    for key, gait in items:
        if not isinstance(gait, Gait):
            raise InputError(f"gaits[{key!r}]", gait, "a walkassist.gait.Gait (a sequence of gaits, or a mapping of "
                             "speed to Gait)")
    return [gait for _, gait in items]


def _placement(placement, gaits) -> Attachment:
    """The ends of ``placement`` (:meth:`Attachment.of`); a placement that knows its body must
    have been made for every gait's model."""
    model = getattr(placement, "model", None)
    if model is not None:
        for i, g in enumerate(gaits):
            check_model(f"placement.model (gaits[{i}])", model.to_dict(), g.model)
    return Attachment.of(placement)


def _grid_then_simplex(func, grid: int, maxfev: int):
    """Minimize ``func(a, b)`` (vectorized over arrays) on the unit square: grid, then Nelder-Mead."""
    a, b = np.meshgrid(np.linspace(0.0, 1.0, grid), np.linspace(0.0, 1.0, grid), indexing="ij")
    values = func(a.ravel(), b.ravel())
    i = int(np.argmin(values))
    start = np.array([a.ravel()[i], b.ravel()[i]])
    res = minimize(lambda z: float(func(np.array([z[0]]), np.array([z[1]]))[0]), start, method="Nelder-Mead",
                   bounds=[(0.0, 1.0), (0.0, 1.0)],
                   options={"xatol": 1e-9, "fatol": 1e-10, "maxfev": maxfev, "initial_simplex":
                            [start, start + [0.5 / grid, 0.0], start + [0.0, 0.5 / grid]]})
    return (res.x, float(res.fun)) if res.fun < values[i] else (start, float(values[i]))


@one_blas_thread
def optimize_stiffness(gaits, placement, stiffness_bounds=STIFFNESS_BOUNDS_N_PER_M, grid: int = 81,
                       maxfev: int = 400, objective=None) -> StiffnessResult:
    """Speed-specific and general (Eq. 5) stiffness and free length at a fixed placement.

    Parameters
    ----------
    gaits : sequence of Gait, or mapping of speed to Gait
        One per speed (any number >= 1); a mapping (e.g. from
        :func:`walkassist.gait.predict_speeds`) is taken in the order of its values.
    placement : PlacementResult, Attachment or Design
        The ends ``u1, v1 (m), u2, v2 (m)``; a placement that knows its body (a PlacementResult, e.g.
        from :func:`~.placement.load_placement`) must have been made for the gaits' model.
    stiffness_bounds : tuple of float
        Search range of ``k``, N/m (``0 <= low < high``).
    grid : int
        Grid points per variable of the global stage (>= 5).
    maxfev : int
        Evaluation limit of each Nelder-Mead refinement.
    objective : Objective or list of term records, optional
        What the device should reduce (:mod:`walkassist.device.objective`; positive power or work
        of chosen joints, with weights); default paper Eq. 2. The designs' objective values are
        Eq. 2 of the designs found; ``settings["objective"]`` records the objective.

    Returns
    -------
    StiffnessResult
    """
    gaits = _gait_list(gaits)
    x = _placement(placement, gaits)
    low = validate_scalar("stiffness_bounds[0]", stiffness_bounds[0], 0.0, np.inf, " N/m")
    high = validate_scalar("stiffness_bounds[1]", stiffness_bounds[1], low, np.inf, " N/m")
    if high <= low:
        raise InputError("stiffness_bounds", stiffness_bounds, "low < high, N/m")
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 5:
        raise InputError("grid", grid, "an integer >= 5")
    start = _time.perf_counter()
    objectives = [BatchObjective(g, objective) for g in gaits]
    paper = objectives[0].objective.is_paper

    def eq2(obj, *design, **options) -> float:
        """Eq. 2 of one design (the objective's value itself for Eq. 2)."""
        if paper:
            return float(obj.evaluate(*design, **options)[0])
        return float(obj.evaluate(*design, per_joint=True, **options).sum())
    u = (x.u1, x.v1, x.u2, x.v2)
    space = DesignSpace(gaits[0].model)
    l_init = []
    for g in gaits:
        ends = [(space.point(x.u1, x.v1, s), space.point(x.u2, x.v2, s)) for s in SIDES]
        l_init.append([initial_length(g, b1, p1, b2, p2, s) for ((b1, p1), (b2, p2)), s in zip(ends, SIDES)])
    l_init = np.array(l_init)

    def stiffness_of(a):
        return low + (high - low) * a

    specific = []
    for g, obj, (lr, ll) in zip(gaits, objectives, l_init):
        def f(a, b, obj=obj):
            return obj.evaluate(*u, D_S_RANGE[0] + (D_S_RANGE[1] - D_S_RANGE[0]) * b, stiffness_of(a))
        (a, b), value = _grid_then_simplex(f, grid, maxfev)
        d_s = D_S_RANGE[0] + (D_S_RANGE[1] - D_S_RANGE[0]) * b
        value = value if paper else eq2(obj, *u, d_s, stiffness_of(a))
        specific.append(SpeedDesign(float(g.speed), float(stiffness_of(a)), float(d_s),
                                    float(lr * (1 + FREE_LENGTH_SCALE * d_s)), float(ll * (1 + FREE_LENGTH_SCALE * d_s)),
                                    float(obj.baseline), value, float(g.model.mass)))

    l_low = float(l_init.min() * (1.0 + FREE_LENGTH_SCALE * D_S_RANGE[0]))
    l_high = float(l_init.max() * (1.0 + FREE_LENGTH_SCALE * D_S_RANGE[1]))

    def mean_f(a, b):
        length = l_low + (l_high - l_low) * b
        return np.mean([obj.evaluate(*u, 0.0, stiffness_of(a), free_length=length) for obj in objectives], axis=0)

    (a, b), _ = _grid_then_simplex(mean_f, grid, maxfev)
    k_general = float(stiffness_of(a))
    length = float(l_low + (l_high - l_low) * b)
    general = []
    for g, obj, (lr, ll) in zip(gaits, objectives, l_init):
        value = eq2(obj, *u, 0.0, k_general, free_length=length)
        general.append(SpeedDesign(float(g.speed), k_general, float((length / lr - 1.0) / FREE_LENGTH_SCALE),
                                   length, length, float(obj.baseline), value, float(g.model.mass)))
    settings = {"method": "grid + Nelder-Mead (exact law)", "grid": grid, "maxfev": maxfev,
                "stiffness_bounds_N_per_m": [low, high], "general_free_length_bounds_m": [l_low, l_high]}
    if not paper:
        settings["objective"] = objectives[0].objective.records()
    return StiffnessResult(x, specific, k_general, length, general, sum(o.evaluations for o in objectives),
                           _time.perf_counter() - start, settings, model=gaits[0].model)


def load_stiffness(path) -> StiffnessResult:
    """Read and validate a ``stiffness.json`` (or the step-2 folder holding it).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    StiffnessResult
        As :func:`optimize_stiffness` returned it, with ``model`` None (the file does not hold the
        body; :func:`stiffness_with_placement` adds the placement's).

    Raises
    ------
    InputError
        Naming the file and the field: not JSON or not a stiffness file, missing keys, or a value
        that :func:`~.files.check_stiffness_record` rejects.
    """
    p, data = read_record(path, "stiffness", "stiffness.json", "walkassist optimize-stiffness", STIFFNESS_KEYS,
                          STIFFNESS_FORMAT)
    check_stiffness_record(data, str(p))
    general = data["general"]

    def mass_of(entry) -> float:
        if "mass_kg" in entry:
            return entry["mass_kg"]
        # a file written before the mass was recorded: the objective over its per-kg value
        if entry.get("objective_W_per_kg"):
            return entry["objective_W"] / entry["objective_W_per_kg"]
        return float("nan")

    specific = [SpeedDesign(e["speed_m_s"], e["stiffness_N_per_m"], e["d_s"], e["free_length_m"], e["free_length_left_m"],
                            e.get("objective_baseline_W", float("nan")), e.get("objective_W", float("nan")), mass_of(e))
                for e in data["speed_specific"]]
    per_speed = [SpeedDesign(e["speed_m_s"], general["stiffness_N_per_m"], e["d_s_equivalent"], general["free_length_m"],
                             general["free_length_m"], e.get("objective_baseline_W", float("nan")),
                             e.get("objective_W", float("nan")), mass_of(e))
                 for e in general["per_speed"]]
    return StiffnessResult(Attachment.of(data["placement"], f"{p}: placement"), specific, general["stiffness_N_per_m"],
                           general["free_length_m"], per_speed, data.get("evaluations", 0), data.get("wall_time_s", 0.0),
                           data.get("settings", {}))


#: A stiffness design's placement must equal its placement file's u-v coordinates to this (u, m).
SAME_PLACEMENT_TOLERANCE = 1e-12


def stiffness_with_placement(stiffness: StiffnessResult, placement) -> StiffnessResult:
    """A step-2 result with the body model of the placement it was made from.

    Step 2 keeps the step-1 placement and works on the same body, but ``stiffness.json`` does not
    store the model; with it, :func:`walkassist.optimize.evaluate_design` can tell whether the
    design is worn by the body it was designed for.

    Parameters
    ----------
    stiffness : StiffnessResult
        From :func:`load_stiffness`.
    placement : PlacementResult
        From :func:`~.placement.load_placement` (with its ``model``).

    Returns
    -------
    StiffnessResult
        ``stiffness`` with ``model`` the placement's.

    Raises
    ------
    InputError
        If the stiffness design's placement is not the placement's ``u1, v1, u2, v2`` (the two
        files belong to different designs).
    """
    if not isinstance(stiffness, StiffnessResult):
        raise InputError("stiffness", stiffness, "a StiffnessResult (walkassist.optimize.load_stiffness)")
    for key, unit in (("u1", ""), ("v1", "_m"), ("u2", ""), ("v2", "_m")):
        ours, theirs = getattr(stiffness.placement, key), getattr(placement, key)
        if abs(ours - theirs) > SAME_PLACEMENT_TOLERANCE:
            raise InputError(f"stiffness.json placement.{key}{unit}", ours,
                             f"the {key}{unit} of placement.json, {theirs!r} (the stiffness design of another placement)")
    return replace(stiffness, model=placement.model)
