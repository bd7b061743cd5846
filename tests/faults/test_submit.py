"""``kill -9`` of ``submit``: its running point dies with it (and ends ``cancelled``), the next submit resumes
that point, starts the never-started ones plainly (not with ``--resume``), and counts a point some other process
runs against ``--max-parallel``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from helpers.batch_helpers import REPO, standin_runner, standin_sweep

from shakerdeck.campaigns.batch.records import read_run_status
from shakerdeck.campaigns.batch.submit import submit
from shakerdeck.campaigns.plan import load_sweep
from shakerdeck.rundir.status import run_lock

SUBMIT = """
import sys
from shakerdeck.campaigns.batch.submit import submit
from shakerdeck.campaigns.plan import load_sweep
submit(load_sweep(sys.argv[1]), max_parallel=1, progress=False, runner=sys.argv[2:])
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat").read_text()
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _wait(cond, timeout: float = 30.0) -> None:  # type: ignore[no-untyped-def]
    end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < end, "condition not reached in time"
        time.sleep(0.05)


def _starts(sweep, p) -> list[str]:  # type: ignore[no-untyped-def]
    log = sweep.rundir(p) / "starts.log"
    return log.read_text().splitlines() if log.is_file() else []


def test_kill9_of_submit_takes_its_points_along(tmp_path: Path) -> None:
    sweep = standin_sweep(tmp_path / "s", 3, seconds=60)
    runner = standin_runner(tmp_path)
    proc = subprocess.Popen(
        [sys.executable, "-c", SUBMIT, str(sweep.path), *runner], cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}
    )
    try:
        first = sweep.points[0]
        _wait(lambda: (read_run_status(sweep.rundir(first)) or {}).get("state") == "running")
        child = int(read_run_status(sweep.rundir(first))["pid"])
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        _wait(lambda: not _alive(child), timeout=10)  # no orphan keeps running the point
    finally:
        if proc.poll() is None:
            proc.kill()
    assert read_run_status(sweep.rundir(first))["state"] == "cancelled"
    assert [len(_starts(sweep, p)) for p in sweep.points] == [1, 0, 0]

    for p in sweep.points:  # the rest is quick
        (sweep.rundir(p) / "standin.json").write_text(json.dumps({"seconds": 0.1}))
    sub = submit(load_sweep(sweep.path), max_parallel=1, progress=False, runner=runner)
    assert sub.failed == 0
    assert ["--resume" in c for c in sub.commands] == [True, False, False], sub.commands
    assert all((read_run_status(sweep.rundir(p)) or {}).get("state") == "done" for p in sweep.points)


def test_a_point_run_elsewhere_counts_against_max_parallel(tmp_path: Path) -> None:
    sweep = standin_sweep(tmp_path / "s", 2, seconds=0.1)
    runner = standin_runner(tmp_path)
    released = {}
    held = threading.Event()

    def hold() -> None:  # somebody runs point 0 by hand for a second
        with run_lock(sweep.rundir(sweep.points[0])):
            held.set()
            time.sleep(1.0)
            released["t"] = time.time()

    t = threading.Thread(target=hold)
    t.start()
    held.wait()
    submit(sweep, max_parallel=1, progress=False, runner=runner)
    t.join()
    starts = [float(line.split()[0]) for p in sweep.points for line in _starts(sweep, p)]
    assert len(starts) == 2 and min(starts) >= released["t"] - 0.05  # nothing started beside the other run
