"""``map.png`` and ``collapse.png``.

``map.png``: the grid's wall-band u_y (both walls, cm/s; seeds averaged) as coloured cells (diverging map, zero
white, symmetric about zero), undecided cells hatched (the error model's rule, ``regime/table.py: decided``;
older tables: |u_y| < 2 SE), the pattern class as a marker at each
point (bulk ●, coexisting ■, surface ▲, none ✕), grid points whose run failed (e.g. lost atoms: a bed turned gas)
as grey cells with a red ✱ (:func:`failed_cells`), the refinement and seed points as small dots coloured alike, the
interpolated zero line (:func:`shakerdeck.regime.boundary.zero_line`) in black and the refined crossings of each
row (the seeds' mean) as red diamonds, open where undecided, with a bar over their ± 2 SE and the seeds' own
crossings. Log axes where the values are log-spaced; categories at equal spacing.

``collapse.png``: the wall-flow boundary points (crossings along the drive axis) of several maps against Γ,
Aω/√(gL) and A/d̄, one panel each, the other coordinate (the fixed knob, e.g. γ_n) vertical; one colour per map,
open markers where undecided, a bar over ± 2 SE and the seeds' spread.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shakerdeck.analysis.plots import new_figure
from shakerdeck.fileio import replaced_atomically
from shakerdeck.regime.boundary import plot_coords, zero_line
from shakerdeck.regime.plan import GRID, MapPlan

MARKERS = {"bulk": "o", "coexisting": "s", "surface": "^", "none": "x"}


def _edges(c: np.ndarray) -> np.ndarray:
    """Cell edges around centres ``c`` (plotted coordinates)."""
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _save(fig, path: Path) -> Path:
    with replaced_atomically(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def _num(v: object) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) else None


def grid_field(plan: MapPlan, rows: Sequence[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u, sem, undecided) on the grid, shape (len(y), len(x)): the seeds' mean u_y both walls at each grid point
    (NaN where none); rows with the error model's columns (``seeds_se``, ``decided``: ``regime/table.py``) give
    its SE and decided rule, older rows the blocked SEs combined and 2 SE."""
    nx, ny = len(plan.x.values), len(plan.y.values)
    u, sem = np.full((ny, nx), np.nan), np.full((ny, nx), np.nan)
    xi = {repr(v): i for i, v in enumerate(plan.x.values)}
    yi = {repr(v): j for j, v in enumerate(plan.y.values)}
    acc: dict[tuple[int, int], list[tuple[float, float | None]]] = {}
    for r in rows:
        i, j = xi.get(repr(r[plan.x.name])), yi.get(repr(r[plan.y.name]))
        m = _num(r.get("wall_band_uy_both"))
        if i is None or j is None or m is None:
            continue
        acc.setdefault((j, i), []).append((m, _num(r.get("wall_band_uy_both_sem"))))
    for (j, i), vals in acc.items():
        u[j, i] = float(np.mean([m for m, _ in vals]))
        sems = [s for _, s in vals if s is not None]
        sem[j, i] = math.sqrt(sum(s * s for s in sems)) / len(vals) if len(sems) == len(vals) else np.nan
    undecided = ~(np.abs(u) >= 2.0 * sem)
    for r in rows:
        i, j = xi.get(repr(r[plan.x.name])), yi.get(repr(r[plan.y.name]))
        if i is not None and j is not None and isinstance(r.get("decided"), bool):
            se = _num(r.get("seeds_se"))
            sem[j, i] = np.nan if se is None else se
            undecided[j, i] = not r["decided"]
    return u, sem, undecided & np.isfinite(u)


def failed_cells(plan: MapPlan, rows: Sequence[dict]) -> list[tuple[int, int]]:
    """(row j, column i) of the grid points (spec seed) whose run failed or was cancelled, in the grid's order."""
    xi = {repr(v): i for i, v in enumerate(plan.x.values)}
    yi = {repr(v): j for j, v in enumerate(plan.y.values)}
    cells = [
        (yi[repr(r[plan.y.name])], xi[repr(r[plan.x.name])])
        for r in rows
        if r.get("stage") == GRID
        and r.get("seed") == plan.base_seed
        and r.get("state") in ("failed", "cancelled")
        and repr(r.get(plan.x.name)) in xi
        and repr(r.get(plan.y.name)) in yi
    ]
    return sorted(set(cells))


def map_png(plan: MapPlan, rows: Sequence[dict], bounds: Sequence[dict], path: Path, title: str = "") -> Path:
    """Draw ``map.png`` (see the module docstring)."""
    from matplotlib.colors import CenteredNorm
    from matplotlib.patches import Rectangle

    xa, ya = plan.x, plan.y
    xc, yc = plot_coords(xa.values, xa.log, xa.numeric), plot_coords(ya.values, ya.log, ya.numeric)
    u, _, undecided = grid_field(plan, rows)
    fig = new_figure((7.5, 5.6))
    ax = fig.subplots()
    finite = u[np.isfinite(u)]
    norm = CenteredNorm(
        vcenter=0.0, halfrange=float(np.max(np.abs(finite))) if finite.size and np.max(np.abs(finite)) > 0 else 1.0
    )
    xe, ye = _edges(xc), _edges(yc)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(u), cmap="RdBu_r", norm=norm, shading="flat")
    fig.colorbar(mesh, ax=ax, label="wall-band u_y, both walls (cm/s)")
    for j in range(len(yc)):
        for i in range(len(xc)):
            if undecided[j, i]:
                ax.add_patch(
                    Rectangle(
                        (xe[i], ye[j]),
                        xe[i + 1] - xe[i],
                        ye[j + 1] - ye[j],
                        fill=False,
                        hatch="///",
                        edgecolor="0.45",
                        lw=0,
                    )
                )
    for k, (j, i) in enumerate(failed_cells(plan, rows)):
        ax.add_patch(Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j], color="0.8", lw=0))
        ax.scatter(
            [xc[i]],
            [yc[j]],
            marker="*",
            s=70,
            c="tab:red",
            zorder=3,
            label="run failed (see map.md)" if k == 0 else None,
        )
    xi = {repr(v): i for i, v in enumerate(xa.values)}
    yi = {repr(v): j for j, v in enumerate(ya.values)}

    def coord(v: object, axis, index: dict) -> float:
        if not axis.numeric:
            return float(index[repr(v)])
        return math.log10(float(v)) if axis.log else float(v)  # type: ignore[arg-type]

    for kind, marker in MARKERS.items():
        pts = [
            (coord(r[xa.name], xa, xi), coord(r[ya.name], ya, yi))
            for r in rows
            if r.get("pattern") == kind and r.get("stage") == GRID and r.get("seed") == plan.base_seed
        ]
        if pts:
            px, py = zip(*pts, strict=True)
            style = {"c": "k"} if marker == "x" else {"facecolors": "none", "edgecolors": "k"}
            ax.scatter(px, py, marker=marker, s=36, linewidths=0.9, label=kind, **style)
    extra = [r for r in rows if r.get("stage") != GRID and _num(r.get("wall_band_uy_both")) is not None]
    if extra:
        ax.scatter(
            [coord(r[xa.name], xa, xi) for r in extra],
            [coord(r[ya.name], ya, yi) for r in extra],
            c=[r["wall_band_uy_both"] for r in extra],
            cmap="RdBu_r",
            norm=norm,
            s=14,
            edgecolors="0.3",
            linewidths=0.5,
            label="refinement / seeds",
        )
    if xa.numeric and ya.numeric:
        xv, yv = [float(v) for v in xa.values], [float(v) for v in ya.values]  # numeric axes
        for k, seg in enumerate(zero_line(xv, yv, u, log_x=xa.log, log_y=ya.log)):
            sx = np.log10(seg[:, 0]) if xa.log else seg[:, 0]
            sy = np.log10(seg[:, 1]) if ya.log else seg[:, 1]
            ax.plot(sx, sy, color="k", lw=1.4, label="u_y = 0 (grid, interpolated)" if k == 0 else None)
    rows_x = [b for b in bounds if b["kind"] == "wall_flow" and b["along"] == "x" and b["value"] is not None]
    labelled: set[bool] = set()
    for b in rows_x:
        bx, by = coord(b["value"], xa, xi), coord(b["fixed_value"], ya, yi)
        ends = [
            coord(b[k], xa, xi)
            for k in ("value_min", "value_max", "value_2se_lo", "value_2se_hi")
            if b.get(k) is not None
        ]
        lo, hi = min([bx, *ends]), max([bx, *ends])
        dec = bool(b.get("decided"))
        ax.errorbar(
            [bx],
            [by],
            xerr=[[bx - lo], [hi - bx]],
            fmt="D",
            color="tab:red",
            ms=5,
            capsize=3,
            mfc="tab:red" if dec else "white",
            label=None
            if dec in labelled
            else "crossing of the seeds' mean (± 2 SE, seeds' own)" + ("" if dec else ", undecided"),
        )
        labelled.add(dec)
    for axis, centres, setter, ticks in (
        (xa, xc, ax.set_xlabel, ax.set_xticks),
        (ya, yc, ax.set_ylabel, ax.set_yticks),
    ):
        label = axis.name + (" (log)" if axis.log else "")
        setter(label)
        ticks(centres, [f"{v:g}" if isinstance(v, float) else str(v) for v in axis.values])
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    if ax.get_legend_handles_labels()[0]:  # a map with no crossing has nothing to explain
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=4, frameon=False)
    ax.set_title(title or "regime map: hatched = undecided (|u_y| < 2 SE)", fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


COLLAPSE_AXES = (("Gamma", "Γ = Aω²/g"), ("drive_velocity", "Aω/√(gL)"), ("amplitude_over_d", "A/d̄"))


def collapse_png(maps: Sequence[tuple[str, Sequence[dict], dict]], path: Path) -> Path:
    """Draw ``collapse.png``: ``maps`` are (label, boundary points, info) with each point's ``fixed_value`` (the
    vertical coordinate), ``Gamma``, ``drive_velocity``, ``amplitude_over_d``, ``*_lo``/``*_hi`` (the error bar:
    the seeds' spread and ± 2 SE) and ``decided`` (filled marker; open: undecided); ``info`` has ``fixed_name`` and
    ``fixed_log``."""
    from matplotlib.ticker import NullFormatter

    fig = new_figure((11.0, 3.8))
    axes = fig.subplots(1, 3, sharey=True)
    fixed_names = sorted({str(info.get("fixed_name")) for _, _, info in maps})
    log_y = all(info.get("fixed_log") for _, _, info in maps)
    for ax, (key, label) in zip(axes, COLLAPSE_AXES, strict=True):
        for k, (name, pts, _) in enumerate(maps):
            pts = [p for p in pts if _num(p.get(key)) is not None and _num(p.get("fixed_value")) is not None]
            if not pts:
                continue
            xs = np.array([p[key] for p in pts], float)
            ys = np.array([p["fixed_value"] for p in pts], float)
            lo = np.array([p.get(f"{key}_lo", p[key]) for p in pts], float)
            hi = np.array([p.get(f"{key}_hi", p[key]) for p in pts], float)
            order = np.argsort(ys)
            ax.errorbar(
                xs[order],
                ys[order],
                xerr=[xs[order] - np.minimum(lo, xs)[order], np.maximum(hi, xs)[order] - xs[order]],
                fmt="-",
                capsize=2,
                color=f"C{k}",
                label=name,
            )
            dec = np.array([bool(p.get("decided", True)) for p in pts])
            ax.plot(xs[dec], ys[dec], "o", ms=4, color=f"C{k}")
            ax.plot(xs[~dec], ys[~dec], "o", ms=4, mfc="white", color=f"C{k}")
        ax.set_xlabel(label)
        if log_y:
            ax.set_yscale("log")
        rows_at = {float(p["fixed_value"]) for _, pts, _ in maps for p in pts if _num(p.get("fixed_value")) is not None}
        if len(rows_at) == 1:  # one row: give the axis some extent
            (v,) = rows_at
            ax.set_ylim(*((v / 2, v * 2) if log_y and v > 0 else (v - 1, v + 1)))
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())  # minor labels of a short log span overlap
    axes[0].set_ylabel(", ".join(fixed_names) + " at the boundary row")
    axes[0].legend(fontsize=6)
    fig.suptitle(
        "wall-flow boundaries (u_y = 0 along the drive) of several maps; open: undecided; bars: seeds' "
        "spread and ± 2 SE",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, path)
