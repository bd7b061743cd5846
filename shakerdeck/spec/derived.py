"""Quantities derived once from a spec and recorded in the manifest (cgs units).

* ``B`` = γ_n / (Y/(1-ν²)) (s); ``omega`` = 2π f; ``period`` = 1/f.
* ``Gamma`` = A ω² / g; ``v_drive`` = A ω; ``froude_like`` = A ω / √(g L).
* ``v_max``: largest expected relative speed, max(2 A ω, √(2 g h_fill)) — a grain thrown by one wall
  meeting the other, or a grain falling from the top of the initial lattice.
* ``t_contact_min``: Hertz contact time of the two smallest grains at ``v_max`` (the shortest contact).
* ``timestep``: ``auto`` aims at t_c/25; an explicit one above t_c/20 is an error unless ``force_timestep``.
  Why t_c/25 (``benchmarks/bench_study.py``): at the worst impact (two r_min grains at 2Aω, 25 steps per
  contact) LAMMPS's ε is 0.19 % off its dt → 0 value (0.06 % at t_c/50), and the paper bed's mean height, kinetic
  energy, ψ_max and wall-band u_y over 100 cycles agree at t_c/25, /35, /50 and /100 within their sampling
  errors; t_c/25 halves the cost of t_c/50.
  Either is then lowered to T/n with n (``steps_per_cycle``) a multiple of 2 and of ``snapshots_per_cycle``,
  so that the phases 0 and π (and every snapshot) fall on exact steps.
* ``epsilon_v0``, ``eta_v0``: Padé restitution coefficient and η = 1 - ε² of two grains of the mean radius at
  v₀ = A ω; ``epsilon_v0_wall``, ``eta_v0_wall``: the same for a grain of mean radius hitting a wall
  particle of mean radius (m_eff = the grain's mass: the wall particles move by prescription, whatever
  ``wall_mass``); ``epsilon_v0_series``: the two-term series, for comparison.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shakerdeck.errors import UserError
from shakerdeck.model import contact, restitution
from shakerdeck.model.particles import particle_mass
from shakerdeck.spec import sizes
from shakerdeck.spec.schema import AUTO, Spec

AUTO_DIVISOR = 25.0      # timestep = "auto": t_c / 25 (see the module docstring)
MAX_DIVISOR = 20.0       # an explicit timestep above t_c / 20 is refused unless forced
SKIN_FACTOR = 0.3        # neighbour skin = 0.3 r_max


def grain_mass(spec: Spec, r: float | np.ndarray) -> float | np.ndarray:
    """Mass (g) of grains of radius r (cm) under the spec's mass model."""
    return particle_mass(r, spec.system.density, spec.system.mass_model)


def _scalar_or_array(a: np.ndarray) -> float | np.ndarray:
    return float(a) if np.ndim(a) == 0 else a


def pair_effective(spec: Spec, r1: float | np.ndarray, r2: float | np.ndarray, *, wall: bool = False
                   ) -> tuple[float | np.ndarray, float | np.ndarray]:
    """(R_eff, m_eff of the normal motion) of a grain r1 (cm) touching a grain (or wall particle if ``wall``) r2.

    Wall particles move by prescription, so against one m_eff is the grain's mass whatever ``wall_mass`` says:
    these are the masses of the Hertz time and the restitution theory (see :func:`shear_mass` for eq. (3)).
    """
    m_eff = contact.normal_motion_mass(grain_mass(spec, r1), grain_mass(spec, r2), j_wall=wall)
    return _scalar_or_array(contact.effective_radius(r1, r2)), _scalar_or_array(m_eff)


def shear_mass(spec: Spec, r1: float | np.ndarray, r2: float | np.ndarray, *, wall: bool = False
               ) -> float | np.ndarray:
    """m_eff (g) of the shear force, eq. (3), with the spec's ``wall_mass`` (arguments as pair_effective)."""
    return _scalar_or_array(contact.effective_mass(grain_mass(spec, r1), grain_mass(spec, r2), j_wall=wall,
                                                   wall_mass=spec.material.wall_mass))


def lcm(a: int, b: int) -> int:
    return a * b // math.gcd(a, b)


def derived(spec: Spec) -> dict[str, Any]:
    """All derived quantities of ``spec`` (see the module docstring)."""
    s, m, d, r = spec.system, spec.material, spec.drive, spec.run
    omega = 2.0 * math.pi * d.frequency
    period = 1.0 / d.frequency
    v_drive = d.amplitude * omega
    B = float(contact.dissipative_constant(m.gamma_n, m.y_reduced))
    h_fill = sizes.fill_height(spec)
    v_max = max(2.0 * v_drive, math.sqrt(2.0 * s.gravity * h_fill))
    r_eff_min, m_eff_min = pair_effective(spec, s.radius_min, s.radius_min)
    t_c = float(contact.hertz_contact_time(v_max, r_eff_min, m_eff_min, m.y_reduced))

    if r.timestep == AUTO:
        dt_target = t_c / AUTO_DIVISOR
        requested = None
    else:
        requested = float(r.timestep)
        if requested > t_c / MAX_DIVISOR and not r.force_timestep:
            raise UserError(
                f"{spec.source}: [run] timestep {requested:.3g} s exceeds t_c/20 = {t_c / MAX_DIVISOR:.3g} s "
                f"(shortest contact t_c = {t_c:.3g} s); lower it, use \"auto\", or set force_timestep = true")
        dt_target = requested
    multiple = lcm(2, r.snapshots_per_cycle)
    steps_per_cycle = multiple * math.ceil(period / (multiple * dt_target) - 1e-9)
    timestep = period / steps_per_cycle

    r_mean = 0.5 * (s.radius_min + s.radius_max)
    rg, mg = pair_effective(spec, r_mean, r_mean)
    rw, mw = pair_effective(spec, r_mean, r_mean, wall=True)
    eps = float(restitution.epsilon_pade(B, v_drive, rg, mg, m.y_reduced))
    eps_w = float(restitution.epsilon_pade(B, v_drive, rw, mw, m.y_reduced))
    eps_series = float(restitution.epsilon_series(B, v_drive, rg, mg, m.y_reduced))

    settle_cycles = math.ceil(r.settle_time / period - 1e-9)
    settle_steps = settle_cycles * steps_per_cycle
    H = sizes.wall_height(spec)
    return {
        "B": B,
        "omega": omega,
        "period": period,
        "Gamma": d.amplitude * omega**2 / s.gravity,
        "v_drive": v_drive,
        "froude_like": v_drive / math.sqrt(s.gravity * s.width),
        "v_max": v_max,
        "t_contact_min": t_c,
        "timestep": timestep,
        "timestep_requested": requested,
        "dt_over_tc": timestep / t_c,
        "steps_per_cycle": steps_per_cycle,
        "dump_every_steps": steps_per_cycle // r.snapshots_per_cycle,
        "restart_every_steps": r.restart_every_cycles * steps_per_cycle,
        "settle_cycles": settle_cycles,
        "settle_steps": settle_steps,
        "transient_steps": r.transient_cycles * steps_per_cycle,
        "average_steps": r.average_cycles * steps_per_cycle,
        "shake_start_step": settle_steps,
        "average_start_step": settle_steps + r.transient_cycles * steps_per_cycle,
        "n_dump_frames": r.average_cycles * r.snapshots_per_cycle + 1,
        "r_mean": r_mean,
        "epsilon_v0": eps,
        "eta_v0": float(restitution.eta_from_epsilon(eps)),
        "epsilon_v0_wall": eps_w,
        "eta_v0_wall": float(restitution.eta_from_epsilon(eps_w)),
        "epsilon_v0_series": eps_series,
        "bed_height_estimate": sizes.bed_height_estimate(spec),
        "fill_height": h_fill,
        "wall_height": H,
        "skin": SKIN_FACTOR * s.radius_max,
    }
