"""Which frames of a dump a movie shows: ``--cycles A:B`` (drive cycles since the shake start, half-open),
``--every K`` (every K-th of those), ``--frame T`` (the frame nearest to time T, s since the shake start)."""

from __future__ import annotations

import math

import numpy as np

from shakerdeck.errors import UserError


def parse_cycles(text: str | None) -> tuple[float, float]:
    """``"A:B"``, ``"A:"`` or ``":B"`` → (A, B) in drive cycles (missing ends: ±inf); ``None`` → everything.

    Raises
    ------
    UserError
        Not of that form, not numbers, negative, or A >= B.
    """
    if text is None:
        return -math.inf, math.inf
    parts = text.split(":")
    if len(parts) != 2:
        raise UserError(f"--cycles must be A:B (drive cycles since the shake start, e.g. 20:25), got {text!r}")
    try:
        lo = float(parts[0]) if parts[0].strip() else -math.inf
        hi = float(parts[1]) if parts[1].strip() else math.inf
    except ValueError:
        raise UserError(f"--cycles must be A:B with numbers A < B (e.g. 20:25), got {text!r}") from None
    if math.isnan(lo) or math.isnan(hi) or lo < 0 or hi <= lo:
        raise UserError(f"--cycles must be A:B with 0 <= A < B (e.g. 20:25), got {text!r}")
    return lo, hi


def select_frames(cycles_of_frames: np.ndarray, cycles: str | None = None, every: int = 1) -> np.ndarray:
    """Indices of the frames with A <= cycle < B, then every ``every``-th of them.

    Raises
    ------
    UserError
        ``every`` is not a positive integer, or no frame falls in the range.
    """
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise UserError(f"--every must be a positive integer (got {every!r})")
    lo, hi = parse_cycles(cycles)
    c = np.asarray(cycles_of_frames, dtype=float)
    picked = np.flatnonzero((c >= lo - 1e-9) & (c < hi - 1e-9))
    if picked.size == 0:
        raise UserError(
            f"--cycles {cycles}: no frame there; the dump holds cycles {c.min():.4g} to {c.max():.4g} "
            "since the shake start"
        )
    return picked[::every]


def nearest_frame(times: np.ndarray, t: float) -> int:
    """Index of the frame nearest to time ``t`` (s since the shake start).

    Raises
    ------
    UserError
        ``t`` is not a finite number or lies more than one frame interval outside the dump's times.
    """
    times = np.asarray(times, dtype=float)
    if not isinstance(t, int | float) or not math.isfinite(t):
        raise UserError(f"--frame must be a time in s since the shake start (got {t!r})")
    gap = float(np.min(np.diff(times))) if len(times) > 1 else 0.0
    if t < times[0] - gap or t > times[-1] + gap:
        raise UserError(
            f"--frame {t:g}: no frame near that time; the dump holds t = {times[0]:.6g} to "
            f"{times[-1]:.6g} s since the shake start"
        )
    return int(np.argmin(np.abs(times - t)))
