"""Small cases where a message named the wrong cause (issue 24's minor list): each says what the path really is and
what to do."""

from __future__ import annotations

import gzip
import json
import os
import socket
from pathlib import Path

import pytest
from helpers.fault_harness import TINY, assert_one_line_failure, cli, copy_run, make_run

from shakerdeck.run.engine import run_rundir


@pytest.fixture(scope="module")
def done_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    rundir = make_run(tmp_path_factory.mktemp("minor"))
    assert run_rundir(rundir, progress=False).state == "done"
    return rundir


def test_a_device_or_a_fifo_as_the_spec_says_what_it_is(tmp_path: Path) -> None:
    r = cli("generate", os.devnull, "-o", str(tmp_path / "r"))
    assert_one_line_failure(r, 2, f"{os.devnull} is a device, not a spec file")
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    r = cli("generate", str(fifo), "-o", str(tmp_path / "r"), timeout=30)  # never opened: it would block
    assert_one_line_failure(r, 2, "is a named pipe (FIFO), not a spec file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


def test_status_of_a_missing_folder_says_it_does_not_exist(tmp_path: Path) -> None:
    r = cli("status", str(tmp_path / "nonexistent"))
    assert_one_line_failure(r, 2, "does not exist")


def test_movie_of_a_file_says_it_is_a_file(tmp_path: Path) -> None:
    r = cli("movie", str(TINY))
    assert_one_line_failure(r, 2, "is a file, not a run folder")


@pytest.mark.parametrize(
    "args",
    [
        ["generate", str(TINY)],
        ["sweep", str(TINY), "-p", "gamma_n=1e3"],
        ["study", str(TINY), "--vary", "mu=0.3", "--no-progress"],
        ["map", str(TINY), "--x", "gamma_n=1e3,1e4", "--y", "amplitude=3,4"],
    ],
)
def test_a_dangling_output_link_is_not_followed(args: list[str], tmp_path: Path) -> None:
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "elsewhere" / "run")
    r = cli(*args, "-o", str(link))
    assert_one_line_failure(r, 2, "symbolic link", "does not exist", "not followed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_compressed_dump_is_called_compressed(done_run: Path, tmp_path: Path) -> None:
    rundir = copy_run(done_run, tmp_path / "run")
    dump = rundir / "dumps" / "dump.avg.bin"
    with gzip.open(dump.with_name(dump.name + ".gz"), "wb") as fh:
        fh.write(dump.read_bytes())
    dump.unlink()
    r = cli("analyze", str(rundir), "--no-progress")
    line = assert_one_line_failure(r, 2, "is compressed (dump.avg.bin.gz)", "gunzip")
    assert "gone" not in line and "--force" not in line


def _running_elsewhere(rundir: Path) -> None:
    status = json.loads((rundir / "status.json").read_text()) if (rundir / "status.json").exists() else {}
    status.update(
        {
            "state": "running",
            "host": f"not-{socket.gethostname()}",
            "pid": 4242,
            "engine": "lammps",
            "steps_done": 10,
            "cycles_done": 0,
        }
    )
    (rundir / "status.json").write_text(json.dumps(status))


def test_analyze_while_the_run_settles_says_it_is_still_going(done_run: Path, tmp_path: Path) -> None:
    rundir = copy_run(done_run, tmp_path / "run")
    (rundir / "dumps" / "dump.avg.bin").unlink()
    _running_elsewhere(rundir)
    r = cli("analyze", str(rundir), "--no-progress")
    line = assert_one_line_failure(r, 2, "still going", "settling or in the transient")
    assert "run it with" not in line


def test_resume_of_a_run_going_on_another_host_warns(done_run: Path, tmp_path: Path) -> None:
    rundir = copy_run(done_run, tmp_path / "run")
    _running_elsewhere(rundir)
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    warning = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert len(warning) == 1 and f"not-{socket.gethostname()}" in warning[0] and "pid 4242" in warning[0], r.stderr


def test_analyze_of_a_device_says_so_even_with_the_drive_flags() -> None:
    for extra in ([], ["--frequency", "10", "--amplitude", "4", "--width", "20", "--timestep", "1e-5"]):
        r = cli("analyze", "/dev/zero", *extra, "--no-progress", timeout=60)
        line = assert_one_line_failure(r, 2, "/dev/zero is not a regular file")
        assert "need the drive" not in line


def test_crosscheck_into_a_study_folder_says_it_is_a_study(tmp_path: Path) -> None:
    folder = tmp_path / "study"
    folder.mkdir()
    record = {"vary": [{"key": "material.mu", "name": "mu", "values": [0.3]}], "at": [], "points": []}
    (folder / "study.json").write_text(json.dumps(record))
    r = cli("crosscheck", str(TINY), "--seeds", "3", "-o", str(folder), "--no-progress")
    line = assert_one_line_failure(r, 2, "holds a study (study.json), not a cross-check")
    assert "crosscheck.md" not in line  # it names no file that is not there
    assert sorted(p.name for p in folder.iterdir()) == ["study.json"]


def test_generate_force_keeps_and_names_the_users_files(done_run: Path, tmp_path: Path) -> None:
    rundir = copy_run(done_run, tmp_path / "run")
    (rundir / "notes.txt").write_text("my notes\n")
    (rundir / "mine").mkdir()
    (rundir / "mine" / "plot.py").write_text("print(1)\n")
    r = cli("generate", str(TINY), "-o", str(rundir), "--force")
    assert r.returncode == 0, r.stderr
    warning = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert len(warning) == 1 and "kept mine, notes.txt" in warning[0], r.stderr
    assert (rundir / "notes.txt").read_text() == "my notes\n"
    assert (rundir / "mine" / "plot.py").read_text() == "print(1)\n"
    assert not (rundir / "status.json").exists() and not (rundir / "final.dump").exists()
    assert not (rundir / "analysis").exists() and (rundir / "manifest.json").is_file()
