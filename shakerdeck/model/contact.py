"""The quantities derived from the contact law of Salueña & Pöschel (1999), eqs. (1)-(4) (cgs units): the
effective radius and mass, Y*, B, the Hertz stiffness, elastic energy, largest compression and contact time,
for the spec's derived values, the stock decks' coefficients and the lint rules.

The force law itself is written once in Python, as the reference engine's kernels
(:mod:`shakerdeck.reference.contact`, the twin of ``custom_pair/hertz_viscoelastic_kernel.h``); the tests
check both against an independent evaluation of the paper's formulas (``tests/helpers/paper_model.py``).

Conventions (the plugin's, see docs/CONTRACTS.md): ξ = R_i + R_j − |r_j − r_i| > 0 is the compression;
``y_reduced`` is Y* = Y/(1 − ν²) (dyn/cm²) and ``B`` the dissipative constant (s).

* eq. (1): F_N = Y* √R_eff (2/3 ξ^{3/2} + B √ξ dξ/dt), whose elastic part k ξ^{3/2} (k: :func:`hertz_stiffness`)
  is −d/dξ of the elastic energy 4/15 Y* √R_eff ξ^{5/2} (:func:`elastic_energy`);
* eq. (2): R_eff = R_i R_j / (R_i + R_j);
* eq. (3): m_eff with the ``wall_mass`` treatment (:func:`effective_mass`); the normal motion against a driven
  wall particle has the grain's mass whatever ``wall_mass`` (:func:`normal_motion_mass`, for the Hertz time and
  the restitution theory).

Every function accepts numpy arrays and broadcasts.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

WALL_MASS_MODES = ("infinite", "own")
HERTZ_TIME_FACTOR = 2.87


def _f(a: ArrayLike) -> np.ndarray:
    return np.asarray(a, dtype=float)


def effective_radius(r_i: ArrayLike, r_j: ArrayLike) -> np.ndarray:
    """R_eff = R_i R_j / (R_i + R_j) (cm) of eq. (2)."""
    r_i, r_j = _f(r_i), _f(r_j)
    return r_i * r_j / (r_i + r_j)


def effective_mass(
    m_i: ArrayLike, m_j: ArrayLike, *, i_wall: ArrayLike = False, j_wall: ArrayLike = False, wall_mass: str = "infinite"
) -> np.ndarray:
    """m_eff (g) of eq. (3), with the wall treatment of ``wall_mass``.

    ``"infinite"``: a wall particle (``i_wall``/``j_wall``) counts as infinitely heavy, so a grain–wall contact
    has the grain's mass; ``"own"``: every contact has m_i m_j / (m_i + m_j). Two grains, or two wall
    particles, always have m_i m_j / (m_i + m_j).
    """
    if wall_mass not in WALL_MASS_MODES:
        raise ValueError(f"wall_mass must be one of {', '.join(WALL_MASS_MODES)}, not {wall_mass!r}")
    m_i, m_j = _f(m_i), _f(m_j)
    both = m_i * m_j / (m_i + m_j)
    if wall_mass == "own":
        return both
    i_wall, j_wall = np.asarray(i_wall, bool), np.asarray(j_wall, bool)
    return np.where(j_wall & ~i_wall, m_i, np.where(i_wall & ~j_wall, m_j, both))


def normal_motion_mass(
    m_i: ArrayLike, m_j: ArrayLike, *, i_wall: ArrayLike = False, j_wall: ArrayLike = False
) -> np.ndarray:
    """Reduced mass (g) of the normal relative motion, for the Hertz time and the restitution theory.

    Wall particles follow a prescribed motion (``fix move``), so against one the relative motion has the
    grain's mass whatever ``wall_mass`` says (``wall_mass`` enters eq. (3) only); otherwise
    m_i m_j / (m_i + m_j). Equal to :func:`effective_mass` with ``wall_mass = "infinite"``.
    """
    return effective_mass(m_i, m_j, i_wall=i_wall, j_wall=j_wall, wall_mass="infinite")


def reduced_modulus(youngs: ArrayLike, poisson: ArrayLike) -> np.ndarray:
    """Y* = Y / (1 − ν²) (dyn/cm²) from Young's modulus Y (dyn/cm²) and Poisson's ratio ν."""
    return _f(youngs) / (1.0 - _f(poisson) ** 2)


def dissipative_constant(gamma_n: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """B = γ_n / Y* (s) from the normal damping γ_n (dyn·s/cm²)."""
    return _f(gamma_n) / _f(y_reduced)


def hertz_stiffness(y_reduced: ArrayLike, r_eff: ArrayLike) -> np.ndarray:
    """k = 2/3 Y* √R_eff (dyn/cm^{3/2}), so that the elastic part of eq. (1) is k ξ^{3/2}."""
    return 2.0 / 3.0 * _f(y_reduced) * np.sqrt(_f(r_eff))


def elastic_energy(y_reduced: ArrayLike, r_eff: ArrayLike, xi: ArrayLike) -> np.ndarray:
    """Elastic energy 4/15 Y* √R_eff ξ^{5/2} (erg) of a contact at compression ξ (cm)."""
    return 4.0 / 15.0 * _f(y_reduced) * np.sqrt(_f(r_eff)) * _f(xi) ** 2.5


def hertz_max_compression(v: ArrayLike, r_eff: ArrayLike, m_eff: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """Largest compression ξ_max (cm) of an elastic Hertz contact at impact speed ``v`` (cm/s).

    From 4/15 Y* √R_eff ξ_max^{5/2} = m_eff v² / 2: ξ_max = (15 m_eff v² / (8 Y* √R_eff))^{2/5}.
    """
    return (15.0 * _f(m_eff) * _f(v) ** 2 / (8.0 * _f(y_reduced) * np.sqrt(_f(r_eff)))) ** 0.4


def wall_pass_speed(r: ArrayLike, m: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """Impact speed (cm/s) at which a grain of radius ``r`` (cm) and mass ``m`` (g) hitting a flat wall (R_eff = r,
    m_eff = m) head on is compressed by its own radius, elastically: 4/15 Y* √r r^{5/2} = m v² / 2, so
    v = √(8 Y* r³ / (15 m)) (spheres: √(2 Y* / (5 π ρ)), whatever the radius). ξ_max grows as v^{4/5}, so at
    2^{5/4} v the compression reaches 2r: a flat wall that acts while 0 < ξ < 2r lets such a grain through."""
    return np.sqrt(8.0 * _f(y_reduced) * _f(r) ** 3 / (15.0 * _f(m)))


def hertz_contact_time(v: ArrayLike, r_eff: ArrayLike, m_eff: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """Duration (s) of an elastic Hertz contact at impact speed ``v`` (cm/s).

    t_c = 2.87 (m_eff² / (R_eff E*² v))^{1/5} with E* = y_reduced/2, y_reduced = Y/(1-ν²) in dyn/cm².
    """
    e_star = _f(y_reduced) / 2.0
    return HERTZ_TIME_FACTOR * (_f(m_eff) ** 2 / (_f(r_eff) * e_star**2 * _f(v))) ** 0.2
