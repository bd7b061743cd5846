"""The whole tool from Python (issue 27): every CLI command has its API function, with the command's checks."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

import shakerdeck as sd
from shakerdeck.cli import build_parser, main

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"

RENAMED = {
    "run": "RunFolder.run",
    "status": "RunFolder.status",
    "submit": "Sweep.submit",
    "plugin": "plugin_path",
    "demo": "generate",  # the demo is generate -> RunFolder.run -> RunFolder.analyze on a shortened spec
}
"""CLI commands whose API function has another name (``Class.member`` for a method or property)."""


def _commands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(sub.choices)


def _resolve(dotted: str) -> object:
    head, _, member = dotted.partition(".")
    assert head in sd.__all__, f"{head} is not a public name"
    obj = getattr(sd, head)
    return getattr(obj, member) if member else obj


def test_the_table_of_commands_is_read():
    commands = _commands()
    assert {"generate", "run", "analyze", "movie", "map", "lint"} <= set(commands)


@pytest.mark.parametrize("command", _commands())
def test_every_cli_command_has_its_api_function(command):
    target = _resolve(RENAMED.get(command, command))
    assert callable(target) or isinstance(target, property), f"shakerdeck {command}: no API function"


def test_the_renamed_commands_name_real_commands():
    assert set(RENAMED) <= set(_commands())


def test_plugin_path_is_the_clis(capsys):
    assert main(["plugin", "--path"]) == 0
    assert Path(capsys.readouterr().out.strip()) == sd.plugin_path()
    assert sd.plugin_path().is_file()


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda tmp: sd.restitution(1e4, 10.0, radius=1.0, radii=(1.0, 2.0)), "radius= or radii="),
        (lambda tmp: sd.restitution(1e4, 10.0, shape="cube"), "shape="),
        (lambda tmp: sd.restitution(float("nan"), 10.0), "gamma_n="),
        (lambda tmp: sd.validate(cases=[99]), "cases="),
        (lambda tmp: sd.validate(seed_start=0), "seed_start="),
        (lambda tmp: sd.movie(tmp, frame=0.1, every=2), "frame= writes one picture"),
        (
            lambda tmp: sd.map(TINY, {"amplitude": [2, 3], "frequency": [5]}, {"gamma_n": [1e4]}, tmp / "m"),
            "x: give one knob",
        ),
        (lambda tmp: sd.crosscheck(TINY, tmp / "c", seeds="many"), "seeds= is a count"),
    ],
)
def test_the_wrappers_check_their_arguments(tmp_path, call, needle):
    with pytest.raises(sd.UserError) as exc:
        call(tmp_path)
    assert needle in str(exc.value) and "\n" not in str(exc.value)
    assert not (tmp_path / "m").exists() and not (tmp_path / "c").exists()


def test_restitution_is_the_clis(capsys):
    args = ["restitution", "--gamma-n", "1000", "--velocity", "30", "--steps-per-contact", "200", "--json"]
    assert main(args) == 0
    cli = json.loads(capsys.readouterr().out)
    api = sd.restitution(1000.0, 30.0, steps_per_contact=200)
    assert json.loads(json.dumps(api)) == cli
    assert 0 < api["lammps"] < 1


def test_movie_and_still_of_a_run(tmp_path):
    run = sd.generate(TINY, tmp_path / "tiny")
    run.run(progress=False)
    gif = sd.movie(run, tmp_path / "m.gif", cycles=(0, None), progress=False)
    assert gif.path.read_bytes()[:3] == b"GIF" and gif.frames > 1
    png = sd.movie(run, tmp_path / "f.png", frame=0.1)
    assert png.path.read_bytes()[:4] == b"\x89PNG" and png.frames == 1


def test_map_report_only_of_a_missing_map_is_a_user_error(tmp_path):
    with pytest.raises(sd.UserError):
        sd.map(TINY, "amplitude=2,3", "gamma_n=1e4,1e3", tmp_path / "none", report_only=True)
