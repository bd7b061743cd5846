"""What a run can hold: a spec whose derived step counts or memory no engine can run is refused at ``generate``,
with the field that caused it named (not at ``run``, by LAMMPS, after the allocation started).

* LAMMPS reads ``run N`` and the intervals of ``dump``, ``restart`` and ``thermo`` as 32-bit integers
  (:data:`MAX_RUN_STEPS`); every phase, one drive cycle (a chunk of the engine) and every interval must fit.
  The step counter itself is 64-bit (:data:`MAX_TOTAL_STEPS`).
* Memory: about :data:`BYTES_PER_ATOM` per atom (LAMMPS's per-atom arrays, neighbour lists with the contact
  history, the deck writer's arrays), grains plus an upper bound on the wall particles; more than the machine's
  physical memory is refused, naming ``n_grains`` or, where the wall particles outnumber the grains ten times
  (a huge ``width``, a tiny ``radius_min``), the walls' fields.
* A settling time that rounds to zero drive periods, and derived values that overflow (not finite), are
  refused too.
* A drive period of fewer than :data:`~shakerdeck.specification.derived.MIN_STEPS_PER_CYCLE` steps is refused (why:
  :mod:`shakerdeck.specification.derived`); Γ = Aω²/g above
  :data:`~shakerdeck.specification.derived.GAMMA_ABSURD` is a warning.
"""

from __future__ import annotations

import math
import os
import warnings
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.specification import sizes
from shakerdeck.specification.derived import GAMMA_ABSURD, MIN_STEPS_PER_CYCLE
from shakerdeck.specification.schema import Spec

MAX_RUN_STEPS = 2**31 - 1  # LAMMPS: `run N`, dump/restart/thermo intervals (int)
MAX_TOTAL_STEPS = 2**63 - 1  # LAMMPS: the time step counter (bigint)
BYTES_PER_ATOM = 2048  # an upper estimate for granular atoms (arrays, neighbour lists, contact history)
GIB = 2.0**30
WALL_SHARE_BLAMED = 10.0  # memory: the walls are named (not n_grains) when they hold 10x more particles

#: derived step count -> (spec field that sets it, in the spec's words)
_PHASE_FIELDS = {
    "settle_steps": "[run] settle_time",
    "transient_steps": "[run] transient_cycles",
    "average_steps": "[run] average_cycles",
    "restart_every_steps": "[run] restart_every_cycles",
}
_RULE_FIELDS = {
    "explicit": "[run] timestep",
    "t_c/25": "the contact time (t_c/25 from [material] y_reduced and [system] radius_min)",
    "damping limit 2/lambda": "the damping limit 2/lambda ([material] gamma_n, gamma_s)",
}


def physical_memory() -> float | None:
    """Bytes of physical memory of this machine (None if it cannot be told)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE")) * float(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def atoms_estimate(spec: Spec, wall_height: float) -> float:
    """Grains plus an upper bound on the wall particles (both side walls and floor and lid, smallest radius; in
    3D rows of them across the depth, and both plates)."""
    s = spec.system
    walls = (2.0 * wall_height + 2.0 * s.width) / (2.0 * s.radius_min)
    if s.dimension == 3:  # rows across the depth; rough plates (spacing >= 0.9 sqrt(2) 2 r_min) up to their top
        walls *= sizes.depth(spec) / (2.0 * s.radius_min) + 2.0
        if spec.walls.front == "rough":
            top = (
                wall_height
                if spec.walls.upper == "particles"
                else min(
                    wall_height,
                    max(
                        sizes.rough_wall_height(spec),
                        sizes.AUTO_ROUGH_FACTOR * sizes.bed_height_estimate(spec),
                        sizes.fill_height(spec) + 10 * s.radius_max,
                    ),
                )
            )
            walls += 2.0 * (top / (1.62 * s.radius_min) + 1.0) * (s.width / (1.62 * s.radius_min) + 1.0)
    return float(sizes.grain_count(spec)) + walls


def check_limits(spec: Spec, d: dict[str, Any], memory: float | None = None) -> None:
    """Refuse a spec whose run is impossible (see the module docstring).

    Parameters
    ----------
    spec
        The validated spec.
    d
        Its derived quantities (:func:`shakerdeck.specification.derived.derived`).
    memory
        Bytes available (default: this machine's physical memory).

    Raises
    ------
    UserError
        Naming the field whose value makes the run impossible.
    """
    src = spec.source
    memory = physical_memory() if memory is None else memory
    height = float(d["wall_height"])
    need = atoms_estimate(spec, height) * BYTES_PER_ATOM
    walls = atoms_estimate(spec, height) - sizes.grain_count(spec)
    if memory is not None and not need <= memory and not walls <= WALL_SHARE_BLAMED * sizes.grain_count(spec):
        s = spec.system
        raise UserError(
            f"{src}: the walls ([system] width = {s.width:g} cm, wall height {height:.4g} cm, lined "
            f"with particles down to radius_min = {s.radius_min:g} cm) need about {walls:.3g} wall "
            f"particles, {need / GIB:.3g} GiB of memory, more than this machine's {memory / GIB:.3g} "
            "GiB; lower width or wall_height, or raise radius_min"
        )
    if memory is not None and not need <= memory:
        raise UserError(
            f"{src}: [system] n_grains = {spec.system.n_grains:g} needs about {need / GIB:.3g} GiB of "
            f"memory (grains and wall particles), more than this machine's {memory / GIB:.3g} GiB; "
            "lower n_grains (or the width or wall_height)"
        )
    period = float(d["period"])
    dt = float(d["timestep"])
    cause = _RULE_FIELDS.get(str(d["timestep_rule"]), "the time step rule")
    spc = d["steps_per_cycle"]
    if not (math.isfinite(dt) and dt > 0 and spc <= MAX_RUN_STEPS):
        raise UserError(
            f"{src}: one drive period ([drive] frequency = {spec.drive.frequency:g} Hz) at the time "
            f"step {dt:.3g} s set by {cause} is {float(spc):.3g} steps, beyond LAMMPS's limit of "
            f"{MAX_RUN_STEPS} steps in one run; raise the frequency or the time step (or lower "
            "gamma_n)"
        )
    if spc < MIN_STEPS_PER_CYCLE:
        raise UserError(
            f"{src}: one drive period ([drive] frequency = {spec.drive.frequency:g} Hz, period "
            f"{period:.3g} s) is only {spc} steps of {dt:.3g} s (set by {cause}), fewer than the "
            f"{MIN_STEPS_PER_CYCLE} the time-step rule needs to sample it; check the unit of the "
            "frequency (Hz) or lower the time step"
        )
    gamma = float(d["Gamma"])
    if gamma > GAMMA_ABSURD:
        warnings.warn(
            f"{src}: the drive accelerates the walls at Gamma = A omega^2/g = {gamma:.3g} g "
            f"([drive] amplitude = {spec.drive.amplitude:g} cm, frequency = {spec.drive.frequency:g} "
            f"Hz), more than {GAMMA_ABSURD:g} g: check their units (cm, Hz)",
            UserWarning,
            stacklevel=2,
        )
    for key, field in _PHASE_FIELDS.items():
        if d[key] > MAX_RUN_STEPS:
            raise UserError(
                f"{src}: {field} makes {d[key]:.3g} steps ({key}; {spc} steps per drive period at "
                f"the time step {dt:.3g} s set by {cause}), beyond LAMMPS's limit of {MAX_RUN_STEPS} "
                "steps in one run; lower it or raise the time step"
            )
    total = d["settle_steps"] + d["transient_steps"] + d["average_steps"]
    if total > MAX_TOTAL_STEPS:
        raise UserError(
            f"{src}: the run is {total:.3g} steps in all, beyond LAMMPS's step counter "
            f"({MAX_TOTAL_STEPS}); lower [run] average_cycles"
        )
    if spec.run.settle_time > 0 and d["settle_steps"] == 0:
        raise UserError(
            f"{src}: [run] settle_time = {spec.run.settle_time:g} s rounds to 0 drive periods "
            f"(period {period:.3g} s): settling lasts whole periods; raise settle_time or set it to 0"
        )
    bad = sorted(
        k for k, v in d.items() if isinstance(v, float) and not math.isfinite(v) and not k.startswith("timestep_limit")
    )
    if bad:
        raise UserError(
            f"{src}: derived {', '.join(bad)} overflow (not finite): a value of the spec is out of "
            f"range ([material] gamma_n = {spec.material.gamma_n:g}, y_reduced = "
            f"{spec.material.y_reduced:g}); use physical values"
        )
