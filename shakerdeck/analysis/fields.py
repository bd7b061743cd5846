"""Cycle-averaged velocity fields from dump frames (the paper's averaging, Fig. 2).

Method (cgs units throughout):

* Frame time ``t = (step - shake_start_step) * timestep``; positions go to the container frame by subtracting the
  wall displacement ``amplitude * sin(2π frequency t)`` from x.
* **Averaging** (``averaging``, one entry of ``AVERAGINGS``):

  - ``period`` (default): every frame is paired with the frame closest to one drive period ``T = 1/frequency``
    earlier (if within ``PAIR_TOLERANCE`` of the lag); with the usual two snapshots per cycle (phases 0 and π)
    each grain thus gives two samples per cycle. The sample is the grain's container-frame displacement over
    that period divided by the pair's time lag (≈ T), binned at the midpoint of the two positions.
  - ``half-period`` (the paper's wording: "particle displacements … 2 snapshots per cycle"): every frame is
    paired with the frame half a period earlier; the sample is the displacement over that half period divided by
    its lag (≈ T/2), binned at the *earlier* position. Needs an even number of frames per period. For
    ``x = A sin(2π f t)`` the container is at the same x at phases 0 and π (``sin 0 = sin π = 0``), so at those
    phases the container frame and the lab frame agree; at other phases the subtraction above applies. A grain
    that only oscillates (at ``a`` at phase 0, at ``b`` at phase π) gives zero with ``period`` but
    ``±2 (b − a)/T`` at ``a`` and ``b`` with ``half-period``: the transverse velocities near the walls that the
    paper ascribes to its averaging. Count-weighted over both cells the vertical mean is the same either way.
* Cells are squares of about one mean grain diameter (:class:`~shakerdeck.analysis.grid.CellGrid`; the width is
  divided into a whole number of columns); rows start at ``y_origin`` and are added as grains reach them.
* Per cell: ``ux, uy`` (mean sample velocity, cm/s), their standard errors ``ux_sem, uy_sem`` (cm/s, from the
  sample scatter, samples taken as independent), ``count`` (samples), ``packing`` (time-averaged area fraction:
  every frame, each grain's disc area π r² goes to the cell holding its centre).
* Per wall band (:mod:`shakerdeck.analysis.wallband`), per block of cycles and row: ``band_count`` and
  ``band_uy``, from which ``pattern.json`` gets the band mean's standard error by blocking.

Only the grain types enter; wall particles are ignored. Memory is independent of the number of frames: only the
frames of the last lag are kept.
"""

from __future__ import annotations

import json
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from shakerdeck.analysis.drive import Drive
from shakerdeck.analysis.dump import DumpInfo, Frame, frame_from_ts
from shakerdeck.analysis.grid import DEFAULT_CELL, MAX_ROWS, CellGrid, grain_radii
from shakerdeck.analysis.wallband import SIDES, BandBlocks, band_columns
from shakerdeck.errors import UserError

__all__ = [
    "AVERAGINGS",
    "DEFAULT_CELL",
    "MAX_ROWS",
    "PAIR_TOLERANCE",
    "Averaging",
    "CycleAccumulator",
    "CycleAverage",
    "Drive",
    "averaging_of",
    "grain_types_array",
    "select_grains",
]

PAIR_TOLERANCE = 0.02  # a frame pair counts as one lag apart if |lag - L| <= PAIR_TOLERANCE * L


@dataclass(frozen=True)
class Averaging:
    """How displacement samples are formed.

    Attributes
    ----------
    name : str
    lag_periods : float
        Time between the paired frames, in drive periods.
    bin_at : float
        Where the sample is binned along its displacement: 0 = earlier position, 0.5 = midpoint.
    method : str
        One line for ``fields.nc``.
    """

    name: str
    lag_periods: float
    bin_at: float
    method: str


AVERAGINGS = {
    a.name: a
    for a in (
        Averaging(
            "period",
            1.0,
            0.5,
            "one-period container-frame displacement of every grain between frame "
            "pairs one drive period apart, divided by the lag, binned at the midpoint; packing from disc "
            "areas by centre",
        ),
        Averaging(
            "half-period",
            0.5,
            0.0,
            "half-period container-frame displacement of every grain between "
            "frame pairs half a drive period apart, divided by the lag, binned at the earlier position; "
            "packing from disc areas by centre",
        ),
    )
}


def averaging_of(name: str) -> Averaging:
    """The :class:`Averaging` named ``name`` (UserError naming ``--averaging`` otherwise)."""
    if name not in AVERAGINGS:
        raise UserError(f"--averaging must be one of {', '.join(AVERAGINGS)} (got {name!r})")
    return AVERAGINGS[name]


def grain_types_array(grain_types: Sequence[int]) -> np.ndarray:
    """Sorted unique grain types (UserError if empty)."""
    if not grain_types:
        raise UserError("grain types are empty; pass --grain-types, e.g. --grain-types 1")
    return np.asarray(sorted({int(t) for t in grain_types}), dtype=np.int64)


def select_grains(frame: Frame, grain_types: np.ndarray) -> np.ndarray:
    """Boolean mask of the grain atoms of ``frame`` (UserError naming --grain-types if there are none)."""
    grains = np.isin(frame.types, grain_types)
    if not grains.any():
        raise UserError(
            f"no atoms of grain type(s) {' '.join(map(str, grain_types))} at step {frame.step}; "
            f"the dump has types {' '.join(map(str, np.unique(frame.types)))}: pass --grain-types"
        )
    return grains


def container_frame(acc, frame: Frame) -> tuple[np.ndarray, np.ndarray, float, np.ndarray] | None:
    """The first step of every accumulator (this one and :class:`shakerdeck.analysis.phases.PhaseAccumulator`).

    Skips a repeated frame (the overlap of a restarted run's dump files; counted in ``acc.n_skipped``: frames
    arrive in step order, :func:`shakerdeck.analysis.pipeline.order_dumps` and :func:`~shakerdeck.analysis.dump.
    scan_dump` refuse steps that go backwards, so a step not after the last is one already read), sets the
    grid up on the first frame, and returns the grain mask, radii (cm), time since the drive started (s) and the
    grains' positions in the container frame (cm), or None for a skipped frame.
    """
    if acc.last_step is not None and frame.step <= acc.last_step:
        acc.n_skipped += 1
        last = getattr(acc, "last_positions", None)
        if frame.step == acc.last_step and last is not None and not np.array_equal(last, frame.positions):
            acc.repeats_differing = [*getattr(acc, "repeats_differing", []), frame.step]
        return None
    acc.last_step = frame.step
    acc.last_positions = frame.positions
    grains = select_grains(frame, acc.grain_types)
    pos = frame.positions[grains, :2]
    bad = ~(np.abs(pos) <= MAX_COORDINATE).all(axis=1)  # NaN fails the comparison too
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise UserError(
            f"step {frame.step}: grain id {int(frame.ids[grains][i])} is at x = {pos[i, 0]:g}, "
            f"y = {pos[i, 1]:g} cm ({int(bad.sum())} grain(s) not finite or beyond "
            f"{MAX_COORDINATE:g} cm): the dump is corrupt or its run blew up; analyse an intact dump"
        )
    radii = grain_radii(frame, grains)
    if not acc.grid.ready:
        acc._setup(radii)
        acc.steps_range = [frame.step, frame.step]
    acc.steps_range[1] = frame.step
    if radii is None:
        r = acc.radius_request if acc.radius_request is not None else 0.5 * acc.grid.h
        radii = np.full(int(grains.sum()), float(r))
    t = acc.drive.time(frame.step)
    xy = frame.positions[grains, :2].copy()
    xy[:, 0] -= acc.drive.wall_x(t)
    return grains, radii, t, xy


MAX_COORDINATE = 1.0e12  # cm: a grain coordinate beyond this (or NaN) is a corrupt dump, refused by name


class CycleAccumulator:
    """Accumulates per-cell sums of displacement samples and of grain area, frame by frame.

    Parameters
    ----------
    drive : Drive
    width : float
        Inner width of the container, cm.
    grain_types : sequence of int
        Atom types that are grains (others, e.g. wall particles, are ignored).
    x_origin : float
        x of the left inner wall at drive phase 0 (container frame origin), cm.
    y_origin : float
        Bottom of the grid, cm.
    cell : float or None
        Cell size, cm; None: the grains' mean diameter in the first frame (``DEFAULT_CELL`` without radii).
    radius : float or None
        Grain radius for the packing fraction when the dump has no radius/diameter column; None: ``cell / 2``.
    averaging : {"period", "half-period"}
        How samples are formed (:data:`AVERAGINGS`).
    """

    def __init__(
        self,
        drive: Drive,
        width: float,
        grain_types: Sequence[int],
        *,
        x_origin: float = 0.0,
        y_origin: float = 0.0,
        cell: float | None = None,
        radius: float | None = None,
        averaging: str = "period",
    ) -> None:
        self.grid = CellGrid(width, x_origin=x_origin, y_origin=y_origin, cell=cell)
        self.grain_types = grain_types_array(grain_types)
        self.averaging = averaging_of(averaging)
        self.drive = drive
        self.radius_request = radius
        self.radius_source = ""
        self._buffer: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._blocks = BandBlocks()
        self.n_frames = 0
        self.n_pairs = 0
        self.n_samples = 0
        self.n_outside = 0
        self.last_step: int | None = None
        self.n_skipped = 0
        self.steps_range: list[int] = []
        #: what the "most grains lie outside" error tells to check (a run folder has no --width)
        self.outside_hint = "check --width and --x-origin (x of the left inner wall at rest)"

    # the grid's geometry, as attributes of the accumulator
    width = property(lambda self: self.grid.width)
    x_origin = property(lambda self: self.grid.x_origin)
    y_origin = property(lambda self: self.grid.y_origin)
    nx = property(lambda self: self.grid.nx)
    ny = property(lambda self: self.grid.ny)
    h = property(lambda self: self.grid.h)
    cell_source = property(lambda self: self.grid.cell_source)

    def _setup(self, radii: np.ndarray | None) -> None:
        self.grid.setup(radii)
        for key in ("n", "sx", "sy", "sxx", "syy", "area"):
            self.grid.new(key)
        if radii is not None:
            self.radius_source = "dump column"
        elif self.radius_request is not None:
            self.radius_source = "given"
        else:
            self.radius_source = "assumed cell/2 (no radius column)"

    def _band_sums(self) -> np.ndarray:
        """Cumulative (count, u_y sum) × (left, right) × rows of the wall bands."""
        n, sy = self.grid.arrays["n"], self.grid.arrays["sy"]
        cols = band_columns(self.grid.nx)
        return np.array([[a[:, cols[side]].sum(axis=1) for side in SIDES] for a in (n, sy)])

    # -- frames -----------------------------------------------------------------------------------------------
    def add(self, frame: Frame) -> None:
        """Add one frame (atoms sorted by id)."""
        sample = container_frame(self, frame)
        if sample is None:
            return
        grains, radii, t, xy = sample
        ids = frame.ids[grains]
        self.n_frames += 1

        flat, ok = self.grid.cells(xy)
        self.grid.add("area", flat[ok], np.pi * radii[ok] ** 2)

        lag = self.averaging.lag_periods * self.drive.period
        tol = PAIR_TOLERANCE * lag
        while self._buffer and t - self._buffer[0][0] > lag + tol:
            self._buffer.popleft()
        best = min(self._buffer, key=lambda e: abs((t - e[0]) - lag), default=None)
        if best is not None and abs((t - best[0]) - lag) <= tol:
            self._pair(t, t - best[0], best[1], best[2], ids, xy, frame.step)
        self._buffer.append((t, ids, xy))

    def _pair(
        self, t: float, lag: float, ids0: np.ndarray, xy0: np.ndarray, ids1: np.ndarray, xy1: np.ndarray, step: int
    ) -> None:
        if not np.array_equal(ids0, ids1):
            raise UserError(
                f"the grain ids change before step {step}; the analysis needs the same grains in "
                "every frame (dump a fixed group)"
            )
        cycle = math.floor(t / self.drive.period + 1e-6)
        self._blocks.before_pair(cycle, self._band_sums)
        disp = xy1 - xy0
        w = self.averaging.bin_at
        at = (1.0 - w) * xy0 + w * xy1 if w else xy0  # w = 0.5: exactly the midpoint 0.5 (xy0 + xy1)
        flat, ok = self.grid.cells(at)
        self.n_outside += int((~ok).sum())
        vel = disp[ok] / lag
        flat = flat[ok]
        self.grid.add("n", flat)
        self.grid.add("sx", flat, vel[:, 0])
        self.grid.add("sy", flat, vel[:, 1])
        self.grid.add("sxx", flat, vel[:, 0] ** 2)
        self.grid.add("syy", flat, vel[:, 1] ** 2)
        self.n_pairs += 1
        self.n_samples += int(ok.sum())

    # -- result -----------------------------------------------------------------------------------------------
    def _check(self) -> None:
        if self.n_frames == 0:
            raise UserError("no frame was read; the dump is empty")
        if self.n_pairs == 0:
            if self.averaging.name == "half-period":
                raise UserError(
                    f"no two frames are half a drive period ({0.5 * self.drive.period:g} s) apart: "
                    "--averaging half-period needs an even number of frames per period (snapshots_per_cycle "
                    ">= 2); check --frequency and --timestep (frame time = timestep × step)"
                )
            raise UserError(
                f"no two frames are one drive period ({self.drive.period:g} s) apart: check --frequency and "
                "--timestep (frame time = timestep × step) and dump at least two frames per period over a period"
            )
        if self.n_samples == 0 or self.n_outside > 0.5 * (self.n_samples + self.n_outside):
            top = self.y_origin + MAX_ROWS * self.h
            rows = (
                f"; or --cell {self.grid.cell_request:g}: the grid's {MAX_ROWS} rows of {self.h:.3g} cm reach "
                f"only y = {top:.3g} cm"
                if self.cell_source == "given"
                else ""
            )
            raise UserError(
                f"most grains lie outside {self.x_origin:g} ≤ x ≤ {self.x_origin + self.width:g} in the container "
                f"frame (or above the grid); {self.outside_hint}{rows}"
            )

    def dataset(self, attrs: dict | None = None):
        """The field as an ``xarray.Dataset`` with dims (y, x); raises ``UserError`` if no pair was found."""
        import xarray as xr

        self._check()
        sums = self.grid.arrays
        n = sums["n"]
        with np.errstate(invalid="ignore", divide="ignore"):
            ux = sums["sx"] / n
            uy = sums["sy"] / n
            varx = np.clip(sums["sxx"] / n - ux**2, 0.0, None)
            vary = np.clip(sums["syy"] / n - uy**2, 0.0, None)
            semx = np.sqrt(varx / np.maximum(n - 1, 1))
            semy = np.sqrt(vary / np.maximum(n - 1, 1))
        semx[n < 2] = np.nan
        semy[n < 2] = np.nan
        packing = sums["area"] / (self.n_frames * self.h * self.h)
        band_n, band_s = self._blocks.blocks(self._band_sums())
        with np.errstate(invalid="ignore", divide="ignore"):
            band_uy = np.where(band_n > 0, band_s / band_n, np.nan)
        kind = self.averaging.name

        def var(values, units, long_name):
            return (("y", "x"), values, {"units": units, "long_name": long_name})

        ds = xr.Dataset(
            {
                "ux": var(ux, "cm/s", f"{kind}-averaged horizontal velocity (container frame)"),
                "uy": var(uy, "cm/s", f"{kind}-averaged vertical velocity"),
                "ux_sem": var(semx, "cm/s", "standard error of ux (samples taken as independent)"),
                "uy_sem": var(semy, "cm/s", "standard error of uy (samples taken as independent)"),
                "count": var(n.astype(np.int64), "1", f"number of {kind} displacement samples"),
                "packing": var(packing, "1", "time-averaged area fraction of grains"),
                "band_count": (
                    ("wall", "block", "y"),
                    band_n.astype(np.int64),
                    {"units": "1", "long_name": "samples in the wall band per block of cycles and row"},
                ),
                "band_uy": (
                    ("wall", "block", "y"),
                    band_uy,
                    {"units": "cm/s", "long_name": "mean u_y in the wall band per block of cycles and row"},
                ),
            },
            coords={
                "x": ("x", self.grid.x_centres(), {"units": "cm", "long_name": "cell centre x, container frame"}),
                "y": ("y", self.grid.y_centres(), {"units": "cm", "long_name": "cell centre y"}),
                "wall": ("wall", list(SIDES), {"long_name": "wall band"}),
                "block": (
                    "block",
                    np.arange(band_n.shape[1]) * self._blocks.block_cycles,
                    {"units": "drive cycles", "long_name": "first cycle of the block, from the first pair's"},
                ),
            },
        )
        ds.attrs.update(
            {
                "title": "shakerdeck cycle-averaged velocity field",
                "units": "cgs (cm, s)",
                "averaging": kind,
                "method": self.averaging.method,
                "frequency_Hz": self.drive.frequency,
                "amplitude_cm": self.drive.amplitude,
                "period_s": self.drive.period,
                "timestep_s": self.drive.timestep,
                "shake_start_step": int(self.drive.shake_start_step),
                "width_cm": self.width,
                "x_origin_cm": self.x_origin,
                "y_origin_cm": self.y_origin,
                "cell_cm": self.h,
                "cell_source": self.cell_source,
                "packing_radius_source": self.radius_source,
                "grain_types": json.dumps([int(t) for t in self.grain_types]),
                "n_frames": int(self.n_frames),
                "n_frame_pairs": int(self.n_pairs),
                "n_samples": int(self.n_samples),
                "n_samples_outside_grid": int(self.n_outside),
                "n_repeated_frames_skipped": int(self.n_skipped),
                "cycles_averaged": float(self.n_pairs / max(1, self.frames_per_period_estimate())),
                "band_block_cycles": int(self._blocks.block_cycles),
                "first_step": int(self.steps_range[0]),
                "last_step": int(self.steps_range[1]),
            }
        )
        for key, value in (attrs or {}).items():
            ds.attrs[key] = value if isinstance(value, str | int | float) else json.dumps(value, default=str)
        return ds

    def frames_per_period_estimate(self) -> int:
        """Frames per drive period (samples per cycle), from the frame count and the time span."""
        if self.n_frames < 2 or not self.steps_range:
            return 1
        span = self.drive.time(self.steps_range[1]) - self.drive.time(self.steps_range[0])
        per = (self.n_frames - 1) * self.drive.period / span if span > 0 else 1.0
        return max(1, round(per))


class CycleAverage(AnalysisBase):
    """MDAnalysis analysis feeding the frames of one dump into an accumulator (anything with ``add(frame)``).

    The accumulator is passed in (not created in ``_prepare``) so that several dump files of one run can be
    analysed in sequence into the same field, and several analyses (field, phases) can share one reading.
    """

    def __init__(self, reader, info: DumpInfo, accumulator, **kwargs) -> None:
        super().__init__(reader, **kwargs)
        self.info = info
        self.accumulator = accumulator

    def _prepare(self) -> None:
        self.results.n_frames_read = 0

    def _single_frame(self) -> None:
        self.accumulator.add(frame_from_ts(self.info, self._ts, self._ts.frame))
        self.results.n_frames_read += 1

    def _conclude(self) -> None:
        self.results.n_pairs = getattr(self.accumulator, "n_pairs", None)
