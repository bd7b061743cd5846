"""The two transitions of the paper's Fig. 3, read from transitions.json and from the sections, and judged.

A transition is located by :func:`shakerdeck.campaigns.transition.first_change`, the rule of transitions.json: between
the two neighbouring points (by decreasing γ_n) where a property first changes, at their geometric mean; it agrees
with the paper's value when its bracket overlaps [value / :data:`TRANSITION_FACTOR`, value × :data:`TRANSITION_FACTOR`].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from shakerdeck.campaigns.transition import first_change
from shakerdeck.reproduction.readings import Reproduction, RunReading
from shakerdeck.reproduction.verdicts import AGREES, DISAGREES, INCONCLUSIVE

TRANSITION_FACTOR = 2.0


def transition_verdict(t: dict | None, paper: float, sampled: Sequence[float]) -> str:
    """A detected transition against the paper's value (see :data:`TRANSITION_FACTOR`)."""
    if not t or t.get("status") in (None, "no_data") or not sampled:
        return INCONCLUSIVE
    lo_ok, hi_ok = paper / TRANSITION_FACTOR, paper * TRANSITION_FACTOR
    if t["status"] == "found":
        hi, lo = t["between"]
        return AGREES if lo <= hi_ok and hi >= lo_ok else DISAGREES
    if t["status"] == "already_at_highest_gamma_n":
        return DISAGREES if max(sampled) >= hi_ok else INCONCLUSIVE
    return DISAGREES if min(sampled) <= lo_ok else INCONCLUSIVE  # not_found


def transition_text(t: dict | None, key: str) -> str:
    """A transition (of transitions.json or :func:`first_change`) of kind ``key`` in words."""
    if not t:
        return "no data"
    status = t.get("status")
    if status == "found":
        hi, lo = t["between"]
        return f"at γ_n ≈ {t['gamma_n']:.4g} (between {hi:g} and {lo:g})"
    before, after = TRANSITIONS[key].before, TRANSITIONS[key].after
    if status == "already_at_highest_gamma_n":
        return f"{after} already at the highest γ_n"
    if status == "not_found":
        return f"{before} down to the lowest γ_n"
    return "no data" if status == "no_data" else str(status)


def section_transition(frames: Sequence[RunReading], key: str) -> dict:
    """The transition read from the sections (``surface`` / ``wall``) of ``frames``, ordered by decreasing γ_n."""
    fs = sorted(frames, key=lambda f: -f.gamma_n)
    if key == "surface":
        return first_change([f.gamma_n for f in fs], [bool(f.shades.get("white_over_black")) for f in fs], True)
    return first_change([f.gamma_n for f in fs], [bool(f.wall.get("down")) for f in fs], False)


@dataclass(frozen=True)
class Transition:
    """A transition of Fig. 3: its key in transitions.json, the paper's γ_n, the states before and after it."""

    prop: str
    paper: float
    before: str
    after: str


TRANSITIONS = {
    "surface": Transition("surface_rolls_appear", 2000.0, "no surface rolls", "surface rolls"),
    "wall": Transition("downward_wall_flow_vanishes", 200.0, "downward wall flow", "no downward wall flow"),
}
"""Section key (``surface``: Fig. 3 left, ``wall``: Fig. 3 right) → :class:`Transition`."""


def transition_readings(study: Reproduction, key: str) -> list[tuple[str, dict | None, list[float]]]:
    """``(where, transition, sampled γ_n)`` for Fig. 3 (pattern.json and sections) and each seed."""
    prop = TRANSITIONS[key].prop
    fig3 = study.frames.get("fig3", [])
    sampled = [f.gamma_n for f in fig3]
    out = [
        ("fig3 pattern.json", (study.transitions.get("fig3") or {}).get(prop), sampled),
        ("fig3 sections", section_transition(fig3, key) if fig3 else None, sampled),
    ]
    seeds = sorted({f.seed for f in study.frames.get("seeds", []) if f.seed is not None})
    for s in seeds:
        runs = [f for f in study.frames["seeds"] if f.seed == s]
        out.append(
            (f"seed {s} pattern.json", (study.transitions.get(f"seed-{s}") or {}).get(prop), [f.gamma_n for f in runs])
        )
    return out
