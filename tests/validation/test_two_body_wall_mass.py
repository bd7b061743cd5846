"""Collision's masses under wall_mass infinite/own: eq. (3)'s m_eff vs the normal motion's reduced mass."""

from __future__ import annotations

import pytest

from shakerdeck.model import contact, restitution
from shakerdeck.validation.two_body import Collision, collide


def _wall(wall_mass: str, **kw) -> Collision:
    return Collision(
        gamma_n=1e4,
        v_n=100.0,
        radii=(0.8, 1.2),
        wall=True,
        wall_mass=wall_mass,
        drive_frequency=0.1,
        limit_damping=True,
        steps_per_contact=500,
        **kw,
    )


def test_m_eff_follows_wall_mass_like_the_plugin():
    own, infinite = _wall("own"), _wall("infinite")
    m, _ = own.masses()  # particle 0 is the wall particle
    assert own.m_eff == pytest.approx(m[0] * m[1] / (m[0] + m[1]), rel=1e-15)
    assert infinite.m_eff == pytest.approx(m[1], rel=1e-15)
    assert own.m_eff == pytest.approx(float(contact.effective_mass(m[0], m[1], i_wall=True, wall_mass="own")))


def test_normal_motion_uses_the_grain_mass_for_either_wall_mass():
    own, infinite = _wall("own"), _wall("infinite")
    m, _ = own.masses()
    for c in (own, infinite):
        assert c.m_normal == pytest.approx(m[1], rel=1e-15)
        assert c.hertz_time() == pytest.approx(float(contact.hertz_contact_time(100.0, 0.48, m[1], 1e8)), rel=1e-14)
    assert own.timestep() == infinite.timestep()
    assert own.theory() == infinite.theory()


def test_wall_mass_own_theory_matches_the_measured_collision():
    """The driven wall particle moves by prescription: ε and t_c follow the grain's mass, not eq. (3)'s m_eff."""
    c = _wall("own")
    res = collide(c, "reference")
    th = c.theory()
    assert res.epsilon == pytest.approx(th["pade"], abs=2e-4)
    assert res.contact_time == pytest.approx(collide(_wall("infinite"), "reference").contact_time, rel=1e-12)
    # theory with eq. (3)'s m_eff (both masses) would be far off
    assert abs(res.epsilon - float(restitution.epsilon_pade(c.B, c.v_n, c.r_eff, c.m_eff, c.y_reduced))) > 0.02
