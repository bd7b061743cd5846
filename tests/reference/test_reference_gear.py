"""The Gear kernels of the reference integrator: measured order of convergence, exactness, wiring."""

from __future__ import annotations

import numpy as np

from shakerdeck.reference.contact import param_vector
from shakerdeck.reference.gear import GEAR1, GEAR2, solve_first_order, solve_second_order
from shakerdeck.reference.integrator import Simulation

W0, ZETA = 2.0 * np.pi, 0.1  # damped harmonic oscillator x'' = -w0² x - 2 ζ w0 x'


def _oscillator_exact(t: np.ndarray) -> np.ndarray:
    wd = W0 * np.sqrt(1.0 - ZETA**2)
    return np.exp(-ZETA * W0 * t) * (np.cos(wd * t) + ZETA * W0 / wd * np.sin(wd * t))


def _accel(t: float, x: float, v: float) -> float:
    return -W0 * W0 * x - 2.0 * ZETA * W0 * v


def _exact_start() -> np.ndarray:
    d = np.zeros(6)
    d[0] = 1.0
    for k in range(2, 6):  # x^(k) from the equation of motion
        d[k] = -W0 * W0 * d[k - 2] - 2.0 * ZETA * W0 * d[k - 1]
    return d


def _slope(dts, errs) -> float:
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


def test_coefficients_are_gears():
    assert np.allclose(GEAR2, [3 / 16, 251 / 360, 1, 11 / 18, 1 / 6, 1 / 60])
    assert np.allclose(GEAR1, [95 / 288, 1, 25 / 24, 35 / 72, 5 / 48, 1 / 120])


def test_second_order_gear_converges_with_order_five_on_damped_oscillator():
    """Six values, velocity-dependent force: global error ∝ dt⁵ (measured over dt = T/100 … T/1600)."""
    T = 3.0
    dts, errs = [], []
    for n in (100, 200, 400, 800, 1600):
        dt = T / n
        x = solve_second_order(_accel, _exact_start(), dt, n)
        errs.append(np.max(np.abs(x - _oscillator_exact(np.arange(n + 1) * dt))))
        dts.append(dt)
    order = _slope(dts, errs)
    assert 4.7 < order < 5.3, (order, errs)
    assert errs[-1] < 1e-10


def test_gear_started_without_higher_derivatives_is_second_order():
    """The particle integrator starts with x''' … = 0: that start-up error is O(dt²) and is measured too."""
    T = 3.0
    dts, errs = [], []
    for n in (200, 400, 800, 1600):
        dt = T / n
        start = np.array([1.0, 0.0, _accel(0.0, 1.0, 0.0), 0.0, 0.0, 0.0])
        x = solve_second_order(_accel, start, dt, n)
        errs.append(np.max(np.abs(x - _oscillator_exact(np.arange(n + 1) * dt))))
        dts.append(dt)
    assert 1.8 < _slope(dts, errs) < 2.2


def test_first_order_gear_converges_on_exponential_decay():
    k = 3.0
    dts, errs = [], []
    for n in (25, 50, 100, 200):
        dt = 1.0 / n
        start = np.array([(-k) ** j for j in range(6)], dtype=float)
        w = solve_first_order(lambda t, w: -k * w, start, dt, n)
        errs.append(np.max(np.abs(w - np.exp(-k * np.arange(n + 1) * dt))))
        dts.append(dt)
    assert _slope(dts, errs) > 4.5, errs


def test_free_fall_in_particle_integrator_is_exact():
    """Gear reproduces a polynomial trajectory exactly: one grain under gravity, thrown sideways."""
    dt = 1e-4
    sim = Simulation(
        x=np.array([[0.0, 10.0, 0.0]]),
        v=np.array([[3.0, 2.0, 0.0]]),
        omega=np.zeros((1, 3)),
        radius=np.array([1.0]),
        mass=np.array([1.0]),
        inertia=np.array([0.4]),
        is_wall=np.array([False]),
        params=param_vector(1e8, 1e-4, 1e3, 0.5, False),
        dt=dt,
        gravity=np.array([0.0, -981.0, 0.0]),
    )
    sim.run(1000)
    t = 1000 * dt
    assert np.allclose(sim.positions[0], [3.0 * t, 10.0 + 2.0 * t - 0.5 * 981.0 * t * t, 0.0], rtol=0, atol=1e-10)
    assert np.allclose(sim.velocities[0], [3.0, 2.0 - 981.0 * t, 0.0], rtol=0, atol=1e-9)
