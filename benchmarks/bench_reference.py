"""Atom-steps per second of the reference integrator and of the LAMMPS plugin on the paper's system.

One core, one run: the paper-sized run directory (examples/paper.toml: 1000 grains, 1124 wall particles) is
generated, its bed settled by LAMMPS (not timed) and written as a data file; both engines then shake that same
settled bed for the same number of steps. Atom-steps count every atom (grains and wall particles), as
LAMMPS's own performance line does. Each engine is timed ``--repeat`` times, alternating, and the best time
counts (the machines are shared). Target: the reference within 3× of the plugin (ratio ≤ 3) per step; the cost
per simulated second is that ratio times the reference's sub-steps (8 for the paper since the bed's spin rule).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from shakerdeck.rundir.manifest import Manifest

ROOT = Path(__file__).resolve().parents[1]


def _lammps_commands(m: dict, data: Path) -> list[str]:
    ph, d = m["physics"], m["derived"]
    dens = "density/disc" if ph["mass_model"] == "disc" else "density"
    limit = " limit_damping" if ph["limit_damping"] else ""
    return [
        "units cgs",
        "dimension 2",
        "atom_style sphere",
        "boundary f f p",
        f"read_data {data}",
        f"set type 1 {dens} {ph['density']}",
        f"set type 2 {dens} {ph['density']}",
        "group grains type 1",
        "group walls type 2",
        f"pair_style gran/hertz/viscoelastic{limit} wall walls wall_mass {ph['wall_mass']}",
        f"pair_coeff * * {ph['y_reduced']} 0.0 {ph['B']} {ph['gamma_s']} {ph['mu']}",
        "comm_modify vel yes",
        f"neighbor {d['skin']} bin",
        "neigh_modify delay 0 every 1 check yes exclude group walls walls",
        f"fix integrate grains nve/sphere{' disc' if ph['mass_model'] == 'disc' else ''}",
        f"fix gravity grains gravity {ph['gravity']} vector 0 -1 0",
        "fix planar all enforce2d",
        f"timestep {m['timestep']}",
        "thermo 0",
    ]


def main(argv: list[str] | None = None) -> int:
    """Print atom-steps/s of both engines and their ratio."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--settle-steps", type=int, default=30000)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--repeat", type=int, default=3, help="alternating timings per engine (best counts)")
    args = ap.parse_args([] if argv is None else argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from shakerdeck.deck import render as deck
    from shakerdeck.plugins.lammps_runtime import new_lammps
    from shakerdeck.reference.integrator import WallDrive
    from shakerdeck.reference.rundir import build_simulation, load_plan
    from shakerdeck.rundir.datafile import read_data
    from shakerdeck.specification.schema import load_spec

    with tempfile.TemporaryDirectory() as tmp:
        rundir = deck.generate(load_spec(ROOT / "examples" / "paper.toml"), Path(tmp) / "paper")
        m = Manifest.read(rundir).as_layout1()
        settled = Path(tmp) / "settled.data"
        lmp = new_lammps()
        for c in _lammps_commands(m, rundir / "initial.data"):
            lmp.command(c)
        lmp.command(f"run {args.settle_steps}")
        lmp.command(f"write_data {settled} nocoeff")
        lmp.close()

        ph = m["physics"]
        drive = f"fix shake walls move wiggle {ph['amplitude']} 0.0 NULL {1.0 / ph['frequency']} units box"
        plan = load_plan(rundir)
        data = read_data(settled)
        t_lmp, t_ref = [], []
        for _ in range(args.repeat):  # alternate the engines; the best of each counts (shared machines)
            lmp = new_lammps()
            for c in _lammps_commands(m, settled):
                lmp.command(c)
            lmp.command(drive)
            natoms = int(lmp.get_natoms())
            lmp.command("run 100")
            t0 = time.perf_counter()
            lmp.command(f"run {args.steps}")
            t_lmp.append(time.perf_counter() - t0)
            lmp.close()

            sim = build_simulation(plan, data)
            sim.step = 0
            sim.start_shaking(WallDrive(ph["amplitude"], ph["frequency"], 0, 0))
            sim.run(100)  # JIT compile / load from cache, first neighbour list
            t0 = time.perf_counter()
            sim.run(args.steps)
            t_ref.append(time.perf_counter() - t0)
            assert np.all(np.isfinite(sim.positions))
        print(f"reference: 2D path {sim.two_d}, {sim.builds} pair-list builds, {len(sim._pi)} pairs listed")
        print(f"timings (s) LAMMPS {[round(t, 3) for t in t_lmp]}, reference {[round(t, 3) for t in t_ref]}")
        t_lmp_best, t_ref_best = min(t_lmp), min(t_ref)

    t_lmp, t_ref = t_lmp_best, t_ref_best
    r_lmp = natoms * args.steps / t_lmp
    r_ref = natoms * args.steps / t_ref
    print(
        f"system: {natoms} atoms ({m['container']['n_grains']} grains), {args.steps} shaking steps, "
        f"dt = {m['timestep']:.4g} s, after {args.settle_steps} settling steps"
    )
    print(f"best of {args.repeat}:")
    print(f"LAMMPS plugin (in-process, 1 core): {t_lmp:8.3f} s  {r_lmp:10.3e} atom-steps/s")
    print(f"reference (numba, 1 core):          {t_ref:8.3f} s  {r_ref:10.3e} atom-steps/s")
    print(f"ratio plugin/reference: {r_lmp / r_ref:.2f} (target <= 3: {'met' if r_lmp / r_ref <= 3 else 'NOT met'})")
    k = int(plan["substeps"])
    print(
        f"per simulated second the reference takes {k} Gear steps per deck step "
        f"(derived.reference_substeps): LAMMPS is {k * r_lmp / r_ref:.1f}x faster"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
