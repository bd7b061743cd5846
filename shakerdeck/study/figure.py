"""``study.png``: a small arrow panel of the cycle-averaged field per point, as the paper's Fig. 2, labelled by its
knob and value, one block of rows per ``--at`` value. Lengths cm, velocities cm/s (each panel scaled to its own
95th-percentile speed in the bed, given in its corner)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shakerdeck.analysis.plots import MIN_SAMPLES, new_figure
from shakerdeck.study.results import PointResult

MAX_COLUMNS = 6
MAX_ARROWS_ACROSS = 20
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


def _arrows(ax, ds, pattern: dict) -> None:
    """Arrows of ``(ux, uy)`` over the bed, every n-th cell, with the container and the surface."""
    x, y = ds["x"].values, ds["y"].values
    ux, uy = ds["ux"].values.copy(), ds["uy"].values.copy()
    weak = ds["count"].values < MIN_SAMPLES
    ux[weak] = uy[weak] = np.nan
    h = float(ds.attrs.get("cell_cm", x[1] - x[0] if len(x) > 1 else 1.0))
    x0 = float(ds.attrs.get("x_origin_cm", 0.0))
    width = float(ds.attrs.get("width_cm", len(x) * h))
    surf = pattern.get("surface_height")
    top = float(y[-1]) + 0.5 * h if len(y) else 1.0
    ytop = min(top, 1.2 * surf + 2 * h) if isinstance(surf, int | float) and math.isfinite(surf) else top
    step = max(1, math.ceil(len(x) / MAX_ARROWS_ACROSS))
    rows, cols = np.arange(0, len(y), step), np.arange(step // 2, len(x), step)
    sub_u, sub_v = ux[np.ix_(rows, cols)], uy[np.ix_(rows, cols)]
    keep = y[rows] <= ytop
    sub_u, sub_v = sub_u[keep], sub_v[keep]
    X, Y = np.meshgrid(x[cols], y[rows][keep])
    speed = np.hypot(sub_u, sub_v)
    ref = float(np.nanpercentile(speed, 95)) if np.isfinite(speed).any() else 1.0
    ref = ref if ref > 0 else 1.0
    ax.quiver(X, Y, sub_u, sub_v, angles="xy", scale_units="xy", scale=ref / (0.9 * step * h), width=0.006)
    ax.plot([x0, x0, x0 + width, x0 + width], [ytop, 0, 0, ytop], color="k", lw=1.0)
    if isinstance(surf, int | float) and math.isfinite(surf):
        ax.axhline(surf, color="tab:brown", lw=0.6, ls="--")
    for roll in pattern.get("rolls") or []:
        cx, cy = roll["centre"]
        ax.plot(cx, cy, marker="o", ms=3, color="tab:red" if roll.get("kind") == "surface" else "tab:blue")
    ax.text(0.99, 0.99, f"{ref:.2g} cm/s", ha="right", va="top", fontsize=6, transform=ax.transAxes)
    ax.set_xlim(x0 - h, x0 + width + h)
    ax.set_ylim(-h, ytop)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=6)


def _title(res: PointResult) -> str:
    pat = res.pattern or {}
    walls = pat.get("wall_flow") or {}
    first = res.point.label() + (f" [{res.point.run_engine}]" if res.point.knob != "engine" and
                                 res.point.run_engine != "lammps" else "")
    if not pat:
        return first
    return f"{first}\n{pat.get('pattern')}; walls {walls.get('left')}/{walls.get('right')}"


def study_png(results: Sequence[PointResult], path: Path, title: str = "") -> Path:
    """Draw ``study.png`` (see the module docstring); a point without an analysis gets a panel saying why."""
    import xarray as xr

    groups = _groups(results)
    ncol = max(1, min(MAX_COLUMNS, max(len(g) for _, g in groups)))
    layout = [(label, chunk) for label, g in groups
              for chunk in (g[i:i + ncol] for i in range(0, len(g), ncol))]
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
                    _arrows(ax, ds.load(), res.pattern)
            ax.set_title(_title(res), fontsize=7)
            if c == 0:
                ax.set_ylabel(label or "y (cm)", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    return path
