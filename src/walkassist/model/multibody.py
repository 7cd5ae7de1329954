"""Planar rigid-body tree: kinematics, inverse dynamics and mass matrix, written once.

Every routine here takes coordinates as *columns* (one entry per coordinate, each a NumPy array
of shape ``(frames,)`` or a CasADi scalar expression) and uses only arithmetic and the functions
of :mod:`walkassist.core.backend`, so the same code serves the vectorized NumPy path and the CasADi
symbolic path of the trajectory optimization.

Conventions
-----------
Ground frame: x forward, y up, z out of the sagittal plane (to the subject's right), so a
positive rotation turns +x towards +y. The root body (pelvis) has three coordinates: the ground
position of its origin (``tx``, ``ty``) and its angle ``tilt``. Every other body hangs from its
parent by one revolute joint; its angle is ``theta_child = theta_parent + s * q`` with axis sign
``s = +1`` (rotation about +z) or ``-1`` (about -z). Vectors are pairs ``(x, y)`` of columns; the
planar cross product is ``a x b = a_x b_y - a_y b_x``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from ..core import backend as B


@dataclass(frozen=True)
class Body:
    """One rigid body of the tree (SI units, body frame).

    Attributes
    ----------
    name : str
    parent : int
        Index of the parent body, -1 for the root.
    coordinate : int
        Index of the coordinate of the joint to the parent (for the root: index of ``tilt``).
    joint_in_parent : tuple of float
        Position of the joint (this body's origin) in the parent's frame, m.
    axis_sign : float
        +1 for a rotation about +z, -1 about -z.
    mass : float
        kg.
    com : tuple of float
        Centre of mass in this body's frame, m.
    inertia : float
        Moment of inertia about the centre of mass, about z, kg m^2.
    """

    name: str
    parent: int
    coordinate: int
    joint_in_parent: tuple[float, float]
    axis_sign: float
    mass: float
    com: tuple[float, float]
    inertia: float


@dataclass(frozen=True)
class Tree:
    """A planar tree whose root has coordinates ``(tx, ty, tilt)`` = indices ``root_coordinates``.

    Bodies are ordered so that a parent always precedes its children.
    """

    bodies: tuple[Body, ...]
    n_coordinates: int
    root_coordinates: tuple[int, int, int] = (0, 1, 2)
    gravity: float = 9.81
    chains: tuple[tuple[int, ...], ...] = field(init=False, repr=False)

    def __post_init__(self):
        chains = []
        for i, body in enumerate(self.bodies):
            if body.parent >= i:
                raise ValueError(f"body {body.name!r}: parent must precede child")
            chain = [i]
            while self.bodies[chain[-1]].parent >= 0:
                chain.append(self.bodies[chain[-1]].parent)
            chains.append(tuple(reversed(chain)))
        object.__setattr__(self, "chains", tuple(chains))

    def index(self, name: str) -> int:
        for i, body in enumerate(self.bodies):
            if body.name == name:
                return i
        raise KeyError(name)


@dataclass
class BodyState:
    """Pose and motion of one body's origin: angle (rad), angular velocity and acceleration,
    origin position (m), velocity and acceleration, each as columns."""

    theta: object
    cos: object
    sin: object
    omega: object = 0.0
    alpha: object = 0.0
    position: tuple = (0.0, 0.0)
    velocity: tuple = (0.0, 0.0)
    acceleration: tuple = (0.0, 0.0)

    def rotate(self, r):
        """Ground-frame components of the body-frame vector ``r``."""
        return (self.cos * r[0] - self.sin * r[1], self.sin * r[0] + self.cos * r[1])


def _is_zero(x) -> bool:
    return isinstance(x, float) and x == 0.0


def forward_kinematics(tree: Tree, q: Sequence, qd: Sequence | None = None, qdd: Sequence | None = None):
    """Pose (and optionally velocity, acceleration) of every body origin.

    Parameters
    ----------
    tree : Tree
    q, qd, qdd : sequence of columns
        Coordinates (m, rad), their rates and accelerations. ``qd``/``qdd`` may be None.

    Returns
    -------
    list of BodyState
        In the order of ``tree.bodies``.

    Notes
    -----
    Recursion from the root: ``theta_c = theta_p + s q_j``, ``omega_c = omega_p + s qd_j``,
    ``alpha_c = alpha_p + s qdd_j`` and, with ``r = R(theta_p) d`` the joint offset in ground,
    ``p_c = p_p + r``, ``v_c = v_p + omega_p z x r``, ``a_c = a_p + alpha_p z x r - omega_p^2 r``.
    """
    tx, ty, tilt = tree.root_coordinates
    states: list[BodyState] = []
    for body in tree.bodies:
        k = body.coordinate
        if body.parent < 0:
            theta = body.axis_sign * q[tilt]
            st = BodyState(theta, B.cos(theta), B.sin(theta), position=(q[tx], q[ty]))
            if qd is not None:
                st.omega = body.axis_sign * qd[tilt]
                st.velocity = (qd[tx], qd[ty])
            if qdd is not None:
                st.alpha = body.axis_sign * qdd[tilt]
                st.acceleration = (qdd[tx], qdd[ty])
        else:
            p = states[body.parent]
            theta = p.theta + body.axis_sign * q[k]
            r = p.rotate(body.joint_in_parent)
            st = BodyState(theta, B.cos(theta), B.sin(theta),
                           position=(p.position[0] + r[0], p.position[1] + r[1]))
            if qd is not None:
                st.omega = p.omega + body.axis_sign * qd[k]
                st.velocity = (p.velocity[0] - p.omega * r[1], p.velocity[1] + p.omega * r[0])
            if qdd is not None:
                st.alpha = p.alpha + body.axis_sign * qdd[k]
                w2 = p.omega * p.omega
                st.acceleration = (p.acceleration[0] - p.alpha * r[1] - w2 * r[0],
                                   p.acceleration[1] + p.alpha * r[0] - w2 * r[1])
        states.append(st)
    return states


def point_kinematics(state: BodyState, point):
    """Ground position, velocity and acceleration of a point fixed in a body.

    Notes
    -----
    With ``r = R(theta) point``: ``p = p_o + r``, ``v = v_o + omega z x r``,
    ``a = a_o + alpha z x r - omega^2 r``.
    """
    r = state.rotate(point)
    pos = (state.position[0] + r[0], state.position[1] + r[1])
    vel = (state.velocity[0] - state.omega * r[1], state.velocity[1] + state.omega * r[0])
    w2 = state.omega * state.omega
    acc = (state.acceleration[0] - state.alpha * r[1] - w2 * r[0],
           state.acceleration[1] + state.alpha * r[0] - w2 * r[1])
    return pos, vel, acc


@dataclass(frozen=True)
class AppliedLoad:
    """A force (ground frame, N) applied at a point fixed in a body (body frame, m), plus an
    optional pure moment about z (N m). Entries are columns or constants."""

    body: int
    point: tuple
    force: tuple
    moment: object = 0.0


def inverse_dynamics(tree: Tree, q, qd, qdd, loads: Sequence[AppliedLoad] = ()):
    """Generalized forces that produce ``qdd`` at ``(q, qd)`` under gravity and ``loads``.

    Returns
    -------
    list of columns
        One per coordinate: for joints the moment (N m) the parent applies to the child about the
        joint axis; for the root, the residual force (N, N) and moment about its origin (N m).

    Notes
    -----
    Backward recursion over subtrees (Newton-Euler). For body ``b`` with centre of mass ``c_b``,
    ``f_b = m_b (a_cb - g) - sum F_ext`` and, about the body origin ``o_b``,
    ``n_b = I_b alpha_b + (c_b - o_b) x m_b (a_cb - g) - sum (p_e - o_b) x F_e - sum M_e``.
    Subtree totals: ``F_b = f_b + sum_children F_c``,
    ``N_b = n_b + sum_children [N_c + (o_c - o_b) x F_c]``. The joint moment of coordinate
    ``q_j`` (joint at ``o_c``) is ``tau_j = s_c N_c``; the root residuals are ``(F_root, s N_root)``.
    """
    states = forward_kinematics(tree, q, qd, qdd)
    g = tree.gravity
    n = len(tree.bodies)
    force = [None] * n
    moment = [None] * n
    for i, (body, st) in enumerate(zip(tree.bodies, states)):
        c, _, a = point_kinematics(st, body.com)
        fx = body.mass * a[0]
        fy = body.mass * (a[1] + g)
        rx, ry = c[0] - st.position[0], c[1] - st.position[1]
        mz = body.inertia * st.alpha + rx * fy - ry * fx
        force[i] = [fx, fy]
        moment[i] = mz
    for load in loads:
        st = states[load.body]
        r = st.rotate(load.point)
        force[load.body][0] = force[load.body][0] - load.force[0]
        force[load.body][1] = force[load.body][1] - load.force[1]
        moment[load.body] = moment[load.body] - (r[0] * load.force[1] - r[1] * load.force[0])
        if not _is_zero(load.moment):
            moment[load.body] = moment[load.body] - load.moment
    tau = [0.0] * tree.n_coordinates
    for i in range(n - 1, -1, -1):
        body = tree.bodies[i]
        if body.parent >= 0:
            tau[body.coordinate] = body.axis_sign * moment[i]
            p = body.parent
            rx = states[i].position[0] - states[p].position[0]
            ry = states[i].position[1] - states[p].position[1]
            fx, fy = force[i]
            force[p][0] = force[p][0] + fx
            force[p][1] = force[p][1] + fy
            moment[p] = moment[p] + moment[i] + rx * fy - ry * fx
        else:
            tx, ty, tilt = tree.root_coordinates
            tau[tx], tau[ty] = force[i]
            tau[tilt] = body.axis_sign * moment[i]
    return tau


def point_jacobian(tree: Tree, states, body: int, point):
    """Jacobian of a body-fixed point's ground position with respect to the coordinates.

    Returns
    -------
    list of (dx/dq_k, dy/dq_k) pairs, one per coordinate (``(0.0, 0.0)`` outside the chain),
    and the angular Jacobian as a list of ``d theta_body / d q_k`` (constants).

    Notes
    -----
    Translation coordinates give unit vectors; a rotation coordinate ``q_k`` whose joint sits at
    ``o_k`` gives ``s_k z x (p - o_k) = s_k (-(p_y - o_ky), p_x - o_kx)``.
    """
    tx, ty, tilt = tree.root_coordinates
    pos, _, _ = point_kinematics(states[body], point)
    jac = [(0.0, 0.0)] * tree.n_coordinates
    ang = [0.0] * tree.n_coordinates
    for j in tree.chains[body]:
        b = tree.bodies[j]
        o = states[j].position
        k = tilt if b.parent < 0 else b.coordinate
        s = b.axis_sign
        jac[k] = (-s * (pos[1] - o[1]), s * (pos[0] - o[0]))
        ang[k] = s
        if b.parent < 0:
            jac[tx] = (1.0, 0.0)
            jac[ty] = (0.0, 1.0)
    return jac, ang


def mass_matrix(tree: Tree, q):
    """Joint-space mass matrix as a nested list of columns, ``M[i][j]`` (SI units).

    Notes
    -----
    ``M = sum_b m_b J_b^T J_b + I_b w_b^T w_b`` with ``J_b`` the centre-of-mass Jacobian and
    ``w_b`` the angular Jacobian of body ``b``.
    """
    states = forward_kinematics(tree, q)
    n = tree.n_coordinates
    m = [[0.0] * n for _ in range(n)]
    for i, body in enumerate(tree.bodies):
        jac, ang = point_jacobian(tree, states, i, body.com)
        active = [k for k in range(n) if not (_is_zero(jac[k][0]) and _is_zero(jac[k][1]) and ang[k] == 0.0)]
        for a in active:
            for b in active:
                m[a][b] = m[a][b] + body.mass * (jac[a][0] * jac[b][0] + jac[a][1] * jac[b][1]) + body.inertia * ang[a] * ang[b]
    return m


def energy(tree: Tree, q, qd):
    """Kinetic and gravitational potential energy (J), as two columns.

    Notes
    -----
    ``T = sum 1/2 m_b |v_cb|^2 + 1/2 I_b omega_b^2`` and ``V = sum m_b g y_cb``.
    """
    states = forward_kinematics(tree, q, qd)
    kinetic = 0.0
    potential = 0.0
    for body, st in zip(tree.bodies, states):
        c, v, _ = point_kinematics(st, body.com)
        kinetic = kinetic + 0.5 * body.mass * (v[0] * v[0] + v[1] * v[1]) + 0.5 * body.inertia * st.omega * st.omega
        potential = potential + body.mass * tree.gravity * c[1]
    return kinetic, potential
