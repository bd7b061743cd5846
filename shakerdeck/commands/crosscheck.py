"""``shakerdeck crosscheck SPEC [--seeds K] [--variant KEY=VALUE,...]... [--at KEY=VALUES] -o DIR``: engines and
time steps compared as paired ensembles."""

from __future__ import annotations

import argparse

from shakerdeck.campaigns.batch import summary_line
from shakerdeck.commands._batch_options import add_batch_options
from shakerdeck.commands._limits import add_max_points
from shakerdeck.commands._warnings import one_line_warnings


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "crosscheck",
        help="engines and time steps compared as paired ensembles of seeds (crosscheck.json, .md, .png)",
        description="Runs every seed with every variant on the same initial data, then compares each variant "
        "with the first one seed by seed: wall-band u_y (left, right, both), psi_max, surface height, mean "
        "height, kinetic energy, rms spin, and the whole field cell by cell; mean paired difference, its "
        "standard error over seeds, a t test and a verdict. A variant: engine=lammps|reference, "
        "timestep=auto|SECONDS|t_c/N, reference_substeps=auto|N, integrator=auto|fused|stock (default: "
        "engine=lammps and engine=reference). Rerunning the same command resumes.",
    )
    p.add_argument("spec", help="base spec file (TOML)")
    p.add_argument(
        "--seeds",
        default="8",
        metavar="K|LIST",
        help="K independent initial conditions (seeds 1..K), or a list such as 3,4,5 (default 8)",
    )
    p.add_argument(
        "--variant",
        action="append",
        default=[],
        metavar="KEY=VALUE[,KEY=VALUE]",
        help="one way to run each seed; repeat (the first is the one every other is paired with)",
    )
    p.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="KEY=VALUES",
        help="the whole cross-check at each of these values (e.g. gamma_n=1e4,1e2); repeat for a grid",
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="cross-check folder")
    add_batch_options(p)
    p.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: compare the runs that have finished and write the tables",
    )
    add_max_points(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shakerdeck.comparison.plan import parse_seeds
    from shakerdeck.comparison.runner import run_crosscheck
    from shakerdeck.comparison.variants import parse_variants
    from shakerdeck.specification.schema import load_spec
    from shakerdeck.studies.knobs import parse_knobs

    with one_line_warnings():
        spec = load_spec(args.spec)
        variants, seeds, at = parse_variants(args.variant), parse_seeds(args.seeds), parse_knobs(args.at, "--at")
        out = run_crosscheck(
            spec,
            variants,
            seeds,
            at,
            outdir=args.output,
            spec_path=args.spec,
            scheduler=args.scheduler,
            np=args.np,
            max_parallel=args.max_parallel,
            partition=args.partition,
            time_limit=args.time,
            account=args.account,
            resubmit_failed=args.resubmit_failed,
            progress=not args.no_progress,
            report_only=args.report_only,
            max_points=args.max_points,
        )
    for note in out.notes:
        print(f"note: {note}")
    print(f"crosscheck {out.root}: {summary_line(out.statuses)}")
    for block in out.report["combos"]:
        base = block["variants"][0]["variant"]
        for v in block["variants"][1:]:
            s = v["paired"]["wall_uy_both"]
            where = ", ".join(f"{k.rpartition('.')[2]}={val}" for k, val in block["at"].items())
            print(f"{(where + ': ') if where else ''}{v['variant']} - {base}: wall band u_y {s['text']}")
    if out.waiting:
        how = " without --report-only" if args.report_only else ""
        print(f"{len(out.waiting)} point(s) not finished: rerun the same command{how} to complete the tables")
    for key in ("json", "md", "png"):
        print(f"{out.paths[key].name + ':':16s}{out.paths[key]}")
    return 1 if out.failed else 0
