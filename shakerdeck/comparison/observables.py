"""What a cross-check compares, per point: the wall bands' u_y (left, right, both), ψ_max and the surface height
from ``analysis/pattern.json``; the mean grain height, kinetic energy and rms spin over the averaging dump's
frames; the cycle-averaged field (``analysis/fields.nc``) for the cell-by-cell comparison. cgs units.

The dump-based numbers are cached in ``analysis/crosscheck.json`` beside the point's other analyses, valid while
it is newer than the dump.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from shakerdeck.analysis.dump import iter_frames
from shakerdeck.analysis.provenance import RECORD_KEY, run_inputs
from shakerdeck.fileio import write_json_atomic
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.studies.results import ANALYSIS_DIR, PointResult

CACHE_FILE = "crosscheck.json"
OBSERVABLES: dict[str, str] = {
    "wall_uy_left": "wall band u_y, left (cm/s)",
    "wall_uy_right": "wall band u_y, right (cm/s)",
    "wall_uy_both": "wall band u_y, both walls (cm/s)",
    "psi_max": "psi_max, stream function of the packing-weighted flow (cm²/s)",
    "surface_height": "surface height (cm)",
    "mean_height": "mean grain height (cm)",
    "kinetic_energy": "mean kinetic energy per grain (erg)",
    "spin_rms": "rms grain spin (rad/s)",
}
"""Observable key → what it is, with its unit (the order of every table)."""


def _dump_path(rundir: Path) -> Path:
    """The manifest's averaging dump (text or binary); a manifest without ``dump.file`` predates binary dumps."""
    dump = Manifest.read(rundir).dump
    return rundir / (dump.file if dump is not None and dump.file else "dumps/dump.avg.txt")


def dump_statistics(dump: Path) -> dict[str, float]:
    """Mean grain height (cm), mean kinetic energy per grain (erg, translation) and rms spin (rad/s) over all
    frames of ``dump`` (every dumped atom is a grain)."""
    heights, energies, spins = [], [], []
    for frame in iter_frames(dump, ("vx", "vy", "mass", "omegaz")):
        heights.append(float(np.mean(frame.positions[:, 1])))
        v2 = frame.data["vx"] ** 2 + frame.data["vy"] ** 2
        energies.append(float(np.mean(0.5 * frame.data["mass"] * v2)))
        spins.append(float(np.sqrt(np.mean(frame.data["omegaz"] ** 2))))
    return {
        "mean_height": float(np.mean(heights)),
        "kinetic_energy": float(np.mean(energies)),
        "spin_rms": float(np.mean(spins)),
    }


def _cached_dump_statistics(rundir: Path) -> dict[str, float]:
    """:func:`dump_statistics`, cached with what it was made from (reused while the run folder's inputs are the
    same: :func:`shakerdeck.analysis.provenance.run_inputs`)."""
    dump = _dump_path(rundir)
    cache = rundir / ANALYSIS_DIR / CACHE_FILE
    inputs = json.loads(json.dumps(run_inputs(rundir, [dump])))
    try:
        cached = json.loads(cache.read_text()) if cache.is_file() else None
    except (OSError, ValueError):
        cached = None
    if isinstance(cached, dict) and cached.get(RECORD_KEY) == inputs and isinstance(cached.get("stats"), dict):
        return cached["stats"]
    stats = dump_statistics(dump)
    write_json_atomic(cache, {"stats": stats, RECORD_KEY: inputs}, durable=False)
    return stats


def point_observables(result: PointResult) -> dict[str, float] | None:
    """The observables of an analysed point (``None`` where it has no analysis yet)."""
    pattern = result.pattern
    if pattern is None:
        return None
    band = pattern.get("wall_band_uy") or {}

    def mean(side: str) -> float:
        value = (band.get(side) or {}).get("mean")
        return float("nan") if value is None else float(value)

    out = {
        "wall_uy_left": mean("left"),
        "wall_uy_right": mean("right"),
        "wall_uy_both": mean("both"),
        "psi_max": float(pattern.get("psi_max", float("nan"))),
        "surface_height": float(pattern.get("surface_height", float("nan"))),
    }
    out.update(_cached_dump_statistics(result.rundir))
    return out


def point_field(result: PointResult) -> tuple[np.ndarray, np.ndarray] | None:
    """(u_x, u_y) of the point's cycle-averaged field (cm/s, cells (y, x); NaN where empty), or ``None``."""
    if result.pattern is None or not result.fields_path.is_file():
        return None
    import xarray as xr

    with xr.open_dataset(result.fields_path) as ds:
        return np.asarray(ds["ux"].values, float), np.asarray(ds["uy"].values, float)


def initial_data_digest(rundir: Path) -> str:
    """sha256 of the point's ``initial.data`` (the pairing: equal within a seed)."""
    return hashlib.sha256((rundir / "initial.data").read_bytes()).hexdigest()
