"""Per-particle quantities shared by every stage (cgs)."""

from __future__ import annotations

import math

import numpy as np

MASS_MODELS = ("sphere", "disc")


def particle_mass(radius: float | np.ndarray, density: float | np.ndarray, mass_model: str) -> float | np.ndarray:
    """Mass (g) of radius r (cm): sphere 4/3 π r³ ρ (the paper's spheres, also in 2D), disc π r² ρ (ρ per area)."""
    if mass_model == "sphere":
        return 4.0 / 3.0 * math.pi * radius**3 * density
    if mass_model == "disc":
        return math.pi * radius**2 * density
    raise ValueError(f"mass_model must be one of {', '.join(MASS_MODELS)}, not {mass_model!r}")
