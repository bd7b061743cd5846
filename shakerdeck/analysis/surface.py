"""Free-surface heights of a time-averaged packing field (cm), by several definitions.

``φ(y)`` is the packing averaged over the columns; ``bulk`` the median of ``φ`` over the rows with
``φ >= ½ max φ``. The definitions (keys of ``pattern.json``'s ``surface_heights``):

* ``half_bulk_packing`` — where ``φ`` first falls below ``½ bulk`` above its maximum (linear interpolation
  between row centres). This is ``surface_height``, the one the rolls, wall bands and plots use.
* ``tenth_bulk_packing`` — the same with ``0.1 bulk``: the top of the dilute, fluidized layer.
* ``area_99`` — the height below which 99 % of the time-averaged grain area lies (interpolated within the row
  holding that fraction): the top of almost every grain, ballistic ones above it excluded.
* ``dense_equivalent`` — ``y_origin + (grain area per unit width) / bulk``: the height of a bed holding all
  grains at the bulk packing (independent of how dilute its top is).
"""

from __future__ import annotations

import math

import numpy as np

AREA_FRACTION = 0.99


def _profile(packing: np.ndarray) -> np.ndarray:
    return np.nanmean(packing, axis=1) if packing.size else np.zeros(0)


def _bulk(phi: np.ndarray) -> float:
    return float(np.median(phi[phi >= 0.5 * phi.max()]))


def _falls_below(y: np.ndarray, phi: np.ndarray, level: float) -> float:
    top = int(np.argmax(phi))
    for i in range(top, len(phi) - 1):
        if phi[i] >= level > phi[i + 1]:
            frac = (phi[i] - level) / (phi[i] - phi[i + 1])
            return float(y[i] + frac * (y[i + 1] - y[i]))
    h = y[1] - y[0] if len(y) > 1 else 1.0
    return float(y[-1] + 0.5 * h)


def surface_height(y: np.ndarray, packing: np.ndarray) -> tuple[float, float]:
    """``(surface_height, bulk_packing)``: where the column-averaged packing falls to half its bulk value (cm)."""
    phi = _profile(packing)
    if phi.size == 0 or not np.any(phi > 0):
        return float("nan"), 0.0
    bulk = _bulk(phi)
    return _falls_below(y, phi, 0.5 * bulk), bulk


def surface_heights(y: np.ndarray, packing: np.ndarray) -> dict[str, float | None]:
    """Every definition of the module docstring (cm; None where the field holds no grains)."""
    phi = _profile(packing)
    keys = ("half_bulk_packing", "tenth_bulk_packing", "area_99", "dense_equivalent")
    if phi.size == 0 or not np.any(phi > 0):
        return dict.fromkeys(keys)
    h = float(y[1] - y[0]) if len(y) > 1 else 1.0
    bulk = _bulk(phi)
    cum = np.cumsum(np.nan_to_num(phi))
    total = float(cum[-1])
    i = int(np.searchsorted(cum, AREA_FRACTION * total))
    below = float(cum[i - 1]) if i > 0 else 0.0
    frac = (AREA_FRACTION * total - below) / float(phi[i]) if phi[i] > 0 else 0.0
    y0 = float(y[0] - 0.5 * h)
    values = {
        "half_bulk_packing": _falls_below(y, phi, 0.5 * bulk),
        "tenth_bulk_packing": _falls_below(y, phi, 0.1 * bulk),
        "area_99": y0 + (i + frac) * h,
        "dense_equivalent": y0 + total * h / bulk,
    }
    return {k: (round(v, 3) if math.isfinite(v) else None) for k, v in values.items()}
