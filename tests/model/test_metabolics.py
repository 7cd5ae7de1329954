"""Metabolic energy models (Bhargava 2004 smooth, Umberger 2010 smooth) and the cost of transport.

Properties the models state: heat never below 1 W per kg of muscle, rest at zero activation
costs that floor (plus the body's basal rate), the work rate is the contractile element's positive
power, the cost rises with activation and with shortening speed; the smooth forms against the
piecewise laws away from their switches. Derivatives against finite differences are in
test_muscles.py (every output of the interface, both models).
"""

import math

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.model.muscles import MuscleActuation, MuscleSettings, cost_of_transport
from walkassist.model.muscles import dynamics as dyn
from walkassist.model.muscles.metabolics import bhargava2004, umberger2010

MODELS = {"bhargava2004": bhargava2004, "umberger2010": umberger2010}
#: max_x x (0.5 - 0.5 tanh x), the largest leak of the smooth work switch per unit force and b (m/s).
LEAK = float(np.max((x := np.linspace(0.0, 5.0, 50001)) * (0.5 - 0.5 * np.tanh(x))))


@pytest.fixture(scope="module")
def muscles() -> MuscleActuation:
    return MuscleActuation(HumanModel())


def state(p, fiber_length, fiber_velocity, activation, damping=0.01):
    """Fibre state and forces of ``p`` at a normalized length and a velocity (m/s), tendon at f_T = 0.3."""
    along = math.sqrt((fiber_length * p.optimal_fiber_length) ** 2 - p.fiber_width ** 2)
    length = p.tendon_slack_length * dyn.tendon_length(0.3, p.tendon_stiffness) + along
    rate = 0.0
    fiber = dyn.fiber_state(p, length, fiber_velocity / (along / (fiber_length * p.optimal_fiber_length)), 0.3, rate)
    return fiber, dyn.fiber_forces(p, activation, fiber, damping)


@pytest.mark.parametrize("name", MODELS)
def test_rest_costs_the_heat_floor_and_the_basal_rate(muscles, name):
    """Zero excitation and activation, isometric: the models' heat floor of 1 W/kg of muscle."""
    for p in muscles.parameters:
        fiber, forces = state(p, 1.0, 0.0, 0.0)
        power = MODELS[name](p, 0.0, 0.0, fiber, forces, 10.0)
        assert float(power.heat) == pytest.approx(1.0 * p.mass, rel=1e-6)
        assert float(power.work) == pytest.approx(0.0, abs=1e-12)
    model = MuscleActuation(HumanModel(), MuscleSettings(metabolic_model=name))
    n_coord, n = len(model.coordinate_names), len(model.muscle_names)
    forces = model.equilibrium_tendon_force(np.zeros(n_coord), np.zeros(n))
    out = model.evaluate(np.zeros(n_coord), np.zeros(n_coord), np.zeros(n), forces, np.zeros(n), np.zeros(n))
    floor = sum(p.mass for p in model.parameters) * 1.0
    assert float(out.metabolic_power_total) == pytest.approx(1.2 * 70.0 + floor, rel=1e-6)


@pytest.mark.parametrize("name", MODELS)
def test_heat_is_never_below_the_floor(muscles, name, rng):
    for p in muscles.parameters[:9]:
        lengths = rng.uniform(0.5, 1.5, 300)
        velocities = rng.uniform(-1.0, 1.0, 300) * p.max_contraction_velocity
        a, e = rng.uniform(0.01, 1.0, 300), rng.uniform(0.01, 1.0, 300)
        for lf, v, ai, ei in zip(lengths, velocities, a, e):
            # undamped, so that the contractile force is not negative (damping opposes shortening)
            fiber, forces = state(p, lf, v, ai, damping=0.0)
            power = MODELS[name](p, ei, ai, fiber, forces, 10.0)
            # the smooth floor x + (1 - x) step(1 - x) dips below 1 W/kg by at most LEAK / b
            assert float(power.heat) >= (1.0 - LEAK / 10.0) * p.mass - 1e-9
            # the smooth switch leaks a little negative work when lengthening slowly:
            # -F v (0.5 - 0.5 tanh(b v)) >= -F max_x x (0.5 - 0.5 tanh x) / b
            force = forces.contractile if name == "bhargava2004" else forces.active
            assert float(power.work) >= -LEAK * abs(float(force)) / 10.0 - 1e-9
            if name == "bhargava2004":  # its own clamp: total >= 0, smoothly (E tanh-switched, same leak)
                assert float(power.total) >= -LEAK / 10.0 - 1e-9


@pytest.mark.parametrize("name", MODELS)
def test_work_rate_is_the_positive_contractile_power(muscles, name):
    """Away from the switch (|v| >> 1/b = 0.1 m/s; the short head of biceps femoris has the
    fastest fibres, v_max 1.74 m/s)."""
    p = muscles.parameters[1]
    for v in (-1.0, -0.6):
        fiber, forces = state(p, 1.0, v, 0.8)
        power = MODELS[name](p, 0.8, 0.8, fiber, forces, 10.0)
        force = forces.contractile if name == "bhargava2004" else forces.active
        assert float(power.work) == pytest.approx(-float(force) * float(fiber.fiber_velocity), rel=1e-5)
    fiber, forces = state(p, 1.0, 0.6, 0.8)  # lengthening: no positive work
    assert float(MODELS[name](p, 0.8, 0.8, fiber, forces, 10.0).work) == pytest.approx(0.0, abs=1e-2)


@pytest.mark.parametrize("name", MODELS)
def test_power_rises_with_activation_and_with_shortening_speed(muscles, name):
    for p in muscles.parameters[:9]:
        isometric = []
        for a in (0.1, 0.3, 0.6, 1.0):
            fiber, forces = state(p, 1.0, 0.0, a)
            isometric.append(float(MODELS[name](p, a, a, fiber, forces, 10.0).total))
        assert np.all(np.diff(isometric) > 0), p.name
        speeds = []
        for v in (0.0, -0.05, -0.15, -0.3):
            fiber, forces = state(p, 1.0, v * p.max_contraction_velocity, 0.5)
            speeds.append(float(MODELS[name](p, 0.5, 0.5, fiber, forces, 10.0).total))
        assert np.all(np.diff(speeds) > 0), p.name


def test_bhargava_against_its_piecewise_law_away_from_switches(muscles):
    """Isometric, full activation, optimal length: A + M + S + W with S = W = 0."""
    for p in muscles.parameters[:9]:
        fiber, forces = state(p, 1.0, 0.0, 1.0)
        r = p.slow_twitch_ratio
        expected = p.mass * ((40.0 * r + 133.0 * (1 - r)) + 1.0 * (74.0 * r + 111.0 * (1 - r)))
        power = bhargava2004(p, 1.0, 1.0, fiber, forces, 10.0)
        assert float(power.total) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("velocity", [-0.6, -1.5])
def test_umberger_against_its_piecewise_law_away_from_switches(muscles, velocity):
    """Shortening fast enough for the switches to be settled (at -1.5 m/s the slow fibres'
    shortening heat is at its 100 W/kg cap), fibre well short of optimal, e > a."""
    p = muscles.parameters[1]  # biceps femoris short head, the fastest fibres
    e, a = 0.9, 0.4
    fiber, forces = state(p, 0.6, velocity, a)
    r, vmax = p.slow_twitch_ratio, 10.0
    v_norm = float(fiber.fiber_velocity) / p.optimal_fiber_length
    am = 1.5 * e ** 0.6 * (128 * (1 - r) + 25)
    slow = min(100.0, -100.0 / (vmax / 2.5) * v_norm)
    assert (slow == 100.0) == (velocity == -1.5)
    sh = 1.5 * e ** 2 * (r * slow - 153.0 / vmax * v_norm * (1 - r))
    work = -float(forces.active) * float(fiber.fiber_velocity) / p.mass
    power = umberger2010(p, e, a, fiber, forces, 10.0)
    assert float(power.total) == pytest.approx((am + sh + work) * p.mass, rel=1e-3)


def test_cost_of_transport():
    t = np.linspace(0.0, 1.2, 61)
    power = np.full_like(t, 350.0)
    assert cost_of_transport(t, power, 70.0, 1.56) == pytest.approx(350.0 * 1.2 / (70.0 * 1.56), rel=1e-12)
    with pytest.raises(InputError, match="distance"):
        cost_of_transport(t, power, 70.0, 0.0)
    with pytest.raises(InputError, match="power"):
        cost_of_transport(t, power[:-1], 70.0, 1.0)
    with pytest.raises(InputError, match="time"):
        cost_of_transport(t[::-1], power, 70.0, 1.0)
