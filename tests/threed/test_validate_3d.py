"""``shakerdeck validate --case 8``: the 3D checks pass, fail when a force of the reference is wrong, and run the
slab of a 3D spec given with ``--spec``; a 2D spec is refused in one line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.batch_helpers import assert_one_line_error, cli

from shakerdeck.validation.suite import run_suite

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


def test_case_8_passes() -> None:
    report = run_suite(cases=[8])
    assert report.passed, report.table()
    names = [r.quantity for r in report.rows]
    assert len(names) == 12 and any("front plate" in n for n in names) and any("held by 12" in n for n in names)
    assert any("periodic plates" in n for n in names) and any("tiny slab" in n for n in names)


@pytest.mark.parametrize(
    "fault,failing",
    [
        ({"mu": 0.5}, ("thrown between smooth", "thrown between periodic", "tiny slab shaken")),  # Coulomb halved
        ({"gamma_s": 0.8}, ("held by 12: reference relaxation rate", "thrown between smooth")),  # viscous shear
        ({"B": 1.05}, ("3D head-on", "3D oblique", "front plate z=0", "front plate: velocity")),  # damping 5 % high
    ],
)
def test_case_8_fails_when_the_reference_is_wrong(fault: dict[str, float], failing: tuple[str, ...]) -> None:
    report = run_suite(cases=[8], faults={"reference": fault})
    bad = [r.quantity for r in report.rows if not r.passed]
    for needle in failing:
        assert any(needle in q for q in bad), (needle, report.table())


def test_spec_option_runs_the_slab_of_a_3d_spec(tmp_path: Path) -> None:
    spec = tmp_path / "periodic.toml"
    spec.write_text(
        (REPO / "examples" / "tiny.toml")
        .read_text()
        .replace("[system]", '[system]\ndimension = 3\nn_grains_per = "cross_section"', 1)
        + '\n[walls]\nfront = "periodic"\n'
    )
    r = cli("validate", "--case", "8", "--spec", str(spec), "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert any(row["quantity"].startswith("the spec's slab shaken from rest") and row["passed"] for row in rows)
    two_d = cli("validate", "--case", "8", "--spec", str(REPO / "examples" / "tiny.toml"))
    assert_one_line_error(two_d, "--spec", "dimension = 3")
    other = cli("validate", "--case", "1", "--spec", str(spec))
    assert_one_line_error(other, "--case 8")


def test_sd_validate_takes_the_same_spec(tmp_path: Path) -> None:
    """``sd.validate(spec=...)`` is the CLI's ``--spec``: the slab row of the given spec, and its two refusals in
    Python's words."""
    import shakerdeck as sd
    from shakerdeck.errors import UserError

    spec = tmp_path / "periodic.toml"
    spec.write_text(
        (REPO / "examples" / "tiny.toml")
        .read_text()
        .replace("[system]", '[system]\ndimension = 3\nn_grains_per = "cross_section"', 1)
        + '\n[walls]\nfront = "periodic"\n'
    )
    report = sd.validate(cases=[8], spec=spec, progress=False)
    assert report.passed
    assert any(r.quantity.startswith("the spec's slab shaken from rest") for r in report.rows)
    with pytest.raises(UserError, match="dimension = 3"):
        sd.validate(cases=[8], spec=REPO / "examples" / "tiny.toml", progress=False)
    with pytest.raises(UserError, match="add 8 to cases="):
        sd.validate(cases=[1], spec=spec, progress=False)
