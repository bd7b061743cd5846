"""Top level of ``shakerdeck analyze``: a run directory, foreign dump files, or a sweep of run directories.

Outputs (``OUTDIR``, by default ``RUNDIR/analysis``): ``fields.nc`` (xarray/NetCDF, dims (y, x): ``ux, uy``
cm/s, ``ux_sem, uy_sem``, ``count``, ``packing``), ``pattern.json`` (rolls, wall flow, surface, pattern class),
``fig2.png`` and ``sections.png``; with ``phases=K`` also ``phases.nc`` (dims (phase, y, x)), ``phases.json`` and
``phases.png``; for a sweep ``sweep.csv``, ``transitions.json`` and ``fig3.png``. ``pattern.json`` is written last:
it marks a complete analysis. ``averaging`` (``period`` or ``half-period``, :data:`~shakerdeck.analysis.fields.
AVERAGINGS`) is recorded in ``fields.nc`` and ``pattern.json``.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import json
import os
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from shakerdeck import __version__
from shakerdeck.analysis.depth import DEPTH_OUTPUTS, DepthAccumulator, write_depth
from shakerdeck.analysis.dump import DumpInfo, Frame, extra_columns, open_reader, scan_dump
from shakerdeck.analysis.fields import CycleAccumulator, CycleAverage, Drive, averaging_of
from shakerdeck.analysis.observable import WallFlowAccumulator
from shakerdeck.analysis.patterns import find_pattern
from shakerdeck.analysis.phases import PhaseAccumulator, check_phases, frames_per_period
from shakerdeck.analysis.provenance import RECORD_KEY, is_current, make_record
from shakerdeck.errors import UserError
from shakerdeck.fileio import now_iso, replaced_atomically, write_json_atomic
from shakerdeck.rundir import liveness
from shakerdeck.rundir.consistency import check_deck, dump_mismatch
from shakerdeck.rundir.liveness import STALE
from shakerdeck.rundir.manifest import Manifest

PHASE_OUTPUTS = ("phases.nc", "phases.json", "phases.png")
"""The files of a phase-resolved analysis."""


def analyze_dumps(
    paths: Sequence[str | Path],
    frequency: float,
    amplitude: float,
    width: float,
    timestep: float,
    grain_types: Sequence[int],
    outdir: str | Path,
    shake_start_step: int = 0,
    *,
    cell: float | None = None,
    x_origin: float = 0.0,
    y_origin: float = 0.0,
    progress: bool = True,
    provenance: dict | None = None,
    title: str = "",
    reader: str = "fast",
    averaging: str = "period",
    phases: int | None = None,
    snapshots_per_cycle: int | None = None,
    made_from: dict | None = None,
    check_frames: Callable[[Sequence[DumpInfo]], None] | None = None,
    depth: float | None = None,
    periodic_z: bool = False,
    depth_layers: int | None = None,
) -> dict:
    """Analyse dump file(s) of one run (read in the given order as one trajectory).

    Parameters
    ----------
    frequency, amplitude, timestep : float
        Drive frequency (Hz), amplitude (cm), MD timestep (s); frame time = (step − shake_start_step) × timestep.
    width : float
        Inner container width, cm; the container spans ``x_origin ≤ x ≤ x_origin + width`` at drive phase 0.
    grain_types : sequence of int
        Atom types of the grains.
    outdir : path
        Where the outputs go (created).
    cell : float, optional
        Cell size, cm (default: mean grain diameter).
    reader : {"fast", "mdanalysis"}
        MDAnalysis ``LAMMPSDUMP`` reader with numpy-parsed atom lines (default), or MDAnalysis's stock one (text
        dumps; a binary dump is read by :mod:`shakerdeck.analysis.dumpbin` either way).
    x_origin, y_origin : float
        Container frame origin: the left inner wall at drive phase 0 and the floor (cm; shakerdeck's geometry
        puts both at 0).
    averaging : {"period", "half-period"}
        How the field's displacement samples are formed (:mod:`shakerdeck.analysis.fields`).
    phases : int, optional
        ``K``: also write the phase-resolved analysis (:mod:`shakerdeck.analysis.phases`) in K phase bins.
    snapshots_per_cycle : int, optional
        Frames per drive period from the run's spec (checked against ``phases``); None: estimated from the
        dumps' steps.
    made_from : dict, optional
        What the analysis is made from (:func:`shakerdeck.analysis.provenance.make_record`), written into
        ``pattern.json`` with the list of files written. Outputs of an earlier analysis that this one does not
        write (``phases.*`` without ``phases``) are removed.
    check_frames : callable, optional
        Called with the scanned dump files (their steps) before any frame is read; raises to refuse them
        (:func:`analyze_rundir` compares them with the manifest).
    depth : float, optional
        A 3D slab's inner depth D (cm): also write the depth-resolved analysis (:mod:`shakerdeck.analysis.depth`:
        ``depth.nc``, ``depth.json``, ``depth.png``, and ``depth_resolved`` in ``pattern.json``); ``periodic_z``:
        z is periodic with period D; ``depth_layers``: that many equal z bins instead of front / middle / back.

    Returns
    -------
    dict
        ``fields``, ``pattern``, ``fig2``, ``sections`` (paths), ``result`` (the pattern dict), ``dataset``; with
        ``phases`` also ``phases_nc``, ``phases_json``, ``phases_png`` (paths), ``phase_summary``,
        ``phase_dataset``.
    """
    from shakerdeck.analysis import plots

    if not paths:
        raise UserError("no dump file given; pass RUNDIR or DUMP files")
    drive = Drive(float(frequency), float(amplitude), float(timestep), int(shake_start_step))
    averaging_of(averaging)
    infos = order_dumps([scan_dump(p) for p in paths])
    if check_frames is not None:
        check_frames(infos)
    acc = CycleAccumulator(
        drive, float(width), grain_types, x_origin=x_origin, y_origin=y_origin, cell=cell, averaging=averaging
    )
    if (provenance or {}).get("rundir"):
        acc.outside_hint = (
            "the dump does not fit the run folder's container (manifest.json: container.width, "
            "inner_faces): check that it is this run's dump, its x and y columns in order"
        )
    phase_acc = None
    if phases is not None:
        if snapshots_per_cycle is not None:
            per = check_phases(phases, snapshots_per_cycle, from_spec=True)
        else:
            steps = [s for i in infos for s in i.steps]
            per = check_phases(phases, frames_per_period(steps, drive), from_spec=False)
        phase_acc = PhaseAccumulator(
            drive, float(width), grain_types, phases, per, x_origin=x_origin, y_origin=y_origin, cell=cell
        )
    if snapshots_per_cycle is not None:
        per_period = int(snapshots_per_cycle)
    else:
        per_period = (
            max(1, round(frames_per_period([s for i in infos for s in i.steps], drive)))
            if sum(len(i.steps) for i in infos) >= 2
            else 1
        )
    wall_acc = WallFlowAccumulator(
        drive, float(width), grain_types, per_period, x_origin=x_origin, y_origin=y_origin, cell=cell
    )
    feed = _Feed([acc, wall_acc] if phase_acc is None else [acc, wall_acc, phase_acc])
    depth_acc = None
    if depth is not None:
        depth_acc = DepthAccumulator(
            drive,
            float(width),
            grain_types,
            per_period,
            depth=float(depth),
            periodic=periodic_z,
            layers=depth_layers,
            x_origin=x_origin,
            y_origin=y_origin,
            cell=cell,
        )
        feed.accumulators.append(depth_acc)
    for info in infos:
        traj = open_reader(info, extra_columns(info), timestep=drive.timestep, reader=reader)
        fields = _FieldCode(feed)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                CycleAverage(traj, info, fields).run(
                    stop=info.n_frames,
                    verbose=progress,
                    progressbar_kwargs={"desc": f"analyse {info.path.name}", "unit": "frame"},
                )
        except (ValueError, IndexError, OSError) as exc:
            if fields.raised:
                raise  # a bug in the field code, not a bad file: keep its traceback
            raise UserError(f"{info.path}: unreadable atom lines ({exc}); the file is corrupt") from exc
        finally:
            traj.close()
    differing = getattr(acc, "repeats_differing", [])
    if differing:
        warnings.warn(
            f"{len(differing)} repeated step(s) (first {differing[0]}) hold other positions than their "
            "first copy, which is the one kept: are dumps of two runs mixed?",
            stacklevel=2,
        )
    attrs = {
        "source_files": [str(i.path) for i in infos],
        "truncated_files": [str(i.path) for i in infos if i.truncated],
        "created": now_iso(),
        "shakerdeck_version": __version__,
        "reader": reader,
    }
    attrs.update(provenance or {})
    ds = acc.dataset(attrs)
    pds = phase_acc.dataset(attrs) if phase_acc is not None else None  # its errors before anything is written
    result = find_pattern(ds)
    add_observable(result, wall_acc)
    result["source"] = {
        "files": attrs["source_files"],
        "n_frames": ds.attrs["n_frames"],
        "cycles_averaged": ds.attrs["cycles_averaged"],
        "cell_cm": ds.attrs["cell_cm"],
        "averaging": averaging,
        **{k: v for k, v in (provenance or {}).items() if k in ("rundir", "gamma_n", "run_state")},
    }

    outdir = Path(outdir)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        out = {
            "fields": outdir / "fields.nc",
            "pattern": outdir / "pattern.json",
            "fig2": outdir / "fig2.png",
            "sections": outdir / "sections.png",
        }
        if out["pattern"].exists():
            out["pattern"].unlink()  # the old result must not look like the new one if this fails half-way
        if pds is None:
            for name in PHASE_OUTPUTS:  # an earlier phase-resolved analysis's files must not be served as this one's
                (outdir / name).unlink(missing_ok=True)
        if depth_acc is None:
            for name in DEPTH_OUTPUTS:
                (outdir / name).unlink(missing_ok=True)
        _write_netcdf(ds, out["fields"])
        plots.fig2(ds, result, out["fig2"], title=title)
        plots.sections(ds, result, out["sections"], title=title)
        extra: dict[str, Any] = {}
        if pds is not None:
            extra = _write_phases(pds, result, outdir, title, made_from)
        if depth_acc is not None:
            depth_paths, depth_summary = write_depth(depth_acc, result.get("surface_height"), outdir, attrs, title)
            extra.update(depth_paths)
            result["depth_resolved"] = {k: depth_summary[k] for k in ("names", "depth_cm", "periodic_z")}
            result["depth_resolved"]["wall_band_uy"] = {
                name: depth_summary["layers"][name]["both"] for name in depth_summary["names"]
            }
            if "plate_drag" in depth_summary:
                drag = depth_summary["plate_drag"]
                result["depth_resolved"]["plate_drag"] = {"difference": drag["difference"], "sem": drag["sem"]}
        if made_from is not None:
            written = sorted(p.name for p in (*out.values(), *extra.values()) if isinstance(p, Path))
            result[RECORD_KEY] = {**made_from, "outputs": written}
        write_json_atomic(out["pattern"], result, durable=False, default=str)
    except OSError as exc:  # a read-only run folder, a full disk: nothing computed is claimed as written
        raise UserError(
            f"cannot write the analysis to {outdir} ({exc.strerror or exc}); give a writable folder with -o OUTDIR",
            exit_code=1,
        ) from exc
    return {**out, **extra, "result": result, "dataset": ds}


def add_observable(result: dict, wall_acc: WallFlowAccumulator) -> None:
    """Put the wall-flow observable (:mod:`shakerdeck.analysis.observable`) into the pattern dict ``result``.

    ``wall_band_uy`` becomes the phase-uniform headline; the field's own band mean (the same for ``period``
    averaging) stays as ``wall_band_uy_midpoint``; ``wall_class`` (down/up/layered/none per wall, from the cut
    fluxes) and the details (``wall_flow_observable``) are added.
    """
    surface = result.get("surface_height")
    obs = wall_acc.result(float("nan") if surface is None else float(surface))
    result["wall_band_uy_midpoint"] = result["wall_band_uy"]
    result["wall_band_uy"] = obs.pop("headline")
    result["wall_class"] = {side: obs["wall_class"][side]["class"] for side in ("left", "right", "both")}
    result["wall_flow_observable"] = obs
    result["method"]["wall_band_uy"] = (
        "one-period displacement per period, binned at the midpoint, "
        "count-weighted over all start phases of the dump in the wall bands "
        "(analysis/observable.py); sem from blocking over cycles"
    )


def _write_netcdf(ds, path: Path) -> None:
    """Write ``ds`` to ``path`` through a temporary sibling, removed if the write fails.

    netCDF4/HDF5 report a full disk as ``RuntimeError: NetCDF: HDF error``: that becomes an ``OSError`` (the
    caller's one-line error), with the free space of the folder when it is (nearly) none.
    """
    try:
        with replaced_atomically(path) as tmp:
            ds.to_netcdf(tmp, engine="netcdf4")
    except RuntimeError as exc:
        why = f"the NetCDF library failed ({exc})"
        with contextlib.suppress(OSError):
            st = os.statvfs(path.parent)
            if st.f_bavail * st.f_frsize < 1 << 20:
                why = f"No space left on device ({exc})"
        raise OSError(errno.ENOSPC if why.startswith("No space") else errno.EIO, why, str(path)) from exc


def _write_phases(pds, result: dict, outdir: Path, title: str, made_from: dict | None = None) -> dict:
    """Write ``phases.nc``, ``phases.png`` and ``phases.json`` (surface from the field's pattern)."""
    from shakerdeck.analysis.phase_plots import phases_png
    from shakerdeck.analysis.phase_summary import phase_summary

    surface = result["surface_height"]
    summary = phase_summary(pds, float("nan") if surface is None else float(surface))
    summary["source"] = {**result["source"], "surface_from": "pattern.json surface_height (half bulk packing)"}
    if made_from is not None:
        summary[RECORD_KEY] = made_from
    paths = {
        "phases_nc": outdir / "phases.nc",
        "phases_json": outdir / "phases.json",
        "phases_png": outdir / "phases.png",
    }
    if paths["phases_json"].exists():
        paths["phases_json"].unlink()
    _write_netcdf(pds, paths["phases_nc"])
    phases_png(pds, summary, paths["phases_png"], title=title)
    write_json_atomic(paths["phases_json"], summary, durable=False, default=str)
    return {**paths, "phase_summary": summary, "phase_dataset": pds}


class _Feed:
    """Several accumulators fed from one reading of the frames."""

    def __init__(self, accumulators: Sequence) -> None:
        self.accumulators = list(accumulators)

    def add(self, frame: Frame) -> None:
        """Add the frame to every accumulator."""
        for acc in self.accumulators:
            acc.add(frame)

    @property
    def n_pairs(self) -> int:
        """Pairs of the first (the field's) accumulator."""
        return self.accumulators[0].n_pairs


class _FieldCode:
    """The accumulator, noting whether an exception came from it (a bug) rather than from the dump reader."""

    def __init__(self, accumulator: CycleAccumulator | _Feed) -> None:
        self.accumulator = accumulator
        self.raised = False

    def add(self, frame: Frame) -> None:
        """:meth:`CycleAccumulator.add`, remembering a failure."""
        try:
            self.accumulator.add(frame)
        except BaseException:
            self.raised = True
            raise

    def __getattr__(self, name: str) -> Any:
        return getattr(self.accumulator, name)


def order_dumps(infos: Sequence[DumpInfo]) -> list[DumpInfo]:
    """The dump files of one run in step order: sorted by their first step (a one-line warning if that is not
    the order given, as a shell glob gives ``dump.10.txt`` before ``dump.9.txt``).

    Frames are one trajectory ordered by step; a step seen before is a true repeat (the overlap of a resumed
    run's files, skipped), but a step lower than the last one read that no earlier frame had is an error naming
    file and step (overlapping files of different runs or intervals).
    """
    ordered = sorted(infos, key=lambda i: int(i.steps[0]))
    if [i.path for i in ordered] != [i.path for i in infos]:
        warnings.warn(
            "dump files read in step order (sorted by their first step): " + " ".join(i.path.name for i in ordered),
            stacklevel=3,
        )
    seen: set[int] = set()
    last: int | None = None
    for info in ordered:
        for step in (int(s) for s in info.steps):
            if last is not None and step < last and step not in seen:
                raise UserError(
                    f"{info.path}: step {step} lies before step {last} of the files read so far and "
                    "is no repeat of a frame already read: the files overlap without matching (dumps "
                    "of different runs or intervals?); give the dump files of one run"
                )
            seen.add(step)
            last = step if last is None else max(last, step)
    return ordered


def run_manifest(rundir: str | Path) -> Manifest:
    """The run's ``manifest.json`` (UserError if missing or unreadable)."""
    return Manifest.read(
        rundir,
        missing="give a run directory made by `shakerdeck generate`, "
        "or dump files with --frequency --amplitude --width --timestep",
    )


def run_state(rundir: str | Path) -> str:
    """The run's state as :func:`shakerdeck.rundir.liveness.run_state` tells it (``stale`` for a killed run;
    ``unknown`` if ``status.json`` is unreadable)."""
    try:
        return liveness.run_state(rundir).state
    except UserError:
        return "unknown"


def _gamma_n(manifest: Manifest) -> float | None:
    return manifest.gamma_n


def _run_parameters(rundir: Path, manifest: Manifest) -> dict:
    def need(value: Any, what: str) -> Any:
        if value is None:
            raise UserError(f"{rundir}/manifest.json lacks {what}; regenerate the run directory")
        return value

    drive, phases, dump = manifest.drive, manifest.phases, manifest.dump
    faces = manifest.container.inner_faces if manifest.container is not None else {}
    width = manifest.width
    if width is None:
        raise UserError(f"{rundir}/manifest.json lacks container.width and spec.system.width; regenerate it")
    return {
        "frequency": float(need(drive.frequency if drive else None, "drive.frequency")),
        "amplitude": float(need(drive.amplitude if drive else None, "drive.amplitude")),
        "timestep": float(need(manifest.timestep, "timestep")),
        "shake_start_step": int(need(phases.shake_start_step if phases else None, "phases.shake_start_step")),
        "grain_types": [int(t) for t in need(manifest.types.grain if manifest.types else None, "types.grain")],
        "width": float(width),
        "dump": rundir / need(dump.file if dump else None, "dump.file"),
        "x_origin": float(faces.get("left", 0.0)),
        "y_origin": float(faces.get("bottom", 0.0)),
        "snapshots_per_cycle": _snapshots_per_cycle(manifest),
    }


def _snapshots_per_cycle(manifest: Manifest) -> int | None:
    """``[run] snapshots_per_cycle`` of the run's spec (or steps per cycle / dump interval), None if unknown."""
    value = manifest.spec_value("run", "snapshots_per_cycle")
    if value is not None:
        return int(value)
    steps = manifest.phases.steps_per_cycle if manifest.phases is not None else None
    every = manifest.dump.every_steps if manifest.dump is not None else None
    return int(steps) // int(every) if steps and every else None


def analyze_rundir(
    rundir: str | Path,
    outdir: str | Path | None = None,
    progress: bool = True,
    reader: str = "fast",
    averaging: str = "period",
    phases: int | None = None,
) -> dict:
    """Analyse a run directory (drive, types and dump file from its manifest); outputs in ``RUNDIR/analysis``.

    ``averaging`` and ``phases`` as for :func:`analyze_dumps`; ``phases`` is checked against the spec's
    ``[run] snapshots_per_cycle`` before the dump is read.
    """
    rundir = Path(rundir)
    manifest = run_manifest(rundir)
    p = _run_parameters(rundir, manifest)
    averaging_of(averaging)
    if phases is not None:
        if p["snapshots_per_cycle"] is None:
            raise UserError(
                f"{rundir}/manifest.json lacks spec.run.snapshots_per_cycle; regenerate the run "
                "directory to use --phases"
            )
        check_phases(phases, p["snapshots_per_cycle"], from_spec=True)
    state = run_state(rundir)
    if not p["dump"].is_file():
        raise UserError(_no_dump(rundir, p["dump"], state))
    if state != "done":
        how = (
            "'stale' (status.json says running but its process is gone: killed or crashed)"
            if state == STALE
            else f"'{state}'"
        )
        warnings.warn(f"{rundir}: run state is {how}, not 'done'; analysing the frames written so far", stacklevel=2)
    check_deck(rundir, manifest)
    gamma_n = _gamma_n(manifest)
    provenance = {
        "rundir": str(rundir.resolve()),
        "run_state": state,
        "gamma_n": gamma_n if gamma_n is not None else "unknown",
        "manifest": manifest.provenance(),
    }
    title = f"{rundir.name}  γ_n = {gamma_n:g}" if gamma_n is not None else rundir.name
    made_from = make_record(rundir, [p["dump"]], averaging=averaging, phases=phases, reader=reader)
    return analyze_dumps(
        [p["dump"]],
        p["frequency"],
        p["amplitude"],
        p["width"],
        p["timestep"],
        p["grain_types"],
        outdir if outdir is not None else rundir / "analysis",
        p["shake_start_step"],
        x_origin=p["x_origin"],
        y_origin=p["y_origin"],
        progress=progress,
        provenance=provenance,
        title=title,
        reader=reader,
        averaging=averaging,
        phases=phases,
        snapshots_per_cycle=p["snapshots_per_cycle"],
        made_from=made_from,
        check_frames=functools.partial(_check_frames, rundir, manifest, state),
        **_slab_depth(manifest),
    )


def _slab_depth(manifest: Manifest) -> dict[str, Any]:
    """``depth`` and ``periodic_z`` of a 3D run's manifest (``slab``: depth, front) for :func:`analyze_dumps`;
    nothing for a 2D run."""
    if manifest.dimension != 3 or manifest.slab is None:
        return {}
    if manifest.depth is None:
        raise UserError(
            "manifest.json slab.depth is missing or not a number: regenerate the run directory with "
            "`shakerdeck generate`"
        )
    return {"depth": manifest.depth, "periodic_z": manifest.slab_front == "periodic"}


def _check_frames(rundir: Path, manifest: Manifest, state: str, infos: Sequence[DumpInfo]) -> None:
    """The run's dump against its manifest's average phase (:func:`shakerdeck.rundir.consistency.dump_mismatch`)."""
    steps = [int(s) for info in infos for s in info.steps]
    problem = dump_mismatch(steps, manifest, done=state == "done")
    if problem:
        name = infos[0].path.relative_to(rundir) if infos[0].path.is_relative_to(rundir) else infos[0].path
        raise UserError(
            f"{rundir}: {name} {problem}; run it again with `shakerdeck run {rundir} --force` (or "
            "analyse the dump file alone with its drive flags)"
        )


#: what the run's state says about a missing dump: (what happened, the command that gives one)
_NO_DUMP = {
    "done": ("its run is done but the dump file {name} is gone (deleted?)", "run it again with `{run} --force`"),
    "running": (
        "its run is still going (settling or in the transient) and writes {name} only in the average phase",
        "wait for it (`shakerdeck status {rundir}`)",
    ),
    STALE: ("its run was killed before it wrote {name}", "continue it with `{run} --resume`"),
    "cancelled": ("its run was interrupted before it wrote {name}", "continue it with `{run} --resume`"),
    "failed": ("its run failed before it wrote {name}", "start it over with `{run} --force`"),
}


def _no_dump(rundir: Path, dump: Path, state: str) -> str:
    """The one line for a run folder without its dump file (a compressed copy is named)."""
    packed = [q.name for q in sorted(dump.parent.glob(dump.name + ".*")) if q.suffix in (".gz", ".bz2", ".xz", ".zst")]
    if packed:
        return (
            f"{rundir}: the dump file {dump.name} is compressed ({packed[0]}): decompress it in place "
            f"(e.g. gunzip {dump.parent / packed[0]}) and analyse again"
        )
    what, fix = _NO_DUMP.get(state, ("no dump file {name} yet", "run it with `{run}`"))
    words = {"name": dump.name, "rundir": rundir, "run": f"shakerdeck run {rundir}"}
    return f"{rundir}: {what.format(**words)}; {fix.format(**words)}"


def sweep_members(path: str | Path) -> list[Path]:
    """The run directories (holding ``manifest.json``) directly inside ``path``, sorted by name."""
    path = Path(path)
    return sorted(d for d in path.iterdir() if d.is_dir() and (d / "manifest.json").is_file())


def analyze_runs(
    dirs: Sequence[str | Path], progress: bool = True, reader: str = "fast", averaging: str = "period"
) -> tuple[list, list]:
    """Analyse every run directory of a sweep (reusing up-to-date analyses made with the same ``averaging``):
    its records and their fields.

    A record holds ``rundir``, ``gamma_n``, ``state`` and, when analysed, ``pattern`` and ``attrs``; the fields
    are those of the analysed records, in order (see :func:`shakerdeck.campaigns.summary.write_sweep`).
    """
    import xarray as xr

    if not dirs:
        raise UserError("the sweep holds no run directory (folders with manifest.json)")
    records = []
    datasets = []
    for d in dirs:
        d = Path(d)
        manifest = run_manifest(d)
        p = _run_parameters(d, manifest)
        rec: dict[str, Any] = {"rundir": str(d), "gamma_n": _gamma_n(manifest), "state": run_state(d)}
        if rec["gamma_n"] is None:
            raise UserError(f"{d}/manifest.json records no gamma_n; a sweep is ordered by gamma_n")
        adir = d / "analysis"
        if is_current(d, adir, averaging=averaging):
            rec["pattern"] = json.loads((adir / "pattern.json").read_text())
            with xr.open_dataset(adir / "fields.nc") as ds:
                ds.load()
        elif p["dump"].is_file():
            try:
                res = analyze_rundir(d, progress=progress, reader=reader, averaging=averaging)
            except UserError as exc:
                warnings.warn(f"{d}: left out of the sweep: {exc}", stacklevel=2)
                records.append(rec)
                continue
            rec["pattern"] = res["result"]
            ds = res["dataset"]
        else:
            warnings.warn(f"{d}: left out of the sweep: no dump file", stacklevel=2)
            records.append(rec)
            continue
        rec["attrs"] = dict(ds.attrs)
        records.append(rec)
        datasets.append(ds)
    return records, datasets
