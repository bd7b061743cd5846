"""A full disk and read-only folders: one line, exit 1, ``status.json`` says ``failed`` (or the line says it could
not be written), never ``running``; nothing outside the run folder touched; and once the cause is gone,
``--resume`` finishes bit-identical to the uninterrupted run.

The full disk is a small tmpfs filled up to a few KiB (where this machine lets a test mount one), else an
``OSError`` injected at the write; read-only is a read-only bind mount (root ignores ``chmod``), else injected.
"""

from __future__ import annotations

import errno
import shutil
from pathlib import Path

import pytest
from helpers.fault_harness import (
    assert_identical,
    assert_one_line_failure,
    cli,
    copy_run,
    fill,
    interrupted,
    read_only,
    small_tmpfs,
    status,
    tree,
)

from shakerdeck.cli import main
from shakerdeck.rundir import status as status_module

NO_SPACE = OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("free_kib", [8, 40, 84, 108])
def test_disk_fills_during_the_run(
    free_kib: int,
    template: Path,
    reference: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``free_kib`` KiB left: the disk fills in the settling, the transient, the averaging or at the end."""
    with small_tmpfs(tmp_path / "fs") as mounted:
        rundir = copy_run(template, tmp_path / "fs" / "run")
        outside = tree(tmp_path, skip=rundir)
        if mounted:
            filler = fill(tmp_path / "fs", free_kib)
            outside = tree(tmp_path, skip=rundir)
            r = cli("run", str(rundir), "--no-progress")
            line = assert_one_line_failure(r, 1, "run failed")
        else:  # no tmpfs here: the disk fills at the n-th status write
            calls = {"n": 0}
            real = status_module.write_json_atomic

            def full(path, data, **kw):  # type: ignore[no-untyped-def]
                calls["n"] += 1
                if calls["n"] > max(1, free_kib * 8 // 108):  # the 1st .. 8th of 10 writes
                    raise NO_SPACE
                real(path, data, **kw)

            monkeypatch.setattr(status_module, "write_json_atomic", full)
            assert main(["run", str(rundir), "--no-progress"]) == 1
            line = capsys.readouterr().err.strip()
            assert len(line.splitlines()) == 1
            monkeypatch.undo()
        assert "No space left on device" in line or "I/O error" in line, line
        st = status(rundir)
        assert st["state"] == "failed" and st["reason"] in line, (st, line)
        assert not list(rundir.rglob(".*.tmp")), "a temporary file left behind"
        if list((rundir / "restart").glob("*.json")):
            assert f"shakerdeck run {rundir} --resume" in line  # never --force where resuming works
        assert tree(tmp_path, skip=rundir) == outside
        if mounted:
            filler.unlink()
        r = cli("run", str(rundir), "--resume", "--no-progress")
        assert r.returncode == 0, r.stderr
        assert_identical(rundir, reference)
        shutil.rmtree(rundir)


def test_status_json_itself_cannot_be_replaced(
    template: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A full disk refuses the new status file: the final state goes into the old file's blocks."""
    rundir = copy_run(template, tmp_path / "run")
    calls = {"n": 0}
    real = status_module.write_json_atomic

    def full_after_two(path, data, **kw):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if path.name == "status.json" and calls["n"] > 2:
            raise NO_SPACE
        real(path, data, **kw)

    monkeypatch.setattr(status_module, "write_json_atomic", full_after_two)
    assert main(["run", str(rundir), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0]
    assert status(rundir)["state"] == "failed"  # not "running"
    assert not list(rundir.glob(".status.json.*"))


def test_status_json_cannot_be_written_at_all_says_so(
    template: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = copy_run(template, tmp_path / "run")
    calls = {"n": 0}
    real = status_module.write_status

    def broken(rd, state, **kw):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] > 3:
            raise OSError(errno.EIO, "Input/output error")
        return real(rd, state, **kw)

    monkeypatch.setattr("shakerdeck.run.progress.write_status", broken)
    assert main(["run", str(rundir), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "status.json could not be written (Input/output error); it still says 'running'" in err[0]


def test_read_only_run_folder(
    template: Path, reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """run, run --resume and analyze of a read-only run folder: one line each, nothing changed."""
    rundir = copy_run(reference, tmp_path / "done")
    with read_only(rundir) as ro:
        before = tree(tmp_path)
        if ro:
            r = cli("run", str(rundir), "--force", "--no-progress")
            assert_one_line_failure(r, 1, "Read-only file system", "status.json unchanged")
            assert main(["analyze", str(rundir), "--no-progress"]) == 1  # in this process: imports paid once
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "cannot write the analysis" in err[0] and "-o OUTDIR" in err[0], err
            assert "Read-only file system" in err[0]
        else:

            def erofs(*a, **k):  # type: ignore[no-untyped-def]
                raise OSError(errno.EROFS, "Read-only file system")

            monkeypatch.setattr("shakerdeck.lockfile.os.open", erofs)
            assert main(["run", str(rundir), "--force", "--no-progress"]) == 1
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "status.json unchanged" in err[0]
        assert tree(tmp_path) == before
    out = tmp_path / "elsewhere"
    assert main(["analyze", str(rundir), "-o", str(out), "--no-progress"]) == 0  # the hint works


def test_read_only_dumps_on_resume(
    template: Path, reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = interrupted(template, tmp_path / "run", 6)
    with read_only(rundir / "dumps") as ro:
        if ro:
            r = cli("run", str(rundir), "--resume", "--no-progress")
            # the binary dump needs no cut here: LAMMPS fails to open its continuation (.dump.avg.resume.bin)
            line = assert_one_line_failure(r, 1, "Read-only file system", "dumps/", "dump.avg", "--resume")
        else:

            def erofs(*a, **k):  # type: ignore[no-untyped-def]
                raise OSError(errno.EROFS, "Read-only file system", str(rundir / "dumps" / "dump.avg.bin"))

            monkeypatch.setattr("shakerdeck.rundir.dumps.trim_dump", erofs)
            assert main(["run", str(rundir), "--resume", "--no-progress"]) == 1
            line = capsys.readouterr().err.strip()
            assert len(line.splitlines()) == 1 and "--resume" in line
            monkeypatch.undo()
    assert status(rundir)["state"] == "failed"
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_identical(rundir, reference)


def test_generate_into_a_read_only_or_full_folder(tmp_path: Path) -> None:
    parent = tmp_path / "ro"
    parent.mkdir()
    with read_only(parent) as ro:
        target = parent / "run"
        if ro:
            r = cli("generate", "examples/tiny.toml", "-o", str(target))
            assert_one_line_failure(r, 1, "cannot create", "Read-only file system")
    assert list(parent.iterdir()) == []
    with small_tmpfs(tmp_path / "fs", 1024) as mounted:
        if mounted:
            fill(tmp_path / "fs", 4)
            r = cli("generate", "examples/tiny.toml", "-o", str(tmp_path / "fs" / "run"))
            assert_one_line_failure(r, 1, "No space left on device", "nothing was written")
            assert sorted(p.name for p in (tmp_path / "fs").iterdir()) == ["filler"]


def test_a_campaign_that_fills_the_disk_says_so_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Outside a run (the batch layer's records of a submission, a study's or a map's tables) a full disk is a
    one-line error naming the file, exit 1, no traceback; the same command resumes once there is space."""
    from helpers.batch_helpers import TINY

    from shakerdeck.campaigns.batch import records

    sweep = tmp_path / "sw"
    assert main(["sweep", str(TINY), "-p", "amplitude=1", "-o", str(sweep), "--no-progress"]) == 0
    capsys.readouterr()

    def full(path, data, **kw):  # type: ignore[no-untyped-def]
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(records, "write_json_atomic", full)
    assert main(["submit", str(sweep), "--no-progress"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "the disk is full" in err and "jobs.json" in err and "rerun the same command" in err, err
    monkeypatch.undo()
    assert main(["submit", str(sweep), "--no-progress"]) == 0
