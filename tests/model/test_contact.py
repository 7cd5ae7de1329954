"""The foot-ground contact law: smoothness, exact derivatives, sign properties, static standing."""

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from walkassist import ContactParameters, HumanModel
from walkassist.model.contact import contact_force

PARAMETER_SETS = {
    "default": ContactParameters(),
    "stiff": ContactParameters(stiffness=5e6, damping=3000.0, damping_depth=5e-4, penetration_smoothing=1e-4),
    "linear": ContactParameters(stiffness=2e5, exponent=1.0, damping_depth=3e-4, friction=0.5, points=(("heel", 0.0), ("mid", 0.5),
                                                                                   ("toe", 0.9))),
}


def _symbolic(params):
    """CasADi function (height, vx, vy) -> ([F_x, F_y], d[F_x, F_y]/d[height, vx, vy])."""
    x = ca.SX.sym("x", 3)
    f = ca.vertcat(*contact_force(params, x[0], x[1], x[2]))
    return ca.Function("contact", [x], [f, ca.jacobian(f, x)])


def _forces(params, height, vx, vy):
    ft, fn = contact_force(params, np.asarray(height, float), np.asarray(vx, float), np.asarray(vy, float))
    return np.broadcast_arrays(ft, fn)


@pytest.mark.parametrize("name", PARAMETER_SETS)
@pytest.mark.parametrize("vx, vy", [(0.0, 0.0), (0.02, -0.5), (-0.3, 0.3), (1.0, 3.0), (0.0, -2.0)])
def test_force_and_its_slope_are_continuous_through_touchdown(name, vx, vy):
    """Sampled finely through first contact and full damping: no increment exceeds what the
    largest slope (resp. curvature) allows, so there is no jump in the force or its derivative."""
    params = PARAMETER_SETS[name]
    heights = np.linspace(-3.0 * params.damping_depth, 2.0 * params.damping_depth, 200_001)
    dh = heights[1] - heights[0]
    ft, fn = _forces(params, heights, vx, vy)
    fun = _symbolic(params).map(len(heights))
    points = np.vstack([heights, np.full_like(heights, vx), np.full_like(heights, vy)])
    jac = np.array(fun(points)[1]).reshape(2, len(heights), 3)[:, :, 0]  # dF/dheight
    for row, force in enumerate((ft, fn)):
        slope = jac[row]
        # Continuity: by the mean-value theorem no increment can exceed max|F'| dh.
        assert np.abs(np.diff(force)).max() <= 1.01 * np.abs(slope).max() * dh + 1e-9
        # C1: where the slope changes most, zooming in 1000x must shrink its increments (a kink
        # would keep the same jump at any resolution).
        k = np.argmax(np.abs(np.diff(slope)))
        zoom = np.linspace(heights[k], heights[k + 1], 1001)
        ones = np.ones_like(zoom)
        fine = np.array(_symbolic(params).map(len(zoom))(np.vstack([zoom, vx * ones, vy * ones]))[1])
        fine = fine.reshape(2, len(zoom), 3)[row, :, 0]
        assert np.abs(np.diff(fine)).max() <= 0.1 * np.abs(slope[k + 1] - slope[k]) + 1e-12


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_casadi_derivatives_match_central_differences(name, rng):
    params = PARAMETER_SETS[name]
    n = 400
    height = rng.uniform(-6.0, 1.0, n) * params.damping_depth
    vx = rng.normal(0.0, 0.3, n)
    vy = rng.normal(0.0, 0.5, n)
    vy[::4] = rng.uniform(0.5, 5.0, n // 4)  # lifting off while still penetrating: the clamp acts
    x = np.vstack([height, vx, vy])
    jac = np.array(_symbolic(params).map(n)(x)[1]).reshape(2, n, 3).transpose(1, 0, 2)
    steps = np.array([1e-4 * params.penetration_smoothing, 1e-7, 1e-7])
    fd = np.empty_like(jac)
    for k, h in enumerate(steps):
        dx = np.zeros((3, 1))
        dx[k] = h
        plus = np.array(_forces(params, *(x + dx)))
        minus = np.array(_forces(params, *(x - dx)))
        fd[:, :, k] = ((plus - minus) / (2.0 * h)).T
    # Central-difference truncation (h^2 f'''/6) and rounding (eps |F| / h) relative to the slopes.
    scale = np.abs(jac).max(axis=(0, 1))
    err = np.abs(jac - fd).max(axis=(0, 1)) / scale
    assert np.all(err <= 1e-5), f"relative error of d/d(height, vx, vy): {err}"
    # The symbolic forces are the NumPy forces.
    forces = np.array(_symbolic(params).map(n)(x)[0])
    np.testing.assert_allclose(forces, np.array(_forces(params, *x)), rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_ground_never_pulls_and_friction_stays_in_the_cone(name):
    params = PARAMETER_SETS[name]
    h, vx, vy = np.meshgrid(np.sort(np.r_[np.linspace(-0.03, 0.05, 801), 0.0, -params.damping_depth]),
                            np.linspace(-3.0, 3.0, 61), np.r_[np.linspace(-20.0, 20.0, 81), 100.0],
                            indexing="ij")
    ft, fn = _forces(params, h, vx, vy)
    assert np.all(np.isfinite(ft)) and np.all(np.isfinite(fn))
    assert fn.min() >= 0.0
    # Coulomb: |F_T| <= mu F_N (so no friction without normal force), opposing the slip.
    assert np.all(np.abs(ft) <= params.friction * fn * (1 + 1e-12))
    assert np.all(ft * vx <= 0.0)
    fast = np.abs(vx) >= 20 * params.slip_velocity
    np.testing.assert_allclose(np.abs(ft[fast]), params.friction * fn[fast], rtol=1e-12)
    # In the air only the smoothing tail of the elastic part is left: x_s < delta^2 / (4 h).
    air = h > 0.0
    tail = params.stiffness * (params.penetration_smoothing**2 / (4.0 * h[air])) ** params.exponent
    assert np.all(fn[air] <= tail * (1 + 1e-12))
    assert fn[h >= 0.02].max() < 1.0
    # Pressing down (vy <= 0) never lowers the force as the point sinks, and moving up never raises it.
    sinking = np.diff(fn, axis=0)  # along increasing height
    assert np.all(sinking[vy[1:] <= 0.0] <= 1e-9)
    assert np.all(np.diff(fn, axis=2) <= 1e-9)


def test_fast_lift_off_while_penetrating_gives_small_nonnegative_force():
    """Upward speeds of 1-100 m/s at 0-5 mm penetration: damping alone would pull; the clamp keeps
    F_N >= 0 and bounded by the smoothing width (eps / 2 where the damped force is zero)."""
    params = ContactParameters()
    x = np.linspace(params.damping_depth, 5e-3, 200)
    for vy in (1.0, 10.0, 100.0):
        _, fn = _forces(params, -x, 0.0, vy)
        elastic = params.stiffness * ((x + np.sqrt(x**2 + params.penetration_smoothing**2)) / 2) ** params.exponent
        pulling = elastic - params.damping * vy < 0
        assert fn.min() >= 0.0
        assert np.all(fn[pulling] <= params.force_smoothing / 2)


def _standing(model):
    """Upright zero pose at rest, with pelvis_ty found so that the vertical residual vanishes."""
    iy = model.coordinate_names.index("pelvis_ty")
    zero = np.zeros((1, len(model.coordinate_names)))

    def vertical_residual(ty):
        q = zero.copy()
        q[0, iy] = ty
        return model.inverse_dynamics(q, zero, zero, ground_contact=True)[0, iy]

    hip = model.standing_hip_height
    ty = brentq(vertical_residual, hip - 0.03, hip + 0.01, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    q = zero.copy()
    q[0, iy] = ty
    return q, zero


def _static_penetration(params, load):
    """Exact inverse of the law at rest, full damping ramp: F_N = smax(k x_s^e, eps), x_s = smax(x, delta)."""
    eps, delta = params.force_smoothing, params.penetration_smoothing
    elastic = load - eps**2 / (4.0 * load)  # inverse of smax(z, eps) = load
    xs = (elastic / params.stiffness) ** (1.0 / params.exponent)
    return xs - delta**2 / (4.0 * xs)  # inverse of smax(x, delta) = xs


@pytest.mark.parametrize("height, mass, name", [(1.70, 70.0, "default"), (1.85, 120.0, "default"),
                                                (1.55, 50.0, "stiff"), (1.70, 70.0, "linear")])
def test_standing_at_rest_carries_body_weight_at_static_penetration(height, mass, name):
    model = HumanModel(height=height, mass=mass, contact=PARAMETER_SETS[name])
    params = model.contact
    q, zero = _standing(model)
    weight = model.mass * model.gravity
    grf = model.contact_forces(q, zero)
    total = sum(grf.values())[0]
    np.testing.assert_allclose(total, [0.0, weight], rtol=1e-9, atol=1e-12)
    # Feet flat: every sole point at the same depth carries the same share.
    n_points = len(model.contact_points)
    for f in grf.values():
        np.testing.assert_allclose(f[0], [0.0, weight / n_points], rtol=1e-9)
    heights = [model.point_kinematics(f"foot_{side}", p, q)[0][0, 1] for side, _, p in model.contact_points]
    np.testing.assert_allclose(heights, heights[0], rtol=0, atol=1e-15)
    penetration = -heights[0]
    assert penetration > params.damping_depth  # so the damping ramp is at 1, as assumed
    np.testing.assert_allclose(penetration, _static_penetration(params, weight / n_points), rtol=1e-9)
    # Without smoothing k x^e = W / n; the smoothing moves x by less than delta^2/(4x) + eps/(2 dF/dx).
    x0 = (weight / n_points / params.stiffness) ** (1.0 / params.exponent)
    slope = params.exponent * params.stiffness * x0 ** (params.exponent - 1.0)
    bound = params.penetration_smoothing**2 / (4 * x0) + params.force_smoothing / (2 * slope)
    assert abs(penetration - x0) <= bound
    # The other pelvis residual at rest: no horizontal force is needed either.
    tau = model.inverse_dynamics(q, zero, zero, ground_contact=True)[0]
    assert abs(tau[model.coordinate_names.index("pelvis_tx")]) <= 1e-9 * weight
