"""The knobs of a study: ``--vary KEY=VALUES`` and ``--at KEY=VALUES`` read into canonical keys and values.

A key is any spec field, as a unique leaf name (``mu``) or a dotted path (``material.mu``; see
:mod:`shakerdeck.spec.schema`), or one of the run-folder choices ``engine`` (``lammps``, ``liggghts``,
``reference``: the engine the point runs with), ``model`` (``exact``, ``stock``) and ``seed`` (the initial
configuration's seed). Nothing here knows any particular field: whatever the schema holds can be varied. Values
are read as :func:`shakerdeck.sweep.plan.parse_values` reads them (numbers, ``true``/``false``, words, ``lin:``,
``log:``, ``I..J``) in the spec's units (cgs); whether a value suits its field is checked when the points are
built (:mod:`shakerdeck.study.plan`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from shakerdeck.errors import UserError
from shakerdeck.spec.schema import describe_fields
from shakerdeck.sweep.plan import GENERATE_KEYS, Value, parse_values

AT_KEYS_REFUSED = ("engine",)
"""Keys that are no ``--at`` key (vary the engine with ``--vary engine=...``)."""


@dataclass(frozen=True)
class Knob:
    """One ``--vary`` or ``--at`` option: ``key`` canonical (``section.field`` or engine/model/seed), ``name``
    as the user wrote it, ``values`` in the spec's units, ``text`` the whole option (for messages)."""

    key: str
    name: str
    values: tuple[Value, ...]
    text: str

    def to_json(self) -> dict:
        return {"key": self.key, "name": self.name, "values": list(self.values)}


def _sections_of() -> dict[str, list[str]]:
    """Spec leaf name → the sections holding it (``B`` is the damping's other spelling, in ``material``)."""
    index: dict[str, list[str]] = {}
    for row in describe_fields():
        index.setdefault(row["name"], []).append(row["section"])
    index.setdefault("B", []).append("material")
    return index


def canonical_key(name: str, where: str) -> str:
    """``section.field`` of a spec field given as a leaf or dotted name, or one of engine/model/seed."""
    if name in GENERATE_KEYS:
        return name
    index = _sections_of()
    hint = "give a spec field as a leaf name or section.field (e.g. material.mu), or engine, model, seed"
    if "." in name:
        sec, _, leaf = name.partition(".")
        if sec not in index.get(leaf, []):
            raise UserError(f"{where}: unknown spec field {name!r}; {hint}")
        return name
    secs = index.get(name)
    if not secs:
        raise UserError(f"{where}: unknown spec field {name!r}; {hint}")
    if len(secs) > 1:
        raise UserError(f"{where}: {name!r} is ambiguous; write one of " + ", ".join(f"{s}.{name}" for s in secs))
    return f"{secs[0]}.{name}"


def _values(text: str, where: str) -> list[Value]:
    try:
        return parse_values(text, where)
    except UserError as exc:  # its messages name --param; this option is another
        msg = str(exc)
        if msg.startswith("--param "):
            msg = msg.removeprefix("--param ")
        raise UserError(msg if msg.startswith(where) else f"{where}: {msg}", exc.exit_code) from None


def _check_choice(knob: Knob) -> None:
    """Values of the run-folder keys (spec fields are checked against the schema point by point)."""
    from shakerdeck.deck.render import MODELS
    from shakerdeck.run.engine import ENGINES

    choices = {"engine": ENGINES, "model": MODELS}.get(knob.key)
    if choices is not None:
        bad = [v for v in knob.values if v not in choices]
        if bad:
            raise UserError(f"{knob.text}: {knob.key} must be one of {', '.join(choices)} (got {bad[0]!r})")
    if knob.key == "seed":
        bad = [v for v in knob.values if isinstance(v, bool) or not isinstance(v, int) or v < 1]
        if bad:
            raise UserError(f"{knob.text}: seeds must be positive integers (got {bad[0]!r}), e.g. seed=2,3")


def parse_knob(text: str, flag: str) -> Knob:
    """``KEY=VALUES`` of option ``flag`` (``--vary`` or ``--at``) → :class:`Knob`."""
    where = f"{flag} {text}"
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise UserError(f"{where}: write {flag} KEY=VALUES, e.g. {flag} mu=0,1 or {flag} gamma_n=1e4,1e2")
    key = canonical_key(name, where)
    if flag == "--at" and key in AT_KEYS_REFUSED:
        raise UserError(f"{where}: the engine is no --at key; vary it with --vary engine=reference")
    vals = _values(values, where)
    if len({repr(v) for v in vals}) != len(vals):
        raise UserError(f"{where}: values repeat; give each value once")
    knob = Knob(key, name, tuple(vals), where)
    _check_choice(knob)
    return knob


def parse_knobs(texts: Sequence[str], flag: str) -> list[Knob]:
    """Several options of ``flag``; each key once (``mu`` and ``material.mu`` are the same key)."""
    knobs: list[Knob] = []
    for text in texts:
        knob = parse_knob(text, flag)
        twin = next((k for k in knobs if k.key == knob.key), None)
        if twin is not None:
            raise UserError(f"{flag} {knob.name} is given twice ({twin.text!r}, {knob.text!r}); give all its "
                            "values in one option")
        knobs.append(knob)
    return knobs
