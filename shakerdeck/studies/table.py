"""``study.csv`` and ``study.md``: one row per point, read from its run folder's ``pattern.json`` (and
``phases.json`` where there is one). Velocities cm/s, lengths cm, ψ cm²/s, transport cm per cycle.

Columns: ``knob`` (``baseline`` for the baseline), ``value``, one column per ``--at`` key (named as written),
``engine``, ``state``, ``pattern``, ``wall_flow_left`` / ``_right`` (up, down, none), the mean wall-band u_y
``wall_band_uy_{left,right,both}`` with ``_sem`` (blocked standard error) and ``significance_{left,right}`` =
mean / sem, ``n_bulk_rolls``, ``n_surface_rolls``, ``psi_max``, ``surface_height``, ``cycles_averaged``, the wall
bands' net vertical transport in the compression and expansion halves of the cycle
``transport_{left,right}_{compression,expansion}`` (from ``phases.json``; empty without it), ``note`` (why a
row is empty) and ``rundir`` (relative to the study folder). Cells are empty where the analysis has no value.
"""

from __future__ import annotations

import csv
import io
import math
import shlex
from collections.abc import Sequence
from pathlib import Path

from shakerdeck.campaigns.plan import GENERATE_KEYS
from shakerdeck.fileio import write_text_atomic
from shakerdeck.studies.plan import BASELINE, StudyPoint, format_value, short_value
from shakerdeck.studies.results import PointResult

SIDES = ("left", "right")
HALVES = ("compression", "expansion")
HEAD = ["knob", "value"]
TAIL = [
    "engine",
    "state",
    "pattern",
    "wall_flow_left",
    "wall_flow_right",
    "wall_band_uy_left",
    "wall_band_uy_left_sem",
    "significance_left",
    "wall_band_uy_right",
    "wall_band_uy_right_sem",
    "significance_right",
    "wall_band_uy_both",
    "wall_band_uy_both_sem",
    "n_bulk_rolls",
    "n_surface_rolls",
    "psi_max",
    "surface_height",
    "cycles_averaged",
    *(f"transport_{s}_{h}" for s in SIDES for h in HALVES),
    "note",
    "rundir",
]


def columns(at_names: Sequence[str]) -> list[str]:
    """The table's columns for a study with these ``--at`` names."""
    return [*HEAD, *at_names, *TAIL]


def _number(v: object) -> float | None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return None
    return float(v)


def _band(pattern: dict, side: str) -> tuple[float | None, float | None]:
    band = (pattern.get("wall_band_uy") or {}).get(side) or {}
    return _number(band.get("mean")), _number(band.get("sem"))


def study_row(res: PointResult) -> dict[str, object]:
    """One row (see the module docstring); values as the analysis wrote them, ``None`` where absent."""
    p, pat, ph = res.point, res.pattern or {}, res.phases or {}
    walls = pat.get("wall_flow") or {}
    row: dict[str, object] = {
        "knob": p.knob or BASELINE,
        "value": p.value,
        **p.at,
        "engine": p.run_engine,
        "state": res.state,
        "pattern": pat.get("pattern"),
    }
    for side in SIDES:
        row[f"wall_flow_{side}"] = walls.get(side)
    for side in (*SIDES, "both"):
        mean, sem = _band(pat, side)
        row[f"wall_band_uy_{side}"], row[f"wall_band_uy_{side}_sem"] = mean, sem
        if side != "both":
            row[f"significance_{side}"] = mean / sem if mean is not None and sem is not None and sem > 0 else None
    for key in ("n_bulk_rolls", "n_surface_rolls", "psi_max", "surface_height"):
        row[key] = pat.get(key)
    row["cycles_averaged"] = (pat.get("source") or {}).get("cycles_averaged")
    for side in SIDES:
        transport = (ph.get(side) or {}).get("transport") or {}
        for half in HALVES:
            row[f"transport_{side}_{half}"] = _number(transport.get(half))
    row["note"] = res.note or (res.reason if res.state != "done" else None)
    row["rundir"] = p.id
    return row


def cell_text(v: object) -> str:
    """A CSV cell: empty for None, values as the options write them."""
    if v is None:
        return ""
    return format_value(v) if isinstance(v, bool | int | float | str) else str(v)


def csv_text(results: Sequence[PointResult], at_names: Sequence[str]) -> str:
    """``study.csv``."""
    cols = columns(at_names)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for res in results:
        row = study_row(res)
        w.writerow([cell_text(row.get(c)) for c in cols])
    return buf.getvalue()


def reproduce_command(spec: str, point: StudyPoint, *, phases: int | None = None, np: int = 1) -> str:
    """Shell commands that make, run and analyse this one point outside the study (folder ``OUT``)."""
    out = f"repro-{point.id}"
    run = " --engine reference" if point.run_engine == "reference" else ""
    run += f" --np {np}" if np > 1 and point.run_engine != "reference" else ""
    analyze = f" --phases {phases}" if phases else ""
    gen_flags = [f"--engine {point.deck_engine}"] if point.deck_engine != "lammps" else []
    if point.overrides:
        params = [f"-p {shlex.quote(f'{k}={format_value(v)}')}" for k, v in point.params.items() if k != "engine"]
        make = f"shakerdeck sweep {shlex.quote(spec)} {' '.join([*params, *gen_flags])} -o {out}"
        rundir = f"{out}/p0000"
    else:
        gen_flags += [
            f"--{k} {shlex.quote(format_value(point.params[k]))}"
            for k in GENERATE_KEYS
            if k != "engine" and k in point.params
        ]
        make = " ".join(["shakerdeck generate", shlex.quote(spec), *gen_flags, "-o", out])
        rundir = out
    return f"{make} && shakerdeck run {rundir}{run} && shakerdeck analyze {rundir}{analyze}"


def _pm(mean: object, sem: object, sig: object = None) -> str:
    if mean is None:
        return ""
    text = f"{mean:+.3g}" + (f" ± {sem:.2g}" if sem is not None else "")
    return text + (f" ({sig:+.1f}σ)" if sig is not None else "")


def markdown(
    results: Sequence[PointResult],
    at_names: Sequence[str],
    *,
    spec: str,
    command: str,
    phases: int | None = None,
    np: int = 1,
    notes: Sequence[str] = (),
) -> str:
    """``study.md``: the table, how the study was made, and per row the commands that reproduce it."""
    head = [
        "knob",
        "value",
        *at_names,
        "engine",
        "pattern",
        "wall flow L / R",
        "u_y left (cm/s)",
        "u_y right (cm/s)",
        "u_y both walls (cm/s)",
        "rolls bulk / surface",
        "ψ_max (cm²/s)",
        "surface (cm)",
        "state",
        "run folder",
        "reproduce",
    ]
    lines = [
        "# Study: one knob at a time",
        "",
        f"Spec `{spec}`. Made by (paths relative to this folder; run the commands from it):",
        "",
        f"    {command}",
        "",
        "u_y: count-weighted mean vertical velocity in the wall bands (3 cell columns next to each wall, rows from "
        "3 above the floor to the surface) ± its standard error from blocking over cycles; (nσ) = mean / sem. "
        "Each row's *reproduce* makes, runs and analyses that point alone.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for res in results:
        r = study_row(res)
        flows = f"{r['wall_flow_left']} / {r['wall_flow_right']}" if r["pattern"] is not None else ""
        rolls = f"{r['n_bulk_rolls']} / {r['n_surface_rolls']}" if r["pattern"] is not None else ""
        psi, surf = r["psi_max"], r["surface_height"]
        state = str(r["state"]) if not r["note"] else f"{r['state']}: {r['note']}"
        cells: list[str] = [
            str(r["knob"]),
            short_value(res.point.value) if res.point.knob else "",
            *(short_value(res.point.at[n]) for n in at_names),
            str(r["engine"]),
            str(r["pattern"] or ""),
            flows,
            _pm(r["wall_band_uy_left"], r["wall_band_uy_left_sem"], r["significance_left"]),
            _pm(r["wall_band_uy_right"], r["wall_band_uy_right_sem"], r["significance_right"]),
            _pm(r["wall_band_uy_both"], r["wall_band_uy_both_sem"]),
            rolls,
            f"{psi:.3g}" if isinstance(psi, int | float) else "",
            f"{surf:.3g}" if isinstance(surf, int | float) else "",
            state,
            f"`{r['rundir']}`",
            f"`{reproduce_command(spec, res.point, phases=phases, np=np)}`",
        ]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    if notes:
        lines += ["", "Notes:", "", *(f"- {n}" for n in notes)]
    return "\n".join(lines) + "\n"


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file (:func:`~shakerdeck.fileio.write_text_atomic`)."""
    write_text_atomic(path, text, durable=False)
    return path
