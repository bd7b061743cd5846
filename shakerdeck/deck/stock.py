"""The stock approximations of eqs. (1)-(4): ``pair granular`` (LAMMPS) and LIGGGHTS ``hertz/stiffness`` on radius
classes, with their per-type-pair coefficients and how far their ε(v₀) strays from the exact law (cgs).

Stock styles cannot give each radius pair its own damping: the grains are split into ``radius_classes`` types and
each type pair gets the coefficients of its representative radii; the deck header and the manifest state the
largest ε(v₀) error over all radius pairs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shakerdeck.deck import geometry
from shakerdeck.model import contact, restitution
from shakerdeck.specification import sizes
from shakerdeck.specification.derived import grain_mass, pair_effective, shear_mass
from shakerdeck.specification.schema import Spec


def radius_classes(spec: Spec) -> list[dict[str, float | int]]:
    """K equal-width radius classes for the stock/LIGGGHTS models: type, r_lo, r_hi, r_rep (midpoint).

    Class 1 keeps type 1; class k >= 2 becomes type k + 1 (type 2 stays the wall).
    """
    s = spec.system
    K = spec.material.radius_classes
    edges = np.linspace(s.radius_min, s.radius_max, K + 1)
    return [
        {
            "type": 1 if k == 0 else k + 2,
            "r_lo": float(edges[k]),
            "r_hi": float(edges[k + 1]),
            "r_rep": float(0.5 * (edges[k] + edges[k + 1])),
        }
        for k in range(K)
    ]


def wall_radius_span(spec: Spec) -> tuple[float, float]:
    """Smallest and largest wall particle radius (cm) over the rough walls (side walls and lid, bottom)."""
    walls = [k for k in ("side", "bottom") if getattr(spec.walls, k) == "rough"] or ["side", "bottom"]
    ranges = [sizes.wall_radius_range(spec, k) for k in walls]
    return min(r[0] for r in ranges), max(r[1] for r in ranges)


def stock_coefficients(spec: Spec, d: dict[str, Any]) -> dict[str, Any]:
    """Per-type-pair coefficients of the stock approximations and their deviation from eqs. (1)-(4).

    Both stock LAMMPS ``pair granular hertz ... damping viscoelastic`` and LIGGGHTS ``hertz/stiffness``
    write F_N = k_n √(R δ) δ + η₀ m_eff √(R δ) dδ/dt. With k_n = 2/3 Y/(1-ν²) the elastic part is eq. (1);
    the damping equals eq. (1)'s for η₀ = γ_n / m_eff, exact only for the class representatives, so a pair of
    actual radii sees an effective B' = B m_eff / m_eff,rep. The tangential damping η_t = x_γ η₀ a m_eff
    (LAMMPS) or γ_t a m_eff (LIGGGHTS) with contact radius a = √(R δ) equals γ_s m_eff at a = a_ref, the
    contact radius at maximal Hertz compression at v₀ = A ω. Stock m_eff of a grain–wall pair is the grain's
    mass (heavy walls), so with ``wall_mass = "own"`` γ_s is scaled by eq. (3)'s m_eff over the grain's mass.
    The grain–wall pair's representative wall radius is the middle of the wall radii (:func:`wall_radius_span`).
    """
    m = spec.material
    v0 = d["v_drive"]
    classes = radius_classes(spec)
    wall_type = 2
    kn = float(contact.hertz_stiffness(m.y_reduced, 1.0))  # k_n of F = k_n √(R δ) δ: 2/3 Y* = k / √R_eff
    pairs = []
    dev_max = 0.0
    eps_all: list[float] = []
    eps_exact_all: list[float] = []
    w_lo, w_hi = wall_radius_span(spec)
    r_wall_rep = 0.5 * (w_lo + w_hi)
    grid = 5  # radii sampled per class to measure the deviation
    for a_idx, ci in enumerate(classes):
        partners = [(cj, False) for cj in classes[a_idx:]] + [(None, True)]
        for cj, is_wall in partners:
            tj = wall_type if cj is None else cj["type"]
            rj_rep = r_wall_rep if cj is None else cj["r_rep"]
            r_rep, m_rep = pair_effective(spec, ci["r_rep"], rj_rep, wall=is_wall)
            shear_ratio = shear_mass(spec, ci["r_rep"], rj_rep, wall=is_wall) / m_rep  # ≠ 1: wall_mass own
            eta0 = m.gamma_n / m_rep
            delta = float(contact.hertz_max_compression(v0, r_rep, m_rep, m.y_reduced))
            a_ref = math.sqrt(r_rep * delta)
            ri = np.linspace(ci["r_lo"], ci["r_hi"], grid)
            rj = np.linspace(w_lo, w_hi, grid) if cj is None else np.linspace(cj["r_lo"], cj["r_hi"], grid)
            RI, RJ = np.meshgrid(ri, rj)
            r_eff, m_eff = pair_effective(spec, RI, RJ, wall=is_wall)
            eps_exact = restitution.epsilon_pade(d["B"], v0, r_eff, m_eff, m.y_reduced)
            eps_stock = restitution.epsilon_pade(d["B"] * m_eff / m_rep, v0, r_eff, m_eff, m.y_reduced)
            dev = float(np.max(np.abs(eps_stock - eps_exact)))
            dev_max = max(dev_max, dev)
            eps_all += list(np.ravel(eps_stock))
            eps_exact_all += list(np.ravel(eps_exact))
            pairs.append(
                {
                    "i": min(ci["type"], tj),
                    "j": max(ci["type"], tj),
                    "kn": kn,
                    "eta_n0": eta0,
                    "x_gamma_t": m.gamma_s * shear_ratio / (eta0 * a_ref),
                    "gamma_t": m.gamma_s * shear_ratio / a_ref,
                    "a_ref": a_ref,
                    "mu": m.mu,
                    "eps_dev_max": dev,
                }
            )
    return {
        "classes": classes,
        "pairs": pairs,
        "wall_type": wall_type,
        "n_types": len(classes) + 1,
        "deviation": {
            "epsilon_v0_max_abs_error": dev_max,
            "epsilon_v0_range_model": [float(min(eps_all)), float(max(eps_all))],
            "epsilon_v0_range_exact": [float(min(eps_exact_all)), float(max(eps_exact_all))],
            "notes": [
                "normal damping exact only for the class-representative radii (effective B' = B m_eff/m_eff,rep)",
                "tangential damping proportional to the contact radius a, equal to gamma_s m_eff at a = a_ref",
                "Coulomb limit uses the elastic normal force, not |F_N| of eq. (3)",
                "wall particles have 1e9 times the grain density instead of infinite mass",
                "one grain-wall coefficient set for all wall particle radii (representative: their middle)",
            ],
        },
    }


def flat_plate_coefficients(spec: Spec, d: dict[str, Any]) -> dict[str, Any]:
    """Per-radius-class coefficients of stock ``fix wall/gran/region granular`` plates (cgs) and their ε(v₀) error.

    A flat, infinitely heavy wall has R_eff = R_i and m_eff = m_i (eqs. (1)-(4) as the plugin's flat walls):
    η₀ = γ_n / m_rep makes the normal damping exact for the class representative r_rep (other radii: B' = B m_i /
    m_rep), x_γ = γ_s / (η₀ a_ref) the tangential damping γ_s m_i at the contact radius a_ref = √(r_rep ξ_max) of
    an impact at v₀ = A ω (LIGGGHTS: γ_t = γ_s / a_ref). One entry per class: the stock LAMMPS deck gives each class
    its own fix, the LIGGGHTS deck its own entry of the per-type-pair matrices.
    """
    m = spec.material
    v0 = d["v_drive"]
    out, dev_max, eps_all, eps_exact_all = [], 0.0, [], []
    for c in radius_classes(spec):
        r_rep = c["r_rep"]
        m_rep = float(grain_mass(spec, r_rep))
        eta0 = m.gamma_n / m_rep
        a_ref = math.sqrt(r_rep * float(contact.hertz_max_compression(v0, r_rep, m_rep, m.y_reduced)))
        r = np.linspace(c["r_lo"], c["r_hi"], 9)
        mi = np.asarray(grain_mass(spec, r))
        eps_exact = restitution.epsilon_pade(d["B"], v0, r, mi, m.y_reduced)
        eps_stock = restitution.epsilon_pade(d["B"] * mi / m_rep, v0, r, mi, m.y_reduced)
        dev = float(np.max(np.abs(eps_stock - eps_exact)))
        dev_max = max(dev_max, dev)
        eps_all += list(eps_stock)
        eps_exact_all += list(eps_exact)
        out.append(
            {
                "type": c["type"],
                "kn": float(contact.hertz_stiffness(m.y_reduced, 1.0)),
                "eta_n0": eta0,
                "x_gamma_t": m.gamma_s / (eta0 * a_ref),
                "gamma_t": m.gamma_s / a_ref,
                "a_ref": a_ref,
                "mu": m.mu,
                "eps_dev_max": dev,
            }
        )
    return {
        "classes": out,
        "epsilon_v0_max_abs_error": dev_max,
        "epsilon_v0_range_model": [float(min(eps_all)), float(max(eps_all))],
        "epsilon_v0_range_exact": [float(min(eps_exact_all)), float(max(eps_exact_all))],
    }


def class_ids(conf: geometry.Configuration, stock: dict[str, Any]) -> dict[int, list[int]]:
    """Atom ids (1-based) of the grains in each radius class."""
    out: dict[int, list[int]] = {}
    r = conf.radius
    grains = np.flatnonzero(~conf.is_wall)
    classes = stock["classes"]
    for k, c in enumerate(classes):
        upper = r[grains] < c["r_hi"] if k < len(classes) - 1 else np.ones(grains.size, bool)
        sel = grains[(r[grains] >= c["r_lo"]) & upper] if k > 0 else grains[upper]
        out[c["type"]] = [int(i) + 1 for i in sel]
    return out


def liggghts_matrices(stock: dict[str, Any], plates: dict[str, Any] | None = None) -> dict[str, str]:
    """Row-major per-type-pair matrices for LIGGGHTS ``property/global ... peratomtypepair``; with ``plates``
    (:func:`flat_plate_coefficients`) one more type, the smooth plates' mesh, with each class's flat-plate
    coefficients against it."""
    n = stock["n_types"] + (1 if plates is not None else 0)
    mats = {name: np.zeros((n, n)) for name in ("kn", "kt", "gamman", "gammat", "mu")}
    mats["kn"][:] = stock["pairs"][0]["kn"]  # the wall-wall (and plate-wall) entries are never used
    pairs = list(stock["pairs"])
    if plates is not None:
        pairs += [{**c, "i": c["type"], "j": n} for c in plates["classes"]]
    for p in pairs:
        for a, b in ((p["i"] - 1, p["j"] - 1), (p["j"] - 1, p["i"] - 1)):
            mats["gamman"][a, b] = p["eta_n0"]
            mats["gammat"][a, b] = p["gamma_t"]
            mats["mu"][a, b] = p["mu"]
    return {k: " ".join(f"{v:.10g}" for v in m.ravel()) for k, m in mats.items()}
