"""Damaged files after an interruption: truncated and bit-flipped restarts (verified against the size and checksum
of their side file before LAMMPS reads them), a damaged side file, a dump cut in the middle of a frame; and a
resume from every chunk boundary (phase ends included)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest
from helpers.fault_harness import (
    DUMP,
    TEXT_DUMP,
    assert_identical,
    assert_no_traceback,
    assert_one_line_failure,
    cli,
    interrupted,
    status,
)

from shakerdeck.rundir.restarts import damage, list_restarts


def _restarts(rundir: Path) -> list[Path]:
    return [p.file for p in list_restarts(rundir)]


@pytest.mark.parametrize("after_chunks", range(1, 8))
def test_resume_from_every_chunk_boundary_is_bit_identical(
    after_chunks: int, template: Path, reference: Path, tmp_path: Path
) -> None:
    """Chunks 3 and 4 end the settling and the transient: a resume there crosses a phase start."""
    rundir = interrupted(template, tmp_path / "run", after_chunks)
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    assert_identical(rundir, reference)


def _damage(path: Path, how: str, seed: int) -> None:
    data = bytearray(path.read_bytes())
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    else:  # 64 flipped bytes at seeded places: same size, so only the checksum can tell
        rng = random.Random(seed)
        for k in rng.sample(range(len(data)), 64):
            data[k] ^= 0xFF
        path.write_bytes(bytes(data))


@pytest.mark.parametrize(("how", "seed"), [("truncated", 0), ("flipped", 1), ("flipped", 2)])
def test_damaged_newest_restart_is_skipped_with_a_warning(
    how: str, seed: int, template: Path, reference: Path, tmp_path: Path
) -> None:
    rundir = interrupted(template, tmp_path / "run", 6)
    older, newest = _restarts(rundir)[-2:]
    _damage(newest, how, seed)
    assert damage(list_restarts(rundir)[-1]) is not None
    r = cli("run", str(rundir), "--resume", "--no-progress", timeout=60)  # LAMMPS never sees the bad file
    assert_no_traceback(r)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shakerdeck: warning:"), r.stderr
    assert f"restart/{newest.name} is damaged" in lines[0] and f"older restart/{older.name}" in lines[0]
    assert "read_restart restart/" + older.name in (rundir / "log.lammps").read_text()
    assert_identical(rundir, reference)


def test_every_restart_damaged_is_one_line_and_changes_nothing(template: Path, tmp_path: Path) -> None:
    rundir = interrupted(template, tmp_path / "run", 6)
    for i, f in enumerate(_restarts(rundir)):
        _damage(f, "flipped", i)
    before = status(rundir)
    dump = (rundir / DUMP).read_bytes()
    r = cli("run", str(rundir), "--resume", "--no-progress")
    line = assert_one_line_failure(r, 2, "no intact restart file", "--force")
    for f in _restarts(rundir):
        assert f"restart/{f.name} is damaged" in line
    assert status(rundir) == before and (rundir / DUMP).read_bytes() == dump


def test_unreadable_side_file_falls_back_to_the_older_restart(template: Path, reference: Path, tmp_path: Path) -> None:
    rundir = interrupted(template, tmp_path / "run", 6)
    newest = _restarts(rundir)[-1]
    newest.with_name(newest.name + ".json").write_text('{"file": "restart.')  # cut while written
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_identical(rundir, reference)


@pytest.mark.parametrize("dump_format", ["binary", "text"])
def test_dump_cut_inside_a_frame_is_trimmed_on_resume(
    dump_format: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    suffix = "" if dump_format == "binary" else "_text"
    template, reference = (request.getfixturevalue(f + suffix) for f in ("template", "reference"))
    rundir = interrupted(template, tmp_path / "run", 6)
    dump = rundir / (DUMP if dump_format == "binary" else TEXT_DUMP)
    data = dump.read_bytes()
    last = data.rfind(b"DUMPCUSTOM" if dump_format == "binary" else b"ITEM: TIMESTEP")
    dump.write_bytes(data[: last + (len(data) - last) // 2])  # killed while LAMMPS wrote the last frame
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_identical(rundir, reference)


def test_side_file_records_size_and_checksum(reference: Path) -> None:
    import hashlib

    for point in list_restarts(reference):
        info = json.loads(point.file.with_name(point.file.name + ".json").read_text())
        assert info["size"] == point.file.stat().st_size
        assert info["sha256"] == hashlib.sha256(point.file.read_bytes()).hexdigest()
        assert damage(point) is None


def test_a_damaged_restart_of_an_older_side_file_is_named_in_the_failure(template: Path, tmp_path: Path) -> None:
    """A side file written before size and checksum were recorded cannot be verified: LAMMPS's error then names
    the file it was reading."""
    rundir = interrupted(template, tmp_path / "run", 6)
    newest = _restarts(rundir)[-1]
    side = newest.with_name(newest.name + ".json")
    info = json.loads(side.read_text())
    side.write_text(json.dumps({k: v for k, v in info.items() if k not in ("size", "sha256")}))
    _damage(newest, "truncated", 0)
    r = cli("run", str(rundir), "--resume", "--no-progress", timeout=60)
    assert_one_line_failure(r, 1, "restart", f"(reading restart/{newest.name})")
    assert status(rundir)["state"] == "failed"
