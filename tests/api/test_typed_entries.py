"""The campaigns take typed entries (issue 25): the API passes a ``Spec`` and Python values straight to the same
entry points the CLI's commands feed with what they parsed, so a campaign made from Python writes the folder the
CLI writes, and no Python path turns values into CLI text for the core to parse again.

The study, map and cross-check are compared with their points generated but not run (``submit`` is replaced by a
stand-in that runs nothing), so the records, tables and run folders of both paths are compared in seconds; the
identity tests (``tests/identity``) run them.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from helpers.batch_helpers import TINY
from helpers.identity import folder_snapshot

import shakerdeck as sd
from shakerdeck.cli import main
from shakerdeck.specification.schema import load_spec

# the parsers of the command line's option texts: a Python caller's values never go through them
CLI_PARSERS = [
    ("shakerdeck.campaigns.plan", "parse_param"),
    ("shakerdeck.campaigns.plan", "parse_params"),
    ("shakerdeck.studies.knobs", "parse_knob"),
    ("shakerdeck.comparison.plan", "parse_seeds"),
    ("shakerdeck.comparison.variants", "parse_variant"),
    ("shakerdeck.regime.axes", "parse_axis"),
]


@pytest.fixture
def no_cli_parsing(monkeypatch):
    """Every parser of option texts raises, wherever a module holds it: a call that reaches one fails the test."""
    import importlib
    import sys

    def refuse(*args, **kwargs):
        raise AssertionError(f"a Python call went through a parser of CLI text: {args!r}")

    for module in (
        "shakerdeck.api",
        "shakerdeck.commands.map",
        "shakerdeck.regime.runner",
        "shakerdeck.comparison.runner",
        "shakerdeck.studies.runner",
        *(m for m, _ in CLI_PARSERS),
    ):
        importlib.import_module(module)
    parsers = {id(getattr(sys.modules[m], n)) for m, n in CLI_PARSERS}
    for name, module in list(sys.modules.items()):
        if name.startswith("shakerdeck"):
            for attr, value in list(vars(module).items()):
                if id(value) in parsers:
                    monkeypatch.setattr(module, attr, refuse)


@pytest.fixture
def no_runs(monkeypatch):
    """``submit`` runs nothing: the points stay generated (pending)."""

    def submit(sweep, **kwargs):
        return SimpleNamespace(notes=(), ran=False, failed=0)

    import importlib

    for module in ("shakerdeck.studies.runner", "shakerdeck.regime.runner"):  # sd.study is a function: no dotted name
        monkeypatch.setattr(importlib.import_module(module), "submit", submit)


def _same_folders(a: Path, b: Path) -> None:
    """Every text file of two campaign folders (under different roots) alike, volatile fields aside."""
    left, right = folder_snapshot(a, a.parent), folder_snapshot(b, b.parent)
    assert sorted(left) == sorted(right)
    for path, content in left.items():
        assert right[path] == content, path


def test_a_sweep_from_python_parses_no_cli_text(tmp_path, no_cli_parsing):
    sw = sd.sweep(TINY, {"gamma_n": [1000.0, 10000.0], "seed": [1, 2]}, tmp_path / "sw", progress=False)
    assert [p.params for p in sw.points][1] == {"gamma_n": 1000.0, "seed": 2}
    same = sd.sweep(TINY, {"gamma_n": np.array([1e3, 1e4]), "seed": np.arange(1, 3)}, sw.path, progress=False)
    assert same.points == sw.points  # numpy values are the numbers they hold: the same sweep, resumed
    assert {type(v) for p in same.points for v in p.params.values()} == {float, int}
    with pytest.raises(sd.UserError, match="values repeat"):
        sd.sweep(TINY, {"gamma_n": [1000.0, 1000.0]}, tmp_path / "bad", progress=False)
    with pytest.raises(sd.UserError, match="seeds must be integers"):
        sd.sweep(TINY, {"seed": [1.5]}, tmp_path / "bad", progress=False)
    assert not (tmp_path / "bad").exists()


def test_a_sweep_from_python_is_the_cli_sweep_of_the_same_values(tmp_path):
    """``sd.sweep`` with a list, and with a text read as the CLI reads it, gives the CLI's sweep."""
    sd.sweep(TINY, {"gamma_n": [50.0, 10000.0]}, tmp_path / "list" / "sw", progress=False)
    sd.sweep(TINY, {"gamma_n": "log:50:10000:2"}, tmp_path / "text" / "sw", progress=False)
    assert (
        main(["sweep", str(TINY), "-p", "gamma_n=log:50:10000:2", "-o", str(tmp_path / "cli" / "sw"), "--no-progress"])
        == 0
    )
    _same_folders(tmp_path / "list" / "sw", tmp_path / "cli" / "sw")
    _same_folders(tmp_path / "text" / "sw", tmp_path / "cli" / "sw")


def test_a_spec_no_file_holds_is_the_folders_own_spec_toml(tmp_path, no_cli_parsing, monkeypatch):
    spec = load_spec(TINY).with_overrides(mu=0.3)
    sw = sd.sweep(spec, {"gamma_n": [1000.0]}, tmp_path / "a" / "sw", progress=False)
    own = sw.path / "spec.toml"
    record = json.loads((sw.path / "sweep.json").read_text())
    assert record["spec_path"] == str(own) and load_spec(own) == spec
    assert not list(tmp_path.glob("**/*.spec.toml"))  # nothing beside the folder
    # the CLI, given that file, writes the same sweep (its record names the file it was given)
    monkeypatch.undo()  # the CLI parses its texts
    assert main(["sweep", str(own), "-p", "gamma_n=1000.0", "-o", str(tmp_path / "b" / "sw"), "--no-progress"]) == 0
    other = json.loads((tmp_path / "b" / "sw" / "sweep.json").read_text())
    assert other["spec_hash"] == record["spec_hash"] and other["points"] == record["points"]
    # a rerun from Python resumes it; another spec is refused
    assert sd.sweep(spec, {"gamma_n": [1000.0]}, sw.path, progress=False).points == sw.points
    with pytest.raises(sd.UserError, match="another spec"):
        sd.sweep(spec.with_overrides(mu=0.4), {"gamma_n": [1000.0]}, sw.path, progress=False)


def test_a_study_from_python_writes_the_folder_the_cli_writes(tmp_path, no_runs):
    sd.study(TINY, {"amplitude": [2]}, tmp_path / "api" / "study", at={"gamma_n": [1000.0, 10000.0]}, progress=False)
    assert (
        main(
            [
                "study",
                str(TINY),
                "--vary",
                "amplitude=2",
                "--at",
                "gamma_n=1000.0,10000.0",
                "-o",
                str(tmp_path / "cli" / "study"),
                "--no-progress",
            ]
        )
        == 0
    )
    _same_folders(tmp_path / "api" / "study", tmp_path / "cli" / "study")


def test_a_study_from_python_parses_no_cli_text(tmp_path, no_runs, no_cli_parsing):
    spec = load_spec(TINY).with_overrides(average_cycles=3)
    out = sd.study(spec, {"amplitude": [2], "mu": [0.2]}, tmp_path / "study", at={"gamma_n": [1e3]}, progress=False)
    assert [(p.knob, p.value) for p in out.plan.points] == [(None, None), ("amplitude", 2), ("mu", 0.2)]
    record = json.loads((out.root / "study.json").read_text())
    assert record["spec_arg"] == record["spec_path"] == str(out.root / "spec.toml") == out.spec
    assert load_spec(out.root / "spec.toml") == spec
    assert (
        "shakerdeck study spec.toml --vary amplitude=2 --vary mu=0.2 --at gamma_n=1000.0 -o ."
        in out.paths["md"].read_text()
    )  # study.md: its own spec, relative to the folder it runs from


def test_a_map_from_python_writes_the_folder_the_cli_writes(tmp_path, no_runs):
    sd.map(
        TINY,
        {"amplitude": [1, 4]},
        {"gamma_n": [10000.0]},
        tmp_path / "api" / "map",
        at={"frequency": 5},
        progress=False,
    )
    assert (
        main(
            [
                "map",
                str(TINY),
                "--x",
                "amplitude=1,4",
                "--y",
                "gamma_n=10000.0",
                "--at",
                "frequency=5",
                "-o",
                str(tmp_path / "cli" / "map"),
                "--no-progress",
            ]
        )
        == 0
    )
    _same_folders(tmp_path / "api" / "map", tmp_path / "cli" / "map")


def test_a_map_from_python_parses_no_cli_text(tmp_path, no_runs, no_cli_parsing):
    spec = load_spec(TINY).with_overrides(mu=0.3)
    out = sd.map(
        spec, {"amplitude": "log:1:4:3"}, {"gamma_n": [1e4]}, tmp_path / "map", at={"frequency": 5}, progress=False
    )
    assert out.plan.x.values == (1.0, 2.0, 4.0) and out.plan.x.log  # given as log:, read once
    record = json.loads((out.root / "map.json").read_text())
    assert record["spec_path"] == str(out.root / "spec.toml")
    assert load_spec(record["spec_path"]) == spec  # the spec as given, before --at: the map claims read it
    assert record["at"] == {"drive.frequency": 5}


def test_a_crosscheck_from_python_writes_the_folder_the_cli_writes(tmp_path, no_runs):
    sd.crosscheck(
        TINY, tmp_path / "api" / "cc", seeds=3, variants=[{"engine": "lammps"}, {"integrator": "stock"}], progress=False
    )
    assert (
        main(
            [
                "crosscheck",
                str(TINY),
                "--seeds",
                "3",
                "--variant",
                "engine=lammps",
                "--variant",
                "integrator=stock",
                "-o",
                str(tmp_path / "cli" / "cc"),
                "--no-progress",
            ]
        )
        == 0
    )
    _same_folders(tmp_path / "api" / "cc", tmp_path / "cli" / "cc")


def test_a_crosscheck_from_python_parses_no_cli_text(tmp_path, no_runs, no_cli_parsing):
    out = sd.crosscheck(
        load_spec(TINY).with_overrides(mu=0.3),
        tmp_path / "cc",
        seeds=[2, 3, 4],
        variants=[{"engine": "lammps"}, {"timestep": 1e-5}],
        at={"gamma_n": [1e4]},
        progress=False,
    )
    assert [v.label for v in out.plan.variants] == ["lammps", "lammps dt=1e-05"]
    assert list(out.plan.seeds) == [2, 3, 4] and len(out.plan.points) == 6
    assert out.report["command"].startswith(
        f"shakerdeck crosscheck {out.root / 'spec.toml'} --seeds 2,3,4 "
        "--variant engine=lammps --variant engine=lammps,timestep=1e-05 "
        "--at gamma_n=10000.0 -o "
    )
