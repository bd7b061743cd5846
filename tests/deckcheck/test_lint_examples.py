"""Lint on hand-written decks in the styles of LAMMPS's own granular examples: no errors on valid decks.

Each deck is also parsed by LAMMPS itself (``-skiprun``), so "valid" is LAMMPS's word, not ours.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.lint_decks import line_of, write_deck

from shakerdeck.deckcheck import Severity, engine_parse, lint_deck

# lj units, 3D, `create_box` on a region in default (lattice = box) units, `fix wall/gran`, `fix pour`, `dump atom`
POUR_LJ = """\
# grains poured onto a flat floor
atom_style      sphere
boundary        p p fm
newton          off
comm_modify     vel yes
region          container block -8 8 -8 8 -0.5 20
create_box      1 container
neighbor        0.2 bin
neigh_modify    delay 0
pair_style      gran/hooke/history 2000.0 NULL 50.0 NULL 0.5 0
pair_coeff      * *
timestep        0.001
fix             integrate all nve/sphere
fix             down all gravity 1.0 spherical 0.0 -180.0
fix             floor all wall/gran hooke/history 2000.0 NULL 50.0 NULL 0.5 0 zplane 0.0 2000.0
region          inlet block -6 6 -6 6 12 18
fix             feed all pour 500 1 4767548 vol 0.2 50 region inlet
compute         rot all erotate/sphere
thermo_style    custom step atoms ke c_rot
thermo          1000
thermo_modify   lost ignore norm no
compute_modify  thermo_temp dynamic/dof yes
dump            snap all atom 1000 dump.pour
run             5000
"""

# lj units, 2D bed on a lattice whose bottom row is held fixed; regions in lattice units on purpose
BED_2D_LATTICE = """\
# a 2D bed of grains on a square lattice, bottom row held
dimension       2
atom_style      sphere
boundary        p fm p
comm_modify     vel yes
lattice         sq 0.8
region          box block 0 30 0 20 -0.5 0.5
create_box      2 box
region          bed block 0 30 0 8 -0.5 0.5
create_atoms    1 region bed
set             type 1 diameter 1.0
set             type 1 density 1.0
region          bottom block INF INF INF 1.0 INF INF
group           base region bottom
set             group base type 2
group           flow subtract all base
pair_style      gran/hooke 2000.0 NULL 50.0 NULL 0.5 0
pair_coeff      * *
timestep        0.001
fix             step flow nve/sphere
fix             pull flow gravity 1.0 vector 0 -1 0
fix             hold base setforce 0.0 0.0 0.0
fix             flat all enforce2d
dump            frames all custom 500 dump.bed id type x y z vx vy vz radius
run             1000
"""

# si units, 3D, `pair_style granular` with Hertz/material contacts, `fix wall/gran granular`, `dump custom`
SETTLE_SI = """\
# glass beads settling in a box (SI units)
units           si
atom_style      sphere
boundary        p p f
comm_modify     vel yes
variable        dt equal 1.0e-5
region          box block 0 0.1 0 0.1 0 0.2
create_box      1 box
create_atoms    1 random 100 4321 NULL overlap 0.0055 maxtry 50
set             type 1 diameter 0.005
set             type 1 density 2500
neighbor        0.001 bin
pair_style      granular
pair_coeff      * * hertz/material 1e7 0.5 0.3 tangential linear_history 0.857 1.0 0.5 damping tsuji
timestep        ${dt}
fix             integrate all nve/sphere
fix             down all gravity 9.81 vector 0 0 -1
fix             floor all wall/gran granular hertz/material 1e7 0.5 0.3 tangential linear_history 0.857 1.0 &
                0.5 damping tsuji zplane 0.0 NULL
dump            beads all custom 1000 dump.beads id type x y z vx vy vz radius
run             2000
"""


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        (POUR_LJ, [("dump-atom", "dump ")]),
        (
            BED_2D_LATTICE,
            [
                ("units-box", "region          box"),
                ("units-box", "region          bed"),
                ("units-box", "region          bottom"),
            ],
        ),
        (SETTLE_SI, []),
    ],
    ids=["pour-lj", "bed-2d-lattice", "settle-si"],
)
def test_example_style_decks_have_no_errors(tmp_path: Path, text: str, expect: list[tuple[str, str]]) -> None:
    path = write_deck(tmp_path, text)
    found = lint_deck(path, env={})
    assert not [str(p) for p in found if p.severity is Severity.ERROR]
    assert [(p.rule, p.line) for p in found] == [(rule, line_of(text, needle)) for rule, needle in expect]
    assert engine_parse(path) == []


def test_example_style_checks_still_bite(tmp_path: Path) -> None:
    """The same decks with one real mistake each: the error is found."""
    double = POUR_LJ.replace("fix             down", "fix             again all nve/sphere\nfix             down")
    assert [p.rule for p in lint_deck(write_deck(tmp_path, double), env={}) if p.severity is Severity.ERROR] == [
        "double-integration"
    ]
    coarse = BED_2D_LATTICE.replace("timestep        0.001", "timestep        0.01")
    assert [p.rule for p in lint_deck(write_deck(tmp_path, coarse), env={}) if p.severity is Severity.ERROR] == [
        "timestep"
    ]
    no_comm = SETTLE_SI.replace("comm_modify     vel yes\n", "")
    assert [p.rule for p in lint_deck(write_deck(tmp_path, no_comm), env={})] == ["comm-vel"]
