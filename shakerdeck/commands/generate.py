"""``shakerdeck generate SPEC -o RUNDIR``: spec -> run directory (deck, initial data, manifest)."""

from __future__ import annotations

import argparse

from shakerdeck.api import generate
from shakerdeck.commands._warnings import one_line_warnings
from shakerdeck.deck.render import ENGINES, MODELS


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "generate",
        help="write a run directory (deck, initial.data, manifest.json) from a TOML spec",
        description="Turn a spec into a complete run directory. The directory is written atomically: "
        "if it exists, it is complete.",
    )
    p.add_argument("spec", help="TOML spec file (see examples/paper.toml)")
    p.add_argument("-o", "--output", required=True, metavar="RUNDIR", help="run directory to create")
    p.add_argument("--engine", choices=ENGINES, default="lammps", help="deck for LAMMPS 2025 or LIGGGHTS 3.8")
    p.add_argument(
        "--model",
        choices=MODELS,
        default="exact",
        help="exact: plugin gran/hertz/viscoelastic (eqs. 1-4); stock: pair granular "
        "approximation (LIGGGHTS decks are always stock)",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of the initial configuration (default: spec)")
    p.add_argument("--force", action="store_true", help="replace RUNDIR if it exists")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    with one_line_warnings():  # an absurd drive acceleration
        folder = generate(
            args.spec, args.output, seed=args.seed, engine=args.engine, model=args.model, force=args.force
        )
    print(f"wrote {folder.path}")
    return 0
