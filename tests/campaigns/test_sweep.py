"""Sweep parameters, the cartesian product of points, and the sweep folder."""

from __future__ import annotations

import csv
import itertools
import json
import shutil

import numpy as np
import pytest
from helpers.batch_helpers import TINY, assert_one_line_error, cli
from helpers.manifests import manifest_view

from shakerdeck.campaigns.plan import load_sweep, parse_param, parse_params, parse_values, plan_points, spec_hash
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import load_spec


def test_lin_and_log_ranges_match_numpy():
    assert parse_values("lin:0.5:2.5:5") == pytest.approx(np.linspace(0.5, 2.5, 5), rel=1e-15)
    vals = parse_values("log:50:10000:30")
    assert vals == pytest.approx(np.geomspace(50, 10000, 30), rel=1e-12)
    assert vals[0] == 50 and vals[-1] == 10000  # endpoints exact, as typed
    assert np.allclose(np.diff(np.log(vals)), np.log(10000 / 50) / 29)
    assert parse_values("lin:3:7:1") == [3.0]


def test_lists_and_integer_ranges():
    assert parse_values("1..5") == [1, 2, 3, 4, 5]
    assert parse_values("-2..1") == [-2, -1, 0, 1]
    vals = parse_values("2,4.5,6e2,true,own")
    assert vals == [2, 4.5, 600.0, True, "own"]
    assert [type(v) for v in vals] == [int, float, float, bool, str]
    assert parse_param("drive.amplitude=2,4,6") == ("drive.amplitude", [2, 4, 6])
    assert parse_param(" seed = 3..4") == ("seed", [3, 4])


@pytest.mark.parametrize(
    "text",
    [
        "gamma_n",
        "=1,2",
        "gamma_n=",
        "gamma_n=log:0:100:3",
        "gamma_n=log:50:100",
        "gamma_n=lin:1:2:0",
        "gamma_n=lin:1:2:2.5",
        "gamma_n=lin:a:2:3",
        "seed=5..1",
        "seed=1..x",
        "gamma_n=1,,2",
        "gamma_n=1,1",
        "seed=1.5,2",
        "gamma n=1",
        "gamma_n=nan",
        "gamma_n=1e400",
        "gamma_n=log:1:10:3:4",
        "x=@",
    ],
)
def test_malformed_params_are_user_errors(text):
    with pytest.raises(UserError) as exc:
        parse_param(text)
    assert "\n" not in str(exc.value)
    assert "--param" in str(exc.value)


def test_param_given_twice_is_refused():
    with pytest.raises(UserError, match="given twice"):
        parse_params(["gamma_n=1,2", "gamma_n=3"])


def test_points_are_the_cartesian_product_first_slowest():
    params = parse_params(["gamma_n=log:50:10000:3", "amplitude=2,4", "seed=1..2"])
    points = plan_points(params)
    expected = [dict(zip(params, c, strict=True)) for c in itertools.product(*params.values())]
    assert [p.params for p in points] == expected
    assert len(points) == 12
    assert [p.index for p in points] == list(range(12))
    assert len({p.id for p in points}) == 12 and points[0].id == "p0000"
    assert points[1].overrides == {"gamma_n": 50.0, "amplitude": 2} and points[1].params["seed"] == 2


def test_spec_hash_is_order_independent_and_value_sensitive():
    a = {"drive": {"amplitude": 4.0, "frequency": 10.0}, "run": {"seed": 1}}
    b = {"run": {"seed": 1}, "drive": {"frequency": 10.0, "amplitude": 4.0}}
    assert spec_hash(a) == spec_hash(b)
    assert spec_hash(a) != spec_hash({**a, "run": {"seed": 2}})


def test_cli_malformed_param_is_one_line_error(tmp_path):
    r = cli("sweep", str(TINY), "--param", "gamma_n=log:50:-1:3", "-o", str(tmp_path / "s"))
    assert_one_line_error(r, "gamma_n", "> 0")
    assert not (tmp_path / "s").exists()


def test_cli_unknown_field_writes_nothing(tmp_path):
    r = cli("sweep", str(TINY), "--param", "gamma_nn=1,2", "-o", str(tmp_path / "s"))
    assert_one_line_error(r, "gamma_nn")
    assert not (tmp_path / "s").exists()


def test_sweep_folder_points_and_identity(tmp_path):
    out = tmp_path / "s"
    r = cli("sweep", str(TINY), "--no-progress", "-p", "gamma_n=100,1000", "-p", "seed=3..4", "-o", str(out))
    assert r.returncode == 0, r.stderr
    sweep = load_sweep(out)
    expected = [{"gamma_n": g, "seed": s} for g in (100, 1000) for s in (3, 4)]
    assert [p.params for p in sweep.points] == expected
    data = json.loads((out / "sweep.json").read_text())
    from shakerdeck.specification.schema import load_spec

    assert data["spec_hash"] == spec_hash(load_spec(TINY).to_dict())
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert [(r["id"], float(r["gamma_n"]), int(r["seed"])) for r in rows] == [
        (p.id, p.params["gamma_n"], p.params["seed"]) for p in sweep.points
    ]
    assert {r["spec_hash"] for r in rows} == {data["spec_hash"]}
    for p in sweep.points:  # each run folder is the point: overridden spec, its seed
        manifest = manifest_view(out / p.id)
        assert manifest["spec"]["material"]["gamma_n"] == pytest.approx(p.params["gamma_n"])
        assert manifest["seed"] == p.params["seed"]
        assert (out / p.id / "in.lammps").is_file()
    # the same command again is a no-op that keeps the folders
    before = {p.id: (out / p.id / "manifest.json").stat().st_mtime_ns for p in sweep.points}
    r = cli("sweep", str(TINY), "--no-progress", "-p", "gamma_n=100,1000", "-p", "seed=3..4", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert before == {p.id: (out / p.id / "manifest.json").stat().st_mtime_ns for p in sweep.points}


def test_existing_sweepdir_of_another_spec_is_refused(tmp_path):
    out = tmp_path / "s"
    assert cli("sweep", str(TINY), "--no-progress", "-p", "seed=1", "-o", str(out)).returncode == 0
    other = tmp_path / "other.toml"
    other.write_text(TINY.read_text().replace("n_grains = 50", "n_grains = 40"))
    r = cli("sweep", str(other), "--no-progress", "-p", "seed=1", "-o", str(out))
    assert_one_line_error(r, "another spec", str(out))
    r = cli("sweep", str(TINY), "--no-progress", "-p", "seed=2", "-o", str(out))
    assert_one_line_error(r, "other --param")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    r = cli("sweep", str(TINY), "--no-progress", "-p", "seed=2", "-o", str(tmp_path / "busy"))
    assert_one_line_error(r, "not a sweep folder")


@pytest.mark.parametrize(
    "bad, good, needles",
    [
        # t_c/20 is about 4.2e-5 s for tiny.toml: 1e-3 s is refused by the derived quantities
        ("timestep=1e-5,1e-3", "timestep=1e-5,2e-5", ["p0001", "timestep=0.001", "[run] timestep", "t_c/20"]),
        # the initial lattice of 50 grains is ~28 cm high: a 20 cm container is refused by the geometry sizes
        ("wall_height=200,20", "wall_height=200,60", ["p0001", "wall_height=20", "[system] wall_height"]),
        # a seed of 0 is refused by generate itself
        ("seed=0..1", "seed=1..2", ["p0000", "seed=0", "--seed"]),
    ],
)
def test_sweep_with_one_bad_point_writes_nothing_then_the_fixed_sweep_works(tmp_path, bad, good, needles):
    out = tmp_path / "s"
    r = cli("sweep", str(TINY), "--no-progress", "-p", bad, "-o", str(out))
    assert_one_line_error(r, *needles)
    assert r.returncode == 2
    assert list(tmp_path.iterdir()) == []  # no sweep folder, no staging folder left behind
    r = cli("sweep", str(TINY), "--no-progress", "-p", good, "-o", str(out))  # the same folder, fixed values
    assert r.returncode == 0, r.stderr
    sweep = load_sweep(out)
    name, values = parse_param(good)
    assert [p.params[name] for p in sweep.points] == values
    assert all(sweep.is_generated(p) for p in sweep.points)
    assert sorted(f.name for f in out.iterdir()) == ["p0000", "p0001", "sweep.csv", "sweep.json"]


def test_point_folder_without_manifest_is_named_and_a_rerun_completes_it(tmp_path):
    out = tmp_path / "s"
    args = ("sweep", str(TINY), "--no-progress", "-p", "seed=1..3", "-o", str(out))
    assert cli(*args).returncode == 0
    sweep = load_sweep(out)
    (sweep.rundir(sweep.points[1]) / "manifest.json").unlink()  # not a folder generate wrote
    shutil.rmtree(sweep.rundir(sweep.points[2]))  # a point lost
    r = cli(*args)
    assert_one_line_error(r, "point p0001", "manifest.json", "remove it")
    assert sorted(f.name for f in out.iterdir()) == ["p0000", "p0001", "sweep.csv", "sweep.json"]
    shutil.rmtree(sweep.rundir(sweep.points[1]))
    before = (out / "p0000" / "manifest.json").stat().st_mtime_ns
    assert cli(*args).returncode == 0
    assert all(sweep.is_generated(p) for p in sweep.points)
    assert (out / "p0000" / "manifest.json").stat().st_mtime_ns == before  # only the missing points
    assert sorted(f.name for f in out.iterdir()) == ["p0000", "p0001", "p0002", "sweep.csv", "sweep.json"]


def _age(sweepdir, *, drop: tuple[str, str], change: dict | None = None) -> None:
    """Make a sweep look as if an older shakerdeck (without the field `drop`) had written it."""
    sec, key = drop
    data = json.loads((sweepdir / "sweep.json").read_text())
    data["spec_hash"] = "sha256:" + "0" * 64  # the older schema hashed fewer fields
    (sweepdir / "sweep.json").write_text(json.dumps(data))
    for p in data["points"]:
        man_path = sweepdir / p["rundir"] / "manifest.json"
        man = json.loads(man_path.read_text())
        del man["spec"][sec][key]
        for (s, k), v in (change or {}).items():
            man["spec"][s][k] = v
        man_path.write_text(json.dumps(man))


def test_a_sweep_from_an_older_schema_is_still_the_same_sweep(tmp_path):
    """New spec fields take their defaults: an unchanged spec finds its sweep, and the hash is brought up to date."""
    out = tmp_path / "s"
    args = ("sweep", str(TINY), "--no-progress", "-p", "gamma_n=100,1000", "-o", str(out))
    assert cli(*args).returncode == 0
    _age(out, drop=("walls", "upper"))
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "sweep.json").read_text())["spec_hash"] == spec_hash(load_spec(TINY).to_dict())


def test_a_sweep_of_text_dumps_from_before_dump_format_is_resumed_and_grows_binary_points(tmp_path):
    """A sweep generated before ``[run] dump_format`` existed (its points write text dumps) is the same sweep: the
    dump format is no part of its identity; its old points keep their text decks, a regenerated one writes binary."""
    out = tmp_path / "s"
    args = ("sweep", str(TINY), "--no-progress", "-p", "gamma_n=100,1000", "-o", str(out))
    assert cli(*args).returncode == 0
    for p in ("p0000", "p0001"):  # what the older shakerdeck generated: text dumps
        for name in ("manifest.json", "in.lammps"):
            path = out / p / name
            path.write_text(path.read_text().replace("dumps/dump.avg.bin", "dumps/dump.avg.txt"))
    _age(out, drop=("run", "dump_format"))
    shutil.rmtree(out / "p0001")  # a point never generated: the resumed sweep generates it
    r = cli(*args)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "sweep.json").read_text())["spec_hash"] == spec_hash(load_spec(TINY).to_dict())
    files = [json.loads((out / p / "manifest.json").read_text())["dump"]["file"] for p in ("p0000", "p0001")]
    assert files == ["dumps/dump.avg.txt", "dumps/dump.avg.bin"]
    # another value of a field that changes the run is still another sweep
    _age(out, drop=("material", "rotation"), change={("run", "integrator"): "stock"})
    assert_one_line_error(cli(*args), "holds a sweep of another spec")


def test_an_older_sweep_of_another_spec_is_still_refused(tmp_path):
    out = tmp_path / "s"
    args = ("sweep", str(TINY), "--no-progress", "-p", "gamma_n=100,1000", "-o", str(out))
    assert cli(*args).returncode == 0
    _age(out, drop=("walls", "upper"), change={("material", "mu"): 0.3})
    assert_one_line_error(cli(*args), "holds a sweep of another spec")
