"""Run folders from Python: :func:`generate` one, :func:`open_run` an existing one, and :class:`RunFolder` to run,
inspect and analyse it."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shakerdeck.api import _html, grains
from shakerdeck.api._lazy import LazyModule
from shakerdeck.api._state import api_call
from shakerdeck.api.results import Analysis, analyze_run
from shakerdeck.api.spec import PathLike, Spec, as_spec
from shakerdeck.deckcheck.finding import Finding
from shakerdeck.errors import UserError
from shakerdeck.run.outcome import RunOutcome
from shakerdeck.rundir.manifest import MANIFEST_FILE, DriveBlock, Manifest

if TYPE_CHECKING:
    import matplotlib.axes
    import MDAnalysis
    import pandas as pd
else:  # imported on first use; the annotations still resolve (typing.get_type_hints)
    MDAnalysis, pd, matplotlib = LazyModule("MDAnalysis"), LazyModule("pandas"), LazyModule("matplotlib")


class RunError(UserError):
    """A run that ended ``failed`` or ``cancelled`` (one line: the engine's own message, or how it stopped).

    ``outcome`` is the :class:`RunOutcome`; ``exit_code`` is the CLI's (1 failed, 130 cancelled).
    """

    def __init__(self, message: str, outcome: RunOutcome) -> None:
        super().__init__(message, exit_code=outcome.exit_code)
        self.outcome = outcome


@dataclass(frozen=True)
class RunStatus:
    """A run folder's state as ``shakerdeck status RUNDIR`` shows it.

    Attributes
    ----------
    rundir : Path
        The run folder.
    state : str
        ``generated``, ``running``, ``done``, ``failed``, ``cancelled``, or ``stale`` (``running`` in
        ``status.json`` but its process is gone: killed, or its node crashed).
    cycles_done : int
        Drive cycles finished (settling excluded).
    engine : str or None
        The engine that ran it (``lammps``, ``liggghts``, ``reference``), None before any run.
    reason : str or None
        Why it failed or stopped, or a remark on a done run.
    escaped_grains : int or None
        Grains that left the container (target 0); None before the run has counted them.
    note : str or None
        How a ``stale`` (or unverifiable ``running``) state was told.
    hint : str or None
        What to do next (a ``shakerdeck`` command line), None when nothing is to be done.
    raw : dict
        The whole ``status.json``.
    """

    rundir: Path
    state: str
    cycles_done: int
    engine: str | None
    reason: str | None
    escaped_grains: int | None
    note: str | None = None
    hint: str | None = None
    raw: dict[str, Any] = field(default_factory=dict, repr=False)

    def _repr_html_(self) -> str:
        """The state as a short HTML table (Jupyter)."""
        return _html.dataclass_html(self)


class RunFolder(os.PathLike[str]):
    """A run folder written by :func:`generate` (deck, data file, ``manifest.json``; later dumps, status, analysis).

    Parameters
    ----------
    path : str or path
        The folder. A folder with a deck but no manifest can be run too (as ``shakerdeck run`` does); what
        needs the manifest (:attr:`manifest`, :attr:`spec`, :meth:`analyze`) says so.

    Raises
    ------
    UserError
        The folder does not exist, or is a file.

    Notes
    -----
    A ``RunFolder`` is a path (``os.fspath(run)``), so it can be given wherever a run folder's path is expected.
    """

    @api_call
    def __init__(self, path: PathLike) -> None:
        from shakerdeck.run.engine import require_folder

        self.path = Path(path).resolve()
        require_folder(self.path)

    def __fspath__(self) -> str:
        return str(self.path)

    def __str__(self) -> str:
        return str(self.path)

    def __repr__(self) -> str:
        try:
            state = f", state={self.status.state!r}"
        except (UserError, OSError):
            state = ""
        return f"RunFolder({str(self.path)!r}{state})"

    def _repr_html_(self) -> str:
        """The run folder as a short HTML table (Jupyter): path, state, cycles, engine, drive, its analysis."""
        rows: list[tuple[str, Any]] = [("path", self.path)]
        try:
            st = self.status
            rows += [("state", st.state), ("cycles done", st.cycles_done), ("engine", st.engine or "not run yet")]
            rows += [
                (name, value)
                for name, value in (("reason", st.reason), ("escaped grains", st.escaped_grains))
                if value is not None
            ]
        except (UserError, OSError):
            rows.append(("state", "unreadable"))
        try:
            m = self._manifest()
            drive = m.drive or DriveBlock()
            rows += [
                ("grains", m.container.n_grains if m.container else None),
                ("width (cm)", m.width),
                ("γ_n (dyn·s/cm²)", m.gamma_n),
                ("amplitude (cm)", drive.amplitude),
                ("frequency (Hz)", drive.frequency),
            ]
        except (UserError, OSError, AttributeError):
            rows.append(("manifest", "none"))
        try:
            pat = self.analysis.pattern
            both = ((pat.get("wall_band_uy") or {}).get("both") or {}).get("mean")
            uy = "" if not isinstance(both, int | float) else f", wall-band u_y {both:+.3g} cm/s"
            rows.append(("analysis", f"pattern {pat.get('pattern')}{uy}"))
        except (UserError, OSError, ValueError, AttributeError):
            rows.append(("analysis", "none or stale: run.analyze()"))
        return _html.table(f"RunFolder {self.path.name}", [(k, v) for k, v in rows if v is not None])

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RunFolder) and other.path == self.path

    def __hash__(self) -> int:
        return hash(self.path)

    @property
    def manifest(self) -> Manifest:
        """The run's ``manifest.json`` as a typed :class:`~shakerdeck.rundir.manifest.Manifest` (resolved spec,
        derived quantities in cgs, versions, hashes; one accessor per fact, e.g. ``.gamma_n``, ``.timestep``,
        ``.phases``), also a read-only mapping of the file's keys (``run.manifest["derived"]``)."""
        return self._manifest()

    def _manifest(self) -> Manifest:
        return Manifest.read(self.path, missing="give a run folder made by generate (shakerdeck generate)")

    @property
    def spec(self) -> Spec:
        """The resolved spec the run folder was generated from (as its manifest records it)."""
        manifest = self._manifest()
        if manifest.spec is None:
            raise UserError(f"{self.path / MANIFEST_FILE} holds no spec; regenerate the run folder")
        return manifest.recorded_spec()

    @property
    def status(self) -> RunStatus:
        """The run's state, cycles done, engine, reason and escaped grains (read afresh on every access)."""
        from shakerdeck.rundir.liveness import run_state

        rs = run_state(self.path)
        s = rs.status
        escaped = s.get("escaped_grains")
        return RunStatus(
            rs.rundir,
            rs.state,
            int(s.get("cycles_done") or 0),
            s.get("engine"),
            s.get("reason"),
            None if escaped is None else int(escaped),
            rs.note,
            rs.hint,
            dict(s),
        )

    @api_call
    def run(
        self,
        *,
        np: int = 1,
        engine: str | None = None,
        resume: bool = False,
        force: bool = False,
        progress: bool = True,
        check: bool = True,
    ) -> RunOutcome:
        """Run the folder to its end (LAMMPS in-process or with MPI, LIGGGHTS, or the reference integrator).

        Parameters
        ----------
        np : int
            MPI ranks: 1 runs LAMMPS in-process, more run ``mpiexec -n np lmp``.
        engine : {"lammps", "liggghts", "reference"}, optional
            Default: the manifest's engine. ``reference`` is the in-house Gear integrator on the same folder.
        resume : bool
            Continue from the last restart file after an interruption (``kill -9`` included).
        force : bool
            Start over, even if the run is done or was interrupted.
        progress : bool
            Show a progress bar (cycles, simulated seconds per wall second, ETA) on stderr.
        check : bool
            Raise :class:`RunError` if the run fails or is cancelled (Ctrl-C, SIGTERM); False returns the
            outcome instead.

        Returns
        -------
        RunOutcome
            ``state`` (``done``, or ``failed`` / ``cancelled`` without ``check``), ``reason``, ``steps_done``,
            ``escaped_grains``, ``wall_seconds`` (s). Grains that left the container are also a warning.

        Raises
        ------
        UserError
            Bad arguments, or a state that forbids the request (a done run without ``force``, an interrupted
            one without ``resume`` or ``force``).
        RunError
            With ``check``: the run failed (the engine's own message) or was cancelled.
        """
        from shakerdeck.run.engine import run_rundir

        out = run_rundir(self.path, np=np, resume=resume, engine=engine, force=force, progress=progress)
        if out.state == "done" and out.escaped_grains:
            warnings.warn(f"{self.path}: {out.escaped_grains} grains left the container", stacklevel=2)
        note = f"; {out.status_note}" if out.status_note else ""  # status.json could not be written
        if check and out.state == "failed":
            raise RunError(f"{self.path}: run failed: {out.reason}{note}", out)
        if check and out.state == "cancelled":
            raise RunError(f"{self.path}: cancelled ({out.reason}); continue with run(resume=True){note}", out)
        return out

    @api_call
    def analyze(
        self,
        *,
        phases: int | None = None,
        averaging: str = "period",
        outdir: PathLike | None = None,
        reader: str = "fast",
        progress: bool = True,
    ) -> Analysis:
        """Cycle-averaged velocity field, rolls and pictures of the run's dumps (``RUNDIR/analysis``).

        Parameters
        ----------
        phases : int, optional
            Also the phase-resolved fields at the walls in ``phases`` bins of the drive phase; it must divide
            ``[run] snapshots_per_cycle``.
        averaging : {"period", "half-period"}
            Displacements over one drive period (default) or between frames half a period apart (the paper's).
        outdir : str or path, optional
            Where the outputs go (default ``RUNDIR/analysis``).
        reader : {"fast", "mdanalysis"}
            A text dump: MDAnalysis's ``LAMMPSDUMP`` reader with numpy-parsed atom lines (default), or its stock
            parser. A binary dump (``[run] dump_format = "binary"``, the default) is read by shakerdeck's own
            reader either way (``shakerdeck.analysis.dumpbin``; MDAnalysis has none).
        progress : bool
            Show a progress bar.

        Returns
        -------
        Analysis
            ``fields`` (xarray Dataset, cm/s), ``pattern`` (dict), the figures' paths.

        Raises
        ------
        UserError
            No dump yet, bad ``phases`` or ``averaging``, a corrupt dump. A run not yet done is analysed as
            far as it got, with a warning.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> import shakerdeck as sd
        >>> run = sd.generate(sd.examples_dir() / "tiny.toml", pathlib.Path(tempfile.mkdtemp()) / "run")
        >>> run.run(progress=False).state                            # LAMMPS in-process: about a second
        'done'
        >>> result = run.analyze(progress=False)
        >>> sorted(result.figures), result.fields["uy"].dims, result.fields["uy"].attrs.get("units")
        (['fig2', 'sections'], ('y', 'x'), 'cm/s')
        >>> run.analysis.folder == result.folder                     # served again while the run is unchanged
        True
        """
        return analyze_run(
            self.path, outdir=outdir, phases=phases, averaging=averaging, reader=reader, progress=progress
        )

    @property
    def analysis(self) -> Analysis:
        """The analysis already written into ``RUNDIR/analysis``, if it is one of the run as it is now.

        Raises
        ------
        UserError
            There is none, or it is stale: made from another run (re-run since, with ``force=True`` or another
            engine), from dumps or a manifest that changed since, or by a shakerdeck that did not record what it
            was made from. :meth:`analyze` redoes it.
        """
        from shakerdeck.analysis.provenance import read_record, stale_reason

        folder = self.path / "analysis"
        reason = stale_reason(self.path, folder)
        if reason is not None:
            options = (read_record(folder) or {}).get("options") or {}
            args = ", ".join(
                f"{k}={options[k]!r}" for k in ("phases", "averaging") if options.get(k) not in (None, "period")
            )
            raise UserError(f"{reason}: not served; redo it with run.analyze({args})")
        return Analysis(folder)

    @api_call
    def universe(self, *, dump: str = "analysis", reader: str = "fast") -> MDAnalysis.Universe:
        """The run's dump as an MDAnalysis ``Universe``, with ``grains`` and ``walls`` AtomGroups.

        Parameters
        ----------
        dump : {"analysis", "movie"}
            ``analysis``: the dump the analysis reads (grains only, ``[run] snapshots_per_cycle`` frames per
            cycle of the averaged phase), so ``walls`` is empty; ``movie``: the movie dump, all atoms, wall
            particles included (only with ``[run] movie_every`` > 0).
        reader : {"fast", "mdanalysis"}
            A text dump: MDAnalysis's ``LAMMPSDUMP`` reader with numpy-parsed atom lines (default), or its stock
            parser. A binary dump (``[run] dump_format = "binary"``, the default) is read by shakerdeck's own
            reader either way (``shakerdeck.analysis.dumpbin``; MDAnalysis has none).

        Returns
        -------
        MDAnalysis.Universe
            Atoms sorted by id, positions in the dump's own coordinates (cm; MDAnalysis's shift to the box origin
            is undone, so the container's inner faces are where the manifest says), the dump's other columns
            (``radius``, ``mass``, ``omegaz``, ...) in ``ts.data``. ``ts.time`` is step × timestep (s);
            ``ts.data`` also holds ``step``, ``drive_time`` (s since the drive started), ``drive_phase``
            (fraction of the period), ``wall_x`` (cm) and ``phase`` (``settle``, ``transient``, ``average``), as
            :meth:`frame_times` lists them for all frames. ``u.grains`` and ``u.walls`` are the atoms of the
            manifest's grain and wall types.

        Raises
        ------
        UserError
            No manifest, no such dump yet, an incomplete last frame (the run is still writing), a corrupt dump.

        Examples
        --------
        >>> u = run.universe()                                      # doctest: +SKIP
        >>> for ts in u.trajectory:                                 # doctest: +SKIP
        ...     print(ts.time, ts.data["drive_phase"], u.grains.positions[:, 1].mean())
        """
        return grains.open_universe(self.path, dump=dump, reader=reader)

    @api_call
    def frame_times(self, *, dump: str = "analysis") -> pd.DataFrame:
        """One row per frame of the run's dump (see :meth:`universe`): ``step``, ``time`` (step × timestep, s),
        ``drive_time`` (s since the drive started), ``drive_phase`` (fraction of the period, [0, 1)), ``wall_x``
        (the container's displacement, cm), ``phase`` (``settle``, ``transient``, ``average``)."""
        return grains.frame_times(self.path, dump=dump)

    @property
    def thermo(self) -> pd.DataFrame:
        """The thermo output of the run's log (``log.lammps``, or ``log.liggghts``) as a DataFrame.

        Every run section of the log in one table, one row per step (a section's first row repeats its previous
        one's last; after a resume the rows done again replace the old ones), with the columns LAMMPS prints
        (``Step``, ``Time`` in s, ``c_ke_grains`` in erg, ``v_wall_x`` in cm, ...) and ``phase`` (``settle``,
        ``transient``, ``average``, from the steps the manifest records for the deck's phase markers).

        Raises
        ------
        UserError
            No log yet, or one without thermo output; a run by the reference engine (it writes no log).
        """
        return grains.read_thermo(self.path)

    @api_call
    def plot_thermo(
        self, column: str = "c_ke_grains", *, ax: matplotlib.axes.Axes | None = None
    ) -> matplotlib.axes.Axes:
        """Draw a column of :attr:`thermo` (default the grains' kinetic energy, erg) against time (s), the averaged
        cycles shaded; onto ``ax`` if given, else a new figure. Returns the axes."""
        from shakerdeck.api import plots

        return plots.thermo(self.thermo, column, ax)

    @api_call
    def lint(
        self,
        *,
        engine_check: bool = False,
        select: Iterable[str] | None = None,
        ignore: Iterable[str] | None = None,
        variables: Mapping[str, str] | None = None,
    ) -> list[Finding]:
        """Every lint finding of the run's deck, checked with its manifest (see :func:`shakerdeck.deckcheck`)."""
        from shakerdeck.api.checks import lint

        return lint(self.path, engine_check=engine_check, select=select, ignore=ignore, variables=variables)


@api_call
def generate(
    spec: Spec | PathLike,
    rundir: PathLike,
    *,
    seed: int | None = None,
    engine: str = "lammps",
    model: str = "exact",
    force: bool = False,
) -> RunFolder:
    """Write a complete run folder for ``spec``: deck, initial data file, ``manifest.json``.

    Parameters
    ----------
    spec : Spec or str or path
        The spec, or the path of a TOML spec file.
    rundir : str or path
        The folder to create; it must not exist unless ``force``. It is written atomically: if it exists, it
        is complete.
    seed : int, optional
        Seed of the initial configuration (default: the spec's ``[run] seed``).
    engine : {"lammps", "liggghts"}
        Deck for LAMMPS 2025 or LIGGGHTS 3.8.
    model : {"exact", "stock"}
        ``exact``: the plugin's ``gran/hertz/viscoelastic`` (eqs. 1-4); ``stock``: the ``pair granular``
        approximation (LIGGGHTS decks are always stock).
    force : bool
        Replace ``rundir`` if it exists.

    Returns
    -------
    RunFolder
        The new run folder.

    Raises
    ------
    UserError
        A bad spec or option, or an existing ``rundir`` without ``force`` (nothing is written).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import shakerdeck as sd
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> run = sd.generate(sd.examples_dir() / "tiny.toml", tmp / "run")
    >>> run.status.state, run.manifest.container.n_grains
    ('generated', 50)
    >>> sd.generate(sd.examples_dir() / "tiny.toml", tmp / "run")
    Traceback (most recent call last):
    ...
    shakerdeck.errors.UserError: run directory ... exists; choose another rundir or pass force=True to replace it
    """
    from shakerdeck.deck.render import generate as render_run_folder

    return RunFolder(render_run_folder(as_spec(spec), rundir, seed=seed, engine=engine, model=model, force=force))


@api_call
def open_run(rundir: PathLike) -> RunFolder:
    """The run folder ``rundir`` (made by :func:`generate` or ``shakerdeck generate``); same as ``RunFolder``."""
    return RunFolder(rundir)
