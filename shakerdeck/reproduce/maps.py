"""Regime maps for the claims table: the map folders given to ``reproduce --map DIR`` (recorded in
``reproduction.json`` as ``maps``) and those found in ``REPRODUCTION/maps/*``, read from their files only —
``map.json`` (the axes), ``map.csv`` (one row per point and seed) and ``boundary.csv`` (the sign changes), as
``shakerdeck map`` writes them (``docs/CONTRACTS.md``). Nothing is recomputed from the run folders.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError

MAPS_DIR = "maps"
MAP_FILE, MAP_CSV, BOUNDARY_CSV = "map.json", "map.csv", "boundary.csv"


def _value(text: str) -> Any:
    """A CSV cell: ``None`` (empty), a bool (``true``/``false``), a float, or the text."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return float(text)
    except ValueError:
        return text


def _read_csv(path: Path) -> list[dict[str, Any]]:
    with open(path, newline="") as fh:
        return [{k: _value(v) for k, v in row.items()} for row in csv.DictReader(fh)]


@dataclass
class MapReading:
    """One map folder: ``identity`` (``map.json``), ``rows`` (``map.csv``), ``bounds`` (``boundary.csv``), cells
    as numbers, booleans, text or ``None``."""

    root: Path
    identity: dict[str, Any]
    rows: list[dict[str, Any]] = field(default_factory=list)
    bounds: list[dict[str, Any]] = field(default_factory=list)

    def axis(self, which: str) -> dict[str, Any]:
        """``map.json``'s ``x`` or ``y`` (``key``, ``name``, ``values``, ``log``)."""
        return self.identity[which]

    def axis_of(self, role: str) -> str | None:
        """``x`` or ``y``: the axis of ``role`` (``drive``, ``damping``, ``other``; x first), ``None`` if neither."""
        return next((w for w in ("x", "y") if self.axis(w).get("role") == role), None)

    @property
    def base_seed_rows(self) -> list[dict[str, Any]]:
        """The grid rows of the spec's seed (the map's base seed is the grid's)."""
        grid = [r for r in self.rows if r.get("stage") == "grid"]
        seed = grid[0]["seed"] if grid else None
        return [r for r in grid if r.get("seed") == seed]

    @property
    def label(self) -> str:
        return self.root.name


def read_map_folder(path: str | Path) -> MapReading:
    """The map in ``path`` (a :class:`UserError` if it is not a finished map folder)."""
    root = Path(path).resolve()
    if not (root / MAP_FILE).is_file():
        raise UserError(f"--map {root}: not a map folder (no {MAP_FILE}); make it with shakerdeck map")
    missing = [f for f in (MAP_CSV, BOUNDARY_CSV) if not (root / f).is_file()]
    if missing:
        raise UserError(f"--map {root}: no {missing[0]} yet; rerun its shakerdeck map command")
    try:
        identity = json.loads((root / MAP_FILE).read_text())
        if not all(isinstance(identity[w]["key"], str) for w in ("x", "y")):
            raise ValueError("axes without keys")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserError(f"--map {root}: {MAP_FILE} is damaged ({exc})") from None
    return MapReading(root, identity, _read_csv(root / MAP_CSV), _read_csv(root / BOUNDARY_CSV))


def map_folders(outdir: Path, given: Sequence[str | Path] = ()) -> list[Path]:
    """The map folders of a reproduction: ``given`` first, then ``outdir/maps/*`` holding a ``map.json``."""
    found = [Path(p).resolve() for p in given]
    if (outdir / MAPS_DIR).is_dir():
        found += sorted(p.resolve() for p in (outdir / MAPS_DIR).iterdir() if (p / MAP_FILE).is_file())
    return list(dict.fromkeys(found))
