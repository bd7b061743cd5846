"""``shakerdeck lint DECK|RUNDIR [--engine lammps|liggghts] [--engine-check]``."""

from __future__ import annotations

import argparse
from typing import Any

from shakerdeck.deck.lint.linter import lint


def register(subparsers: Any) -> None:
    """Add the ``lint`` sub-command."""
    p = subparsers.add_parser(
        "lint", help="static checks of a LAMMPS/LIGGGHTS deck or run directory",
        description="Report every problem of a deck at once (file:line: [rule] message); exit 1 if any.")
    p.add_argument("target", metavar="DECK|RUNDIR", help="an input deck or a run directory")
    p.add_argument("--engine", choices=("lammps", "liggghts"), default=None,
                   help="deck dialect (default: from the manifest, the file name and the commands)")
    p.add_argument("--engine-check", action="store_true",
                   help="also let the engine parse the deck (LAMMPS -skiprun) in a scratch copy")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the problems; 0 if clean, 1 otherwise."""
    problems = lint(args.target, engine=args.engine, engine_check=args.engine_check)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} problem{'s' if len(problems) != 1 else ''} in {args.target}")
        return 1
    print(f"{args.target}: no problems found")
    return 0
