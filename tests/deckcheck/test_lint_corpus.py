"""`shakerdeck lint` held to real decks: LAMMPS's and LIGGGHTS-PUBLIC's own examples in tests/deckcheck/corpus/.

Each deck's findings must equal its hand-reviewed expected file (line, severity, rule): a changed finding fails
here until the expectation is updated on purpose. The targets are checked on the same corpus; the planted
mistakes (one per copy of a valid deck) must all be found, and no input may crash lint.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.lint_corpus import (
    PLANTS,
    Deck,
    Plant,
    crash_free,
    engine_corpus_deck,
    key,
    lint_corpus_deck,
    load_decks,
    plant_result,
    read_expected,
)

from shakerdeck.deckcheck import Severity, lint_deck

CORPUS = Path(__file__).parent / "corpus"
LICENCES = {
    "lammps/lammps": "GPL-2.0",
    "CFDEMproject/LIGGGHTS-PUBLIC": "GPL-2.0",
    "CFDEMproject/CFDEMcoupling-PUBLIC": "GPL-3.0-or-later",
}
DECKS = load_decks(CORPUS)
BY_REL = {d.rel: d for d in DECKS}


def test_every_deck_in_the_corpus_is_listed_with_its_source() -> None:
    import json

    sources = {e["file"]: e for e in json.loads((CORPUS / "sources.json").read_text())}
    on_disk = {str(p.relative_to(CORPUS)) for p in CORPUS.rglob("in.*") if p.is_file()}
    listed = {d.rel for d in DECKS}
    assert on_disk - listed == {"liggghts/ParScale/fluidizedBedTempParScale/in.DEM"}  # an include file
    for rel in listed:
        src = sources[rel]
        assert len(src["commit"]) == 40 and src["licence"] == LICENCES[src["repo"]]
    size = sum(p.stat().st_size for p in CORPUS.rglob("*") if p.is_file())
    assert size < 2_000_000


@pytest.mark.parametrize("deck", DECKS, ids=[d.rel for d in DECKS])
def test_findings_match_the_reviewed_expectation(deck: Deck) -> None:
    expected = read_expected(deck.expected_file)
    found = lint_corpus_deck(deck)
    assert [key(f) for f in found] == [e.key for e in expected], [str(f) for f in found]


LIGGGHTS_DECKS = [d for d in DECKS if d.engine == "liggghts"]


@pytest.mark.liggghts
@pytest.mark.parametrize("deck", LIGGGHTS_DECKS, ids=[d.rel for d in LIGGGHTS_DECKS])
def test_liggghts_engine_check_matches_the_reviewed_expectation(deck: Deck) -> None:
    # every LIGGGHTS deck engine-checked (issue 27): LIGGGHTS's own ERROR lines, build limitations as info,
    # `processors` and `..` paths handled in the scratch copy; an engine error on an accepted deck is an
    # artefact of `run 0` or of checking one deck of a pair alone (reviewed as `false`)
    import shutil

    assert shutil.which("liggghts"), "the Debian liggghts binary is needed (make sysdeps)"
    expected = read_expected(deck.engine_expected_file)
    found = engine_corpus_deck(deck)
    assert [key(f) for f in found] == [e.key for e in expected], [str(f) for f in found]
    assert not any(w in f.message for f in found for w in ("failed: ", "MPI_ABORT", "ORTE"))  # no launcher banner


def test_no_error_on_decks_the_engines_accept_and_few_false_warnings() -> None:
    errors, warnings, false = [], 0, 0
    for deck in DECKS:
        verdict = {e.key: e.right for e in read_expected(deck.expected_file)}
        for f in lint_corpus_deck(deck):
            if deck.accepted and f.severity is Severity.ERROR:
                errors.append(str(f))
            if f.severity is Severity.WARNING:
                warnings += 1
                false += not verdict[key(f)]
    assert errors == []
    assert warnings > 0 and false <= 0.10 * warnings


@pytest.mark.parametrize("plant", PLANTS, ids=[p.name for p in PLANTS])
def test_planted_mistake_is_found(plant: Plant) -> None:
    found, new = plant_result(CORPUS, plant, BY_REL)
    assert found, [str(f) for f in new]
    # the planted mistake is the only new error: nothing else in the copy changed
    assert [f.rule for f in new if f.severity is Severity.ERROR and f.rule != plant.rule] == []


def test_no_input_crashes_lint() -> None:
    assert crash_free() == []


def test_melt_without_its_var_names_the_undefined_variable() -> None:
    deck = BY_REL["lammps/melt/in.melt"]
    found = lint_deck(deck.path, env={})
    assert [(f.rule, f.line, f.severity) for f in found] == [("undefined-variable", 7, Severity.ERROR)]
    assert "variable L" in found[0].message and "-var L" in found[0].message


def test_sync_verlet_counts_only_pairs_that_can_meet() -> None:
    # one type-2 atom (no 2-2 contact), the type-1 spheres frozen (no 1-1 contact, infinitely heavy partner):
    # Hooke t_c = π √(m_2 / kn) with m_2 = 4/3 π (0.25 mm)³ 2500 kg/m³, the same at any speed
    import math

    (f,) = lint_corpus_deck(BY_REL["lammps/granular/in.sync_verlet"])
    m2 = 4 / 3 * math.pi * 0.00025**3 * 2500
    assert f"t_c = {math.pi * math.sqrt(m2 / 1e4):.3g} s" in f.message
    assert "types 1-2" in f.message and "Hooke" in f.message and "m/s" not in f.message
    assert f.severity is Severity.WARNING
