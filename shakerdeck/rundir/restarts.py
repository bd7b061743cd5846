"""``RUNDIR/restart/``: restart files written at chunk boundaries, each with a JSON side file saying where in
the deck it belongs (run index, steps of that run done, the deck's sha256); the last two are kept."""

from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.rundir.status import write_json_atomic

RESTART_DIR = "restart"


@dataclass(frozen=True)
class RestartPoint:
    """A valid restart: the file and where in the deck it was written."""

    file: Path
    step: int
    run_index: int
    offset: int          # steps of run ``run_index`` done
    atoms_initial: int | None
    deck_sha256: str


def _sidecar(restart: Path) -> Path:
    return restart.with_name(restart.name + ".json")


def list_restarts(rundir: Path) -> list[RestartPoint]:
    """Valid restarts of ``rundir`` (file and side file present), oldest first by deck position."""
    out = []
    for side in (rundir / RESTART_DIR).glob("restart.*.json"):
        try:
            info = json.loads(side.read_text())
            point = RestartPoint(rundir / RESTART_DIR / info["file"], int(info["step"]), int(info["run_index"]),
                                 int(info["offset"]), info.get("atoms_initial"), str(info["deck_sha256"]))
        except (OSError, json.JSONDecodeError, KeyError, ValueError, TypeError):
            continue
        if point.file.is_file() and point.file.stat().st_size > 0:
            out.append(point)
    return sorted(out, key=lambda p: (p.run_index, p.offset))


def record_restart(rundir: Path, step: int, run_index: int, offset: int, atoms_initial: int | None,
                    sha: str, keep: int = 2) -> None:
    """Write the side file of ``restart/restart.<step>`` and prune all but the last ``keep`` restarts."""
    name = f"restart.{step}"
    write_json_atomic(rundir / RESTART_DIR / f"{name}.json",
                      {"file": name, "step": step, "run_index": run_index, "offset": offset,
                       "atoms_initial": atoms_initial, "deck_sha256": sha})
    points = list_restarts(rundir)
    for old in points[:-keep]:
        for f in (old.file, _sidecar(old.file)):
            with contextlib.suppress(OSError):
                f.unlink()
