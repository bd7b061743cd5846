"""Command-line entry point; sub-commands live in :mod:`shakerdeck.commands`."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from shakerdeck import __version__, commands
from shakerdeck.errors import UserError


def build_parser() -> argparse.ArgumentParser:
    """Parser with one sub-parser per module in :mod:`shakerdeck.commands`."""
    parser = argparse.ArgumentParser(
        prog="shakerdeck",
        description="LAMMPS and LIGGGHTS simulations of horizontally shaken granular material.",
    )
    parser.add_argument("--version", action="version", version=f"shakerdeck {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue  # shared argument helpers, not commands
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"shakerdeck: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("shakerdeck: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
