"""The devices in the half-cycle NLP: the device hook of :class:`~.collocation.HalfCycleProblem`.

Notes
-----
Every device enters the dynamics of a node (and of an interval midpoint) through its layout's law
(:mod:`walkassist.device.protocol`), with its numbers below the node's ``(q; v; a)`` in the
dynamics' input column and, when a device is clutched, the right leg's phase of the column
(``k / (2 N)`` at node ``k``, ``(k + 1/2) / (2 N)`` at a midpoint) below them. Without a clutched
device the column and the dynamics are those of the bands alone, operation for operation.

A clutched device locks its free length or rest angle at the phase ``phi_on`` of its leg at which
its clutch engages. The lock is a decision variable ``c`` (one per clutched device, physical units
m or rad, in the variables ``"device_locks"``) with the constraint

    c = sum_k hat(s - k) g(q_k),        s = 2 N psi,      hat(x) = max(0, 1 - |x|),

``psi`` the engagement's phase in the right leg's cycle and ``g`` the locked quantity (the band's
length, the joint angle) -- the linear interpolation between the two nodes around the engagement,
as on the gait's frames (:func:`walkassist.device.clutch.value_at_phase`). An engagement in the
second half of the cycle (``psi >= 1/2``) is the mirror device's in the first
(``s = 2 N (psi - 1/2)``, the mirror's geometry). The clutch window itself is an NLP parameter (the
device's numbers), so a prediction whose window comes from the solution's gait events re-solves
the same NLP (:mod:`walkassist.gait.problems.predict`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...device.clutch import leg_offset
from ...device.variables import as_layouts, device_share
from ...model import HumanModel

#: Name of the lock variables' block in the NLP (``Trajectory.extra``).
LOCK_VARIABLES = "device_locks"
#: Bounds of a lock, m or rad (a physical envelope; a lock never comes near them).
LOCK_BOUNDS = (-10.0, 10.0)


def element_size(layouts) -> tuple[int, bool]:
    """The devices' numbers per dynamics column and whether the column also carries the phase."""
    layouts = as_layouts(layouts)
    return sum(len(layout.parameter_names) for layout in layouts), any(layout.phased for layout in layouts)


def stacked_share(model: HumanModel, layouts, z: ca.SX, n_q: int) -> list:
    """The devices' share of ``tau`` for the stacked dynamics column ``z = (q; qd; qdd; theta[; phase])``."""
    n_theta, phased = element_size(layouts)
    theta = z[3 * n_q:3 * n_q + n_theta]
    phase = z[3 * n_q + n_theta] if phased else None
    return device_share(model, layouts, [theta[i] for i in range(n_theta)], [z[i] for i in range(n_q)],
                        [z[n_q + i] for i in range(n_q)], phase, smooth=True)


def _locked(layouts):
    """``(start of the device's numbers, layout)`` of every clutched device."""
    out, start = [], 0
    for layout in as_layouts(layouts):
        if layout.lock_index is not None:
            out.append((start, layout))
        start += len(layout.parameter_names)
    return out


def _engagement_node(numbers, layout, nodes: int):
    """``(s, first)``: the engagement's node coordinate in the half cycle and whether it lies in the
    first half of the right leg's cycle (else the mirror's geometry at ``s``), NumPy or CasADi."""
    engage = numbers[len(layout.parameter_names) - 3]
    psi = engage + leg_offset(layout.side)
    if isinstance(psi, (ca.SX, ca.MX)):
        psi = psi - ca.floor(psi)
        return 2 * nodes * psi, psi
    psi = psi % 1.0
    return 2 * nodes * psi, psi


def device_values(problem, theta: ca.SX) -> ca.SX:
    """The devices' numbers in the dynamics: the parameter ``theta`` with every clutched device's
    lock replaced by its decision variable, constrained to the locked quantity at engagement
    (module Notes); ``theta`` itself without clutched devices."""
    locked = _locked(problem.spring_bodies)
    if not locked:
        return theta
    lock = problem.add_variables(LOCK_VARIABLES, len(locked), 1.0, LOCK_BOUNDS[0], LOCK_BOUNDS[1], cols=1)
    values = [theta[i] for i in range(theta.shape[0])]
    for m, (start, layout) in enumerate(locked):
        values[start + layout.lock_index] = lock[m]
    nodes, model = problem.settings.nodes, problem.model
    columns = [[problem.q[i, k] for i in range(problem.n_q)] for k in range(problem.n_nodes)]
    for m, (start, layout) in enumerate(locked):
        numbers = values[start:start + len(layout.parameter_names)]
        s, psi = _engagement_node(numbers, layout, nodes)
        own = sum(ca.fmax(0.0, 1.0 - ca.fabs(s - k)) * layout.locked_quantity(model, numbers, columns[k])
                  for k in range(problem.n_nodes))
        mirror = layout.mirror()
        other = sum(ca.fmax(0.0, 1.0 - ca.fabs(s - nodes - k)) * mirror.locked_quantity(model, numbers, columns[k])
                    for k in range(problem.n_nodes))
        problem.add_constraint(lock[m] - ca.if_else(psi <= 0.5, own, other), 0.0, 0.0)
    return ca.vertcat(*values)


def column_phases(problem, midpoints: bool = False) -> np.ndarray:
    """The right leg's phase of each node (or interval midpoint) of ``problem``, fraction of the cycle."""
    nodes = problem.settings.nodes
    k = np.arange(nodes) + 0.5 if midpoints else np.arange(nodes + 1, dtype=float)
    return k / (2.0 * nodes)


def initial_locks(problem, trajectory, numbers) -> dict[str, np.ndarray]:
    """Initial values of the lock variables at ``trajectory`` (the interpolation of the module Notes
    on its nodes), by block name; empty without clutched devices."""
    locked = _locked(problem.spring_bodies)
    if not locked or numbers is None:
        return {}
    nodes, model = problem.settings.nodes, problem.model
    q = [np.asarray(trajectory.q)[:, i] for i in range(problem.n_q)]
    values = []
    for start, layout in locked:
        own = numbers[start:start + len(layout.parameter_names)]
        s, psi = _engagement_node(own, layout, nodes)
        geometry = layout if psi <= 0.5 else layout.mirror()
        quantity = np.broadcast_to(geometry.locked_quantity(model, own, q), (len(q[0]),))
        values.append(np.interp(s if psi <= 0.5 else s - nodes, np.arange(len(q[0])), quantity))
    return {LOCK_VARIABLES: np.array(values)[:, None]}


def numeric_share(problem, trajectory, numbers) -> np.ndarray:
    """The devices' share of the generalized forces at ``trajectory``'s nodes, (nodes, n_q), with
    the numbers ``numbers`` (their locks as given)."""
    frames = len(trajectory.q)
    phase = column_phases(problem)[:frames]
    share = device_share(problem.model, problem.spring_bodies, numbers, list(np.asarray(trajectory.q).T),
                         list(np.asarray(trajectory.qd).T), phase, smooth=True)
    return np.column_stack([np.broadcast_to(c, (frames,)) for c in share])
