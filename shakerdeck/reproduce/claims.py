"""The paper's claims, each with the rule that turns this study's measurements into a verdict.

:data:`CLAIMS` is the one table: a claim's name, the paper's statement, the rule (in words, shown in the report
next to the verdict) and the function that applies it to a :class:`~shakerdeck.reproduce.readings.Study`. A
verdict is ``agrees``, ``disagrees`` or ``inconclusive``; every function also returns the measured value as text
and the files behind it. Nothing here knows what the data "should" show: the rules were written from the
paper's text, and a claim the data contradict is reported as disagreeing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from shakerdeck.reproduce.readings import Frame, Study, seed_analysis_dir
from shakerdeck.reproduce.transitions import TRANSITIONS, transition_readings, transition_text, transition_verdict
from shakerdeck.reproduce.verdicts import AGREES, DISAGREES, INCONCLUSIVE, Verdict, combine

SURFACE_TOLERANCE = 0.10
"""A surface height agrees with the paper's y ≈ 60 within 10 %."""
BOTTOM_ROWS = (1, 5)
"""Thickness (rows of cells, one cell ≈ one mean grain diameter) that counts as "about 3 particle rows"."""


@dataclass(frozen=True)
class Claim:
    """One row of the claims table."""

    name: str
    paper: str
    rule: str
    judge: Callable[[Study], Verdict] = field(repr=False)


def _majority(per_run: Sequence[str]) -> str:
    """All runs agree → agrees; all disagree → disagrees; otherwise (mixed, unclear, none) inconclusive."""
    if not per_run:
        return INCONCLUSIVE
    return combine(per_run) if per_run[0] in (AGREES, DISAGREES) else INCONCLUSIVE


def _sources(frames: Sequence[Frame]) -> tuple[str, ...]:
    return tuple(str(f.rundir) for f in frames)


def _g(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:g}"


# ---------------------------------------------------------------------------------------------- restitution


def _eta(study: Study, gamma_n: float) -> Verdict:
    res = study.restitution or {}
    rows = [r for r in res.get("rows", []) if math.isclose(r["gamma_n"], gamma_n)]
    wall = sorted((r for r in rows if r["contact"] == "grain-wall"), key=lambda r: r["radius"])
    if not wall:
        return Verdict(f"no grain–wall row for γ_n = {gamma_n:g} in restitution.json", INCONCLUSIVE)
    paper = wall[0]["paper_eta"]
    lmp = [r["eta"]["lammps"] for r in wall]
    spread = max(abs(r["eta"]["lammps"] - r["eta"]["reference"]) / max(r["eta"]["reference"], 1e-12) for r in rows)
    mid = wall[len(wall) // 2]
    grain = [r for r in rows if r["contact"] == "grain-grain" and math.isclose(r["radius"], mid["radius"])]
    text = (f"grain–wall η (LAMMPS) {min(lmp):.1%} … {max(lmp):.1%} over radii "
            + ", ".join(f"{r['radius']:g}" for r in wall) + f" cm; {mid['eta']['lammps']:.1%} at r = "
            f"{mid['radius']:g} (reference {mid['eta']['reference']:.1%}, theory {mid['eta']['theory_pade']:.1%})")
    if grain:
        text += f"; grain–grain {grain[0]['eta']['lammps']:.1%}"
    src = (str(study.outdir / "restitution.json"),)
    if spread > 0.02:
        return Verdict(text + f"; LAMMPS and reference differ by {spread:.1%}", INCONCLUSIVE, src)
    verdict = AGREES if min(lmp) <= paper <= max(lmp) else DISAGREES
    return Verdict(text, verdict, src)


ETA_RULE = ("agrees if the paper's η lies within the range of LAMMPS's grain–wall η over the grain sizes of the box "
            "(smallest, mean, largest radius against a wall particle of that radius, v₀ = A·2πf); disagrees "
            "otherwise; inconclusive if LAMMPS and the reference integrator differ by more than 2 % on any row or "
            "restitution.json lacks the rows")


# -------------------------------------------------------------------------------------- the pattern at 1e4


def _wall_band_text(f: Frame) -> str:
    band = f.pattern.get("wall_band_uy") or {}
    parts = [f"{side} {band[side]['mean']:+.1f} ± {band[side]['sem']:.1f}" for side in ("left", "right")
             if isinstance(band.get(side), dict) and band[side].get("mean") is not None]
    return f"wall-band u_y {', '.join(parts)} cm/s" if parts else "wall-band u_y not in pattern.json"


def _pattern_text(f: Frame) -> str:
    wf = f.pattern.get("wall_flow") or {}
    return (f"seed {f.seed}: {f.pattern.get('pattern')} ({f.pattern.get('n_bulk_rolls')} bulk, "
            f"{f.pattern.get('n_surface_rolls')} surface rolls), wall flow {wf.get('left')}/{wf.get('right')}, "
            + _wall_band_text(f))


def high_damping_run(f: Frame) -> str:
    """One run at the highest γ_n: two bulk rolls, no surface roll, downward flow at both walls?"""
    p = f.pattern
    wf = p.get("wall_flow") or {}
    sides = [wf.get("left"), wf.get("right")]
    if p.get("n_bulk_rolls") == 2 and p.get("n_surface_rolls") == 0 and sides == ["down", "down"]:
        return AGREES
    if ("down" not in sides and "up" in sides) or (p.get("n_bulk_rolls") == 0 and (p.get("n_surface_rolls") or 0) > 0):
        return DISAGREES
    return INCONCLUSIVE


def _high_damping(study: Study) -> Verdict:
    runs = study.at(1.0e4)
    if not runs:
        return Verdict("no analysed run at γ_n = 1e4", INCONCLUSIVE)
    per_run = [high_damping_run(f) for f in runs]
    text = "; ".join(f"{_pattern_text(f)} → {v}" for f, v in zip(runs, per_run, strict=True))
    return Verdict(text, _majority(per_run), _sources(runs))


HIGH_DAMPING_RULE = ("per run at γ_n = 1e4 (every seed): agrees if pattern.json finds 2 bulk rolls, 0 surface rolls "
                     "and wall flow 'down' at both walls; disagrees if neither wall flows down and one flows up, or "
                     "there are surface rolls and no bulk roll; the verdict is the runs' common one, else "
                     "inconclusive")


def _transition_claim(key: str) -> Callable[[Study], Verdict]:
    def judge(study: Study) -> Verdict:
        paper = TRANSITIONS[key].paper
        readings = transition_readings(study, key)
        verdicts = [transition_verdict(t, paper, g) for _, t, g in readings]
        text = "; ".join(f"{where}: {transition_text(t, key)}" for where, t, _ in readings)
        srcs = [str(study.outdir / "fig3" / "analysis" / "transitions.json")]
        srcs += [str(seed_analysis_dir(study.outdir, int(w.split()[1])) / "transitions.json")
                 for w, _, _ in readings if w.startswith("seed")]
        return Verdict(text, combine(verdicts) if readings[0][1] else INCONCLUSIVE, tuple(srcs))
    return judge


SURFACE_RULE = ("agrees if the transition found in Fig. 3 (from pattern.json: n_surface_rolls > 0 first; and from "
                "the x = 0.3 L section: white surface rows over black subsurface rows first), and in every seed's "
                "sweep (from pattern.json), is bracketed by points overlapping [1000, 4000]; disagrees if all of "
                "these place it outside (or never, or already at the highest γ_n while the sweep spans the "
                "paper's value); inconclusive when they differ")
WALL_RULE = ("as the row above, for 'downward flow at either wall' turning false (pattern.json) and the x = 0.1 L "
             "section's mean u_y turning from significantly negative to not, against [100, 400]")


# ------------------------------------------------------------------------------------- roll arrangements


def coexisting_run(f: Frame) -> str:
    """Surface and bulk rolls together, a surface roll above a bulk roll on the same side?"""
    rolls = f.pattern.get("rolls") or []
    for side in ("left", "right"):
        bulk = [r["centre"][1] for r in rolls if r["kind"] == "bulk" and r["side"] == side]
        surf = [r["centre"][1] for r in rolls if r["kind"] == "surface" and r["side"] == side]
        if bulk and surf and max(surf) > min(bulk):
            return AGREES
    return DISAGREES


def _coexistence(study: Study) -> Verdict:
    runs = [f for f in study.distinct() if 200.0 < f.gamma_n < 2000.0]
    if not runs:
        return Verdict("no analysed run with 200 < γ_n < 2000", INCONCLUSIVE)
    per_run = [coexisting_run(f) for f in runs]
    k = per_run.count(AGREES)
    verdict = AGREES if k >= 2 * len(runs) / 3 else DISAGREES if k <= len(runs) / 3 else INCONCLUSIVE
    pats = ", ".join(f"{_g(f.gamma_n)} (seed {f.seed}): {f.pattern.get('pattern')}" for f in runs)
    return Verdict(f"{k} of {len(runs)} runs with a surface roll above a bulk roll; {pats}", verdict, _sources(runs))


COEXISTENCE_RULE = ("runs with 200 < γ_n < 2000 (all sweeps and seeds): a run agrees if on one side a surface roll's "
                    "centre lies above a bulk roll's (the two kinds turn in opposite senses by definition); agrees "
                    "if at least 2/3 of the runs do, disagrees if at most 1/3 do, else inconclusive")


def low_damping_run(f: Frame) -> str:
    """No bulk roll left, surface rolls present?"""
    nb, ns = f.pattern.get("n_bulk_rolls") or 0, f.pattern.get("n_surface_rolls") or 0
    if nb == 0 and ns > 0:
        return AGREES
    return DISAGREES if nb > 0 else INCONCLUSIVE


def _low_damping(study: Study) -> Verdict:
    frames = study.distinct()
    if not frames:
        return Verdict("no analysed run", INCONCLUSIVE)
    lowest = min(f.gamma_n for f in frames)
    runs = study.at(lowest)
    per_run = [low_damping_run(f) for f in runs]
    text = f"γ_n = {lowest:g}: " + "; ".join(f"{_pattern_text(f)} → {v}" for f, v in zip(runs, per_run, strict=True))
    return Verdict(text, _majority(per_run), _sources(runs))


LOW_DAMPING_RULE = ("per run at the lowest γ_n of the study (every seed): agrees if pattern.json finds no bulk roll "
                    "and at least one surface roll, disagrees if it finds a bulk roll; the runs' common verdict, "
                    "else inconclusive")


# -------------------------------------------------------------------------------------- bottom and surface


def bottom_layer_run(f: Frame) -> bool:
    """A bottom layer of about 3 rows at x = 0.3 L that moves differently from the rows above it?"""
    b = f.bottom
    return bool(b.get("different")) and BOTTOM_ROWS[0] <= int(b.get("rows", 0)) <= BOTTOM_ROWS[1]


def _bottom_layer(study: Study) -> Verdict:
    runs = study.distinct()
    if not runs:
        return Verdict("no analysed run", INCONCLUSIVE)
    present = [bottom_layer_run(f) for f in runs]
    k = sum(present)
    rows = sorted(int(f.bottom.get("rows", 0)) for f in runs)
    speeds = [f.bottom["layer"].mean for f in runs if f.bottom.get("rows")]
    text = (f"present in {k} of {len(runs)} runs; thickness {rows[0]}–{rows[-1]} rows (median "
            f"{rows[len(rows) // 2]}) of {_g(runs[0].bottom.get('cell_cm'))} cm")
    if speeds:
        text += f"; its u_x at x = 0.3 L {min(speeds):+.1f} … {max(speeds):+.1f} cm/s"
    verdict = AGREES if k == len(runs) else DISAGREES if k <= len(runs) / 2 else INCONCLUSIVE
    return Verdict(text, verdict, _sources(runs))


BOTTOM_RULE = (f"per run (all sweeps): at x = 0.3 L the lowest rows whose u_x keeps the sign of the lowest row "
               f"(each significant) form a layer of {BOTTOM_ROWS[0]}–{BOTTOM_ROWS[1]} rows, and the 3 rows above it "
               "are of the other sign or not significant; agrees if every run has it, disagrees if at most half do, "
               "else inconclusive")


def _surface(study: Study) -> Verdict:
    runs = study.distinct()
    heights = [f.pattern.get("surface_height") for f in runs]
    heights = [h for h in heights if h is not None]
    if not heights:
        return Verdict("no surface height in pattern.json", INCONCLUSIVE)
    inside = [abs(h - 60.0) <= SURFACE_TOLERANCE * 60.0 for h in heights]
    text = f"half bulk packing (surface_height): {min(heights):.1f} … {max(heights):.1f} cm over {len(heights)} runs"
    others: dict[str, list[float]] = {}
    for f in runs:
        for k, v in (f.pattern.get("surface_heights") or {}).items():
            if v is not None and k != "half_bulk_packing":
                others.setdefault(k, []).append(float(v))
    for k, vs in others.items():
        near = " (≈ 60)" if all(abs(v - 60.0) <= SURFACE_TOLERANCE * 60.0 for v in vs) else ""
        text += f"; {k.replace('_', ' ')}: {min(vs):.1f} … {max(vs):.1f}{near}"
    verdict = AGREES if all(inside) else DISAGREES if not any(inside) else INCONCLUSIVE
    return Verdict(text, verdict, _sources(runs))


SURFACE_HEIGHT_RULE = ("surface_height of pattern.json (packing at half its bulk value) of every run: agrees if "
                       "all lie within 10 % of 60 cm, disagrees if none does, else inconclusive; the other "
                       "definitions of pattern.json's surface_heights are shown, marked (≈ 60) where all their "
                       "values are within 10 %")


CLAIMS: tuple[Claim, ...] = (
    Claim("eta_1e4", "η = 1 − ε² is typically 50 % at γ_n = 1e4 for v₀ ≈ A·2πf (collisions with the incoming wall)",
          ETA_RULE, lambda s: _eta(s, 1.0e4)),
    Claim("eta_1e3", "η is reduced to 5 % at γ_n = 1e3 (same v₀)", ETA_RULE, lambda s: _eta(s, 1.0e3)),
    Claim("high_damping", "γ_n = 1e4: only two rolls, grains slide down the walls, no surface rolls (Fig. 2, first "
          "frame)", HIGH_DAMPING_RULE, _high_damping),
    Claim("surface_rolls", "surface rolls appear below γ_n ≈ 2000: white surface shades over black subsurface ones at "
          "x = 30 (Fig. 3 left)", SURFACE_RULE, _transition_claim("surface")),
    Claim("wall_flow", "the downward flow along the wall (black area at x = 10, Fig. 3 right) vanishes at γ_n ≈ 200",
          WALL_RULE, _transition_claim("wall")),
    Claim("coexistence", "for 200 ≲ γ_n ≲ 2000 surface and inner rolls coexist, rotating in opposite directions",
          COEXISTENCE_RULE, _coexistence),
    Claim("low_damping", "at the lowest γ_n the original (bulk) rolls have vanished and surface rolls fill a large "
          "part of the system", LOW_DAMPING_RULE, _low_damping),
    Claim("bottom_layer", "a thin layer of about 3 particle rows at the bottom moves differently, in every frame",
          BOTTOM_RULE, _bottom_layer),
    Claim("free_surface", "the free surface lies at y ≈ 60 (Fig. 3's vertical axis)", SURFACE_HEIGHT_RULE, _surface),
)


def judge_all(study: Study) -> list[tuple[Claim, Verdict]]:
    """Every claim of :data:`CLAIMS` with its verdict on ``study``."""
    return [(c, c.judge(study)) for c in CLAIMS]
