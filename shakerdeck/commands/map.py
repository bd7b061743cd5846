"""``shakerdeck map SPEC --x KEY=VALUES --y KEY=VALUES [--at KEY=VALUE] [--hold Q] [--seeds K] [--refine N]
[--phases K] -o DIR``:
a regime map; ``shakerdeck map --collapse DIR1 DIR2 … -o OUT``: their boundaries against Γ, Aω/√(gL), A/d̄."""

from __future__ import annotations

import argparse
import math

from shakerdeck.campaigns.batch import summary_line
from shakerdeck.commands._batch_options import add_batch_options
from shakerdeck.commands._limits import add_max_points
from shakerdeck.commands._warnings import one_line_warnings
from shakerdeck.errors import UserError
from shakerdeck.studies.plan import short_value


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "map",
        help="a regime map over two knobs: run, analyse, locate the u_y = 0 boundary (map.csv, map.png)",
        description="A grid of two knobs (--x, --y: any key study accepts, or the derived drive keys gamma = "
        "Aω²/g and drive_velocity = Aω/√(gL), with --hold naming the drive quantity kept at the spec's value; "
        "default frequency), run as one sweep in DIR (shakerdeck submit DIR works on it), analysed and drawn. "
        "--refine N bisects each row where the wall-band u_y changes sign N times; --seeds K runs every boundary "
        "point with K seeds. Rerunning the same command resumes: done points and up-to-date analyses are reused. "
        "--collapse DIR ... -o OUT draws the boundaries of several maps against Γ, Aω/√(gL) and A/d̄.",
    )
    p.add_argument("spec", nargs="?", help="base spec file (TOML)")
    p.add_argument("--x", metavar="KEY=VALUES", help="the horizontal knob and its values (rows are bisected in x)")
    p.add_argument("--y", metavar="KEY=VALUES", help="the vertical knob and its values")
    p.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a spec field fixed for the whole map (e.g. --at frequency=5 --at walls.bottom=smooth); repeat for more",
    )
    p.add_argument(
        "--hold",
        metavar="Q",
        help="with a derived drive axis: the drive quantity held at the spec's "
        "value (amplitude, frequency, gamma, drive_velocity; default frequency)",
    )
    p.add_argument("--seeds", type=int, default=1, metavar="K", help="seeds of every boundary point (default 1)")
    p.add_argument(
        "--refine", type=int, default=0, metavar="N", help="bisection rounds of every sign change along x (default 0)"
    )
    p.add_argument("--phases", type=int, metavar="K", help="also the phase-resolved analysis in K bins")
    p.add_argument("--engine", choices=("lammps", "reference"), default="lammps", help="engine (default lammps)")
    p.add_argument("--collapse", nargs="+", metavar="DIR", help="map folders whose boundaries to collapse")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="run and plan nothing: write the tables from the "
        "finished points of the existing map folder (e.g. while it is still running)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="DIR",
        help="map folder (with --collapse: where collapse.png and collapse.csv go)",
    )
    add_batch_options(p)
    add_max_points(p)
    p.set_defaults(func=run)


def _collapse(args: argparse.Namespace) -> int:
    from shakerdeck.regime.runner import collapse, collapse_spreads

    if args.spec or args.x or args.y or args.at:
        raise UserError("--collapse takes map folders only: drop SPEC, --x, --y and --at")
    with one_line_warnings():
        paths = collapse(args.collapse, args.output)
    spreads = collapse_spreads(args.collapse)
    if all(math.isnan(v) for v in spreads.values()):
        print("no decided boundary points at two or more frequencies for the same other knob: no spread to compare")
    else:
        print(
            "RMS spread of ln(value) at the boundary, within groups of equal other knob: "
            + ", ".join(f"{k} {v:.3f}" for k, v in spreads.items())
        )
    for key in ("png", "csv"):
        print(f"{paths[key].name + ':':14s}{paths[key]}")
    return 0


def run(args: argparse.Namespace) -> int:
    from shakerdeck.regime.axes import parse_axis
    from shakerdeck.regime.runner import run_map
    from shakerdeck.specification.schema import load_spec
    from shakerdeck.studies.knobs import parse_knob

    if args.collapse:
        if args.report_only:
            raise UserError("--report-only is for a map folder; --collapse only reads folders anyway")
        return _collapse(args)
    if not args.spec or not args.x or not args.y:
        raise UserError("shakerdeck map needs SPEC, --x KEY=VALUES and --y KEY=VALUES (or --collapse DIR ...)")
    with one_line_warnings():
        x, y = parse_axis(args.x, "--x"), parse_axis(args.y, "--y")
        spec = load_spec(args.spec)
        at = [parse_knob(text, "--at") for text in args.at]  # one value each: run_map checks them together
        out = run_map(
            spec,
            x,
            y,
            outdir=args.output,
            spec_path=args.spec,
            hold=args.hold,
            seeds=args.seeds,
            refine=args.refine,
            phases=args.phases,
            engine=args.engine,
            scheduler=args.scheduler,
            np=args.np,
            max_parallel=args.max_parallel,
            partition=args.partition,
            time_limit=args.time,
            account=args.account,
            resubmit_failed=args.resubmit_failed,
            progress=not args.no_progress,
            at=at,
            report_only=args.report_only,
            max_points=args.max_points,
        )
    for note in out.notes:
        print(f"note: {note}")
    analysed = sum(1 for r in out.results if r.pattern is not None)
    print(f"map {out.root}: {summary_line(out.statuses)}; {analysed} analysed; stage {out.stage}")
    wall = [b for b in out.bounds if b["kind"] == "wall_flow" and b["along"] == "x"]
    for b in wall:
        where = f"{b['value']:.4g}" if b["value"] is not None else "–"
        print(
            f"u_y changes sign at {b['fixed_name']} = {short_value(b['fixed_value'])}: {b['name']} ≈ {where} "
            f"(between {short_value(b['lo'])} and {short_value(b['hi'])}"
            f"{'' if b.get('decided_z', b['decided']) else '; undecided'})"
        )
    for key in ("csv", "boundary", "md", "png"):
        print(f"{out.paths[key].name + ':':14s}{out.paths[key]}")
    return 1 if out.failed else 0
