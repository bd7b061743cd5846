"""`shakerdeck lint`: one planted defect per rule on a correct hand-written deck, which itself passes."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from shakerdeck.cli import main
from shakerdeck.deck.lint.linter import _Linter, engine_parse, lint, lint_deck
from shakerdeck.run.plugin import plugin_path

R_MIN, R_MAX = 0.6, 0.9
DENSITY = 2.0


def write_data(path: Path) -> None:
    """A small 2D box: a bottom and two side walls of type-2 particles, a few rows of type-1 grains."""
    atoms = []

    def add(t: int, r: float, x: float, y: float) -> None:
        atoms.append((len(atoms) + 1, t, 2 * r, DENSITY, x, y, 0.0))

    for k in range(13):
        add(2, 0.8, 1.6 * k, 0.0)
    for k in range(1, 20):
        add(2, 0.8, 0.0, 1.6 * k)
        add(2, 0.8, 19.2, 1.6 * k)
    radii = [R_MIN, R_MAX, 0.7, 0.8]
    n = 0
    for row in range(4):
        for col in range(8):
            add(1, radii[n % 4], 2.0 + 2.0 * col, 2.0 + 2.0 * row)
            n += 1
    lines = ["hand-written test box", "", f"{len(atoms)} atoms", "2 atom types", "",
             "-5 25 xlo xhi", "-5 60 ylo yhi", "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    lines += [" ".join(f"{v:g}" for v in a) for a in atoms]
    path.write_text("\n".join(lines) + "\n")


GOOD_LAMMPS = """\
# a correct hand-written deck of a shaken 2D box
plugin load {plugin}
units           cgs
dimension       2
atom_style      sphere
boundary        f f p
read_data       box.data
set             type 1 density 2.0
set             type 2 density 2.0
group           grains type 1
group           walls type 2
variable        dt equal 2.0e-5
comm_modify     vel yes
pair_style      gran/hertz/viscoelastic wall walls
pair_coeff      * * 1e8 0.0 1e-4 1e3 0.5
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
timestep        ${{dt}}
fix             grav grains gravity 981 vector 0 -1 0
fix             int grains nve/sphere
fix             e2d all enforce2d
region          top block 0 20 0 50 INF INF &
                units box
run             100
fix             shake walls move wiggle 4.0 0.0 NULL 0.1 units box
dump            d1 grains custom 100 dumps/dump.avg.txt id type x y z vx vy vz radius
run             100
"""

GOOD_LIGGGHTS = """\
# a correct hand-written LIGGGHTS 3.8 deck
units           cgs
dimension       2
atom_style      granular
atom_modify     map array
boundary        f f p
newton          off
communicate     single vel yes
read_data       box.data
set             type 1 density 2.0
set             type 2 density 2.0
group           grains type 1
group           walls type 2
fix             m1 all property/global youngsModulus peratomtype 1e8 1e8
fix             m2 all property/global poissonsRatio peratomtype 0.0 0.0
fix             m3 all property/global coefficientRestitution peratomtypepair 2 0.7 0.7 0.7 0.7
fix             m4 all property/global coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5
pair_style      gran model hertz tangential history
pair_coeff      * *
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
timestep        2e-5
fix             int grains nve/sphere
fix             grav grains gravity 981 vector 0 -1 0
fix             e2d all enforce2d
fix             shake walls move wiggle 4.0 0.0 0.0 0.1 units box
dump            d1 grains custom 100 dumps/dump.avg.txt id type x y z vx vy vz radius
run             100
"""


@pytest.fixture
def deckdir(tmp_path: Path) -> Path:
    write_data(tmp_path / "box.data")
    (tmp_path / "dumps").mkdir()
    return tmp_path


def write_deck(folder: Path, text: str, name: str = "in.lammps") -> Path:
    path = folder / name
    path.write_text(text.replace("{plugin}", str(plugin_path())) if "{plugin}" in text else text)
    return path


def good_lammps() -> str:
    return GOOD_LAMMPS.replace("{{", "{").replace("}}", "}")


def line_of(text: str, needle: str) -> int:
    """1-based line of the first line containing ``needle``."""
    return next(k for k, ln in enumerate(text.splitlines(), 1) if needle in ln)


def planted(deckdir: Path, old: str, new: str, *, base: str | None = None, name: str = "in.lammps",
            **kw: object) -> tuple[list, str]:
    base = good_lammps() if base is None else base
    assert old in base, old
    text = base.replace(old, new, 1)
    path = write_deck(deckdir, text, name)
    return lint_deck(path, env={}, **kw), text.replace("{plugin}", str(plugin_path()))


def only(problems: list, rule: str) -> object:
    assert [p.rule for p in problems] == [rule], [str(p) for p in problems]
    return problems[0]


# ------------------------------------------------------------------------------------------------------------


def test_correct_deck_passes_including_engine_check(deckdir: Path) -> None:
    path = write_deck(deckdir, good_lammps())
    assert lint_deck(path, env={}) == []
    assert engine_parse(path) == []
    assert main(["lint", str(path), "--engine-check"]) == 0


def test_region_without_units_box(deckdir: Path) -> None:
    problems, text = planted(deckdir, "INF INF &\n                units box", "INF INF # units box")
    p = only(problems, "units-box")
    assert p.line == line_of(text, "region")


def test_lattice_units_are_fine_after_an_explicit_lattice(deckdir: Path) -> None:
    problems, _ = planted(deckdir, "INF INF &\n                units box", "INF INF",
                          base=good_lammps().replace("timestep ", "lattice         sq 1.0\ntimestep ", 1))
    assert problems == []


def test_fix_move_without_units_box(deckdir: Path) -> None:
    problems, text = planted(deckdir, "0.1 units box", "0.1")
    assert only(problems, "units-box").line == line_of(text, "fix             shake")


def test_moved_group_also_integrated(deckdir: Path) -> None:
    problems, text = planted(deckdir, "fix             int grains nve/sphere", "fix             int all nve/sphere")
    assert only(problems, "move-integrated").line == line_of(text, "fix             shake")


def test_moved_group_excluded_by_subtract_is_fine(deckdir: Path) -> None:
    problems, _ = planted(deckdir, "fix             int grains nve/sphere",
                          "group           free subtract all walls\nfix             int free nve/sphere")
    assert problems == []


def test_comm_vel_missing(deckdir: Path) -> None:
    problems, text = planted(deckdir, "comm_modify     vel yes\n", "")
    assert only(problems, "comm-vel").line == line_of(text, "pair_style")


def test_enforce2d_missing(deckdir: Path) -> None:
    problems, text = planted(deckdir, "fix             e2d all enforce2d\n", "")
    assert only(problems, "enforce2d").line == line_of(text, "dimension")


def test_timestep_too_large(deckdir: Path) -> None:
    problems, text = planted(deckdir, "variable        dt equal 2.0e-5", "variable        dt equal 2.0e-4")
    p = only(problems, "timestep")
    assert p.line == line_of(text, "timestep")
    # the shortest contact: two of the smallest grains at twice the wall speed, t_c = 2.87 (m²/(R E*² v))^(1/5)
    m = 4 / 3 * math.pi * R_MIN**3 * DENSITY
    v = 2 * 2 * math.pi * 4.0 / 0.1
    tc = 2.87 * ((m / 2) ** 2 / ((R_MIN / 2) * (1e8 / 2) ** 2 * v)) ** 0.2
    assert f"{tc:.3g}" in p.message


def test_contact_time_estimate_matches_formula(deckdir: Path) -> None:
    path = write_deck(deckdir, good_lammps())
    linter = _Linter(path, engine=None, manifest=None, env={})
    linter.run()
    v = 500.0
    m = 4 / 3 * math.pi * R_MIN**3 * DENSITY
    expect = 2.87 * ((m / 2) ** 2 / ((R_MIN / 2) * (1e8 / 2) ** 2 * v)) ** 0.2
    tc, _ = linter.shortest_contact(v)
    assert tc == pytest.approx(expect, rel=2e-3)


def test_skin_too_small(deckdir: Path) -> None:
    problems, text = planted(deckdir, "neighbor        0.3 bin", "neighbor        0.05 bin")
    assert only(problems, "skin").line == line_of(text, "neighbor")


def test_skin_too_small_for_check_no(deckdir: Path) -> None:
    problems, text = planted(deckdir, "delay 0 every 1 check yes", "delay 0 every 100 check no")
    assert only(problems, "skin").line == line_of(text, "neigh_modify")


def test_plugin_not_loaded(deckdir: Path) -> None:
    problems, text = planted(deckdir, "plugin load {plugin}\n", "")
    assert only(problems, "plugin").line == line_of(text, "pair_style")
    # LAMMPS_PLUGIN_PATH pointing at the plugin's folder makes it loadable
    path = deckdir / "in.lammps"
    assert lint_deck(path, env={"LAMMPS_PLUGIN_PATH": str(plugin_path().parent)}) == []


def test_dump_lacks_analysis_columns(deckdir: Path) -> None:
    problems, text = planted(deckdir, "id type x y z vx", "id type x y vx")
    p = only(problems, "dump-columns")
    assert p.line == line_of(text, "dump ") and "z" in p.message


def test_manifest_dump_needs_radius(deckdir: Path) -> None:
    manifest = {"dump": {"file": "dumps/dump.avg.txt",
                         "columns": ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]}}
    problems, text = planted(deckdir, "vz radius", "vz", manifest=manifest)
    p = only(problems, "dump-columns")
    assert "radius" in p.message and p.line == line_of(text, "dump ")


def test_every_problem_reported_at_once(deckdir: Path) -> None:
    text = good_lammps().replace("comm_modify     vel yes\n", "").replace(
        "fix             e2d all enforce2d\n", "").replace("0.1 units box", "0.1")
    path = write_deck(deckdir, text)
    rules = sorted(p.rule for p in lint_deck(path, env={}))
    assert rules == ["comm-vel", "enforce2d", "units-box"]
    assert main(["lint", str(path)]) == 1


def test_engine_check_reports_lammps_error_line(deckdir: Path) -> None:
    problems, text = planted(deckdir, "gravity 981", "gravityy 981")
    assert problems == []   # statically fine
    found = engine_parse(deckdir / "in.lammps")
    p = only(found, "engine")
    assert p.line == line_of(text, "gravityy")
    assert p.message.startswith("ERROR") and "gravityy" in p.message


def test_engine_check_leaves_outputs_alone(deckdir: Path) -> None:
    path = write_deck(deckdir, good_lammps())
    dump = deckdir / "dumps" / "dump.avg.txt"
    dump.write_text("precious\n")
    assert lint(path, engine_check=True, env={}) == []
    assert dump.read_text() == "precious\n"


# ------------------------------------------------------------------------------------------------------------
# LIGGGHTS rules


def test_liggghts_deck_passes(deckdir: Path) -> None:
    path = write_deck(deckdir, GOOD_LIGGGHTS, "in.liggghts")
    assert lint_deck(path, env={}) == []
    if shutil.which("liggghts"):
        assert engine_parse(path, engine="liggghts") == []


def test_liggghts_needs_communicate_vel(deckdir: Path) -> None:
    problems, text = planted(deckdir, "communicate     single vel yes\n", "", base=GOOD_LIGGGHTS,
                             name="in.liggghts")
    assert only(problems, "liggghts-comm").line == line_of(text, "pair_style")


def test_liggghts_rejects_comm_modify(deckdir: Path) -> None:
    problems, text = planted(deckdir, "communicate     single vel yes", "comm_modify     vel yes",
                             base=GOOD_LIGGGHTS, name="in.liggghts")
    assert only(problems, "liggghts-comm").line == line_of(text, "comm_modify")


def test_liggghts_history_needs_newton_off(deckdir: Path) -> None:
    problems, text = planted(deckdir, "newton          off\n", "", base=GOOD_LIGGGHTS, name="in.liggghts")
    assert only(problems, "liggghts-newton").line == line_of(text, "pair_style")
    # without shear history, newton may stay on
    problems, _ = planted(deckdir, "newton          off\n", "",
                          base=GOOD_LIGGGHTS.replace("tangential history", "tangential no_history"),
                          name="in.liggghts")
    assert problems == []


def test_liggghts_insertion_refuses_2d(deckdir: Path) -> None:
    problems, text = planted(deckdir, "run             100",
                             "fix             ins grains insert/pack seed 123 distributiontemplate pdd\n"
                             "run             100", base=GOOD_LIGGGHTS, name="in.liggghts")
    assert only(problems, "liggghts-2d").line == line_of(text, "insert/pack")


def test_included_file_problems_carry_its_name_and_line(deckdir: Path) -> None:
    (deckdir / "material.in").write_text("# material\npair_style      gran/hertz/viscoelastic wall walls\n"
                                         "pair_coeff      * * 1e8 0.0 1e-4 1e3 0.5\n")
    text = good_lammps().replace("comm_modify     vel yes\n", "").replace(
        "pair_style      gran/hertz/viscoelastic wall walls\npair_coeff      * * 1e8 0.0 1e-4 1e3 0.5\n",
        "include         material.in\n")
    path = write_deck(deckdir, text)
    p = only(lint_deck(path, env={}), "comm-vel")
    assert (p.file.name, p.line) == ("material.in", 2)
    assert engine_parse(path) != []   # LAMMPS agrees: the granular pair style needs ghost velocities


def test_run_directory_target_and_bad_target(deckdir: Path, tmp_path: Path) -> None:
    write_deck(deckdir, good_lammps())
    assert lint(deckdir, env={}) == []
    assert main(["lint", str(tmp_path / "nope")]) == 2
