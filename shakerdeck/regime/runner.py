"""``run_map``: check every option, write (or reuse) the map folder, run its points through the batch layer
stage by stage — the grid, each refinement round, the seeds of the boundary points and their extension rounds —
analysing the finished ones between stages, and write ``map.csv``, ``map.md``, ``map.png`` and ``boundary.csv``.
``collapse``: the boundary points of several maps on one figure.

Every error a user can cause in the options (a key, a value, ``--hold``, ``--refine``, ``--seeds``, ``--phases``,
the scheduler options) is raised before anything is written: the grid is planned and each of its points' spec
validated first. With the local scheduler the whole map runs here; with SLURM or PBS a call queues the stage it
can and returns, and rerunning the same command later (or after an interruption, Ctrl-C included) analyses what
has finished, plans the next stage and writes the tables again: done points are never rerun, up-to-date analyses
are reused, a stage's points follow from the analyses of the stages before it.
"""

from __future__ import annotations

import csv
import itertools
import math
import os
import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.campaigns.batch import PointStatus, submit, sweep_status
from shakerdeck.campaigns.plan import MAX_POINTS, Value, check_point_count, load_sweep
from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso, write_json_atomic
from shakerdeck.regime import boundary as bnd
from shakerdeck.regime.axes import (
    DERIVED_KEYS,
    DRIVE_KEYS,
    FREQUENCY,
    Axis,
    check_axes,
    parse_hold,
    resolve,
)
from shakerdeck.regime.folder import MAP_FILE, add_points, map_points, open_map, read_map
from shakerdeck.regime.plan import (
    EXTEND_ROUNDS,
    GRID,
    SEEDS,
    MapPlan,
    MapPoint,
    check_plan,
    extend_stage,
    next_refinement,
    refine_stage,
    seed_extension,
    seed_points,
)
from shakerdeck.specification.schema import Spec
from shakerdeck.studies.knobs import Knob
from shakerdeck.studies.plan import format_value
from shakerdeck.studies.results import PointResult, analyse_points, require_dumps
from shakerdeck.studies.runner import check_options, interrupted_reference_runs

CSV_FILE, MD_FILE, PNG_FILE, BOUNDARY_FILE = "map.csv", "map.md", "map.png", "boundary.csv"
COLLAPSE_PNG, COLLAPSE_CSV = "collapse.png", "collapse.csv"


@dataclass
class MapOutcome:
    """What a map call did: its folder, plan, points, results and rows, boundary records, files written, the
    points' batch states, the points still queued or running (``waiting``), the stage reached, notes."""

    root: Path
    plan: MapPlan
    points: list[MapPoint]
    results: list[PointResult]
    rows: list[dict]
    bounds: list[dict]
    paths: dict[str, Path]
    statuses: list[PointStatus] = field(default_factory=list)
    waiting: list[str] = field(default_factory=list)
    stage: str = GRID
    notes: list[str] = field(default_factory=list)

    @property
    def failed(self) -> list[str]:
        return [r.point.id for r in self.results if r.state in ("failed", "cancelled")]


def fixed_overrides(spec: Spec, at: Sequence[Knob], axes: Sequence[Axis]) -> tuple[Spec, dict[str, Value]]:
    """``--at KEY=VALUE`` knobs (one value each, spec fields only) applied to ``spec``."""
    from shakerdeck.specification.schema import with_overrides

    fixed: dict[str, Value] = {}
    for knob in at:
        if knob.key in ("seed", "engine", "model") or len(knob.values) != 1:
            raise UserError(
                f"{knob.text}: --at takes one value of a spec field (e.g. --at frequency=5); vary more on an axis"
            )
        twin = next((a for a in axes if a.key == knob.key), None)
        if twin is not None or knob.key in fixed:
            raise UserError(
                f"{knob.text}: {knob.name} is already " + (f"the axis {twin.text}" if twin else "given by another --at")
            )
        fixed[knob.key] = knob.values[0]
    try:
        return (with_overrides(spec, fixed) if fixed else spec), fixed
    except UserError as exc:
        raise UserError(f"--at {' '.join(_at_texts(at))}: {exc}", exc.exit_code) from None


def _at_texts(at: Sequence[Knob]) -> tuple[str, ...]:
    """The ``KEY=VALUE`` texts of the ``--at`` knobs (as written on the command line)."""
    return tuple(k.text.removeprefix("--at ") for k in at)


def plan_map(
    spec: Spec,
    x: Axis,
    y: Axis,
    *,
    hold: str | None = None,
    seeds: int = 1,
    refine: int = 0,
    engine: str = "lammps",
    at: Sequence[Knob] = (),
    max_points: int | None = MAX_POINTS,
) -> MapPlan:
    """The map's plan from its axes (:func:`~shakerdeck.regime.axes.parse_axis` reads the command line's,
    :func:`~shakerdeck.regime.axes.axis_of` the API's) and ``--at`` knobs; its grid is validated point by point
    (UserError otherwise), and a grid of more than ``max_points`` points is refused before any is built
    (``None``: no limit)."""
    check_point_count(len(x.values) * len(y.values), max_points, "the map's grid")
    held = check_axes(x, y, parse_hold(hold))
    fixed_spec, fixed = fixed_overrides(spec, at, (x, y))
    plan = MapPlan(
        fixed_spec,
        x,
        y,
        held,
        engine=engine,
        seeds=seeds,
        refine=refine,
        fixed=fixed,
        fixed_texts=_at_texts(at),
        given=spec,
    )
    check_plan(plan)
    for axis in (x, y):
        check_axis_values(plan, axis)
    plan.grid()
    xs = sorted(float(v) for v in x.values) if refine else []
    for x0, x1 in itertools.pairwise(xs):  # the finest point the refinement can ask for in each interval
        finest = math.exp(math.log(x0) + math.log(x1 / x0) / 2**refine) if x.log else x0 + (x1 - x0) / 2**refine
        try:
            plan.params(finest, y.values[0], None)
        except UserError as exc:
            raise UserError(
                f"--refine {refine}: {x.text} cannot be bisected {refine} times (a point it would ask "
                f"for is refused: {exc})",
                exc.exit_code,
            ) from None
    return plan


def check_axis_values(plan: MapPlan, axis: Axis) -> None:
    """Each value of ``axis`` alone (the other knob at the spec's value): a bad one is a UserError naming it."""
    from shakerdeck.specification.schema import with_overrides

    hold = None if not axis.is_drive else plan.hold or (FREQUENCY if axis.key in DERIVED_KEYS else None)
    for v in axis.values:
        try:
            params = resolve(plan.spec, {axis.key: v}, hold)
            with_overrides(plan.spec, {k: w for k, w in params.items() if k != "model"})
        except UserError as exc:
            raise UserError(f"{axis.text}: {axis.name} = {format_value(v)}: {exc}", exc.exit_code) from None


def map_command(spec_path: str, plan: MapPlan, outdir: str, phases: int | None = None) -> str:
    """The ``shakerdeck map`` command line of this map."""
    parts = ["shakerdeck", "map", spec_path, "--x", plan.x.text.partition(" ")[2], "--y", plan.y.text.partition(" ")[2]]
    for text in plan.fixed_texts:
        parts += ["--at", text]
    if plan.hold:
        parts += ["--hold", plan.hold.removeprefix("drive.")]
    if plan.seeds > 1:
        parts += ["--seeds", str(plan.seeds)]
    if plan.refine:
        parts += ["--refine", str(plan.refine)]
    if plan.engine != "lammps":
        parts += ["--engine", plan.engine]
    if phases:
        parts += ["--phases", str(phases)]
    return shlex.join([*parts, "-o", outdir])


def _u_values(
    points: Sequence[MapPoint], rows: Sequence[dict], key: str = "wall_band_uy_both"
) -> dict[str, float | None]:
    """Point id → wall-band u_y both walls (``key``: or its ``_sem``; ``None`` without an analysis)."""
    return {p.id: r.get(key) for p, r in zip(points, rows, strict=True)}


def _planning_sems(plan: MapPlan, points: Sequence[MapPoint], rows: Sequence[dict]) -> dict[str, float | None]:
    """Point id → the SE the planning judges a run's own u_y by: its blocked SE inflated by the excess measured
    from the map's points with ≥ 2 seeds so far (:mod:`shakerdeck.analysis.scatter`; 1 where there are none)."""
    from shakerdeck.regime.table import point_stats

    k = point_stats(plan, rows)[1]
    return {
        p.id: (None if (s := r.get("wall_band_uy_both_sem")) is None else math.sqrt(k) * s)
        for p, r in zip(points, rows, strict=True)
    }


def _stages(plan: MapPlan) -> list[str]:
    seeds = [SEEDS, *(extend_stage(r) for r in range(1, EXTEND_ROUNDS + 1))] if plan.seeds > 1 else []
    return [GRID, *(refine_stage(r) for r in range(1, plan.refine + 1)), *seeds]


def run_map(
    spec: Spec,
    x: Axis,
    y: Axis,
    *,
    outdir: str | os.PathLike[str],
    spec_path: str | os.PathLike[str] | None = None,
    hold: str | None = None,
    seeds: int = 1,
    refine: int = 0,
    phases: int | None = None,
    engine: str = "lammps",
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    progress: bool = True,
    at: Sequence[Knob] = (),
    runner: Sequence[str] | None = None,
    report_only: bool = False,
    max_points: int | None = MAX_POINTS,
) -> MapOutcome:
    """Run (or continue) the map of ``spec`` over the axes ``x`` × ``y`` into ``outdir`` (see the module
    docstring); ``spec_path``: the file ``spec`` was read from, which ``map.json`` names (``None``: the folder's own
    ``spec.toml``); ``at``: ``--at`` knobs of one value each, overrides of the whole map; the scheduler options
    as for ``shakerdeck submit``. ``report_only``: run and plan nothing — the tables from the points of the
    existing folder that have finished, as far as the stages they complete reach (``map.json`` is left alone, so
    a map still running elsewhere keeps its record)."""
    from shakerdeck.regime.table import map_row, with_point_stats

    out_arg = str(outdir)
    plan = plan_map(spec, x, y, hold=hold, seeds=seeds, refine=refine, engine=engine, at=at, max_points=max_points)
    check_options(
        plan.study_plan(plan.grid()),
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        phases=phases,
        partition=partition,
        time_limit=time_limit,
        account=account,
    )
    if report_only and not (Path(out_arg) / MAP_FILE).is_file():
        raise UserError(
            f"--report-only: {Path(out_arg).resolve()} is not a map folder (no {MAP_FILE}); run the map first"
        )
    root, points = open_map(plan, spec_path, out_arg, progress=progress, generate=not report_only)
    spec_arg = str(spec_path) if spec_path is not None else str(read_map(root).get("spec_arg", ""))
    rows: list[dict] = []
    notes: list[str] = []
    stage = GRID
    for stage in _stages(plan):
        if stage != GRID:
            values, sems = _u_values(points, rows), _planning_sems(plan, points, rows)
            if stage == SEEDS:
                new: list[tuple] = list(seed_points(plan, points, values, sems, plan.z))
            elif stage.startswith(SEEDS):
                new = list(seed_extension(plan, points, values, sems, plan.z))
            else:
                new = list(next_refinement(plan, points, values, int(stage.split("-")[1]), sems, plan.z))
            if report_only:
                unplanned = _not_in_map(plan, points, new, stage)
                if unplanned:
                    notes.append(
                        f"report-only: stage {stage} has {len(unplanned)} point(s) not in the map yet; "
                        "the tables end at the stage before it"
                    )
                    waiting = unplanned
                    break
            else:
                points = add_points(plan, root, points, new, stage, progress=progress)
        sweep = load_sweep(root)
        sp = plan.study_plan(points)
        if not report_only:
            notes += interrupted_reference_runs(sweep, sp)
            sub = submit(
                sweep,
                scheduler=scheduler,
                np=np,
                max_parallel=max_parallel,
                partition=partition,
                time_limit=time_limit,
                account=account,
                resubmit_failed=resubmit_failed,
                progress=progress,
                runner=runner,
            )
            notes += [n for n in sub.notes if n not in notes]
        statuses = sweep_status(sweep)
        states = {s.point.id: (s.state, s.reason) for s in statuses}
        if report_only:
            require_dumps(sp.points, root, states, phases=phases)
        results = analyse_points(sp.points, root, states, phases=phases, progress=progress)
        rows = with_point_stats(plan, [map_row(plan, p, r) for p, r in zip(points, results, strict=True)])
        # with --report-only a cancelled point (an interrupted map) is one not run yet: a rerun resumes it
        waiting = [
            s.point.id
            for s in statuses
            if s.state in ("pending", "running") or (report_only and s.state == "cancelled")
        ]
        if waiting:
            notes.append(
                f"stage {stage}: {len(waiting)} point(s) queued, running or interrupted; rerun the same "
                "command (without --report-only) to finish them, plan the next stage and complete the "
                "tables"
            )
            break
    bounds = bnd.boundaries(plan, rows)
    outcome = MapOutcome(root, plan, points, results, rows, bounds, {}, statuses, waiting, stage, notes)
    write_outputs(outcome, spec_arg, out_arg, phases=phases, np=np, record=not report_only)
    return outcome


def _not_in_map(plan: MapPlan, points: Sequence[MapPoint], new: Sequence[tuple], stage: str) -> list[str]:
    """The points of ``new`` (as for :func:`add_points`) that the map lacks, as ``x, y, seed`` texts."""
    have = {p.key() for p in points}
    out = []
    for item in new:
        x, y, seed = item[0], item[1], (item[2] if len(item) > 2 else None)
        if plan.point(0, x, y, seed, stage).key() not in have:
            out.append(f"{format_value(x)}, {format_value(y)}, seed {seed if seed is not None else plan.base_seed}")
    return out


def write_outputs(
    outcome: MapOutcome, spec_path: str, outdir: str, *, phases: int | None, np: int, record: bool = True
) -> None:
    """``map.csv``, ``boundary.csv``, ``map.md``, ``map.png`` into the map folder (paths in ``outcome.paths``);
    ``record``: also say in ``map.json`` whether the tables hold every stage."""
    from shakerdeck.regime.figure import map_png
    from shakerdeck.regime.table import csv_text, markdown
    from shakerdeck.studies.table import write_text

    root, plan = outcome.root, outcome.plan
    notes = list(outcome.notes)
    if outcome.waiting:
        notes.insert(0, f"INCOMPLETE: {len(outcome.waiting)} point(s) of stage {outcome.stage} have not finished")
    p = outcome.paths
    p["csv"] = write_text(root / CSV_FILE, csv_text(plan, outcome.rows))
    p["boundary"] = write_text(root / BOUNDARY_FILE, bnd.csv_text(outcome.bounds))
    p["md"] = write_text(
        root / MD_FILE,
        markdown(
            plan,
            outcome.points,
            outcome.results,
            outcome.rows,
            outcome.bounds,
            spec=spec_path,
            command=map_command(spec_path, plan, outdir, phases),
            phases=phases,
            np=np,
            notes=notes,
        ),
    )
    p["png"] = map_png(
        plan,
        outcome.rows,
        outcome.bounds,
        root / PNG_FILE,
        title=f"{Path(spec_path).name}: wall-band u_y; hatched = undecided (|u_y| < {plan.z:.2f} SE, error model)",
    )
    if not record:
        return
    info = read_map(root)  # the tables are written: say whether they hold every stage (the claims read it)
    done = not outcome.waiting and outcome.stage == _stages(plan)[-1]
    write_json_atomic(
        root / MAP_FILE, {**info, "complete": done, "stage": outcome.stage, "tables": now_iso()}, durable=False
    )


def _read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def collapse(dirs: Sequence[str | os.PathLike[str]], outdir: str | os.PathLike[str]) -> dict[str, Path]:
    """``collapse.png`` and ``collapse.csv`` in ``outdir`` from the wall-flow crossings along the drive axis of
    each map folder in ``dirs`` (read from ``map.json`` and ``boundary.csv``)."""
    from shakerdeck.regime.figure import collapse_png
    from shakerdeck.studies.table import write_text

    if not dirs:
        raise UserError("--collapse needs at least one map folder")
    maps = []
    extra = [f"{q}_{end}" for q in bnd.SPREAD for end in ("min", "max", "2se_lo", "2se_hi")]
    lines = [",".join(["map", "fixed_name", "fixed_value", "decided", *bnd.SPREAD, *extra])]
    for d in dirs:
        root = Path(d).resolve()
        if not (root / MAP_FILE).is_file():
            raise UserError(f"{root} is not a map folder (no {MAP_FILE}): make it with shakerdeck map")
        if not (root / BOUNDARY_FILE).is_file():
            raise UserError(f"{root} has no {BOUNDARY_FILE} yet: rerun its shakerdeck map command")
        info = read_map(root)
        map_points(info)
        x, y = info["x"], info["y"]
        along = "x" if x["key"] in DRIVE_KEYS else "y" if y["key"] in DRIVE_KEYS else None
        if along is None:
            raise UserError(
                f"{root}: neither axis is a drive quantity (amplitude, frequency, gamma, "
                "drive_velocity): its boundary has no drive to collapse"
            )
        fixed = y if along == "x" else x
        pts = []
        for r in _read_csv(root / BOUNDARY_FILE):
            if r["kind"] != "wall_flow" or r["along"] != along or not r["value"] or not r["Gamma"]:
                continue
            p: dict = {
                "fixed_value": float(r["fixed_value"]) if _is_float(r["fixed_value"]) else None,
                "decided": r.get("decided") == "true",
            }
            for q in bnd.SPREAD:  # the error bar: the seeds' own crossings and the crossing's ± 2 SE together
                p[q] = float(r[q])
                ends = [float(v) for e in ("min", "max", "2se_lo", "2se_hi") if (v := r.get(f"{q}_{e}"))]
                p[f"{q}_lo"], p[f"{q}_hi"] = min([p[q], *ends]), max([p[q], *ends])
            pts.append(p)
            lines.append(
                ",".join(
                    [
                        root.name,
                        fixed["name"],
                        r["fixed_value"],
                        r.get("decided", ""),
                        *(r[q] for q in bnd.SPREAD),
                        *(r.get(c, "") for c in extra),
                    ]
                )
            )
        maps.append((root.name, pts, {"fixed_name": fixed["name"], "fixed_log": bool(fixed.get("log"))}))
    out = Path(outdir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    return {
        "png": collapse_png(maps, out / COLLAPSE_PNG),
        "csv": write_text(out / COLLAPSE_CSV, "\n".join(lines) + "\n"),
    }


def collapse_spreads(dirs: Sequence[str | os.PathLike[str]]) -> dict[str, float]:
    """The RMS spread of ln Γ, ln Aω/√(gL), ln A/d̄ of the maps' decided boundary points within groups of the same
    other knob holding ≥ 2 frequencies (the measure of the claims table's ``velocity_indicator``); NaN without
    such groups."""
    from shakerdeck.regime.reading import boundary_groups, collapse_spread, read_map_folder

    groups = boundary_groups([read_map_folder(d) for d in dirs])
    return {q: collapse_spread(groups, q) for q in bnd.SPREAD}


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
