"""Muscle actuation of a gait NLP: nine muscle-tendon units per leg at hip, knee and ankle.

The body's muscles are :class:`walkassist.model.muscles.MuscleActuation` (De Groote et al. 2016
with compliant tendons, polynomial geometry, passive joint moments, metabolic power); this module
transcribes them on a :class:`~.collocation.HalfCycleProblem`.

Notes
-----
Variables at every node ``k = 0..N`` (one row per unit, in ``muscle_names`` order; scaled by
the model's ``bounds``): activation ``a``, normalized tendon force ``f``, its rate ``df/dt``
(scale 100 1/s) and excitation ``e``. With ``h = T / (2 N)``:

* collocation, trapezoidal in the derivatives, as the velocities of the kinematics
  (``v_k+1 = v_k + h/2 (a_k + a_k+1)``): ``f_k+1 = f_k + h/2 (df_k + df_k+1)`` and, with the
  activation dynamics ``da/dt = g(e, a)`` of De Groote et al. (2016),
  ``a_k+1 = a_k + h/2 (g(e_k, a_k) + g(e_k+1, a_k+1))`` -- the rates are piecewise linear, the
  states piecewise quadratic between nodes;
* at the nodes ``k = 0..N-1`` (the last node is the mirror of the first, so its rows are
  implied, as the pelvis residuals'): the Hill equilibrium of each unit (in maximal isometric
  forces) and the joint moments: for
  each muscle-driven coordinate ``c`` (hip, knee, ankle of each leg)
  ``tau_c = sum_m r_mc F_T,m + tau_passive,c(q_c, qd_c)``, in units of 0.01 body weight x 1 m,
  where ``tau`` are the free joint rows of the inverse dynamics (net of any device's share);
  lumbar and neck keep ideal torques (their rows stay free);
* half-cycle symmetry: every variable at node ``N`` equals that of the mirrored unit at node 0
  (``hamstrings_r`` <-> ``hamstrings_l`` ...);
* the six muscle-driven coordinates are bounded to the geometry's fit range
  (``bounds.coordinates``: hip -40..44 deg, knee -80..8 deg, ankle -40..35 deg), intersected with
  the problem's ranges of motion.

Each unit is lifted like the dynamics (:meth:`~.collocation.CollocationNLP.lift`): its
one-column function (angles and rates of the coordinates it crosses and its five variables ->
its moments, two residuals and metabolic power; the left and right units of a kind share one)
is differentiated on its own small graph, so the Lagrangian Hessian stays cheap.

Initial values from a start motion (:meth:`Muscles.initial_values`): a static optimization at
every node (the activations whose equilibrium tendon forces give the start's joint moments best,
bounded least squares with a small activation term), the tendon forces in equilibrium with those
activations (the fibres taking the whole muscle-tendon velocity), the rates from periodic central differences and the
excitations from the inverse activation dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import InputError
from ...model import HumanModel
from ...model.muscles import MuscleActuation
from ...model.muscles.passive import passive_moment
from ..data.storage import MUSCLE_STATES
from .actuation import Actuation

#: The muscle variables of the NLP, in the order they are declared (each rows = units x nodes);
#: the activation rate of ``Gait.muscle_states`` follows from the excitation and the activation.
MUSCLE_VARIABLES = ("activation", "tendon_force", "tendon_force_rate", "excitation")
#: Unit of the joint-moment rows, body weights x 1 m (as the toe model's passive rows).
MOMENT_ROW_SCALE_BW_M = 0.01
#: IPOPT options of a muscle-driven NLP (measured at 25 and 50 intervals, 1.3 m/s, 2026-12-23,
#: docs/gait.md "Muscle-driven prediction"): the barrier parameter starts at 1e-3, not IPOPT's
#: 0.1 -- at 0.1 the barrier of the 72 bounded muscle variables per node, most of them near
#: their bounds (activations and excitations at 0.01, slack tendons), outweighs the objective and
#: lifts every activation, and IPOPT spent its first 110 of 374 iterations there (170 in all
#: with 1e-3); MUMPS orders the KKT matrix with METIS (a third of the factorization time of its
#: automatic choice here).
MUSCLE_IPOPT_OPTIONS = {"mu_init": 1e-3, "mumps_pivot_order": 5}
#: Static optimization of the start: weight of the squared activations against the squared
#: moment error in units of 0.01 body weight x 1 m (measured at 25 intervals, 1.3 m/s,
#: 2026-12-23: 147 IPOPT iterations; with 0.1 286, with 0.01 227).
START_ACTIVATION_WEIGHT = 1.0


def swap_units(names) -> np.ndarray:
    """Permutation exchanging each right unit with its left one (index array)."""
    index = {n: i for i, n in enumerate(names)}
    return np.array([index[n[:-2] + ("_l" if n.endswith("_r") else "_r")] for n in names])


@dataclass(frozen=True)
class MuscleExpressions:
    """The muscle expressions of a problem, for its cost terms (after :meth:`Muscles.add_to`).

    Attributes
    ----------
    activation, excitation, tendon_force_rate, activation_rate : casadi.SX
        Units x nodes (0..N), physical units.
    tendon_force : casadi.SX
        Units x nodes (0..N), normalized by each unit's maximum isometric force.
    metabolic_power : casadi.SX
        Units x N (nodes 0..N-1; node N mirrors node 0), W.
    basal_power : float
        W.
    """

    activation: ca.SX
    excitation: ca.SX
    tendon_force_rate: ca.SX
    activation_rate: ca.SX
    metabolic_power: ca.SX
    basal_power: float
    tendon_force: ca.SX


class Muscles(Actuation):
    """The muscle actuation of a gait NLP (module Notes); one instance per problem.

    Parameters
    ----------
    muscles : MuscleActuation
        The body's muscles (``HumanModel(actuation="muscles").muscles``).

    Attributes
    ----------
    expressions : MuscleExpressions or None
        Set by :meth:`add_to`.
    """

    name = "muscles"

    def __init__(self, muscles: MuscleActuation):
        self.muscles = muscles
        self.expressions: MuscleExpressions | None = None

    def key(self) -> tuple:
        return (self.name, repr(self.muscles.settings))

    def ipopt_options(self) -> dict:
        return dict(MUSCLE_IPOPT_OPTIONS)

    def coordinate_bounds(self) -> dict[str, tuple[float, float]]:
        return dict(self.muscles.bounds.coordinates)

    def torque_joints(self, model) -> tuple[str, ...]:
        return tuple(self.muscles.torque_coordinates)

    def add_to(self, problem) -> None:
        if self.expressions is not None:
            raise ValueError("a Muscles actuation belongs to one problem; make a new one for another")
        m, b = self.muscles, self.muscles.bounds
        n = len(m.muscle_names)
        declared = {name: getattr(b, name) for name in MUSCLE_VARIABLES}
        values = {name: problem.add_variables(name, n, v.scale, v.lower, v.upper) for name, v in declared.items()}
        a, f, df, e = (values[name] for name in MUSCLE_VARIABLES)
        swap = swap_units(m.muscle_names)
        for name in MUSCLE_VARIABLES:
            problem.add_constraint((values[name][:, -1] - values[name][swap, 0]) / declared[name].scale, 0.0, 0.0)
        nodes = slice(0, problem.n_nodes - 1)
        names = problem.names
        moments = {c: 0 for c in m.muscle_coordinates}
        functions: dict[str, ca.Function] = {}
        equilibrium, derivative, metabolic = [], [], []
        for i, unit in enumerate(m.muscle_names):
            kind = unit[:-2]
            if kind not in functions:
                functions[kind] = m.unit_function(unit)
            crossed = m.crossed_coordinates(unit)
            rows = [names.index(c) for c in crossed]
            arguments = ca.vertcat(problem.q[rows, nodes], problem.v[rows, nodes],
                                   *[values[name][i, nodes] for name in MUSCLE_VARIABLES])
            y = problem.lift(f"muscle_{unit}", functions[kind], arguments)
            for j, c in enumerate(crossed):
                moments[c] = moments[c] + y[j, :]
            k = len(crossed)
            equilibrium.append(y[k, :])
            derivative.append(y[k + 1, :])
            metabolic.append(y[k + 2, :])
        # node N's activation derivative is node 0's of the mirrored unit (symmetry of e and a)
        da = ca.vertcat(*derivative)
        da = ca.horzcat(da, da[swap, 0])
        h = problem.half / problem.settings.nodes
        problem.add_constraint(a[:, 1:] - a[:, :-1] - 0.5 * h * (da[:, 1:] + da[:, :-1]), 0.0, 0.0)
        problem.add_constraint(f[:, 1:] - f[:, :-1] - 0.5 * h * (df[:, 1:] + df[:, :-1]), 0.0, 0.0)
        problem.add_constraint(ca.vertcat(*equilibrium), 0.0, 0.0)
        unit_moment = MOMENT_ROW_SCALE_BW_M * problem.weight
        for c in m.muscle_coordinates:
            j = names.index(c)
            passive = passive_moment(c[:-2], problem.q[j, nodes], problem.v[j, nodes], m.settings.joint_damping)
            problem.add_constraint((problem.tau[j, nodes] - moments[c] - passive) / unit_moment, 0.0, 0.0)
        self.expressions = MuscleExpressions(a, e, df, da, ca.vertcat(*metabolic),
                                             m.settings.basal_coefficient * m.body_mass, f)

    def objective_term(self, problem, kind: str, muscles: tuple) -> ca.SX:
        """A muscle term of a design objective (:mod:`walkassist.device.objective`) on ``problem``.

        Parameters
        ----------
        problem : HalfCycleProblem
            After :meth:`add_to`.
        kind : str
            ``"metabolic"``: the metabolic rate, W/kg (of the units of ``muscles``; of every unit
            and the basal rate when ``muscles`` is empty); ``"muscle_force"``: the sum over the
            units of their mean tendon force, N; ``"muscle_activation"``: the sum over the units
            of their mean squared activation.
        muscles : tuple of str
            Muscle names (``"soleus"``: both legs' units) or units (``"soleus_r"``).

        Notes
        -----
        Means over the half cycle, which by symmetry are those over the cycle:
        ``(1/N) sum_{k<N} P_mk`` for the metabolic power (node N mirrors node 0) and the
        trapezoidal mean over nodes 0..N for the others.
        """
        x = self.expressions
        rows = self._rows(muscles)
        if kind == "metabolic":
            power = ca.sum2(ca.sum1(x.metabolic_power[rows, :])) / x.metabolic_power.shape[1]
            return (power + (x.basal_power if not muscles else 0.0)) / problem.model.mass
        if kind == "muscle_force":
            strength = ca.DM([self.muscles.parameters[i].max_isometric_force for i in rows]).T
            return problem.trapezoid_mean(ca.mtimes(strength, x.tendon_force[rows, :]))
        if kind == "muscle_activation":
            return problem.trapezoid_mean(ca.sum1(x.activation[rows, :] ** 2))
        raise InputError("objective.kind", kind, "metabolic, muscle_force or muscle_activation")

    def _rows(self, muscles: tuple) -> list[int]:
        """The unit rows of ``muscles`` (names of both legs' units, or units; empty: all)."""
        names = self.muscles.muscle_names
        if not muscles:
            return list(range(len(names)))
        rows = []
        for i, name in enumerate(muscles):
            units = [name] if name in names else [u for u in (f"{name}_r", f"{name}_l") if u in names]
            if not units:
                kinds = sorted({u[:-2] for u in names})
                raise InputError(f"objective.muscles[{i}]", name, f"a muscle ({', '.join(kinds)}) or one of its units")
            rows += [names.index(u) for u in units if names.index(u) not in rows]
        return rows

    def initial_values(self, problem, trajectory) -> dict[str, np.ndarray]:
        if all(name in trajectory.extra for name in MUSCLE_VARIABLES):
            return {}
        return start_states(problem.model, self.muscles, trajectory.q, trajectory.qd, trajectory.qdd,
                            trajectory.half_period)

    def record(self, problem, trajectory) -> dict:
        s = self.muscles.settings
        return {"name": self.name, "metabolic_model": s.metabolic_model,
                "tendon_stiffness": s.tendon_stiffness, "achilles_tendon_stiffness": s.achilles_tendon_stiffness}

    def full_cycle_states(self, problem, trajectory) -> dict[str, np.ndarray]:
        """The muscle variables over the full cycle (frames x units, physical units): the half
        cycle, then its mirror (left and right units swapped) without its first node."""
        swap = swap_units(self.muscles.muscle_names)
        out = {}
        for name in MUSCLE_VARIABLES:
            half = np.asarray(trajectory.extra[name], dtype=float).T
            out[name] = np.vstack([half, half[1:, swap]])
        out["activation_rate"] = self.muscles.activation_derivative(out["excitation"].T, out["activation"].T).T
        return {name: out[name] for name in MUSCLE_STATES}


def actuation_of(model: HumanModel) -> Actuation | None:
    """A new actuation for a problem on ``model``: :class:`Muscles` for a muscle-driven body,
    None (the problem's default, ideal joint torques) otherwise."""
    return None if model.muscles is None else Muscles(model.muscles)


def start_states(model: HumanModel, muscles: MuscleActuation, q, qd, qdd, half_period: float) -> dict[str, np.ndarray]:
    """Muscle variables (units x nodes, physical units) for a start motion over half a cycle.

    Parameters
    ----------
    model : HumanModel
    muscles : MuscleActuation
    q, qd, qdd : ndarray, shape (nodes, coordinates)
        The start's motion on the half-cycle nodes.
    half_period : float
        s.

    Notes
    -----
    At every node the activations solve the bounded least squares
    ``min |(R (F_lo + (F_hi - F_lo) (a - a_min) / (1 - a_min)) - tau*) / (0.01 m g)|^2
    + w |a|^2``, ``a_min <= a <= 1``, with ``R`` the moment arms, ``F_lo``, ``F_hi`` the tendon
    forces in equilibrium at the lowest and at full activation (the fibres taking the whole
    muscle-tendon velocity) and ``tau*`` the start's inverse-dynamics moments less the passive
    joint moments (``w`` = :data:`START_ACTIVATION_WEIGHT`). The tendon forces are then those in
    equilibrium at the activations found; the rates are central differences over the periodic
    half cycle (node ``N`` is node 0 mirrored); the excitations invert the activation dynamics
    (bisection of the increasing ``da/dt = f(e, a)`` in ``e`` within the bounds).
    """
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    names = list(model.coordinate_names)
    n_nodes = len(q)
    low = float(muscles.bounds.activation.lower[0])
    tau = model.inverse_dynamics(q, qd, qdd, ground_contact=True)
    f_low = muscles.equilibrium_tendon_force(q.T, low, qd.T)
    f_high = muscles.equilibrium_tendon_force(q.T, 1.0, qd.T)
    f_max = np.array([p.max_isometric_force for p in muscles.parameters])
    arms = muscles.moment_arms(q.T)
    coordinates = list(muscles.muscle_coordinates)
    target = np.array([tau[:, names.index(c)] - passive_moment(c[:-2], q[:, names.index(c)], qd[:, names.index(c)],
                                                                muscles.settings.joint_damping)
                       for c in coordinates])
    unit = MOMENT_ROW_SCALE_BW_M * model.mass * model.gravity
    from scipy.optimize import lsq_linear  # here: importing it costs every torque-driven prediction 0.2 s

    n = len(muscles.muscle_names)
    activation = np.empty((n, n_nodes))
    for k in range(n_nodes):
        r = np.zeros((len(coordinates), n))
        for (unit_name, c), arm in arms.items():
            r[coordinates.index(c), muscles.muscle_names.index(unit_name)] = arm[k]
        slope = r * (f_max * (f_high[:, k] - f_low[:, k]) / (1.0 - low))
        offset = r @ (f_max * f_low[:, k]) - slope @ np.full(n, low)
        system = np.vstack([slope / unit, np.sqrt(START_ACTIVATION_WEIGHT) * np.eye(n)])
        rhs = np.concatenate([(target[:, k] - offset) / unit, np.zeros(n)])
        activation[:, k] = lsq_linear(system, rhs, bounds=(low, 1.0)).x
    swap = swap_units(muscles.muscle_names)
    h = half_period / (n_nodes - 1)
    rate_bounds = (muscles.bounds.tendon_force_rate.lower[:, None], muscles.bounds.tendon_force_rate.upper[:, None])
    tendon_force = muscles.equilibrium_tendon_force(q.T, activation, qd.T)
    tendon_force_rate = np.clip(_periodic_rate(tendon_force, swap, h), *rate_bounds)
    excitation = _inverse_activation(muscles, activation, _periodic_rate(activation, swap, h))
    return {"activation": activation, "tendon_force": tendon_force, "tendon_force_rate": tendon_force_rate,
            "excitation": excitation}


def _periodic_rate(values: np.ndarray, swap: np.ndarray, h: float) -> np.ndarray:
    """Central differences (1/s) of units x nodes values over a half cycle whose node after the
    last is node 1 mirrored and whose node before the first is node N-1 mirrored."""
    before = np.column_stack([values[swap, -2], values[:, :-1]])
    after = np.column_stack([values[:, 1:], values[swap, 1]])
    return (after - before) / (2.0 * h)


def _inverse_activation(muscles: MuscleActuation, activation: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """The excitation whose activation dynamics give ``rate`` at ``activation`` (bisection, clipped
    to the excitation bounds)."""
    lo = np.broadcast_to(muscles.bounds.excitation.lower[:, None], activation.shape).copy()
    hi = np.broadcast_to(muscles.bounds.excitation.upper[:, None], activation.shape).copy()
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        below = muscles.activation_derivative(mid, activation) < rate
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    return 0.5 * (lo + hi)
