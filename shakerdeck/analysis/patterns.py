"""Convection rolls, wall flow, free surface and pattern class of a cycle-averaged field.

Method (documented thresholds are the module constants; every one is also written into ``pattern.json``):

* **Free surface.** ``φ(y)`` = packing averaged over the columns; the bulk value is the median of ``φ`` over the
  rows with ``φ >= ½ max φ``; ``surface_height`` is where ``φ`` first falls below half the bulk value above its
  maximum (linear interpolation between row centres). ``surface_heights`` adds the other definitions of
  :mod:`shakerdeck.analysis.surface` (a tenth of the bulk packing, 99 % of the grain area, the dense-equivalent
  height); only ``surface_height`` is used below.
* **Stream function.** The cycle-averaged mass flux ``q = φ u`` is nearly divergence-free in a steady state. Its
  vorticity ``ω_q = ∂q_y/∂x − ∂q_x/∂y`` (central differences, empty cells as zero flux) gives ``ψ`` from
  ``∇²ψ = −ω_q`` with ``ψ = 0`` on the grid boundary (5-point Laplacian, sparse LU). Then ``q_x = ∂ψ/∂y``,
  ``q_y = −∂ψ/∂x``: a maximum of ψ is a counter-clockwise roll, a minimum a clockwise one.
* **Noise level.** ψ of pure noise: ``NOISE_REALISATIONS`` fields with Gaussian velocities of each cell's standard
  error (× ``SEM_INFLATION`` for correlated samples), times φ, through the same solve; ``ψ_noise`` is the mean of
  their maxima of ``|ψ|`` over the bed.
* **Rolls.** Connected regions (4-neighbour) of bed cells (below the surface, ``count >= MIN_COUNT``) where
  ``ψ > θ`` or ``ψ < −θ``, ``θ = max(NOISE_FACTOR ψ_noise, REL_THRESHOLD max|ψ|)``, with at least ``MIN_CELLS``
  cells. Centre: ``(|ψ|−θ)``-weighted centroid; extent: the region's bounding box; circulation: the integral of
  the velocity's vorticity over the region (cm²/s, positive = ccw).
* **Bulk and surface rolls** are told apart by their sense relative to the nearer wall: a *bulk* roll carries
  grains down along its wall (ccw in the left half, cw in the right half: the rolls of experiments), a *surface*
  roll carries them up (the paper's counter-rotating surface rolls). Each roll's depth below the surface is given.
* **Wall flow.** ``u_y`` in the ``WALL_BAND`` columns next to each wall, count-weighted per row, over the rows
  between ``BOTTOM_SKIP`` rows above the floor and the surface. A row is significant if ``|u_y|`` exceeds
  ``SIG_FACTOR`` × its standard error (× ``SEM_INFLATION``); runs of at least ``MIN_RUN`` significant rows are
  looked for in both senses alike: ``layered`` if both a downward and an upward run exist, else ``down`` or
  ``up`` for the one that exists, else ``none``. ``wall_band_uy`` (the field's band mean here;
  :mod:`shakerdeck.analysis.observable` replaces it by the phase-uniform headline in ``pattern.json``) gives the
  numbers behind it, with a standard error from blocking over cycles (:mod:`shakerdeck.analysis.wallband`).
* **Pattern**: ``bulk`` (bulk rolls only), ``coexisting`` (bulk and surface rolls), ``surface`` (surface rolls
  only), ``none``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shakerdeck.analysis.surface import surface_height, surface_heights
from shakerdeck.analysis.wallband import BOTTOM_SKIP, WALL_BAND, band_columns, band_rows, wall_band_uy
from shakerdeck.errors import UserError

__all__ = ["THRESHOLDS", "find_pattern", "stream_function", "surface_height", "wall_flow"]

MIN_COUNT = 5
REL_THRESHOLD = 0.1
NOISE_FACTOR = 3.0
NOISE_REALISATIONS = 12
SEM_INFLATION = 2.0
MIN_CELLS = 6
SIG_FACTOR = 3.0
MIN_RUN = 2

THRESHOLDS = {
    "MIN_COUNT": MIN_COUNT,
    "REL_THRESHOLD": REL_THRESHOLD,
    "NOISE_FACTOR": NOISE_FACTOR,
    "NOISE_REALISATIONS": NOISE_REALISATIONS,
    "SEM_INFLATION": SEM_INFLATION,
    "MIN_CELLS": MIN_CELLS,
    "WALL_BAND": WALL_BAND,
    "BOTTOM_SKIP": BOTTOM_SKIP,
    "SIG_FACTOR": SIG_FACTOR,
    "MIN_RUN": MIN_RUN,
}


class PoissonSolver:
    """Solves ``∇²ψ = f`` on an (ny, nx) grid of spacing h with ψ = 0 outside the grid (cached LU)."""

    def __init__(self, ny: int, nx: int, h: float) -> None:
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        def lap1(n: int):
            return sp.diags([np.ones(n - 1), -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1])

        lap = sp.kron(sp.identity(ny), lap1(nx)) + sp.kron(lap1(ny), sp.identity(nx))
        self.shape = (ny, nx)
        self.h = h
        try:
            self.lu = spla.splu((lap / (h * h)).tocsc())
        except (RuntimeError, MemoryError) as exc:  # SuperLU out of memory: a grid of far too many cells
            raise UserError(
                f"the grid of {ny} x {nx} cells of {h:.3g} cm is too large for the stream function's "
                f"solver ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}); raise "
                "--cell (the default is the mean grain diameter)"
            ) from exc

    def solve(self, f: np.ndarray) -> np.ndarray:
        """ψ for the right-hand side ``f`` (shape (ny, nx))."""
        return self.lu.solve(f.ravel().astype(np.float64)).reshape(self.shape)


def curl(fx: np.ndarray, fy: np.ndarray, h: float) -> np.ndarray:
    """``∂f_y/∂x − ∂f_x/∂y`` by central differences (one-sided at the edges)."""
    dfy_dx = np.gradient(fy, h, axis=1) if fy.shape[1] > 1 else np.zeros_like(fy)
    dfx_dy = np.gradient(fx, h, axis=0) if fx.shape[0] > 1 else np.zeros_like(fx)
    return dfy_dx - dfx_dy


def stream_function(ux, uy, packing, h, solver: PoissonSolver | None = None) -> np.ndarray:
    """ψ of the mass flux ``packing × u`` (cm²/s; NaN velocities count as zero flux)."""
    qx = np.nan_to_num(packing * ux)
    qy = np.nan_to_num(packing * uy)
    solver = solver or PoissonSolver(qx.shape[0], qx.shape[1], h)
    return solver.solve(-curl(qx, qy, h))


def _label(mask: np.ndarray) -> tuple[np.ndarray, int]:
    from scipy import ndimage

    return ndimage.label(mask)


def _runs(flags: np.ndarray) -> int:
    best = cur = 0
    for f in flags:
        cur = cur + 1 if f else 0
        best = max(best, cur)
    return best


def _symmetric_class(down: bool, up: bool) -> str:
    """``layered`` with both a downward and an upward run, else ``down``, ``up`` or ``none`` (no sense first)."""
    if down and up:
        return "layered"
    return "down" if down else ("up" if up else "none")


def wall_flow(ds, surface: float) -> dict[str, str]:
    """``{"left": s, "right": s}``, s ∈ down/up/layered/none: the sense of u_y next to each wall below the
    surface (rows of the field; ``layered`` when runs of both senses are significant)."""
    uy = ds["uy"].values
    sem = ds["uy_sem"].values
    n = ds["count"].values.astype(float)
    rows = band_rows(ds["y"].values, surface)
    out = {}
    for side, cols in band_columns(uy.shape[1]).items():
        w = n[rows, cols]
        wsum = w.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.nansum(w * np.nan_to_num(uy[rows, cols]), axis=1) / wsum
            err = np.sqrt(np.nansum((w * np.nan_to_num(sem[rows, cols])) ** 2, axis=1)) / wsum * SEM_INFLATION
        good = (wsum >= MIN_COUNT) & np.isfinite(mean) & np.isfinite(err)
        down = good & (mean < -SIG_FACTOR * err)
        up = good & (mean > SIG_FACTOR * err)
        out[side] = _symmetric_class(_runs(down) >= MIN_RUN, _runs(up) >= MIN_RUN)
    return out


def find_pattern(ds, seed: int = 0) -> dict:
    """Rolls, wall flow, surface height and pattern class of a field from :mod:`shakerdeck.analysis.fields`.

    Returns the ``pattern.json`` dictionary (keys ``rolls``, ``n_bulk_rolls``, ``n_surface_rolls``,
    ``wall_flow``, ``wall_band_uy``, ``surface_height``, ``surface_heights``, ``pattern``, ``averaging``, plus
    ``bulk_packing``, ``psi_max``, ``psi_noise``, ``psi_threshold``, ``method``). Lengths cm, velocities cm/s,
    circulation and ψ cm²/s.
    """
    ux = ds["ux"].values
    uy = ds["uy"].values
    packing = ds["packing"].values
    count = ds["count"].values
    x = ds["x"].values
    y = ds["y"].values
    h = float(ds.attrs.get("cell_cm", x[1] - x[0] if len(x) > 1 else 1.0))
    width = float(ds.attrs.get("width_cm", len(x) * h))
    x0 = float(ds.attrs.get("x_origin_cm", x[0] - 0.5 * h))
    surf, bulk = surface_height(y, packing)
    bed = (count >= MIN_COUNT) & (y[:, None] < surf)

    solver = PoissonSolver(len(y), len(x), h)
    psi = stream_function(ux, uy, packing, h, solver)
    rng = np.random.default_rng(seed)
    maxima = []
    semx = np.nan_to_num(ds["ux_sem"].values) * SEM_INFLATION
    semy = np.nan_to_num(ds["uy_sem"].values) * SEM_INFLATION
    occupied = count >= 2
    for _ in range(NOISE_REALISATIONS):
        nx_ = np.where(occupied, rng.normal(size=ux.shape) * semx, 0.0)
        ny_ = np.where(occupied, rng.normal(size=ux.shape) * semy, 0.0)
        pn = stream_function(nx_, ny_, packing, h, solver)
        maxima.append(float(np.max(np.abs(pn[bed]))) if bed.any() else 0.0)
    psi_noise = float(np.mean(maxima)) if maxima else 0.0
    psi_max = float(np.max(np.abs(psi[bed]))) if bed.any() else 0.0
    theta = max(NOISE_FACTOR * psi_noise, REL_THRESHOLD * psi_max)

    omega = curl(np.nan_to_num(ux), np.nan_to_num(uy), h)
    rolls: list[dict[str, Any]] = []
    if theta > 0:
        for sign in (+1, -1):
            labels, nlab = _label(bed & (sign * psi > theta))
            for k in range(1, nlab + 1):
                region = labels == k
                if region.sum() < MIN_CELLS:
                    continue
                iy, ix = np.nonzero(region)
                wgt = sign * psi[region] - theta
                cx = float(np.sum(wgt * x[ix]) / np.sum(wgt))
                cy = float(np.sum(wgt * y[iy]) / np.sum(wgt))
                sense = "ccw" if sign > 0 else "cw"
                left = cx < x0 + 0.5 * width
                down_at_wall = (sense == "ccw") == left
                rolls.append(
                    {
                        "centre": [round(cx, 3), round(cy, 3)],
                        "sense": sense,
                        "kind": "bulk" if down_at_wall else "surface",
                        "side": "left" if left else "right",
                        "extent": {
                            "xmin": float(x[ix.min()] - 0.5 * h),
                            "xmax": float(x[ix.max()] + 0.5 * h),
                            "ymin": float(y[iy.min()] - 0.5 * h),
                            "ymax": float(y[iy.max()] + 0.5 * h),
                        },
                        "cells": int(region.sum()),
                        "circulation": float(np.sum(omega[region]) * h * h),
                        "psi_extremum": float(sign * np.max(sign * psi[region])),
                        "depth_below_surface": round(float(surf - cy), 3) if math.isfinite(surf) else None,
                    }
                )
    rolls.sort(key=lambda r: (r["centre"][0], r["centre"][1]))
    n_bulk = sum(r["kind"] == "bulk" for r in rolls)
    n_surface = sum(r["kind"] == "surface" for r in rolls)
    if n_bulk and n_surface:
        pattern = "coexisting"
    elif n_bulk:
        pattern = "bulk"
    elif n_surface:
        pattern = "surface"
    else:
        pattern = "none"
    return {
        "rolls": rolls,
        "n_bulk_rolls": int(n_bulk),
        "n_surface_rolls": int(n_surface),
        "wall_flow": wall_flow(ds, surf),
        "wall_band_uy": wall_band_uy(ds, surf),
        "surface_height": round(surf, 3) if math.isfinite(surf) else None,
        "surface_heights": surface_heights(y, packing),
        "averaging": str(ds.attrs.get("averaging", "period")),
        "pattern": pattern,
        "bulk_packing": round(bulk, 4),
        "psi_max": psi_max,
        "psi_noise": psi_noise,
        "psi_threshold": theta,
        "method": {
            "stream_function": "psi of the mass flux packing*u, Laplace(psi) = -curl, psi = 0 on the grid edge",
            "roll_kind": "bulk = flow down along the nearer wall, surface = flow up along it",
            "wall_band_uy": "count-weighted mean u_y in the wall_flow bands and rows; sem from blocking over "
            "cycles (see sem_method)",
            "surface_heights": "half_bulk_packing (= surface_height), tenth_bulk_packing, area_99 (99 % of the "
            "grain area below), dense_equivalent (all grains at the bulk packing)",
            "averaging": str(ds.attrs.get("method", "")),
            "thresholds": THRESHOLDS,
        },
    }
