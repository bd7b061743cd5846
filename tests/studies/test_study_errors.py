"""Errors a user can cause in ``shakerdeck study``: one line naming the key and the fix, exit 2, and nothing
written — not the study folder, not a staging folder beside it."""

from __future__ import annotations

import json

import pytest
from helpers.batch_helpers import TINY

from shakerdeck.campaigns.plan import load_sweep
from shakerdeck.cli import main
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import load_spec
from shakerdeck.studies.folder import open_study
from shakerdeck.studies.knobs import parse_knobs
from shakerdeck.studies.plan import plan_study


def _error(capsys, args, *needles):
    rc = main(["study", *args, "--no-progress"])
    out, err = capsys.readouterr()
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shakerdeck: error:"), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--vary", "frobnicate=1,2"], ["--vary frobnicate=1,2", "unknown spec field 'frobnicate'", "material.mu"]),
        (["--vary", "material.width=50"], ["material.width", "unknown spec field"]),
        (["--vary", "mu=0.2,-1"], ["--vary mu=0.2,-1", "mu = -1", "must be >= 0"]),
        (["--vary", "mu=rough"], ["mu = rough", "must be a number"]),
        (["--vary", "walls.upper=glass"], ["walls.upper = glass", "must be one of smooth, particles"]),
        (["--vary", "limit_damping=2"], ["limit_damping = 2", "true or false"]),
        (["--vary", "mu"], ["--vary mu", "KEY=VALUES"]),
        (["--vary", "mu=0,,1"], ["--vary mu=0,,1", "empty value"]),
        (["--vary", "mu=0,0"], ["--vary mu=0,0", "repeat"]),
        (["--vary", "mu=0", "--vary", "material.mu=1"], ["--vary mu", "twice"]),
        (["--vary", "mu=0.5"], ["--vary mu=0.5", "every value is the baseline's"]),
        (["--vary", "engine=gear"], ["--vary engine=gear", "lammps, liggghts, reference"]),
        (["--vary", "seed=0"], ["--vary seed=0", "positive integers"]),
        (["--vary", "mu=0", "--at", "gamma_n=-5"], ["--at gamma_n=-5", "gamma_n = -5", "must be > 0"]),
        (["--vary", "mu=0", "--at", "gamma=1e4"], ["--at gamma=1e4", "unknown spec field 'gamma'"]),
        (["--vary", "mu=0", "--at", "engine=reference"], ["--at engine=reference", "--vary engine=reference"]),
        (["--vary", "mu=0", "--at", "radius_min=1.6"], ["--at radius_min=1.6", "radius_max"]),
        (["--vary", "model=stock", "--engine", "reference"], ["--vary model=stock", "exact model only"]),
        (["--vary", "mu=0", "--phases", "4"], ["--phases 4", "snapshots_per_cycle"]),
        (["--vary", "engine=reference", "--np", "2"], ["--np 2", "reference engine runs serially"]),
        (["--vary", "mu=0", "--scheduler", "condor"], ["--scheduler", "condor", "local"]),
        (["--vary", "mu=0", "--time", "1:00:00"], ["--time", "slurm or pbs"]),
        ([], ["--vary KEY=VALUES"]),
    ],
)
def test_bad_options_are_one_line_errors_before_anything_is_written(tmp_path, capsys, args, needles):
    out = tmp_path / "study"
    _error(capsys, [str(TINY), *args, "-o", str(out)], *needles)
    assert list(tmp_path.iterdir()) == []


def test_a_point_only_generate_can_refuse_leaves_nothing_behind(tmp_path, capsys):
    # LIGGGHTS decks have sphere masses only: generate refuses the engine=liggghts point of a disc-mass spec
    spec = tmp_path / "spec" / "disc.toml"
    spec.parent.mkdir()
    spec.write_text(TINY.read_text().replace("[system]", '[system]\nmass_model = "disc"'))
    out = tmp_path / "runs" / "study"
    _error(capsys, [str(spec), "--vary", "engine=liggghts", "-o", str(out)], "p0001", "engine=liggghts", "mass_model")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec"]  # no study folder, no parent, no staging


def test_a_folder_holding_something_else_or_another_study_is_refused(tmp_path, capsys, make_spec):
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine\n")
    _error(capsys, [str(TINY), "--vary", "mu=0", "-o", str(other)], "is not a study folder")
    plan = plan_study(load_spec(TINY), parse_knobs(["mu=0"], "--vary"))
    open_study(plan, TINY, tmp_path / "s", progress=False)  # generated, not run
    before = sorted(p.name for p in (tmp_path / "s").iterdir())
    _error(
        capsys, [str(TINY), "--vary", "mu=0,1", "-o", str(tmp_path / "s")], "other --vary values", "repeat its command"
    )
    _error(capsys, [str(TINY), "--vary", "mu=0", "--at", "gamma_n=1e2", "-o", str(tmp_path / "s")], "other --at values")
    changed = make_spec(tmp_path, '[walls]\nupper = "particles"\n')
    _error(capsys, [str(changed), "--vary", "mu=0", "-o", str(tmp_path / "s")], "another spec")
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == before


def test_a_study_written_before_the_schema_gained_fields_is_the_same_study(tmp_path):
    plan = plan_study(load_spec(TINY), parse_knobs(["mu=0"], "--vary"))
    root = tmp_path / "s"
    open_study(plan, TINY, root, progress=False)
    study = json.loads((root / "study.json").read_text())
    manifest_path = root / "p0000" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    manifest["spec"]["walls"].pop("rough_height")  # a field the old schema lacked; its default is the spec's
    manifest_path.write_text(json.dumps(manifest))
    (root / "study.json").write_text(json.dumps({**study, "spec_hash": "sha256:older-schema"}))
    sweep = json.loads((root / "sweep.json").read_text())
    (root / "sweep.json").write_text(json.dumps({**sweep, "spec_hash": "sha256:older-schema"}))
    assert open_study(plan, TINY, root, progress=False).spec_hash == study["spec_hash"]
    assert json.loads((root / "study.json").read_text())["spec_hash"] == study["spec_hash"]
    assert load_sweep(root).spec_hash == study["spec_hash"]
    manifest["spec"]["material"]["mu"] = 0.9  # recorded spec differs: another spec after all
    manifest_path.write_text(json.dumps(manifest))
    (root / "study.json").write_text(json.dumps({**study, "spec_hash": "sha256:older-schema"}))
    with pytest.raises(UserError, match="another spec"):
        open_study(plan, TINY, root, progress=False)
