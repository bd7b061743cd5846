"""``shakerdeck reproduce``: the paper's study as three ordinary sweeps, their analyses, restitution, the report.

``DIR/spec.toml`` (the spec as run: the mode's caps applied), ``DIR/fig2``, ``DIR/fig3`` and ``DIR/seeds`` (sweeps
of :mod:`shakerdeck.campaigns.plan`; a point identical to one of an earlier sweep is a symlink to it,
:mod:`.reuse`), ``DIR/restitution.json``, ``DIR/reproduction.json`` (:mod:`.record`), then the analyses
(:mod:`.analyses`) and the report (:mod:`.report`). The runs go through :func:`shakerdeck.campaigns.batch.submit`:
locally (this call runs them to their end, the batch layer's progress bar and Ctrl-C handling included) or as
SLURM/PBS job arrays followed by one report job (``afterok`` on every array) that runs ``shakerdeck reproduce
--report-only``. A rerun skips what is done and completes the rest.
"""

from __future__ import annotations

import resource
import shlex
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.campaigns.campaign import create_sweep
from shakerdeck.campaigns.plan import SWEEP_FILE, SweepRecord, load_sweep, spec_hash
from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso
from shakerdeck.reproduction.analyses import analyze
from shakerdeck.reproduction.modes import Mode
from shakerdeck.reproduction.readings import SWEEPS
from shakerdeck.reproduction.record import (
    check_compatible,
    check_mode,
    new_record,
    read_record,
    session_entry,
    write_record,
)
from shakerdeck.reproduction.restitution import ensure_restitution
from shakerdeck.reproduction.reuse import link_identical, own_points
from shakerdeck.resources import examples_dir, templates_dir
from shakerdeck.specification.schema import Spec, load_spec, write_spec

SPEC_FILE = "spec.toml"
SOURCE_FILE = "source.toml"
"""The spec a reproduction was given from Python when no file holds it (before the mode's caps)."""


@dataclass(frozen=True)
class Options:
    """How the points run: ``scheduler`` (local, slurm, pbs) and its options as in ``shakerdeck submit``."""

    scheduler: str = "local"
    np: int = 1
    max_parallel: int | None = None
    partition: str | None = None
    time_limit: str | None = None
    account: str | None = None
    resubmit_failed: bool = False
    progress: bool = True
    runner: Sequence[str] | None = None


@dataclass
class Outcome:
    """What a call did: the folder, the sweeps, the linked points, the report (if written), job ids, notes."""

    outdir: Path
    sweeps: dict[str, SweepRecord]
    links: dict[Path, Path]
    report: dict[str, Path] | None = None
    jobs: list[str] = field(default_factory=list)
    report_job: str | None = None
    notes: list[str] = field(default_factory=list)
    failed: int = 0


def _params(mode: Mode, seeds: int, base_seed: int) -> dict[str, dict[str, list]]:
    return {
        "fig2": {"gamma_n": list(mode.fig2)},
        "fig3": {"gamma_n": list(mode.fig3)},
        "seeds": {"gamma_n": list(mode.seed_gammas), "seed": list(range(base_seed, base_seed + seeds))},
    }


def prepare(
    outdir: Path, mode: Mode, given: Spec | None, spec_path: str | Path | None, seeds: int, *, progress: bool = True
) -> tuple[dict[str, SweepRecord], dict[Path, Path], dict[str, Any]]:
    """Write (or check and complete) the reproduction folder: record, spec, sweeps, links, restitution.

    ``given``: the spec (``None``: the folder's own, else ``examples/paper.toml``); ``spec_path``: the file it was
    read from, which the record names (``None`` with a spec: the folder's ``source.toml``, written from it)."""
    if seeds < 1:
        raise UserError(f"--seeds must be at least 1 (got {seeds})")
    old = read_record(outdir)
    if old is not None:
        check_mode(old, mode.name, outdir)
    if given is not None:
        source, base = (Path(spec_path) if spec_path is not None else outdir / SOURCE_FILE), given
    else:
        if old is not None and old.get("spec_source"):
            source = Path(old["spec_source"])  # a rerun without --spec continues with the folder's spec
        else:
            source = examples_dir() / "paper.toml"
        base = load_spec(source)
    spec, reductions = mode.reduced_spec(base)
    digest = spec_hash(spec.to_dict())
    if old is not None:
        if old.get("spec_hash") != digest and _same_as_folder_spec(outdir, spec):
            old["spec_hash"] = digest  # made before new spec fields existed: their defaults keep its behaviour
            write_record(outdir, old)
        given_as = str(source.resolve()) if given is None or spec_path is not None else f"<{given.source}>"
        check_compatible(old, mode.name, digest, seeds, outdir, given_as)  # an object is no file that changed
        record = old
    else:
        if outdir.exists() and (not outdir.is_dir() or any(outdir.iterdir())):
            raise UserError(f"{outdir} exists and is not a reproduction folder: choose a new or empty -o folder")
        record = new_record(mode.name, str(source.resolve()), digest, seeds, reductions)
        write_record(outdir, record)
    if given is not None and spec_path is None and record.get("spec_source") == str(source.resolve()):
        write_spec(base, source, "The spec given to shakerdeck.reproduction from Python (before the mode's caps)")
    header = f"The spec of a --{mode.name} reproduction (shakerdeck reproduce), from {source.resolve()}" + "".join(
        f"\nrun.{k}: {v['spec']} -> {v['used']}" for k, v in reductions.items()
    )
    own = write_spec(spec, outdir / SPEC_FILE, header)
    sweeps = {
        name: create_sweep(spec, params, outdir / name, spec_path=own, progress=progress)
        for name, params in _params(mode, seeds, spec.run.seed).items()
    }
    links = link_identical([sweeps[n] for n in SWEEPS])
    ensure_restitution(spec, outdir)
    return sweeps, links, record


def existing_sweeps(outdir: Path) -> dict[str, SweepRecord]:
    """The sweeps already in ``outdir`` (by name), as their ``sweep.json`` records them."""
    return {name: load_sweep(outdir / name) for name in SWEEPS if (outdir / name / SWEEP_FILE).is_file()}


def _same_as_folder_spec(outdir: Path, spec: Spec) -> bool:
    """Whether the folder's own ``spec.toml`` (the spec as run), read with today's schema, is ``spec``."""
    try:
        return load_spec(outdir / SPEC_FILE).to_dict() == spec.to_dict()
    except UserError:
        return False


def _report_job(outdir: Path, mode: Mode, opts: Options, after: list[str]) -> str:
    """Submit the report job (afterok on the jobs ``after``) to the array scheduler; returns its job id."""
    import subprocess

    import jinja2

    from shakerdeck.campaigns.batch import SCHEDULERS
    from shakerdeck.campaigns.batch.array import (
        ArrayScheduler,
        check_directive_options,
        directive_path,
        job_name,
        parse_time,
    )
    from shakerdeck.campaigns.batch.scheduler import default_runner

    sched = SCHEDULERS[opts.scheduler]
    assert isinstance(sched, ArrayScheduler)  # a report job follows the arrays of slurm or pbs only
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(templates_dir() / "report"),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )
    env.filters["shq"] = lambda v: shlex.quote(str(v))
    slurm_time, pbs_time = parse_time(opts.time_limit)
    check_directive_options(partition=opts.partition, account=opts.account)
    directive_path(outdir, "the reproduction folder")
    logs = outdir / "batch-report"
    logs.mkdir(exist_ok=True)
    number = len(list(logs.glob("report-*.sh"))) + 1
    script = logs / f"report-{number:03d}.sh"
    script.write_text(
        env.get_template(f"{opts.scheduler}-report.sh.j2").render(
            outdir=str(outdir),
            mode=mode.name,
            log_dir=str(logs),
            partition=opts.partition,
            account=opts.account,
            time=slurm_time if opts.scheduler == "slurm" else pbs_time,
            job_name=job_name(f"sd-report-{outdir.name}")[:40],
            runner=shlex.join(list(opts.runner) if opts.runner else default_runner()),
            after=", ".join(after),
        )
    )
    script.chmod(0o755)
    r = subprocess.run(sched.after_command(script, ":".join(after)), capture_output=True, text=True, check=False)
    if r.returncode != 0:
        msg = (r.stderr.strip() or r.stdout.strip() or str(r.returncode)).splitlines()[-1]
        raise UserError(
            f"the arrays were submitted ({', '.join(after)}), but the report job was refused: {msg}; "
            f"rerun with --report-only once they have finished",
            exit_code=1,
        )
    out = r.stdout.strip().splitlines()
    return out[-1].split(";")[0].strip() if out else ""


def run_points(
    outdir: Path, mode: Mode, sweeps: dict[str, SweepRecord], links: dict[Path, Path], opts: Options
) -> Outcome:
    """Submit each sweep's own unfinished points (linked points run in the sweep they link to)."""
    from shakerdeck.campaigns.batch import submit, sweep_status

    out = Outcome(outdir, sweeps, links)
    for name in SWEEPS:
        sub = submit(
            own_points(sweeps[name], links),
            scheduler=opts.scheduler,
            np=opts.np,
            max_parallel=opts.max_parallel,
            partition=opts.partition,
            time_limit=opts.time_limit,
            account=opts.account,
            resubmit_failed=opts.resubmit_failed,
            progress=opts.progress,
            runner=opts.runner,
        )
        out.notes += [f"{name}: {n}" for n in sub.notes]
        out.failed += sub.failed
        if sub.job_id and not sub.ran:
            out.jobs.append(sub.job_id)
            out.notes.append(
                f"{name}: {len(sub.points)} point(s) submitted as {opts.scheduler.upper()} job {sub.job_id}"
            )
    if opts.scheduler != "local":
        active = [st for name in SWEEPS for st in sweep_status(sweeps[name]) if st.active]
        if out.jobs:
            out.report_job = _report_job(outdir, mode, opts, out.jobs)
        elif active:
            out.notes.append(
                f"{len(active)} point(s) still queued or running in earlier jobs; the report job "
                "submitted with them writes the report"
            )
    return out


def reproduce(
    outdir: str | Path | None,
    mode: Mode,
    *,
    spec: Spec | None = None,
    spec_path: str | Path | None = None,
    seeds: int | None = None,
    opts: Options = Options(),
    report_only: bool = False,
    maps: Sequence[str | Path] = (),
) -> Outcome:
    """Run (or continue) a reproduction in ``outdir`` (default: the mode's folder) and write its report.

    ``spec``: the spec (default: the folder's own, else ``examples/paper.toml``); ``spec_path``: the file it was
    read from, which ``reproduction.json`` names (``None``: the folder's ``source.toml``, written from ``spec``).

    ``report_only``: analyse what has finished and write the report from the folder's files alone (its sweeps
    as they are; no spec is read, nothing generated or submitted). With a job-array scheduler the call returns
    after submitting; the report job writes the report. ``maps``: regime map folders (``shakerdeck map``) for the
    map claims, checked first and recorded in ``reproduction.json``, so later reports (and report jobs) use them.
    """
    from shakerdeck.regime.reading import read_map_folder
    from shakerdeck.reproduction.report import write_report

    map_dirs = [str(read_map_folder(m).root) for m in maps]  # a bad folder is an error before anything is written
    root = Path(outdir or mode.outdir).resolve()
    old = read_record(root)
    if report_only and old is None:
        raise UserError(f"{root} holds no reproduction to report on: run shakerdeck reproduce -o {root} first")
    n_seeds = mode.seeds if seeds is None else seeds
    if seeds is None and old is not None:
        n_seeds = int(old.get("seeds", n_seeds))  # a rerun without --seeds continues with the folder's seeds
    started, t0 = now_iso(), time.perf_counter()
    cpu0 = _cpu_seconds()
    links: dict[Path, Path]
    if report_only:
        assert old is not None  # refused above
        check_mode(old, mode.name, root)
        sweeps, links, record = existing_sweeps(root), {}, old
    else:
        sweeps, links, record = prepare(root, mode, spec, spec_path, n_seeds, progress=opts.progress)
    out = Outcome(root, sweeps, links)
    outcome = "interrupted"
    try:
        if not report_only:
            out = run_points(root, mode, sweeps, links, opts)
        if report_only or opts.scheduler == "local":
            analyze(root, sweeps, progress=opts.progress)
            outcome = "report"
        else:
            outcome = "submitted"
    finally:
        record = read_record(root) or record
        entry = session_entry(
            started,
            time.perf_counter() - t0,
            _cpu_seconds() - cpu0,
            opts.scheduler,
            opts.np,
            outcome if not report_only else f"report-only ({outcome})",
        )
        record.setdefault("sessions", []).append(entry)
        if map_dirs:
            record["maps"] = list(dict.fromkeys([*record.get("maps", []), *map_dirs]))
        if out.report_job:
            record.setdefault("report_jobs", []).append(
                {"job_id": out.report_job, "after": out.jobs, "submitted": now_iso()}
            )
        write_record(root, record)
    if outcome == "report":
        out.report = write_report(root)
    return out


def _cpu_seconds() -> float:
    """CPU seconds (user + system) of this process and of its finished child processes (the local runs)."""
    return sum(
        r.ru_utime + r.ru_stime
        for r in (resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN))
    )
