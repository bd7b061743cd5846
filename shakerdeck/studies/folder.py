"""The study folder ``DIR``: one ordinary sweep folder (``sweep.json``, ``sweep.csv``, run folders ``p0000`` …,
see :mod:`shakerdeck.campaigns.plan`) whose points are the study's, plus ``study.json`` (the study's identity and
what each point varies). ``shakerdeck submit DIR``, ``shakerdeck status DIR/p0003`` work on it as on any sweep.

Each point's run folder is written by :func:`shakerdeck.deck.render.generate` from the base spec with the point's
overrides, seed, model and deck engine. A point that runs with another engine than its deck's (``reference``)
has that engine as its manifest's ``engine``: ``shakerdeck run RUNDIR`` — what the batch layer runs — then runs
it as ``shakerdeck run RUNDIR --engine reference`` does.

A new study is built in a hidden staging folder beside ``DIR`` and moved into place when every point was
generated (every check ``generate`` makes), so a bad point leaves nothing behind. Rerunning the same study reuses
the folder and generates only missing run folders; a folder of another spec, engine, ``--vary`` or ``--at`` is
refused (a study written before the schema gained fields, whose defaults keep the old behaviour, is the same).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

from shakerdeck.campaigns.campaign import adopt_new_schema as campaign_adopt
from shakerdeck.campaigns.campaign import (
    build_folder,
    campaign_sweep,
    check_same,
    generate_missing,
    normal,
    spec_source,
    write_own_spec,
)
from shakerdeck.campaigns.plan import (
    SWEEP_FILE,
    TABLE_FILE,
    SweepRecord,
    load_sweep,
    points_table,
    spec_hash,
)
from shakerdeck.errors import UserError, refuse_dangling_link
from shakerdeck.fileio import now_iso, write_json_atomic
from shakerdeck.studies.plan import SWEEP_ENGINE, StudyPlan, StudyPoint

STUDY_FILE = "study.json"


def read_points_file(path: Path, what: str) -> dict:
    """A folder's JSON record with a list of ``points`` (``study.json``, ``map.json``); a damaged one is a
    :class:`UserError` that tells to start the ``what`` in a new folder."""
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict) or not isinstance(data.get("points"), list):
            raise ValueError("no list of points")
        return data
    except (OSError, ValueError) as exc:
        raise UserError(f"{path} is damaged ({exc}): start the {what} in a new -o folder") from None


def read_study(root: Path) -> dict:
    """``root/study.json``; a damaged one is a :class:`UserError`."""
    return read_points_file(root / STUDY_FILE, "study")


def adopt_new_schema(root: Path, old: dict, plan: StudyPlan, record_file: str = STUDY_FILE) -> bool:
    """Whether a campaign folder (study, map) written before the schema gained fields is this one (the first of
    ``plan``'s points decides: :func:`shakerdeck.campaigns.campaign.adopt_new_schema`)."""
    if not plan.points:
        return False
    first = plan.points[0]
    return campaign_adopt(root, record_file, old, first.id, plan.point_spec(first), plan.identity()["spec_hash"])


def _check_same(root: Path, old: dict, plan: StudyPlan) -> None:
    check_same(
        root,
        old,
        plan.identity(),
        lambda: adopt_new_schema(root, old, plan),
        what="study",
        flags=(("engine", "--engine"), ("vary", "--vary"), ("at", "--at")),
    )


def _sweep(plan: StudyPlan, root: Path, spec_path: str) -> SweepRecord:
    from shakerdeck import __version__

    meta = {"shakerdeck_version": __version__, "created": now_iso(), "spec_path": spec_path, "study": STUDY_FILE}
    return campaign_sweep(
        root,
        spec_hash(plan.spec.to_dict()),
        ((p.index, p.id, p.params) for p in plan.points),
        engine=SWEEP_ENGINE,
        meta=meta,
    )


def generate_points(plan: StudyPlan, points: Sequence[StudyPoint], into: Path, progress: bool) -> None:
    """Write the run folders of ``points`` into ``into`` (a :class:`UserError` names the point)."""
    from tqdm.auto import tqdm

    from shakerdeck.deck.render import generate

    for p in tqdm(points, desc="generate", unit="point", disable=not progress or not points):
        where = p.label() + (f" at {p.at_label()}" if p.at else "")
        try:
            # `shakerdeck run RUNDIR` runs the manifest's engine: chosen here, at generate time
            generate(
                plan.point_spec(p),
                into / p.id,
                seed=p.seed,
                engine=p.deck_engine,
                model=p.model,
                run_engine=p.run_engine,
            )
        except UserError as exc:
            raise UserError(f"point {p.id} ({where}): {exc}", exc.exit_code) from None


def _create(plan: StudyPlan, spec_path: str | os.PathLike[str] | None, root: Path, progress: bool) -> None:
    """Build the whole study in a staging folder, then move it to ``root`` (absent or empty)."""
    spec_arg, resolved = spec_source(spec_path, root)

    def fill(staging: Path) -> None:
        generate_points(plan, plan.points, staging, progress)
        write_own_spec(plan.spec, spec_path, staging)
        sweep = _sweep(plan, root, resolved)
        write_json_atomic(staging / SWEEP_FILE, sweep.to_json(), durable=False)
        (staging / TABLE_FILE).write_text(points_table(sweep))
        study = {
            **plan.identity(),
            "spec_path": resolved,
            "spec_arg": spec_arg,
            "created": sweep.meta["created"],
            "notes": plan.notes,
            "points": [p.to_json() for p in plan.points],
        }
        write_json_atomic(staging / STUDY_FILE, study, durable=False)

    build_folder(root, "study-new", fill)


def _complete(plan: StudyPlan, root: Path, progress: bool) -> SweepRecord:
    """The study's sweep, with run folders that have gone missing generated again."""
    sweep = load_sweep(root)
    if normal([[p.id, p.params] for p in sweep.points]) != normal([[p.id, p.params] for p in plan.points]):
        raise UserError(f"{root / SWEEP_FILE} does not list this study's points: start the study in a new -o folder")
    by_id = {p.id: p for p in plan.points}
    generate_missing(
        root,
        [p.id for p in plan.points],
        "study-new",
        lambda todo, staging: generate_points(plan, [by_id[i] for i in todo], staging, progress),
    )
    return sweep


def open_study(
    plan: StudyPlan, spec_path: str | os.PathLike[str] | None, outdir: str | os.PathLike[str], *, progress: bool = True
) -> SweepRecord:
    """Create the study folder (or reuse the one of this very study); returns its sweep. ``spec_path``: the file
    the plan's spec was read from, which the records name (``None``: the folder's own ``spec.toml``, written from
    the plan's spec)."""
    refuse_dangling_link(outdir)
    root = Path(outdir).resolve()
    if (root / STUDY_FILE).is_file():
        _check_same(root, read_study(root), plan)
        return _complete(plan, root, progress)
    if root.exists() and (not root.is_dir() or any(root.iterdir())):
        raise UserError(f"{root} exists and is not a study folder: choose a new or empty -o folder")
    _create(plan, spec_path, root, progress)
    return load_sweep(root)
