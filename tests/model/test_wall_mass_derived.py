"""wall_mass in the derived quantities and the stock coefficients: eq. (3) only, never the normal motion."""

from __future__ import annotations

import pytest

from shakerdeck.deck.stock import stock_coefficients
from shakerdeck.model import contact, restitution
from shakerdeck.specification.derived import derived, grain_mass, pair_effective, shear_mass
from shakerdeck.specification.schema import spec_from_dict


def _spec(wall_mass: str, classes: int = 2):
    return spec_from_dict({"material": {"wall_mass": wall_mass, "radius_classes": classes}})


def test_pair_effective_and_shear_mass():
    for wm in ("infinite", "own"):
        s = _spec(wm)
        m1, m2 = grain_mass(s, 0.7), grain_mass(s, 1.1)
        assert pair_effective(s, 0.7, 1.1, wall=True) == pytest.approx((0.7 * 1.1 / 1.8, m1))
        assert pair_effective(s, 0.7, 1.1) == pytest.approx((0.7 * 1.1 / 1.8, m1 * m2 / (m1 + m2)))
        assert shear_mass(s, 0.7, 1.1) == pytest.approx(m1 * m2 / (m1 + m2))
    assert shear_mass(_spec("own"), 0.7, 1.1, wall=True) == pytest.approx(m1 * m2 / (m1 + m2))
    assert shear_mass(_spec("infinite"), 0.7, 1.1, wall=True) == pytest.approx(m1)


def test_epsilon_v0_wall_uses_the_grain_mass_for_either_wall_mass():
    d_own, d_inf = derived(_spec("own")), derived(_spec("infinite"))
    s = _spec("own")
    r = d_own["r_mean"]
    expected = float(restitution.epsilon_pade(d_own["B"], d_own["v_drive"], r / 2, grain_mass(s, r), 1e8))
    assert d_own["epsilon_v0_wall"] == pytest.approx(expected, rel=1e-14)
    assert d_own == d_inf


@pytest.mark.parametrize("wall_mass", ["infinite", "own"])
def test_stock_wall_damping_equals_the_exact_law_at_the_representatives(wall_mass):
    """Stock walls are ~infinitely heavy, so stock m_eff is the grain's mass: η₀ m = γ_n, η_t(a_ref) = γ_s m_eff."""
    s = _spec(wall_mass)
    d = derived(s)
    st = stock_coefficients(s, d)
    r_wall = d["r_mean"]
    for cls in st["classes"]:
        pair = next(p for p in st["pairs"] if {p["i"], p["j"]} == {cls["type"], st["wall_type"]})
        r_eff = cls["r_rep"] * r_wall / (cls["r_rep"] + r_wall)
        m_stock = grain_mass(s, cls["r_rep"])
        assert pair["eta_n0"] * m_stock == pytest.approx(s.material.gamma_n, rel=1e-12)
        m_shear = shear_mass(s, cls["r_rep"], r_wall, wall=True)
        xi_max = float(contact.hertz_max_compression(d["v_drive"], r_eff, m_stock, s.material.y_reduced))
        assert pair["a_ref"] == pytest.approx((r_eff * xi_max) ** 0.5, rel=1e-12)
        lammps_eta_t = pair["x_gamma_t"] * pair["eta_n0"] * pair["a_ref"] * m_stock
        liggghts_eta_t = pair["gamma_t"] * pair["a_ref"] * m_stock
        assert lammps_eta_t == pytest.approx(s.material.gamma_s * m_shear, rel=1e-12)
        assert liggghts_eta_t == pytest.approx(s.material.gamma_s * m_shear, rel=1e-12)
        assert pair["kn"] == pytest.approx(2.0 / 3.0 * s.material.y_reduced, rel=1e-15)
