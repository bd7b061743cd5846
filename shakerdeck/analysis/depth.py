"""The flow of a 3D slab resolved in depth: do the front and back plates drag the grains? Velocities cm/s, lengths cm.

The depth-averaged analysis (``fields.nc``, ``pattern.json``) reads x and y only, so every table and map works
for a slab unchanged; this module adds what only a slab has, from the same frames:

* **Layers.** z (the slab's depth 0 … D, plates at z = 0 and z = D) is cut into layers: by default the
  ``front`` layer within one mean diameter d̄ of the front plate, the ``middle`` and the ``back`` layer within d̄
  of the back plate (a periodic slab, which has no plates, or one too thin for three such layers: equal thirds
  named ``z0``, ``z1``, ``z2``); or ``n`` equal bins.
* **Velocities.** As the wall-flow headline (:mod:`shakerdeck.analysis.observable`): the one-period chord of every
  grain from every frame to the frame one drive period later, u = Δr / T, binned at the chord's midpoint (x, y in
  the container frame, the cell grid of the depth-averaged field; z folded into the period where z is periodic).
  Per layer: ``ux``, ``uy`` and their independent-samples ``*_sem`` in every cell, ``count``.
* **Wall bands by layer.** u_y in the wall bands (:mod:`shakerdeck.analysis.wallband`: ``WALL_BAND`` columns
  next to each side wall, from ``BOTTOM_SKIP`` rows up to the surface) of each layer, count-weighted, with the
  standard error by blocking over cycles (the chord belongs to the cycle of its later frame; the blocking rule
  of ``wallband``); ``plate_drag`` = plate layers' mean minus the middle's, with its error.

Outputs (:func:`write_depth`): ``depth.nc`` (dims ``layer``, ``y``, ``x``), ``depth.json`` and ``depth.png``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.analysis.drive import Drive
from shakerdeck.analysis.dump import Frame
from shakerdeck.analysis.fields import PAIR_TOLERANCE, container_frame, grain_types_array
from shakerdeck.analysis.grid import CellGrid
from shakerdeck.analysis.wallband import SIDES, _blocked, band_columns, band_rows
from shakerdeck.errors import UserError

DEPTH_OUTPUTS = ("depth.nc", "depth.json", "depth.png")


def layer_edges(depth: float, diameter: float, periodic: bool, n: int | None = None) -> tuple[np.ndarray, list[str]]:
    """z edges (cm) and names of the layers of a slab ``depth`` deep (module docstring)."""
    if not (math.isfinite(depth) and depth > 0):
        raise UserError(f"the slab depth must be a positive length in cm (got {depth!r})")
    if n is not None:
        if n < 1:
            raise UserError(f"the number of depth layers must be at least 1 (got {n})")
        return np.linspace(0.0, depth, n + 1), [f"z{k}" for k in range(n)]
    if periodic or depth < 3.0 * diameter:
        return np.linspace(0.0, depth, 4), ["z0", "z1", "z2"]
    return np.array([0.0, diameter, depth - diameter, depth]), ["front", "middle", "back"]


class DepthAccumulator:
    """Streams frames into the depth-resolved chords (module docstring); memory: one period's frames.

    Parameters
    ----------
    drive, width, grain_types, frames_per_period, x_origin, y_origin, cell
        As for :class:`~shakerdeck.analysis.observable.WallFlowAccumulator` (cm, the same grid).
    depth
        The slab's inner depth D (cm; plates at z = 0 and z = D).
    periodic
        z periodic with period D (no plates).
    layers
        ``None``: front / middle / back; an int: that many equal z bins.
    """

    def __init__(
        self,
        drive: Drive,
        width: float,
        grain_types: Sequence[int],
        frames_per_period: int,
        *,
        depth: float,
        periodic: bool = False,
        layers: int | None = None,
        x_origin: float = 0.0,
        y_origin: float = 0.0,
        cell: float | None = None,
    ) -> None:
        self.drive = drive
        self.grid = CellGrid(width, x_origin=x_origin, y_origin=y_origin, cell=cell)
        self.grain_types = grain_types_array(grain_types)
        self.S = max(1, int(frames_per_period))
        self.depth = float(depth)
        self.periodic = bool(periodic)
        self.layers_request = layers
        layer_edges(self.depth, 1.0, self.periodic, layers)  # checks the arguments now
        self.radius_request = None
        self.last_step: int | None = None
        self.n_skipped = 0
        self.steps_range: list[int] = []
        self.n_pairs = 0
        self.edges = np.zeros(0)
        self.names: list[str] = []
        self._buffer: deque[dict] = deque(maxlen=self.S + 1)
        self._cycles: dict[int, np.ndarray] = {}  # cycle -> (2 n/s, layers, 2 sides, ny) wall-band row sums

    def _setup(self, radii: np.ndarray | None) -> None:
        self.grid.setup(radii)
        self.edges, self.names = layer_edges(self.depth, self.grid.h, self.periodic, self.layers_request)
        nl = len(self.names)
        for key in ("n", "sx", "sy", "qx", "qy"):
            self.grid.new(key, nl)

    def add(self, frame: Frame) -> None:
        """Add one frame (atoms sorted by id)."""
        sample = container_frame(self, frame)
        if sample is None:
            return
        grains, _, t, xy = sample
        self.grid.cells(xy)
        cur = {"t": t, "ids": frame.ids[grains], "xy": xy, "z": frame.positions[grains, 2].astype(float)}
        period = self.drive.period
        first = next((e for e in self._buffer if abs((t - e["t"]) - period) <= PAIR_TOLERANCE * period), None)
        self._buffer.append(cur)
        if first is not None:
            if not np.array_equal(first["ids"], cur["ids"]):
                raise UserError(
                    "the grain ids change between frames; the depth analysis needs the same grains in "
                    "every frame (dump a fixed group)"
                )
            self._pair(first, cur)

    def _layer(self, z: np.ndarray) -> np.ndarray:
        k = np.searchsorted(self.edges, z, side="right") - 1
        return np.where((z >= self.edges[0]) & (z <= self.edges[-1]), np.clip(k, 0, len(self.names) - 1), -1)

    def _pair(self, a: dict, b: dict) -> None:
        g = self.grid
        lag = b["t"] - a["t"]
        mid = 0.5 * (a["xy"] + b["xy"])
        dz = b["z"] - a["z"]
        if self.periodic:
            dz -= self.depth * np.round(dz / self.depth)
        zmid = a["z"] + 0.5 * dz
        if self.periodic:
            zmid = np.mod(zmid, self.depth)
        vel = (b["xy"] - a["xy"]) / lag
        flat, ok = g.cells(mid)
        layer = self._layer(zmid)
        ok &= layer >= 0
        cells = g.ny * g.nx
        index = layer[ok] * cells + flat[ok]
        size = len(self.names) * cells
        for key, w in (
            ("n", None),
            ("sx", vel[ok, 0]),
            ("sy", vel[ok, 1]),
            ("qx", vel[ok, 0] ** 2),
            ("qy", vel[ok, 1] ** 2),
        ):
            g.arrays[key] += np.bincount(index, weights=w, minlength=size).reshape(g.arrays[key].shape)
        # wall-band rows per layer and side, for the blocks over cycles
        cycle = math.floor(b["t"] / self.drive.period + 1e-6)
        ix, iy = np.floor((mid[:, 0] - g.x_origin) / g.h).astype(np.int64), g.rows(mid[:, 1])
        cols = band_columns(g.nx)
        sums = np.zeros((2, len(self.names), 2, g.ny))
        for side_i, side in enumerate(SIDES):
            c = cols[side]
            m = ok & (ix >= c.start) & (ix < c.stop) & (iy >= 0) & (iy < g.ny)
            key = layer[m] * g.ny + iy[m]
            sums[0, :, side_i] += np.bincount(key, minlength=len(self.names) * g.ny).reshape(-1, g.ny)
            sums[1, :, side_i] += np.bincount(key, weights=vel[m, 1], minlength=len(self.names) * g.ny).reshape(
                -1, g.ny
            )
        old = self._cycles.get(cycle)
        if old is not None and old.shape[-1] < g.ny:
            old = np.concatenate([old, np.zeros((*old.shape[:-1], g.ny - old.shape[-1]))], axis=-1)
        self._cycles[cycle] = sums if old is None else old + sums
        self.n_pairs += 1

    # -- results ----------------------------------------------------------------------------------------------
    def dataset(self, attrs: dict[str, Any] | None = None):
        """The layers' fields as an ``xarray.Dataset`` (dims ``layer``, ``y``, ``x``; cm/s)."""
        import xarray as xr

        if self.n_pairs == 0:
            raise UserError(
                "no two frames one drive period apart: the depth analysis needs at least a period of frames"
            )
        g = self.grid
        n = g.arrays["n"]
        with np.errstate(invalid="ignore", divide="ignore"):
            out = {}
            for c in ("x", "y"):
                mean = g.arrays["s" + c] / n
                var = g.arrays["q" + c] / n - mean**2
                out["u" + c] = np.where(n > 0, mean, np.nan)
                out["u" + c + "_sem"] = np.where(n > 1, np.sqrt(np.maximum(var, 0.0) / np.maximum(n - 1, 1)), np.nan)
        dims = ("layer", "y", "x")
        ds = xr.Dataset(
            {**{k: (dims, v) for k, v in out.items()}, "count": (dims, n)},
            coords={
                "layer": self.names,
                "x": g.x_centres(),
                "y": g.y_centres(),
                "z_lo": ("layer", self.edges[:-1]),
                "z_hi": ("layer", self.edges[1:]),
            },
        )
        ds.attrs.update(
            {
                "depth_cm": self.depth,
                "periodic_z": int(self.periodic),
                "cell_cm": g.h,
                "n_pairs": self.n_pairs,
                "method": "one-period chords binned at their midpoints by layer",
            }
        )
        ds.attrs.update({k: v for k, v in (attrs or {}).items() if isinstance(v, str | int | float)})
        return ds

    def summary(self, surface: float) -> dict[str, Any]:
        """Per layer: z range and wall-band u_y (left, right, both: mean, blocked sem); the plates' drag."""
        g = self.grid
        rows = band_rows(g.y_centres(), surface) if math.isfinite(surface) else np.arange(0)
        cycles = sorted(self._cycles)
        blocks = np.zeros((len(cycles), 2, len(self.names), 2))
        for k, c in enumerate(cycles):
            arr = self._cycles[c]
            r = rows[rows < arr.shape[-1]]
            blocks[k] = arr[..., r].sum(axis=-1)
        layers: dict[str, Any] = {}
        for li, name in enumerate(self.names):
            entry: dict[str, Any] = {"z_range": [float(self.edges[li]), float(self.edges[li + 1])]}
            for side_i, side in enumerate((*SIDES, "both")):
                if side == "both":
                    bn, bs = blocks[:, 0, li].sum(axis=-1), blocks[:, 1, li].sum(axis=-1)
                else:
                    bn, bs = blocks[:, 0, li, side_i], blocks[:, 1, li, side_i]
                entry[side] = _band(bn, bs)
            layers[name] = entry
        out: dict[str, Any] = {
            "layers": layers,
            "names": self.names,
            "depth_cm": self.depth,
            "periodic_z": self.periodic,
            "surface_height": surface,
            "band_rows": len(rows),
            "cycles": len(cycles),
        }
        if self.names == ["front", "middle", "back"]:
            bn = blocks[:, 0, [0, 2]].sum(axis=(1, 2))
            bs = blocks[:, 1, [0, 2]].sum(axis=(1, 2))
            plates = _band(bn, bs)
            middle = layers["middle"]["both"]
            diff = plates["mean"] - middle["mean"]
            out["plate_drag"] = {
                "plates": plates,
                "middle": middle,
                "difference": diff,
                "sem": math.hypot(plates["sem"], middle["sem"]),
                "what": "wall-band u_y of the two plate layers minus the middle layer's (cm/s); "
                "errors combined as independent",
            }
        return out


def _band(n: np.ndarray, s: np.ndarray) -> dict[str, Any]:
    total = float(n.sum())
    mean = float(s.sum() / total) if total > 0 else float("nan")
    sem, method, _ = _blocked(n.astype(float), s.astype(float), 1)
    return {"mean": mean, "sem": sem, "n_samples": int(total), "sem_method": method}


def depth_figure(ds, summary: dict[str, Any], path: Path, title: str = "") -> None:
    """``depth.png``: u_y of each layer over the box (colour; arrows ux, uy) and the wall bands' u_y by layer."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shakerdeck.fileio import replaced_atomically

    names = list(ds["layer"].values)
    surface = summary.get("surface_height")
    top = float(surface) * 1.15 if surface is not None and math.isfinite(surface) else float(ds["y"].max())
    fig, axes = plt.subplots(1, len(names) + 1, figsize=(4.2 * (len(names) + 1), 4.4), squeeze=False)
    uy = ds["uy"].values
    lim = float(np.nanmax(np.abs(uy))) if np.isfinite(uy).any() else 1.0
    x, y = ds["x"].values, ds["y"].values
    keep = y <= top
    for ax, name in zip(axes[0][:-1], names, strict=True):
        layer = ds.sel(layer=name)
        im = ax.pcolormesh(x, y[keep], layer["uy"].values[keep], cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
        ux, uy_l = np.nan_to_num(layer["ux"].values[keep]), np.nan_to_num(layer["uy"].values[keep])
        speed = float(np.max(np.hypot(ux, uy_l))) if ux.size else 0.0
        if speed > 0:  # the fastest cell's arrow 0.9 cells long
            ax.quiver(
                x,
                y[keep],
                ux,
                uy_l,
                scale=speed / (0.9 * float(ds.attrs["cell_cm"])),
                scale_units="xy",
                angles="xy",
                width=0.004,
            )
        z_lo, z_hi = float(layer["z_lo"]), float(layer["z_hi"])
        band = summary["layers"][name]["both"]
        ax.set_title(f"{name}: z {z_lo:.3g}-{z_hi:.3g} cm\nwall bands u_y {band['mean']:+.2f} ± {band['sem']:.2g}")
        ax.set_xlabel("x (cm)")
        ax.set_aspect("equal")
    axes[0][0].set_ylabel("y (cm)")
    fig.colorbar(im, ax=axes[0][:-1].tolist(), label="u_y (cm/s)", shrink=0.8)
    ax = axes[0][-1]
    cols = band_columns(len(x))
    for name in names:
        layer = ds.sel(layer=name)
        n = layer["count"].values
        s = np.nan_to_num(layer["uy"].values) * n
        prof_n = n[:, cols["left"]].sum(axis=1) + n[:, cols["right"]].sum(axis=1)
        prof_s = s[:, cols["left"]].sum(axis=1) + s[:, cols["right"]].sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            prof = np.where(prof_n > 0, prof_s / prof_n, np.nan)
        ax.plot(prof[keep], y[keep], marker=".", label=name)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("wall bands u_y (cm/s)")
    ax.set_ylabel("y (cm)")
    ax.set_title("wall bands by depth layer")
    ax.legend()
    if title:
        fig.suptitle(title)
    with replaced_atomically(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


def write_depth(
    acc: DepthAccumulator, surface: float | None, outdir: Path, attrs: dict[str, Any] | None = None, title: str = ""
) -> tuple[dict[str, Path], dict[str, Any]]:
    """Write ``depth.nc``, ``depth.json``, ``depth.png`` into ``outdir``; returns their paths and the summary."""
    from shakerdeck.fileio import replaced_atomically, write_json_atomic

    ds = acc.dataset(attrs)
    summary = acc.summary(float("nan") if surface is None else float(surface))
    paths = {"depth_nc": outdir / "depth.nc", "depth_json": outdir / "depth.json", "depth_png": outdir / "depth.png"}
    with replaced_atomically(paths["depth_nc"]) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")
    write_json_atomic(paths["depth_json"], summary, durable=False, default=str)
    depth_figure(ds, summary, paths["depth_png"], title)
    return paths, summary
