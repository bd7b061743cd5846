"""The wall-flow observable of ``pattern.json``: a phase-uniform, depth-resolved measure of the flow in the wall
bands, with its convergence in the number of drive phases, its decomposition and the band's mass budget
(issue 29). Lengths cm, times s, velocities cm/s; "grains per cycle" are counts per drive period.

**Definition (the headline, ``wall_band_uy``).** A dump with ``S`` frames per drive period (at phases ``j/S``)
gives, for every frame ``k`` and every grain, the one-period container-frame displacement ``Δy = y(k+S) − y(k)``
(the paper's displacement over a cycle). The sample ``Δy / T`` is binned at the midpoint of the two positions
(a grain that only oscillates gives zero), and it belongs to *start phase* ``j`` of frame ``k``. The headline is
the count-weighted mean of these samples in the wall band (``WALL_BAND`` columns next to each wall, rows from
``BOTTOM_SKIP`` above the floor up to the surface) over **all S start phases**::

    u_band = Σ_j Σ_{i in band at j} Δy_i / T  /  Σ_j N_j

i.e. the mean one-period displacement per period of a band grain, with the band's population weighted
uniformly over the drive phase. Why this one: (1) it is the paper's own observable (the one-period displacement)
with the phase sampling made uniform, so the paper's two-snapshot value is exactly its ``K = 2`` subset at
phases 0 and π (``paper_averaging``) and their difference isolates the phase sampling alone; (2) the one-period
displacement removes the oscillation, which a consecutive-frame (Eulerian) flux in a band that the wall opens
and closes would have to resolve in time; (3) the average over K equally spaced start phases is the trapezoidal
rule of a periodic function of phase, exact for every harmonic below ``K`` — its convergence in ``K`` is
measured, not assumed (``convergence``: K = 2, 4, … S, every offset). For the usual ``period`` averaging of
``fields.nc`` the headline equals the field's band mean (kept as ``wall_band_uy_midpoint``) to round-off, and
its SE too (the same blocks): a dump of 2 frames per cycle still gives the paper's phases only (``n_phases``).

Start phases are the frames' drive phases rounded to the grid ``j/S`` (shakerdeck dumps lie on it; a foreign dump's
offset from it, in periods, is ``frame_phase_offset``).

**Errors.** The accumulator keeps the band sums per block of drive cycles (a pair belongs to the cycle of its later
frame), per start phase and row; every mean here has its standard error from blocking over cycles
(:mod:`shakerdeck.analysis.wallband`: the largest SE over blockings with at least ``MIN_BLOCKS`` blocks). A
difference of two means of one trajectory (``paper_averaging.difference``) gets a paired blocked SE (per-block
residuals of both ratio estimators, ``difference_sem``).

**Depth-resolved** (``profile``, ``cuts``, ``wall_class``): ``u_y(y)`` of each band per row (all S phases, blocked
SE). Cuts: the horizontal lines at ¼, ½ and ¾ of the bed depth (floor to ``surface_height``, each rounded to the
nearest row boundary); the flux through a cut is the net number of band grains (midpoint column in the band)
whose one-period chord ``y(k) → y(k+S)`` crosses it upward, per start frame: net grains per cycle. Class per wall
(and for both walls pooled): a cut is *significant* when ``|flux| > CUT_SIG × SE``; ``up`` if some cut is
significantly positive and none negative, ``down`` the reverse, ``layered`` if both signs occur (``layering``:
``down below, up above`` or ``up below, down above``, from the lowest significant cut of each sign), else
``none``.

**Decomposition** (``decomposition``), both exact to round-off (``sum``, ``sum_minus_headline``): by start phase,
``C_j = Σ_{i in band at j} Δy_i / T / Σ_j N_j`` (where the band's grains at phase j go over the next period,
weighted by how many there are); and by *when* the displacement happens: each one-period displacement is the sum
of its S consecutive-frame increments, and ``D_p`` collects the increments made during frame interval ``p`` (phases
``[p/S, (p+1)/S)``) by the band's samples, over the same denominator — ``Σ_p D_p`` is the headline. ``D_p`` split
into the wall's compression and expansion (``compression_fraction``) gives the cm per cycle of each half.

**Mass budget** (``budget``, per wall and frame interval p, grains per cycle): the band region (the band's
columns, rows ``BOTTOM_SKIP`` … the last row below the surface) and straight chords between consecutive frames:
``in_bottom`` (net upward crossings of the region's bottom edge within the band's columns), ``in_side`` (net
crossings into it through its two vertical edges), ``out_top`` (net upward crossings of its top edge) and
``change`` (grains in the region at frame p+1 minus at p). ``change = in_bottom + in_side − out_top`` holds for
every chord exactly (integers; chords through a corner have measure zero).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from shakerdeck.analysis.drive import Drive
from shakerdeck.analysis.dump import Frame
from shakerdeck.analysis.fields import PAIR_TOLERANCE, container_frame, grain_types_array
from shakerdeck.analysis.grid import CellGrid
from shakerdeck.analysis.phases import compression_fraction
from shakerdeck.analysis.wallband import (
    BOTTOM_SKIP,
    MIN_BLOCKS,
    SIDES,
    TARGET_BLOCKS,
    WALL_BAND,
    _blocked,
    band_rows,
)

__all__ = [
    "BAND_WIDTHS",
    "CUT_FRACTIONS",
    "CUT_SIG",
    "PHASE_UNIFORM_MIN",
    "WallFlowAccumulator",
    "difference_sem",
    "flow_class",
]

BAND_WIDTHS = (2, 3, 4)  # columns: the headline's (WALL_BAND) and its neighbours, for the width sensitivity
CUT_FRACTIONS = (0.25, 0.5, 0.75)  # of the bed depth (floor to surface)
CUT_SIG = 2.0  # a cut's flux is significant beyond CUT_SIG blocked SEs
# phases per cycle from which the headline counts as phase-uniform: on the paper point (γ_n = 1e4, A = 4 cm, 100
# cycles, seeds 1 and 2, 16 frames) the spread over phase offsets was 1.3-1.4 cm/s at K = 2, 0.32 at 4, 0.01 at 8
PHASE_UNIFORM_MIN = 8


def _pad(a: np.ndarray, ny: int) -> np.ndarray:
    """``a`` with its last axis zero-padded to ``ny``."""
    if a.shape[-1] >= ny:
        return a
    return np.concatenate([a, np.zeros((*a.shape[:-1], ny - a.shape[-1]))], axis=-1)


def difference_sem(n1: np.ndarray, s1: np.ndarray, n2: np.ndarray, s2: np.ndarray) -> tuple[float, str]:
    """Blocked SE of ``Σs1/Σn1 − Σs2/Σn2`` for two ratio estimators on the same blocks of cycles.

    Per block the linearised residual ``(s1 − m1 n1)/N1 − (s2 − m2 n2)/N2``; blocks merged 1, 2, 4 … at a time
    while at least ``MIN_BLOCKS`` remain, the largest SE taken (as :func:`~shakerdeck.analysis.wallband._blocked`).
    Returns ``(sem, method)``; NaN with fewer than ``MIN_BLOCKS`` blocks.
    """
    N1, N2 = float(n1.sum()), float(n2.sum())
    if N1 <= 0 or N2 <= 0:
        return float("nan"), "no samples"
    r = (s1 - s1.sum() / N1 * n1) / N1 - (s2 - s2.sum() / N2 * n2) / N2
    levels = []
    while len(r) >= MIN_BLOCKS:
        b = len(r)
        levels.append(math.sqrt(b / (b - 1) * float(np.sum(r**2))))
        m = len(r) // 2 * 2
        r = np.concatenate([r[:m:2] + r[1:m:2], r[m:]])
    if not levels:
        return float("nan"), f"fewer than {MIN_BLOCKS} blocks of cycles"
    return max(levels), f"paired blocking over cycles: largest SE of {len(levels)} blockings"


def _independent_sem(n: np.ndarray, s: np.ndarray, q: np.ndarray) -> float:
    """SE of ``Σs/Σn`` with every sample independent, rows as cells: ``√(Σ_r n_r var_r/(n_r − 1)) / N``
    (``n, s, q``: per-row count, sum and sum of squares)."""
    N = float(n.sum())
    if N <= 0:
        return float("nan")
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.where(n > 1, np.clip(q / np.maximum(n, 1) - (s / np.maximum(n, 1)) ** 2, 0, None), 0.0)
        cell = np.where(n > 1, n * n * var / np.maximum(n - 1, 1), 0.0)
    return float(math.sqrt(cell.sum()) / N)


def _ratio(n: np.ndarray, s: np.ndarray, block_cycles: int, n_rows: int, independent: float = float("nan")) -> dict:
    """``{mean, sem, n_samples, ...}`` of ``Σs/Σn`` from per-block sums (blocked SE as ``wall_band_uy``; with too
    few cycles for blocking the ``independent`` SE, as there)."""
    total = float(n.sum())
    out: dict = {
        "mean": float(s.sum() / total) if total > 0 else float("nan"),
        "n_rows": int(n_rows),
        "n_samples": round(total),
        "sem_independent": independent,
    }
    sem, method, levels = _blocked(n, s, block_cycles)
    if not math.isfinite(sem):
        sem = independent
        method += "; independent-samples SE, rows as cells (an underestimate when cycles are correlated)"
    out.update(
        sem=sem,
        sem_method=method,
        n_blocks=int((n > 0).sum()),
        block_cycles=int(block_cycles),
        sem_by_block_cycles=levels,
    )
    return out


def flow_class(flux: Sequence[float], sem: Sequence[float], sig: float = CUT_SIG) -> dict:
    """``{"class", "layering", "signs"}`` from the fluxes through cuts ordered bottom to top (the module rule)."""
    signs = []
    for f, e in zip(flux, sem, strict=True):
        ok = math.isfinite(f) and math.isfinite(e) and e > 0 and abs(f) > sig * e
        signs.append(int(math.copysign(1, f)) if ok else 0)
    pos = [i for i, s in enumerate(signs) if s > 0]
    neg = [i for i, s in enumerate(signs) if s < 0]
    layering = None
    if pos and neg:
        cls = "layered"
        layering = "down below, up above" if neg[0] < pos[0] else "up below, down above"
    elif pos:
        cls = "up"
    elif neg:
        cls = "down"
    else:
        cls = "none"
    return {"class": cls, "layering": layering, "signs": signs}


class _Blocks:
    """Per-block sums of named arrays whose last axis (rows) grows; blocks of ``block_cycles`` drive cycles,
    merged pairwise when more than ``2 × TARGET_BLOCKS`` exist (as :class:`~shakerdeck.analysis.wallband.
    BandBlocks`)."""

    def __init__(self, shapes: dict[str, tuple[int, ...]]) -> None:
        self.shapes = shapes
        self.block_cycles = 1
        self.start: int | None = None
        self.blocks: list[dict[str, np.ndarray]] = []

    def current(self, cycle: int, ny: int) -> dict[str, np.ndarray]:
        """The block holding drive cycle ``cycle`` (created, with empty ones before it, as needed)."""
        if self.start is None:
            self.start = cycle
        index = (cycle - self.start) // self.block_cycles
        while len(self.blocks) <= index:
            self.blocks.append({k: np.zeros((*s, ny)) for k, s in self.shapes.items()})
            if len(self.blocks) > 2 * TARGET_BLOCKS:
                self._merge()
                index = (cycle - self.start) // self.block_cycles
        block = self.blocks[index]
        for k in block:
            block[k] = _pad(block[k], ny)
        return block

    def _merge(self) -> None:
        merged: list[dict[str, Any]] = []  # sum() of arrays: an array (its start 0 only types as an int)
        for i in range(0, len(self.blocks), 2):
            pair = self.blocks[i : i + 2]
            ny = max(a.shape[-1] for b in pair for a in b.values())
            merged.append({k: sum(_pad(b[k], ny) for b in pair) for k in self.shapes})
        self.blocks = merged
        self.block_cycles *= 2

    def stacked(self, key: str, ny: int) -> np.ndarray:
        """``(n_blocks, *shape, ny)`` of ``key``."""
        return (
            np.stack([_pad(b[key], ny) for b in self.blocks]) if self.blocks else np.zeros((0, *self.shapes[key], ny))
        )


class WallFlowAccumulator:
    """Streams frames into the wall-flow observable (module docstring); memory: the last period's frames.

    Parameters
    ----------
    drive : Drive
    width : float
        Inner container width, cm.
    grain_types : sequence of int
    frames_per_period : int
        ``S``, the dump's frames per drive period (frames at phases j/S).
    x_origin, y_origin, cell, radius
        As for :class:`~shakerdeck.analysis.fields.CycleAccumulator` (cm); the same grid results.
    band_widths : sequence of int
        Band widths in columns (must hold ``WALL_BAND``).
    """

    def __init__(
        self,
        drive: Drive,
        width: float,
        grain_types: Sequence[int],
        frames_per_period: int,
        *,
        x_origin: float = 0.0,
        y_origin: float = 0.0,
        cell: float | None = None,
        radius: float | None = None,
        band_widths: Sequence[int] = BAND_WIDTHS,
    ) -> None:
        self.drive = drive
        self.grid = CellGrid(width, x_origin=x_origin, y_origin=y_origin, cell=cell)
        self.grain_types = grain_types_array(grain_types)
        self.S = max(1, int(frames_per_period))
        self.widths = tuple(sorted({int(w) for w in band_widths} | {WALL_BAND}))
        self.radius_request = radius
        self.last_step: int | None = None
        self.n_skipped = 0
        self.steps_range: list[int] = []
        self.n_frames = 0
        self.phase_offset = 0.0
        self.n_pairs = 0
        self.n_pairs_without_path = 0
        self._buffer: deque[dict] = deque(maxlen=self.S + 1)
        S, nw = self.S, len(self.widths)
        self._blocks = _Blocks(
            {"n": (nw, 2, S), "s": (nw, 2, S), "q": (nw, 2, S), "when": (2, S), "cross": (2,), "pairs": ()}
        )
        # mass budget (no blocks): per wall and frame interval p
        self._budget = {
            "bottom": np.zeros((2, S)),
            "top": np.zeros((2, S, 0)),
            "side": np.zeros((2, S, 0)),
            "change": np.zeros((2, S, 0)),
            "pairs": np.zeros(S),
        }

    def _setup(self, radii: np.ndarray | None) -> None:
        self.grid.setup(radii)

    # -- frames ---------------------------------------------------------------------------------------------
    def _phase_index(self, t: float) -> int:
        return round(self.drive.phase(t) * self.S) % self.S

    def add(self, frame: Frame) -> None:
        """Add one frame (atoms sorted by id)."""
        sample = container_frame(self, frame)
        if sample is None:
            return
        grains, _, t, xy = sample
        self.grid.cells(xy)  # grows the rows to every grain's
        cur = {"t": t, "j": self._phase_index(t), "ids": frame.ids[grains], "xy": xy, "step": frame.step}
        if self.n_frames == 0:
            self.phase_offset = self.drive.phase(t) - cur["j"] / self.S
            self.phase_offset -= round(self.phase_offset)
        self.n_frames += 1
        if self._buffer:
            prev = self._buffer[-1]
            lag = self.drive.period / self.S
            if abs((t - prev["t"]) - lag) <= PAIR_TOLERANCE * lag:
                self._check_ids(prev, cur)
                self._budget_pair(prev, cur)
        period = self.drive.period
        first = next((e for e in self._buffer if abs((t - e["t"]) - period) <= PAIR_TOLERANCE * period), None)
        self._buffer.append(cur)
        if first is not None:
            self._check_ids(first, cur)
            self._period_pair(first, cur)

    @staticmethod
    def _check_ids(a: dict, b: dict) -> None:
        from shakerdeck.errors import UserError

        if not np.array_equal(a["ids"], b["ids"]):
            raise UserError(
                f"the grain ids change before step {b['step']}; the analysis needs the same grains in "
                "every frame (dump a fixed group)"
            )

    def _cols(self, x: np.ndarray) -> np.ndarray:
        return np.floor((x - self.grid.x_origin) / self.grid.h).astype(np.int64)

    def _period_pair(self, a: dict, b: dict) -> None:
        g = self.grid
        lag = b["t"] - a["t"]
        mid = 0.5 * (a["xy"] + b["xy"])
        ix, iy = self._cols(mid[:, 0]), g.rows(mid[:, 1])
        vel = (b["xy"][:, 1] - a["xy"][:, 1]) / lag
        ny = max(g.ny, 1)
        cycle = math.floor(b["t"] / self.drive.period + 1e-6)
        block = self._blocks.current(cycle, ny)
        block["pairs"][0] += 1.0  # the pair count lives in row 0
        j = a["j"]
        ok_rows = (iy >= 0) & (iy < ny)
        members = {}
        for w_i, w in enumerate(self.widths):
            for side_i, inside in enumerate((ix < w, ix >= g.nx - w)):
                m = inside & (ix >= 0) & (ix < g.nx) & ok_rows
                block["n"][w_i, side_i, j] += np.bincount(iy[m], minlength=ny)
                block["s"][w_i, side_i, j] += np.bincount(iy[m], weights=vel[m], minlength=ny)
                block["q"][w_i, side_i, j] += np.bincount(iy[m], weights=vel[m] ** 2, minlength=ny)
                if w == WALL_BAND:
                    members[side_i] = m
        # net upward crossings of every row boundary by the one-period chords of band grains (midpoint column)
        ia, ib = g.rows(a["xy"][:, 1]), g.rows(b["xy"][:, 1])
        w = WALL_BAND
        for side_i, inside in enumerate((ix < w, ix >= g.nx - w)):
            m = inside & (ix >= 0) & (ix < g.nx)
            lo = np.clip(np.minimum(ia[m], ib[m]) + 1, 0, ny)
            hi = np.clip(np.maximum(ia[m], ib[m]) + 1, 0, ny)
            sign = np.sign(ib[m] - ia[m]).astype(float)
            diff = np.bincount(lo, weights=sign, minlength=ny + 1) - np.bincount(hi, weights=sign, minlength=ny + 1)
            block["cross"][side_i] += np.cumsum(diff)[:ny]  # index m: the boundary y0 + m h
        # when the displacement happens: the S consecutive-frame increments of the band's samples
        path = list(self._buffer)[-(self.S + 1) :]
        if len(path) == self.S + 1 and path[0] is a:
            for side_i, m in members.items():
                for q in range(self.S):
                    inc = (path[q + 1]["xy"][m, 1] - path[q]["xy"][m, 1]) / lag
                    p = (j + q) % self.S
                    block["when"][side_i, p] += np.bincount(iy[m], weights=inc, minlength=ny)
        else:
            self.n_pairs_without_path += 1
        self.n_pairs += 1

    def _budget_pair(self, a: dict, b: dict) -> None:
        """Face crossings of the chords between consecutive frames (the band region's budget, module docstring)."""
        g = self.grid
        ny, nx, w = g.ny, g.nx, WALL_BAND
        bud = self._budget
        for key in ("top", "side", "change"):
            bud[key] = _pad(bud[key], ny + 1)
        p = a["j"]
        bud["pairs"][p] += 1
        (xa, ya), (xb, yb) = a["xy"].T, b["xy"].T
        ca, cb = self._cols(xa), self._cols(xb)
        ra, rb = g.rows(ya), g.rows(yb)
        faces = ((0, w), (nx - w, nx))  # column boundaries of each band: (left edge, right edge)
        for side_i, (c_lo, c_hi) in enumerate(faces):
            in_a = (ca >= c_lo) & (ca < c_hi) & (ra >= 0) & (ra <= ny)
            in_b = (cb >= c_lo) & (cb < c_hi) & (rb >= 0) & (rb <= ny)
            bud["change"][side_i, p] += (
                np.bincount(rb[in_b], minlength=ny + 1)[: ny + 1] - np.bincount(ra[in_a], minlength=ny + 1)[: ny + 1]
            )
            # crossings of row boundaries m (y = y0 + m h) with the crossing's column inside the band
            lo, hi = np.minimum(ra, rb), np.maximum(ra, rb)
            sign = np.sign(rb - ra)
            for d in range(int((hi - lo).max()) if len(lo) else 0):
                sel = hi - lo > d
                m = lo[sel] + 1 + d
                yb_m = g.y_origin + m * g.h
                frac = (yb_m - ya[sel]) / (yb[sel] - ya[sel])
                col = self._cols(xa[sel] + frac * (xb[sel] - xa[sel]))
                hit = (col >= c_lo) & (col < c_hi) & (m >= 0) & (m <= ny)
                bud["top"][side_i, p] += np.bincount(m[hit], weights=sign[sel][hit], minlength=ny + 1)[: ny + 1]
                bottom = hit & (m == BOTTOM_SKIP)
                bud["bottom"][side_i, p] += float(np.sum(sign[sel][bottom]))
            # crossings of the band's two vertical edges, by the row of the crossing, counted into the band
            clo, chi = np.minimum(ca, cb), np.maximum(ca, cb)
            for edge, into in ((c_lo, +1), (c_hi, -1)):  # moving right across the left edge enters the band
                sel = (clo < edge) & (chi >= edge)
                xe = g.x_origin + edge * g.h
                frac = (xe - xa[sel]) / (xb[sel] - xa[sel])
                row = g.rows(ya[sel] + frac * (yb[sel] - ya[sel]))
                sgn = into * np.sign(cb[sel] - ca[sel])
                ok = (row >= 0) & (row <= ny)
                bud["side"][side_i, p] += np.bincount(row[ok], weights=sgn[ok], minlength=ny + 1)[: ny + 1]

    # -- results --------------------------------------------------------------------------------------------
    def y_centres(self) -> np.ndarray:
        """Row centres, cm."""
        return self.grid.y_centres()

    def result(self, surface: float) -> dict:
        """The observable (module docstring) for the surface height ``surface`` (cm)."""
        g, S = self.grid, self.S
        ny = g.ny
        y = g.y_centres()
        rows = band_rows(y, surface) if math.isfinite(surface) else np.arange(0)
        bc = self._blocks.block_cycles
        n = self._blocks.stacked("n", ny)  # (B, nw, 2, S, ny)
        s = self._blocks.stacked("s", ny)
        q = self._blocks.stacked("q", ny)
        main = self.widths.index(WALL_BAND)
        phases = [j / S for j in range(S)]

        def band(w_i: int, sides: Sequence[int], starts: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
            nn = n[:, w_i][:, list(sides)][:, :, list(starts)][..., rows].sum(axis=(1, 2, 3))
            ss = s[:, w_i][:, list(sides)][:, :, list(starts)][..., rows].sum(axis=(1, 2, 3))
            return nn, ss

        def n_rows(w_i: int, sides: Sequence[int]) -> int:
            per_row = n[:, w_i][:, list(sides)][..., rows].sum(axis=(0, 1, 2))
            return int(np.sum(per_row > 0))

        def independent(w_i: int, sides: Sequence[int], starts: Sequence[int]) -> float:
            def per_row(a: np.ndarray) -> np.ndarray:
                return a[:, w_i][:, list(sides)][:, :, list(starts)][..., rows].sum(axis=(0, 2)).ravel()

            return _independent_sem(per_row(n), per_row(s), per_row(q))

        def value(w_i: int, starts: Sequence[int]) -> dict:
            out = {}
            for name, sides in (("left", [0]), ("right", [1]), ("both", [0, 1])):
                out[name] = _ratio(*band(w_i, sides, starts), bc, n_rows(w_i, sides), independent(w_i, sides, starts))
                out[name]["n_phases"] = len(starts)
            return out

        all_j = list(range(S))
        headline = value(main, all_j)
        convergence = []
        for K in [k for k in range(2, S + 1) if S % k == 0]:
            step = S // K
            rows_k: list[dict[str, Any]] = []
            for off in range(step):
                starts = list(range(off, S, step))
                v = value(main, starts)
                rows_k.append(
                    {
                        "phases": [phases[j] for j in starts],
                        **{side: {"mean": v[side]["mean"], "sem": v[side]["sem"]} for side in v},
                    }
                )
            means = [r["both"]["mean"] for r in rows_k]
            convergence.append(
                {
                    "K": K,
                    "offsets": rows_k,
                    "both_mean_over_offsets": float(np.mean(means)),
                    "both_spread": float(np.max(means) - np.min(means)),
                }
            )
        paper_starts = [0, S // 2] if S % 2 == 0 else [0]
        paper = value(main, paper_starts)
        diff = {}
        for name, sides in (("left", [0]), ("right", [1]), ("both", [0, 1])):
            n1, s1 = band(main, sides, paper_starts)
            n2, s2 = band(main, sides, all_j)
            sem, method = difference_sem(n1, s1, n2, s2)
            diff[name] = {"mean": paper[name]["mean"] - headline[name]["mean"], "sem": sem, "sem_method": method}
        widths = {}
        for w_i, w in enumerate(self.widths):
            v = value(w_i, all_j)
            widths[str(w)] = {
                "columns": w,
                "width_cm": w * g.h,
                **{side: {"mean": v[side]["mean"], "sem": v[side]["sem"]} for side in v},
            }

        # depth profile (all rows below the surface, the skipped bottom rows flagged)
        below = np.nonzero(y < surface)[0] if math.isfinite(surface) else np.arange(0)
        profile: dict = {"y": [float(y[r]) for r in below], "in_band_rows": [bool(r >= BOTTOM_SKIP) for r in below]}
        for name, sides in (("left", [0]), ("right", [1]), ("both", [0, 1])):
            nn = n[:, main][:, sides].sum(axis=(1, 2))  # (B, ny)
            ss = s[:, main][:, sides].sum(axis=(1, 2))
            prof = [_ratio(nn[:, r], ss[:, r], bc, 1) for r in below]
            profile[name] = {
                "uy": [p["mean"] for p in prof],
                "sem": [p["sem"] for p in prof],
                "n_samples": [p["n_samples"] for p in prof],
            }

        # cuts at fractions of the bed depth
        cross = self._blocks.stacked("cross", ny)  # (B, 2, ny)
        pairs = self._blocks.stacked("pairs", ny)[:, 0]  # (B,)
        cuts: dict = {"fractions": list(CUT_FRACTIONS), "y": [], "boundary": []}
        depth = surface - g.y_origin if math.isfinite(surface) else float("nan")
        for f in CUT_FRACTIONS:
            m = round(f * depth / g.h) if math.isfinite(depth) else -1
            cuts["boundary"].append(m)
            cuts["y"].append(g.y_origin + m * g.h if m >= 0 else None)
        classes: dict = {
            "rule": f"a cut is significant when |flux| > {CUT_SIG:g} blocked SE; up: some cut "
            "significantly up and none down; down: the reverse; layered: both; else none"
        }
        for name, sides in (("left", [0]), ("right", [1]), ("both", [0, 1])):
            flux: list[float] = []
            flux_sem: list[float] = []
            for m in cuts["boundary"]:
                if 0 < m < ny:
                    net = cross[:, sides, m].sum(axis=1)
                    r = _ratio(pairs, net, bc, 1)
                    flux.append(r["mean"])
                    flux_sem.append(r["sem"])
                else:
                    flux.append(float("nan"))
                    flux_sem.append(float("nan"))
            cuts[name] = {"flux": flux, "sem": flux_sem}
            classes[name] = flow_class(flux, flux_sem)
        cuts["units"] = "net grains per cycle crossing the cut upward within the band"

        # decomposition
        when = self._blocks.stacked("when", ny)[..., rows].sum(axis=(0, -1))  # (2, S)
        ntot = n[:, main][..., rows].sum(axis=(0, 3))  # (2, S): N_j per side
        stot = s[:, main][..., rows].sum(axis=(0, 3))
        decomposition: dict = {"phases": phases, "units": "cm/s (contributions to the headline)"}
        for name, sides in (("left", [0]), ("right", [1]), ("both", [0, 1])):
            N = float(ntot[sides].sum())
            with np.errstate(invalid="ignore", divide="ignore"):
                by_start = stot[sides].sum(axis=0) / N
                by_interval = when[sides].sum(axis=0) / N
                share = ntot[sides].sum(axis=0) / N
                uy_start = stot[sides].sum(axis=0) / ntot[sides].sum(axis=0)
            entry = {
                "by_start_phase": [float(v) for v in by_start],
                "share": [float(v) for v in share],
                "uy_at_start_phase": [float(v) for v in uy_start],
                "by_interval": [float(v) for v in by_interval],
                "sum_by_start_phase": float(np.sum(by_start)),
                "sum_by_interval": float(np.sum(by_interval)),
                "sum_minus_headline": float(np.sum(by_interval) - headline[name]["mean"]),
            }
            if name != "both":
                comp = np.array([compression_fraction(p, S, name) for p in range(S)])
                period = self.drive.period
                entry["compression_cm_per_cycle"] = float(np.sum(comp * by_interval) * period)
                entry["expansion_cm_per_cycle"] = float(np.sum((1 - comp) * by_interval) * period)
            decomposition[name] = entry
        decomposition["pairs_without_full_path"] = int(self.n_pairs_without_path)

        # mass budget of the band region
        bud = {k: _pad(v, ny + 1) if v.ndim == 3 else v for k, v in self._budget.items()}
        budget: dict = {"phase_interval": [[p / S, (p + 1) / S] for p in range(S)], "units": "grains per cycle"}
        top_m = int(rows[-1]) + 1 if len(rows) else None
        for side_i, name in enumerate(SIDES):
            with np.errstate(invalid="ignore", divide="ignore"):
                per = np.where(bud["pairs"] > 0, 1.0 / np.maximum(bud["pairs"], 1), np.nan)
                if top_m is None:
                    budget[name] = None
                    continue
                in_bottom = bud["bottom"][side_i] * per
                out_top = bud["top"][side_i, :, top_m] * per
                in_side = bud["side"][side_i][:, BOTTOM_SKIP:top_m].sum(axis=1) * per
                change = bud["change"][side_i][:, BOTTOM_SKIP:top_m].sum(axis=1) * per
            budget[name] = {
                "in_bottom": [float(v) for v in in_bottom],
                "in_side": [float(v) for v in in_side],
                "out_top": [float(v) for v in out_top],
                "change": [float(v) for v in change],
                "closure": float(np.nanmax(np.abs(change - (in_bottom + in_side - out_top))))
                if np.isfinite(change).any()
                else None,
            }
        budget["top_boundary_y"] = g.y_origin + top_m * g.h if top_m is not None else None
        budget["bottom_boundary_y"] = g.y_origin + BOTTOM_SKIP * g.h

        return {
            "headline": headline,
            "definition": "one-period container-frame displacement / T of every grain, binned at the midpoint, "
            f"count-weighted over all {S} start phases of the dump, in the wall bands",
            "n_phases": S,
            "phase_uniform": S >= PHASE_UNIFORM_MIN,
            "frame_phase_offset": float(self.phase_offset),
            "convergence": convergence,
            "paper_averaging": {"phases": [phases[j] for j in paper_starts], **paper, "difference": diff},
            "band_widths": widths,
            "profile": profile,
            "cuts": cuts,
            "wall_class": classes,
            "decomposition": decomposition,
            "budget": budget,
            "n_pairs": int(self.n_pairs),
            "block_cycles": int(bc),
        }
