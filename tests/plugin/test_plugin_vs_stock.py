"""Where the models coincide the plugin reproduces stock LAMMPS ``pair granular``.

Monodisperse head-on collisions: eq. (1) is ``hertz/material`` with ``damping viscoelastic``, eta_n0 = gamma_n /
m_eff (LAMMPS: F_damp = eta_n0 m_eff a dξ/dt, a = sqrt(R_eff ξ); paper: gamma_n sqrt(R_eff ξ) dξ/dt), and no shear.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.plugins.lammps_runtime import new_lammps

Y = 1e8
RADIUS = 1.0
DENSITY = 2.0
MASS = 4 / 3 * math.pi * RADIUS**3 * DENSITY
M_EFF = MASS / 2
DT = 1e-6
SAMPLES, EVERY = 60, 50  # 3000 steps: approach, contact (~1 ms), separation


def trajectory(pair_cmds: list[str], v0: float) -> np.ndarray:
    """Positions and velocities of both spheres every EVERY steps of a head-on collision."""
    lmp = new_lammps(load_plugin=True)
    try:
        lmp.commands_list(
            [
                "units cgs",
                "dimension 2",
                "atom_style sphere",
                "atom_modify map array",
                "boundary f f p",
                "comm_modify vel yes",
                "region box block -10 10 -10 10 -0.5 0.5 units box",
                "create_box 1 box",
                f"create_atoms 1 single {-RADIUS - 0.02 * v0 * DT * 1000:.12f} 0 0 units box",
                f"create_atoms 1 single {RADIUS + 0.02 * v0 * DT * 1000:.12f} 0 0 units box",
                f"set type 1 diameter {2 * RADIUS}",
                f"set type 1 density {DENSITY}",
                f"set atom 1 vx {v0 / 2}",
                f"set atom 2 vx {-v0 / 2}",
                *pair_cmds,
                "fix 1 all nve/sphere",
                "fix 2 all enforce2d",
                f"timestep {DT}",
                "run 0",
            ]
        )
        rows = []
        for _ in range(SAMPLES):
            lmp.command(f"run {EVERY} pre no post no")
            x = np.array(lmp.numpy.extract_atom("x")[:2, 0])
            v = np.array(lmp.numpy.extract_atom("v")[:2, 0])
            rows.append(np.concatenate([x, v]))
        return np.array(rows)
    finally:
        lmp.close()


@pytest.mark.parametrize("gamma_n", [1e2, 1e3, 1e4])
@pytest.mark.parametrize("v0", [10.0, 251.3])
@pytest.mark.parametrize("limit", [False, True])
def test_head_on_matches_pair_granular(gamma_n: float, v0: float, limit: bool) -> None:
    b = gamma_n / Y
    eta_n0 = gamma_n / M_EFF
    flag = " limit_damping" if limit else ""
    ours = trajectory([f"pair_style gran/hertz/viscoelastic{flag}", f"pair_coeff * * {Y} 0.0 {b!r} 0.0 0.0"], v0)
    stock = trajectory(
        [
            "pair_style granular",
            f"pair_coeff * * hertz/material {Y} {eta_n0!r} 0.0 damping viscoelastic "
            f"tangential linear_nohistory 0.0 0.0{flag}",
        ],
        v0,
    )
    # the collision happened and reversed the velocities
    assert ours[-1, 2] < 0 < ours[-1, 3]
    scale = np.array([RADIUS, RADIUS, v0, v0])
    assert np.max(np.abs(ours - stock) / scale) < 1e-9
