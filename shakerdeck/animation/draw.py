"""One picture of the box: grains as discs of their true radii (matplotlib ``EllipseCollection`` in data
units), wall particles grey, the flat walls as lines, all where the drive has moved them; the grains coloured
by one quantity with a colour bar; time, drive phase and cycle in the top-left corner.

Colours (``COLORS``): ``speed`` |v − v_wall| (cm/s), ``ux`` vx − v_wall, ``uy`` vy (container frame, v_wall =
A ω cos ω t the container's velocity); their scale is fixed at the drive's peak speed A ω so that frames compare;
``type`` the atom type (stock and LIGGGHTS decks type grains by radius class). The layout is fixed (no
``tight_layout``), so every frame has the same size and the same data-to-pixel transform.

A 3D slab (the scene's ``depth`` > 0) gets two views: the front view (x–y, looking through the front plate at
z = 0; the nearer grains drawn over the farther, depth as shade: a grain at the back plate is blended
``DEPTH_SHADE`` of the way to white; the plates' particles are left out, they would hide the bed) and under it
the top view (x–z, looking down: the higher grains over the lower, the side-wall, floor and plate particles grey,
the flat plates as lines moving with the drive, a periodic z boundary dashed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from shakerdeck.animation.scene import MovieFrame, Scene
from shakerdeck.errors import UserError

COLORS = ("speed", "ux", "uy", "type")
HIGHLIGHT = (1.0, 0.0, 1.0)  # magenta: grains passed as ``highlight`` (tracers); in no colour map used here
WALL_FACE, WALL_EDGE, FLAT_WALL = "0.65", "0.45", "0.25"
WIDTH_PX, DPI = 800, 100
MAX_AXES_HEIGHT_IN = 9.0
MARGIN_IN = {"left": 0.75, "right": 1.25, "bottom": 0.55, "top": 0.2}
DEPTH_SHADE = 0.55  # 3D front view: a grain at z = D blended this far towards white
TOP_GAP_IN = 0.8  # 3D: between the front view and the top view below it


def check_color(color: str) -> str:
    """``color`` if it is one of ``COLORS``, else a one-line error."""
    if color not in COLORS:
        raise UserError(f"--color must be one of {', '.join(COLORS)} (got {color!r})")
    return color


def default_ymax(scene: Scene) -> float:
    """Top of the view (cm): three settled bed heights (at least 15 r_max), not above the lid."""
    bed = scene.bed_height if scene.bed_height > 0 else 10.0 * scene.r_max
    return min(scene.height + 2.0 * scene.r_max, max(3.0 * bed, 15.0 * scene.r_max))


class Painter:
    """Draws frames of one scene onto one fixed figure; :meth:`draw` returns the RGB pixels.

    Parameters
    ----------
    scene
        The run folder's scene.
    color
        One of ``COLORS``.
    ymax
        Top of the view (cm); default :func:`default_ymax`.
    highlight
        Atom ids drawn in magenta on top (tracers).
    """

    def __init__(
        self, scene: Scene, color: str = "speed", ymax: float | None = None, highlight: Sequence[int] = ()
    ) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import EllipseCollection
        from matplotlib.colors import BoundaryNorm, Colormap, ListedColormap, Normalize

        from shakerdeck.analysis.plots import new_figure

        self.scene, self.color = scene, check_color(color)
        self.highlight = np.asarray(sorted({int(i) for i in highlight}), dtype=np.int64)
        grain_ids = scene.data_ids[np.isin(scene.data_types, scene.grain_types)]
        missing = self.highlight[~np.isin(self.highlight, grain_ids)]
        if missing.size:
            raise UserError(
                f"--highlight: no grain has atom id {', '.join(str(i) for i in missing[:5])} "
                f"(the grains' ids are {int(grain_ids.min())} … {int(grain_ids.max())})"
            )
        if ymax is not None and not (math.isfinite(ymax) and ymax > 0):
            raise UserError(f"--ymax must be a positive height in cm (got {ymax!r})")
        A, r = scene.drive.amplitude, scene.r_max
        self.xlim = (-A - 2.5 * r, scene.width + A + 2.5 * r)
        self.ylim = (-2.5 * r, ymax if ymax is not None else default_ymax(scene))
        xspan, yspan = self.xlim[1] - self.xlim[0], self.ylim[1] - self.ylim[0]
        m = MARGIN_IN
        ax_w = WIDTH_PX / DPI - m["left"] - m["right"]
        ax_h = ax_w * yspan / xspan
        if ax_h > MAX_AXES_HEIGHT_IN:
            ax_h = MAX_AXES_HEIGHT_IN
            ax_w = ax_h * xspan / yspan
        fig_w = WIDTH_PX / DPI
        self.three_d = scene.depth > 0
        top_h, below = 0.0, 0.0
        if self.three_d:
            self.zlim = (-2.5 * r, scene.depth + 2.5 * r)
            top_h = ax_w * (self.zlim[1] - self.zlim[0]) / xspan
            below = top_h + TOP_GAP_IN
        fig_h = 2 * math.ceil((ax_h + below + m["bottom"] + m["top"]) * DPI / 2) / DPI  # even pixel height (MP4)
        self.fig = new_figure((fig_w, fig_h))
        self.canvas = FigureCanvasAgg(self.fig)
        y0 = (m["bottom"] + below) / fig_h
        self.ax = self.fig.add_axes((m["left"] / fig_w, y0, ax_w / fig_w, ax_h / fig_h))
        cax = self.fig.add_axes(((m["left"] + ax_w + 0.2) / fig_w, y0, 0.18 / fig_w, ax_h / fig_h))
        ax = self.ax
        ax.set_xlim(*self.xlim)
        ax.set_ylim(*self.ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (cm, lab frame)")
        ax.set_ylabel("y (cm)")
        vmax = A * 2.0 * math.pi * scene.drive.frequency
        cmap: Colormap | str
        norm: Normalize
        if self.color == "type":
            grain_types = sorted(scene.grain_types)
            import matplotlib

            tab = matplotlib.colormaps["tab10"]
            cmap = ListedColormap([tab(k % 10) for k in range(len(grain_types))])
            bounds = np.arange(len(grain_types) + 1) - 0.5
            norm = BoundaryNorm(bounds, cmap.N)
            self._type_index = {t: k for k, t in enumerate(grain_types)}
            label = "grain type"
        elif self.color == "speed":
            cmap, norm, label = "viridis", Normalize(0.0, vmax), "|v − v_wall| (cm/s)"
        else:
            cmap, norm = "coolwarm", Normalize(-vmax, vmax)
            label = "u_x = v_x − v_wall (cm/s)" if self.color == "ux" else "u_y (cm/s)"

        def discs(**kw):
            coll = EllipseCollection(
                widths=[],
                heights=[],
                angles=[],
                units="xy",
                offsets=np.zeros((0, 2)),
                offset_transform=ax.transData,
                **kw,
            )
            ax.add_collection(coll)
            return coll

        self.walls = discs(facecolors=WALL_FACE, edgecolors=WALL_EDGE, linewidths=0.3)
        self.grains = discs(cmap=cmap, norm=norm, edgecolors="0.15", linewidths=0.3)
        self.tracers = discs(facecolors=[HIGHLIGHT], edgecolors="none", linewidths=0.0)
        self.grains.set_array(np.zeros(0))
        mappable = self.grains
        if self.three_d:  # colours set per grain (shaded by depth): the colour bar gets its own mappable
            from matplotlib.cm import ScalarMappable

            self.grains.set_array(None)
            mappable = ScalarMappable(norm=norm, cmap=cmap)
            self._cmap, self._norm = mappable.get_cmap(), norm
            self._top_view(m["left"] / fig_w, m["bottom"] / fig_h, ax_w / fig_w, top_h / fig_h)
        bar = self.fig.colorbar(mappable, cax=cax, label=label)
        if self.color == "type":
            bar.set_ticks(range(len(self._type_index)), labels=[str(t) for t in self._type_index])
        (self.side_lo,) = ax.plot([], [], color=FLAT_WALL, lw=2.0, solid_capstyle="butt")
        (self.side_hi,) = ax.plot([], [], color=FLAT_WALL, lw=2.0, solid_capstyle="butt")
        (self.floor,) = ax.plot([], [], color=FLAT_WALL, lw=2.0, solid_capstyle="butt")
        (self.lid,) = ax.plot([], [], color=FLAT_WALL, lw=2.0, solid_capstyle="butt")
        self.label = ax.text(
            0.015,
            0.985,
            "",
            transform=ax.transAxes,
            va="top",
            ha="left",
            family="monospace",
            fontsize=9,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"},
        )

    def _top_view(self, left: float, bottom: float, width: float, height: float) -> None:
        """The x–z axes under the front view (3D), with its own disc collections and plate lines."""
        from matplotlib.collections import EllipseCollection

        ax = self.fig.add_axes((left, bottom, width, height))
        self.ax_top = ax
        ax.set_xlim(*self.xlim)
        ax.set_ylim(*self.zlim)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (cm, lab frame)")
        ax.set_ylabel("z (cm)")
        ax.set_title("top view (looking down; higher grains on top)", fontsize=9)

        def discs(**kw):
            coll = EllipseCollection(
                widths=[],
                heights=[],
                angles=[],
                units="xy",
                offsets=np.zeros((0, 2)),
                offset_transform=ax.transData,
                **kw,
            )
            ax.add_collection(coll)
            return coll

        self.top_walls = discs(facecolors=WALL_FACE, edgecolors=WALL_EDGE, linewidths=0.3)
        self.top_grains = discs(edgecolors="0.15", linewidths=0.3)
        self.top_tracers = discs(facecolors=[HIGHLIGHT], edgecolors="none", linewidths=0.0)
        style = "--" if self.scene.periodic_z else "-"
        (self.plate_lo,) = ax.plot([], [], color=FLAT_WALL, lw=2.0 if style == "-" else 1.0, ls=style)
        (self.plate_hi,) = ax.plot([], [], color=FLAT_WALL, lw=2.0 if style == "-" else 1.0, ls=style)

    def _rgba(self, values: np.ndarray, shade: np.ndarray | None = None) -> np.ndarray:
        rgba = np.asarray(self._cmap(self._norm(values)), float).reshape(-1, 4)
        if shade is not None:
            rgba[:, :3] += shade[:, None] * (1.0 - rgba[:, :3])
        return rgba

    def _draw_3d(self, frame: MovieFrame, walls: np.ndarray, grains: np.ndarray, tracer: np.ndarray) -> None:
        """Both views of a 3D frame (see the module docstring)."""
        z = frame.z if frame.z is not None else np.zeros(len(frame.ids))
        depth = self.scene.depth
        values = self._values(frame, grains)
        # front view: no plate particles, far grains first, shaded towards white with depth
        front = walls & (z >= 0.0) & (z <= depth)
        self._set(self.walls, frame.xy[front], frame.radius[front])
        order = np.argsort(-z[grains], kind="stable")
        gz = z[grains][order]
        shade = DEPTH_SHADE * np.clip((np.mod(gz, depth) if self.scene.periodic_z else gz) / depth, 0.0, 1.0)
        self._set(self.grains, frame.xy[grains][order], frame.radius[grains][order])
        self.grains.set_facecolors(self._rgba(values[order], shade))
        # top view: (x, z), the higher grains over the lower
        xz = np.column_stack([frame.xy[:, 0], np.mod(z, depth) if self.scene.periodic_z else z])
        self._set(self.top_walls, xz[walls], frame.radius[walls])
        up = np.argsort(frame.xy[grains, 1], kind="stable")
        self._set(self.top_grains, xz[grains][up], frame.radius[grains][up])
        self.top_grains.set_facecolors(self._rgba(values[up]))
        self._set(self.top_tracers, xz[tracer], frame.radius[tracer])
        f, dx = self.scene.flat, self.scene.drive.wall_x(frame.time)
        x0, x1 = 0.0 + dx, self.scene.width + dx
        if f is not None and f.xlo is not None:
            x0, x1 = f.xlo + dx, (f.xhi if f.xhi is not None else self.scene.width) + dx
        lo = 0.0 if self.scene.periodic_z else (f.zlo if f is not None else None)
        hi = depth if self.scene.periodic_z else (f.zhi if f is not None else None)
        self.plate_lo.set_data(*(([x0, x1], [lo, lo]) if lo is not None else ([], [])))
        self.plate_hi.set_data(*(([x0, x1], [hi, hi]) if hi is not None else ([], [])))

    def to_pixel_top(self, x: float, z: float) -> tuple[float, float]:
        """(column, row) in the picture of the point (x, z) cm of the 3D top view (rows counted from the top)."""
        px, py = self.ax_top.transData.transform((x, z))
        return float(px), float(self.size[1] - py)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of every frame in pixels."""
        w, h = self.canvas.get_width_height()
        return int(w), int(h)

    def _values(self, frame: MovieFrame, grains: np.ndarray) -> np.ndarray:
        if self.color == "type":
            return np.array([self._type_index.get(int(t), -1) for t in frame.types[grains]], dtype=float)
        if frame.velocity is None:
            raise UserError(f"{self.scene.dump.path}: the dump has no vx vy vz columns; use --color type")
        v = frame.velocity[grains]
        vwall = self.scene.drive.wall_velocity(frame.time)
        ux, uy = v[:, 0] - vwall, v[:, 1]
        return {"speed": np.hypot(ux, uy), "ux": ux, "uy": uy}[self.color]

    def _set(self, coll, xy: np.ndarray, radius: np.ndarray) -> None:
        diameter = 2.0 * np.asarray(radius, float)
        coll.set_offsets(xy if len(xy) else np.zeros((0, 2)))
        coll.set_widths(diameter)
        coll.set_heights(diameter)
        coll.set_angles(np.zeros(len(diameter)))

    def _flat_walls(self, t: float) -> None:
        f, dx = self.scene.flat, self.scene.drive.wall_x(t)
        lines = (self.side_lo, self.side_hi, self.floor, self.lid)
        if f is None:
            for line in lines:
                line.set_data([], [])
            return
        top = self.scene.height if f.yhi is None else f.yhi
        y0 = 0.0 if f.ymin is None else f.ymin
        x0 = (f.xlo if f.xlo is not None else 0.0) + dx
        x1 = (f.xhi if f.xhi is not None else self.scene.width) + dx
        self.side_lo.set_data(*(([x0, x0], [y0, top]) if f.xlo is not None else ([], [])))
        self.side_hi.set_data(*(([x1, x1], [y0, top]) if f.xhi is not None else ([], [])))
        self.floor.set_data(*(([x0, x1], [f.ylo, f.ylo]) if f.ylo is not None else ([], [])))
        self.lid.set_data(*(([x0, x1], [f.yhi, f.yhi]) if f.yhi is not None else ([], [])))

    def draw(self, frame: MovieFrame) -> np.ndarray:
        """The frame's picture, (height, width, 3) uint8 RGB."""
        walls = np.isin(frame.types, self.scene.wall_types)
        grains = ~walls
        tracer = grains & np.isin(frame.ids, self.highlight)
        if self.three_d:
            self._draw_3d(frame, walls, grains, tracer)
        else:
            self._set(self.walls, frame.xy[walls], frame.radius[walls])
            self._set(self.grains, frame.xy[grains], frame.radius[grains])
            self.grains.set_array(self._values(frame, grains))
        self._set(self.tracers, frame.xy[tracer], frame.radius[tracer])
        self._flat_walls(frame.time)
        drive = self.scene.drive
        phase = drive.phase(frame.time)
        above = int(np.count_nonzero(frame.xy[grains, 1] - frame.radius[grains] > self.ylim[1]))
        text = (
            f"t = {frame.time:8.4f} s   cycle {math.floor(frame.time * drive.frequency + 1e-9)}\n"
            f"drive phase {360.0 * phase:5.1f}°   x_wall = {round(drive.wall_x(frame.time), 2) + 0.0:+6.2f} cm"
        )
        if above:
            text += f"\n{above} grain{'s' if above > 1 else ''} above the view"
        self.label.set_text(text)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """(column, row) in the picture of the point (x, y) cm (rows counted from the top)."""
        px, py = self.ax.transData.transform((x, y))
        return float(px), float(self.size[1] - py)
