"""``shakerdeck run --engine reference``: the in-house Gear integrator on a run directory, with ``status.json``
and a progress bar around it (serial).

Ctrl-C and SIGTERM are only noted while the compiled kernels run and act between two chunks
(:func:`shakerdeck.run.outcome.deferred_signals`): the run saves its state to ``restart/reference.npz`` and ends
``cancelled`` (exit 130); ``--resume`` continues from there bit-identically. An interrupted run that left no
checkpoint (``kill -9``, the watchdog) starts over from ``initial.data`` on ``--resume``, so that a batch layer
that resumes cancelled points still completes them."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.run.outcome import CancelledError, RunOutcome, deferred_signals
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.status import write_status


def run_reference(rundir: Path, np_: int, resume: bool, progress: bool) -> RunOutcome:
    """Run ``rundir`` with :func:`shakerdeck.reference.run_reference`.

    Its own failures (lost grains, a non-finite state) and OSError make a failed run with a one-line reason;
    any other exception is a bug: the status is set to ``failed`` and the exception propagates.
    """
    if np_ != 1:
        raise UserError("the reference engine runs serially; drop --np")
    # numba compiles on first use: import lazily
    from shakerdeck.reference import ReferenceRunError
    from shakerdeck.reference import run_reference as reference_run
    from shakerdeck.reference.rundir import CHECKPOINT

    if resume and not (rundir / CHECKPOINT).is_file():  # killed, not interrupted: nothing to continue from
        print(
            f"shakerdeck: {rundir}: no reference checkpoint ({CHECKPOINT}) to continue from; --resume starts it over",
            file=sys.stderr,
        )

    settings = Settings.from_rundir(rundir)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(desc=f"reference {rundir.name}", unit="step", file=sys.stderr, mininterval=0.5)
    last: dict[str, Any] = {"done": 0, "total": None, "written": -float("inf")}

    def status(state: str, reason: str | None = None) -> None:
        write_status(
            rundir,
            state,
            engine="reference",
            reason=reason,
            cycles_done=settings.cycles(last["done"]),
            step=last["done"],
            steps_done=last["done"],
            total_steps=last["total"],
            np=1,
        )

    def report(done: int, total: int | None = None, *_: Any, **__: Any) -> None:
        if bar is not None:
            if total is not None and bar.total != total:
                bar.total = total
            bar.update(done - bar.n)
        last["done"], last["total"] = int(done), total
        now = time.monotonic()
        if now - last["written"] >= STATUS_SECONDS:  # chunks are short: progress in status.json twice a second
            last["written"] = now
            status("running")

    def stuck(signum: int) -> None:  # from the watchdog: one chunk holds the main thread
        reason = f"terminated by signal {signum} while the engine was busy (stopped by the watchdog)"
        print(
            f"shakerdeck: {rundir}: cancelled ({reason}); `shakerdeck run {rundir} --resume` starts it over",
            file=sys.stderr,
            flush=True,
        )
        status("cancelled", reason)

    status("running")
    t0 = time.monotonic()
    try:
        with deferred_signals(on_stuck=stuck, grace=REFERENCE_GRACE) as pending:
            reference_run(rundir, progress=report, resume=resume, between=pending, chunk_steps=chunk_steps(rundir))
        out = RunOutcome("done", None, 0, rundir)
    except (KeyboardInterrupt, CancelledError) as exc:
        out = RunOutcome("cancelled", str(exc) or "interrupted (SIGINT)", 130, rundir)
    except (ReferenceRunError, OSError) as exc:
        out = RunOutcome("failed", f"{type(exc).__name__}: {exc}".splitlines()[0], 1, rundir)
    except UserError:
        status("failed", "bad input")
        raise
    except Exception as exc:  # a shakerdeck bug: nothing half-done may look complete, then the traceback
        status("failed", f"internal error ({type(exc).__name__}); see the traceback")
        raise
    finally:
        if bar is not None:
            bar.close()
    out.wall_seconds = time.monotonic() - t0
    out.steps_done = int(last["done"])
    status(out.state, out.reason)
    return out


#: a chunk of the reference engine lasts about this long (s), so that a signal acts soon after it comes
CHUNK_SECONDS = 0.25
#: s between two progress updates of ``status.json``
STATUS_SECONDS = 0.5
#: s a signal may wait for the chunk that holds it up before the watchdog stops the run (without a checkpoint:
#: ``--resume`` then starts over, so the grace is longer than LAMMPS's, whose restarts lose at most a chunk)
REFERENCE_GRACE = 10.0


def chunk_steps(rundir: Path) -> int:
    """Deck steps per chunk of the reference engine: about :data:`CHUNK_SECONDS` at its usual speed, at most
    2000 (the result does not depend on it)."""
    from shakerdeck.reference.rundir import estimate_seconds, load_plan

    plan = load_plan(rundir)
    steps = plan["settle_steps"] + plan["transient_steps"] + plan["average_steps"]
    seconds = estimate_seconds(rundir)
    if steps <= 0 or not seconds > 0:
        return 2000
    return int(max(1, min(2000, CHUNK_SECONDS * steps / seconds)))
