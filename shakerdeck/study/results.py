"""Each point's analysis: made with :func:`shakerdeck.analysis.pipeline.analyze_rundir` when the run is done and
its analysis is missing or older than its dump, then read back from ``RUNDIR/analysis`` (``pattern.json``,
``phases.json``, ``fields.nc``).

An analysis is up to date when ``pattern.json`` and ``fields.nc`` are newer than the dump and the manifest, made
with the default (``period``) averaging, and — with ``phases=K`` — ``phases.json`` too, with K phase bins.
Results are read only for runs that are done.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import read_manifest
from shakerdeck.study.plan import StudyPoint

ANALYSIS_DIR = "analysis"


@dataclass
class PointResult:
    """A point, its run folder, its state (from the batch layer) and, when analysed, ``pattern.json`` and
    ``phases.json`` (``None`` where absent); ``note`` says why a done run has no analysis."""

    point: StudyPoint
    rundir: Path
    state: str
    reason: str | None = None
    pattern: dict | None = None
    phases: dict | None = None
    note: str | None = None

    @property
    def fields_path(self) -> Path:
        """``RUNDIR/analysis/fields.nc``."""
        return self.rundir / ANALYSIS_DIR / "fields.nc"


def _inputs_mtime(rundir: Path) -> float | None:
    """Newest of the dump and the manifest (``None``: no dump yet)."""
    manifest = read_manifest(rundir, missing="regenerate it: rerun the same shakerdeck study command")
    dump = rundir / str((manifest.get("dump") or {}).get("file", "dumps/dump.avg.txt"))
    if not dump.is_file():
        return None
    return max(dump.stat().st_mtime, (rundir / "manifest.json").stat().st_mtime)


def _newer(path: Path, than: float) -> bool:
    return path.is_file() and path.stat().st_mtime >= than


def _read_json(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def up_to_date(rundir: Path, phases: int | None = None) -> bool:
    """Whether ``RUNDIR/analysis`` holds an analysis of the current dump (see the module docstring)."""
    newest = _inputs_mtime(rundir)
    adir = rundir / ANALYSIS_DIR
    if newest is None or not (_newer(adir / "pattern.json", newest) and _newer(adir / "fields.nc", newest)):
        return False
    pattern = _read_json(adir / "pattern.json")
    if pattern is None or pattern.get("averaging", "period") != "period":
        return False
    if phases is None:
        return True
    summary = _read_json(adir / "phases.json") if _newer(adir / "phases.json", newest) else None
    return summary is not None and summary.get("n_phases") == phases


def read_result(point: StudyPoint, rundir: Path, state: str, reason: str | None = None) -> PointResult:
    """The point's analysis as it is on disk (``phases.json`` only when newer than the dump)."""
    res = PointResult(point, rundir, state, reason)
    if state != "done":
        return res
    adir = rundir / ANALYSIS_DIR
    res.pattern = _read_json(adir / "pattern.json")
    newest = _inputs_mtime(rundir)
    if newest is not None and _newer(adir / "phases.json", newest):
        res.phases = _read_json(adir / "phases.json")
    return res


def analyse_points(points: Sequence[StudyPoint], root: Path, states: dict[str, tuple[str, str | None]], *,
                   phases: int | None = None, progress: bool = True) -> list[PointResult]:
    """Analyse every done point whose analysis is not up to date, then read all results.

    ``states``: point id → (state, reason) from the batch layer. A run whose analysis fails for a reason the
    user can fix (an empty dump, say) keeps its row, with the reason in ``note``.
    """
    from shakerdeck.analysis.pipeline import analyze_rundir

    out = []
    for p in points:
        rundir = root / p.id
        state, reason = states.get(p.id, ("pending", None))
        note = None
        if state == "done" and not up_to_date(rundir, phases):
            try:
                analyze_rundir(rundir, progress=progress, phases=phases)
            except UserError as exc:
                note = f"not analysed: {exc}"
        res = read_result(p, rundir, state, reason)
        if note is not None:
            res.pattern, res.phases, res.note = None, None, note
        out.append(res)
    return out
