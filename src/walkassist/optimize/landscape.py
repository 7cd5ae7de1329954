"""The step-1 design landscape: the best Eq. 2 reduction for every pair of attachment regions.

Step 1 (:func:`~walkassist.optimize.optimize_placement`) searches ``(u1, v1, u2, v2, d_s)`` for
one optimum. The landscape shows what lies around it: over a grid of square cells in
``(u1, u2)``, the largest reduction that a design with its ends in the cell can reach (``u1``,
``u2`` anywhere in the cell, any offsets ``v1, v2`` and free length ``d_s``), at the same fixed
stiffness. It tells whether the optimum is a sharp peak or one of several near-equal designs,
and which body pairs are worth a spring at all. The best cell holds the best design found.

Method
------
* **Cells.** ``resolution`` cells per axis over ``[0, 1]``; with a resolution divisible by 5
  the band boundaries 0.2, 0.4, 0.6, 0.8 are cell edges, so every cell lies on one body per end,
  and a cell's upper edge at a boundary means the distal band's end (the heel at u -> 0.2, the
  hip on the thigh at u -> 0.6), kept 1e-9 inside it. Optima often sit on these edges (a
  joint centre or the heel, v on its bound), which is why ``u`` is optimized within the cell:
  evaluated at cell centres only, the best cell missed the step-1 optimum by up to 0.5
  percentage points at resolution 50. Swapping the two ends gives the same spring (same
  length, force pair and ``l_initial``), so ``f(u1, v1, u2, v2) = f(u2, v2, u1, v1)`` and only
  cells with ``u1 < u2`` are computed (the others are NaN). Cells with both ends on one body
  exert no generalized force: reduction 0, design NaN, no evaluation.
* **Coarse grid.** Per cell, at its four corners and its centre, ``v1, v2`` on ``v_points``
  values over [-0.05, 0.05] m and ``d_s`` on ``d_s_points`` values over [-1, 1]; a corner shared
  by neighbouring cells is evaluated once, and everything goes through one batched call of
  :class:`~walkassist.optimize.BatchObjective` (exact spring law). ``d_s`` needs the finer grid:
  for long springs only a narrow window of free lengths (0.1 wide in ``d_s``, measured) is taut
  at the right time, and the window moves with ``u``, so a cell whose optimum lies in a corner
  is found from that corner, not from the centre (measured: misses of 0.8-1.1 percentage
  points on foot - pelvis cells from the centre alone); a peak that is sharp in ``v`` (a spring
  passing just by a joint centre) is sometimes found only from the centre.
* **Refinement.** From each cell's best grid point, a compass search over
  ``(u1, u2, v1, v2, d_s)`` normalized to the cell and the bounds, all cells at once: each
  iteration evaluates the ten points ``x +- s h_k e_k`` of every cell still running in one batch
  (``h`` half the cell for ``u``, half the grid spacing for ``v`` and ``d_s``; clipped to the
  box), moves to the best if it is lower (and doubles ``s`` up to 1), else halves ``s``; a cell
  stops when ``s h_v`` falls below ``tolerance`` (normalized; 1e-3 is 0.1 mm in ``v``).

Measured 2026-12-17 (resolution 40, 5 kN/m, one thread, ``benchmarks/bench_landscape.py``;
details in ``docs/device.md``): about 1.1 million evaluations, 4-7 CPU s on the 2-core
development machine while other jobs ran. The best design equals step 1's optimum within
0.01 percentage points on the predicted 0.9 and 1.3 m/s gaits and on two synthetic ones, and
beats four restarts of step 1 by 2.3 and 0.7 pp on two others. Against a brute force of 21
cells per gait the mean miss of a cell's maximum is 0.003-0.06 pp; the six misses above 0.1 pp
looked at (up to 0.7 pp) are all long springs (foot to thigh, pelvis or trunk; shank to pelvis)
whose best reduction is below 2 %.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..device.design import D_S_RANGE
from ..device.design_space import BANDS, V_RANGE, band_of, validate_scalar
from ..errors import InputError
from ..gait import Gait
from .batch import BatchObjective
from .placement import DEFAULT_STIFFNESS_N_PER_M

#: Default cells per u axis (a step of 0.025 in u, 8 cells per band).
DEFAULT_RESOLUTION = 40
#: Default coarse-grid values per offset v and for d_s (measured, module Notes).
DEFAULT_V_POINTS = 5
DEFAULT_D_S_POINTS = 25
#: Default stopping step of the compass search, normalized (1e-3 = 0.1 mm in v, 0.002 in d_s).
DEFAULT_TOLERANCE = 1e-3
#: Designs whose ``u`` ends a cell at a band boundary stay this far inside their band (u).
_INSIDE_BAND = 1e-9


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
    per_band = resolution // len(BANDS)
    v_points = _count("v_points", v_points, 2)
    d_s_points = _count("d_s_points", d_s_points, 2)
    tolerance = validate_scalar("tolerance", tolerance, 1e-9, 0.5)
    start = _time.perf_counter()
    objective = BatchObjective(gait)
    edges = np.linspace(0.0, 1.0, resolution + 1)
    rows, cols = np.triu_indices(resolution, 1)
    centres = 0.5 * (edges[:-1] + edges[1:])
    acting = band_of(centres[rows]) != band_of(centres[cols])
    rows, cols = rows[acting], cols[acting]
    # cell c spans low[c] + [0, 1] x width[c] in (u1, u2); an upper edge on a band boundary is the
    # distal band's end, kept just inside that band
    top = edges[1:] - _INSIDE_BAND * np.isin(np.arange(1, resolution + 1), np.arange(1, len(BANDS)) * per_band)
    low = np.column_stack([edges[rows], edges[cols]])
    width = np.column_stack([top[rows], top[cols]]) - low
    box_low = np.array([V_RANGE[0], V_RANGE[0], D_S_RANGE[0]])
    box_size = np.array([V_RANGE[1], V_RANGE[1], D_S_RANGE[1]]) - box_low

    def objective_at(u1, u2, z_box: np.ndarray) -> np.ndarray:
        """Eq. 2 (W) at ``u1, u2`` and normalized ``(v1, v2, d_s)`` points ``z_box`` (n, 3)."""
        v1, v2, d_s = (box_low + z_box * box_size).T
        return objective.evaluate(u1, v1, u2, v2, d_s, stiffness)

    def design(cells: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, ...]:
        """``u1, u2, v1 (m), v2 (m), d_s`` of normalized points ``z`` (n, 5) in cells ``cells`` (n,)."""
        u1, u2 = (low[cells] + z[:, :2] * width[cells]).T
        v1, v2, d_s = (box_low + z[:, 2:] * box_size).T
        return u1, u2, v1, v2, d_s

    def values(cells: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Eq. 2 (W) at normalized points ``z`` (n, 5) in cells ``cells`` (n,)."""
        u1, u2, _, _, _ = design(cells, z)
        return objective_at(u1, u2, z[:, 2:])

    # coarse grid of (v1, v2, d_s) at the four corners (each evaluated once) and the centre of every cell
    axes = [np.linspace(0.0, 1.0, n) for n in (v_points, v_points, d_s_points)]
    box_grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    n_cells, n_grid = len(rows), len(box_grid)
    positions = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [0.5, 0.5]])
    position_u = low[:, None, :] + positions[None] * width[:, None, :]  # (cells, 5, 2)
    nodes, node_of = np.unique(position_u[:, :4].reshape(-1, 2), axis=0, return_inverse=True)
    points = np.concatenate([nodes, position_u[:, 4]])
    point_f = objective_at(np.repeat(points[:, 0], n_grid), np.repeat(points[:, 1], n_grid),
                       np.tile(box_grid, (len(points), 1))).reshape(len(points), n_grid)
    at_position = point_f[np.column_stack([node_of.reshape(n_cells, 4), len(nodes) + np.arange(n_cells)])]
    best = np.argmin(at_position.reshape(n_cells, -1), axis=1)
    position, point = np.divmod(best, n_grid)
    z = np.column_stack([positions[position], box_grid[point]])
    f = at_position.reshape(n_cells, -1)[np.arange(n_cells), best]
    half_step = np.concatenate([[0.5, 0.5], 0.5 / (np.array([v_points, v_points, d_s_points]) - 1.0)])
    directions = np.vstack([np.eye(5), -np.eye(5)])
    scale = np.ones(n_cells)
    while True:
        running = np.flatnonzero(scale * half_step[2] >= tolerance)
        if not running.size:
            break
        trial = np.clip(z[running, None, :] + (scale[running, None] * half_step)[:, None, :] * directions, 0.0, 1.0)
        trial_f = values(np.repeat(running, len(directions)), trial.reshape(-1, 5)).reshape(len(running), -1)
        k = np.argmin(trial_f, axis=1)
        lowest = trial_f[np.arange(len(running)), k]
        moved = lowest < f[running]
        z[running[moved]] = trial[moved, k[moved]]
        f[running[moved]] = lowest[moved]
        scale[running[moved]] = np.minimum(2.0 * scale[running[moved]], 1.0)
        scale[running[~moved]] *= 0.5

    objective_w = np.full((resolution, resolution), np.nan)
    objective_w[np.triu_indices(resolution, 1)] = objective.baseline  # one body: no force, Eq. 2 unchanged
    objective_w[rows, cols] = f
    per_cell = []
    for cell_values in design(np.arange(n_cells), z):
        on_grid = np.full((resolution, resolution), np.nan)
        on_grid[rows, cols] = cell_values
        per_cell.append(on_grid)
    u1, u2, v1, v2, d_s = per_cell
    settings = {"method": "coarse grid at the cell corners and centre + batched compass search in the cell "
                          "(exact law)",
                "resolution": resolution, "v_points": v_points, "d_s_points": d_s_points, "tolerance": tolerance}
    return PlacementLandscape(edges, 100.0 * (1.0 - objective_w / objective.baseline), objective_w, u1, v1, u2, v2,
                              d_s, stiffness, float(gait.speed), float(gait.model.mass), objective.baseline,
                              objective.evaluations, _time.perf_counter() - start, settings)


__all__ = ["DEFAULT_D_S_POINTS", "DEFAULT_RESOLUTION", "DEFAULT_TOLERANCE", "DEFAULT_V_POINTS",
           "PlacementLandscape", "placement_landscape"]
