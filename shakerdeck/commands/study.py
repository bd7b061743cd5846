"""``shakerdeck study SPEC --vary KEY=VALUES [--vary ...] [--at KEY=VALUES] -o DIR``: one knob at a time."""

from __future__ import annotations

import argparse

from shakerdeck.campaigns.batch import summary_line
from shakerdeck.commands._batch_options import add_batch_options
from shakerdeck.commands._limits import add_max_points
from shakerdeck.commands._warnings import one_line_warnings


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "study",
        help="one knob at a time from a spec: run, analyse, tabulate (study.csv, study.md, study.png)",
        description="For each --vary KEY and each of its values that differs from the spec, a point at each "
        "--at value, plus the baseline (the spec) at each --at value. KEY: any spec field (leaf name or "
        "section.field), or engine (lammps, liggghts, reference), model, seed. Values: a,b,c | lin:A:B:N | "
        "log:A:B:N | I..J | true/false | words (cgs units). The points are one sweep in DIR (shakerdeck submit DIR "
        "works on it); rerunning the same command resumes: done points and up-to-date analyses are reused.",
    )
    p.add_argument("spec", help="base spec file (TOML)")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=VALUES",
        help="a knob and its values; repeat for more knobs (each is varied alone)",
    )
    p.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="KEY=VALUES",
        help="run the baseline and every knob value at each of these values (e.g. gamma_n=1e4,1e2); repeat for a grid",
    )
    p.add_argument(
        "--engine",
        choices=("lammps", "reference"),
        default="lammps",
        help="engine of the baseline and the knobs (default lammps)",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="study folder")
    p.add_argument(
        "--phases",
        type=int,
        metavar="K",
        help="also the phase-resolved analysis in K bins (needs "
        "[run] snapshots_per_cycle a multiple of K); adds the wall bands' transport to the table",
    )
    add_batch_options(p)
    add_max_points(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shakerdeck.specification.schema import load_spec
    from shakerdeck.studies.knobs import parse_knobs
    from shakerdeck.studies.runner import run_study

    with one_line_warnings():
        spec = load_spec(args.spec)
        vary, at = parse_knobs(args.vary, "--vary"), parse_knobs(args.at, "--at")
        out = run_study(
            spec,
            vary,
            at,
            outdir=args.output,
            spec_path=args.spec,
            engine=args.engine,
            scheduler=args.scheduler,
            np=args.np,
            max_parallel=args.max_parallel,
            partition=args.partition,
            time_limit=args.time,
            account=args.account,
            resubmit_failed=args.resubmit_failed,
            phases=args.phases,
            progress=not args.no_progress,
            max_points=args.max_points,
        )
    for note in out.notes:
        print(f"note: {note}")
    analysed = sum(1 for r in out.results if r.pattern is not None)
    print(f"study {out.root}: {summary_line(out.statuses)}; {analysed} analysed")
    for r in out.results:
        if r.note:
            print(f"note: {r.point.id} ({r.point.label()}): {r.note}")
    if out.waiting:
        print(
            f"{len(out.waiting)} point(s) still queued or running: rerun the same command when they have "
            "finished to complete the tables"
        )
    for key in ("csv", "md", "png"):
        print(f"{out.paths[key].name + ':':11s}{out.paths[key]}")
    return 1 if out.failed else 0
