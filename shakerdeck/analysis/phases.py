"""Phase-resolved fields: container-frame mean velocity, packing and wall gaps in ``K`` bins of the drive phase
(``analysis/phases.nc``). Units cgs (cm, s).

Method:

* The drive is ``x_wall = A sin(2π f t)``; the phase of time ``t`` is ``(f t) mod 1``. Bin ``k`` holds the
  phases ``[k/K, (k+1)/K)``.
* Samples come from *consecutive* frames (lag ``T/S`` for ``S`` frames per period, within ``PAIR_TOLERANCE``):
  the container-frame displacement divided by the lag, binned at the midpoint of the two positions, in the phase
  bin of the pair's mid-time. ``K`` must divide ``S`` so that every pair lies inside one bin (frames at phases
  ``j/S``, as shakerdeck writes them); pairs that start before the drive (t < 0) are left out.
* ``packing`` of bin k: the grains' disc areas π r² by centre cell, each pair contributing half of each of its
  two frames, divided by the bin's pair count and the cell area.
* ``gap`` (per wall and row): in each frame, the distance from the wall's inner face to the nearest grain's edge
  among the grains whose centre lies in that row (left: ``min(x − r) − x_origin``; right:
  ``x_origin + width − max(x + r)``, container frame; negative = overlapping the wall's face); averaged like the
  packing over the bin's pairs, over the frames in which the row holds grains.
* ``compression`` (per wall and bin): the fraction of the bin during which that wall moves towards the bed (left
  wall: ``cos 2πφ > 0``; right wall: ``cos 2πφ < 0``); exactly 0 or 1 when ``K`` is a multiple of 4.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence

import numpy as np

from shakerdeck.analysis.drive import Drive
from shakerdeck.analysis.dump import Frame
from shakerdeck.analysis.fields import PAIR_TOLERANCE, container_frame, grain_types_array
from shakerdeck.analysis.grid import MAX_ROWS, CellGrid
from shakerdeck.analysis.wallband import SIDES
from shakerdeck.errors import UserError

FIELD = "[run] snapshots_per_cycle"


def check_phases(n_phases: int, frames_per_period: float, *, from_spec: bool) -> int:
    """``S`` (frames per period, int) if ``n_phases`` divides it; else a UserError naming what to change.

    ``from_spec``: ``S`` is the run's ``snapshots_per_cycle`` (the message names the spec field) rather than
    estimated from a foreign dump's steps.
    """
    if not isinstance(n_phases, int) or n_phases < 2:
        raise UserError(f"--phases must be an integer >= 2 (got {n_phases!r}), e.g. --phases 8")
    s = round(frames_per_period)
    if from_spec:
        if s < n_phases or s % n_phases:
            raise UserError(
                f"--phases {n_phases} needs {FIELD} >= {n_phases} and a multiple of {n_phases} (this "
                f"run has {s}); regenerate the run with snapshots_per_cycle = "
                f"{n_phases * (2 // math.gcd(n_phases, 2))} (it must be even) or a multiple"
            )
        return s
    if s < 1 or abs(frames_per_period - s) > PAIR_TOLERANCE * s:
        raise UserError(
            f"--phases {n_phases}: the dump holds {frames_per_period:.3g} frames per drive period, not "
            "a whole number; check --frequency and --timestep, or dump every T/K"
        )
    if s < n_phases or s % n_phases:
        raise UserError(
            f"--phases {n_phases} needs a multiple of {n_phases} frames per drive period (the dump "
            f"holds {s}); dump {n_phases} or a multiple of {n_phases} frames per period"
        )
    return s


def frames_per_period(steps: Sequence[int] | np.ndarray, drive: Drive) -> float:
    """Frames per drive period of a dump, from the median step difference of its frames."""
    diffs: np.ndarray = np.diff(np.asarray(steps, dtype=np.int64))
    diffs = diffs[diffs > 0]
    if len(diffs) == 0:
        raise UserError("--phases needs at least two frames with increasing steps in the dump")
    return drive.period / (float(np.median(diffs)) * drive.timestep)


def compression_fraction(k: int, n_phases: int, side: str) -> float:
    """Fraction of phase bin ``k`` during which the wall ``side`` moves towards the bed."""
    a, b = k / n_phases, (k + 1) / n_phases
    towards = [(0.0, 0.25), (0.75, 1.0)] if side == "left" else [(0.25, 0.75)]
    overlap = sum(max(0.0, min(b, hi) - max(a, lo)) for lo, hi in towards)
    return overlap / (b - a)


def mean_wall_velocity(drive: Drive, k: int, n_phases: int) -> float:
    """Mean wall velocity over phase bin ``k``, cm/s (``A ω cos 2πφ`` averaged over the bin)."""
    a, b = 2 * math.pi * k / n_phases, 2 * math.pi * (k + 1) / n_phases
    omega = 2 * math.pi * drive.frequency
    return drive.amplitude * omega * (math.sin(b) - math.sin(a)) / (b - a)


class PhaseAccumulator:
    """Per-phase-bin sums of consecutive-frame displacement samples, grain area and wall gaps.

    Parameters
    ----------
    drive : Drive
    width : float
        Inner width of the container, cm.
    grain_types : sequence of int
    n_phases : int
        ``K``, the number of phase bins.
    frames_per_period : int
        ``S``; ``K`` must divide it (checked by :func:`check_phases`).
    x_origin, y_origin, cell, radius
        As for :class:`~shakerdeck.analysis.fields.CycleAccumulator` (cm).
    """

    def __init__(
        self,
        drive: Drive,
        width: float,
        grain_types: Sequence[int],
        n_phases: int,
        frames_per_period: int,
        *,
        x_origin: float = 0.0,
        y_origin: float = 0.0,
        cell: float | None = None,
        radius: float | None = None,
    ) -> None:
        if frames_per_period % n_phases:
            raise UserError(f"--phases {n_phases} must divide the frames per period ({frames_per_period})")
        self.drive = drive
        self.grid = CellGrid(width, x_origin=x_origin, y_origin=y_origin, cell=cell)
        self.grain_types = grain_types_array(grain_types)
        self.n_phases = int(n_phases)
        self.frames_per_period = int(frames_per_period)
        self.radius_request = radius
        self.radius_source = ""
        self._prev: dict | None = None
        self._gap_sum = np.zeros((self.n_phases, 2, 0))
        self._gap_n = np.zeros((self.n_phases, 2, 0))
        self.pairs = np.zeros(self.n_phases, dtype=np.int64)
        self.n_frames = 0
        self.n_outside = 0
        self.last_step: int | None = None
        self.n_skipped = 0
        self.steps_range: list[int] = []

    def _setup(self, radii: np.ndarray | None) -> None:
        self.grid.setup(radii)
        for key in ("n", "sx", "sy", "sxx", "syy", "area"):
            self.grid.new(key, self.n_phases)
        if radii is not None:
            self.radius_source = "dump column"
        elif self.radius_request is not None:
            self.radius_source = "given"
        else:
            self.radius_source = "assumed cell/2 (no radius column)"

    def _gaps(self, xy: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(gap, has_grains)``, each (2 walls, ny): per-row wall gaps of one frame (cm)."""
        iy = self.grid.rows(xy[:, 1])
        ok = (iy >= 0) & (iy < MAX_ROWS)
        if ok.any():
            self.grid.grow(int(iy[ok].max()) + 1)
        ny = self.grid.ny
        iy, x, r = iy[ok], xy[ok, 0], radii[ok]
        gap = np.full((2, ny), np.inf)
        np.minimum.at(gap[0], iy, x - r - self.grid.x_origin)
        np.minimum.at(gap[1], iy, self.grid.x_origin + self.grid.width - (x + r))
        has = np.isfinite(gap)
        return np.where(has, gap, 0.0), has.astype(float)

    def add(self, frame: Frame) -> None:
        """Add one frame (atoms sorted by id)."""
        sample = container_frame(self, frame)
        if sample is None:
            return
        grains, radii, t, xy = sample
        flat, ok = self.grid.cells(xy)
        gap, has = self._gaps(xy, radii)
        cur = {
            "t": t,
            "ids": frame.ids[grains],
            "xy": xy,
            "flat": flat[ok],
            "area": np.pi * radii[ok] ** 2,
            "gap": gap,
            "has": has,
            "step": frame.step,
        }
        self.n_frames += 1
        prev, self._prev = self._prev, cur
        if prev is None or prev["t"] < 0:
            return
        lag = self.drive.period / self.frames_per_period
        if abs((t - prev["t"]) - lag) > PAIR_TOLERANCE * lag:
            return
        self._pair(prev, cur)

    def _pair(self, a: dict, b: dict) -> None:
        if not np.array_equal(a["ids"], b["ids"]):
            raise UserError(
                f"the grain ids change before step {b['step']}; the analysis needs the same grains in "
                "every frame (dump a fixed group)"
            )
        k = min(self.n_phases - 1, int(self.drive.phase(0.5 * (a["t"] + b["t"])) * self.n_phases))
        lag = b["t"] - a["t"]
        mid = 0.5 * (a["xy"] + b["xy"])
        flat, ok = self.grid.cells(mid)
        self.n_outside += int((~ok).sum())
        vel = (b["xy"] - a["xy"])[ok] / lag
        flat = flat[ok]
        g = self.grid
        g.add("n", flat, at=k)
        g.add("sx", flat, vel[:, 0], at=k)
        g.add("sy", flat, vel[:, 1], at=k)
        g.add("sxx", flat, vel[:, 0] ** 2, at=k)
        g.add("syy", flat, vel[:, 1] ** 2, at=k)
        g.add("area", np.concatenate([a["flat"], b["flat"]]), 0.5 * np.concatenate([a["area"], b["area"]]), at=k)
        ny = g.ny
        if self._gap_sum.shape[-1] < ny:
            pad = np.zeros((self.n_phases, 2, ny - self._gap_sum.shape[-1]))
            self._gap_sum = np.concatenate([self._gap_sum, pad], axis=-1)
            self._gap_n = np.concatenate([self._gap_n, pad], axis=-1)
        for fr in (a, b):
            m = fr["gap"].shape[-1]
            self._gap_sum[k, :, :m] += 0.5 * fr["gap"] * fr["has"]
            self._gap_n[k, :, :m] += 0.5 * fr["has"]
        self.pairs[k] += 1

    def dataset(self, attrs: dict | None = None):
        """The phase-resolved field as an ``xarray.Dataset`` (dims phase, y, x; gaps phase, wall, y)."""
        import xarray as xr

        if self.n_frames == 0:
            raise UserError("no frame was read; the dump is empty")
        if self.pairs.sum() == 0:
            raise UserError(
                f"--phases: no two consecutive frames are {self.drive.period / self.frames_per_period:g} s "
                "apart (a drive period over the frames per period); check --frequency and --timestep"
            )
        s = self.grid.arrays
        n = s["n"]
        with np.errstate(invalid="ignore", divide="ignore"):
            ux, uy = s["sx"] / n, s["sy"] / n
            semx = np.sqrt(np.clip(s["sxx"] / n - ux**2, 0.0, None) / np.maximum(n - 1, 1))
            semy = np.sqrt(np.clip(s["syy"] / n - uy**2, 0.0, None) / np.maximum(n - 1, 1))
            packing = s["area"] / (self.pairs[:, None, None] * self.grid.h**2)
            ny = self.grid.ny
            gs = np.zeros((self.n_phases, 2, ny))
            gn = np.zeros((self.n_phases, 2, ny))
            m = min(ny, self._gap_sum.shape[-1])
            gs[..., :m], gn[..., :m] = self._gap_sum[..., :m], self._gap_n[..., :m]
            gap = np.where(gn > 0, gs / gn, np.nan)
        semx[n < 2] = np.nan
        semy[n < 2] = np.nan
        packing[self.pairs == 0] = np.nan
        K = self.n_phases
        ks = np.arange(K)

        def var(values, units, long_name):
            return (("phase", "y", "x"), values, {"units": units, "long_name": long_name})

        comp = np.array([[compression_fraction(k, K, side) for k in range(K)] for side in SIDES])
        ds = xr.Dataset(
            {
                "ux": var(ux, "cm/s", "phase-resolved horizontal velocity (container frame)"),
                "uy": var(uy, "cm/s", "phase-resolved vertical velocity"),
                "ux_sem": var(semx, "cm/s", "standard error of ux (samples taken as independent)"),
                "uy_sem": var(semy, "cm/s", "standard error of uy (samples taken as independent)"),
                "count": var(n.astype(np.int64), "1", "number of consecutive-frame displacement samples"),
                "packing": var(packing, "1", "area fraction of grains in the phase bin"),
                "gap": (
                    ("phase", "wall", "y"),
                    gap,
                    {
                        "units": "cm",
                        "long_name": "distance from the wall's inner face to the nearest grain's edge in the row",
                    },
                ),
                "gap_frames": (
                    ("phase", "wall", "y"),
                    gn,
                    {"units": "1", "long_name": "frames (halves per pair) in which the row holds grains"},
                ),
                "compression": (
                    ("wall", "phase"),
                    comp,
                    {"units": "1", "long_name": "fraction of the bin with the wall moving towards the bed"},
                ),
                "pairs": (("phase",), self.pairs.copy(), {"units": "1", "long_name": "frame pairs in the bin"}),
            },
            coords={
                "phase": ("phase", ks, {"long_name": "phase bin k: drive phase in [k/K, (k+1)/K)"}),
                "phase_centre": ("phase", (ks + 0.5) / K, {"units": "periods", "long_name": "bin centre phase"}),
                "wall_x": (
                    "phase",
                    self.drive.amplitude * np.sin(2 * np.pi * (ks + 0.5) / K),
                    {"units": "cm", "long_name": "wall displacement A sin(2π φ) at the bin centre"},
                ),
                "wall_velocity": (
                    "phase",
                    [mean_wall_velocity(self.drive, int(k), K) for k in ks],
                    {"units": "cm/s", "long_name": "mean wall velocity over the bin"},
                ),
                "x": ("x", self.grid.x_centres(), {"units": "cm", "long_name": "cell centre x, container frame"}),
                "y": ("y", self.grid.y_centres(), {"units": "cm", "long_name": "cell centre y"}),
                "wall": ("wall", list(SIDES), {"long_name": "wall"}),
            },
        )
        ds.attrs.update(
            {
                "title": "shakerdeck phase-resolved velocity field",
                "units": "cgs (cm, s)",
                "method": "container-frame displacement between consecutive frames divided by the lag, binned at the "
                "midpoint in the phase bin of the pair's mid-time; packing and gaps from both frames",
                "n_phases": K,
                "frames_per_period": self.frames_per_period,
                "frequency_Hz": self.drive.frequency,
                "amplitude_cm": self.drive.amplitude,
                "period_s": self.drive.period,
                "timestep_s": self.drive.timestep,
                "shake_start_step": int(self.drive.shake_start_step),
                "width_cm": self.grid.width,
                "x_origin_cm": self.grid.x_origin,
                "y_origin_cm": self.grid.y_origin,
                "cell_cm": self.grid.h,
                "cell_source": self.grid.cell_source,
                "packing_radius_source": self.radius_source,
                "grain_types": json.dumps([int(t) for t in self.grain_types]),
                "n_frames": int(self.n_frames),
                "n_frame_pairs": int(self.pairs.sum()),
                "n_samples_outside_grid": int(self.n_outside),
                "cycles_averaged": float(self.pairs.sum() / self.frames_per_period),
                "first_step": int(self.steps_range[0]),
                "last_step": int(self.steps_range[1]),
            }
        )
        for key, value in (attrs or {}).items():
            ds.attrs[key] = value if isinstance(value, str | int | float) else json.dumps(value, default=str)
        return ds
