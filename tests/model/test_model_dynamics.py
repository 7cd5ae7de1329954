"""Dynamics of the body model against independent references and physical invariants.

* Pinocchio's RNEA and CRBA on the same model, built here from our parameters;
* the inverse/forward dynamics round trip;
* energy and momentum conservation of the passive free-floating model in simulation;
* agreement of the NumPy and CasADi evaluations of the one model definition;
* point Jacobians against finite differences.

Each test that takes the ``model`` fixture runs on the 9-body model and on the toe model.
"""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from walkassist import HumanModel, PointForce

N_STATES = 60
#: Agreement with Pinocchio, relative to the norm of the generalized-force vector (the accuracy required: 1e-9).
RTOL_PIN = 1e-9


@pytest.fixture(params=[False, True], ids=["9-body", "toes"])
def model(request) -> HumanModel:
    """The default body, without and with the toe segments."""
    return HumanModel(toes=request.param)


# ---------------------------------------------------------------------- helpers
def random_states(model, rng, frames=N_STATES):
    """Seeded states of walking-like magnitude: q (m, rad), qd (m/s, rad/s), qdd (m/s^2, rad/s^2)."""
    names = model.coordinate_names
    n = len(names)
    translation = np.array([name in ("pelvis_tx", "pelvis_ty") for name in names])
    q = rng.uniform(-1.2, 1.2, (frames, n))
    q[:, names.index("pelvis_tx")] = rng.uniform(-1.0, 1.0, frames)
    q[:, names.index("pelvis_ty")] = rng.uniform(0.7, 1.1, frames)
    qd = rng.normal(0.0, 1.0, (frames, n)) * np.where(translation, 1.5, 3.0)
    qdd = rng.normal(0.0, 1.0, (frames, n)) * np.where(translation, 10.0, 30.0)
    return q, qd, qdd


def contact_heights(model, q, qd=None):
    """Heights (m) and velocities (m/s) of every contact point, shape (frames, points[, 2])."""
    heights, velocities = [], []
    for side, name, point in model.contact_points:
        pos, vel, _ = model.point_kinematics(model.contact_body(side, name), point, q, qd)
        heights.append(pos[:, 1])
        velocities.append(vel)
    return np.column_stack(heights), np.stack(velocities, axis=1)


def near_ground(model, q, rng):
    """Shift pelvis_ty so that the lowest contact point penetrates by -3 to +6 mm."""
    q = q.copy()
    heights, _ = contact_heights(model, q)
    q[:, model.coordinate_names.index("pelvis_ty")] += -heights.min(axis=1) - rng.uniform(-3e-3, 6e-3, len(q))
    return q


def pinocchio_model(model: HumanModel):
    """Pinocchio model of ``model`` and the map from our coordinates to Pinocchio's ``q`` indices.

    The root is PX -> PY -> R(z) with two massless intermediate bodies; a joint with axis sign
    -1 is a revolute joint about -z, so its coordinate and moment have our sign directly.
    """
    tree = model.tree
    pm = pin.Model()
    pm.gravity = pin.Motion(np.array([0.0, -model.gravity, 0.0]), np.zeros(3))
    tx, ty, tilt = tree.root_coordinates
    coordinate_of_joint = {}

    def revolute(sign):
        return pin.JointModelRZ() if sign > 0 else pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, -1.0]))

    jx = pm.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "root_tx")
    jy = pm.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "root_ty")
    coordinate_of_joint[jx], coordinate_of_joint[jy] = tx, ty
    # Depth-first order: Pinocchio's CRBA needs every subtree on contiguous velocity indices.
    children = {i: [c for c, b in enumerate(tree.bodies) if b.parent == i] for i in range(-1, len(tree.bodies))}
    order, stack = [], list(reversed(children[-1]))
    while stack:
        i = stack.pop()
        order.append(i)
        stack.extend(reversed(children[i]))
    joint_of_body = {}
    for i in order:
        body = tree.bodies[i]
        if body.parent < 0:
            parent, placement, k = jy, pin.SE3.Identity(), tilt
        else:
            parent = joint_of_body[body.parent]
            placement = pin.SE3(np.eye(3), np.array([*body.joint_in_parent, 0.0]))
            k = body.coordinate
        j = pm.addJoint(parent, revolute(body.axis_sign), placement, body.name)
        # Ixx, Iyy do not enter planar motion; any positive value will do.
        inertia = pin.Inertia(body.mass, np.array([*body.com, 0.0]), np.eye(3) * body.inertia)
        pm.appendBodyToJoint(j, inertia, pin.SE3.Identity())
        joint_of_body[i] = j
        coordinate_of_joint[j] = k
    index = np.empty(tree.n_coordinates, dtype=int)
    for j, k in coordinate_of_joint.items():
        index[k] = pm.joints[j].idx_q
    assert pm.nq == pm.nv == tree.n_coordinates
    return pm, index, {name: joint_of_body[i] for i, name in enumerate(model.body_names)}


class Pinocchio:
    """Pinocchio's RNEA/CRBA evaluated frame by frame in our coordinate order."""

    def __init__(self, model):
        self.model, self.index, self.joint = pinocchio_model(model)
        self.data = self.model.createData()

    def _to_pin(self, x):
        out = np.empty_like(x)
        out[self.index] = x
        return out

    def rnea(self, q, qd, qdd, loads=()):
        """``loads``: list of (body, point in body frame, ground force, moment) for this frame."""
        qp = self._to_pin(q)
        fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            fext.append(pin.Force.Zero())
        if loads:
            pin.forwardKinematics(self.model, self.data, qp)
            for body, point, force, moment in loads:
                j = self.joint[body]
                rt = self.data.oMi[j].rotation.T
                # Spatial force in the joint's local frame, about the joint origin.
                f_local = rt @ np.array([force[0], force[1], 0.0])
                n_local = np.cross(np.array([point[0], point[1], 0.0]), f_local) + rt @ np.array([0.0, 0.0, moment])
                fext[j] = fext[j] + pin.Force(f_local, n_local)
        tau = pin.rnea(self.model, self.data, qp, self._to_pin(qd), self._to_pin(qdd), fext)
        return tau[self.index]

    def crba(self, q):
        m = pin.crba(self.model, self.data, self._to_pin(q))
        m = np.triu(m) + np.triu(m, 1).T
        return m[np.ix_(self.index, self.index)]


def assert_rel_close(actual, expected, rtol, scale=None):
    """Row-wise: ``|actual - expected| <= rtol * |expected|`` (or ``rtol * scale``)."""
    actual, expected = np.atleast_2d(actual), np.atleast_2d(expected)
    err = np.linalg.norm(actual - expected, axis=1)
    ref = np.linalg.norm(expected, axis=1) if scale is None else np.broadcast_to(scale, err.shape)
    worst = np.argmax(err / ref)
    assert np.all(err <= rtol * ref), (
        f"frame {worst}: relative error {err[worst] / ref[worst]:.3e} > {rtol:g}\n"
        f"actual   {actual[worst]}\nexpected {expected[worst]}")


@pytest.fixture
def reference(model):
    return Pinocchio(model)


# ---------------------------------------------------------------------- against Pinocchio
@pytest.mark.parametrize("height, mass, gravity", [(1.70, 70.0, 9.81), (1.52, 48.0, 9.81), (1.95, 110.0, 0.0)])
def test_inverse_dynamics_equals_pinocchio_rnea(height, mass, gravity, rng):
    model = HumanModel(height=height, mass=mass, gravity=gravity)
    ref = Pinocchio(model)
    q, qd, qdd = random_states(model, rng)
    tau = model.inverse_dynamics(q, qd, qdd)
    expected = np.array([ref.rnea(*s) for s in zip(q, qd, qdd)])
    assert_rel_close(tau, expected, RTOL_PIN)


def test_gravity_only_equals_pinocchio(model, reference, rng):
    """At rest (qd = qdd = 0) only gravity acts: checks mass and centre-of-mass placement alone."""
    q, _, _ = random_states(model, rng)
    zero = np.zeros_like(q)
    expected = np.array([reference.rnea(s, z, z) for s, z in zip(q, zero)])
    assert_rel_close(model.inverse_dynamics(q, zero, zero), expected, RTOL_PIN)
    # The vertical root residual at rest is the weight, whatever the posture.
    np.testing.assert_allclose(model.inverse_dynamics(q, zero, zero)[:, 1], model.mass * model.gravity, rtol=1e-12)


def test_inverse_dynamics_with_point_forces_equals_pinocchio(model, reference, rng):
    q, qd, qdd = random_states(model, rng)
    n = len(q)
    bodies = ("foot_r", "shank_l", "thigh_r", "trunk", "head", "pelvis")
    loads = [PointForce(body, rng.uniform(-0.3, 0.3, (n, 2)), rng.normal(0.0, 300.0, (n, 2)),
                        rng.normal(0.0, 20.0, n) if i % 2 else 0.0)
             for i, body in enumerate(bodies)]
    # A constant force given as shape (2,) and applied twice to the same body.
    loads.append(PointForce("foot_r", (0.1, -0.05), (40.0, 700.0)))
    tau = model.inverse_dynamics(q, qd, qdd, external_forces=loads)
    expected = []
    for f in range(n):
        frame_loads = [(l.body, np.broadcast_to(l.point, (n, 2))[f], np.broadcast_to(l.force, (n, 2))[f],
                        float(np.broadcast_to(l.moment, (n,))[f])) for l in loads]
        expected.append(reference.rnea(q[f], qd[f], qdd[f], frame_loads))
    assert_rel_close(tau, np.array(expected), RTOL_PIN)
    # The loads must matter at the tested magnitude, or the comparison above proves nothing.
    assert np.min(np.linalg.norm(tau - model.inverse_dynamics(q, qd, qdd), axis=1)) > 1.0


def test_ground_contact_equals_pinocchio_with_contact_loads(model, reference, rng):
    q, qd, qdd = random_states(model, rng)
    q = near_ground(model, q, rng)
    qd = 0.1 * qd  # foot speeds of a few 0.1 m/s near the ground, as in stance
    grf = model.contact_forces(q, qd)
    tau = model.inverse_dynamics(q, qd, qdd, ground_contact=True)
    expected = []
    for f in range(len(q)):
        loads = [(model.contact_body(side, name), point, grf[f"{side}_{name}"][f], 0.0)
                 for side, name, point in model.contact_points]
        expected.append(reference.rnea(q[f], qd[f], qdd[f], loads))
    assert_rel_close(tau, np.array(expected), RTOL_PIN)
    total = sum(grf.values())
    assert np.max(total[:, 1]) > model.mass * model.gravity, "states must include substantial contact"


def test_mass_matrix_equals_pinocchio_crba(model, reference, rng):
    q, _, _ = random_states(model, rng)
    m = model.mass_matrix(q)
    for f in range(len(q)):
        expected = reference.crba(q[f])
        np.testing.assert_allclose(m[f], expected, rtol=0, atol=RTOL_PIN * np.linalg.norm(expected))
    np.testing.assert_allclose(m, np.swapaxes(m, 1, 2), rtol=0, atol=1e-13)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    # The translational block is the total mass.
    np.testing.assert_allclose(m[:, :2, :2], np.broadcast_to(model.mass * np.eye(2), (len(q), 2, 2)), atol=1e-12)


# ---------------------------------------------------------------------- round trip
@pytest.mark.parametrize("ground_contact", [False, True])
def test_forward_then_inverse_dynamics_round_trip(model, rng, ground_contact):
    q, qd, _ = random_states(model, rng)
    if ground_contact:
        q = near_ground(model, q, rng)
        qd = 0.1 * qd
    n = len(q)
    tau = rng.normal(0.0, 1.0, q.shape) * np.r_[300.0, 300.0, 100.0, np.full(q.shape[1] - 3, 100.0)]
    loads = [PointForce("shank_r", (0.02, -0.2), rng.normal(0.0, 200.0, (n, 2)), rng.normal(0.0, 5.0, n))]
    qdd = model.forward_dynamics(q, qd, tau, external_forces=loads, ground_contact=ground_contact)
    back = model.inverse_dynamics(q, qd, qdd, external_forces=loads, ground_contact=ground_contact)
    assert_rel_close(back, tau, 1e-9)


# ---------------------------------------------------------------------- conservation laws
def _simulate_passive(model, q0, qd0, duration):
    """Integrate the unactuated, contact-free model (all generalized forces zero)."""
    n = len(model.coordinate_names)
    zero = np.zeros((1, n))

    def rhs(_, x):
        qdd = model.forward_dynamics(x[None, :n], x[None, n:], zero)[0]
        return np.concatenate([x[n:], qdd])

    t = np.linspace(0.0, duration, 41)
    sol = solve_ivp(rhs, (0.0, duration), np.concatenate([q0, qd0]), method="DOP853",
                    t_eval=t, rtol=1e-10, atol=1e-10)
    assert sol.success, sol.message
    return sol.t, sol.y[:n].T, sol.y[n:].T


def _momenta(model, q, qd):
    """Linear momentum (N s, shape (frames, 2)) and angular momentum about the ground origin (N m s)."""
    linear = np.zeros((len(q), 2))
    angular = np.zeros(len(q))
    for body in model.tree.bodies:
        pos, vel, _ = model.point_kinematics(body.name, body.com, q, qd)
        linear += body.mass * vel
        angular += body.mass * (pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0])
        # theta_body = sum over the chain of s_j q_j, so omega_body = sum s_j qd_j.
        chain = model.tree.chains[model.tree.index(body.name)]
        w = np.zeros(len(q))
        for j in chain:
            b = model.tree.bodies[j]
            k = model.tree.root_coordinates[2] if b.parent < 0 else b.coordinate
            w += b.axis_sign * qd[:, k]
        angular += body.inertia * w
    return linear, angular


def test_free_floating_model_without_gravity_conserves_energy_and_momentum(rng):
    model = HumanModel(gravity=0.0)
    q0, qd0, _ = random_states(model, rng, 1)
    qd0 = 0.3 * qd0[0]
    t, q, qd = _simulate_passive(model, q0[0], qd0, 1.0)
    kinetic, potential = model.energy(q, qd)
    np.testing.assert_array_equal(potential, 0.0)
    assert kinetic[0] > 10.0
    np.testing.assert_allclose(kinetic, kinetic[0], rtol=1e-7)
    linear, angular = _momenta(model, q, qd)
    scale = model.mass * np.linalg.norm(qd0[:2]) + np.abs(linear).max()
    np.testing.assert_allclose(linear, np.broadcast_to(linear[0], linear.shape), rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(angular, angular[0], rtol=0, atol=1e-7 * np.abs(angular).max())
    # The body really moved (joints swung), so the conservation is not trivial.
    assert np.max(np.abs(q[-1, 3:] - q[0, 3:])) > 0.1


def test_free_falling_model_conserves_total_energy(rng):
    model = HumanModel()
    q0, qd0, _ = random_states(model, rng, 1)
    qd0 = 0.3 * qd0[0]
    t, q, qd = _simulate_passive(model, q0[0], qd0, 0.6)
    kinetic, potential = model.energy(q, qd)
    total = kinetic + potential
    np.testing.assert_allclose(total, total[0], rtol=0, atol=1e-7 * np.max(np.abs(kinetic)))
    assert np.ptp(potential) > 50.0, "the body must fall for the test to mean anything"
    # Only gravity acts: p_x is constant and p_y decreases at the rate of the weight.
    linear, _ = _momenta(model, q, qd)
    expected = linear[0] + np.column_stack([np.zeros_like(t), -model.mass * model.gravity * t])
    np.testing.assert_allclose(linear, expected, rtol=0, atol=1e-7 * np.abs(linear).max())


# ---------------------------------------------------------------------- NumPy vs CasADi
def test_numpy_and_casadi_paths_agree(model, rng):
    q, qd, qdd = random_states(model, rng)
    q = near_ground(model, q, rng)
    qd = 0.1 * qd
    # Fast upward/downward foot velocities too, where damping and the force clamp act.
    qd[::3, model.coordinate_names.index("pelvis_ty")] = rng.choice([-2.0, 2.0], len(qd[::3]))
    f = model.casadi_dynamics().map(len(q))
    out = f(q=q.T, qd=qd.T, qdd=qdd.T)
    tau_ca = np.array(out["tau"]).T
    grf_ca = np.array(out["grf"]).T
    tau_np = model.inverse_dynamics(q, qd, qdd, ground_contact=True)
    assert_rel_close(tau_ca, tau_np, 1e-10)
    grf = model.contact_forces(q, qd)
    grf_np = np.column_stack([grf[f"{side}_{name}"] for side, name, _ in model.contact_points])
    assert_rel_close(grf_ca, grf_np, 1e-10, scale=model.mass * model.gravity)
    assert np.max(grf_np[:, 1::2]) > 100.0


def test_casadi_points_agree_with_point_kinematics(model, rng):
    q, qd, _ = random_states(model, rng, 10)
    points = {"heel": ("foot_l", model.landmarks["foot_l"]["heel"]),
              "vertex": ("head", model.landmarks["head"]["vertex"]),
              "knee": ("thigh_r", model.landmarks["thigh_r"]["knee"])}
    out = model.casadi_points(points).map(len(q))(q.T, qd.T)
    pos_ca, vel_ca = (np.array(x).T for x in out)
    for i, (body, point) in enumerate(points.values()):
        pos, vel, _ = model.point_kinematics(body, point, q, qd)
        np.testing.assert_allclose(pos_ca[:, 2 * i:2 * i + 2], pos, rtol=0, atol=1e-13)
        np.testing.assert_allclose(vel_ca[:, 2 * i:2 * i + 2], vel, rtol=0, atol=1e-12)


def test_casadi_dynamics_jacobian_matches_finite_differences(model, rng):
    """Exact CasADi derivatives of the contact-driven inverse dynamics, as IPOPT will use them."""
    q, qd, qdd = (x[0] for x in random_states(model, rng, 1))
    q = near_ground(model, q[None], rng)[0]
    qd = 0.1 * qd
    f = model.casadi_dynamics()
    n = len(q)
    x = ca.SX.sym("x", 3 * n)
    tau = f(x[:n], x[n:2 * n], x[2 * n:])[0]
    jac = np.array(ca.Function("j", [x], [ca.jacobian(tau, x)])(np.concatenate([q, qd, qdd])))
    step = 1e-6
    fd = np.empty_like(jac)
    for k in range(3 * n):
        dx = np.zeros(3 * n)
        dx[k] = step
        plus, minus = (np.concatenate([q, qd, qdd]) + s * dx for s in (1.0, -1.0))
        fd[:, k] = (model.inverse_dynamics(plus[:n], plus[n:2 * n], plus[2 * n:], ground_contact=True)[0]
                    - model.inverse_dynamics(minus[:n], minus[n:2 * n], minus[2 * n:], ground_contact=True)[0]) / (2 * step)
    np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-5 * np.abs(jac).max())


# ---------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("body, landmark", [("foot_r", "toe"), ("foot_l", "heel"), ("head", "vertex"),
                                            ("shank_r", "ankle"), ("pelvis", "lumbar")])
def test_point_jacobian_matches_finite_differences(model, rng, body, landmark):
    q, qd, _ = random_states(model, rng, 20)
    point = model.landmarks[body][landmark]
    jac = model.point_jacobian(body, point, q)
    step = 1e-6
    fd = np.empty_like(jac)
    for k in range(q.shape[1]):
        dq = np.zeros(q.shape[1])
        dq[k] = step
        plus = model.point_kinematics(body, point, q + dq)[0]
        minus = model.point_kinematics(body, point, q - dq)[0]
        fd[:, :, k] = (plus - minus) / (2 * step)
    # Central differences of sin/cos at a 1e-6 step: truncation ~1e-13 m, rounding ~1e-10 m/rad.
    np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-8)
    _, vel, _ = model.point_kinematics(body, point, q, qd)
    np.testing.assert_allclose(vel, np.einsum("fij,fj->fi", jac, qd), rtol=0, atol=1e-12)


def test_point_acceleration_matches_time_derivative_of_velocity(model, rng):
    """a = d/dt v along q(t) = q + qd t + qdd t^2/2, by central differences in time."""
    q, qd, qdd = random_states(model, rng, 20)
    point = model.landmarks["foot_r"]["toe"]
    _, _, acc = model.point_kinematics("foot_r", point, q, qd, qdd)
    h = 1e-6
    vel = [model.point_kinematics("foot_r", point, q + qd * t + 0.5 * qdd * t * t, qd + qdd * t)[1] for t in (h, -h)]
    np.testing.assert_allclose(acc, (vel[0] - vel[1]) / (2 * h), rtol=0, atol=1e-6 * np.abs(acc).max())


# ---------------------------------------------------------------------- anthropometry
SIZES = [(1.45, 40.0), (1.60, 55.0), (1.70, 70.0), (1.83, 95.0), (2.05, 140.0)]


def _zero_pose(model):
    return np.zeros((1, len(model.coordinate_names)))


@pytest.mark.parametrize("height, mass", SIZES)
def test_total_mass_equals_body_mass(height, mass):
    model = HumanModel(height=height, mass=mass)
    np.testing.assert_allclose(sum(b.mass for b in model.tree.bodies), mass, rtol=1e-14)
    np.testing.assert_allclose(sum(model.body_masses.values()), mass, rtol=1e-14)
    assert all(b.mass > 0 and b.inertia > 0 for b in model.tree.bodies)


@pytest.mark.parametrize("height, mass", SIZES)
def test_standing_model_is_as_tall_as_height(height, mass):
    """The segment lengths stack up to the height; the pelvis's hip-lumbar axis, tilted backward by
    ``lumbar_angle_deg``, gives up ``L (1 - cos a)`` of it (3 mm at 1.70 m)."""
    model = HumanModel(height=height, mass=mass)
    q = _zero_pose(model)
    lumbar_x, lumbar_y = model.landmarks["pelvis"]["lumbar"]
    lost = np.hypot(lumbar_x, lumbar_y) - lumbar_y
    np.testing.assert_allclose(lost, np.hypot(lumbar_x, lumbar_y) * (1 - np.cos(np.radians(model.lumbar_angle_deg))),
                               rtol=1e-12)
    vertex = model.point_kinematics("head", model.landmarks["head"]["vertex"], q)[0][0]
    for side in ("r", "l"):
        for mark in ("heel", "toe"):
            sole = model.point_kinematics(f"foot_{side}", model.landmarks[f"foot_{side}"][mark], q)[0][0]
            np.testing.assert_allclose(vertex[1] - sole[1] + lost, height, rtol=1e-14)
    hip_above_sole = -model.point_kinematics("foot_r", model.landmarks["foot_r"]["heel"], q)[0][0, 1]
    np.testing.assert_allclose(hip_above_sole, model.standing_hip_height, rtol=1e-14)
    # Whole-body centre of mass of standing adults lies at 0.55-0.57 of height (Winter 2009, Ch. 4);
    # a wide band, 0.53-0.60, catches misplaced segment centres of mass.
    com = model.center_of_mass(q)[0, 1] + hip_above_sole
    assert 0.53 * height < com < 0.60 * height


def _geometry(model):
    """Every length of the model: joint offsets, centres of mass and landmarks, m."""
    values = [c for b in model.tree.bodies for c in (*b.joint_in_parent, *b.com)]
    values += [c for marks in model.landmarks.values() for p in marks.values() for c in p]
    return np.array(values)


def test_lengths_scale_with_height_and_masses_with_mass():
    base = HumanModel(height=1.60, mass=60.0)
    taller = HumanModel(height=2.00, mass=60.0)
    heavier = HumanModel(height=1.60, mass=90.0)
    s, r = 2.00 / 1.60, 90.0 / 60.0
    masses = np.array([b.mass for b in base.tree.bodies])
    inertias = np.array([b.inertia for b in base.tree.bodies])
    np.testing.assert_allclose(_geometry(taller), s * _geometry(base), rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose([b.mass for b in taller.tree.bodies], masses, rtol=1e-14)
    np.testing.assert_allclose([b.inertia for b in taller.tree.bodies], s**2 * inertias, rtol=1e-14)
    np.testing.assert_allclose(_geometry(heavier), _geometry(base), rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose([b.mass for b in heavier.tree.bodies], r * masses, rtol=1e-14)
    np.testing.assert_allclose([b.inertia for b in heavier.tree.bodies], r * inertias, rtol=1e-14)


def test_segments_follow_de_leva_1996_table():
    """de Leva (1996) Table 4, males: mass fraction, CoM fraction from the proximal joint, radius of
    gyration (sagittal) and the reference lengths (mm); checked for the single-segment bodies."""
    model = HumanModel(height=1.75, mass=80.0)
    table = {"thigh_r": (0.1416, 0.4095, 0.329, 422.2), "shank_l": (0.0433, 0.4459, 0.249, 434.0),
             "head": (0.0694, 0.5976, 0.376, 242.9)}
    lengths = {"thigh_r": -model.landmarks["thigh_r"]["knee"][1], "shank_l": -model.landmarks["shank_l"]["ankle"][1],
               "head": model.landmarks["head"]["vertex"][1]}
    mm = lengths["thigh_r"] / 422.2
    for name, (fraction, com, gyration, length_mm) in table.items():
        body, length = model.body(name), lengths[name]
        np.testing.assert_allclose(length, length_mm * mm, rtol=1e-14)
        np.testing.assert_allclose(body.mass, fraction * model.mass, rtol=1e-14)
        # The thigh and shank hang from their proximal joint; the head's proximal landmark is the vertex.
        from_proximal = -body.com[1] if name != "head" else length - body.com[1]
        np.testing.assert_allclose(from_proximal, com * length, rtol=1e-13)
        np.testing.assert_allclose(body.inertia, body.mass * (gyration * length) ** 2, rtol=1e-13)
    np.testing.assert_allclose(model.body("pelvis").mass, 0.1117 * model.mass, rtol=1e-14)
    # the hip-lumbar axis keeps de Leva's length, tilted backward by lumbar_angle_deg
    np.testing.assert_allclose(np.hypot(*model.landmarks["pelvis"]["lumbar"]), 145.7 * mm, rtol=1e-14)
    np.testing.assert_allclose(model.landmarks["foot_r"]["toe"][0] - model.landmarks["foot_r"]["heel"][0],
                               258.1 * mm, rtol=1e-14)
