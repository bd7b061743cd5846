"""The points of a map: the grid, the refinement rounds and the seeds of the boundary points.

* **grid**: every (x, y) of the two axes, rows of fixed y one after another (y varies slowest), the spec's seed;
* **refine-r** (r = 1 … N, ``--refine N``): in each row (fixed y), every pair of neighbouring points (sorted by x,
  of the grid and of rounds < r, the spec's seed) whose wall-band u_y have opposite signs gets its midpoint
  (geometric on a log-spaced axis, :func:`midpoint`). A point without a value (not run, not analysed) breaks the
  pairs it is in. After N rounds each sign change lies in a bracket 2^-N of the grid step (of log x on a log axis);
* **seeds** (``--seeds K``, K ≥ 2): both points of every bracket left at the end (:func:`boundary_pairs`) are run
  again with seeds s₀+1 … s₀+K−1 (s₀ the spec's ``run.seed``);
* **seeds-2**, **seeds-3** (with ``--seeds K``): where the seeds' mean u_y does not change sign across such a
  bracket (the spec's seed crossed there, the others did not), the zero of the mean lies beyond it: the next point
  of the row on that side (:func:`seed_extension`) gets the K − 1 seeds too, so that the mean's sign change ends
  up between points that have every seed. At most :data:`EXTEND_ROUNDS` such rounds.

The map's planning (:func:`shakerdeck.regime.runner.run_map`) judges a sign change by the decided rule of
:mod:`shakerdeck.analysis.scatter`: |u_y| ≥ z SE with the map's Bonferroni z (:attr:`MapPlan.z`) and each run's
blocked SE inflated by the excess the map's multi-seed points measure so far; the functions here default to the
old 2 SE.

Each point's ``params`` are its sweep parameters: the spec overrides from :func:`shakerdeck.regime.axes.resolve`
(derived drive axes become ``drive.amplitude`` and ``drive.frequency``) and ``seed`` where it is not the spec's.
Every point's spec is validated when it is planned (:func:`shakerdeck.specification.schema.with_overrides`), so
a bad value is a one-line error before anything is written.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from shakerdeck.campaigns.plan import Value, spec_hash
from shakerdeck.errors import UserError
from shakerdeck.regime.axes import Axis, resolve, role_of
from shakerdeck.specification.schema import Spec
from shakerdeck.studies.plan import STUDY_ENGINES, StudyPlan, StudyPoint, format_value

GRID, SEEDS = "grid", "seeds"
EXTEND_ROUNDS = 2
"""Rounds of :func:`seed_extension` after the seeds stage."""


def extend_stage(r: int) -> str:
    """Stage name of seed-extension round ``r`` (1-based): ``seeds-2``, ``seeds-3``."""
    return f"{SEEDS}-{r + 1}"


def refine_stage(r: int) -> str:
    """Stage name of refinement round ``r`` (1-based)."""
    return f"refine-{r}"


def point_id(index: int) -> str:
    """Folder name of point ``index``: ``p0000`` … (stable while the map grows)."""
    return f"p{index:04d}"


@dataclass(frozen=True)
class MapPoint:
    """One point: its index and folder, its axis values, seed (``None``: the spec's), stage, sweep parameters."""

    index: int
    id: str
    x: Value
    y: Value
    seed: int | None
    stage: str
    params: dict[str, Value]

    def to_json(self) -> dict:
        return {
            "index": self.index,
            "id": self.id,
            "x": self.x,
            "y": self.y,
            "seed": self.seed,
            "stage": self.stage,
            "params": self.params,
        }

    @classmethod
    def from_json(cls, d: Mapping) -> MapPoint:
        return cls(int(d["index"]), str(d["id"]), d["x"], d["y"], d.get("seed"), str(d["stage"]), dict(d["params"]))

    def key(self) -> tuple:
        """What makes two points the same point: axis values and seed."""
        return (repr(self.x), repr(self.y), self.seed)


def midpoint(a: float, b: float, log: bool) -> float:
    """The middle of [a, b]: geometric on a log axis, arithmetic otherwise."""
    return math.sqrt(a * b) if log else 0.5 * (a + b)


def sign_pairs(row: Sequence[tuple[Value, float | None]]) -> list[tuple[int, int]]:
    """Indices (i, i+1) of neighbours of ``row`` (sorted by x: ``(x, u)``) whose u have opposite signs; a u of
    ``None`` or 0 belongs to no pair."""
    out = []
    for i in range(len(row) - 1):
        u0, u1 = row[i][1], row[i + 1][1]
        if u0 is not None and u1 is not None and u0 * u1 < 0:
            out.append((i, i + 1))
    return out


def _by_x(row: Sequence[tuple]) -> list:
    return sorted(row, key=lambda p: float(p[0]))


DECIDED_SIGMAS = 2.0
"""A point is decided when |u_y| ≥ 2 SE."""


def is_decided(mean: float | None, sem: float | None, z: float = DECIDED_SIGMAS) -> bool:
    """|mean| ≥ z SE (default 2; the map's planning passes its Bonferroni z, :mod:`shakerdeck.analysis.scatter`); a
    missing SE is no evidence: undecided."""
    return mean is not None and sem is not None and abs(mean) >= z * sem


def enclosing(
    row: Sequence[tuple[Value, float | None, float | None]], i: int, j: int, z: float = DECIDED_SIGMAS
) -> tuple[Value, Value] | None:
    """For neighbours i < j of ``row`` (``(x, u, SE)`` in axis order) whose u have opposite signs: the x of the
    nearest decided points at or below i and at or above j when they have the signs of u_i and u_j and u changes
    sign only once between them (the sign change is real, not noise about zero); else ``None``. Decided:
    :func:`is_decided` at ``z``."""
    u_lo, u_hi = row[i][1], row[j][1]
    if u_lo is None or u_hi is None or u_lo * u_hi >= 0:
        return None
    below = next((k for k in range(i, -1, -1) if is_decided(row[k][1], row[k][2], z)), None)
    above = next((k for k in range(j, len(row)) if is_decided(row[k][1], row[k][2], z)), None)
    if below is None or above is None or (row[below][1] or 0.0) * u_lo <= 0 or (row[above][1] or 0.0) * u_hi <= 0:
        return None
    us = [r[1] for r in row[below : above + 1] if r[1] is not None and r[1] != 0]
    if sum(1 for a, b in itertools.pairwise(us) if a * b < 0) != 1:
        return None
    return row[below][0], row[above][0]


def _pairs(row: Sequence[tuple], z: float = DECIDED_SIGMAS) -> list[tuple[int, int]]:
    """Sign-changing neighbours of an ordered row of ``(x, u)``; of ``(x, u, SE)`` only those that decided points
    enclose (:func:`enclosing`)."""
    pairs = sign_pairs([(r[0], r[1]) for r in row])
    return [(i, j) for i, j in pairs if enclosing(row, i, j, z) is not None] if row and len(row[0]) == 3 else pairs


def bisect_round(row: Sequence[tuple], log: bool, z: float = DECIDED_SIGMAS) -> list[float]:
    """The x of the next refinement round in one row (``(x, u)`` or ``(x, u, SE)`` in any order): the midpoints of
    the sign-changing neighbours (with SEs, of those decided points enclose)."""
    ordered = _by_x(row)
    return [midpoint(float(ordered[i][0]), float(ordered[j][0]), log) for i, j in _pairs(ordered, z)]


def boundary_pairs(row: Sequence[tuple], z: float = DECIDED_SIGMAS) -> list[tuple[Value, Value]]:
    """The brackets of one row: (x_lo, x_hi) of every pair of sign-changing neighbours (x as given; with SEs in the
    row, of those decided points enclose)."""
    ordered = _by_x(row)
    return [(ordered[i][0], ordered[j][0]) for i, j in _pairs(ordered, z)]


@dataclass
class MapPlan:
    """A map's spec, axes, held drive quantity, engine, seeds and refinement rounds."""

    spec: Spec
    x: Axis
    y: Axis
    hold: str | None
    engine: str = "lammps"
    seeds: int = 1
    refine: int = 0
    fixed: dict[str, Value] = field(default_factory=dict)
    """``--at`` overrides (canonical key → value), already applied to ``spec``; every point's params hold them."""
    fixed_texts: tuple[str, ...] = ()
    given: Spec | None = None
    """The spec as given, before the ``--at`` overrides (``None``: ``spec``): a map folder's own ``spec.toml``."""

    def identity(self) -> dict:
        """What makes two maps the same (``map.json``)."""
        return {
            "spec_hash": spec_hash(self.spec.to_dict()),
            "engine": self.engine,
            "x": self.x.to_json(),
            "y": self.y.to_json(),
            "hold": self.hold,
            "seeds": self.seeds,
            "refine": self.refine,
            "at": dict(self.fixed),
            "at_roles": {k: role_of(k) for k in self.fixed},
        }

    @property
    def base_seed(self) -> int:
        return int(self.spec.run.seed)

    @property
    def n_tests(self) -> int:
        """N of the decided rule: the grid's points (:mod:`shakerdeck.analysis.scatter`)."""
        return len(self.x.values) * len(self.y.values)

    @property
    def z(self) -> float:
        """The map's decided z: Bonferroni on :attr:`n_tests` points, E = 0.5 expected false decisions."""
        from shakerdeck.analysis.scatter import decided_z

        return decided_z(self.n_tests)

    def params(self, x: Value, y: Value, seed: int | None) -> dict[str, Value]:
        """Sweep parameters of the point at (x, y) with ``seed``, its spec validated (a UserError names it)."""
        where = f"{self.x.name}={format_value(x)}, {self.y.name}={format_value(y)}"
        axes = resolve(self.spec, {self.x.key: x, self.y.key: y}, self.hold)
        clash = next((k for k, v in axes.items() if k in self.fixed and self.fixed[k] != v), None)
        if clash is not None:  # a derived axis (gamma, drive_velocity) sets this drive field at every point
            raise UserError(
                f"--at {clash}={format_value(self.fixed[clash])}: the axes set {clash} themselves "
                f"({format_value(axes[clash])} at {where}); drop that --at, or keep the field with "
                f"--hold {clash.rpartition('.')[2]}"
            )
        params = {**self.fixed, **axes}
        if seed is not None and seed != self.base_seed:
            params["seed"] = seed
        _validate(self, params, where)
        return params

    def point(self, index: int, x: Value, y: Value, seed: int | None, stage: str) -> MapPoint:
        seed = None if seed == self.base_seed else seed
        return MapPoint(index, point_id(index), x, y, seed, stage, self.params(x, y, seed))

    def grid(self) -> list[MapPoint]:
        """The grid points (y slowest)."""
        pts: list[MapPoint] = []
        for yv in self.y.values:
            for xv in self.x.values:
                pts.append(self.point(len(pts), xv, yv, None, GRID))
        return pts

    def study_point(self, p: MapPoint) -> StudyPoint:
        """The point as a study point (the study layer generates, runs and analyses it)."""
        at = {self.x.name: p.x, self.y.name: p.y, **({"seed": p.seed} if p.seed is not None else {})}
        params = {**p.params, **({"engine": self.engine} if self.engine != "lammps" else {})}
        return StudyPoint(p.index, p.id, None, None, None, at, params, self.engine)

    def study_plan(self, points: Sequence[MapPoint]) -> StudyPlan:
        """A study plan of ``points`` (for the study layer's checks, generation and analysis)."""
        return StudyPlan(self.spec, self.engine, [], [], [self.study_point(p) for p in points])


def _validate(plan: MapPlan, params: dict[str, Value], where: str) -> None:
    from shakerdeck.specification.schema import with_overrides

    overrides = {k: v for k, v in params.items() if k not in ("seed", "engine", "model")}
    try:
        with_overrides(plan.spec, overrides)
    except UserError as exc:
        raise UserError(f"point {where}: {exc}", exc.exit_code) from None


def check_plan(plan: MapPlan) -> None:
    """The options that need no point: engine, seeds, refinement."""
    if plan.engine not in STUDY_ENGINES:
        raise UserError(f"--engine must be one of {', '.join(STUDY_ENGINES)} (got {plan.engine!r})")
    if plan.seeds < 1:
        raise UserError(f"--seeds {plan.seeds}: give at least 1 seed")
    if plan.refine < 0:
        raise UserError(f"--refine {plan.refine}: give a number of rounds ≥ 0")
    if plan.refine and not plan.x.numeric:
        raise UserError(f"--refine {plan.refine}: {plan.x.text} is not numeric; refinement bisects a numeric x axis")


def row_values(
    points: Sequence[MapPoint],
    values: Mapping[str, float | None],
    y: Value,
    stages: Sequence[str],
    sems: Mapping[str, float | None] | None = None,
) -> list[tuple]:
    """``(x, u)`` of the spec-seed points of row ``y`` in ``stages`` (``(x, u, SE)`` with ``sems``); ``values``,
    ``sems``: point id → u, its SE (``None``: none)."""
    return [
        (p.x, values.get(p.id), *(() if sems is None else (sems.get(p.id),)))
        for p in points
        if p.seed is None and p.stage in stages and repr(p.y) == repr(y)
    ]


def next_refinement(
    plan: MapPlan,
    points: Sequence[MapPoint],
    values: Mapping[str, float | None],
    r: int,
    sems: Mapping[str, float | None] | None = None,
    z: float = DECIDED_SIGMAS,
) -> list[tuple[float, Value]]:
    """(x, y) of round ``r``'s points from the points of the grid and rounds < r and their u (by point id); with
    ``sems`` (their SEs) only sign changes that decided points enclose are bisected."""
    stages = [GRID, *(refine_stage(k) for k in range(1, r))]
    out = []
    for yv in plan.y.values:
        out += [(xm, yv) for xm in bisect_round(row_values(points, values, yv, stages, sems), plan.x.log, z)]
    return out


def seed_points(
    plan: MapPlan,
    points: Sequence[MapPoint],
    values: Mapping[str, float | None],
    sems: Mapping[str, float | None] | None = None,
    z: float = DECIDED_SIGMAS,
) -> list[tuple[Value, Value, int]]:
    """(x, y, seed) of the extra seeds of every boundary point (both ends of every bracket left; with ``sems``,
    of those decided points enclose)."""
    if plan.seeds < 2:
        return []
    stages = [GRID, *(refine_stage(k) for k in range(1, plan.refine + 1))]
    out: list[tuple[Value, Value, int]] = []
    for yv in plan.y.values:
        ends: list[Value] = []
        for lo, hi in boundary_pairs(row_values(points, values, yv, stages, sems), z):
            ends += [e for e in (lo, hi) if e not in ends]
        for e in ends:
            out += [(e, yv, plan.base_seed + k) for k in range(1, plan.seeds)]
    return out


def _mean(us: Sequence[float | None]) -> float | None:
    vals = [u for u in us if u is not None]
    return sum(vals) / len(vals) if vals and len(vals) == len(us) else None


def seed_extension(
    plan: MapPlan,
    points: Sequence[MapPoint],
    values: Mapping[str, float | None],
    sems: Mapping[str, float | None] | None = None,
    z: float = DECIDED_SIGMAS,
) -> list[tuple[Value, Value, int]]:
    """(x, y, seed) of the next seed-extension round: for every bracket of the spec's seed (grid and refinement
    points) whose ends have every seed but whose seeds' mean u_y has one sign at both ends, the K − 1 extra seeds
    at the first point beyond it, on the side where the mean's zero lies, that lacks them — unless a point
    with every seed there already has the mean of the other sign (with ``sems``: only the brackets decided
    points of the spec's seed enclose, as the seeds stage). Empty with one seed."""
    if plan.seeds < 2:
        return []
    stages = [GRID, *(refine_stage(k) for k in range(1, plan.refine + 1))]
    extra = [plan.base_seed + k for k in range(1, plan.seeds)]
    out: list[tuple[Value, Value, int]] = []
    for yv in plan.y.values:
        base = _by_x(row_values(points, values, yv, stages))
        brackets = boundary_pairs(row_values(points, values, yv, stages, sems), z)
        xs = [x for x, _ in base]
        row = {(repr(p.x), p.seed): values.get(p.id) for p in points if repr(p.y) == repr(yv)}

        def has_seeds(x: Value, row: dict = row) -> bool:
            return all((repr(x), sd) in row for sd in extra)

        def mean_at(x: Value, row: dict = row) -> float | None:
            """The mean over every seed at x; None unless all K have a value."""
            return _mean([row.get((repr(x), sd)) for sd in (None, *extra)])

        for lo, hi in brackets:
            m_lo, m_hi = mean_at(lo), mean_at(hi)
            if m_lo is None or m_hi is None or m_lo * m_hi < 0 or m_lo == 0:
                continue
            i, j = xs.index(lo), xs.index(hi)
            sign_lo = (base[i][1] or 0) > 0
            # the mean keeps lo's sign across the bracket → its zero is above hi; it keeps hi's → below lo
            walk = range(j + 1, len(xs)) if (m_lo > 0) == sign_lo else range(i - 1, -1, -1)
            for k in walk:
                if not has_seeds(xs[k]):
                    out += [(xs[k], yv, sd) for sd in extra if (xs[k], yv, sd) not in out]
                    break
                m = mean_at(xs[k])
                if m is None or m * m_lo < 0:
                    break
    return out
