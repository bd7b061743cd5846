"""What an analysis was made from, and whether it still stands: the one up-to-date check of the package.

:func:`shakerdeck.analysis.pipeline.analyze_rundir` records in ``pattern.json`` (key :data:`RECORD_KEY`) the run it
read — its state and engine (``status.json``), the manifest's sha256, each dump file's size and mtime (ns) —, the
options (``averaging``, ``phases``, ``reader``) and the files it wrote. :func:`stale_reason` compares that record
with the run folder as it is now; the API (``RunFolder.analysis``), the sweep summary, the study and the
reproduction all ask it before they reuse an analysis. An analysis without the record (made before it existed) is
stale: it is redone, never trusted.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.rundir import liveness

RECORD_KEY = "made_from"
"""The key of ``pattern.json`` that holds the record."""

ANALYSIS_DIR = "analysis"
"""A run folder's own analysis folder."""

ANY = object()
"""An option value that any recorded value satisfies."""

ANALYSIS_VERSION = 2
"""The version of what an analysis computes: raise it whenever a number in ``pattern.json`` changes meaning
(2: the phase-uniform wall-flow headline of issue 29). An analysis recorded under another version is stale."""


def _sha256(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _dump_entry(rundir: Path, path: Path) -> dict[str, Any]:
    try:
        name = str(path.resolve().relative_to(rundir.resolve()))
    except ValueError:
        name = str(path.resolve())
    try:
        st = path.stat()
    except OSError:
        return {"file": name, "size": None, "mtime_ns": None}
    return {"file": name, "size": st.st_size, "mtime_ns": st.st_mtime_ns}


def run_inputs(rundir: str | Path, dumps: Sequence[str | Path]) -> dict[str, Any]:
    """The run folder as an analysis of ``dumps`` sees it now: state, engine, manifest hash, the dumps' stats."""
    rundir = Path(rundir)
    try:
        rs = liveness.run_state(rundir)
        state, engine = rs.state, rs.status.get("engine")
    except UserError:
        state, engine = "unknown", None
    return {
        "run_state": state,
        "engine": engine,
        "manifest_sha256": _sha256(rundir / "manifest.json"),
        "dumps": [_dump_entry(rundir, Path(p)) for p in dumps],
    }


def make_record(
    rundir: str | Path, dumps: Sequence[str | Path], *, averaging: str, phases: int | None, reader: str
) -> dict[str, Any]:
    """The record an analysis of ``rundir``'s ``dumps`` writes (taken before the dumps are read)."""
    return {
        **run_inputs(rundir, dumps),
        "analysis_version": ANALYSIS_VERSION,
        "options": {"averaging": averaging, "phases": phases, "reader": reader},
    }


def read_record(outdir: str | Path) -> dict[str, Any] | None:
    """The record of the complete analysis in ``outdir`` (None: no complete analysis, or one without a record)."""
    try:
        pattern = json.loads((Path(outdir) / "pattern.json").read_text())
    except (OSError, ValueError):
        return None
    record = pattern.get(RECORD_KEY) if isinstance(pattern, dict) else None
    return record if isinstance(record, dict) else None


def _describe(inputs: dict[str, Any]) -> str:
    return f"a {inputs.get('run_state')} {inputs.get('engine') or 'unknown-engine'} run"


def stale_reason(
    rundir: str | Path, outdir: str | Path | None = None, *, averaging: Any = ANY, phases: Any = ANY
) -> str | None:
    """Why the analysis in ``outdir`` (default ``RUNDIR/analysis``) is not one of ``rundir`` as it is now.

    Parameters
    ----------
    rundir, outdir
        The run folder and the analysis folder.
    averaging, phases
        The options wanted (:data:`ANY`: whatever was used). ``phases=None`` asks for no phase-resolved
        analysis in particular (one with phases serves too); an integer K asks for K phase bins.

    Returns
    -------
    str or None
        None when the analysis is current, else one line saying what changed.
    """
    rundir = Path(rundir)
    outdir = Path(outdir) if outdir is not None else rundir / ANALYSIS_DIR
    if not ((outdir / "pattern.json").is_file() and (outdir / "fields.nc").is_file()):
        return f"{outdir} holds no complete analysis"
    record = read_record(outdir)
    if record is None:
        return f"{outdir} does not record what it was made from (made by an older shakerdeck)"
    if record.get("analysis_version") != ANALYSIS_VERSION:
        return (
            f"{outdir} was made by analysis version {record.get('analysis_version')}, "
            f"not {ANALYSIS_VERSION} (its numbers mean something else now)"
        )
    dumps = [rundir / str(d.get("file")) for d in record.get("dumps") or []]
    now = run_inputs(rundir, dumps)
    if not dumps:
        return f"{outdir} records no dump file"
    if (record.get("engine"), record.get("run_state")) != (now["engine"], now["run_state"]):
        return f"{outdir} was made from {_describe(record)}; the run folder now holds {_describe(now)}"
    if record.get("manifest_sha256") != now["manifest_sha256"]:
        return f"{rundir / 'manifest.json'} changed since the analysis (regenerated?)"
    for then, cur in zip(record["dumps"], now["dumps"], strict=True):
        if (then.get("size"), then.get("mtime_ns")) != (cur["size"], cur["mtime_ns"]):
            return f"{rundir / cur['file']} changed since the analysis (size or modification time)"
    options = record.get("options") or {}
    if averaging is not ANY and options.get("averaging", "period") != averaging:
        return f"{outdir} was made with averaging {options.get('averaging')!r}, not {averaging!r}"
    if phases is not ANY and phases is not None and options.get("phases") != phases:
        return f"{outdir} was made with phases={options.get('phases')}, not phases={phases}"
    return None


def is_current(
    rundir: str | Path, outdir: str | Path | None = None, *, averaging: Any = ANY, phases: Any = ANY
) -> bool:
    """Whether the analysis in ``outdir`` still stands for ``rundir`` (:func:`stale_reason` is None)."""
    return stale_reason(rundir, outdir, averaging=averaging, phases=phases) is None
