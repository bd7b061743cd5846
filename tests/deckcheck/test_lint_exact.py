"""The lint rules of issue 16, each against the documented behaviour it rests on: engine detection, includes,
undefined variables (`-var`), ghost velocities, units-box, the time step's contact law and thresholds, LIGGGHTS's
own refusals, `--engine-check`'s build limitations; and no regression on the project's own generated decks."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import pytest

from shakerdeck.cli import main
from shakerdeck.deck import render
from shakerdeck.deckcheck import Severity, engine_parse, fails, lint, lint_deck
from shakerdeck.deckcheck.facts import gather
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec

CORPUS = Path(__file__).parent / "corpus"
LJ_HOOKE = """\
units           lj
atom_style      sphere
comm_modify     vel yes
region          b block 0 10 0 10 0 10
create_box      1 b
create_atoms    1 random 50 4321 NULL
set             type 1 diameter 1.0
set             type 1 density 2.0
pair_style      gran/hooke 2000.0 NULL 50.0 NULL 0.5 0
pair_coeff      * *
fix             1 all nve/sphere
timestep        {dt}
"""


def write(tmp_path: Path, text: str, name: str = "in.deck") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def rules(findings: list) -> list[tuple[str, int, str]]:
    return [(f.rule, f.line, str(f.severity)) for f in findings]


# ------------------------------------------------------------------------------------------------------------
# engine detection


def test_communicate_alone_is_an_old_lammps_deck(tmp_path: Path) -> None:
    path = write(tmp_path, LJ_HOOKE.format(dt=1e-4).replace("comm_modify     vel yes", "communicate single vel yes"))
    assert gather(path, env={}).engine == "lammps"
    (f,) = lint_deck(path, env={})
    assert (f.rule, f.line, f.severity) == ("comm-vel", 3, Severity.ERROR)
    assert "not a LAMMPS command" in f.message
    # --engine still overrides: as LIGGGHTS the same deck is fine
    assert lint_deck(path, env={}, engine="liggghts") == []


@pytest.mark.parametrize(
    "line",
    [
        "fix m1 all property/global youngsModulus peratomtype 5e6",
        "fix cad all mesh/surface file a.stl type 1",
        "atom_style granular",
        "pair_style gran model hertz tangential history",
        "fix ins all insert/pack seed 1 distributiontemplate d",
    ],
)
def test_liggghts_only_signatures_make_a_liggghts_deck(tmp_path: Path, line: str) -> None:
    assert gather(write(tmp_path, f"units si\n{line}\n"), env={}).engine == "liggghts"


# ------------------------------------------------------------------------------------------------------------
# includes and variables


def test_missing_include_is_a_warning_and_the_rest_is_linted(tmp_path: Path) -> None:
    text = LJ_HOOKE.format(dt=1e-4).replace(
        "fix             1 all nve/sphere",
        "include         settings.in\nfix             1 all nve/sphere\nfix             2 all nve/sphere",
    )
    found = lint_deck(write(tmp_path, text), env={})
    assert rules(found) == [("include", 11, "warning"), ("double-integration", 13, "error")]
    assert "`include settings.in`" in found[0].message and str(tmp_path / "settings.in") in found[0].message


def test_include_file_is_read_where_it_is_included(tmp_path: Path) -> None:
    (tmp_path / "dt.in").write_text("variable dt equal 0.1\n")
    text = LJ_HOOKE.replace("timestep        {dt}", "include         dt.in\ntimestep        ${dt}")
    assert rules(lint_deck(write(tmp_path, text), env={})) == [("timestep", 13, "error")]


def test_undefined_variable_and_var_on_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, (CORPUS / "lammps/melt/in.melt").read_text(), "in.melt")
    assert main(["lint", str(path)]) == 1
    assert "variable L is used but not defined" in capsys.readouterr().out
    assert main(["lint", str(path), "-var", "L", "5", "--strict"]) == 0


def test_loops_and_quoted_text_are_not_undefined(tmp_path: Path) -> None:
    text = (
        'variable a loop 3\nlabel top\nprint "step $a"\nvariable b equal $a*2\nfix p all print 10 '
        '"${later}" screen no\nnext a\njump SELF top\nvariable c equal $(v_nope + 1)\n'
    )
    assert rules(lint_deck(write(tmp_path, text), env={})) == [("undefined-variable", 8, "error")]


# ------------------------------------------------------------------------------------------------------------
# ghost velocities, units-box


def test_fix_move_alone_needs_no_ghost_velocities_but_a_granular_wall_does(tmp_path: Path) -> None:
    lj = (
        "units lj\natom_style atomic\nlattice fcc 0.8\nregion b block 0 4 0 4 0 4\ncreate_box 1 b\n"
        "create_atoms 1 box\nmass 1 1.0\npair_style lj/cut 2.5\npair_coeff * * 1 1\n"
        "fix m all move linear 0.1 0 0\n"
    )
    assert lint_deck(write(tmp_path, lj), env={}) == []
    wall = (
        LJ_HOOKE.format(dt=1e-4)
        .replace("comm_modify     vel yes\n", "")
        .replace(
            "pair_style      gran/hooke 2000.0 NULL 50.0 NULL 0.5 0\npair_coeff      * *\n",
            "fix             w all wall/gran hooke 2000.0 NULL 50.0 NULL 0.5 0 zplane 0 NULL\n",
        )
    )
    (f,) = lint_deck(write(tmp_path, wall), env={})
    assert (f.rule, f.severity) == ("comm-vel", Severity.ERROR) and f.line == 8


def test_units_box_only_where_a_granular_deck_mixes_box_sizes_with_lattice_regions(tmp_path: Path) -> None:
    base = LJ_HOOKE.format(dt=1e-4) + "lattice         sq 0.5\n"
    regions = (
        "region          a block 0 1 0 1 0 1 units box\nregion          c sphere 0 0 0 1 units box\n"
        "region          u union 2 a c\nregion          i intersect 2 a c\n"
    )
    assert lint_deck(write(tmp_path, base + regions), env={}) == []
    (f,) = lint_deck(write(tmp_path, base + "region          s block 0 1 0 1 0 1\n"), env={})
    assert (f.rule, f.line, f.severity) == ("units-box", 14, Severity.WARNING)
    assert "`lattice` on line 13" in f.message


# ------------------------------------------------------------------------------------------------------------
# time step


def hooke_tc(d: float = 1.0, rho: float = 2.0, kn: float = 2000.0) -> float:
    """Half period of two equal grains: π √(m_eff / kn), m_eff = m/2."""
    m = 4 / 3 * math.pi * (d / 2) ** 3 * rho
    return math.pi * math.sqrt(m / 2 / kn)


@pytest.mark.parametrize(("steps", "expect"), [(25.0, []), (10.0, ["warning"]), (4.0, ["error"])])
def test_timestep_thresholds_for_a_hooke_contact(tmp_path: Path, steps: float, expect: list[str]) -> None:
    tc = hooke_tc()
    found = lint_deck(write(tmp_path, LJ_HOOKE.format(dt=tc / steps)), env={})
    assert [str(f.severity) for f in found if f.rule == "timestep"] == expect
    for f in found:
        assert f"t_c = {tc:.3g} tau" in f.message and "Hooke" in f.message and "the same at any speed" in f.message


def test_pour_defaults_give_the_grain_size(tmp_path: Path) -> None:
    # fix pour without diam/dens: diameter 1, density 1 (LAMMPS fix pour docs)
    text = LJ_HOOKE.format(dt=0.01).replace(
        "create_atoms    1 random 50 4321 NULL\nset             type 1 "
        "diameter 1.0\nset             type 1 density 2.0\n",
        "",
    )
    text += "region          in block 1 9 1 9 5 9 units box\nfix             p all pour 100 1 7 region in\n"
    (f,) = lint_deck(write(tmp_path, text), env={})
    assert f.rule == "timestep" and f"t_c = {hooke_tc(rho=1.0):.3g} tau" in f.message


def test_hertz_time_names_its_speed_and_source(tmp_path: Path) -> None:
    text = (
        LJ_HOOKE.format(dt=0.01).replace("gran/hooke 2000.0", "gran/hertz/history 2000.0")
        + "fix             g all gravity 2.0 vector 0 0 -1\n"
    )
    (f,) = lint_deck(write(tmp_path, text), env={})
    v = math.sqrt(2 * 2.0 * 10)  # free fall through the 10 sigma box
    assert f"Hertz at {v:.3g} sigma/tau, free fall through the box (10 high)" in f.message


def test_meaningless_material_values_give_no_contact_time_and_no_warning(tmp_path: Path) -> None:
    for nu in ("1.0", "-1.0"):
        text = LJ_HOOKE.format(dt=1.0).replace(
            "pair_style      gran/hooke 2000.0 NULL 50.0 NULL 0.5 0\npair_coeff      * *",
            f"pair_style      granular\npair_coeff      * * hertz/material 1e5 0.3 {nu} tangential "
            "linear_history 1 1 0.5",
        )
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert lint_deck(write(tmp_path, text), env={}) == []


# ------------------------------------------------------------------------------------------------------------
# LIGGGHTS's own refusals


LIGGGHTS = """\
units           {units}
atom_style      granular
newton          off
communicate     single vel yes
region          b block 0 1 0 1 0 1 units box
create_box      1 b
fix             m1 all property/global youngsModulus peratomtype {y}
fix             m2 all property/global poissonsRatio peratomtype {nu}
pair_style      gran model hertz tangential history
pair_coeff      * *
neigh_modify    delay {delay}
"""


@pytest.mark.parametrize(
    ("kw", "expect"),
    [
        ({}, []),
        ({"units": "metal"}, [("liggghts-refusals", 9, "error")]),
        ({"nu": "0.6"}, [("liggghts-refusals", 8, "error")]),
        ({"y": "1e5"}, [("liggghts-refusals", 7, "error")]),
        ({"delay": "5"}, [("liggghts-refusals", 11, "warning")]),
    ],
)
def test_liggghts_refusals_from_its_source(tmp_path: Path, kw: dict[str, str], expect: list) -> None:
    text = LIGGGHTS.format(**{"units": "si", "y": "5e6", "nu": "0.3", "delay": "0", **kw})
    assert rules(lint_deck(write(tmp_path, text), env={})) == expect


def test_soft_particles_lift_the_youngs_modulus_bound(tmp_path: Path) -> None:
    text = "soft_particles  yes\n" + LIGGGHTS.format(units="si", y="1e5", nu="0.3", delay="0")
    assert lint_deck(write(tmp_path, text), env={}) == []


# ------------------------------------------------------------------------------------------------------------
# --engine-check


def test_style_missing_from_the_build_is_a_build_limitation(capsys: pytest.CaptureFixture[str]) -> None:
    deck = CORPUS / "lammps/granular/in.chute"
    (f,) = engine_parse(deck)
    assert (f.rule, f.line, f.severity) == ("engine", 52, Severity.INFO)
    assert "continuum/chunk" in f.message and "limitation of the installed lammps build" in f.message
    assert main(["lint", str(deck), "--engine-check", "--ignore", "enforce2d"]) == 0
    err = capsys.readouterr().err
    assert "engine check: ran " in err and "lmp (LAMMPS, no LIGGGHTS-only command in the deck)" in err


# ------------------------------------------------------------------------------------------------------------
# no regression on the project's own decks


@pytest.mark.parametrize("toml", sorted(p.name for p in examples_dir().glob("*.toml")))
def test_generated_decks_lint_clean_with_strict(tmp_path: Path, toml: str) -> None:
    spec = load_spec(examples_dir() / toml)
    for engine, model in (("lammps", "exact"), ("lammps", "stock"), ("liggghts", "stock")):
        if spec.system.dimension == 3 and model == "stock":
            continue  # a 3D slab has the exact LAMMPS deck only (the others refuse it: tests/threed)
        rundir = render.generate(spec, tmp_path / f"{engine}-{model}", engine=engine, model=model)
        found = lint(rundir)
        assert not fails(found, strict=True), [str(f) for f in found]
