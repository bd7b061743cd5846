"""``shakerdeck validate``: cross-check LAMMPS (plugin) against the reference integrator and theory."""

from __future__ import annotations

import argparse
import sys

from shakerdeck.errors import UserError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "validate",
        help="cross-check LAMMPS against the in-house reference integrator and restitution theory",
        description="Cases: 1 head-on restitution, 2 oblique collisions, 3 grain on a driven wall particle, "
        "4 small shaken system (trajectories vs dt; long-time statistics as paired ensembles of seeds; the full "
        "suite adds the paper's 1000 grains), 5 the paper's η claims, 6 spin relaxation of a grain held by "
        "z = 1...6 contacts, 7 spin chatter in a settled bed, 8 3D (collisions along a skew normal, the front "
        "plate, a vector spin held by 12 contacts, grains between smooth or periodic plates, a 3D slab shaken "
        "from rest). Prints a table; exit 1 if any check fails.",
    )
    p.add_argument("--quick", action="store_true", help="short averages, no paper-sized system (< 1 min)")
    p.add_argument(
        "--case", type=int, action="append", dest="cases", metavar="N", help="run only case N (repeatable; 1-8)"
    )
    p.add_argument(
        "--spec",
        metavar="SPEC",
        help="a 3D spec (TOML, [system] dimension = 3) whose slab case 8 "
        "shakes from rest in both engines (default: examples/tiny.toml as a slab)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument(
        "--seed-start",
        type=int,
        default=1,
        metavar="N",
        help="first seed of the ensembles of chaotic systems (default 1): another start repeats the "
        "statistical checks on other initial data",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shakerdeck.validation.suite import CASES, run_suite

    for c in args.cases or []:
        if c not in CASES:
            raise UserError(f"--case must be one of {sorted(CASES)} (got {c})")
    progress = None if args.json else (lambda msg: print(msg, file=sys.stderr, flush=True))
    if args.seed_start < 1:
        raise UserError(f"--seed-start must be at least 1 (got {args.seed_start})")
    spec = None
    if args.spec is not None:
        from shakerdeck.specification.schema import load_spec

        spec = load_spec(args.spec)
        if spec.system.dimension != 3:
            raise UserError(f"--spec {args.spec}: case 8 needs a 3D spec ([system] dimension = 3)")
        if args.cases and 8 not in args.cases:
            raise UserError("--spec is used by case 8 only: add --case 8")
    report = run_suite(quick=args.quick, cases=args.cases, progress=progress, seed_start=args.seed_start, spec=spec)
    print(report.to_json() if args.json else report.table())
    return 0 if report.passed else 1
