"""Random isolated two-sphere contacts for the plugin tests, and LAMMPS commands that build them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from helpers.paper_model import Material, Sphere

SPACING = 8.0  # cm between pair centres: no contacts across pairs (largest diameter 2.8)


@dataclass(frozen=True)
class PairCase:
    i: Sphere
    j: Sphere
    type_i: int
    type_j: int


# per type pair (1-1, 1-2, 2-2): Y, nu, B, gamma_s, mu
MATERIALS = {
    (1, 1): Material(y=1e8, nu=0.0, b=1e-4, gamma_s=1e3, mu=0.5),
    (1, 2): Material(y=2e8, nu=0.3, b=5e-5, gamma_s=2e3, mu=0.3),
    (2, 2): Material(y=5e7, nu=0.2, b=1e-3, gamma_s=5e2, mu=0.8),
}


def material(ti: int, tj: int) -> Material:
    return MATERIALS[(min(ti, tj), max(ti, tj))]


def _floats(a) -> tuple[float, float, float]:
    return tuple(float(c) for c in a)  # type: ignore[return-value]


def random_cases(rng: np.random.Generator, n: int, dim: int, density: float = 2.0) -> list[PairCase]:
    """``n`` overlapping pairs with random radii in [0.6, 1.4], overlaps, velocities and spins."""
    cases = []
    for _ in range(n):
        ri, rj = rng.uniform(0.6, 1.4, 2)
        if dim == 2:
            phi = rng.uniform(0, 2 * math.pi)
            u = np.array([math.cos(phi), math.sin(phi), 0.0])
        else:
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
        xi = rng.uniform(1e-4, 0.05) * min(ri, rj)
        dist = ri + rj - xi
        # tangential speeds spread over decades so both sliding and sticking contacts occur
        t = rng.normal(size=3)
        if dim == 2:
            t[2] = 0.0
        t -= t.dot(u) * u
        t /= np.linalg.norm(t)
        # one scale for every tangential motion (sliding velocity, in-plane drift, spins), spread over
        # decades so that both the viscous (sticking) and the Coulomb (sliding) branch of eq. (3) occur
        scale = 10 ** rng.uniform(-4, 1.5)
        plane = np.array([1.0, 1.0, 0.0 if dim == 2 else 1.0])
        vn = rng.uniform(-60, 60)
        vi = vn * u + 10 * scale * t + scale * rng.uniform(-5, 5, 3) * plane
        vj = scale * rng.uniform(-5, 5, 3) * plane
        if dim == 2:
            wi = np.array([0, 0, scale * rng.uniform(-10, 10)])
            wj = np.array([0, 0, scale * rng.uniform(-10, 10)])
        else:
            wi, wj = scale * rng.uniform(-10, 10, 3), scale * rng.uniform(-10, 10, 3)
        ti, tj = (int(k) for k in rng.integers(1, 3, 2))
        mi = 4 / 3 * math.pi * ri**3 * density
        mj = 4 / 3 * math.pi * rj**3 * density
        xi_pos = np.zeros(3)
        cases.append(
            PairCase(
                Sphere(_floats(xi_pos), _floats(vi), _floats(wi), float(ri), mi),
                Sphere(_floats(xi_pos + dist * u), _floats(vj), _floats(wj), float(rj), mj),
                ti,
                tj,
            )
        )
    return cases


def centres(n: int) -> tuple[list[tuple[float, float, float]], float]:
    """Grid positions of the pair centres and the (square) box length; column 0 straddles x = 0."""
    per_row = math.ceil(math.sqrt(n))
    box = per_row * SPACING
    out = [((k % per_row) * SPACING, (k // per_row) * SPACING + SPACING / 2, 0.0) for k in range(n)]
    return out, box


def build_commands(cases: list[PairCase], dim: int, newton: str, pair_style_args: str) -> list[str]:
    """LAMMPS commands placing every case (atoms 2k+1, 2k+2) in a periodic box, ending with ``run 0``."""
    offsets, box = centres(len(cases))
    zlo, zhi = (-0.5, 0.5) if dim == 2 else (-SPACING, SPACING)
    cmds = [
        "units cgs",
        f"dimension {dim}",
        f"newton {newton}",
        "atom_style sphere",
        "atom_modify map array",
        "boundary p p p",
        "comm_modify vel yes",
        f"region box block 0 {box} 0 {box} {zlo} {zhi} units box",
        "create_box 2 box",
    ]
    for k, case in enumerate(cases):
        for a, (s, t) in enumerate(((case.i, case.type_i), (case.j, case.type_j))):
            aid = 2 * k + a + 1
            x = [float(s.x[d] + offsets[k][d]) for d in range(3)]
            cmds += [
                f"create_atoms {t} single {x[0]!r} {x[1]!r} {x[2]!r} remap yes units box",
                f"set atom {aid} diameter {2 * s.radius!r}",
                f"set atom {aid} density 2.0",
                f"set atom {aid} vx {s.v[0]!r} vy {s.v[1]!r} vz {s.v[2]!r}",
                f"set atom {aid} omega {s.omega[0]!r} {s.omega[1]!r} {s.omega[2]!r}",
            ]
    cmds += ["group walls type 2", "neighbor 0.5 bin", f"pair_style gran/hertz/viscoelastic {pair_style_args}"]
    for (ti, tj), m in MATERIALS.items():
        cmds.append(f"pair_coeff {ti} {tj} {m.y!r} {m.nu!r} {m.b!r} {m.gamma_s!r} {m.mu!r}")
    cmds.append("run 0")
    return cmds


def lammps_error(cmds: list[str]) -> str:
    """The message of the error LAMMPS raises on ``cmds`` (in-process, plugin loaded); fails if none is raised."""
    import pytest

    from shakerdeck.plugins.lammps_runtime import new_lammps

    lmp = new_lammps()
    try:
        with pytest.raises(Exception) as info:  # the wheel raises a plain Exception for LAMMPS's ERROR
            lmp.commands_list(cmds)
        return str(info.value)
    finally:
        lmp.close()
