"""``shakerdeck reproduce``: the paper's Figs. 2 and 3, transitions and restitution, with a report checking each
claim (``make demo`` runs ``--quick``)."""

from __future__ import annotations

import argparse

from shakerdeck.commands._batch_options import add_batch_options
from shakerdeck.reproduction.modes import FULL, QUICK


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "reproduce",
        help="reproduce the paper's study end to end and write a report that checks each claim",
        description="Run the paper's study as three sweeps (DIR/fig2, DIR/fig3, DIR/seeds) plus restitution, "
        "analyse them and write DIR/report.md and a self-contained DIR/report.html with a claims table. --full: "
        f"{FULL.summary}. --quick: {QUICK.summary}. A rerun reuses finished points and completes the rest; quick "
        "and full reproductions never share a folder.",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--quick", dest="mode", action="store_const", const="quick", help="the reduced study (default for a new folder)"
    )
    g.add_argument("--full", dest="mode", action="store_const", const="full", help="the paper's study")
    p.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="DIR",
        help=f"reproduction folder (default: {QUICK.outdir}/ or {FULL.outdir}/)",
    )
    p.add_argument("--spec", default=None, help="spec (default: examples/paper.toml, or the folder's own)")
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        metavar="N",
        help=f"seeds per repeated point (default: quick {QUICK.seeds}, full {FULL.seeds}, or the folder's own)",
    )
    add_batch_options(p, time_per="job")
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="DIR",
        help="a regime map folder (shakerdeck map) for the map claims; repeat for several; recorded in "
        "the folder, and maps in DIR/maps/ are found by themselves",
    )
    p.add_argument(
        "--report-only", action="store_true", help="submit nothing: analyse the finished points and write the report"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shakerdeck.api import reproduce

    out = reproduce(
        args.output,
        mode=args.mode,
        spec=args.spec,
        seeds=args.seeds,
        report_only=args.report_only,
        scheduler=args.scheduler,
        np=args.np,
        max_parallel=args.max_parallel,
        partition=args.partition,
        time_limit=args.time,
        account=args.account,
        resubmit_failed=args.resubmit_failed,
        maps=args.map,
        progress=not args.no_progress,
    )
    for note in out.notes:
        print(f"note: {note}")
    if out.links:
        print(f"{len(out.links)} point(s) share the run of an identical point of another sweep (symlinks)")
    if out.report_job:
        print(
            f"report job {out.report_job} writes {out.outdir / 'report.md'} once jobs {', '.join(out.jobs)} "
            "have succeeded"
        )
    if out.report:
        print(f"report:   {out.report['md']}")
        print(f"          {out.report['html']} (self-contained)")
        print(f"verdicts: {out.report['verdicts']}")
    if out.failed:
        print(f"{out.failed} point(s) failed: see the report's run folders table; rerun with --resubmit-failed")
        return 1
    return 0
