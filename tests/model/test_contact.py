"""model/contact.py: each derived quantity of the contact law against hand arithmetic and energy (the force law
itself: tests/reference/test_reference_contact.py against the independent paper model)."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
        (False, False, both, both),
        (True, False, m_j, both),
        (False, True, m_i, both),
        (True, True, both, both),
    ]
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


def test_elastic_energy_is_the_potential_of_the_elastic_force():
    r_eff, xi, h = 0.7, 3e-3, 1e-7
    de = (contact.elastic_energy(Y, r_eff, xi + h) - contact.elastic_energy(Y, r_eff, xi - h)) / (2 * h)
    elastic_force = Y * math.sqrt(r_eff) * 2 / 3 * xi**1.5  # eq. (1) at dξ/dt = 0
    assert float(de) == pytest.approx(elastic_force, rel=1e-8)
    assert float(contact.hertz_stiffness(Y, r_eff)) * xi**1.5 == pytest.approx(elastic_force, rel=1e-14)
    assert float(contact.elastic_energy(Y, r_eff, xi)) == pytest.approx(
        4 / 15 * Y * math.sqrt(r_eff) * xi**2.5, rel=1e-14
    )


def test_hertz_max_compression_stores_the_kinetic_energy():
    v, r_eff, m_eff = 120.0, 0.5, 1.7
    xi_max = contact.hertz_max_compression(v, r_eff, m_eff, Y)
    assert float(contact.elastic_energy(Y, r_eff, xi_max)) == pytest.approx(0.5 * m_eff * v**2, rel=1e-12)


def test_hertz_contact_time_is_shared_with_restitution():
    from shakerdeck.model import restitution

    assert restitution.hertz_contact_time is contact.hertz_contact_time
    t = float(contact.hertz_contact_time(10.0, 0.5, 1.0, Y))
    assert t == pytest.approx(2.87 * (1.0 / (0.5 * (Y / 2) ** 2 * 10.0)) ** 0.2, rel=1e-14)
