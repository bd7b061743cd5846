"""SLURM job arrays against a real single-node SLURM (started once for this module by tools/slurm/)."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from helpers.batch_helpers import (
    BAD_LINE,
    REPO,
    assert_one_line_error,
    cli,
    corrupt_deck,
    dump_mtimes,
    standin_sweep,
    tiny_sweep,
)

from shakerdeck.campaigns.batch import select_points, submit, sweep_status
from shakerdeck.campaigns.batch.records import load_jobs, read_run_status
from shakerdeck.campaigns.batch.scheduler import default_runner

pytestmark = pytest.mark.slurm
SLURM_DIR = os.environ.get("SLURM_LOCAL_DIR", "/tmp/shakerdeck-slurm")


@pytest.fixture(scope="module")
def slurm() -> Iterator[None]:
    """A running single-node SLURM; stopped afterwards (by pid) if this fixture started it."""
    env = {**os.environ, "SLURM_LOCAL_DIR": SLURM_DIR}
    r = subprocess.run(
        [str(REPO / "tools/slurm/start-slurm.sh")], env=env, capture_output=True, text=True, timeout=300, check=False
    )
    if r.returncode != 0:  # a half-started SLURM must not outlive the failed fixture
        subprocess.run([str(REPO / "tools/slurm/stop-slurm.sh")], env=env, timeout=120, check=False)
    assert r.returncode == 0, r.stderr + r.stdout
    started_here = "already running" not in r.stdout
    yield
    if started_here:
        subprocess.run([str(REPO / "tools/slurm/stop-slurm.sh")], env=env, timeout=120, check=False)


def wait_for(pred: Callable[[], bool], timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        time.sleep(0.25)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def states(sweep) -> list[str]:
    return [s.state for s in sweep_status(sweep)]


def settled(sweep) -> bool:
    return not any(s.active for s in sweep_status(sweep))


def scontrol(job: str) -> dict[str, str]:
    out = subprocess.run(
        ["scontrol", "show", "job", "-o", job], capture_output=True, text=True, check=True
    ).stdout.splitlines()[0]
    return dict(kv.split("=", 1) for kv in out.split() if "=" in kv)


def run_state(sweep, p) -> str | None:
    return (read_run_status(sweep.rundir(p)) or {}).get("state")


def test_array_of_three_tiny_runs_completes_then_analysis(slurm, tmp_path):
    sweep = tiny_sweep(tmp_path / "s", {"gamma_n": [1e3, 3e3, 1e4]})
    sub = submit(sweep, scheduler="slurm", then_analyze=True)
    assert sub.job_id and [p.id for p in sub.points] == ["p0000", "p0001", "p0002"]
    dep = scontrol(sub.analyze_job_id)["Dependency"]
    assert dep.startswith(f"afterok:{sub.job_id}_*"), dep
    wait_for(lambda: states(sweep) == ["done"] * 3, 120, "3 points done")
    tasks = [f"{sub.job_id}_{t}" for t in range(3)]  # status.json says done just before the job ends
    wait_for(lambda: all(scontrol(t)["JobState"] == "COMPLETED" for t in tasks), 30, "the array to end")
    for t, p in enumerate(sweep.points):  # each point ran in its own array task, inside SLURM
        assert (sweep.rundir(p) / "dumps" / "dump.avg.bin").stat().st_size > 0
        log = (sweep.path / "batch" / "logs" / f"slurm-{sub.job_id}_{t}.out").read_text()
        assert f"array task {t} -> {sweep.rundir(p)}" in log
    r = cli("status", str(sweep.path))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert [ln.split()[:2] for ln in lines[:3]] == [[p.id, "done"] for p in sweep.points]
    assert lines[3] == "3 points: 3 done, 0 running, 0 pending, 0 failed, 0 cancelled"
    # the analysis job ran after the array (afterok) and analysed the sweep
    wait_for(lambda: scontrol(sub.analyze_job_id)["JobState"] not in ("PENDING", "RUNNING"), 120, "analysis")
    assert scontrol(sub.analyze_job_id)["JobState"] == "COMPLETED"
    assert (sweep.path / "analysis" / "fig3.png").is_file()
    # submitting again submits nothing
    assert submit(sweep, scheduler="slurm").points == []
    assert len(load_jobs(sweep)) == 1


def test_bad_deck_fails_then_resubmit_failed_reruns_only_it(slurm, tmp_path):
    sweep = tiny_sweep(tmp_path / "s", {"seed": [1, 2, 3]})
    bad = sweep.points[1]
    original = corrupt_deck(sweep.rundir(bad))
    sub = submit(sweep, scheduler="slurm", then_analyze=True)
    wait_for(lambda: settled(sweep), 120, "the array to finish")
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["done", "failed", "done"]
    assert f"Unknown command: {BAD_LINE}" in st[1].reason
    assert scontrol(f"{sub.job_id}_1")["JobState"] == "FAILED"
    # afterok can never be satisfied: kill_invalid_depend cancels the analysis job
    wait_for(lambda: scontrol(sub.analyze_job_id)["JobState"] != "PENDING", 30, "the analysis job to go")
    analyze = scontrol(sub.analyze_job_id)
    assert analyze["JobState"] == "CANCELLED" and analyze["Reason"] == "DependencyNeverSatisfied"
    good = [p for p in sweep.points if p is not bad]
    before = dump_mtimes(sweep, good)
    plain = submit(sweep, scheduler="slurm")
    assert plain.points == [] and "--resubmit-failed" in plain.notes[0]
    (sweep.rundir(bad) / "in.lammps").write_text(original)
    again = submit(sweep, scheduler="slurm", resubmit_failed=True)
    assert [p.id for p in again.points] == [bad.id]
    tasks = (sweep.path / load_jobs(sweep)[-1]["tasks_file"]).read_text()
    assert tasks == f"{sweep.rundir(bad)} --force\n"
    wait_for(lambda: states(sweep) == ["done"] * 3, 120, "the fixed point")
    assert before == dump_mtimes(sweep, good)  # the others' outputs untouched
    assert (sweep.rundir(bad) / "dumps" / "dump.avg.bin").stat().st_size > 0


def test_scancel_then_submit_completes_the_points(slurm, tmp_path):
    # long enough (400 averaged cycles of the tiny box) that no run can finish between the check below and the
    # scancel: with 50 a fast build finished a point in that window
    sweep = tiny_sweep(tmp_path / "s", {"seed": [1, 2, 3], "average_cycles": [400]})
    sub = submit(sweep, scheduler="slurm", max_parallel=2)

    def two_running_with_restarts() -> bool:
        runs = [read_run_status(sweep.rundir(p)) or {} for p in sweep.points]
        return [r.get("state") for r in runs] == ["running", "running", None] and all(
            r.get("cycles_done", 0) >= 1 for r in runs[:2]
        )

    wait_for(two_running_with_restarts, 90, "two runs past their first restart")
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["running", "running", "pending"]
    assert st[2].active and f"{sub.job_id}_2" in st[2].reason
    subprocess.run(["scancel", sub.job_id], check=True)
    wait_for(lambda: settled(sweep), 60, "the cancelled array to leave the queue")
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["cancelled"] * 3, [s.line() for s in st]
    assert "signal 15" in st[0].reason and "signal 15" in st[1].reason  # the runs got SIGTERM
    assert "before the run started" in st[2].reason and "CANCELLED" in st[2].reason
    later = submit(sweep, scheduler="slurm")
    assert [p.id for p in later.points] == [p.id for p in sweep.points]
    tasks = (sweep.path / load_jobs(sweep)[-1]["tasks_file"]).read_text().splitlines()
    # the two interrupted runs continue from their restarts; the one that never started starts (issue 15)
    assert tasks == [f"{sweep.rundir(p)} --resume" for p in sweep.points[:2]] + [str(sweep.rundir(sweep.points[2]))]
    wait_for(lambda: states(sweep) == ["done"] * 3, 180, "the resubmitted points")
    for p in sweep.points[:2]:  # continued from a restart file, not started over
        assert "read_restart" in (sweep.rundir(p) / "log.lammps").read_text()


def test_point_with_two_mpi_ranks_inside_its_allocation(slurm, tmp_path):
    sweep = tiny_sweep(tmp_path / "s", {"seed": [5]})
    sub = submit(sweep, scheduler="slurm", np=2)
    assert scontrol(f"{sub.job_id}_0")["NumTasks"] == "2"
    wait_for(lambda: states(sweep) == ["done"], 120, "the 2-rank point")
    run = read_run_status(sweep.rundir(sweep.points[0]))
    assert run["np"] == 2
    assert "with 2 MPI tasks" in (sweep.rundir(sweep.points[0]) / "log.lammps").read_text()


def test_dry_run_script_carries_resources_and_array_range(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 5)
    r = cli(
        "submit",
        str(sweep.path),
        "--scheduler",
        "slurm",
        "--dry-run",
        "--np",
        "2",
        "--max-parallel",
        "3",
        "--partition",
        "debug",
        "--time",
        "90",
        "--account",
        "proj42",
        "--then-analyze",
    )
    assert r.returncode == 0, r.stderr
    script = sweep.path / "batch" / "slurm-001.sh"
    text = script.read_text()
    directives = [ln for ln in text.splitlines() if ln.startswith("#SBATCH")]
    for d in (
        "--array=0-4%3",
        "--ntasks=2",
        "--partition=debug",
        "--time=01:30:00",
        "--account=proj42",
        f"--chdir={sweep.path}",
    ):
        assert f"#SBATCH {d}" in directives, (d, directives)
    runner = shlex.join(default_runner())
    assert f'exec {runner} run "$rundir" ${{flag:+"$flag"}} --no-progress --np 2' in text
    exe = Path(default_runner()[0])  # the venv's own shakerdeck: batch jobs do not inherit an activated venv
    assert exe.is_absolute() and exe.parent == Path(sys.executable).parent
    tasks = (sweep.path / "batch" / "slurm-001.tasks").read_text().splitlines()
    assert tasks == [str(sweep.rundir(p)) for p in sweep.points]
    out = r.stdout
    assert f"would run: sbatch --parsable {script}" in out
    assert "--dependency=afterok:ARRAY_JOB_ID" in out
    assert "analyze" in (sweep.path / "batch" / "slurm-001-analyze.sh").read_text()
    assert load_jobs(sweep) == []  # nothing was submitted
    subprocess.run(["bash", "-n", str(script)], check=True)


def test_missing_sbatch_is_one_line_error(tmp_path):
    sweep = standin_sweep(tmp_path / "s", 2)
    empty = tmp_path / "bin"
    empty.mkdir()
    r = cli("submit", str(sweep.path), "--scheduler", "slurm", env={**os.environ, "PATH": str(empty)})
    assert_one_line_error(r, "sbatch not found")
    assert load_jobs(sweep) == []


@pytest.mark.parametrize(
    "answer, active",
    [
        ("slurm_load_jobs error: Unable to contact slurm controller (connect failure)", True),
        ("slurm_load_jobs error: Invalid job id specified", False),
    ],
)
def test_controller_down_is_unknown_and_a_purged_job_is_gone(tmp_path, monkeypatch, answer, active):
    sweep = standin_sweep(tmp_path / "s", 2)
    (sweep.path / "batch").mkdir()
    (sweep.path / "batch" / "jobs.json").write_text(
        '{"submissions": [{"number": 1, "scheduler": "slurm", "job_id": "77", "tasks": [0, 1]}]}'
    )
    fake = tmp_path / "fakebin"
    fake.mkdir()
    for tool in ("squeue", "sacct", "scontrol"):
        (fake / tool).write_text(f"#!/bin/sh\necho '{answer}' >&2\nexit 1\n")
        (fake / tool).chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake}:{os.environ['PATH']}")
    st = sweep_status(sweep)
    assert [s.state for s in st] == ["pending", "pending"]
    assert all(s.active == active for s in st)
    assert ("does not answer" in st[0].reason) == active
    assert ("has no record" in st[0].reason) == (not active)
    todo, _ = select_points(st, resubmit_failed=False)
    assert len(todo) == (0 if active else 2)
