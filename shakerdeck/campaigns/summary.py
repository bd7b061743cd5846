"""Sweep analysis: one row per run (``sweep.csv``), the γ_n of the pattern changes (``transitions.json``) and the
Fig. 3 map (``fig3.png``: :func:`shakerdeck.analysis.plots.fig3`, the same drawing as the reproduction report's,
with the transitions found here as red dashed lines), written by :func:`analyze_sweep` from the runs
:mod:`shakerdeck.analysis.pipeline` analyses (analysis never imports sweep).

A transition is located between two neighbouring sweep points (ordered by decreasing γ_n) where a property
changes: ``surface_rolls_appear`` — ``n_surface_rolls > 0`` becomes true; ``downward_wall_flow_vanishes`` —
a significant downward run at either wall (``wall_flow`` ``down`` or ``layered``) vanishes. Its ``gamma_n`` is
the geometric mean of the bracketing points. When the property already holds at the highest γ_n, or never
changes, the status says so and no value is invented; every further change (a non-monotonic sweep) is listed in
``changes``.

Every swept knob other than γ_n (already a column) is a column of ``sweep.csv``, right after ``gamma_n``, named as
swept: the parameters of the ``sweep.json`` the run folders belong to, or — for run folders of no one sweep — every
spec field (leaf name, or ``section.field`` where a leaf name is not unique), ``seed``, ``engine`` or ``model`` whose
value differs between them (:func:`swept_knobs`). A sweep over γ_n alone has no further column.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from shakerdeck.campaigns.plan import GENERATE_KEYS, SWEEP_FILE, load_sweep
from shakerdeck.campaigns.transition import first_change
from shakerdeck.errors import UserError
from shakerdeck.fileio import write_json_atomic

COLUMNS = [
    "rundir",
    "gamma_n",
    "state",
    "pattern",
    "n_bulk_rolls",
    "n_surface_rolls",
    "wall_flow_left",
    "wall_flow_right",
    "surface_height",
    "cycles_averaged",
    "n_frames",
]


def _is_gamma_n(name: str) -> bool:
    return name.rpartition(".")[2] == "gamma_n"


def _flat(node: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(node, dict):
        return {prefix: node}
    out: dict[str, Any] = {}
    for k, v in node.items():
        out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def _from_sweeps(dirs: Sequence[Path]) -> dict[str, dict[str, Any]] | None:
    """Each run folder's point parameters from the ``sweep.json`` of its folder; None if one belongs to none."""
    plans: dict[Path, tuple[list[str], dict[str, dict[str, Any]]]] = {}
    out: dict[str, dict[str, Any]] = {}
    for d in dirs:
        if d.parent not in plans:
            try:
                plan = load_sweep(d.parent) if (d.parent / SWEEP_FILE).is_file() else None
            except UserError:
                plan = None
            if plan is None:
                return None
            plans[d.parent] = list(plan.params), {p.id: dict(p.params) for p in plan.points}
        names, points = plans[d.parent]
        if d.name not in points:
            return None
        out[str(d)] = {n: points[d.name].get(n) for n in names}
    return out


def _from_manifests(dirs: Sequence[Path]) -> dict[str, dict[str, Any]]:
    """The spec fields (and ``seed``, ``engine``, ``model``) whose values differ between the run folders."""
    from shakerdeck.rundir.manifest import Manifest

    flat = {}
    for d in dirs:
        try:
            manifest = Manifest.read(d)
        except UserError:
            manifest = Manifest(present=False)
        flat[str(d)] = {**_flat(manifest.spec or {}), **{k: getattr(manifest, k) for k in GENERATE_KEYS}}
    keys = sorted({k for f in flat.values() for k in f})
    varying = [k for k in keys if len({json.dumps(f.get(k), default=str) for f in flat.values()}) > 1]
    leaves = [k.rpartition(".")[2] for k in keys]
    name = {k: k.rpartition(".")[2] if leaves.count(k.rpartition(".")[2]) == 1 else k for k in varying}
    return {d: {name[k]: f.get(k) for k in varying} for d, f in flat.items()}


def swept_knobs(dirs: Sequence[str | Path]) -> dict[str, dict[str, Any]]:
    """Each run folder's values of the swept knobs other than γ_n (see the module text), by ``str(rundir)``."""
    paths = [Path(d).resolve() for d in dirs]
    knobs = _from_sweeps(paths) if paths else {}
    if knobs is None:
        knobs = _from_manifests(paths)
    return {
        str(Path(d)): {k: v for k, v in knobs[str(p)].items() if not _is_gamma_n(k)}
        for d, p in zip(dirs, paths, strict=True)
    }


def sweep_table(records: Sequence[dict]) -> pd.DataFrame:
    """DataFrame with one row per run (``COLUMNS``, with a column per swept knob after ``gamma_n``), sorted by
    decreasing γ_n.

    Each record holds ``rundir``, ``gamma_n``, ``state`` and, if analysed, ``pattern`` (the pattern.json dict)
    and ``attrs`` (the field's attributes); ``knobs`` (optional) maps the swept knobs to the run's values.
    """
    names = list(dict.fromkeys(k for rec in records for k in (rec.get("knobs") or {}) if not _is_gamma_n(k)))
    columns = [*COLUMNS[:2], *names, *COLUMNS[2:]]
    rows = []
    for rec in records:
        pat = rec.get("pattern") or {}
        attrs = rec.get("attrs") or {}
        wall = pat.get("wall_flow") or {}
        rows.append(
            {
                "rundir": str(rec["rundir"]),
                "gamma_n": float(rec["gamma_n"]) if rec.get("gamma_n") is not None else math.nan,
                **{k: (rec.get("knobs") or {}).get(k) for k in names},
                "state": rec.get("state", "unknown"),
                "pattern": pat.get("pattern"),
                "n_bulk_rolls": pat.get("n_bulk_rolls"),
                "n_surface_rolls": pat.get("n_surface_rolls"),
                "wall_flow_left": wall.get("left"),
                "wall_flow_right": wall.get("right"),
                "surface_height": pat.get("surface_height"),
                "cycles_averaged": attrs.get("cycles_averaged"),
                "n_frames": attrs.get("n_frames"),
            }
        )
    df = pd.DataFrame(rows, columns=columns)
    for col in ("n_bulk_rolls", "n_surface_rolls", "n_frames"):
        df[col] = df[col].astype("Int64")
    return df.sort_values("gamma_n", ascending=False, kind="stable").reset_index(drop=True)


def _transition(gammas: np.ndarray, flags: np.ndarray, becomes: bool, what: str) -> dict:
    changes = []
    for i in range(1, len(flags)):
        if flags[i] != flags[i - 1]:
            lo, hi = float(gammas[i]), float(gammas[i - 1])
            changes.append({"to": bool(flags[i]), "between": [hi, lo], "gamma_n": math.sqrt(hi * lo)})
    out: dict = {"property": what, "changes": changes, **first_change(gammas, flags, becomes)}
    if out["status"] == "already_at_highest_gamma_n":
        out["note"] = f"holds at the highest gamma_n of the sweep ({gammas[0]:g})"
    elif out["status"] == "not_found":
        out["note"] = f"does not happen down to the lowest gamma_n of the sweep ({gammas[-1]:g})"
    out["non_monotonic"] = len(changes) > 1
    return out


def transitions(df: pd.DataFrame) -> dict:
    """The two transitions of the paper's Fig. 3, from the analysed rows of a :func:`sweep_table`."""
    ok = df[df["pattern"].notna() & df["gamma_n"].notna()].sort_values("gamma_n", ascending=False)
    g = ok["gamma_n"].to_numpy(dtype=float)
    surface = ok["n_surface_rolls"].fillna(0).to_numpy(dtype=float) > 0
    downward = ["down", "layered"]  # a layered wall holds a significant downward run too
    down = (ok["wall_flow_left"].isin(downward) | ok["wall_flow_right"].isin(downward)).to_numpy()
    return {
        "surface_rolls_appear": _transition(g, surface, True, "n_surface_rolls > 0"),
        "downward_wall_flow_vanishes": _transition(g, down, False, "downward flow at either wall"),
        "points": [float(v) for v in g],
        "runs_left_out": list(df["rundir"][~df.index.isin(ok.index)]),
    }


def write_sweep(records: Sequence[dict], datasets: Sequence, outdir: Path) -> dict[str, Path]:
    """Write ``sweep.csv``, ``transitions.json`` and ``fig3.png`` into ``outdir``; returns their paths. The run
    folders are named relative to ``outdir`` (``../p0000`` for a sweep's own ``analysis/``).

    ``datasets`` are the fields of the analysed records (same order as those records with a ``pattern``).
    """
    from shakerdeck.analysis.plots import fig3

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    df = sweep_table(records)
    analysed = [r for r in records if r.get("pattern")]
    if not analysed:
        raise UserError("no run of the sweep could be analysed (no complete dump); run the sweep first")
    # the files name the run folders relative to their own folder, never by the machine's absolute paths
    df["rundir"] = [os.path.relpath(os.path.abspath(r), os.path.abspath(outdir)) for r in df["rundir"]]
    trans = transitions(df)
    paths = {"csv": outdir / "sweep.csv", "transitions": outdir / "transitions.json", "fig3": outdir / "fig3.png"}
    trans_path = paths["transitions"]
    if trans_path.exists():
        trans_path.unlink()
    df.to_csv(paths["csv"], index=False)
    found = {
        panel: [(t["gamma_n"], "--")]
        for panel, t in (("ux", trans["surface_rolls_appear"]), ("uy", trans["downward_wall_flow_vanishes"]))
        if t.get("status") == "found"
    }
    with warnings.catch_warnings():  # matplotlib's about a sweep at one γ_n (a γ_n axis of zero extent)
        warnings.simplefilter("ignore", UserWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        fig3(
            [float(r["gamma_n"]) for r in analysed],
            datasets,
            paths["fig3"],
            surfaces=[r["pattern"].get("surface_height") for r in analysed],
            lines=found,
        )
    write_json_atomic(trans_path, trans, durable=False)
    return paths


def analyze_sweep(dirs: Sequence[str | Path], outdir: str | Path, progress: bool = True, reader: str = "fast") -> dict:
    """Analyse every run directory of a sweep (reusing up-to-date analyses) and write the sweep outputs.

    Returns the paths of :func:`write_sweep` and the ``records``.
    """
    from shakerdeck.analysis.pipeline import analyze_runs

    records, datasets = analyze_runs(dirs, progress=progress, reader=reader)
    knobs = swept_knobs([rec["rundir"] for rec in records])
    for rec in records:
        rec["knobs"] = knobs[str(rec["rundir"])]
    return {**write_sweep(records, datasets, Path(outdir)), "records": records}
