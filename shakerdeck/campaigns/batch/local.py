"""The local scheduler: ``shakerdeck run RUNDIR`` processes, at most K at a time, started by ``submit`` itself.

A local submission is recorded with the submitting process (``pid``, its start time ``pid_start`` from
``/proc``, ``host``) and the array tasks it has ``finished``; it is active while that process lives. Its
points die with it (SIGTERM when ``submit`` dies, even by ``kill -9``: they end ``cancelled`` and are resumed
by the next submit), and a point of the sweep that some other process is running (its run lock is held)
counts against ``--max-parallel``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.batch.records import batch_dir, next_number, read_run_status, record, sweep_lock
from shakerdeck.campaigns.batch.scheduler import (
    Scheduler,
    Submission,
    SubmitOptions,
    TaskState,
    default_runner,
    point_command,
)
from shakerdeck.campaigns.plan import Point, SweepRecord
from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso
from shakerdeck.run.external import die_with_parent
from shakerdeck.rundir.status import is_locked

STOP_GRACE = 30.0  # s between SIGINT and SIGKILL for the running points of an interrupted sweep


def available_cores() -> int:
    """CPU cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - non-Linux
        return os.cpu_count() or 1


def _pid_start(pid: int) -> str | None:
    """Start time of process ``pid`` (clock ticks since boot, from ``/proc``); ``None`` if gone or a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat.rsplit(")", 1)[1].split()
    return None if fields[0] == "Z" else fields[19]


def local_task_states(sub: dict[str, Any]) -> dict[int, TaskState]:
    """A local submission is active while its ``submit`` process lives; its unfinished tasks are then queued."""
    alive = sub.get("host") == socket.gethostname() and _pid_start(int(sub["pid"])) == sub.get("pid_start")
    if not alive:
        return {}
    job = f"local pid {sub['pid']}"
    finished = set(sub.get("finished", []))
    return {i: TaskState("queued", job, "LOCAL") for i in range(len(sub["tasks"])) if i not in finished}


def record_local(
    sweep: SweepRecord, points: Sequence[Point], *, np: int = 1, max_parallel: int | None = None
) -> dict[str, Any]:
    """Record a local submission of ``points`` by this process (call with :func:`sweep_lock` held)."""
    k = max_parallel or max(1, available_cores() // np)
    number = next_number(sweep)
    entry = {
        "number": number,
        "scheduler": "local",
        "job_id": f"local-{number:03d}",
        "pid": os.getpid(),
        "pid_start": _pid_start(os.getpid()),
        "host": socket.gethostname(),
        "tasks": [p.index for p in points],
        "finished": [],
        "submitted": now_iso(),
        "np": np,
        "max_parallel": k,
    }
    record(sweep, entry)
    return entry


def _point_child() -> None:
    """In a point's process before it starts: SIGINT back at its default (a backgrounded submit ignores it, and
    an ignored signal survives exec: the point would then ignore the SIGINT that stops it and wait for the
    SIGKILL 30 s later), and SIGTERM when submit dies."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    die_with_parent()


def run_local(
    sweep: SweepRecord,
    points: Sequence[Point],
    *,
    np: int = 1,
    max_parallel: int | None = None,
    progress: bool = True,
    runner: Sequence[str] | None = None,
    entry: dict[str, Any] | None = None,
    flags: dict[int, str | None] | None = None,
) -> Submission:
    """Run ``points`` as ``shakerdeck run RUNDIR`` processes, at most ``max_parallel`` at a time.

    ``max_parallel`` defaults to cores // np. One progress bar for the sweep. On interruption (Ctrl-C or
    SIGTERM) the running points get SIGINT (SIGKILL after 30 s) and :class:`KeyboardInterrupt` propagates;
    a later submit resumes, skipping the points that are done.
    """
    from tqdm.auto import tqdm

    if entry is None:
        with sweep_lock(sweep):
            entry = record_local(sweep, points, np=np, max_parallel=max_parallel)
    k = int(entry["max_parallel"])
    number = int(entry["number"])
    base = list(runner) if runner else default_runner()
    logs = batch_dir(sweep) / "logs"
    sub = Submission("local", list(points), [], [], job_id=entry["job_id"], ran=True, record=entry)
    queue = list(enumerate(points))
    running: dict[int, tuple[subprocess.Popen[bytes], Point, Any]] = {}
    failed: list[str] = []

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGTERM, on_term) if main else None
    bar = tqdm(total=len(points), desc="sweep", unit="point", disable=not progress)
    try:
        while queue or running:
            while queue and len(running) + _running_elsewhere(sweep, running_points(running)) < k:
                t, p = queue.pop(0)
                cmd = point_command(base, sweep.rundir(p), np, (flags or {}).get(p.index))
                sub.commands.append(cmd)
                log = open(logs / f"local-{number:03d}-{t}.out", "wb")  # noqa: SIM115 (closed when the point ends)
                proc = subprocess.Popen(
                    cmd,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    stdin=subprocess.DEVNULL,
                    cwd=sweep.path,
                    start_new_session=True,
                    preexec_fn=_point_child,
                )
                running[t] = (proc, p, log)
            time.sleep(0.1)
            for t in list(running):
                proc, p, log = running[t]
                if proc.poll() is None:
                    continue
                log.close()
                del running[t]
                state = (read_run_status(sweep.rundir(p)) or {}).get("state")
                if proc.returncode != 0 or state != "done":
                    failed.append(p.id)
                entry["finished"].append(t)
                with sweep_lock(sweep):
                    record(sweep, entry)
                bar.update(1)
                bar.set_postfix(failed=len(failed), running=len(running), refresh=False)
    except KeyboardInterrupt:
        _stop_children([r[0] for r in running.values()])
        raise
    finally:
        for proc, _p, log in running.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            log.close()
        bar.close()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    sub.failed = len(failed)
    return sub


def running_points(running: dict[int, tuple[subprocess.Popen[bytes], Point, Any]]) -> set[int]:
    """Indices of the points this submission runs now."""
    return {p.index for _proc, p, _log in running.values()}


def _running_elsewhere(sweep: SweepRecord, mine: set[int]) -> int:
    """Points of ``sweep`` that another process runs now (their run lock is held)."""
    busy = 0
    for p in sweep.points:
        if p.index not in mine:
            with contextlib.suppress(OSError):
                busy += is_locked(sweep.rundir(p))
    return busy


def _stop_children(procs: Sequence[subprocess.Popen[bytes]], grace: float = STOP_GRACE) -> None:
    """SIGINT to each process group, SIGKILL to those still alive after ``grace`` seconds."""
    for proc in procs:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGINT)
    end = time.monotonic() + grace
    for proc in procs:
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=max(0.0, end - time.monotonic()))
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


class Local(Scheduler):
    """Points run on this machine by the ``submit`` process (``--max-parallel`` at a time, default cores/np)."""

    name = "local"

    def check_options(self, opts: SubmitOptions) -> None:
        if opts.partition or opts.time_limit or opts.account:
            raise UserError("--partition, --time and --account are for --scheduler slurm or pbs")
        if opts.then_analyze:
            raise UserError(
                "--then-analyze is for --scheduler slurm or pbs; run shakerdeck analyze SWEEPDIR after the local run"
            )

    def enqueue(
        self, sweep: SweepRecord, points: Sequence[Point], opts: SubmitOptions, flags: dict[int, str | None]
    ) -> Submission:
        """Record the submission (a second submit meanwhile sees these points queued and skips them)."""
        if opts.dry_run:
            base = list(opts.runner) if opts.runner else default_runner()
            cmds = [point_command(base, sweep.rundir(p), opts.np, flags[p.index]) for p in points]
            return Submission(self.name, list(points), cmds, [], dry_run=True)
        entry = record_local(sweep, points, np=opts.np, max_parallel=opts.max_parallel)
        return Submission(self.name, list(points), [], [], job_id=entry["job_id"], record=entry)

    def execute(
        self, sweep: SweepRecord, sub: Submission, opts: SubmitOptions, flags: dict[int, str | None]
    ) -> Submission:
        """Run the recorded points to their end (see :func:`run_local`)."""
        if sub.dry_run:
            return sub
        return run_local(
            sweep, sub.points, np=opts.np, progress=opts.progress, runner=opts.runner, entry=sub.record, flags=flags
        )

    def task_states(self, sub: dict[str, Any]) -> dict[int, TaskState] | None:
        return local_task_states(sub)

    def orphan(self, sub: dict[str, Any], started: bool) -> tuple[str, str] | None:
        if not started:
            return "cancelled", f"local run (pid {sub['pid']}) ended before this point"
        if not local_task_states(sub):
            return "cancelled", f"local runner pid {sub['pid']} ended before the run"
        return None
