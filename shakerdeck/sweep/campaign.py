"""The campaign core: the life-cycle of a campaign folder (a study, a map, a cross-check), written once.

A campaign folder is one ordinary sweep folder (``sweep.json``, ``sweep.csv``, run folders ``p0000`` …; see
:mod:`shakerdeck.sweep.plan`) plus the campaign's own record file (``study.json``, ``map.json``) that holds its
identity and every point. What every campaign does with its folder is here:

* :func:`check_same` — a folder of another spec or other options is refused in the campaign's words; a folder
  written before the schema gained fields is adopted when its first point's recorded spec is that point's spec
  now (the ``adopt`` hook, usually :func:`adopt_new_schema`);
* :func:`build_folder` — a new folder is built whole in a hidden staging folder beside it and renamed into place,
  so a bad point leaves nothing behind;
* :func:`generate_missing` — the points whose run folders are missing (an interrupted rerun, points added by a
  later round) are generated into a staging folder inside it, then renamed in; a point folder without a
  manifest is refused as damaged;
* :func:`campaign_sweep` — the sweep of the campaign's points (the union of their parameters).

The campaigns themselves are planners (what the points are) and tables (what the analysed points mean) on top.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shakerdeck.errors import UserError
from shakerdeck.fileio import staging_folder, write_json_atomic
from shakerdeck.rundir.manifest import MANIFEST_FILE
from shakerdeck.sweep.plan import Point, SweepRecord, adopt_spec_hash, load_sweep, same_resolved_spec

if TYPE_CHECKING:
    from shakerdeck.spec.schema import Spec


def normal(data: object) -> Any:
    """``data`` as it reads back from JSON (tuples become lists)."""
    return json.loads(json.dumps(data))


def check_same(root: Path, old: Mapping[str, Any], identity: Mapping[str, Any], adopt: Callable[[], bool], *,
               what: str, flags: Iterable[tuple[str, str]]) -> None:
    """Refuse ``root`` (whose record is ``old``) unless it holds this very campaign (``identity``).

    ``adopt`` is called only when the spec hashes differ: true if the folder, written under an older schema,
    is this campaign after all (it then updates the stored hashes). ``flags``: ``(identity key, option)``
    pairs, compared in order; the first that differs is named.
    """
    new = normal(identity)
    if old.get("spec_hash") != new["spec_hash"] and not adopt():
        raise UserError(f"{root} holds a {what} of another spec ({old.get('spec_path', '?')}): choose a new -o "
                        "folder")
    for key, flag in flags:
        if old.get(key) != new[key]:
            raise UserError(f"{root} holds a {what} of this spec with other {flag} values: repeat its command "
                            "to resume it, or choose a new -o folder")


def adopt_new_schema(root: Path, record_file: str, old: Mapping[str, Any], first_id: str, first_spec: Spec,
                     digest: str) -> bool:
    """Whether a campaign folder written before the schema gained fields is this one: its first point's recorded
    spec, read with today's schema, is that point's spec now (``first_spec``;
    :func:`shakerdeck.sweep.plan.same_resolved_spec`). If so, the spec hash ``digest`` is stored in
    ``record_file`` (``old`` is its content) and in the sweep."""
    if not same_resolved_spec(root / first_id / MANIFEST_FILE, first_spec):
        return False
    write_json_atomic(root / record_file, {**old, "spec_hash": digest}, durable=False)
    adopt_spec_hash(load_sweep(root), digest)
    return True


def campaign_sweep(root: Path, digest: str, points: Iterable[tuple[int, str, Mapping[str, Any]]], *, engine: str,
                   meta: dict[str, Any]) -> SweepRecord:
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
        raise UserError(f"{root / blocked[0]} exists without manifest.json (damaged): remove it and rerun the "
                        "same command")
    return todo


def generate_missing(root: Path, ids: Sequence[str], tag: str,
                     generate_into: Callable[[Sequence[str], Path], None]) -> list[str]:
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
