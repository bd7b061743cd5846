"""Gear six-value predictor-corrector (Gear 1971; Allen & Tildesley, *Computer Simulation of Liquids*).

State is kept as *scaled* derivatives ``r[i, k, d] = dt^k/k! · d^k x_{i,d}/dt^k``, k = 0..5, in an array of
shape (n, 6, 3) (atom, derivative, component). The predictor is the Taylor (Pascal-triangle) step; the
corrector adds ``c[k] · Δ`` where Δ is the mismatch between the derivative the equations of motion give at
the predicted state and the predicted one.

* second-order equations (translation, forces that depend on velocity): Δ = dt²/2 · a − r[2],
  c = 3/16, 251/360, 1, 11/18, 1/6, 1/60;
* first-order equations (rotation, ω̇ = τ/I): Δ = dt · ω̇ − r[1], c = 95/288, 1, 25/24, 35/72, 5/48, 1/120.

"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

GEAR2 = np.array([3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0])
GEAR1 = np.array([95.0 / 288.0, 1.0, 25.0 / 24.0, 35.0 / 72.0, 5.0 / 48.0, 1.0 / 120.0])


@njit(cache=True, inline="always")
def predict(r, i, d):
    """Taylor-predict the six scaled derivatives of component d of atom i in place."""
    r0 = r[i, 0, d]
    r1 = r[i, 1, d]
    r2 = r[i, 2, d]
    r3 = r[i, 3, d]
    r4 = r[i, 4, d]
    r5 = r[i, 5, d]
    r[i, 0, d] = r0 + r1 + r2 + r3 + r4 + r5
    r[i, 1, d] = r1 + 2.0 * r2 + 3.0 * r3 + 4.0 * r4 + 5.0 * r5
    r[i, 2, d] = r2 + 3.0 * r3 + 6.0 * r4 + 10.0 * r5
    r[i, 3, d] = r3 + 4.0 * r4 + 10.0 * r5
    r[i, 4, d] = r4 + 5.0 * r5


TINY = 1e-280  # scaled derivatives below this are set to zero: decaying ones would become denormal numbers,
# which cost the CPU a hundred times a normal operation (free-flying grains have decaying higher derivatives)


@njit(cache=True, inline="always")
def correct(r, i, d, delta, c):
    """Add ``c[k] · delta`` to the scaled derivatives of component d of atom i (tiny values flushed to 0)."""
    for k in range(6):
        v = r[i, k, d] + c[k] * delta
        r[i, k, d] = v if abs(v) > TINY else 0.0


def scaled_state(derivatives: np.ndarray, dt: float) -> np.ndarray:
    """Scale true derivatives ``d^k x/dt^k`` (shape (6, ...)) to Gear's ``dt^k/k! d^k x/dt^k``."""
    fact = np.array([1.0, 1.0, 2.0, 6.0, 24.0, 120.0])
    scale = dt ** np.arange(6) / fact
    return derivatives * scale.reshape((6,) + (1,) * (derivatives.ndim - 1))


def solve_second_order(
    accel: Callable[[float, float, float], float], derivatives: np.ndarray, dt: float, nsteps: int
) -> np.ndarray:
    """Integrate one scalar x'' = accel(t, x, v) with the Gear kernels; returns x at every step (incl. 0).

    ``derivatives`` are x, x', …, x⁽⁵⁾ at t = 0 (higher ones may be zero). Used by the tests to measure the
    order of the very kernels the particle integrator runs.
    """
    r = np.zeros((1, 6, 3))
    r[0, :, 0] = scaled_state(np.asarray(derivatives, dtype=float), dt)
    out = np.empty(nsteps + 1)
    out[0] = r[0, 0, 0]
    for n in range(nsteps):
        predict(r, 0, 0)
        a = accel((n + 1) * dt, r[0, 0, 0], r[0, 1, 0] / dt)
        correct(r, 0, 0, 0.5 * dt * dt * a - r[0, 2, 0], GEAR2)
        out[n + 1] = r[0, 0, 0]
    return out


def solve_first_order(
    rate: Callable[[float, float], float], derivatives: np.ndarray, dt: float, nsteps: int
) -> np.ndarray:
    """Integrate one scalar w' = rate(t, w) with the first-order Gear kernels; returns w at every step."""
    r = np.zeros((1, 6, 3))
    r[0, :, 0] = scaled_state(np.asarray(derivatives, dtype=float), dt)
    out = np.empty(nsteps + 1)
    out[0] = r[0, 0, 0]
    for n in range(nsteps):
        predict(r, 0, 0)
        g = rate((n + 1) * dt, r[0, 0, 0])
        correct(r, 0, 0, dt * g - r[0, 1, 0], GEAR1)
        out[n + 1] = r[0, 0, 0]
    return out
