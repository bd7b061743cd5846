"""Plugin vs stock LAMMPS pair styles on the same dense, shaken 2D bed (one core, interleaved rounds).

The bed: 1000 grains (radii uniform in [0.6, 1.4], density 2) settled under gravity in a 100 cm wide box with
rough walls of attached particles, shaken by ``fix move wiggle`` (A = 4 cm, f = 10 Hz), dt = 1e-5 s.
Styles: ``gran/hertz/viscoelastic`` (the plugin), ``pair granular`` (hertz/material, damping viscoelastic,
tangential linear_nohistory) and ``gran/hooke``. Prints atom-steps/s (median of the rounds) and the ratios.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from shakerdeck.plugins.lammps_runtime import new_lammps

N_GRAINS = 1000
WIDTH = 100.0
DT = 1e-5
STEPS = 2000
ROUNDS = 11  # the styles alternate within each round; ratios are taken round by round (VM speed drifts)
Y, B, GAMMA_S, MU = 1e8, 1e-4, 1e3, 0.5
M_MEAN = 4 / 3 * math.pi * 1.0**3 * 2.0

COMMON = [
    "units cgs",
    "dimension 2",
    "atom_style sphere",
    "boundary f f p",
    "comm_modify vel yes",
]


def hooke_pair(xi_mean: float) -> list[str]:
    """gran/hooke with Kn = the Hertz secant stiffness 2/3 Y sqrt(R_eff xi) at the bed's mean overlap (R_eff = 0.5),
    so that the same load gives the same overlaps and about as many contacts; Kt = 2/7 Kn."""
    kn = 2 / 3 * Y * math.sqrt(0.5 * xi_mean)
    return [f"pair_style gran/hooke {kn!r} {2 / 7 * kn!r} 2000.0 1000.0 {MU} 1", "pair_coeff * *"]


PAIRS = {
    "plugin gran/hertz/viscoelastic": [
        "pair_style gran/hertz/viscoelastic limit_damping wall walls",
        f"pair_coeff * * {Y} 0.0 {B} {GAMMA_S} {MU}",
    ],
    "pair granular": [
        "pair_style granular",
        f"pair_coeff * * hertz/material {Y} {Y * B / (M_MEAN / 2)} 0.0 damping viscoelastic "
        f"tangential linear_nohistory 1.0 {MU} limit_damping",
    ],
    "gran/hooke": [],  # set from the settled bed by hooke_pair()
}


def contacts(lmp) -> tuple[int, float]:
    """Grain contacts (wall-wall pairs excluded) and their mean overlap (cm) in the current state."""
    from scipy.spatial import cKDTree

    n = lmp.get_natoms()
    x = np.array(lmp.numpy.extract_atom("x")[:n, :2])
    r = np.array(lmp.numpy.extract_atom("radius")[:n])
    t = np.array(lmp.numpy.extract_atom("type")[:n])
    i, j = np.array(sorted(cKDTree(x).query_pairs(2 * r.max()))).T
    overlap = r[i] + r[j] - np.linalg.norm(x[i] - x[j], axis=1)
    touching = (overlap > 0) & ~((t[i] == 2) & (t[j] == 2))
    return int(touching.sum()), float(overlap[touching].mean())


def bed_commands(rng: np.random.Generator) -> list[str]:
    """Grains on a loose lattice above a floor and two side walls of wall particles (type 2)."""
    cmds = [*COMMON, f"region box block -10 {WIDTH + 10} -3 400 -0.5 0.5 units box", "create_box 2 box"]
    walls = [(x, 0.0) for x in np.arange(0.0, WIDTH + 1e-9, 2.0)]
    walls += [(x, y) for x in (0.0, WIDTH) for y in np.arange(2.0, 120.0, 2.0)]
    for x, y in walls:
        cmds.append(f"create_atoms 2 single {x:.6f} {y:.6f} 0 units box")
    per_row = int((WIDTH - 4) // 3.0)
    cmds.extend(
        f"create_atoms 1 single {3.0 + (k % per_row) * 3.0:.6f} {4.0 + (k // per_row) * 3.0:.6f} 0 units box"
        for k in range(N_GRAINS)
    )
    cmds += ["set type 2 diameter 2.0"]
    n_walls = len(walls)
    for k in range(N_GRAINS):
        cmds.append(f"set atom {n_walls + k + 1} diameter {2 * rng.uniform(0.6, 1.4):.6f}")
    cmds += ["set group all density 2.0", "group grains type 1", "group walls type 2"]
    return cmds


def dynamics(shaking: bool) -> list[str]:
    wiggle = (
        "fix wig walls move wiggle 4.0 0.0 NULL 0.1 units box"
        if shaking
        else "fix wig walls move linear 0.0 0.0 NULL units box"
    )
    return [
        "neighbor 0.3 bin",
        "neigh_modify exclude type 2 2",
        "fix nve grains nve/sphere",
        "fix grav grains gravity 981.0 vector 0 -1 0",
        wiggle,
        "fix 2d all enforce2d",
        f"timestep {DT}",
        "thermo 0",
    ]


def settled_bed(path: Path) -> None:
    lmp = new_lammps()
    try:
        lmp.commands_list(
            [
                *bed_commands(np.random.default_rng(1)),
                *PAIRS["plugin gran/hertz/viscoelastic"],
                *dynamics(shaking=False),
                "run 100000",
                f"write_data {path}",
            ]
        )
    finally:
        lmp.close()


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "bed.data"
        t0 = time.perf_counter()
        settled_bed(data)
        print(f"settled the bed in {time.perf_counter() - t0:.1f} s")
        probe = new_lammps()
        probe.commands_list(
            [*COMMON, f"read_data {data}", "group walls type 2", *PAIRS["plugin gran/hertz/viscoelastic"], "run 0"]
        )
        n_contacts, xi_mean = contacts(probe)
        probe.close()
        PAIRS["gran/hooke"] = hooke_pair(xi_mean)
        print(f"settled bed: {n_contacts} contacts, mean overlap {xi_mean:.4f} cm -> {PAIRS['gran/hooke'][0]}")
        instances = {}
        for name, pair in PAIRS.items():
            lmp = new_lammps()
            lmp.commands_list(
                [
                    *COMMON,
                    f"read_data {data}",
                    "group grains type 1",
                    "group walls type 2",
                    *pair,
                    *dynamics(shaking=True),
                    "run 500",
                ]
            )
            instances[name] = lmp
        first = next(iter(instances.values()))
        natoms = first.get_natoms()
        y = first.numpy.extract_atom("x")[:natoms, 1]
        grains = first.numpy.extract_atom("type")[:natoms] == 1
        print(f"bed: grains between y = {y[grains].min():.1f} and {np.percentile(y[grains], 99):.1f} (99th pct) cm")
        rates: dict[str, list[float]] = {name: [] for name in PAIRS}
        for _ in range(ROUNDS):
            for name, lmp in instances.items():
                start = time.perf_counter()
                lmp.command(f"run {STEPS} pre no post no")
                rates[name].append(natoms * STEPS / (time.perf_counter() - start))
        touching = {name: contacts(lmp)[0] for name, lmp in instances.items()}
        for lmp in instances.values():
            lmp.close()
    med = {name: statistics.median(r) for name, r in rates.items()}
    print(f"{natoms} atoms ({N_GRAINS} grains + walls), {ROUNDS} interleaved rounds of {STEPS} steps, dt {DT}")
    for name, rate in med.items():
        print(f"  {name:32s} {rate:12.3e} atom-steps/s (median), {touching[name]} contacts at the end")
    plugin = rates["plugin gran/hertz/viscoelastic"]
    for other, target in (("pair granular", 1.2), ("gran/hooke", 0.95)):
        ratios = sorted(p / o for p, o in zip(plugin, rates[other], strict=True))
        print(
            f"  plugin / {other:14s} = {statistics.median(ratios):.2f} (median of rounds, range "
            f"{ratios[0]:.2f} .. {ratios[-1]:.2f}; target >= {target})"
        )


if __name__ == "__main__":
    main()
