"""Bad pair-style input gives one clear LAMMPS error line; a missing plugin gives one shakerdeck error line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from helpers.plugin_cases import lammps_error

from shakerdeck.errors import UserError
from shakerdeck.plugins import plugin_path
from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env, new_lammps

BASE = [
    "units cgs",
    "dimension 2",
    "atom_style sphere",
    "comm_modify vel yes",
    "region box block 0 10 0 10 -0.5 0.5 units box",
    "create_box 2 box",
    "create_atoms 1 single 4 5 0 units box",
    "create_atoms 2 single 5.8 5 0 units box",
    "set group all density 2.0",
]
GOOD_COEFFS = [
    "pair_coeff 1 1 1e8 0 1e-4 1e3 0.5",
    "pair_coeff 1 2 1e8 0 1e-4 1e3 0.5",
    "pair_coeff 2 2 1e8 0 1e-4 1e3 0.5",
]


@pytest.mark.parametrize(
    ("coeff", "message"),
    [
        ("pair_coeff * * 0 0 1e-4 1e3 0.5", "Young modulus Y must be > 0"),
        ("pair_coeff * * -1e8 0 1e-4 1e3 0.5", "Young modulus Y must be > 0"),
        ("pair_coeff * * 1e8 0 -1e-4 1e3 0.5", "damping constant B must be >= 0"),
        ("pair_coeff * * 1e8 0 1e-4 -1e3 0.5", "shear damping gamma_s must be >= 0"),
        ("pair_coeff * * 1e8 0 1e-4 1e3 -0.5", "friction mu must be >= 0"),
        ("pair_coeff * * 1e8 0.5 1e-4 1e3 0.5", "Poisson ratio nu must be in (-1, 0.5)"),
        ("pair_coeff * * 1e8 0 1e-4 1e3", "pair_coeff needs I J Y nu B gamma_s mu"),
    ],
)
def test_bad_coefficients(coeff: str, message: str) -> None:
    err = lammps_error([*BASE, "pair_style gran/hertz/viscoelastic", coeff])
    # one ERROR line naming the problem (LAMMPS adds the offending input line after it)
    first = err.strip().splitlines()[0]
    assert first.startswith("ERROR: Pair gran/hertz/viscoelastic") and message in first


@pytest.mark.parametrize(
    ("coeffs", "message"),
    [
        ("0 0 1e-4 1e3 0.5", "Young modulus Y must be > 0, got 0"),
        ("1e8 -1 1e-4 1e3 0.5", "Poisson ratio nu must be in (-1, 0.5), got -1"),
        ("1e8 0 -0.001 1e3 0.5", "damping constant B must be >= 0, got -0.001"),
        ("1e8 0 1e-4 -5 0.5", "shear damping gamma_s must be >= 0, got -5"),
        ("1e8 0 1e-4 1e3 -2", "friction mu must be >= 0, got -2"),
    ],
)
def test_the_pair_and_the_flat_walls_check_the_coefficients_alike(coeffs: str, message: str) -> None:
    """pair_coeff, fix wall/hertz/viscoelastic and shaker/integrate's flat walls read Y nu B gamma_s mu with
    one function (custom_pair/contact_coefficients.cpp): the same limits, the same message after the command's
    name, raised at the same source line."""
    pair = [*BASE, "pair_style gran/hertz/viscoelastic"]
    errors = {
        "Pair gran/hertz/viscoelastic": lammps_error([*pair, f"pair_coeff * * {coeffs}"]),
        "Fix wall/hertz/viscoelastic": lammps_error(
            [*pair, *GOOD_COEFFS, f"fix w all wall/hertz/viscoelastic {coeffs} xplane 0 10"]
        ),
        "Fix shaker/integrate": lammps_error(
            [*pair, *GOOD_COEFFS, f"fix i all shaker/integrate flat {coeffs} xplane 0 10"]
        ),
    }
    rests = set()
    for style, err in errors.items():
        first = err.strip().splitlines()[0]
        assert first.startswith(f"ERROR: {style}: {message}"), first
        rests.add(first.removeprefix(f"ERROR: {style}: "))
    assert len(rests) == 1, rests


def test_missing_cross_coefficient() -> None:
    err = lammps_error([*BASE, "pair_style gran/hertz/viscoelastic", GOOD_COEFFS[0], GOOD_COEFFS[2], "run 0"])
    assert "no pair_coeff for types 1 2" in err


def test_missing_self_coefficient() -> None:
    err = lammps_error([*BASE, "pair_style gran/hertz/viscoelastic", GOOD_COEFFS[0], "run 0"])
    assert "All pair coeffs are not set" in err


def test_atoms_without_radius() -> None:
    cmds = [c.replace("atom_style sphere", "atom_style atomic") for c in BASE if "density" not in c]
    err = lammps_error([*cmds, "mass * 1.0", "pair_style gran/hertz/viscoelastic", *GOOD_COEFFS, "run 0"])
    assert "requires per-atom radius, rmass" in err


def test_ghost_velocity_required() -> None:
    cmds = [c for c in BASE if c != "comm_modify vel yes"]
    err = lammps_error([*cmds, "pair_style gran/hertz/viscoelastic", *GOOD_COEFFS, "run 0"])
    assert "comm_modify vel yes" in err


def test_unknown_keyword_and_wall_group() -> None:
    assert "unknown keyword 'limitdamping'" in lammps_error([*BASE, "pair_style gran/hertz/viscoelastic limitdamping"])
    err = lammps_error([*BASE, "pair_style gran/hertz/viscoelastic wall nosuchgroup", *GOOD_COEFFS, "run 0"])
    assert "wall group 'nosuchgroup' does not exist" in err
    assert "wall_mass must be" in lammps_error([*BASE, "pair_style gran/hertz/viscoelastic wall_mass heavy"])


def test_lmp_exits_nonzero_with_one_error_line(tmp_path: Path) -> None:
    deck = tmp_path / "in.bad"
    deck.write_text(
        "\n".join(
            [
                f"plugin load {plugin_path()}",
                *BASE,
                "pair_style gran/hertz/viscoelastic",
                "pair_coeff * * 1e8 0 -1 1e3 0.5",
            ]
        )
        + "\n"
    )
    proc = subprocess.run(
        [*lmp_argv(1), "-in", str(deck), "-log", "none"], env=lmp_env(), capture_output=True, text=True, timeout=60
    )
    assert proc.returncode != 0
    errors = [line for line in (proc.stdout + proc.stderr).splitlines() if line.startswith("ERROR")]
    assert len(errors) == 1 and "damping constant B must be >= 0" in errors[0]


def test_missing_plugin_is_one_line_error(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    env = lmp_env()
    monkeypatch.setenv("SHAKERDECK_PLUGIN", str(tmp_path / "nothing.so"))
    with pytest.raises(UserError, match="plugin not found"):
        new_lammps()
    proc = subprocess.run(
        [sys.executable, "-m", "shakerdeck", "plugin", "--path"],
        capture_output=True,
        text=True,
        env={**env, "SHAKERDECK_PLUGIN": str(tmp_path / "nothing.so")},
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "plugin not found" in proc.stderr


def test_centroid_stress_is_refused_but_stress_atom_works() -> None:
    """The plugin sets centroidstressflag = CENTROID_NOTAVAIL, as LAMMPS's granular pair styles do."""
    err = lammps_error(
        [*BASE, "pair_style gran/hertz/viscoelastic", *GOOD_COEFFS, "compute cs all centroid/stress/atom NULL", "run 0"]
    )
    first = err.strip().splitlines()[0]
    assert first.startswith("ERROR: Pair style does not support compute centroid/stress/atom"), err
    lmp = new_lammps()
    try:
        lmp.commands_list(
            [
                *BASE,
                "set group all diameter 2.0",
                "pair_style gran/hertz/viscoelastic",
                *GOOD_COEFFS,
                "compute s all stress/atom NULL",
                "compute sxx all reduce sum c_s[1]",
                "thermo_style custom step c_sxx",
                "run 0",
            ]
        )
        # stress/atom is minus the virial; the repulsive pair along x has Σ x_ij F_ij > 0
        assert lmp.extract_compute("sxx", 0, 0) < 0.0
    finally:
        lmp.close()
