"""The flat walls' ``zplane lo hi`` (front and back plates of a 3D slab): the force and torque on a grain pressed
into a plate are eqs. (1)-(4) of the independent paper model (R_eff = R_i, m_eff = m_i), in fix
wall/hertz/viscoelastic and in fix shaker/integrate alike; 2D decks refuse it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import paper_model as pm
from helpers.plugin_cases import lammps_error

from shakerdeck.plugins.lammps_runtime import new_lammps

Y_RED, B, GAMMA_S, MU, DENSITY = 1e8, 1e-4, 1e3, 0.5, 2.0
LAW = f"{Y_RED!r} 0.0 {B!r} {GAMMA_S!r} {MU!r}"
R = 1.1
MASS = 4.0 / 3.0 * math.pi * R**3 * DENSITY
PLATES = (0.0, 6.0)  # z of the front and back plates (cm)


def _setup(
    dim: int, x: tuple[float, float, float], v: tuple[float, float, float], w: tuple[float, float, float]
) -> list[str]:
    zlo, zhi = (-0.5, 0.5) if dim == 2 else (-5.0, 11.0)
    return [
        "units cgs",
        f"dimension {dim}",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f f f" if dim == 3 else "boundary f f p",
        "comm_modify vel yes",
        f"region box block -10 20 -10 20 {zlo} {zhi} units box",
        "create_box 1 box",
        f"create_atoms 1 single {x[0]!r} {x[1]!r} {x[2]!r} units box",
        f"set atom 1 diameter {2 * R!r}",
        f"set atom 1 density {DENSITY!r}",
        f"set atom 1 vx {v[0]!r} vy {v[1]!r} vz {v[2]!r}",
        f"set atom 1 omega {w[0]!r} {w[1]!r} {w[2]!r}",
        "pair_style zero 3.0",
        "pair_coeff * *",
        "timestep 1e-6",
    ]


def _expected(z: float, v: np.ndarray, w: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Force and torque of the plate on the grain from the paper model: the plate is a body of infinite radius
    and mass at rest; n points from the grain to the plate."""
    n = (0.0, 0.0, -1.0 if side == "lo" else 1.0)
    xi = R - (z - PLATES[0] if side == "lo" else PLATES[1] - z)
    grain = pm.Sphere((0.0, 0.0, z), tuple(float(c) for c in v), tuple(float(c) for c in w), R, MASS)
    f, t, _ = pm.wall_forces_3d(
        grain, n, xi, (0.0, 0.0, 0.0), pm.Material(y=Y_RED, nu=0.0, b=B, gamma_s=GAMMA_S, mu=MU), False
    )
    return np.array(f), np.array(t)


CASES = {  # z, velocity, spin: viscous shear (slow sliding) and Coulomb (fast), into and out of each plate
    "front viscous": (0.9, (0.3, -0.2, -12.0), (0.1, 0.4, 0.0), "lo"),
    "front coulomb": (0.95, (40.0, 25.0, 8.0), (3.0, -5.0, 2.0), "lo"),
    "back viscous": (5.05, (-0.1, 0.25, 9.0), (0.0, -0.3, 0.2), "hi"),
    "back coulomb": (5.1, (-30.0, 10.0, -6.0), (-2.0, 4.0, 1.0), "hi"),
}


@pytest.mark.parametrize("fix", ["wall", "fused"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_plate_force_is_the_contact_law(case: str, fix: str) -> None:
    z, v, w, side = CASES[case]
    planes = f"zplane {PLATES[0]!r} NULL" if side == "lo" else f"zplane NULL {PLATES[1]!r}"
    cmds = _setup(3, (5.0, 5.0, z), v, w)
    if fix == "wall":
        cmds += ["fix integrate all nve/sphere", f"fix flat all wall/hertz/viscoelastic {LAW} {planes}"]
    else:
        cmds += [f"fix integrate all shaker/integrate flat {LAW} {planes}"]
    lmp = new_lammps()
    try:
        lmp.commands_list([*cmds, "run 0"])
        f = np.array(lmp.numpy.extract_atom("f")[0])
        t = np.array(lmp.numpy.extract_atom("torque")[0])
    finally:
        lmp.close()
    f_exp, t_exp = _expected(z, np.array(v), np.array(w), side)
    assert np.linalg.norm(f_exp) > 1e3  # a real contact
    np.testing.assert_allclose(f, f_exp, rtol=1e-12, atol=1e-12 * np.linalg.norm(f_exp))
    np.testing.assert_allclose(t, t_exp, rtol=1e-12, atol=1e-12 * np.linalg.norm(f_exp) * R)


def test_grain_between_the_plates_feels_nothing() -> None:
    lmp = new_lammps()
    try:
        lmp.commands_list(
            [
                *_setup(3, (5.0, 5.0, 3.0), (1.0, 2.0, 3.0), (0.0, 0.0, 0.0)),
                "fix integrate all nve/sphere",
                f"fix flat all wall/hertz/viscoelastic {LAW} zplane {PLATES[0]!r} {PLATES[1]!r}",
                "run 0",
            ]
        )
        assert np.all(np.array(lmp.numpy.extract_atom("f")[0]) == 0.0)
    finally:
        lmp.close()


@pytest.mark.parametrize("style", ["wall/hertz/viscoelastic", "shaker/integrate flat"])
def test_zplane_needs_3d(style: str) -> None:
    cmds = [*_setup(2, (5.0, 5.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), f"fix flat all {style} {LAW} zplane 0 6"]
    first = lammps_error(cmds).strip().splitlines()[0]
    assert first.startswith("ERROR: ") and "zplane requires a 3d simulation" in first, first
