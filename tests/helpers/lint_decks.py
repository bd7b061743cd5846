"""Hand-written decks for the lint tests: a correct LAMMPS and LIGGGHTS deck of a small shaken 2D box, and
helpers that plant one defect and lint the result."""

from __future__ import annotations

from pathlib import Path

from shakerdeck.deckcheck import Finding, lint_deck
from shakerdeck.plugins import plugin_path

R_MIN, R_MAX = 0.6, 0.9
DENSITY = 2.0
Y_REDUCED = 1e8  # dyn/cm², the pair_coeff of GOOD_LAMMPS (nu = 0)
WIGGLE = (4.0, 0.1)  # amplitude (cm) and period (s) of GOOD_LAMMPS's fix move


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
    lines = [
        "hand-written test box",
        "",
        f"{len(atoms)} atoms",
        "2 atom types",
        "",
        "-5 25 xlo xhi",
        "-5 60 ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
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
timestep        ${dt}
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


def make_deckdir(folder: Path) -> Path:
    """``folder`` with the test box's data file and a ``dumps/`` folder."""
    write_data(folder / "box.data")
    (folder / "dumps").mkdir(exist_ok=True)
    return folder


def write_deck(folder: Path, text: str, name: str = "in.lammps") -> Path:
    """Write ``text`` (``{plugin}``: the built plugin's path) as deck ``name`` in ``folder``."""
    path = folder / name
    path.write_text(text.replace("{plugin}", str(plugin_path())))
    return path


def line_of(text: str, needle: str) -> int:
    """1-based line of the first line containing ``needle``."""
    return next(k for k, ln in enumerate(text.splitlines(), 1) if needle in ln)


def planted(
    deckdir: Path, old: str, new: str, *, base: str = GOOD_LAMMPS, name: str = "in.lammps", **kw: object
) -> tuple[list[Finding], str]:
    """Lint ``base`` with its first ``old`` replaced by ``new``: the findings and the deck text."""
    assert old in base, old
    text = base.replace(old, new, 1)
    path = write_deck(deckdir, text, name)
    return lint_deck(path, env={}, **kw), path.read_text()  # type: ignore[arg-type]


def only(findings: list[Finding], rule: str) -> Finding:
    """The one finding of ``findings``, which must be of ``rule``."""
    assert [f.rule for f in findings] == [rule], [str(f) for f in findings]
    return findings[0]
