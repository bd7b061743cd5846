"""``run_reference``: the reference engine runs a generated run directory and writes LAMMPS-format dumps."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from helpers.dumpfiles import binary_frames, text_frames
from helpers.manifests import manifest_view

from shakerdeck.analysis.dump import iter_frames, scan_dump
from shakerdeck.deck import render as deck
from shakerdeck.errors import UserError
from shakerdeck.reference import run_reference
from shakerdeck.rundir.datafile import read_data
from shakerdeck.specification.schema import spec_from_dict

SMALL = {
    "system": {"n_grains": 30, "width": 15.0},
    "run": {"settle_time": 0.05, "transient_cycles": 1, "average_cycles": 1, "seed": 3},
}


def _small(path, dump_format):
    spec = spec_from_dict({**SMALL, "run": {**SMALL["run"], "dump_format": dump_format}})
    return deck.generate(spec, path)


@pytest.fixture(scope="module")
def rundir(tmp_path_factory):
    return _small(tmp_path_factory.mktemp("ref") / "run", "text")


@pytest.fixture(scope="module")
def binary_rundir(tmp_path_factory):
    return _small(tmp_path_factory.mktemp("ref-bin") / "run", "binary")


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
    spec = spec_from_dict(
        {
            "system": {"n_grains": 30, "width": 15.0},
            "material": {"gamma_n": 1e2},
            "run": {"settle_time": 0.05, "transient_cycles": 10, "average_cycles": 1, "seed": 3, "dump_format": "text"},
        }
    )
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


def test_binary_dump_holds_the_text_dumps_frames_at_full_precision(rundir, binary_rundir):
    """The same run written as text (%.10g) and as LAMMPS's binary layout: the same frames, columns and atoms,
    read alike by the package's reader, every binary value rounding to the text's."""
    text_out = rundir / json.loads((rundir / "manifest.json").read_text())["dump"]["file"]
    if not text_out.is_file():
        run_reference(rundir)
    out = run_reference(binary_rundir)
    assert out.name == "dump.avg.bin" and text_out.name == "dump.avg.txt"
    assert not (binary_rundir / "dumps" / "dump.avg.bin.part").exists()
    text, binary = text_frames(text_out), binary_frames(out)  # the tests' own parse of each layout
    assert [(s, c) for s, c, _ in binary] == [(s, c) for s, c, _ in text] and len(binary) >= 2
    for (_, cols, tb), (_, _, tt) in zip(binary, text, strict=True):
        assert tb.shape == tt.shape
        rounded = np.vectorize(lambda v: float(f"{v:.10g}"))(tb)
        assert np.array_equal(rounded, tt), cols  # the text is the binary value as %.10g
        assert not np.array_equal(tb[:, 2:], tt[:, 2:])  # and the binary holds more digits
    a, b = scan_dump(text_out), scan_dump(out)
    assert b.binary and b.columns == a.columns and np.array_equal(b.steps, a.steps) and b.n_atoms == a.n_atoms
    for ft, fb in zip(iter_frames(text_out, ("radius", "mass")), iter_frames(out, ("radius", "mass")), strict=True):
        assert ft.step == fb.step and np.array_equal(ft.ids, fb.ids) and np.array_equal(ft.types, fb.types)
        assert np.allclose(fb.positions, ft.positions, rtol=0, atol=1e-5)  # float32 positions
        assert np.allclose(fb.data["radius"], ft.data["radius"], rtol=1e-9, atol=0)


def test_binary_frame_headers_are_the_bytes_lammps_writes(binary_rundir, tmp_path):
    """LAMMPS runs the same run folder: each frame's header (everything but the values) is byte for byte the
    reference engine's."""
    lmp = shutil.copytree(binary_rundir, tmp_path / "lammps")
    for stale in ("dumps/dump.avg.bin", "status.json"):
        (lmp / stale).unlink(missing_ok=True)
    from shakerdeck.run.engine import run_rundir

    assert run_rundir(lmp, progress=False).state == "done"
    ref = binary_rundir / "dumps" / "dump.avg.bin"
    if not ref.is_file():
        run_reference(binary_rundir)
    mine, theirs = ref.read_bytes(), (lmp / "dumps" / "dump.avg.bin").read_bytes()
    assert len(mine) == len(theirs)
    frames = binary_frames(ref)
    size = len(mine) // len(frames)
    values = frames[0][2].size * 8
    for k in range(len(frames)):
        start = k * size
        assert mine[start : start + size - values] == theirs[start : start + size - values], f"frame {k}"
