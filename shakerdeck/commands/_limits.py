"""``--max-points N``: the point-count limit of every command that builds a sweep (sweep, study, map, crosscheck)."""

from __future__ import annotations

import argparse

from shakerdeck.campaigns.plan import MAX_POINTS


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--max-points must be a whole number (got {text!r})") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--max-points must be at least 1 (got {n})")
    return n


def add_max_points(p: argparse.ArgumentParser) -> None:
    """Add ``--max-points N`` to ``p`` (``args.max_points``)."""
    p.add_argument(
        "--max-points",
        type=_count,
        default=MAX_POINTS,
        metavar="N",
        help=f"refuse more than N points before planning any of them (default {MAX_POINTS})",
    )
