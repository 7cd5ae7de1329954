"""Several half-cycle problems solved as one NLP, coupled by design variables they share.

Notes
-----
The gaits at speeds ``v_1 .. v_n`` keep their own decision variables and constraints
(:class:`.collocation.HalfCycleProblem`); the springs' design variables ``d`` are one vector that
enters every problem's dynamics (``theta = M d + c``). The objective is the mean of the problems'
objectives,

    J(x_1, .., x_n, d) = (1/n) sum_i J_i(x_i, d),

so for a fixed ``d`` each gait is the optimum of its own problem, and ``d`` trades the speeds off
as the paper's general design (Eq. 5, the mean of Eq. 2 over the speeds) does. The Lagrangian's
Hessian is assembled from the one small dynamics function over the columns of every problem
(:mod:`.lifted`): the coupling adds only the ``d`` rows and columns.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from .collocation import CollocationNLP, HalfCycleProblem, Trajectory


class CoupledProblems(CollocationNLP):
    """Half-cycle problems with shared spring design variables, as one NLP.

    Parameters
    ----------
    problems : sequence of HalfCycleProblem
        Built with the same ``spring_design`` and ``design_symbol``, and with their objectives'
        constraints already added (e.g. :func:`.predict.prediction_objective`): the coupled NLP
        takes their constraints as they are when it is made.

    Attributes
    ----------
    problems : tuple of HalfCycleProblem
    D : casadi.SX
        The shared design variables, the last entries of :meth:`variables`.
    """

    def __init__(self, problems: Sequence[HalfCycleProblem]):
        problems = tuple(problems)
        if not problems or any(p.D is None for p in problems):
            raise ValueError("coupled problems need at least one problem, each with spring design variables")
        design = problems[0].D
        if any(p.D is not design or p.spring_design != problems[0].spring_design for p in problems):
            raise ValueError("coupled problems must share one spring design and its design symbol")
        super().__init__(problems[0].settings, problems[0]._dynamics)
        self.problems = problems
        self.D = design
        self.spring_design = problems[0].spring_design
        self._n_design = design.shape[0]
        for p in problems:
            self._lifted += p._lifted
            self._g += p._g
            self._lbg += p._lbg
            self._ubg += p._ubg

    def _ipopt_options(self) -> dict:
        options = {}
        for problem in self.problems:
            options.update(problem._ipopt_options())
        return options

    def objective(self, objectives) -> ca.SX:
        """The mean of the problems' objectives (one per problem, in order)."""
        if len(objectives) != len(self.problems):
            raise ValueError(f"{len(objectives)} objectives for {len(self.problems)} problems")
        return sum(objectives) / len(self.problems)

    def variables(self) -> ca.SX:
        own = [p.variables()[:-self._n_design] for p in self.problems]
        return ca.vertcat(*own, self.D)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        bounds = [p.bounds() for p in self.problems]
        lower = [b[0][:-self._n_design] for b in bounds] + [np.asarray(self.spring_design.lower)]
        upper = [b[1][:-self._n_design] for b in bounds] + [np.asarray(self.spring_design.upper)]
        return np.concatenate(lower), np.concatenate(upper)

    def _parameter_vector(self) -> ca.SX:
        return ca.vertcat(*[p._parameter_vector() for p in self.problems])

    def solve(self, objective, guesses: Sequence[Trajectory], design, what: str,
              parameters: Sequence[Mapping] | None = None) -> tuple[list[Trajectory], list[np.ndarray], dict]:
        """Solve ``min objective`` from one guess per problem and the design ``design``, each
        problem at its :attr:`~.collocation.HalfCycleProblem.speed` with its ``parameters``.

        Returns
        -------
        trajectories : list of Trajectory
            One per problem, each with the solved ``design``.
        packed : list of ndarray
            Each problem's packed solution (its variables, slacks and the design), for
            :meth:`~.collocation.HalfCycleProblem.evaluate_packed`.
        info : dict
            IPOPT's status, iterations, time (s) and objective.

        Raises
        ------
        SolverError
            If IPOPT does not report ``Solve_Succeeded``.
        """
        parameters = list(parameters) if parameters is not None else [None] * len(self.problems)
        if len(guesses) != len(self.problems) or len(parameters) != len(self.problems):
            raise ValueError(f"one guess and one parameter set per problem ({len(self.problems)})")
        design = np.asarray(design, dtype=float)
        x0, p = [], []
        for problem, guess, values in zip(self.problems, guesses, parameters):
            guess = Trajectory(guess.q, guess.qd, guess.qdd, guess.half_period, design, guess.extra)
            x0.append(problem.initial_point(guess, values)[:-self._n_design])
            p.append(problem.parameter_values(values))
        x, info = self.solve_packed(objective, np.concatenate(x0 + [design]), np.concatenate(p), what)
        solved_design = np.array(x[-self._n_design:], dtype=float)
        packed, offset = [], 0
        for part in x0:
            packed.append(np.concatenate([x[offset:offset + part.size], solved_design]))
            offset += part.size
        return [problem.unpack(xk) for problem, xk in zip(self.problems, packed)], packed, info
