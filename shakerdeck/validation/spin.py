"""Spin relaxation in both engines: the checks that the Gear step's stability with shear damping holds in a bed.

* :func:`held_grain`: a grain (R = 1 cm, paper material) held by z fixed wall particles (R = 1 cm) with a small
  spin. For z ≥ 2 the partners sit evenly around it at a small overlap, so the forces cancel and only the spin
  relaxes, at λ = z γ_s m R²/I (each contact's viscous shear, eq. (3) with m_eff = m_grain, exerts −R γ_s m R ω);
  for z = 1 the grain rests on one partner under gravity and the slip of the contact point, v_x + R ω, relaxes at
  λ = γ_s (1 + m R²/I). Both engines must relax it monotonically to nothing (velocity Verlet does for λ dt < 1;
  the Gear scheme's rotation for λ dt < 0.0877, see :mod:`shakerdeck.specification.derived`): a step beyond the limit
  turns the decay into a growing period-2 oscillation, which the Coulomb cap then holds at a finite spin.
* :func:`bed_chatter`: a small bed settled under gravity and then watched step by step: the fraction of
  grain-steps whose ω changes sign three steps in a row (0 in a bed that integrates its spins stably).
cgs units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shakerdeck.validation.small_system import SmallSystem, open_engine, run_checked, small_box

RADIUS = 1.0
OVERLAP = 0.01  # cm: the held grain's overlap with each partner (z >= 2)
GRAVITY = 981.0
RELAX_TIMES = 12.0  # run for 12/λ: the exact decay is e^-12 = 6e-6


@dataclass
class Relaxation:
    """The monitored slip (cm/s) of a held grain: start, end, the longest run of sign changes from one step to
    the next, and the fitted decay rate (1/s)."""

    contacts: int
    engine: str
    rate_theory: float
    q0: float
    q_end: float
    sign_flips: int
    rate_fitted: float

    @property
    def ratio(self) -> float:
        """|q(end)| / |q(0)|."""
        return abs(self.q_end) / abs(self.q0)


def held_rate(contacts: int, gamma_s: float = 1e3, spin_ratio: float = 2.5) -> float:
    """λ (1/s) of :func:`held_grain` (see the module docstring)."""
    return gamma_s * (1.0 + spin_ratio) if contacts == 1 else contacts * gamma_s * spin_ratio


def held_system(contacts: int, dt: float, omega0: float = 0.1, reference_substeps: int | None = None) -> SmallSystem:
    """The grain (atom 0) and its ``contacts`` fixed partners (see the module docstring)."""
    d = 2.0 * RADIUS
    if contacts == 1:
        # resting on one partner under gravity at the Hertz overlap of its weight
        m = 4.0 / 3.0 * math.pi * RADIUS**3 * 2.0
        xi = (m * GRAVITY / (1e8 * math.sqrt(RADIUS / 2.0) * 2.0 / 3.0)) ** (2.0 / 3.0)
        partners = [(0.0, -(d - xi))]
        gravity = GRAVITY
    else:
        angles = [2.0 * math.pi * k / contacts + math.pi / 2.0 for k in range(contacts)]
        partners = [((d - OVERLAP) * math.cos(a), (d - OVERLAP) * math.sin(a)) for a in angles]
        gravity = 0.0
    x = np.array([[0.0, 0.0, 0.0]] + [[px, py, 0.0] for px, py in partners])
    n = len(x)
    omega = np.zeros((n, 3))
    omega[0, 2] = omega0
    return SmallSystem(
        x=x,
        v=np.zeros((n, 3)),
        omega=omega,
        radius=np.full(n, RADIUS),
        is_wall=np.arange(n) > 0,
        dt=dt,
        gravity=gravity,
        reference_substeps=reference_substeps,
    )


def held_grain(
    contacts: int, engine: str, dt: float, reference_substeps: int | None = None, fault: dict[str, float] | None = None
) -> Relaxation:
    """Relax the held grain's slip for 12/λ in ``engine`` at step ``dt`` (s) (``fault`` as in
    :func:`shakerdeck.validation.small_system.open_engine`)."""
    rate = held_rate(contacts)
    system = held_system(contacts, dt, reference_substeps=reference_substeps)
    nsteps = max(10, math.ceil(RELAX_TIMES / (rate * dt)))
    runner = open_engine(system, engine, fault)
    q = []
    try:
        for _ in range(nsteps + 1):
            v = runner.velocities[0]
            w = runner.angular_velocities[0, 2]
            q.append(v[0] + RADIUS * w if contacts == 1 else RADIUS * w)
            runner.run(1)
    finally:
        runner.close()
    slip = np.array(q)
    flips = longest_flip_run(slip)
    t = np.arange(len(slip)) * dt
    use = (t > 2.0 / rate) & (t < 8.0 / rate) & (np.abs(slip) > 0)
    fitted = -float(np.polyfit(t[use], np.log(np.abs(slip[use])), 1)[0]) if use.sum() >= 3 else math.nan
    return Relaxation(contacts, engine, rate, float(slip[0]), float(slip[-1]), flips, fitted)


def longest_flip_run(q: np.ndarray) -> int:
    """The longest run of consecutive sign changes in the series ``q``."""
    flip = np.sign(q[1:]) * np.sign(q[:-1]) < 0
    best = run = 0
    for f in flip:
        run = run + 1 if f else 0
        best = max(best, run)
    return best


def chatter_fraction(omega: np.ndarray) -> float:
    """Fraction of grain-steps at which ω_z (array (steps, grains)) has changed sign at each of the last three
    steps (a period-2 oscillation), among grains that spin at all."""
    s = np.sign(omega)
    flip = s[1:] * s[:-1] < 0  # (steps-1, grains)
    three = flip[2:] & flip[1:-1] & flip[:-2]  # three flips in a row
    return float(three.mean()) if three.size else 0.0


def bed_chatter(
    engine: str,
    dt: float,
    *,
    n_grains: int = 50,
    width: float = 20.0,
    seed: int = 7,
    settle_time: float = 0.3,
    watch_steps: int = 200,
    reference_substeps: int | None = None,
    fault: dict[str, float] | None = None,
) -> float:
    """Settle a small bed (walls at rest) for ``settle_time`` s at step ``dt``, then watch ``watch_steps``
    steps: the :func:`chatter_fraction` of its grains' spins."""
    x, radius, is_wall = small_box(n_grains, width, seed)
    system = SmallSystem(
        x=x,
        v=np.zeros_like(x),
        radius=radius,
        is_wall=is_wall,
        dt=dt,
        gravity=GRAVITY,
        reference_substeps=reference_substeps,
    )
    runner = open_engine(system, engine, fault)
    grains = ~is_wall
    try:
        run_checked(runner, round(settle_time / dt))
        spins = []
        for _ in range(watch_steps):
            runner.run_own_steps(1)  # the reference's Gear steps: a period-2 mode hides at even sub-steps
            spins.append(runner.angular_velocities[grains, 2])
    finally:
        runner.close()
    return chatter_fraction(np.array(spins))
