"""Strings a user controls never become deck commands: the spec file's name in the header (generate, sweep, every
engine and model), the plugin path as a command argument, and the one function both go through."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from helpers.fault_harness import TINY, cli

from shakerdeck.campaigns.campaign import create_sweep
from shakerdeck.deck.parse import read_commands
from shakerdeck.deck.render import generate
from shakerdeck.deck.strings import CONTROL, deck_text, deck_word
from shakerdeck.deckcheck import lint
from shakerdeck.errors import UserError
from shakerdeck.plugins import plugin_path
from shakerdeck.specification.schema import load_spec

INJECTED = "y\nshell touch PWNED\n#.toml"
#: names with a newline, a carriage return, an escape, a vertical tab and a Unicode line separator
HOSTILE_NAMES = [
    INJECTED,
    "y\rshell touch PWNED\r#.toml",
    "y\x1b[2Jz\x0bshell touch PWNED.toml",
    "y\u2028shell touch PWNED.toml",
]


def hostile_spec(folder: Path, name: str = INJECTED) -> Path:
    """A copy of ``examples/tiny.toml`` under the hostile ``name``."""
    folder.mkdir(parents=True, exist_ok=True)
    spec = folder / name
    shutil.copyfile(TINY, spec)
    return spec


def assert_clean_deck(deck: Path, spec: Path) -> None:
    """No command but the template's, no control character on any line, the header naming the file readably."""
    text = deck.read_text()
    lines = text.split("\n")
    assert not any(CONTROL.search(ln) for ln in lines), "a control character reached the deck"
    names = {c.name for c in read_commands(deck) if c.words}
    assert "shell" not in names
    header = [ln for ln in lines if ln.startswith("# spec: ")]
    assert len(header) == 1
    assert header[0].startswith(f"# spec: {deck_text(spec)}")  # a sweep's point adds " (overridden)"
    assert "PWNED" in header[0]  # still named, readably


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=["newline", "cr", "escape", "u2028"])
def test_spec_name_with_control_characters_stays_in_the_header(tmp_path: Path, name: str) -> None:
    spec = hostile_spec(tmp_path / "specs", name)
    run = generate(load_spec(spec), tmp_path / "run")
    assert_clean_deck(run / "in.lammps", spec)
    assert [f for f in lint(run) if f.rule == "side-effects"] == []


@pytest.mark.parametrize("engine,model,deck", [("lammps", "stock", "in.lammps"), ("liggghts", "stock", "in.liggghts")])
def test_injected_name_in_the_stock_and_liggghts_decks(tmp_path: Path, engine: str, model: str, deck: str) -> None:
    spec = hostile_spec(tmp_path / "specs")
    run = generate(load_spec(spec), tmp_path / "run", engine=engine, model=model)
    assert_clean_deck(run / deck, spec)


def test_generate_then_run_executes_nothing_of_the_name(tmp_path: Path) -> None:
    spec = hostile_spec(tmp_path / "specs")
    r = cli("generate", str(spec), "-o", str(tmp_path / "run"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = cli("run", str(tmp_path / "run"), "--no-progress", cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    assert list(tmp_path.rglob("PWNED")) == []


def test_every_point_of_a_sweep_of_the_injected_spec_is_clean(tmp_path: Path) -> None:
    spec = hostile_spec(tmp_path / "specs")
    sweep = create_sweep(load_spec(spec), {"gamma_n": [1e3, 1e4]}, tmp_path / "sw", spec_path=spec, progress=False)
    assert len(sweep.points) == 2
    for point in sweep.points:
        assert_clean_deck(sweep.rundir(point) / "in.lammps", spec)


def test_plugin_path_with_a_newline_is_refused_naming_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    evil = tmp_path / "lib\nshell touch PWNED\n" / "gran_hertz_viscoelasticplugin.so"
    evil.parent.mkdir()
    shutil.copyfile(plugin_path(), evil)
    monkeypatch.setenv("SHAKERDECK_PLUGIN", str(evil))
    with pytest.raises(UserError) as err:
        generate(load_spec(TINY), tmp_path / "run")
    assert "the plugin file" in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "run").exists()


def test_plugin_path_with_spaces_and_dollars_is_one_word(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    odd = tmp_path / "my plugins $HOME #1" / "gran_hertz_viscoelasticplugin.so"
    odd.parent.mkdir()
    shutil.copyfile(plugin_path(), odd)
    monkeypatch.setenv("SHAKERDECK_PLUGIN", str(odd))
    run = generate(load_spec(TINY), tmp_path / "run")
    [load] = [c for c in read_commands(run / "in.lammps") if c.name == "plugin"]
    assert load.words == ("plugin", "load", str(odd))
    r = cli("lint", str(run), "--engine-check", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


def test_deck_text_and_deck_word() -> None:
    assert deck_text("a\nb\rc\td\x1be\\f") == "a\\nb\\rc\\td\\x1be\\\\f"
    assert deck_text("plain name.toml") == "plain name.toml"
    assert deck_word("/a/b.so", "x") == "/a/b.so"
    assert deck_word("/a b/c.so", "x") == '"/a b/c.so"'
    assert deck_word('/a "b"/c', "x") == "'/a \"b\"/c'"
    with pytest.raises(UserError, match="the field"):
        deck_word("a\nb", "the field")


def test_an_error_naming_a_hostile_file_stays_one_line(tmp_path: Path) -> None:
    spec = tmp_path / "bad\nshakerdeck: error: forged line.toml"
    spec.write_text("[system\n")
    r = cli("generate", str(spec), "-o", str(tmp_path / "run"), cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "not valid TOML" in lines[0] and "bad\\nshakerdeck" in lines[0], r.stderr
    assert str(UserError("a\rb\x1bc")) == "a\\rb\\x1bc"
