"""SLURM: ``sbatch --parsable`` job arrays; task states from ``squeue``, then ``sacct``, then ``scontrol``."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.batch.array import ArrayScheduler, parse_time
from shakerdeck.campaigns.batch.scheduler import TaskState, run_tool

KINDS = {
    "PENDING": "queued",
    "REQUEUED": "queued",
    "REQUEUE_HOLD": "queued",
    "REQUEUE_FED": "queued",
    "RESV_DEL_HOLD": "queued",
    "SPECIAL_EXIT": "queued",
    "RUNNING": "running",
    "CONFIGURING": "running",
    "COMPLETING": "running",
    "SUSPENDED": "running",
    "STOPPED": "running",
    "SIGNALING": "running",
    "STAGE_OUT": "running",
    "RESIZING": "running",
    "COMPLETED": "completed",
    "FAILED": "failed",
    "NODE_FAIL": "failed",
    "OUT_OF_MEMORY": "failed",
    "BOOT_FAIL": "failed",
    "CANCELLED": "cancelled",
    "TIMEOUT": "cancelled",
    "PREEMPTED": "cancelled",
    "DEADLINE": "cancelled",
    "REVOKED": "cancelled",
}
"""SLURM job state → task kind (a state not listed counts as running: never submitted twice)."""


def _kind(raw: str) -> str:
    return KINDS.get(raw, "running")


def slurm_task_states(job_id: str, ntasks: int) -> dict[int, TaskState] | None:
    """Array task index → state of SLURM array job ``job_id`` (squeue, then sacct, then scontrol).

    ``None`` when the controller cannot be asked; tasks missing from the result are unknown to SLURM.
    """
    states: dict[int, TaskState] = {}
    r = run_tool(["squeue", "-h", "-r", "-t", "all", "-j", job_id, "-o", "%i|%T|%r"])
    if r is None or (r.returncode != 0 and "invalid job id" not in r.stderr.lower()):
        return None
    if r.returncode == 0:
        for line in r.stdout.splitlines():
            m = re.fullmatch(rf"{re.escape(job_id)}_(\d+)\|(\S+)\|(.*)", line.strip())
            if m:
                raw = m.group(2).split()[0].rstrip("+")
                states[int(m.group(1))] = TaskState(_kind(raw), f"{job_id}_{m.group(1)}", raw, m.group(3).strip())
    if len(states) >= ntasks:
        return states
    r = run_tool(["sacct", "-n", "-P", "-X", "-j", job_id, "-o", "JobID,State,ExitCode"])
    if r is not None and r.returncode == 0:
        for line in r.stdout.splitlines():
            parts = line.strip().split("|")
            m = re.fullmatch(rf"{re.escape(job_id)}_(\d+)", parts[0]) if len(parts) == 3 else None
            if m and int(m.group(1)) not in states:
                raw = parts[1].split()[0].rstrip("+")
                states[int(m.group(1))] = TaskState(_kind(raw), parts[0], raw, f"ExitCode={parts[2]}")
    if len(states) >= ntasks:
        return states
    r = run_tool(["scontrol", "show", "job", "-o", job_id])
    if r is not None and r.returncode == 0:
        for line in r.stdout.splitlines():
            f = dict(kv.split("=", 1) for kv in line.split() if "=" in kv)
            task = f.get("ArrayTaskId", "")
            if f.get("ArrayJobId") == job_id and task.isdigit() and int(task) not in states:
                raw = f.get("JobState", "UNKNOWN")
                states[int(task)] = TaskState(_kind(raw), f"{job_id}_{task}", raw, f"ExitCode={f.get('ExitCode', '?')}")
    return states


class Slurm(ArrayScheduler):
    """SLURM job arrays (``--array=0-N%K``), the analysis job chained with ``--dependency=afterok``."""

    name = "slurm"
    submit_tool = "sbatch"
    query_tool = "squeue"
    unreachable = "the SLURM controller does not answer"
    throttle = True

    def wall_time(self, time_limit: str | None) -> str | None:
        return parse_time(time_limit)[0]

    def submit_command(self, script: Path) -> list[str]:
        return ["sbatch", "--parsable", str(script)]

    def after_command(self, script: Path, job: str) -> list[str]:
        return ["sbatch", "--parsable", f"--dependency=afterok:{job}", str(script)]

    def task_states(self, sub: dict[str, Any]) -> dict[int, TaskState] | None:
        return slurm_task_states(str(sub["job_id"]), len(sub["tasks"]))

    def log_name(self, sub: dict[str, Any], task: int) -> str:
        return f"slurm-{sub['job_id']}_{task}.out"  # the template's --output=slurm-%A_%a.out
