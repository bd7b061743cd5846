"""`shakerdeck lint --engine-check`: LAMMPS's own `-skiprun` parse, on the deck line that failed."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from helpers.lint_decks import GOOD_LAMMPS, GOOD_LIGGGHTS, line_of, make_deckdir, only, planted, write_deck

from shakerdeck.cli import main
from shakerdeck.deckcheck import Severity, engine_parse, lint, lint_deck


@pytest.fixture
def deckdir(tmp_path: Path) -> Path:
    return make_deckdir(tmp_path)


def test_correct_deck_passes_including_engine_check(deckdir: Path) -> None:
    path = write_deck(deckdir, GOOD_LAMMPS)
    assert lint_deck(path, env={}) == []
    assert engine_parse(path) == []
    assert main(["lint", str(path), "--engine-check"]) == 0


def test_engine_check_reports_lammps_error_line(deckdir: Path) -> None:
    problems, text = planted(deckdir, "gravity 981", "gravityy 981")
    assert problems == []  # statically fine
    p = only(engine_parse(deckdir / "in.lammps"), "engine")
    assert p.line == line_of(text, "gravityy") and p.severity is Severity.ERROR
    assert p.message.startswith("ERROR") and "gravityy" in p.message


def test_engine_finding_can_be_ignored_inline_or_by_name(deckdir: Path) -> None:
    _, text = planted(deckdir, "gravity 981", "gravityy 981")
    path = deckdir / "in.lammps"
    assert [p.rule for p in lint(path, engine_check=True, env={})] == ["engine"]
    assert lint(path, engine_check=True, env={}, ignore=["engine"]) == []
    write_deck(deckdir, text.replace("0 -1 0", "0 -1 0  # shakerdeck: ignore[engine]"))
    assert lint(path, engine_check=True, env={}) == []


def test_engine_check_leaves_outputs_alone(deckdir: Path) -> None:
    path = write_deck(deckdir, GOOD_LAMMPS)
    dump = deckdir / "dumps" / "dump.avg.txt"
    dump.write_text("precious\n")
    assert lint(path, engine_check=True, env={}) == []
    assert dump.read_text() == "precious\n"


def test_included_file_is_staged_for_the_engine_and_linted_in_place(deckdir: Path) -> None:
    (deckdir / "material.in").write_text(
        "# material\npair_style      gran/hertz/viscoelastic wall walls\npair_coeff      * * 1e8 0.0 1e-4 1e3 0.5\n"
    )
    problems, _ = planted(
        deckdir,
        "comm_modify     vel yes\npair_style      gran/hertz/viscoelastic wall walls\n"
        "pair_coeff      * * 1e8 0.0 1e-4 1e3 0.5\n",
        "include         material.in\n",
    )
    # LAMMPS -skiprun reads the included file (staged with the deck) without complaint: the ghost-velocity
    # check comes at `run` init, which -skiprun skips; the static rule finds it on the included line
    assert engine_parse(deckdir / "in.lammps") == []
    p = only(problems, "comm-vel")
    assert (p.file.name, p.line) == ("material.in", 2)


@pytest.mark.liggghts
def test_liggghts_engine_check(deckdir: Path) -> None:
    assert shutil.which("liggghts"), "the Debian liggghts binary is needed (make sysdeps)"
    assert engine_parse(write_deck(deckdir, GOOD_LIGGGHTS, "in.liggghts"), engine="liggghts") == []
