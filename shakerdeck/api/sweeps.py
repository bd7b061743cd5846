"""Sweeps from Python: :func:`sweep` writes one, :func:`open_sweep` opens one, and :class:`Sweep` submits,
follows and analyses its points."""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, cast

from shakerdeck.api import _html
from shakerdeck.api._state import api_call
from shakerdeck.api.results import SweepAnalysis, analyze
from shakerdeck.api.runs import RunFolder
from shakerdeck.api.spec import PathLike, Spec, spec_and_path
from shakerdeck.campaigns.batch import PointStatus, Submission
from shakerdeck.campaigns.plan import MAX_POINTS, Point, Value, count_values, parse_values
from shakerdeck.errors import UserError

Values = str | Iterable[Any]
"""A parameter's values: the values themselves (``[2000.0, 1e4]``), or a text read as the command line reads
one (``"log:50:10000:30"``, ``"2,4,6"``, ``"1..5"``, ``"lin:1:4:4"``)."""


def values_of(name: str, values: Values, where: str = "--param") -> list[Value]:
    """The values of parameter ``name``: a text read once by :func:`shakerdeck.campaigns.plan.parse_values` (its
    messages name ``where NAME=TEXT``), a single number or word, or the values themselves (a list)."""
    if isinstance(values, str):
        try:
            return parse_values(values, f"{name}={values}")
        except UserError as exc:
            raise UserError(str(exc).replace("--param ", f"{where} ", 1), exc.exit_code) from None
    if isinstance(values, bool | int | float) or getattr(values, "shape", None) == ():  # one value (numpy's too)
        return [cast(Value, values)]  # a number, or a numpy scalar standing for one
    try:
        return list(values)
    except TypeError:
        raise UserError(f"{name}: give its values as a text (e.g. 'log:50:10000:30') or a list") from None


def params_of(params: Mapping[str, Values], where: str = "--param") -> dict[str, list[Value]]:
    """``{name: values}`` with each parameter's values as :func:`values_of` reads them (a :class:`UserError` if
    ``params`` is not a mapping)."""
    if not isinstance(params, Mapping):
        raise UserError(f"parameters must be a mapping {{name: values}} (got {type(params).__name__})")
    return {str(k): values_of(str(k), v, where) for k, v in params.items()}


def point_limit(max_points: int | None) -> int | None:
    """``max_points`` checked: a whole number of at least 1, or None (no limit)."""
    if max_points is None:
        return None
    if isinstance(max_points, bool) or not isinstance(max_points, int) or max_points < 1:
        raise UserError(f"max_points= must be a whole number of at least 1, or None (got {max_points!r})")
    return max_points


class Sweep(os.PathLike[str]):
    """A sweep folder written by :func:`sweep` (``sweep.json``, ``sweep.csv``, one run folder per point).

    Parameters
    ----------
    path : str or path
        The sweep folder.

    Raises
    ------
    UserError
        ``path`` is not a sweep folder (no ``sweep.json``) or its ``sweep.json`` is damaged.
    """

    @api_call
    def __init__(self, path: PathLike) -> None:
        from shakerdeck.campaigns.plan import load_sweep

        self._sweep = load_sweep(path)
        self.path: Path = self._sweep.path

    def __fspath__(self) -> str:
        return str(self.path)

    def __str__(self) -> str:
        return str(self.path)

    def __repr__(self) -> str:
        return f"Sweep({str(self.path)!r}, {len(self.points)} points)"

    def _repr_html_(self) -> str:
        """The sweep as a short HTML table (Jupyter): path, the swept parameters, the points' states."""
        rows: list[tuple[str, Any]] = [("path", self.path), ("points", len(self.points))]
        rows += [(f"param {name}", values) for name, values in self.params.items()]
        try:
            rows.append(("states", self.summary))
        except (UserError, OSError):
            rows.append(("states", "unreadable"))
        return _html.table(f"Sweep {self.path.name}", rows)

    @property
    def params(self) -> dict[str, list[Any]]:
        """The swept parameters and their values (cgs), in order."""
        return self._sweep.params

    @property
    def points(self) -> list[Point]:
        """The points, each with ``index``, ``id`` (its folder's name), ``params`` and ``label()``."""
        return self._sweep.points

    @property
    def runs(self) -> list[RunFolder]:
        """The points' run folders, in point order."""
        return [RunFolder(self._sweep.rundir(p)) for p in self.points]

    @property
    def status(self) -> list[PointStatus]:
        """Each point's state (pending, running, done, failed, cancelled) with reason and job, read afresh."""
        from shakerdeck.campaigns.batch import sweep_status

        return sweep_status(self._sweep)

    @property
    def summary(self) -> str:
        """How many points are in each state, in one line."""
        from shakerdeck.campaigns.batch import summary_line

        return summary_line(self.status)

    @api_call
    def submit(
        self,
        *,
        scheduler: str = "local",
        np: int = 1,
        max_parallel: int | None = None,
        partition: str | None = None,
        time_limit: str | None = None,
        account: str | None = None,
        dry_run: bool = False,
        then_analyze: bool = False,
        resubmit_failed: bool = False,
        progress: bool = True,
    ) -> Submission:
        """Run every point that is not done and not already queued or running.

        Parameters
        ----------
        scheduler : {"local", "slurm", "pbs"}
            ``local``: this call runs the points in parallel processes to their end; ``slurm`` / ``pbs``:
            they are submitted as a job array and this call returns.
        np : int
            MPI ranks per point.
        max_parallel : int, optional
            Points at a time (local: default cores / np) or the array throttle (SLURM).
        partition, time_limit, account : str, optional
            The job array's partition (queue), time limit per point (minutes, HH:MM:SS or D-HH:MM:SS) and
            account.
        dry_run : bool
            Write the job scripts only; ``commands`` says what would be run.
        then_analyze : bool
            Also submit the sweep's analysis to run after the array succeeds.
        resubmit_failed : bool
            Also rerun failed points (they are skipped otherwise, with a note).
        progress : bool
            One progress bar for the local points.

        Returns
        -------
        Submission
            The points submitted, the job ids, ``notes``; locally ``ran`` and ``failed`` (points that did not
            end done, also a warning).

        Raises
        ------
        UserError
            An unknown scheduler or a bad option (before anything is submitted).
        """
        from shakerdeck.campaigns.batch import submit

        sub = submit(
            self._sweep,
            scheduler=scheduler,
            np=np,
            max_parallel=max_parallel,
            partition=partition,
            time_limit=time_limit,
            account=account,
            dry_run=dry_run,
            then_analyze=then_analyze,
            resubmit_failed=resubmit_failed,
            progress=progress,
        )
        if sub.ran and sub.failed:
            warnings.warn(f"{self.path}: {sub.failed} point(s) did not finish: {self.summary}", stacklevel=2)
        return sub

    @api_call
    def analyze(self, *, outdir: PathLike | None = None, reader: str = "fast", progress: bool = True) -> SweepAnalysis:
        """Analyse every finished point (reusing up-to-date analyses) and write ``sweep.csv``,
        ``transitions.json`` and ``fig3.png`` into ``outdir`` (default ``SWEEPDIR/analysis``).

        Points without a complete dump are left out, with a warning each.
        """
        return cast(SweepAnalysis, analyze(self.path, outdir=outdir, reader=reader, progress=progress))

    @property
    def analysis(self) -> SweepAnalysis:
        """The sweep analysis already in ``SWEEPDIR/analysis`` (a :class:`UserError` if there is none)."""
        return SweepAnalysis(self.path / "analysis")


@api_call
def sweep(
    spec: Spec | PathLike,
    params: Mapping[str, Values],
    folder: PathLike,
    *,
    seed: int | None = None,
    engine: str = "lammps",
    model: str = "exact",
    progress: bool = True,
    max_points: int | None = MAX_POINTS,
) -> Sweep:
    """Write a sweep: one generated run folder per point of the cartesian product of ``params``.

    Parameters
    ----------
    spec : Spec or str or path
        The base spec, or its TOML file. A spec that is not its file's (overridden, or built in code) is
        kept in the folder as ``FOLDER/spec.toml``.
    params : mapping
        ``{name: values}``; a name is a spec field (leaf name or dotted path) or ``seed``, ``engine``,
        ``model``; values as in :data:`Values` (cgs). The first parameter varies slowest.
    folder : str or path
        The sweep folder (new, empty, or this very sweep: then only missing points are generated).
    seed : int, optional
        Seed of every point (default: the spec's).
    engine, model : str
        As for :func:`generate`.
    progress : bool
        Show a progress bar.
    max_points : int or None
        Refuse more points than this before writing any (default 2000; None: no limit).

    Returns
    -------
    Sweep

    Raises
    ------
    UserError
        A bad parameter or point (every point is checked before anything is written), or a folder that holds
        something else.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import shakerdeck as sd
    >>> folder = pathlib.Path(tempfile.mkdtemp()) / "sweep"
    >>> sweep = sd.sweep(sd.examples_dir() / "tiny.toml", {"gamma_n": [1e3, 1e4]}, folder, progress=False)
    >>> [p.label() for p in sweep.points]
    ['gamma_n=1000', 'gamma_n=10000']
    >>> sweep.summary
    '2 points: 0 done, 0 running, 2 pending, 0 failed, 0 cancelled'
    """
    from shakerdeck.campaigns.campaign import create_sweep
    from shakerdeck.campaigns.plan import check_point_count

    limit = point_limit(max_points)
    if isinstance(params, Mapping):  # the points counted from the texts before any value is built
        check_point_count(math.prod(count_values(v) if isinstance(v, str) else 1 for v in params.values()), limit)
    typed = params_of(params)
    base, spec_path = spec_and_path(spec)
    made = create_sweep(
        base,
        typed,
        folder,
        spec_path=spec_path,
        seed=seed,
        engine=engine,
        model=model,
        progress=progress,
        max_points=limit,
    )
    return Sweep(made.path)


@api_call
def open_sweep(folder: PathLike) -> Sweep:
    """The sweep folder ``folder`` (made by :func:`sweep` or ``shakerdeck sweep``); same as ``Sweep``."""
    return Sweep(folder)
