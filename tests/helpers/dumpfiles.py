"""Dump files read by the tests on their own (not through the package's readers): the steps and the value tables
of a text or a LAMMPS binary ``dump custom`` file, and the averaging dump's path of a run folder.

The binary parse follows LAMMPS's ``DumpCustom::header_binary`` / ``write_binary`` (format revision 2), written
here apart from ``shakerdeck/rundir/binary_dump.py`` so that a test of that module does not read with it."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np


def avg_dump(rundir: Path) -> Path:
    """The averaging dump of a run folder, as its manifest names it."""
    return rundir / json.loads((rundir / "manifest.json").read_text())["dump"]["file"]


def is_binary(path: Path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(18) == struct.pack("<q", -10) + b"DUMPCUSTOM"


def binary_frames(path: Path) -> list[tuple[int, tuple[str, ...], np.ndarray]]:
    """``(step, columns, table)`` of every frame of a binary dump (the last one complete, else AssertionError)."""
    return [f[:3] for f in binary_frames_with_box(path)]


def binary_frames_with_box(path: Path) -> list[tuple[int, tuple[str, ...], np.ndarray, tuple[float, ...]]]:
    """:func:`binary_frames` with each frame's box bounds ``(xlo, xhi, ylo, yhi, zlo, zhi)``."""
    data = path.read_bytes()
    out = []
    pos = 0
    while pos < len(data):
        assert data[pos : pos + 18] == struct.pack("<q", -10) + b"DUMPCUSTOM", f"no frame marker at byte {pos}"
        pos += 18
        endian, revision, step, natoms, triclinic = struct.unpack_from("<iiqqi", data, pos)
        assert (endian, revision, triclinic) == (1, 2, 0)
        bounds = struct.unpack_from("<6d", data, pos + 28 + 24)
        pos += 28 + 24 + 48
        nfield, unit_len = struct.unpack_from("<ii", data, pos)
        pos += 8 + unit_len
        pos += 1 + (8 if data[pos] else 0)
        (col_len,) = struct.unpack_from("<i", data, pos)
        columns = tuple(data[pos + 4 : pos + 4 + col_len].decode().split())
        pos += 4 + col_len
        (nchunk,) = struct.unpack_from("<i", data, pos)
        pos += 4
        values = []
        for _ in range(nchunk):
            (n,) = struct.unpack_from("<i", data, pos)
            assert pos + 4 + 8 * n <= len(data), "cut-off frame"
            values.append(np.frombuffer(data, "<f8", n, pos + 4))
            pos += 4 + 8 * n
        table = np.concatenate(values).reshape(natoms, nfield)
        out.append((step, columns, table, bounds))
    return out


def text_frames(path: Path) -> list[tuple[int, tuple[str, ...], np.ndarray]]:
    """``(step, columns, table)`` of every frame of a text dump."""
    lines = path.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        step, n = int(lines[i + 1]), int(lines[i + 3])
        columns = tuple(lines[i + 8].split()[2:])
        table = np.array([[float(v) for v in row.split()] for row in lines[i + 9 : i + 9 + n]]).reshape(n, len(columns))
        out.append((step, columns, table))
        i += 9 + n
    return out


def frames(path: Path) -> list[tuple[int, tuple[str, ...], np.ndarray]]:
    """:func:`binary_frames` or :func:`text_frames`, by the file's first bytes."""
    return binary_frames(path) if is_binary(path) else text_frames(path)


def dump_steps(path: Path) -> list[int]:
    """The step of every frame of a dump, text or binary."""
    if is_binary(path):
        return [s for s, _, _ in binary_frames(path)]
    lines = path.read_text().splitlines()
    return [int(lines[k + 1]) for k, ln in enumerate(lines) if ln.startswith("ITEM: TIMESTEP")]
