"""``submit``: pick a sweep's unfinished points and hand them to a scheduler of :data:`SCHEDULERS`."""

from __future__ import annotations

from collections.abc import Sequence

from shakerdeck.campaigns.batch.records import read_run_status, sweep_lock
from shakerdeck.campaigns.batch.scheduler import Submission, SubmitOptions
from shakerdeck.campaigns.batch.status import MISSING_RUNDIR, PointStatus, run_flag, sweep_status
from shakerdeck.campaigns.batch.table import scheduler as get_scheduler
from shakerdeck.campaigns.plan import Point, SweepRecord
from shakerdeck.errors import UserError


def select_points(statuses: Sequence[PointStatus], *, resubmit_failed: bool) -> tuple[list[Point], list[str]]:
    """Points to submit, and notes on what is skipped.

    Never rerun: ``done`` points and points with a queued/running job. Submitted: pending (not submitted)
    and cancelled points; failed ones too with ``resubmit_failed``.
    """
    todo, notes = [], []
    skipped_failed = [s for s in statuses if s.state == "failed" and not s.active]
    unknown_running = [s for s in statuses if s.state == "running" and not s.active]
    for s in statuses:
        if s.state == "done" or s.active or (s.state == "running" and not s.active):
            continue
        if s.state == "failed" and not resubmit_failed:
            continue
        if s.state == "pending" and s.reason == MISSING_RUNDIR:
            raise UserError(
                f"point {s.point.id} has no run folder: rerun shakerdeck sweep with the same arguments, then submit"
            )
        todo.append(s.point)
    if skipped_failed and not resubmit_failed:
        ids = ", ".join(s.point.id for s in skipped_failed)
        notes.append(
            f"{len(skipped_failed)} failed point(s) skipped ({ids}): fix them and submit with --resubmit-failed"
        )
    if unknown_running:
        notes.append(f"{len(unknown_running)} point(s) marked running outside any known job skipped")
    return todo, notes


def submit(
    sweep: SweepRecord,
    *,
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    dry_run: bool = False,
    then_analyze: bool = False,
    resubmit_failed: bool = False,
    progress: bool = True,
    runner: Sequence[str] | None = None,
) -> Submission:
    """Submit the sweep's unfinished points (see :func:`select_points`) to ``scheduler``.

    ``np``: MPI ranks per point; ``max_parallel``: points at a time (local) or the array throttle (SLURM);
    ``runner``: the command that starts ``shakerdeck`` (default: this installation's).
    """
    sched = get_scheduler(scheduler)
    if np < 1:
        raise UserError(f"--np must be at least 1 (got {np})")
    if max_parallel is not None and max_parallel < 1:
        raise UserError(f"--max-parallel must be at least 1 (got {max_parallel})")
    opts = SubmitOptions(
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        then_analyze=then_analyze,
        dry_run=dry_run,
        progress=progress,
        runner=runner,
    )
    sched.check_options(opts)
    with sweep_lock(sweep):
        statuses = sweep_status(sweep)
        points, notes = select_points(statuses, resubmit_failed=resubmit_failed)
        flags = {st.point.index: run_flag(st, read_run_status(sweep.rundir(st.point))) for st in statuses}
        if not points:
            return Submission(scheduler, [], [], [], dry_run=dry_run, notes=tuple(notes))
        sub = sched.enqueue(sweep, points, opts, flags)
    sub = sched.execute(sweep, sub, opts, flags)
    sub.notes = tuple(notes)
    return sub
