"""Command-line entry point; sub-commands live in :mod:`shakerdeck.commands`."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import pkgutil
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from typing import Any

from shakerdeck import __version__, commands
from shakerdeck.errors import Terminated, UserError, cli_wording, path_error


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


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """SIGTERM raises :class:`~shakerdeck.errors.Terminated` (a ``KeyboardInterrupt``) while a command runs.

    One handler for every command: whatever a command cleans up on Ctrl-C (a sweep's or generate's staging
    folder, a half-written file) it cleans up on SIGTERM too, and the exit is 130. Commands that treat SIGTERM
    in their own way (``run``: ``cancelled``; a local ``submit``: its points are stopped) install their own handler
    inside and restore this one. An ignored SIGTERM stays ignored; outside the main thread nothing changes.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    ):
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise Terminated(signum)

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with sigterm_interrupts(), cli_wording():
            return int(args.func(args) or 0)
    except UserError as exc:
        print(f"shakerdeck: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:
        print(f"shakerdeck: {exc}" if isinstance(exc, Terminated) else "shakerdeck: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except (OSError, RuntimeError) as exc:  # a path the system cannot use (too long, a symlink loop): one line
        error = path_error(exc)
        if error is None:
            raise
        print(f"shakerdeck: error: {error}", file=sys.stderr)
        return error.exit_code
