"""What stays fixed over a movie of one run folder: its dump, drive, atom types, particle and flat walls.

The dump is the run folder's movie dump (``[run] movie_every`` > 0: every atom, grains and wall particles,
``manifest["movie_dump"]``) when it holds frames, else the analysis dump (grains only, ``snapshots_per_cycle``
frames per cycle, ``manifest["dump"]``; the one every engine writes). Wall particles missing from the dump are
drawn where the drive puts them: their positions in ``initial.data`` shifted by ``x_wall(t) = A sin(2π f t)``
(``fix move wiggle`` moves them rigidly from the shake start). The flat walls are the planes of the deck's
``fix wall/hertz/viscoelastic`` (``manifest["walls"]["flat"]``), moving with the drive too. Lengths cm, times s.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shakerdeck.analysis.drive import Drive
from shakerdeck.analysis.dump import DumpInfo, extra_columns, frame_from_ts, open_reader, scan_dump
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import Container, DriveBlock, Manifest, Types

if TYPE_CHECKING:
    from shakerdeck.reference.integrator import FlatWalls


@dataclass(frozen=True)
class Scene:
    """A run folder's dump and the fixed parts of its pictures (cm, s)."""

    rundir: Path
    dump: DumpInfo
    source: str  # "movie" (every atom) or "analysis" (grains only)
    drive: Drive
    width: float  # L, inner faces x = 0 and x = L at rest
    height: float  # H, the lid's inner face
    bed_height: float  # estimated settled bed height
    grain_types: tuple[int, ...]
    wall_types: tuple[int, ...]
    flat: FlatWalls | None  # the deck's flat walls at rest (None: none)
    r_max: float
    data_ids: np.ndarray  # every atom of initial.data, by id
    data_types: np.ndarray
    data_radius: np.ndarray
    data_xy: np.ndarray  # (n, 2) positions at rest
    depth: float = 0.0  # a 3D slab's inner depth D (plates at z = 0 and D); 0 in 2D
    periodic_z: bool = False  # a 3D slab with z periodic (walls.front = "periodic")
    data_z: np.ndarray | None = None  # (n,) z at rest (3D)

    @property
    def walls_in_dump(self) -> bool:
        """Whether the dump holds the wall particles (else they are drawn from ``initial.data`` + drive)."""
        return self.source == "movie"

    def times(self) -> np.ndarray:
        """Time since the drive started (s) of every complete frame."""
        return np.array([self.drive.time(int(s)) for s in self.dump.steps])

    def cycles(self) -> np.ndarray:
        """Drive cycles since the drive started of every complete frame."""
        return self.times() * self.drive.frequency


@dataclass
class MovieFrame:
    """One frame: atoms sorted by id (cm, cm/s); ``velocity`` None if the dump has none."""

    index: int
    step: int
    time: float
    ids: np.ndarray
    types: np.ndarray
    xy: np.ndarray
    radius: np.ndarray
    velocity: np.ndarray | None
    z: np.ndarray | None = None  # 3D: the atoms' z (cm); None in 2D


def _need(value: Any, path: str) -> Any:
    """``value`` (read through :class:`Manifest`), or the one-line error that the manifest lacks ``path``."""
    if value is None:
        raise UserError(f"manifest.json has no `{path}`: regenerate the run folder with `shakerdeck generate`")
    return value


def _pick_dump(rundir: Path, manifest: Manifest) -> tuple[DumpInfo, str]:
    movie = manifest.movie_dump
    if movie is not None and movie.file and (rundir / movie.file).is_file():
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return scan_dump(rundir / movie.file), "movie"
        except UserError:
            pass  # no complete frame yet: fall back to the analysis dump
    path = rundir / str(_need(manifest.dump.file if manifest.dump else None, "dump.file"))
    if not path.is_file():
        raise UserError(
            f"{rundir} has no dumps yet ({path.relative_to(rundir)} is missing): run `shakerdeck run {rundir}` first"
        )
    return scan_dump(path), "analysis"


def check_rundir(rundir: str | os.PathLike[str]) -> Path:
    """``rundir`` as a Path if it is a folder (one-line error otherwise)."""
    root = Path(rundir)
    if root.exists() and not root.is_dir():
        raise UserError(
            f"{root} is a file, not a run folder; give the folder `shakerdeck generate` wrote "
            "(write the movie elsewhere with -o FILE)"
        )
    if not root.is_dir():
        raise UserError(f"{root}: no such run folder; give a folder written by `shakerdeck generate`")
    return root


def load_scene(rundir: str | Path) -> Scene:
    """Read a run folder's manifest, initial data file and dump header (no atom lines yet).

    Raises
    ------
    UserError
        Not a run folder, no dump yet, or a dump without complete frames.
    """
    from shakerdeck.reference.rundir import flat_walls
    from shakerdeck.rundir.datafile import read_data

    root = check_rundir(rundir)
    m = Manifest.read(root, missing=f"is {root} a run folder written by `shakerdeck generate`?")
    info, source = _pick_dump(root, m)
    d, box = m.drive or DriveBlock(), m.container or Container()
    drive = Drive(
        frequency=float(_need(d.frequency, "drive.frequency")),
        amplitude=float(_need(d.amplitude, "drive.amplitude")),
        timestep=float(_need(m.timestep, "timestep")),
        shake_start_step=int(_need(d.phase_origin_step, "drive.phase_origin_step")),
    )
    data = read_data(root / m.data_file)
    types = m.types or Types()
    three_d = {}
    if m.dimension == 3 and m.slab is not None:
        if m.depth is None:
            raise UserError(
                "manifest.json slab.depth is missing or not a number: regenerate the run folder with "
                "`shakerdeck generate`"
            )
        three_d = {"depth": m.depth, "periodic_z": m.slab_front == "periodic", "data_z": data["x"][:, 2].copy()}
    return Scene(
        rundir=root,
        dump=info,
        source=source,
        drive=drive,
        width=float(_need(box.width, "container.width")),
        height=float(_need(box.wall_height, "container.wall_height")),
        bed_height=m.bed_height or 0.0,
        grain_types=types.grain if types.grain is not None else (1,),
        wall_types=types.wall if types.wall is not None else (2,),
        flat=flat_walls(m),
        r_max=float(data["radius"].max()),
        data_ids=data["ids"],
        data_types=data["types"],
        data_radius=data["radius"],
        data_xy=data["x"][:, :2],
        **three_d,
    )


def read_frames(scene: Scene, indices: Sequence[int] | np.ndarray) -> Iterator[MovieFrame]:
    """Stream the frames ``indices`` (of the complete frames) of the scene's dump, with the wall particles
    added from ``initial.data`` and the drive when the dump lacks them."""
    info = scene.dump
    reader = open_reader(info, extra_columns(info))
    walls = np.isin(scene.data_types, scene.wall_types)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for i in indices:
                ts = reader[int(i)]
                f = frame_from_ts(info, ts, int(i))
                t = scene.drive.time(f.step)
                if "radius" in f.data:
                    radius = np.asarray(f.data["radius"], float)
                elif "diameter" in f.data:
                    radius = 0.5 * np.asarray(f.data["diameter"], float)
                else:
                    radius = scene.data_radius[np.searchsorted(scene.data_ids, f.ids)]
                velocity = np.asarray(ts.velocities[:, :2], float) if ts.has_velocities else None
                ids, types, xy = f.ids, f.types, f.positions[:, :2]
                z = np.asarray(f.positions[:, 2], float) if scene.depth > 0 else None
                if not scene.walls_in_dump and walls.any() and not np.isin(types, scene.wall_types).any():
                    wxy = scene.data_xy[walls] + np.array([scene.drive.wall_x(t), 0.0])
                    if z is not None and scene.data_z is not None:
                        z = np.concatenate([z, scene.data_z[walls]])
                    ids = np.concatenate([ids, scene.data_ids[walls]])
                    types = np.concatenate([types, scene.data_types[walls]])
                    xy = np.concatenate([xy, wxy])
                    radius = np.concatenate([radius, scene.data_radius[walls]])
                    if velocity is not None:
                        vwall = np.tile([scene.drive.wall_velocity(t), 0.0], (int(walls.sum()), 1))
                        velocity = np.concatenate([velocity, vwall])
                yield MovieFrame(
                    index=int(i),
                    step=f.step,
                    time=t,
                    ids=ids,
                    types=types,
                    xy=xy,
                    radius=radius,
                    velocity=velocity,
                    z=z,
                )
    finally:
        reader.close()
