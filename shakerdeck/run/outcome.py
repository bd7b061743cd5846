"""How a run ends: :class:`RunOutcome`, the engine's own errors (one line, LAMMPS's message) and
cancellation by SIGTERM or SIGINT."""

from __future__ import annotations

import contextlib
import re
import signal
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass
class RunOutcome:
    """How a run ended."""

    state: str                  # done | failed | cancelled
    reason: str | None
    exit_code: int
    rundir: Path
    steps_done: int = 0
    lost_atoms: int | None = None
    escaped_grains: int | None = None
    wall_seconds: float = 0.0


class EngineError(Exception):
    """The engine aborted; the message is LAMMPS's (or LIGGGHTS's, or the reference engine's) own, one line."""


class CancelledError(Exception):
    """SIGTERM (or SIGINT in a subprocess driver)."""


def lammps_message(text: str) -> str:
    """LAMMPS's own error in one line: the first ``ERROR`` line without its source location."""
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    pick = next((ln for ln in lines if ln.startswith("ERROR")), lines[0] if lines else "unknown LAMMPS error")
    return re.sub(r"\s*\([\w./-]*\.(?:cpp|h|c):\d+\)\s*$", "", pick)


@contextlib.contextmanager
def sigterm_cancels() -> Iterator[None]:
    """Turn SIGTERM into :class:`CancelledError` while running (main thread only)."""
    def handler(signum: int, frame: Any) -> None:
        raise CancelledError(f"terminated by signal {signum}")
    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
