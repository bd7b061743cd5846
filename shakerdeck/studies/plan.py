"""One knob at a time: the points of a study.

From a base spec, ``--at`` values ``A`` (a grid: the cartesian product of the ``--at`` options) and ``--vary``
knobs, the points are, in this order:

* the **baseline**: the spec at each ``A``;
* for each knob and each of its values that is not the baseline's, the spec with that one value at each ``A``;
  a knob that is also an ``--at`` key takes that key's place (its points are its values, at the other ``--at``
  keys' values);
* ``engine`` values: the baseline's points run with another engine (the deck is made for LAMMPS, for LIGGGHTS
  with ``liggghts``; ``reference`` runs the Gear integrator on the LAMMPS run folder).

A value is the baseline's when every point it would make equals a baseline point (same resolved spec, seed,
model, deck and engine); it is left out with a note. Every point's spec is built and validated here
(:func:`shakerdeck.specification.schema.with_overrides`), so a bad key or value is a one-line error before anything is
written. A point's ``params`` are its sweep parameters (canonical keys, :mod:`shakerdeck.campaigns.plan`): the
knob's value, the ``--at`` values, and ``engine`` where the point does not run with LAMMPS.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from shakerdeck.campaigns.plan import (
    GENERATE_KEYS,
    MAX_POINTS,
    Value,
    check_point_count,
    format_value,
    point_id,
    spec_hash,
)
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import Spec, with_overrides
from shakerdeck.studies.knobs import Knob

BASELINE = "baseline"
STUDY_ENGINES = ("lammps", "reference")
SWEEP_ENGINE = "lammps"
"""The sweep's default engine: a point's ``params`` name its engine only where it differs."""


def short_value(v: Value | None) -> str:
    """A value for tables and pictures (floats with ``%g``)."""
    return f"{v:g}" if isinstance(v, float) else format_value(v)


def deck_engine(run_engine: str) -> str:
    """The ``generate`` engine of a point that runs with ``run_engine`` (the reference engine runs LAMMPS folders)."""
    return "liggghts" if run_engine == "liggghts" else "lammps"


@dataclass(frozen=True)
class StudyPoint:
    """One row of the study: sweep point ``id`` (its run folder), the knob as written (``None``: the baseline),
    its canonical key and value, the ``--at`` values (by the names written), the sweep parameters and the engine
    it runs with."""

    index: int
    id: str
    knob: str | None
    key: str | None
    value: Value | None
    at: dict[str, Value]
    params: dict[str, Value]
    run_engine: str

    @property
    def overrides(self) -> dict[str, Value]:
        """Spec overrides (the parameters except seed, engine, model)."""
        return {k: v for k, v in self.params.items() if k not in GENERATE_KEYS}

    @property
    def deck_engine(self) -> str:
        """Engine of the deck ``generate`` writes."""
        return deck_engine(self.run_engine)

    @property
    def seed(self) -> int | None:
        """Seed given to ``generate`` (``None``: the spec's)."""
        seed = self.params.get("seed")
        return None if seed is None else int(seed)

    @property
    def model(self) -> str:
        """Contact model given to ``generate``."""
        return str(self.params.get("model", "exact"))

    def label(self) -> str:
        """``baseline`` or ``knob=value``."""
        return BASELINE if self.knob is None else f"{self.knob}={short_value(self.value)}"

    def at_label(self) -> str:
        """``key=value, …`` of the ``--at`` values (empty without ``--at``)."""
        return ", ".join(f"{k}={short_value(v)}" for k, v in self.at.items())

    def to_json(self) -> dict:
        return {
            "index": self.index,
            "id": self.id,
            "knob": self.knob,
            "key": self.key,
            "value": self.value,
            "at": self.at,
            "params": self.params,
            "run_engine": self.run_engine,
        }


@dataclass
class StudyPlan:
    """The points of a study and the notes on values left out."""

    spec: Spec
    engine: str
    knobs: list[Knob]
    ats: list[Knob]
    points: list[StudyPoint]
    notes: list[str] = field(default_factory=list)

    def identity(self) -> dict:
        """What makes two studies the same (``study.json``): spec, engine, ``--vary`` and ``--at``."""
        return {
            "spec_hash": spec_hash(self.spec.to_dict()),
            "engine": self.engine,
            "vary": [k.to_json() for k in self.knobs],
            "at": [k.to_json() for k in self.ats],
        }

    def point_spec(self, point: StudyPoint) -> Spec:
        """The base spec with the point's overrides (validated)."""
        return _spec_of(self.spec, point.params, point.label())


def _spec_of(spec: Spec, params: dict[str, Value], where: str) -> Spec:
    overrides = {k: v for k, v in params.items() if k not in GENERATE_KEYS}
    try:
        return with_overrides(spec, overrides) if overrides else spec
    except UserError as exc:
        raise UserError(f"{where}: {exc}", exc.exit_code) from None


def _identity(spec: Spec, params: dict[str, Value], run_engine: str, where: str) -> tuple:
    """What a point's run folder and run depend on: resolved spec, seed, model, deck engine, run engine."""
    s = _spec_of(spec, params, where)
    return (
        spec_hash(s.to_dict()),
        params.get("seed", s.run.seed),
        params.get("model", "exact"),
        deck_engine(run_engine),
        run_engine,
    )


def _combos(params: dict[str, list[Value]]) -> list[dict[str, Value]]:
    names = list(params)
    return [dict(zip(names, c, strict=True)) for c in itertools.product(*(params[n] for n in names))]


def _at_params(spec: Spec, ats: Sequence[Knob]) -> dict[str, list[Value]]:
    """``--at`` values by canonical key, each value checked alone (the message names its option)."""
    for a in ats:
        if a.key not in GENERATE_KEYS:
            for v in a.values:
                _spec_of(spec, {a.key: v}, f"{a.text}: {a.name} = {format_value(v)}")
    return {a.key: list(a.values) for a in ats}


def _engine_param(run_engine: str) -> dict[str, Value]:
    return {} if run_engine == SWEEP_ENGINE else {"engine": run_engine}


@dataclass
class _Builder:
    """Collects the points in order."""

    ats: Sequence[Knob]
    points: list[StudyPoint] = field(default_factory=list)

    def add(self, knob: Knob | None, value: Value | None, params: dict[str, Value], run_engine: str) -> None:
        at = {a.name: params[a.key] for a in self.ats}
        self.points.append(
            StudyPoint(
                len(self.points),
                "",
                None if knob is None else knob.name,
                None if knob is None else knob.key,
                value,
                at,
                {**params, **_engine_param(run_engine)},
                run_engine,
            )
        )

    def numbered(self) -> list[StudyPoint]:
        n = len(self.points)
        return [
            StudyPoint(p.index, point_id(p.index, n), p.knob, p.key, p.value, p.at, p.params, p.run_engine)
            for p in self.points
        ]


def _knob_points(
    spec: Spec,
    knob: Knob,
    at: dict[str, list[Value]],
    engine: str,
    baseline: set[tuple],
    build: _Builder,
    notes: list[str],
) -> int:
    """Add the points of one spec (or seed/model) knob; returns how many."""
    others = {k: v for k, v in at.items() if k != knob.key}
    added = 0
    for v in knob.values:
        where = f"{knob.text}: {knob.name} = {format_value(v)}"
        combos = [{knob.key: v, **c} for c in _combos(others)]
        if {_identity(spec, c, engine, where) for c in combos} <= baseline:
            notes.append(f"{knob.name} = {format_value(v)} is the baseline's value: its row is the baseline's")
            continue
        for c in combos:
            build.add(knob, v, c, engine)
            added += 1
    return added


def _check_models(points: Sequence[StudyPoint], knobs: Sequence[Knob]) -> None:
    for p in points:
        if p.run_engine == "reference" and p.model == "stock":
            text = next((k.text for k in knobs if k.key == "model"), "model=stock")
            raise UserError(
                f"{text}: the reference engine integrates the exact model only; vary the model with --engine lammps"
            )


def plan_study(
    spec: Spec,
    knobs: Sequence[Knob],
    ats: Sequence[Knob] = (),
    engine: str = "lammps",
    max_points: int | None = MAX_POINTS,
) -> StudyPlan:
    """The study's points (see the module docstring); a bad key or value is a :class:`UserError`, and so are
    more than ``max_points`` points (counted before any is built; ``None``: no limit)."""
    if engine not in STUDY_ENGINES:
        raise UserError(
            f"--engine must be one of {', '.join(STUDY_ENGINES)} (got {engine!r}); other engines "
            "are a knob: --vary engine=liggghts"
        )
    if not knobs:
        raise UserError("a study needs at least one --vary KEY=VALUES, e.g. --vary mu=0,1")
    check_point_count(
        math.prod(len(a.values) for a in ats) * (1 + sum(len(k.values) for k in knobs)), max_points, "the study"
    )
    at = _at_params(spec, ats)
    build = _Builder(ats)
    baseline = set()
    for c in _combos(at):
        where = "--at " + ", ".join(f"{a.name}={format_value(c[a.key])}" for a in ats)
        baseline.add(_identity(spec, c, engine, where))
        build.add(None, None, c, engine)
    notes: list[str] = []
    for knob in knobs:
        if knob.key == "engine":
            added = 0
            for v in knob.values:
                if v == engine:
                    notes.append(f"engine = {v} is the baseline's engine: its row is the baseline's")
                    continue
                for c in _combos(at):
                    build.add(knob, v, c, str(v))
                    added += 1
        else:
            added = _knob_points(spec, knob, at, engine, baseline, build, notes)
        if not added:
            what = "the spec's" + (" at the --at values" if ats else "")
            what = f"the engine {engine}" if knob.key == "engine" else what
            raise UserError(f"{knob.text}: every value is the baseline's; give values that differ from {what}")
    points = build.numbered()
    _check_models(points, [*knobs, *ats])
    return StudyPlan(spec, engine, list(knobs), list(ats), points, notes)
