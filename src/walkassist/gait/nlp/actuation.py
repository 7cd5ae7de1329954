"""How a gait NLP's joint moments are produced: the actuation, behind a narrow interface.

The transcription (:class:`~.collocation.HalfCycleProblem`) leaves the joint rows of the inverse
dynamics, ``tau_j = ID_j(q, v, a) - (the devices' share)``, free: the net joint moments a person
must produce. An actuation says what produces them and at what cost:

* it may declare its own variables on the problem (:meth:`~.collocation.HalfCycleProblem.add_variables`,
  e.g. muscle activations and tendon forces at every node), placed after the kinematic variables;
* it may add constraints (:meth:`~.collocation.HalfCycleProblem.add_constraint`), e.g. that the
  muscles' moments equal ``tau_j`` and their activation dynamics;
* it gives the initial values of its variables for a start (:meth:`Actuation.initial_values`) and
  their values at a solution for the gait's record (:meth:`Actuation.record`).

Cost terms that need the actuation's variables (activations, a metabolic rate) read them from the
problem by name (:meth:`~.collocation.HalfCycleProblem.variable`). :class:`JointTorques`, ideal
joint torques, needs nothing of the three: the free joint rows are the torques.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np


class Actuation:
    """The actuation of a gait NLP (module docstring); the base class declares nothing.

    Attributes
    ----------
    name : str
        The actuation's name in ``Gait.solver`` and the study configuration.
    """

    name: ClassVar[str]

    def add_to(self, problem) -> None:
        """Declare the actuation's variables and constraints on ``problem`` (called once, after the
        kinematic variables, the dynamics and the problem's own constraints)."""

    def initial_values(self, problem, trajectory) -> dict[str, np.ndarray]:
        """Initial values (physical units) of the actuation's variables for the start ``trajectory``,
        by variable name; values missing here come from ``trajectory.extra``."""
        return {}

    def record(self, problem, trajectory) -> dict:
        """What the gait's ``solver["actuation"]`` keeps of a solution (JSON-ready)."""
        return {"name": self.name}

    def full_cycle_states(self, problem, trajectory) -> dict | None:
        """The actuation's variables over the full cycle for the gait's ``muscle_states`` (frames
        x rows, by name), or None (nothing to keep)."""
        return None

    def ipopt_options(self) -> dict:
        """IPOPT options the actuation's NLP needs (none by default); a problem's settings
        (``CollocationSettings.extra_ipopt``) override them."""
        return {}

    def coordinate_bounds(self) -> dict[str, tuple[float, float]]:
        """Bounds on coordinates (name -> (lower, upper), rad or m) that the actuation needs on top
        of the problem's ranges of motion (the intersection is used)."""
        return {}

    def torque_joints(self, model) -> tuple[str, ...]:
        """The joints driven by ideal torques (the effort term's joints): all of them by default."""
        return tuple(model.joint_names)

    def key(self) -> tuple:
        """What identifies the actuation in the key of a built NLP (:class:`~.cache.NLPCache`)."""
        return (self.name,)


class JointTorques(Actuation):
    """Ideal joint torques: every actuated joint's moment is free (the paper's body)."""

    name = "torques"
