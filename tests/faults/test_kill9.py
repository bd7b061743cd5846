"""kill -9 at seeded random points of a run (after a chunk, between a restart file and its side file, between a
JSON file's temporary and its rename, at a random moment inside LAMMPS), then ``run --resume``: bit-identical
to the uninterrupted run, with no temporary file left over."""

from __future__ import annotations

import random
import signal
from pathlib import Path

import pytest
from helpers.fault_harness import assert_identical, assert_no_traceback, cli, copy_run, python, status

KILLER = r"""
import os, random, signal, sys, threading, time
from pathlib import Path
from shakerdeck import fileio
from shakerdeck.rundir import restarts
from shakerdeck.run import progress
from shakerdeck.run.engine import run_rundir

rundir, hook, n, delay = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
resume = sys.argv[5:] == ["resume"]
calls = {"n": 0}

def kill_at_nth():
    calls["n"] += 1
    if calls["n"] >= n:
        os.kill(os.getpid(), signal.SIGKILL)

if hook == "chunk":                      # after a chunk's dump frames and status update
    orig_chunk = progress.Progress.chunk
    def chunk(self, *a, **k):
        orig_chunk(self, *a, **k)
        kill_at_nth()
    progress.Progress.chunk = chunk
elif hook == "restart":                  # the restart file written, its side file not yet
    orig_record = restarts.write_json_atomic
    def record(path, *a, **k):
        kill_at_nth()
        orig_record(path, *a, **k)
    restarts.write_json_atomic = record
elif hook == "replace":                  # a JSON file's temporary written, not yet renamed over the old one
    class Os:
        def __getattr__(self, name):
            return getattr(os, name)
        def replace(self, src, dst):
            kill_at_nth()
            os.replace(src, dst)
    fileio.os = Os()
elif hook == "timer":                    # a random moment after the first chunk, mostly inside LAMMPS
    orig_chunk = progress.Progress.chunk
    def chunk(self, *a, **k):
        orig_chunk(self, *a, **k)
        if not calls["n"]:
            calls["n"] = 1
            threading.Timer(delay, lambda: os.kill(os.getpid(), signal.SIGKILL)).start()
    progress.Progress.chunk = chunk
    from shakerdeck.run import engine
    def finish_dumps(*a, **k):           # a machine fast enough to finish first: the kill lands here, before "done"
        time.sleep(10)
    engine.finish_dumps = finish_dumps
run_rundir(rundir, progress=False, resume=resume)
print("FINISHED")
"""

HOOKS = ("chunk", "restart", "replace", "timer")
SEEDS = range(8)


def _seeded(seed: int) -> tuple[str, int, float]:
    rng = random.Random(seed)
    n = rng.randint(1, 7)  # the tiny run has 8 chunks (3 settle, 1 transient, 4 averaging cycles)
    delay = rng.uniform(0.005, 0.06)  # the 7 chunks after the first take about 0.2 s here
    return HOOKS[seed % len(HOOKS)], n, delay


#: seeded points, the first write of all (status.json's temporary, before any restart exists), and a timer that
#: outlasts the run (what a fast machine sees: the kill lands after the last chunk, before "done")
CASES = [_seeded(seed) for seed in SEEDS] + [("replace", 1, 0.0), ("timer", 1, 2.0)]


def _runs(request: pytest.FixtureRequest, dump_format: str) -> tuple[Path, Path]:
    """The template and reference runs of a dump format."""
    suffix = "" if dump_format == "binary" else "_text"
    return request.getfixturevalue("template" + suffix), request.getfixturevalue("reference" + suffix)


@pytest.mark.parametrize("dump_format", ["binary", "text"])
@pytest.mark.parametrize(("hook", "n", "delay"), CASES)
def test_kill9_at_a_seeded_point_then_resume_is_bit_identical(
    hook: str, n: int, delay: float, dump_format: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    template, reference = _runs(request, dump_format)
    rundir = copy_run(template, tmp_path / "run")
    killed = python(KILLER, str(rundir), hook, str(n), str(delay))
    assert killed.returncode == -signal.SIGKILL, (hook, n, delay, killed.stdout, killed.stderr)
    assert status(rundir).get("state", "generated") in ("running", "generated")  # what kill -9 leaves
    # a JSON file's temporary is left where the kill lands between its write and its rename: the replace hook
    # by construction, the timer by chance (the resume below must remove it)
    assert not list(rundir.glob(".*.tmp")) or hook in ("replace", "timer")

    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert_no_traceback(r)
    assert r.returncode == 0, r.stderr
    assert_identical(rundir, reference)
    assert not list(rundir.rglob(".*.tmp")), "a temporary file left over"


@pytest.mark.parametrize("dump_format", ["binary", "text"])
@pytest.mark.parametrize(("first", "second"), [(5, 1), (4, 2), (6, 1)])
def test_kill9_of_the_resumed_run_then_resume_is_bit_identical(
    first: int, second: int, dump_format: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    """Killed in the averaging phase, killed again while the resumed run writes (a binary dump's frames then lie
    in its continuation file), resumed: the dump is byte for byte the uninterrupted run's."""
    template, reference = _runs(request, dump_format)
    rundir = copy_run(template, tmp_path / "run")
    assert python(KILLER, str(rundir), "chunk", str(first), "0").returncode == -signal.SIGKILL
    killed = python(KILLER, str(rundir), "chunk", str(second), "0", "resume")
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    continuation = rundir / "dumps" / ".dump.avg.resume.bin"
    assert continuation.is_file() == (dump_format == "binary")  # the resumed run wrote its frames there
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_identical(rundir, reference)
    assert not continuation.exists()
