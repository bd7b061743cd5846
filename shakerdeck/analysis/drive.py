"""The container's horizontal drive ``x_wall(t) = A sin(2π f t)``: frame times, wall position and velocity, drive
phase. Units cgs (cm, s, Hz)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from shakerdeck.errors import UserError


@dataclass(frozen=True)
class Drive:
    """The container's horizontal drive ``x_wall(t) = amplitude sin(2π frequency t)``.

    Parameters
    ----------
    frequency : float
        Hz.
    amplitude : float
        cm.
    timestep : float
        s per step.
    shake_start_step : int
        Step at which the drive phase is 0.
    """

    frequency: float
    amplitude: float
    timestep: float
    shake_start_step: int = 0

    def __post_init__(self) -> None:
        for name in ("frequency", "timestep"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise UserError(f"{name} must be a positive number (got {value!r}); pass --{name}")
        if not math.isfinite(self.amplitude) or self.amplitude < 0:
            raise UserError(f"amplitude must be a non-negative number (got {self.amplitude!r}); pass --amplitude")

    @property
    def period(self) -> float:
        """Drive period, s."""
        return 1.0 / self.frequency

    def time(self, step: int) -> float:
        """Time since the drive started, s."""
        return (step - self.shake_start_step) * self.timestep

    def wall_x(self, t: float) -> float:
        """Wall displacement at time ``t``, cm (0 before the drive starts, t < 0)."""
        if t < 0:
            return 0.0
        return self.amplitude * math.sin(2.0 * math.pi * self.frequency * t)

    def wall_velocity(self, t: float) -> float:
        """Wall velocity ``A ω cos(ω t)`` at time ``t``, cm/s (0 before the drive starts)."""
        if t < 0:
            return 0.0
        omega = 2.0 * math.pi * self.frequency
        return self.amplitude * omega * math.cos(omega * t)

    def phase(self, t: float) -> float:
        """Drive phase at time ``t`` as a fraction of the period, in [0, 1)."""
        cycles = t * self.frequency
        return float(cycles - math.floor(cycles))
