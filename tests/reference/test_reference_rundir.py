"""``run_reference``: the reference engine runs a generated run directory and writes LAMMPS-format dumps."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.manifests import manifest_view

from shakerdeck.analysis.dump import scan_dump
from shakerdeck.deck import render as deck
from shakerdeck.errors import UserError
from shakerdeck.reference import read_data, run_reference
from shakerdeck.spec.schema import spec_from_dict


@pytest.fixture(scope="module")
def rundir(tmp_path_factory):
    spec = spec_from_dict({"system": {"n_grains": 30, "width": 15.0},
                           "run": {"settle_time": 0.05, "transient_cycles": 1, "average_cycles": 1, "seed": 3}})
    return deck.generate(spec, tmp_path_factory.mktemp("ref") / "run")


def test_dump_frames_at_the_lammps_steps(rundir):
    calls = []
    out = run_reference(rundir, progress=lambda done, total: calls.append((done, total)))
    m = manifest_view(rundir)
    ph, every = m["phases"], m["dump"]["every_steps"]
    start, end = ph["average_start_step"], ph["average_start_step"] + ph["average_steps"]
    expected = [s for s in range(start, end + 1) if s % every == 0]
    text = out.read_text()
    steps = [int(b.splitlines()[0]) for b in text.split("ITEM: TIMESTEP\n")[1:]]
    assert steps == expected
    assert calls[-1][0] == calls[-1][1] == ph["settle_steps"] + ph["transient_steps"] + ph["average_steps"]
    info = scan_dump(out)
    assert info.n_frames == len(expected)
    first = text.split("ITEM: TIMESTEP\n")[1].splitlines()
    assert first[7] == "ITEM: ATOMS " + " ".join(m["dump"]["columns"])
    table = np.loadtxt(first[8:])
    data = read_data(rundir / "initial.data")
    grains = data["ids"][data["types"] == 1]
    assert np.array_equal(table[:, 0].astype(int), grains)  # grains only, sorted by id
    assert np.all(table[:, 3] > 0.0) and np.all(np.isfinite(table))  # above the floor
    assert not (rundir / "dumps" / "dump.avg.txt.part").exists()


def test_missing_manifest_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match=r"manifest\.json"):
        run_reference(tmp_path)


def test_flat_walls_hold_the_grains_thrown_above_the_rough_walls(tmp_path):
    """γ_n = 1e2 throws grains far above the rough side walls: the manifest's flat walls and lid contain them."""
    spec = spec_from_dict({"system": {"n_grains": 30, "width": 15.0}, "material": {"gamma_n": 1e2},
                           "run": {"settle_time": 0.05, "transient_cycles": 10, "average_cycles": 1, "seed": 3}})
    rd = deck.generate(spec, tmp_path / "run")
    walls = manifest_view(rd)["walls"]
    text = run_reference(rd).read_text()
    frames = [np.loadtxt(b.splitlines()[8:]) for b in text.split("ITEM: TIMESTEP\n")[1:]]
    x = np.concatenate([f[:, 2] for f in frames])
    y = np.concatenate([f[:, 3] for f in frames])
    assert y.max() > walls["rough_height"] + 20  # above the rough walls: only the flat ones hold them there
    assert y.max() < walls["height"]
    amp = spec.drive.amplitude
    xlo, xhi = walls["flat"]["xplane"]
    assert xlo - amp < x.min() and x.max() < xhi + amp
