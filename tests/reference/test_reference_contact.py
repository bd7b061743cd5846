"""The reference integrator's contact law (eqs. 1-4), the package's one Python force law, against hand formulas, the
independent paper model (tests/helpers/paper_model.py), energy and restitution theory."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import paper_model as pm

from shakerdeck.model import contact as model_contact
from shakerdeck.model import restitution
from shakerdeck.reference.contact import contact_force, param_vector
from shakerdeck.reference.integrator import Simulation, mass_and_inertia
from shakerdeck.validation.two_body import Collision, collide

Y = 1e8


def test_contact_force_matches_formulas_in_3d():
    rng = np.random.default_rng(3)
    ri, rj, mi, mj = 0.9, 1.3, 2.0, 5.0
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    xi_ = 0.01
    x_i = np.array([0.3, -0.2, 0.5])
    x_j = x_i + (ri + rj - xi_) * n
    v_i, v_j, w_i, w_j = (rng.normal(size=3) for _ in range(4))
    B, gs, mu = 2e-4, 1e3, 0.5
    f, ti, tj = contact_force(x_i, x_j, v_i, v_j, w_i, w_j, ri, rj, mi, mj, param_vector(Y, B, gs, mu, False))
    reff, meff = ri * rj / (ri + rj), mi * mj / (mi + mj)
    xidot = np.dot(v_i - v_j, n)
    fn = Y * np.sqrt(reff) * (2 / 3 * xi_**1.5 + B * np.sqrt(xi_) * xidot)
    vc = v_i - v_j + np.cross(ri * w_i + rj * w_j, n)
    vt = vc - np.dot(vc, n) * n
    ft = -min(gs * meff * np.linalg.norm(vt), mu * abs(fn)) * vt / np.linalg.norm(vt)
    assert np.allclose(f, -fn * n + ft, rtol=1e-12, atol=0)
    assert np.allclose(ti, ri * np.cross(n, ft), rtol=1e-12, atol=1e-300)
    assert np.allclose(tj, rj * np.cross(n, ft), rtol=1e-12, atol=1e-300)
    # no contact, no force
    f0, _, _ = contact_force(
        x_i, x_i + (ri + rj + 1e-9) * n, v_i, v_j, w_i, w_j, ri, rj, mi, mj, param_vector(Y, B, gs, mu, False)
    )
    assert not f0.any()


def test_limit_damping_clamps_and_wall_mass_sets_meff():
    x_i, x_j = np.zeros(3), np.array([1.999, 0.0, 0.0])
    v_i, v_j = np.array([-50.0, 1.0, 0.0]), np.zeros(3)  # separating fast: eq. (1) attracts
    z = np.zeros(3)
    f_lit, _, _ = contact_force(x_i, x_j, v_i, v_j, z, z, 1.0, 1.0, 2.0, 3.0, param_vector(Y, 1e-3, 1e3, 0.5, False))
    f_lim, _, _ = contact_force(x_i, x_j, v_i, v_j, z, z, 1.0, 1.0, 2.0, 3.0, param_vector(Y, 1e-3, 1e3, 0.5, True))
    assert f_lit[0] > 0.0  # attraction pulls i towards j (+x)
    assert f_lim[0] == 0.0 and f_lim[1] == 0.0  # no normal force, so no Coulomb force either
    # slow sliding: viscous branch, γ_s m_eff v_t with m_eff = m_grain against an infinite-mass wall particle
    v_i = np.array([0.0, 1e-3, 0.0])
    for wall_mass, meff in (("infinite", 2.0), ("own", 2.0 * 3.0 / 5.0)):
        f, _, _ = contact_force(
            x_i, x_j, v_i, v_j, z, z, 1.0, 1.0, 2.0, 3.0, param_vector(Y, 0.0, 1e3, 0.5, False, wall_mass), jwall=True
        )
        assert f[1] == pytest.approx(-1e3 * meff * 1e-3, rel=1e-12)


def test_elastic_collision_conserves_energy_and_gives_eps_one():
    """B = 0, γ_s = 0: kinetic + elastic energy is constant through an oblique collision, ε = 1."""
    r = np.array([1.0, 0.8])
    m, inertia = mass_and_inertia(r, 2.0, "sphere")
    v = np.array([[30.0, 5.0, 0.0], [-30.0 * m[0] / m[1], -5.0 * m[0] / m[1], 0.0]])
    sim = Simulation(
        x=np.array([[0.0, 0.0, 0.0], [1.8 + 1e-6, 0.3, 0.0]]),
        v=v,
        omega=np.zeros((2, 3)),
        radius=r,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(2, bool),
        params=param_vector(Y, 0.0, 0.0, 0.5, False),
        dt=2e-7,
    )
    e0 = sim.kinetic_energy()
    energies = []
    for _ in range(150):
        sim.run(100)
        energies.append(sim.kinetic_energy() + sim.elastic_energy())
    assert sim.elastic_energy() == 0.0  # apart again
    assert max(energies) - min(energies) < 1e-7 * e0
    assert np.max(np.abs(np.array(energies) - e0)) < 1e-6 * e0


@pytest.mark.parametrize(("gamma_n", "v"), [(1e2, 251.3), (1e3, 10.0), (1e4, 1.0), (1e4, 251.3)])
def test_reference_epsilon_matches_pade_with_limit_damping(gamma_n, v):
    c = Collision(gamma_n=gamma_n, v_n=v, radii=(0.7, 1.2), limit_damping=True)
    eps = collide(c, "reference").epsilon
    pade = float(restitution.epsilon_pade(c.B, v, c.r_eff, c.m_eff, Y))
    assert eps == pytest.approx(pade, abs=1e-4)


def test_literal_model_has_lower_epsilon_and_matches_series_at_small_v_star():
    hard = Collision(gamma_n=1e4, v_n=251.3, limit_damping=False)
    eps_lit = collide(hard, "reference").epsilon
    assert eps_lit < hard.theory()["pade"] - 1e-3  # attraction at the end of the contact costs energy
    soft = Collision(gamma_n=1e3, v_n=1.0, limit_damping=False)
    th = soft.theory()
    assert th["v_star"] < 0.2
    assert collide(soft, "reference").epsilon == pytest.approx(th["series"], abs=1e-5)


def test_reference_agrees_with_lammps_in_3d():
    """An oblique 3D collision with spins: velocities and angular velocities after contact, both engines."""
    from shakerdeck.validation.small_system import SmallSystem, open_engine

    n = np.array([1.2, 0.9, 1.1]) / np.linalg.norm([1.2, 0.9, 1.1])
    s = SmallSystem(
        x=[[0.0, 0.0, 0.0], 1.95 * n],
        v=[[40.0, 30.0, 20.0], [-10.0, 0.0, 5.0]],
        omega=[[3.0, -2.0, 1.0], [0.0, 4.0, -1.0]],
        radius=[1.0, 0.9],
        is_wall=[False, False],
        dt=2e-6,
        B=2e-5,
        dimension=3,
    )
    out = {}
    for engine in ("reference", "lammps"):
        r = open_engine(s, engine)
        try:
            r.run(3000)
            out[engine] = (r.velocities, r.angular_velocities)
            assert np.linalg.norm(r.positions[1] - r.positions[0]) > 1.9  # apart again
        finally:
            r.close()
    v_ref, w_ref = out["reference"]
    v_lmp, w_lmp = out["lammps"]
    assert np.abs(v_ref - s.v).max() > 1.0 and np.abs(w_ref - s.omega).max() > 1.0
    assert np.allclose(v_ref, v_lmp, rtol=0, atol=2e-3 * np.abs(s.v).max())
    assert np.allclose(w_ref, w_lmp, rtol=0, atol=2e-3 * np.abs(w_ref).max())


def _random_contacts(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for k in range(count):
        r_i, r_j = rng.uniform(0.3, 1.5, 2)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        x_i = rng.normal(size=3)
        x_j = x_i + (r_i + r_j - rng.uniform(1e-5, 3e-2) * min(r_i, r_j)) * n
        scale = 1e-3 if k % 2 == 0 else 30.0  # slow: viscous shear; fast: Coulomb limit
        v_i, v_j, w_i, w_j = (scale * rng.normal(size=3) for _ in range(4))
        m_i, m_j = rng.uniform(0.5, 10.0, 2)
        yield x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, k


@pytest.mark.parametrize("wall_mass", ["infinite", "own"])
def test_kernel_agrees_with_the_paper_model_on_random_contacts(wall_mass):
    """The kernel against the independent evaluation of eqs. (1)-(4): both regimes of eq. (3), walls on either
    side, Y* from Y and ν, with and without the clamp of the normal force."""
    mat = pm.Material(y=1.3e8, nu=0.25, b=2e-4, gamma_s=1e3, mu=0.4)
    y_red = mat.y / (1 - mat.nu**2)
    coulomb_seen = set()
    for x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, k in _random_contacts(7, 60):
        i_wall, j_wall = k % 4 == 1, k % 4 == 3
        limit = k % 3 == 0
        f, t_i, t_j = contact_force(
            x_i,
            x_j,
            v_i,
            v_j,
            w_i,
            w_j,
            r_i,
            r_j,
            m_i,
            m_j,
            param_vector(y_red, mat.b, mat.gamma_s, mat.mu, limit, wall_mass),
            iwall=i_wall,
            jwall=j_wall,
        )
        heavy = wall_mass == "infinite"
        si = pm.Sphere(tuple(x_i), tuple(v_i), tuple(w_i), r_i, m_i, infinite_mass=heavy and i_wall)
        sj = pm.Sphere(tuple(x_j), tuple(v_j), tuple(w_j), r_j, m_j, infinite_mass=heavy and j_wall)
        f_p, fj_p, t_i_p, t_j_p, slides = pm.forces_3d(si, sj, mat, limit)
        big = np.abs(f_p).max()
        assert np.allclose(f, f_p, rtol=0, atol=1e-12 * big)
        assert np.allclose(-f, fj_p, rtol=0, atol=1e-12 * big)
        assert np.allclose(t_i, t_i_p, rtol=0, atol=1e-12 * big * r_i)
        assert np.allclose(t_j, t_j_p, rtol=0, atol=1e-12 * big * r_j)
        coulomb_seen.add(slides)
    assert coulomb_seen == {True, False}


def test_kernel_agrees_with_the_paper_model_in_2d():
    """The paper's 2D form of eqs. (3)-(4) (n^S = ẑ × n, scalar spins) is the kernel's 3D law in the plane."""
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
        f, t_i, t_j = contact_force(
            x_i, x_j, v_i, v_j, w_i, w_j, r_i, r_j, m_i, m_j, param_vector(mat.y, mat.b, mat.gamma_s, mat.mu, False)
        )
        big = np.abs(fi).max()
        assert np.allclose(f, fi, rtol=0, atol=1e-12 * big)
        assert np.allclose(t_i, [0.0, 0.0, tzi], rtol=0, atol=1e-12 * big * r_i)
        assert np.allclose(t_j, [0.0, 0.0, tzj], rtol=0, atol=1e-12 * big * r_j)
        regimes.add(slides)
    assert regimes == {True, False}


def test_elastic_energy_of_the_simulation_uses_model_contact():
    r = np.array([1.0, 0.8, 0.6])
    x = np.array([[0.0, 0.0, 0.0], [1.79, 0.0, 0.0], [0.0, 1.58, 0.0]])
    m, inertia = mass_and_inertia(r, 2.0, "sphere")
    sim = Simulation(
        x=x,
        v=np.zeros((3, 3)),
        omega=np.zeros((3, 3)),
        radius=r,
        mass=m,
        inertia=inertia,
        is_wall=np.zeros(3, bool),
        params=param_vector(Y, 0.0, 0.0, 0.5, False),
        dt=1e-7,
    )
    expected = sum(
        float(
            model_contact.elastic_energy(
                Y, model_contact.effective_radius(r[0], r[k]), r[0] + r[k] - np.linalg.norm(x[k])
            )
        )
        for k in (1, 2)
    )
    assert sim.elastic_energy() == pytest.approx(expected, rel=1e-12)
    assert sim.elastic_energy() == pytest.approx(
        4 / 15 * Y * (math.sqrt(0.8 / 1.8) * 0.01**2.5 + math.sqrt(0.6 / 1.6) * 0.02**2.5), rel=1e-9
    )
