"""The options every command that runs points shares (submit, reproduce, study): where and how they run."""

from __future__ import annotations

import argparse

from shakerdeck.campaigns.batch import SCHEDULERS


def add_batch_options(p: argparse.ArgumentParser, *, time_per: str = "point") -> None:
    """--scheduler, --np, --max-parallel, --partition, --time, --account, --resubmit-failed, --no-progress."""
    p.add_argument("--scheduler", default="local", help=f"one of {', '.join(SCHEDULERS)} (default local)")
    p.add_argument("--np", type=int, default=1, help="MPI ranks per point (default 1)")
    p.add_argument(
        "--max-parallel",
        type=int,
        default=None,
        metavar="K",
        help="points at a time (local: default cores/np; slurm: array throttle %%K)",
    )
    p.add_argument("--partition", default=None, help="partition (SLURM) or queue (PBS)")
    p.add_argument("--time", default=None, help=f"time limit per {time_per}: minutes, HH:MM:SS or D-HH:MM:SS")
    p.add_argument("--account", default=None, help="account to charge")
    p.add_argument("--resubmit-failed", action="store_true", help="also rerun failed points")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
