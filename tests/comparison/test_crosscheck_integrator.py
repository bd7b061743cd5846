"""The ``integrator`` key of a cross-check variant: the stock-fix deck against the fused one, paired by seed."""

from __future__ import annotations

from pathlib import Path

import pytest

from shakerdeck.comparison.plan import plan_crosscheck
from shakerdeck.comparison.variants import parse_variant, parse_variants
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import load_spec
from shakerdeck.studies.knobs import parse_knobs

TINY = Path(__file__).resolve().parents[2] / "examples" / "tiny.toml"


def test_integrator_variants_are_paired_by_seed() -> None:
    variants = parse_variants(["engine=lammps,integrator=stock", "integrator=fused"])
    assert [v.label for v in variants] == ["lammps integrator=stock", "lammps integrator=fused"]
    assert parse_variant(variants[0].label_option()) == variants[0]
    plan = plan_crosscheck(load_spec(TINY), variants, [1, 2])
    assert [(p.value, p.params) for p in plan.points] == [
        ("lammps integrator=stock", {"seed": 1, "run.integrator": "stock"}),
        ("lammps integrator=fused", {"seed": 1, "run.integrator": "fused"}),
        ("lammps integrator=stock", {"seed": 2, "run.integrator": "stock"}),
        ("lammps integrator=fused", {"seed": 2, "run.integrator": "fused"}),
    ]
    assert parse_variant("engine=lammps").to_json() == {
        "engine": "lammps",
        "timestep": "auto",
        "reference_substeps": "auto",
    }


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("integrator=gear", "integrator must be auto, fused or stock"),
        ("engine=reference,integrator=fused", "integrator applies to engine=lammps only"),
    ],
)
def test_bad_integrator_variants(text: str, needle: str) -> None:
    with pytest.raises(UserError, match=needle):
        parse_variant(text)


def test_integrator_is_not_an_at_key() -> None:
    with pytest.raises(UserError, match="set by --seeds / --variant"):
        plan_crosscheck(load_spec(TINY), parse_variants([]), [1], parse_knobs(["integrator=fused,stock"], "--at"))
