"""Direct collocation of half a symmetric gait cycle, solved by IPOPT through CasADi.

This module holds the numerical core shared by prediction (:mod:`.predict`) and tracking
(:mod:`.track`); they differ only in the objective.

Notes
-----
Decision variables at nodes ``k = 0..N`` over half a cycle of free duration ``T/2``: the
coordinates ``q_k``, velocities ``v_k``, accelerations ``a_k`` and, for the positive-power
objective, slacks ``s_k`` (one per joint). With ``h = T / (2 N)``:

* the acceleration is piecewise linear between nodes and integrated exactly, so the coordinates
  form a C2 cubic spline: ``v_{k+1} = v_k + h/2 (a_k + a_{k+1})``,
  ``q_{k+1} = q_k + h v_k + h^2/6 (2 a_k + a_{k+1})``. (Plain trapezoidal collocation of
  ``q`` leaves an alternating-acceleration mode ``a_k = (-1)^k c`` unseen by the collocation
  equations, which lets the accelerations ring.)
* dynamic consistency: the three pelvis rows of the inverse dynamics with the contact model's
  ground reaction forces vanish at every node, ``ID(q_k, v_k, a_k)[pelvis] = 0`` (no residual
  actuators); the joint moments ``tau_k`` are the other 8 rows; the toe model's passive
  metatarsophalangeal rows equal their passive moment, ``tau_mtp = -k q_mtp - d v_mtp``; with
  devices (:mod:`walkassist.device.protocol`, :mod:`.devices`) ``tau_k`` is the human's share,
  ``ID + sum_d share_d`` (a band's ``F dl/dq``; the devices' pelvis rows vanish), their numbers NLP
  parameters or design variables;
* symmetry: ``q_N = S q_0 + (step, 0, ...)``, ``v_N = S v_0``, ``a_N = S a_0`` with ``S`` the
  left/right swap of the leg coordinates and ``step = speed T / 2`` (average forward speed);
* phase: ``t = 0`` is the right foot's initial contact: its vertical ground reaction force equals
  the contact threshold (20 N) with the heel moving down, and stays above it for the first 10 %
  of the cycle (loading response; without this the foot may touch and lift off again);
* no flight: the total vertical ground reaction force is at least ``min_support`` body weights
  at every node (walking has no flight phase; without it the positive-power objective admits a
  hopping optimum with a single-node impulse of several body weights);
* bounds on every variable (human joint ranges of motion) passed as variable bounds.

The dynamics enter the expressions as symbols, one column per node (and per interval midpoint
where an objective asks for it); IPOPT's functions (objective, constraints, their derivatives,
the Hessian of the Lagrangian) are assembled from the value and the first and second derivatives
of that one small function at each evaluation (:mod:`.lifted`), compiled to machine code
(:mod:`.compiled`). IPOPT runs without its own scaling, the objective scaled by the number of
nodes, and least-squares objectives start with a Gauss-Newton stage (:meth:`CollocationNLP.solve_packed`;
the measurements are in docs/solver.md).

The positive part of the power is posed exactly with slacks: ``s_kj >= 0``,
``s_kj >= tau_kj v_kj``; at the optimum ``s_kj = max(0, P_kj)``, so no smoothing error enters
at the nodes. By symmetry the full-cycle mean of the summed joint power equals the half-cycle
mean, ``f = (1/N) sum_k w_k sum_j s_kj`` with trapezoidal weights ``w``.
"""

from __future__ import annotations

import os
import time as _time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Mapping

import casadi as ca
import numpy as np

from ...device.variables import SpringDesignVariables, as_layouts
from ...core.checks import check_flag, check_integer, finite_number
from ...core.signals import interrupts_deferred
from ...errors import InputError, SolverError
from ...model import COORDINATE_NAMES, JOINT_NAMES, HumanModel
from ..data.result import CONTACT_THRESHOLD_N, Gait
from .actuation import Actuation, JointTorques
from .compiled import FunctionCompiler
from .devices import column_phases, device_values, element_size, initial_locks, numeric_share, stacked_share
from .lifted import lifted_functions
from .optimality import second_order_check

#: Joint ranges of motion, rad (OpenSim sign conventions; knee_angle negative in flexion).
#: Generous adult limits (e.g. AAOS normal ranges): the optimizer should rarely touch them.
RANGE_OF_MOTION = {
    "pelvis_tilt": (-0.5, 0.5),
    "lumbar_extension": (-0.6, 0.6),
    "neck_flexion": (-0.6, 0.6),
    "hip_flexion": (-0.52, 1.57),
    "knee_angle": (-2.09, 0.0),
    "ankle_angle": (-0.70, 0.52),
    "mtp_angle": (-0.52, 1.05),
}
#: Bounds on velocities (rad/s, m/s) and accelerations (rad/s^2, m/s^2): physical envelopes.
VELOCITY_LIMIT = 20.0
ACCELERATION_LIMIT = 400.0


def spline_midpoint(q, v, a_start, a_end, h):
    """State ``(q, v, a)`` halfway through an interval of the collocated spline.

    Works on NumPy arrays and CasADi expressions alike (elementwise arithmetic).

    Parameters
    ----------
    q, v, a_start : array or expression
        Coordinates (m, rad), velocities and accelerations at the interval's start.
    a_end : array or expression
        Accelerations at its end.
    h : float, array or expression
        Interval length, s.

    Notes
    -----
    The acceleration is linear over the interval and integrated exactly, so at ``h/2``
    ``q_m = q + h/2 v + h^2/48 (5 a_start + a_end)``, ``v_m = v + h/8 (3 a_start + a_end)``,
    ``a_m = (a_start + a_end) / 2``.
    """
    q_mid = q + 0.5 * h * v + h * h / 48.0 * (5.0 * a_start + a_end)
    v_mid = v + h / 8.0 * (3.0 * a_start + a_end)
    return q_mid, v_mid, 0.5 * (a_start + a_end)


def swap_legs(names=COORDINATE_NAMES) -> np.ndarray:
    """Permutation that exchanges right and left leg coordinates (index array)."""
    index = {n: i for i, n in enumerate(names)}
    perm = []
    for n in names:
        if n.endswith("_r"):
            perm.append(index[n[:-2] + "_l"])
        elif n.endswith("_l"):
            perm.append(index[n[:-2] + "_r"])
        else:
            perm.append(index[n])
    return np.array(perm)


@dataclass(frozen=True)
class CollocationSettings:
    """Settings of the collocation problem and of IPOPT.

    Attributes
    ----------
    nodes : int
        Mesh intervals over half a gait cycle, ``N``.
    min_support : float
        Lower bound on the total vertical ground reaction force, body weights.
    stride_time_bounds : tuple of float
        Bounds on the stride time ``T``, s.
    max_iterations : int
    tolerance : float
        IPOPT ``tol`` (scaled NLP error).
    constraint_tolerance : float
        IPOPT ``constr_viol_tol`` on the scaled constraints (pelvis residuals are divided by body
        weight and body weight times height).
    print_level : int
        IPOPT verbosity (0 silent, 5 per-iteration).
    extra_ipopt : mapping or tuple of (str, value) pairs
        Further IPOPT options (stored as sorted pairs).
    lifted_hessian : bool
        Give IPOPT the objective, constraints, their derivatives and the Hessian of the
        Lagrangian assembled from the derivatives of the dynamics at each node and midpoint
        (:func:`.lifted.lifted_functions`; the default). False: CasADi's symbolic derivatives of
        the whole expression graph, the same numbers up to rounding, about 15 s more to build at
        50 nodes (for checks).
    compiled : bool
        With ``lifted_hessian``, run the dynamics and their derivatives as machine code compiled
        by the system's C compiler, cached on disk (:class:`.compiled.FunctionCompiler`; the
        default). False, or no compiler: CasADi's virtual machine (the same numbers, slower).
    gauss_newton_start : bool
        With ``lifted_hessian``, solve least-squares objectives in two stages, the Gauss-Newton
        Hessian of their squares first, then the exact Hessian (:meth:`CollocationNLP.solve_packed`;
        the default). False: the exact Hessian throughout.
    """

    nodes: int = 50
    min_support: float = 0.2
    stride_time_bounds: tuple[float, float] = (0.6, 2.0)
    max_iterations: int = 3000
    tolerance: float = 1e-6
    constraint_tolerance: float = 1e-10
    print_level: int = 0
    extra_ipopt: Mapping | tuple = ()
    lifted_hessian: bool = True
    compiled: bool = True
    gauss_newton_start: bool = True

    def __post_init__(self):
        check_integer("settings.nodes", self.nodes, 10, 400)
        check_integer("settings.max_iterations", self.max_iterations, 1, 100000)
        check_integer("settings.print_level", self.print_level, 0, 12)
        check_flag("settings.lifted_hessian", self.lifted_hessian)
        check_flag("settings.compiled", self.compiled)
        check_flag("settings.gauss_newton_start", self.gauss_newton_start)
        finite_number("settings.min_support", self.min_support, 0.0, 1.0, "a number in 0-1")
        finite_number("settings.tolerance", self.tolerance, 1e-12, 1e-2, "a number in 1e-12-0.01")
        finite_number("settings.constraint_tolerance", self.constraint_tolerance, 1e-14, 1e-4,
                      "a number in 1e-14-0.0001")
        bounds = self.stride_time_bounds
        if (not isinstance(bounds, (tuple, list)) or len(bounds) != 2
                or not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
                or not (0.3 <= bounds[0] < bounds[1] <= 4.0)):
            raise InputError("settings.stride_time_bounds", bounds, "two increasing stride times in 0.3-4.0 s")
        extra = self.extra_ipopt
        if isinstance(extra, tuple):
            extra = dict(extra) if all(isinstance(p, tuple) and len(p) == 2 for p in extra) else None
        if not isinstance(extra, Mapping) or not all(isinstance(k, str) for k in extra):
            raise InputError("settings.extra_ipopt", self.extra_ipopt, "a mapping of IPOPT option names to values")
        object.__setattr__(self, "stride_time_bounds", (float(bounds[0]), float(bounds[1])))
        # Immutable and picklable (settings travel to worker processes in multi-start solves).
        object.__setattr__(self, "extra_ipopt", tuple(sorted(extra.items())))


def _stacked_dynamics(model: HumanModel, spring_bodies=()) -> ca.Function:
    """``z = (q; qd; qdd; theta[; phase]) -> (tau; grf)``: :meth:`HumanModel.casadi_dynamics` on one
    stacked column, with the devices' share added to ``tau`` (``theta`` their numbers, ``phase``
    the column's phase of the cycle when a device is clutched, :mod:`.devices`; neither without
    devices)."""
    dynamics = model.casadi_dynamics()
    n_q = len(model.coordinate_names)
    n_theta, phased = element_size(spring_bodies)
    z = ca.SX.sym("z", 3 * n_q + n_theta + int(phased))
    tau, grf = dynamics(z[:n_q], z[n_q:2 * n_q], z[2 * n_q:3 * n_q])
    if spring_bodies:
        tau = tau + ca.vertcat(*stacked_share(model, spring_bodies, z, n_q))
    return ca.Function("dynamics", [z], [ca.vertcat(tau, grf)], ["z"], ["tau_grf"])


@dataclass
class Trajectory:
    """Values of the half-cycle decision variables (nodes along axis 0), of the spring design
    variables when the springs' numbers are variables (:class:`SpringDesignVariables`), and of the
    actuation's variables by name (``extra``, each rows x nodes in physical units)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    half_period: float
    design: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class VariableBlock:
    """Decision variables declared by an actuation (:meth:`HalfCycleProblem.add_variables`).

    Attributes
    ----------
    name : str
    symbol : casadi.SX
        The scaled variables, rows x columns (one column per node).
    scale : ndarray
        Physical units per unit of the scaled variable, one per row.
    lower, upper : ndarray
        Physical bounds, one per row.
    """

    name: str
    symbol: ca.SX
    scale: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


class CollocationNLP(ABC):
    """IPOPT's solver of ``min objective`` subject to the constraints of a collocation NLP, built once.

    Subclasses hold the decision variables (:meth:`variables`, :meth:`bounds`), the NLP
    parameters (:meth:`_parameter_vector`), the constraints (``_g``, ``_lbg``, ``_ubg``) and the
    lifted dynamics columns (``_lifted``, each column standing for ``_dynamics`` of its
    arguments, or for the function named third, :meth:`lift`); this class builds the solver with the assembled exact Hessian and solves packed
    points.
    """

    settings: CollocationSettings

    def __init__(self, settings: CollocationSettings, dynamics: ca.Function):
        self.settings = settings
        self._dynamics = dynamics
        self._solver: _Solvers | None = None  # the solvers of the last prepare()
        self._least_squares: list = []  # (objective, exact part, residuals) of least_squares_objective
        self._lifted: list[tuple] = []  # (Y, Z) of the dynamics or (Y, Z, function) of lift()
        self._g: list = []
        self._lbg: list = []
        self._ubg: list = []

    @abstractmethod
    def variables(self) -> ca.SX:
        """The decision variables, one column of symbols."""

    @abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of :meth:`variables`."""

    @abstractmethod
    def _parameter_vector(self) -> ca.SX:
        """The NLP parameters, one column of symbols."""

    def _ipopt_options(self) -> dict:
        """IPOPT options the problem's actuation asks for (:meth:`.actuation.Actuation.ipopt_options`),
        below the settings' ``extra_ipopt``."""
        return {}

    def _expand(self, *expressions) -> list:
        """``expressions`` with the lifted symbols replaced by the functions of their arguments
        (one substitution, so the expressions share the functions' subexpressions)."""
        symbols = ca.vertcat(*[ca.vec(entry[0]) for entry in self._lifted])
        values = ca.vertcat(*[ca.vec((entry[2] if len(entry) > 2 else self._dynamics).map(entry[1].shape[1])(entry[1]))
                              for entry in self._lifted])
        return ca.substitute(list(expressions), [symbols], [values])

    def least_squares_objective(self, exact, residuals):
        """The objective ``exact + residuals' residuals`` (an expression), remembered with its two
        parts: with ``settings.gauss_newton_start`` its solves begin with the Gauss-Newton
        Hessian of the squares (:meth:`solve_packed`).

        Parameters
        ----------
        exact : casadi.SX
            The part whose Hessian is always exact (e.g. the slacks of Eq. 2, quadratic terms).
        residuals : casadi.SX
            A column of residuals ``r``; the objective adds ``r' r``.
        """
        objective = exact + ca.sumsqr(residuals)
        self._least_squares.append((objective, exact, residuals))
        return objective

    def _split(self, objective):
        """``(exact, residuals)`` of an objective made by :meth:`least_squares_objective`, or None."""
        return next(((exact, r) for o, exact, r in self._least_squares if o is objective), None)

    def lift(self, name: str, function: ca.Function, arguments: ca.SX) -> ca.SX:
        """Symbols standing for ``function`` (a small one-column SX function, e.g. one muscle's)
        of each column of ``arguments``, replaced like the dynamics' (:mod:`.lifted`: the Hessian
        is assembled from ``function``'s own derivatives)."""
        symbols = ca.SX.sym(name, function.size1_out(0), arguments.shape[1])
        self._lifted.append((symbols, arguments, function))
        return symbols

    def prepared(self, objective) -> bool:
        """Whether IPOPT's solver of ``min objective`` is built (:meth:`prepare`)."""
        return self._solver is not None and self._solver.objective is objective and self._solver.constraints == len(self._g)

    def prepare(self, objective) -> ca.Function:
        """IPOPT's solver of ``min objective`` subject to the constraints, built once and kept
        (with the solver of the Gauss-Newton stage, :meth:`solve_packed`); returns the solver of
        the exact stage.

        Building them (about 1 s at 50 nodes with the assembled derivatives of
        ``settings.lifted_hessian``, 16 s with CasADi's symbolic ones) is paid once: every later
        :meth:`solve` of the same objective, from another guess or at other parameter values
        (speed, reference curves), reuses them, also in processes forked after they were built.
        """
        if not self.prepared(objective):
            with interrupts_deferred():  # CasADi's build drops an exception raised in a signal handler
                self._build_solvers(objective)
        return self._solver.exact

    def _build_solvers(self, objective) -> None:
        """Build the solvers of :meth:`prepare` into ``self._solver``."""
        st = self.settings
        options = {
            "ipopt.max_iter": st.max_iterations,
            "ipopt.tol": st.tolerance,
            "ipopt.constr_viol_tol": st.constraint_tolerance,
            "ipopt.mu_strategy": "monotone",
            # The variables and constraints are scaled by hand (O(1) near a gait); IPOPT's
            # gradient-based scaling would scale the objective by 100 / max|grad f| at the
            # start (1/38 at the 1.3 m/s normative start), making the barrier term dominate
            # the objective for a start-dependent stretch of the path.
            "ipopt.nlp_scaling_method": "none",
            # The objective is a mean over the mesh (each node's terms ~1/N): as a sum over
            # the nodes, a joint's positive-power slack costs ~1 per unit, so the barrier at
            # mu ~ 0.1 moves it by ~0.1 (7 W), not by 5 (350 W) (docs/solver.md).
            "ipopt.obj_scaling_factor": float(st.nodes),
            "ipopt.print_level": st.print_level,
            "ipopt.linear_solver": "mumps",
            "ipopt.sb": "yes",  # no banner on stdout
            "print_time": False, "record_time": True,
        }
        options.update({f"ipopt.{k}": v for k, v in self._ipopt_options().items()})
        options.update({f"ipopt.{k}": v for k, v in st.extra_ipopt})
        load_ipopt_single_threaded()
        split = self._split(objective) if st.gauss_newton_start and st.lifted_hessian else None
        if split is None:
            self._solver = _Solvers(objective, len(self._g), self._nlpsol(objective, options), None)
        else:
            mu = float(options.get("ipopt.mu_init", IPOPT_MU_INIT))
            first = {**options, **gauss_newton_stage_options(mu, st.max_iterations)}
            warm = {**options, "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": mu,
                    **{f"ipopt.warm_start_{k}": WARM_START_PUSH for k in
                       ("bound_push", "bound_frac", "mult_bound_push", "slack_bound_push", "slack_bound_frac")}}
            self._solver = _Solvers(objective, len(self._g), self._nlpsol(objective, warm),
                                    self._nlpsol(split[0], first, residuals=split[1]))

    def _nlpsol(self, objective, options: dict, residuals=None) -> ca.Function:
        """IPOPT's solver of ``min objective`` (with ``residuals``: ``objective + r' r``, its
        Hessian in Gauss-Newton form) with ``options``."""
        st = self.settings
        x, p, g = self.variables(), self._parameter_vector(), ca.vertcat(*self._g)
        if not st.lifted_hessian:
            f_expanded, g_expanded = self._expand(objective, g)
            return ca.nlpsol("gait", "ipopt", {"x": x, "f": f_expanded, "g": g_expanded, "p": p}, options)
        compiler = FunctionCompiler() if st.compiled else None
        functions = lifted_functions(x, p, objective, g, self._lifted, self._dynamics,
                                     compile=None if compiler is None else compiler.compile, residuals=residuals)
        x_in, p_in = ca.MX.sym("x", x.shape[0]), ca.MX.sym("p", p.shape[0])
        f_in, g_in = functions.objective_constraints(x_in, p_in)
        # No nlp_grad (the Lagrangian's gradient for lam_p): it would need derivatives of the
        # compiled dynamics, which CasADi cannot make; nothing uses lam_p.
        options = {**options, "grad_f": functions.grad_f, "jac_g": functions.jac_g, "hess_lag": functions.hess_lag,
                   "calc_lam_p": False, "no_nlp_grad": True}
        return ca.nlpsol("gait", "ipopt", {"x": x_in, "f": f_in, "g": g_in, "p": p_in}, options)

    def solve_packed(self, objective, x0: np.ndarray, p: np.ndarray, what: str, *,
                     second_order: bool = False) -> tuple[np.ndarray, dict]:
        """Solve ``min objective`` from the packed point ``x0`` (clipped to the bounds) at the
        parameter vector ``p``; returns (packed solution, info dict).

        An objective made by :meth:`least_squares_objective` is solved in two stages when
        ``settings.gauss_newton_start`` (the default): IPOPT with the Gauss-Newton Hessian of the
        squares on the barrier problem of its first barrier parameter, until the objective stalls
        (:func:`gauss_newton_stage_options`), then with the exact Hessian from that primal-dual
        point. ``info["stages"]`` gives each stage's status and iterations; ``info["iterations"]``
        is their sum.

        Notes
        -----
        Measured 2026-12-23 (docs/solver.md): with the exact Hessian from the start, 50-80 % of
        the iterations needed an inertia correction, all of them in the first barrier problem,
        far from the optimum, where the squares' own curvature (``r d2r/dx2``, large where the
        contact law bends) is indefinite; the Gauss-Newton Hessian needs almost none there but
        converges linearly; from the end of that stage the exact Hessian converged in 20-30
        iterations with few or no corrections.

        Raises
        ------
        SolverError
            If IPOPT does not report ``Solve_Succeeded``.
        """
        self.prepare(objective)
        solvers = self._solver
        lbx, ubx = self.bounds()
        x0 = np.clip(x0, lbx, ubx)
        start = _time.perf_counter()
        lbg, ubg = np.concatenate(self._lbg), np.concatenate(self._ubg)
        stages, warm = {}, {}
        if solvers.gauss_newton is not None:
            first = solvers.gauss_newton(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            stats = solvers.gauss_newton.stats()
            stages["gauss_newton"] = {"status": stats.get("return_status", "unknown"),
                                      "iterations": int(stats.get("iter_count", -1))}
            if stages["gauss_newton"]["status"] not in GAUSS_NEWTON_USABLE:
                raise SolverError(what, stages["gauss_newton"]["status"], _hint(stages["gauss_newton"]["status"]))
            x0, warm = first["x"], {"lam_x0": first["lam_x"], "lam_g0": first["lam_g"]}
        solver = solvers.exact
        sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **warm)
        elapsed = _time.perf_counter() - start
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        stages["exact"] = {"status": status, "iterations": int(stats.get("iter_count", -1))}
        info = {"status": status, "iterations": sum(stage["iterations"] for stage in stages.values()),
                "time_s": elapsed, "objective_nlp": float(sol["f"])}
        if solvers.gauss_newton is not None:
            info["stages"] = stages
        if status != "Solve_Succeeded":
            raise SolverError(what, status, _hint(status))
        if second_order:
            info["second_order"] = self._second_order(solver, sol, p, (lbx, ubx), (lbg, ubg)).as_dict()
        return np.asarray(sol["x"]).ravel(), info

    @staticmethod
    def _second_order(solver, sol, p, bounds_x, bounds_g):
        """:func:`.optimality.second_order_check` of IPOPT's solution ``sol`` (parameters ``p``)."""
        x, lam_g = sol["x"], sol["lam_g"]
        hessian = solver.get_function("nlp_hess_l")(x, p, 1.0, lam_g)
        jacobian = solver.get_function("nlp_jac_g")(x, p)[1]
        return second_order_check(ca.densify(hessian).full(), ca.densify(jacobian).full(), sol["x"].full(),
                                  sol["g"].full(), bounds_x, bounds_g, sol["lam_x"].full(), lam_g.full())


class HalfCycleProblem(CollocationNLP):
    """The NLP over half a gait cycle; objectives are added by the caller.

    One problem serves every walking speed: the speed is an NLP parameter (it sets the step of
    the symmetry condition and the scale of ``pelvis_tx``), so a problem built once, with its
    IPOPT solver, is solved at another speed by setting :attr:`speed`. Objectives may declare
    further parameters (:meth:`parameter`), e.g. reference curves, given at :meth:`solve`.

    Parameters
    ----------
    model : HumanModel
    speed : float
        Average forward speed of the next solve, m/s.
    settings : CollocationSettings
    stride_time : float, optional
        Fixes the stride time of the next solve, s (tracking); None leaves it free within
        ``settings.stride_time_bounds``.
    spring_bodies : sequence of device layouts
        The layout of each device in the dynamics (none by default; :mod:`walkassist.device.protocol`,
        a band's is its ``(body1, body2)``). Their numbers (six per band) are the NLP parameter
        ``"springs"``, or, with ``spring_design`` (bands), expressions of design variables; a
        clutched device's lock is a decision variable (:mod:`.devices`).
    spring_design : SpringDesignVariables, optional
        Makes the springs' numbers decision variables (co-design of device and gait).
    design_symbol : casadi.SX, optional
        The design variables' symbol, shared by several problems (:mod:`.coupled`).
    actuation : Actuation, optional
        What produces the joint moments (:mod:`.actuation`); ideal joint torques by default.

    Attributes
    ----------
    speed : float
        Average forward speed of the next solve (and of :meth:`full_cycle`), m/s.
    stride_time : float or None
        Fixed stride time of the next solve, s, or None.
    tau, grf : casadi.SX
        Generalized forces (11 x nodes; N, N m) and contact forces (2 per contact point x nodes,
        N) at the nodes: symbols standing for the dynamics of ``q``, ``v``, ``a``, replaced when
        the solver is built (:meth:`prepare`) or an expression is evaluated (:meth:`evaluate`).
    """

    def __init__(self, model: HumanModel, speed: float, settings: CollocationSettings,
                 stride_time: float | None = None, spring_bodies=(), spring_design: SpringDesignVariables | None = None,
                 design_symbol: ca.SX | None = None, actuation: Actuation | None = None):
        self.spring_bodies = as_layouts(spring_bodies)
        self.actuation = JointTorques() if actuation is None else actuation
        self._blocks: list[VariableBlock] = []
        super().__init__(settings, _stacked_dynamics(model, self.spring_bodies))
        self.model = model
        self.stride_time = stride_time
        self.speed = float(speed)
        self._parameters: dict[str, ca.SX] = {}
        n_nodes = settings.nodes + 1
        n_q = len(model.coordinate_names)
        self.n_q = n_q
        self.names = model.coordinate_names
        self.n_nodes = n_nodes
        self.scale_v = np.full(n_q, 5.0)
        self.scale_a = np.full(n_q, 50.0)
        self.scale_s = model.mass * 1.0  # slack (joint power), W; ~1 W/kg
        self.weight = model.mass * model.gravity
        self.speed_parameter = self.parameter("speed")
        self._scale_q = ca.vertcat(*self._coordinate_scale(self.speed_parameter))
        # Decision variables, scaled to O(1).
        self.Q = ca.SX.sym("q", n_q, n_nodes)
        self.V = ca.SX.sym("v", n_q, n_nodes)
        self.A = ca.SX.sym("a", n_q, n_nodes)
        self.half = ca.SX.sym("half_period")
        self.q = self.Q * ca.repmat(self._scale_q, 1, n_nodes)
        self.v = self.V * self.scale_v[:, None]
        self.a = self.A * self.scale_a[:, None]
        self.S = None  # slack of the positive power, created by positive_power()
        self.spring_design = spring_design
        self.D = None  # design variables of the springs (co-design)
        n_theta, _ = element_size(self.spring_bodies)
        if spring_design is not None:
            if len(spring_design.offset) != n_theta:
                raise InputError("spring_design.offset", f"{len(spring_design.offset)} numbers",
                                 f"{n_theta} (six per spring)")
            if design_symbol is None:
                design_symbol = ca.SX.sym("design", len(spring_design.names))
            elif design_symbol.shape != (len(spring_design.names), 1):
                raise ValueError(f"design_symbol: shape {design_symbol.shape}, {len(spring_design.names)} x 1 expected")
            self.D = design_symbol
            self.spring_values = ca.mtimes(ca.DM(spring_design.matrix), self.D) + ca.DM(spring_design.offset)
        elif self.spring_bodies:
            self.spring_values = device_values(self, self.parameter("springs", n_theta))
        else:
            self.spring_values = None
        # The dynamics enter the expressions as symbols (one column per evaluation), replaced by
        # the dynamics of their arguments when the NLP is built: the Lagrangian Hessian is then
        # assembled from the derivatives of one small function (.lifted).
        outputs = self._lift("dynamics", self._element_arguments(self.q, self.v, self.a, column_phases(self)))
        self.tau = outputs[:n_q, :]
        self.grf = outputs[n_q:, :]
        joints = list(model.joint_columns)
        self.joint_power = self.tau[joints, :] * self.v[joints, :]
        self._constraints()
        self.actuation.add_to(self)

    def _ipopt_options(self) -> dict:
        return self.actuation.ipopt_options()

    def add_variables(self, name: str, rows: int, scale, lower, upper, cols: int | None = None) -> ca.SX:
        """Declare decision variables of the actuation: ``rows`` x ``cols`` (default: one per node),
        scaled by ``scale`` (physical units per unit, one per row), with physical bounds ``lower``,
        ``upper`` (one per row). Returns the physical expression (rows x cols).

        The blocks follow the kinematic variables in the packed vector, in the order declared.
        """
        if any(block.name == name for block in self._blocks):
            raise ValueError(f"variables {name!r} are already declared")
        cols = self.n_nodes if cols is None else cols
        scale, lower, upper = (np.broadcast_to(np.asarray(x, dtype=float), (rows,)).copy() for x in (scale, lower, upper))
        block = VariableBlock(name, ca.SX.sym(name, rows, cols), scale, lower, upper)
        self._blocks.append(block)
        return block.symbol * block.scale[:, None]

    def variable(self, name: str) -> ca.SX:
        """The physical expression of the actuation's variables ``name``."""
        for block in self._blocks:
            if block.name == name:
                return block.symbol * block.scale[:, None]
        raise KeyError(f"no variables {name!r}; declared are {[block.name for block in self._blocks]}")

    def _coordinate_scale(self, speed) -> list:
        """Scale of each coordinate (m or rad per unit decision variable), symbolic or numeric in
        ``speed``: ``pelvis_tx`` travels about ``speed T/2``, hence ``max(1 m, speed x 1 s)``."""
        return [ca.fmax(1.0, speed) if name == "pelvis_tx" else 1.0 for name in self.model.coordinate_names]

    @property
    def scale_q(self) -> np.ndarray:
        """Scale of the coordinates at :attr:`speed` (m or rad per unit decision variable)."""
        return np.array(self._coordinate_scale(self.speed), dtype=float)

    def parameter(self, name: str, rows: int = 1, cols: int = 1) -> ca.SX:
        """Declare an NLP parameter (a symbol whose value is given to each :meth:`solve`)."""
        if name in self._parameters:
            raise ValueError(f"parameter {name!r} is already declared")
        self._parameters[name] = ca.SX.sym(name, rows, cols)
        return self._parameters[name]

    def parameter_values(self, values: Mapping | None = None) -> np.ndarray:
        """The parameter vector: ``speed`` from :attr:`speed`, every other declared parameter from
        ``values`` (name -> array of the declared shape)."""
        values = dict(values or {})
        values["speed"] = self.speed
        if set(values) != set(self._parameters):
            raise ValueError(f"parameter values for {sorted(values)}; declared are {sorted(self._parameters)}")
        parts = []
        for name, symbol in self._parameters.items():
            value = np.asarray(values[name], dtype=float)
            if value.size != symbol.numel() or (value.ndim == 2 and value.shape != symbol.shape):
                raise ValueError(f"parameter {name!r}: shape {value.shape}, declared {symbol.shape}")
            parts.append(np.reshape(value, symbol.shape).ravel(order="F"))
        return np.concatenate(parts)

    def _element_arguments(self, q, v, a, phases) -> ca.SX:
        """The columns ``(q; v; a)``, with the devices' numbers below each when there are devices and
        the columns' ``phases`` of the cycle below those when a device is clutched (:mod:`.devices`)."""
        if self.spring_values is None:
            return ca.vertcat(q, v, a)
        columns = [q, v, a, ca.repmat(self.spring_values, 1, q.shape[1])]
        if element_size(self.spring_bodies)[1]:
            columns.append(ca.DM(np.asarray(phases, dtype=float)).T)
        return ca.vertcat(*columns)

    def _lift(self, name: str, arguments: ca.SX) -> ca.SX:
        """Symbols standing for the dynamics (tau; grf) of each column of ``arguments`` (q; v; a)."""
        symbols = ca.SX.sym(name, self._dynamics.size1_out(0), arguments.shape[1])
        self._lifted.append((symbols, arguments))
        return symbols

    def _parameter_vector(self) -> ca.SX:
        return ca.vertcat(*[ca.vec(symbol) for symbol in self._parameters.values()])

    def evaluate(self, expression, trajectory: Trajectory, parameters: Mapping | None = None) -> np.ndarray:
        """Value of an expression of the decision variables and parameters at ``trajectory``
        (slacks at ``max(0, power)``) and the current :attr:`speed`."""
        return self.evaluate_packed(expression, self.initial_point(trajectory, parameters), parameters)

    def evaluate_packed(self, expression, x: np.ndarray, parameters: Mapping | None = None) -> np.ndarray:
        """Value of an expression at the packed variables ``x`` (e.g. a solution, slacks included)
        and the current :attr:`speed`."""
        function = ca.Function("evaluate", [self.variables(), self._parameter_vector()], self._expand(expression))
        return function(x, self.parameter_values(parameters)).full()

    # ------------------------------------------------------------------ constraints
    def add_constraint(self, expr, lower, upper) -> None:
        expr = ca.vec(expr)
        self._g.append(expr)
        self._lbg.append(np.broadcast_to(lower, (expr.shape[0],)).astype(float))
        self._ubg.append(np.broadcast_to(upper, (expr.shape[0],)).astype(float))

    def _constraints(self) -> None:
        model, st = self.model, self.settings
        h = self.half / st.nodes
        q, v, a = self.q, self.v, self.a
        dq = q[:, 1:] - q[:, :-1] - h * v[:, :-1] - h * h / 6.0 * (2.0 * a[:, :-1] + a[:, 1:])
        dv = v[:, 1:] - v[:, :-1] - 0.5 * h * (a[:, 1:] + a[:, :-1])
        self.add_constraint(dq / ca.repmat(self._scale_q, 1, self.n_nodes - 1), 0.0, 0.0)
        self.add_constraint(dv / self.scale_v[:, None], 0.0, 0.0)
        # Dynamic consistency: no residual actuator on the pelvis. The last node is the mirror of
        # the first (symmetry below), so its residuals are implied; repeating them would make the
        # constraint Jacobian rank-deficient.
        scale = np.array([self.weight, self.weight, self.weight * model.height])
        self.add_constraint(self.tau[:3, :-1] / scale[:, None], 0.0, 0.0)
        # Passive joints (the toe model's metatarsophalangeal joints): the generalized force is
        # the passive moment -k q - d v, nothing else.
        for name in model.passive_coordinate_names:
            j = self.names.index(name)
            passive = model.passive_law(q[j, :-1], v[j, :-1])
            self.add_constraint((self.tau[j, :-1] - passive) / (0.01 * self.weight), 0.0, 0.0)
        # Symmetry and average speed.
        perm = swap_legs(self.names)
        step = np.zeros(self.n_q)
        step[self.names.index("pelvis_tx")] = 1.0
        end_q = q[perm, 0] + step * self.speed_parameter * self.half
        self.add_constraint((q[:, -1] - end_q) / self._scale_q, 0.0, 0.0)
        self.add_constraint((v[:, -1] - v[perm, 0]) / self.scale_v, 0.0, 0.0)
        self.add_constraint((a[:, -1] - a[perm, 0]) / self.scale_a, 0.0, 0.0)
        # Start at the pelvis origin: removes the translational degeneracy.
        self.add_constraint(q[self.names.index("pelvis_tx"), 0], 0.0, 0.0)
        # Initial contact of the right foot at t = 0.
        heel = model.landmarks["foot_r"]["heel"]
        points = model.casadi_points({"heel_r": ("foot_r", heel)})
        _, vel = points(q[:, 0], v[:, 0])
        right = [i for i, (side, _, _) in enumerate(model.contact_points) if side == "r"]
        right_vertical = sum(self.grf[2 * i + 1, :] for i in right)
        # In body weights, like every force row: divided by the 20 N threshold itself, a 1 mm
        # change of the heel's height moved these rows by ~5 (Jacobian entries of 2000-6000) and a
        # start carrying 218 N at t = 0 began 9.9 away from feasibility (measured 2026-12-23).
        threshold = CONTACT_THRESHOLD_N / self.weight
        self.add_constraint(right_vertical[0] / self.weight, threshold, threshold)
        self.add_constraint(vel[1], -np.inf, 0.0)
        # The foot stays on the ground through loading response (no touch-and-go at t = 0).
        loading = right_vertical[1:round(0.2 * st.nodes) + 1]
        self.add_constraint(loading / self.weight, threshold, np.inf)
        # No flight phase.
        vertical = sum(self.grf[2 * i + 1, :-1] for i in range(self.grf.shape[0] // 2))
        self.add_constraint(vertical / self.weight, st.min_support, np.inf)

    # ------------------------------------------------------------------ variables
    def _pack(self, q, qd, qdd, s, half, design=None, extra=None):
        parts = [
            (np.asarray(q).T / self.scale_q[:, None]).ravel(order="F"),
            (np.asarray(qd).T / self.scale_v[:, None]).ravel(order="F"),
            (np.asarray(qdd).T / self.scale_a[:, None]).ravel(order="F"),
            [half],
        ]
        for block in self._blocks:
            values = np.asarray((extra or {}).get(block.name), dtype=float)
            if values.shape != block.symbol.shape:
                raise InputError(f"trajectory.extra[{block.name!r}]", values.shape, f"{block.symbol.shape} values")
            parts.append((values / block.scale[:, None]).ravel(order="F"))
        if self.S is not None:
            parts.append((np.asarray(s).T / self.scale_s).ravel(order="F"))
        if self.D is not None:
            if design is None or np.shape(design) != (self.D.shape[0],):
                raise InputError("trajectory.design", design, f"{self.D.shape[0]} design variable values")
            parts.append(np.asarray(design, dtype=float))
        return np.concatenate(parts)

    def variables(self):
        parts = [ca.vec(self.Q), ca.vec(self.V), ca.vec(self.A), self.half, *[ca.vec(b.symbol) for b in self._blocks]]
        if self.S is not None:
            parts.append(ca.vec(self.S))
        if self.D is not None:
            parts.append(self.D)
        return ca.vertcat(*parts)

    def bounds(self):
        lo_q = np.full(self.n_q, -np.inf)
        hi_q = np.full(self.n_q, np.inf)
        for i, name in enumerate(self.names):
            key = name[:-2] if name.endswith(("_r", "_l")) else name
            if key in RANGE_OF_MOTION:
                lo_q[i], hi_q[i] = RANGE_OF_MOTION[key]
        for name, (low, high) in self.actuation.coordinate_bounds().items():
            i = self.names.index(name)
            lo_q[i], hi_q[i] = max(lo_q[i], low), min(hi_q[i], high)
        ty = self.names.index("pelvis_ty")
        lo_q[ty], hi_q[ty] = 0.3 * self.model.standing_hip_height, 1.1 * self.model.standing_hip_height
        n = self.n_nodes
        lo_qs, hi_qs = np.tile(lo_q / self.scale_q, n), np.tile(hi_q / self.scale_q, n)
        lo_v, hi_v = np.tile(-VELOCITY_LIMIT / self.scale_v, n), np.tile(VELOCITY_LIMIT / self.scale_v, n)
        lo_a, hi_a = np.tile(-ACCELERATION_LIMIT / self.scale_a, n), np.tile(ACCELERATION_LIMIT / self.scale_a, n)
        t_lo, t_hi = self.settings.stride_time_bounds
        if self.stride_time is not None:
            t_lo = t_hi = self.stride_time
        lbx = [lo_qs, lo_v, lo_a, [t_lo / 2]]
        ubx = [hi_qs, hi_v, hi_a, [t_hi / 2]]
        for block in self._blocks:
            cols = block.symbol.shape[1]
            lbx.append(np.tile(block.lower / block.scale, cols))
            ubx.append(np.tile(block.upper / block.scale, cols))
        if self.S is not None:
            n_s = len(JOINT_NAMES) * n
            lbx.append(np.zeros(n_s))
            ubx.append(np.full(n_s, np.inf))
        if self.D is not None:
            lbx.append(self.spring_design.lower)
            ubx.append(self.spring_design.upper)
        return np.concatenate(lbx), np.concatenate(ubx)

    def initial_point(self, traj: Trajectory, parameters: Mapping | None = None) -> np.ndarray:
        """The packed variables of ``traj``, slacks at ``max(0, power) + 1e-3`` (W); with springs
        as parameters, their values are read from ``parameters["springs"]``."""
        power = self._numeric_power(traj, parameters)
        extra = {**self.actuation.initial_values(self, traj),
                 **initial_locks(self, traj, self.spring_numbers(traj, parameters)), **traj.extra} if self._blocks else {}
        return self._pack(traj.q, traj.qd, traj.qdd, np.maximum(power, 0.0) + 1e-3, traj.half_period, traj.design,
                          extra)

    def spring_numbers(self, traj: Trajectory, parameters: Mapping | None = None) -> np.ndarray | None:
        """The springs' numbers (six per spring; m, N/m) at ``traj`` and ``parameters``; None without springs."""
        if self.D is not None:
            return self.spring_design.values(traj.design)
        if self.spring_bodies:
            if parameters is None or "springs" not in parameters:
                raise ValueError("the springs' numbers are the parameter 'springs'; give its value")
            return np.asarray(parameters["springs"], dtype=float).ravel()
        return None

    def _numeric_power(self, traj: Trajectory, parameters: Mapping | None = None) -> np.ndarray:
        tau = self.model.inverse_dynamics(traj.q, traj.qd, traj.qdd, ground_contact=True)
        numbers = self.spring_numbers(traj, parameters)
        if numbers is not None:
            tau = tau + numeric_share(self, traj, numbers)
        joints = list(self.model.joint_columns)
        return tau[:, joints] * traj.qd[:, joints]

    def unpack(self, x: np.ndarray) -> Trajectory:
        n, nq = self.n_nodes, self.n_q
        block = nq * n
        q = x[:block].reshape((nq, n), order="F") * self.scale_q[:, None]
        v = x[block:2 * block].reshape((nq, n), order="F") * self.scale_v[:, None]
        a = x[2 * block:3 * block].reshape((nq, n), order="F") * self.scale_a[:, None]
        design = None if self.D is None else np.array(x[-self.D.shape[0]:], dtype=float)
        extra, start = {}, 3 * block + 1
        for variables in self._blocks:
            rows, cols = variables.symbol.shape
            values = x[start:start + rows * cols].reshape((rows, cols), order="F")
            extra[variables.name] = values * variables.scale[:, None]
            start += rows * cols
        return Trajectory(q.T.copy(), v.T.copy(), a.T.copy(), float(x[3 * block]), design, extra)

    # ------------------------------------------------------------------ objectives
    def midpoint_pelvis_residuals(self):
        """Pelvis residuals of the spline at the interval midpoints, in body weights (forces) and
        body weight times height (moment): a (3 x N) expression.

        The midpoint states are those of :func:`spline_midpoint`.
        """
        a = self.a
        midpoint = spline_midpoint(self.q[:, :-1], self.v[:, :-1], a[:, :-1], a[:, 1:], self.half / self.settings.nodes)
        tau = self._lift("midpoint_dynamics", self._element_arguments(*midpoint, column_phases(self, midpoints=True)))
        tau = tau[:self.n_q, :]
        scale = np.array([self.weight, self.weight, self.weight * self.model.height])
        return tau[:3, :] / scale[:, None]

    def reference_deviation(self, names, parameter: str):
        """Mean over the half cycle of the summed squared deviation (rad^2) of the coordinates
        ``names`` from reference curves, declared as the NLP parameter ``parameter``
        (``len(names)`` x nodes, values given to :meth:`solve`)."""
        rows = [self.names.index(n) for n in names]
        reference = self.parameter(parameter, len(rows), self.n_nodes)
        return self.trapezoid_mean(ca.sum1((self.q[rows, :] - reference) ** 2))

    def trapezoid_mean(self, per_node):
        """Mean over the half cycle of a (1 x nodes) expression, trapezoidal weights."""
        w = np.ones(self.n_nodes)
        w[0] = w[-1] = 0.5
        return ca.dot(ca.vec(per_node), w) / self.settings.nodes

    def positive_power(self):
        """Exact slack form of paper Eq. 2 (W): creates the slacks and their constraints."""
        self.S = ca.SX.sym("s", len(JOINT_NAMES), self.n_nodes)
        s = self.S * self.scale_s
        self.add_constraint((s - self.joint_power) / self.scale_s, 0.0, np.inf)
        return self.trapezoid_mean(ca.sum1(s))

    # ------------------------------------------------------------------ solve
    def solve(self, objective, guess: Trajectory, what: str, parameters: Mapping | None = None, *,
              second_order: bool = False):
        """Solve ``min objective`` from ``guess`` at :attr:`speed`, with the values of the
        declared parameters other than the speed in ``parameters``; returns (Trajectory, info dict).

        With ``second_order`` the converged point is also checked for the second-order sufficient
        conditions of a strict local minimum (:func:`.optimality.second_order_check`; about 5 s at
        50 nodes), reported in ``info["second_order"]``.

        Raises
        ------
        SolverError
            If IPOPT does not report ``Solve_Succeeded``.
        """
        x, info = self.solve_packed(objective, self.initial_point(guess, parameters), self.parameter_values(parameters),
                                    what, second_order=second_order)
        return self.unpack(x), info

    # ------------------------------------------------------------------ results
    def full_cycle(self, traj: Trajectory, solver: dict) -> Gait:
        """Mirror the half cycle into one full cycle (2N + 1 frames) and build the Gait."""
        perm = swap_legs(self.names)
        n = self.settings.nodes
        h = traj.half_period / n
        step = np.zeros(self.n_q)
        step[self.names.index("pelvis_tx")] = self.speed * traj.half_period
        q = np.vstack([traj.q, traj.q[1:, perm] + step])
        qd = np.vstack([traj.qd, traj.qd[1:, perm]])
        qdd = np.vstack([traj.qdd, traj.qdd[1:, perm]])
        time = np.arange(2 * n + 1) * h
        return Gait.from_motion(self.model, self.speed, time, q, qd, qdd, solver,
                                muscle_states=self.actuation.full_cycle_states(self, traj))


#: IPOPT's default initial barrier parameter (the Gauss-Newton stage's barrier problem unless
#: ``extra_ipopt`` sets ``mu_init``).
IPOPT_MU_INIT = 0.1
#: Relative change of the objective over :data:`GAUSS_NEWTON_STALL_ITERATIONS` iterations below
#: which the Gauss-Newton stage stops (measured 2026-12-23 at 1.3 m/s, docs/solver.md: 1e-3,
#: 1e-4, 1e-5 took the free-trunk start 18-23 Gauss-Newton and 21 exact iterations to the same
#: optimum, the normative start 17-26 and 24-33 to three neighbouring optima within 1 % of J).
GAUSS_NEWTON_STALL_CHANGE = 1e-4
GAUSS_NEWTON_STALL_ITERATIONS = 3
#: IPOPT statuses of the Gauss-Newton stage after which the exact stage continues from its point.
GAUSS_NEWTON_USABLE = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Exceeded")
#: Push of the warm-started exact stage from the bounds (IPOPT's ``warm_start_*_push``): small,
#: so that the point of the first stage is kept.
WARM_START_PUSH = 1e-9


def gauss_newton_stage_options(mu: float, max_iterations: int) -> dict:
    """IPOPT options of the Gauss-Newton stage: the barrier problem of ``mu`` (``mu_target``)
    solved to IPOPT's own tolerance for leaving it (10 mu), or until the objective changes by
    less than :data:`GAUSS_NEWTON_STALL_CHANGE` over :data:`GAUSS_NEWTON_STALL_ITERATIONS`
    iterations with the constraints met to 1e-3 (``Solved_To_Acceptable_Level``; the linear
    convergence of Gauss-Newton would otherwise take hundreds of iterations for the last digits,
    which the exact stage gets in a few)."""
    return {"ipopt.mu_init": mu, "ipopt.mu_target": mu, "ipopt.tol": 10.0 * mu, "ipopt.constr_viol_tol": 1e-4,
            "ipopt.max_iter": max_iterations,
            "ipopt.acceptable_tol": 1e20, "ipopt.acceptable_dual_inf_tol": 1e20, "ipopt.acceptable_compl_inf_tol": 1e20,
            "ipopt.acceptable_constr_viol_tol": 1e-3, "ipopt.acceptable_obj_change_tol": GAUSS_NEWTON_STALL_CHANGE,
            "ipopt.acceptable_iter": GAUSS_NEWTON_STALL_ITERATIONS}


@dataclass(frozen=True, eq=False)
class _Solvers:
    """The IPOPT solvers of one objective: the exact stage and, for a least-squares objective
    with ``gauss_newton_start``, the Gauss-Newton stage before it."""

    objective: object
    constraints: int
    exact: ca.Function
    gauss_newton: ca.Function | None


_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")


def load_ipopt_single_threaded() -> None:
    """Load CasADi's IPOPT plugin with its bundled OpenBLAS/OpenMP on one thread.

    The problem has several local optima, and a different number of BLAS threads changes the
    floating-point summation order enough to end in a different one (measured: 62.0 W against
    109.9 W at 1.3 m/s). One thread makes a solve the same on every machine. OpenBLAS and OpenMP
    read their thread count once, when the plugin is first loaded, so the variables are set for
    that moment only and restored afterwards (the user's other libraries are unaffected). It runs
    before every solver is built (a one-variable problem, about 2 ms; the plugin stays
    loaded after the first); if CasADi's IPOPT was already loaded before walkassist's first
    solve, it has no effect.
    """
    saved = {name: os.environ.get(name) for name in _THREAD_VARIABLES}
    try:
        for name in _THREAD_VARIABLES:
            os.environ[name] = "1"
        x = ca.SX.sym("x")
        ca.nlpsol("load", "ipopt", {"x": x, "f": x * x},
                  {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False})
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _hint(status: str) -> str:
    hints = {
        "Maximum_Iterations_Exceeded": "raise max_iterations or start from a better initial guess",
        "Infeasible_Problem_Detected": "bounds or constraints cannot all hold; check speed, body size and bounds",
        "Restoration_Failed": "the initial guess is far from feasible; try continuation from a nearby speed",
        "Maximum_CpuTime_Exceeded": "raise the time limit",
        "Solved_To_Acceptable_Level": "converged only to the acceptable tolerance; tighten the mesh or raise max_iterations",
    }
    return hints.get(status, "see the IPOPT documentation for this status")
