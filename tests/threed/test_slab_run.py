"""A 3D slab from the tiny spec runs in LAMMPS: no grain lost or escaped, every grain between the plates, grains
exploring the depth, wall particles keeping their z (fix move and the fused fix hold it), the analytic contact
force on a grain pressed into a rough plate's particle, and the depth-averaged fields: a run whose grains all sit
in one z layer gives the 2D analysis of the same x, y positions."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers import paper_model as pm
from helpers.dumpfiles import avg_dump
from helpers.dumpfiles import frames as dump_frames
from helpers.manifests import manifest_view
from helpers.slab import read_data_file, slab_spec

from shakerdeck.analysis.pipeline import analyze_dumps, analyze_rundir
from shakerdeck.deck.render import generate
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.dumps import count_escaped, read_final_dump
from shakerdeck.specification import sizes

VARIANTS = {  # name: spec overrides
    "rough": {},
    "smooth": {"walls__front": "smooth"},
    "periodic": {"walls__front": "periodic"},
    "rough-stock-fixes": {"integrator": "stock"},
}


@pytest.fixture(scope="module", params=sorted(VARIANTS))
def slab_run(request, tmp_path_factory) -> tuple[str, Path]:
    name = request.param
    rundir = generate(slab_spec(**VARIANTS[name]), tmp_path_factory.mktemp(name) / "R")
    outcome = run_rundir(rundir, progress=False)
    assert outcome.state == "done"
    assert outcome.lost_atoms in (0, None) and outcome.escaped_grains == 0
    return name, rundir


def _frames(path: Path) -> list[dict[str, np.ndarray]]:
    """Every frame of a dump (text or binary): columns by name, rows by id."""
    out = []
    for _, cols, a in dump_frames(path):
        a = a[np.argsort(a[:, cols.index("id")])]
        out.append({c: a[:, i] for i, c in enumerate(cols)})
    return out


def test_grains_stay_between_the_plates(slab_run) -> None:
    name, rundir = slab_run
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "final.dump")
    assert end["id"].size == start["id"].size  # no atom lost
    D = sizes.depth(slab_spec(**VARIANTS[name]))
    g = end["type"] == 1
    assert np.all(end["y"][g] > 0.0) and np.all(end["x"][g] > -4.0 - 1.4) and np.all(end["x"][g] < 24.0 + 1.4)
    if name != "periodic":
        assert np.all(end["z"][g] > 0.0) and np.all(end["z"][g] < D)
    else:
        assert np.all((end["z"] >= 0.0) & (end["z"] < D))  # wrapped into the period


def test_wall_particles_keep_their_z(slab_run) -> None:
    _, rundir = slab_run
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "final.dump")
    w = start["type"] == 2
    assert np.array_equal(end["z"][w], start["z"][w])  # exactly: held, never integrated
    assert np.array_equal(end["y"][w], start["y"][w])


def test_grains_explore_the_depth(slab_run) -> None:
    _, rundir = slab_run
    start = read_data_file(rundir / "initial.data")
    frames = _frames(avg_dump(rundir))
    g = start["type"] == 1
    # from z offsets within one lattice layer at rest: every grain's z has moved, by a good part of a radius
    # on average (with a 2D constraint or z held it would stay exactly where it started)
    dz = np.abs(frames[-1]["z"] - start["z"][g])
    assert np.all(dz > 0.0) and dz.mean() > 0.3
    vz = np.mean([np.abs(f["vz"]).mean() for f in frames])
    vx = np.mean([np.abs(f["vx"]).mean() for f in frames])
    assert vz > 0.1 * vx > 0.0


def test_rough_plate_contact_is_the_contact_law(tmp_path: Path) -> None:
    """A grain pressed into one particle of a generated rough plate, with the deck's own pair style and
    coefficients, feels eqs. (1)-(4) of the independent paper model (the wall particle at rest, infinitely heavy
    with the spec's ``wall_mass = "infinite"``)."""
    rundir = generate(slab_spec(), tmp_path / "R")
    deck = (rundir / "in.lammps").read_text().splitlines()
    pair = [ln for ln in deck if ln.startswith(("pair_style", "pair_coeff"))]
    data = read_data_file(rundir / "initial.data")
    spec = slab_spec()
    k = int(np.flatnonzero((data["type"] == 2) & (data["z"] < 0.0))[7])  # a front-plate particle
    xw = np.array([data["x"][k], data["y"][k], data["z"][k]])
    rw, rg, xi = float(data["radius"][k]), 0.9, 0.01
    n = np.array([0.2, -0.1, 1.0])
    n /= np.linalg.norm(n)  # from the plate particle into the slab
    xg = [float(c) for c in xw + (rw + rg - xi) * n]
    vg, wg = np.array([3.0, -2.0, -15.0]), np.array([1.0, 2.0, -0.5])
    mg = 4.0 / 3.0 * np.pi * rg**3 * spec.system.density
    lmp = new_lammps()
    try:
        lmp.commands_list(
            [
                "units cgs",
                "dimension 3",
                "atom_style sphere",
                "atom_modify map array",
                "boundary f f f",
                "comm_modify vel yes",
                "region box block -10 30 -10 30 -10 10 units box",
                "create_box 2 box",
                f"create_atoms 1 single {xg[0]!r} {xg[1]!r} {xg[2]!r} units box",
                "create_atoms 2 single {} {} {} units box".format(*(repr(float(c)) for c in xw)),
                f"set atom 1 diameter {2 * rg!r}",
                f"set atom 2 diameter {2 * rw!r}",
                f"set type 1 density {spec.system.density!r}",
                f"set type 2 density {spec.system.density!r}",
                "set atom 1 vx {} vy {} vz {}".format(*vg.tolist()),
                "set atom 1 omega {} {} {}".format(*wg.tolist()),
                "group grains type 1",
                "group walls type 2",
                *pair,
                "neighbor 0.5 bin",
                "run 0",
            ]
        )
        grain = int(np.flatnonzero(np.array(lmp.numpy.extract_atom("id")[:2]) == 1)[0])
        f = np.array(lmp.numpy.extract_atom("f")[grain])
        t = np.array(lmp.numpy.extract_atom("torque")[grain])
    finally:
        lmp.close()
    mw = 4.0 / 3.0 * np.pi * rw**3 * spec.system.density
    grain = pm.Sphere(tuple(xg), tuple(float(c) for c in vg), tuple(float(c) for c in wg), rg, mg)
    plate = pm.Sphere(
        tuple(float(c) for c in xw),
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        rw,
        mw,
        infinite_mass=spec.material.wall_mass == "infinite",
    )
    law = pm.Material(y=spec.material.y_reduced, nu=0.0, b=spec.B, gamma_s=spec.material.gamma_s, mu=spec.material.mu)
    f_p, _, t_p, _, _ = pm.forces_3d(grain, plate, law, False)
    f_exp, t_exp = np.array(f_p), np.array(t_p)
    assert np.linalg.norm(f_exp) > 1e3 and f_exp @ n > 0  # pushed out of the plate
    np.testing.assert_allclose(f, f_exp, rtol=1e-12, atol=1e-12 * np.linalg.norm(f_exp))
    np.testing.assert_allclose(t, t_exp, rtol=1e-12, atol=1e-12 * np.linalg.norm(f_exp) * rg)


def _rewrite_z(src: Path, dst: Path, z: float) -> None:
    """``src`` with every atom's z set to ``z`` (cm)."""
    out, lines, k = [], src.read_text().splitlines(), 0
    while k < len(lines):
        n = int(lines[k + 3])
        cols = lines[k + 8].split()[2:]
        iz = cols.index("z")
        out += lines[k : k + 9]
        for ln in lines[k + 9 : k + 9 + n]:
            w = ln.split()
            w[iz] = repr(z)
            out.append(" ".join(w))
        k += 9 + n
    dst.write_text("\n".join(out) + "\n")


def _fields(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load().drop_attrs()


def test_depth_average_of_one_layer_is_the_2d_analysis(tmp_path: Path) -> None:
    rundir = generate(slab_spec(run__dump_format="text"), tmp_path / "R3")  # its z is rewritten as text
    assert run_rundir(rundir, progress=False).state == "done"
    dump = rundir / "dumps" / "dump.avg.txt"
    analyze_rundir(rundir, progress=False)
    spread = _fields(rundir / "analysis" / "fields.nc")
    # the same run with every grain moved into one layer z = D/2 (a 3D run folder, analysed as one)
    layer = tmp_path / "layer"
    shutil.copytree(rundir, layer)
    _rewrite_z(dump, layer / "dumps" / "dump.avg.txt", sizes.depth(slab_spec()) / 2)
    shutil.rmtree(layer / "analysis")
    analyze_rundir(layer, progress=False)
    one_layer = _fields(layer / "analysis" / "fields.nc")
    # the 2D analysis of the same x, y positions (z = 0), with the 2D pipeline's own parameters
    flat = tmp_path / "dump2d.txt"
    _rewrite_z(dump, flat, 0.0)
    spec = slab_spec()
    m = manifest_view(rundir)
    analyze_dumps(
        [flat],
        spec.drive.frequency,
        spec.drive.amplitude,
        spec.system.width,
        m["timestep"],
        [1],
        tmp_path / "a2d",
        m["phases"]["shake_start_step"],
        progress=False,
        snapshots_per_cycle=spec.run.snapshots_per_cycle,
    )
    two_d = _fields(tmp_path / "a2d" / "fields.nc")
    assert float(np.nanmax(np.abs(two_d["uy"].values))) > 0.0  # a real field
    xr.testing.assert_identical(one_layer, two_d)
    xr.testing.assert_identical(spread, two_d)  # the depth average counts every grain of a column, any z


def test_escaped_counts_a_grain_beyond_a_plate() -> None:
    types = np.array([1, 1, 1, 2, 2])
    x, y = np.array([5.0, 5.0, 5.0, -1.0, 21.0]), np.array([3.0, 3.0, 3.0, 0.0, 0.0])
    z = np.array([3.0, -0.2, 6.3, -1.0, 7.0])
    assert count_escaped(types, x, y, (1,), (2,), 50.0) == 0  # 2D: z not looked at
    assert count_escaped(types, x, y, (1,), (2,), 50.0, z, (0.0, 6.0)) == 2


def test_two_ranks_run_the_slab(tmp_path: Path) -> None:
    rundir = generate(slab_spec(), tmp_path / "R")
    outcome = run_rundir(rundir, np=2, progress=False)
    assert outcome.state == "done" and outcome.escaped_grains == 0
    # the height is never split (a bed at the bottom of a tall box would sit on one rank): x, the long side
    assert "2 by 1 by 1 MPI processor grid" in (rundir / "log.lammps").read_text()
    start, end = read_data_file(rundir / "initial.data"), read_final_dump(rundir / "final.dump")
    w = start["type"] == 2
    assert end["id"].size == start["id"].size and np.array_equal(end["z"][w], start["z"][w])
