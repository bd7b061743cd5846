"""PBS Pro / OpenPBS / Torque: ``qsub`` job arrays (``-J``); task states from ``qstat -x -f -t``."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.batch.array import ArrayScheduler, parse_time
from shakerdeck.campaigns.batch.scheduler import TaskState, run_tool

QUEUED = ("Q", "H", "W", "T")
RUNNING = ("R", "E", "B", "S", "U")


def _kind(job_state: str, exit_status: str) -> str:
    """Task kind from PBS's ``job_state`` and ``Exit_status`` (≥ 256 or -11/-12: killed by PBS, i.e. cancelled)."""
    if job_state in QUEUED:
        return "queued"
    if job_state in RUNNING:
        return "running"
    if exit_status.lstrip("-").isdigit():
        c = int(exit_status)
        return "completed" if c == 0 else "cancelled" if c >= 256 or c in (-11, -12) else "failed"
    return "cancelled"


def pbs_task_states(job_id: str, ntasks: int) -> dict[int, TaskState] | None:
    """Array index → state of PBS job ``job_id`` (``qstat -x -f -t``; a one-point job has index 0).

    ``None`` when the server cannot be asked; an unknown job gives an empty result.
    """
    states: dict[int, TaskState] = {}
    r = run_tool(["qstat", "-x", "-f", "-t", job_id])
    if r is None:
        return None
    if r.returncode != 0:
        return states if "unknown job" in r.stderr.lower() else None
    base = job_id.split("[")[0].split(".")[0]
    for block in re.split(r"\n(?=Job Id:)", r.stdout):
        m = re.match(r"Job Id:\s*(\S+)", block.strip())
        if not m:
            continue
        jid = m.group(1)
        idx = re.fullmatch(rf"{re.escape(base)}\[(\d+)\].*", jid)
        if idx is None and not (ntasks == 1 and jid.split(".")[0] == base):
            continue  # the array parent or another job
        fields = dict(re.findall(r"^\s*([A-Za-z_]+)\s*=\s*(.*)$", block, flags=re.MULTILINE))
        s = fields.get("job_state", "?").strip()
        code = fields.get("Exit_status", "").strip()
        detail = f"Exit_status={code}" if code else ""
        states[int(idx.group(1)) if idx else 0] = TaskState(_kind(s, code), jid, s, detail)
    return states


class Pbs(ArrayScheduler):
    """PBS job arrays (``#PBS -J 0-N``; a one-point submission is a plain job), analysis via ``depend=afterok``.

    PBS arrays have no portable throttle, so ``--max-parallel`` is not applied.
    """

    name = "pbs"
    submit_tool = "qsub"
    query_tool = "qstat"
    unreachable = "the PBS server does not answer"

    def wall_time(self, time_limit: str | None) -> str | None:
        return parse_time(time_limit)[1]

    def submit_command(self, script: Path) -> list[str]:
        return ["qsub", str(script)]

    def after_command(self, script: Path, job: str) -> list[str]:
        return ["qsub", "-W", f"depend=afterok:{job}", str(script)]

    def task_states(self, sub: dict[str, Any]) -> dict[int, TaskState] | None:
        return pbs_task_states(str(sub["job_id"]), len(sub["tasks"]))
