"""The state of every sweep point, from its run folder and its latest submission, and the summary line.

``done`` from the run folder always wins; a job that is queued or running in the scheduler makes the point
``pending`` / ``running``; otherwise the run folder's ``failed`` / ``cancelled`` (with its reason) or, where the
engine never got to write one, what the scheduler reports about the job that ended. A ``running`` run folder
whose process is gone (see :mod:`shakerdeck.rundir.liveness`) is ``cancelled`` (stale), so that ``submit``
resumes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.batch.records import load_jobs, log_tail, logs_dir, read_run_status
from shakerdeck.campaigns.batch.scheduler import TaskState
from shakerdeck.campaigns.batch.table import SCHEDULERS
from shakerdeck.campaigns.plan import Point, SweepRecord
from shakerdeck.rundir.liveness import process_alive

STATES = ("pending", "running", "done", "failed", "cancelled")
MISSING_RUNDIR = "run folder missing: rerun shakerdeck sweep with the same arguments"
STALE_REASON = "the run's process is gone (stale running state)"


@dataclass(frozen=True)
class PointStatus:
    """A point's state (one of :data:`STATES`), why, and the job that holds it; ``active``: queued/running."""

    point: Point
    state: str
    reason: str | None = None
    job: str | None = None
    active: bool = False

    def line(self) -> str:
        text = f"{self.point.id}  {self.state:<9}  {self.point.label()}"
        return f"{text}  ({self.reason})" if self.reason else text


def task_log(sweep: SweepRecord, sub: dict[str, Any], task: int) -> Path:
    """Log file of array task ``task`` of submission ``sub``."""
    return logs_dir(sweep) / SCHEDULERS[sub["scheduler"]].log_name(sub, task)


def _detail(ts: TaskState) -> str:
    return ts.detail if ts.detail and ts.detail != "None" else ""


def _job_message(sweep: SweepRecord, sub: dict[str, Any], task: int, ts: TaskState) -> str:
    """``job J STATE (detail); log batch/logs/…: last line``."""
    msg = f"job {ts.job} {ts.raw}" + (f" ({_detail(ts)})" if _detail(ts) else "")
    log = task_log(sweep, sub, task)
    tail = log_tail(log)
    return f"{msg}; log {log.relative_to(sweep.path)}: {tail}" if tail else msg


def _combine(
    sweep: SweepRecord,
    point: Point,
    run: dict[str, Any] | None,
    sub: dict[str, Any] | None,
    task: int | None,
    ts: TaskState | None,
) -> PointStatus:
    state = str(run.get("state")) if run else None
    if state == "done":
        return PointStatus(point, "done", job=ts.job if ts else None)
    if ts is not None and ts.kind == "unknown":
        return PointStatus(
            point,
            "pending" if state != "running" else "running",
            f"submitted as job {ts.job}; its state is unknown ({ts.detail})",
            ts.job,
            True,
        )
    if ts is not None and ts.active:
        if state == "running" or ts.kind == "running":
            return PointStatus(point, "running", f"job {ts.job}", ts.job, True)
        detail = f", {_detail(ts)}" if _detail(ts) else ""
        return PointStatus(point, "pending", f"queued as job {ts.job}{detail}", ts.job, True)
    if state in ("failed", "cancelled"):
        reason = run.get("reason") if run else None
        return PointStatus(point, state, str(reason or "no reason recorded"), ts.job if ts else None)
    if not sweep.is_generated(point):
        return PointStatus(point, "pending", MISSING_RUNDIR)
    if ts is None:  # the scheduler lists no task for this point (or it was never submitted)
        if state == "running" and run is not None:
            alive = process_alive(sweep.rundir(point), run)
            if alive:
                return PointStatus(point, "running", "per its status.json")
            if alive is False:
                return PointStatus(point, "cancelled", STALE_REASON)
        if sub is None:
            return PointStatus(
                point,
                "running" if state == "running" else "pending",
                "per its status.json" if state == "running" else "not submitted",
            )
        verdict = SCHEDULERS[sub["scheduler"]].orphan(sub, started=state == "running")
        if verdict is not None:
            return PointStatus(point, *verdict)
        return PointStatus(point, "running", "per its status.json")
    assert sub is not None and task is not None  # a task state comes from a submission
    job_msg = _job_message(sweep, sub, task, ts)
    if ts.kind == "cancelled":
        how = "" if state == "running" else "; cancelled before the run started"
        return PointStatus(point, "cancelled", job_msg + how, ts.job)
    if state == "running":
        return PointStatus(point, "failed", f"{job_msg}; the run stopped without a final state", ts.job)
    if ts.kind == "completed":
        return PointStatus(point, "failed", f"{job_msg}; the job ended without running the point", ts.job)
    return PointStatus(point, "failed", job_msg, ts.job)


def sweep_status(sweep: SweepRecord) -> list[PointStatus]:
    """State of every point (queries the scheduler of each point's latest submission)."""
    latest: dict[int, tuple[dict[str, Any], int]] = {}
    for job in load_jobs(sweep):
        for t, idx in enumerate(job["tasks"]):
            latest[int(idx)] = (job, t)
    cache: dict[int, dict[int, TaskState]] = {}
    out = []
    for p in sweep.points:
        run = read_run_status(sweep.rundir(p))
        entry = latest.get(p.index)
        sub, task = (None, None) if entry is None else entry
        ts = None
        if entry is not None and not (run and run.get("state") == "done"):
            n = int(entry[0]["number"])
            if n not in cache:
                cache[n] = SCHEDULERS[entry[0]["scheduler"]].ask(entry[0])
            ts = cache[n].get(entry[1])
        out.append(_combine(sweep, p, run, sub, task, ts))
    return out


def summary_line(statuses: Sequence[PointStatus]) -> str:
    """``N points: a done, b running, c pending, d failed, e cancelled``."""
    counts = {s: sum(1 for st in statuses if st.state == s) for s in STATES}
    order = ("done", "running", "pending", "failed", "cancelled")
    return f"{len(statuses)} points: " + ", ".join(f"{counts[s]} {s}" for s in order)


def run_flag(status: PointStatus, run: dict[str, Any] | None = None) -> str | None:
    """The ``shakerdeck run`` flag for rerunning a point: cancelled → ``--resume``, failed → ``--force``.

    ``run``: the point's ``status.json``; a cancelled point whose run never started (no status, or
    ``generated``: its submission ended before it) gets no flag, a plain start."""
    if status.state == "cancelled" and (run or {}).get("state", "generated") == "generated":
        return None
    return {"cancelled": "--resume", "failed": "--force"}.get(status.state)
