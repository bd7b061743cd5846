"""Job-array schedulers (SLURM, PBS): scripts rendered from ``templates/batch/``, submitted with their tool.

A submission writes ``batch/<name>-NNN.sh`` (the array script), ``<name>-NNN.tasks`` (one run folder and its
``run`` flag per line; task ``i`` runs line ``i + 1``) and, with ``--then-analyze``, ``<name>-NNN-analyze.sh``
(submitted to start after the array succeeds).
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

from shakerdeck.campaigns.batch.records import batch_dir, next_number, record
from shakerdeck.campaigns.batch.scheduler import Scheduler, Submission, SubmitOptions, default_runner
from shakerdeck.campaigns.plan import Point, SweepRecord
from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso
from shakerdeck.resources import templates_dir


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


# what a batch directive line (#SBATCH, #PBS) cannot hold unquoted: whitespace and control characters end the
# value or the line (a newline would make the rest a job command), quotes, backslashes and # are parsed by sbatch
DIRECTIVE_UNSAFE = re.compile(r"[\s'\"\\#\x00-\x1f\x7f-\x9f\u2028\u2029]")
# a partition (queue) or account name: letters, digits and _ . , @ : + - (a comma-separated list, queue@server)
OPTION_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.,@:+-]*")
DIRECTIVE_OPTIONS = {"partition": "--partition", "account": "--account"}


def directive_path(path: str | Path, what: str) -> str:
    """``path`` as a batch directive's value (``--chdir``, ``--output``, ``-o``), or a one-line :class:`UserError`
    naming ``what`` when it holds a character a directive cannot carry (shell lines quote paths with ``shq``)."""
    text = str(path)
    m = DIRECTIVE_UNSAFE.search(text)
    if m:
        from shakerdeck.deck.strings import deck_text

        raise UserError(
            f"{what} {deck_text(text)} contains {deck_text(m.group(0))!r} (whitespace, a control "
            "character, a quote, a backslash or #), which a #SBATCH/#PBS line cannot hold: move it "
            "to a path without such characters"
        )
    return text


def check_option_name(flag: str, value: str | None) -> str | None:
    """A ``--partition`` or ``--account`` value, checked as ``--time`` is: a one-line :class:`UserError` for
    anything but letters, digits and ``_ . , @ : + -`` (a newline would put a command into the job script)."""
    if value is None:
        return None
    if not isinstance(value, str) or not OPTION_NAME.fullmatch(value):
        from shakerdeck.deck.strings import deck_text

        raise UserError(
            f"{flag} {deck_text(value)!r}: a name holds only letters, digits and _ . , @ : + - (no "
            "spaces, quotes, semicolons or control characters)"
        )
    return value


def check_directive_options(**values: str | None) -> None:
    """Check every directive option given by keyword (``partition=``, ``account=``) with
    :func:`check_option_name`."""
    for key, value in values.items():
        check_option_name(DIRECTIVE_OPTIONS[key], value)


def template_dir() -> Path:
    """Folder of the batch templates (``templates/batch``)."""
    folder = templates_dir() / "batch"
    if not (folder / "slurm.sh.j2").is_file():
        raise UserError(f"the batch templates ({folder}/*.j2) are missing: reinstall shakerdeck")
    return folder


def render(name: str, **context: Any) -> str:
    """Render ``templates/batch/<name>``."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(template_dir()),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,
    )
    env.filters["shq"] = lambda v: shlex.quote(str(v))
    return env.get_template(name).render(**context)


def _write_script(path: Path, text: str) -> None:
    path.write_text(text)
    path.chmod(0o755)


def job_name(text: str) -> str:
    """``text`` as a job name: every character but letters, digits and ``_ . -`` replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text)


def _job_name(sweep: SweepRecord) -> str:
    return "sd-" + job_name(sweep.path.name)[:40]


def _refusal(r: subprocess.CompletedProcess[str]) -> str:
    msg = (r.stderr.strip() or r.stdout.strip()).splitlines()
    return msg[-1] if msg else str(r.returncode)


def _job_id(r: subprocess.CompletedProcess[str]) -> str:
    out = r.stdout.strip().splitlines()
    return out[-1].split(";")[0].strip() if out else ""


class ArrayScheduler(Scheduler):
    """A batch system with job arrays: the script templates ``<name>.sh.j2`` and ``<name>-analyze.sh.j2``.

    ``submit_tool`` submits a script; ``throttle``: the array range takes ``%K`` (at most K tasks at once).
    """

    submit_tool: ClassVar[str]
    throttle: ClassVar[bool] = False

    def wall_time(self, time_limit: str | None) -> str | None:
        """``--time`` in this scheduler's notation (``None``: no limit)."""
        raise NotImplementedError

    def submit_command(self, script: Path) -> list[str]:
        """Command line that submits the array ``script`` and prints its job id."""
        raise NotImplementedError

    def after_command(self, script: Path, job: str) -> list[str]:
        """Command line that submits ``script`` to start once job ``job`` has succeeded (afterok)."""
        raise NotImplementedError

    def check_options(self, opts: SubmitOptions) -> None:
        self.wall_time(opts.time_limit)
        check_directive_options(partition=opts.partition, account=opts.account)
        if not opts.dry_run:
            self._check_tool()

    def _check_tool(self) -> None:
        if shutil.which(self.submit_tool) is None:
            raise UserError(
                f"{self.submit_tool} not found on PATH: submit from a {self.name.upper()} login node, "
                "use --dry-run to only write the scripts, or --scheduler local"
            )

    def enqueue(
        self, sweep: SweepRecord, points: Sequence[Point], opts: SubmitOptions, flags: dict[int, str | None]
    ) -> Submission:
        """Render the array (and analysis) scripts for ``points`` and submit them (unless ``dry_run``)."""
        directive_path(sweep.path, "the sweep folder")
        check_directive_options(partition=opts.partition, account=opts.account)
        if not opts.dry_run:
            self._check_tool()
        bdir = batch_dir(sweep)
        number = next_number(sweep)
        stem = f"{self.name}-{number:03d}"
        tasks_file = bdir / f"{stem}.tasks"
        tasks_file.write_text("".join(f"{sweep.rundir(p)} {flags.get(p.index) or ''}".rstrip() + "\n" for p in points))
        k = opts.max_parallel
        ctx = {
            "sweep_name": sweep.path.name,
            "number": number,
            "ntasks": len(points),
            "np": opts.np,
            "max_parallel": k,
            "partition": opts.partition,
            "account": opts.account,
            "time": self.wall_time(opts.time_limit),
            "sweepdir": str(sweep.path),
            "log_dir": str(bdir / "logs"),
            "tasks_file": str(tasks_file),
            "runner": shlex.join(list(opts.runner) if opts.runner else default_runner()),
            "job_name": _job_name(sweep),
            "np_flag": f" --np {opts.np}" if opts.np > 1 else "",
            "array": f"0-{len(points) - 1}" + (f"%{k}" if k and self.throttle else ""),
        }
        script = bdir / f"{stem}.sh"
        _write_script(script, render(f"{self.name}.sh.j2", **ctx))
        cmd = self.submit_command(script)
        sub = Submission(self.name, list(points), [cmd], [script], dry_run=opts.dry_run)
        analyze_script = None
        if opts.then_analyze:
            analyze_script = bdir / f"{stem}-analyze.sh"
            _write_script(analyze_script, render(f"{self.name}-analyze.sh.j2", **ctx, after=stem))
            sub.scripts.append(analyze_script)
        if opts.dry_run:
            if analyze_script is not None:
                sub.commands.append(self.after_command(analyze_script, "ARRAY_JOB_ID"))
            return sub
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if r.returncode != 0:
            raise UserError(f"{self.submit_tool} refused the array script {script}: {_refusal(r)}", exit_code=1)
        job_id = _job_id(r)
        if not job_id:
            raise UserError(f"{self.submit_tool} printed no job id for {script}", exit_code=1)
        sub.job_id = job_id
        entry = {
            "number": number,
            "scheduler": self.name,
            "job_id": job_id,
            "tasks": [p.index for p in points],
            "script": str(script.relative_to(sweep.path)),
            "tasks_file": str(tasks_file.relative_to(sweep.path)),
            "submitted": now_iso(),
            "np": opts.np,
            "analyze_job_id": None,
        }
        record(sweep, entry)
        sub.record = entry
        if analyze_script is not None:
            acmd = self.after_command(analyze_script, job_id)
            sub.commands.append(acmd)
            r = subprocess.run(acmd, capture_output=True, text=True, check=False)
            if r.returncode != 0:
                raise UserError(
                    f"the array was submitted as job {job_id}, but {self.submit_tool} refused the "
                    f"analysis job: {_refusal(r)}",
                    exit_code=1,
                )
            sub.analyze_job_id = entry["analyze_job_id"] = _job_id(r)
            record(sweep, entry)
        return sub

    def orphan(self, sub: dict[str, Any], started: bool) -> tuple[str, str] | None:
        if started:
            return None
        return "pending", f"submitted as job {sub['job_id']}; the scheduler has no record"
