"""Readings of a cycle-averaged field (``fields.nc``) along the paper's Fig. 3 sections, as the paper reads them.

The sections are the columns of :func:`shakerdeck.analysis.plots.section` at x = 0.3 L (horizontal velocity,
the paper's x = 30) and x = 0.1 L (vertical velocity, x = 10). Only cells with at least
:data:`~shakerdeck.analysis.plots.MIN_SAMPLES` samples below the free surface (``pattern.json``'s
``surface_height``) count: the *bed rows*. A band of rows is summarised by its count-weighted mean velocity
(cm/s) and standard error ``sqrt(Σ (n·sem)²) / Σ n`` × ``SEM_INFLATION``; it is *positive* (white in Fig. 3) or
*negative* (black) when its mean exceeds ``SIG_FACTOR`` standard errors (the significance rule of
``pattern.json``'s wall flow), else *neutral*.

* **White surface over black subsurface** (surface rolls, Fig. 3 left): at x = 0.3 L the top
  :data:`SURFACE_ROWS` bed rows are positive and the :data:`SURFACE_ROWS` rows beneath them negative.
* **Downward wall flow** (Fig. 3 right): at x = 0.1 L the bed rows from :data:`BOTTOM_SKIP` rows above the floor
  to the surface are negative.
* **Bottom layer** (Fig. 2, Fig. 3 left): at x = 0.3 L, the run of rows from the lowest bed row up whose u_x has
  the sign of the lowest row and is significant on its own; its thickness in rows (one cell ≈ one mean grain
  diameter). It *moves differently* when the :data:`SURFACE_ROWS` rows above it are of the opposite sign or
  neutral.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shakerdeck.analysis.patterns import SEM_INFLATION, SIG_FACTOR
from shakerdeck.analysis.plots import MIN_SAMPLES, SECTION_UX_FRACTION, SECTION_UY_FRACTION, section, section_x

SURFACE_ROWS = 3
BOTTOM_SKIP = 3

RULES = {
    "SURFACE_ROWS": SURFACE_ROWS,
    "BOTTOM_SKIP": BOTTOM_SKIP,
    "SIG_FACTOR": SIG_FACTOR,
    "SEM_INFLATION": SEM_INFLATION,
    "MIN_SAMPLES": MIN_SAMPLES,
}


@dataclass(frozen=True)
class Band:
    """Count-weighted mean (cm/s), its standard error (cm/s, inflated) and the number of rows it covers."""

    mean: float
    sem: float
    rows: int

    @property
    def sign(self) -> int:
        """+1 (white), −1 (black) or 0 (neutral / no data)."""
        if self.rows == 0 or not math.isfinite(self.mean):
            return 0
        err = self.sem if math.isfinite(self.sem) else 0.0
        if self.mean > SIG_FACTOR * err and self.mean != 0:
            return 1
        if self.mean < -SIG_FACTOR * err and self.mean != 0:
            return -1
        return 0

    def text(self) -> str:
        return f"{self.mean:+.2f} ± {self.sem:.2f} cm/s" if self.rows else "no data"


def band(v: np.ndarray, sem: np.ndarray, n: np.ndarray, rows: np.ndarray) -> Band:
    """Summary of the rows ``rows`` (indices) of a section ``v`` with errors ``sem`` and counts ``n``."""
    if len(rows) == 0:
        return Band(math.nan, math.nan, 0)
    w = n[rows].astype(float)
    total = float(w.sum())
    mean = float(np.sum(w * np.nan_to_num(v[rows])) / total)
    err = float(math.sqrt(np.sum((w * np.nan_to_num(sem[rows])) ** 2)) / total) * SEM_INFLATION
    return Band(mean, err, len(rows))


@dataclass(frozen=True)
class Column:
    """One section: row centres y (cm), velocity, its standard error (cm/s), counts; bed rows; the x (cm)."""

    x: float
    y: np.ndarray
    v: np.ndarray
    sem: np.ndarray
    n: np.ndarray
    bed: np.ndarray

    def band(self, rows: np.ndarray) -> Band:
        return band(self.v, self.sem, self.n, rows)


def column(ds, var: str, fraction: float, surface: float | None) -> Column:
    """The section of ``var`` at ``fraction`` of the width, with its bed rows (below ``surface``, cm)."""
    xs = section_x(ds, fraction)
    y, v = section(ds, var, xs)
    _, e = section(ds, f"{var}_sem", xs)
    _, n = section(ds, "count", xs)
    top = surface if surface is not None and math.isfinite(surface) else math.inf
    bed = np.nonzero((n >= MIN_SAMPLES) & (y < top) & np.isfinite(v))[0]
    return Column(xs, y, v, e, n, bed)


def surface_shades(ds, surface: float | None) -> dict:
    """Fig. 3 left: the top bed rows at x = 0.3 L and the rows beneath them; ``white_over_black``."""
    c = column(ds, "ux", SECTION_UX_FRACTION, surface)
    top = c.band(c.bed[-SURFACE_ROWS:])
    below = c.band(c.bed[-2 * SURFACE_ROWS : -SURFACE_ROWS])
    return {
        "x": c.x,
        "surface_band": top,
        "subsurface_band": below,
        "white_over_black": top.sign > 0 and below.sign < 0,
    }


def wall_shade(ds, surface: float | None) -> dict:
    """Fig. 3 right: u_y over the bed rows at x = 0.1 L (above the bottom rows); ``down`` when black."""
    c = column(ds, "uy", SECTION_UY_FRACTION, surface)
    b = c.band(c.bed[c.bed >= BOTTOM_SKIP])
    return {"x": c.x, "band": b, "down": b.sign < 0}


def bottom_layer(ds, surface: float | None) -> dict:
    """The bottom layer at x = 0.3 L: thickness in rows and cm, its mean u_x, the rows above it, ``different``."""
    c = column(ds, "ux", SECTION_UX_FRACTION, surface)
    h = float(ds.attrs.get("cell_cm", 1.0))
    if len(c.bed) == 0:
        return {
            "x": c.x,
            "rows": 0,
            "thickness_cm": 0.0,
            "layer": Band(math.nan, math.nan, 0),
            "above": Band(math.nan, math.nan, 0),
            "different": False,
            "cell_cm": h,
        }
    first = c.bed[0]
    sign = c.band(np.array([first])).sign
    rows: list[int] = []
    if sign != 0:
        for i in c.bed:
            if i != first + len(rows) or c.band(np.array([i])).sign != sign:
                break
            rows.append(i)
    rows_arr = np.array(rows, dtype=int)
    above = c.bed[c.bed > (rows_arr[-1] if len(rows) else first)][:SURFACE_ROWS]
    layer, over = c.band(rows_arr), c.band(above)
    return {
        "x": c.x,
        "rows": len(rows),
        "thickness_cm": len(rows) * h,
        "layer": layer,
        "above": over,
        "different": bool(rows) and over.sign != sign,
        "cell_cm": h,
    }
