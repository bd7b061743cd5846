"""The contact law of Salueña & Pöschel (1999), eqs. (1)-(4), as numba kernels (cgs units).

This module is the package's one Python force law (the plugin's ``custom_pair/hertz_viscoelastic_kernel.h`` is
its C++ twin; tests/reference compare it with an independent evaluation of the paper's formulas,
``tests/helpers/paper_model.py``); the derived quantities (Y*, R_eff, the Hertz scales) are in
:mod:`shakerdeck.model.contact`. It never calls LAMMPS.
Conventions (the same as the plugin's, see docs/CONTRACTS.md): the unit normal ``n`` points from i to j,
ξ = R_i + R_j − |r_ij|, dξ/dt = (v_i − v_j)·n, and

* normal (eq. 1): F_N = Y* √R_eff (2/3 ξ^{3/2} + B √ξ dξ/dt), acting on i along −n (repulsive when F_N > 0);
  with ``limit_damping`` F_N = max(F_N, 0);
* contact-point velocity (eq. 4): v_c = v_i − v_j + (R_i ω_i + R_j ω_j) × n, tangential part v_t;
* shear (eq. 3): F_t on i = −min(γ_s m_eff |v_t|, μ |F_N|) v_t/|v_t|;
* torques: R_i n × F_t on i and R_j n × F_t on j; with ``torque = "paper"`` (a DIAGNOSTIC, never the model)
  the paper's printed M_i = F R_i, M_j = −F R_j: the sphere of the higher index (atom id) gets the opposite
  of its physical torque.

Y* = Y/(1 − ν²) is ``y_reduced``; with ``wall_mass`` infinite a grain–wall contact has m_eff = m_grain.

A flat wall (:func:`wall_contact`, the plugin's ``fix wall/hertz/viscoelastic``) is the same law for a plane
and an infinitely heavy, non-spinning body: ξ = R_i − d (d: the centre's distance from the plane, contact
only while 0 < ξ < 2 R_i), n from the grain into the wall, v_j = the wall's velocity, R_eff = R_i,
m_eff = m_i whatever ``wall_mass``, torque R_i n × F_t on the grain (the contact's one sphere: the paper's
M_i = F R_i is the physical torque, so ``torque`` does not change it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shakerdeck.model.contact import WALL_MASS_MODES

# indices into the parameter vector handed to the kernels
P_Y_REDUCED, P_B, P_GAMMA_S, P_MU, P_LIMIT, P_WALL_INFINITE, P_TORQUE_PAPER = range(7)
TORQUE_MODES = ("physical", "paper")


def param_vector(
    y_reduced: float,
    B: float,
    gamma_s: float,
    mu: float,
    limit_damping: bool,
    wall_mass: str = "infinite",
    torque: str = "physical",
) -> np.ndarray:
    """Pack the contact parameters for the kernels.

    Parameters
    ----------
    y_reduced
        Y/(1 − ν²) (dyn/cm²).
    B
        Dissipative constant (s); γ_n = B · y_reduced.
    gamma_s
        Shear damping (1/s).
    mu
        Coulomb friction coefficient.
    limit_damping
        Clamp the normal force at ≥ 0.
    wall_mass
        ``"infinite"`` (m_eff of a grain–wall contact is the grain's mass) or ``"own"``.
    torque
        ``"physical"`` or ``"paper"`` (diagnostic: the paper's printed M_i = F R_i, M_j = −F R_j).
    """
    if wall_mass not in WALL_MASS_MODES:
        raise ValueError(f"wall_mass must be one of {', '.join(WALL_MASS_MODES)}, not {wall_mass!r}")
    if torque not in TORQUE_MODES:
        raise ValueError(f"torque must be one of {', '.join(TORQUE_MODES)}, not {torque!r}")
    return np.array(
        [
            y_reduced,
            B,
            gamma_s,
            mu,
            1.0 if limit_damping else 0.0,
            1.0 if wall_mass == "infinite" else 0.0,
            1.0 if torque == "paper" else 0.0,
        ]
    )


@njit(cache=True, inline="always")
def _law(vr0, vr1, vr2, a0, a1, a2, nx, ny, nz, reff, xi, meff, p):
    """Eqs. (1), (4), (3) at one contact: normal force ``fn`` (> 0 repulsive) and shear force on i (cgs).

    ``vr`` = v_i − v_j (or − v_wall), ``a`` = R_i ω_i + R_j ω_j (a wall does not spin), ``n`` the unit normal
    from i towards the other body, ``xi`` > 0 the compression, ``meff`` eq. (3)'s effective mass.
    """
    xidot = vr0 * nx + vr1 * ny + vr2 * nz
    # eq. (1), with the optional clamp at zero
    fn = p[P_Y_REDUCED] * math.sqrt(reff * xi) * (2.0 / 3.0 * xi + p[P_B] * xidot)
    if p[P_LIMIT] != 0.0 and fn < 0.0:
        fn = 0.0
    # eq. (4): contact-point relative velocity v_r + a x n, tangential part
    vc0 = vr0 + (a1 * nz - a2 * ny)
    vc1 = vr1 + (a2 * nx - a0 * nz)
    vc2 = vr2 + (a0 * ny - a1 * nx)
    vcn = vc0 * nx + vc1 * ny + vc2 * nz
    vt0 = vc0 - vcn * nx
    vt1 = vc1 - vcn * ny
    vt2 = vc2 - vcn * nz
    vt = math.sqrt(vt0 * vt0 + vt1 * vt1 + vt2 * vt2)
    # eq. (3): shear force on i opposing the sliding
    if vt <= 0.0:
        return fn, 0.0, 0.0, 0.0
    s = -min(p[P_GAMMA_S] * meff * vt, p[P_MU] * abs(fn)) / vt
    return fn, s * vt0, s * vt1, s * vt2


@njit(cache=True, inline="always")
def pair_contact(
    xi0,
    xi1,
    xi2,
    xj0,
    xj1,
    xj2,
    vi0,
    vi1,
    vi2,
    vj0,
    vj1,
    vj2,
    wi0,
    wi1,
    wi2,
    wj0,
    wj1,
    wj2,
    ri,
    rj,
    mi,
    mj,
    iwall,
    jwall,
    p,
    ifirst,
):
    """Force on i and torques on i and j of one contact (all scalars, cgs).

    Returns ``(touching, fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz)``; F_j = −F_i; zeros when apart.
    ``ifirst``: i has the lower index (atom id); with the paper's torques the other sphere's is negated.
    """
    dx = xj0 - xi0
    dy = xj1 - xi1
    dz = xj2 - xi2
    rsq = dx * dx + dy * dy + dz * dz
    rsum = ri + rj
    if rsq >= rsum * rsum:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    r = math.sqrt(rsq)
    nx = dx / r
    ny = dy / r
    nz = dz / r
    xi = rsum - r
    vr0 = vi0 - vj0
    vr1 = vi1 - vj1
    vr2 = vi2 - vj2
    reff = ri * rj / rsum
    if p[P_WALL_INFINITE] != 0.0 and jwall and not iwall:
        meff = mi
    elif p[P_WALL_INFINITE] != 0.0 and iwall and not jwall:
        meff = mj
    else:
        meff = mi * mj / (mi + mj)
    fn, ft0, ft1, ft2 = _law(
        vr0, vr1, vr2, ri * wi0 + rj * wj0, ri * wi1 + rj * wj1, ri * wi2 + rj * wj2, nx, ny, nz, reff, xi, meff, p
    )
    # torques R n x F_t on both (physical); the paper's: the second sphere's negated
    tx = ny * ft2 - nz * ft1
    ty = nz * ft0 - nx * ft2
    tz = nx * ft1 - ny * ft0
    si = 1.0
    sj = 1.0
    if p[P_TORQUE_PAPER] != 0.0:
        if ifirst:
            sj = -1.0
        else:
            si = -1.0
    return (
        True,
        -fn * nx + ft0,
        -fn * ny + ft1,
        -fn * nz + ft2,
        si * ri * tx,
        si * ri * ty,
        si * ri * tz,
        sj * rj * tx,
        sj * rj * ty,
        sj * rj * tz,
    )


@njit(cache=True, inline="always")
def wall_contact(x0, x1, x2, v0, v1, v2, w0, w1, w2, ri, mi, axis, side, pos, vw0, vw1, vw2, p):
    """Force and torque on a grain from a flat wall (all scalars, cgs).

    The wall is the plane ``x[axis] = pos``; ``side`` = +1 for a lower wall (the grain lives at larger
    coordinates), −1 for an upper one; (vw0, vw1, vw2) is the wall's velocity. Returns
    ``(touching, fx, fy, fz, tx, ty, tz)``; zeros when apart or wholly beyond the plane (ξ ≥ 2 R_i).
    """
    c = x0 if axis == 0 else (x1 if axis == 1 else x2)
    xi = ri - side * (c - pos)
    if xi <= 0.0 or xi >= 2.0 * ri:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # n from the grain into the wall: -side along the axis
    nx = -side if axis == 0 else 0.0
    ny = -side if axis == 1 else 0.0
    nz = -side if axis == 2 else 0.0
    vr0 = v0 - vw0
    vr1 = v1 - vw1
    vr2 = v2 - vw2
    # eqs. (1), (4), (3) with R_eff = R_i, m_eff = m_i (an infinitely heavy wall) and no wall spin
    fn, ft0, ft1, ft2 = _law(vr0, vr1, vr2, ri * w0, ri * w1, ri * w2, nx, ny, nz, ri, xi, mi, p)
    return (
        True,
        -fn * nx + ft0,
        -fn * ny + ft1,
        -fn * nz + ft2,
        ri * (ny * ft2 - nz * ft1),
        ri * (nz * ft0 - nx * ft2),
        ri * (nx * ft1 - ny * ft0),
    )


@njit(cache=True)
def _wall_contact_arrays(x, v, w, ri, mi, axis, side, pos, vw, p):
    return wall_contact(
        x[0], x[1], x[2], v[0], v[1], v[2], w[0], w[1], w[2], ri, mi, axis, side, pos, vw[0], vw[1], vw[2], p
    )


def flat_wall_force(
    x,
    v,
    w,
    ri: float,
    mi: float,
    axis: int,
    side: float,
    position: float,
    params: np.ndarray,
    wall_velocity=(0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """Python access to :func:`wall_contact`: (force, torque) on the grain in dyn and dyn·cm.

    ``x``, ``v``, ``w`` are the grain's position (cm), velocity (cm/s) and spin (rad/s); the wall is the plane
    ``x[axis] = position`` (cm) with ``side`` +1 (lower wall) or −1 (upper wall), moving at ``wall_velocity``.
    """
    as3 = [np.ascontiguousarray(a, dtype=np.float64) for a in (x, v, w, wall_velocity)]
    res = _wall_contact_arrays(
        as3[0], as3[1], as3[2], float(ri), float(mi), int(axis), float(side), float(position), as3[3], params
    )
    out = np.array(res[1:], dtype=float)
    return out[0:3], out[3:6]


@njit(cache=True)
def _pair_contact_arrays(xi, xj, vi, vj, wi, wj, ri, rj, mi, mj, iwall, jwall, p, ifirst):
    return pair_contact(
        xi[0],
        xi[1],
        xi[2],
        xj[0],
        xj[1],
        xj[2],
        vi[0],
        vi[1],
        vi[2],
        vj[0],
        vj[1],
        vj[2],
        wi[0],
        wi[1],
        wi[2],
        wj[0],
        wj[1],
        wj[2],
        ri,
        rj,
        mi,
        mj,
        iwall,
        jwall,
        p,
        ifirst,
    )


def contact_force(
    xi,
    xj,
    vi,
    vj,
    wi,
    wj,
    ri: float,
    rj: float,
    mi: float,
    mj: float,
    params: np.ndarray,
    iwall: bool = False,
    jwall: bool = False,
    i_first: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Python access to the kernel: (force on i, torque on i, torque on j) in dyn and dyn·cm.

    Vectors are 3-vectors (cm, cm/s, rad/s); zero arrays if the spheres do not touch. ``i_first``: i has the
    lower atom id (matters for the paper's torques only).
    """
    as3 = [np.ascontiguousarray(a, dtype=np.float64) for a in (xi, xj, vi, vj, wi, wj)]
    # numba's Dispatcher.__call__ is typed from its C base, which mypy reads as taking fewer arguments
    res = _pair_contact_arrays(
        *as3,
        float(ri),
        float(rj),
        float(mi),
        float(mj),
        bool(iwall),  # type: ignore[call-arg]
        bool(jwall),
        params,
        bool(i_first),
    )
    out = np.array(res[1:], dtype=float)
    return out[0:3], out[3:6], out[6:9]
