"""Each point's analysis: made with :func:`shakerdeck.analysis.pipeline.analyze_rundir` when the run is done and
its analysis is not current, then read back from ``RUNDIR/analysis`` (``pattern.json``, ``phases.json``,
``fields.nc``).

An analysis is current when :func:`shakerdeck.analysis.provenance.is_current` says so (made from the run folder as
it is now, with the default ``period`` averaging and — with ``phases=K`` — K phase bins). Results are read only for
runs that are done.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.analysis.provenance import is_current, read_record
from shakerdeck.errors import UserError
from shakerdeck.studies.plan import StudyPoint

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


def _read_json(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_result(point: StudyPoint, rundir: Path, state: str, reason: str | None = None) -> PointResult:
    """The point's analysis as it is on disk (``phases.json`` only when that analysis wrote it)."""
    res = PointResult(point, rundir, state, reason)
    if state != "done":
        return res
    adir = rundir / ANALYSIS_DIR
    res.pattern = _read_json(adir / "pattern.json")
    record = read_record(adir) or {}
    if "phases.json" in (record.get("outputs") or []):
        res.phases = _read_json(adir / "phases.json")
    return res


def analyse_points(
    points: Sequence[StudyPoint],
    root: Path,
    states: dict[str, tuple[str, str | None]],
    *,
    phases: int | None = None,
    progress: bool = True,
) -> list[PointResult]:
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
        if state == "done" and not is_current(rundir, averaging="period", phases=phases):
            try:
                analyze_rundir(rundir, progress=progress, phases=phases)
            except UserError as exc:
                note = f"not analysed: {exc}"
        res = read_result(p, rundir, state, reason)
        if note is not None:
            res.pattern, res.phases, res.note = None, None, note
        out.append(res)
    return out


def require_dumps(
    points: Sequence[StudyPoint],
    root: Path,
    states: dict[str, tuple[str, str | None]],
    *,
    phases: int | None = None,
) -> None:
    """For ``--report-only``: a :class:`UserError` naming the dump files of the done points whose analysis must be
    made (again) but whose dump is gone, before anything is analysed or written (the folder's tables, analyses
    and records stay as they are). ``states`` and ``phases`` as for :func:`analyse_points`."""
    from shakerdeck.analysis.pipeline import run_manifest

    gone: list[Path] = []
    for p in points:
        rundir = root / p.id
        if states.get(p.id, ("pending", None))[0] != "done" or is_current(rundir, averaging="period", phases=phases):
            continue
        dump = run_manifest(rundir).dump
        if dump is not None and dump.file and not (rundir / dump.file).is_file():
            gone.append(rundir / dump.file)
    if gone:
        shown = ", ".join(str(d) for d in gone[:3]) + (f" and {len(gone) - 3} more" if len(gone) > 3 else "")
        raise UserError(
            f"--report-only: {len(gone)} finished point(s) have no dump file to analyse: {shown}; restore the "
            "dump file(s) and report again (nothing was written)"
        )
