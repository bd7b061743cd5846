"""``RUNDIR/status.json``: the state of a run, written atomically, plus the lock held while a run is going.

States: ``generated`` → ``running`` → ``done`` | ``failed`` | ``cancelled``. A process killed with ``kill -9``
leaves ``running`` behind; :func:`is_locked` tells such a stale state from a run that is really going.
"""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso, write_json_atomic
from shakerdeck.lockfile import LOCK_FILE, is_locked, run_lock

__all__ = ["LOCK_FILE", "STATES", "STATUS_FILE", "is_locked", "read_status", "run_lock", "write_status"]

STATES = ("generated", "running", "done", "failed", "cancelled")
STATUS_FILE = "status.json"


def read_status(rundir: str | Path) -> dict[str, Any]:
    """Contents of ``status.json``; a run directory without one counts as ``generated``."""
    path = Path(rundir) / STATUS_FILE
    if not path.is_file():
        return {"state": "generated", "reason": None, "updated": None, "cycles_done": 0, "engine": None}
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise UserError(
            f"{path} is unreadable ({exc}); the run's state is lost with it: delete it, then "
            f"`shakerdeck run {path.parent} --resume` continues from the newest restart (keeping the "
            "dumps) and `--force` starts over, deleting the dumps, final.dump and restarts"
        ) from exc
    if data.get("state") not in STATES:
        raise UserError(f"{path}: unknown state {data.get('state')!r}; expected one of {', '.join(STATES)}")
    return data


def write_status(
    rundir: str | Path, state: str, *, engine: str | None, reason: str | None = None, cycles_done: int = 0, **extra: Any
) -> dict[str, Any]:
    """Write ``status.json`` atomically; returns what was written.

    Extra keys (``step``, ``total_steps``, ``lost_atoms``, ``escaped_grains``, ``np``, ...) are kept as given.
    """
    if state not in STATES:
        raise ValueError(f"unknown run state {state!r}")
    data: dict[str, Any] = {
        "state": state,
        "reason": reason,
        "updated": now_iso(),
        "cycles_done": int(cycles_done),
        "engine": engine,
        "host": socket.gethostname(),
        "pid": os.getpid(),
    }
    data.update(extra)
    path = Path(rundir) / STATUS_FILE
    try:
        # progress updates need not survive a power cut; the final states do
        write_json_atomic(path, data, durable=state != "running")
    except OSError:
        if state == "running" or not path.is_file():
            raise
        # a full disk has no room for a new file, but the old one's blocks still hold a final state
        text = json.dumps(data, indent=2) + "\n"
        with open(path, "r+") as fh:
            fh.write(text)
            fh.truncate()
            fh.flush()
            os.fsync(fh.fileno())
    return data
