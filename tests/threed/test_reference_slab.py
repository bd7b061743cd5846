"""A 3D slab deck generated from the tiny spec runs in the reference engine (rough, smooth and periodic fronts):
every grain stays between the plates, the grains explore the depth, and the dump is the LAMMPS deck's format
(z folded into the period where z is periodic)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.manifests import manifest_view
from helpers.slab import read_data_file, slab_spec

from shakerdeck.deck.render import generate
from shakerdeck.reference.rundir import build_simulation, load_plan
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.datafile import read_data
from shakerdeck.specification import sizes

pytestmark = pytest.mark.integration

SHORT = {"run__settle_time": 0.1, "run__average_cycles": 1}  # 0.1 s settling, 1 + 1 cycles shaken


def _last_frame(path: Path) -> dict[str, np.ndarray]:
    lines = path.read_text().splitlines()
    starts = [k for k, ln in enumerate(lines) if ln == "ITEM: TIMESTEP"]
    k = starts[-1]
    n = int(lines[k + 3])
    cols = lines[k + 8].split()[2:]
    a = np.array([ln.split() for ln in lines[k + 9 : k + 9 + n]], float)
    a = a[np.argsort(a[:, cols.index("id")])]
    return {c: a[:, i] for i, c in enumerate(cols)}


@pytest.mark.parametrize("front", ["rough", "smooth", "periodic"])
def test_slab_runs_in_the_reference_engine(front: str, tmp_path: Path) -> None:
    spec = slab_spec(walls__front=front, run__dump_format="text", **SHORT)  # its text header is checked
    rundir = generate(spec, tmp_path / "R")
    plan = load_plan(rundir)
    data = read_data(rundir / "initial.data")
    data["bounds_flags"] = "ff ff pp" if front == "periodic" else "ff ff ff"
    sim = build_simulation(plan, data)
    D = sizes.depth(spec)
    assert not sim.two_d and plan["substeps"] == 10  # every component integrated; the 3D sub-step rule
    assert sim.period_z == (D if front == "periodic" else 0.0)
    planes = {tuple(p[:2]) for p in sim._planes}
    assert ((2.0, 1.0) in planes and (2.0, -1.0) in planes) == (front != "periodic")
    outcome = run_rundir(rundir, engine="reference", progress=False)
    assert outcome.state == "done"
    dump = rundir / "dumps" / "dump.avg.txt"
    head = dump.read_text().splitlines()[:9]
    assert head[4] == "ITEM: BOX BOUNDS " + ("ff ff pp" if front == "periodic" else "ff ff ff")
    end = _last_frame(dump)
    start = read_data_file(rundir / "initial.data")
    g = start["type"] == 1
    assert end["id"].size == int(g.sum())
    z = end["z"]
    if front == "periodic":
        assert np.all((z >= 0.0) & (z < D))
    else:
        assert np.all((z > 0.0) & (z < D))  # between the plates (their particles stand outside 0 ... D)
    height = float(manifest_view(rundir)["walls"]["height"])
    assert np.all(end["y"] > 0.0) and np.all(end["y"] < height)  # none escaped over the lid
    # the grains explore the depth: each z moved, by a good part of a radius on average
    dz = np.abs(z - start["z"][g])
    if front == "periodic":
        dz = np.minimum(dz, D - dz)
    assert np.all(dz > 0.0) and dz.mean() > 0.3
    assert np.mean(np.abs(end["vz"])) > 0.1 * np.mean(np.abs(end["vx"])) > 0.0
