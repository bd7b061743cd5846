"""A run folder's state as seen from outside the run: its ``status.json``, and whether its process still lives.

A run killed with ``kill -9`` (or on a crashed node) leaves ``state = running`` behind. The run holds an
``flock`` on ``RUNDIR/.run.lock`` while it goes (:func:`shakerdeck.rundir.status.is_locked`), and the kernel
drops it when the process dies: a running state on this host with nobody holding the lock is ``stale``.
"""

from __future__ import annotations

import socket
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shakerdeck.rundir.restarts import list_restarts
from shakerdeck.rundir.status import is_locked, read_status

STALE = "stale"
"""The state shown for a ``running`` status whose process is gone."""


def process_alive(rundir: Path, status: dict[str, Any]) -> bool | None:
    """Whether the process of a run whose ``status.json`` (``status``) says running still lives.

    ``True``: a process holds the run lock. ``False``: none does and the run was on this host (or its host is
    not recorded): it was killed or crashed. ``None``: cannot be told (the run is on another host, whose
    lock this host may not see, or the lock file cannot be opened).
    """
    try:
        if is_locked(rundir):
            return True
    except OSError:
        return None
    return False if status.get("host") in (None, socket.gethostname()) else None


def resume_hint(rundir: Path, state: str) -> str | None:
    """The command that carries a run on from ``state`` (``None`` for ``done`` and a live ``running``).

    A failed run with a restart file is resumed, not started over: a full disk or an unwritable folder loses
    no cycle done."""
    if state == "failed":
        if list_restarts(rundir):
            return f"fix the cause, then shakerdeck run {rundir} --resume (or --force to start over)"
        return f"fix the cause, then shakerdeck run {rundir} --force"
    return {
        "generated": f"shakerdeck run {rundir}",
        STALE: f"shakerdeck run {rundir} --resume",
        "cancelled": f"shakerdeck run {rundir} --resume",
    }.get(state)


@dataclass(frozen=True)
class RunState:
    """A run folder's state: ``status.json``'s, or :data:`STALE`; ``note`` says how that was told."""

    rundir: Path
    state: str
    status: dict[str, Any]
    note: str | None = None

    @property
    def hint(self) -> str | None:
        """What to run next (see :func:`resume_hint`)."""
        return resume_hint(self.rundir, self.state)


def run_state(rundir: str | Path) -> RunState:
    """The state of run folder ``rundir`` (a damaged ``status.json`` is a :class:`~shakerdeck.errors.UserError`)."""
    path = Path(rundir).resolve()
    status = read_status(path)
    state = str(status["state"])
    if state != "running":
        return RunState(path, state, status)
    alive = process_alive(path, status)
    if alive is False:
        return RunState(
            path,
            STALE,
            status,
            f"status.json says running for pid {status.get('pid', '?')}, but no "
            "process holds the run lock: it was killed or its node crashed",
        )
    if alive is None:
        return RunState(
            path,
            state,
            status,
            f"on host {status.get('host')}: cannot check from {socket.gethostname()} whether it still runs",
        )
    return RunState(path, state, status)
