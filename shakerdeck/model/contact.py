"""The contact law of Salueña & Pöschel (1999), eqs. (1)-(4): the Python twin of
``custom_pair/hertz_viscoelastic_kernel.h`` (cgs units).

Conventions (the plugin's, see docs/CONTRACTS.md): the unit normal ``n`` points from i to j,
ξ = R_i + R_j − |r_j − r_i| > 0 is the compression and dξ/dt = (v_i − v_j)·n its rate;
``y_reduced`` is Y* = Y/(1 − ν²) (dyn/cm²) and ``B`` the dissipative constant (s).

* eq. (1): F_N = Y* √R_eff (2/3 ξ^{3/2} + B √ξ dξ/dt), acting on i along −n (repulsive when F_N > 0);
* eq. (2): R_eff = R_i R_j / (R_i + R_j);
* eq. (3): F_S on i = −min(γ_s m_eff |v_rel|, μ |F_N|) v_rel/|v_rel|, m_eff with the ``wall_mass`` treatment
  (:func:`effective_mass`); the normal motion against a driven wall particle has the grain's mass whatever
  ``wall_mass`` (:func:`normal_motion_mass`, for the Hertz time and the restitution theory);
* eq. (4): v_rel = tangential part of v_i − v_j + (R_i ω_i + R_j ω_j) × n (the contact points' velocity);
* torques: R_i n × F_S on i and R_j n × F_S on j;
* elastic energy 4/15 Y* √R_eff ξ^{5/2}, whose −d/dξ is the elastic part of eq. (1).

Every function accepts numpy arrays and broadcasts; vectors are arrays whose last axis has length 3.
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


def effective_mass(m_i: ArrayLike, m_j: ArrayLike, *, i_wall: ArrayLike = False, j_wall: ArrayLike = False,
                   wall_mass: str = "infinite") -> np.ndarray:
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


def normal_motion_mass(m_i: ArrayLike, m_j: ArrayLike, *, i_wall: ArrayLike = False,
                       j_wall: ArrayLike = False) -> np.ndarray:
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


def normal_force(y_reduced: ArrayLike, r_eff: ArrayLike, xi: ArrayLike, xidot: ArrayLike, B: ArrayLike,
                 *, limit_damping: bool = False) -> np.ndarray:
    """F_N (dyn, > 0 repulsive) of eq. (1) at compression ξ > 0 (cm) and rate dξ/dt (cm/s).

    F_N = Y* √R_eff (2/3 ξ^{3/2} + B √ξ dξ/dt); with ``limit_damping`` F_N = max(F_N, 0).
    """
    xi = _f(xi)
    fn = _f(y_reduced) * np.sqrt(_f(r_eff) * xi) * (2.0 / 3.0 * xi + _f(B) * _f(xidot))
    return np.maximum(fn, 0.0) if limit_damping else fn


def elastic_energy(y_reduced: ArrayLike, r_eff: ArrayLike, xi: ArrayLike) -> np.ndarray:
    """Elastic energy 4/15 Y* √R_eff ξ^{5/2} (erg) of a contact at compression ξ (cm)."""
    return 4.0 / 15.0 * _f(y_reduced) * np.sqrt(_f(r_eff)) * _f(xi) ** 2.5


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1, keepdims=True)


def sliding_velocity(v_i: ArrayLike, v_j: ArrayLike, w_i: ArrayLike, w_j: ArrayLike, r_i: ArrayLike,
                     r_j: ArrayLike, n: ArrayLike) -> np.ndarray:
    """v_rel (cm/s) of eq. (4): tangential part of v_i − v_j + (R_i ω_i + R_j ω_j) × n.

    Velocities in cm/s, spins ω in rad/s, radii in cm, ``n`` the unit normal from i to j.
    """
    n = _f(n)
    r_i, r_j = _f(r_i)[..., None], _f(r_j)[..., None]
    vc = _f(v_i) - _f(v_j) + np.cross(r_i * _f(w_i) + r_j * _f(w_j), n)
    return vc - _dot(vc, n) * n


def shear_force(gamma_s: ArrayLike, m_eff: ArrayLike, v_rel: ArrayLike, mu: ArrayLike,
                f_n: ArrayLike) -> np.ndarray:
    """F_S on i (dyn) of eq. (3): −min(γ_s m_eff |v_rel|, μ |F_N|) v_rel/|v_rel|; zero when v_rel = 0.

    γ_s in 1/s, m_eff in g, v_rel in cm/s (last axis 3), F_N in dyn.
    """
    v_rel = _f(v_rel)
    speed = np.sqrt(np.sum(v_rel * v_rel, axis=-1))
    magnitude = np.minimum(_f(gamma_s) * _f(m_eff) * speed, _f(mu) * np.abs(_f(f_n)))
    scale = np.divide(-magnitude, speed, out=np.zeros(np.broadcast(magnitude, speed).shape), where=speed > 0.0)
    return scale[..., None] * v_rel


def shear_is_coulomb(gamma_s: ArrayLike, m_eff: ArrayLike, v_rel: ArrayLike, mu: ArrayLike,
                     f_n: ArrayLike) -> np.ndarray:
    """True where eq. (3) is in its Coulomb regime, γ_s m_eff |v_rel| > μ |F_N| (arguments as shear_force)."""
    speed = np.sqrt(np.sum(_f(v_rel) ** 2, axis=-1))
    return _f(gamma_s) * _f(m_eff) * speed > _f(mu) * np.abs(_f(f_n))


def contact_torques(r_i: ArrayLike, r_j: ArrayLike, n: ArrayLike, f_s: ArrayLike
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Torques (dyn·cm) of the shear force F_S on i: (R_i n × F_S on i, R_j n × F_S on j)."""
    t = np.cross(_f(n), _f(f_s))
    return _f(r_i)[..., None] * t, _f(r_j)[..., None] * t


def pair_force(x_i: ArrayLike, x_j: ArrayLike, v_i: ArrayLike, v_j: ArrayLike, w_i: ArrayLike, w_j: ArrayLike,
               r_i: ArrayLike, r_j: ArrayLike, m_i: ArrayLike, m_j: ArrayLike, *, y_reduced: float, B: float,
               gamma_s: float, mu: float, limit_damping: bool = False, i_wall: ArrayLike = False,
               j_wall: ArrayLike = False, wall_mass: str = "infinite"
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Force on i and torques on i and j of eqs. (1)-(4) (dyn, dyn·cm); F_j = −F_i; zeros where apart.

    Positions in cm, velocities in cm/s, spins in rad/s, radii in cm, masses in g (vectors: last axis 3).
    """
    d = _f(x_j) - _f(x_i)
    dist = np.sqrt(np.sum(d * d, axis=-1))
    r_i, r_j = _f(r_i), _f(r_j)
    touching = dist < r_i + r_j
    safe = np.where(touching, dist, 1.0)
    n = d / safe[..., None]
    xi = np.where(touching, r_i + r_j - dist, 0.0)
    xidot = _dot(_f(v_i) - _f(v_j), n)[..., 0]
    r_eff = effective_radius(r_i, r_j)
    f_n = normal_force(y_reduced, r_eff, xi, xidot, B, limit_damping=limit_damping)
    m_eff = effective_mass(m_i, m_j, i_wall=i_wall, j_wall=j_wall, wall_mass=wall_mass)
    f_s = shear_force(gamma_s, m_eff, sliding_velocity(v_i, v_j, w_i, w_j, r_i, r_j, n), mu, f_n)
    t_i, t_j = contact_torques(r_i, r_j, n, f_s)
    on = touching[..., None]
    return (np.where(on, -f_n[..., None] * n + f_s, 0.0), np.where(on, t_i, 0.0), np.where(on, t_j, 0.0))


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
