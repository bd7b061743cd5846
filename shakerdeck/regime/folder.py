"""The map folder ``DIR``: one ordinary sweep folder (``sweep.json``, ``sweep.csv``, run folders ``p0000`` …,
``batch/``; :mod:`shakerdeck.campaigns.plan`) whose points are the map's, plus ``map.json`` (the map's identity and
every point with its axis values, seed and stage). ``shakerdeck submit DIR`` and ``shakerdeck status DIR`` work on
it as on any sweep.

The sweep grows: the refinement rounds and the seeds of the boundary points are added to ``map.json`` and
``sweep.json`` (new indices after the old ones; no point changes) when the points they depend on are analysed.
A new map is built in a hidden staging folder beside ``DIR`` and moved into place when every grid point was
generated, so a bad point leaves nothing behind. Added points are written to ``map.json`` and ``sweep.json`` first
and generated after (into a staging folder inside ``DIR``, then renamed), so an interruption leaves points without
run folders, which the next call generates. A folder of another spec, axes, ``--at``, ``--hold``, ``--engine``,
``--seeds`` or ``--refine`` is refused, with one exception: a one-seed map may be rerun with ``--seeds K``
(its grid and refinement points are reused, the boundary points get their seeds; ``map.json`` records K from
then on, so the one-seed command no longer resumes it).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from shakerdeck.campaigns.campaign import (
    build_folder,
    campaign_sweep,
    check_same,
    generate_missing,
    normal,
    spec_source,
    write_own_spec,
)
from shakerdeck.campaigns.plan import SWEEP_FILE, TABLE_FILE, SweepRecord, points_table
from shakerdeck.errors import UserError, refuse_dangling_link
from shakerdeck.fileio import now_iso, write_json_atomic, write_text_atomic
from shakerdeck.regime.plan import MapPlan, MapPoint
from shakerdeck.studies.folder import adopt_new_schema, generate_points, read_points_file

MAP_FILE = "map.json"


def read_map(root: Path) -> dict:
    """``root/map.json``; a damaged one is a :class:`UserError`."""
    return read_points_file(root / MAP_FILE, "map")


def map_points(data: dict) -> list[MapPoint]:
    """The points recorded in a ``map.json`` dict."""
    try:
        return [MapPoint.from_json(d) for d in data["points"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{MAP_FILE} is damaged ({exc}): start the map in a new -o folder") from None


def _check_same(root: Path, old: dict, plan: MapPlan) -> None:
    check_same(
        root,
        old,
        plan.identity(),
        lambda: adopt_new_schema(root, old, plan.study_plan(map_points(old)[:1]), MAP_FILE),
        what="map",
        flags=(
            ("x", "--x"),
            ("y", "--y"),
            ("at", "--at"),
            ("hold", "--hold"),
            ("engine", "--engine"),
            ("seeds", "--seeds"),
            ("refine", "--refine"),
        ),
    )


def _more_seeds(root: Path, old: dict, plan: MapPlan) -> dict:
    """``old`` with ``seeds`` raised to the plan's where a one-seed map is rerun with ``--seeds K`` and differs in
    nothing else (the record is rewritten); else ``old`` unchanged, for :func:`_check_same` to judge."""
    same = {k: v for k, v in plan.identity().items() if k != "seeds"}
    if (
        old.get("seeds") != 1
        or plan.seeds <= 1
        or any(old.get(k) != v for k, v in normal(same).items())
        or any(p.seed not in (None, plan.base_seed) for p in map_points(old))
    ):
        return old
    grown = {**old, "seeds": plan.seeds}
    write_json_atomic(root / MAP_FILE, grown, durable=True)
    return grown


def _sweep(plan: MapPlan, root: Path, points: Sequence[MapPoint], meta: dict) -> SweepRecord:
    return campaign_sweep(
        root, plan.identity()["spec_hash"], ((p.index, p.id, p.params) for p in points), engine="lammps", meta=meta
    )


def _write_records(plan: MapPlan, where: Path, root: Path, record: dict, points: Sequence[MapPoint]) -> None:
    """``map.json``, ``sweep.json`` and ``sweep.csv`` of ``points`` into ``where`` (the folder or its staging)."""
    sweep = _sweep(
        plan, root, points, {k: record[k] for k in ("shakerdeck_version", "created", "spec_path")} | {"map": MAP_FILE}
    )
    write_json_atomic(where / SWEEP_FILE, sweep.to_json(), durable=False)
    write_text_atomic(where / TABLE_FILE, points_table(sweep), durable=False)
    write_json_atomic(where / MAP_FILE, {**record, "points": [p.to_json() for p in points]}, durable=False)


def _generate_missing(plan: MapPlan, root: Path, points: Sequence[MapPoint], progress: bool) -> None:
    by_id = {p.id: p for p in points}

    def into(todo: Sequence[str], staging: Path) -> None:
        sp = plan.study_plan([by_id[i] for i in todo])
        generate_points(sp, sp.points, staging, progress)

    generate_missing(root, [p.id for p in points], "map-new", into)


def open_map(
    plan: MapPlan,
    spec_path: str | os.PathLike[str] | None,
    outdir: str | os.PathLike[str],
    *,
    progress: bool = True,
    generate: bool = True,
) -> tuple[Path, list[MapPoint]]:
    """Create the map folder with its grid (or reuse the one of this very map); returns it and its points.
    ``spec_path``: the file the plan's spec was read from, which ``map.json`` names (``None``: the folder's own
    ``spec.toml``, written from the plan's spec). ``generate``: write the run folders a reused map lacks (off:
    read only, for a map another process runs)."""
    from shakerdeck import __version__

    refuse_dangling_link(outdir)
    root = Path(outdir).resolve()
    if (root / MAP_FILE).is_file():
        old = _more_seeds(root, read_map(root), plan)
        _check_same(root, old, plan)
        points = map_points(old)
        if generate:
            _generate_missing(plan, root, points, progress)
        return root, points
    if root.exists() and (not root.is_dir() or any(root.iterdir())):
        raise UserError(f"{root} exists and is not a map folder: choose a new or empty -o folder")
    points = plan.grid()
    spec_arg, resolved = spec_source(spec_path, root)
    record = {
        **plan.identity(),
        "shakerdeck_version": __version__,
        "created": now_iso(),
        "spec_path": resolved,
        "spec_arg": spec_arg,
    }

    def fill(staging: Path) -> None:
        sp = plan.study_plan(points)
        generate_points(sp, sp.points, staging, progress)
        write_own_spec(plan.given or plan.spec, spec_path, staging)
        _write_records(plan, staging, root, record, points)

    build_folder(root, "map-new", fill)
    return root, points


def add_points(
    plan: MapPlan, root: Path, points: list[MapPoint], new: Sequence[tuple], stage: str, *, progress: bool = True
) -> list[MapPoint]:
    """Append the points ``new`` (``(x, y)`` or ``(x, y, seed)``) of ``stage`` that the map lacks; returns all
    points. Each is validated before anything is written."""
    have = {p.key() for p in points}
    added: list[MapPoint] = []
    for item in new:
        x, y, seed = item[0], item[1], (item[2] if len(item) > 2 else None)
        p = plan.point(len(points) + len(added), x, y, seed, stage)
        if p.key() not in have:
            have.add(p.key())
            added.append(p)
    if not added:
        return points
    everything = [*points, *added]
    _write_records(plan, root, root, read_map(root), everything)
    _generate_missing(plan, root, added, progress)
    return everything
