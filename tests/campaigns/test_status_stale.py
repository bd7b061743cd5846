"""``shakerdeck status RUNDIR`` on one run folder, and stale ``running`` states (process gone, lock free)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from helpers.batch_helpers import REPO, TINY, cli, standin_runner, standin_sweep

from shakerdeck.campaigns.batch import submit, sweep_status
from shakerdeck.campaigns.batch.records import read_run_status
from shakerdeck.deck.render import generate
from shakerdeck.rundir.liveness import STALE, run_state
from shakerdeck.specification.schema import load_spec, with_overrides

HOLDER = """
import sys, time
sys.path[:0] = [{repo!r}]
from shakerdeck.rundir.status import run_lock, write_status
with run_lock({rundir!r}):
    write_status({rundir!r}, "running", engine="lammps", cycles_done=2, escaped_grains=0)
    print("locked", flush=True)
    time.sleep(120)
"""


def _rundir(tmp_path: Path, **overrides) -> Path:
    spec = load_spec(TINY)
    return generate(with_overrides(spec, overrides) if overrides else spec, tmp_path / "run")


def _fields(stdout: str) -> dict[str, str]:
    """``field: value`` lines of ``status RUNDIR`` (the first line is ``RUNDIR: state``)."""
    lines = stdout.strip().splitlines()
    out = {"state": lines[0].split(": ", 1)[1]}
    out.update(ln.strip().split(":", 1) for ln in lines[1:])
    return {k.strip(): v.strip() for k, v in out.items()}


def _wait(pred, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_status_of_a_fresh_run_folder(tmp_path):
    rundir = _rundir(tmp_path)
    r = cli("status", str(rundir))
    assert r.returncode == 0, r.stderr
    f = _fields(r.stdout)
    assert f["state"] == "generated" and f["cycles done"] == "0" and f["escaped grains"] == "-"
    assert f["next"] == f"shakerdeck run {rundir}"


def test_running_state_is_stale_once_the_lock_holder_is_killed(tmp_path):
    rundir = _rundir(tmp_path)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER.format(repo=str(REPO), rundir=str(rundir))], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        f = _fields(cli("status", str(rundir)).stdout)
        assert f["state"] == "running" and "next" not in f  # the lock is held: really running
        assert (f["cycles done"], f["engine"], f["escaped grains"], f["reason"]) == ("2", "lammps", "0", "-")
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
    finally:
        if holder.poll() is None:
            holder.kill()
    assert json.loads((rundir / "status.json").read_text())["state"] == "running"  # left behind by kill -9
    r = cli("status", str(rundir))
    assert r.returncode == 0, r.stderr
    f = _fields(r.stdout)
    assert f["state"].startswith(f"{STALE} (") and "no process holds the run lock" in f["state"]
    assert f["next"] == f"shakerdeck run {rundir} --resume"
    assert f["cycles done"] == "2" and f["engine"] == "lammps"


def test_running_state_on_another_host_is_not_called_stale(tmp_path):
    rundir = _rundir(tmp_path)
    (rundir / "status.json").write_text(
        json.dumps(
            {
                "state": "running",
                "reason": None,
                "cycles_done": 1,
                "engine": "lammps",
                "host": "node-that-is-not-this",
                "pid": 4242,
            }
        )
    )
    rs = run_state(rundir)
    assert rs.state == "running" and "node-that-is-not-this" in rs.note and rs.hint is None
    (rundir / "status.json").write_text(
        json.dumps(
            {
                "state": "running",
                "reason": None,
                "cycles_done": 1,
                "engine": "lammps",
                "host": socket.gethostname(),
                "pid": 4242,
            }
        )
    )
    assert run_state(rundir).state == STALE


def test_real_tiny_run_killed_with_sigkill_is_stale(tmp_path):
    rundir = _rundir(tmp_path, average_cycles=400)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "shakerdeck", "run", str(rundir), "--no-progress"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        _wait(lambda: (read_run_status(rundir) or {}).get("cycles_done", 0) >= 1, 120, "the run to get going")
        assert run_state(rundir).state == "running"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    rs = run_state(rundir)
    assert rs.state == STALE and rs.status["state"] == "running" and rs.status["pid"] == proc.pid
    assert rs.hint == f"shakerdeck run {rundir} --resume"
    f = _fields(cli("status", str(rundir)).stdout)
    assert f["state"].startswith(STALE) and int(f["cycles done"].split()[0]) >= 1


DRIVER = """
import sys
sys.path[:0] = [{repo!r}]
from shakerdeck.campaigns.batch import submit
from shakerdeck.campaigns.plan import load_sweep
sub = submit(load_sweep({sweep!r}), max_parallel=2, progress=False, runner={runner!r})
sys.exit(3 if sub.failed else 0)
"""


def test_locally_run_point_killed_with_sigkill_is_stale_and_resumed(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 2, seconds=60.0)
    (sweep.rundir(sweep.points[0]) / "standin.json").write_text(json.dumps({"seconds": 0.1}))
    runner = standin_runner(tmp_path)
    driver = subprocess.Popen(
        [sys.executable, "-c", DRIVER.format(repo=str(REPO), sweep=str(sweep.path), runner=runner)]
    )
    victim = sweep.points[1]
    try:
        _wait(lambda: (read_run_status(sweep.rundir(victim)) or {}).get("state") == "running", 60, "p0001 to run")
        os.kill(read_run_status(sweep.rundir(victim))["pid"], signal.SIGKILL)  # the point's run, not submit
        assert driver.wait(timeout=60) == 3  # submit saw the point end without a final state
    finally:
        if driver.poll() is None:
            driver.kill()
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["done", "cancelled"]
    assert "stale" in st[1].reason and not st[1].active
    line = cli("status", str(sweep.path)).stdout.splitlines()[1]
    assert line.split()[:2] == ["p0001", "cancelled"] and "stale" in line
    (sweep.rundir(victim) / "standin.json").write_text(json.dumps({"seconds": 0.1}))
    again = submit(sweep, progress=False, runner=runner)
    assert [p.id for p in again.points] == [victim.id] and again.failed == 0
    starts = (sweep.rundir(victim) / "starts.log").read_text().splitlines()
    assert len(starts) == 2 and "--resume" in starts[1]  # the stale point was continued, not redone
    assert [s.state for s in sweep_status(sweep)] == ["done", "done"]
