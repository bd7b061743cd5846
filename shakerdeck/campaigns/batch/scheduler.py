"""What every scheduler provides (:class:`Scheduler`), and the values that pass between it and the batch layer.

A scheduler submits a list of points as one submission (an array: task ``i`` runs point ``points[i]``),
answers the state of each task of a recorded submission, names the log of a task, and says what became of
points whose task it no longer lists. The schedulers themselves (local, slurm, pbs) are registered in
:data:`shakerdeck.campaigns.batch.table.SCHEDULERS`.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from shakerdeck.campaigns.plan import Point, SweepRecord


@dataclass(frozen=True)
class TaskState:
    """What a scheduler says about one array task: queued|running|completed|failed|cancelled|unknown."""

    kind: str
    job: str
    raw: str
    detail: str = ""

    @property
    def active(self) -> bool:
        """Queued or running — or unknown (the scheduler cannot be asked): never submitted twice."""
        return self.kind in ("queued", "running", "unknown")


@dataclass(frozen=True)
class SubmitOptions:
    """The ``shakerdeck submit`` options a scheduler sees (``np``: MPI ranks per point)."""

    np: int = 1
    max_parallel: int | None = None
    partition: str | None = None
    time_limit: str | None = None
    account: str | None = None
    then_analyze: bool = False
    dry_run: bool = False
    progress: bool = True
    runner: Sequence[str] | None = None


@dataclass
class Submission:
    """What ``submit`` did (or, with ``dry_run``, would do).

    ``ran``: the points were run to their end by this call (local), not only queued; ``failed`` counts the
    points that did not end ``done`` then. ``record`` is the ``jobs.json`` entry, where one was written.
    """

    scheduler: str
    points: list[Point]
    commands: list[list[str]]
    scripts: list[Path]
    job_id: str | None = None
    analyze_job_id: str | None = None
    dry_run: bool = False
    notes: tuple[str, ...] = ()
    failed: int = 0
    ran: bool = False
    record: dict[str, Any] | None = field(default=None, repr=False)


def default_runner() -> list[str]:
    """Command that starts this installation's ``shakerdeck`` by absolute path (batch jobs have no venv)."""
    exe = Path(sys.executable).parent / "shakerdeck"
    if exe.is_file() and os.access(exe, os.X_OK):
        return [str(exe)]
    return [sys.executable, "-m", "shakerdeck"]


def point_command(base: Sequence[str], rundir: Path, np: int, flag: str | None) -> list[str]:
    """``shakerdeck run RUNDIR [FLAG] --no-progress [--np N]`` (the sweep shows progress, not each run)."""
    return [
        *base,
        "run",
        str(rundir),
        *([flag] if flag else []),
        "--no-progress",
        *(["--np", str(np)] if np > 1 else []),
    ]


def run_tool(cmd: list[str], timeout: float = 30.0) -> subprocess.CompletedProcess[str] | None:
    """Run a scheduler command line; ``None`` if it cannot be started or hangs past ``timeout`` (s)."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None


class Scheduler:
    """One way of running a sweep's points; subclasses fill in the hooks.

    ``query_tool``: the command :meth:`task_states` needs on ``PATH`` (``None``: none); ``unreachable``:
    why task states are unknown when :meth:`task_states` returns ``None``.
    """

    name: ClassVar[str]
    query_tool: ClassVar[str | None] = None
    unreachable: ClassVar[str] = "the scheduler does not answer"

    def check_options(self, opts: SubmitOptions) -> None:
        """Refuse options this scheduler cannot honour (:class:`~shakerdeck.errors.UserError`)."""

    def enqueue(
        self, sweep: SweepRecord, points: Sequence[Point], opts: SubmitOptions, flags: dict[int, str | None]
    ) -> Submission:
        """Submit ``points`` (called with the sweep lock held); ``flags``: point index → ``run`` flag."""
        raise NotImplementedError

    def execute(
        self, sweep: SweepRecord, sub: Submission, opts: SubmitOptions, flags: dict[int, str | None]
    ) -> Submission:
        """Work left after the sweep lock is released (a scheduler that only queues has none)."""
        return sub

    def task_states(self, sub: dict[str, Any]) -> dict[int, TaskState] | None:
        """Array task index → state for the recorded submission ``sub``; ``None``: cannot be asked."""
        raise NotImplementedError

    def log_name(self, sub: dict[str, Any], task: int) -> str:
        """File name (in ``batch/logs``) of the log of array task ``task`` of ``sub``."""
        return f"{self.name}-{int(sub['number']):03d}-{task}.out"

    def orphan(self, sub: dict[str, Any], started: bool) -> tuple[str, str] | None:
        """State and reason of a point of ``sub`` whose task the scheduler no longer lists.

        ``started``: the point's ``status.json`` says running. ``None``: no verdict (believe the run folder).
        """
        return None

    def ask(self, sub: dict[str, Any]) -> dict[int, TaskState]:
        """:meth:`task_states`, with every task ``unknown`` (and why) where the scheduler cannot be asked."""
        if self.query_tool and shutil.which(self.query_tool) is None:
            got, why = None, f"{self.query_tool} not found on this machine"
        else:
            got, why = self.task_states(sub), self.unreachable
        if got is None:
            unknown = TaskState("unknown", str(sub["job_id"]), "UNKNOWN", why)
            return dict.fromkeys(range(len(sub["tasks"])), unknown)
        return got
