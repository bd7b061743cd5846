"""``shakerdeck validate``: every quick case passes, and an injected broken force makes its case FAIL."""

from __future__ import annotations

import json

import pytest

from shakerdeck.cli import main
from shakerdeck.validation.suite import run_suite


@pytest.fixture(scope="module")
def quick_report():
    return run_suite(quick=True)


def test_every_quick_case_passes(quick_report):
    failed = [(r.case, r.quantity, r.rel_diff, r.tolerance) for r in quick_report.rows if not r.passed]
    assert not failed
    assert {r.case for r in quick_report.rows} == {1, 2, 3, 4, 5, 6, 7, 8}
    # the statistical rows say where their tolerance comes from (speed: benchmarks/bench_validate.py)
    assert all("false failure <=" in r.note for r in quick_report.rows if "seeds:" in r.quantity)
    # case 1 covers the whole grid with and without limit_damping, Padé where it applies
    head_on = [r for r in quick_report.rows if r.case == 1]
    assert len(head_on) == 5 * 3 * 2 * 2
    assert all(r.theory is not None for r in head_on if "limit" in r.quantity.split()[-1:])


def test_table_lists_every_row(quick_report):
    text = quick_report.table()
    assert "PASS" in text and "FAIL" not in text.replace("0 FAIL", "")
    assert len(text.splitlines()) == len(quick_report.rows) + 3


@pytest.mark.parametrize(
    ("fault", "case"),
    [
        ({"reference": {"B": -1.0}}, 1),  # sign flip of the damping term of eq. (1)
        ({"reference": {"mu": -1.0}}, 2),  # Coulomb shear force pointing the wrong way
        ({"reference": {"gamma_s": -1.0}}, 2),  # viscous shear force pointing the wrong way
        ({"lammps": {"B": 1.5}}, 1),  # wrong damping constant passed to the plugin
        ({"lammps": {"gamma_s": 0.5}}, 3),  # wrong shear damping on the LAMMPS side
        ({"reference": {"gamma_s": 0.5}}, 6),  # half the shear damping: the spin relaxes at half the rate
        ({"lammps": {"gravity": 0.7}}, 4),  # a weaker gravity lifts the shaken bed: the ensemble sees it
    ],
)
def test_broken_force_fails_its_case(fault, case):
    report = run_suite(quick=True, cases=[case], faults=fault)
    assert not report.passed
    assert report.failed_cases() == {case}


def test_cli_json_and_exit_codes(capsys):
    assert main(["validate", "--quick", "--case", "5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["passed"] and data["failed_cases"] == []
    assert {"case", "quantity", "lammps", "reference", "theory", "rel_diff", "tolerance", "passed"} <= set(
        data["rows"][0]
    )
    assert main(["validate", "--case", "9"]) == 2
