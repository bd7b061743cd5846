"""Foreign dumps through the CLI (no manifest), LIGGGHTS-style dumps, truncated and broken files."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from helpers.analyze_synth import write_synthetic

from shakerdeck.analysis.dump import iter_frames, scan_dump, write_dump
from shakerdeck.cli import main
from shakerdeck.errors import UserError

DRIVE = [
    "--frequency",
    "10",
    "--amplitude",
    "4",
    "--width",
    "100",
    "--timestep",
    "1e-5",
    "--shake-start-step",
    "5000",
    "--no-progress",
]
SMALL = {"n_grains": 800, "cycles": 40}

LIGGGHTS_COLUMNS = (
    "id",
    "type",
    "x",
    "y",
    "z",
    "ix",
    "iy",
    "iz",
    "vx",
    "vy",
    "vz",
    "fx",
    "fy",
    "fz",
    "omegax",
    "omegay",
    "omegaz",
    "radius",
)


def _run(argv, capsys):
    rc = main(["analyze", *argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.mark.integration
def test_foreign_dump_via_cli_flags(tmp_path, capsys):
    dump = tmp_path / "mydump.lammpstrj"
    write_synthetic(dump, "two", per_cycle=4, **SMALL)  # four snapshots per cycle
    rc, out, err = _run([str(dump), *DRIVE, "-o", str(tmp_path / "out")], capsys)
    assert rc == 0, err
    pattern = json.loads((tmp_path / "out" / "pattern.json").read_text())
    assert pattern["pattern"] == "bulk"
    assert pattern["wall_flow"] == {"left": "down", "right": "down"}
    assert "pattern: bulk" in out and "fig2.png" in out
    for name in ("fields.nc", "fig2.png", "sections.png"):
        assert (tmp_path / "out" / name).is_file()
    assert pattern["source"]["cycles_averaged"] == pytest.approx(39.0)


@pytest.mark.integration
def test_liggghts_style_dump_with_other_columns_and_bounds(tmp_path, capsys):
    dump = tmp_path / "dump.liggghts"
    write_synthetic(dump, "four", columns=LIGGGHTS_COLUMNS, bounds_flags="ff ff pp", **SMALL)
    with open(dump) as fh:
        head = [next(fh) for _ in range(9)]
    assert head[4].strip() == "ITEM: BOX BOUNDS ff ff pp"
    assert head[8].split()[2:] == list(LIGGGHTS_COLUMNS)
    rc, _, err = _run([str(dump), *DRIVE], capsys)  # default outdir: next to the dump
    assert rc == 0, err
    pattern = json.loads((tmp_path / "analysis" / "pattern.json").read_text())
    assert pattern["pattern"] == "coexisting"


def test_column_order_and_no_radius_column(tmp_path, capsys):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "two", columns=("x", "y", "z", "type", "id"), **SMALL)
    rc, _, err = _run([str(dump), *DRIVE, "--cell", "4", "-o", str(tmp_path / "o")], capsys)
    assert rc == 0, err
    import xarray as xr

    with xr.open_dataset(tmp_path / "o" / "fields.nc") as ds:
        assert ds.attrs["cell_cm"] == 4.0
        assert ds.sizes["x"] == 25
        assert "assumed" in ds.attrs["packing_radius_source"]


def test_missing_drive_flags(tmp_path, capsys):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "none", n_grains=50, cycles=2)
    rc, _, err = _run([str(dump), "--frequency", "10"], capsys)
    assert rc == 2
    assert "--amplitude --width --timestep" in err and "Traceback" not in err


def test_truncated_last_frame_is_dropped_with_a_warning(tmp_path):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "none", n_grains=100, cycles=3)
    full = scan_dump(dump)
    size = dump.stat().st_size
    for cut in (size - 10, size - 2000):  # inside the last atom line; several lines short
        part = tmp_path / f"cut{cut}.txt"
        part.write_bytes(dump.read_bytes()[:cut])
        with pytest.warns(UserWarning, match="truncated"):
            info = scan_dump(part)
        assert info.n_frames == full.n_frames - 1
        assert info.truncated
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frames = list(iter_frames(part))
        assert len(frames) == full.n_frames - 1
        assert [f.step for f in frames] == list(full.steps[:-1])


@pytest.mark.integration
def test_truncated_file_via_cli_warns_and_analyses(tmp_path, capsys):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "two", **SMALL)
    data = dump.read_bytes()
    dump.write_bytes(data[: len(data) - 5000])
    rc, _, err = _run([str(dump), *DRIVE], capsys)
    assert rc == 0
    assert "warning" in err and "truncated" in err
    pattern = json.loads((tmp_path / "analysis" / "pattern.json").read_text())
    assert pattern["source"]["n_frames"] == 2 * SMALL["cycles"] - 1


def _tiny(path, frames, columns=("id", "type", "x", "y", "z")):
    with open(path, "w") as fh:
        for step, n in frames:
            pos = np.column_stack([np.linspace(10, 90, n), np.full(n, 5.0), np.zeros(n)])
            extra = {c: np.ones(n) for c in columns if c not in ("id", "type", "x", "y", "z")}
            write_dump(
                fh,
                step,
                np.arange(1, n + 1),
                np.ones(n, int),
                pos,
                [(0, 100), (0, 100), (-1, 1)],
                extra=extra,
                order=columns,
            )


def test_missing_column(tmp_path, capsys):
    dump = tmp_path / "d.txt"
    _tiny(dump, [(0, 5), (5000, 5)], columns=("id", "x", "y", "z"))
    with pytest.raises(UserError, match=r"lacks column.*type"):
        scan_dump(dump)
    rc, _, err = _run([str(dump), *DRIVE], capsys)
    assert rc == 2 and "type" in err and len(err.strip().splitlines()) == 1


def test_changing_atom_count(tmp_path, capsys):
    dump = tmp_path / "d.txt"
    _tiny(dump, [(0, 5), (5000, 5), (10000, 4), (15000, 4)])
    with pytest.raises(UserError, match=r"frame 2 \(step 10000\) has 4 atoms.*constant atom count"):
        scan_dump(dump)
    rc, _, err = _run([str(dump), *DRIVE], capsys)
    assert rc == 2 and "constant atom count" in err


def test_changing_columns(tmp_path):
    dump = tmp_path / "d.txt"
    _tiny(dump, [(0, 5)])
    with open(dump, "a") as fh:
        write_dump(
            fh, 5000, np.arange(1, 6), np.ones(5, int), np.zeros((5, 3)), [(0, 1)] * 3, extra={"radius": np.ones(5)}
        )
    with pytest.raises(UserError, match="columns"):
        scan_dump(dump)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"\x00\x01\x02binary" * 50, "not a LAMMPS|not dump text"),
        (b"", "no complete frame"),
        (b"hello\nworld\n" * 10, "not a LAMMPS"),
    ],
)
def test_unreadable_files(tmp_path, capsys, content, message):
    dump = tmp_path / "d.txt"
    dump.write_bytes(content)
    with pytest.raises(UserError, match=message):
        scan_dump(dump)
    rc, _, err = _run([str(dump), *DRIVE], capsys)
    assert rc == 2 and "Traceback" not in err


def test_missing_file_and_wrong_types(tmp_path, capsys):
    rc, _, err = _run([str(tmp_path / "nope.txt"), *DRIVE], capsys)
    assert rc == 2 and "no such file" in err
    dump = tmp_path / "d.txt"
    _tiny(dump, [(0, 5), (10000, 5)])
    rc, _, err = _run([str(dump), *DRIVE, "--grain-types", "3"], capsys)
    assert rc == 2 and "--grain-types" in err
    rc, _, err = _run([str(dump), *DRIVE, "--grain-types", "x"], capsys)
    assert rc == 2 and "--grain-types" in err


@pytest.mark.parametrize(
    ("columns", "flags"),
    [
        (("id", "type", "x", "y", "z", "radius", "vx", "c_extra"), "pp ff pp"),
        (LIGGGHTS_COLUMNS, "ff ff pp"),
        (("x", "y", "z", "type", "id"), "ff ff ff"),
    ],
)
def test_fast_reader_gives_mdanalysis_frames(tmp_path, columns, flags):
    """The numpy-parsing reader returns exactly what MDAnalysis's stock DumpReader returns."""
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "two", n_grains=200, cycles=3, columns=columns, bounds_flags=flags)
    fast = list(iter_frames(dump, reader="fast"))
    stock = list(iter_frames(dump, reader="mdanalysis"))
    assert len(fast) == len(stock) == 6
    for a, b in zip(fast, stock, strict=True):
        assert a.step == b.step
        np.testing.assert_array_equal(a.ids, b.ids)
        np.testing.assert_array_equal(a.types, b.types)
        np.testing.assert_array_equal(a.positions, b.positions)
        assert a.data.keys() == b.data.keys()
        for key in a.data:
            np.testing.assert_array_equal(a.data[key], b.data[key])
    assert np.all(np.diff(fast[0].ids) > 0)  # sorted by id although the file is not


@pytest.mark.integration
def test_both_readers_give_the_same_analysis(tmp_path):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "four", n_grains=300, cycles=10)
    results = []
    for reader in ("fast", "mdanalysis"):
        assert main(["analyze", str(dump), *DRIVE, "--reader", reader, "-o", str(tmp_path / reader)]) == 0
        import xarray as xr

        with xr.open_dataset(tmp_path / reader / "fields.nc") as ds:
            results.append({k: ds[k].values.copy() for k in ("ux", "uy", "count", "packing")})
    for key in results[0]:
        np.testing.assert_array_equal(results[0][key], results[1][key])


@pytest.mark.parametrize("reader", ["fast", "mdanalysis"])
def test_corrupt_atom_line(tmp_path, capsys, reader):
    dump = tmp_path / "d.txt"
    _tiny(dump, [(0, 5), (5000, 5), (10000, 5)])
    lines = dump.read_text().splitlines(keepends=True)
    lines[9 + 14 + 2] = "3 1 garbage 5 0\n"  # an atom line of the second frame
    dump.write_text("".join(lines))
    rc, _, err = _run([str(dump), *DRIVE, "--reader", reader], capsys)
    assert rc == 2 and "unreadable atom lines" in err and "Traceback" not in err


def test_several_dump_files_are_one_trajectory(tmp_path, capsys):
    whole = tmp_path / "whole.txt"
    write_synthetic(whole, "two", n_grains=300, cycles=10)
    lines = whole.read_text().splitlines(keepends=True)
    per_frame = 9 + 300 + 2 * len(range(1, 80, 2))  # grains + wall particles of analyze_synth
    assert len(lines) == 20 * per_frame
    cut = 7 * per_frame  # an odd number of frames: the pairs across the cut must still be found
    (tmp_path / "a.txt").write_text("".join(lines[: cut + per_frame]))  # one frame overlaps (restart)
    (tmp_path / "b.txt").write_text("".join(lines[cut:]))
    assert main(["analyze", str(whole), *DRIVE, "-o", str(tmp_path / "one")]) == 0
    assert main(["analyze", str(tmp_path / "a.txt"), str(tmp_path / "b.txt"), *DRIVE, "-o", str(tmp_path / "two")]) == 0
    import xarray as xr

    with xr.open_dataset(tmp_path / "one" / "fields.nc") as one, xr.open_dataset(tmp_path / "two" / "fields.nc") as two:
        np.testing.assert_array_equal(one["count"].values, two["count"].values)
        np.testing.assert_array_equal(one["ux"].values, two["ux"].values)
        assert two.attrs["n_repeated_frames_skipped"] == 1
