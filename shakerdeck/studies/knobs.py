"""The knobs of a study: ``--vary KEY=VALUES`` and ``--at KEY=VALUES`` read into canonical keys and values.

A key is any spec field, as a unique leaf name (``mu``) or a dotted path (``material.mu``; see
:mod:`shakerdeck.specification.schema`), or one of the run-folder choices ``engine`` (``lammps``, ``liggghts``,
``reference``: the engine the point runs with), ``model`` (``exact``, ``stock``) and ``seed`` (the initial
configuration's seed). Nothing here knows any particular field: whatever the schema holds can be varied. Values
are read as :func:`shakerdeck.campaigns.plan.parse_values` reads them (numbers, ``true``/``false``, words, ``lin:``,
``log:``, ``I..J``) in the spec's units (cgs); from Python they are given as objects (:func:`knobs_of`), and
both become the same :class:`Knob`. Whether a value suits its field is checked when the points are built
(:mod:`shakerdeck.studies.plan`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from shakerdeck.campaigns.plan import GENERATE_KEYS, Value, check_value, format_value, parse_values
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import describe_fields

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


def knob_of(name: str, values: Sequence[Value], flag: str, text: str | None = None) -> Knob:
    """A knob of option ``flag`` (``--vary`` or ``--at``) from its name and values (objects in the spec's units,
    as the API passes them); ``text`` names it in messages (default ``FLAG NAME=VALUES``)."""
    where = text or f"{flag} {name}={','.join(format_value(v) for v in values)}"
    key = canonical_key(name, where)
    if flag == "--at" and key in AT_KEYS_REFUSED:
        raise UserError(f"{where}: the engine is no --at key; vary it with --vary engine=reference")
    if isinstance(values, str) or not isinstance(values, Sequence) or not values:
        raise UserError(f"{where}: give the values as a list of at least one")
    vals = [check_value(v, where) for v in values]
    if len({repr(v) for v in vals}) != len(vals):
        raise UserError(f"{where}: values repeat; give each value once")
    knob = Knob(key, name, tuple(vals), where)
    _check_choice(knob)
    return knob


def parse_knob(text: str, flag: str) -> Knob:
    """``KEY=VALUES`` of option ``flag`` (``--vary`` or ``--at``) → :class:`Knob`."""
    where = f"{flag} {text}"
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise UserError(f"{where}: write {flag} KEY=VALUES, e.g. {flag} mu=0,1 or {flag} gamma_n=1e4,1e2")
    if flag == "--at" and canonical_key(name, where) in AT_KEYS_REFUSED:  # the key's mistake before the values'
        raise UserError(f"{where}: the engine is no --at key; vary it with --vary engine=reference")
    return knob_of(name, _values(values, where), flag, where)


def _unique(knobs: Iterable[Knob], flag: str) -> list[Knob]:
    """``knobs`` in order unless one key is given twice (``mu`` and ``material.mu`` are the same key): the first
    twin is refused before a later knob is read."""
    out: list[Knob] = []
    for knob in knobs:
        twin = next((k for k in out if k.key == knob.key), None)
        if twin is not None:
            raise UserError(
                f"{flag} {knob.name} is given twice ({twin.text!r}, {knob.text!r}); give all its values in one option"
            )
        out.append(knob)
    return out


def parse_knobs(texts: Sequence[str], flag: str) -> list[Knob]:
    """Several options of ``flag`` (the command line's texts); each key once."""
    return _unique((parse_knob(t, flag) for t in texts), flag)


def knobs_of(values: Mapping[str, Sequence[Value]], flag: str) -> list[Knob]:
    """Several knobs of ``flag`` from ``{name: values}`` (objects, as the API passes them); each key once."""
    if not isinstance(values, Mapping):
        raise UserError(f"{flag}: give a mapping {{key: values}} (got {type(values).__name__})")
    return _unique((knob_of(str(k), v, flag) for k, v in values.items()), flag)
