"""The points of a cross-check and its one-line errors (before anything is written)."""

from __future__ import annotations

import pytest
from helpers.batch_helpers import TINY, assert_one_line_error, cli

from shakerdeck.comparison.plan import parse_seeds, plan_crosscheck
from shakerdeck.comparison.variants import parse_variant, parse_variants
from shakerdeck.errors import UserError
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import load_spec, with_overrides
from shakerdeck.studies.knobs import parse_knobs


def test_points_are_at_combinations_times_seeds_times_variants_in_order():
    spec = load_spec(TINY)
    variants = parse_variants(
        ["engine=lammps", "engine=lammps,timestep=t_c/50", "engine=reference,reference_substeps=2"]
    )
    plan = plan_crosscheck(spec, variants, parse_seeds("3"), parse_knobs(["gamma_n=1e4,1e2"], "--at"))
    assert len(plan.points) == 2 * 3 * 3
    assert [p.id for p in plan.points][:2] == ["p0000", "p0001"]
    first = [p.params for p in plan.points[:3]]
    t_c = derived(with_overrides(spec, {"material.gamma_n": 1e4}))["t_contact_min"]
    assert first == [
        {"material.gamma_n": 1e4, "seed": 1},
        {"material.gamma_n": 1e4, "seed": 1, "run.timestep": t_c / 50},
        {"material.gamma_n": 1e4, "seed": 1, "run.reference_substeps": 2, "engine": "reference"},
    ]
    assert [p.run_engine for p in plan.points[:3]] == ["lammps", "lammps", "reference"]
    assert [p.params["seed"] for p in plan.points[:9]] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert plan.points[9].params["material.gamma_n"] == 100.0
    combo = plan.combos()[1]
    assert [p.params["seed"] for p in plan.points_of(combo, 2)] == [1, 2, 3]
    # the variant's own spec: reference_substeps reaches the manifest's derived quantities
    assert derived(plan.point_spec(plan.points[2]))["reference_substeps"] == 2


def test_default_variants_and_labels():
    vs = parse_variants([])
    assert [v.label for v in vs] == ["lammps", "reference"]
    v = parse_variant("engine=reference,timestep=t_c/100,reference_substeps=4")
    assert v.label == "reference dt=t_c/100 substeps=4"
    assert parse_variant(v.label_option()) == v


def test_seed_lists():
    assert parse_seeds("4") == [1, 2, 3, 4]
    assert parse_seeds("3,5,9") == [3, 5, 9]
    assert parse_seeds("2..5") == [2, 3, 4, 5]


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("engine=liggghts", "engine must be one of"),
        ("gamma_n=1e3", "unknown key 'gamma_n'"),
        ("engine=lammps,reference_substeps=2", "engine=reference only"),
        ("engine=reference,reference_substeps=0", "integer >= 1"),
        ("timestep=fast", "t_c/N"),
        ("timestep=-1", "must be > 0"),
        ("engine", "KEY=VALUE"),
    ],
)
def test_bad_variants(text, needle):
    with pytest.raises(UserError, match=needle):
        parse_variant(text)


def test_bad_seeds_and_duplicates():
    with pytest.raises(UserError, match="at least 3 seeds"):
        parse_seeds("2")
    with pytest.raises(UserError, match="given twice"):
        parse_seeds("1,1,2")
    with pytest.raises(UserError, match="the same as variant 1"):
        parse_variants(["engine=lammps", "engine=lammps,timestep=auto"])
    with pytest.raises(UserError, match="set by --seeds"):
        plan_crosscheck(load_spec(TINY), parse_variants([]), [1, 2, 3], parse_knobs(["seed=1,2"], "--at"))


@pytest.mark.integration
@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--variant", "engine=lammps", "--variant", "engine=gear"], ("--variant engine=gear", "engine must be")),
        (["--seeds", "1"], ("--seeds 1", "at least 3")),
        (["--at", "nonsense=1"], ("unknown spec field",)),
        (["--at", "gamma_n=-5"], ("gamma_n",)),
        (["--variant", "engine=lammps,timestep=1", "--variant", "engine=reference"], ("timestep",)),
    ],
)
def test_cli_errors_are_one_line_and_write_nothing(tmp_path, args, needles):
    out = tmp_path / "cc"
    r = cli("crosscheck", str(TINY), *args, "-o", str(out), "--no-progress")
    assert_one_line_error(r, *needles)
    assert r.returncode == 2
    assert not out.exists()
