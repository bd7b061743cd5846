"""Elastic limit (B = 0, gamma_s = 0): a 2D box of colliding spheres conserves total energy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.model import contact
from shakerdeck.plugins.lammps_runtime import new_lammps

Y = 1e8
DENSITY = 2.0
N = 256
STEPS, EVERY = 10_000, 250


def test_elastic_energy_conserved() -> None:
    rng = np.random.default_rng(7)
    side = 16
    box = side * 4.0  # one grain per 4 x 4 cm cell: packing ~ 0.2, many collisions
    sigma = 50.0
    # shortest contact: smallest grains at the largest relative speed we will see (~6 sigma)
    r_min = 0.6
    m_min = 4 / 3 * math.pi * r_min**3 * DENSITY
    dt = float(contact.hertz_contact_time(6 * sigma, r_min / 2, m_min / 2, Y)) / 50

    lmp = new_lammps()
    try:
        cmds = [
            "units cgs",
            "dimension 2",
            "atom_style sphere",
            "atom_modify map array",
            "boundary p p p",
            "comm_modify vel yes",
            f"region box block 0 {box} 0 {box} -0.5 0.5 units box",
            "create_box 1 box",
        ]
        for k in range(N):
            x = (k % side + 0.5 + rng.uniform(-0.2, 0.2)) * 4.0
            y = (k // side + 0.5 + rng.uniform(-0.2, 0.2)) * 4.0
            cmds += [
                f"create_atoms 1 single {x:.10f} {y:.10f} 0 units box",
                f"set atom {k + 1} diameter {2 * rng.uniform(0.6, 1.4):.10f}",
                f"set atom {k + 1} vx {rng.normal(0, sigma):.10f} vy {rng.normal(0, sigma):.10f}",
            ]
        cmds += [
            f"set type 1 density {DENSITY}",
            "neighbor 0.3 bin",
            "pair_style gran/hertz/viscoelastic",
            f"pair_coeff * * {Y} 0.0 0.0 0.0 0.5",
            "fix 1 all nve/sphere",
            "fix 2 all enforce2d",
            f"timestep {dt!r}",
            f"thermo {EVERY}",
            "thermo_style custom step pe",
            "run 0",
        ]
        lmp.commands_list(cmds)
        energies, contacts = [], 0

        def total_energy() -> float:
            v = lmp.numpy.extract_atom("v")[:N]
            m = lmp.numpy.extract_atom("rmass")[:N]
            w = lmp.numpy.extract_atom("omega")[:N]
            r = lmp.numpy.extract_atom("radius")[:N]
            kin = 0.5 * np.sum(m * np.sum(v**2, axis=1)) + 0.5 * np.sum(0.4 * m * r**2 * np.sum(w**2, axis=1))
            return kin + lmp.get_thermo("pe")

        energies.append(total_energy())
        for _ in range(STEPS // EVERY):
            lmp.command(f"run {EVERY} pre no post no")
            energies.append(total_energy())
            contacts += lmp.get_thermo("pe") > 0
        collisions_happened = contacts > STEPS // EVERY // 2
    finally:
        lmp.close()

    energies = np.array(energies)
    assert collisions_happened, "the test system must keep colliding"
    drift = np.max(np.abs(energies - energies[0])) / energies[0]
    print(f"relative energy deviation {drift:.2e}, energy {energies[0]:.4e}")
    assert drift < 1e-4, f"relative energy deviation {drift:.2e}"


def test_pair_energy_is_model_elastic_energy() -> None:
    """The plugin's pair energy of one static contact equals model/contact.py's 4/15 Y* √R_eff ξ^{5/2}."""
    r_i, r_j, dist, y, nu = 0.7, 1.1, 1.77, 2e8, 0.3
    lmp = new_lammps()
    try:
        lmp.commands_list(
            [
                "units cgs",
                "dimension 3",
                "atom_style sphere",
                "comm_modify vel yes",
                "region box block -5 5 -5 5 -5 5 units box",
                "create_box 1 box",
                "create_atoms 1 single 0 0 0 units box",
                f"create_atoms 1 single {dist} 0 0 units box",
                f"set atom 1 diameter {2 * r_i}",
                f"set atom 2 diameter {2 * r_j}",
                "set group all density 2.0",
                "pair_style gran/hertz/viscoelastic",
                f"pair_coeff * * {y} {nu} 1e-4 1e3 0.5",
                "thermo_style custom step pe",
                "run 0",
            ]
        )
        pe = lmp.get_thermo("pe")
    finally:
        lmp.close()
    expected = float(
        contact.elastic_energy(contact.reduced_modulus(y, nu), contact.effective_radius(r_i, r_j), r_i + r_j - dist)
    )
    assert pe == pytest.approx(expected, rel=1e-12)
