"""The one rule for a transition along γ_n: where a property of the points, ordered by decreasing γ_n, first
turns to a given value. ``transitions.json`` (:mod:`shakerdeck.campaigns.summary`) and the reproduction's claims
(:mod:`shakerdeck.reproduction.transitions`, :mod:`shakerdeck.reproduction.claims`) both locate transitions with it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


def first_change(gammas: Sequence[float] | np.ndarray, flags: Sequence[bool] | np.ndarray, becomes: bool) -> dict:
    """Where ``flags`` (ordered by decreasing ``gammas``) first turn to ``becomes``; as in transitions.json.

    ``gamma_n`` is the geometric mean of the bracketing points, ``between`` the two points ``[higher, lower]``;
    ``status`` is ``found``, ``already_at_highest_gamma_n``, ``not_found`` or ``no_data``.
    """
    if len(flags) == 0:
        return {"status": "no_data", "gamma_n": None, "between": None}
    if flags[0] == becomes:
        return {"status": "already_at_highest_gamma_n", "gamma_n": None, "between": None}
    for i in range(1, len(flags)):
        if flags[i] == becomes and flags[i - 1] != becomes:
            hi, lo = float(gammas[i - 1]), float(gammas[i])
            return {"status": "found", "gamma_n": math.sqrt(hi * lo), "between": [hi, lo]}
    return {"status": "not_found", "gamma_n": None, "between": None}
