"""Parameter sweeps: ``--param`` parsing (and the same checks of parameters given as objects), the cartesian
product of points, and the sweep folder's record (:class:`SweepRecord`, ``sweep.json``, ``sweep.csv``); the
folder is written by the campaign core, :func:`shakerdeck.campaigns.campaign.create_sweep`.

A sweep folder holds one run folder per point (``SWEEPDIR/p0000``, ``p0001``, …, each written by
:func:`shakerdeck.deck.render.generate` from the base spec with that point's overrides), ``sweep.json`` (the sweep's
identity: base spec hash, parameters, points) and ``sweep.csv`` (the same points as a table). Parameter values
are in the spec's units (cgs). Three parameter names are not spec fields: ``seed`` (passed to ``generate`` as
its seed), ``engine`` and ``model`` (passed to ``generate`` as such). Every point is generated (and so checked
in full) before the sweep folder is written: a bad point leaves nothing behind.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.fileio import write_json_atomic, write_text_atomic
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.specification.schema import Spec, with_overrides, without_output_only

SWEEP_FILE = "sweep.json"
TABLE_FILE = "sweep.csv"
GENERATE_KEYS = ("seed", "engine", "model")
"""Parameter names passed to ``deck.generate`` as keywords instead of spec overrides."""

Value = int | float | bool | str

_INT = re.compile(r"[+-]?\d+")
_RANGE = re.compile(r"([+-]?\d+)\.\.([+-]?\d+)")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")


def _scalar(text: str, param: str) -> Value:
    """One list element: int, float, bool (``true``/``false``) or a bare word."""
    t = text.strip()
    if not t:
        raise UserError(f"--param {param}: empty value in the list; write e.g. {param.split('=')[0]}=2,4,6")
    if _INT.fullmatch(t):
        return int(t)
    try:
        value = float(t)
    except ValueError:
        if t.lower() in ("true", "false"):
            return t.lower() == "true"
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_/.-]*", t):
            return t
        raise UserError(f"--param {param}: cannot read {t!r} as a number or word") from None
    if not math.isfinite(value):
        raise UserError(f"--param {param}: {t!r} is not a finite number")
    return value


def _number(text: str, what: str, param: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"--param {param}: {what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise UserError(f"--param {param}: {what} {text!r} is not finite")
    return value


def _count(text: str, param: str) -> int:
    if not _INT.fullmatch(text.strip()) or int(text) < 1:
        raise UserError(f"--param {param}: the point count {text!r} must be an integer ≥ 1")
    return int(text)


MAX_POINTS = 2000
"""The most points a sweep, study or map builds unless told otherwise (``--max-points``): planning checks and
generates every point before anything is written, so a typo such as ``log:50:10000:1000000`` would otherwise
plan for minutes and stage tens of GB."""


def count_values(spec: str, param: str = "") -> int:
    """How many values :func:`parse_values` reads from ``spec``, counted from the text alone (nothing built);
    a malformed text counts 1 (:func:`parse_values` then names the mistake)."""
    s = spec.strip()
    kind, _, rest = s.partition(":")
    parts = rest.split(":")
    if kind in ("lin", "log") and len(parts) == 3 and _INT.fullmatch(parts[2].strip()):
        return max(1, int(parts[2]))
    m = _RANGE.fullmatch(s)
    if m:
        return max(1, int(m.group(2)) - int(m.group(1)) + 1)
    return s.count(",") + 1


def check_point_count(n: int, max_points: int | None = MAX_POINTS, what: str = "the sweep") -> None:
    """A one-line :class:`UserError` if ``n`` points exceed ``max_points`` (``None``: no limit).

    Every layer that builds a sweep (``sweep``, ``study``, ``map``, ``crosscheck``) calls this with the count of
    its points before it builds any of them.
    """
    if max_points is not None and n > max_points:
        raise UserError(
            f"{what} would have {n} points, more than the limit of {max_points}: check the value "
            f"counts (lin:/log: take START:STOP:COUNT), or pass --max-points {n} to go past it"
        )


def parse_values(spec: str, param: str = "") -> list[Value]:
    """Values of one parameter from its text.

    Parameters
    ----------
    spec
        ``a,b,c`` (a list; numbers or words), ``lin:a:b:n`` (n evenly spaced values from a to b),
        ``log:a:b:n`` (n log-spaced values from a to b, both > 0), ``i..j`` (integers i to j inclusive).
    param
        The whole ``--param`` text, for error messages.
    """
    param = param or spec
    s = spec.strip()
    if not s:
        raise UserError(f"--param {param}: no values; write e.g. gamma_n=log:50:10000:30 or seed=1..5")
    kind, _, rest = s.partition(":")
    if kind in ("lin", "log") and rest:
        parts = rest.split(":")
        if len(parts) != 3:
            raise UserError(f"--param {param}: write {kind}:START:STOP:COUNT (got {s!r})")
        a = _number(parts[0], "start", param)
        b = _number(parts[1], "stop", param)
        n = _count(parts[2], param)
        if kind == "lin":
            if n == 1:
                return [a]
            return [a + (b - a) * k / (n - 1) for k in range(n)]
        if a <= 0 or b <= 0:
            raise UserError(f"--param {param}: log ranges need START and STOP > 0 (got {a:g}, {b:g})")
        if n == 1:
            return [a]
        la, lb = math.log(a), math.log(b)
        values: list[Value] = [math.exp(la + (lb - la) * k / (n - 1)) for k in range(n)]
        values[0], values[-1] = a, b
        return values
    m = _RANGE.fullmatch(s)
    if m:
        i, j = int(m.group(1)), int(m.group(2))
        if j < i:
            raise UserError(f"--param {param}: integer range {s!r} runs backwards; write {j}..{i}")
        return list(range(i, j + 1))
    if ".." in s:
        raise UserError(f"--param {param}: integer ranges are I..J with integers I ≤ J (got {s!r})")
    if kind in ("lin", "log"):
        raise UserError(f"--param {param}: write {kind}:START:STOP:COUNT (got {s!r})")
    return [_scalar(t, param) for t in s.split(",")]


def format_value(v: Value | None) -> str:
    """A value as the options take it: ``true``/``false``, integers and words as they are, floats in full."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, float) else str(v)


def check_value(value: Any, where: str) -> Value:
    """One parameter value given as an object (int, float, bool or word; numpy scalars as the numbers they
    hold): the value itself, or a :class:`UserError` naming ``where``."""
    item = getattr(value, "item", None)
    if item is not None and type(value).__module__ == "numpy" and getattr(value, "shape", None) == ():
        value = item()
    if isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise UserError(f"{where}: {value!r} is not a finite number")
        return value
    raise UserError(f"{where}: {value!r} is not a number, true/false or a word")


def check_param(name: str, values: Sequence[Any], where: str | None = None) -> tuple[str, list[Value]]:
    """A parameter given as a name and its values (objects, in the spec's units): the checks of ``--param``
    (a field name, values that do not repeat, integer seeds); ``where`` names it in messages (default its
    ``--param`` text)."""
    if where is None:
        where = f"--param {name}={','.join(format_value(v) for v in values)!r}"
    if not _NAME.fullmatch(name):
        raise UserError(f"{where}: {name!r} is not a spec field name (a leaf name or dotted path)")
    if isinstance(values, str) or not isinstance(values, Sequence):
        raise UserError(f"{where}: give the values as a list")
    vals = [check_value(v, where) for v in values]
    if not vals:
        raise UserError(f"{where}: no values; give at least one")
    if len(set(map(repr, vals))) != len(vals):
        raise UserError(f"{where}: values repeat; each point must be distinct")
    if name == "seed" and not all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        raise UserError(f"{where}: seeds must be integers, e.g. seed=1..5")
    return name, vals


def check_params(params: Mapping[str, Sequence[Any]], max_points: int | None = MAX_POINTS) -> dict[str, list[Value]]:
    """A sweep's parameters given as objects (``{name: values}``, the first varying slowest), checked as
    :func:`parse_params` checks the ``--param`` texts; more than ``max_points`` points are refused."""
    if not isinstance(params, Mapping):
        raise UserError(f"parameters must be a mapping {{name: values}} (got {type(params).__name__})")
    out = dict(check_param(str(k), v) for k, v in params.items())
    check_point_count(math.prod(len(v) for v in out.values()), max_points)
    return out


def parse_param(text: str) -> tuple[str, list[Value]]:
    """``name=values`` → ``(name, values)``; see :func:`parse_values` for the value forms."""
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise UserError(f"--param {text!r}: write NAME=VALUES, e.g. gamma_n=log:50:10000:30")
    if not _NAME.fullmatch(name):
        raise UserError(f"--param {text!r}: {name!r} is not a spec field name (a leaf name or dotted path)")
    return check_param(name, parse_values(values, text), f"--param {text!r}")


def parse_params(texts: Sequence[str], max_points: int | None = MAX_POINTS) -> dict[str, list[Value]]:
    """Several ``--param`` texts → ``{name: values}`` in the given order; a name may appear once.

    The points (the product of the value counts, counted from the texts before any value is built) must not
    exceed ``max_points`` (:func:`check_point_count`; ``None``: no limit).
    """
    check_point_count(math.prod(count_values(t.partition("=")[2], t) for t in texts), max_points)
    params: dict[str, list[Value]] = {}
    for text in texts:
        name, vals = parse_param(text)
        if name in params:
            raise UserError(f"--param {name} is given twice; give all its values in one --param")
        params[name] = vals
    return params


@dataclass(frozen=True)
class Point:
    """One sweep point: its index, folder name (relative to the sweep folder) and parameter values."""

    index: int
    id: str
    params: dict[str, Value]

    @property
    def overrides(self) -> dict[str, Value]:
        """Spec overrides (every parameter except ``seed``, ``engine``, ``model``)."""
        return {k: v for k, v in self.params.items() if k not in GENERATE_KEYS}

    def label(self) -> str:
        """``name=value`` pairs, values in short form."""
        return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in self.params.items())


def point_id(index: int, total: int) -> str:
    """Folder name of point ``index`` of ``total``: ``p0000`` (wider when needed)."""
    return f"p{index:0{max(4, len(str(total - 1)))}d}"


def plan_points(params: dict[str, list[Value]]) -> list[Point]:
    """Cartesian product of the parameter values, the first parameter varying slowest."""
    if not params:
        raise UserError("a sweep needs at least one --param NAME=VALUES")
    names = list(params)
    combos = list(itertools.product(*(params[n] for n in names)))
    n = len(combos)
    return [Point(i, point_id(i, n), dict(zip(names, c, strict=True))) for i, c in enumerate(combos)]


def spec_hash(spec_dict: dict[str, Any]) -> str:
    """``sha256:<hex>`` of a resolved spec (canonical JSON)."""
    text = json.dumps(spec_dict, sort_keys=True, separators=(",", ":"), default=str)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


@dataclass
class SweepRecord:
    """A sweep folder as recorded in its ``sweep.json``."""

    path: Path
    spec_hash: str
    params: dict[str, list[Value]]
    points: list[Point]
    engine: str = "lammps"
    model: str = "exact"
    seed: int | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def rundir(self, point: Point) -> Path:
        """Absolute run folder of ``point``."""
        return self.path / point.id

    def is_generated(self, point: Point) -> bool:
        """Whether the point's run folder is complete (``generate`` writes ``manifest.json`` atomically)."""
        return (self.rundir(point) / "manifest.json").is_file()

    def to_json(self) -> dict[str, Any]:
        return {
            **self.meta,
            "spec_hash": self.spec_hash,
            "engine": self.engine,
            "model": self.model,
            "seed": self.seed,
            "params": self.params,
            "points": [{"index": p.index, "id": p.id, "rundir": p.id, "params": p.params} for p in self.points],
        }


def points_table(sweep: SweepRecord) -> str:
    """``sweep.csv``: one row per point (blank where a point does not set a parameter)."""
    buf = io.StringIO()
    names = list(sweep.params)
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["index", "id", "rundir", *names, "spec_hash"])
    for p in sweep.points:
        w.writerow([p.index, p.id, p.id, *(p.params.get(n, "") for n in names), sweep.spec_hash])
    return buf.getvalue()


def load_sweep(sweepdir: str | os.PathLike[str]) -> SweepRecord:
    """Read ``SWEEPDIR/sweep.json``; a missing or unreadable one is a :class:`UserError`."""
    path = Path(sweepdir).resolve()
    f = path / SWEEP_FILE
    if not f.is_file():
        raise UserError(f"{path} is not a sweep folder (no {SWEEP_FILE}): create it with shakerdeck sweep")
    try:
        data = json.loads(f.read_text())
        points = [Point(int(p["index"]), str(p["id"]), dict(p["params"])) for p in data["points"]]
        known = {"spec_hash", "engine", "model", "seed", "params", "points"}
        return SweepRecord(
            path,
            str(data["spec_hash"]),
            {k: list(v) for k, v in data["params"].items()},
            points,
            engine=data.get("engine", "lammps"),
            model=data.get("model", "exact"),
            seed=data.get("seed"),
            meta={k: v for k, v in data.items() if k not in known},
        )
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{f} is damaged ({exc}): recreate the sweep in a new folder") from None


def point_spec(spec: Spec, point: Point) -> Spec:
    """The base spec with ``point``'s overrides, re-validated (a :class:`UserError` names the point)."""
    try:
        return with_overrides(spec, point.overrides) if point.overrides else spec
    except UserError as exc:
        raise UserError(f"point {point.id} ({point.label()}): {exc}", exc.exit_code) from None


def adopt_spec_hash(sweep: SweepRecord, digest: str) -> None:
    """Store ``digest`` as the sweep's spec hash (``sweep.json``, ``sweep.csv``): a sweep written under an older
    schema that :func:`same_resolved_spec` recognised as this one."""
    sweep.spec_hash = digest
    write_json_atomic(sweep.path / SWEEP_FILE, sweep.to_json(), durable=False)
    write_text_atomic(sweep.path / TABLE_FILE, points_table(sweep), durable=False)


def same_resolved_spec(manifest_path: Path, spec: Spec) -> bool:
    """Whether the resolved spec a run folder's manifest records is ``spec`` under today's schema.

    Fields added to the schema since the run was generated take their legacy values or defaults
    (:func:`shakerdeck.specification.schema.recorded_spec`), so a sweep made by an earlier shakerdeck is still
    recognised as the same sweep, and never as one it was not (a stock-fix run is not today's fused default).
    Fields that only choose the output's form (:data:`shakerdeck.specification.schema.OUTPUT_ONLY`: the dump
    format) are not compared: a sweep of text dumps is resumed, its new points writing the spec's format.
    """
    try:
        recorded = Manifest.read(manifest_path.parent, missing="").recorded_spec().to_dict()
        return without_output_only(recorded) == without_output_only(spec.to_dict())
    except (OSError, ValueError, KeyError, UserError):
        return False
