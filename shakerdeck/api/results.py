"""Analyses from Python: :func:`analyze` (a run folder, a sweep, several run folders or foreign dump files) and
what it returns, :class:`Analysis` (one run) or :class:`SweepAnalysis` (a sweep)."""

from __future__ import annotations

import functools
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from shakerdeck.api import _html
from shakerdeck.api._lazy import LazyModule
from shakerdeck.api._state import api_call
from shakerdeck.api.spec import PathLike
from shakerdeck.errors import UserError

if TYPE_CHECKING:
    import matplotlib.axes
    import pandas as pd
    import xarray as xr
else:  # imported on first use; the annotations still resolve (typing.get_type_hints)
    matplotlib, pd, xr = LazyModule("matplotlib"), LazyModule("pandas"), LazyModule("xarray")

FIGURES = ("fig2", "sections", "phases")
DUMP_DRIVE = frozenset(
    {"frequency", "amplitude", "width", "timestep", "grain_types", "shake_start_step", "x_origin", "y_origin", "cell"}
)


class Analysis:
    """The analysis of one run: the files of ``RUNDIR/analysis`` (or another output folder).

    Parameters
    ----------
    folder : str or path
        The output folder; it must hold a complete analysis (``pattern.json``, written last).

    Raises
    ------
    UserError
        No complete analysis in ``folder``.
    """

    def __init__(self, folder: PathLike) -> None:
        self.folder = Path(folder).resolve()
        if not (self.folder / "pattern.json").is_file():
            raise UserError(f"{self.folder} holds no complete analysis (no pattern.json): analyse the run first")
        self._written: dict[str, Any] = {}  # what the call that wrote the folder returned (datasets in memory)

    @classmethod
    def _of_call(cls, folder: Path, written: dict[str, Any]) -> Analysis:
        analysis = cls(folder)
        analysis._written = written
        return analysis

    def __repr__(self) -> str:
        try:
            pat = self.pattern
            both = ((pat.get("wall_band_uy") or {}).get("both") or {}).get("mean")
            uy = "" if both is None else f", wall_band_uy={float(both):+.3g}"
            text = f", pattern={pat.get('pattern')!r}{uy}"
        except (OSError, ValueError, AttributeError, TypeError):
            text = ""
        return f"Analysis({str(self.folder)!r}{text})"

    def _repr_html_(self) -> str:
        """The analysis as a short HTML table (Jupyter): pattern, rolls, wall flow, wall-band u_y, surface, figures."""
        rows: list[tuple[str, Any]] = [("folder", self.folder)]
        try:
            pat = self.pattern
        except (OSError, ValueError):
            return _html.table("Analysis", [*rows, ("pattern.json", "unreadable")])
        both = (pat.get("wall_band_uy") or {}).get("both") or {}
        band = None
        if isinstance(both.get("mean"), int | float):
            sem = both.get("sem")
            band = f"{both['mean']:+.3g}" + (f" ± {sem:.2g}" if isinstance(sem, int | float) else "")
        rows += [
            ("pattern", pat.get("pattern")),
            ("bulk rolls", pat.get("n_bulk_rolls")),
            ("surface rolls", pat.get("n_surface_rolls")),
            ("wall flow", pat.get("wall_flow")),
            ("wall-band u_y (cm/s)", band),
            ("surface height (cm)", pat.get("surface_height")),
            ("figures", list(self.figures)),
        ]
        return _html.table("Analysis", [(k, v) for k, v in rows if v is not None])

    @property
    def made_from(self) -> dict[str, Any] | None:
        """What the analysis was made from (``pattern.json``'s ``made_from``: the run's state and engine, the
        manifest's sha256, each dump's size and mtime, the options, the files written); None for foreign dumps'
        analyses made without a run folder, and for analyses by an older shakerdeck."""
        record = self.pattern.get("made_from")
        return cast(dict[str, Any], record) if isinstance(record, dict) else None

    def _on_disk(self, name: str) -> bool:
        """Whether ``name`` is a file of this analysis (on disk, and among the files it wrote where recorded)."""
        if not (self.folder / name).is_file():
            return False
        outputs = (self.made_from or {}).get("outputs")
        return outputs is None or name in outputs

    @functools.cached_property
    def fields(self) -> xr.Dataset:
        """The cycle-averaged velocity on cells of about one mean diameter (``fields.nc``).

        Dims ``(y, x)`` (cell centres, cm, container frame); ``ux``, ``uy`` (cm/s) with their standard errors
        ``ux_sem``, ``uy_sem``, ``count`` (samples per cell), ``packing`` (area fraction); ``attrs`` hold the
        drive, cell size, averaging, counts and provenance.
        """
        if "dataset" in self._written:
            return self._written["dataset"]
        return _load_netcdf(self.folder / "fields.nc")

    @functools.cached_property
    def pattern(self) -> dict[str, Any]:
        """The flow's pattern (``pattern.json``) with rolls, ``n_bulk_rolls``, ``n_surface_rolls``, ``wall_flow``,
        ``wall_band_uy`` (the wall bands' mean u_y in cm/s with its blocked standard error), ``surface_height``
        (cm), ``pattern`` (bulk, coexisting, surface or none) and ``source``."""
        if "result" in self._written:
            return cast(dict[str, Any], self._written["result"])
        return cast(dict[str, Any], json.loads((self.folder / "pattern.json").read_text()))

    def to_dataframe(self) -> pd.DataFrame:
        """The pattern (``pattern.json``) as one row: its scalars with nested keys joined by ``_``
        (``wall_band_uy_both_mean``, ``wall_band_uy_both_sem`` in cm/s, ``n_bulk_rolls``, ``surface_height`` in cm,
        ``wall_flow_observable_paper_averaging_both_mean``, …); lists left out. Index: the run folder."""
        from shakerdeck.api._frames import pattern_frame

        return pattern_frame(self.pattern, str(self.folder.parent))

    @property
    def wall_bands(self) -> pd.DataFrame:
        """The wall bands' mean u_y (cm/s) as a table: one row per band (``left``, ``right``, ``both``), columns
        ``mean``, ``sem`` (its blocked standard error), ``n_rows``, ``n_samples``, ``sem_independent``,
        ``n_blocks``, ``block_cycles``, ``sem_method`` (from ``pattern["wall_band_uy"]``)."""
        import pandas as pd

        bands = self.pattern.get("wall_band_uy") or {}
        rows = {
            side: {k: v for k, v in (band or {}).items() if not isinstance(v, dict)} for side, band in bands.items()
        }
        df = pd.DataFrame.from_dict(rows, orient="index")
        df.index.name = "band"
        return df

    @api_call
    def plot_field(
        self,
        *,
        ax: matplotlib.axes.Axes | None = None,
        background: str | None = "packing",
        min_count: int | None = None,
    ) -> matplotlib.axes.Axes:
        """Draw the cycle-averaged velocity: arrows (cells of few samples left out, scaled to the 90th-percentile
        speed below the surface, the key in cm/s), the container, the surface and the rolls' centres, over
        ``background`` in grey.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Draw onto these axes (and nothing else); default: a new figure's.
        background : str or None
            A variable of :attr:`fields` (``packing``, ``count``, ...), or None.
        min_count : int, optional
            Cells with fewer samples are left out (default a quarter of the filled cells' median count).

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
        from shakerdeck.api import plots

        return plots.field(self.fields, self.pattern, ax, background=background, min_count=min_count)

    @api_call
    def plot_profile(
        self,
        var: str = "uy",
        *,
        x: float | None = None,
        ax: matplotlib.axes.Axes | None = None,
        min_count: int | None = None,
    ) -> matplotlib.axes.Axes:
        """Draw ``var`` (cm/s for ``ux``, ``uy``) against height y (cm) in the column of cells that holds ``x``
        (cm, container frame; default the paper's Fig. 3 sections, 0.1 L for ``uy`` and 0.3 L otherwise), its
        standard error as a band, cells of fewer than ``min_count`` samples left out (as :meth:`plot_field`);
        onto ``ax`` if given, else a new figure. Returns the axes."""
        from shakerdeck.api import plots

        return plots.profile(self.fields, self.pattern, var, x, ax, min_count=min_count)

    @property
    def phases(self) -> xr.Dataset | None:
        """``phases.nc`` (dims ``(phase, y, x)``) of a phase-resolved analysis, None without one."""
        if "phase_dataset" in self._written:
            return self._written["phase_dataset"]
        path = self.folder / "phases.nc"
        return _load_netcdf(path) if self._on_disk(path.name) and not self._written else None

    @property
    def phase_summary(self) -> dict[str, Any] | None:
        """The wall bands' transport (cm per cycle) while the wall compresses and withdraws (``phases.json``), None
        without a phase-resolved analysis."""
        if "phase_summary" in self._written:
            return cast(dict[str, Any], self._written["phase_summary"])
        path = self.folder / "phases.json"
        return json.loads(path.read_text()) if self._on_disk(path.name) and not self._written else None

    @property
    def files(self) -> dict[str, Path]:
        """Every file of the analysis by name (``fields``, ``pattern``, ``fig2``, ``sections`` and, phase-resolved,
        ``phases_nc``, ``phases_json``, ``phases_png``), as the call that wrote them named them."""
        if self._written:
            return {k: v for k, v in self._written.items() if isinstance(v, Path)}
        names = {
            "fields": "fields.nc",
            "pattern": "pattern.json",
            "fig2": "fig2.png",
            "sections": "sections.png",
            "phases_nc": "phases.nc",
            "phases_json": "phases.json",
            "phases_png": "phases.png",
        }
        return {k: self.folder / n for k, n in names.items() if self._on_disk(n)}

    @property
    def figures(self) -> dict[str, Path]:
        """The pictures written, by name (``fig2``, arrows as the paper's Fig. 2; ``sections``, as its Fig. 3;
        phase-resolved also ``phases``)."""
        found = {name: self.folder / f"{name}.png" for name in FIGURES}
        return {k: p for k, p in found.items() if self._on_disk(p.name) and (k != "phases" or self.phases is not None)}


class SweepAnalysis:
    """The analysis of a sweep: ``sweep.csv``, ``transitions.json`` and ``fig3.png`` in its output folder.

    Parameters
    ----------
    folder : str or path
        The output folder (``SWEEPDIR/analysis`` by default); it must hold ``transitions.json`` (written last).
    """

    def __init__(self, folder: PathLike) -> None:
        self.folder = Path(folder).resolve()
        if not (self.folder / "transitions.json").is_file():
            raise UserError(f"{self.folder} holds no sweep analysis (no transitions.json): analyse the sweep first")
        self.records: list[dict[str, Any]] | None = None
        """The per-run records of the call that wrote it (run folder, γ_n, state, pattern), else None."""
        self._written: dict[str, Path] = {}

    @property
    def files(self) -> dict[str, Path]:
        """The files by name (``csv``, ``transitions``, ``fig3``), as the call that wrote them named them."""
        return self._written or {
            "csv": self.folder / "sweep.csv",
            "transitions": self.folder / "transitions.json",
            "fig3": self.folder / "fig3.png",
        }

    def __repr__(self) -> str:
        try:
            rows = f", {len(self.table)} runs"
        except (OSError, ValueError):
            rows = ""
        return f"SweepAnalysis({str(self.folder)!r}{rows})"

    def _repr_html_(self) -> str:
        """The sweep analysis as a short HTML table (Jupyter): runs, columns, transitions, files."""
        rows: list[tuple[str, Any]] = [("folder", self.folder)]
        try:
            table = self.table
            rows += [("runs", len(table)), ("columns", list(table.columns))]
        except (OSError, ValueError):
            rows.append(("sweep.csv", "unreadable"))
        try:
            for name, found in self.transitions.items():
                value = found.get("gamma_n") if isinstance(found, dict) else found
                rows.append((f"{name} (γ_n)", "not found" if value is None else value))
        except (OSError, ValueError, AttributeError):
            rows.append(("transitions.json", "unreadable"))
        rows.append(("files", {k: p.name for k, p in self.files.items()}))
        return _html.table("SweepAnalysis", rows)

    @functools.cached_property
    def table(self) -> pd.DataFrame:
        """The table ``sweep.csv``, one row per run (γ_n in dyn·s/cm², pattern, roll counts, wall flow, surface
        in cm)."""
        import pandas as pd

        return pd.read_csv(self.folder / "sweep.csv")

    def to_dataframe(self) -> pd.DataFrame:
        """The sweep's table (``sweep.csv``, one row per run) as a DataFrame: :attr:`table`."""
        return self.table.copy()

    @functools.cached_property
    def transitions(self) -> dict[str, Any]:
        """The γ_n where surface rolls appear and the downward wall flow vanishes, and how each was found
        (``transitions.json``)."""
        return cast(dict[str, Any], json.loads((self.folder / "transitions.json").read_text()))

    @api_call
    def plot(
        self, y: str = "wall_band_uy", *, x: str | None = None, ax: matplotlib.axes.Axes | None = None
    ) -> matplotlib.axes.Axes:
        """Draw ``y`` against the swept knob ``x`` (default: the first knob that varies, else γ_n; log axis for
        γ_n): ``wall_band_uy`` (each run's wall-band u_y, cm/s, with its standard error) or a numeric column of
        :attr:`table`; onto ``ax`` if given, else a new figure. Returns the axes."""
        from shakerdeck.api import plots

        return plots.sweep(self.table, self.folder, y, x, ax)

    @property
    def fig3(self) -> Path:
        """The picture ``fig3.png`` (the velocity sections of every run as grey maps over γ_n, the paper's Fig. 3)."""
        return self.folder / "fig3.png"


def _load_netcdf(path: Path) -> xr.Dataset:
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return ds.load()


@api_call
def analyze_dumps(
    paths: Sequence[PathLike],
    *,
    frequency: float,
    amplitude: float,
    width: float,
    timestep: float,
    grain_types: Sequence[int] = (1,),
    outdir: PathLike | None = None,
    shake_start_step: int = 0,
    x_origin: float = 0.0,
    y_origin: float = 0.0,
    cell: float | None = None,
    phases: int | None = None,
    averaging: str = "period",
    reader: str = "fast",
    progress: bool = True,
) -> Analysis:
    """Analyse LAMMPS/LIGGGHTS ``dump custom`` files (``id type x y z``) of one run, read in order.

    Parameters
    ----------
    paths : sequence of str or path
        The dump files.
    frequency, amplitude : float
        The drive x(t) = A sin(2π f t): f in Hz, A in cm.
    width : float
        Inner container width L, cm.
    timestep : float
        MD time step, s; a frame's time is (step − ``shake_start_step``) × timestep.
    grain_types : sequence of int
        Atom types of the grains.
    outdir : str or path, optional
        Output folder (default ``analysis`` next to the first dump).
    shake_start_step : int
        Step at which the drive phase is 0.
    x_origin, y_origin : float
        The left inner wall at phase 0 and the floor, cm.
    cell : float, optional
        Cell size, cm (default: the mean grain diameter).
    phases, averaging, reader, progress
        As for :meth:`RunFolder.analyze`.

    Returns
    -------
    Analysis
    """
    from shakerdeck.analysis.pipeline import analyze_dumps as analyse

    files = [Path(p) for p in paths]
    if not files:
        raise UserError("no dump file given; pass RUNDIR or DUMP files")
    out = Path(outdir) if outdir is not None else files[0].parent / "analysis"
    written = analyse(
        files,
        frequency,
        amplitude,
        width,
        timestep,
        list(grain_types),
        out,
        shake_start_step,
        cell=cell,
        x_origin=x_origin,
        y_origin=y_origin,
        progress=progress,
        reader=reader,
        averaging=averaging,
        phases=phases,
    )
    return Analysis._of_call(out, written)


@api_call
def analyze(
    paths: PathLike | Sequence[PathLike],
    *,
    outdir: PathLike | None = None,
    phases: int | None = None,
    averaging: str = "period",
    reader: str = "fast",
    progress: bool = True,
    **dump_drive: Any,
) -> Analysis | SweepAnalysis:
    """Analyse what ``paths`` names, as ``shakerdeck analyze`` does.

    Parameters
    ----------
    paths : str or path, or a sequence of them
        One run folder (has ``manifest.json``) → :class:`Analysis` in ``RUNDIR/analysis``; one sweep folder
        (subfolders with ``manifest.json``) or several run folders → :class:`SweepAnalysis` (up-to-date run
        analyses are reused); dump files → :class:`Analysis`, with the drive given in ``dump_drive``.
    outdir : str or path, optional
        Output folder (default ``RUNDIR/analysis``, ``SWEEPDIR/analysis``, or ``analysis`` next to the first
        dump; required for several run folders).
    phases : int, optional
        Phase-resolved fields in ``phases`` bins of the drive phase (one run folder or dump files only).
    averaging : {"period", "half-period"}
        See :meth:`RunFolder.analyze` (one run folder or dump files only).
    reader : {"fast", "mdanalysis"}
        The dump reader.
    progress : bool
        Show progress bars.
    **dump_drive
        For dump files: the keyword arguments of :func:`analyze_dumps` (``frequency``, ``amplitude``,
        ``width``, ``timestep`` required).

    Returns
    -------
    Analysis or SweepAnalysis

    Raises
    ------
    UserError
        A missing path, a mix of folders and files, an option that does not apply, or any error of the
        analysis itself (one line).
    """
    from shakerdeck.analysis.pipeline import sweep_members

    unknown = sorted(set(dump_drive) - DUMP_DRIVE)
    if unknown:
        raise TypeError(f"analyze() got an unexpected keyword argument {unknown[0]!r}")
    items = [Path(paths)] if isinstance(paths, str | os.PathLike) else [Path(p) for p in paths]
    if not items:
        raise UserError("nothing to analyse; give a run folder, a sweep folder or dump files")
    for p in items:
        if not p.exists():
            raise UserError(f"{p}: no such file or folder; give a run folder, a sweep folder or dump files")
        if not (p.is_dir() or p.is_file()):
            raise UserError(
                f"{p} is not a regular file or folder (a device, FIFO or socket); give a run folder, "
                "a sweep folder or dump files"
            )
    seen: dict[Path, Path] = {}
    for p in items:
        twin = seen.setdefault(p.resolve(), p)
        if twin is not p:
            raise UserError(f"{p} is given twice ({twin} and {p}); name each run folder or dump file once")
    dirs = [p for p in items if p.is_dir()]
    if dirs and len(dirs) != len(items):
        raise UserError("mix of folders and files; give either run/sweep folders or dump files")
    if not dirs:
        need = [n for n in ("frequency", "amplitude", "width", "timestep") if dump_drive.get(n) is None]
        if need:
            raise UserError(
                f"dump files need the drive: pass {' '.join('--' + n for n in need)} (or give a run folder)"
            )
        return analyze_dumps(
            items, outdir=outdir, phases=phases, averaging=averaging, reader=reader, progress=progress, **dump_drive
        )
    if dump_drive:
        raise UserError(
            f"{', '.join(sorted(dump_drive))}: only for dump files; a run folder's manifest gives the drive"
        )
    if len(dirs) == 1 and (dirs[0] / "manifest.json").is_file():
        return analyze_run(dirs[0], outdir=outdir, phases=phases, averaging=averaging, reader=reader, progress=progress)
    for flag, value, default in (("--phases", phases, None), ("--averaging", averaging, "period")):
        if value != default:
            raise UserError(
                f"{flag} works on one run folder or on dump files, not on a sweep; analyse the run folder alone"
            )
    if len(dirs) == 1:
        members = sweep_members(dirs[0])
        if not members:
            raise UserError(
                f"{dirs[0]}: neither a run folder (manifest.json) nor a sweep folder (subfolders with manifest.json)"
            )
        target = Path(outdir) if outdir is not None else dirs[0] / "analysis"
    else:
        missing = [str(d) for d in dirs if not (d / "manifest.json").is_file()]
        if missing:
            raise UserError(f"{missing[0]}: no manifest.json; several folders must all be run folders")
        if outdir is None:
            raise UserError("several run folders: say where the sweep analysis goes with -o OUTDIR")
        members, target = dirs, Path(outdir)
    return analyze_sweep(members, target, reader=reader, progress=progress)


@api_call
def analyze_run(
    rundir: PathLike,
    *,
    outdir: PathLike | None = None,
    phases: int | None = None,
    averaging: str = "period",
    reader: str = "fast",
    progress: bool = True,
) -> Analysis:
    """Analyse one run folder (see :meth:`RunFolder.analyze`)."""
    from shakerdeck.analysis.pipeline import analyze_rundir

    out = Path(outdir) if outdir is not None else Path(rundir) / "analysis"
    written = analyze_rundir(Path(rundir), out, progress=progress, reader=reader, averaging=averaging, phases=phases)
    return Analysis._of_call(out, written)


@api_call
def analyze_sweep(
    rundirs: Sequence[PathLike], outdir: PathLike, *, reader: str = "fast", progress: bool = True
) -> SweepAnalysis:
    """Analyse every run folder of a sweep (reusing up-to-date analyses) and write the sweep's files.

    Parameters
    ----------
    rundirs : sequence of str or path
        The run folders, each with a ``physics.gamma_n`` in its manifest.
    outdir : str or path
        Where ``sweep.csv``, ``transitions.json`` and ``fig3.png`` go.
    reader, progress
        As for :func:`analyze`.

    Returns
    -------
    SweepAnalysis
        Runs that cannot be analysed yet are left out with a warning.
    """
    from shakerdeck.campaigns.summary import analyze_sweep as analyse

    res = analyse([Path(d) for d in rundirs], Path(outdir), progress=progress, reader=reader)
    result = SweepAnalysis(Path(res["transitions"]).parent)
    result.records = res["records"]
    result._written = {k: v for k, v in res.items() if isinstance(v, Path)}
    return result
