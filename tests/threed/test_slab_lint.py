"""Lint on 3D decks: the generated slab decks (exact, stock LAMMPS, LIGGGHTS) are clean (no enforce2d finding,
dimension 3 read from the deck, their engine parses them, the LIGGGHTS deck's plate meshes included), and a NULL
component of ``fix move`` that the grains push along (z in 3D; x or y in 2D) is a warning, a NULL z in 2D is
not."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from helpers.slab import slab_spec, tiny_2d

from shakerdeck.deck.render import generate
from shakerdeck.deckcheck.facts import gather
from shakerdeck.deckcheck.runner import lint, lint_deck
from shakerdeck.specification.schema import with_overrides


@pytest.mark.parametrize("integrator", ["fused", "stock"])
def test_generated_slab_decks_are_clean(tmp_path: Path, integrator: str) -> None:
    rundir = generate(slab_spec(integrator=integrator), tmp_path / "R")
    assert [str(f) for f in lint(rundir)] == []


# engine, model, walls.front, run.integrator (only the exact deck has the fused fix)
DECKS = [
    ("lammps", "exact", "rough", "fused"),
    ("lammps", "exact", "smooth", "fused"),
    ("lammps", "exact", "periodic", "fused"),
    ("lammps", "exact", "rough", "stock"),
    ("lammps", "stock", "rough", "stock"),
    ("lammps", "stock", "periodic", "stock"),
    ("lammps", "stock", "smooth", "stock"),
    ("liggghts", "stock", "rough", "stock"),
    ("liggghts", "stock", "periodic", "stock"),
    ("liggghts", "stock", "smooth", "stock"),
]


@pytest.mark.parametrize("engine, model, front, integrator", DECKS)
def test_every_3d_deck_is_clean_and_read_as_3d(
    tmp_path: Path, engine: str, model: str, front: str, integrator: str
) -> None:
    rundir = generate(slab_spec(walls__front=front, integrator=integrator), tmp_path / "R", engine=engine, model=model)
    assert [str(f) for f in lint(rundir)] == []
    deck = rundir / ("in.liggghts" if engine == "liggghts" else "in.lammps")
    facts = gather(deck)
    assert facts.dimension == 3 and facts.dimension_stmt is not None and facts.engine == engine
    # the same deck declared 2D is flagged: the clean result above is the deck's dimension, not a blind rule
    # (the fused fix shaker/integrate keeps a 2D deck's grains in the plane itself: no finding then)
    text = deck.read_text()
    assert text.count("\ndimension       3\n") == 1
    deck.write_text(text.replace("\ndimension       3\n", "\ndimension       2\n"))
    found = [f.rule for f in lint_deck(deck, select=["enforce2d"])]
    assert found == ([] if integrator == "fused" else ["enforce2d"])


@pytest.mark.integration
@pytest.mark.parametrize(
    "engine, model, front, integrator", [d for d in DECKS if d[2] == "rough" or d[1:3] == ("stock", "smooth")]
)
def test_engine_parses_every_3d_deck(tmp_path: Path, engine: str, model: str, front: str, integrator: str) -> None:
    if engine == "liggghts":
        assert shutil.which("liggghts"), "the Debian liggghts binary is needed (make sysdeps)"
    rundir = generate(slab_spec(walls__front=front, integrator=integrator), tmp_path / "R", engine=engine, model=model)
    assert [str(f) for f in lint(rundir, engine_check=True)] == []
    if engine == "liggghts" and front == "smooth":  # the engine read the plates' mesh files: without them it fails
        shutil.rmtree(rundir / "meshes")
        found = [f for f in lint(rundir, engine_check=True) if f.rule == "engine"]
        assert len(found) == 1 and "Cannot open mesh file meshes/plate_front.stl" in found[0].message


@pytest.mark.parametrize(
    "spec, old, new, flagged",
    [
        ("3d", "wiggle 4.0 0.0 0.0 0.1", "wiggle 4.0 0.0 NULL 0.1", "z"),
        ("3d", "wiggle 4.0 0.0 0.0 0.1", "wiggle 4.0 NULL 0.0 0.1", "y"),
        ("2d", "wiggle 4.0 0.0 NULL 0.1", "wiggle 4.0 NULL NULL 0.1", "y"),
        ("2d", "wiggle 4.0 0.0 NULL 0.1", "wiggle 4.0 0.0 NULL 0.1", None),
    ],
)
def test_move_null(tmp_path: Path, spec: str, old: str, new: str, flagged: str | None) -> None:
    s = slab_spec(integrator="stock") if spec == "3d" else with_overrides(tiny_2d(), {"integrator": "stock"})
    rundir = generate(s, tmp_path / "R")
    deck = rundir / "in.lammps"
    text = deck.read_text()
    assert f"move {old} units box" in text
    deck.write_text(text.replace(old, new))
    hits = [f for f in lint_deck(deck) if f.rule == "move-null"]
    if flagged is None:
        assert hits == []
    else:
        assert len(hits) == 1 and f"leaves {flagged} NULL" in hits[0].message and "hold it with 0.0" in hits[0].message
