"""Static checks of LAMMPS/LIGGGHTS decks (hand-written or generated): a table of rules with severities.

:mod:`facts` gathers what a deck says once; :mod:`rules` holds each rule as a small function in one table;
:mod:`runner` runs the selected rules and honours inline ignores; :mod:`engine_check` lets the engine parse.
"""

from shakerdeck.deckcheck.engine_check import engine_parse
from shakerdeck.deckcheck.finding import Finding, Severity
from shakerdeck.deckcheck.rules import RULES, Rule
from shakerdeck.deckcheck.runner import fails, lint, lint_deck, resolve_target, selected_rules

__all__ = [
    "RULES",
    "Finding",
    "Rule",
    "Severity",
    "engine_parse",
    "fails",
    "lint",
    "lint_deck",
    "resolve_target",
    "selected_rules",
]
