"""``shakerdeck status SWEEPDIR``: one line per point (pending/running/done/failed/cancelled), a summary."""

from __future__ import annotations

import argparse

from shakerdeck.sweep.batch import summary_line, sweep_status
from shakerdeck.sweep.plan import load_sweep


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("status", help="state of every point of a sweep",
                              description="One line per point (pending, running, done, failed or cancelled, "
                                          "with the reason) from the run folders and the scheduler.")
    p.add_argument("sweepdir", help="sweep folder written by shakerdeck sweep")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    statuses = sweep_status(load_sweep(args.sweepdir))
    for s in statuses:
        print(s.line())
    print(summary_line(statuses))
    return 0
