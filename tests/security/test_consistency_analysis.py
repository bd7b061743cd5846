"""The analysis' input checks of issue 24: a NaN or huge coordinate, a repeated step with other data, the same
folder given twice, a cell too fine for the grid, the hint for a dump that does not fit its run folder, a missing
dump explained by the run's state (or named compressed), a device given as a dump."""

from __future__ import annotations

import gzip
import json
import os
import shutil
import socket
from pathlib import Path

import pytest
from helpers.manifests import manifest_view

from shakerdeck.cli import main
from shakerdeck.deck.render import generate
from shakerdeck.rundir.status import run_lock
from shakerdeck.specification.schema import load_spec, with_overrides

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
DUMP = "dumps/dump.avg.txt"


def _text_spec():
    """The tiny spec with the text averaging dump: these cases read and splice its frames as text."""
    return with_overrides(load_spec(TINY), {"dump_format": "text"})


@pytest.fixture(scope="module")
def finished(finished_text: Path) -> Path:
    """The text-dump variant of the shared finished run (see ``_text_spec``)."""
    return finished_text


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(".run.lock", "analysis"))
    return dst


def _frames(dump: Path) -> list[list[str]]:
    lines = dump.read_text().splitlines(keepends=True)
    n = int(lines[3]) + 9
    return [lines[i : i + n] for i in range(0, len(lines), n)]


def _write(dump: Path, frames: list[list[str]]) -> None:
    dump.write_text("".join("".join(f) for f in frames))


def _set_x(frame: list[str], row: int, value: str) -> None:
    """Atom line ``row`` of ``frame``: its x column (third) set to ``value``."""
    cols = frame[9 + row].split()
    cols[2] = value
    frame[9 + row] = " ".join(cols) + "\n"


def _drive_flags(rundir: Path) -> list[str]:
    m = manifest_view(rundir)
    return [
        "--frequency",
        str(m["drive"]["frequency"]),
        "--amplitude",
        str(m["drive"]["amplitude"]),
        "--width",
        str(m["container"]["width"]),
        "--timestep",
        repr(m["timestep"]),
        "--shake-start-step",
        str(m["phases"]["shake_start_step"]),
    ]


@pytest.mark.parametrize("value", ["nan", "1e300", "-inf"])
def test_a_corrupt_coordinate_is_an_error_naming_step_and_grain(
    value: str, finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    frames = _frames(rundir / DUMP)
    _set_x(frames[2], 4, value)
    _write(rundir / DUMP, frames)
    assert main(["analyze", str(rundir), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    step = frames[2][1].strip()
    grain = frames[2][9 + 4].split()[0]
    assert len(err) == 1 and f"step {step}: grain id {grain}" in err[0] and "corrupt" in err[0], err
    assert not (rundir / "analysis" / "pattern.json").exists()


def test_a_repeated_step_with_other_data_is_warned_about(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    frames = _frames(rundir / DUMP)
    twin = list(frames[2])
    _set_x(twin, 0, "10.5")
    _write(rundir / DUMP, [*frames[:3], twin, *frames[3:]])
    assert main(["analyze", str(rundir), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "1 repeated step(s) (first " + frames[2][1].strip() + ")" in err and "other positions" in err
    _write(rundir / DUMP, [*frames[:3], frames[2], *frames[3:]])  # a true repeat (a resumed run's): silent
    assert main(["analyze", str(rundir), "--no-progress"]) == 0
    assert "repeated" not in capsys.readouterr().err


def test_the_same_run_folder_twice_is_no_sweep(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rundir = _copy(finished, tmp_path / "run")
    assert main(["analyze", str(rundir), str(rundir) + "/", "-o", str(tmp_path / "sw"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is given twice" in err[0], err
    assert not (tmp_path / "sw").exists()


def test_a_cell_too_fine_for_the_grid_names_cell(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(
            [
                "analyze",
                str(finished / DUMP),
                *_drive_flags(finished),
                "--cell",
                "0.001",
                "-o",
                str(tmp_path / "out"),
                "--no-progress",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--cell 0.001" in err[0] and "--width" not in err[0], err


def test_a_dump_that_does_not_fit_its_run_folder_gets_no_flag_hint(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run folder has no --width to pass: the hint names the manifest and the dump's columns instead."""
    rundir = _copy(finished, tmp_path / "run")
    frames = _frames(rundir / DUMP)
    for frame in frames:
        for row in range(len(frame) - 9):
            _set_x(frame, row, str(float(frame[9 + row].split()[2]) + 1000.0))
    _write(rundir / DUMP, frames)
    assert main(["analyze", str(rundir), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "most grains lie outside" in err[0], err
    assert "--width" not in err[0] and "manifest.json" in err[0] and "x and y columns" in err[0]


@pytest.mark.parametrize(
    ("state", "words"),
    [
        ("running", ["its run is still going", "wait for it", "shakerdeck status"]),
        ("cancelled", ["interrupted before it wrote dump.avg.txt", "--resume"]),
        ("failed", ["failed before it wrote", "--force"]),
        ("generated", ["no dump file dump.avg.txt yet", "shakerdeck run"]),
    ],
)
def test_a_missing_dump_is_explained_by_the_runs_state(
    state: str, words: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """(``running``: this process holds the run lock and is the pid and host the status names.)"""
    rundir = generate(_text_spec(), tmp_path / "run")
    if state == "running":
        with run_lock(rundir):
            (rundir / "status.json").write_text(
                json.dumps({"state": state, "host": socket.gethostname(), "pid": os.getpid()})
            )
            assert main(["analyze", str(rundir), "--no-progress"]) == 2
    else:
        if state != "generated":
            (rundir / "status.json").write_text(json.dumps({"state": state}))
        assert main(["analyze", str(rundir), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for word in words:
        assert word in err[0], (word, err[0])


def test_a_compressed_dump_is_named(finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rundir = _copy(finished, tmp_path / "run")
    (rundir / (DUMP + ".gz")).write_bytes(gzip.compress((rundir / DUMP).read_bytes()))
    (rundir / DUMP).unlink()
    assert main(["analyze", str(rundir), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is compressed (dump.avg.txt.gz)" in err[0] and "gunzip" in err[0], err
    assert "is gone" not in err[0] and "--force" not in err[0]


def test_a_device_is_no_dump_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(["analyze", "/dev/zero", "--frequency", "10", "--amplitude", "4", "--width", "20", "--timestep", "1e-5"])
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a regular file or folder" in err[0], err


def test_a_grid_too_large_for_the_solver_names_cell(monkeypatch: pytest.MonkeyPatch) -> None:
    """SuperLU out of memory (``--cell 0.006`` on a 20 cm box: 3333 columns) is one line naming --cell, not a
    traceback (the allocation failure is simulated on a small grid: the real one needs gigabytes)."""
    import scipy.sparse.linalg as spla

    from shakerdeck.analysis.patterns import PoissonSolver
    from shakerdeck.errors import UserError

    def fail(*_: object, **__: object) -> None:
        raise RuntimeError("SUPERLU_MALLOC fails for buf in intCalloc()")

    monkeypatch.setattr(spla, "splu", fail)
    with pytest.raises(UserError, match=r"grid of 30 x 20 cells of 0\.006 cm .*SUPERLU_MALLOC.* raise --cell"):
        PoissonSolver(30, 20, 0.006)
