"""Cycle-averaged velocity fields from dump frames (the paper's averaging, Fig. 2).

Method (cgs units throughout):

* Frame time ``t = (step - shake_start_step) * timestep``; positions go to the container frame by subtracting the
  wall displacement ``amplitude * sin(2π frequency t)`` from x.
* Every frame is paired with the frame closest to one drive period ``T = 1/frequency`` earlier (if within
  ``2 %`` of T); with
  the usual two snapshots per cycle (phases 0 and π) each grain thus gives two samples per cycle. The sample is the
  grain's container-frame displacement over that period divided by the pair's time lag (≈ T), binned at the
  midpoint of the two positions.
* Cells are squares of about one mean grain diameter (``cell``; the width is divided into a whole number of
  columns); rows start at ``y_origin`` and are added as grains reach them.
* Per cell: ``ux, uy`` (mean sample velocity, cm/s), their standard errors ``ux_sem, uy_sem`` (cm/s, from the
  sample scatter, samples taken as independent), ``count`` (samples), ``packing`` (time-averaged area fraction:
  every frame, each grain's disc area π r² goes to the cell holding its centre).

Only the grain types enter; wall particles are ignored. Memory is independent of the number of frames: only the
frames of the last period are kept.
"""

from __future__ import annotations

import json
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from shakerdeck.analysis.dump import DumpInfo, Frame, frame_from_ts
from shakerdeck.errors import UserError

PAIR_TOLERANCE = 0.02  # a frame pair counts as one period apart if |lag - T| <= PAIR_TOLERANCE * T
DEFAULT_CELL = 2.0  # cm, the paper's mean grain diameter, used when the dump has no radius/diameter column
MAX_ROWS = 4000  # rows of the grid at most; samples above are counted as outside


@dataclass(frozen=True)
class Drive:
    """The container's horizontal drive ``x_wall(t) = amplitude sin(2π frequency t)``.

    Parameters
    ----------
    frequency : float
        Hz.
    amplitude : float
        cm.
    timestep : float
        s per step.
    shake_start_step : int
        Step at which the drive phase is 0.
    """

    frequency: float
    amplitude: float
    timestep: float
    shake_start_step: int = 0

    def __post_init__(self) -> None:
        for name in ("frequency", "timestep"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise UserError(f"{name} must be a positive number (got {value!r}); pass --{name}")
        if not math.isfinite(self.amplitude) or self.amplitude < 0:
            raise UserError(f"amplitude must be a non-negative number (got {self.amplitude!r}); pass --amplitude")

    @property
    def period(self) -> float:
        """Drive period, s."""
        return 1.0 / self.frequency

    def time(self, step: int) -> float:
        """Time since the drive started, s."""
        return (step - self.shake_start_step) * self.timestep

    def wall_x(self, t: float) -> float:
        """Wall displacement at time ``t``, cm (0 before the drive starts, t < 0)."""
        if t < 0:
            return 0.0
        return self.amplitude * math.sin(2.0 * math.pi * self.frequency * t)


class CycleAccumulator:
    """Accumulates per-cell sums of one-period displacements and of grain area, frame by frame.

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
    ) -> None:
        if not (math.isfinite(width) and width > 0):
            raise UserError(f"width must be a positive length in cm (got {width!r}); pass --width")
        if cell is not None and not (math.isfinite(cell) and 0 < cell <= width):
            raise UserError(f"cell must be a positive length below the width (got {cell!r}); pass --cell")
        if not grain_types:
            raise UserError("grain types are empty; pass --grain-types, e.g. --grain-types 1")
        self.drive = drive
        self.width = float(width)
        self.grain_types = np.asarray(sorted({int(t) for t in grain_types}), dtype=np.int64)
        self.x_origin = float(x_origin)
        self.y_origin = float(y_origin)
        self.cell_request = cell
        self.radius_request = radius
        self.nx = 0
        self.h = 0.0
        self.ny = 0
        self.cell_source = ""
        self.radius_source = ""
        self._buffer: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._sums: dict[str, np.ndarray] = {}
        self.n_frames = 0
        self.n_pairs = 0
        self.n_samples = 0
        self.n_outside = 0
        self.last_step: int | None = None
        self.n_skipped = 0
        self.steps_range: list[int] = []

    # -- grid -------------------------------------------------------------------------------------------------
    def _setup(self, frame: Frame, radii: np.ndarray | None) -> None:
        if self.cell_request is not None:
            cell = float(self.cell_request)
            self.cell_source = "given"
        elif radii is not None and len(radii):
            cell = float(2.0 * np.mean(radii))
            self.cell_source = "mean grain diameter of the first frame"
        else:
            cell = DEFAULT_CELL
            self.cell_source = "default (no radius column in the dump)"
        self.nx = max(1, round(self.width / cell))
        self.h = self.width / self.nx
        self.ny = 0
        for key in ("n", "sx", "sy", "sxx", "syy", "area"):
            self._sums[key] = np.zeros((0, self.nx))

    def _grow(self, rows: int) -> None:
        rows = min(rows, MAX_ROWS)
        if rows <= self.ny:
            return
        for key, arr in self._sums.items():
            self._sums[key] = np.vstack([arr, np.zeros((rows - arr.shape[0], self.nx))])
        self.ny = rows

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ix = np.floor((xy[:, 0] - self.x_origin) / self.h).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.y_origin) / self.h).astype(np.int64)
        ok = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < MAX_ROWS)
        if ok.any():
            self._grow(int(iy[ok].max()) + 1)
        return iy * self.nx + ix, ok

    def _add(self, key: str, flat: np.ndarray, weights: np.ndarray | None) -> None:
        arr = self._sums[key]
        arr += np.bincount(flat, weights=weights, minlength=arr.size).reshape(arr.shape)

    # -- frames -----------------------------------------------------------------------------------------------
    def add(self, frame: Frame) -> None:
        """Add one frame (atoms sorted by id)."""
        if self.last_step is not None and frame.step <= self.last_step:
            self.n_skipped += 1  # repeated frame, e.g. the overlap of a restarted run's dump files
            return
        self.last_step = frame.step
        grains = np.isin(frame.types, self.grain_types)
        if not grains.any():
            raise UserError(
                f"no atoms of grain type(s) {' '.join(map(str, self.grain_types))} at step {frame.step}; "
                f"the dump has types {' '.join(map(str, np.unique(frame.types)))}: pass --grain-types"
            )
        radii = None
        if "radius" in frame.data:
            radii = frame.data["radius"][grains]
        elif "diameter" in frame.data:
            radii = 0.5 * frame.data["diameter"][grains]
        if not self._sums:
            self._setup(frame, radii)
            if radii is not None:
                self.radius_source = "dump column"
            elif self.radius_request is not None:
                self.radius_source = "given"
            else:
                self.radius_source = "assumed cell/2 (no radius column)"
            self.steps_range = [frame.step, frame.step]
        self.steps_range[1] = frame.step
        if radii is None:
            r = self.radius_request if self.radius_request is not None else 0.5 * self.h
            radii = np.full(int(grains.sum()), float(r))
        t = self.drive.time(frame.step)
        xy = frame.positions[grains, :2].copy()
        xy[:, 0] -= self.drive.wall_x(t)
        ids = frame.ids[grains]
        self.n_frames += 1

        flat, ok = self._cells(xy)
        self._add("area", flat[ok], np.pi * radii[ok] ** 2)

        period = self.drive.period
        tol = PAIR_TOLERANCE * period
        while self._buffer and t - self._buffer[0][0] > period + tol:
            self._buffer.popleft()
        best = min(self._buffer, key=lambda e: abs((t - e[0]) - period), default=None)
        if best is not None and abs((t - best[0]) - period) <= tol:
            self._pair(t - best[0], best[1], best[2], ids, xy, frame.step)
        self._buffer.append((t, ids, xy))

    def _pair(self, lag: float, ids0: np.ndarray, xy0: np.ndarray, ids1: np.ndarray, xy1: np.ndarray,
              step: int) -> None:
        if not np.array_equal(ids0, ids1):
            raise UserError(f"the grain ids change before step {step}; the analysis needs the same grains in "
                            "every frame (dump a fixed group)")
        disp = xy1 - xy0
        mid = 0.5 * (xy0 + xy1)
        flat, ok = self._cells(mid)
        self.n_outside += int((~ok).sum())
        vel = disp[ok] / lag
        flat = flat[ok]
        self._add("n", flat, None)
        self._add("sx", flat, vel[:, 0])
        self._add("sy", flat, vel[:, 1])
        self._add("sxx", flat, vel[:, 0] ** 2)
        self._add("syy", flat, vel[:, 1] ** 2)
        self.n_pairs += 1
        self.n_samples += int(ok.sum())

    # -- result -----------------------------------------------------------------------------------------------
    def dataset(self, attrs: dict | None = None):
        """The field as an ``xarray.Dataset`` with dims (y, x); raises ``UserError`` if no pair was found."""
        import xarray as xr

        if self.n_frames == 0:
            raise UserError("no frame was read; the dump is empty")
        if self.n_pairs == 0:
            raise UserError(
                f"no two frames are one drive period ({self.drive.period:g} s) apart: check --frequency and "
                "--timestep (frame time = timestep × step) and dump at least two frames per period over a period"
            )
        if self.n_samples == 0 or self.n_outside > 0.5 * (self.n_samples + self.n_outside):
            raise UserError(
                f"most grains lie outside {self.x_origin:g} ≤ x ≤ {self.x_origin + self.width:g} in the container "
                "frame; check --width and --x-origin (x of the left inner wall at rest)"
            )
        n = self._sums["n"]
        with np.errstate(invalid="ignore", divide="ignore"):
            ux = self._sums["sx"] / n
            uy = self._sums["sy"] / n
            varx = np.clip(self._sums["sxx"] / n - ux**2, 0.0, None)
            vary = np.clip(self._sums["syy"] / n - uy**2, 0.0, None)
            semx = np.sqrt(varx / np.maximum(n - 1, 1))
            semy = np.sqrt(vary / np.maximum(n - 1, 1))
        semx[n < 2] = np.nan
        semy[n < 2] = np.nan
        packing = self._sums["area"] / (self.n_frames * self.h * self.h)
        x = self.x_origin + (np.arange(self.nx) + 0.5) * self.h
        y = self.y_origin + (np.arange(self.ny) + 0.5) * self.h

        def var(values, units, long_name):
            return (("y", "x"), values, {"units": units, "long_name": long_name})

        ds = xr.Dataset(
            {
                "ux": var(ux, "cm/s", "cycle-averaged horizontal velocity (container frame)"),
                "uy": var(uy, "cm/s", "cycle-averaged vertical velocity"),
                "ux_sem": var(semx, "cm/s", "standard error of ux (samples taken as independent)"),
                "uy_sem": var(semy, "cm/s", "standard error of uy (samples taken as independent)"),
                "count": var(n.astype(np.int64), "1", "number of one-period displacement samples"),
                "packing": var(packing, "1", "time-averaged area fraction of grains"),
            },
            coords={
                "x": ("x", x, {"units": "cm", "long_name": "cell centre x, container frame"}),
                "y": ("y", y, {"units": "cm", "long_name": "cell centre y"}),
            },
        )
        ds.attrs.update(
            {
                "title": "shakerdeck cycle-averaged velocity field",
                "units": "cgs (cm, s)",
                "method": "one-period container-frame displacement of every grain between frame pairs one drive "
                "period apart, divided by the lag, binned at the midpoint; packing from disc areas by centre",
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
    """MDAnalysis analysis feeding the frames of one dump into a :class:`CycleAccumulator`.

    The accumulator is passed in (not created in ``_prepare``) so that several dump files of one run can be
    analysed in sequence into the same field.
    """

    def __init__(self, reader, info: DumpInfo, accumulator: CycleAccumulator, **kwargs) -> None:
        super().__init__(reader, **kwargs)
        self.info = info
        self.accumulator = accumulator

    def _prepare(self) -> None:
        self.results.n_frames_read = 0

    def _single_frame(self) -> None:
        self.accumulator.add(frame_from_ts(self.info, self._ts, self._ts.frame))
        self.results.n_frames_read += 1

    def _conclude(self) -> None:
        self.results.n_pairs = self.accumulator.n_pairs
