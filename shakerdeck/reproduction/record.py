"""``DIR/reproduction.json``: what a reproduction folder holds (mode, spec, seeds), and its sessions.

A reproduction folder belongs to one mode and one spec: a rerun with the other mode, another spec or another
``--seeds`` is refused with a one-line error, so that quick points never mix into a full report. Every
``shakerdeck reproduce`` call on the folder appends a session (start, end, wall and CPU seconds of the runs it
started locally, the scheduler, what it did).
"""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path
from typing import Any

from shakerdeck import __version__
from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso, write_json_atomic

RECORD_FILE = "reproduction.json"


def read_record(outdir: Path) -> dict[str, Any] | None:
    """``DIR/reproduction.json`` (``None`` if there is none; a damaged one is a :class:`UserError`)."""
    path = outdir / RECORD_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise UserError(f"{path} is unreadable ({exc}): restore it or choose another -o folder") from None
    if not isinstance(data, dict) or data.get("mode") not in ("quick", "full"):
        raise UserError(f"{path} names no reproduction mode: restore it or choose another -o folder")
    return data


def check_mode(old: dict[str, Any], mode: str, outdir: Path) -> None:
    """Refuse to continue ``old`` (a record) in another mode."""
    if old["mode"] != mode:
        raise UserError(
            f"{outdir} holds a --{old['mode']} reproduction: rerun with --{old['mode']}, or give "
            f"--{mode} another -o folder (quick and full points never mix)"
        )


def check_compatible(
    old: dict[str, Any], mode: str, spec_hash: str, seeds: int, outdir: Path, spec_source: str
) -> None:
    """Refuse to continue ``old`` (a record) with another mode, spec or number of seeds."""
    check_mode(old, mode, outdir)
    if old.get("spec_hash") != spec_hash:
        if old.get("spec_source") == spec_source:
            raise UserError(
                f"{spec_source} resolves to another spec than when {outdir} was made (the file or "
                "shakerdeck's spec defaults changed): choose another -o folder, or report on what is "
                "there with --report-only"
            )
        raise UserError(
            f"{outdir} is a reproduction of another spec ({old.get('spec_source', '?')}): rerun with "
            "that --spec or choose another -o folder"
        )
    if int(old.get("seeds", seeds)) != seeds:
        raise UserError(
            f"{outdir} was run with --seeds {old['seeds']}: rerun with --seeds {old['seeds']} or "
            "choose another -o folder"
        )


def new_record(mode: str, spec_source: str, spec_hash: str, seeds: int, reductions: dict[str, Any]) -> dict[str, Any]:
    """A fresh record (written by :func:`write_record`)."""
    return {
        "mode": mode,
        "spec_source": spec_source,
        "spec_hash": spec_hash,
        "seeds": seeds,
        "reductions": reductions,
        "created": now_iso(),
        "shakerdeck_version": __version__,
        "sessions": [],
        "report_jobs": [],
    }


def write_record(outdir: Path, record: dict[str, Any]) -> None:
    """Write ``DIR/reproduction.json`` atomically."""
    outdir.mkdir(parents=True, exist_ok=True)
    write_json_atomic(outdir / RECORD_FILE, record)


def session_entry(
    started: str, wall_s: float, cpu_s: float, scheduler: str, np: int, outcome: str, **extra: Any
) -> dict[str, Any]:
    """One session of the record: when, how long (s), the CPU seconds of its local child runs, how it ended."""
    return {
        "started": started,
        "ended": now_iso(),
        "wall_s": round(wall_s, 3),
        "cpu_s": round(cpu_s, 3),
        "scheduler": scheduler,
        "np": np,
        "outcome": outcome,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        **extra,
    }
