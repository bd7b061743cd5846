"""The Gear scheme's stability limits with damping, from its amplification matrix and from the kernels
themselves: the numbers the reference's sub-step rule (``spec/derived.py``) rests on.

One step of the six-value predictor-corrector on a linear equation is r ← (I + c eᵀ) P r (P the Pascal
predictor, c the corrector coefficients, eᵀ r the mismatch); the scheme is stable while the spectral radius of
that matrix stays below 1.
"""

from __future__ import annotations

from math import comb

import numpy as np
import pytest

from shakerdeck.reference.gear import GEAR1, GEAR2, solve_first_order, solve_second_order
from shakerdeck.specification.derived import GEAR_DAMPING_LIMIT

PASCAL = np.array([[comb(j, i) if j >= i else 0 for j in range(6)] for i in range(6)], float)


def radius_first_order(h: float) -> float:
    """Spectral radius of one step of ω̇ = −λω at h = λ dt (mismatch dt·ω̇ − r1 = −h r0 − r1)."""
    e = np.zeros(6)
    e[0], e[1] = -h, -1.0
    return float(max(abs(np.linalg.eigvals((np.eye(6) + np.outer(GEAR1, e)) @ PASCAL))))


def radius_second_order(h: float) -> float:
    """Spectral radius of one step of ẍ = −λẋ at h = λ dt (mismatch dt²/2·ẍ − r2 = −h/2 r1 − r2)."""
    e = np.zeros(6)
    e[1], e[2] = -0.5 * h, -1.0
    return float(max(abs(np.linalg.eigvals((np.eye(6) + np.outer(GEAR2, e)) @ PASCAL))))


def _limit(radius) -> float:
    lo, hi = 0.01, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radius(mid) <= 1.0 + 1e-12 else (lo, mid)
    return lo


def test_rotation_limit_is_0_0877_and_the_rule_stays_below_it():
    limit = _limit(radius_first_order)
    assert limit == pytest.approx(0.0877, abs=5e-4)
    assert limit > GEAR_DAMPING_LIMIT
    assert radius_first_order(0.05) == pytest.approx(np.exp(-0.05), rel=1e-3)  # accurate well inside


def test_translation_damping_limit_is_0_163():
    assert _limit(radius_second_order) == pytest.approx(0.163, abs=1e-3)


@pytest.mark.parametrize(("h", "grows"), [(0.08, False), (0.095, True), (0.126, True)])
def test_the_first_order_kernel_itself(h, grows):
    """The kernels the engine runs: a spin decaying at λ relaxes below the limit and grows above it (0.126 is a
    grain with three contacts at the paper's old two sub-steps)."""
    w = solve_first_order(lambda t, w: -w, np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0]), h, 2000)
    assert bool(abs(w[-1]) > 1.0) == grows
    if not grows:
        assert abs(w[-1]) < 1e-30


@pytest.mark.parametrize(("h", "grows"), [(0.15, False), (0.18, True)])
def test_the_second_order_kernel_itself(h, grows):
    x = solve_second_order(lambda t, x, v: -v, np.array([0.0, 1.0, -1.0, 1.0, -1.0, 1.0]), h, 3000)
    v_end = abs(x[-1] - x[-2]) / h
    assert bool(v_end > 1.0) == grows
