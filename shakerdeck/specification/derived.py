"""Quantities derived once from a spec and recorded in the manifest (cgs units).

* ``B`` = γ_n / (Y/(1-ν²)) (s); ``omega`` = 2π f; ``period`` = 1/f.
* ``Gamma`` = A ω² / g; ``v_drive`` = A ω; ``froude_like`` = A ω / √(g L).
* ``v_max``: largest expected relative speed, max(2 A ω, √(2 g h_fill)) — a grain thrown by one wall
  meeting the other, or a grain falling from the top of the initial lattice.
* ``t_contact_min``: Hertz contact time of the two smallest grains at ``v_max`` (the shortest contact).
* ``v_pass_wall``: the impact speed (cm/s) at which a grain hitting a flat wall head on is compressed by its own
  radius (:func:`shakerdeck.model.contact.wall_pass_speed`, the smaller of r_min and r_max): beyond it the
  contact law is outside its range, and from 2^{5/4} of it (ξ_max = 2R) a grain passes through a flat wall
  (LAMMPS then stops with "Lost atoms"); 2523 cm/s for the paper, against ``v_max`` = 503 cm/s.
* ``timestep``: ``auto`` aims at t_c/25; an explicit one above t_c/20 is an error unless ``force_timestep``.
  Why t_c/25 (``benchmarks/bench_study.py``): at the worst impact (two r_min grains at 2Aω, 25 steps per
  contact) LAMMPS's ε is 0.19 % off its dt → 0 value (0.06 % at t_c/50); over 100 cycles of the paper bed the
  mean height sits 0.9 ± 0.3 % above its dt → 0 extrapolation (0.4 % at t_c/50: velocity Verlet's first order),
  the kinetic energy within 2 %, ψ_max and the wall-band u_y within their ±10 % sampling noise; t_c/25 halves
  the cost of t_c/50.
  Either is then lowered to T/n with n (``steps_per_cycle``) a multiple of 2 and of ``snapshots_per_cycle``,
  so that the phases 0 and π (and every snapshot) fall on exact steps.
* A drive period needs at least ``MIN_STEPS_PER_CYCLE`` = 20 steps (refused at ``generate``,
  :mod:`shakerdeck.specification.limits`): the time-step rule never samples the shortest contact's force pulse with
  fewer than 20 steps (t_c/20 is the largest step it accepts), and the drive's sinusoid, which moves the walls that
  start those contacts, gets the same minimum. With ``auto`` (t_c/25) fewer than 20 steps per period means a
  period shorter than 0.8 t_c: the wall turns back before one collision ends, and a dump at 2 frames per cycle
  samples the drive only at sin = 0 (``frequency = 1e5``, a unit slip, gave 2 steps per cycle). Γ above
  ``GAMMA_ABSURD`` = 1000 (a drive of more than 1000 g) is warned about.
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
* ``timestep_limit_gear`` = 0.07/λ_ref: the same for the reference engine's Gear predictor-corrector, whose
  stability regions are far smaller than velocity Verlet's. Linear analysis of the six-value scheme as
  :mod:`shakerdeck.reference.gear` applies it (one prediction, one correction): the first-order (rotation)
  scheme relaxes ω̇ = −λω only for λ dt < 0.0877 (beyond, a period-2 mode grows: spin chatter, held to a finite
  amplitude by the Coulomb cap); the second-order scheme damps ẍ = −λẋ for λ dt < 0.163. ``λ_ref`` is the
  largest rate in a *bed*, not in one contact: ``damping_rate_spin_bed`` = z γ_s m R²/I with z = 6 contacts
  (the dense 2D packing; 3D: 8, the (2/3) 12 of a close packing for a vector spin; a grain held by z
  contacts of infinitely heavy partners, or the mode of a network of equal grains whose contact points all
  move alike, relaxes its spin at that rate: 15 γ_s for spheres), so
  λ_ref = max(λ_n, λ_t, λ_spin_bed). The old rule sized the step by one contact (λ_t = 3.5 γ_s) and gave
  2 Gear steps per deck step for the paper: a grain with z ≥ 3 contacts then sat beyond the rotation's limit,
  its spin chattered (a quarter of the grain-steps of a dense bed flipped the sign of ω three times in a row)
  and the wall bands' u_y came out ~70 % above LAMMPS's (``docs/CROSSCHECK.md``).
  ``reference_substeps`` = how many Gear steps the reference engine takes per deck step to stay below
  0.07/λ_ref (8 for the paper's γ_s = 1e3 at t_c/25), or the spec's ``[run] reference_substeps``.
* 3D only: ``depth`` (cm, the slab's resolved depth) and ``n_grains_slab`` (the grains placed,
  :func:`shakerdeck.specification.sizes.grain_count`).
* ``neighbor``: the neighbour-list settings of the fused deck (``[run] integrator = "fused"``), from
  :func:`neighbor_settings`, with the measurement behind them; the stock-fix deck keeps ``skin`` (0.5 r_max).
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
from shakerdeck.specification import sizes
from shakerdeck.specification.schema import AUTO, Spec

AUTO_DIVISOR = 25.0  # timestep = "auto": t_c / 25 (see the module docstring)
MAX_DIVISOR = 20.0  # an explicit timestep above t_c / 20 is refused unless forced
SKIN_FACTOR = 0.5  # neighbour skin = 0.5 r_max: at t_c/25 half the rebuilds of 0.3 r_max, ~8 % less CPU
FUSED_SKIN_FACTOR = 0.75  # the fused deck's skin, see neighbor_settings()
VERLET_DAMPING_LIMIT = 2.0  # LAMMPS: timestep <= 2/λ (see the module docstring)
GEAR_DAMPING_LIMIT = 0.07  # reference engine: Gear steps <= 0.07/λ_ref (80 % of the rotation's limit 0.0877)
BED_CONTACTS = 6  # contacts per grain in a dense 2D bed: sizes the spin-relaxation rate of the bed
BED_CONTACTS_3D = 8  # 3D: a close packing's 12 contacts, each relaxing the spin's part across its normal:
#                             (2/3) 12 = 8 (validate/threed.py: held_grain_3d measures it)


def bed_contacts(dimension: int) -> int:
    """Effective contacts z of a grain in a dense bed of ``dimension`` (2 or 3) for the spin relaxation z γ_s m R²/I."""
    return BED_CONTACTS_3D if dimension == 3 else BED_CONTACTS


MIN_STEPS_PER_CYCLE = int(MAX_DIVISOR)  # a drive period is sampled at least as finely as the shortest contact
GAMMA_ABSURD = 1000.0  # Gamma = A omega^2 / g above this is warned about at generate (a unit slip, likely)


def grain_mass(spec: Spec, r: float | np.ndarray) -> float | np.ndarray:
    """Mass (g) of grains of radius r (cm) under the spec's mass model."""
    return particle_mass(r, spec.system.density, spec.system.mass_model)


def _scalar_or_array(a: np.ndarray) -> float | np.ndarray:
    return float(a) if np.ndim(a) == 0 else a


def pair_effective(
    spec: Spec, r1: float | np.ndarray, r2: float | np.ndarray, *, wall: bool = False
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """(R_eff, m_eff of the normal motion) of a grain r1 (cm) touching a grain (or wall particle if ``wall``) r2.

    Wall particles move by prescription, so against one m_eff is the grain's mass whatever ``wall_mass`` says:
    these are the masses of the Hertz time and the restitution theory (see :func:`shear_mass` for eq. (3)).
    """
    m_eff = contact.normal_motion_mass(grain_mass(spec, r1), grain_mass(spec, r2), j_wall=wall)
    return _scalar_or_array(contact.effective_radius(r1, r2)), _scalar_or_array(m_eff)


def shear_mass(spec: Spec, r1: float | np.ndarray, r2: float | np.ndarray, *, wall: bool = False) -> float | np.ndarray:
    """m_eff (g) of the shear force, eq. (3), with the spec's ``wall_mass`` (arguments as pair_effective)."""
    return _scalar_or_array(
        contact.effective_mass(
            grain_mass(spec, r1), grain_mass(spec, r2), j_wall=wall, wall_mass=spec.material.wall_mass
        )
    )


def spin_ratio(mass_model: str, rotation: bool = True) -> float:
    """m R²/I of a grain: 2.5 for spheres, 2 for discs, 0 without rotation."""
    if not rotation:
        return 0.0
    return 2.5 if mass_model == "sphere" else 2.0


def spin_relaxation_rate(gamma_s: float, mass_model: str, rotation: bool = True, contacts: int = BED_CONTACTS) -> float:
    """Rate (1/s) at which eq. (3)'s viscous branch relaxes the spin of a grain held by ``contacts`` contacts
    with infinitely heavy partners: z γ_s m R²/I (the torque of each is −R γ_s m R ω)."""
    return contacts * gamma_s * spin_ratio(mass_model, rotation)


def gear_substeps(
    dt: float, gamma_s: float, mass_model: str, rotation: bool = True, rate_other: float = 0.0, dimension: int = 2
) -> int:
    """Gear steps per step ``dt`` (s) that keep the reference engine below ``GEAR_DAMPING_LIMIT``/λ_ref, with
    λ_ref the larger of the bed's spin relaxation (:func:`bed_contacts` of ``dimension``), one contact's sliding
    relaxation and ``rate_other``."""
    ratio = spin_ratio(mass_model, rotation)
    rate = max(
        spin_relaxation_rate(gamma_s, mass_model, rotation, bed_contacts(dimension)),
        gamma_s * (1.0 + ratio),
        rate_other,
    )
    return max(1, math.ceil(dt * rate / GEAR_DAMPING_LIMIT - 1e-9))


def damping_rates(spec: Spec, v_max: float) -> tuple[float, float]:
    """(λ_n, λ_t) in 1/s: the largest relaxation rates of eq. (1)'s damping and eq. (3)'s viscous shear."""
    s, m = spec.system, spec.material
    rates = []
    for r_eff, m_eff in (
        pair_effective(spec, s.radius_min, s.radius_min),
        (s.radius_min, grain_mass(spec, s.radius_min)),
    ):  # grain pair, grain on a flat wall
        xi = float(contact.hertz_max_compression(v_max, r_eff, m_eff, m.y_reduced))
        rates.append(m.gamma_n * math.sqrt(r_eff * xi) / m_eff)
    return max(rates), m.gamma_s * (1.0 + spin_ratio(s.mass_model, m.rotation))


def neighbor_settings(spec: Spec) -> dict[str, Any]:
    """Neighbour-list settings of the fused deck and why (the reason goes into the deck's header).

    Measured on the paper's bed in its shaken phase (1196 atoms, dt = t_c/25, fused deck, CPU time of
    interleaved rounds, 2-core VM shared with other jobs; the harness of ``benchmarks/bench_speed.py`` with
    the deck's neighbour commands replaced): against the old skin of 0.5 r_max (0.7 cm), 0.35 cm is 8 % slower
    (twice the list builds), 0.7 r_max (1.0 cm) 2.7 % faster (range 1.1 .. 4.4 % over 4 rounds), 0.86 r_max
    (1.2 cm) 3.9 % (-2.5 .. 6.5 %), 1.4 cm 2 %; with a 1.0 cm skin, ``every 2`` gains 1 % (within the noise),
    a bin size of 2 cm or no atom sorting 1 % (within the noise), sorting every 100 steps nothing. The pair
    style's list is sized per pair (radius sum + skin), so a wider skin adds few pairs (2.2 per atom) while
    builds become rarer. Chosen: skin 0.75 r_max, check every step (``every 1 delay 0 check yes``, never a
    missed contact), LAMMPS's default bins and sorting. Re-measured after the fused fix's second round (6
    alternating subprocess rounds, CPU time): 0.6 r_max 2.0 % slower (1.6 .. 3.3 %), 0.9 r_max 0.6 % faster
    (0.2 .. 2.5 %, noise); on the paper-sized 3D slab (depth 3 mean diameters, rough plates, 31 983 atoms,
    3 rounds) 0.6 r_max 3.3 %, 1.0 r_max 3.8 %, 1.3 r_max 6.0 % slower than 0.75 r_max: the choice stands for
    both. Re-measured after the third round (per-pair factors cached in the pair style, the look-ahead
    half-step in the fix; 6 alternating subprocess rounds, perf CPU samples of the loop), speed against
    0.75 r_max: 0.6 r_max 0.98 (rounds 0.96 .. 1.05), 0.9 r_max 1.005 (0.99 .. 1.08), ``exclude type 2 2``
    instead of the group exclusion 1.005 (0.99 .. 1.07): within the noise, the choice stands.
    """
    skin = FUSED_SKIN_FACTOR * spec.system.radius_max
    return {
        "skin": skin,
        "every": 1,
        "delay": 0,
        "check": "yes",
        "reason": (
            f"skin = {FUSED_SKIN_FACTOR} r_max = {skin:.4g} cm, every 1 delay 0 check yes: measured on the "
            "paper bed, shaken: 0.7-0.86 r_max ~3 % faster than the stock-fix deck's 0.5 r_max, every 2, "
            "bin size and atom sorting within 1-2 % (noise); see spec/derived.py: neighbor_settings"
        ),
    }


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
    rate_spin_bed = spin_relaxation_rate(m.gamma_s, s.mass_model, m.rotation, bed_contacts(s.dimension))
    rate_ref = max(rate, rate_spin_bed)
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
                f'(shortest contact t_c = {t_c:.3g} s); lower it, use "auto", or set force_timestep = true'
            )
        if requested > dt_damping and not r.force_timestep:
            raise UserError(
                f"{spec.source}: [run] timestep {requested:.3g} s exceeds the damping's stability limit "
                f"2/lambda = {dt_damping:.3g} s (gamma_n = {m.gamma_n:g}, gamma_s = {m.gamma_s:g}); lower it, "
                'use "auto", or set force_timestep = true'
            )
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
    out: dict[str, Any] = {
        "B": B,
        "omega": omega,
        "period": period,
        "Gamma": d.amplitude * omega**2 / s.gravity,
        "v_drive": v_drive,
        "froude_like": v_drive / math.sqrt(s.gravity * s.width),
        "v_max": v_max,
        "t_contact_min": t_c,
        "v_pass_wall": min(
            float(contact.wall_pass_speed(r, grain_mass(spec, r), m.y_reduced)) for r in (s.radius_min, s.radius_max)
        ),
        "timestep": timestep,
        "timestep_requested": requested,
        "dt_over_tc": timestep / t_c,
        "timestep_rule": rule,
        "damping_rate_normal": rate_n,
        "damping_rate_shear": rate_t,
        "damping_rate": rate,
        "timestep_limit_damping": dt_damping,
        "damping_rate_spin_bed": rate_spin_bed,
        "damping_rate_reference": rate_ref,
        "timestep_limit_gear": GEAR_DAMPING_LIMIT / rate_ref if rate_ref > 0 else math.inf,
        "reference_substeps": (
            gear_substeps(timestep, m.gamma_s, s.mass_model, m.rotation, rate, s.dimension)
            if r.reference_substeps == AUTO
            else int(r.reference_substeps)
        ),
        "reference_substeps_rule": "auto" if r.reference_substeps == AUTO else "explicit",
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
        "neighbor": neighbor_settings(spec),
    }
    if s.dimension == 3:  # a 2D manifest keeps exactly its keys
        out["depth"] = sizes.depth(spec)
        out["n_grains_slab"] = sizes.grain_count(spec)
    return out
