"""The typed manifest (``shakerdeck.rundir.manifest.Manifest``): a generated manifest reads and writes back
unchanged, stores each fact once (schema 2), an older layout still reads and gives the same values, a field of
the wrong type is one line naming it.

``fixtures/layout1-paper.json`` and ``layout1-slab.json`` are the manifests the code before schema 2 (main at
f004679) wrote for ``examples/paper.toml`` and ``examples/slab.toml`` (default seed; the plugin's path taken
out): real schema-1 files, which fix that layout's shape independently of the reader."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from helpers.batch_helpers import TINY

from shakerdeck.deck.render import generate
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import SCHEMA_VERSION, Manifest, read_manifest
from shakerdeck.specification.schema import load_spec, with_overrides


@pytest.fixture(scope="module")
def rundir(tmp_path_factory) -> Path:
    return generate(load_spec(TINY), tmp_path_factory.mktemp("m") / "run")


def test_a_generated_manifest_round_trips_and_its_facts_are_typed(rundir):
    raw = json.loads((rundir / "manifest.json").read_text())
    m = Manifest.read(rundir)
    assert m.to_json() == raw and Manifest.from_json(m.to_json()).to_json() == raw
    assert m.present and m.schema == SCHEMA_VERSION and m.path == rundir / "manifest.json"
    assert m.seed == 7 and m.engine == "lammps" and m.model == "exact"
    assert raw["manifest_schema"] == SCHEMA_VERSION == 2
    assert m.gamma_n == raw["spec"]["material"]["gamma_n"] == 1e4
    assert m.timestep == raw["derived"]["timestep"] and m.steps_per_cycle == raw["derived"]["steps_per_cycle"]
    assert m.phases is not None and m.phases.average_start_step == raw["derived"]["average_start_step"]
    assert m.dump is not None and m.dump.columns == tuple(raw["dump"]["columns"])
    assert m.dump.every_steps == raw["derived"]["dump_every_steps"] and m.dump.frames == raw["derived"]["n_dump_frames"]
    assert m.types is not None and m.types.grain == (1,) and m.types.wall == (2,)
    assert m.container is not None and m.container.inner_faces["lid"] == raw["derived"]["wall_height"]
    assert m.container.n_grains == raw["spec"]["system"]["n_grains"] and m.dimension == 2
    assert m.walls is not None and m.walls["flat"] is not None and m.bed_height == raw["derived"]["bed_height_estimate"]
    assert m.width == 20.0 and m.deck_file == "in.lammps" and m.data_file == "initial.data"
    assert m.recorded_spec().to_dict() == load_spec(TINY).to_dict()
    assert dict(m) == raw and m["seed"] == 7  # a read-only mapping of the file's object
    assert read_manifest(rundir) == raw  # the raw object, for tools that edit it


def test_a_study_reference_point_has_its_engine_from_generate(tmp_path):
    m = Manifest.read(generate(load_spec(TINY), tmp_path / "run", run_engine="reference"))
    assert m.engine == "reference" and m.deck_file == "in.lammps"


FIXTURES = Path(__file__).parent / "fixtures"
EXAMPLES = Path(__file__).parents[2] / "examples"
VOLATILE = ("created", "versions", "shakerdeck_version", "manifest_schema")


def _spec(name: str):
    if name == "tiny-particles":  # no flat walls: schema 1's ``walls.flat`` is null
        return with_overrides(load_spec(TINY), {"walls.upper": "particles"})
    return load_spec(EXAMPLES / f"{name}.toml")


@pytest.fixture(scope="module", params=["paper", "slab", "tiny-particles"])
def example(request, tmp_path_factory) -> tuple[str, Path]:
    name = request.param
    return name, generate(_spec(name), tmp_path_factory.mktemp(name) / "run")


@pytest.fixture(scope="module", params=["paper", "slab"])
def old_writer_example(request, tmp_path_factory) -> tuple[str, Path]:
    name = request.param
    return name, generate(_spec(name), tmp_path_factory.mktemp(name) / "run")


def _leaves(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, f"{path}.{k}" if path else k)
    else:
        yield path, obj


#: what schema 1 stored more than once (γ_n and B, the time step, the phase steps, the drive, the container's
#: sizes, the walls' and the slab's spec keys, the dump's interval): name -> the leaves that held it
CONSOLIDATED = {
    "gamma_n": ("spec.material.gamma_n", "physics.gamma_n"),
    "B": ("derived.B", "physics.B"),
    "timestep": ("derived.timestep", "timestep"),
    "dimension": ("spec.system.dimension", "dimension"),
    "steps_per_cycle": ("derived.steps_per_cycle", "phases.steps_per_cycle"),
    "settle_steps": ("derived.settle_steps", "phases.settle_steps"),
    "average_steps": ("derived.average_steps", "phases.average_steps"),
    "average_start_step": ("derived.average_start_step", "phases.average_start_step"),
    "transient_cycles": ("spec.run.transient_cycles", "phases.transient_cycles"),
    "phase_origin": ("derived.shake_start_step", "drive.phase_origin_step", "phases.shake_start_step"),
    "amplitude": ("spec.drive.amplitude", "drive.amplitude", "physics.amplitude"),
    "period": ("derived.period", "drive.period"),
    "wall_height": ("derived.wall_height", "container.wall_height", "walls.height", "container.inner_faces.lid"),
    "width": ("spec.system.width", "container.width", "container.inner_faces.right"),
    "bed_height": ("derived.bed_height_estimate", "walls.bed_height"),
    "dump_every": ("derived.dump_every_steps", "dump.every_steps"),
    "frames": ("derived.n_dump_frames", "dump.frames"),
    "restart_every": ("derived.restart_every_steps", "restart.every_steps"),
    "walls_side": ("spec.walls.side", "walls.side"),
    "mu": ("spec.material.mu", "physics.mu"),
    "version": ("versions.shakerdeck", "shakerdeck_version"),
}


def test_a_fresh_manifest_stores_each_consolidated_fact_once(example):
    """Every fact that schema 1 held in several places is at its one home only, and nowhere else by value."""
    name, rundir = example
    raw = json.loads((rundir / "manifest.json").read_text())
    leaves = dict(_leaves(raw))
    for fact, (home, *copies) in CONSOLIDATED.items():
        assert home in leaves, (name, fact, home)
        assert not [c for c in copies if c in leaves], (name, fact)
    # by value: no leaf outside its home holds γ_n, B, the time step, the steps per cycle or the phase steps
    for key in (
        "spec.material.gamma_n",
        "derived.B",
        "derived.timestep",
        "derived.steps_per_cycle",
        "derived.average_steps",
        "derived.average_start_step",
        "derived.n_dump_frames",
    ):
        same = [
            p
            for p, v in leaves.items()
            if p != key
            and not isinstance(v, bool)
            and isinstance(v, float | int)
            and math.isclose(v, leaves[key], rel_tol=1e-12)
        ]
        assert not [p for p in same if not p.startswith(("spec.", "derived."))], (name, key, same)
    # the blocks schema 1 held only as copies are gone
    assert not {"physics", "timestep", "phases", "dimension", "shakerdeck_version"} & set(raw)
    m = Manifest.read(rundir)
    assert Manifest.from_json(m.to_json()).as_layout1() == m.as_layout1() and m.to_json() == raw


def _layout1_of(raw: dict) -> dict:
    """The test's own rewrite of a schema-2 manifest into schema 1 (as ``generate`` wrote it before schema 2:
    ``deck/render.py`` at f004679), to check the reader against."""
    spec, d = raw["spec"], raw["derived"]
    s, m, dr, r, w = spec["system"], spec["material"], spec["drive"], spec["run"], spec["walls"]
    old = {k: v for k, v in raw.items() if k != "manifest_schema"}
    old["shakerdeck_version"] = raw["versions"]["shakerdeck"]
    old["physics"] = {
        "y_reduced": m["y_reduced"],
        "B": d["B"],
        "gamma_n": m["gamma_n"],
        "gamma_s": m["gamma_s"],
        "mu": m["mu"],
        "limit_damping": m["limit_damping"],
        "wall_mass": m["wall_mass"],
        "mass_model": s["mass_model"],
        "density": s["density"],
        "gravity": s["gravity"],
        "dimension": s["dimension"],
        "amplitude": dr["amplitude"],
        "frequency": dr["frequency"],
        "rotation": m["rotation"],
        "torque": m["torque"],
    }
    old["drive"] = {
        "amplitude": dr["amplitude"],
        "frequency": dr["frequency"],
        "period": d["period"],
        "axis": raw["drive"]["axis"],
        "phase_origin_step": d["shake_start_step"],
    }
    old["dimension"] = s["dimension"]
    faces = {"left": 0.0, "right": s["width"], "bottom": 0.0, "lid": d["wall_height"]}
    if s["dimension"] == 3 and w["front"] != "periodic":
        faces.update(front=0.0, back=d["depth"])
    old["container"] = {
        "width": s["width"],
        "wall_height": d["wall_height"],
        "n_grains": d.get("n_grains_slab", s["n_grains"]),
        "n_wall_particles": raw["container"]["n_wall_particles"],
        "inner_faces": faces,
    }
    old["walls"] = {
        **{k: w[k] for k in ("side", "bottom", "side_radius", "bottom_radius", "upper")},
        **raw["walls"],
        "height": d["wall_height"],
        "bed_height": d["bed_height_estimate"],
    }
    if "slab" in raw:
        old["slab"] = {**raw["slab"], "depth": d["depth"], "front": w["front"], "n_grains_per": s["n_grains_per"]}
    old["timestep"] = d["timestep"]
    old["phases"] = {
        "settle_steps": d["settle_steps"],
        "transient_cycles": r["transient_cycles"],
        "average_cycles": r["average_cycles"],
        "shake_start_step": d["shake_start_step"],
        "transient_steps": d["transient_steps"],
        "average_steps": d["average_steps"],
        "average_start_step": d["average_start_step"],
        "steps_per_cycle": d["steps_per_cycle"],
    }
    old["dump"] = {**raw["dump"], "every_steps": d["dump_every_steps"], "frames": d["n_dump_frames"]}
    old["restart"] = {**raw["restart"], "every_steps": d["restart_every_steps"]}
    return old


ACCESSORS = (
    "gamma_n",
    "timestep",
    "steps_per_cycle",
    "width",
    "dimension",
    "bed_height",
    "depth",
    "slab_front",
    "deck_file",
    "data_file",
    "seed",
    "walls_seed",
    "engine",
    "model",
    "template_hash",
    "phases",
    "drive",
    "dump",
    "movie_dump",
    "types",
    "container",
    "files",
    "physics",
    "walls",
    "slab",
    "spec",
    "derived",
    "shakerdeck_version",
)


def test_the_older_layout_of_the_same_spec_gives_the_same_values(example):
    name, rundir = example
    new = Manifest.read(rundir)
    old = Manifest.from_json(_layout1_of(new.to_json()))
    assert new.schema == 2 and old.schema == 1
    for accessor in ACCESSORS:
        assert getattr(old, accessor) == getattr(new, accessor), (name, accessor)
    assert old.provenance() == new.provenance()  # what the analysis records: the same for both layouts
    assert new.as_layout1() == old.to_json()
    assert old.recorded_spec().to_dict() == new.recorded_spec().to_dict()


def test_the_old_writers_files_have_the_shape_the_reader_rebuilds(old_writer_example):
    """A real schema-1 file of the same spec (written by the code before schema 2) has exactly the blocks
    and keys that :func:`layout1` rebuilds from today's schema-2 file, and reads with its own values."""
    name, rundir = old_writer_example
    fixture = json.loads((FIXTURES / f"layout1-{name}.json").read_text())
    rebuilt = Manifest.read(rundir).as_layout1()
    assert set(rebuilt) == set(fixture)
    for block, value in fixture.items():
        if isinstance(value, dict) and block not in ("spec", "derived", "versions"):
            assert set(rebuilt[block]) == set(value), (name, block)
    m = Manifest.from_json(fixture)
    assert m.schema == 1 and m.gamma_n == fixture["physics"]["gamma_n"] == fixture["spec"]["material"]["gamma_n"]
    assert m.timestep == fixture["timestep"] and m.steps_per_cycle == fixture["phases"]["steps_per_cycle"]
    assert m.dimension == fixture["dimension"] and m.container.inner_faces == fixture["container"]["inner_faces"]
    assert m.drive.phase_origin_step == fixture["drive"]["phase_origin_step"]
    assert m.bed_height == fixture["walls"]["bed_height"] and m.as_layout1() == fixture
    if name == "slab":
        assert m.depth == fixture["slab"]["depth"] and m.slab_front == fixture["slab"]["front"] == "rough"
    # the values of today's file agree with the fixture's wherever both are inputs of the same spec
    for key, value in fixture["physics"].items():
        if key != "B":
            assert rebuilt["physics"][key] == value, (name, key)


def test_an_older_layout_reads_through_the_fallbacks():
    legacy = {
        "seed": 3,
        "spec": {"material": {"gamma_n": 500.0}, "system": {"width": 30.0}},
        "derived": {"timestep": 2e-5, "steps_per_cycle": 5000},
        "phases": {"shake_start_step": 10},
    }
    m = Manifest.from_json(legacy)
    assert m.gamma_n == 500.0 and m.timestep == 2e-5 and m.steps_per_cycle == 5000 and m.width == 30.0
    assert m.dump is None and m.types is None and m.files.deck is None and m.to_json() == legacy
    empty = Manifest.read(Path("/nonexistent-folder"))
    assert not empty.present and not empty and empty.to_json() == {}


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"timestep": "fast"}, "`timestep` is 'fast', not a number"),
        ({"seed": True}, "`seed` is True, not an integer"),
        ({"phases": {"settle_steps": 1.5}}, "`phases.settle_steps` is 1.5, not an integer"),
        ({"types": {"grain": ["1"]}}, "`types.grain` is ['1'], not a list of integers"),
        ({"physics": [1, 2]}, "`physics` is [1, 2], not an object"),
        ({"manifest_schema": 2, "derived": {"timestep": "fast"}}, "`derived.timestep` is 'fast', not a number"),
        ({"manifest_schema": 2, "spec": [1]}, "`spec` is [1], not an object"),
        ({"manifest_schema": SCHEMA_VERSION + 1}, "newer than this shakerdeck reads"),
    ],
)
def test_a_wrong_field_is_one_line_naming_it(data, needle, tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps(data))
    with pytest.raises(UserError) as exc:
        Manifest.read(tmp_path)
    assert needle in str(exc.value) and "\n" not in str(exc.value)
    assert str(tmp_path / "manifest.json") in str(exc.value)


def test_need_names_the_missing_key():
    with pytest.raises(UserError, match=r"manifest.json has no `dump.file`: regenerate the run folder"):
        Manifest.from_json({"dump": {}}).need("dump.file")
