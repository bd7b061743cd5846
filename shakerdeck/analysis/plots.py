"""Pictures of the analysis: ``fig2.png`` (the field, like the paper's Fig. 2), ``sections.png``, the sweep
map ``fig3.png`` (like the paper's Fig. 3) and :func:`draw_field`, a small Fig. 2 panel drawn onto given axes
(the study's ``study.png``). Lengths cm, velocities cm/s, displacements cm per cycle."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

SECTION_UX_FRACTION = 0.3  # of the width: the paper's x = 30 (L = 100) for horizontal displacements
SECTION_UY_FRACTION = 0.1  # the paper's x = 10 for vertical displacements
MIN_SAMPLES = 5  # cells with fewer samples are not drawn
PANEL_ARROWS_ACROSS = 20  # draw_field: at most this many arrows across a small panel


def new_figure(figsize: tuple[float, float]):
    """A matplotlib Figure without pyplot (no GUI backend, nothing global to close)."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def section_x(ds, fraction: float) -> float:
    """x (cm, container frame) at ``fraction`` of the width from the left wall."""
    return float(ds.attrs.get("x_origin_cm", 0.0)) + fraction * float(ds.attrs.get("width_cm", 100.0))


def section(ds, var: str, x_at: float) -> tuple[np.ndarray, np.ndarray]:
    """``(y, values)`` of ``var`` in the column holding ``x_at`` (cm, container frame)."""
    x = ds["x"].values
    h = float(ds.attrs.get("cell_cm", x[1] - x[0] if len(x) > 1 else 1.0))
    col = int(np.clip(np.floor((x_at - (x[0] - 0.5 * h)) / h), 0, len(x) - 1))
    return ds["y"].values, ds[var].values[:, col]


def _ylim(ds, pattern: dict | None) -> float:
    surf = (pattern or {}).get("surface_height")
    y = ds["y"].values
    top = float(y[-1]) if len(y) else 1.0
    if surf is not None and math.isfinite(surf):
        return min(top + 0.5, 1.25 * surf + 4.0)
    return top


def masked_velocity(ds) -> tuple[np.ndarray, np.ndarray]:
    """Copies of ``ux``, ``uy`` (cm/s) with the cells of fewer than ``MIN_SAMPLES`` samples set to NaN."""
    ux, uy = ds["ux"].values.copy(), ds["uy"].values.copy()
    weak = ds["count"].values < MIN_SAMPLES
    ux[weak] = uy[weak] = np.nan
    return ux, uy


def _container(ax, x0: float, width: float, ytop: float, lw: float) -> None:
    """The container's walls and floor (container frame) up to ``ytop``."""
    ax.plot([x0, x0, x0 + width, x0 + width], [ytop, 0, 0, ytop], color="k", lw=lw)


def _rolls(ax, pattern: dict | None, ms: float, annotate: bool) -> None:
    """The rolls' centres (red: surface, blue: bulk), with their sense if ``annotate``."""
    for roll in (pattern or {}).get("rolls") or []:
        cx, cy = roll["centre"]
        ax.plot(cx, cy, marker="o", color="tab:red" if roll.get("kind") == "surface" else "tab:blue", ms=ms)
        if annotate:
            ax.annotate(f"{roll['sense']}", (cx, cy), textcoords="offset points", xytext=(4, 4), fontsize=8)


def draw_field(ax, ds, pattern: dict | None, max_arrows_across: int = PANEL_ARROWS_ACROSS) -> float:
    """Draw a field onto the axes ``ax`` as a small Fig. 2 panel: arrows of ``(ux, uy)`` over the bed, every
    n-th cell so that at most ``max_arrows_across`` fit across, scaled to their 95th-percentile speed (given in
    the corner, cm/s), with the container, the free surface and the rolls' centres. Returns that speed."""
    x, y = ds["x"].values, ds["y"].values
    ux, uy = masked_velocity(ds)
    pattern = pattern or {}
    h = float(ds.attrs.get("cell_cm", x[1] - x[0] if len(x) > 1 else 1.0))
    x0 = float(ds.attrs.get("x_origin_cm", 0.0))
    width = float(ds.attrs.get("width_cm", len(x) * h))
    surf = pattern.get("surface_height")
    top = float(y[-1]) + 0.5 * h if len(y) else 1.0
    ytop = min(top, 1.2 * surf + 2 * h) if isinstance(surf, int | float) and math.isfinite(surf) else top
    step = max(1, math.ceil(len(x) / max_arrows_across))
    rows, cols = np.arange(0, len(y), step), np.arange(step // 2, len(x), step)
    sub_u, sub_v = ux[np.ix_(rows, cols)], uy[np.ix_(rows, cols)]
    keep = y[rows] <= ytop
    sub_u, sub_v = sub_u[keep], sub_v[keep]
    X, Y = np.meshgrid(x[cols], y[rows][keep])
    speed = np.hypot(sub_u, sub_v)
    ref = float(np.nanpercentile(speed, 95)) if np.isfinite(speed).any() else 1.0
    ref = ref if ref > 0 else 1.0
    ax.quiver(X, Y, sub_u, sub_v, angles="xy", scale_units="xy", scale=ref / (0.9 * step * h), width=0.006)
    _container(ax, x0, width, ytop, lw=1.0)
    if isinstance(surf, int | float) and math.isfinite(surf):
        ax.axhline(surf, color="tab:brown", lw=0.6, ls="--")
    _rolls(ax, pattern, ms=3, annotate=False)
    ax.text(0.99, 0.99, f"{ref:.2g} cm/s", ha="right", va="top", fontsize=6, transform=ax.transAxes)
    ax.set_xlim(x0 - h, x0 + width + h)
    ax.set_ylim(-h, ytop)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=6)
    return ref


def fig2(ds, pattern: dict | None, path: Path, title: str = "") -> Path:
    """Arrows of the cycle-averaged field over the container, with the bed's outline (half-bulk packing)."""
    x = ds["x"].values
    y = ds["y"].values
    ux, uy = masked_velocity(ds)
    h = float(ds.attrs.get("cell_cm", 1.0))
    width = float(ds.attrs.get("width_cm", len(x) * h))
    x0 = float(ds.attrs.get("x_origin_cm", 0.0))
    ytop = _ylim(ds, pattern)
    fig = new_figure((8, 8 * max(0.3, min(1.5, ytop / width))))
    ax = fig.subplots()
    speed = np.hypot(ux, uy)
    surf = (pattern or {}).get("surface_height")
    if surf is not None and np.isfinite(speed[y < surf]).any():
        speed = speed[y < surf]  # arrow scale from the bed, not from the few grains flying above it
    ref = float(np.nanpercentile(speed, 95)) if np.isfinite(speed).any() else 1.0
    ref = ref if ref > 0 else 1.0
    X, Y = np.meshgrid(x, y)
    above = surf < Y if surf is not None else np.zeros(X.shape, bool)
    kw = {"angles": "xy", "scale_units": "xy", "scale": ref / (1.2 * h), "width": 0.0025}
    q = ax.quiver(X, Y, np.where(above, np.nan, ux), np.where(above, np.nan, uy), **kw)
    if above.any():  # dilute grains above the free surface: few samples, drawn light
        ax.quiver(X, Y, np.where(above, ux, np.nan), np.where(above, uy, np.nan), color="0.65", **kw)
    ax.quiverkey(q, 0.85, 1.02, ref, f"{ref:.3g} cm/s", labelpos="E", coordinates="axes")
    packing = ds["packing"].values
    bulk = (pattern or {}).get("bulk_packing") or 0.0
    if bulk > 0 and packing.shape[0] > 2 and packing.shape[1] > 2:
        from scipy.ndimage import uniform_filter

        smooth = uniform_filter(packing, size=3, mode="nearest")  # the outline, not single-cell specks
        ax.contour(X, Y, smooth, levels=[0.5 * bulk], colors="0.4", linewidths=1.0)
    _container(ax, x0, width, ytop, lw=1.5)
    _rolls(ax, pattern, ms=6, annotate=True)
    ax.set_xlim(x0 - 2, x0 + width + 2)
    ax.set_ylim(float(ds["y"].values[0]) - 0.5 * h - 1, ytop)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm, container frame)")
    ax.set_ylabel("y (cm)")
    label = (pattern or {}).get("pattern", "")
    ax.set_title(f"{title}  pattern: {label}".strip(), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path


def sections(ds, pattern: dict | None, path: Path, title: str = "") -> Path:
    """Horizontal velocity vs height at x = 0.3 L and vertical velocity at x = 0.1 L (the paper's x = 30, 10)."""
    fig = new_figure((8, 5))
    axes = fig.subplots(1, 2, sharey=True)
    ytop = _ylim(ds, pattern)
    for ax, var, frac, lab in (
        (axes[0], "ux", SECTION_UX_FRACTION, "u_x"),
        (axes[1], "uy", SECTION_UY_FRACTION, "u_y"),
    ):
        xs = section_x(ds, frac)
        y, v = section(ds, var, xs)
        _, e = section(ds, var + "_sem", xs)
        _, n = section(ds, "count", xs)
        v = np.where(n >= MIN_SAMPLES, v, np.nan)
        ax.axvline(0, color="0.6", lw=0.8)
        ax.errorbar(v, y, xerr=e, fmt="o-", ms=3, lw=1, capsize=0)
        ax.set_xlabel(f"{lab} at x = {xs:g} cm (cm/s)")
        surf = (pattern or {}).get("surface_height")
        if surf is not None:
            ax.axhline(surf, color="tab:brown", ls="--", lw=0.8, label="surface")
            ax.legend(loc="lower right", fontsize=8)
    axes[0].set_ylabel("y (cm)")
    axes[0].set_ylim(0, ytop)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path


NO_DATA = "#cfe0f0"  # background of Fig. 3 map cells without enough samples (white and black are data)


def _log_edges(g: np.ndarray) -> np.ndarray:
    """Cell edges on a log axis around the (decreasing) γ_n values ``g``."""
    if len(g) == 1:
        return np.array([g[0] * 1.2, g[0] / 1.2])
    lg = np.log(g)
    mids = 0.5 * (lg[1:] + lg[:-1])
    return np.exp(np.concatenate([[lg[0] + (lg[0] - mids[0])], mids, [lg[-1] - (mids[-1] - lg[-1])]]))


def _map_grid(sets: Sequence, var: str, frac: float, yc: np.ndarray) -> np.ndarray:
    """Displacement per cycle (cm) of ``var`` in the column at ``frac`` L, one column per dataset, on ``yc``."""
    grid = np.full((len(yc), len(sets)), np.nan)
    for j, ds in enumerate(sets):
        y, v = section(ds, var, section_x(ds, frac))
        _, n = section(ds, "count", section_x(ds, frac))
        v = np.where(n >= MIN_SAMPLES, v, np.nan) * float(ds.attrs.get("period_s", 1.0))
        grid[:, j] = np.interp(yc, y, v, left=np.nan, right=np.nan)
    return grid


def fig3(
    gammas: Sequence[float],
    datasets: Sequence,
    path: Path,
    surfaces: Sequence[float | None] = (),
    lines: dict[str, list[tuple[float, str]]] | None = None,
    paper: dict[str, float] | None = None,
    dpi: int = 120,
) -> Path:
    """The paper's Fig. 3 over a sweep: grey-scale maps of the horizontal displacement per cycle at x = 0.3 L
    (left) and the vertical at x = 0.1 L (right; the paper's x = 30 and 10 for L = 100) versus height, γ_n
    decreasing on a log axis; white = positive (right, up), black = negative.

    The grey scale is set by the bed (98th percentile of |displacement| below the highest free surface: the few
    grains flying above it would wash the bed out to mid-grey); cells without enough samples are pale blue (no
    data); the height is cut at 1.5 × the highest surface. ``surfaces``: the free surface of each point (cyan);
    ``lines``: panel (``ux`` / ``uy``) → ``(γ_n, linestyle)`` of detected transitions (red vertical lines);
    ``paper``: panel → the paper's γ_n of that transition (orange).
    """
    order = sorted(range(len(gammas)), key=lambda i: -float(gammas[i]))
    g = np.asarray(gammas, dtype=float)[order]
    sets = [datasets[i] for i in order]
    h = min(float(ds.attrs.get("cell_cm", 1.0)) for ds in sets)
    ymax = max(float(ds["y"].values[-1]) for ds in sets)
    yedges = np.arange(0.0, ymax + h, h)
    yc = 0.5 * (yedges[1:] + yedges[:-1])
    gedges = _log_edges(g)
    surf = (
        np.asarray([np.nan if v is None else v for v in surfaces], dtype=float)[order]
        if len(surfaces)
        else np.full(len(g), np.nan)
    )
    fig = new_figure((11, 5))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, var, frac, lab in (
        (axes[0], "ux", SECTION_UX_FRACTION, "horizontal"),
        (axes[1], "uy", SECTION_UY_FRACTION, "vertical"),
    ):
        grid = _map_grid(sets, var, frac, yc)
        bed = grid[yc < float(np.nanmax(surf)), :] if np.isfinite(surf).any() else grid
        vals = np.abs(bed[np.isfinite(bed)])
        vmax = float(np.percentile(vals, 98)) if vals.size else 1.0
        mesh = ax.pcolormesh(gedges, yedges, grid, cmap="gray", vmin=-vmax, vmax=vmax or 1.0, shading="flat")
        ax.set_facecolor(NO_DATA)
        ax.set_xscale("log")
        ax.set_xlim(gedges[0], gedges[-1])  # decreasing γ_n to the right
        if np.isfinite(surf).any():
            ax.set_ylim(0.0, min(ymax, 1.5 * float(np.nanmax(surf))))
        ax.plot(g, surf, "c.-", lw=0.8, label="surface (half bulk packing)")
        for gamma, style in (lines or {}).get(var, []):
            ax.axvline(gamma, color="tab:red", ls=style, lw=1.4)
        if paper and var in paper:
            ax.axvline(paper[var], color="tab:orange", ls="-", lw=0.8, alpha=0.8)
        xs = section_x(sets[0], frac)
        ax.set_title(f"{lab} displacement per cycle at x = {xs:g} cm", fontsize=10)
        ax.set_xlabel("γ_n (decreasing)")
        fig.colorbar(mesh, ax=ax, label="cm per cycle")
    axes[0].set_ylabel("y (cm)")
    axes[0].legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return path
