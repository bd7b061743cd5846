"""Verdicts: ``agrees``, ``disagrees`` or ``inconclusive``, with the measured value and the files behind it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

AGREES, DISAGREES, INCONCLUSIVE = "agrees", "disagrees", "inconclusive"


@dataclass(frozen=True)
class Verdict:
    """What a rule found: the measured value (text), the verdict, and the files or run folders behind it."""

    value: str
    verdict: str
    sources: tuple[str, ...] = ()


def combine(verdicts: Sequence[str]) -> str:
    """One verdict from several readings: the common one if all agree on it, else inconclusive."""
    return verdicts[0] if verdicts and all(v == verdicts[0] for v in verdicts) else INCONCLUSIVE
