"""``shakerdeck sweep SPEC --param NAME=VALUES ... -o SWEEPDIR``: one generated run folder per point."""

from __future__ import annotations

import argparse

from shakerdeck.campaigns.campaign import create_sweep
from shakerdeck.campaigns.plan import parse_params
from shakerdeck.commands._limits import add_max_points
from shakerdeck.commands._warnings import one_line_warnings
from shakerdeck.specification.schema import load_spec


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="generate one run folder per point of a parameter sweep",
        description="Generate a sweep: the cartesian product of the --param values, one run folder per "
        "point, plus SWEEPDIR/sweep.json and sweep.csv. Values: a,b,c | lin:A:B:N | log:A:B:N | "
        "I..J (cgs units). seed, engine and model are accepted as parameter names too.",
    )
    p.add_argument("spec", help="spec file (TOML)")
    p.add_argument(
        "--param",
        "-p",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="a spec field (leaf name or dotted path) and its values; repeat for more parameters",
    )
    p.add_argument("-o", "--output", required=True, metavar="SWEEPDIR", help="sweep folder to write")
    p.add_argument("--seed", type=int, default=None, help="seed for every point (default: the spec's)")
    p.add_argument("--engine", default="lammps", help="engine of the decks (default lammps)")
    p.add_argument("--model", default="exact", help="contact model of the decks (default exact)")
    add_max_points(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = parse_params(args.param, args.max_points)
    with one_line_warnings():  # an absurd drive acceleration at a point
        sweep = create_sweep(
            load_spec(args.spec),
            params,
            args.output,
            spec_path=args.spec,
            seed=args.seed,
            engine=args.engine,
            model=args.model,
            progress=not args.no_progress,
            max_points=args.max_points,
        )
    names = ", ".join(f"{k} ({len(v)})" for k, v in sweep.params.items())
    print(f"sweep {sweep.path}: {len(sweep.points)} points over {names}; submit with shakerdeck submit {sweep.path}")
    return 0
