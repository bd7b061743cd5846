"""``shakerdeck status DIR``: a sweep's points (one line each, and a summary), or one run folder's state."""

from __future__ import annotations

import argparse
from pathlib import Path

from shakerdeck.campaigns.batch import summary_line, sweep_status
from shakerdeck.campaigns.plan import SWEEP_FILE, load_sweep
from shakerdeck.errors import UserError, path_error
from shakerdeck.run.engine import ENGINE_TABLE
from shakerdeck.rundir.liveness import RunState, run_state
from shakerdeck.rundir.manifest import MANIFEST_FILE
from shakerdeck.rundir.status import STATUS_FILE


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "status",
        help="state of a sweep's points or of one run folder",
        description="For a sweep folder: one line per point (pending, running, done, "
        "failed or cancelled, with the reason) from the run folders and the "
        "scheduler, and a summary. For a run folder: its state, cycles done, "
        "engine, reason and escaped grains; a running state whose process is "
        "gone (kill -9, crashed node) shows as stale.",
    )
    p.add_argument("sweepdir", metavar="DIR", help="sweep folder (shakerdeck sweep) or run folder (generate)")
    p.set_defaults(func=run)


def run_lines(rs: RunState) -> list[str]:
    """What ``status RUNDIR`` prints: ``field: value`` lines."""
    s = rs.status
    state = f"{rs.state} ({rs.note})" if rs.note else rs.state
    cycles = str(s.get("cycles_done", 0))
    if s.get("steps_done") is not None and s.get("total_steps"):
        cycles += f" (step {s['steps_done']} of {s['total_steps']})"
    escaped = s.get("escaped_grains")
    lines = [
        f"{rs.rundir}: {state}",
        f"  cycles done:    {cycles}",
        f"  engine:         {s.get('engine') or '-'}",
        f"  reason:         {s.get('reason') or '-'}",
        f"  escaped grains: {'-' if escaped is None else escaped}",
    ]
    if s.get("updated"):
        lines.append(f"  updated:        {s['updated']}" + (f" on {s['host']}" if s.get("host") else ""))
    if rs.hint:
        lines.append(f"  next:           {rs.hint}")
    return lines


_RUN_FILES = (MANIFEST_FILE, STATUS_FILE, *(e.deck for e in ENGINE_TABLE.values() if e.deck))


def run(args: argparse.Namespace) -> int:
    folder = Path(args.sweepdir)
    if not folder.is_dir():
        try:
            folder.stat()
        except OSError as exc:  # a symlink loop or an over-long name is said as such, not as "missing"
            if (unusable := path_error(exc)) is not None:
                raise unusable from None
        what = "is a file, not a folder" if folder.exists() else "does not exist"
        raise UserError(f"{folder} {what}: give a sweep folder or a run folder")
    if (folder / SWEEP_FILE).is_file():
        statuses = sweep_status(load_sweep(folder))
        for s in statuses:
            print(s.line())
        print(summary_line(statuses))
    elif any((folder / name).is_file() for name in _RUN_FILES):  # what `run` accepts as a run folder
        for line in run_lines(run_state(folder)):
            print(line)
    elif not folder.exists():
        raise UserError(
            f"{folder.resolve()} does not exist: give a folder written by shakerdeck sweep or shakerdeck generate"
        )
    else:
        raise UserError(
            f"{folder.resolve()} is not a sweep folder (no {SWEEP_FILE}) nor a run folder (no "
            f"{MANIFEST_FILE}): give a folder written by shakerdeck sweep or shakerdeck generate"
        )
    return 0
