"""``shakerdeck run RUNDIR [--np N] [--resume] [--engine lammps|liggghts|reference] [--force]``."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from shakerdeck.api import open_run
from shakerdeck.commands._warnings import one_line_warnings
from shakerdeck.run.engine import ENGINES
from shakerdeck.rundir.liveness import resume_hint


def register(subparsers: Any) -> None:
    """Add the ``run`` sub-command."""
    p = subparsers.add_parser(
        "run",
        help="run a run directory (LAMMPS in-process or with MPI, LIGGGHTS, or the reference integrator)",
        description="Run RUNDIR in chunks with restart files and a progress bar; status.json records the state.",
    )
    p.add_argument("rundir", metavar="RUNDIR", help="run directory made by `shakerdeck generate`")
    p.add_argument(
        "--np", type=int, default=1, metavar="N", help="MPI ranks (1: LAMMPS in-process; N > 1: mpiexec -n N lmp)"
    )
    p.add_argument(
        "--resume", action="store_true", help="continue from the last restart file after an interruption (even kill -9)"
    )
    p.add_argument("--engine", choices=ENGINES, default=None, help="engine (default: the manifest's)")
    p.add_argument("--force", action="store_true", help="start over even if the run is done or was interrupted")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the directory; prints where the output lies or the engine's error."""
    with one_line_warnings():  # grains that left the container
        out = open_run(args.rundir).run(
            np=args.np,
            resume=args.resume,
            engine=args.engine,
            force=args.force,
            progress=not args.no_progress,
            check=False,
        )
    note = f"; {out.status_note}" if out.status_note else ""
    if out.state == "done":
        msg = out.reason or f"done in {out.wall_seconds:.1f} s; dumps in {out.rundir}/dumps"
        print(f"shakerdeck: {out.rundir}: {msg}")
    elif out.state == "cancelled":
        print(
            f"shakerdeck: {out.rundir}: cancelled ({out.reason}); continue with "
            f"`shakerdeck run {out.rundir} --resume`{note}",
            file=sys.stderr,
        )
    else:
        print(
            f"shakerdeck: {out.rundir}: run failed: {out.reason}; {resume_hint(out.rundir, 'failed')}{note}",
            file=sys.stderr,
        )
    return out.exit_code
