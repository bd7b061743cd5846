"""Run a sweep's points: a local process pool, or SLURM / PBS job arrays; the state of every point.

A point's own state is its run folder's ``status.json`` (written by the run engine). What the sweep layer adds
lives in ``SWEEPDIR/batch/``: ``jobs.json`` (every submission: scheduler, job id, the points of its array in
task order), the rendered scripts, their task lists (one run folder per line; array task ``i`` runs line
``i + 1``) and the job logs. The state of a point combines both: ``done`` from the run folder always wins;
a job that is queued or running in the scheduler makes the point ``pending`` / ``running``; otherwise the run
folder's ``failed`` / ``cancelled`` (with its reason) or, where the engine never got to write one, what the
scheduler reports about the job that ended.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.resources import templates_dir
from shakerdeck.rundir.status import is_locked, now_iso, write_json_atomic
from shakerdeck.sweep.plan import Point, Sweep

SCHEDULERS = ("local", "slurm", "pbs")
STATES = ("pending", "running", "done", "failed", "cancelled")
BATCH_DIR = "batch"
JOBS_FILE = "jobs.json"
MISSING_RUNDIR = "run folder missing: rerun shakerdeck sweep with the same arguments"


# --------------------------------------------------------------------------------------------- helpers


def default_runner() -> list[str]:
    """Command that starts this installation's ``shakerdeck`` by absolute path (batch jobs have no venv)."""
    exe = Path(sys.executable).parent / "shakerdeck"
    if exe.is_file() and os.access(exe, os.X_OK):
        return [str(exe)]
    return [sys.executable, "-m", "shakerdeck"]


def available_cores() -> int:
    """CPU cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - non-Linux
        return os.cpu_count() or 1


def batch_dir(sweep: Sweep) -> Path:
    """``SWEEPDIR/batch`` (created)."""
    d = sweep.path / BATCH_DIR
    (d / "logs").mkdir(parents=True, exist_ok=True)
    return d


@contextlib.contextmanager
def sweep_lock(sweep: Sweep) -> Iterator[None]:
    """Exclusive lock of the sweep's batch records (two ``submit`` calls never pick the same points)."""
    with open(batch_dir(sweep) / ".lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def load_jobs(sweep: Sweep) -> list[dict[str, Any]]:
    """The recorded submissions, oldest first."""
    f = sweep.path / BATCH_DIR / JOBS_FILE
    if not f.is_file():
        return []
    try:
        return list(json.loads(f.read_text())["submissions"])
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{f} is damaged ({exc}): remove it only if no job of this sweep is queued") from None


def _record(sweep: Sweep, entry: dict[str, Any]) -> None:
    subs = load_jobs(sweep)
    subs = [s for s in subs if s["number"] != entry["number"]] + [entry]
    write_json_atomic(batch_dir(sweep) / JOBS_FILE, {"submissions": subs})


def read_run_status(rundir: Path) -> dict[str, Any] | None:
    """A run folder's ``status.json``, or ``None`` if there is none (or it cannot be read)."""
    try:
        data = json.loads((rundir / "status.json").read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def parse_time(text: str | None) -> tuple[str, str] | tuple[None, None]:
    """``--time`` as ``(slurm, pbs)`` strings; accepts ``MINUTES``, ``HH:MM:SS`` or ``D-HH:MM:SS``."""
    if text is None:
        return None, None
    t = text.strip()
    m = re.fullmatch(r"(?:(\d+)-)?(\d+):([0-5]\d):([0-5]\d)", t)
    if m:
        days, h, mi, s = (int(g or 0) for g in m.groups())
    elif re.fullmatch(r"\d+", t):
        days, h, mi, s = 0, 0, int(t), 0
    else:
        raise UserError(f"--time {text!r}: write minutes (e.g. 90), HH:MM:SS or D-HH:MM:SS")
    total = ((days * 24 + h) * 60 + mi) * 60 + s
    if total <= 0:
        raise UserError(f"--time {text!r}: the time limit must be positive")
    hours, rem = divmod(total, 3600)
    hms = f"{hours:02d}:{rem // 60:02d}:{rem % 60:02d}"
    slurm = f"{hours // 24}-{hours % 24:02d}:{rem // 60:02d}:{rem % 60:02d}" if hours >= 24 else hms
    return slurm, hms


def _log_tail(path: Path, lines: int = 1) -> str:
    try:
        text = path.read_text(errors="replace").strip().splitlines()
    except OSError:
        return ""
    return " | ".join(t.strip() for t in text[-lines:] if t.strip())


# --------------------------------------------------------------------------------------------- schedulers


@dataclass(frozen=True)
class TaskState:
    """What a scheduler says about one array task: queued|running|completed|failed|cancelled|unknown."""

    kind: str
    job: str
    raw: str
    detail: str = ""

    @property
    def active(self) -> bool:
        """Queued or running — or unknown (the scheduler cannot be asked): never submitted twice."""
        return self.kind in ("queued", "running", "unknown")


_SLURM_KINDS = {
    "PENDING": "queued", "REQUEUED": "queued", "REQUEUE_HOLD": "queued", "REQUEUE_FED": "queued",
    "RESV_DEL_HOLD": "queued", "SPECIAL_EXIT": "queued",
    "RUNNING": "running", "CONFIGURING": "running", "COMPLETING": "running", "SUSPENDED": "running",
    "STOPPED": "running", "SIGNALING": "running", "STAGE_OUT": "running", "RESIZING": "running",
    "COMPLETED": "completed",
    "FAILED": "failed", "NODE_FAIL": "failed", "OUT_OF_MEMORY": "failed", "BOOT_FAIL": "failed",
    "CANCELLED": "cancelled", "TIMEOUT": "cancelled", "PREEMPTED": "cancelled", "DEADLINE": "cancelled",
    "REVOKED": "cancelled",
}


def _run(cmd: list[str], timeout: float = 30.0) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None


def slurm_task_states(job_id: str, ntasks: int) -> dict[int, TaskState] | None:
    """Array task index → state of SLURM array job ``job_id`` (squeue, then sacct, then scontrol).

    ``None`` when the controller cannot be asked; tasks missing from the result are unknown to SLURM.
    """
    states: dict[int, TaskState] = {}
    r = _run(["squeue", "-h", "-r", "-t", "all", "-j", job_id, "-o", "%i|%T|%r"])
    if r is None or (r.returncode != 0 and "invalid job id" not in r.stderr.lower()):
        return None
    if r.returncode == 0:
        for line in r.stdout.splitlines():
            m = re.fullmatch(rf"{re.escape(job_id)}_(\d+)\|(\S+)\|(.*)", line.strip())
            if m:
                raw = m.group(2).split()[0].rstrip("+")
                kind = _SLURM_KINDS.get(raw, "running")
                states[int(m.group(1))] = TaskState(kind, f"{job_id}_{m.group(1)}", raw, m.group(3).strip())
    if len(states) >= ntasks:
        return states
    r = _run(["sacct", "-n", "-P", "-X", "-j", job_id, "-o", "JobID,State,ExitCode"])
    if r is not None and r.returncode == 0:
        for line in r.stdout.splitlines():
            parts = line.strip().split("|")
            m = re.fullmatch(rf"{re.escape(job_id)}_(\d+)", parts[0]) if len(parts) == 3 else None
            if m and int(m.group(1)) not in states:
                raw = parts[1].split()[0].rstrip("+")
                states[int(m.group(1))] = TaskState(_SLURM_KINDS.get(raw, "running"), parts[0], raw,
                                                    f"ExitCode={parts[2]}")
    if len(states) >= ntasks:
        return states
    r = _run(["scontrol", "show", "job", "-o", job_id])
    if r is not None and r.returncode == 0:
        for line in r.stdout.splitlines():
            f = dict(kv.split("=", 1) for kv in line.split() if "=" in kv)
            task = f.get("ArrayTaskId", "")
            if f.get("ArrayJobId") == job_id and task.isdigit() and int(task) not in states:
                raw = f.get("JobState", "UNKNOWN")
                states[int(task)] = TaskState(_SLURM_KINDS.get(raw, "running"), f"{job_id}_{task}", raw,
                                              f"ExitCode={f.get('ExitCode', '?')}")
    return states


def pbs_task_states(job_id: str, ntasks: int) -> dict[int, TaskState] | None:
    """Array index → state of PBS job ``job_id`` (``qstat -x -f -t``; a one-point job has index 0).

    ``None`` when the server cannot be asked; an unknown job gives an empty result.
    """
    states: dict[int, TaskState] = {}
    r = _run(["qstat", "-x", "-f", "-t", job_id])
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
        fields = dict(re.findall(r"^\s*([A-Za-z_]+)\s*=\s*(.*)$", block, flags=re.M))
        s = fields.get("job_state", "?").strip()
        code = fields.get("Exit_status", "").strip()
        if s in ("Q", "H", "W", "T"):
            kind = "queued"
        elif s in ("R", "E", "B", "S", "U"):
            kind = "running"
        elif code.lstrip("-").isdigit():
            c = int(code)
            kind = "completed" if c == 0 else "cancelled" if c >= 256 or c in (-11, -12) else "failed"
        else:
            kind = "cancelled"
        detail = f"Exit_status={code}" if code else ""
        states[int(idx.group(1)) if idx else 0] = TaskState(kind, jid, s, detail)
    return states


def _pid_start(pid: int) -> str | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat.rsplit(")", 1)[1].split()
    return None if fields[0] == "Z" else fields[19]


def local_task_states(sub: dict[str, Any]) -> dict[int, TaskState]:
    """A local submission is active while its ``submit`` process lives; its tasks are then queued."""
    alive = sub.get("host") == socket.gethostname() and _pid_start(int(sub["pid"])) == sub.get("pid_start")
    if not alive:
        return {}
    job = f"local pid {sub['pid']}"
    finished = set(sub.get("finished", []))
    return {i: TaskState("queued", job, "LOCAL") for i in range(len(sub["tasks"])) if i not in finished}


def _run_locked(rundir: Path) -> bool | None:
    """Whether a process holds the run lock of ``rundir`` (``None`` if that cannot be told)."""
    try:
        return bool(is_locked(rundir))
    except OSError:
        return None


def _runner_gone(sub: dict[str, Any]) -> bool:
    return sub["scheduler"] == "local" and not local_task_states(sub)


# --------------------------------------------------------------------------------------------- status


@dataclass(frozen=True)
class PointStatus:
    """A point's state (one of :data:`STATES`), why, and the job that holds it; ``active``: queued/running."""

    point: Point
    state: str
    reason: str | None = None
    job: str | None = None
    active: bool = False

    def line(self) -> str:
        text = f"{self.point.id}  {self.state:<9}  {self.point.label()}"
        return f"{text}  ({self.reason})" if self.reason else text


def task_log(sweep: Sweep, sub: dict[str, Any], task: int) -> Path:
    """Log file of array task ``task`` of submission ``sub``."""
    logs = sweep.path / BATCH_DIR / "logs"
    if sub["scheduler"] == "slurm":
        return logs / f"slurm-{sub['job_id']}_{task}.out"
    return logs / f"{sub['scheduler']}-{int(sub['number']):03d}-{task}.out"


def _combine(sweep: Sweep, point: Point, run: dict[str, Any] | None, sub: dict[str, Any] | None,
             task: int | None, ts: TaskState | None) -> PointStatus:
    state = str(run.get("state")) if run else None
    reason = run.get("reason") if run else None
    log = task_log(sweep, sub, task) if sub is not None and task is not None else None
    if state == "done":
        return PointStatus(point, "done", job=ts.job if ts else None)
    if ts is not None and ts.kind == "unknown":
        return PointStatus(point, "pending" if state != "running" else "running",
                           f"submitted as job {ts.job}; its state is unknown ({ts.detail})", ts.job, True)
    if ts is not None and ts.active:
        if state == "running" or (ts.kind == "running" and ts.raw != "LOCAL"):
            return PointStatus(point, "running", f"job {ts.job}", ts.job, True)
        detail = f", {ts.detail}" if ts.detail and ts.detail != "None" else ""
        return PointStatus(point, "pending", f"queued as job {ts.job}{detail}", ts.job, True)
    if state in ("failed", "cancelled"):
        return PointStatus(point, state, str(reason or "no reason recorded"), ts.job if ts else None)
    if not sweep.is_generated(point):
        return PointStatus(point, "pending", MISSING_RUNDIR)
    job_msg = ""
    if ts is not None:
        job_msg = f"job {ts.job} {ts.raw}" + (f" ({ts.detail})" if ts.detail and ts.detail != "None" else "")
        tail = _log_tail(log) if log else ""
        if tail:
            job_msg += f"; log {log.relative_to(sweep.path)}: {tail}"
    if state == "running":
        if ts is None:
            live = _run_locked(sweep.rundir(point))
            if live:
                return PointStatus(point, "running", "per its status.json")
            if live is False and run and run.get("host") in (None, socket.gethostname()):
                return PointStatus(point, "cancelled", "the run's process is gone (stale running state)")
            if sub is not None and _runner_gone(sub):
                return PointStatus(point, "cancelled", f"local runner pid {sub['pid']} ended before the run")
            return PointStatus(point, "running", "per its status.json")
        if ts.kind == "cancelled":
            return PointStatus(point, "cancelled", job_msg, ts.job)
        return PointStatus(point, "failed", f"{job_msg}; the run stopped without a final state", ts.job)
    # generated (or no status.json yet)
    if ts is None:
        if sub is None:
            return PointStatus(point, "pending", "not submitted")
        if sub["scheduler"] == "local":
            return PointStatus(point, "cancelled", f"local run (pid {sub['pid']}) ended before this point")
        return PointStatus(point, "pending", f"submitted as job {sub['job_id']}; the scheduler has no record")
    if ts.kind == "cancelled":
        return PointStatus(point, "cancelled", f"{job_msg}; cancelled before the run started", ts.job)
    if ts.kind == "completed":
        return PointStatus(point, "failed", f"{job_msg}; the job ended without running the point", ts.job)
    return PointStatus(point, "failed", job_msg, ts.job)


def sweep_status(sweep: Sweep) -> list[PointStatus]:
    """State of every point (queries the scheduler of each point's latest submission)."""
    subs = load_jobs(sweep)
    latest: dict[int, tuple[dict[str, Any], int]] = {}
    for sub in subs:
        for t, idx in enumerate(sub["tasks"]):
            latest[int(idx)] = (sub, t)
    cache: dict[int, dict[int, TaskState]] = {}

    def task_states(sub: dict[str, Any]) -> dict[int, TaskState]:
        n = int(sub["number"])
        if n in cache:
            return cache[n]
        tool = {"slurm": "squeue", "pbs": "qstat"}.get(sub["scheduler"])
        got: dict[int, TaskState] | None
        why = f"{tool} not found on this machine"
        if tool and shutil.which(tool) is None:
            got = None
        elif sub["scheduler"] == "slurm":
            got = slurm_task_states(str(sub["job_id"]), len(sub["tasks"]))
            why = "the SLURM controller does not answer"
        elif sub["scheduler"] == "pbs":
            got = pbs_task_states(str(sub["job_id"]), len(sub["tasks"]))
            why = "the PBS server does not answer"
        else:
            got = local_task_states(sub)
        if got is None:
            unknown = TaskState("unknown", str(sub["job_id"]), "UNKNOWN", why)
            got = dict.fromkeys(range(len(sub["tasks"])), unknown)
        cache[n] = got
        return got

    out = []
    for p in sweep.points:
        run = read_run_status(sweep.rundir(p))
        sub, task = latest.get(p.index, (None, None))
        ts = None
        if sub is not None and not (run and run.get("state") == "done"):
            ts = task_states(sub).get(task)
        out.append(_combine(sweep, p, run, sub, task, ts))
    return out


def summary_line(statuses: Sequence[PointStatus]) -> str:
    """``N points: a done, b running, c pending, d failed, e cancelled``."""
    counts = {s: sum(1 for st in statuses if st.state == s) for s in STATES}
    order = ("done", "running", "pending", "failed", "cancelled")
    return f"{len(statuses)} points: " + ", ".join(f"{counts[s]} {s}" for s in order)


def run_flag(status: PointStatus) -> str | None:
    """The ``shakerdeck run`` flag for rerunning a point: cancelled → ``--resume``, failed → ``--force``."""
    return {"cancelled": "--resume", "failed": "--force"}.get(status.state)


def point_command(base: Sequence[str], rundir: Path, np: int, flag: str | None) -> list[str]:
    """``shakerdeck run RUNDIR [FLAG] --no-progress [--np N]`` (the sweep shows progress, not each run)."""
    return [*base, "run", str(rundir), *([flag] if flag else []), "--no-progress",
            *(["--np", str(np)] if np > 1 else [])]


def select_points(statuses: Sequence[PointStatus], *, resubmit_failed: bool) -> tuple[list[Point], list[str]]:
    """Points to submit, and notes on what is skipped.

    Never rerun: ``done`` points and points with a queued/running job. Submitted: pending (not submitted)
    and cancelled points; failed ones too with ``resubmit_failed``.
    """
    todo, notes = [], []
    skipped_failed = [s for s in statuses if s.state == "failed" and not s.active]
    unknown_running = [s for s in statuses if s.state == "running" and not s.active]
    for s in statuses:
        if s.state == "done" or s.active or (s.state == "running" and not s.active):
            continue
        if s.state == "failed" and not resubmit_failed:
            continue
        if s.state == "pending" and s.reason == MISSING_RUNDIR:
            raise UserError(f"point {s.point.id} has no run folder: rerun shakerdeck sweep with the same "
                            "arguments, then submit")
        todo.append(s.point)
    if skipped_failed and not resubmit_failed:
        ids = ", ".join(s.point.id for s in skipped_failed)
        notes.append(f"{len(skipped_failed)} failed point(s) skipped ({ids}): fix them and submit with "
                     "--resubmit-failed")
    if unknown_running:
        notes.append(f"{len(unknown_running)} point(s) marked running outside any known job skipped")
    return todo, notes


# --------------------------------------------------------------------------------------------- rendering


def template_dir() -> Path:
    """Folder of the batch templates (``templates/batch``)."""
    folder = templates_dir() / "batch"
    if not (folder / "slurm.sh.j2").is_file():
        raise UserError(f"the batch templates ({folder}/*.j2) are missing: reinstall shakerdeck")
    return folder


def render(name: str, **context: Any) -> str:
    """Render ``templates/batch/<name>``."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(template_dir()), trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True, undefined=jinja2.StrictUndefined,
                             autoescape=False)
    env.filters["shq"] = lambda v: shlex.quote(str(v))
    return env.get_template(name).render(**context)


@dataclass
class Submission:
    """What ``submit`` did (or, with ``dry_run``, would do)."""

    scheduler: str
    points: list[Point]
    commands: list[list[str]]
    scripts: list[Path]
    job_id: str | None = None
    analyze_job_id: str | None = None
    dry_run: bool = False
    notes: tuple[str, ...] = ()
    failed: int = 0


def _check_whitespace(sweep: Sweep) -> None:
    if re.search(r"\s", str(sweep.path)):
        raise UserError(f"the sweep folder {sweep.path} contains whitespace, which batch directives cannot "
                        "hold: move it to a path without spaces")


def _job_name(sweep: Sweep) -> str:
    return "sd-" + re.sub(r"[^A-Za-z0-9_.-]", "_", sweep.path.name)[:40]


def _next_number(sweep: Sweep) -> int:
    return max((int(s["number"]) for s in load_jobs(sweep)), default=0) + 1


def _write_script(path: Path, text: str) -> None:
    path.write_text(text)
    path.chmod(0o755)


def submit_array(sweep: Sweep, points: Sequence[Point], scheduler: str, *, np: int = 1,
                 max_parallel: int | None = None, partition: str | None = None, time_limit: str | None = None,
                 account: str | None = None, then_analyze: bool = False, dry_run: bool = False,
                 runner: Sequence[str] | None = None,
                 flags: dict[int, str | None] | None = None) -> Submission:
    """Render the array (and analysis) scripts for ``points`` and submit them with sbatch/qsub.

    ``flags``: point index → extra ``shakerdeck run`` flag (:func:`run_flag`), written next to the run folder
    in the task list.
    """
    flags = flags or {}
    _check_whitespace(sweep)
    submit_cmd = "sbatch" if scheduler == "slurm" else "qsub"
    if not dry_run and shutil.which(submit_cmd) is None:
        raise UserError(f"{submit_cmd} not found on PATH: submit from a {scheduler.upper()} login node, "
                        "use --dry-run to only write the scripts, or --scheduler local")
    slurm_time, pbs_time = parse_time(time_limit)
    bdir = batch_dir(sweep)
    number = _next_number(sweep)
    stem = f"{scheduler}-{number:03d}"
    tasks_file = bdir / f"{stem}.tasks"
    tasks_file.write_text("".join(f"{sweep.rundir(p)} {flags.get(p.index) or ''}".rstrip() + "\n"
                                  for p in points))
    runner_text = shlex.join(list(runner) if runner else default_runner())
    throttle = max_parallel and scheduler == "slurm"  # PBS arrays have no portable throttle
    ctx = {"sweep_name": sweep.path.name, "number": number, "ntasks": len(points), "np": np,
           "max_parallel": max_parallel, "partition": partition, "account": account,
           "time": slurm_time if scheduler == "slurm" else pbs_time, "sweepdir": str(sweep.path),
           "log_dir": str(bdir / "logs"), "tasks_file": str(tasks_file), "runner": runner_text,
           "job_name": _job_name(sweep), "np_flag": f" --np {np}" if np > 1 else "",
           "array": f"0-{len(points) - 1}" + (f"%{max_parallel}" if throttle else "")}
    script = bdir / f"{stem}.sh"
    _write_script(script, render(f"{scheduler}.sh.j2", **ctx))
    scripts = [script]
    if scheduler == "slurm":
        cmd = ["sbatch", "--parsable", str(script)]
    else:
        cmd = ["qsub", str(script)]
    commands = [cmd]
    analyze_script = None
    if then_analyze:
        analyze_script = bdir / f"{stem}-analyze.sh"
        _write_script(analyze_script, render(f"{scheduler}-analyze.sh.j2", **ctx, after=f"{stem}"))
        scripts.append(analyze_script)
    sub = Submission(scheduler, list(points), commands, scripts, dry_run=dry_run)

    def analyze_cmd(job: str) -> list[str]:
        assert analyze_script is not None
        if scheduler == "slurm":
            return ["sbatch", "--parsable", f"--dependency=afterok:{job}", str(analyze_script)]
        return ["qsub", "-W", f"depend=afterok:{job}", str(analyze_script)]

    if dry_run:
        if then_analyze:
            commands.append(analyze_cmd("ARRAY_JOB_ID"))
        return sub
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        msg = (r.stderr.strip() or r.stdout.strip()).splitlines()
        raise UserError(f"{submit_cmd} refused the array script {script}: {msg[-1] if msg else r.returncode}",
                        exit_code=1)
    out = r.stdout.strip().splitlines()
    job_id = out[-1].split(";")[0].strip() if out else ""
    if not job_id:
        raise UserError(f"{submit_cmd} printed no job id for {script}", exit_code=1)
    sub.job_id = job_id
    entry = {"number": number, "scheduler": scheduler, "job_id": job_id,
             "tasks": [p.index for p in points], "script": str(script.relative_to(sweep.path)),
             "tasks_file": str(tasks_file.relative_to(sweep.path)), "submitted": now_iso(), "np": np,
             "analyze_job_id": None}
    _record(sweep, entry)
    if then_analyze:
        acmd = analyze_cmd(job_id)
        commands.append(acmd)
        r = subprocess.run(acmd, capture_output=True, text=True, check=False)
        if r.returncode != 0:
            msg = (r.stderr.strip() or r.stdout.strip()).splitlines()
            raise UserError(f"the array was submitted as job {job_id}, but {submit_cmd} refused the analysis "
                            f"job: {msg[-1] if msg else r.returncode}", exit_code=1)
        sub.analyze_job_id = r.stdout.strip().splitlines()[-1].split(";")[0].strip()
        entry["analyze_job_id"] = sub.analyze_job_id
        _record(sweep, entry)
    return sub


# --------------------------------------------------------------------------------------------- local


def record_local(sweep: Sweep, points: Sequence[Point], *, np: int = 1,
                 max_parallel: int | None = None) -> dict[str, Any]:
    """Record a local submission of ``points`` by this process (call with :func:`sweep_lock` held)."""
    k = max_parallel or max(1, available_cores() // np)
    number = _next_number(sweep)
    entry = {"number": number, "scheduler": "local", "job_id": f"local-{number:03d}", "pid": os.getpid(),
             "pid_start": _pid_start(os.getpid()), "host": socket.gethostname(),
             "tasks": [p.index for p in points], "finished": [], "submitted": now_iso(), "np": np,
             "max_parallel": k}
    _record(sweep, entry)
    return entry


def run_local(sweep: Sweep, points: Sequence[Point], *, np: int = 1, max_parallel: int | None = None,
              progress: bool = True, runner: Sequence[str] | None = None,
              entry: dict[str, Any] | None = None, flags: dict[int, str | None] | None = None) -> Submission:
    """Run ``points`` as ``shakerdeck run RUNDIR`` processes, at most ``max_parallel`` at a time.

    ``max_parallel`` defaults to cores // np. One progress bar for the sweep. On interruption (Ctrl-C or
    SIGTERM) the running points get SIGINT (SIGKILL after 30 s) and :class:`KeyboardInterrupt` propagates;
    a later submit resumes, skipping the points that are done.
    """
    from tqdm import tqdm

    if entry is None:
        with sweep_lock(sweep):
            entry = record_local(sweep, points, np=np, max_parallel=max_parallel)
    k = int(entry["max_parallel"])
    number = int(entry["number"])
    base = list(runner) if runner else default_runner()
    logs = batch_dir(sweep) / "logs"
    sub = Submission("local", list(points), [], [], job_id=entry["job_id"])
    queue = list(enumerate(points))
    running: dict[int, tuple[subprocess.Popen[bytes], Point, Any]] = {}
    failed: list[str] = []

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, on_term) if _main_thread() else None
    bar = tqdm(total=len(points), desc="sweep", unit="point", disable=not progress)
    try:
        while queue or running:
            while queue and len(running) < k:
                t, p = queue.pop(0)
                cmd = point_command(base, sweep.rundir(p), np, (flags or {}).get(p.index))
                sub.commands.append(cmd)
                log = open(logs / f"local-{number:03d}-{t}.out", "wb")
                proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        cwd=sweep.path, start_new_session=True)
                running[t] = (proc, p, log)
            time.sleep(0.1)
            for t in list(running):
                proc, p, log = running[t]
                if proc.poll() is None:
                    continue
                log.close()
                del running[t]
                state = (read_run_status(sweep.rundir(p)) or {}).get("state")
                if proc.returncode != 0 or state != "done":
                    failed.append(p.id)
                entry["finished"].append(t)
                with sweep_lock(sweep):
                    _record(sweep, entry)
                bar.update(1)
                bar.set_postfix(failed=len(failed), running=len(running), refresh=False)
    except KeyboardInterrupt:
        _stop_children([r[0] for r in running.values()])
        raise
    finally:
        for proc, _p, log in running.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            log.close()
        bar.close()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    sub.failed = len(failed)
    return sub


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _stop_children(procs: Sequence[subprocess.Popen[bytes]], grace: float = 30.0) -> None:
    for proc in procs:
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGINT)
    end = time.monotonic() + grace
    for proc in procs:
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=max(0.0, end - time.monotonic()))
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


# --------------------------------------------------------------------------------------------- submit


def submit(sweep: Sweep, *, scheduler: str = "local", np: int = 1, max_parallel: int | None = None,
           partition: str | None = None, time_limit: str | None = None, account: str | None = None,
           dry_run: bool = False, then_analyze: bool = False, resubmit_failed: bool = False,
           progress: bool = True, runner: Sequence[str] | None = None) -> Submission:
    """Submit the sweep's unfinished points (see :func:`select_points`) to ``scheduler``."""
    if scheduler not in SCHEDULERS:
        raise UserError(f"--scheduler {scheduler!r} is unknown: choose one of {', '.join(SCHEDULERS)}")
    if np < 1:
        raise UserError(f"--np must be at least 1 (got {np})")
    if max_parallel is not None and max_parallel < 1:
        raise UserError(f"--max-parallel must be at least 1 (got {max_parallel})")
    if scheduler == "local" and (partition or time_limit or account):
        raise UserError("--partition, --time and --account are for --scheduler slurm or pbs")
    if scheduler == "local" and then_analyze:
        raise UserError("--then-analyze is for --scheduler slurm or pbs; run shakerdeck analyze SWEEPDIR "
                        "after the local run")
    if scheduler != "local":
        parse_time(time_limit)
        if not dry_run and shutil.which("sbatch" if scheduler == "slurm" else "qsub") is None:
            name = "sbatch" if scheduler == "slurm" else "qsub"
            raise UserError(f"{name} not found on PATH: submit from a {scheduler.upper()} login node, "
                            "use --dry-run to only write the scripts, or --scheduler local")
    with sweep_lock(sweep):
        statuses = sweep_status(sweep)
        points, notes = select_points(statuses, resubmit_failed=resubmit_failed)
        flags = {st.point.index: run_flag(st) for st in statuses}
        if not points:
            return Submission(scheduler, [], [], [], dry_run=dry_run, notes=tuple(notes))
        if scheduler == "local":
            if dry_run:
                base = list(runner) if runner else default_runner()
                cmds = [point_command(base, sweep.rundir(p), np, flags[p.index]) for p in points]
                return Submission("local", points, cmds, [], dry_run=True, notes=tuple(notes))
            # recorded under the lock; a second submit meanwhile sees these points queued and skips them
            entry = record_local(sweep, points, np=np, max_parallel=max_parallel)
        else:
            sub = submit_array(sweep, points, scheduler, np=np, max_parallel=max_parallel,
                               partition=partition, time_limit=time_limit, account=account,
                               then_analyze=then_analyze, dry_run=dry_run, runner=runner, flags=flags)
            sub.notes = tuple(notes)
            return sub
    sub = run_local(sweep, points, np=np, progress=progress, runner=runner, entry=entry, flags=flags)
    sub.notes = tuple(notes)
    return sub
