"""Plot helpers in the matplotlib way: each draws onto ``ax`` when one is given (and touches no other figure), else
onto the axes of a new pyplot figure, and returns the axes it drew on. The methods ``Analysis.plot_field``,
``Analysis.plot_profile``, ``SweepAnalysis.plot`` and ``RunFolder.plot_thermo`` call these. Units cgs."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shakerdeck.errors import UserError

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr
    from matplotlib.axes import Axes

#: axis labels (with units) of the quantities the helpers plot
LABELS = {
    "gamma_n": "γ_n (dyn·s/cm²)",
    "B": "B (s)",
    "amplitude": "A (cm)",
    "frequency": "f (Hz)",
    "mu": "μ",
    "gamma_s": "γ_s (1/s)",
    "surface_height": "surface height (cm)",
    "wall_band_uy": "wall-band u_y (cm/s)",
    "n_bulk_rolls": "bulk rolls",
    "n_surface_rolls": "surface rolls",
    "ux": "u_x (cm/s)",
    "uy": "u_y (cm/s)",
    "packing": "packing (area fraction)",
    "Time": "t (s)",
    "c_ke_grains": "kinetic energy of the grains (erg)",
    "v_wall_x": "wall x (cm)",
    "v_y_max": "highest grain y (cm)",
}
#: knobs plotted on a log axis
LOG_KNOBS = {"gamma_n", "B", "gamma_s"}


def axes(ax: Axes | None) -> Axes:
    """``ax`` itself, or the axes of a new pyplot figure (shown by Jupyter's inline backend)."""
    if ax is not None:
        if not hasattr(ax, "quiver") or not hasattr(ax, "figure"):
            raise UserError(f"ax= must be a matplotlib Axes (got {type(ax).__name__})")
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots(layout="constrained")[1]


def _numeric(table: pd.DataFrame) -> list[str]:
    import pandas as pd

    return [str(c) for c in table.columns if pd.api.types.is_numeric_dtype(table[c])]


def bulk(ds: xr.Dataset, pattern: dict[str, Any] | None) -> np.ndarray:
    """The cells of the bed: sampled, and below the free surface where the pattern gives one (a mask ``(y, x)``)."""
    filled = ds["count"].values > 0
    surface = (pattern or {}).get("surface_height")
    if isinstance(surface, int | float) and math.isfinite(surface):
        below = (ds["y"].values < surface)[:, None]
        if (filled & below).any():
            return filled & below
    return filled


def min_samples(ds: xr.Dataset, pattern: dict[str, Any] | None, min_count: int | None = None) -> float:
    """Cells with fewer samples than this are left out: ``min_count``, default a quarter of the median count of the
    bed's cells (so a short run still shows its bed, and the few samples of the grains thrown above it do not)."""
    if min_count is not None:
        if isinstance(min_count, bool) or not isinstance(min_count, int | np.integer) or min_count < 1:
            raise UserError(f"min_count= must be a whole number of samples >= 1 (got {min_count!r})")
        return float(min_count)
    counts = ds["count"].values[bulk(ds, pattern)]
    return max(1.0, 0.25 * float(np.median(counts))) if counts.size else 1.0


def drawn(ds: xr.Dataset, pattern: dict[str, Any] | None, min_count: int | None = None) -> np.ndarray:
    """The cells a plot shows (a mask ``(y, x)``): at least :func:`min_samples` samples, and (where the fields
    have a packing) a packing of at least a fifth of the bed's median, so the dilute gas of grains thrown above
    the bed, each cell seen once or twice, does not cover the flow."""
    keep = ds["count"].values >= min_samples(ds, pattern, min_count)
    if "packing" in ds.data_vars:
        packing = ds["packing"].values
        bed = packing[bulk(ds, pattern)]
        if bed.size:
            keep &= packing >= 0.2 * float(np.median(bed))
    return keep


def field(
    ds: xr.Dataset,
    pattern: dict[str, Any] | None,
    ax: Axes | None = None,
    *,
    background: str | None = "packing",
    min_count: int | None = None,
) -> Axes:
    """The cycle-averaged velocity as arrows (in the cells :func:`drawn` keeps, arrows
    scaled to the 90th-percentile speed of the bed's cells, :func:`bulk`; the key in cm/s), the container, the
    free surface and the rolls' centres, over ``background`` (a variable of ``ds`` in grey, e.g. ``packing`` or
    ``count``; None: none)."""
    if background is not None and background not in ds.data_vars:
        raise UserError(
            f"background= must be a variable of the fields ({', '.join(map(str, ds.data_vars))}) or None "
            f"(got {background!r})"
        )
    count = ds["count"].values
    keep = drawn(ds, pattern, min_count)
    ax = axes(ax)
    x, y = ds["x"].values, ds["y"].values
    h = float(ds.attrs.get("cell_cm", x[1] - x[0] if len(x) > 1 else 1.0))
    x0 = float(ds.attrs.get("x_origin_cm", 0.0))
    width = float(ds.attrs.get("width_cm", len(x) * h))
    if background is not None:
        values = np.where(count > 0, ds[background].values, np.nan)
        top = float(np.nanmax(values)) if np.isfinite(values).any() else 1.0
        ax.pcolormesh(x, y, values, cmap="Greys", shading="nearest", vmin=0.0, vmax=top if top > 0 else 1.0)
    ux, uy = np.where(keep, ds["ux"].values, np.nan), np.where(keep, ds["uy"].values, np.nan)
    speed = np.where(bulk(ds, pattern), np.hypot(ux, uy), np.nan)
    ref = float(np.nanpercentile(speed, 90)) if np.isfinite(speed).any() else 0.0
    ref = ref if ref > 0 else 1.0
    X, Y = np.meshgrid(x, y)
    q = ax.quiver(X, Y, ux, uy, angles="xy", scale_units="xy", scale=ref / (0.9 * h), color="tab:red", width=0.005)
    ax.quiverkey(q, 0.9, 0.96, ref, f"{ref:.2g} cm/s", labelpos="W", coordinates="axes", fontproperties={"size": 8})
    surface = (pattern or {}).get("surface_height")
    filled_top = float(y[keep.any(axis=1)].max()) + h if keep.any() else float(y[-1]) if len(y) else 1.0
    ytop = filled_top
    if isinstance(surface, int | float) and math.isfinite(surface):
        ax.axhline(surface, color="tab:brown", lw=0.8, ls="--")
        ytop = max(ytop, surface + 2 * h)
    ax.plot([x0, x0, x0 + width, x0 + width], [ytop, 0, 0, ytop], color="k", lw=1.2)
    for roll in (pattern or {}).get("rolls") or []:
        cx, cy = roll["centre"]
        ax.plot(cx, cy, marker="o", ms=5, color="tab:orange" if roll.get("kind") == "surface" else "tab:blue")
    ax.set_xlim(x0 - h, x0 + width + h)
    ax.set_ylim(-h, ytop)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (cm, container frame)")
    ax.set_ylabel("y (cm)")
    return ax


def profile(
    ds: xr.Dataset,
    pattern: dict[str, Any] | None,
    var: str = "uy",
    x: float | None = None,
    ax: Axes | None = None,
    *,
    min_count: int | None = None,
) -> Axes:
    """``var`` against height in the column of cells that holds ``x`` (cm, container frame; default the paper's
    sections: x = 0.1 L for ``uy``, 0.3 L otherwise), with its standard error as a band where the fields have one;
    only the cells :func:`drawn` keeps."""
    from shakerdeck.analysis.plots import SECTION_UX_FRACTION, SECTION_UY_FRACTION, section, section_x

    if var not in ds.data_vars:
        raise UserError(f"var= must be a variable of the fields ({', '.join(map(str, ds.data_vars))}) (got {var!r})")
    if x is None:
        x = section_x(ds, SECTION_UY_FRACTION if var == "uy" else SECTION_UX_FRACTION)
    elif isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
        raise UserError(f"x= must be a position in cm (got {x!r})")
    ax = axes(ax)
    y, values = section(ds, var, float(x))
    _, keep = section(ds.assign(_drawn=(("y", "x"), drawn(ds, pattern, min_count))), "_drawn", float(x))
    values = np.where(keep, values, np.nan)
    (line,) = ax.plot(values, y, marker=".", label=f"{var} at x = {x:.3g} cm")
    if f"{var}_sem" in ds.data_vars:
        _, sem = section(ds, f"{var}_sem", float(x))
        ax.fill_betweenx(y, values - sem, values + sem, color=line.get_color(), alpha=0.25, lw=0)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(LABELS.get(var, var))
    ax.set_ylabel("y (cm)")
    return ax


def _wall_band_uy(folder: Path, rundir: str) -> tuple[float, float]:
    """The wall bands' mean u_y and its standard error (cm/s) of one run of a sweep table (NaN if unreadable)."""
    path = (folder / rundir / "analysis" / "pattern.json").resolve()
    try:
        both = (json.loads(path.read_text()).get("wall_band_uy") or {}).get("both") or {}
        return float(both.get("mean", math.nan)), float(both.get("sem", math.nan))
    except (OSError, ValueError, TypeError):
        return math.nan, math.nan


def sweep(
    table: pd.DataFrame, folder: Path, y: str = "wall_band_uy", x: str | None = None, ax: Axes | None = None
) -> Axes:
    """A column of a sweep table against the swept knob (default: the first knob that varies, else γ_n);
    ``y = "wall_band_uy"`` reads each run's wall-band u_y and draws its standard error as error bars."""
    knobs = list(table.columns[1 : list(table.columns).index("state")]) if "state" in table.columns else ["gamma_n"]
    if x is None:
        x = next((k for k in knobs if table[k].nunique() > 1), knobs[0])
    numeric = _numeric(table)
    if x not in table.columns:
        raise UserError(f"x= must be a column of sweep.csv ({', '.join(numeric)}) (got {x!r})")
    if y != "wall_band_uy" and y not in numeric:
        raise UserError(
            f"y= must be 'wall_band_uy' or a numeric column of sweep.csv ({', '.join(numeric)}) (got {y!r})"
        )
    ax = axes(ax)
    order = table.sort_values(x)
    if y == "wall_band_uy":
        bands = [_wall_band_uy(folder, str(r)) for r in order["rundir"]]
        ax.errorbar(order[x], [b[0] for b in bands], yerr=[b[1] for b in bands], fmt="o-", capsize=3)
        ax.axhline(0.0, color="0.6", lw=0.8)
    else:
        ax.plot(order[x], order[y], "o-")
    if x in LOG_KNOBS:
        ax.set_xscale("log")
    ax.set_xlabel(LABELS.get(x, x))
    ax.set_ylabel(LABELS.get(y, y))
    return ax


def thermo(table: pd.DataFrame, column: str = "c_ke_grains", ax: Axes | None = None) -> Axes:
    """A column of a run's thermo output against time (s), the averaged cycles shaded."""
    numeric = [c for c in _numeric(table) if c != "Time"]
    if column not in numeric:
        raise UserError(f"column= must be a numeric thermo column ({', '.join(numeric)}) (got {column!r})")
    ax = axes(ax)
    ax.plot(table["Time"], table[column])
    averaged = table.loc[table["phase"] == "average", "Time"] if "phase" in table.columns else None
    if averaged is not None and len(averaged):
        ax.axvspan(float(averaged.min()), float(averaged.max()), color="0.9", zorder=0, label="averaged")
    ax.set_xlabel(LABELS["Time"])
    ax.set_ylabel(LABELS.get(column, column))
    return ax
