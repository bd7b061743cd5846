"""Restitution theory of viscoelastic spheres (formulas only, no LAMMPS; cgs units).

Normal force of the paper's eq. (1): F = Y/(1-ν²) √R_eff (2/3 ξ^{3/2} + B √ξ dξ/dt). With
``y_reduced`` = Y/(1-ν²) (dyn/cm²), effective radius ``r_eff`` (cm), effective mass ``m_eff`` (g), dissipative
constant ``B`` (s) and impact speed ``v`` (cm/s) (Schwager & Pöschel 1998, 2008; Müller & Pöschel 2011):

* ρ = 2 y_reduced √R_eff / 3, β = (3/2) B (ρ/m_eff)^{2/5}, v* = β^{1/2} v^{1/10};
* series ε = 1 - C₁ β v^{1/5} + C₂ β² v^{2/5} - …, C₁ = 1.15344, C₂ = 0.79826;
* Padé [3/6] approximant in v*, valid at all v* for contacts that end when the force vanishes;
* Hertz contact time t_c = 2.87 (m_eff² / (R_eff E*² v))^{1/5}, E* = y_reduced / 2 (in model/contact.py,
  re-exported here).

All functions accept numpy arrays and broadcast.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from shakerdeck.model.contact import HERTZ_TIME_FACTOR, hertz_contact_time

__all__ = [
    "HERTZ_TIME_FACTOR",
    "beta",
    "epsilon_pade",
    "epsilon_series",
    "eta_from_epsilon",
    "hertz_contact_time",
    "v_star",
]

C1 = 1.15344
C2 = 0.79826
PADE_NUMERATOR = (1.0, 1.07232, 0.574198, 0.141552)
PADE_DENOMINATOR = (1.0, 1.07232, 1.72765, 1.37842, 1.19449, 0.467273, 0.235585)


def beta(B: ArrayLike, r_eff: ArrayLike, m_eff: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """β = (3/2) B (ρ/m_eff)^{2/5} with ρ = 2 y_reduced √R_eff / 3 (units s^{1/5}·cm^{-1/5})."""
    rho = 2.0 * np.asarray(y_reduced, float) * np.sqrt(np.asarray(r_eff, float)) / 3.0
    return 1.5 * np.asarray(B, float) * (rho / np.asarray(m_eff, float)) ** 0.4


def v_star(B: ArrayLike, v: ArrayLike, r_eff: ArrayLike, m_eff: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """Dimensionless impact velocity v* = β^{1/2} v^{1/10}."""
    return np.sqrt(beta(B, r_eff, m_eff, y_reduced)) * np.asarray(v, float) ** 0.1


def epsilon_series(B: ArrayLike, v: ArrayLike, r_eff: ArrayLike, m_eff: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """Coefficient of normal restitution to second order: ε = 1 - C₁ β v^{1/5} + C₂ β² v^{2/5}.

    Valid for small v* only (B in s, v in cm/s, r_eff in cm, m_eff in g, y_reduced in dyn/cm²).
    """
    x = beta(B, r_eff, m_eff, y_reduced) * np.asarray(v, float) ** 0.2
    return 1.0 - C1 * x + C2 * x**2


def epsilon_pade(B: ArrayLike, v: ArrayLike, r_eff: ArrayLike, m_eff: ArrayLike, y_reduced: ArrayLike) -> np.ndarray:
    """Coefficient of normal restitution from the [3/6] Padé approximant in v* (all v*).

    For contacts that end when the total normal force vanishes (no attraction, ``limit_damping``).
    """
    s = v_star(B, v, r_eff, m_eff, y_reduced)
    num = np.polynomial.polynomial.polyval(s, PADE_NUMERATOR)
    den = np.polynomial.polynomial.polyval(s, PADE_DENOMINATOR)
    return num / den


def eta_from_epsilon(eps: ArrayLike) -> np.ndarray:
    """Relative energy loss of the normal relative motion in one collision, η = 1 - ε²."""
    return 1.0 - np.asarray(eps, float) ** 2
