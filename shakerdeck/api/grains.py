"""Into the grains from Python: a run folder's dump as an MDAnalysis ``Universe`` (:func:`open_universe`), its frames'
times and drive phases (:func:`frame_times`), and the thermo output of its log as a DataFrame (:func:`read_thermo`).

A text dump is read by MDAnalysis's own ``LAMMPSDUMP`` parser and reader; a binary one (``[run] dump_format =
"binary"``, the default), which MDAnalysis cannot read, by the parser and reader classes of
:mod:`shakerdeck.analysis.dumpbin`, given to the ``Universe`` as ``topology_format=`` and ``format=``. They
stream the frames from the file, as the text reader does: an ``MDAnalysis`` ``MemoryReader`` would hold every
frame in memory (a 16-frame, 200-cycle run of the paper bed is ~300 MB of float64) and drop the per-frame
``ts.data`` columns (``step``, ``radius``, ``mass``, ``omegaz``) that the text reader gives.

The run's phases (``settle``, ``transient``, ``average``: the deck's ``# shakerdeck:phase`` markers) are told from
the steps the manifest records for them: a step belongs to the phase that starts at or before it (the last step
of the run to ``average``).
"""

from __future__ import annotations

import contextlib
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from shakerdeck.api._lazy import LazyModule
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import DriveBlock, Manifest, Types

if TYPE_CHECKING:
    import MDAnalysis
    import pandas as pd
else:  # imported on first use; the annotations still resolve (typing.get_type_hints)
    MDAnalysis, pd = LazyModule("MDAnalysis"), LazyModule("pandas")

DUMPS = ("analysis", "movie")
PHASES = ("settle", "transient", "average")
LOGS = {"lammps": "log.lammps", "liggghts": "log.liggghts"}


def run_phase(manifest: Manifest, steps: np.ndarray) -> np.ndarray:
    """``settle``, ``transient`` or ``average`` for each of ``steps`` (the phase that starts at or before it)."""
    p = manifest.phases
    if p is None or p.shake_start_step is None or p.average_start_step is None:
        raise KeyError("phases")
    steps = np.asarray(steps)
    index = (steps >= p.shake_start_step).astype(int) + (steps >= p.average_start_step).astype(int)
    return np.asarray(PHASES, dtype=object)[index]


def _need(value, path: str):
    """``value`` (read through :class:`Manifest`), or the one-line error that the manifest lacks ``path``."""
    if value is None:
        raise UserError(f"manifest.json has no `{path}`: regenerate the run folder with `shakerdeck generate`")
    return value


def _drive(manifest: Manifest):
    from shakerdeck.analysis.drive import Drive

    d = manifest.drive or DriveBlock()
    return Drive(
        frequency=_need(d.frequency, "drive.frequency"),
        amplitude=_need(d.amplitude, "drive.amplitude"),
        timestep=_need(manifest.timestep, "timestep"),
        shake_start_step=_need(d.phase_origin_step, "drive.phase_origin_step"),
    )


def _dump_info(rundir: Path, manifest: Manifest, dump: str):
    from shakerdeck.analysis.dump import scan_dump

    if dump not in DUMPS:
        raise UserError(f"dump must be one of {', '.join(DUMPS)} (got {dump!r})")
    entry = manifest.dump if dump == "analysis" else manifest.movie_dump
    if entry is None:
        raise UserError(f"{rundir} has no movie dump: generate it with [run] movie_every > 0 (s)")
    if entry.file is None:
        raise KeyError("file")
    path = rundir / entry.file
    if not path.is_file():
        raise UserError(f"{rundir} has no {dump} dump yet ({entry.file} is missing): run it first (run.run())")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        info = scan_dump(path)
    if info.truncated:
        raise UserError(
            f"{path}: the last frame is incomplete (the run is still writing it?); "
            "read the universe when the run is done"
        )
    return info


def frame_times(rundir: Path, dump: str = "analysis") -> pd.DataFrame:
    """One row per complete frame of a run folder's dump: ``step``, ``time`` (step × timestep, s),
    ``drive_time`` (s since the drive started), ``drive_phase`` (fraction of the period, [0, 1)), ``wall_x`` (the
    container's displacement, cm) and ``phase`` (``settle``, ``transient``, ``average``)."""
    manifest = Manifest.read(rundir, missing="give a run folder made by generate")
    return _frame_table(manifest, _dump_info(rundir, manifest, dump).steps)


def _frame_table(manifest: Manifest, steps: np.ndarray) -> pd.DataFrame:
    drive = _drive(manifest)
    drive_time = np.array([drive.time(int(s)) for s in steps])
    return pd.DataFrame(
        {
            "step": steps,
            "time": steps * _need(manifest.timestep, "timestep"),
            "drive_time": drive_time,
            "drive_phase": [drive.phase(t) for t in drive_time],
            "wall_x": [drive.wall_x(t) for t in drive_time],
            "phase": run_phase(manifest, steps),
        }
    )


def _frame_data_class():
    from MDAnalysis.transformations.base import TransformationBase

    class FrameData(TransformationBase):
        """Puts the dump's own coordinates back (MDAnalysis shifts them to the box origin) and the frame's drive
        into ``ts.data``."""

        def __init__(self, lo: np.ndarray, table: pd.DataFrame) -> None:
            super().__init__(max_threads=1, parallelizable=True)
            self.lo = lo
            self.table = table

        def _transform(self, ts):
            row = self.table.iloc[ts.frame]
            ts.positions += self.lo[ts.frame].astype(np.float32)
            for key in ("drive_time", "drive_phase", "wall_x", "phase"):
                ts.data[key] = row[key]
            return ts

    return FrameData


def open_universe(rundir: Path, dump: str = "analysis", reader: str = "fast") -> MDAnalysis.Universe:
    """MDAnalysis ``Universe`` of a run folder's dump, with ``grains`` and ``walls`` AtomGroups (see
    :meth:`shakerdeck.RunFolder.universe`)."""
    from MDAnalysis.coordinates.LAMMPS import DumpReader

    from shakerdeck.analysis import dumpbin
    from shakerdeck.analysis.dump import READERS, _fast_reader_class

    if reader not in READERS:
        raise UserError(f"reader must be one of {', '.join(READERS)} (got {reader!r})")
    manifest = Manifest.read(rundir, missing="give a run folder made by generate")
    info = _dump_info(rundir, manifest, dump)
    extra = [c for c in info.columns if c not in ("id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz")]
    if info.binary:  # MDAnalysis reads no LAMMPS binary dump: our parser and streaming reader (dumpbin)
        topology, cls = dumpbin.binary_topology_class(), dumpbin.binary_reader_class()
    else:
        topology, cls = "LAMMPSDUMP", _fast_reader_class() if reader == "fast" else DumpReader
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            u = MDAnalysis.Universe(
                str(info.path),
                topology_format=topology,
                format=cls,
                dt=_need(manifest.timestep, "timestep"),
                additional_columns=extra,
            )
        except (ValueError, IndexError, OSError) as exc:
            raise UserError(f"{info.path}: MDAnalysis cannot read this dump ({exc})") from exc
    if u.trajectory.n_frames != info.n_frames:
        raise UserError(
            f"{info.path}: MDAnalysis sees {u.trajectory.n_frames} frames, the file holds "
            f"{info.n_frames}; the dump is corrupt"
        )
    u.trajectory.add_transformations(_frame_data_class()(info.lo, _frame_table(manifest, info.steps)))
    types = u.atoms.types.astype(int)
    kinds = manifest.types or Types()
    u.grains = u.atoms[np.isin(types, _need(kinds.grain, "types.grain"))]
    u.walls = u.atoms[np.isin(types, _need(kinds.wall, "types.wall"))]
    return u


def read_thermo(rundir: Path) -> pd.DataFrame:
    """The thermo output of a run folder's log (see :attr:`shakerdeck.RunFolder.thermo`)."""
    from shakerdeck.rundir.status import read_status

    try:
        engine = (read_status(rundir) or {}).get("engine")
    except (UserError, OSError, ValueError):
        engine = None
    if engine == "reference":
        raise UserError(f'{rundir}: the reference engine writes no thermo log; run it with engine="lammps"')
    path = rundir / LOGS.get(str(engine), "log.lammps")
    if not path.is_file():
        raise UserError(f"{rundir} has no {path.name} yet: run it first (run.run())")
    sections: list[pd.DataFrame] = []
    header: list[str] | None = None
    rows: list[list[float]] = []

    def close() -> None:
        if header is not None and rows:
            sections.append(pd.DataFrame(rows, columns=header))

    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            words = line.split()
            if words[:1] == ["Step"]:
                close()
                header, rows = words, []
            elif header is not None and line.startswith("Loop time of"):
                close()
                header, rows = None, []
            elif header is not None and len(words) == len(header):
                try:
                    rows.append([float(w) for w in words])
                except ValueError:
                    continue  # a warning or other text among the rows
    close()
    if not sections:
        raise UserError(f"{path}: holds no thermo output yet")
    table = pd.concat(sections, ignore_index=True)
    # a section starts with the row its previous one ended with; a resumed run appends again what it redid
    table = table.drop_duplicates("Step", keep="last").sort_values("Step", kind="stable").reset_index(drop=True)
    table["Step"] = table["Step"].astype(np.int64)
    with contextlib.suppress(UserError, KeyError):  # a folder without a manifest: no phases
        table["phase"] = run_phase(Manifest.read(rundir, missing=""), table["Step"].to_numpy())
    return table
