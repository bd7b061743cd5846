"""``shakerdeck run --engine reference``: the in-house Gear integrator on a run directory, with ``status.json``
and a progress bar around it (serial, no restart files: ``--resume`` of an interrupted reference run starts it
over from ``initial.data``, so that a batch layer that resumes cancelled points still completes them)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.run.outcome import CancelledError, RunOutcome, sigterm_cancels
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.status import write_status


def run_reference(rundir: Path, np_: int, resume: bool, progress: bool) -> RunOutcome:
    """Run ``rundir`` with :func:`shakerdeck.reference.run_rundir`.

    Its own failures (lost grains, a non-finite state) and OSError make a failed run with a one-line reason;
    any other exception is a bug: the status is set to ``failed`` and the exception propagates.
    """
    if np_ != 1:
        raise UserError("the reference engine runs serially; drop --np")
    if resume:  # no restart files to continue from: the run starts over (run_rundir replaces the dumps)
        print(f"shakerdeck: {rundir}: the reference engine keeps no restart files; --resume starts it over",
              file=sys.stderr)
    # numba compiles on first use: import lazily
    from shakerdeck.reference import ReferenceRunError
    from shakerdeck.reference import run_rundir as reference_run

    settings = Settings.from_rundir(rundir)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(desc=f"reference {rundir.name}", unit="step", file=sys.stderr, mininterval=0.5)
    last: dict[str, Any] = {"done": 0, "total": None}

    def status(state: str, reason: str | None = None) -> None:
        write_status(rundir, state, engine="reference", reason=reason, cycles_done=settings.cycles(last["done"]),
                     step=last["done"], steps_done=last["done"], total_steps=last["total"], np=1)

    def report(done: int, total: int | None = None, *_: Any, **__: Any) -> None:
        if bar is not None:
            if total is not None and bar.total != total:
                bar.total = total
            bar.update(done - bar.n)
        last["done"], last["total"] = int(done), total
        status("running")

    status("running")
    t0 = time.monotonic()
    try:
        with sigterm_cancels():
            reference_run(rundir, progress=report)
        out = RunOutcome("done", None, 0, rundir)
    except (KeyboardInterrupt, CancelledError) as exc:
        out = RunOutcome("cancelled", str(exc) or "interrupted (SIGINT)", 130, rundir)
    except (ReferenceRunError, OSError) as exc:
        out = RunOutcome("failed", f"{type(exc).__name__}: {exc}".splitlines()[0], 1, rundir)
    except UserError:
        status("failed", "bad input")
        raise
    except Exception as exc:   # a shakerdeck bug: nothing half-done may look complete, then the traceback
        status("failed", f"internal error ({type(exc).__name__}); see the traceback")
        raise
    finally:
        if bar is not None:
            bar.close()
    out.wall_seconds = time.monotonic() - t0
    out.steps_done = int(last["done"])
    status(out.state, out.reason)
    return out
