"""``run_crosscheck``: plan the paired points, write (or reuse) the folder, run what is unfinished through the
batch layer, analyse the finished points, then compare every variant with the first one seed by seed and write
``crosscheck.json``, ``crosscheck.md`` and ``crosscheck.png``.

It is a study underneath (:mod:`shakerdeck.study.runner`): options are checked before anything is written,
rerunning the same command resumes (done points are never rerun, up-to-date analyses are reused), and with
SLURM or PBS a later rerun completes the tables once the jobs have finished.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.crosscheck.plan import VARIANT_KEY, CrosscheckPlan, parse_seeds, plan_crosscheck
from shakerdeck.crosscheck.variants import parse_variants
from shakerdeck.spec.schema import load_spec
from shakerdeck.study.runner import StudyOutcome, check_options, run_plan
from shakerdeck.sweep.plan import MAX_POINTS


@dataclass
class CrosscheckOutcome(StudyOutcome):
    """A study's outcome (folder, plan, per-point results, files, submission, batch states, notes) with the
    comparison, ``report``."""

    report: dict = field(default_factory=dict)


def crosscheck_command(spec_path: str, variants: Sequence[str], seeds: str, at: Sequence[str], outdir: str) -> str:
    """The ``shakerdeck crosscheck`` command line that reruns (resumes) this cross-check."""
    parts = ["shakerdeck", "crosscheck", spec_path, "--seeds", seeds]
    for v in variants:
        parts += ["--variant", v]
    for a in at:
        parts += ["--at", a]
    return shlex.join([*parts, "-o", outdir])


def prepare(spec_path: str, variants: Sequence[str], seeds: str, at: Sequence[str], *, scheduler: str = "local",
            np: int = 1, max_parallel: int | None = None, partition: str | None = None,
            time_limit: str | None = None, account: str | None = None,
            max_points: int | None = MAX_POINTS) -> CrosscheckPlan:
    """The plan, with every option checked (nothing written)."""
    plan = plan_crosscheck(load_spec(spec_path), parse_variants(variants), parse_seeds(seeds), at, max_points)
    check_options(plan, scheduler=scheduler, np=np, max_parallel=max_parallel, phases=None, partition=partition,
                  time_limit=time_limit, account=account)
    return plan


def _check_same_crosscheck(plan: CrosscheckPlan, root: Path) -> None:
    """A folder of another cross-check (other variants, seeds or ``--at``) is refused in the cross-check's words."""
    from shakerdeck.errors import UserError
    from shakerdeck.study.folder import STUDY_FILE, read_study
    from shakerdeck.sweep.campaign import normal

    if not (root / STUDY_FILE).is_file():
        return
    old = read_study(root)
    new = normal(plan.identity())
    vary = old.get("vary")
    if not (isinstance(vary, list) and len(vary) == 1 and isinstance(vary[0], dict)
            and vary[0].get("key") == VARIANT_KEY):
        raise UserError(f"{root} holds a study ({STUDY_FILE}), not a cross-check: choose a new -o folder")
    record = root / "crosscheck.md"
    see = f" (see {record})" if record.is_file() else ""
    for key, what in (("vary", "--variant"), ("at", "--seeds or --at")):
        if old.get(key) != new[key]:
            raise UserError(f"{root} holds a cross-check with other {what} values: repeat its command{see} to "
                            "resume it, or choose a new -o folder")


def run_crosscheck(spec_path: str | os.PathLike[str], variants: Sequence[str] = (), seeds: str = "8",
                   at: Sequence[str] = (), *, outdir: str | os.PathLike[str], scheduler: str = "local", np: int = 1,
                   max_parallel: int | None = None, partition: str | None = None, time_limit: str | None = None,
                   account: str | None = None, resubmit_failed: bool = False, progress: bool = True,
                   runner: Sequence[str] | None = None, report_only: bool = False,
                   max_points: int | None = MAX_POINTS) -> CrosscheckOutcome:
    """Run the paired cross-check of ``spec_path`` into ``outdir`` (see the module docstring); ``report_only``:
    run nothing, compare the seeds whose runs have finished (e.g. while the others are queued on a cluster).

    ``variants``: ``--variant`` texts (default: LAMMPS and the reference engine, both automatic); ``seeds``:
    ``K`` or a list of seeds; ``at``: ``--at KEY=VALUES`` texts; the scheduler options as for ``submit``.
    """
    from shakerdeck.crosscheck.report import compare, write_outputs

    spec_arg, out_arg = str(spec_path), str(outdir)
    plan = prepare(spec_arg, variants, seeds, at, scheduler=scheduler, np=np, max_parallel=max_parallel,
                   partition=partition, time_limit=time_limit, account=account, max_points=max_points)
    _check_same_crosscheck(plan, Path(out_arg))
    outcome = run_plan(plan, spec_arg, out_arg, scheduler=scheduler, np=np, max_parallel=max_parallel,
                       partition=partition, time_limit=time_limit, account=account,
                       resubmit_failed=resubmit_failed, phases=None, progress=progress, runner=runner,
                       outcome_type=CrosscheckOutcome, report_only=report_only)
    assert isinstance(outcome, CrosscheckOutcome)  # run_plan builds an `outcome_type`
    report = compare(plan, outcome.results, progress=progress)
    report["command"] = crosscheck_command(spec_arg, [v.label_option() for v in plan.variants], seeds, at, out_arg)
    outcome.report = report
    outcome.paths = write_outputs(outcome.root, report)
    return outcome
