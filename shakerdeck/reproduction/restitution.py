"""``DIR/restitution.json``: η = 1 − ε² at v₀ = A·2πf for the paper's two dampings, grain–wall and grain–grain.

Each row gives ε and η from the Schwager–Pöschel theory (Padé form and series), from the reference integrator
and from LAMMPS with the plugin (:mod:`shakerdeck.validation.two_body`), for a grain of the smallest, the mean and
the largest radius of the spec against a wall particle of the same radius (driven as the container, at the
spec's amplitude and frequency, meeting the grain at its fastest) and against a grain of the same radius
(relative speed v₀). Masses, density, Y/(1−ν²),
the wall mass model and ``limit_damping`` come from the spec. cgs units.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from shakerdeck.fileio import write_json_atomic
from shakerdeck.specification.schema import Spec

RESTITUTION_FILE = "restitution.json"
PAPER_ETA = {1.0e4: 0.50, 1.0e3: 0.05}
"""The paper's η (section 3): "typically 50 %" at γ_n = 1e4, "reduced to 5 %" at γ_n = 1e3, v₀ ≈ A·2πf."""


def restitution_inputs(spec: Spec) -> dict[str, Any]:
    """The inputs of the restitution rows taken from ``spec``."""
    s, m, d = spec.system, spec.material, spec.drive
    radii = [s.radius_min, 0.5 * (s.radius_min + s.radius_max), s.radius_max]
    return {
        "v0": 2.0 * math.pi * d.frequency * d.amplitude,
        "radii": sorted(set(radii)),
        "density": s.density,
        "shape": s.mass_model,
        "y_reduced": m.y_reduced,
        "gamma_s": m.gamma_s,
        "mu": m.mu,
        "limit_damping": m.limit_damping,
        "wall_mass": m.wall_mass,
        "drive_frequency": d.frequency,
        "gammas": sorted(PAPER_ETA, reverse=True),
    }


def _row(
    gamma_n: float,
    contact: str,
    radius: float,
    theory: dict[str, float],
    ref_eps: float,
    lmp_eps: float,
    contact_time: float,
) -> dict[str, Any]:
    eps = {"theory_pade": theory["pade"], "theory_series": theory["series"], "reference": ref_eps, "lammps": lmp_eps}
    return {
        "gamma_n": gamma_n,
        "contact": contact,
        "radius": radius,
        "epsilon": eps,
        "eta": {k: 1.0 - v * v for k, v in eps.items()},
        "v_star": theory["v_star"],
        "contact_time_s": contact_time,
        "hertz_time_s": theory["hertz_time"],
        "paper_eta": PAPER_ETA[gamma_n],
    }


def compute_restitution(spec: Spec) -> dict[str, Any]:
    """Rows for γ_n = 1e4 and 1e3, grain–wall and grain–grain, each radius (a few seconds)."""
    from shakerdeck.validation.two_body import Collision, collide, restitution_report

    p = restitution_inputs(spec)
    rows = []
    for g, r in ((g, r) for g in p["gammas"] for r in p["radii"]):
        wall = Collision(
            gamma_n=g,
            v_n=p["v0"],
            radii=(r, r),
            shape=p["shape"],
            limit_damping=p["limit_damping"],
            y_reduced=p["y_reduced"],
            density=p["density"],
            gamma_s=p["gamma_s"],
            mu=p["mu"],
            wall=True,
            wall_mass=p["wall_mass"],
            drive_frequency=p["drive_frequency"],
        )
        ref, lmp = collide(wall, "reference"), collide(wall, "lammps")
        rows.append(_row(g, "grain-wall", r, wall.theory(), ref.epsilon, lmp.epsilon, lmp.contact_time))
        rep = restitution_report(g, p["v0"], (r, r), p["shape"], p["limit_damping"], p["y_reduced"], p["density"])
        theory = {
            "pade": rep["theory_pade"],
            "series": rep["theory_series"],
            "v_star": rep["v_star"],
            "hertz_time": rep["contact_time_hertz"],
        }
        rows.append(_row(g, "grain-grain", r, theory, rep["reference"], rep["lammps"], rep["contact_time"]))
    return {
        "inputs": p,
        "rows": rows,
        "method": "head-on collisions in both engines (shakerdeck.validation.two_body); the wall particle is "
        "driven at the spec's frequency and decelerates during the contact, the theory is two-body",
    }


def ensure_restitution(spec: Spec, outdir: Path) -> Path:
    """Write ``DIR/restitution.json`` unless one for the same inputs is there; returns its path."""
    path = outdir / RESTITUTION_FILE
    if path.is_file():
        try:
            if json.loads(path.read_text()).get("inputs") == json.loads(json.dumps(restitution_inputs(spec))):
                return path
        except json.JSONDecodeError:
            pass  # a damaged file is recomputed
    write_json_atomic(path, compute_restitution(spec))
    return path
