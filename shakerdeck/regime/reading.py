"""Regime maps for the claims table: the map folders given to ``reproduce --map DIR`` (recorded in
``reproduction.json`` as ``maps``) and those found in ``REPRODUCTION/maps/*``, read from their files only —
``map.json`` (the axes), ``map.csv`` (one row per point and seed) and ``boundary.csv`` (the sign changes), as
``shakerdeck map`` writes them (``docs/CONTRACTS.md``). Nothing is recomputed from the run folders.
"""

from __future__ import annotations

import csv
import json
import math
import os
import statistics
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


def read_map_folder(path: str | os.PathLike[str]) -> MapReading:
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


# -- the boundaries of several maps: the decided crossings grouped for the collapse (the map claims and
# `shakerdeck map --collapse` share them) --------------------------------------------------------------------


def crossing_decided(b: dict) -> bool:
    """A boundary record's sign change is decided (``decided_z``; an older table: ``decided``)."""
    return (b.get("decided") if b.get("decided_z") is None else b.get("decided_z")) is True


def collapse_spread(groups: dict[tuple, list[dict]], key: str) -> float:
    """Pooled RMS deviation of ln(``key``) from each group's mean (groups of ≥ 2 frequencies only)."""
    devs = []
    for pts in groups.values():
        logs = [math.log(p[key]) for p in pts]
        mean = statistics.fmean(logs)
        devs += [(v - mean) ** 2 for v in logs]
    return math.sqrt(statistics.fmean(devs)) if devs else math.nan


def boundary_groups(maps: Sequence[MapReading]) -> dict[tuple, list[dict]]:
    """The decided wall-flow crossings along the drive axis of every map, grouped by where they lie on the other
    axis (its key and value; γ_n when the other axis is a drive quantity too) and by the maps' ``--at`` values
    other than the drive's; groups of ≥ 2 frequencies only. Maps of different specs should not be given
    together."""
    groups: dict[tuple, list[dict]] = {}
    for m in maps:
        w = m.axis_of("drive")
        if w is None:
            continue
        for b in m.bounds:
            if (
                b.get("kind") != "wall_flow"
                or b.get("along") != w
                or not crossing_decided(b)
                or not all(
                    isinstance(b.get(q), float) and b[q] > 0 for q in ("Gamma", "drive_velocity", "amplitude_over_d")
                )
            ):
                continue
            other = m.axis("y" if w == "x" else "x")
            key = (
                ("material.gamma_n", round(b["gamma_n"], 6))
                if other.get("role") == "drive"
                else (b.get("fixed_key"), b.get("fixed_value"))
            ) + (_fixed_non_drive(m),)
            groups.setdefault(key, []).append({**b, "map": m.label})
    return {k: v for k, v in groups.items() if len({round(p["frequency_Hz"], 6) for p in v}) >= 2}


def _fixed_non_drive(m: MapReading) -> tuple:
    """The map's ``--at`` values that are no drive quantity (e.g. a smooth floor): maps differing in them are never
    grouped together."""
    at, roles = m.identity.get("at") or {}, m.identity.get("at_roles") or {}
    return tuple(sorted((k, repr(v)) for k, v in at.items() if roles.get(k) != "drive"))
