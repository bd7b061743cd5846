"""Quantities derived once from a spec and recorded in the manifest (cgs units).

* ``B`` = γ_n / (Y/(1-ν²)) (s); ``omega`` = 2π f; ``period`` = 1/f.
* ``Gamma`` = A ω² / g; ``v_drive`` = A ω; ``froude_like`` = A ω / √(g L).
* ``v_max``: largest expected relative speed, max(2 A ω, √(2 g h_fill)) — a grain thrown by one wall
  meeting the other, or a grain falling from the top of the initial lattice.
* ``t_contact_min``: Hertz contact time of the two smallest grains at ``v_max`` (the shortest contact).
* ``timestep``: ``auto`` aims at t_c/25; an explicit one above t_c/20 is an error unless ``force_timestep``.
  Why t_c/25 (``benchmarks/bench_study.py``): at the worst impact (two r_min grains at 2Aω, 25 steps per
  contact) LAMMPS's ε is 0.19 % off its dt → 0 value (0.06 % at t_c/50); over 100 cycles of the paper bed the
  mean height sits 0.9 ± 0.3 % above its dt → 0 extrapolation (0.4 % at t_c/50: velocity Verlet's first order),
  the kinetic energy within 2 %, ψ_max and the wall-band u_y within their ±10 % sampling noise; t_c/25 halves
  the cost of t_c/50.
  Either is then lowered to T/n with n (``steps_per_cycle``) a multiple of 2 and of ``snapshots_per_cycle``,
  so that the phases 0 and π (and every snapshot) fall on exact steps.
* ``damping_rate_normal`` λ_n = γ_n a_max / m_eff (1/s), the rate of eq. (1)'s damping in the stiffest
  contact: two r_min grains, or an r_min grain on a flat wall (R_eff = R_i, m_eff = m_i), at the elastic
  Hertz compression at ``v_max`` (a bound: damping only lowers the compression), a_max = √(R_eff ξ_max);
  ``damping_rate_shear`` λ_t = γ_s (1 + m R²/I) (eq. (3)'s viscous branch relaxing the sliding velocity,
  3.5 γ_s for spheres, 3 γ_s for discs, γ_s with ``rotation = false``); ``damping_rate`` the larger.
* ``timestep_limit_damping`` = 2/λ: the explicit stability limit of a damped contact in LAMMPS's velocity
  Verlet, the theoretical limit of one linear damped contact (measured with the plugin: a 150-grain bed
  shaken at γ_n = 1e6 runs at λ dt = 3.9 and loses atoms at 5.5; a grain rolling on a flat wall stops
  sliding cleanly at λ_t dt = 1.2 and chatters at 3.5). ``auto`` never exceeds it (it binds from γ_n ≈ 2.6e5
  on; at 1e6 it gives t_c/97), an explicit timestep above it is an error unless ``force_timestep``;
  ``timestep_rule`` says which limit set the step.
* ``timestep_limit_gear`` = 0.07/λ: the same for the reference engine's Gear predictor-corrector, whose
  stability region is far smaller (one damped oscillator: λ dt < 0.17; the 150-grain bed at γ_n = 3e4 is
  stable at λ_n dt = 0.12 and blows up at 0.17; a rolling grain's sliding velocity relaxes cleanly up to
  λ_t dt = 0.084 and chatters at the Coulomb cap from 0.105 on); ``reference_substeps`` = how many Gear steps
  the reference engine takes per deck step to stay below it (2 for the paper's γ_s = 1e3 at t_c/25).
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
SKIN_FACTOR = 0.5        # neighbour skin = 0.5 r_max: at t_c/25 half the rebuilds of 0.3 r_max, ~8 % less CPU
VERLET_DAMPING_LIMIT = 2.0  # LAMMPS: timestep <= 2/λ (see the module docstring)
GEAR_DAMPING_LIMIT = 0.07   # reference engine: Gear steps <= 0.07/λ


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


def damping_rates(spec: Spec, v_max: float) -> tuple[float, float]:
    """(λ_n, λ_t) in 1/s: the largest relaxation rates of eq. (1)'s damping and eq. (3)'s viscous shear."""
    s, m = spec.system, spec.material
    rates = []
    for r_eff, m_eff in (pair_effective(spec, s.radius_min, s.radius_min),
                         (s.radius_min, grain_mass(spec, s.radius_min))):  # grain pair, grain on a flat wall
        xi = float(contact.hertz_max_compression(v_max, r_eff, m_eff, m.y_reduced))
        rates.append(m.gamma_n * math.sqrt(r_eff * xi) / m_eff)
    spin = (2.5 if s.mass_model == "sphere" else 2.0) if m.rotation else 0.0  # m R²/I
    return max(rates), m.gamma_s * (1.0 + spin)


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

    rate_n, rate_t = damping_rates(spec, v_max)
    rate = max(rate_n, rate_t)
    dt_damping = VERLET_DAMPING_LIMIT / rate if rate > 0 else math.inf
    if r.timestep == AUTO:
        dt_target = min(t_c / AUTO_DIVISOR, dt_damping)
        rule = "t_c/25" if dt_target < dt_damping else "damping limit 2/lambda"
        requested = None
    else:
        requested = float(r.timestep)
        if requested > t_c / MAX_DIVISOR and not r.force_timestep:
            raise UserError(
                f"{spec.source}: [run] timestep {requested:.3g} s exceeds t_c/20 = {t_c / MAX_DIVISOR:.3g} s "
                f"(shortest contact t_c = {t_c:.3g} s); lower it, use \"auto\", or set force_timestep = true")
        if requested > dt_damping and not r.force_timestep:
            raise UserError(
                f"{spec.source}: [run] timestep {requested:.3g} s exceeds the damping's stability limit "
                f"2/lambda = {dt_damping:.3g} s (gamma_n = {m.gamma_n:g}, gamma_s = {m.gamma_s:g}); lower it, "
                "use \"auto\", or set force_timestep = true")
        dt_target = requested
        rule = "explicit"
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
        "timestep_rule": rule,
        "damping_rate_normal": rate_n,
        "damping_rate_shear": rate_t,
        "damping_rate": rate,
        "timestep_limit_damping": dt_damping,
        "timestep_limit_gear": GEAR_DAMPING_LIMIT / rate if rate > 0 else math.inf,
        "reference_substeps": max(1, math.ceil(timestep * rate / GEAR_DAMPING_LIMIT - 1e-9)),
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
