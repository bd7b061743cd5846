"""model/contact.py: each formula against hand arithmetic, energy and the independent paper model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import paper_model as pm

from shakerdeck.model import contact

Y = 1e8


def test_effective_radius_and_reduced_modulus():
    assert float(contact.effective_radius(0.9, 1.3)) == pytest.approx(0.9 * 1.3 / 2.2, rel=1e-15)
    assert np.allclose(contact.effective_radius([1.0, 2.0], 2.0), [2.0 / 3.0, 1.0])
    assert float(contact.reduced_modulus(2.0e8, 0.3)) == pytest.approx(2.0e8 / 0.91, rel=1e-15)
    assert float(contact.reduced_modulus(1.0e8, 0.0)) == 1.0e8
    assert float(contact.dissipative_constant(1e4, 1e8)) == pytest.approx(1e-4, rel=1e-15)


def test_effective_mass_wall_treatment():
    m_i, m_j = 2.0, 3.0
    both = m_i * m_j / (m_i + m_j)
    cases = [  # (i_wall, j_wall, infinite, own)
        (False, False, both, both), (True, False, m_j, both), (False, True, m_i, both), (True, True, both, both)]
    for i_wall, j_wall, infinite, own in cases:
        got_inf = contact.effective_mass(m_i, m_j, i_wall=i_wall, j_wall=j_wall, wall_mass="infinite")
        got_own = contact.effective_mass(m_i, m_j, i_wall=i_wall, j_wall=j_wall, wall_mass="own")
        assert float(got_inf) == pytest.approx(infinite, rel=1e-15)
        assert float(got_own) == pytest.approx(own, rel=1e-15)
        normal = contact.normal_motion_mass(m_i, m_j, i_wall=i_wall, j_wall=j_wall)
        assert float(normal) == pytest.approx(infinite, rel=1e-15)  # prescribed walls: whatever wall_mass
    arr = contact.effective_mass([1.0, 1.0], [3.0, 3.0], j_wall=[True, False])
    assert np.allclose(arr, [1.0, 0.75])
    with pytest.raises(ValueError, match="wall_mass"):
        contact.effective_mass(1.0, 1.0, wall_mass="heavy")


def test_normal_force_and_stiffness_of_eq1():
    r_eff, xi, xidot, B = 0.4, 2e-3, -30.0, 1e-4
    fn = float(contact.normal_force(Y, r_eff, xi, xidot, B))
    assert fn == pytest.approx(Y * math.sqrt(r_eff) * (2 / 3 * xi**1.5 + B * math.sqrt(xi) * xidot), rel=1e-14)
    assert fn < 0.0  # fast separation: eq. (1) attracts
    assert float(contact.normal_force(Y, r_eff, xi, xidot, B, limit_damping=True)) == 0.0
    k = float(contact.hertz_stiffness(Y, r_eff))
    assert float(contact.normal_force(Y, r_eff, xi, 0.0, B)) == pytest.approx(k * xi**1.5, rel=1e-14)


def test_elastic_energy_is_the_potential_of_the_elastic_force():
    r_eff, xi, h = 0.7, 3e-3, 1e-7
    de = (contact.elastic_energy(Y, r_eff, xi + h) - contact.elastic_energy(Y, r_eff, xi - h)) / (2 * h)
    assert float(de) == pytest.approx(float(contact.normal_force(Y, r_eff, xi, 0.0, 0.0)), rel=1e-8)
    assert float(contact.elastic_energy(Y, r_eff, xi)) == pytest.approx(
        4 / 15 * Y * math.sqrt(r_eff) * xi**2.5, rel=1e-14)


def test_hertz_max_compression_stores_the_kinetic_energy():
    v, r_eff, m_eff = 120.0, 0.5, 1.7
    xi_max = contact.hertz_max_compression(v, r_eff, m_eff, Y)
    assert float(contact.elastic_energy(Y, r_eff, xi_max)) == pytest.approx(0.5 * m_eff * v**2, rel=1e-12)


def test_hertz_contact_time_is_shared_with_restitution():
    from shakerdeck.model import restitution

    assert restitution.hertz_contact_time is contact.hertz_contact_time
    t = float(contact.hertz_contact_time(10.0, 0.5, 1.0, Y))
    assert t == pytest.approx(2.87 * (1.0 / (0.5 * (Y / 2) ** 2 * 10.0)) ** 0.2, rel=1e-14)


def test_sliding_velocity_of_eq4_and_shear_regimes():
    n = np.array([0.0, 0.0, 1.0])
    v_i, v_j = np.array([1.0, 2.0, 5.0]), np.array([0.5, -1.0, 3.0])
    w_i, w_j = np.array([0.0, 0.0, 7.0]), np.array([1.0, 0.0, 0.0])
    # by hand: R_i ω_i + R_j ω_j = (2, 0, 7·0.5) ; × ẑ = (0, -2, 0); v_i − v_j = (0.5, 3, 2)
    vt = contact.sliding_velocity(v_i, v_j, w_i, w_j, 0.5, 2.0, n)
    assert np.allclose(vt, [0.5, 1.0, 0.0], rtol=0, atol=1e-15)
    speed = math.hypot(0.5, 1.0)
    viscous = contact.shear_force(1e3, 2.0, vt, 0.5, 1e6)  # γ m |v| = 2236 < μ F_N
    assert np.allclose(viscous, -1e3 * 2.0 * vt, rtol=1e-14)
    assert not contact.shear_is_coulomb(1e3, 2.0, vt, 0.5, 1e6)
    coulomb = contact.shear_force(1e3, 2.0, vt, 0.5, -100.0)  # μ |F_N| = 50
    assert np.allclose(coulomb, -50.0 * vt / speed, rtol=1e-14)
    assert contact.shear_is_coulomb(1e3, 2.0, vt, 0.5, -100.0)
    assert not contact.shear_force(1e3, 2.0, np.zeros(3), 0.5, 1.0).any()


def test_torques_act_at_the_contact_point():
    n = np.array([1.0, 0.0, 0.0])
    f_s = np.array([0.0, -3.0, 0.0])
    t_i, t_j = contact.contact_torques(0.5, 2.0, n, f_s)
    # i's contact point is at +R_i n, j's at −R_j n and j feels −F_S: both give R n × F_S
    assert np.allclose(t_i, np.cross(0.5 * n, f_s)) and np.allclose(t_j, np.cross(-2.0 * n, -f_s))


def _random_contacts(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for k in range(count):
        r_i, r_j = rng.uniform(0.3, 1.5, 2)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        xi = rng.uniform(1e-5, 3e-2) * min(r_i, r_j)
        x_i = rng.normal(size=3)
        x_j = x_i + (r_i + r_j - xi) * n
        # the slower half slides viscously, the faster half reaches the Coulomb limit
        scale = 1e-3 if k % 2 == 0 else 30.0
        v_i, v_j, w_i, w_j = (scale * rng.normal(size=3) for _ in range(4))
        m_i, m_j = rng.uniform(0.5, 10.0, 2)
        yield x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, k


@pytest.mark.parametrize("wall_mass", ["infinite", "own"])
def test_pair_force_agrees_with_the_independent_paper_model(wall_mass):
    mat = pm.Material(y=1.3e8, nu=0.25, b=2e-4, gamma_s=1e3, mu=0.4)
    y_red = float(contact.reduced_modulus(mat.y, mat.nu))
    regimes = set()
    for x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, k in _random_contacts(11, 40):
        i_wall, j_wall = k % 4 == 1, k % 4 == 3
        limit = k % 3 == 0
        infinite = wall_mass == "infinite"
        si = pm.Sphere(tuple(x_i), tuple(v_i), tuple(w_i), r_i, m_i, infinite_mass=infinite and i_wall)
        sj = pm.Sphere(tuple(x_j), tuple(v_j), tuple(w_j), r_j, m_j, infinite_mass=infinite and j_wall)
        fi, _, ti, tj, slides = pm.forces_3d(si, sj, mat, limit)
        f, t_i, t_j = contact.pair_force(x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, y_reduced=y_red,
                                         B=mat.b, gamma_s=mat.gamma_s, mu=mat.mu, limit_damping=limit,
                                         i_wall=i_wall, j_wall=j_wall, wall_mass=wall_mass)
        scale = np.abs(fi).max()
        assert np.allclose(f, fi, rtol=0, atol=1e-12 * scale)
        assert np.allclose(t_i, ti, rtol=0, atol=1e-12 * scale * r_i)
        assert np.allclose(t_j, tj, rtol=0, atol=1e-12 * scale * r_j)
        regimes.add(slides)
    assert regimes == {True, False}


def test_pair_force_is_zero_apart_and_broadcasts():
    x_i = np.zeros((3, 3))
    x_j = np.array([[1.9, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]])
    v = np.array([[1.0, 2.0, 0.0]] * 3)
    z = np.zeros((3, 3))
    f, t_i, t_j = contact.pair_force(x_i, x_j, v, z, z, z, 1.0, 1.0, 1.0, 1.0, y_reduced=Y, B=1e-4,
                                     gamma_s=1e3, mu=0.5)
    assert f[0, 0] < 0.0 and t_i[0].any() and t_j[0].any()
    assert not f[1:].any() and not t_i[1:].any() and not t_j[1:].any()
    one, _, _ = contact.pair_force(x_i[0], x_j[0], v[0], z[0], z[0], z[0], 1.0, 1.0, 1.0, 1.0, y_reduced=Y,
                                   B=1e-4, gamma_s=1e3, mu=0.5)
    assert np.array_equal(one, f[0])


def test_pair_force_agrees_with_the_paper_model_in_2d():
    """The paper's 2D form of eqs. (3)-(4) (n^S = ẑ × n, scalar spins) is the 3D law restricted to the plane."""
    rng = np.random.default_rng(5)
    mat = pm.Material(y=1e8, nu=0.0, b=1e-4, gamma_s=1e3, mu=0.5)
    regimes = set()
    for k in range(30):
        r_i, r_j = rng.uniform(0.5, 1.4, 2)
        phi = rng.uniform(0.0, 2 * math.pi)
        n = np.array([math.cos(phi), math.sin(phi), 0.0])
        x_i = np.array([rng.normal(), rng.normal(), 0.0])
        x_j = x_i + (r_i + r_j - rng.uniform(1e-4, 2e-2)) * n
        scale = 1e-3 if k % 2 == 0 else 30.0
        v_i, v_j = (scale * np.append(rng.normal(size=2), 0.0) for _ in range(2))
        w_i, w_j = (np.array([0.0, 0.0, scale * rng.normal()]) for _ in range(2))
        m_i, m_j = rng.uniform(0.5, 10.0, 2)
        si = pm.Sphere(tuple(x_i), tuple(v_i), tuple(w_i), r_i, m_i)
        sj = pm.Sphere(tuple(x_j), tuple(v_j), tuple(w_j), r_j, m_j)
        fi, _, tzi, tzj, slides = pm.forces_2d(si, sj, mat, False)
        f, t_i, t_j = contact.pair_force(x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, y_reduced=mat.y,
                                         B=mat.b, gamma_s=mat.gamma_s, mu=mat.mu)
        big = np.abs(fi).max()
        assert np.allclose(f, fi, rtol=0, atol=1e-12 * big)
        assert np.allclose(t_i, [0.0, 0.0, tzi], rtol=0, atol=1e-12 * big * r_i)
        assert np.allclose(t_j, [0.0, 0.0, tzj], rtol=0, atol=1e-12 * big * r_j)
        regimes.add(slides)
    assert regimes == {True, False}
