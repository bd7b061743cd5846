"""``phases.png``: the phase-resolved picture at the walls. Top: the wall bands' mean u_y versus height per phase
bin (left, right) and the wall gaps versus phase; bottom: the bands' packing versus height per phase bin and the
net vertical transport split into the compression and expansion halves. Lengths cm, velocities cm/s."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shakerdeck.analysis.plots import MIN_SAMPLES, new_figure
from shakerdeck.analysis.wallband import SIDES, band_columns


def band_profiles(ds) -> tuple[np.ndarray, np.ndarray]:
    """``(uy, packing)``, each (2 walls, phase, y): per row, count-weighted u_y and mean packing of each band."""
    cols = band_columns(ds.sizes["x"])
    n = ds["count"].values.astype(float)
    uy = np.nan_to_num(ds["uy"].values)
    packing = ds["packing"].values
    u_out, p_out = [], []
    for side in SIDES:
        c = cols[side]
        w = n[:, :, c].sum(axis=2)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(w >= MIN_SAMPLES, (n[:, :, c] * uy[:, :, c]).sum(axis=2) / w, np.nan)
        u_out.append(u)
        p_out.append(np.nanmean(packing[:, :, c], axis=2))
    return np.array(u_out), np.array(p_out)


def phases_png(ds, summary: dict, path: Path, title: str = "") -> Path:
    """Draw ``phases.png`` from a phase-resolved dataset and its :func:`~shakerdeck.analysis.phase_summary`."""
    from matplotlib import colormaps

    K = int(ds.sizes["phase"])
    y = ds["y"].values
    surf = summary.get("surface_height")
    ytop = float(y[-1]) if len(y) else 1.0
    if surf is not None and math.isfinite(surf):
        ytop = min(ytop, 1.25 * surf + 4.0)
    u, p = band_profiles(ds)
    cmap = colormaps["twilight"]
    colors = [cmap((k + 0.5) / K) for k in range(K)]
    fig = new_figure((14, 8))
    axes = fig.subplots(2, 3)
    for j, side in enumerate(SIDES):
        for k in range(K):
            label = f"φ = {(k + 0.5) / K:.3g}"
            axes[0, j].plot(u[j, k], y, color=colors[k], lw=1.2, label=label)
            axes[1, j].plot(p[j, k], y, color=colors[k], lw=1.2)
        axes[0, j].axvline(0, color="0.6", lw=0.8)
        axes[0, j].set_xlabel(f"{side} wall band u_y (cm/s)")
        axes[1, j].set_xlabel(f"{side} wall band packing")
        for ax in (axes[0, j], axes[1, j]):
            ax.set_ylim(0, ytop)
            ax.set_ylabel("y (cm)")
            if surf is not None:
                ax.axhline(surf, color="tab:brown", ls="--", lw=0.8)
    axes[0, 0].legend(fontsize=7, ncol=2, loc="upper left", title="phase bin centre")
    phase = np.asarray(summary["phase_centre"])
    ax = axes[0, 2]
    for side, marker in zip(SIDES, ("o", "s"), strict=True):
        gap = np.array([np.nan if v is None else v for v in summary[side]["gap"]], dtype=float)
        ax.plot(phase, gap, marker=marker, label=f"{side} wall")
    ax.set_xlabel("drive phase (periods), x_wall = A sin 2πφ")
    ax.set_ylabel("mean gap at the wall, rows below the surface (cm)")
    ax.set_xlim(0, 1)
    ax.axvspan(0.25, 0.75, color="0.9", zorder=0, label="left wall moves out (expansion)")
    ax.legend(fontsize=8)
    ax = axes[1, 2]
    halves = ("compression", "expansion", "total")
    xpos = np.arange(len(halves))
    for j, side in enumerate(SIDES):
        tr = summary[side]["transport"]
        vals = [tr[h] for h in halves]
        errs = [tr[h + "_sem"] for h in halves]
        ax.bar(xpos + (j - 0.5) * 0.38, vals, 0.38, yerr=errs, label=f"{side} wall", capsize=3)
    ax.axhline(0, color="0.4", lw=0.8)
    ax.set_xticks(xpos, halves)
    ax.set_ylabel("net vertical transport in the wall band (cm per cycle)")
    ax.legend(fontsize=8)
    fig.suptitle(f"{title}  phase-resolved, {K} bins".strip(), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
