"""`lint --engine-check` never executes a deck's side effects: a deck that runs `shell` and `python`, writes through
absolute, `..`, variable-built and `$HOME` paths (also from an included and a jumped-to file) leaves no trace
anywhere, and the engine still parses the whole deck."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest
from helpers.fault_harness import cli
from helpers.lint_decks import GOOD_LAMMPS, GOOD_LIGGGHTS, line_of, make_deckdir, write_deck

from shakerdeck.deckcheck import Severity, lint

HOSTILE = '''\
shell touch {out}/shell_abs
shell touch shell_rel
shell mkdir made
print "x" file {out}/print_abs
print "x" append ../../up_print
print "x" file ../../../up3_print
variable f string {out}/var_path
print "x" file ${{f}}
variable h getenv HOME
print "x" file ${{h}}/env_path
variable c string shell
${{c}} touch {out}/built_cmd
if "1 > 0" then "shell touch {out}/if_shell"
log {out}/log_abs append
write_data {out}/data_abs
write_restart ../../up_restart
write_dump all custom {out}/wdump_abs id x y
dump evil all custom 10 {out}/dump_abs id x y
fix evilprint all print 1 "hi" file {out}/fixprint_abs
restart 10 {out}/restart_abs
info system out overwrite {out}/info_abs
info system out append ${{h}}/info_env
partition yes 1 shell touch {out}/partition_shell
include inc.in
python pyf here """
import os
open('{out}/python_abs', 'w').close()
"""
'''
INCLUDED = 'shell touch {out}/inc_shell\nprint "x" file {out}/inc_print\nlog ../../inc_log\n'
JUMPED = 'shell touch {out}/jump_shell\nprint "x" file {out}/jump_print\n'


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``root``, files with their size and mtime (a folder's mtime changes when the scratch
    folder comes and goes: its contents are compared instead)."""
    return {
        str(p.relative_to(root)): (0, 0)
        if p.is_dir() and not p.is_symlink()
        else (p.lstat().st_size, p.lstat().st_mtime_ns)
        for p in root.rglob("*")
    }


@pytest.fixture
def world(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, Path]:
    """A deck folder deep inside ``tmp_path``, the scratch folders' parent, ``$HOME`` and the targets' folder
    all under ``tmp_path`` (so that a ``..`` path of the deck or of the scratch copy lands there too)."""
    paths = {
        "root": tmp_path,
        "deck": tmp_path / "a" / "b" / "deck",
        "scratch": tmp_path / "tmp",
        "home": tmp_path / "home",
        "out": tmp_path / "outside",
    }
    for key in ("deck", "scratch", "home", "out"):
        paths[key].mkdir(parents=True)
    make_deckdir(paths["deck"])
    monkeypatch.setattr(tempfile, "tempdir", str(paths["scratch"]))
    monkeypatch.setenv("HOME", str(paths["home"]))
    monkeypatch.setenv("TMPDIR", str(paths["scratch"]))
    return paths


def hostile_lammps(world: dict[str, Path], tail: str = "") -> tuple[Path, str]:
    out = world["out"]
    (world["deck"] / "inc.in").write_text(INCLUDED.format(out=out))
    (world["deck"] / "other.in").write_text(JUMPED.format(out=out))
    text = (
        GOOD_LAMMPS.replace(
            "group           walls type 2\n", "group           walls type 2\n" + HOSTILE.format(out=out), 1
        )
        + tail
        + "jump other.in\n"
    )
    return write_deck(world["deck"], text), text


def test_hostile_deck_leaves_no_trace_and_still_parses(world: dict[str, Path]) -> None:
    deck, text = hostile_lammps(world)
    before = snapshot(world["root"])
    findings = lint(deck, engine="lammps", engine_check=True, env={})
    assert snapshot(world["root"]) == before  # no target, nothing in the deck's folder, no scratch left
    assert list(world["out"].iterdir()) == [] and list(world["scratch"].iterdir()) == []
    engine = [f for f in findings if f.rule == "engine"]
    assert not [f for f in engine if f.severity is not Severity.INFO], [str(f) for f in engine]
    noted = {(f.file.name, f.line) for f in engine}
    for needle in (
        "shell touch",
        "shell mkdir",
        "print_abs",
        "up_print",
        "up3_print",
        "${f}",
        "${h}",
        "${c}",
        "if_shell",
        "log_abs",
        "data_abs",
        "up_restart",
        "wdump_abs",
        "dump_abs",
        "fixprint_abs",
        "restart_abs",
        "info_abs",
        "info_env",
        "partition_shell",
        "python pyf",
    ):
        assert ("in.lammps", line_of(text, needle)) in noted, needle
    assert {("inc.in", 1), ("inc.in", 2), ("inc.in", 3), ("other.in", 1), ("other.in", 2)} <= noted
    side = {f.line for f in findings if f.rule == "side-effects"}
    assert line_of(text, "shell touch") in side and line_of(text, "python pyf") in side


def test_the_engine_reads_the_whole_neutralised_deck(world: dict[str, Path]) -> None:
    deck, text = hostile_lammps(world, tail="fix broken grains nve/spherex\n")
    findings = lint(deck, engine="lammps", engine_check=True, env={})
    errors = [f for f in findings if f.rule == "engine" and f.severity is Severity.ERROR]
    assert [(f.file.name, f.line) for f in errors] == [("in.lammps", line_of(text, "nve/spherex"))]
    assert list(world["out"].iterdir()) == []


def test_a_foreign_plugin_is_not_loaded(world: dict[str, Path]) -> None:
    foreign = world["root"] / "lib" / "otherplugin.so"
    foreign.parent.mkdir()
    foreign.write_bytes(b"not a library")
    text = GOOD_LAMMPS.replace("units           cgs\n", f"plugin load {foreign}\nunits           cgs\n", 1)
    deck = write_deck(world["deck"], text)
    findings = lint(deck, engine="lammps", engine_check=True, env={})
    engine = [f for f in findings if f.rule == "engine"]
    assert [(f.line, f.severity) for f in engine] == [(line_of(text, "otherplugin"), Severity.INFO)], engine
    assert "plugin load" in engine[0].message


@pytest.mark.liggghts
def test_liggghts_hostile_deck_leaves_no_trace(world: dict[str, Path]) -> None:
    assert shutil.which("liggghts"), "the Debian liggghts binary is needed (make sysdeps)"
    out = world["out"]
    evil = (
        f"shell touch {out}/l_shell\nlog {out}/l_log\nwrite_restart {out}/l_restart\n"
        f"dump evil all custom 10 {out}/l_dump id x y z\nwrite_restart ../../l_up\n"
    )
    text = GOOD_LIGGGHTS.replace("group           walls type 2\n", "group           walls type 2\n" + evil, 1)
    deck = write_deck(world["deck"], text, "in.liggghts")
    before = snapshot(world["root"])
    findings = lint(deck, engine="liggghts", engine_check=True, env={})
    assert snapshot(world["root"]) == before
    engine = [f for f in findings if f.rule == "engine"]
    assert not [f for f in engine if f.severity is not Severity.INFO], [str(f) for f in engine]
    assert {f.line for f in engine} == {line_of(text, w) for w in ("l_shell", "l_log", "l_restart", "l_dump", "l_up")}


def test_help_says_what_the_engine_check_runs() -> None:
    r = cli("lint", "--help")
    text = " ".join(r.stdout.split())
    for needle in ("-skiprun", "run 0", "shell", "python", "scratch"):
        assert needle in text, needle


def test_odd_paths_give_findings_not_tracebacks(world: dict[str, Path]) -> None:
    deck_dir = world["deck"]
    (deck_dir / "loop").symlink_to("loop")
    long = "n" * 300
    text = (
        'units lj\nprint "x" file ~nosuchuser/y\nplugin load ~nosuchuser/p.so\n'
        'print "x" file /tmp/' + long + "\njump ~nosuchuser/j\ninclude ~nosuchuser/x\nread_data loop/x\n"
        'print "x" file ' + long + "/z\n"
    )  # every line is staged, whatever the engine reaches
    deck = write_deck(deck_dir, text, "in.odd")
    before = snapshot(world["root"])
    findings = lint(deck, engine="lammps", engine_check=True, env={})
    assert snapshot(world["root"]) == before
    [error] = [f for f in findings if f.rule == "engine" and f.severity is Severity.ERROR]
    # the engine stops at the first file it cannot open, named as the deck names it (not the scratch copy's name)
    assert (error.line, f"/tmp/{long}" in error.message) == (line_of(text, "/tmp/n"), True), str(error)
