"""The campaign core: the life-cycle of a campaign folder (a study, a map, a cross-check), written once.

A campaign folder is one ordinary sweep folder (``sweep.json``, ``sweep.csv``, run folders ``p0000`` …; see
:mod:`shakerdeck.campaigns.plan`) plus the campaign's own record file (``study.json``, ``map.json``) that holds its
identity and every point. What every campaign does with its folder is here:

* :func:`check_same` — a folder of another spec or other options is refused in the campaign's words; a folder
  written before the schema gained fields is adopted when its first point's recorded spec is that point's spec
  now (the ``adopt`` hook, usually :func:`adopt_new_schema`);
* :func:`build_folder` — a new folder is built whole in a hidden staging folder beside it and renamed into place,
  so a bad point leaves nothing behind;
* :func:`generate_missing` — the points whose run folders are missing (an interrupted rerun, points added by a
  later round) are generated into a staging folder inside it, then renamed in; a point folder without a
  manifest is refused as damaged;
* :func:`campaign_sweep` — the sweep of the campaign's points (the union of their parameters);
* :func:`spec_source` — the spec file a campaign's records name: the one given, else the folder's own
  ``spec.toml`` (:data:`SPEC_FILE`), written from the :class:`~shakerdeck.specification.schema.Spec` object.

:func:`create_sweep`, the sweep's own folder, goes through the same steps. The campaigns themselves are planners
(what the points are) and tables (what the analysed points mean) on top.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shakerdeck.campaigns.plan import (
    MAX_POINTS,
    SWEEP_FILE,
    TABLE_FILE,
    Point,
    SweepRecord,
    Value,
    adopt_spec_hash,
    check_params,
    load_sweep,
    plan_points,
    point_spec,
    points_table,
    same_resolved_spec,
    spec_hash,
)
from shakerdeck.errors import UserError, refuse_dangling_link
from shakerdeck.fileio import now_iso, staging_folder, write_json_atomic, write_text_atomic
from shakerdeck.rundir.manifest import MANIFEST_FILE

if TYPE_CHECKING:
    from shakerdeck.specification.schema import Spec

SPEC_FILE = "spec.toml"
"""A campaign folder's own spec file: the spec of a campaign made from a :class:`Spec` object that no file holds."""


def normal(data: object) -> Any:
    """``data`` as it reads back from JSON (tuples become lists)."""
    return json.loads(json.dumps(data))


def check_same(
    root: Path,
    old: Mapping[str, Any],
    identity: Mapping[str, Any],
    adopt: Callable[[], bool],
    *,
    what: str,
    flags: Iterable[tuple[str, str]],
    see: Path | None = None,
) -> None:
    """Refuse ``root`` (whose record is ``old``) unless it holds this very campaign (``identity``).

    ``adopt`` is called only when the spec hashes differ: true if the folder, written under an older schema,
    is this campaign after all (it then updates the stored hashes). ``flags``: ``(identity key, option)``
    pairs, compared in order; the first that differs is named. ``see``: the file that holds the folder's
    command, named when it exists.
    """
    new = normal(identity)
    if old.get("spec_hash") != new["spec_hash"] and not adopt():
        raise UserError(f"{root} holds a {what} of another spec ({old.get('spec_path', '?')}): choose a new -o folder")
    where = f" (see {see})" if see is not None and see.is_file() else ""
    for key, flag in flags:
        if old.get(key) != new[key]:
            raise UserError(
                f"{root} holds a {what} of this spec with other {flag} values: repeat its command"
                f"{where} to resume it, or choose a new -o folder"
            )


def adopt_new_schema(
    root: Path, record_file: str | None, old: Mapping[str, Any], first_id: str, first_spec: Spec, digest: str
) -> bool:
    """Whether a campaign folder written before the schema gained fields is this one: its first point's recorded
    spec, read with today's schema, is that point's spec now (``first_spec``;
    :func:`shakerdeck.campaigns.plan.same_resolved_spec`). If so, the spec hash ``digest`` is stored in
    ``record_file`` (``old`` is its content; ``None``: a sweep, whose record is ``sweep.json``) and in the sweep."""
    if not same_resolved_spec(root / first_id / MANIFEST_FILE, first_spec):
        return False
    if record_file is not None:
        write_json_atomic(root / record_file, {**old, "spec_hash": digest}, durable=False)
    adopt_spec_hash(load_sweep(root), digest)
    return True


def campaign_sweep(
    root: Path, digest: str, points: Iterable[tuple[int, str, Mapping[str, Any]]], *, engine: str, meta: dict[str, Any]
) -> SweepRecord:
    """The sweep of a campaign's points (``(index, id, params)``): its parameters are the union of theirs, in
    the order they first appear."""
    params: dict[str, list[Any]] = {}
    out: list[Point] = []
    for index, pid, point_params in points:
        for k, v in point_params.items():
            if v not in params.setdefault(k, []):
                params[k].append(v)
        out.append(Point(index, pid, dict(point_params)))
    return SweepRecord(root, digest, params, out, engine=engine, meta=meta)


def build_folder(root: Path, tag: str, fill: Callable[[Path], None]) -> None:
    """Build a new campaign folder: ``fill(staging)`` writes everything into a hidden staging folder beside
    ``root`` (absent or empty: checked by the caller), which then becomes ``root``."""
    staging = staging_folder(root, tag)
    try:
        fill(staging)
        root.parent.mkdir(parents=True, exist_ok=True)
        if root.is_dir():
            root.rmdir()  # empty: checked by the caller
        os.rename(staging, root)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def missing_points(root: Path, ids: Sequence[str]) -> list[str]:
    """The point ids whose run folder has no manifest; a point folder without one is refused as damaged."""
    todo = [i for i in ids if not (root / i / MANIFEST_FILE).is_file()]
    blocked = [i for i in todo if (root / i).exists()]
    if blocked:
        raise UserError(
            f"point {blocked[0]}: {root / blocked[0]} exists without manifest.json (damaged): remove it "
            "and rerun the same command"
        )
    return todo


def generate_missing(
    root: Path, ids: Sequence[str], tag: str, generate_into: Callable[[Sequence[str], Path], None]
) -> list[str]:
    """Generate the run folders of ``ids`` that ``root`` lacks (:func:`missing_points`):
    ``generate_into(todo, staging)`` writes them into a staging folder inside ``root``, then each is renamed
    in. Returns the ids generated."""
    todo = missing_points(root, ids)
    if todo:
        staging = staging_folder(root / "points", tag)
        try:
            generate_into(todo, staging)
            for i in todo:
                (staging / i).rename(root / i)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    return todo


def spec_source(spec_path: str | os.PathLike[str] | None, root: Path) -> tuple[str, str]:
    """``(spec_arg, spec_path)`` that a campaign's records name: the spec file as given and resolved, or, for a
    spec given as an object only (``spec_path`` None), the folder's own ``spec.toml``
    (:func:`write_own_spec` writes it)."""
    if spec_path is None:
        own = str(root / SPEC_FILE)
        return own, own
    return str(spec_path), str(Path(spec_path).resolve())


def write_own_spec(spec: Spec, spec_path: str | os.PathLike[str] | None, where: Path) -> None:
    """The folder's own ``spec.toml`` into ``where`` (the folder or its staging), when no file holds the spec."""
    if spec_path is None:
        spec.save(where / SPEC_FILE)


def create_sweep(
    spec: Spec,
    params: Mapping[str, Sequence[Value]],
    sweepdir: str | os.PathLike[str],
    *,
    spec_path: str | os.PathLike[str] | None = None,
    seed: int | None = None,
    engine: str = "lammps",
    model: str = "exact",
    progress: bool = True,
    max_points: int | None = MAX_POINTS,
) -> SweepRecord:
    """Write a sweep folder: ``sweep.json``, ``sweep.csv`` and one generated run folder per point of the cartesian
    product of ``params`` (``{name: values}``, values in the spec's units, the first varying slowest).

    ``spec_path``: the file ``spec`` was read from, which ``sweep.json`` names (``None``: the folder's own
    ``spec.toml``, written from ``spec``). More than ``max_points`` points (``None``: no limit) are refused before
    anything is planned. Every point is checked in full (its overridden spec, derived quantities, geometry, deck:
    all that ``generate`` checks) before anything is written: a new sweep is built in a staging folder
    (:func:`build_folder`), so a bad point is a :class:`UserError` naming it and its field and leaves no sweep
    folder behind. Re-running with the same spec and parameters generates only the points still missing
    (:func:`generate_missing`); a folder made from another spec or other parameters is refused (:func:`check_same`).
    """
    from shakerdeck import __version__

    params = check_params(params, max_points)
    digest = spec_hash(spec.to_dict())
    points = plan_points(params)
    refuse_dangling_link(sweepdir)
    root = Path(sweepdir).resolve()
    specs = {p.id: point_spec(spec, p) for p in points}

    def into(todo: Sequence[Point], staging: Path) -> None:
        from tqdm.auto import tqdm

        from shakerdeck.deck.render import generate

        for p in tqdm(todo, desc="generate", unit="point", disable=not progress or not todo):
            kw: dict[str, Any] = {
                k: p.params.get(k, default) for k, default in (("seed", seed), ("engine", engine), ("model", model))
            }
            try:
                generate(specs[p.id], staging / p.id, **kw)
            except UserError as exc:
                raise UserError(f"point {p.id} ({p.label()}): {exc}", exc.exit_code) from None

    identity = {"spec_hash": digest, "params": params, "engine": engine, "model": model, "seed": seed}
    if (root / SWEEP_FILE).is_file():
        old = load_sweep(root).to_json()
        first = points[0]
        check_same(
            root,
            old,
            identity,
            lambda: adopt_new_schema(root, None, old, first.id, specs[first.id], digest),
            what="sweep",
            flags=(("params", "--param"), ("seed", "--seed"), ("engine", "--engine"), ("model", "--model")),
        )
        sweep = load_sweep(root)
        by_id = {p.id: p for p in sweep.points}
        generate_missing(root, list(by_id), "new", lambda todo, staging: into([by_id[i] for i in todo], staging))
        return sweep
    if root.exists() and (not root.is_dir() or any(root.iterdir())):
        raise UserError(f"{root} exists and is not a sweep folder: choose a new or empty -o folder")
    sweep = SweepRecord(
        root,
        digest,
        params,
        points,
        engine=engine,
        model=model,
        seed=seed,
        meta={"shakerdeck_version": __version__, "created": now_iso(), "spec_path": spec_source(spec_path, root)[1]},
    )

    def fill(staging: Path) -> None:
        into(points, staging)
        write_own_spec(spec, spec_path, staging)
        write_json_atomic(staging / SWEEP_FILE, sweep.to_json(), durable=False)
        write_text_atomic(staging / TABLE_FILE, points_table(sweep), durable=False)

    build_folder(root, "new", fill)
    return sweep
