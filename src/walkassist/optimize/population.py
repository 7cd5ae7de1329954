"""One device design for many bodies: the paper's Eq. 5 extended from speeds to bodies and speeds.

A population design has one set of attachment coordinates ``(u1, v1, u2, v2)`` for everyone (u-v
coordinates scale with the body, :mod:`walkassist.device.design_space`) and, per size, one
stiffness ``k`` (N/m) and one free-length variable ``d_s``; with one size it is the design for
everyone. Every gait (one body at one speed) belongs to one size.

Free length
-----------
A size's free length is the fraction ``d_s`` of each wearer's spring length at initial contact,
per leg (paper Eq. 4), ``l_s = l_initial (1 + 0.1 d_s)``: a band is cut, or its strap set, to the
wearer's length. That is the rule :func:`walkassist.optimize.evaluate_design` applies to a
placement worn on another body, so the designs found here give the same Eq. 2 there. (A person's
``l_initial`` varies a little with speed; a strap fitted at one speed and kept at the others
would be a further constraint, not modelled here.)

Method
------
Minimize the mean Eq. 2 (or objective, below) over all gaits (W),

    F(u1, v1, u2, v2, {k_s, d_s}) = (1/n) sum_g f_g(u1, v1, u2, v2, d_{s(g)}, k_{s(g)}),

with ``scipy.optimize.differential_evolution`` (vectorized: each generation is one call of
:meth:`~walkassist.optimize.population_objective.PopulationObjective.total` per shard of
:func:`shard_size` gaits, vectorized over the shard's gaits, the shards' totals added in shard
order; Latin-hypercube start; ``restarts`` runs seeded ``seed, seed + 1, ...``), each run's best
point polished by Nelder-Mead on the exact objective; the lowest ``F`` is kept. Bounds:
``0 <= u <= 1``, ``|v| <= 0.05 m``, ``k`` in ``stiffness_bounds``, ``|d_s| <= 1``. The shards
live in this process (:class:`LocalShards`) or on Dask workers
(:class:`walkassist.study.population.DaskShards`); a fixed shard size gives the same designs in both.

Objective
---------
``f_g`` is paper Eq. 2 by default. Another design objective of positive power or work
(:class:`walkassist.device.objective.Objective`, e.g. the ankles' positive power alone, the
rehabilitation or exoskeleton case) replaces it by ``J_g f_0,g``: gait ``g``'s objective relative
to its unassisted value, times its unassisted Eq. 2 (W), so that ``F`` keeps its unit, every gait
weighs in as it does under Eq. 2, and ``1 - f_g / f_0,g`` is its reduction of the objective
(:mod:`walkassist.optimize.population_objective`). The shards hold it.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import differential_evolution

from ..device.design import D_S_RANGE, Design
from ..device.design_space import V_RANGE
from ..core.checks import validate_scalar
from ..device.objective import Objective
from ..errors import InputError
from .batch import BatchObjective
from .population_objective import PopulationObjective, _nelder_mead
from .stiffness import STIFFNESS_BOUNDS_N_PER_M


@dataclass(frozen=True)
class SizeDesign:
    """One size of a population design.

    Attributes
    ----------
    name : str
    stiffness : float
        N/m.
    d_s : float
        Free-length variable, ``l_s = l_initial (1 + 0.1 d_s)`` on each wearer.
    gaits : int
        Gaits (body x speed) of this size the design was optimized on.
    bodies : int
        Distinct bodies among them.
    mean_objective : float
        Mean Eq. 2 (or objective, module Notes) of those gaits with the design, W.
    """

    name: str
    stiffness: float
    d_s: float
    gaits: int
    bodies: int
    mean_objective: float


@dataclass
class PopulationDesign:
    """Attachment coordinates shared by every size, and each size's stiffness and free length.

    Attributes
    ----------
    u1, v1, u2, v2 : float
        Design-space coordinates of the two ends (``v`` in m).
    sizes : list of SizeDesign
    mean_objective : float
        ``F``: mean Eq. 2 (or objective, module Notes) over every gait, W.
    mean_baseline : float
        Mean Eq. 2 of the same gaits without a device, W.
    evaluations : int
        Designs evaluated (one design on one gait counts one).
    wall_time_s : float
    settings : dict
    """

    u1: float
    v1: float
    u2: float
    v2: float
    sizes: list
    mean_objective: float
    mean_baseline: float
    evaluations: int
    wall_time_s: float
    settings: dict = field(default_factory=dict)

    def design(self, size: str) -> Design:
        """The :class:`~walkassist.device.Design` of one size (for :func:`walkassist.optimize.evaluate_design`)."""
        for entry in self.sizes:
            if entry.name == size:
                return Design(self.u1, self.v1, self.u2, self.v2, entry.d_s, entry.stiffness)
        raise InputError("size", size, f"one of {[s.name for s in self.sizes]}")

    def parameters(self) -> np.ndarray:
        """``(u1, v1, u2, v2, k_1, d_1, ..., k_K, d_K)`` in the order of ``sizes`` (m for ``v``, N/m for ``k``)."""
        return np.array([self.u1, self.v1, self.u2, self.v2, *(v for s in self.sizes for v in (s.stiffness, s.d_s))])

    def as_dict(self) -> dict:
        """JSON-ready record (SI units in the key names)."""
        return {"u1": self.u1, "v1_m": self.v1, "u2": self.u2, "v2_m": self.v2,
                "sizes": [{"name": s.name, "stiffness_N_per_m": s.stiffness, "d_s": s.d_s, "gaits": s.gaits,
                           "bodies": s.bodies, "mean_objective_W": s.mean_objective} for s in self.sizes],
                "gaits": sum(s.gaits for s in self.sizes), "bodies": sum(s.bodies for s in self.sizes),
                "mean_objective_W": self.mean_objective, "mean_baseline_W": self.mean_baseline,
                "reduction_of_mean_pct": 100.0 * (1.0 - self.mean_objective / self.mean_baseline),
                "evaluations": self.evaluations, "wall_time_s": self.wall_time_s, "settings": self.settings}


#: Gaits per shard of the population objective, at least; and the most shards a population is cut
#: into (larger populations get larger shards: every evaluation is one task per shard, and the
#: scheduler's cost per task, not the shard's arithmetic, then dominates). The size depends on the
#: number of gaits only, never on the workers, so the shards' totals, added in shard order, and
#: with them the designs, are the same on any cluster.
SHARD_GAITS = 64
MAX_SHARDS = 64


def shard_size(count: int) -> int:
    """Gaits per shard for a population of ``count`` gaits: ``max(SHARD_GAITS, ceil(count / MAX_SHARDS))``."""
    return max(SHARD_GAITS, -(-int(count) // MAX_SHARDS))


class LocalShards:
    """A population's gaits as :class:`PopulationObjective` shards, in this process.

    Parameters
    ----------
    gaits : sequence of Gait
    shard_gaits : int, optional
        Gaits per shard (the last may hold fewer); default :func:`shard_size` of the population.
    objective : Objective, optional
        The design objective (module Notes, "Objective"); None: paper Eq. 2.

    Attributes
    ----------
    slices : list of slice
        Each shard's gaits in the order of ``gaits``.
    baseline : ndarray (G,)
        Eq. 2 of every gait without a device, W.
    objective : Objective

    Notes
    -----
    The protocol :func:`optimize_population_design` uses: ``slices``, ``baseline``, ``objective`` and
    ``map(method, args)``, which calls ``PopulationObjective.<method>(*args[i])`` on shard ``i`` and
    returns the results in shard order. :class:`walkassist.study.population.DaskShards` implements
    it with the shards held by Dask workers.
    """

    def __init__(self, gaits, shard_gaits: int | None = None, objective=None):
        gaits = list(gaits)
        if not gaits:
            raise InputError("gaits", gaits, "at least one Gait")
        self.objective = Objective.of(objective)
        self.slices = shard_slices(len(gaits), shard_size(len(gaits)) if shard_gaits is None else shard_gaits)
        self.shards = [PopulationObjective(gaits[s], self.objective) for s in self.slices]
        self.baseline = np.concatenate([shard.baseline for shard in self.shards])

    def map(self, method: str, args) -> list:
        """``[shard.<method>(*a) for shard, a in zip(shards, args)]``."""
        return [getattr(shard, method)(*a) for shard, a in zip(self.shards, args)]

    def close(self) -> None:
        """Drop the shards (the protocol's counterpart of releasing them on a cluster)."""
        self.shards = []


def shard_slices(count: int, shard_gaits: int) -> list:
    """Consecutive slices of ``shard_gaits`` gaits (the last shorter) covering ``count`` gaits."""
    if isinstance(shard_gaits, bool) or not isinstance(shard_gaits, (int, np.integer)) or shard_gaits < 1:
        raise InputError("shard_gaits", shard_gaits, "an integer >= 1")
    return [slice(a, min(a + shard_gaits, count)) for a in range(0, count, shard_gaits)]


def optimize_population_design(gaits, sizes, names, bodies=None, *,
                               stiffness_bounds=STIFFNESS_BOUNDS_N_PER_M, seed: int = 0, restarts: int = 2,
                               generations: int = 100, popsize: int = 10, start=None,
                               objective=None) -> PopulationDesign:
    """One set of u-v attachment points for all gaits, one stiffness and ``d_s`` per size (module Notes).

    Parameters
    ----------
    gaits : sequence of Gait, or shards
        Every body at every speed to design for (converged gaits only), or those gaits already
        as shards (:class:`LocalShards`, or :class:`walkassist.study.population.DaskShards` on
        a Dask cluster).
    sizes : sequence of int
        Size index of each gait, ``0 <= sizes[g] < len(names)``.
    names : sequence of str
        Size names; one name gives the design for everyone.
    bodies : sequence of hashable, optional
        Body of each gait (counts distinct bodies per size); default: every gait its own body.
    stiffness_bounds : (float, float)
        Search range of every size's stiffness, N/m.
    seed : int
        Seed of the first run; run ``r`` uses ``seed + r``.
    restarts, generations, popsize : int
        Independent runs, differential-evolution generations per run, and the population factor
        (population = popsize x variables).
    start : PopulationDesign, optional
        A design whose u-v points, and stiffness and ``d_s`` for every size (its first size's if
        it has fewer), join every run's initial population: the result is then never worse than
        ``start`` (e.g. the design for everyone as a start of the sizes).
    objective : Objective, optional
        The design objective, a positive power or work of chosen joints (module Notes, "Objective");
        None: paper Eq. 2, or, given shards, theirs. Shards built for another objective are an error.

    Returns
    -------
    PopulationDesign

    Raises
    ------
    InputError
        No gaits, sizes of the wrong length or out of range, a size without gaits, bad bounds or
        counts; an objective other than a positive power or work, or not the shards'.

    Notes
    -----
    ``min F = (1/n) sum_g f_g`` over ``(u1, v1, u2, v2, k_1, d_1, ..., k_K, d_K)``, ``f_g`` the
    exact paper Eq. 2 (or ``J_g f_0,g`` of ``objective``) of gait ``g`` worn with its size's ``(k, d_s)``,
    ``l_s = l_initial,g (1 + 0.1 d_s)`` per leg. Each evaluation of ``F`` is one
    :meth:`PopulationObjective.total` per shard, the shards' totals added in shard order.
    """
    given = hasattr(gaits, "map")
    shards = gaits if given else (LocalShards(gaits, objective=objective) if len(gaits) else None)
    if shards is None:
        raise InputError("gaits", list(gaits), "at least one Gait")
    if given and objective is not None and Objective.of(objective) != shards.objective:
        raise InputError("objective", Objective.of(objective).records(),
                         f"the shards' objective ({shards.objective.records()}), or None")
    count = len(shards.baseline)
    sizes, names = [int(s) for s in sizes], list(names)
    bodies = list(range(count)) if bodies is None else list(bodies)
    if not names:
        raise InputError("names", names, "at least one size name")
    if len(sizes) != count or len(bodies) != count:
        raise InputError("sizes", len(sizes), f"one size index (and body) per gait ({count})")
    if any(not 0 <= s < len(names) for s in sizes):
        raise InputError("sizes", sizes, f"integers in 0-{len(names) - 1}")
    empty = [names[k] for k in range(len(names)) if k not in sizes]
    if empty:
        raise InputError("sizes", empty, "sizes that hold at least one gait (a size nobody wears cannot be designed)")
    low = validate_scalar("stiffness_bounds[0]", stiffness_bounds[0], 0.0, np.inf, " N/m")
    high = validate_scalar("stiffness_bounds[1]", stiffness_bounds[1], low, np.inf, " N/m")
    if high <= low:
        raise InputError("stiffness_bounds", stiffness_bounds, "low < high, N/m")
    for name, value, least in (("restarts", restarts, 1), ("generations", generations, 1), ("popsize", popsize, 5)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise InputError(name, value, f"an integer >= {least}")
    began = _time.perf_counter()
    index = np.array(sizes)
    shard_sizes = [index[s] for s in shards.slices]
    bounds = [(0.0, 1.0), V_RANGE, (0.0, 1.0), V_RANGE] + [(low, high), D_S_RANGE] * len(names)
    evaluations = 0

    def mean_objective(x):
        """(4 + 2K, N) -> (N,), W."""
        nonlocal evaluations
        x = np.atleast_2d(np.asarray(x, dtype=float))
        evaluations += count * x.shape[1]
        totals = shards.map("total", [(x, s) for s in shard_sizes])
        total = totals[0].copy()
        for part in totals[1:]:
            total += part
        return total / count

    x0 = None
    if start is not None:
        sized = {s.name: s for s in start.sizes}
        pairs = [sized.get(name, start.sizes[0]) for name in names]
        x0 = np.clip([start.u1, start.v1, start.u2, start.v2, *(v for s in pairs for v in (s.stiffness, s.d_s))],
                     [b[0] for b in bounds], [b[1] for b in bounds])
    runs = []
    for r in range(restarts):
        de = differential_evolution(mean_objective, bounds, seed=seed + r, popsize=popsize, maxiter=generations,
                                    tol=1e-10, atol=0.0, init="latinhypercube", polish=False, vectorized=True,
                                    updating="deferred", x0=x0)
        best, value = de.x, float(mean_objective(de.x[:, None])[0])
        polished = _nelder_mead(lambda z: float(mean_objective(np.asarray(z)[:, None])[0]), best, bounds,
                                60 * len(bounds))
        if polished.fun < value:
            best, value = polished.x, float(polished.fun)
        runs.append((value, r, best))
    value, _, x = min(runs, key=lambda run: (run[0], run[1]))
    per_gait = np.concatenate(shards.map("values", [(x, s) for s in shard_sizes]))
    evaluations += count
    entries = []
    for k, name in enumerate(names):
        members = index == k
        entries.append(SizeDesign(name, float(x[4 + 2 * k]), float(x[5 + 2 * k]), int(members.sum()),
                                  len({b for b, m in zip(bodies, members) if m}), float(per_gait[members].mean())))
    settings = {"method": "differential_evolution (vectorized, latinhypercube) + Nelder-Mead (exact law)",
                "restarts": restarts, "generations": generations, "popsize": popsize, "seed": seed,
                "stiffness_bounds_N_per_m": [low, high], "run_mean_objectives_W": [run[0] for run in runs],
                "objective": shards.objective.records()}
    return PopulationDesign(float(x[0]), float(x[1]), float(x[2]), float(x[3]), entries, float(per_gait.mean()),
                            float(np.mean(shards.baseline)), evaluations, _time.perf_counter() - began, settings)


def polish_design(gait, design: Design, stiffness_bounds=STIFFNESS_BOUNDS_N_PER_M, maxfev: int = 400,
                  objective=None) -> Design:
    """A local optimum of one gait's Eq. 2 (or ``objective``) near ``design`` (Nelder-Mead on the exact
    law, within the bounds).

    Parameters
    ----------
    gait : walkassist.gait.Gait
    design : walkassist.device.Design
        The start: ``u1, v1 (m), u2, v2 (m), d_s, stiffness (N/m)``.
    stiffness_bounds : (float, float)
        N/m.
    maxfev : int
        Evaluation limit.
    objective : Objective, optional
        A positive power or work of chosen joints (:class:`~walkassist.optimize.batch.BatchObjective`);
        None: paper Eq. 2.

    Returns
    -------
    Design
        The polished design; ``design`` itself when no better point is found.

    Notes
    -----
    ``min f(u1, v1, u2, v2, d_s, k)`` from the start, ``f`` paper Eq. 2 with
    ``l_s = l_initial (1 + 0.1 d_s)``. A population design worn by one person is a start for that
    person's own optimum: the polished design is at least as good for them.
    """
    low, high = (validate_scalar(f"stiffness_bounds[{i}]", b, 0.0, np.inf, " N/m") for i, b in enumerate(stiffness_bounds))
    objective = BatchObjective(gait, objective)
    bounds = [(0.0, 1.0), V_RANGE, (0.0, 1.0), V_RANGE, D_S_RANGE, (low, high)]
    x = np.clip([design.u1, design.v1, design.u2, design.v2, design.d_s, design.stiffness],
                [b[0] for b in bounds], [b[1] for b in bounds])

    def f(z):
        return float(objective.evaluate(*z)[0])

    result = _nelder_mead(f, x, bounds, maxfev)
    return Design(*map(float, result.x)) if result.fun < f(x) else design


__all__ = ["LocalShards", "MAX_SHARDS", "PopulationDesign", "SHARD_GAITS", "SizeDesign",
           "optimize_population_design", "polish_design", "shard_size", "shard_slices"]
