"""``run_crosscheck``: plan the paired points, write (or reuse) the folder, run what is unfinished through the
batch layer, analyse the finished points, then compare every variant with the first one seed by seed and write
``crosscheck.json``, ``crosscheck.md`` and ``crosscheck.png``.

It is a study underneath (:mod:`shakerdeck.studies.runner`): options are checked before anything is written,
rerunning the same command resumes (done points are never rerun, up-to-date analyses are reused), and with
SLURM or PBS a later rerun completes the tables once the jobs have finished.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.campaigns.plan import MAX_POINTS
from shakerdeck.comparison.plan import VARIANT_KEY, CrosscheckPlan, check_seeds, plan_crosscheck, seeds_text
from shakerdeck.comparison.variants import Variant, check_variants
from shakerdeck.specification.schema import Spec
from shakerdeck.studies.knobs import Knob
from shakerdeck.studies.runner import StudyOutcome, check_options, run_plan


@dataclass
class CrosscheckOutcome(StudyOutcome):
    """A study's outcome (folder, plan, per-point results, files, submission, batch states, notes) with the
    comparison, ``report``."""

    report: dict = field(default_factory=dict)


def crosscheck_command(spec_path: str, plan: CrosscheckPlan, outdir: str) -> str:
    """The ``shakerdeck crosscheck`` command line that reruns (resumes) this cross-check."""
    parts = ["shakerdeck", "crosscheck", spec_path, "--seeds", seeds_text(plan.seeds)]
    for v in plan.variants:
        parts += ["--variant", v.label_option()]
    for a in plan.at_keys:
        parts += ["--at", a.text.removeprefix("--at ")]
    return shlex.join([*parts, "-o", outdir])


def prepare(
    spec: Spec,
    variants: Sequence[Variant],
    seeds: Sequence[int],
    at: Sequence[Knob],
    *,
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    max_points: int | None = MAX_POINTS,
) -> CrosscheckPlan:
    """The plan, with every option checked (nothing written)."""
    plan = plan_crosscheck(spec, check_variants(variants), check_seeds(seeds), at, max_points)
    check_options(
        plan,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        phases=None,
        partition=partition,
        time_limit=time_limit,
        account=account,
    )
    return plan


def _check_same_crosscheck(plan: CrosscheckPlan, root: Path) -> None:
    """A folder of another cross-check (another spec, other variants, seeds or ``--at``) is refused in the
    cross-check's words (:func:`shakerdeck.campaigns.campaign.check_same`); a study's folder too."""
    from shakerdeck.campaigns.campaign import check_same
    from shakerdeck.errors import UserError
    from shakerdeck.studies.folder import STUDY_FILE, adopt_new_schema, read_study

    if not (root / STUDY_FILE).is_file():
        return
    old = read_study(root)
    vary = old.get("vary")
    if not (
        isinstance(vary, list) and len(vary) == 1 and isinstance(vary[0], dict) and vary[0].get("key") == VARIANT_KEY
    ):
        raise UserError(f"{root} holds a study ({STUDY_FILE}), not a cross-check: choose a new -o folder")
    check_same(
        root,
        old,
        plan.identity(),
        lambda: adopt_new_schema(root, old, plan),
        what="cross-check",
        flags=(("vary", "--variant"), ("at", "--seeds or --at")),
        see=root / "crosscheck.md",
    )


def run_crosscheck(
    spec: Spec,
    variants: Sequence[Variant] = (),
    seeds: Sequence[int] = tuple(range(1, 9)),
    at: Sequence[Knob] = (),
    *,
    outdir: str | os.PathLike[str],
    spec_path: str | os.PathLike[str] | None = None,
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    progress: bool = True,
    runner: Sequence[str] | None = None,
    report_only: bool = False,
    max_points: int | None = MAX_POINTS,
) -> CrosscheckOutcome:
    """Run the paired cross-check of ``spec`` into ``outdir`` (see the module docstring); ``report_only``: run
    nothing, compare the seeds whose runs have finished (e.g. while the others are queued on a cluster).

    ``variants``: the variants (default: LAMMPS and the reference engine, both automatic;
    :func:`~shakerdeck.comparison.variants.parse_variants` reads ``--variant`` texts,
    :func:`~shakerdeck.comparison.variants.variant_of` the API's mappings); ``seeds``: the seeds (default 1..8);
    ``at``: the ``--at`` knobs; ``spec_path``: the file ``spec`` was read from, which the records name (``None``:
    the folder's own ``spec.toml``); the scheduler options as for ``submit``.
    """
    from shakerdeck.comparison.report import compare, write_outputs

    out_arg = str(outdir)
    plan = prepare(
        spec,
        variants,
        seeds,
        at,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        max_points=max_points,
    )
    _check_same_crosscheck(plan, Path(out_arg).resolve())
    outcome = run_plan(
        plan,
        spec_path,
        out_arg,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        resubmit_failed=resubmit_failed,
        phases=None,
        progress=progress,
        runner=runner,
        outcome_type=CrosscheckOutcome,
        report_only=report_only,
    )
    assert isinstance(outcome, CrosscheckOutcome)  # run_plan builds an `outcome_type`
    report = compare(plan, outcome.results, progress=progress)
    report["command"] = crosscheck_command(outcome.spec, plan, out_arg)
    outcome.report = report
    outcome.paths = write_outputs(outcome.root, report)
    return outcome
