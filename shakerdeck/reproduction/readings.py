"""Everything the report says, read from the reproduction's own files (nothing is recomputed from the dumps).

Per point of the sweeps ``DIR/fig2``, ``DIR/fig3`` and ``DIR/seeds``: its state (``status.json``), its
``analysis/pattern.json`` and ``analysis/fields.nc`` (read along the paper's sections, :mod:`.sections`); per
sweep the ``transitions.json`` of ``SWEEPDIR/analysis`` (seeds: one per seed, ``seeds/analysis/seed-S``);
``DIR/restitution.json``; the half-period analysis of the highest-γ_n Fig. 2 point; ``DIR/reproduction.json``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.regime.reading import MapReading, map_folders, read_map_folder
from shakerdeck.reproduction import sections
from shakerdeck.reproduction.record import read_record
from shakerdeck.reproduction.restitution import RESTITUTION_FILE
from shakerdeck.rundir.manifest import Manifest

SWEEPS = ("fig2", "fig3", "seeds")
HALF_PERIOD_DIR = "analysis-half-period"
"""Folder (in the highest-γ_n Fig. 2 run) of its analysis with ``averaging = half-period``."""


def seed_analysis_dir(outdir: Path, seed: int) -> Path:
    """Where the seed sweep's points of one seed are analysed as a sweep (transitions.json, fig3.png)."""
    return outdir / "seeds" / "analysis" / f"seed-{seed}"


@dataclass
class RunReading:
    """One analysed run: where it lies, its γ_n (dyn·s/cm²) and seed, ``pattern.json``, section readings."""

    sweep: str
    point: str
    gamma_n: float
    seed: int | None
    rundir: Path
    pattern: dict[str, Any]
    shades: dict[str, Any] = field(default_factory=dict)
    wall: dict[str, Any] = field(default_factory=dict)
    bottom: dict[str, Any] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)
    linked: bool = False

    @property
    def label(self) -> str:
        return f"{self.sweep}/{self.point}"


@dataclass
class Reproduction:
    """What the report is made of; ``frames[sweep]`` hold the analysed runs, ``states[sweep]`` every point's state."""

    outdir: Path
    record: dict[str, Any]
    frames: dict[str, list[RunReading]]
    states: dict[str, list[dict[str, Any]]]
    transitions: dict[str, dict[str, Any]]
    restitution: dict[str, Any] | None
    half_period: RunReading | None = None
    reductions: dict[str, Any] = field(default_factory=dict)
    maps: list[MapReading] = field(default_factory=list)
    """Regime maps for the map claims (``reproduce --map DIR``, ``DIR/maps/*``; :mod:`.maps`)."""

    def distinct(self, sweeps: Sequence[str] = SWEEPS) -> list[RunReading]:
        """The analysed runs of ``sweeps``, each run folder once (a linked point is the run it links to)."""
        seen: dict[Path, RunReading] = {}
        for name in sweeps:
            for f in self.frames.get(name, []):
                seen.setdefault(f.rundir, f)
        return list(seen.values())

    def at(self, gamma_n: float, sweeps: Sequence[str] = SWEEPS) -> list[RunReading]:
        """Distinct runs at ``gamma_n`` (to 1 part in 1e6)."""
        return [f for f in self.distinct(sweeps) if math.isclose(f.gamma_n, gamma_n, rel_tol=1e-6)]


def frame_from(
    ds,
    pattern: dict[str, Any],
    *,
    sweep: str,
    point: str,
    gamma_n: float,
    seed: int | None,
    rundir: Path,
    linked: bool = False,
) -> RunReading:
    """A :class:`RunReading` of a field ``ds`` (as in ``fields.nc``) and its ``pattern.json`` dict."""
    surf = pattern.get("surface_height")
    return RunReading(
        sweep,
        point,
        float(gamma_n),
        seed,
        rundir,
        pattern,
        shades=sections.surface_shades(ds, surf),
        wall=sections.wall_shade(ds, surf),
        bottom=sections.bottom_layer(ds, surf),
        attrs=dict(ds.attrs),
        linked=linked,
    )


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text()) if path.is_file() else None
    except json.JSONDecodeError:
        return None  # a damaged file reads as missing; the report names what it lacks


def read_frame(
    rundir: Path, *, sweep: str, point: str, gamma_n: float, seed: int | None, linked: bool, analysis: str = "analysis"
) -> RunReading | None:
    """The analysed run in ``rundir`` (``None`` without a complete analysis: pattern.json and fields.nc)."""
    import xarray as xr

    adir = rundir / analysis
    pattern = _read_json(adir / "pattern.json")
    if pattern is None or not (adir / "fields.nc").is_file():
        return None
    with xr.open_dataset(adir / "fields.nc") as ds:
        ds.load()
    return frame_from(
        ds, pattern, sweep=sweep, point=point, gamma_n=gamma_n, seed=seed, rundir=rundir.resolve(), linked=linked
    )


def _manifest_gamma_seed(rundir: Path) -> tuple[float | None, int | None]:
    try:
        m = Manifest.read(rundir)
    except UserError:
        return None, None
    return m.gamma_n, m.seed


def read_sweep(outdir: Path, name: str) -> tuple[list[RunReading], list[dict[str, Any]]]:
    """The analysed runs of sweep ``name`` (done points only) and every point's state."""
    from shakerdeck.campaigns.batch import sweep_status
    from shakerdeck.campaigns.plan import SWEEP_FILE, load_sweep

    if not (outdir / name / SWEEP_FILE).is_file():
        return [], []
    sweep = load_sweep(outdir / name)
    frames, states = [], []
    for st in sweep_status(sweep):
        d = sweep.rundir(st.point)
        gamma, seed = _manifest_gamma_seed(d)
        states.append(
            {
                "point": st.point.id,
                "state": st.state,
                "reason": st.reason,
                "gamma_n": gamma,
                "seed": seed,
                "rundir": str(d.resolve()),
                "linked": d.is_symlink(),
            }
        )
        if st.state != "done" or gamma is None:
            continue
        f = read_frame(d, sweep=name, point=st.point.id, gamma_n=gamma, seed=seed, linked=d.is_symlink())
        if f is not None:
            frames.append(f)
    frames.sort(key=lambda f: (-f.gamma_n, f.seed or 0))
    return frames, states


def read_reproduction(outdir: str | Path) -> Reproduction:
    """Read a reproduction folder written by :func:`shakerdeck.reproduction.orchestrate.reproduce` (with the map
    folders its record lists under ``maps`` and those in ``DIR/maps/``)."""
    outdir = Path(outdir).resolve()
    record = read_record(outdir)
    if record is None:
        raise UserError(f"{outdir} is not a reproduction folder (no reproduction.json): run shakerdeck reproduce")
    frames: dict[str, list[RunReading]] = {}
    states: dict[str, list[dict[str, Any]]] = {}
    for name in SWEEPS:
        frames[name], states[name] = read_sweep(outdir, name)
    transitions = {}
    for name in ("fig2", "fig3"):
        t = _read_json(outdir / name / "analysis" / "transitions.json")
        if t is not None:
            transitions[name] = t
    for seed in sorted({f.seed for f in frames["seeds"] if f.seed is not None}):
        t = _read_json(seed_analysis_dir(outdir, seed) / "transitions.json")
        if t is not None:
            transitions[f"seed-{seed}"] = t
    half = None
    if frames["fig2"]:
        top = frames["fig2"][0]
        half = read_frame(
            top.rundir,
            sweep="fig2",
            point=top.point,
            gamma_n=top.gamma_n,
            seed=top.seed,
            linked=top.linked,
            analysis=HALF_PERIOD_DIR,
        )
    maps = [read_map_folder(p) for p in map_folders(outdir, record.get("maps") or [])]
    return Reproduction(
        outdir,
        record,
        frames,
        states,
        transitions,
        _read_json(outdir / RESTITUTION_FILE),
        half,
        reductions=record.get("reductions") or {},
        maps=maps,
    )
