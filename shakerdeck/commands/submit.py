"""``shakerdeck submit SWEEPDIR``: run a sweep's unfinished points locally or as a SLURM/PBS job array."""

from __future__ import annotations

import argparse
import shlex

from shakerdeck.campaigns.batch import submit, summary_line, sweep_status
from shakerdeck.campaigns.plan import load_sweep
from shakerdeck.commands._batch_options import add_batch_options


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "submit",
        help="run a sweep locally or submit it as a SLURM/PBS job array",
        description="Run every point that is not done and not already queued or running: in local "
        "processes (default) or as a SLURM/PBS job array. Failed points are rerun only with "
        "--resubmit-failed.",
    )
    p.add_argument("sweepdir", help="sweep folder written by shakerdeck sweep")
    add_batch_options(p)
    p.add_argument("--dry-run", action="store_true", help="write the scripts, print the submit command only")
    p.add_argument(
        "--then-analyze",
        action="store_true",
        help="also submit `shakerdeck analyze SWEEPDIR` to run after the array succeeds (afterok)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    sweep = load_sweep(args.sweepdir)
    sub = submit(
        sweep,
        scheduler=args.scheduler,
        np=args.np,
        max_parallel=args.max_parallel,
        partition=args.partition,
        time_limit=args.time,
        account=args.account,
        dry_run=args.dry_run,
        then_analyze=args.then_analyze,
        resubmit_failed=args.resubmit_failed,
        progress=not args.no_progress,
    )
    for note in sub.notes:
        print(f"note: {note}")
    if not sub.points:
        print(f"nothing to submit: {summary_line(sweep_status(sweep))}")
        return 0
    ids = ", ".join(p.id for p in sub.points)
    if sub.dry_run:
        for s in sub.scripts:
            print(f"wrote {s}")
        for c in sub.commands:
            print(f"would run: {shlex.join(c)}")
        return 0
    if sub.ran:  # run here to their end (local), not only queued
        print(summary_line(sweep_status(sweep)))
        return 1 if sub.failed else 0
    print(f"submitted {len(sub.points)} point(s) ({ids}) as {sub.scheduler.upper()} array job {sub.job_id}")
    if sub.analyze_job_id:
        print(f"analysis job {sub.analyze_job_id} runs after job {sub.job_id} succeeds")
    return 0
