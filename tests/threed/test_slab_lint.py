"""Lint on 3D decks: the generated slab decks are clean (no enforce2d finding), and a NULL component of
``fix move`` that the grains push along (z in 3D; x or y in 2D) is a warning, a NULL z in 2D is not."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.slab import slab_spec, tiny_2d

from shakerdeck.deck.render import generate
from shakerdeck.lint.runner import lint, lint_deck
from shakerdeck.spec.schema import with_overrides


@pytest.mark.parametrize("integrator", ["fused", "stock"])
def test_generated_slab_decks_are_clean(tmp_path: Path, integrator: str) -> None:
    rundir = generate(slab_spec(integrator=integrator), tmp_path / "R")
    assert [str(f) for f in lint(rundir)] == []


@pytest.mark.parametrize("spec, old, new, flagged", [
    ("3d", "wiggle 4.0 0.0 0.0 0.1", "wiggle 4.0 0.0 NULL 0.1", "z"),
    ("3d", "wiggle 4.0 0.0 0.0 0.1", "wiggle 4.0 NULL 0.0 0.1", "y"),
    ("2d", "wiggle 4.0 0.0 NULL 0.1", "wiggle 4.0 NULL NULL 0.1", "y"),
    ("2d", "wiggle 4.0 0.0 NULL 0.1", "wiggle 4.0 0.0 NULL 0.1", None),
])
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
