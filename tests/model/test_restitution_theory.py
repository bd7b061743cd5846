"""Restitution theory against hand-derived limits and direct integration of eq. (1) (cgs units)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from shakerdeck.model import restitution

Y = 1.0e8  # Y/(1-nu^2), dyn/cm^2


def _mass(r: float) -> float:
    return 4.0 / 3.0 * math.pi * r**3 * 2.0


R_EFF = 0.5  # two grains of radius 1
M_EFF = _mass(1.0) / 2.0


def _collide(B: float, v: float, r_eff: float, m_eff: float, *, damping: bool = True) -> tuple[float, float]:
    """Integrate m xi'' = -Y sqrt(R) (2/3 xi^{3/2} + B sqrt(xi) xi') until the force vanishes (or xi = 0).

    Returns (restitution coefficient, contact duration).
    """
    k = Y * math.sqrt(r_eff) / m_eff

    def rhs(_t, s):
        xi, u = max(s[0], 0.0), s[1]
        return [u, -k * (2.0 / 3.0 * xi**1.5 + (B if damping else 0.0) * math.sqrt(xi) * u)]

    def force_zero(_t, s):  # 2/3 xi + B xi' = 0 (the force changes sign) or xi = 0
        xi = s[0]
        return 2.0 / 3.0 * xi + (B if damping else 0.0) * s[1] if xi > 0 else xi

    force_zero.terminal = True
    force_zero.direction = -1
    t_scale = 3.0 * float(restitution.hertz_contact_time(v, r_eff, m_eff, Y))
    sol = solve_ivp(
        rhs,
        (0.0, t_scale),
        [0.0, v],
        events=force_zero,
        rtol=1e-10,
        atol=1e-14,
        max_step=t_scale / 4000.0,
        first_step=t_scale / 1e6,
    )
    assert sol.t_events[0].size, "the contact did not end"
    return -sol.y_events[0][0][1] / v, float(sol.t_events[0][0])


def test_hertz_contact_time_matches_elastic_integration():
    for v in (10.0, 251.3, 800.0):
        eps, duration = _collide(0.0, v, R_EFF, M_EFF, damping=False)
        assert eps == pytest.approx(1.0, abs=1e-6)
        assert float(restitution.hertz_contact_time(v, R_EFF, M_EFF, Y)) == pytest.approx(duration, rel=3e-3)


def test_hertz_contact_time_formula_and_scaling():
    t = restitution.hertz_contact_time(np.array([1.0, 32.0]), 0.3, 0.9, Y)
    e_star = Y / 2.0
    assert t[0] == pytest.approx(2.87 * (0.9**2 / (0.3 * e_star**2 * 1.0)) ** 0.2, rel=1e-12)
    assert t[0] / t[1] == pytest.approx(2.0, rel=1e-12)  # t_c ~ v^{-1/5}


def test_epsilon_goes_to_one_without_damping():
    for fn in (restitution.epsilon_series, restitution.epsilon_pade):
        assert float(fn(0.0, 251.3, R_EFF, M_EFF, Y)) == pytest.approx(1.0, abs=1e-15)
        small = float(fn(1e-9, 251.3, R_EFF, M_EFF, Y))
        assert 0.99999 < small < 1.0


def test_beta_and_vstar_by_hand():
    B, v = 1e-4, 251.3
    rho = 2.0 * Y * math.sqrt(R_EFF) / 3.0
    beta = 1.5 * B * (rho / M_EFF) ** 0.4
    assert float(restitution.beta(B, R_EFF, M_EFF, Y)) == pytest.approx(beta, rel=1e-12)
    assert float(restitution.v_star(B, v, R_EFF, M_EFF, Y)) == pytest.approx(math.sqrt(beta) * v**0.1, rel=1e-12)
    series = 1.0 - 1.15344 * beta * v**0.2 + 0.79826 * beta**2 * v**0.4
    assert float(restitution.epsilon_series(B, v, R_EFF, M_EFF, Y)) == pytest.approx(series, rel=1e-12)


def test_pade_agrees_with_series_at_small_vstar():
    B = np.array([1e-7, 1e-6, 1e-5])
    pade = restitution.epsilon_pade(B, 100.0, R_EFF, M_EFF, Y)
    series = restitution.epsilon_series(B, 100.0, R_EFF, M_EFF, Y)
    vs = restitution.v_star(B, 100.0, R_EFF, M_EFF, Y)
    assert np.all(vs < 0.2)
    # both expansions agree up to O(v*^4); the leading losses agree with C1
    assert np.all(np.abs(pade - series) < 0.1 * vs**4)
    assert np.allclose((1.0 - pade) / (1.15344 * vs**2), 1.0, atol=0.1)


def test_pade_matches_direct_integration_of_eq1():
    for B, v in ((1e-5, 251.3), (1e-4, 251.3), (1e-4, 30.0), (3e-4, 500.0)):
        eps_num, _ = _collide(B, v, R_EFF, M_EFF)
        assert float(restitution.epsilon_pade(B, v, R_EFF, M_EFF, Y)) == pytest.approx(eps_num, abs=0.01)


def test_vectorised_and_eta():
    B = np.array([[1e-5], [1e-4]])
    v = np.array([10.0, 100.0, 1000.0])
    eps = restitution.epsilon_pade(B, v, R_EFF, M_EFF, Y)
    assert eps.shape == (2, 3)
    assert np.all(np.diff(eps, axis=1) < 0)  # more dissipation at higher speed
    assert np.all(eps[1] < eps[0])  # and at larger B
    assert np.allclose(restitution.eta_from_epsilon(eps), 1.0 - eps**2)
