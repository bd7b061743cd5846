"""``shakerdeck demo``: one run of the paper's system, a few cycles, from spec to roll pattern (``make demo`` runs
the whole reduced study instead: ``shakerdeck reproduce --quick``)."""

from __future__ import annotations

import argparse
import json

from shakerdeck.reproduction.demo import SHORT, run_demo


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="generate, run and analyse a short version of the paper's system",
        description="Generate, run and analyse examples/paper.toml shortened to "
        + ", ".join(f"{k} = {v}" for k, v in SHORT.items())
        + ". Prints where the output lies. For the paper's whole study, reduced to minutes, run "
        "shakerdeck reproduce --quick (make demo).",
    )
    p.add_argument("-o", "--output", default="demo-output", help="output folder (default: demo-output)")
    p.add_argument("--spec", default=None, help="spec to shorten (default: examples/paper.toml)")
    p.add_argument("--gamma-n", type=float, default=None, help="normal damping γ_n (default: the paper's 1e4)")
    p.add_argument("--np", type=int, default=1, help="MPI ranks (default 1: in-process)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    result = run_demo(args.output, spec_file=args.spec, gamma_n=args.gamma_n, np=args.np)
    pattern = json.loads((result.analysis / "pattern.json").read_text())
    print(f"run folder:   {result.rundir.resolve()}  (manifest.json, in.lammps, dumps/, log.lammps)")
    print(f"velocity map: {(result.analysis / 'fig2.png').resolve()}")
    print(f"pattern:      {(result.analysis / 'pattern.json').resolve()}")
    print(
        f"              pattern = {pattern.get('pattern')}, bulk rolls = {pattern.get('n_bulk_rolls')}, "
        f"surface rolls = {pattern.get('n_surface_rolls')}, wall flow = {pattern.get('wall_flow')}"
    )
    print(f"done in {result.seconds:.0f} s (a short run: the paper averages over 200 cycles)")
    return 0
