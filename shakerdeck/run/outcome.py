"""How a run ends: :class:`RunOutcome`, the engine's own errors (one line, LAMMPS's message) and
cancellation by SIGTERM or SIGINT.

Python runs signal handlers only between bytecodes, so a signal that arrives while LAMMPS is inside one long
call (a huge ``run``, a ``read_restart`` stuck on a bad file) would wait for that call to return.
:func:`sigterm_cancels` with ``on_stuck`` therefore watches for signals from a thread (the interpreter's wakeup
fd): if the handler has not run ``grace`` seconds after a SIGINT or SIGTERM, ``on_stuck(signum)`` records the
cancellation and the process exits with 130.
"""

from __future__ import annotations

import contextlib
import os
import re
import select
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass
class RunOutcome:
    """How a run ended."""

    state: str  # done | failed | cancelled
    reason: str | None
    exit_code: int
    rundir: Path
    steps_done: int = 0
    lost_atoms: int | None = None
    escaped_grains: int | None = None
    wall_seconds: float = 0.0
    status_note: str | None = None  # set when status.json could not be written: what it still says


class EngineError(Exception):
    """The engine aborted; the message is LAMMPS's (or LIGGGHTS's, or the reference engine's) own, one line."""


class CancelledError(Exception):
    """SIGTERM (or SIGINT in a subprocess driver)."""


def lammps_message(text: str) -> str:
    """LAMMPS's own error in one line: the first ``ERROR`` line without its source location."""
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    pick = next((ln for ln in lines if ln.startswith("ERROR")), lines[0] if lines else "unknown LAMMPS error")
    return re.sub(r"\s*\([\w./-]*\.(?:cpp|h|c):\d+\)\s*$", "", pick)


STUCK_GRACE = 2.0  # s a signal may wait for the main thread before the watchdog exits the process (a chunk
#                     cut off loses nothing a handled signal would keep: its restart comes after it)


class _Watchdog:
    """A thread that sees every signal through the wakeup fd and calls ``on_stuck`` if no handler ran in time."""

    def __init__(self, on_stuck: Callable[[int], None], grace: float) -> None:
        self.on_stuck, self.grace = on_stuck, grace
        self.handled = threading.Event()
        self._stop = threading.Event()
        self._sig_r, self._sig_w = os.pipe()
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._sig_w, False)
        self._old_fd = signal.set_wakeup_fd(self._sig_w, warn_on_full_buffer=False)
        self._thread = threading.Thread(target=self._watch, name="shakerdeck-signal-watchdog", daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._sig_r, self._wake_r], [], [])
            if self._wake_r in ready:
                return
            signums = [b for b in os.read(self._sig_r, 64) if b in (signal.SIGINT, signal.SIGTERM)]
            if not signums:
                continue
            if self.handled.wait(self.grace) or self._stop.is_set():
                self.handled.clear()  # set by the handler (before or after this thread saw the signal)
                continue
            with contextlib.suppress(Exception):
                self.on_stuck(signums[-1])
            os._exit(130)

    def close(self) -> None:
        self._stop.set()
        os.write(self._wake_w, b"x")
        signal.set_wakeup_fd(self._old_fd)
        self._thread.join()
        for fd in (self._sig_r, self._sig_w, self._wake_r, self._wake_w):
            os.close(fd)


@contextlib.contextmanager
def sigterm_cancels(on_stuck: Callable[[int], None] | None = None, grace: float = STUCK_GRACE) -> Iterator[None]:
    """Turn SIGTERM into :class:`CancelledError` while running (main thread only).

    With ``on_stuck``: if a SIGINT or SIGTERM is not handled within ``grace`` seconds (the main thread is stuck
    inside the engine), call ``on_stuck(signum)`` from a watchdog thread and exit the process with status 130.
    """
    watchdog: _Watchdog | None = None

    def handler(signum: int, frame: Any) -> None:
        if watchdog is not None:
            watchdog.handled.set()
        raise CancelledError(f"terminated by signal {signum}")

    def on_int(signum: int, frame: Any) -> None:
        if watchdog is not None:
            watchdog.handled.set()
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    old_int = signal.getsignal(signal.SIGINT)
    if on_stuck is not None:
        if old_int is signal.default_int_handler:  # leave an ignored SIGINT (background job) ignored
            signal.signal(signal.SIGINT, on_int)
        watchdog = _Watchdog(on_stuck, grace)
    try:
        yield
    finally:
        if watchdog is not None:
            watchdog.close()
            signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old)


@contextlib.contextmanager
def deferred_signals(
    on_stuck: Callable[[int], None] | None = None, grace: float = STUCK_GRACE
) -> Iterator[Callable[[], None]]:
    """Note SIGINT and SIGTERM while compiled code runs; yields ``check()``, which raises the first one noted.

    For engines whose inner loop is compiled (the reference engine's numba kernels): a Python handler that
    raises inside such a call leaves an exception the compiled code cannot propagate (numba turns it into a
    ``SystemError``), so the handler only records the signal, and ``check()`` — called between two compiled calls,
    where the run can be continued — raises :class:`KeyboardInterrupt` (SIGINT) or :class:`CancelledError`
    (SIGTERM). An ignored SIGINT (a background job) stays ignored. ``on_stuck`` and ``grace`` as in
    :func:`sigterm_cancels`: a signal that ``check()`` has not acted on within ``grace`` s (one compiled call
    holds the main thread; the call must release the GIL for the watchdog's thread to run) stops the process
    with 130.
    """
    pending: list[int] = []
    watchdog: _Watchdog | None = None

    def note(signum: int, frame: Any) -> None:
        pending.append(signum)

    def check() -> None:
        if pending:
            if watchdog is not None:  # acted on: the watchdog waits for this, not for the note
                watchdog.handled.set()
            signum = pending[0]
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            raise CancelledError(f"terminated by signal {signum}")

    try:
        old_term = signal.signal(signal.SIGTERM, note)
    except ValueError:  # not the main thread: signals are not ours to handle
        yield check
        return
    old_int = signal.getsignal(signal.SIGINT)
    if old_int is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, note)
    if on_stuck is not None:
        watchdog = _Watchdog(on_stuck, grace)
    try:
        yield check
    finally:
        if watchdog is not None:
            watchdog.close()
        if old_int is not None:
            signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
