"""`shakerdeck lint` flags what a deck does besides simulating (rule `side-effects`), and `lint /dev/zero` says
what it is."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.fault_harness import TINY, cli

from shakerdeck.deck.render import generate
from shakerdeck.deckcheck import lint
from shakerdeck.deckcheck.rules import RULES
from shakerdeck.specification.schema import load_spec

DOCS = Path(__file__).resolve().parents[2] / "docs" / "LINT_RULES.md"

#: deck line -> whether the rule must flag it
CASES = {
    "shell touch PWNED": True,
    'python f here """print(1)"""': True,
    "fix pyfix all python/invoke 10 end_of_step f": True,
    "variable pv python f": True,
    "pair_style python 2.5": True,
    'if "1 > 0" then "shell touch PWNED"': True,
    'run 10 every 5 "shell touch PWNED"': True,
    "${c} touch PWNED": True,  # c is defined as `shell` below
    'print "x" file /tmp/elsewhere.txt': True,
    'print "x" append ../up.txt': True,
    "log ~/log.txt": True,
    "dump d all custom 10 ../../dump.txt id x y z": True,
    "write_data /tmp/elsewhere.data": True,
    "restart 100 /tmp/r1 /tmp/r2": True,
    'fix fp all print 10 "hi" file /tmp/fp.txt': True,
    "fix av all ave/time 1 1 1 c_x file ../av.txt": True,
    "info system out overwrite /tmp/info.txt": True,
    "balance 1.0 x uniform out ../balance.txt": True,
    "partition yes 1 shell touch PWNED": True,
    'print "x" file inside.txt': False,
    "dump d all custom 10 dumps/dump.txt id x y z": False,
    "write_restart restart/r.1": False,
    "read_data /abs/initial.data": False,  # a read is no side effect
    'print "step done"': False,
    'if "1 > 0" then "print hi"': False,
}


def deck_with(tmp_path: Path, line: str) -> Path:
    deck = tmp_path / "in.deck"
    deck.write_text(f"units lj\nvariable c string shell\n{line}\n")
    return deck


@pytest.mark.parametrize("line", CASES)
def test_side_effects_rule(tmp_path: Path, line: str) -> None:
    found = [f for f in lint(deck_with(tmp_path, line), engine="lammps") if f.rule == "side-effects"]
    assert [f.line for f in found] == ([3] if CASES[line] else []), found
    assert all(str(f.severity) == "warning" for f in found)


def test_foreign_plugin_is_flagged_a_missing_one_left_to_the_plugin_rule(tmp_path: Path) -> None:
    (tmp_path / "evilplugin.so").write_bytes(b"\x7fELF")
    for name, flagged in (("evilplugin.so", True), ("missingplugin.so", False)):
        found = [f.rule for f in lint(deck_with(tmp_path, f"plugin load {name}"), engine="lammps")]
        assert ("side-effects" in found) is flagged, (name, found)


def test_the_rule_is_in_the_table_with_a_why_and_in_the_docs() -> None:
    rule = RULES["side-effects"]
    assert rule.why and rule.check is not None
    assert "### `side-effects`" in DOCS.read_text()


def test_our_generated_deck_has_no_side_effects(tmp_path: Path) -> None:
    run = generate(load_spec(TINY), tmp_path / "run")
    assert [f for f in lint(run) if f.rule == "side-effects"] == []


def test_cli_lint_of_a_shell_deck_is_no_longer_clean(tmp_path: Path) -> None:
    deck = deck_with(tmp_path, "shell touch PWNED")
    r = cli("lint", str(deck), "--strict")
    assert r.returncode == 1
    assert "no problems found" not in r.stdout and "[side-effects]" in r.stdout


@pytest.mark.parametrize("target", ["/dev/zero", "/dev/null"])
def test_lint_of_a_device_says_what_it_is(target: str) -> None:
    r = cli("lint", target)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a regular file" in lines[0] and "does not exist" not in lines[0], r.stderr


def test_a_finding_is_one_line_whatever_the_deck_holds(tmp_path: Path) -> None:
    folder = tmp_path / "a\x1b[2Jb"
    folder.mkdir()
    deck = folder / "in.deck"
    deck.write_text("units lj\nshell touch \x1b]0;title\x07 PWNED\n")
    r = cli("lint", str(deck))
    assert "\x1b" not in r.stdout and "\x07" not in r.stdout
    assert len([ln for ln in r.stdout.splitlines() if "[side-effects]" in ln]) == 1
