"""``[run] dump_format``: the averaging dump a generated deck writes (binary by default, text on request and for
LIGGGHTS), named alike in the deck and the manifest."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shakerdeck.deck.parse import read_commands
from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec, spec_from_dict, with_overrides

TINY = examples_dir() / "tiny.toml"


def _avg(rundir: Path, deck: str = "in.lammps") -> tuple[list[str], list[str]]:
    cmds = read_commands(rundir / deck)
    dump = next(c for c in cmds if c.name == "dump" and c.words[1] == "avg")
    modify = next(c for c in cmds if c.name == "dump_modify" and c.words[1] == "avg")
    return list(dump.words), list(modify.words)


@pytest.mark.parametrize(
    ("fmt", "file", "modify"),
    [
        (None, "dumps/dump.avg.bin", ["dump_modify", "avg", "sort", "id"]),
        ("binary", "dumps/dump.avg.bin", ["dump_modify", "avg", "sort", "id"]),
        ("text", "dumps/dump.avg.txt", ["dump_modify", "avg", "sort", "id", "format", "float", "%.10g"]),
    ],
)
def test_the_deck_and_the_manifest_name_the_formats_file(
    tmp_path: Path, fmt: str | None, file: str, modify: list[str]
) -> None:
    spec = load_spec(TINY) if fmt is None else with_overrides(load_spec(TINY), {"dump_format": fmt})
    assert spec.run.dump_format == (fmt or "binary")
    rundir = generate(spec, tmp_path / "run")
    m = json.loads((rundir / "manifest.json").read_text())
    dump, mod = _avg(rundir)
    assert dump[5] == m["dump"]["file"] == file and dump[6:] == m["dump"]["columns"]
    assert mod == modify
    assert m["spec"]["run"]["dump_format"] == (fmt or "binary")
    header = (rundir / "in.lammps").read_text().split("plugin load")[0]
    assert ("binary dump custom" in header) == file.endswith(".bin")


def test_liggghts_decks_write_text_whatever_the_spec_says(tmp_path: Path) -> None:
    rundir = generate(load_spec(TINY), tmp_path / "run", engine="liggghts")
    m = json.loads((rundir / "manifest.json").read_text())
    dump, _ = _avg(rundir, "in.liggghts")
    assert dump[5] == m["dump"]["file"] == "dumps/dump.avg.txt"


def test_a_bad_dump_format_is_one_line_naming_the_field() -> None:
    with pytest.raises(UserError) as exc:
        spec_from_dict({"run": {"dump_format": "hdf5"}})
    msg = str(exc.value)
    assert "\n" not in msg and "dump_format" in msg and "binary" in msg and "text" in msg
