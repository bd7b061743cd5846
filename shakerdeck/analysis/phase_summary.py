"""The numbers of ``phases.json``: per wall and phase bin, the wall band's mean u_y and packing and the wall gap,
and the band's net vertical transport split into the wall's compression and expansion halves. Units cgs.

* Band: the cells of ``wall_flow`` (:mod:`shakerdeck.analysis.wallband`: ``WALL_BAND`` columns, rows from
  ``BOTTOM_SKIP`` up to the surface). ``uy[k]``: count-weighted mean u_y of the band in bin k (cm/s), ``uy_sem``
  its standard error with samples taken as independent; ``packing[k]``: mean packing of the band cells.
* ``gap[k]``: the mean over the rows below the surface (all of them, the floor's included) of the wall gap
  (cm; rows without grains in the bin left out).
* Transport (cm per cycle): the mean vertical displacement of a band grain during the part of the cycle in which
  the wall moves towards the bed (``compression``), away from it (``expansion``), and over the whole cycle
  (``total``): ``Σ_k c_k uy[k] T/K`` with ``c_k`` the bin's compression fraction (``1 − c_k`` for expansion).
  ``total / T`` is a mean velocity comparable with ``wall_band_uy`` (the two differ by how the bins weight the
  phases: every bin counts equally here, every sample there). ``*_sem``: from ``uy_sem`` (independent samples).
"""

from __future__ import annotations

import math

import numpy as np

from shakerdeck.analysis.wallband import SIDES, band_columns, band_rows


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def phase_summary(ds, surface: float) -> dict:
    """``phases.json`` from a phase-resolved dataset (:mod:`shakerdeck.analysis.phases`) and the surface (cm)."""
    K = int(ds.sizes["phase"])
    period = float(ds.attrs["period_s"])
    y = ds["y"].values
    rows = band_rows(y, surface) if math.isfinite(surface) else np.arange(0)
    below = np.nonzero(y < surface)[0] if math.isfinite(surface) else np.arange(0)
    cols = band_columns(ds.sizes["x"])
    uy = ds["uy"].values
    sem = ds["uy_sem"].values
    n = ds["count"].values.astype(float)
    packing = ds["packing"].values
    out: dict = {
        "n_phases": K,
        "frames_per_period": int(ds.attrs["frames_per_period"]),
        "surface_height": _finite(surface),
        "phase_centre": [float(v) for v in ds["phase_centre"].values],
        "wall_x_cm": [float(v) for v in ds["wall_x"].values],
        "wall_velocity_cm_s": [float(v) for v in ds["wall_velocity"].values],
        "units": {"uy": "cm/s", "packing": "1", "gap": "cm", "transport": "cm per cycle", "transport_velocity": "cm/s"},
    }
    for side in SIDES:
        c = cols[side]
        w = n[:, rows][:, :, c]
        wsum = w.sum(axis=(1, 2))
        with np.errstate(invalid="ignore", divide="ignore"):
            band_uy = np.sum(w * np.nan_to_num(uy[:, rows][:, :, c]), axis=(1, 2)) / wsum
            band_se = np.sqrt(np.sum((w * np.nan_to_num(sem[:, rows][:, :, c])) ** 2, axis=(1, 2))) / wsum
            band_phi = np.nanmean(packing[:, rows][:, :, c], axis=(1, 2)) if len(rows) else np.full(K, np.nan)
        gap = ds["gap"].sel(wall=side).values[:, below]
        with np.errstate(invalid="ignore"):
            mean_gap = np.array([np.nanmean(g) if np.isfinite(g).any() else np.nan for g in gap])
        comp = ds["compression"].sel(wall=side).values
        dt = period / K
        ok = np.isfinite(band_uy)
        u, e = np.where(ok, band_uy, 0.0), np.where(np.isfinite(band_se), band_se, 0.0)
        transport = {}
        for half, frac in (("compression", comp), ("expansion", 1.0 - comp), ("total", np.ones(K))):
            transport[half] = float(np.sum(frac * u) * dt)
            transport[half + "_sem"] = float(math.sqrt(np.sum((frac * e) ** 2)) * dt)
        transport["velocity_total"] = transport["total"] / period
        transport["bins_without_samples"] = int((~ok).sum())
        out[side] = {
            "uy": [_finite(v) for v in band_uy],
            "uy_sem": [_finite(v) for v in band_se],
            "packing": [_finite(v) for v in band_phi],
            "gap": [_finite(v) for v in mean_gap],
            "compression_fraction": [float(v) for v in comp],
            "transport": transport,
        }
    return out
