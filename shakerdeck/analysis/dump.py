"""LAMMPS / LIGGGHTS ``dump custom`` files: validation, streaming frames through MDAnalysis, writing.

Text dumps are read here; LAMMPS's binary ``dump custom`` files (``*.bin``, told apart by their first bytes) by
:mod:`shakerdeck.analysis.dumpbin`, behind the same :func:`scan_dump` and :func:`open_reader`.

A dump is first scanned (:func:`scan_dump`: one pass over the file that checks every frame header, the columns,
the atom count and a truncated last frame), then its complete frames are streamed one at a time through
MDAnalysis's ``LAMMPSDUMP`` reader (:func:`open_reader`, :func:`iter_frames`), so memory does not grow with the
number of frames. Lengths are whatever the dump holds (cm for shakerdeck runs).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path

import numpy as np

from shakerdeck.analysis import dumpbin
from shakerdeck.errors import UserError

REQUIRED_COLUMNS = ("id", "type", "x", "y", "z")


@dataclass(frozen=True)
class DumpInfo:
    """What :func:`scan_dump` learnt about a dump file.

    Attributes
    ----------
    path : Path
    columns : tuple of str
        The per-atom columns, in file order (``ITEM: ATOMS ...``).
    n_atoms : int
        Atoms per frame (constant).
    steps : ndarray of int, shape (n_frames,)
        Timestep number of every complete frame.
    lo : ndarray, shape (n_frames, 3)
        Lower box bounds of every complete frame (MDAnalysis shifts positions by these; they are added back).
    truncated : bool
        True if an incomplete last frame was found (and is left out).
    binary : bool
        A LAMMPS binary dump (read by :mod:`shakerdeck.analysis.dumpbin`).
    offsets : ndarray of int or None
        Byte offset of every complete frame (binary dumps).
    """

    path: Path
    columns: tuple[str, ...]
    n_atoms: int
    steps: np.ndarray
    lo: np.ndarray
    truncated: bool = False
    box: dict[str, float] = field(default_factory=dict)
    binary: bool = False
    offsets: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        """Number of complete frames."""
        return len(self.steps)


@dataclass
class Frame:
    """One frame, atoms sorted by id; positions in the dump's own coordinates (float64)."""

    step: int
    ids: np.ndarray
    types: np.ndarray
    positions: np.ndarray
    data: dict[str, np.ndarray]


def _bad(path: Path, what: str) -> UserError:
    return UserError(f"{path}: {what}")


def scan_dump(path: str | Path) -> DumpInfo:
    """Check a dump file frame by frame without parsing the atom lines.

    Raises
    ------
    UserError
        The file is missing or unreadable, lacks a required column (``id type x y z``), changes its columns or
        its atom count between frames, has a frame whose step is lower than the one before (a repeated step,
        as a resumed run writes it, is fine), or holds no complete frame. An incomplete last frame is dropped with a
        warning.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: no such dump file; give the path of a LAMMPS/LIGGGHTS `dump custom` text file")
    if dumpbin.is_binary_dump(path):
        return DumpInfo(**dumpbin.scan_binary(path, REQUIRED_COLUMNS))
    steps: list[int] = []
    los: list[tuple[float, float, float]] = []
    columns: tuple[str, ...] | None = None
    n_atoms: int | None = None
    truncated = False
    box: dict[str, float] = {}
    try:
        fh = open(path, "rb")  # noqa: SIM115 (only the open is guarded; the handle is used in `with` below)
    except OSError as exc:
        raise UserError(f"{path}: cannot open dump file ({exc.strerror}); check the path and permissions") from exc
    with fh:
        frame = 0
        while True:
            head = list(islice(fh, 9))
            if not head:
                break
            if len(head) < 9 or not head[-1].endswith(b"\n"):
                if frame == 0 and not head[0].startswith(b"ITEM: TIMESTEP"):
                    raise _bad(path, "not a LAMMPS `dump custom` text file (no ITEM: TIMESTEP header)")
                truncated = True
                break
            try:
                text = [h.decode("ascii").strip() for h in head]
            except UnicodeDecodeError as exc:
                raise _bad(path, f"frame {frame} is not dump text; give a `dump custom` text file") from exc
            if (
                text[0] != "ITEM: TIMESTEP"
                or text[2] != "ITEM: NUMBER OF ATOMS"
                or not text[4].startswith("ITEM: BOX BOUNDS")
                or not text[8].startswith("ITEM: ATOMS")
            ):
                if frame == 0:
                    raise _bad(path, "not a LAMMPS `dump custom` text file (no ITEM: TIMESTEP/ATOMS header)")
                raise _bad(path, f"frame {frame} has a broken header; the file is corrupt after step {steps[-1]}")
            try:
                step = int(text[1])
                n = int(text[3])
                bounds = [tuple(float(v) for v in line.split()[:2]) for line in text[5:8]]
            except ValueError as exc:
                raise _bad(path, f"frame {frame} has an unreadable header ({exc})") from exc
            cols = tuple(text[8].split()[2:])
            if columns is None:
                columns = cols
                missing = [c for c in REQUIRED_COLUMNS if c not in cols]
                if missing:
                    raise _bad(
                        path,
                        f"dump lacks column(s) {' '.join(missing)}; write it with "
                        "`dump ID all custom N FILE id type x y z ...` (z even in 2D)",
                    )
                n_atoms = n
                box = {"xlo": bounds[0][0], "xhi": bounds[0][1], "ylo": bounds[1][0], "yhi": bounds[1][1]}
            elif cols != columns:
                raise _bad(
                    path,
                    f"frame {frame} (step {step}) has columns {' '.join(cols)}, the first frame "
                    f"{' '.join(columns)}; dump one fixed column list",
                )
            if n != n_atoms:
                raise _bad(
                    path,
                    f"frame {frame} (step {step}) has {n} atoms, the first frame {n_atoms}: the analysis needs a "
                    "constant atom count (atoms were lost or added; dump a fixed group or split the file)",
                )
            if n > 0:
                count = sum(1 for _ in islice(fh, n - 1))
                tail = fh.readline()
                if count < n - 1 or not tail.endswith(b"\n") or len(tail.split()) != len(columns):
                    truncated = True
                    break
            if steps and step < steps[-1]:
                raise _bad(
                    path,
                    f"frame {frame} has step {step} after step {steps[-1]}: the frames go backwards "
                    "in this file (reordered or spliced by hand?); frames must come in step order",
                )
            steps.append(step)
            los.append((bounds[0][0], bounds[1][0], bounds[2][0]))
            frame += 1
        if truncated and fh.read(1) and steps:
            # an incomplete frame followed by more text is corruption, not truncation
            raise _bad(path, f"frame {len(steps)} is incomplete but the file goes on; the file is corrupt")
    if not steps or columns is None or n_atoms is None:
        raise _bad(path, "holds no complete frame; the run wrote no dump yet or the file is empty")
    if truncated:
        warnings.warn(
            f"{path}: the last frame is incomplete (truncated file); using the {len(steps)} complete frames",
            stacklevel=2,
        )
    if n_atoms == 0:
        raise _bad(path, "frames hold no atoms")
    return DumpInfo(
        path=path,
        columns=columns,
        n_atoms=n_atoms,
        steps=np.asarray(steps, dtype=np.int64),
        lo=np.asarray(los, dtype=np.float64),
        truncated=truncated,
        box=box,
    )


def extra_columns(info: DumpInfo, wanted: Sequence[str] = ("radius", "diameter")) -> list[str]:
    """The per-atom columns (besides positions) to read: ``id``, ``type`` and those of ``wanted`` present."""
    return ["id", "type", *[c for c in wanted if c in info.columns]]


READERS = ("fast", "mdanalysis")

_FAST_READER = None


def _fast_reader_class():
    """:class:`MDAnalysis.coordinates.LAMMPS.DumpReader` with the per-atom text parsing done by numpy.

    Everything else (frame offsets, ``Timestep``, ``ts.data`` with ``step`` and the additional columns, sorting
    by id, the shift of positions to the box origin, float32 positions) is MDAnalysis's own; only the atom block
    of an orthogonal box with unscaled ``x y z`` is parsed in one call instead of line by line (≈ 10× faster).
    Anything else falls back to MDAnalysis's parser. Not registered as an MDAnalysis format.
    """
    global _FAST_READER
    if _FAST_READER is not None:
        return _FAST_READER
    from MDAnalysis.coordinates.LAMMPS import DumpReader

    class NumpyDumpReader(DumpReader):
        def _read_next_timestep(self):
            f = self._file
            ts = self.ts
            if ts.frame + 1 >= len(self):
                raise EOFError
            start = self._offsets[ts.frame + 1]
            head = [f.readline() for _ in range(9)]
            attrs = head[8].split()[2:]
            n = int(head[3])
            if len(head[4].split()) == 9 or not {"x", "y", "z"} <= set(attrs) or n != self.n_atoms or self._unwrap:
                f.seek(start)
                return super()._read_next_timestep()
            ts.frame += 1
            step = int(head[1])
            ts.data["step"] = step
            ts.data["time"] = step * ts.dt
            bounds = np.array([[float(v) for v in line.split()[:2]] for line in head[5:8]])
            lengths = bounds[:, 1] - bounds[:, 0]
            ts.dimensions = (*lengths, 90.0, 90.0, 90.0)
            table = np.fromstring("".join([f.readline() for _ in range(n)]), sep=" ")
            if table.size != n * len(attrs):
                raise ValueError(f"frame {ts.frame} has {table.size} values, expected {n} × {len(attrs)}")
            table = table.reshape(n, len(attrs))
            col = {name: i for i, name in enumerate(attrs)}
            order = np.argsort(table[:, col["id"]], kind="stable") if "id" in col else np.arange(n)
            table = table[order]
            ts.positions = table[:, [col["x"], col["y"], col["z"]]].astype(np.float32)
            ts.positions -= bounds[:, 0][None, :]  # as MDAnalysis does (float64 operand, float32 result)
            if all(k in col for k in ("vx", "vy", "vz")):
                ts.has_velocities = True
                ts.velocities = table[:, [col["vx"], col["vy"], col["vz"]]]
            if all(k in col for k in ("fx", "fy", "fz")):
                ts.has_forces = True
                ts.forces = table[:, [col["fx"], col["fy"], col["fz"]]]
            if self._additional_columns is True:
                keys = [a for a in attrs if a not in self._parsable_columns]
            else:
                keys = [k for k in (self._additional_columns or []) if k in col]
            for key in keys:
                ts.data[key] = table[:, col[key]].copy()
            return ts

    _FAST_READER = NumpyDumpReader
    return _FAST_READER


def open_reader(info: DumpInfo, columns: Sequence[str], timestep: float = 1.0, reader: str = "fast"):
    """MDAnalysis ``LAMMPSDUMP`` reader over the dump, reading ``columns`` into ``ts.data``.

    ``reader``: ``"mdanalysis"`` is MDAnalysis's stock ``DumpReader``; ``"fast"`` (default) the same reader
    with the atom lines parsed by numpy (:func:`_fast_reader_class`; identical frames, tested). Only the first
    ``info.n_frames`` frames are complete; read no further. A binary dump (``info.binary``) is read by
    :class:`shakerdeck.analysis.dumpbin.BinaryDumpReader` whatever ``reader`` says (MDAnalysis reads no LAMMPS
    binary dumps).
    """
    from MDAnalysis.coordinates.LAMMPS import DumpReader

    if reader not in READERS:
        raise UserError(f"reader must be one of {', '.join(READERS)} (got {reader!r})")
    if info.binary:
        return dumpbin.binary_reader_class()(info, additional_columns=list(columns), dt=timestep)
    cls = _fast_reader_class() if reader == "fast" else DumpReader
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return cls(str(info.path), additional_columns=list(columns), dt=timestep)
        except (ValueError, IndexError, OSError) as exc:
            raise _bad(info.path, f"MDAnalysis cannot read this dump ({exc})") from exc


def frame_from_ts(info: DumpInfo, ts, index: int) -> Frame:
    """Turn an MDAnalysis ``Timestep`` of frame ``index`` into a :class:`Frame` in the dump's coordinates."""
    data = {k: np.asarray(v) for k, v in ts.data.items() if isinstance(v, np.ndarray)}
    positions = ts.positions.astype(np.float64) + info.lo[index]
    return Frame(
        step=int(ts.data["step"]),
        ids=data.pop("id").astype(np.int64),
        types=data.pop("type").astype(np.int64),
        positions=positions,
        data=data,
    )


def iter_frames(
    path: str | Path, columns: Sequence[str] = ("radius", "diameter"), reader: str = "fast"
) -> Iterator[Frame]:
    """Stream the complete frames of a dump one at a time (atoms sorted by id)."""
    info = scan_dump(path)
    frames = open_reader(info, extra_columns(info, columns), reader=reader)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for i, ts in enumerate(frames[: info.n_frames]):
                yield frame_from_ts(info, ts, i)
    finally:
        frames.close()


def write_dump(
    fh,
    step: int,
    ids: np.ndarray,
    types: np.ndarray,
    positions: np.ndarray,
    box: Sequence[tuple[float, float]],
    extra: dict[str, np.ndarray] | None = None,
    bounds_flags: str = "pp ff pp",
    order: Sequence[str] | None = None,
) -> None:
    """Append one ``dump custom`` frame to the open text file ``fh`` (used by tests and benchmarks).

    ``order`` lists the columns in the order to write (default ``id type x y z`` then ``extra``).
    """
    extra = extra or {}
    cols: dict[str, np.ndarray] = {
        "id": np.asarray(ids),
        "type": np.asarray(types),
        "x": positions[:, 0],
        "y": positions[:, 1],
        "z": positions[:, 2] if positions.shape[1] > 2 else np.zeros(len(ids)),
        **extra,
    }
    names = list(order) if order else list(cols)
    fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(ids)}\nITEM: BOX BOUNDS {bounds_flags}\n")
    for lo, hi in box:
        fh.write(f"{lo:.16g} {hi:.16g}\n")
    fh.write("ITEM: ATOMS " + " ".join(names) + "\n")
    table = np.column_stack([cols[n] for n in names])
    fmt = " ".join("%d" if n in ("id", "type") else "%.9g" for n in names)
    np.savetxt(fh, table, fmt=fmt)
