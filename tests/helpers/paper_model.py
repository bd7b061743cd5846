"""Independent evaluation of the paper's contact law (Salueña & Pöschel 1999, eqs. 1-4) for the tests.

Written directly from the paper, pair by pair, in plain Python floats (cgs units), importing nothing of the
package: the oracle that the reference engine's kernels (``shakerdeck/reference/contact.py``) and the LAMMPS
plugin are checked against.

* eq. (1): F_N = Y/(1 − ν²) √R_eff (2/3 ξ^{3/2} + B √ξ dξ/dt), repulsive when positive;
* eq. (2): R_eff = R_i R_j / (R_i + R_j) (a flat wall: R_j → ∞, R_eff = R_i);
* eq. (3): F_S = −min(γ_s m_eff |v_rel|, μ |F_N|) along the sliding direction, m_eff = m_i m_j / (m_i + m_j)
  (an infinitely heavy body: the other one's mass);
* eq. (4): v_rel, the sliding velocity of the contact points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """``y`` Young modulus, ``nu`` Poisson ratio, ``b`` dissipative constant B (s), ``gamma_s`` (1/s), ``mu``."""

    y: float = 1e8
    nu: float = 0.0
    b: float = 1e-4
    gamma_s: float = 1e3
    mu: float = 0.5


@dataclass(frozen=True)
class Sphere:
    x: tuple[float, float, float]
    v: tuple[float, float, float]
    omega: tuple[float, float, float]
    radius: float
    mass: float
    infinite_mass: bool = False


def _sub(a, b):
    return tuple(p - q for p, q in zip(a, b, strict=True))


def _dot(a, b):
    return sum(p * q for p, q in zip(a, b, strict=True))


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _scale(s, a):
    return tuple(s * p for p in a)


def effective_mass(si: Sphere, sj: Sphere) -> float:
    if si.infinite_mass and not sj.infinite_mass:
        return sj.mass
    if sj.infinite_mass and not si.infinite_mass:
        return si.mass
    return si.mass * sj.mass / (si.mass + sj.mass)


def normal_force(si: Sphere, sj: Sphere, mat: Material, limit_damping: bool) -> tuple[float, float, float]:
    """F_N of eq. (1) (>0 repulsive), compression ξ and unit normal n from i to j."""
    d = _sub(sj.x, si.x)
    dist = math.sqrt(_dot(d, d))
    n = _scale(1.0 / dist, d)
    xi = si.radius + sj.radius - dist
    xidot = -_dot(_sub(sj.v, si.v), n)
    reff = si.radius * sj.radius / (si.radius + sj.radius)
    fn = mat.y / (1 - mat.nu**2) * math.sqrt(reff) * (2 / 3 * xi**1.5 + mat.b * math.sqrt(xi) * xidot)
    if limit_damping:
        fn = max(fn, 0.0)
    return fn, xi, n


def forces_2d(si: Sphere, sj: Sphere, mat: Material, limit_damping: bool):
    """Force on i, force on j, torque_z on i, torque_z on j, and whether the contact slides.

    The paper's 2D form: n^S = ẑ × n, v_rel = (ṙ_i − ṙ_j)·n^S + R_i Ω_i + R_j Ω_j (eq. 4), F_S = −sign(v_rel)
    min(γ_s m_eff |v_rel|, μ|F_N|) along n^S on i (eq. 3).
    """
    fn, _, n = normal_force(si, sj, mat, limit_damping)
    ns = (-n[1], n[0], 0.0)
    vrel = _dot(_sub(si.v, sj.v), ns) + si.radius * si.omega[2] + sj.radius * sj.omega[2]
    viscous = mat.gamma_s * effective_mass(si, sj) * abs(vrel)
    coulomb = mat.mu * abs(fn)
    fs = -math.copysign(min(viscous, coulomb), vrel) if vrel != 0 else 0.0
    fi = tuple(-fn * n[k] + fs * ns[k] for k in range(3))
    fj = _scale(-1.0, fi)
    # contact point r_i + R_i n: torque (R_i n) × (fs n^S) = R_i fs ẑ; for j: (−R_j n) × (−fs n^S) = R_j fs ẑ
    return fi, fj, si.radius * fs, sj.radius * fs, viscous > coulomb


def forces_3d(si: Sphere, sj: Sphere, mat: Material, limit_damping: bool):
    """Force on i and j, torque on i and j (vectors), and whether the contact slides (3D vector form)."""
    fn, _, n = normal_force(si, sj, mat, limit_damping)
    vi_c = tuple(a + b for a, b in zip(si.v, _cross(si.omega, _scale(si.radius, n)), strict=True))
    vj_c = tuple(a + b for a, b in zip(sj.v, _cross(sj.omega, _scale(-sj.radius, n)), strict=True))
    vc = _sub(vi_c, vj_c)
    vt = _sub(vc, _scale(_dot(vc, n), n))
    speed = math.sqrt(_dot(vt, vt))
    viscous = mat.gamma_s * effective_mass(si, sj) * speed
    coulomb = mat.mu * abs(fn)
    ft = _scale(-min(viscous, coulomb) / speed, vt) if speed > 0 else (0.0, 0.0, 0.0)
    fi = tuple(-fn * n[k] + ft[k] for k in range(3))
    fj = _scale(-1.0, fi)
    ti = _cross(_scale(si.radius, n), ft)
    tj = _cross(_scale(-sj.radius, n), _scale(-1.0, ft))
    return fi, fj, ti, tj, viscous > coulomb


def wall_forces_3d(
    grain: Sphere,
    n: tuple[float, float, float],
    xi: float,
    v_wall: tuple[float, float, float],
    mat: Material,
    limit_damping: bool,
):
    """Force and torque on ``grain`` pressed ``xi`` (cm) into a flat wall, and whether the contact slides.

    The wall is a body of infinite radius and mass that moves at ``v_wall`` and does not spin: eq. (2) gives
    R_eff = R_i, eq. (3) m_eff = m_i; ``n`` is the unit normal from the grain into the wall, dξ/dt = (v_i − v_w)·n,
    and the grain's contact point r_i + R_i n slides at v_i + ω_i × R_i n − v_w."""
    xidot = _dot(_sub(grain.v, v_wall), n)
    fn = mat.y / (1 - mat.nu**2) * math.sqrt(grain.radius) * (2 / 3 * xi**1.5 + mat.b * math.sqrt(xi) * xidot)
    if limit_damping:
        fn = max(fn, 0.0)
    vc = _sub(tuple(a + b for a, b in zip(grain.v, _cross(grain.omega, _scale(grain.radius, n)), strict=True)), v_wall)
    vt = _sub(vc, _scale(_dot(vc, n), n))
    speed = math.sqrt(_dot(vt, vt))
    viscous = mat.gamma_s * grain.mass * speed
    coulomb = mat.mu * abs(fn)
    ft = _scale(-min(viscous, coulomb) / speed, vt) if speed > 0 else (0.0, 0.0, 0.0)
    f = tuple(-fn * n[k] + ft[k] for k in range(3))
    return f, _cross(_scale(grain.radius, n), ft), viscous > coulomb
