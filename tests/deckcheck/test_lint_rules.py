"""`shakerdeck lint` rules: one planted defect per rule on a correct hand-written deck, which itself passes."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from helpers.lint_decks import (
    DENSITY,
    GOOD_LAMMPS,
    GOOD_LIGGGHTS,
    R_MIN,
    WIGGLE,
    Y_REDUCED,
    line_of,
    make_deckdir,
    only,
    planted,
    write_deck,
)

from shakerdeck.deckcheck import RULES, Severity, lint_deck
from shakerdeck.deckcheck.contact_time import shortest_contact
from shakerdeck.deckcheck.facts import gather
from shakerdeck.plugins import plugin_path

UNITS_BOX = "INF INF &\n                units box"
GOOD_LAMMPS_WITH_LATTICE = GOOD_LAMMPS.replace("timestep ", "lattice         sq 1.0\ntimestep ", 1)


@pytest.fixture
def deckdir(tmp_path: Path) -> Path:
    return make_deckdir(tmp_path)


def hertz_tc(m1: float, m2: float, r1: float, r2: float, y_reduced: float, v: float) -> float:
    """Hertz contact time written out: 2.87 (m_eff² / (R_eff E*² v))^(1/5), E* = Y*/2."""
    m_eff, r_eff = m1 * m2 / (m1 + m2), r1 * r2 / (r1 + r2)
    return 2.87 * (m_eff**2 / (r_eff * (y_reduced / 2) ** 2 * v)) ** 0.2


def test_severities_follow_the_issue() -> None:
    expect = {
        "double-integration": "error",
        "move-integrated": "error",
        "timestep": "error",
        "plugin": "error",
        "comm-vel": "error",
        "engine": "error",
        "units-box": "warning",
        "skin": "warning",
        "dump-atom": "info",
        "dump-columns": "info",
    }
    assert {name: str(RULES[name].severity) for name in expect} == expect
    assert all(rule.doc and "\n" not in rule.doc for rule in RULES.values())


# ------------------------------------------------------------------------------------------------------------
# units-box: only after a lattice command


def test_no_units_box_without_a_lattice_command_is_fine(deckdir: Path) -> None:
    # the default lattice is `none 1.0`: lattice units are box units
    problems, _ = planted(deckdir, UNITS_BOX, "INF INF")
    assert problems == []
    problems, _ = planted(deckdir, "0.1 units box", "0.1")
    assert problems == []


def test_region_without_units_box_after_a_lattice_is_a_warning(deckdir: Path) -> None:
    base = GOOD_LAMMPS_WITH_LATTICE
    problems, text = planted(deckdir, UNITS_BOX, "INF INF", base=base)
    p = only(problems, "units-box")
    assert p.line == line_of(text, "region") and p.severity is Severity.WARNING
    assert f"line {line_of(text, 'lattice')}" in p.message


def test_region_in_box_coordinates_without_units_box_after_a_lattice_is_a_warning(deckdir: Path) -> None:
    # every distance an immediate expression of the box bounds (issue 27): still lattice units
    problems, text = planted(
        deckdir,
        "region          top block 0 20 0 50 INF INF &\n                units box",
        "region          top block $(xlo+0.5) $(xhi-0.5) $(ylo) $(yhi) INF INF",
        base=GOOD_LAMMPS_WITH_LATTICE,
    )
    p = only(problems, "units-box")
    assert p.line == line_of(text, "region") and p.severity is Severity.WARNING


def test_fix_move_without_units_box_after_a_lattice_is_a_warning(deckdir: Path) -> None:
    problems, text = planted(deckdir, "0.1 units box", "0.1", base=GOOD_LAMMPS_WITH_LATTICE)
    p = only(problems, "units-box")
    assert p.line == line_of(text, "fix             shake") and p.severity is Severity.WARNING


def test_units_lattice_said_explicitly_or_lattice_reset_to_none_is_fine(deckdir: Path) -> None:
    problems, _ = planted(deckdir, UNITS_BOX, "INF INF units lattice", base=GOOD_LAMMPS_WITH_LATTICE)
    assert problems == []
    reset = GOOD_LAMMPS_WITH_LATTICE.replace("region ", "lattice         none 1.0\nregion ", 1)
    problems, _ = planted(deckdir, UNITS_BOX, "INF INF", base=reset)
    assert problems == []
    # a `none` lattice with another scale does set a spacing
    scaled = GOOD_LAMMPS_WITH_LATTICE.replace("lattice         sq 1.0", "lattice         none 2.0")
    problems, _ = planted(deckdir, UNITS_BOX, "INF INF", base=scaled)
    assert only(problems, "units-box")


# ------------------------------------------------------------------------------------------------------------
# integration


def test_moved_group_also_integrated(deckdir: Path) -> None:
    problems, text = planted(deckdir, "fix             int grains nve/sphere", "fix             int all nve/sphere")
    p = only(problems, "move-integrated")
    assert p.line == line_of(text, "fix             shake") and p.severity is Severity.ERROR


def test_moved_group_excluded_by_subtract_is_fine(deckdir: Path) -> None:
    problems, _ = planted(
        deckdir,
        "fix             int grains nve/sphere",
        "group           free subtract all walls\nfix             int free nve/sphere",
    )
    assert problems == []


def test_same_group_integrated_twice(deckdir: Path) -> None:
    problems, text = planted(deckdir, "fix             e2d", "fix             int2 grains nve/sphere\nfix   e2d")
    p = only(problems, "double-integration")
    assert p.line == line_of(text, "int2") and p.severity is Severity.ERROR
    assert f"line {line_of(text, 'fix             int grains')}" in p.message


def test_overlapping_type_groups_integrated_twice(deckdir: Path) -> None:
    # `mixed` holds the grains (integrated by `int`) and the walls (moved by `shake`)
    problems, text = planted(
        deckdir, "fix             e2d", "group           mixed type 1 2\nfix             int2 mixed nve\nfix   e2d"
    )
    assert sorted((p.rule, p.line) for p in problems) == sorted(
        [("double-integration", line_of(text, "int2")), ("move-integrated", line_of(text, "fix             shake"))]
    )


def test_replaced_or_unfixed_integrator_is_not_double(deckdir: Path) -> None:
    # a fix with the same ID replaces the old one
    problems, _ = planted(deckdir, "fix             e2d", "fix             int grains nve/sphere\nfix   e2d")
    assert problems == []
    problems, _ = planted(
        deckdir, "fix             e2d", "unfix           int\nfix             int2 grains nve/sphere\nfix   e2d"
    )
    assert problems == []


TWO_TYPES = """\
units           cgs
atom_style      sphere
region          box block 0 10 0 10 0 10
create_box      3 box
create_atoms    1 random 20 4711 box
create_atoms    2 random 20 4712 box
comm_modify     vel yes
pair_style      granular
pair_coeff      * * hertz/material 1e8 0.3 0.3 tangential linear_history 0.857 1.0 0.5 damping tsuji
region          low block 0 10 0 10 0 3
region          high block 0 10 0 10 7 10
{groups}
fix             a {a} nve/sphere
fix             b {b} nve/sphere
run             10
"""


@pytest.mark.parametrize(
    ("groups", "a", "b", "double"),
    [
        ("", "all", "all", True),  # the issue's example
        ("group one type 1", "one", "all", True),
        ("group one type 1\ngroup two type 2", "one", "two", False),
        ("group one type 1\ngroup both type 1 2", "both", "one", True),
        ("group one type 1\ngroup some type 1*2\ngroup x intersect some one", "x", "one", True),
        ("group one type 1\ngroup two type 2\ngroup u union one two", "u", "two", True),
        ("group one type 1\ngroup rest subtract all one", "rest", "one", False),
        ("group low region low", "low", "all", True),
        ("group low region low\ngroup rest subtract all low", "rest", "low", False),
        ("group low region low\ngroup sub intersect low all", "sub", "low", True),
        ("group low region low\ngroup high region high", "low", "high", None),  # cannot be decided
        ("group low region low\ngroup one type 1", "low", "one", None),
        ("group ids id 1:10\ngroup one type 1", "ids", "one", None),
        ("group ids id 1:10\ngroup rest subtract all ids", "rest", "ids", False),
        ("group one type 1\ngroup one type 2\ngroup two type 2", "one", "two", True),  # `group` adds atoms
        ("group e empty", "e", "all", False),
    ],
)
def test_double_integration_from_group_overlap(
    tmp_path: Path, groups: str, a: str, b: str, double: bool | None
) -> None:
    path = write_deck(tmp_path, TWO_TYPES.format(groups=groups, a=a, b=b))
    rules = [p.rule for p in lint_deck(path, env={})]
    # undecidable overlaps say nothing, like disjoint ones
    assert rules == (["double-integration"] if double else [])


def test_moved_group_and_integrators_need_both_active(deckdir: Path) -> None:
    problems, _ = planted(
        deckdir, "fix             shake walls move", "unfix           int\nfix             shake walls move"
    )
    assert problems == []  # `int` (grains) is gone before walls move; grains and walls are disjoint anyway


# ------------------------------------------------------------------------------------------------------------
# communication, 2D, plugin


def test_comm_vel_missing(deckdir: Path) -> None:
    problems, text = planted(deckdir, "comm_modify     vel yes\n", "")
    assert only(problems, "comm-vel").line == line_of(text, "pair_style")


def test_enforce2d_missing(deckdir: Path) -> None:
    problems, text = planted(deckdir, "fix             e2d all enforce2d\n", "")
    p = only(problems, "enforce2d")
    assert p.line == line_of(text, "dimension") and p.severity is Severity.WARNING


def test_plugin_not_loaded(deckdir: Path) -> None:
    problems, text = planted(deckdir, "plugin load {plugin}\n", "")
    assert only(problems, "plugin").line == line_of(text, "pair_style")
    # LAMMPS_PLUGIN_PATH pointing at the plugin's folder makes it loadable
    assert lint_deck(deckdir / "in.lammps", env={"LAMMPS_PLUGIN_PATH": str(plugin_path().parent)}) == []


def test_plugin_loaded_after_the_pair_style_or_missing_file(deckdir: Path) -> None:
    problems, text = planted(deckdir, "plugin load {plugin}\n", "")
    text = text.replace("neighbor ", f"plugin load {plugin_path()}\nneighbor ", 1)
    path = write_deck(deckdir, text)
    assert only(lint_deck(path, env={}), "plugin").line == line_of(text, "pair_style")
    problems, text = planted(deckdir, "plugin load {plugin}", "plugin load nowhere/none.so")
    assert sorted((p.rule, p.line) for p in problems) == [
        ("plugin", line_of(text, "plugin load")),
        ("plugin", line_of(text, "pair_style")),
    ]


def test_included_file_problems_carry_its_name_and_line(deckdir: Path) -> None:
    (deckdir / "material.in").write_text(
        "# material\npair_style      gran/hertz/viscoelastic wall walls\npair_coeff      * * 1e8 0.0 1e-4 1e3 0.5\n"
    )
    problems, _ = planted(
        deckdir,
        "comm_modify     vel yes\npair_style      gran/hertz/viscoelastic wall walls\n"
        "pair_coeff      * * 1e8 0.0 1e-4 1e3 0.5\n",
        "include         material.in\n",
    )
    p = only(problems, "comm-vel")
    assert (p.file.name, p.line) == ("material.in", 2)


def test_variable_after_a_missing_include_is_unknown_not_undefined(deckdir: Path) -> None:
    problems, text = planted(deckdir, "variable        dt equal 2.0e-5", "include         settings.in")
    assert [(p.rule, p.severity) for p in problems] == [
        ("include", Severity.WARNING),
        ("undefined-variable", Severity.WARNING),
    ]
    p = problems[1]
    assert p.line == line_of(text, "timestep") and "include settings.in" in p.message
    assert f"line {line_of(text, 'include')}" in p.message
    # without the include the same use is an error
    problems, _ = planted(deckdir, "variable        dt equal 2.0e-5", "")
    assert only(problems, "undefined-variable").severity is Severity.ERROR


# ------------------------------------------------------------------------------------------------------------
# time step and skin


def test_timestep_too_large(deckdir: Path) -> None:
    problems, text = planted(deckdir, "variable        dt equal 2.0e-5", "variable        dt equal 2.0e-4")
    p = only(problems, "timestep")
    assert p.line == line_of(text, "timestep") and p.severity is Severity.ERROR
    # the shortest contact: two of the smallest grains at twice the wall's velocity amplitude
    m = 4 / 3 * math.pi * R_MIN**3 * DENSITY
    v = 2 * 2 * math.pi * WIGGLE[0] / WIGGLE[1]
    assert f"{hertz_tc(m, m, R_MIN, R_MIN, Y_REDUCED, v):.3g}" in p.message


def test_contact_time_estimate_matches_formula(deckdir: Path) -> None:
    facts = gather(write_deck(deckdir, GOOD_LAMMPS), env={})
    m = 4 / 3 * math.pi * R_MIN**3 * DENSITY
    tc, where = shortest_contact(facts.particles, facts.material, 500.0)
    assert tc == pytest.approx(hertz_tc(m, m, R_MIN, R_MIN, Y_REDUCED, 500.0), rel=2e-3)
    assert "types 1-1" in where


def test_hooke_contact_time_is_half_a_period(tmp_path: Path) -> None:
    kn = 2000.0
    text = (
        f"units lj\natom_style sphere\nregion b block 0 5 0 5 0 5\ncreate_box 1 b\nset type 1 diameter 1.0\n"
        f"set type 1 density 1.0\npair_style gran/hooke/history {kn} NULL 50.0 NULL 0.5 0\npair_coeff * *\n"
    )
    facts = gather(write_deck(tmp_path, text), env={})
    m = math.pi / 6
    tc, _ = shortest_contact(facts.particles, facts.material, 1.0)
    assert tc == pytest.approx(math.pi * math.sqrt(m / 2 / kn), rel=1e-12)


def test_small_skin_with_checks_every_step_is_fine(deckdir: Path) -> None:
    # LAMMPS rebuilds as soon as an atom moved half the skin: a small skin costs speed, not correctness
    problems, _ = planted(deckdir, "neighbor        0.3 bin", "neighbor        0.05 bin")
    assert problems == []


def test_skin_too_small_for_the_checks_every_ten_steps(deckdir: Path) -> None:
    # 10 steps of 2e-5 s at twice the wall's 251 cm/s: 0.1 cm, more than half of 0.05 cm
    problems, text = planted(
        deckdir,
        "neighbor        0.3 bin\nneigh_modify    delay 0 every 1 check yes",
        "neighbor        0.05 bin\nneigh_modify    delay 0 every 10 check yes",
    )
    p = only(problems, "skin")
    assert p.line == line_of(text, "neigh_modify") and p.severity is Severity.WARNING
    assert "0.101 cm" in p.message and "twice the `fix move` speed" in p.message


def test_skin_too_small_for_check_no(deckdir: Path) -> None:
    problems, text = planted(deckdir, "delay 0 every 1 check yes", "delay 0 every 100 check no")
    assert only(problems, "skin").line == line_of(text, "neigh_modify")


# ------------------------------------------------------------------------------------------------------------
# dumps


def test_dump_lacks_analysis_columns(deckdir: Path) -> None:
    problems, text = planted(deckdir, "id type x y z vx", "id type x y vx")
    p = only(problems, "dump-columns")
    assert p.line == line_of(text, "dump ") and "z" in p.message and p.severity is Severity.INFO


def test_manifest_dump_needs_radius(deckdir: Path) -> None:
    manifest = {
        "dump": {"file": "dumps/dump.avg.txt", "columns": ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]}
    }
    problems, text = planted(deckdir, "vz radius", "vz", manifest=manifest)
    p = only(problems, "dump-columns")
    assert "radius" in p.message and p.line == line_of(text, "dump ")


def test_dump_atom_is_info(deckdir: Path) -> None:
    problems, text = planted(
        deckdir, "custom 100 dumps/dump.avg.txt id type x y z vx vy vz radius", "atom 100 dumps/dump.atom"
    )
    p = only(problems, "dump-atom")
    assert p.line == line_of(text, "dump ") and p.severity is Severity.INFO


def test_every_problem_reported_at_once_in_deck_order(deckdir: Path) -> None:
    text = (
        GOOD_LAMMPS_WITH_LATTICE.replace("comm_modify     vel yes\n", "")
        .replace("fix             e2d all enforce2d\n", "")
        .replace("0.1 units box", "0.1")
    )
    problems = lint_deck(write_deck(deckdir, text), env={})
    assert [p.rule for p in problems] == ["enforce2d", "comm-vel", "units-box"]
    assert [p.line for p in problems] == sorted(p.line for p in problems)


# ------------------------------------------------------------------------------------------------------------
# LIGGGHTS rules


def test_liggghts_deck_passes(deckdir: Path) -> None:
    assert lint_deck(write_deck(deckdir, GOOD_LIGGGHTS, "in.liggghts"), env={}) == []


def test_liggghts_needs_communicate_vel(deckdir: Path) -> None:
    problems, text = planted(deckdir, "communicate     single vel yes\n", "", base=GOOD_LIGGGHTS, name="in.liggghts")
    assert only(problems, "liggghts-comm").line == line_of(text, "pair_style")


def test_liggghts_rejects_comm_modify(deckdir: Path) -> None:
    problems, text = planted(
        deckdir, "communicate     single vel yes", "comm_modify     vel yes", base=GOOD_LIGGGHTS, name="in.liggghts"
    )
    assert only(problems, "liggghts-comm").line == line_of(text, "comm_modify")


def test_liggghts_history_needs_newton_off(deckdir: Path) -> None:
    problems, text = planted(deckdir, "newton          off\n", "", base=GOOD_LIGGGHTS, name="in.liggghts")
    assert only(problems, "liggghts-newton").line == line_of(text, "pair_style")
    # without shear history, newton may stay on
    problems, _ = planted(
        deckdir,
        "newton          off\n",
        "",
        base=GOOD_LIGGGHTS.replace("tangential history", "tangential no_history"),
        name="in.liggghts",
    )
    assert problems == []


def test_liggghts_insertion_refuses_2d(deckdir: Path) -> None:
    problems, text = planted(
        deckdir,
        "run             100",
        "fix             ins grains insert/pack seed 123 distributiontemplate pdd\nrun             100",
        base=GOOD_LIGGGHTS,
        name="in.liggghts",
    )
    assert only(problems, "liggghts-2d").line == line_of(text, "insert/pack")


def test_liggghts_timestep_uses_per_type_moduli(deckdir: Path) -> None:
    problems, text = planted(
        deckdir, "timestep        2e-5", "timestep        2e-4", base=GOOD_LIGGGHTS, name="in.liggghts"
    )
    p = only(problems, "timestep")
    assert p.line == line_of(text, "timestep")
    m = 4 / 3 * math.pi * R_MIN**3 * DENSITY
    v = 2 * 2 * math.pi * WIGGLE[0] / WIGGLE[1]
    assert f"{hertz_tc(m, m, R_MIN, R_MIN, 1e8, v):.3g}" in p.message
