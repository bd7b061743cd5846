"""One knob at a time: the exact points (overrides, --at values, engines) a study is made of, and the keys it
takes — any spec field, none known in advance."""

from __future__ import annotations

import pytest
from helpers.batch_helpers import TINY

from shakerdeck.campaigns.plan import GENERATE_KEYS
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import describe_fields, load_spec, with_overrides
from shakerdeck.studies.knobs import canonical_key, parse_knob, parse_knobs
from shakerdeck.studies.plan import plan_study
from shakerdeck.studies.table import reproduce_command


def _plan(vary, at=(), engine="lammps", spec=TINY):
    return plan_study(load_spec(spec), parse_knobs(vary, "--vary"), parse_knobs(at, "--at"), engine)


def _rows(plan):
    return [(p.id, p.knob, p.value, p.at, p.params, p.run_engine) for p in plan.points]


def _changed(a: dict, b: dict) -> set[str]:
    """``section.field`` names whose values differ between two resolved specs."""
    return {f"{s}.{k}" for s in a for k in a[s] if a[s][k] != b[s][k]}


def test_each_knob_value_is_one_point_at_each_at_value_beside_the_baseline():
    plan = _plan(["mu=0.2,0.5", "walls.upper=particles", "engine=reference", "seed=3"], ["gamma_n=1e4,1e2"])
    g = "material.gamma_n"
    assert _rows(plan) == [
        ("p0000", None, None, {"gamma_n": 1e4}, {g: 1e4}, "lammps"),
        ("p0001", None, None, {"gamma_n": 1e2}, {g: 1e2}, "lammps"),
        ("p0002", "mu", 0.2, {"gamma_n": 1e4}, {"material.mu": 0.2, g: 1e4}, "lammps"),
        ("p0003", "mu", 0.2, {"gamma_n": 1e2}, {"material.mu": 0.2, g: 1e2}, "lammps"),
        ("p0004", "walls.upper", "particles", {"gamma_n": 1e4}, {"walls.upper": "particles", g: 1e4}, "lammps"),
        ("p0005", "walls.upper", "particles", {"gamma_n": 1e2}, {"walls.upper": "particles", g: 1e2}, "lammps"),
        ("p0006", "engine", "reference", {"gamma_n": 1e4}, {g: 1e4, "engine": "reference"}, "reference"),
        ("p0007", "engine", "reference", {"gamma_n": 1e2}, {g: 1e2, "engine": "reference"}, "reference"),
        ("p0008", "seed", 3, {"gamma_n": 1e4}, {"seed": 3, g: 1e4}, "lammps"),
        ("p0009", "seed", 3, {"gamma_n": 1e2}, {"seed": 3, g: 1e2}, "lammps"),
    ]
    assert plan.notes == ["mu = 0.5 is the baseline's value: its row is the baseline's"]  # the spec's mu
    # each point's spec differs from the baseline's at its --at value in its knob's field only
    base = load_spec(TINY)
    for p in plan.points:
        at_spec = with_overrides(base, {g: p.at["gamma_n"]}).to_dict()
        want = {"material.mu", "walls.upper"} & {p.key} if p.key else set()
        assert _changed(plan.point_spec(p).to_dict(), at_spec) == want, p
    assert [p.seed for p in plan.points] == [None] * 8 + [3, 3]
    assert [p.deck_engine for p in plan.points] == ["lammps"] * 10


def test_a_knob_that_is_an_at_key_takes_its_place_and_drops_the_baseline_values():
    plan = _plan(["gamma_n=1e5,1e4,1e2,1e6"], ["gamma_n=1e4,1e2"])
    assert [(p.knob, p.value, p.at, p.params) for p in plan.points] == [
        (None, None, {"gamma_n": 1e4}, {"material.gamma_n": 1e4}),
        (None, None, {"gamma_n": 1e2}, {"material.gamma_n": 1e2}),
        ("gamma_n", 1e5, {"gamma_n": 1e5}, {"material.gamma_n": 1e5}),
        ("gamma_n", 1e6, {"gamma_n": 1e6}, {"material.gamma_n": 1e6}),
    ]
    assert len(plan.notes) == 2


def test_at_options_make_a_grid_and_without_at_the_baseline_is_the_spec():
    plan = _plan(["mu=0"], ["gamma_n=1e4,1e2", "drive.amplitude=2,4"])
    assert [p.at for p in plan.points] == [
        {"gamma_n": g, "drive.amplitude": a} for _ in range(2) for g in (1e4, 1e2) for a in (2, 4)
    ]
    assert [p.knob for p in plan.points] == [None] * 4 + ["mu"] * 4
    plain = _plan(["mu=0", "model=stock"])
    assert _rows(plain) == [
        ("p0000", None, None, {}, {}, "lammps"),
        ("p0001", "mu", 0, {}, {"material.mu": 0}, "lammps"),
        ("p0002", "model", "stock", {}, {"model": "stock"}, "lammps"),
    ]
    assert plain.points[2].model == "stock" and plain.points[2].overrides == {}


def test_a_reference_study_runs_every_point_with_it_but_the_engine_knob_values():
    plan = _plan(["mu=0", "engine=lammps,liggghts"], engine="reference")
    assert [(p.knob, p.run_engine, p.deck_engine, p.params.get("engine")) for p in plan.points] == [
        (None, "reference", "lammps", "reference"),
        ("mu", "reference", "lammps", "reference"),
        ("engine", "lammps", "lammps", None),
        ("engine", "liggghts", "liggghts", "liggghts"),
    ]


def test_a_value_the_baseline_has_in_another_spelling_is_the_baseline():
    # B = gamma_n / y_reduced: B = 1e-4 s is the tiny spec's gamma_n = 1e4 (y_reduced 1e8)
    plan = _plan(["B=1e-4,2e-4", "mu=1"])
    assert [(p.knob, p.value) for p in plan.points] == [(None, None), ("B", 2e-4), ("mu", 1)]
    assert plan.notes == ["B = 0.0001 is the baseline's value: its row is the baseline's"]


@pytest.mark.parametrize("row", describe_fields(), ids=lambda r: f"{r['section']}.{r['name']}")
def test_every_spec_field_is_a_knob_by_its_dotted_name(row):
    dotted = f"{row['section']}.{row['name']}"
    assert canonical_key(dotted, "--vary") == dotted
    leaf_sections = [r["section"] for r in describe_fields() if r["name"] == row["name"]]
    if row["name"] in GENERATE_KEYS:  # seed: generate's --seed, which sets [run] seed's role
        assert canonical_key(row["name"], "--vary") == row["name"]
    elif len(leaf_sections) == 1:
        assert canonical_key(row["name"], "--vary") == dotted
    else:
        with pytest.raises(UserError, match="ambiguous"):
            canonical_key(row["name"], "--vary")


def test_values_are_numbers_words_and_booleans_and_ranges():
    assert parse_knob("limit_damping=true", "--vary").values == (True,)
    assert parse_knob("upper=particles,smooth", "--vary").values == ("particles", "smooth")
    assert parse_knob("gamma_n=log:1e4:1e6:3", "--vary").values == (1e4, pytest.approx(1e5), 1e6)
    assert parse_knob("seed=1..3", "--vary").values == (1, 2, 3)


def test_each_row_is_reproduced_by_one_point_sweep_or_a_generate():
    plan = _plan(["mu=0.2", "engine=reference", "model=stock"], ["gamma_n=1e2"])
    cmds = [reproduce_command("s.toml", p, phases=8) for p in plan.points]
    assert cmds == [
        "shakerdeck sweep s.toml -p material.gamma_n=100.0 -o repro-p0000 && shakerdeck run repro-p0000/p0000 && "
        "shakerdeck analyze repro-p0000/p0000 --phases 8",
        "shakerdeck sweep s.toml -p material.mu=0.2 -p material.gamma_n=100.0 -o repro-p0001 && "
        "shakerdeck run repro-p0001/p0000 && shakerdeck analyze repro-p0001/p0000 --phases 8",
        "shakerdeck sweep s.toml -p material.gamma_n=100.0 -o repro-p0002 && shakerdeck run repro-p0002/p0000 "
        "--engine reference && shakerdeck analyze repro-p0002/p0000 --phases 8",
        "shakerdeck sweep s.toml -p model=stock -p material.gamma_n=100.0 -o repro-p0003 && "
        "shakerdeck run repro-p0003/p0000 && shakerdeck analyze repro-p0003/p0000 --phases 8",
    ]
    plain = _plan(["seed=2"])
    assert reproduce_command("s.toml", plain.points[1]) == (
        "shakerdeck generate s.toml --seed 2 -o repro-p0001 && shakerdeck run repro-p0001 && "
        "shakerdeck analyze repro-p0001"
    )
