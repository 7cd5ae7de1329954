"""The step-1 design landscape: the best Eq. 2 reduction for every pair of attachment regions.

Step 1 (:func:`~walkassist.optimize.optimize_placement`) searches ``(u1, v1, u2, v2, d_s)`` for
one optimum. The landscape shows what lies around it: over a grid of square cells in
``(u1, u2)``, the largest reduction that a design with its ends in the cell can reach (``u1``,
``u2`` anywhere in the cell, any offsets ``v1, v2`` and free length ``d_s``), at the same fixed
stiffness. It tells whether the optimum is a sharp peak or one of several near-equal designs,
and which body pairs are worth a spring at all. The best cell holds the best design found.

Method
------
``resolution`` cells per axis over ``[0, 1]``; with a resolution divisible by 5 the band
boundaries 0.2, 0.4, 0.6, 0.8 are cell edges, so every cell lies on one body per end, and a
cell's upper edge at a boundary means the distal band's end (the heel at u -> 0.2, the hip on
the thigh at u -> 0.6), kept just inside it (:func:`~walkassist.optimize.cells.band_cells`).
Swapping the two ends gives the same spring, so only cells with ``u1 < u2`` are computed (the
others are NaN). Cells with both ends on one body exert no generalized force: reduction 0,
design NaN, no evaluation. Every other cell is minimized by
:func:`~walkassist.optimize.cells.minimize_in_cells` (coarse grid at its corners and centre,
then a compass search in the cell; its notes give the reasons), band pair by band pair
(:func:`~walkassist.optimize.cells.minimize_pair_cells`): the same code, the same cells and the
same calls as the exhaustive stage of step 1 (:func:`~walkassist.optimize.optimize_placement`) at
the same resolution, so that at step 1's resolution (the default, 20) the landscape *is* step 1's
coarse stage and :func:`landscape_of_placement` reads it off a step-1 result without one more
evaluation (the study does so). Evaluated at cell centres only, the best cell missed the step-1
optimum by up to 0.5 percentage points at resolution 50, which is why ``u`` is optimized within
the cell.

Measured 2026-12-17 (resolution 40, 5 kN/m, one thread, ``benchmarks/bench_landscape.py``;
details in ``docs/device.md``): about 1.1 million evaluations, 4-7 CPU s on the 2-core
development machine while other jobs ran. Against a brute force of 21 cells per gait the mean
miss of a cell's maximum is 0.003-0.06 pp; the six misses above 0.1 pp looked at (up to 0.7 pp)
are all long springs (foot to thigh, pelvis or trunk; shank to pelvis) whose best reduction is
below 2 %.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..device.design_space import BANDS
from ..core.checks import validate_scalar
from ..errors import InputError
from ..gait import Gait
from .batch import BatchObjective, one_blas_thread
from .cells import DEFAULT_D_S_POINTS, DEFAULT_TOLERANCE, DEFAULT_V_POINTS, minimize_pair_cells
from .placement import BAND_PAIRS, DEFAULT_STIFFNESS_N_PER_M, PlacementResult
from .placement import DEFAULT_RESOLUTION as PLACEMENT_RESOLUTION

#: Default cells per u axis: step 1's (a step of 0.05 in u, 4 cells per band), so that the default
#: landscape is step 1's coarse stage (:func:`landscape_of_placement`).
DEFAULT_RESOLUTION = PLACEMENT_RESOLUTION


@dataclass
class PlacementLandscape:
    """The best Eq. 2 reduction per ``(u1, u2)`` cell at a fixed stiffness (module Notes).

    Arrays of shape ``(resolution, resolution)`` are indexed ``[i, j]`` for the cell with ``u1``
    in ``[edges[i], edges[i + 1]]`` and ``u2`` in ``[edges[j], edges[j + 1]]``; entries with
    ``i >= j`` are NaN (the same springs as ``[j, i]``).

    Attributes
    ----------
    edges : ndarray, shape (resolution + 1,)
        Cell edges in u, from 0 to 1.
    reduction_pct : ndarray
        Best reduction of Eq. 2 in the cell, % of the value without the device.
    objective_W : ndarray
        Eq. 2 with that design, W.
    u1, u2 : ndarray
        Where the cell's best design has its ends (NaN where both ends lie on one body).
    v1, v2 : ndarray
        Its offsets, m (NaN where both ends lie on one body).
    d_s : ndarray
        Its free-length variable, ``l_s = l_initial (1 + 0.1 d_s)`` (NaN where both ends lie on one body).
    stiffness : float
        N/m.
    speed : float
        Gait speed, m/s.
    mass : float
        Body mass, kg.
    objective_baseline_W : float
        Eq. 2 without the device, W.
    evaluations : int
        Designs evaluated.
    wall_time_s : float
    settings : dict
        ``resolution``, ``v_points``, ``d_s_points``, ``tolerance``.
    """

    edges: np.ndarray
    reduction_pct: np.ndarray
    objective_W: np.ndarray
    u1: np.ndarray
    v1: np.ndarray
    u2: np.ndarray
    v2: np.ndarray
    d_s: np.ndarray
    stiffness: float
    speed: float
    mass: float
    objective_baseline_W: float
    evaluations: int
    wall_time_s: float
    settings: dict = field(default_factory=dict)

    @property
    def resolution(self) -> int:
        return len(self.edges) - 1

    @property
    def best(self) -> dict:
        """The best design of all cells: ``u1 < u2``, ``v1, v2`` (m), ``d_s``, ``objective_W`` (W),
        ``reduction_pct`` (%)."""
        cell = np.unravel_index(int(np.nanargmax(self.reduction_pct)), self.reduction_pct.shape)
        return {name: float(getattr(self, name)[cell]) for name in _DESIGN_ARRAYS}

    def as_dict(self) -> dict:
        """JSON-ready record: the cell edges, the grids (rows ``u1``, columns ``u2``, NaN as null) and
        the best design; SI units in the key names."""
        def grid(values):
            return [[None if np.isnan(x) else float(x) for x in row] for row in values]

        best = self.best
        return {"stiffness_N_per_m": self.stiffness, "speed_m_s": self.speed, "mass_kg": self.mass,
                "objective_baseline_W": self.objective_baseline_W, "edges": self.edges.tolist(),
                **{_JSON_KEYS[name]: grid(getattr(self, name)) for name in _DESIGN_ARRAYS},
                "best": {_JSON_KEYS[name]: best[name] for name in _DESIGN_ARRAYS},
                "evaluations": self.evaluations, "wall_time_s": self.wall_time_s, "settings": self.settings}


#: Per-cell arrays of a landscape, and their keys in ``as_dict`` (units in the names).
_DESIGN_ARRAYS = ("u1", "v1", "u2", "v2", "d_s", "objective_W", "reduction_pct")
_JSON_KEYS = {"u1": "u1", "v1": "v1_m", "u2": "u2", "v2": "v2_m", "d_s": "d_s", "objective_W": "objective_W",
              "reduction_pct": "reduction_pct"}


def _count(name: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise InputError(name, value, f"an integer >= {low}")
    return int(value)


@one_blas_thread
def placement_landscape(gait, stiffness: float = DEFAULT_STIFFNESS_N_PER_M, *,
                        resolution: int = DEFAULT_RESOLUTION, v_points: int = DEFAULT_V_POINTS,
                        d_s_points: int = DEFAULT_D_S_POINTS, tolerance: float = DEFAULT_TOLERANCE
                        ) -> PlacementLandscape:
    """Best Eq. 2 reduction of the designs with their ends in each ``(u1, u2)`` cell (module Notes).

    Parameters
    ----------
    gait : walkassist.gait.Gait
    stiffness : float
        Fixed spring stiffness, N/m (>= 0), as in step 1.
    resolution : int
        Cells per u axis, a multiple of 5 (so that the band boundaries are cell edges), >= 5.
    v_points : int
        Coarse-grid values per offset over [-0.05, 0.05] m (>= 2).
    d_s_points : int
        Coarse-grid values of ``d_s`` over [-1, 1] (>= 2).
    tolerance : float
        Stopping step of the compass search on the normalized box, in [1e-9, 0.5].

    Returns
    -------
    PlacementLandscape

    Notes
    -----
    Per cell ``C_ij = [e_i, e_(i+1)] x [e_j, e_(j+1)]`` (``e`` the cell edges, ``i < j``),

        f*_ij = min_{(u1, u2) in C_ij, |v1|, |v2| <= 0.05 m, |d_s| <= 1} f(u1, v1, u2, v2, d_s),
        reduction_ij = 100 (1 - f*_ij / f_0) %,

    with ``f`` the exact Eq. 2 with the device (``l_s = l_initial (1 + 0.1 d_s)`` per leg,
    ``F = k max(0, l - l_s)``) and ``f_0`` Eq. 2 without it, both in W.
    """
    if not isinstance(gait, Gait):
        raise InputError("gait", type(gait).__name__, "a walkassist.gait.Gait")
    stiffness = validate_scalar("stiffness", stiffness, 0.0, np.inf, " N/m")
    resolution = _count("resolution", resolution, 5)
    if resolution % len(BANDS):
        raise InputError("resolution", resolution, "a multiple of 5 (band boundaries on cell edges)")
    v_points = _count("v_points", v_points, 2)
    d_s_points = _count("d_s_points", d_s_points, 2)
    tolerance = validate_scalar("tolerance", tolerance, 1e-9, 0.5)
    start = _time.perf_counter()
    objective = BatchObjective(gait)
    cells = [minimize_pair_cells(objective, stiffness, pair, resolution // len(BANDS), v_points=v_points,
                                 d_s_points=d_s_points, tolerance=tolerance) for pair in BAND_PAIRS]
    settings = {"method": _METHOD, "resolution": resolution, "v_points": v_points, "d_s_points": d_s_points,
                "tolerance": tolerance}
    return _landscape(cells, resolution, objective.baseline, stiffness, gait, objective.evaluations,
                      _time.perf_counter() - start, settings)


def landscape_of_placement(result: PlacementResult) -> PlacementLandscape:
    """The design landscape of step 1's own coarse stage: every cell of ``result`` (made by
    :func:`~walkassist.optimize.optimize_placement` in this process) with its minimum, no evaluation.

    Equal, value for value, to ``placement_landscape(result.gait, result.stiffness,
    resolution=result.settings["resolution"])`` (the same cells, minimized by the same calls).

    Raises
    ------
    InputError
        If ``result`` holds no coarse stage of every band pair (read from a file, or searched with
        ``fixed`` variables, ``bands`` or another objective than Eq. 2).
    """
    settings = result.settings
    pairs = [tuple(cells.bands) for cells in result.cells]
    if pairs != list(BAND_PAIRS) or settings.get("fixed") or "objective" in settings:
        raise InputError("result", "a step-1 result without the coarse stage of every band pair",
                         "the result of optimize_placement over the whole design space with Eq. 2, in this process")
    start = _time.perf_counter()
    baseline = BatchObjective(result.gait).baseline  # as placement_landscape's (gait.objective sums in another order)
    landscape_settings = {"method": _METHOD + "; the cells of step 1's coarse stage",
                          **{name: settings[name] for name in ("resolution", "v_points", "d_s_points", "tolerance")}}
    return _landscape(result.cells, settings["resolution"], baseline, result.stiffness, result.gait,
                      sum(cells.minima.evaluations for cells in result.cells), _time.perf_counter() - start,
                      landscape_settings)


_METHOD = "coarse grid at the cell corners and centre + batched compass search in the cell (exact law)"


def _landscape(cells, resolution: int, baseline: float, stiffness: float, gait, evaluations: int, wall: float,
               settings: dict) -> PlacementLandscape:
    """The landscape of the band pairs' cell minima ``cells`` (:class:`~.cells.PairCells`, ``b1 < b2``)."""
    per_band = resolution // len(BANDS)
    edges = np.linspace(0.0, 1.0, resolution + 1)
    objective_w = np.full((resolution, resolution), np.nan)
    objective_w[np.triu_indices(resolution, 1)] = baseline  # one body: no force, Eq. 2 unchanged
    per_cell = [np.full((resolution, resolution), np.nan) for _ in range(5)]
    for pair in cells:
        offset1, offset2 = (band * per_band for band in pair.bands)
        rows, cols = (offset + index.ravel() for offset, index in
                      zip((offset1, offset2), np.meshgrid(np.arange(per_band), np.arange(per_band), indexing="ij")))
        objective_w[rows, cols] = pair.minima.objective_W
        for grid, values in zip(per_cell, pair.minima.x.T):
            grid[rows, cols] = values
    u1, v1, u2, v2, d_s = per_cell
    return PlacementLandscape(edges, 100.0 * (1.0 - objective_w / baseline), objective_w, u1, v1, u2, v2,
                              d_s, stiffness, float(gait.speed), float(gait.model.mass), baseline,
                              evaluations, wall, settings)


def landscape_from_dict(record: dict) -> PlacementLandscape:
    """The landscape of its :meth:`PlacementLandscape.as_dict` record (``landscape.json``; null as NaN)."""
    def grid(values):
        return np.array([[np.nan if x is None else x for x in row] for row in values], dtype=float)

    arrays = {name: grid(record[_JSON_KEYS[name]]) for name in _DESIGN_ARRAYS}
    return PlacementLandscape(np.array(record["edges"], dtype=float), arrays["reduction_pct"], arrays["objective_W"],
                              arrays["u1"], arrays["v1"], arrays["u2"], arrays["v2"], arrays["d_s"],
                              record["stiffness_N_per_m"], record["speed_m_s"], record["mass_kg"],
                              record["objective_baseline_W"], record["evaluations"], record["wall_time_s"],
                              dict(record["settings"]))


__all__ = ["DEFAULT_D_S_POINTS", "DEFAULT_RESOLUTION", "DEFAULT_TOLERANCE", "DEFAULT_V_POINTS",
           "PlacementLandscape", "landscape_from_dict", "landscape_of_placement", "placement_landscape"]
