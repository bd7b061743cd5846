"""`shakerdeck lint` on the corpus of real decks (tests/deckcheck/corpus/): the targets of issue 16.

Prints: errors on decks the engines accept (target 0), false warnings as a share of all warnings (target
≤ 10 %), inputs that crash lint (target 0), recall on planted mistakes (target 100 %), decks whose findings
differ from their reviewed expectation, how many granular decks get a time-step check, and the seconds taken.
Run: ``python -m benchmarks lint_corpus``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent / "tests"
CORPUS = TESTS / "deckcheck" / "corpus"
if str(TESTS) not in sys.path:  # the corpus harness lives with the tests (helpers/lint_corpus.py)
    sys.path.insert(0, str(TESTS))

from helpers.lint_corpus import score  # noqa: E402


def main() -> None:
    t0 = time.perf_counter()
    sc = score(CORPUS)
    elapsed = time.perf_counter() - t0
    share = sc.false_warnings / sc.warnings if sc.warnings else 0.0
    recall = sc.planted_found / sc.planted if sc.planted else 0.0
    crashes = sc.crashes or []
    print(f"corpus: {sc.decks} decks ({sc.accepted} accepted by their engine), {CORPUS}")
    print(f"errors on accepted decks:        {sc.errors_on_accepted:6d}   (target 0)")
    print(
        f"false warnings / all warnings:   {sc.false_warnings:3d}/{sc.warnings:<3d} = {100 * share:5.1f} %   "
        "(target <= 10 %)"
    )
    print(f"inputs that crash lint:          {len(crashes):6d}   (target 0)")
    print(
        f"planted mistakes found:          {sc.planted_found:3d}/{sc.planted:<3d} = {100 * recall:5.1f} %   "
        "(target 100 %)"
    )
    print(f"decks differing from expected:   {len(sc.mismatched or []):6d}   {' '.join(sc.mismatched or [])}")
    print(f"granular decks with a t_c check: {sc.timestep_checked:3d}/{sc.granular}")
    print(f"lint of the whole corpus:        {elapsed:8.2f} s")
    for c in crashes:
        print(c)


if __name__ == "__main__":
    main()
