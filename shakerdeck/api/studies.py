"""Whole studies from Python: :func:`study` (one knob at a time) and :func:`reproduce` (the paper's study)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from shakerdeck.api._state import api_call
from shakerdeck.api.spec import PathLike, Spec, spec_and_path
from shakerdeck.api.sweeps import Values, params_of, point_limit
from shakerdeck.campaigns.plan import MAX_POINTS
from shakerdeck.errors import UserError
from shakerdeck.reproduction.orchestrate import Outcome as ReproductionOutcome
from shakerdeck.studies.runner import StudyOutcome


@api_call
def study(
    spec: Spec | PathLike,
    vary: Mapping[str, Values],
    folder: PathLike,
    *,
    at: Mapping[str, Values] | None = None,
    engine: str = "lammps",
    phases: int | None = None,
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    progress: bool = True,
    max_points: int | None = MAX_POINTS,
) -> StudyOutcome:
    """One knob at a time: run, analyse and tabulate what each knob does to the flow.

    Parameters
    ----------
    spec : Spec or str or path
        The baseline, or its TOML file (a spec that no file holds is kept in the folder as ``FOLDER/spec.toml``).
    vary : mapping
        ``{key: values}``: each key is varied alone, each of its values that differs from the spec giving a
        point. A key is a spec field (leaf name or ``section.field``), ``engine`` (``reference``: the Gear
        integrator on the same run folder), ``model`` or ``seed``; values as for :func:`sweep` (cgs).
    folder : str or path
        The study folder (new, empty, or this very study: a rerun resumes it).
    at : mapping, optional
        Run the baseline and every knob at each of these values (e.g. ``{"gamma_n": [1e4, 1e2]}``).
    engine : {"lammps", "reference"}
        Engine of the baseline and the knobs.
    phases : int, optional
        Also the phase-resolved analysis in ``phases`` bins (adds the wall bands' transport to the table).
    scheduler, np, max_parallel, partition, time_limit, account, resubmit_failed, progress
        How the points run, as for :meth:`Sweep.submit`.
    max_points : int or None
        Refuse more points than this before planning any (default 2000; None: no limit).

    Returns
    -------
    StudyOutcome
        ``root``, ``results`` (one per point: pattern, wall-band u_y in cm/s...), ``paths`` (``csv``, ``md``,
        ``png``), ``waiting`` (points still queued), ``failed``, ``notes``.

    Raises
    ------
    UserError
        A bad key, value, ``at``, ``phases`` or scheduler option (before anything is written).
    """
    from shakerdeck.studies.knobs import knobs_of
    from shakerdeck.studies.runner import run_study

    vary_values, at_values = params_of(vary, "--vary"), params_of(at or {}, "--at")
    base, spec_path = spec_and_path(spec)
    return run_study(
        base,
        knobs_of(vary_values, "--vary"),
        knobs_of(at_values, "--at"),
        outdir=folder,
        spec_path=spec_path,
        engine=engine,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        resubmit_failed=resubmit_failed,
        phases=phases,
        progress=progress,
        max_points=point_limit(max_points),
    )


def reproduction_mode(folder: PathLike | None, mode: str | None) -> str:
    """The mode of a reproduction: ``mode`` if given, else the folder's own, else ``quick``."""
    from shakerdeck.reproduction.modes import MODES, QUICK
    from shakerdeck.reproduction.record import read_record

    if mode is not None:
        if mode not in MODES:
            raise UserError(f"mode must be one of {', '.join(MODES)} (got {mode!r})")
        return mode
    if folder is not None:
        record = read_record(Path(folder).resolve())
        if record is not None:
            return str(record["mode"])
    return QUICK.name


@api_call
def reproduce(
    folder: PathLike | None = None,
    *,
    mode: str | None = None,
    spec: Spec | PathLike | None = None,
    seeds: int | None = None,
    report_only: bool = False,
    maps: Sequence[PathLike] = (),
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    progress: bool = True,
) -> ReproductionOutcome:
    """The paper's study end to end: three sweeps, restitution, their analyses and a report checking each claim.

    Parameters
    ----------
    folder : str or path, optional
        The reproduction folder (default ``reproduction-quick/`` or ``reproduction/``). A rerun reuses finished
        points and completes the rest.
    mode : {"quick", "full"}, optional
        ``quick``: 5 γ_n values, 2 seeds, short runs (minutes on 2 cores); ``full``: the paper's study. Default:
        the folder's own mode, else ``quick``.
    spec : Spec or str or path, optional
        The spec (default ``examples/paper.toml``, or the folder's own). A spec that no file holds is kept in
        the folder as ``FOLDER/source.toml``.
    seeds : int, optional
        Seeds per repeated point (default: the mode's, or the folder's own).
    report_only : bool
        Submit nothing: analyse the finished points and write the report.
    maps : sequence of str or path
        Regime map folders (``shakerdeck map``) for the report's map claims; recorded in the folder, so later
        reports use them too (maps in ``FOLDER/maps/`` are found by themselves).
    scheduler, np, max_parallel, partition, time_limit, account, resubmit_failed, progress
        How the points run, as for :meth:`Sweep.submit` (``time_limit`` per job).

    Returns
    -------
    ReproductionOutcome
        ``outdir``, ``sweeps``, ``report`` (paths of ``md``, ``html``, ``verdicts``; None until written),
        ``jobs``, ``report_job``, ``notes``, ``failed``.
    """
    from shakerdeck.reproduction.modes import MODES
    from shakerdeck.reproduction.orchestrate import Options
    from shakerdeck.reproduction.orchestrate import reproduce as run_reproduction

    chosen = MODES[reproduction_mode(folder, mode)]
    opts = Options(
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        resubmit_failed=resubmit_failed,
        progress=progress,
    )
    root = Path(folder) if folder is not None else None
    base, spec_path = spec_and_path(spec) if spec is not None else (None, None)
    return run_reproduction(
        root,
        chosen,
        spec=base,
        spec_path=spec_path,
        seeds=seeds,
        opts=opts,
        report_only=report_only,
        maps=[Path(m) for m in maps],
    )
