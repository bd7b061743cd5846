"""The wall bands and their mean vertical velocity with an honest standard error (``wall_band_uy`` of
``pattern.json``). Velocities cm/s, lengths cm.

* **Bands.** The ``WALL_BAND`` columns next to each wall (at most half the grid), rows from ``BOTTOM_SKIP`` rows
  above the floor up to the surface (row centre below it): the cells the categorical ``wall_flow`` reads.
* **Mean.** Count-weighted mean ``u_y`` over those cells, i.e. the sum of all samples' ``u_y`` over their number;
  ``both`` pools the two bands.
* **Standard error by blocking over cycles.** Samples of one cell in consecutive cycles are correlated (the same
  grains, the same slowly changing flow), so the per-cell standard errors of ``fields.nc`` (samples taken as
  independent) underestimate the error of a band mean. The accumulator therefore keeps the bands' per-row sums
  (sample count and ``u_y`` sum) at the end of every block of ``block_cycles`` drive cycles (a pair belongs to the
  cycle of its later frame); blocks start one cycle long and are merged pairwise whenever more than
  ``2 × TARGET_BLOCKS`` exist, so memory stays flat. From the blocks' sums ``(n_b, s_b)`` the band mean
  ``m = Σ s_b / Σ n_b`` is a ratio estimator with ``SE² = B/(B−1) Σ_b (s_b − m n_b)² / (Σ n_b)²`` over the
  ``B`` non-empty blocks. It is computed for blocks of ``block_cycles``, twice, four times … that many cycles
  while at least ``MIN_BLOCKS`` blocks remain; ``sem`` is the largest of these (the plateau of a blocking
  analysis, read conservatively), all are listed in ``sem_by_block_cycles``. With too few cycles for
  ``MIN_BLOCKS`` blocks the finest blocking with at least ``FALLBACK_MIN_BLOCKS`` blocks is used, and below that
  the independent-samples error (``sem_method`` says which). ``sem_independent`` is always given for comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

WALL_BAND = 3  # columns next to each wall
BOTTOM_SKIP = 3  # rows above the floor left out (the bottom layer moves on its own)
TARGET_BLOCKS = 32
MIN_BLOCKS = 16
FALLBACK_MIN_BLOCKS = 4
SIDES = ("left", "right")


def band_width(nx: int) -> int:
    """Columns of each wall band on a grid of ``nx`` columns."""
    return min(WALL_BAND, max(1, nx // 2))


def band_columns(nx: int) -> dict[str, slice]:
    """``{"left": slice, "right": slice}``: the columns of the two wall bands."""
    band = band_width(nx)
    return {"left": slice(0, band), "right": slice(nx - band, nx)}


def band_rows(y: np.ndarray, surface: float) -> np.ndarray:
    """Indices of the rows (centres ``y``, cm) between ``BOTTOM_SKIP`` rows above the floor and the surface."""
    rows = np.arange(len(y))
    return rows[(rows >= BOTTOM_SKIP) & (y < surface)]


class BandBlocks:
    """Snapshots of the wall bands' cumulative per-row sums at the end of each block of cycles.

    ``cumulative()`` (given to :meth:`before_pair`) returns an array ``(2 quantities: count, u_y sum;
    2 sides; ny rows)`` of the sums so far.
    """

    def __init__(self) -> None:
        self.block_cycles = 1
        self.start: int | None = None
        self._snaps: list[np.ndarray] = []

    def before_pair(self, cycle: int, cumulative: Callable[[], np.ndarray]) -> None:
        """Close the blocks that end before drive cycle ``cycle`` (call before adding a pair of that cycle)."""
        if self.start is None:
            self.start = cycle
        while len(self._snaps) < (cycle - self.start) // self.block_cycles:
            self._snaps.append(cumulative())
            if len(self._snaps) >= 2 * TARGET_BLOCKS:
                self._snaps = self._snaps[1::2]  # keep the boundaries at multiples of twice the block length
                self.block_cycles *= 2

    def blocks(self, final: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(count, uy_sum)``, each ``(2 sides, n_blocks, ny)``: per-block sums, the last block up to ``final``."""
        ny = final.shape[-1]
        snaps = [np.zeros_like(final)]
        for s in [*self._snaps, final]:
            pad = np.zeros((*s.shape[:-1], ny - s.shape[-1]))
            snaps.append(np.concatenate([s, pad], axis=-1))
        cum = np.stack(snaps, axis=2)  # (2, 2, n_blocks + 1, ny)
        per_block = np.diff(cum, axis=2)
        return per_block[0], per_block[1]


def ratio_sem(n: np.ndarray, s: np.ndarray) -> tuple[float, int]:
    """``(SE, B)`` of ``Σ s / Σ n`` from per-block sums over the ``B`` blocks with ``n > 0`` (NaN if B < 2)."""
    keep = n > 0
    n, s = n[keep], s[keep]
    b = int(keep.sum())
    if b < 2:
        return float("nan"), b
    m = s.sum() / n.sum()
    return float(math.sqrt(b / (b - 1) * np.sum((s - m * n) ** 2)) / n.sum()), b


def _blocked(n: np.ndarray, s: np.ndarray, block_cycles: int) -> tuple[float, str, dict[str, float]]:
    """SE of the ratio over blocks merged 1, 2, 4 … at a time: ``(sem, method, {cycles: sem})``."""
    levels: dict[str, float] = {}
    finest: tuple[float, int] | None = None
    cycles = block_cycles
    while True:
        se, b = ratio_sem(n, s)
        if finest is None:
            finest = (se, b)
        if b < MIN_BLOCKS:
            break
        levels[str(cycles)] = se
        m = len(n) // 2 * 2
        n = np.concatenate([n[:m:2] + n[1:m:2], n[m:]])
        s = np.concatenate([s[:m:2] + s[1:m:2], s[m:]])
        cycles *= 2
    if levels:
        best = max(levels, key=lambda k: levels[k])
        return (
            levels[best],
            f"blocking over cycles: largest SE over blocks of {', '.join(levels)} cycles "
            f"(at least {MIN_BLOCKS} blocks), taken at {best}",
            levels,
        )
    se, b = finest if finest is not None else (float("nan"), 0)
    if b >= FALLBACK_MIN_BLOCKS and math.isfinite(se):
        return (
            se,
            f"blocking over cycles: only {b} blocks of {block_cycles} cycles (fewer than {MIN_BLOCKS}; "
            "a rough estimate)",
            {str(block_cycles): se},
        )
    return float("nan"), "too few cycles for blocking", {}


def _stats(n: np.ndarray, s: np.ndarray, var: np.ndarray, n_rows: int, blocks) -> dict:
    """Band mean from cell sums ``n``, ``s`` (and per-cell ``var`` = (n·sem)²) plus blocked SE from ``blocks``."""
    total = float(n.sum())
    mean = float(s.sum() / total) if total > 0 else float("nan")
    sem_ind = float(math.sqrt(var.sum()) / total) if total > 0 else float("nan")
    out: dict[str, Any] = {
        "mean": mean,
        "sem": sem_ind,
        "n_rows": int(n_rows),
        "n_samples": int(total),
        "sem_independent": sem_ind,
    }
    if blocks is not None:
        bn, bs, block_cycles = blocks
        sem, method, levels = _blocked(bn, bs, block_cycles)
        if math.isfinite(sem):
            out["sem"] = sem
        else:
            method += "; independent-samples SE (an underestimate when cycles are correlated)"
        out.update(
            sem_method=method, n_blocks=int((bn > 0).sum()), block_cycles=int(block_cycles), sem_by_block_cycles=levels
        )
    else:
        out["sem_method"] = (
            "independent samples (the field has no block sums; an underestimate when cycles are correlated)"
        )
    return out


def wall_band_uy(ds, surface: float) -> dict[str, dict]:
    """``{"left", "right", "both"}`` → ``{"mean", "sem", "n_rows", ...}`` (cm/s) of u_y in the wall bands."""
    uy = ds["uy"].values
    n = ds["count"].values.astype(float)
    sem = ds["uy_sem"].values
    y = ds["y"].values
    rows = band_rows(y, surface) if math.isfinite(surface) else np.arange(0)
    cols = band_columns(uy.shape[1])
    has_blocks = "band_count" in ds and "band_uy" in ds
    block_cycles = int(ds.attrs.get("band_block_cycles", 1))
    parts = {}
    for side in SIDES:
        cn = n[rows][:, cols[side]]
        cs = np.nan_to_num(uy[rows][:, cols[side]]) * cn
        cv = (np.nan_to_num(sem[rows][:, cols[side]]) * cn) ** 2
        blocks = None
        if has_blocks:
            bn = ds["band_count"].sel(wall=side).values[:, rows].astype(float)
            bs = np.nan_to_num(ds["band_uy"].sel(wall=side).values[:, rows]) * bn
            blocks = (bn.sum(axis=1), bs.sum(axis=1))
        parts[side] = (cn, cs, cv, blocks)
    out: dict[str, dict] = {}
    for side in SIDES:
        cn, cs, cv, blocks = parts[side]
        n_rows = int(np.sum(cn.sum(axis=1) > 0))
        out[side] = _stats(cn, cs, cv, n_rows, None if blocks is None else (*blocks, block_cycles))
    cn = np.concatenate([parts[s][0] for s in SIDES], axis=1)
    cs = np.concatenate([parts[s][1] for s in SIDES], axis=1)
    cv = np.concatenate([parts[s][2] for s in SIDES], axis=1)
    both_blocks = None
    if has_blocks:
        left, right = parts["left"][3], parts["right"][3]
        assert left is not None and right is not None  # has_blocks: every side has its block sums
        both_blocks = (left[0] + right[0], left[1] + right[1], block_cycles)
    out["both"] = _stats(cn, cs, cv, int(np.sum(cn.sum(axis=1) > 0)), both_blocks)
    return out
