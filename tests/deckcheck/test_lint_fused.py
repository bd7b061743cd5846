"""`shakerdeck lint` knows the plugin's fix shaker/integrate: an integrator (double integration), a 2D constraint
(no enforce2d warning), a mover of its wiggle group (moved atoms integrated) and a source of gravity and drive."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.lint_decks import GOOD_LAMMPS, line_of, make_deckdir, only, planted

from shakerdeck.deck.render import generate
from shakerdeck.deckcheck import lint_deck
from shakerdeck.deckcheck.facts import gather
from shakerdeck.specification.schema import load_spec, with_overrides

ROOT = Path(__file__).resolve().parents[2]
FUSED = "fix             int grains shaker/integrate gravity 981"
GOOD_FUSED = GOOD_LAMMPS.replace(
    "fix             grav grains gravity 981 vector 0 -1 0\nfix             int grains nve/sphere\n"
    "fix             e2d all enforce2d\n",
    FUSED + "\n",
).replace(
    "fix             shake walls move wiggle 4.0 0.0 NULL 0.1 units box",
    f"unfix           int\n{FUSED} wiggle walls x 4.0 0.1",
)


@pytest.fixture
def deckdir(tmp_path: Path) -> Path:
    return make_deckdir(tmp_path)


def test_fused_deck_passes(deckdir: Path) -> None:
    assert "enforce2d" not in GOOD_FUSED and "move" not in GOOD_FUSED
    problems, _ = planted(deckdir, "fix             int", "fix             int", base=GOOD_FUSED)
    assert problems == []


def test_fused_deck_tells_gravity_drive_and_heavy_walls(deckdir: Path) -> None:
    planted(deckdir, "fix             int", "fix             int", base=GOOD_FUSED)
    facts = gather(deckdir / "in.lammps")
    assert facts.gravity == 981.0
    assert facts.drive_speed == pytest.approx(2 * 3.141592653589793 * 4.0 / 0.1)
    assert facts.heavy_types() == frozenset({2})


def test_fused_fix_and_nve_sphere_integrate_twice(deckdir: Path) -> None:
    problems, text = planted(
        deckdir, FUSED + "\n", FUSED + "\nfix             int2 grains nve/sphere\n", base=GOOD_FUSED
    )
    # int2 stays in effect when int is redefined with its drive: both definitions overlap it
    assert [(p.rule, p.line) for p in problems] == [
        ("double-integration", line_of(text, "int2")),
        ("double-integration", line_of(text, "wiggle walls")),
    ]


def test_wiggle_group_integrated_by_another_fix(deckdir: Path) -> None:
    problems, text = planted(
        deckdir, FUSED + "\n", FUSED + "\nfix             wint walls nve/sphere\n", base=GOOD_FUSED
    )
    p = only(problems, "move-integrated")
    assert p.line == line_of(text, "wiggle walls") and "wint" in p.message


def test_wiggle_group_inside_the_fix_group(deckdir: Path) -> None:
    problems, text = planted(
        deckdir,
        f"{FUSED} wiggle walls",
        "fix             int all shaker/integrate gravity 981 wiggle walls",
        base=GOOD_FUSED,
    )
    p = only(problems, "move-integrated")
    assert p.line == line_of(text, "wiggle walls")


@pytest.mark.parametrize("overrides", [{}, {"side": "smooth", "bottom": "smooth"}, {"rotation": False}])
def test_generated_fused_deck_lints_clean(tmp_path: Path, overrides: dict[str, object]) -> None:
    spec = with_overrides(load_spec(ROOT / "examples" / "tiny.toml"), {"integrator": "fused", **overrides})
    rundir = generate(spec, tmp_path / "run")
    assert lint_deck(rundir / "in.lammps", env={}) == []
