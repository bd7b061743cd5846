"""``RUNDIR/status.json``: the state of a run, written atomically, plus the lock held while a run is going.

States: ``generated`` → ``running`` → ``done`` | ``failed`` | ``cancelled``. A process killed with ``kill -9``
leaves ``running`` behind; :func:`is_locked` tells such a stale state from a run that is really going.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.lockfile import LOCK_FILE, is_locked, run_lock

__all__ = ["LOCK_FILE", "STATES", "STATUS_FILE", "is_locked", "now_iso", "read_status", "run_lock",
           "write_json_atomic", "write_status", "write_text_atomic"]

STATES = ("generated", "running", "done", "failed", "cancelled")
STATUS_FILE = "status.json"


def now_iso() -> str:
    """Current UTC time, ISO-8601 with seconds."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def write_text_atomic(path: Path, text: str, *, durable: bool = True) -> None:
    """Write ``text`` to ``path`` through a temporary sibling and ``os.replace`` (``fsync`` if durable).

    A failed write (a full disk, say) leaves ``path`` as it was and no temporary file behind."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_json_atomic(path: Path, data: dict[str, Any], *, durable: bool = True,
                      default: Callable[[Any], Any] | None = None) -> None:
    """Write ``data`` as JSON (indent 2, a final newline) to ``path`` atomically (:func:`write_text_atomic`).

    ``default`` converts objects JSON cannot hold (as in :func:`json.dump`)."""
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=False, default=default) + "\n", durable=durable)


def read_status(rundir: str | Path) -> dict[str, Any]:
    """Contents of ``status.json``; a run directory without one counts as ``generated``."""
    path = Path(rundir) / STATUS_FILE
    if not path.is_file():
        return {"state": "generated", "reason": None, "updated": None, "cycles_done": 0, "engine": None}
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise UserError(f"{path} is unreadable ({exc}); the run's state is lost with it: delete it, then "
                        f"`shakerdeck run {path.parent} --resume` continues from the newest restart (keeping the "
                        "dumps) and `--force` starts over, deleting the dumps, final.dump and restarts") from exc
    if data.get("state") not in STATES:
        raise UserError(f"{path}: unknown state {data.get('state')!r}; expected one of {', '.join(STATES)}")
    return data


def write_status(rundir: str | Path, state: str, *, engine: str | None, reason: str | None = None,
                 cycles_done: int = 0, **extra: Any) -> dict[str, Any]:
    """Write ``status.json`` atomically; returns what was written.

    Extra keys (``step``, ``total_steps``, ``lost_atoms``, ``escaped_grains``, ``np``, ...) are kept as given.
    """
    if state not in STATES:
        raise ValueError(f"unknown run state {state!r}")
    data: dict[str, Any] = {"state": state, "reason": reason, "updated": now_iso(),
                            "cycles_done": int(cycles_done), "engine": engine,
                            "host": socket.gethostname(), "pid": os.getpid()}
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
