"""Run a run directory: LAMMPS in-process (serial) or ``mpiexec -n N lmp``, LIGGGHTS, or the reference integrator.

The engines are entries of :data:`ENGINE_TABLE`. Every ``run N`` of the deck is executed as chunks of ``run n``
(one drive cycle each by default, :mod:`shakerdeck.run.plan`); restart files ``restart/restart.<step>`` (with a
JSON side file saying where in the deck they belong) are written at chunk boundaries. ``resume=True`` replaces
the deck's system block by ``read_restart``, skips finished runs, shortens the current one and trims dump
frames past the restart step, so that in serial the final state is bit-identical to an uninterrupted run.
``status.json`` goes ``running`` → ``done`` | ``failed`` | ``cancelled``.

Failures: the engine's own errors (LAMMPS's ``ERROR``, an engine process that dies) and OSError (a full disk,
an unwritable file, while preparing or running) make a failed run with a one-line reason; a :class:`UserError`
and any other exception (a shakerdeck bug) propagate, after ``status.json`` says ``failed``. Where
``status.json`` itself cannot be written, :attr:`RunOutcome.status_note` says what it still holds. ``--resume``
starts from the newest restart that matches its side file's size and checksum (damaged newer ones are skipped
with a warning), and a SIGINT or SIGTERM that LAMMPS does not let through within a few seconds still cancels the
run (:func:`shakerdeck.run.outcome.sigterm_cancels`).
"""

from __future__ import annotations

import contextlib
import functools
import shutil
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.errors import UserError
from shakerdeck.run.external import liggghts_command, lmp_command, run_external
from shakerdeck.run.inprocess import run_in_process
from shakerdeck.run.job import Driver, Job
from shakerdeck.run.outcome import CancelledError, EngineError, RunOutcome, sigterm_cancels
from shakerdeck.run.plan import build_actions, read_plan
from shakerdeck.run.progress import Progress
from shakerdeck.run.reference_driver import run_reference
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.consistency import check_deck
from shakerdeck.rundir.dumps import FINAL_DUMP, finish_dumps, prepare_dumps
from shakerdeck.rundir.manifest import MANIFEST_FILE
from shakerdeck.rundir.restarts import RESTART_DIR, RestartPoint, newest_intact
from shakerdeck.rundir.status import STATUS_FILE, read_status, run_lock, write_status

__all__ = ["ENGINES", "ENGINE_TABLE", "Engine", "RunOutcome", "find_deck", "run_rundir"]


@dataclass(frozen=True)
class Engine:
    """One engine: the deck it runs and its drivers.

    ``whole`` engines run a run directory on their own (no chunked deck, no restarts); the others execute the
    planned actions with ``serial`` (np = 1) or ``parallel`` (np > 1).
    """

    deck: str | None = None
    serial: Driver | None = None
    parallel: Driver | None = None
    whole: Callable[[Path, int, bool, bool], RunOutcome] | None = None


_LMP = functools.partial(run_external, command=lmp_command)
_LIGGGHTS = functools.partial(run_external, command=liggghts_command)

ENGINE_TABLE: dict[str, Engine] = {
    "lammps": Engine(deck="in.lammps", serial=run_in_process, parallel=_LMP),
    "liggghts": Engine(deck="in.liggghts", serial=_LIGGGHTS, parallel=_LIGGGHTS),
    "reference": Engine(whole=run_reference),
}
ENGINES = tuple(ENGINE_TABLE)


def find_deck(rundir: Path, settings: Settings, engine: str) -> Path:
    """The deck of ``rundir`` for ``engine``: the manifest's deck unless it is another engine's, else the
    engine's default name."""
    want = ENGINE_TABLE[engine].deck
    others = {e.deck for name, e in ENGINE_TABLE.items() if name != engine and e.deck}
    for name in ([settings.deck] if settings.deck else []) + [want]:
        if name and (rundir / name).is_file():
            if name in others:
                break
            return rundir / name
    raise UserError(
        f"{rundir} has no {want} for engine {engine}; regenerate it with "
        f"`shakerdeck generate SPEC -o {rundir} --engine {engine}` or pick the engine it was made for"
    )


def _deck_if_any(rundir: Path, settings: Settings, engine: str) -> Path | None:
    """The engine's deck (:func:`find_deck`), ``None`` where there is none (the run then refuses it itself)."""
    try:
        return find_deck(rundir, settings, engine)
    except UserError:
        return None


def require_folder(rundir: Path) -> None:
    """A :class:`UserError` unless ``rundir`` is an existing folder (a missing one and a file say so)."""
    if not rundir.exists():
        raise UserError(f"run directory {rundir} does not exist; create it with `shakerdeck generate SPEC -o DIR`")
    if not rundir.is_dir():
        raise UserError(f"{rundir} is a file, not a run directory; give the folder `shakerdeck generate` made")


def run_rundir(
    rundir: str | Path,
    *,
    np: int = 1,
    resume: bool = False,
    engine: str | None = None,
    force: bool = False,
    progress: bool = True,
    chunk_steps: int | None = None,
    restart_every_chunks: int | None = None,
) -> RunOutcome:
    """Run (or resume) the run directory ``rundir``.

    Parameters
    ----------
    np
        MPI ranks; 1 runs LAMMPS in-process, more run ``mpiexec -n np lmp`` (LIGGGHTS: ``mpirun``).
    resume
        Continue from the last restart file (after any interruption, ``kill -9`` included).
    engine
        ``lammps``, ``liggghts`` or ``reference``; default: with ``resume``, the engine of the interrupted run
        (``status.json``), else the one of ``manifest.json``.
    force
        Start over even if the run is done or was interrupted.
    progress
        Show a tqdm bar on stderr.
    chunk_steps, restart_every_chunks
        Override the chunk length (default: one drive cycle) and how many chunks lie between restart files
        (default: ``restart_every_cycles`` of the spec).

    Returns
    -------
    RunOutcome
        ``exit_code`` 0 (done), 1 (failed: the engine's own message in ``reason``) or 130 (cancelled).

    Raises
    ------
    UserError
        Bad arguments, a missing run directory or deck, a state that forbids the request (a folder without
        ``status.json`` that holds a run's outputs needs ``resume`` or ``force``), or a deck that contradicts
        its manifest (:func:`shakerdeck.rundir.consistency.check_deck`).
    """
    rundir = Path(rundir).resolve()  # LAMMPS runs with the run directory as its working directory
    require_folder(rundir)
    decks = [e.deck for e in ENGINE_TABLE.values() if e.deck]
    if not (rundir / MANIFEST_FILE).is_file() and not any((rundir / d).is_file() for d in decks):
        raise UserError(
            f"{rundir} is not a run directory (no {MANIFEST_FILE}, no {' or '.join(decks)}); create "
            "one with `shakerdeck generate SPEC -o DIR`"
        )
    if isinstance(np, bool) or not isinstance(np, int):
        raise UserError(f"--np must be a whole number of MPI ranks (got {type(np).__name__} {np!r})")
    if np < 1:
        raise UserError(f"--np must be at least 1 (got {np})")
    if resume and force:
        raise UserError("--resume and --force exclude each other: --resume continues, --force starts over")
    settings = Settings.from_rundir(rundir)
    engine = engine or _interrupted_engine(rundir, resume) or settings.engine
    if engine not in ENGINE_TABLE:
        raise UserError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if chunk_steps is not None:
        if chunk_steps < 1:
            raise UserError(f"chunk_steps must be at least 1 (got {chunk_steps})")
        settings.chunk_steps = chunk_steps
    if restart_every_chunks is not None:
        settings.restart_every_chunks = max(1, restart_every_chunks)
    kind = ENGINE_TABLE[engine]

    with run_lock(rundir):
        state = read_status(rundir).get("state")
        if not (rundir / STATUS_FILE).is_file() and not (resume or force):
            _refuse_unrecorded_work(rundir)
        if state == "done" and not force:
            if resume:
                return RunOutcome("done", "already done; nothing to resume", 0, rundir)
            raise UserError(f"{rundir} is already done; use --force to run it again from the start")
        if state in ("running", "cancelled") and not (resume or force):
            raise UserError(
                f"{rundir} was interrupted (state {state}); continue it with --resume or start over with --force"
            )
        check_deck(rundir, settings.manifest, None if kind.deck is None else _deck_if_any(rundir, settings, engine))
        _warn_other_host(rundir, resume)
        if kind.whole is not None:
            return kind.whole(rundir, np, resume, progress)
        driver = kind.serial if np == 1 else kind.parallel
        if driver is None:
            raise UserError(f"engine {engine} cannot run with --np {np}")
        try:
            job = _plan_job(rundir, settings, engine, np, resume, progress)
        except OSError as exc:
            reason = _os_reason(exc)
            return RunOutcome("failed", reason, 1, rundir, status_note=_mark_failed(rundir, engine, reason))
        return _execute(job, driver)


def unrecorded_work(rundir: Path) -> list[str]:
    """What a run left in ``rundir`` (dump files, ``final.dump``, restarts), as names relative to it."""
    found = sorted(str(p.relative_to(rundir)) for p in (rundir / "dumps").glob("*") if p.is_file())
    if (rundir / FINAL_DUMP).is_file():
        found.append(FINAL_DUMP)
    restarts = [p for p in (rundir / RESTART_DIR).glob("restart.*") if p.suffix != ".json"]
    if restarts:
        found.append(f"{len(restarts)} restart file{'s' if len(restarts) > 1 else ''} in {RESTART_DIR}/")
    return found


def _refuse_unrecorded_work(rundir: Path) -> None:
    """A plain run of a folder without ``status.json`` that holds a run's outputs would delete them: refuse."""
    found = unrecorded_work(rundir)
    if found:
        raise UserError(
            f"{rundir} has no {STATUS_FILE} but holds a run's outputs ({', '.join(found)}), which a "
            "fresh run would delete: continue from the newest restart with --resume, or start over "
            "with --force (deleting them)"
        )


def _interrupted_engine(rundir: Path, resume: bool) -> str | None:
    """With ``resume``, the engine an interrupted run (``running`` or ``cancelled``) was run with: ``--resume``
    continues it with that engine (e.g. ``run --engine reference``, Ctrl-C, ``run --resume``)."""
    if not resume:
        return None
    st = read_status(rundir)
    engine = st.get("engine")
    return engine if st.get("state") in ("running", "cancelled") and engine in ENGINE_TABLE else None


def _warn_other_host(rundir: Path, resume: bool) -> None:
    """A one-line warning when ``--resume`` takes over a folder whose ``status.json`` says ``running`` on another
    host: the lock cannot tell whether that run still goes there (a shared file system)."""
    st = read_status(rundir)
    host = st.get("host")
    if resume and st.get("state") == "running" and host and host != socket.gethostname():
        print(
            f"shakerdeck: warning: {rundir}: status.json says a run of it is going on host {host} (pid "
            f"{st.get('pid')}); if it still is, both now write this folder: stop one of them",
            file=sys.stderr,
        )


def _os_reason(exc: OSError) -> str:
    """An OSError in one line: ``OSError: [Errno 28] No space left on device: 'FILE'``."""
    return f"{type(exc).__name__}: {exc}".splitlines()[0]


def _mark_failed(rundir: Path, engine: str, reason: str) -> str | None:
    """Write ``failed`` into ``status.json``; if that cannot be done, say what the file still holds."""
    try:
        write_status(rundir, "failed", engine=engine, reason=reason)
    except OSError as exc:
        return _unwritten_note(rundir, exc)
    return None


def _unwritten_note(rundir: Path, exc: OSError) -> str:
    """``status.json could not be written (why); it still says 'STATE'``."""
    try:
        before = read_status(rundir).get("state")
    except UserError:
        before = "something unreadable"
    return f"status.json could not be written ({exc.strerror or exc}); it still says {before!r}"


def _plan_job(rundir: Path, settings: Settings, engine: str, np_: int, resume: bool, progress: bool) -> Job:
    """Read the deck, pick the restart point (resume) or clear old outputs (fresh), and plan the actions."""
    deck = find_deck(rundir, settings, engine)
    plan = read_plan(deck)
    for stray in [*rundir.glob(".status.json.*.tmp"), *(rundir / RESTART_DIR).glob(".restart.*.json.*.tmp")]:
        stray.unlink()  # left by a writer killed between its temporary file and the rename (we hold the lock)
    point: RestartPoint | None = None
    if resume:
        point = newest_intact(rundir)
        if point is not None:
            if point.deck_sha256 != plan.sha256:
                raise UserError(
                    f"{deck.name} changed since restart {point.file.name} was written; start over with --force"
                )
            if plan.system is None:
                raise UserError(
                    f"{deck} has no `# shakerdeck:system-begin/-end` markers, so it cannot be "
                    "resumed; start over with --force"
                )
    else:
        shutil.rmtree(rundir / RESTART_DIR, ignore_errors=True)
        with contextlib.suppress(FileNotFoundError):
            (rundir / FINAL_DUMP).unlink()
    (rundir / RESTART_DIR).mkdir(exist_ok=True)
    prepare_dumps(rundir, plan.commands, point)
    actions = build_actions(plan, settings, point)
    start_steps = plan.steps_before(point.run_index) + point.offset if point else 0
    prog = Progress(rundir, settings, plan, engine, np_, start_steps, progress, point.atoms_initial if point else None)
    if point is not None:
        prog.step = point.step
    return Job(rundir, plan, settings, actions, point, prog, engine, np_)


def _execute(job: Job, driver: Driver) -> RunOutcome:
    """Run ``job`` with ``driver`` and turn how it ended into a :class:`RunOutcome` and ``status.json``."""
    rundir, prog = job.rundir, job.progress
    t0 = time.monotonic()
    outcome: RunOutcome
    try:
        prog.status("running")
        with sigterm_cancels(on_stuck=functools.partial(_stuck, prog)):
            driver(job)
            finish_dumps(rundir, job.plan.commands)
        outcome = RunOutcome("done", None, 0, rundir)
    except (KeyboardInterrupt, CancelledError) as exc:
        reason = str(exc) if isinstance(exc, CancelledError) else "interrupted (SIGINT)"
        outcome = RunOutcome("cancelled", reason, 130, rundir)
    except EngineError as exc:
        reason = str(exc)
        if job.resume is not None and "restart" in reason.lower():
            reason += f" (reading {RESTART_DIR}/{job.resume.file.name})"
        outcome = RunOutcome("failed", reason, 1, rundir)
    except OSError as exc:
        outcome = RunOutcome("failed", _os_reason(exc), 1, rundir)
    except UserError:
        prog.close()
        prog.status("failed", "could not start the engine")
        raise
    except Exception as exc:  # a shakerdeck bug: mark the run failed so nothing looks complete, then propagate
        prog.close()
        prog.status("failed", f"internal error ({type(exc).__name__}: {exc}); see the traceback".splitlines()[0])
        raise
    finally:
        prog.close()
    outcome.steps_done = prog.steps_done
    outcome.lost_atoms, outcome.escaped_grains = prog.lost_atoms, prog.escaped
    outcome.wall_seconds = time.monotonic() - t0
    if outcome.state == "done" and prog.lost_atoms:
        outcome = RunOutcome(
            "failed",
            f"{prog.lost_atoms} atoms were lost",
            1,
            rundir,
            prog.steps_done,
            prog.lost_atoms,
            prog.escaped,
            outcome.wall_seconds,
        )
    if outcome.state == "done":
        prog.steps_done = job.plan.total_steps
    try:
        prog.status(outcome.state, outcome.reason)
    except OSError as exc:
        outcome.status_note = _unwritten_note(rundir, exc)
        if outcome.state == "done":  # nothing half-done may look complete
            outcome = RunOutcome(
                "failed",
                f"finished, but {outcome.status_note}",
                1,
                rundir,
                outcome.steps_done,
                outcome.lost_atoms,
                outcome.escaped_grains,
                outcome.wall_seconds,
                outcome.status_note,
            )
    return outcome


def _stuck(prog: Progress, signum: int) -> None:
    """Called from the signal watchdog when the engine holds the main thread: record the cancellation."""
    prog.close()
    reason = f"terminated by signal {signum} while the engine was busy (stopped by the watchdog)"
    print(
        f"shakerdeck: {prog.rundir}: cancelled ({reason}); continue with `shakerdeck run {prog.rundir} --resume`",
        file=sys.stderr,
        flush=True,
    )
    prog.status("cancelled", reason)
