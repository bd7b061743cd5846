"""No traceback for what the user's system or paths cause: a name longer than 255 bytes and a symlink loop (one
line, exit 2, for every command that takes a path), a full disk under ``analyze`` and ``movie`` (one line, exit 1,
no temporary file left), and a sweep, study, map or cross-check too large to plan (refused up front, naming the
count and ``--max-points``)."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest
from helpers.fault_harness import TINY, assert_one_line_failure, cli, copy_run, fill, make_run, small_tmpfs

from shakerdeck.campaigns.plan import MAX_POINTS
from shakerdeck.run.engine import run_rundir

LONG_NAME = "n" * 300

#: every command with the place where it takes a path; PATH is replaced by the bad path
COMMANDS = {
    "generate -o": ["generate", str(TINY), "-o", "PATH"],
    "generate spec": ["generate", "PATH", "-o", "unused"],
    "run": ["run", "PATH", "--no-progress"],
    "analyze": ["analyze", "PATH", "--no-progress"],
    "lint": ["lint", "PATH"],
    "status": ["status", "PATH"],
    "movie": ["movie", "PATH"],
    "sweep -o": ["sweep", str(TINY), "-p", "gamma_n=1e3,1e4", "-o", "PATH", "--no-progress"],
    "submit": ["submit", "PATH", "--no-progress"],
    "study -o": ["study", str(TINY), "--vary", "mu=0.3", "-o", "PATH", "--no-progress"],
}


def _args(command: str, path: Path) -> list[str]:
    return [str(path) if a == "PATH" else a for a in COMMANDS[command]]


@pytest.fixture(scope="module")
def done_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    rundir = make_run(tmp_path_factory.mktemp("tracebacks"))
    assert run_rundir(rundir, progress=False).state == "done"
    return rundir


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_name_longer_than_255_bytes_is_one_line(command: str, tmp_path: Path) -> None:
    path = tmp_path / LONG_NAME / "x"
    r = cli(*_args(command, path), cwd=tmp_path)
    line = assert_one_line_failure(r, 2, "longer than 255 bytes", "(300 bytes)")
    assert LONG_NAME not in line  # the name is shortened, the line stays readable
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_symlink_loop_is_one_line(command: str, tmp_path: Path) -> None:
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    r = cli(*_args(command, tmp_path / "a" / "x"), cwd=tmp_path)
    assert_one_line_failure(r, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]


@pytest.mark.parametrize("command", ["run", "status", "generate -o", "sweep -o"])
def test_a_symlink_loop_is_named_as_such(command: str, tmp_path: Path) -> None:
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    r = cli(*_args(command, tmp_path / "a"), cwd=tmp_path)
    assert_one_line_failure(r, 2, "symbolic links (a symlink loop)", str(tmp_path / "a"))


@pytest.mark.parametrize("free_kib", [4, 40])
def test_analyze_on_a_full_disk_is_one_line_and_leaves_no_temporary(
    free_kib: int, done_run: Path, tmp_path: Path
) -> None:
    with small_tmpfs(tmp_path / "fs", 4096) as mounted:
        if not mounted:
            pytest.fail("this test needs a small tmpfs (run the suite as root, as tests/faults does)")
        rundir = copy_run(done_run, tmp_path / "fs" / "run")
        fill(tmp_path / "fs", free_kib)
        r = cli("analyze", str(rundir), "--no-progress")
        assert_one_line_failure(r, 1, "No space left on device", "cannot write the analysis")
        left = sorted(p.name for p in (rundir / "analysis").iterdir()) if (rundir / "analysis").exists() else []
        assert not [n for n in left if n.endswith(".tmp")], left
        assert "pattern.json" not in left  # nothing claims to be a finished analysis


def test_movie_on_a_full_disk_exits_1(done_run: Path, tmp_path: Path) -> None:
    with small_tmpfs(tmp_path / "fs", 4096) as mounted:
        if not mounted:
            pytest.fail("this test needs a small tmpfs (run the suite as root, as tests/faults does)")
        rundir = copy_run(done_run, tmp_path / "fs" / "run")
        fill(tmp_path / "fs", 40)
        out = tmp_path / "fs" / "movie.gif"
        r = cli("movie", str(rundir), "-o", str(out), "--no-progress")
        assert_one_line_failure(r, 1, "No space left on device", "cannot write the movie")
        assert sorted(p.name for p in (tmp_path / "fs").iterdir()) == ["filler", "run"]


@pytest.mark.parametrize(
    ("args", "count", "what"),
    [
        (["sweep", str(TINY), "-p", "gamma_n=log:50:10000:1000000"], 1000000, "the sweep"),
        (
            ["sweep", str(TINY), "-p", "gamma_n=log:50:10000:3", "-p", f"seed=1..{MAX_POINTS}"],
            3 * MAX_POINTS,
            "the sweep",
        ),
        (["study", str(TINY), "--vary", "gamma_n=log:50:10000:1000000"], 1000001, "the study"),
        (
            ["map", str(TINY), "--x", "gamma_n=log:50:10000:100", "--y", "amplitude=lin:1:4:100"],
            10000,
            "the map's grid",
        ),
        (["crosscheck", str(TINY), "--seeds", "3", "--at", "gamma_n=log:50:10000:1000"], 6000, "the cross-check"),
    ],
)
def test_a_sweep_too_large_is_refused_before_planning(args: list[str], count: int, what: str, tmp_path: Path) -> None:
    out = tmp_path / "out"
    t0 = time.monotonic()
    r = cli(*args, "-o", str(out), "--no-progress", timeout=60)
    assert_one_line_failure(
        r, 2, f"{what} would have {count} points", f"limit of {MAX_POINTS}", f"--max-points {count}"
    )
    assert time.monotonic() - t0 < 30  # refused from the counts, not after planning the points
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_max_points_sets_the_limit(tmp_path: Path) -> None:
    r = cli(
        "sweep", str(TINY), "-p", "gamma_n=1e3,3e3,1e4", "-o", str(tmp_path / "a"), "--max-points", "2", "--no-progress"
    )
    assert_one_line_failure(r, 2, "the sweep would have 3 points", "limit of 2", "--max-points 3")
    assert not (tmp_path / "a").exists()
    r = cli(
        "sweep", str(TINY), "-p", "gamma_n=1e3,3e3,1e4", "-o", str(tmp_path / "a"), "--max-points", "3", "--no-progress"
    )
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "a").glob("p*")) == ["p0000", "p0001", "p0002"]
    shutil.rmtree(tmp_path / "a")
