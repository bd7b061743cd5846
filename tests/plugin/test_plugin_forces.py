"""The plugin's forces and torques equal an independent evaluation of eqs. 1-4 (paper) to 1e-10."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers.paper_model import forces_2d, forces_3d
from helpers.plugin_cases import build_commands, material, random_cases

from shakerdeck.plugins.lammps_runtime import new_lammps

RTOL = 1e-10
N_PAIRS = 25

# (dimension, limit_damping, newton, wall option): 8 instances x 25 pairs = 200 configurations
VARIANTS = [
    (2, False, "on", "wall walls"),
    (2, True, "off", "wall walls"),
    (2, False, "off", ""),
    (2, True, "on", "wall walls wall_mass own"),
    (3, False, "on", ""),
    (3, True, "off", "wall walls"),
    (3, False, "off", "wall walls wall_mass own"),
    (3, True, "on", ""),
]


def lammps_forces(cmds: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lmp = new_lammps()
    try:
        lmp.commands_list(cmds)
        n = lmp.get_natoms()
        ids = np.array(lmp.numpy.extract_atom("id")[:n])
        order = np.argsort(ids)
        f = np.array(lmp.numpy.extract_atom("f")[:n])[order]
        t = np.array(lmp.numpy.extract_atom("torque")[:n])[order]
        m = np.array(lmp.numpy.extract_atom("rmass")[:n])[order]
        return f, t, m
    finally:
        lmp.close()


def close(a, b, scale: float) -> bool:
    return bool(np.linalg.norm(np.asarray(a) - np.asarray(b)) <= RTOL * scale)


@pytest.mark.parametrize(("dim", "limit", "newton", "wall"), VARIANTS)
def test_forces_match_paper_equations(dim: int, limit: bool, newton: str, wall: str) -> None:
    seed = 1000 + VARIANTS.index((dim, limit, newton, wall))
    cases = random_cases(np.random.default_rng(seed), N_PAIRS, dim)
    style_args = " ".join(a for a in ("limit_damping" if limit else "", wall) if a)
    f, t, mass = lammps_forces(build_commands(cases, dim, newton, style_args))

    infinite_walls = wall == "wall walls"
    sliding = 0
    clamped = 0
    for k, case in enumerate(cases):
        a, b = 2 * k, 2 * k + 1
        # LAMMPS's own masses (4/3 pi r^3 rho) are the input; check them, then use them
        assert mass[a] == pytest.approx(case.i.mass, rel=1e-14)
        si = dataclasses.replace(case.i, mass=mass[a], infinite_mass=infinite_walls and case.type_i == 2)
        sj = dataclasses.replace(case.j, mass=mass[b], infinite_mass=infinite_walls and case.type_j == 2)
        mat = material(case.type_i, case.type_j)
        if dim == 2:
            fi, fj, tzi, tzj, slides = forces_2d(si, sj, mat, limit)
            ti, tj = (0.0, 0.0, tzi), (0.0, 0.0, tzj)
        else:
            fi, fj, ti, tj, slides = forces_3d(si, sj, mat, limit)
        # relative to the contact's force (and R times it for torques): the tangential part of a
        # velocity dominated by its normal part is only defined to that precision
        fscale = float(np.linalg.norm(fi))
        tscale = max(si.radius, sj.radius) * fscale
        assert close(f[a], fi, fscale), f"pair {k}: force on i {f[a]} != {fi}"
        assert close(f[b], fj, fscale), f"pair {k}: force on j {f[b]} != {fj}"
        assert close(t[a], ti, tscale), f"pair {k}: torque on i {t[a]} != {ti}"
        assert close(t[b], tj, tscale), f"pair {k}: torque on j {t[b]} != {tj}"
        # Newton's third law, and both torques from the same shear force
        assert np.linalg.norm(f[a] + f[b]) <= 1e-13 * fscale
        assert np.allclose(t[a] / si.radius, t[b] / sj.radius, rtol=1e-12, atol=1e-12 * tscale)
        sliding += slides
        clamped += limit and np.linalg.norm(fi) < 1e-300
    # the random set covers both regimes of eq. (3), and limit_damping's clamp where it is on
    assert 3 <= sliding <= N_PAIRS - 3, f"{sliding} of {N_PAIRS} contacts slide"
    if limit:
        assert clamped >= 1, f"no contact of {N_PAIRS} was clamped by limit_damping"


def test_limit_damping_clamps_attraction() -> None:
    """A fast-separating, barely overlapping pair: eq. (1) attracts; with limit_damping the force is zero."""
    from helpers.paper_model import Material, Sphere, normal_force

    si = Sphere((0.0, 0.0, 0.0), (-50.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 8.0)
    sj = Sphere((1.999, 0.0, 0.0), (50.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 8.0)
    fn, _, _ = normal_force(si, sj, Material(), limit_damping=False)
    assert fn < 0  # the literal eq. (1) attracts here
    from helpers.plugin_cases import PairCase

    case = PairCase(si, sj, 1, 1)
    for limit, expected in ((False, -fn), (True, 0.0)):  # force on i is -F_N n, n = +x
        f, _, _ = lammps_forces(build_commands([case], 2, "on", "limit_damping" if limit else ""))
        assert f[0][0] == pytest.approx(expected, rel=1e-10, abs=1e-300)
