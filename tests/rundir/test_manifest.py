"""The typed manifest (``shakerdeck.rundir.manifest.Manifest``): a generated manifest reads and writes back
unchanged, an older layout still reads, a field of the wrong type is one line naming it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.batch_helpers import TINY

from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import SCHEMA_VERSION, Manifest, read_manifest
from shakerdeck.spec.schema import load_spec


@pytest.fixture(scope="module")
def rundir(tmp_path_factory) -> Path:
    return generate(load_spec(TINY), tmp_path_factory.mktemp("m") / "run")


def test_a_generated_manifest_round_trips_and_its_facts_are_typed(rundir):
    raw = json.loads((rundir / "manifest.json").read_text())
    m = Manifest.read(rundir)
    assert m.to_json() == raw and Manifest.from_json(m.to_json()).to_json() == raw
    assert m.present and m.schema == SCHEMA_VERSION and m.path == rundir / "manifest.json"
    assert m.seed == 7 and m.engine == "lammps" and m.model == "exact"
    assert m.gamma_n == raw["physics"]["gamma_n"] == 1e4
    assert m.timestep == raw["timestep"] and m.steps_per_cycle == raw["phases"]["steps_per_cycle"]
    assert m.phases is not None and m.phases.average_start_step == raw["phases"]["average_start_step"]
    assert m.dump is not None and m.dump.columns == tuple(raw["dump"]["columns"])
    assert m.types is not None and m.types.grain == (1,) and m.types.wall == (2,)
    assert m.container is not None and m.container.inner_faces["lid"] == raw["container"]["inner_faces"]["lid"]
    assert m.width == 20.0 and m.deck_file == "in.lammps" and m.data_file == "initial.data"
    assert m.recorded_spec().to_dict() == load_spec(TINY).to_dict()
    assert dict(m) == raw and m["seed"] == 7           # a read-only mapping of the file's object
    assert read_manifest(rundir) == raw                 # the raw object, for tools that edit it


def test_a_study_reference_point_has_its_engine_from_generate(tmp_path):
    m = Manifest.read(generate(load_spec(TINY), tmp_path / "run", run_engine="reference"))
    assert m.engine == "reference" and m.deck_file == "in.lammps"


def test_an_older_layout_reads_through_the_fallbacks():
    legacy = {"seed": 3, "spec": {"material": {"gamma_n": 500.0}, "system": {"width": 30.0}},
              "derived": {"timestep": 2e-5, "steps_per_cycle": 5000}, "phases": {"shake_start_step": 10}}
    m = Manifest.from_json(legacy)
    assert m.gamma_n == 500.0 and m.timestep == 2e-5 and m.steps_per_cycle == 5000 and m.width == 30.0
    assert m.dump is None and m.types is None and m.files.deck is None and m.to_json() == legacy
    empty = Manifest.read(Path("/nonexistent-folder"))
    assert not empty.present and not empty and empty.to_json() == {}


@pytest.mark.parametrize(("data", "needle"), [
    ({"timestep": "fast"}, "`timestep` is 'fast', not a number"),
    ({"seed": True}, "`seed` is True, not an integer"),
    ({"phases": {"settle_steps": 1.5}}, "`phases.settle_steps` is 1.5, not an integer"),
    ({"types": {"grain": ["1"]}}, "`types.grain` is ['1'], not a list of integers"),
    ({"physics": [1, 2]}, "`physics` is [1, 2], not an object"),
    ({"manifest_schema": SCHEMA_VERSION + 1}, "newer than this shakerdeck reads"),
])
def test_a_wrong_field_is_one_line_naming_it(data, needle, tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps(data))
    with pytest.raises(UserError) as exc:
        Manifest.read(tmp_path)
    assert needle in str(exc.value) and "\n" not in str(exc.value)
    assert str(tmp_path / "manifest.json") in str(exc.value)


def test_need_names_the_missing_key():
    with pytest.raises(UserError, match=r"manifest.json has no `dump.file`: regenerate the run folder"):
        Manifest.from_json({"dump": {}}).need("dump.file")
