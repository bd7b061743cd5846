"""``RUNDIR/restart/``: restart files written at chunk boundaries, each with a JSON side file saying where in
the deck it belongs (run index, steps of that run done, the deck's sha256) and what the file held when it was
written (``size`` in bytes, ``sha256``); the last two are kept.

A restart is verified against its side file before an engine reads it (:func:`damage`): LAMMPS's
``read_restart`` may hang, not fail, on a corrupted file.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.errors import UserError
from shakerdeck.fileio import write_json_atomic

RESTART_DIR = "restart"


@dataclass(frozen=True)
class RestartPoint:
    """A valid restart: the file and where in the deck it was written."""

    file: Path
    step: int
    run_index: int
    offset: int  # steps of run ``run_index`` done
    atoms_initial: int | None
    deck_sha256: str
    size: int | None = None  # bytes when written (None: side file of an older shakerdeck)
    sha256: str | None = None


def file_sha256(path: Path) -> str:
    """sha256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def damage(point: RestartPoint) -> str | None:
    """What is wrong with a restart file (truncated, changed, unreadable), or None if it is as written."""
    try:
        size = point.file.stat().st_size
        if point.size is not None and size != point.size:
            return f"{size} bytes, {point.size} when written (truncated or overwritten)"
        if point.sha256 is not None and file_sha256(point.file) != point.sha256:
            return "its checksum differs from the one recorded when it was written (corrupted)"
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    return None


def _sidecar(restart: Path) -> Path:
    return restart.with_name(restart.name + ".json")


def list_restarts(rundir: Path) -> list[RestartPoint]:
    """Valid restarts of ``rundir`` (file and side file present), oldest first by deck position."""
    out = []
    for side in (rundir / RESTART_DIR).glob("restart.*.json"):
        try:
            info = json.loads(side.read_text())
            point = RestartPoint(
                rundir / RESTART_DIR / info["file"],
                int(info["step"]),
                int(info["run_index"]),
                int(info["offset"]),
                info.get("atoms_initial"),
                str(info["deck_sha256"]),
                None if info.get("size") is None else int(info["size"]),
                info.get("sha256"),
            )
        except (OSError, json.JSONDecodeError, KeyError, ValueError, TypeError):
            continue
        if point.file.is_file() and point.file.stat().st_size > 0:
            out.append(point)
    return sorted(out, key=lambda p: (p.run_index, p.offset))


def newest_intact(rundir: Path) -> RestartPoint | None:
    """The newest restart of ``rundir`` that is as it was written (``None`` if there are none at all).

    Each damaged newer one is skipped with a warning naming it.

    Raises
    ------
    UserError
        Every restart is damaged.
    """
    points = list_restarts(rundir)
    damaged: list[str] = []
    for point in reversed(points):
        problem = damage(point)
        if problem is None:
            for note in damaged:
                warnings.warn(f"{note}; skipped: resuming from the older {RESTART_DIR}/{point.file.name}", stacklevel=2)
            return point
        damaged.append(f"{RESTART_DIR}/{point.file.name} is damaged ({problem})")
    if damaged:
        raise UserError(
            f"{rundir}: no intact restart file to resume from ({'; '.join(damaged)}); start over "
            f"with `shakerdeck run {rundir} --force`"
        )
    return None


def record_restart(
    rundir: Path, step: int, run_index: int, offset: int, atoms_initial: int | None, sha: str, keep: int = 2
) -> None:
    """Write the side file of ``restart/restart.<step>`` (with the file's size and sha256) and prune all but the
    last ``keep`` restarts."""
    name = f"restart.{step}"
    restart = rundir / RESTART_DIR / name
    write_json_atomic(
        rundir / RESTART_DIR / f"{name}.json",
        {
            "file": name,
            "step": step,
            "run_index": run_index,
            "offset": offset,
            "atoms_initial": atoms_initial,
            "deck_sha256": sha,
            "size": restart.stat().st_size,
            "sha256": file_sha256(restart),
        },
    )
    points = list_restarts(rundir)
    for old in points[:-keep]:
        for f in (old.file, _sidecar(old.file)):
            with contextlib.suppress(OSError):
                f.unlink()
