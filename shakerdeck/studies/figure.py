"""``study.png``: a small arrow panel of the cycle-averaged field per point, as the paper's Fig. 2, labelled by its
knob and value, one block of rows per ``--at`` value. Lengths cm, velocities cm/s (each panel scaled to its own
95th-percentile speed in the bed, given in its corner: :func:`shakerdeck.analysis.plots.draw_field`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shakerdeck.analysis.plots import draw_field, new_figure
from shakerdeck.fileio import replaced_atomically
from shakerdeck.studies.results import PointResult

MAX_COLUMNS = 6
PANEL = (2.6, 1.9)  # inches per panel


def _groups(results: Sequence[PointResult]) -> list[tuple[str, list[PointResult]]]:
    """Results grouped by their ``--at`` values, in order of first appearance."""
    groups: dict[str, list[PointResult]] = {}
    for res in results:
        groups.setdefault(res.point.at_label(), []).append(res)
    return list(groups.items())


def _message(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=7, transform=ax.transAxes, wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def _title(res: PointResult) -> str:
    pat = res.pattern or {}
    walls = pat.get("wall_flow") or {}
    first = res.point.label() + (
        f" [{res.point.run_engine}]" if res.point.knob != "engine" and res.point.run_engine != "lammps" else ""
    )
    if not pat:
        return first
    return f"{first}\n{pat.get('pattern')}; walls {walls.get('left')}/{walls.get('right')}"


def study_png(results: Sequence[PointResult], path: Path, title: str = "") -> Path:
    """Draw ``study.png`` (see the module docstring); a point without an analysis gets a panel saying why."""
    import xarray as xr

    groups = _groups(results)
    ncol = max(1, min(MAX_COLUMNS, max(len(g) for _, g in groups)))
    layout = [(label, chunk) for label, g in groups for chunk in (g[i : i + ncol] for i in range(0, len(g), ncol))]
    fig = new_figure((PANEL[0] * ncol + 0.6, PANEL[1] * len(layout) + 0.6))
    axes = np.atleast_2d(fig.subplots(len(layout), ncol, squeeze=False))
    for r, (label, chunk) in enumerate(layout):
        for c in range(ncol):
            ax = axes[r, c]
            if c >= len(chunk):
                ax.set_visible(False)
                continue
            res = chunk[c]
            if res.pattern is None or not res.fields_path.is_file():
                why = res.note or (f"{res.state}" + (f": {res.reason}" if res.reason else ""))
                _message(ax, f"no analysis\n({why[:60]})")
            else:
                with xr.open_dataset(res.fields_path) as ds:
                    draw_field(ax, ds.load(), res.pattern)
            ax.set_title(_title(res), fontsize=7)
            if c == 0:
                ax.set_ylabel(label or "y (cm)", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    with replaced_atomically(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path
