"""The report's figures, drawn from the analysed runs (their ``fig2.png`` and ``fields.nc`` readings).

* ``fig2.png`` — the Fig. 2 runs' own ``analysis/fig2.png`` as panels in the paper's order (γ_n decreasing, left to
  right, top to bottom), each titled with γ_n and its pattern label.
* ``fig3.png`` — the paper's Fig. 3: horizontal displacement per cycle at x = 0.3 L (left) and vertical at
  x = 0.1 L (right) versus height, γ_n decreasing on a log axis, white positive, black negative; the transitions
  as vertical lines (dashed: from pattern.json, dotted: from the sections), the free surface as a cyan line; cells
  without enough samples are left pale blue (no data), the height is cut at 1.5 × the highest surface.
* ``sections.png`` — the Fig. 2 runs' sections overlaid (u_x at x = 0.3 L, u_y at x = 0.1 L, cm/s).
* ``averaging.png`` — Fig. 2 at the highest γ_n averaged over one period and over half periods, side by side.

Velocities cm/s, displacements cm per drive period, lengths cm.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shakerdeck.analysis.plots import (
    MIN_SAMPLES,
    SECTION_UX_FRACTION,
    SECTION_UY_FRACTION,
    fig3,
    new_figure,
    section,
    section_x,
)
from shakerdeck.reproduction.readings import RunReading

DPI = 110
TITLE_PX = 22  # title font size of the pasted panels (pixels)


def frame_title(f: RunReading) -> str:
    """``γ_n = …: pattern (b bulk, s surface rolls), wall flow L/R``."""
    p = f.pattern
    wf = p.get("wall_flow") or {}
    return (
        f"γ_n = {f.gamma_n:g}: {p.get('pattern')} ({p.get('n_bulk_rolls')} bulk, {p.get('n_surface_rolls')} "
        f"surface), walls {wf.get('left')}/{wf.get('right')}"
    )


def panels(images: Sequence[tuple[Path, str]], path: Path, ncols: int = 2) -> Path | None:
    """PNG ``images`` (path, title) pasted into one PNG of ``ncols`` columns, left→right, top→bottom, each under
    its title (the images keep their own pixels: no resampling)."""
    from matplotlib import font_manager
    from PIL import Image, ImageDraw, ImageFont

    images = [(p, t) for p, t in images if p.is_file()]
    if not images:
        return None
    tiles = [Image.open(p).convert("RGB") for p, _ in images]
    font = ImageFont.truetype(font_manager.findfont("DejaVu Sans"), TITLE_PX)
    w = max(t.width for t in tiles)
    lines = [textwrap.wrap(title, max(20, int(w / (0.55 * TITLE_PX)))) for _, title in images]
    head = (max(len(x) for x in lines) + 1) * int(1.3 * TITLE_PX)
    h = max(t.height for t in tiles) + head
    ncols = min(ncols, len(tiles))
    nrows = math.ceil(len(tiles) / ncols)
    sheet = Image.new("RGB", (ncols * w, nrows * h), "white")
    draw = ImageDraw.Draw(sheet)
    for k, (tile, text) in enumerate(zip(tiles, lines, strict=True)):
        x0, y0 = (k % ncols) * w, (k // ncols) * h
        for i, line in enumerate(text):
            draw.text((x0 + 10, y0 + 6 + i * int(1.3 * TITLE_PX)), line, fill="black", font=font)
        sheet.paste(tile, (x0 + (w - tile.width) // 2, y0 + head))
    sheet.save(path)
    return path


def fig2_panels(frames: Sequence[RunReading], path: Path) -> Path | None:
    """The Fig. 2 runs' ``analysis/fig2.png`` in the paper's order, titled with their pattern labels."""
    ordered = sorted(frames, key=lambda f: -f.gamma_n)
    return panels([(f.rundir / "analysis" / "fig2.png", frame_title(f)) for f in ordered], path)


def averaging_panels(period: RunReading, half: RunReading | None, path: Path, half_dir: str) -> Path | None:
    """Fig. 2 of one run averaged over periods and over half periods (when that analysis exists)."""
    images = [(period.rundir / "analysis" / "fig2.png", "period averaging: " + frame_title(period))]
    if half is not None:
        images.append((half.rundir / half_dir / "fig2.png", "half-period averaging: " + frame_title(half)))
    return panels(images, path)


def fig3_map(
    frames: Sequence[RunReading],
    fields: dict,
    path: Path,
    lines: dict[str, list[tuple[float, str]]],
    paper: dict[str, float],
) -> Path | None:
    """The grey-scale maps of Fig. 3 over ``frames`` (their fields in ``fields``, by run folder): the sweep's own
    drawing, :func:`shakerdeck.analysis.plots.fig3`.

    ``lines``: panel (``ux`` / ``uy``) → ``(γ_n, linestyle)`` of the detected transitions; ``paper``: panel → the
    paper's γ_n of that transition.
    """
    if not frames:
        return None
    return fig3(
        [f.gamma_n for f in frames],
        [fields[f.rundir] for f in frames],
        path,
        surfaces=[f.pattern.get("surface_height") for f in frames],
        lines=lines,
        paper=paper,
        dpi=DPI,
    )


def sections_overlay(frames: Sequence[RunReading], fields: dict, path: Path) -> Path | None:
    """u_x at x = 0.3 L and u_y at x = 0.1 L versus height for each of ``frames`` (one line per γ_n)."""
    fs = sorted(frames, key=lambda f: -f.gamma_n)
    if not fs:
        return None
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    fig = new_figure((10, 5))
    axes = fig.subplots(1, 2, sharey=True)
    top = 0.0
    for k, f in enumerate(fs):
        ds = fields[f.rundir]
        colour = cmap(k / max(1, len(fs) - 1))
        for ax, var, frac in ((axes[0], "ux", SECTION_UX_FRACTION), (axes[1], "uy", SECTION_UY_FRACTION)):
            y, v = section(ds, var, section_x(ds, frac))
            _, n = section(ds, "count", section_x(ds, frac))
            ax.plot(np.where(n >= MIN_SAMPLES, v, np.nan), y, "-", color=colour, lw=1.2, label=f"{f.gamma_n:g}")
        s = f.pattern.get("surface_height")
        top = max(top, 1.3 * s if s else float(ds["y"].values[-1]))
    for ax, lab, frac in ((axes[0], "u_x", SECTION_UX_FRACTION), (axes[1], "u_y", SECTION_UY_FRACTION)):
        ax.axvline(0, color="0.6", lw=0.8)
        ax.set_xlabel(f"{lab} at x = {frac:g} L (cm/s)")
    axes[0].set_ylim(0, top)
    axes[0].set_ylabel("y (cm)")
    axes[1].legend(title="γ_n", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path
