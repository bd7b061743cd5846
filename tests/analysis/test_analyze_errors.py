"""`analyze`: a corrupt dump is a one-line error, a bug in the field code keeps its traceback."""

from __future__ import annotations

import pytest
from helpers.analyze_synth import write_synthetic

from shakerdeck.analysis.fields import CycleAccumulator
from shakerdeck.cli import main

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


def _corrupt(path, frame: int) -> None:
    """Replace a number in the first atom line of frame ``frame`` by text."""
    lines = path.read_text().splitlines(keepends=True)
    starts = [k for k, ln in enumerate(lines) if ln.startswith("ITEM: TIMESTEP")]
    row = starts[frame] + 9
    words = lines[row].split()
    words[2] = "garbage"
    lines[row] = " ".join(words) + "\n"
    path.write_text("".join(lines))


@pytest.mark.parametrize("reader", ["fast", "mdanalysis"])
def test_corrupt_dump_is_one_line(tmp_path, capsys, reader):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "two", n_grains=200, cycles=4)
    _corrupt(dump, 3)
    assert main(["analyze", str(dump), *DRIVE, "--reader", reader, "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the file is corrupt" in err[0] and str(dump) in err[0]


@pytest.mark.parametrize("error", [ValueError, IndexError])
def test_bug_in_the_accumulator_is_not_a_corrupt_file(tmp_path, monkeypatch, error):
    dump = tmp_path / "d.txt"
    write_synthetic(dump, "two", n_grains=200, cycles=4)
    real_add = CycleAccumulator.add
    calls = []

    def buggy(self, frame):
        calls.append(frame.step)
        if len(calls) == 3:
            raise error("injected bug in the field code")
        real_add(self, frame)

    monkeypatch.setattr(CycleAccumulator, "add", buggy)
    with pytest.raises(error, match="injected bug"):
        main(["analyze", str(dump), *DRIVE, "-o", str(tmp_path / "out")])
    assert len(calls) == 3
