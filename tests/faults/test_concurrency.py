"""Two commands on one run folder at once (a second ``run``, ``generate --force``), ``--force`` on folders that are
not run folders, and an engine that holds the main thread when SIGTERM or SIGINT comes (a watchdog stops it)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.fault_harness import (
    REPO,
    TINY,
    assert_identical,
    assert_one_line_failure,
    cli,
    copy_run,
    status,
    tree,
)

from shakerdeck.run.outcome import STUCK_GRACE

SLOW = r"""
import sys, time
from shakerdeck.run import inprocess, progress
from shakerdeck.cli import main
mode = sys.argv[2]
if mode == "held":                      # a run that is going: it waits after each chunk while HOLD exists
    from pathlib import Path
    hold = Path(sys.argv[3])
    orig = progress.Progress.chunk
    def chunk(self, *a, **k):
        orig(self, *a, **k)
        while hold.exists():
            time.sleep(0.02)
    progress.Progress.chunk = chunk
elif mode == "stuck":                   # the 5th `run` of LAMMPS lasts for ever, inside LAMMPS
    orig = inprocess.LammpsSession.command
    runs = {"n": 0}
    def command(self, line):
        if line.startswith("run "):
            runs["n"] += 1
            if runs["n"] == 5:
                print("STUCK", flush=True)
                line = "run 1000000000"
        return orig(self, line)
    inprocess.LammpsSession.command = command
sys.exit(main(["run", sys.argv[1], "--no-progress"]))
"""


def _start(rundir: Path, mode: str, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", SLOW, str(rundir), mode, *extra],
        cwd=REPO,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"},
    )


def _wait(cond, timeout: float = 60.0) -> None:  # type: ignore[no-untyped-def]
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, "condition not reached in time"
        time.sleep(0.02)


def test_second_run_and_generate_force_are_refused_while_a_run_is_going(
    template: Path, reference: Path, tmp_path: Path
) -> None:
    rundir = copy_run(template, tmp_path / "run")
    hold = tmp_path / "hold"
    hold.write_text("")
    proc = _start(rundir, "held", str(hold))
    try:
        _wait(lambda: status(rundir).get("steps_done", 0) > 0)
        r = cli("run", str(rundir), "--no-progress")
        assert_one_line_failure(r, 2, "being run right now")
        r = cli("run", str(rundir), "--resume", "--no-progress")
        assert_one_line_failure(r, 2, "being run right now")
        r = cli("generate", "examples/tiny.toml", "-o", str(rundir), "--force")
        assert_one_line_failure(r, 2, "being run right now", "--force would delete it")
        hold.unlink()
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert_identical(rundir, reference)  # the refused commands changed nothing


def test_generate_force_replaces_only_run_folders(reference: Path, tmp_path: Path) -> None:
    user = tmp_path / "thesis"
    (user / "keep").mkdir(parents=True)
    (user / "thesis.tex").write_text("\\section{Results}\n")
    (user / "keep" / "data.csv").write_text("1,2\n")
    before = tree(tmp_path)
    r = cli("generate", "examples/tiny.toml", "-o", str(user), "--force")
    assert_one_line_failure(r, 2, "not a run directory (no manifest.json)", "nothing in it was touched")
    r = cli("generate", str(TINY), "-o", ".", "--force", cwd=user)
    assert_one_line_failure(r, 2, "not a run directory")
    afile = tmp_path / "afile"
    afile.write_text("x")
    r = cli("generate", "examples/tiny.toml", "-o", str(afile), "--force")
    assert_one_line_failure(r, 2, "is a file, not a run directory")
    afile.unlink()
    assert tree(tmp_path) == before
    done = copy_run(reference, tmp_path / "done")  # a run folder no run holds: replaced
    r = cli("generate", "examples/tiny.toml", "-o", str(done), "--force")
    assert r.returncode == 0, r.stderr
    assert not (done / "status.json").exists() and (done / "manifest.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["done", "thesis"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_the_engine_holds_up_still_cancels(
    sig: signal.Signals, template: Path, reference: Path, tmp_path: Path
) -> None:
    rundir = copy_run(template, tmp_path / "run")
    proc = _start(rundir, "stuck")
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "STUCK"
        time.sleep(0.3)
        t0 = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=STUCK_GRACE + 30)
        waited = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert waited >= STUCK_GRACE * 0.9  # LAMMPS did hold the signal up: the watchdog, not the handler
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--resume" in lines[0] and f"signal {int(sig)}" in lines[0], err
    st = status(rundir)
    assert st["state"] == "cancelled" and "watchdog" in st["reason"]
    r = cli("run", str(rundir), "--resume", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_identical(rundir, reference)
