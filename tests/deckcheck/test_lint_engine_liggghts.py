"""`shakerdeck lint --engine-check` on LIGGGHTS decks (issue 27): LIGGGHTS's own ERROR line, relative paths that
leave the deck's folder, `processors` grids, styles the build lacks, decks that are not UTF-8."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers.lint_decks import GOOD_LAMMPS, GOOD_LIGGGHTS, line_of, make_deckdir, write_data, write_deck

from shakerdeck.deckcheck import Finding, Severity, engine_parse, lint_deck
from shakerdeck.deckcheck.engine_check import staging_copy

pytestmark = pytest.mark.liggghts

HEAD = GOOD_LIGGGHTS.split("pair_style")[0]  # box, material: everything before the contact model
TAIL = "pair_style      gran model hertz tangential history\npair_coeff      * *\n"


@pytest.fixture(autouse=True)
def _liggghts() -> None:
    assert shutil.which("liggghts"), "the Debian liggghts binary is needed (make sysdeps)"


@pytest.fixture
def deckdir(tmp_path: Path) -> Path:
    return make_deckdir(tmp_path)


def engine(findings: list[Finding], severity: Severity | None = None) -> list[Finding]:
    """The ``engine`` findings (of ``severity``)."""
    return [f for f in findings if f.rule == "engine" and (severity is None or f.severity is severity)]


def check(folder: Path, text: str, name: str = "in.liggghts") -> tuple[list[Finding], str]:
    path = write_deck(folder, text, name)
    return engine_parse(path, engine="liggghts"), text


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(root)): (0, 0) if p.is_dir() else (p.stat().st_size, p.stat().st_mtime_ns)
        for p in root.rglob("*")
    }


def test_an_error_on_one_rank_keeps_liggghts_own_message(deckdir: Path) -> None:
    # `read_data` of a missing file stops through MPI_Abort: with buffered output the ERROR line was lost and
    # the finding read "liggghts failed: -----" (Open MPI's banner)
    text = HEAD.replace("read_data       box.data", "read_data       missing.data")
    found, _ = check(deckdir, text)
    (f,) = engine(found, Severity.ERROR)
    assert f.line == line_of(text, "missing.data")
    assert f.message.startswith("ERROR") and "Cannot open file missing.data" in f.message


def test_relative_paths_out_of_the_deck_folder_work_and_write_nothing_there(tmp_path: Path) -> None:
    # a CFDEM-style case: the DEM deck logs to ../DEM, reads its data from ../CFD, writes a file it reads back
    case = tmp_path / "case"
    dem, cfd = case / "DEM", case / "CFD"
    (dem / "post" / "sub").mkdir(parents=True)
    (cfd / "restart").mkdir(parents=True)
    write_data(cfd / "box.data")
    text = (
        "log             ../DEM/log.liggghts\n"
        + HEAD.replace("box.data", "../CFD/box.data")
        + TAIL
        + 'print           "variable q equal 2" file ../CFD/restart/set.in\n'
        + "include         ../CFD/restart/set.in\nvariable        r equal ${q}+1\n"
        + "dump            d all custom 1 post/sub/d*.txt id x y z\n"
        + "run             10\n"
    )
    path = write_deck(dem, text, "in.liggghts_init")
    before = snapshot(case)
    found = engine_parse(path, engine="liggghts")
    assert snapshot(case) == before
    assert engine(found, Severity.ERROR) == [], [str(f) for f in found]
    noted = {f.line for f in engine(found, Severity.INFO)}
    assert {line_of(text, "../DEM/log"), line_of(text, "../CFD/box"), line_of(text, "print")} <= noted


def test_the_scratch_copy_sits_as_deep_as_the_paths_climb(tmp_path: Path) -> None:
    deck = tmp_path / "a" / "b" / "in.deck"
    deck.parent.mkdir(parents=True)
    (tmp_path / "x.data").write_text("data\n")
    deck.write_text("read_data ../../x.data\nlog ../../../../../../../../../../../../../../../../log.x\n")
    staged, notes, _, names = staging_copy(deck, tmp_path / "scratch")
    mirror = tmp_path / "scratch" / tmp_path.name  # the deck folder and the two folders above it
    assert staged == mirror / "a" / "b" / "in.deck"
    assert (mirror / "x.data").read_text() == "data\n"
    lines = staged.read_text().splitlines()
    assert lines[0] == "read_data ../../x.data"  # kept as written
    assert lines[1].startswith("log _outside/") and list(names.values()) == ["../" * 16 + "log.x"]
    assert len(notes) == 2


@pytest.mark.parametrize(("deck", "engine_name"), [(GOOD_LIGGGHTS, "liggghts"), (GOOD_LAMMPS, "lammps")])
def test_a_processors_grid_is_checked_on_one_rank_and_said_so(deckdir: Path, deck: str, engine_name: str) -> None:
    text = deck.replace("boundary        f f p\n", "boundary        f f p\nprocessors      2 1 1\n", 1)
    path = write_deck(deckdir, text, f"in.{engine_name}")
    found = engine_parse(path, engine=engine_name)
    assert [(f.line, f.severity) for f in engine(found)] == [(line_of(text, "processors"), Severity.INFO)]
    assert "one rank" in found[0].message and "* * *" in found[0].message


@pytest.mark.parametrize(
    ("line", "meant"),
    [
        ("fix             w all wall/gran model hertz tangential history primitive type 1 zcone 0", None),
        (
            "fix             w all wall/gran model hertz tangential history primitive type 1 zplanex 0",
            "primitive wall zplane",
        ),
        (TAIL.replace("history", "history rolling_friction viscous9"), None),
        (TAIL.replace("history", "history rolling_friction cdt2"), "rolling model cdt"),
        (TAIL.replace("hertz", "hertz/lubricated"), None),
        (TAIL.replace("hertz", "hertzz"), "normal model hertz"),
        ("fix             x all nve/spherex", "fix style nve/sphere"),
        ("compute         c all stress/cauchy", None),
    ],
    ids=[
        "primitive-zcone",
        "primitive-typo",
        "rolling-model",
        "rolling-typo",
        "normal-model",
        "normal-typo",
        "fix-typo",
        "compute-style",
    ],
)
def test_a_style_the_build_lacks_is_a_build_limitation_and_a_typo_an_error(
    deckdir: Path, line: str, meant: str | None
) -> None:
    text = HEAD + TAIL + line + "\n"
    found, _ = check(deckdir, text)
    (f,) = engine(found)
    assert f.line == text.splitlines().index(line.splitlines()[0]) + 1
    if meant is None:
        assert f.severity is Severity.INFO and "limitation of the installed liggghts build" in f.message
    else:
        assert f.severity is Severity.ERROR and "limitation" not in f.message
        assert f"(did you mean {meant}?)" in f.message


def test_an_atom_style_the_build_lacks_is_a_build_limitation(deckdir: Path) -> None:
    found, text = check(deckdir, HEAD.replace("atom_style      granular", "atom_style      superquadric"))
    (f,) = engine(found)
    assert f.severity is Severity.INFO and f.line == line_of(text, "atom_style")
    assert "atom style superquadric" in f.message


def test_a_deck_not_in_utf8_is_read_as_latin1_without_a_traceback(deckdir: Path) -> None:
    raw = (HEAD + TAIL).encode().replace(b"# a correct", b"# caf\xe9: a correct")
    deck = deckdir / "in.liggghts"
    deck.write_bytes(raw)
    staged, notes, _, _ = staging_copy(deck, deckdir / "scratch")
    assert b"caf\xe9" in staged.read_bytes() and notes == []  # the engine gets the deck's own bytes
    (f,) = lint_deck(deck, engine="liggghts", env={}, select=["encoding"])
    assert (f.line, f.severity) == (1, Severity.INFO) and "Latin-1" in f.message
    # an ASCII locale (no UTF-8 mode): the CLI still reports, one line per finding, no traceback
    env = {**os.environ, "LC_ALL": "C", "LANG": "C", "PYTHONUTF8": "0"}
    proc = subprocess.run(
        [sys.executable, "-m", "shakerdeck", "lint", "--engine-check", "--select", "engine,encoding", str(deck)],
        capture_output=True,
        text=True,
        errors="replace",
        env=env,
        timeout=120,
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stdout.splitlines()[0].startswith(f"{deck}:1: info: the file is not UTF-8")
    assert "[encoding]" in proc.stdout and "error" not in proc.stdout


def test_an_engine_that_stops_without_a_message_is_reported_on_its_last_command(
    deckdir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a liggghts that echoes two commands and dies with only an MPI launcher's banner on stderr: the finding
    # names the last echoed command's line, never the banner
    fake = tmp_path / "bin" / "liggghts"
    fake.parent.mkdir()
    fake.write_text(
        "#!/bin/sh\necho 'units           cgs'\necho 'dimension       2'\n"
        "echo '--------------------------------------------------' >&2\nexit 134\n"
    )
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    found, text = check(deckdir, HEAD)
    (f,) = engine(found, Severity.ERROR)
    assert f.line == line_of(text, "dimension") and "exit status 134" in f.message
    assert "without an error message" in f.message and "---" not in f.message
