"""LAMMPS ``dump custom`` binary files (a dump file name ending in ``.bin``): scan and read, with numpy.

The layout is described (and read frame header by frame header) in :mod:`shakerdeck.rundir.binary_dump`, the
one module that knows it (the resume's trimming and the reference engine's writer use it too); it was checked
byte by byte against the text dump of the same run in ``tests/analysis/test_dumpbin.py``.

Every value is a double (ids and types too). :func:`scan_binary` checks every frame's header and chunk sizes
without reading the values and gives the same :class:`~shakerdeck.analysis.dump.DumpInfo` as the text scan (with
the frames' byte offsets); :class:`BinaryDumpReader` is an MDAnalysis reader (``MDAnalysis.coordinates.base.
ReaderBase``) whose ``Timestep`` holds what the text path's ``LAMMPSDUMP`` reader gives: atoms sorted by id,
float32 positions shifted to the box origin, ``ts.data["step"]``, ``ts.data["time"]`` and the requested extra
columns (float64). So :func:`~shakerdeck.analysis.dump.open_reader` returns it for a binary dump and every caller
(the analysis, the movie, :func:`~shakerdeck.analysis.dump.iter_frames`) reads both kinds alike. MDAnalysis itself
has no reader of LAMMPS's binary dumps (its ``LAMMPSDUMP`` is text only), hence this one.

A truncated binary file is refused with one line (unlike a text dump, whose incomplete last frame is dropped with
a warning): the binary layout has no line ends to resynchronise on, and a half-written chunk cannot be told from a
corrupt one.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.errors import UserError
from shakerdeck.rundir import binary_dump as layout

# the layout's names, re-exported for the readers of this module
MAGIC, MARKER, is_binary_dump = layout.MAGIC, layout.MARKER, layout.is_binary_dump
_TruncatedError = layout.TruncatedError
_read = layout.read_exact
_header = layout.read_header


def scan_binary(path: Path, required: Sequence[str] = ("id", "type", "x", "y", "z")) -> dict[str, Any]:
    """Check a binary dump frame by frame (headers and chunk sizes; values unread): the fields of its
    :class:`~shakerdeck.analysis.dump.DumpInfo` (``required``: the columns it must have).

    Raises
    ------
    UserError
        Not a binary dump, an unknown byte order or format revision, a triclinic box, a missing required column,
        columns or atom count changing between frames, steps going backwards, chunk sizes that do not add up to
        atoms × columns, a truncated file, or no frame at all.
    """
    steps: list[int] = []
    los: list[tuple[float, float, float]] = []
    offsets: list[int] = []
    columns: tuple[str, ...] | None = None
    n_atoms: int | None = None
    box: dict[str, float] = {}
    size = path.stat().st_size
    try:
        fh = open(path, "rb")  # noqa: SIM115 (the handle is used in `with` below)
    except OSError as exc:
        raise UserError(f"{path}: cannot open dump file ({exc.strerror}); check the path and permissions") from exc
    with fh:
        while fh.tell() < size:
            start = fh.tell()
            frame = len(steps)
            where = f"frame {frame}" + (f" (after step {steps[-1]})" if steps else "")
            try:
                h = _header(fh)
                values = layout.skip_chunks(fh, h["nchunk"], size)
            except _TruncatedError:
                raise UserError(
                    f"{path}: binary dump truncated in {where} at byte {size} (the run was cut off or "
                    "the copy is incomplete); rerun or restore the file"
                ) from None
            except (ValueError, UnicodeDecodeError) as exc:
                raise UserError(f"{path}: not a readable LAMMPS binary dump at {where}: {exc}") from None
            cols = h["columns"]
            if columns is None:
                columns = cols
                missing = [c for c in required if c not in cols]
                if missing:
                    raise UserError(
                        f"{path}: dump lacks column(s) {' '.join(missing)}; write it with "
                        "`dump ID all custom N FILE.bin id type x y z ...` (z even in 2D)"
                    )
                n_atoms = int(h["natoms"])
                b = h["bounds"]
                box = {"xlo": b[0], "xhi": b[1], "ylo": b[2], "yhi": b[3]}
            elif cols != columns:
                raise UserError(
                    f"{path}: frame {frame} (step {h['step']}) has columns {' '.join(cols)}, the first "
                    f"frame {' '.join(columns)}; dump one fixed column list"
                )
            if h["natoms"] != n_atoms:
                raise UserError(
                    f"{path}: frame {frame} (step {h['step']}) has {h['natoms']} atoms, the first frame "
                    f"{n_atoms}: the analysis needs a constant atom count"
                )
            if len(cols) != h["nfield"] or values != h["natoms"] * h["nfield"]:
                raise UserError(
                    f"{path}: frame {frame} (step {h['step']}) holds {values} values, not {h['natoms']} "
                    f"atoms × {h['nfield']} columns; the file is corrupt"
                )
            if steps and h["step"] < steps[-1]:
                raise UserError(
                    f"{path}: frame {frame} has step {h['step']} after step {steps[-1]}: the frames go "
                    "backwards in this file; frames must come in step order"
                )
            steps.append(int(h["step"]))
            b = h["bounds"]
            los.append((b[0], b[2], b[4]))
            offsets.append(start)
    if not steps or columns is None or n_atoms is None:
        raise UserError(f"{path}: holds no complete frame; the run wrote no dump yet or the file is empty")
    if n_atoms == 0:
        raise UserError(f"{path}: frames hold no atoms")
    return {
        "path": path,
        "columns": columns,
        "n_atoms": n_atoms,
        "steps": np.asarray(steps, dtype=np.int64),
        "lo": np.asarray(los, dtype=np.float64),
        "box": box,
        "binary": True,
        "offsets": np.asarray(offsets, dtype=np.int64),
    }


def read_table(fh, offset: int) -> tuple[dict, np.ndarray]:
    """The header and the values (natoms × nfield, float64, in file order) of the frame at byte ``offset``."""
    fh.seek(offset)
    h = _header(fh)
    parts = []
    for _ in range(h["nchunk"]):
        n = struct.unpack("<i", _read(fh, 4))[0]
        parts.append(np.frombuffer(_read(fh, 8 * n), dtype="<f8"))
    table = parts[0] if len(parts) == 1 else np.concatenate(parts)
    return h, table.reshape(h["natoms"], h["nfield"])


_READER = None


def binary_reader_class():
    """:class:`BinaryDumpReader`, defined on first use (MDAnalysis is imported only then)."""
    global _READER
    if _READER is not None:
        return _READER
    from MDAnalysis.coordinates import base

    class BinaryDumpReader(base.ReaderBase):
        """MDAnalysis reader of a scanned LAMMPS binary dump (see the module docstring).

        ``BinaryDumpReader(info, additional_columns=[...], dt=...)``: ``info`` the dump's ``DumpInfo`` (or the
        dump's path, then scanned here, as ``MDAnalysis.Universe(..., format=BinaryDumpReader)`` passes it); the
        frames are ``info``'s complete frames. Not registered as an MDAnalysis format (no ``format`` attribute).
        """

        def __init__(self, info, additional_columns: Sequence[str] = (), **kwargs) -> None:
            if isinstance(info, str | Path):
                info = _Scanned(**scan_binary(Path(info)))
            kwargs.pop("n_atoms", None)  # a Universe passes its topology's; the file's own is used (checked there)
            self._info = info
            self._columns = list(additional_columns)
            super().__init__(str(info.path), **kwargs)
            self._reopen()
            self._read_next_timestep()

        @property
        def n_atoms(self) -> int:
            return int(self._info.n_atoms)

        @property
        def n_frames(self) -> int:
            return int(self._info.n_frames)

        def _reopen(self) -> None:
            self.close()
            self._file = open(self._info.path, "rb")  # noqa: SIM115 (closed by close())
            self.ts = self._Timestep(self.n_atoms, **self._ts_kwargs)
            self.ts.frame = -1

        def close(self) -> None:
            if hasattr(self, "_file"):
                self._file.close()

        def _read_frame(self, frame: int):
            self.ts.frame = frame - 1
            return self._read_next_timestep()

        def _read_next_timestep(self, ts=None):
            ts = self.ts if ts is None else ts
            if ts.frame + 1 >= self.n_frames:
                raise EOFError
            ts.frame += 1
            try:
                h, table = read_table(self._file, int(self._info.offsets[ts.frame]))
            except (_TruncatedError, ValueError) as exc:
                raise UserError(
                    f"{self._info.path}: frame {ts.frame} changed since the scan ({exc or 'truncated'})"
                ) from None
            col = {name: i for i, name in enumerate(h["columns"])}
            table = table[np.argsort(table[:, col["id"]], kind="stable")]
            b = np.asarray(h["bounds"]).reshape(3, 2)
            ts.data["step"] = int(h["step"])
            ts.data["time"] = int(h["step"]) * ts.dt
            ts.dimensions = (*(b[:, 1] - b[:, 0]), 90.0, 90.0, 90.0)
            ts.positions = table[:, [col["x"], col["y"], col["z"]]].astype(np.float32)
            ts.positions -= b[:, 0][None, :]  # as MDAnalysis's LAMMPSDUMP reader does
            if all(k in col for k in ("vx", "vy", "vz")):
                ts.has_velocities = True
                ts.velocities = table[:, [col["vx"], col["vy"], col["vz"]]]
            for key in self._columns:
                if key in col:
                    ts.data[key] = table[:, col[key]].copy()
            return ts

    _READER = BinaryDumpReader
    return _READER


class _Scanned:
    """The parts of a ``DumpInfo`` the reader uses, from :func:`scan_binary`'s fields."""

    def __init__(self, **fields: Any) -> None:
        self.path, self.n_atoms, self.offsets = fields["path"], fields["n_atoms"], fields["offsets"]
        self.n_frames = len(fields["steps"])


_PARSER = None


def binary_topology_class():
    """:class:`BinaryDumpParser`, an MDAnalysis topology reader of a binary dump, defined on first use.

    ``MDAnalysis.Universe(path, topology_format=BinaryDumpParser, format=BinaryDumpReader, ...)`` reads a binary
    dump as MDAnalysis reads a text one with ``topology_format="LAMMPSDUMP"``: the first frame's atoms sorted by
    id, with ``ids``, ``types`` (as strings, as the text parser gives them), ``masses`` (the ``mass`` column, g;
    1.0 without one), one residue and the segment ``SYSTEM``. MDAnalysis has no parser of LAMMPS binary dumps.
    """
    global _PARSER
    if _PARSER is not None:
        return _PARSER
    from MDAnalysis.core.topology import Topology
    from MDAnalysis.core.topologyattrs import Atomids, Atomtypes, Masses, Resids, Resnums, Segids
    from MDAnalysis.topology.base import TopologyReaderBase

    class BinaryDumpParser(TopologyReaderBase):
        """The topology of a LAMMPS binary ``dump custom`` file's first frame (see :func:`binary_topology_class`)."""

        def parse(self, **kwargs: Any):
            try:
                with open(self.filename, "rb") as fh:
                    h, table = read_table(fh, 0)
            except (_TruncatedError, ValueError, OSError) as exc:
                raise ValueError(f"not a readable binary dump ({exc or 'truncated'})") from None
            col = {name: i for i, name in enumerate(h["columns"])}
            if "id" not in col:
                raise ValueError("No id column found in dump file")
            table = table[np.argsort(table[:, col["id"]], kind="stable")]
            n = len(table)
            types = (
                table[:, col["type"]].astype(np.int64).astype(str).astype(object)
                if "type" in col
                else np.full(n, "1", dtype=object)
            )
            masses = table[:, col["mass"]].copy() if "mass" in col else np.ones(n)
            attrs = [
                Atomids(table[:, col["id"]].astype(np.int32)),
                Atomtypes(types),
                Masses(masses),
                Resids(np.array([1])),
                Resnums(np.array([1])),
                Segids(np.array(["SYSTEM"], dtype=object)),
            ]
            return Topology(n, 1, 1, attrs=attrs, atom_resindex=np.zeros(n, dtype=int))

    _PARSER = BinaryDumpParser
    return _PARSER
