"""The cell grid of the analysis: square cells of about one mean grain diameter over the container width, rows
added upward as grains reach them; per-cell sums accumulated with ``numpy.bincount``. Lengths cm."""

from __future__ import annotations

import math

import numpy as np

from shakerdeck.analysis.dump import Frame
from shakerdeck.errors import UserError

DEFAULT_CELL = 2.0  # cm, the paper's mean grain diameter, used when the dump has no radius/diameter column
MAX_ROWS = 4000  # rows of the grid at most; samples above are counted as outside


def grain_radii(frame: Frame, grains: np.ndarray) -> np.ndarray | None:
    """Radii (cm) of the selected grains from a ``radius`` or ``diameter`` column, None without either."""
    if "radius" in frame.data:
        return frame.data["radius"][grains]
    if "diameter" in frame.data:
        return 0.5 * frame.data["diameter"][grains]
    return None


class CellGrid:
    """Cells of side ``h`` over ``x_origin ≤ x ≤ x_origin + width`` (container frame) and rows from ``y_origin``.

    The width is divided into a whole number ``nx`` of columns of about ``cell`` (cm; None: the grains' mean
    diameter in the first frame, ``DEFAULT_CELL`` without radii). Arrays registered with :meth:`new` have
    shape ``(*lead, ny, nx)`` and grow in ``ny`` together.
    """

    def __init__(
        self, width: float, *, x_origin: float = 0.0, y_origin: float = 0.0, cell: float | None = None
    ) -> None:
        if not (math.isfinite(width) and width > 0):
            raise UserError(f"width must be a positive length in cm (got {width!r}); pass --width")
        if cell is not None and not (math.isfinite(cell) and 0 < cell <= width):
            raise UserError(f"cell must be a positive length below the width (got {cell!r}); pass --cell")
        if cell is not None and width / cell > MAX_ROWS:
            raise UserError(
                f"--cell {cell:g} cm: the grid's {MAX_ROWS} rows of it reach only {MAX_ROWS * cell:.3g} "
                f"cm high, less than the {width:g} cm width; raise --cell (the default is the mean grain "
                "diameter)"
            )
        self.width = float(width)
        self.x_origin = float(x_origin)
        self.y_origin = float(y_origin)
        self.cell_request = cell
        self.nx = 0
        self.ny = 0
        self.h = 0.0
        self.cell_source = ""
        self.arrays: dict[str, np.ndarray] = {}

    @property
    def ready(self) -> bool:
        """True once :meth:`setup` has fixed the columns."""
        return self.nx > 0

    def setup(self, radii: np.ndarray | None) -> None:
        """Fix the cell size from the request or the first frame's grain radii (cm)."""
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

    def new(self, key: str, *lead: int) -> np.ndarray:
        """Register a zero array of shape ``(*lead, ny, nx)`` under ``key``."""
        self.arrays[key] = np.zeros((*lead, self.ny, self.nx))
        return self.arrays[key]

    def grow(self, rows: int) -> None:
        """Extend every registered array to ``rows`` rows (at most ``MAX_ROWS``)."""
        rows = min(rows, MAX_ROWS)
        if rows <= self.ny:
            return
        for key, arr in self.arrays.items():
            pad = np.zeros((*arr.shape[:-2], rows - arr.shape[-2], self.nx))
            self.arrays[key] = np.concatenate([arr, pad], axis=-2)
        self.ny = rows

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(flat cell index, inside)`` of container-frame positions ``xy`` (cm); grows the rows as needed."""
        ix = np.floor((xy[:, 0] - self.x_origin) / self.h).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.y_origin) / self.h).astype(np.int64)
        ok = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < MAX_ROWS)
        if ok.any():
            self.grow(int(iy[ok].max()) + 1)
        return iy * self.nx + ix, ok

    def rows(self, y: np.ndarray) -> np.ndarray:
        """Row index of heights ``y`` (cm; may lie outside the grid)."""
        return np.floor((y - self.y_origin) / self.h).astype(np.int64)

    def add(self, key: str, flat: np.ndarray, weights: np.ndarray | None = None, at: int | None = None) -> None:
        """Add ``weights`` (1 each if None) at the flat cells ``flat`` of array ``key`` (of its slice ``at``)."""
        arr = self.arrays[key] if at is None else self.arrays[key][at]
        arr += np.bincount(flat, weights=weights, minlength=arr.size).reshape(arr.shape)

    def x_centres(self) -> np.ndarray:
        """Column centres, cm (container frame)."""
        return self.x_origin + (np.arange(self.nx) + 0.5) * self.h

    def y_centres(self) -> np.ndarray:
        """Row centres, cm."""
        return self.y_origin + (np.arange(self.ny) + 0.5) * self.h
