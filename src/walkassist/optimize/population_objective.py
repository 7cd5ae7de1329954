"""Paper Eq. 2 (or another positive-power objective) of many designs on many gaits at once: the population
designs' objective, vectorized over gaits.

:class:`~walkassist.optimize.batch.BatchObjective` evaluates many designs on one gait; a
population design is evaluated on every gait of a population, and calling it gait by gait costs
Python overhead per gait and per group of designs that share a pair of bodies (measured:
most of the population search's time). :class:`PopulationObjective` stacks the per-gait,
per-frame coefficients of a set of gaits (a *shard*) into arrays with a gait axis, so one call
evaluates N designs on G gaits with a few batched array operations per body pair. A design's
attachment points are u-v coordinates, so the body pair of a design (its u bands) is the same on
every gait; only the body-frame points scale with each body.

A shard holds arrays only (no gait or model objects), so it pickles small and can live on a
Dask worker (:mod:`walkassist.study.population`): the population search then sends designs to
the shards and adds their totals in shard order, which gives the same sums whatever the
number of workers.

Notes
-----
For gait ``g`` and design ``n`` with points ``p1 = a_b1 + s1 (e_b1 - a_b1) + v1 n_b1`` (the
band's landmarks ``a``, ``e`` and normal ``n`` of body ``g``, :class:`~walkassist.device.
design_space.DesignSpace`) and features ``X = (1, p1x, p1y, p2x, p2y, p1.p2, p1 x p2)``, the
spring vector and the joint power terms over all frames are ``X_gn B_g`` with ``B_g`` the
gait's basis of the body pair (:meth:`BatchObjective._basis`): a batched matrix product over
gaits. Then per leg ``l = |d|``, ``l_s = l_initial (1 + 0.1 d_s)``, ``F / l = k max(0, l - l_s) / l``,
``P_j = tau_j qd_j + (F / l) c_j qd_j m_j`` and ``f = sum_j (1/T) integral max(0, P_j) dt``
(exact piecewise-linear integral), as in :mod:`walkassist.optimize.batch`.

Another design objective than Eq. 2 (:mod:`walkassist.device.objective`: positive power or work of
chosen joints, weighted) weights the joints' terms per gait, ``f = f_0 + sum_j W_gj (f_j - f_j,0)``
with ``W_gj = f_0 c_gj`` (``c_gj`` of :meth:`~walkassist.device.objective.Objective.joint_weights`
on gait ``g``'s unassisted per-joint terms ``f_j,0``, ``f_0`` its unassisted Eq. 2): each gait's
value is ``J_g f_0`` in W, as :class:`~walkassist.optimize.batch.BatchObjective` gives it, so
``1 - f / f_0`` stays gait ``g``'s reduction of its objective.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from ..device.design import D_S_RANGE, FREE_LENGTH_SCALE
from ..device.design_space import BAND_WIDTH, BANDS, band_of, check_uv
from ..errors import InputError
from .batch import BatchObjective

#: Gaits x designs per block of the batched products (keeps a block's arrays in cache, as in batch.py).
_BLOCK = 512


def _nelder_mead(f, x, bounds, maxfev: int):
    """scipy's bounded Nelder-Mead from ``x`` with the tolerances of every polish of a design."""
    return minimize(f, x, method="Nelder-Mead", bounds=bounds, options={"xatol": 1e-7, "fatol": 1e-9, "maxfev": maxfev})


def _positive_part_mean_rows(time: np.ndarray, weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``(1/T_g) integral max(0, v) dt`` for piecewise-linear ``v`` of shape (G, N, frames), per gait's time grid.

    ``time``, ``weights`` (G, frames) in s. Same rule as :func:`walkassist.optimize.batch.positive_part_mean`:
    trapezoid of ``max(0, v)``, and the exact triangle on the intervals where ``v`` changes sign.
    """
    total = np.einsum("gnf,gf->gn", np.maximum(values, 0.0), weights)
    sign = values > 0.0
    g, n, k = np.nonzero(sign[..., 1:] != sign[..., :-1])
    if g.size:
        a = values[g, n, k]
        b = values[g, n, k + 1]
        m = np.maximum(a, b)
        dt = time[g, k + 1] - time[g, k]
        np.add.at(total, (g, n), 0.5 * dt * m * (m / np.abs(b - a) - 1.0))
    return total / (time[:, -1] - time[:, 0])[:, None]


class PopulationObjective:
    """Paper Eq. 2 (or ``objective``) of N designs on each of G gaits, vectorized over gaits (module Notes).

    Parameters
    ----------
    gaits : sequence of walkassist.gait.Gait
        The shard's gaits; every one needs the same number of frames and the same joints.
    objective : walkassist.device.objective.Objective, optional
        A positive-power or -work objective of chosen joints (or its records); None: paper Eq. 2.
        Every value is then ``J f_0`` in W on each gait (module Notes).

    Attributes
    ----------
    baseline : ndarray (G,)
        Eq. 2 of each gait without a device, W (every objective's value without a device).
    evaluations : int
        Designs evaluated on gaits so far (one design on one gait counts one).

    Raises
    ------
    InputError
        No gaits, or gaits with different numbers of frames or joints; an objective that is not a
        positive power or work (naming ``objective``).
    """

    def __init__(self, gaits, objective=None):
        gaits = list(gaits)
        if not gaits:
            raise InputError("gaits", gaits, "at least one Gait")
        per_gait = [BatchObjective(g, objective) for g in gaits]
        first = per_gait[0]
        frames = {len(o.time) for o in per_gait}
        if len(frames) != 1:
            raise InputError("gaits", sorted(frames), "gaits with one number of frames (one shard per mesh)")
        if any(not np.array_equal(o.joint_column, first.joint_column) for o in per_gait):
            raise InputError("gaits", "different joints", "gaits of models with the same joints")
        self.size = len(gaits)
        self.time = np.array([o.time for o in per_gait])
        self.weights = np.array([o.weights for o in per_gait])
        self.baseline_per_joint = np.array([o.baseline_per_joint for o in per_gait])
        self.baseline = self.baseline_per_joint.sum(axis=1)
        # the objective's joint weights per gait (G, joints), W per W of each joint's term; None for Eq. 2
        self.objective = first.objective
        self.joint_weights = None if first.joint_weights is None else np.array([o.joint_weights for o in per_gait])
        self.start = np.array([o.space.start for o in per_gait])
        self.span = np.array([o.space.end - o.space.start for o in per_gait])
        self.normal = np.array([o.space.normal for o in per_gait])
        self.contact_index = np.array([[o.contact[leg][0] for leg in range(2)] for o in per_gait])
        self.contact_alpha = np.array([[o.contact[leg][1] for leg in range(2)] for o in per_gait])
        self.joint_column = first.joint_column
        self.base_power = np.array([o.base_power for o in per_gait])
        # every body pair's basis (G, 7, legs * (2 + joints) * frames): computed once per shard
        self.bases = {}
        for lo in range(len(BANDS)):
            for hi in range(lo + 1, len(BANDS)):
                self.bases[(lo, hi)] = np.array([o._basis(lo, hi)[0] for o in per_gait])
        self.evaluations = 0

    def evaluate(self, u1, v1, u2, v2, d_s, stiffness, rows=None) -> np.ndarray:
        """The objective (Eq. 2 by default) of N designs on the shard's gaits.

        Parameters
        ----------
        u1, v1, u2, v2 : array_like (N,)
            Design-space coordinates of the two ends, the same on every gait (``v`` in m).
        d_s, stiffness : array_like, broadcastable to (G_rows, N)
            Free-length variable in [-1, 1] (``l_s = l_initial (1 + 0.1 d_s)`` per leg) and N/m,
            per gait and design.
        rows : array_like of int, optional
            The gaits (indices into the shard) to evaluate; default all.

        Returns
        -------
        ndarray (G_rows, N)
            W.
        """
        every = rows is None
        rows = np.arange(self.size) if every else np.asarray(rows, dtype=int)
        u1, v1, u2, v2 = (np.atleast_1d(np.asarray(a, dtype=float)).ravel() for a in (u1, v1, u2, v2))
        u1, v1 = check_uv(u1, v1, "u1", "v1")
        u2, v2 = check_uv(u2, v2, "u2", "v2")
        n = len(u1)
        d_s = np.broadcast_to(np.asarray(d_s, dtype=float), (len(rows), n))
        k = np.broadcast_to(np.asarray(stiffness, dtype=float), (len(rows), n))
        for name, values, low, high in (("d_s", d_s, *D_S_RANGE), ("stiffness", k, 0.0, np.inf)):
            bad = ~(np.isfinite(values) & (values >= low) & (values <= high))
            if np.any(bad):
                raise InputError(name, float(values[bad][0]), f"finite numbers in [{low}, {high}]")
        self.evaluations += len(rows) * n
        out = np.broadcast_to(self.baseline[rows, None], (len(rows), n)).copy()
        (b1, p1), (b2, p2) = self._points(u1, v1, rows), self._points(u2, v2, rows)  # (N,), (G_rows, N, 2)
        swap = b1 > b2
        lo, hi = np.where(swap, b2, b1), np.where(swap, b1, b2)
        plo = np.where(swap[None, :, None], p2, p1)
        phi = np.where(swap[None, :, None], p1, p2)
        code = lo * len(BANDS) + hi
        order = np.argsort(code, kind="stable")
        for group in np.split(order, np.flatnonzero(np.diff(code[order])) + 1):
            a, b = int(lo[group[0]]), int(hi[group[0]])
            if a == b:
                continue  # both ends on one body: no generalized force
            step = max(1, _BLOCK // len(group))
            for g0 in range(0, len(rows), step):
                sel = slice(g0, g0 + step)
                # all gaits: slices, so the shard's arrays are viewed, not copied
                index = sel if every else rows[sel]
                out[sel, group] = self._group(a, b, index, plo[sel][:, group], phi[sel][:, group],
                                              d_s[sel][:, group], k[sel][:, group])
        return out

    def total(self, x, sizes) -> np.ndarray:
        """Sum of the objective over the shard's gaits of N population designs, W.

        Parameters
        ----------
        x : ndarray (4 + 2K, N)
            ``(u1, v1, u2, v2, k_1, d_1, ..., k_K, d_K)`` per design (``v`` in m, ``k`` in N/m).
        sizes : ndarray of int (G,)
            Size of each of the shard's gaits, ``0 <= sizes[g] < K``.

        Returns
        -------
        ndarray (N,)
        """
        return self.values(x, sizes).sum(axis=0)

    def values(self, x, sizes) -> np.ndarray:
        """The objective of each gait with its size's stiffness and ``d_s`` (the terms of :meth:`total`), W.

        Returns (G, N), or (G,) for a 1-D ``x`` (one design).
        """
        x = np.asarray(x, dtype=float)
        flat = x.ndim == 1
        x = x[:, None] if flat else x
        sizes = np.asarray(sizes, dtype=int)
        out = self.evaluate(x[0], x[1], x[2], x[3], x[5::2][sizes], x[4::2][sizes])
        return out[:, 0] if flat else out

    def polish(self, starts, bounds, maxfev: int) -> np.ndarray:
        """Each gait's own local optimum from each start: Nelder-Mead on that gait's objective.

        Parameters
        ----------
        starts : ndarray (G, S, 6)
            Per gait, S designs ``(u1, v1, u2, v2, d_s, k)`` (m for ``v``, N/m for ``k``).
        bounds : sequence of 6 (low, high)
        maxfev : int
            Evaluations per polish.

        Returns
        -------
        ndarray (G, S)
            The objective of the polished designs, W (never above the start's).
        """
        starts = np.asarray(starts, dtype=float)
        best = np.empty(starts.shape[:2])
        for g in range(self.size):
            def f(z, g=g):
                return float(self.evaluate(z[0], z[1], z[2], z[3], z[4], z[5], rows=[g])[0, 0])

            for s, x in enumerate(starts[g]):
                x = np.clip(x, [b[0] for b in bounds], [b[1] for b in bounds])
                best[g, s] = min(f(x), float(_nelder_mead(f, x, bounds, maxfev).fun))
        return best

    def _points(self, u, v, rows):
        """Band (N,) and body-frame point (G_rows, N, 2) of each design end on each gait's body, m."""
        band = band_of(u)
        s = (u - band * BAND_WIDTH) / BAND_WIDTH
        point = (self.start[rows][:, band] + s[None, :, None] * self.span[rows][:, band]
                 + v[None, :, None] * self.normal[rows][:, band])
        return band, point

    def _group(self, lo, hi, rows, p1, p2, d_s, k):
        """The objective of designs on the body pair ``(lo, hi)``: points (G, M, 2), d_s and k (G, M) -> (G, M), W.

        ``rows`` (a slice or G indices) selects the gaits.
        """
        joints = range(lo, hi)
        n_gaits, frames = p1.shape[0], self.time.shape[1]
        feats = np.concatenate([np.ones(p1.shape[:2] + (1,)), p1, p2, np.einsum("gmi,gmi->gm", p1, p2)[..., None],
                                (p1[..., 0] * p2[..., 1] - p1[..., 1] * p2[..., 0])[..., None]], axis=2)
        prod = np.matmul(feats, self.bases[(lo, hi)][rows]).reshape(n_gaits, p1.shape[1], 2, 2 + len(joints), frames)
        ar = np.arange(n_gaits)[:, None]
        new_power = {}
        for leg in range(2):
            length = np.hypot(prod[:, :, leg, 0], prod[:, :, leg, 1])
            i = self.contact_index[rows, leg][:, None]
            alpha = self.contact_alpha[rows, leg][:, None]
            cols = np.arange(p1.shape[1])[None, :]
            rest = ((1.0 - alpha) * length[ar, cols, i] + alpha * length[ar, cols, i + 1]) \
                * (1.0 + FREE_LENGTH_SCALE * d_s)
            force_per_length = np.maximum(length - rest[..., None], 0.0) * k[..., None] / length
            for n_j, j in enumerate(joints):
                col = self.joint_column[leg, j]
                term = prod[:, :, leg, 2 + n_j] * force_per_length
                if col in new_power:
                    new_power[col] += term
                else:
                    new_power[col] = term + self.base_power[rows, leg, j][:, None, :]
        out = self.baseline[rows, None].repeat(p1.shape[1], axis=1)
        for col, power in new_power.items():
            change = _positive_part_mean_rows(self.time[rows], self.weights[rows], power) \
                - self.baseline_per_joint[rows, col][:, None]
            out += change if self.joint_weights is None else self.joint_weights[rows, col][:, None] * change
        return out


__all__ = ["PopulationObjective"]
