"""``shakerdeck restitution``: LAMMPS and the reference agree with restitution theory.

What is compared: with ``--limit-damping`` the contact ends when the normal force vanishes, which is the
situation the Padé form describes at every v*; both engines must match it within 1e-3 for all γ_n and v of the
paper. Without it (literal eq. 1, attraction allowed) ε is lower, and only the series applies, at small v*.
"""

from __future__ import annotations

import json

import pytest

from shakerdeck.cli import main

GAMMAS = (1e2, 2e2, 1e3, 2e3, 1e4)


def _run(capsys, *args: str) -> dict:
    assert main(["restitution", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("v", [1.0, 10.0, 251.3])
def test_limit_damping_matches_pade(capsys, v):
    for g in GAMMAS:
        rep = _run(capsys, "--gamma-n", str(g), "--velocity", str(v), "--limit-damping")
        assert abs(rep["lammps"] - rep["theory_pade"]) < 1e-3, rep
        assert abs(rep["reference"] - rep["theory_pade"]) < 1e-3, rep
        assert rep["eta"] == pytest.approx(1.0 - rep["lammps"] ** 2, abs=1e-12)
        assert rep["contact_time"] == pytest.approx(rep["contact_time_hertz"], rel=0.1)
        assert rep["gamma_n"] == g and rep["velocity"] == v and rep["limit_damping"] is True


def test_literal_model_lower_than_pade_and_series_at_small_v_star(capsys):
    hard = _run(capsys, "--gamma-n", "1e4", "--velocity", "251.3", "--radii", "0.6", "1.4")
    assert hard["lammps"] < hard["theory_pade"] - 1e-3
    assert abs(hard["lammps"] - hard["reference"]) < 1e-4
    soft = _run(capsys, "--gamma-n", "1e3", "--velocity", "10", "--shape", "disc")
    assert soft["v_star"] < 0.3
    assert abs(soft["lammps"] - soft["theory_series"]) < 1e-3
    assert soft["shape"] == "disc" and soft["radii"] == [1.0, 1.0]


def test_text_output_and_bad_input(capsys):
    assert main(["restitution", "--gamma-n", "1e3", "--velocity", "10", "--radius", "0.8"]) == 0
    out = capsys.readouterr().out
    assert "Pade" in out and "LAMMPS" in out and "reference" in out
    assert main(["restitution", "--gamma-n", "1e3", "--velocity", "-1"]) == 2
    assert "--velocity" in capsys.readouterr().err
