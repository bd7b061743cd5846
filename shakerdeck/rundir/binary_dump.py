"""LAMMPS binary ``dump custom`` files (a dump file name ending in ``.bin``): the frame layout, read and written.

This is the one place that knows the layout; the analysis's reader (:mod:`shakerdeck.analysis.dumpbin`), the
resume's trimming (:mod:`shakerdeck.rundir.dumps`) and the reference engine's writer
(:mod:`shakerdeck.reference.rundir`) use it. Per frame, native (little-endian) byte order, as LAMMPS 22 Jul 2025
writes it (``DumpCustom::header_binary`` / ``write_binary``, format revision 2)::

    int64   -len(magic)                    (a negative "timestep": the marker of the new format)
    char    magic[10] = "DUMPCUSTOM"
    int32   endian = 1, int32 revision = 2
    int64   timestep, int64 natoms
    int32   triclinic, int32 boundary[3][2] (0 = p, 1 = f, 2 = s, 3 = m)
    double  xlo xhi ylo yhi zlo zhi         (triclinic: then xy xz yz)
    int32   nfield
    int32   len, char unit_style[len]      (len > 0 only in the first frame of ``dump_modify units yes``)
    char    time_flag; if 1: double time
    int32   len, char columns[len]         (the column names, space separated)
    int32   nchunk                         (one per writing process)
    nchunk times: int32 n, double values[n] (n = atoms of the chunk × nfield, row by row)

Every value is a double (ids and types too). LAMMPS writes a dump as binary when its file name ends in ``.bin``;
shakerdeck tells the two formats apart by the same rule (:func:`is_binary_name`) where it names a file, and by the
first bytes (:func:`is_binary_dump`) where it reads one.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, BinaryIO

import numpy as np

MAGIC = b"DUMPCUSTOM"
MARKER = struct.pack("<q", -len(MAGIC))  # little-endian; the native order of every machine LAMMPS runs on here
ENDIAN = 1
REVISION = 2
SUFFIX = ".bin"
#: LAMMPS's ``domain->boundary`` codes of the text dump's bound flags
BOUNDARY_CODES = {"p": 0, "f": 1, "s": 2, "m": 3}
_INT = struct.Struct("<i")


def is_binary_name(name: str | os.PathLike[str]) -> bool:
    """Whether LAMMPS writes a dump of this file name as binary (it ends in ``.bin``)."""
    return str(name).endswith(SUFFIX)


def is_binary_dump(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` starts as a LAMMPS binary ``dump custom`` file (the marker and ``DUMPCUSTOM``)."""
    try:
        with open(path, "rb") as fh:
            return fh.read(len(MARKER) + len(MAGIC)) == MARKER + MAGIC
    except OSError:
        return False


class TruncatedError(Exception):
    """The file ends inside a frame."""


def read_exact(fh: BinaryIO, n: int) -> bytes:
    """``n`` bytes of ``fh``, or :class:`TruncatedError`."""
    b = fh.read(n)
    if len(b) < n:
        raise TruncatedError
    return b


def read_header(fh: BinaryIO) -> dict[str, Any]:
    """One frame's header from the marker on (the file positioned at a frame start), the chunk count included:
    ``step``, ``natoms``, ``bounds`` (6 floats, cm), ``nfield``, ``columns``, ``nchunk``.

    Raises :class:`TruncatedError` at the end of the file and ``ValueError`` on bytes that are no frame header."""
    if read_exact(fh, 8) != MARKER or read_exact(fh, len(MAGIC)) != MAGIC:
        raise ValueError("no DUMPCUSTOM frame marker")
    endian, revision = struct.unpack("<ii", read_exact(fh, 8))
    if endian != ENDIAN:
        raise ValueError(f"byte order flag {endian:#x}, not {ENDIAN:#x} (written on a machine of the other byte order)")
    if revision != REVISION:
        raise ValueError(f"format revision {revision}, this reader knows {REVISION} (LAMMPS 2020 and later)")
    step, natoms = struct.unpack("<qq", read_exact(fh, 16))
    triclinic = _INT.unpack(read_exact(fh, 4))[0]
    read_exact(fh, 24)  # boundary flags
    bounds = struct.unpack("<6d", read_exact(fh, 48))
    if triclinic:
        raise ValueError("triclinic box: only orthogonal boxes are read (as by the text path)")
    nfield = _INT.unpack(read_exact(fh, 4))[0]
    unit_len = _INT.unpack(read_exact(fh, 4))[0]
    if unit_len:
        read_exact(fh, unit_len)
    if read_exact(fh, 1)[0]:  # time flag, then the time
        read_exact(fh, 8)
    col_len = _INT.unpack(read_exact(fh, 4))[0]
    columns = tuple(read_exact(fh, col_len).decode("ascii").split())
    nchunk = _INT.unpack(read_exact(fh, 4))[0]
    return {"step": step, "natoms": natoms, "bounds": bounds, "nfield": nfield, "columns": columns, "nchunk": nchunk}


def skip_chunks(fh: BinaryIO, nchunk: int, size: int) -> int:
    """Seek past a frame's ``nchunk`` chunks (``size``: the file's size); the number of values they hold.

    Raises :class:`TruncatedError` if they end past the end of the file, ``ValueError`` on a negative chunk size."""
    values = 0
    for _ in range(nchunk):
        n = _INT.unpack(read_exact(fh, 4))[0]
        if n < 0:
            raise ValueError(f"chunk of {n} values")
        values += n
        fh.seek(8 * n, os.SEEK_CUR)
    if fh.tell() > size:
        raise TruncatedError
    return values


@dataclass(frozen=True)
class Span:
    """One frame of a binary dump: its step and byte range; ``complete`` False for a frame the file cuts off
    (or whose header is unreadable: everything from ``start`` on)."""

    step: int
    start: int
    end: int
    complete: bool


def frame_spans(path: str | os.PathLike[str]) -> list[Span]:
    """The frames of a binary dump in file order. The walk stops at the first frame that is cut off or
    unreadable, which is the last span (``complete`` False, ``step`` -1 if its header is unreadable)."""
    out: list[Span] = []
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        while (start := fh.tell()) < size:
            step = -1
            try:
                h = read_header(fh)
                step = int(h["step"])
                values = skip_chunks(fh, h["nchunk"], size)
                if values != h["natoms"] * h["nfield"]:
                    raise ValueError("chunk sizes do not add up")
            except (TruncatedError, ValueError, UnicodeDecodeError):
                out.append(Span(step, start, size, False))
                break
            out.append(Span(step, start, fh.tell(), True))
    return out


def frame_bytes(
    step: int,
    columns: Sequence[str],
    table: np.ndarray,
    box: Sequence[tuple[float, float]],
    bounds_flags: str = "pp ff pp",
) -> bytes:
    """One frame as LAMMPS writes it from one process, without units or time in its header.

    ``table``: natoms × len(columns) values (written as doubles, row by row); ``box``: (lo, hi) of x, y, z (cm);
    ``bounds_flags``: the text dump's ``ITEM: BOX BOUNDS`` flags, e.g. ``"ff ff pp"``."""
    flags = bounds_flags.split()
    if len(flags) != 3 or any(len(f) != 2 or set(f) - set(BOUNDARY_CODES) for f in flags):
        raise ValueError(f"bound flags {bounds_flags!r}: three pairs of p, f, s, m expected")
    values = np.ascontiguousarray(table, dtype="<f8")
    if values.ndim != 2 or values.shape[1] != len(columns):
        raise ValueError(f"table of shape {values.shape} for {len(columns)} columns")
    names = " ".join(columns).encode("ascii")
    head = MARKER + MAGIC + struct.pack("<iiqqi", ENDIAN, REVISION, int(step), len(values), 0)
    head += struct.pack("<6i", *(BOUNDARY_CODES[c] for f in flags for c in f))
    head += struct.pack("<6d", *(float(v) for lohi in box for v in lohi))
    head += struct.pack("<ii", len(columns), 0) + b"\x00" + _INT.pack(len(names)) + names + _INT.pack(1)
    return head + _INT.pack(values.size) + values.tobytes()
