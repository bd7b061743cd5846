"""``run_study``: plan the points, check every option, write (or reuse) the study folder, run the unfinished
points through the batch layer, analyse the finished ones and write ``study.csv``, ``study.md`` and
``study.png``.

Every error a user can cause in the options (a key, a value, ``--at``, ``--phases``, the scheduler options) is
raised before anything is written. With the local scheduler the points run here, to their end; with SLURM or
PBS they are queued, and rerunning the same command later (or after an interruption) analyses what has finished
and writes the tables again: done points are never rerun, up-to-date analyses are reused. Interrupted (cancelled)
points are rerun, never skipped: LAMMPS points continue from their restarts, reference points from the checkpoint
a Ctrl-C or SIGTERM left (``restart/reference.npz``); a reference point killed without one is started over.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.campaigns.batch import PointStatus, Submission, submit, sweep_status
from shakerdeck.campaigns.plan import MAX_POINTS, SweepRecord
from shakerdeck.errors import UserError
from shakerdeck.specification.schema import Spec
from shakerdeck.studies.folder import STUDY_FILE, open_study, read_study
from shakerdeck.studies.knobs import Knob
from shakerdeck.studies.plan import StudyPlan, plan_study
from shakerdeck.studies.results import PointResult, analyse_points, require_dumps

CSV_FILE, MD_FILE, PNG_FILE = "study.csv", "study.md", "study.png"


@dataclass
class StudyOutcome:
    """What a study call did: its folder, plan, per-point results, the files written, the submission, the
    points' batch states, the points still queued or running in a scheduler (``waiting``), notes for the user."""

    root: Path
    plan: StudyPlan
    results: list[PointResult]
    paths: dict[str, Path]
    submission: Submission | None
    statuses: list[PointStatus] = field(default_factory=list)
    waiting: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    spec: str = ""
    """The spec file the folder's records name, as given (``spec_arg`` of ``study.json``)."""

    @property
    def failed(self) -> list[str]:
        """Ids of the points whose run failed or was cancelled."""
        return [r.point.id for r in self.results if r.state in ("failed", "cancelled")]


def study_command(spec_path: str, plan: StudyPlan, outdir: str, phases: int | None = None) -> str:
    """The ``shakerdeck study`` command line of this study."""
    parts = ["shakerdeck", "study", spec_path]
    for knob in [*plan.knobs, *plan.ats]:
        flag, _, rest = knob.text.partition(" ")
        parts += [flag, rest]
    if plan.engine != "lammps":
        parts += ["--engine", plan.engine]
    if phases:
        parts += ["--phases", str(phases)]
    return shlex.join([*parts, "-o", outdir])


def check_options(
    plan: StudyPlan,
    *,
    scheduler: str,
    np: int,
    max_parallel: int | None,
    phases: int | None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
) -> None:
    """The run and analysis options, against every point (UserError before anything is written)."""
    from shakerdeck.analysis.phases import check_phases
    from shakerdeck.campaigns.batch.scheduler import SubmitOptions
    from shakerdeck.campaigns.batch.table import scheduler as get_scheduler

    if np < 1:
        raise UserError(f"--np must be at least 1 (got {np})")
    if max_parallel is not None and max_parallel < 1:
        raise UserError(f"--max-parallel must be at least 1 (got {max_parallel})")
    reference = [p for p in plan.points if p.run_engine == "reference"]
    if np > 1 and reference:
        raise UserError(
            f"--np {np}: the reference engine runs serially and this study runs {len(reference)} "
            "point(s) with it; drop --np, or study the reference engine on its own"
        )
    if phases is not None:
        for p in plan.points:
            try:
                check_phases(phases, plan.point_spec(p).run.snapshots_per_cycle, from_spec=True)
            except UserError as exc:
                raise UserError(
                    f"{p.label()}: {exc}".replace("regenerate the run with", "set [run]"), exc.exit_code
                ) from None
    get_scheduler(scheduler).check_options(
        SubmitOptions(np=np, max_parallel=max_parallel, partition=partition, time_limit=time_limit, account=account)
    )


def interrupted_reference_runs(sweep: SweepRecord, plan: StudyPlan) -> list[str]:
    """A note per interrupted point of the reference engine that left no checkpoint (killed, not interrupted):
    the batch layer resumes it, and the run stage then starts it over itself
    (:mod:`shakerdeck.run.reference_driver`). A point interrupted by Ctrl-C or SIGTERM holds
    ``restart/reference.npz``, from which ``--resume`` continues. Nothing is written here."""
    from shakerdeck.reference.rundir import CHECKPOINT

    notes = []
    for st in sweep_status(sweep):
        point = plan.points[st.point.index]
        if (
            point.run_engine == "reference"
            and st.state == "cancelled"
            and not (sweep.rundir(st.point) / CHECKPOINT).is_file()
        ):
            notes.append(f"{point.id} ({point.label()}) was interrupted: the reference engine starts it over")
    return notes


def write_outputs(outcome: StudyOutcome, *, phases: int | None, np: int) -> None:
    """``study.csv``, ``study.md``, ``study.png`` into the study folder; their paths go to ``outcome.paths``.
    ``study.md`` names the spec (``outcome.spec``) relative to the study folder; its commands run from that
    folder."""
    from shakerdeck.campaigns.paths import shown
    from shakerdeck.studies.figure import study_png
    from shakerdeck.studies.table import csv_text, markdown, write_text

    root, plan, spec_path = outcome.root, outcome.plan, outcome.spec
    at_names = [a.name for a in plan.ats]
    spec = shown(spec_path, root)  # study.md names its paths relative to the study folder and runs from there
    command = study_command(spec, plan, ".", phases)
    outcome.paths["csv"] = write_text(root / CSV_FILE, csv_text(outcome.results, at_names))
    outcome.paths["md"] = write_text(
        root / MD_FILE,
        markdown(outcome.results, at_names, spec=spec, command=command, phases=phases, np=np, notes=plan.notes),
    )
    outcome.paths["png"] = study_png(
        outcome.results, root / PNG_FILE, title=f"{Path(spec_path).name}: one knob at a time"
    )


def run_study(
    spec: Spec,
    vary: Sequence[Knob],
    at: Sequence[Knob] = (),
    *,
    outdir: str | os.PathLike[str],
    spec_path: str | os.PathLike[str] | None = None,
    engine: str = "lammps",
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    phases: int | None = None,
    progress: bool = True,
    runner: Sequence[str] | None = None,
    max_points: int | None = MAX_POINTS,
) -> StudyOutcome:
    """Run a one-knob-at-a-time study of ``spec`` into ``outdir`` (see the module docstring).

    ``vary`` / ``at``: the knobs of ``--vary`` / ``--at`` (:func:`shakerdeck.studies.knobs.parse_knobs` reads the
    command line's, :func:`~shakerdeck.studies.knobs.knobs_of` the API's); ``spec_path``: the file ``spec`` was
    read from, which the folder's records name (``None``: the folder's own ``spec.toml``); ``engine``: the
    baseline's engine (``lammps`` or ``reference``); the scheduler options as for ``shakerdeck submit``;
    ``phases``: also the phase-resolved analysis in K bins; ``runner``: the command that starts ``shakerdeck`` for
    each point; ``max_points``: more points are refused before any is planned (``None``: no limit).
    """
    plan = plan_study(spec, vary, at, engine, max_points)
    check_options(
        plan,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        phases=phases,
        partition=partition,
        time_limit=time_limit,
        account=account,
    )
    outcome = run_plan(
        plan,
        spec_path,
        str(outdir),
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        resubmit_failed=resubmit_failed,
        phases=phases,
        progress=progress,
        runner=runner,
    )
    write_outputs(outcome, phases=phases, np=np)
    return outcome


def run_plan(
    plan: StudyPlan,
    spec_path: str | os.PathLike[str] | None,
    out_arg: str,
    *,
    scheduler: str,
    np: int,
    max_parallel: int | None,
    partition: str | None,
    time_limit: str | None,
    account: str | None,
    resubmit_failed: bool,
    phases: int | None,
    progress: bool,
    runner: Sequence[str] | None,
    outcome_type: type[StudyOutcome] = StudyOutcome,
    report_only: bool = False,
) -> StudyOutcome:
    """Open (or reuse) the plan's study folder, run its unfinished points through the batch layer and analyse
    the finished ones; an ``outcome_type`` (a :class:`StudyOutcome`) without the tables (the caller writes
    them). ``spec_path`` as for :func:`run_study`. ``report_only``: run nothing, analyse what has finished in an
    existing folder (the tables then hold the finished points only, and ``waiting`` lists the others)."""
    if report_only and not (Path(out_arg) / STUDY_FILE).is_file():
        raise UserError(
            f"{Path(out_arg).resolve()} holds no {STUDY_FILE}: nothing to report; run the same "
            "command without --report-only first"
        )
    sweep = open_study(plan, spec_path, out_arg, progress=progress)
    spec_arg = str(spec_path) if spec_path is not None else str(read_study(sweep.path).get("spec_arg", ""))
    sub: Submission | None = None
    notes: list[str] = []
    if not report_only:
        notes += interrupted_reference_runs(sweep, plan)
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
        notes += sub.notes
    statuses = sweep_status(sweep)
    states = {s.point.id: (s.state, s.reason) for s in statuses}
    if report_only:
        require_dumps(plan.points, sweep.path, states, phases=phases)
    results = analyse_points(plan.points, sweep.path, states, phases=phases, progress=progress)
    if report_only:  # everything not finished, cancelled (resumable) points too
        waiting = [s.point.id for s in statuses if s.state not in ("done", "failed")]
        if waiting:
            notes.append(f"report only: {len(waiting)} point(s) not finished are left out of the tables")
    else:
        waiting = [s.point.id for s in statuses if s.state in ("pending", "running")]
    return outcome_type(
        sweep.path, plan, results, {}, sub, statuses, waiting=waiting, notes=[*plan.notes, *notes], spec=spec_arg
    )
