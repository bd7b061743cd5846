"""LAMMPS binary ``dump custom`` files: the numpy reader against the text dump of the same run, value by value."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from shakerdeck.analysis import dumpbin
from shakerdeck.analysis.dump import iter_frames, open_reader, scan_dump
from shakerdeck.deck.render import DUMP_COLUMNS
from shakerdeck.errors import UserError
from shakerdeck.plugins.lammps_runtime import new_lammps

pytestmark = pytest.mark.integration

EXTRA = tuple(c for c in DUMP_COLUMNS if c not in ("id", "type", "x", "y", "z"))


def _tiny_run(folder: Path) -> dict[str, Path]:
    """20 spinning discs flying about a 2D box for 20 steps, dumped every 5 steps as text (%.17g: every double
    exact) and as binary, with the analysis dump's columns; a second binary dump with time and units in its
    header and the columns in another order."""
    cols = " ".join(DUMP_COLUMNS)
    paths = {"text": folder / "dump.txt", "bin": folder / "dump.bin", "bin_time": folder / "dump.time.bin"}
    lmp = new_lammps(load_plugin=False)
    try:
        lmp.commands_list(
            [
                "units cgs",
                "dimension 2",
                "atom_style sphere",
                "boundary f f p",
                "region box block 0 10 0 10 -0.5 0.5",
                "create_box 2 box",
                "create_atoms 1 random 14 4711 NULL",
                "create_atoms 2 random 6 4712 NULL",
                "set type 1 diameter 1.0",
                "set type 2 diameter 0.7",
                "set group all density 2.0",
                "velocity all create 1.0 4928 loop geom",
                "set group all omega 0.0 0.0 3.0",
                "pair_style zero 1.0",
                "pair_coeff * *",
                "fix 1 all nve/sphere",
                "fix 2 all enforce2d",
                f"dump t all custom 5 {paths['text']} {cols}",
                "dump_modify t sort id format float %.17g",
                f"dump b all custom 5 {paths['bin']} {cols}",
                "dump_modify b sort id",
                f"dump c all custom 5 {paths['bin_time']} omegaz mass id type z y x",
                "dump_modify c time yes units yes",
                "run 20",
            ]
        )
    finally:
        lmp.close()
    return paths


@pytest.fixture(scope="module")
def dumps(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return _tiny_run(tmp_path_factory.mktemp("dumpbin"))


def _text_tables(path: Path) -> list[tuple[int, np.ndarray]]:
    lines = path.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        step, n = int(lines[i + 1]), int(lines[i + 3])
        out.append((step, np.array([[float(v) for v in row.split()] for row in lines[i + 9 : i + 9 + n]])))
        i += 9 + n
    return out


def test_binary_values_equal_the_text_dump_of_the_same_run(dumps: dict[str, Path]) -> None:
    text = _text_tables(dumps["text"])
    info = scan_dump(dumps["bin"])
    assert info.binary and info.columns == tuple(DUMP_COLUMNS) and info.n_atoms == 20
    assert info.steps.tolist() == [s for s, _ in text] == [0, 5, 10, 15, 20]
    with open(dumps["bin"], "rb") as fh:
        for offset, (step, table) in zip(info.offsets, text, strict=True):
            head, values = dumpbin.read_table(fh, int(offset))
            assert head["step"] == step
            assert np.array_equal(values, table)  # every value, bit for bit
    assert info.box == scan_dump(dumps["text"]).box
    assert np.array_equal(info.lo, scan_dump(dumps["text"]).lo)


def test_binary_dump_feeds_the_analysis_the_text_paths_arrays(dumps: dict[str, Path]) -> None:
    for reader in ("fast", "mdanalysis"):
        frames_t = list(iter_frames(dumps["text"], EXTRA, reader=reader))
        frames_b = list(iter_frames(dumps["bin"], EXTRA, reader=reader))
        assert len(frames_t) == len(frames_b) == 5
        for ft, fb in zip(frames_t, frames_b, strict=True):
            assert fb.step == ft.step
            for name in ("ids", "types", "positions"):
                a, b = getattr(ft, name), getattr(fb, name)
                assert a.dtype == b.dtype and np.array_equal(a, b), name
            assert sorted(fb.data) == sorted(ft.data) == sorted(EXTRA)
            for key in EXTRA:
                assert fb.data[key].dtype == ft.data[key].dtype and np.array_equal(fb.data[key], ft.data[key]), key
    # the MDAnalysis interface: random access, slicing, the step and time of a frame
    info = scan_dump(dumps["bin"])
    traj = open_reader(info, ["id", "type", "mass"], timestep=0.5)
    try:
        assert traj.n_frames == 5 and traj.n_atoms == 20
        ts = traj[3]
        assert ts.data["step"] == 15 and ts.data["time"] == 7.5 and ts.has_velocities
        assert [t.data["step"] for t in traj[1:4]] == [5, 10, 15]
    finally:
        traj.close()


def test_binary_header_with_time_and_units_and_other_column_order(dumps: dict[str, Path]) -> None:
    a = list(iter_frames(dumps["bin"], ("mass", "omegaz")))
    b = list(iter_frames(dumps["bin_time"], ("mass", "omegaz")))
    assert scan_dump(dumps["bin_time"]).columns == ("omegaz", "mass", "id", "type", "z", "y", "x")
    for fa, fb in zip(a, b, strict=True):
        assert fa.step == fb.step and np.array_equal(fa.positions, fb.positions)
        assert np.array_equal(fa.data["omegaz"], fb.data["omegaz"])


def _frame_bytes(step: int, chunks: list[np.ndarray], columns: str = "id type x y z") -> bytes:
    """One binary frame as LAMMPS writes it with one chunk per process."""
    nfield = len(columns.split())
    natoms = sum(len(c) for c in chunks)
    out = (
        struct.pack("<q", -10)
        + b"DUMPCUSTOM"
        + struct.pack("<iiqqi6i6di", 1, 2, step, natoms, 0, 1, 1, 1, 1, 0, 0, 0, 10, 0, 10, -0.5, 0.5, nfield)
    )
    out += struct.pack("<i", 0) + b"\x00" + struct.pack("<i", len(columns)) + columns.encode()
    out += struct.pack("<i", len(chunks))
    for c in chunks:
        out += struct.pack("<i", c.size) + c.astype("<f8").tobytes()
    return out


def test_chunks_of_several_processes_are_joined_and_sorted_by_id(tmp_path: Path) -> None:
    rows = np.array([[3, 1, 3.0, 1.0, 0.0], [1, 1, 1.0, 2.0, 0.0], [2, 2, 2.0, 3.0, 0.0], [4, 1, 4.0, 4.0, 0.0]])
    path = tmp_path / "two_procs.bin"
    path.write_bytes(_frame_bytes(0, [rows[:1], rows[1:]]) + _frame_bytes(7, [rows[2:], rows[:2]]))
    frames = list(iter_frames(path, ()))
    assert [f.step for f in frames] == [0, 7]
    for f in frames:
        assert f.ids.tolist() == [1, 2, 3, 4] and f.types.tolist() == [1, 2, 1, 1]
        assert f.positions[:, 0].tolist() == [1.0, 2.0, 3.0, 4.0]


@pytest.mark.parametrize("cut", ["header", "chunk", "last_value"])
def test_a_truncated_binary_dump_is_one_line_error(dumps: dict[str, Path], tmp_path: Path, cut: str) -> None:
    data = dumps["bin"].read_bytes()
    info = scan_dump(dumps["bin"])
    last = int(info.offsets[-1])
    keep = {"header": last + 30, "chunk": last + (len(data) - last) // 2, "last_value": len(data) - 3}[cut]
    path = tmp_path / "cut.bin"
    path.write_bytes(data[:keep])
    with pytest.raises(UserError) as exc:
        scan_dump(path)
    msg = str(exc.value)
    assert "\n" not in msg and "truncated in frame 4 (after step 15)" in msg and str(path) in msg


def test_a_binary_dump_that_is_not_one_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.bin"
    frame = bytearray(_frame_bytes(0, [np.array([[1, 1, 0.0, 0.0, 0.0]])]))
    frame[18:22] = struct.pack("<i", 0x01000000)  # byte order flag of a big-endian machine
    path.write_bytes(bytes(frame))
    with pytest.raises(UserError, match="byte order flag"):
        scan_dump(path)
    path.write_bytes(_frame_bytes(0, [np.array([[1, 1, 0.0, 0.0]])], columns="id type x y"))
    with pytest.raises(UserError, match=r"lacks column\(s\) z"):
        scan_dump(path)
