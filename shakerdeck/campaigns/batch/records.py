"""The sweep's batch records in ``SWEEPDIR/batch/``: ``jobs.json``, its lock, the job logs, run status files.

``jobs.json`` holds every submission, oldest first: ``number`` (1, 2, …), ``scheduler``, ``job_id``, ``tasks``
(point indices in array-task order) and what each scheduler adds (local: ``pid``, ``pid_start``, ``host``,
``finished``; arrays: ``script``, ``tasks_file``, ``analyze_job_id``).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.plan import SweepRecord
from shakerdeck.errors import UserError
from shakerdeck.fileio import write_json_atomic

BATCH_DIR = "batch"
JOBS_FILE = "jobs.json"
LOGS_DIR = "logs"


def batch_dir(sweep: SweepRecord) -> Path:
    """``SWEEPDIR/batch`` (created, with its ``logs`` folder)."""
    d = sweep.path / BATCH_DIR
    (d / LOGS_DIR).mkdir(parents=True, exist_ok=True)
    return d


def logs_dir(sweep: SweepRecord) -> Path:
    """``SWEEPDIR/batch/logs`` (not created)."""
    return sweep.path / BATCH_DIR / LOGS_DIR


@contextlib.contextmanager
def sweep_lock(sweep: SweepRecord) -> Iterator[None]:
    """Exclusive lock of the sweep's batch records (two ``submit`` calls never pick the same points)."""
    with open(batch_dir(sweep) / ".lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def load_jobs(sweep: SweepRecord) -> list[dict[str, Any]]:
    """The recorded submissions, oldest first."""
    f = sweep.path / BATCH_DIR / JOBS_FILE
    if not f.is_file():
        return []
    try:
        return list(json.loads(f.read_text())["submissions"])
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{f} is damaged ({exc}): remove it only if no job of this sweep is queued") from None


def record(sweep: SweepRecord, entry: dict[str, Any]) -> None:
    """Add submission ``entry`` to ``jobs.json``, or replace the one of the same number (hold :func:`sweep_lock`)."""
    subs = [s for s in load_jobs(sweep) if s["number"] != entry["number"]] + [entry]
    write_json_atomic(batch_dir(sweep) / JOBS_FILE, {"submissions": subs})


def next_number(sweep: SweepRecord) -> int:
    """Number of the next submission (1 for the first)."""
    return max((int(s["number"]) for s in load_jobs(sweep)), default=0) + 1


def read_run_status(rundir: Path) -> dict[str, Any] | None:
    """A run folder's ``status.json``, or ``None`` if there is none (or it cannot be read)."""
    try:
        data = json.loads((rundir / "status.json").read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def log_tail(path: Path, lines: int = 1) -> str:
    """The last ``lines`` non-empty lines of a log, joined by `` | `` (empty if unreadable)."""
    try:
        text = path.read_text(errors="replace").strip().splitlines()
    except OSError:
        return ""
    return " | ".join(t.strip() for t in text[-lines:] if t.strip())
