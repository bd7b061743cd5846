"""The rest of the tool from Python: :func:`movie`, :func:`map`, :func:`crosscheck`, :func:`validate`,
:func:`restitution` and :func:`plugin_path` — the library functions the CLI's commands call, with the commands'
checks (a :class:`UserError` naming the Python argument)."""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shakerdeck.animation.encode import Written
from shakerdeck.api._lazy import LazyModule
from shakerdeck.api._state import api_call
from shakerdeck.api.spec import PathLike, Spec, spec_and_path
from shakerdeck.api.sweeps import Values, params_of, point_limit, values_of
from shakerdeck.campaigns.plan import MAX_POINTS, check_value
from shakerdeck.comparison.runner import CrosscheckOutcome
from shakerdeck.comparison.variants import Variant
from shakerdeck.errors import UserError
from shakerdeck.regime.axes import Axis as MapAxis
from shakerdeck.regime.runner import MapOutcome

if TYPE_CHECKING:
    from shakerdeck.validation import suite
else:  # numba and the reference integrator: imported by the first validate() only
    suite = LazyModule("shakerdeck.validation.suite")

Axis = str | Mapping[str, Values]
"""A map axis: ``"KEY=VALUES"`` as on the command line, or ``{key: values}`` with one key."""


def _axis(flag: str, axis: Axis) -> MapAxis:
    """A map axis from ``"KEY=VALUES"`` (read as the command line reads it) or ``{key: values}``."""
    from shakerdeck.regime.axes import axis_of, parse_axis

    if isinstance(axis, str):
        return parse_axis(axis, flag)
    if isinstance(axis, Mapping) and len(axis) == 1:
        ((name, values),) = axis.items()
        declared = isinstance(values, str) and values.strip().startswith("log:")
        return axis_of(str(name), values_of(str(name), values, flag), flag, declared_log=declared)
    raise UserError(
        f"{flag.removeprefix('--')}: give one knob, as {{key: values}} with one key or 'KEY=VALUES' (got {axis!r})"
    )


@api_call
def movie(
    rundir: PathLike,
    output: PathLike | None = None,
    *,
    cycles: str | tuple[float | None, float | None] | None = None,
    every: int = 1,
    frame: float | None = None,
    color: str = "speed",
    fps: float = 20.0,
    ymax: float | None = None,
    highlight: Sequence[int] = (),
    progress: bool = True,
) -> Written:
    """Draw a run folder's dump frames (grains as discs of their true radii) into a GIF, an MP4 or one PNG.

    Parameters
    ----------
    rundir : str or path
        A run folder with dumps. Its movie dump (``[run] movie_every``: every atom) is read when there is one,
        else the analysis dump.
    output : str or path, optional
        ``.gif`` or ``.mp4`` (MP4 needs ffmpeg); with ``frame`` a ``.png``. Default ``RUNDIR/movie.gif`` or
        ``RUNDIR/frame-T.png``.
    cycles : str or (float, float), optional
        Frames with A <= drive cycles since the shake start < B: ``"A:B"`` or ``(A, B)`` (None leaves an end
        open). Default every frame.
    every : int
        Every K-th of those frames.
    frame : float, optional
        One PNG of the frame nearest to this time (s since the shake start) instead of a movie.
    color : {"speed", "ux", "uy", "type"}
        What colours the grains (container frame, cm/s).
    fps : float
        Movie frames per second.
    ymax : float, optional
        Top of the view, cm (default three settled bed heights).
    highlight : sequence of int
        Atom ids drawn in magenta (tracers).
    progress : bool
        Show a progress bar.

    Returns
    -------
    Written
        ``path``, ``frames``, ``size`` (px), ``dump``, ``source`` (``movie`` or ``analysis``), ``first_time``,
        ``last_time`` (s).
    """
    from shakerdeck.animation import make_movie, make_still

    ids = [int(i) for i in highlight]
    if frame is not None:
        if cycles is not None or every != 1:
            raise UserError("frame= writes one picture; leave out cycles= and every=")
        return make_still(rundir, float(frame), output, color=color, ymax=ymax, highlight=ids)
    if isinstance(cycles, tuple):
        if len(cycles) != 2:
            raise UserError(f"cycles= takes (A, B), A <= cycles < B (got {cycles!r})")
        cycles = ":".join("" if v is None else repr(float(v)) for v in cycles)
    return make_movie(
        rundir, output, cycles=cycles, every=every, color=color, fps=fps, ymax=ymax, highlight=ids, progress=progress
    )


@api_call
def map(
    spec: Spec | PathLike,
    x: Axis,
    y: Axis,
    folder: PathLike,
    *,
    at: Mapping[str, Any] | None = None,
    hold: str | None = None,
    seeds: int = 1,
    refine: int = 0,
    phases: int | None = None,
    engine: str = "lammps",
    report_only: bool = False,
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    progress: bool = True,
    max_points: int | None = MAX_POINTS,
) -> MapOutcome:
    """A regime map over two knobs: run the grid, analyse it and locate where the wall-band u_y changes sign.

    Parameters
    ----------
    spec : Spec or str or path
        The base spec, or its TOML file.
    x, y : str or mapping
        The horizontal and the vertical knob with their values: ``{"amplitude": [2, 3, 4]}`` or
        ``"amplitude=2,3,4"``. A key is any key :func:`study` accepts, or the derived drive keys ``gamma``
        (Aω²/g) and ``drive_velocity`` (Aω/√(gL)).
    folder : str or path
        The map folder (a rerun resumes it: done points and current analyses are reused).
    at : mapping, optional
        Spec fields fixed for the whole map, one value each (``{"frequency": 5}``).
    hold : str, optional
        With a derived drive axis: the drive quantity held at the spec's value (default frequency).
    seeds : int
        Seeds of every boundary point.
    refine : int
        Bisection rounds of every sign change along x.
    phases : int, optional
        Also the phase-resolved analysis in ``phases`` bins.
    engine : {"lammps", "reference"}
        The engine.
    report_only : bool
        Run and plan nothing: the tables from the finished points of the existing map folder.
    scheduler, np, max_parallel, partition, time_limit, account, resubmit_failed, progress
        How the points run, as for :meth:`Sweep.submit`.
    max_points : int or None
        Refuse a grid of more points than this before planning any (default 2000; None: no limit).

    Returns
    -------
    MapOutcome
        ``root``, ``rows``, ``bounds`` (the sign changes), ``paths`` (``csv``, ``boundary``, ``md``, ``png``),
        ``statuses``, ``waiting``, ``failed``, ``notes``.
    """
    from shakerdeck.regime.runner import run_map
    from shakerdeck.studies.knobs import knob_of

    xa, ya = _axis("--x", x), _axis("--y", y)
    base, spec_path = spec_and_path(spec)
    fixed = [knob_of(name, values, "--at") for name, values in params_of(at or {}, "--at").items()]
    return run_map(
        base,
        xa,
        ya,
        outdir=folder,
        spec_path=spec_path,
        hold=hold,
        seeds=seeds,
        refine=refine,
        phases=phases,
        engine=engine,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        resubmit_failed=resubmit_failed,
        progress=progress,
        at=fixed,
        report_only=report_only,
        max_points=point_limit(max_points),
    )


def _variant(variant: str | Mapping[str, Any]) -> Variant:
    from shakerdeck.comparison.variants import parse_variant, variant_of

    if isinstance(variant, str):
        return parse_variant(variant)
    if isinstance(variant, Mapping) and variant:
        return variant_of(variant)
    raise UserError(f"variants: each is {{key: value}} or 'KEY=VALUE[,KEY=VALUE]' (got {variant!r})")


@api_call
def crosscheck(
    spec: Spec | PathLike,
    folder: PathLike,
    *,
    variants: Sequence[str | Mapping[str, Any]] = (),
    seeds: int | Sequence[int] = 8,
    at: Mapping[str, Values] | None = None,
    report_only: bool = False,
    scheduler: str = "local",
    np: int = 1,
    max_parallel: int | None = None,
    partition: str | None = None,
    time_limit: str | None = None,
    account: str | None = None,
    resubmit_failed: bool = False,
    progress: bool = True,
    max_points: int | None = MAX_POINTS,
) -> CrosscheckOutcome:
    """Engines and time steps compared as paired ensembles of seeds (``crosscheck.json``, ``.md``, ``.png``).

    Parameters
    ----------
    spec : Spec or str or path
        The base spec, or its TOML file.
    folder : str or path
        The cross-check folder (a rerun resumes it).
    variants : sequence of mapping or str
        The ways to run each seed, the first being the one every other is paired with:
        ``{"engine": "reference"}``, ``{"timestep": "t_c/60"}``, ``{"reference_substeps": 4}`` or their
        ``"KEY=VALUE[,KEY=VALUE]"`` texts. Default: LAMMPS and the reference engine.
    seeds : int or sequence of int
        K (seeds 1..K) or the seeds themselves.
    at : mapping, optional
        The whole cross-check at each of these values (``{"gamma_n": [1e4, 1e2]}``).
    report_only : bool
        Run nothing: compare the runs that have finished.
    scheduler, np, max_parallel, partition, time_limit, account, resubmit_failed, progress
        How the points run, as for :meth:`Sweep.submit`.
    max_points : int or None
        Refuse more points than this before planning any (default 2000; None: no limit).

    Returns
    -------
    CrosscheckOutcome
        A study's outcome (``root``, ``results``, ``paths``: ``json``, ``md``, ``png``; ``waiting``, ``failed``,
        ``notes``) with the comparison, ``report``.
    """
    from shakerdeck.comparison.plan import check_seeds
    from shakerdeck.comparison.runner import run_crosscheck
    from shakerdeck.comparison.variants import check_variants
    from shakerdeck.studies.knobs import knobs_of

    if isinstance(seeds, bool) or not isinstance(seeds, int | Sequence) or isinstance(seeds, str):
        raise UserError(f"seeds= is a count K or a list of seeds (got {seeds!r})")
    chosen = check_seeds(
        list(range(1, seeds + 1)) if isinstance(seeds, int) else [check_value(s, "seeds=") for s in seeds],
        f"--seeds {seeds}" if isinstance(seeds, int) else None,
    )
    base, spec_path = spec_and_path(spec)
    ways = check_variants([_variant(v) for v in variants])
    return run_crosscheck(
        base,
        ways,
        chosen,
        knobs_of(params_of(at or {}, "--at"), "--at"),
        outdir=folder,
        spec_path=spec_path,
        scheduler=scheduler,
        np=np,
        max_parallel=max_parallel,
        partition=partition,
        time_limit=time_limit,
        account=account,
        resubmit_failed=resubmit_failed,
        progress=progress,
        report_only=report_only,
        max_points=point_limit(max_points),
    )


@api_call
def validate(
    *,
    quick: bool = False,
    cases: Sequence[int] | None = None,
    seed_start: int = 1,
    spec: str | os.PathLike[str] | None = None,
    progress: bool = True,
) -> suite.Report:
    """Cross-check LAMMPS against the reference integrator and restitution theory (``shakerdeck validate``).

    Parameters
    ----------
    quick : bool
        Short averages, no paper-sized system (under a minute).
    cases : sequence of int, optional
        Only these cases (1 head-on restitution, 2 oblique collisions, 3 grain on a driven wall particle, 4 small
        shaken system, 5 the paper's η claims, 6 spin relaxation, 7 spin chatter in a settled bed, 8 the 3D slab:
        collisions with the plates, both engines shaken from rest).
    seed_start : int
        First seed of the ensembles of chaotic systems (another start repeats the statistical checks on other
        initial data).
    spec : path, optional
        A 3D spec file (``[system] dimension = 3``) whose slab case 8 shakes from rest in both engines (default:
        ``examples/tiny.toml`` as a slab); needs case 8 among ``cases`` when ``cases`` is given.
    progress : bool
        Print each case's title on stderr before it runs.

    Returns
    -------
    Report
        ``passed``, ``rows``; ``table()`` and ``to_json()`` as the CLI prints them.
    """
    known = suite.CASES
    for c in cases or []:
        if c not in known:
            raise UserError(f"cases= must hold numbers of {sorted(known)} (got {c!r})")
    if isinstance(seed_start, bool) or not isinstance(seed_start, int) or seed_start < 1:
        raise UserError(f"seed_start= must be an integer of at least 1 (got {seed_start!r})")
    slab = None
    if spec is not None:
        from shakerdeck.specification.schema import load_spec

        slab = load_spec(spec)
        if slab.system.dimension != 3:
            raise UserError(f"spec={os.fspath(spec)!r}: case 8 needs a 3D spec ([system] dimension = 3)")
        if cases is not None and 8 not in cases:
            raise UserError("spec= is used by case 8 only: add 8 to cases=")
    say = (lambda msg: print(msg, file=sys.stderr, flush=True)) if progress else None
    return suite.run_suite(
        quick=quick, cases=list(cases) if cases is not None else None, progress=say, seed_start=seed_start, spec=slab
    )


@api_call
def restitution(
    gamma_n: float,
    velocity: float,
    *,
    radius: float | None = None,
    radii: tuple[float, float] | None = None,
    shape: str = "sphere",
    limit_damping: bool = False,
    y_reduced: float = 1e8,
    density: float = 2.0,
    steps_per_contact: int = 2000,
) -> dict[str, Any]:
    """ε of a head-on collision from theory (series, Padé), the reference integrator and LAMMPS with the plugin.

    Parameters
    ----------
    gamma_n : float
        Normal damping γ_n = B·Y/(1−ν²), dyn·s/cm².
    velocity : float
        Normal impact speed (relative), cm/s.
    radius : float, optional
        Radius of both particles, cm (default 1).
    radii : (float, float), optional
        The two radii, cm (instead of ``radius``).
    shape : {"sphere", "disc"}
        Mass model: sphere 4/3 π r³ ρ, I = 2/5 m r²; disc π r² ρ, I = 1/2 m r².
    limit_damping : bool
        Clamp the normal force at >= 0 (the Padé form's assumption); False: eq. (1) literally.
    y_reduced, density : float
        Y/(1−ν²) in dyn/cm², density in g/cm³.
    steps_per_contact : int
        Time steps per Hertz contact time in both engines.

    Returns
    -------
    dict
        ``theory_series``, ``theory_pade``, ``reference``, ``lammps`` (ε), ``eta`` (1 − ε², LAMMPS),
        ``v_star``, ``B``, ``r_eff``, ``m_eff``, ``contact_time``, ``contact_time_hertz`` and the inputs.
    """
    from shakerdeck.validation.two_body import restitution_report

    if radius is not None and radii is not None:
        raise UserError("give radius= or radii=, not both")
    if shape not in ("sphere", "disc"):
        raise UserError(f"shape= must be 'sphere' or 'disc' (got {shape!r})")
    for name, value in (("gamma_n", gamma_n), ("velocity", velocity)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise UserError(f"{name}= must be a finite number (got {value!r})")
    if radii is not None:
        pair = (float(radii[0]), float(radii[1]))
    else:
        r = 1.0 if radius is None else float(radius)
        pair = (r, r)
    return restitution_report(
        float(gamma_n), float(velocity), pair, shape, limit_damping, y_reduced, density, steps_per_contact
    )


def plugin_path() -> Path:
    """Absolute path of the compiled LAMMPS plugin (``plugin load`` it in a hand-written deck); a
    :class:`UserError` if it is not built (``$SHAKERDECK_PLUGIN`` overrides the installed one).

    Examples
    --------
    >>> import shakerdeck as sd
    >>> sd.plugin_path().name
    'gran_hertz_viscoelasticplugin.so'
    """
    from shakerdeck.plugins import plugin_path as installed

    return installed()
