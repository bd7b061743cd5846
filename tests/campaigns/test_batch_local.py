"""Local scheduler: parallel points, one record per submission, interruption and resume, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.batch_helpers import (
    REPO,
    assert_one_line_error,
    cli,
    dump_mtimes,
    standin_runner,
    standin_sweep,
    tiny_sweep,
)

from shakerdeck.campaigns.batch import select_points, submit, summary_line, sweep_status
from shakerdeck.campaigns.batch.local import available_cores, record_local
from shakerdeck.campaigns.batch.records import load_jobs, read_run_status, sweep_lock
from shakerdeck.campaigns.plan import load_sweep
from shakerdeck.errors import UserError


def _status(sweep, p):
    return json.loads((sweep.rundir(p) / "status.json").read_text())


def _starts(sweep, p) -> int:
    f = sweep.rundir(p) / "starts.log"
    return len(f.read_text().splitlines()) if f.exists() else 0


def _max_overlap(intervals):
    events = sorted([(a, 1) for a, _ in intervals] + [(b, -1) for _, b in intervals])
    level = peak = 0
    for _, d in events:
        level += d
        peak = max(peak, level)
    return peak


def test_points_run_in_parallel_up_to_k(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 4, seconds=1.0)
    t0 = time.monotonic()
    sub = submit(sweep, max_parallel=2, progress=False, runner=standin_runner(tmp_path))
    wall = time.monotonic() - t0
    assert sub.failed == 0 and [p.id for p in sub.points] == [p.id for p in sweep.points]
    intervals = [(_status(sweep, p)["started"], _status(sweep, p)["finished"]) for p in sweep.points]
    assert _max_overlap(intervals) == 2  # two at a time, never more
    assert wall < 3.6  # serial would take ≥ 4 s of sleeping
    assert [s.state for s in sweep_status(sweep)] == ["done"] * 4
    assert all(_starts(sweep, p) == 1 for p in sweep.points)
    # a second submit finds nothing to do and starts nothing
    again = submit(sweep, max_parallel=2, progress=False, runner=standin_runner(tmp_path))
    assert again.points == []
    assert all(_starts(sweep, p) == 1 for p in sweep.points)
    expected = "4 points: 4 done, 0 running, 0 pending, 0 failed, 0 cancelled"
    assert summary_line(sweep_status(sweep)) == expected


def test_default_parallelism_is_cores_over_np(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 2)
    with sweep_lock(sweep):
        e1 = record_local(sweep, sweep.points, np=1)
        e2 = record_local(sweep, sweep.points, np=2)
    assert e1["max_parallel"] == available_cores()
    assert e2["max_parallel"] == max(1, available_cores() // 2)
    assert [e["number"] for e in load_jobs(sweep)] == [1, 2]


DRIVER = """
import sys
sys.path[:0] = [{repo!r}, {tests!r}]
from shakerdeck.campaigns.batch import submit
from shakerdeck.campaigns.plan import load_sweep
try:
    submit(load_sweep({sweep!r}), max_parallel=1, progress=False, runner={runner!r})
except KeyboardInterrupt:
    sys.exit(130)
"""


def test_interrupt_then_resume_skips_finished_points(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 4, seconds=60.0)
    first = sweep.points[0]
    (sweep.rundir(first) / "standin.json").write_text(json.dumps({"seconds": 0.2}))
    runner = standin_runner(tmp_path)
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER.format(repo=str(REPO), tests=str(REPO / "tests"), sweep=str(sweep.path), runner=runner))
    proc = subprocess.Popen([sys.executable, str(driver)])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            states = [s.state for s in sweep_status(sweep)]
            if states[:2] == ["done", "running"]:
                break
            time.sleep(0.1)
        assert states[:2] == ["done", "running"], states
        # meanwhile, another submit finds every point done or held by the running submission
        todo, _ = select_points(sweep_status(sweep), resubmit_failed=True)
        assert todo == []
        pending = sweep_status(sweep)[2]
        assert pending.state == "pending" and pending.active and "local pid" in pending.reason
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
    after = sweep_status(sweep)
    assert [s.state for s in after] == ["done", "cancelled", "cancelled", "cancelled"]
    assert "signal 2" in after[1].reason  # the run itself was interrupted
    done_mtime = (sweep.rundir(first) / "result.txt").stat().st_mtime_ns
    for p in sweep.points[1:]:
        (sweep.rundir(p) / "standin.json").write_text(json.dumps({"seconds": 0.1}))
    sub = submit(sweep, progress=False, runner=runner)
    assert [p.id for p in sub.points] == [p.id for p in sweep.points[1:]]
    assert [s.state for s in sweep_status(sweep)] == ["done"] * 4
    assert _starts(sweep, first) == 1
    assert (sweep.rundir(first) / "result.txt").stat().st_mtime_ns == done_mtime
    assert [_starts(sweep, p) for p in sweep.points[1:]] == [2, 1, 1]


def test_cli_local_sweep_of_tiny_runs_interrupted_and_resumed(tmp_path):
    sweep = tiny_sweep(tmp_path / "s", {"average_cycles": [2, 200, 201]})  # p0001 long enough to be caught
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "shakerdeck", "submit", str(sweep.path), "--max-parallel", "1", "--no-progress"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    runs = lambda: [read_run_status(sweep.rundir(p)) or {} for p in sweep.points]  # noqa: E731
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            r = runs()
            if r[0].get("state") == "done" and r[1].get("state") == "running" and r[1].get("cycles_done", 0) >= 1:
                break
            time.sleep(0.1)
        else:
            raise AssertionError(f"the sweep did not get going: {runs()}")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
    finally:
        if proc.poll() is None:
            proc.kill()
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["done", "cancelled", "cancelled"], [s.line() for s in st]
    assert "SIGINT" in st[1].reason
    before = dump_mtimes(sweep, sweep.points[:1])
    r = cli("submit", str(sweep.path), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "3 points: 3 done, 0 running, 0 pending, 0 failed, 0 cancelled"
    assert dump_mtimes(sweep, sweep.points[:1]) == before  # the finished point was not rerun
    assert "read_restart" in (sweep.rundir(sweep.points[1]) / "log.lammps").read_text()  # p0001 continued
    assert load_jobs(sweep)[-1]["tasks"] == [1, 2]


def test_failed_point_is_rerun_only_with_resubmit_failed(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 3, seconds=0.1)
    bad = sweep.points[1]
    deck = sweep.rundir(bad) / "in.lammps"
    deck.write_text("CORRUPT\n")
    runner = standin_runner(tmp_path)
    sub = submit(sweep, progress=False, runner=runner)
    assert sub.failed == 1
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["done", "failed", "done"]
    assert "Unknown command: CORRUPT" in st[1].reason and "Unknown command" in st[1].line()
    mtimes = {p.id: (sweep.rundir(p) / "result.txt").stat().st_mtime_ns for p in sweep.points if p is not bad}
    again = submit(sweep, progress=False, runner=runner)  # failed points stay failed without the flag
    assert again.points == [] and "--resubmit-failed" in again.notes[0]
    deck.write_text("# fixed\nrun 10\n")
    sub = submit(sweep, progress=False, runner=runner, resubmit_failed=True)
    assert [p.id for p in sub.points] == [bad.id] and sub.failed == 0
    assert [s.state for s in sweep_status(sweep)] == ["done"] * 3
    assert mtimes == {p.id: (sweep.rundir(p) / "result.txt").stat().st_mtime_ns for p in sweep.points if p is not bad}
    assert [_starts(sweep, p) for p in sweep.points] == [1, 2, 1]


def test_stale_running_state_without_a_process_counts_as_cancelled(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 1)
    p = sweep.points[0]
    (sweep.rundir(p) / "status.json").write_text(
        json.dumps({"state": "running", "reason": None, "host": os.uname().nodename, "pid": 1})
    )
    s = sweep_status(sweep)[0]
    assert s.state == "cancelled" and "stale" in s.reason
    assert [q.id for q in select_points([s], resubmit_failed=False)[0]] == [p.id]


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--scheduler", "condor"], ["--scheduler", "condor", "local"]),
        (["--np", "0"], ["--np"]),
        (["--max-parallel", "0"], ["--max-parallel"]),
        (["--time", "01:00:00"], ["--time", "slurm"]),
        (["--scheduler", "slurm", "--time", "1:2:3:4", "--dry-run"], ["--time"]),
        (["--then-analyze"], ["--then-analyze"]),
    ],
)
def test_bad_submit_flags_are_one_line_errors(tmp_path, args, needles):
    sweep = standin_sweep(tmp_path / "s", 2)
    r = cli("submit", str(sweep.path), *args)
    assert_one_line_error(r, *needles)
    assert r.returncode == 2
    assert load_jobs(sweep) == []


def test_status_and_submit_of_a_non_sweep_folder(tmp_path):
    for cmd in ("status", "submit"):
        r = cli(cmd, str(tmp_path))
        assert_one_line_error(r, "not a sweep folder")
    with pytest.raises(UserError):
        load_sweep(Path(tmp_path))


def test_status_cli_lines_and_summary(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 3, seconds=0.1)
    (sweep.rundir(sweep.points[2]) / "in.lammps").write_text("CORRUPT\n")
    submit(sweep, progress=False, runner=standin_runner(tmp_path), max_parallel=2)
    r = cli("status", str(sweep.path))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 4
    assert lines[0].split()[:2] == ["p0000", "done"] and "gamma_n=100" in lines[0]
    assert lines[2].split()[:2] == ["p0002", "failed"] and "CORRUPT" in lines[2]
    assert lines[3] == "3 points: 2 done, 0 running, 0 pending, 1 failed, 0 cancelled"
