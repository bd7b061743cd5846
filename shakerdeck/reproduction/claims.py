"""The paper's claims, each with the rule that turns this study's measurements into a verdict.

:data:`CLAIMS` is the one table: a claim's name, the paper's statement, the rule (in words, shown in the report
next to the verdict) and the function that applies it to a :class:`~shakerdeck.reproduction.readings.Reproduction`. A
verdict is ``agrees``, ``disagrees`` or ``inconclusive``; every function also returns the measured value as text
and the files behind it. Nothing here knows what the data "should" show: the rules were written from the
paper's text, and a claim the data contradict is reported as disagreeing.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from shakerdeck.regime.reading import MapReading, boundary_groups, collapse_spread
from shakerdeck.reproduction.mapclaims import (
    alpha_fit,
    alpha_verdict,
    averaging_map,
    common_value_chi2,
    crossing_epsilons,
    has_error_model,
    intervals_verdict,
    judge_maps,
    line_intervals,
    point_sign,
    restitution_points,
    restitution_verdict,
)
from shakerdeck.reproduction.readings import Reproduction, RunReading, seed_analysis_dir
from shakerdeck.reproduction.transitions import (
    TRANSITIONS,
    transition_readings,
    transition_text,
    transition_verdict,
)
from shakerdeck.reproduction.verdicts import AGREES, DISAGREES, INCONCLUSIVE, Verdict, combine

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
    judge: Callable[[Reproduction], Verdict] = field(repr=False)


def _majority(per_run: Sequence[str]) -> str:
    """All runs agree → agrees; all disagree → disagrees; otherwise (mixed, unclear, none) inconclusive."""
    if not per_run:
        return INCONCLUSIVE
    return combine(per_run) if per_run[0] in (AGREES, DISAGREES) else INCONCLUSIVE


def _sources(frames: Sequence[RunReading]) -> tuple[str, ...]:
    return tuple(str(f.rundir) for f in frames)


def _g(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:g}"


# ---------------------------------------------------------------------------------------------- restitution


def _eta(study: Reproduction, gamma_n: float) -> Verdict:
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
    text = (
        f"grain–wall η (LAMMPS) {min(lmp):.1%} … {max(lmp):.1%} over radii "
        + ", ".join(f"{r['radius']:g}" for r in wall)
        + f" cm; {mid['eta']['lammps']:.1%} at r = "
        f"{mid['radius']:g} (reference {mid['eta']['reference']:.1%}, theory {mid['eta']['theory_pade']:.1%})"
    )
    if grain:
        text += f"; grain–grain {grain[0]['eta']['lammps']:.1%}"
    src = (str(study.outdir / "restitution.json"),)
    if spread > 0.02:
        return Verdict(text + f"; LAMMPS and reference differ by {spread:.1%}", INCONCLUSIVE, src)
    verdict = AGREES if min(lmp) <= paper <= max(lmp) else DISAGREES
    return Verdict(text, verdict, src)


ETA_RULE = (
    "agrees if the paper's η lies within the range of LAMMPS's grain–wall η over the grain sizes of the box "
    "(smallest, mean, largest radius against a wall particle of that radius, v₀ = A·2πf); disagrees "
    "otherwise; inconclusive if LAMMPS and the reference integrator differ by more than 2 % on any row or "
    "restitution.json lacks the rows"
)


# -------------------------------------------------------------------------------------- the pattern at 1e4


def _wall_band_text(f: RunReading) -> str:
    band = f.pattern.get("wall_band_uy") or {}
    parts = [
        f"{side} {band[side]['mean']:+.1f} ± {band[side]['sem']:.1f}"
        for side in ("left", "right")
        if isinstance(band.get(side), dict) and band[side].get("mean") is not None
    ]
    return f"wall-band u_y {', '.join(parts)} cm/s" if parts else "wall-band u_y not in pattern.json"


def _pattern_text(f: RunReading) -> str:
    wf = f.pattern.get("wall_flow") or {}
    return (
        f"seed {f.seed}: {f.pattern.get('pattern')} ({f.pattern.get('n_bulk_rolls')} bulk, "
        f"{f.pattern.get('n_surface_rolls')} surface rolls), wall flow {wf.get('left')}/{wf.get('right')}, "
        + _wall_band_text(f)
    )


def high_damping_run(f: RunReading) -> str:
    """One run at the highest γ_n: two bulk rolls, no surface roll, downward flow at both walls?"""
    p = f.pattern
    wf = p.get("wall_flow") or {}
    sides = [wf.get("left"), wf.get("right")]
    if p.get("n_bulk_rolls") == 2 and p.get("n_surface_rolls") == 0 and sides == ["down", "down"]:
        return AGREES
    if ("down" not in sides and "up" in sides) or (p.get("n_bulk_rolls") == 0 and (p.get("n_surface_rolls") or 0) > 0):
        return DISAGREES
    return INCONCLUSIVE


def _high_damping(study: Reproduction) -> Verdict:
    runs = study.at(1.0e4)
    if not runs:
        return Verdict("no analysed run at γ_n = 1e4", INCONCLUSIVE)
    per_run = [high_damping_run(f) for f in runs]
    text = "; ".join(f"{_pattern_text(f)} → {v}" for f, v in zip(runs, per_run, strict=True))
    return Verdict(text, _majority(per_run), _sources(runs))


HIGH_DAMPING_RULE = (
    "per run at γ_n = 1e4 (every seed): agrees if pattern.json finds 2 bulk rolls, 0 surface rolls "
    "and wall flow 'down' at both walls; disagrees if neither wall flows down and one flows up, or "
    "there are surface rolls and no bulk roll; the verdict is the runs' common one, else "
    "inconclusive"
)


def _transition_claim(key: str) -> Callable[[Reproduction], Verdict]:
    def judge(study: Reproduction) -> Verdict:
        paper = TRANSITIONS[key].paper
        readings = transition_readings(study, key)
        verdicts = [transition_verdict(t, paper, g) for _, t, g in readings]
        text = "; ".join(f"{where}: {transition_text(t, key)}" for where, t, _ in readings)
        srcs = [str(study.outdir / "fig3" / "analysis" / "transitions.json")]
        srcs += [
            str(seed_analysis_dir(study.outdir, int(w.split()[1])) / "transitions.json")
            for w, _, _ in readings
            if w.startswith("seed")
        ]
        return Verdict(text, combine(verdicts) if readings[0][1] else INCONCLUSIVE, tuple(srcs))

    return judge


SURFACE_RULE = (
    "agrees if the transition found in Fig. 3 (from pattern.json: n_surface_rolls > 0 first; and from "
    "the x = 0.3 L section: white surface rows over black subsurface rows first), and in every seed's "
    "sweep (from pattern.json), is bracketed by points overlapping [1000, 4000]; disagrees if all of "
    "these place it outside (or never, or already at the highest γ_n while the sweep spans the "
    "paper's value); inconclusive when they differ"
)
WALL_RULE = (
    "as the row above, for 'downward flow at either wall' turning false (pattern.json) and the x = 0.1 L "
    "section's mean u_y turning from significantly negative to not, against [100, 400]"
)


# ------------------------------------------------------------------------------------- roll arrangements


def coexisting_run(f: RunReading) -> str:
    """Surface and bulk rolls together, a surface roll above a bulk roll on the same side?"""
    rolls = f.pattern.get("rolls") or []
    for side in ("left", "right"):
        bulk = [r["centre"][1] for r in rolls if r["kind"] == "bulk" and r["side"] == side]
        surf = [r["centre"][1] for r in rolls if r["kind"] == "surface" and r["side"] == side]
        if bulk and surf and max(surf) > min(bulk):
            return AGREES
    return DISAGREES


def _coexistence(study: Reproduction) -> Verdict:
    runs = [f for f in study.distinct() if 200.0 < f.gamma_n < 2000.0]
    if not runs:
        return Verdict("no analysed run with 200 < γ_n < 2000", INCONCLUSIVE)
    per_run = [coexisting_run(f) for f in runs]
    k = per_run.count(AGREES)
    verdict = AGREES if k >= 2 * len(runs) / 3 else DISAGREES if k <= len(runs) / 3 else INCONCLUSIVE
    pats = ", ".join(f"{_g(f.gamma_n)} (seed {f.seed}): {f.pattern.get('pattern')}" for f in runs)
    return Verdict(f"{k} of {len(runs)} runs with a surface roll above a bulk roll; {pats}", verdict, _sources(runs))


COEXISTENCE_RULE = (
    "runs with 200 < γ_n < 2000 (all sweeps and seeds): a run agrees if on one side a surface roll's "
    "centre lies above a bulk roll's (the two kinds turn in opposite senses by definition); agrees "
    "if at least 2/3 of the runs do, disagrees if at most 1/3 do, else inconclusive"
)


def low_damping_run(f: RunReading) -> str:
    """No bulk roll left, surface rolls present?"""
    nb, ns = f.pattern.get("n_bulk_rolls") or 0, f.pattern.get("n_surface_rolls") or 0
    if nb == 0 and ns > 0:
        return AGREES
    return DISAGREES if nb > 0 else INCONCLUSIVE


def _low_damping(study: Reproduction) -> Verdict:
    frames = study.distinct()
    if not frames:
        return Verdict("no analysed run", INCONCLUSIVE)
    lowest = min(f.gamma_n for f in frames)
    runs = study.at(lowest)
    per_run = [low_damping_run(f) for f in runs]
    text = f"γ_n = {lowest:g}: " + "; ".join(f"{_pattern_text(f)} → {v}" for f, v in zip(runs, per_run, strict=True))
    return Verdict(text, _majority(per_run), _sources(runs))


LOW_DAMPING_RULE = (
    "per run at the lowest γ_n of the study (every seed): agrees if pattern.json finds no bulk roll "
    "and at least one surface roll, disagrees if it finds a bulk roll; the runs' common verdict, "
    "else inconclusive"
)


# -------------------------------------------------------------------------------------- bottom and surface


def bottom_layer_run(f: RunReading) -> bool:
    """A bottom layer of about 3 rows at x = 0.3 L that moves differently from the rows above it?"""
    b = f.bottom
    return bool(b.get("different")) and BOTTOM_ROWS[0] <= int(b.get("rows", 0)) <= BOTTOM_ROWS[1]


def _bottom_layer(study: Reproduction) -> Verdict:
    runs = study.distinct()
    if not runs:
        return Verdict("no analysed run", INCONCLUSIVE)
    present = [bottom_layer_run(f) for f in runs]
    k = sum(present)
    rows = sorted(int(f.bottom.get("rows", 0)) for f in runs)
    speeds = [f.bottom["layer"].mean for f in runs if f.bottom.get("rows")]
    k_any = sum(bool(f.bottom.get("different")) for f in runs)
    text = (
        f"present ({BOTTOM_ROWS[0]}–{BOTTOM_ROWS[1]} rows moving differently) in {k} of {len(runs)} runs; a "
        f"differently moving bottom layer of any thickness in {k_any} of {len(runs)}; thickness {rows[0]}–"
        f"{rows[-1]} rows (median {rows[len(rows) // 2]}) of {_g(runs[0].bottom.get('cell_cm'))} cm"
    )
    if speeds:
        text += f"; its u_x at x = 0.3 L {min(speeds):+.1f} … {max(speeds):+.1f} cm/s"
    verdict = AGREES if k == len(runs) else DISAGREES if k <= len(runs) / 2 else INCONCLUSIVE
    return Verdict(text, verdict, _sources(runs))


BOTTOM_RULE = (
    f"per run (all sweeps): at x = 0.3 L the lowest rows whose u_x keeps the sign of the lowest row "
    f"(each significant) form a layer of {BOTTOM_ROWS[0]}–{BOTTOM_ROWS[1]} rows, and the 3 rows above it "
    "are of the other sign or not significant; agrees if every run has it, disagrees if at most half do, "
    "else inconclusive"
)


def _surface(study: Reproduction) -> Verdict:
    runs = study.distinct()
    heights = [h for f in runs if (h := f.pattern.get("surface_height")) is not None]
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


SURFACE_HEIGHT_RULE = (
    "surface_height of pattern.json (packing at half its bulk value) of every run: agrees if "
    "all lie within 10 % of 60 cm, disagrees if none does, else inconclusive; the other "
    "definitions of pattern.json's surface_heights are shown, marked (≈ 60) where all their "
    "values are within 10 %"
)


# ------------------------------------------------------------------------------------------ regime maps

INDICATOR_FACTOR = 2.0
"""Claim 3: Aω/√(gL) is "much better" when the boundaries' spread in it is at most half their spread in Γ."""


def _sign(row: dict) -> int | None:
    """+1 / −1 for a decided point (the error model's seeds' mean and ``decided``; an older table: the row's
    |u_y| ≥ 2 SE), ``None`` otherwise (:func:`shakerdeck.reproduction.mapclaims.point_sign`)."""
    return point_sign(row)


def _u(row: dict) -> float:
    """The point's u_y: the seeds' mean where the table has it, else the row's."""
    v = row.get("seeds_mean") if row.get("decided") is not None else row.get("wall_band_uy_both")
    return float(v) if isinstance(v, float) else math.nan


def _has_surface_rolls(row: dict) -> bool | None:
    """Surface rolls present (``n_surface_rolls > 0``), ``None`` without an analysis."""
    n = row.get("n_surface_rolls")
    return None if row.get("pattern") is None or not isinstance(n, float) else n > 0


def _lines(m: MapReading, role: str) -> list[tuple[str, object, list[dict]]]:
    """(fixed name, fixed value, rows) of the lines of ``m``'s grid (spec seed) along its axis of ``role``
    (``drive``, ``damping``); none if it has no such axis."""
    w = m.axis_of(role)
    if w is None:
        return []
    along, other = m.axis(w)["name"], m.axis("y" if w == "x" else "x")["name"]
    groups: dict[str, tuple[object, list[dict]]] = {}
    for r in m.base_seed_rows:
        groups.setdefault(repr(r.get(other)), (r.get(other), []))[1].append(r)

    def position(r: dict) -> float:
        v = r.get(along)
        return v if isinstance(v, float) else 0.0

    return [(other, v, sorted(rs, key=position)) for v, rs in groups.values()]


def _finished(study: Reproduction) -> list[MapReading]:
    """The maps whose every stage has finished (``map.json``'s ``complete``); a map still running is left out."""
    return [m for m in study.maps if m.identity.get("complete") is True]


def _no_map(what: str) -> Verdict:
    return Verdict(
        f"no finished regime map {what} (give reproduce --map DIR, or put shakerdeck map folders in DIR/maps/)",
        INCONCLUSIVE,
    )


def _lower_acceleration(study: Reproduction) -> Verdict:
    lines = [(m, *ln) for m in _finished(study) for ln in _lines(m, "drive")]
    lines = [ln for ln in lines if len({round(r.get("Gamma") or 0.0, 9) for r in ln[3]}) > 1]
    if not lines:
        return _no_map("along a drive quantity that changes Γ")
    flips: list[str] = []
    steady: list[str] = []
    changing: list[str] = []
    for m, name, value, rows in lines:
        decided = [(r["Gamma"], s) for r in rows if (s := _sign(r)) is not None]
        where = f"{m.label}: {name} = {_g(value) if isinstance(value, float) else value}"
        classes = sorted({str(r["pattern"]) for r in rows if r.get("pattern") is not None})
        if {s for _, s in decided} == {1, -1}:
            ups = [g for g, s in decided if s > 0]
            downs = [g for g, s in decided if s < 0]
            flips.append(
                f"{where}: u_y up at Γ = {', '.join(f'{g:.3g}' for g in ups)}, down at "
                f"Γ = {', '.join(f'{g:.3g}' for g in downs)}"
            )
        elif len(decided) >= 2:
            us = [abs(_u(r)) for r in rows if _sign(r) is not None]
            text = (
                f"{where}: {'up' if decided[0][1] > 0 else 'down'} at all {len(decided)} decided points, "
                f"|u_y| {min(us):.2g} … {max(us):.2g} cm/s over Γ {min(g for g, _ in decided):.3g} … "
                f"{max(g for g, _ in decided):.3g}, pattern {'/'.join(classes)}"
            )
            (changing if len(classes) > 1 else steady).append(text)
    sources = tuple(dict.fromkeys(str(m.root) for m, *_ in lines))
    wall_classes = [r.get("wall_class_both") for _, _, _, rows in lines for r in rows if r.get("wall_class_both")]
    layered = (
        (
            f" (depth-resolved class, not used by the rule: layered at {wall_classes.count('layered')} of "
            f"{len(wall_classes)} grid points)"
        )
        if wall_classes
        else ""
    )
    if flips:
        return Verdict("the wall flow reverses as Γ changes: " + "; ".join(flips) + layered, DISAGREES, sources)
    if not steady and not changing:
        return Verdict("no line along the drive has 2 decided points", INCONCLUSIVE, sources)
    if changing:
        return Verdict(
            "same sense of the wall flow, but the pattern class changes: " + "; ".join(changing) + layered,
            INCONCLUSIVE,
            sources,
        )
    return Verdict("; ".join(steady) + layered, AGREES, sources)


LOWER_ACCELERATION_RULE = (
    "from every regime map (reproduce --map) with an axis along a drive quantity that changes Γ = Aω²/g: along each "
    "line of the grid at fixed other knob, disagrees if two decided points (the seeds' mean wall-band u_y of both "
    "walls, |u_y| ≥ z SE of the map's error model, docs/REGISTERED.md; a table without it: the row's |u_y| ≥ 2 "
    "SE) have opposite signs (the wall flow reverses); agrees if every line with at least 2 decided points "
    "keeps one sign and one pattern class; inconclusive otherwise (the class changes without a reversal, or no line "
    "has 2 decided points, or there is no such map)"
)


def _property_transitions(m: MapReading, prop: Callable[[dict], object]) -> tuple[str, str]:
    """(verdict, text) of one property's transitions along the damping axis of ``m``, one interval per line at
    fixed drive: see :data:`AMPLITUDE_RULE`."""
    lines = []
    for _, value, rows in _lines(m, "damping"):
        pts = [(r["gamma_n"], prop(r)) for r in rows if prop(r) is not None and isinstance(r.get("gamma_n"), float)]
        lines.append((_g(value) if isinstance(value, float) else str(value), pts))
    ivs = line_intervals(lines)
    verdict, text = intervals_verdict(ivs)
    return verdict, text + f" ({len(ivs)} lines)"


def _amplitude_dependence(study: Reproduction) -> Verdict:
    maps = [m for m in _finished(study) if m.axis_of("damping") and m.axis_of("drive")]
    if not maps:
        return _no_map("over a drive quantity × γ_n")
    verdicts, parts = [], []
    for m in maps:
        aw = [r["v_drive_cm_s"] for r in m.base_seed_rows if isinstance(r.get("v_drive_cm_s"), float)]
        for what, prop in (("wall flow (sign of u_y)", _sign), ("surface rolls", _has_surface_rolls)):
            v, text = _property_transitions(m, prop)
            verdicts.append(v)
            parts.append(
                f"{m.label}, {what} over Aω = {min(aw):.3g} … {max(aw):.3g} cm/s, transition intervals "
                f"in γ_n: {text} → {v}"
            )
    if DISAGREES in verdicts:
        verdict = DISAGREES
    elif AGREES in verdicts and all(v in (AGREES, "untested") for v in verdicts):
        verdict = AGREES
    else:
        verdict = INCONCLUSIVE
    return Verdict("; ".join(parts), verdict, tuple(str(m.root) for m in maps))


AMPLITUDE_RULE = (
    "docs/REGISTERED.md rule 2 (with its amendment): from every regime map over a drive quantity × γ_n, for the wall "
    "flow (sign of the decided points) and for surface rolls (n_surface_rolls > 0), on each grid line of fixed "
    "drive the transition is the interval between the neighbouring points (with a value) that bracket the first "
    "change by decreasing γ_n; a line with ≥ 2 points and no change gets (0, its lowest γ_n] if it keeps the "
    "high-γ_n value of the lines that change, else [its highest γ_n, ∞); disagrees if one interval's lower end is "
    "≥ 2 × another's upper end; agrees if every such line has a finite interval, ≥ 2 do, all overlap pairwise "
    "and their geometric midpoints span less than a factor 2 (a property without any change is not judged); "
    "inconclusive otherwise or without such a map"
)


def _seed_noise(groups: dict[tuple, list[dict]], key: str) -> float:
    """Largest half log-spread of one boundary point over its seeds (0 with one seed)."""
    out = 0.0
    for pts in groups.values():
        for p in pts:
            lo, hi = p.get(f"{key}_min"), p.get(f"{key}_max")
            if isinstance(lo, float) and isinstance(hi, float) and lo > 0 and hi > 0:
                out = max(out, 0.5 * abs(math.log(hi / lo)))
    return out


def _location_noise(groups: dict[tuple, list[dict]], key: str) -> float:
    """RMS over the boundary points of the half log-width of their crossing's ± 2 SE interval (0 without)."""
    halves = []
    for pts in groups.values():
        for p in pts:
            lo, hi = p.get(f"{key}_2se_lo"), p.get(f"{key}_2se_hi")
            if isinstance(lo, float) and isinstance(hi, float) and lo > 0 and hi > 0:
                halves.append(0.5 * abs(math.log(hi / lo)))
    return math.sqrt(statistics.fmean(h * h for h in halves)) if halves else 0.0


def _indicator(study: Reproduction) -> Verdict:
    maps = [m for m in _finished(study) if m.axis_of("drive")]
    if not maps:
        return _no_map("over a drive quantity")
    if all(has_error_model(m) for m in maps):
        return _indicator_alpha(maps)
    v = _indicator_rms(maps)
    return Verdict("(a map without the error model's columns: the earlier RMS rule) " + v.value, v.verdict, v.sources)


def _indicator_alpha(maps: Sequence[MapReading]) -> Verdict:
    """docs/REGISTERED.md rule 3: the common α of A* ∝ f^−α over the γ_n groups, with the χ² of a common value."""
    groups = boundary_groups(maps)
    sources = tuple(str(m.root) for m in maps)
    pts = [
        (key, p["frequency_Hz"], p["amplitude_cm"], p["value_se"])
        for key, ps in groups.items()
        for p in ps
        if isinstance(p.get("value_se"), float) and isinstance(p.get("amplitude_cm"), float)
    ]
    fit = alpha_fit(pts)
    freqs = sorted({p[1] for p in pts})
    head = (
        f"{len(pts)} decided boundary points with an SE in {len({repr(p[0]) for p in pts})} group(s), f = "
        + ", ".join(f"{f:g}" for f in freqs)
        + " Hz"
    )
    if fit is None:
        return Verdict(head + "; too few to fit α (need ≥ 3 points at ≥ 2 frequencies)", INCONCLUSIVE, sources)
    chis = []
    for q in ("Gamma", "drive_velocity", "amplitude_over_d"):
        by: dict[object, list[tuple[float, float]]] = {}
        for key, ps in groups.items():
            for p in ps:
                if isinstance(p.get("value_se"), float) and isinstance(p.get(q), float) and p[q] > 0:
                    by.setdefault(key, []).append((math.log(p[q]), p["value_se"]))
        chi2, dof = common_value_chi2(by)
        pv = chi_p(chi2, dof)
        chis.append(
            f"{ {'Gamma': 'Γ', 'drive_velocity': 'Aω/√(gL)', 'amplitude_over_d': 'A/d̄'}[q] } χ² "
            f"{chi2:.3g}/{dof}" + (f" (P = {pv:.2g})" if pv is not None else "")
        )
    verdict = alpha_verdict(fit["alpha"], fit["sigma"])
    text = (
        head + f"; A* ∝ f^−α with α = {fit['alpha']:.3f} ± {fit['sigma']:.3f} (χ² {fit['chi2']:.3g} on "
        f"ν = {fit['dof']}; Aω/√(gL): α = 1, Γ: 2, A: 0); common value per group: "
        + ", ".join(chis)
        + "; L is not varied by the maps: this judges Aω against Aω², not the √(gL)"
    )
    return Verdict(text, verdict, sources)


def chi_p(chi2: float, dof: int) -> float | None:
    """P(χ²_ν ≥ chi2) (``None`` for ν = 0)."""
    from shakerdeck.analysis.scatter import chi2_sf

    return chi2_sf(chi2, dof)


def _indicator_rms(maps: Sequence[MapReading]) -> Verdict:
    groups = boundary_groups(maps)
    sources = tuple(str(m.root) for m in maps)
    if not groups:
        return Verdict(
            "no decided boundary point (u_y = 0 along the drive) at two or more frequencies for the same other knob",
            INCONCLUSIVE,
            sources,
        )
    spread = {q: collapse_spread(groups, q) for q in ("Gamma", "drive_velocity", "amplitude_over_d")}
    noise = max(max(_seed_noise(groups, q), _location_noise(groups, q)) for q in ("Gamma", "drive_velocity"))
    freqs = sorted({p["frequency_Hz"] for pts in groups.values() for p in pts})
    text = (
        f"{sum(len(v) for v in groups.values())} boundary points in {len(groups)} group(s), f = "
        + ", ".join(f"{f:g}" for f in freqs)
        + " Hz; RMS spread of ln(value) within the groups: Γ "
        f"{spread['Gamma']:.3f}, Aω/√(gL) {spread['drive_velocity']:.3f}, A/d̄ {spread['amplitude_over_d']:.3f}"
        + (f"; the points' own uncertainty (seeds' spread, ± 2 SE) {noise:.3f}" if noise else "")
    )
    if max(spread["Gamma"], spread["drive_velocity"]) <= noise:
        return Verdict(text + "; both within the points' own uncertainty", INCONCLUSIVE, sources)
    if spread["drive_velocity"] * INDICATOR_FACTOR <= spread["Gamma"]:
        if spread["amplitude_over_d"] * INDICATOR_FACTOR <= spread["drive_velocity"]:
            return Verdict(text + "; A/d̄ collapses them much better than either", INCONCLUSIVE, sources)
        return Verdict(text, AGREES, sources)
    if spread["Gamma"] <= spread["drive_velocity"]:
        return Verdict(text, DISAGREES, sources)
    return Verdict(text, INCONCLUSIVE, sources)


INDICATOR_RULE = (
    "docs/REGISTERED.md rule 3: from the decided crossings along the drive (decided_z, each with the SE of ln A*, "
    "value_se) of maps at ≥ 2 frequencies, grouped by γ_n (and the maps' non-drive --at values): a weighted fit "
    "ln A* = c_group − α ln f, σ_α scaled by √(χ²/ν) when χ²/ν > 1; Aω/√(gL) sets the boundary ⇔ α = 1, Γ ⇔ 2, "
    "A ⇔ 0; agrees if |α − 1| ≤ 2σ_α while |α − 2| and |α| exceed 2σ_α, disagrees if |α − 1| > 2σ_α and "
    "α ≥ 1.5, inconclusive otherwise or with fewer than 3 such points; the χ² of a common ln Γ, ln Aω/√(gL), "
    "ln A/d̄ per group is reported beside it. Maps without the error model's columns are judged by the earlier "
    "rule: from the decided boundary points (wall-band u_y = 0 along the drive axis, seeds' mean; decided: "
    "decided points (|u_y| ≥ 2 SE) of both signs enclose the crossing with no other sign change between them) of every "
    "regime map, grouped by the other knob's value (and the maps' non-drive --at values), groups with ≥ 2 "
    "frequencies: the RMS spread of ln Γ and of "
    "ln Aω/√(gL) (and of ln A/d̄) within the groups; agrees if the spread in Aω/√(gL) is at most half that in Γ "
    "(and A/d̄'s is not at most half of Aω/√(gL)'s: then A, not Aω, sets the boundary), disagrees if the spread in Γ "
    "is at most that in Aω/√(gL), inconclusive otherwise, when both lie within the points' own uncertainty (the "
    "largest half log-spread of a point's seeds, or the RMS half log-width of the points' ± 2 SE), or without "
    "such points"
)


def _averaging(study: Reproduction) -> Verdict:
    maps = _finished(study)
    if not maps:
        return _no_map("")
    return judge_maps(maps, averaging_map)


AVERAGING_RULE = (
    "docs/REGISTERED.md rule 4: per map, the headline (phase-uniform) and the paper's 2-snapshot value (phases 0, "
    "π; map.csv paper_uy_both) of the same runs, each with the error model (seeds' mean, SE, the map's z); "
    "disagrees if at some position both are decided with opposite signs, or if a decided crossing of the headline "
    "and the paper's crossing in the same bracket differ by more than 2 √(σ_H² + σ_P²) in ln x; agrees if neither "
    "and ≥ 1 position is decided alike in both; inconclusive otherwise or without the columns"
)


def _restitution_boundary(study: Reproduction) -> Verdict:
    maps = [m for m in _finished(study) if m.axis_of("damping") and m.axis_of("drive")]
    if not maps:
        return _no_map("over a drive quantity × γ_n")
    verdict, text = restitution_verdict([p for m in maps for p in restitution_points(m)])
    eps = [e for m in maps for e in crossing_epsilons(m)]
    if eps:
        text += (
            f"; ε (theory, Padé, grain–wall, mean radius) at the crossings {min(eps):.3f} … {max(eps):.3f} "
            f"(η {1 - max(eps) ** 2:.1%} … {1 - min(eps) ** 2:.1%})"
        )
    return Verdict(text, verdict, tuple(str(m.root) for m in maps))


RESTITUTION_BOUNDARY_RULE = (
    "docs/REGISTERED.md rule 5: the theory's ε depends on γ_n and the impact speed v only through γ_n v^{1/5}, so "
    "an iso-restitution line is q = ln γ_n + ⅕ ln v = const; every decided wall-flow crossing of the maps over a "
    "drive quantity × γ_n (along the drive: v = A*ω, σ_q = ⅕ σ(ln A*); along γ_n: σ_q = σ(ln γ_n*)); agrees if "
    "≥ 3 crossings span a factor ≥ 10 in γ_n and the χ² of a common q has P ≥ 0.05, disagrees if they span a "
    "factor ≥ 10 and P < 0.05, inconclusive otherwise"
)


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "eta_1e4",
        "η = 1 − ε² is typically 50 % at γ_n = 1e4 for v₀ ≈ A·2πf (collisions with the incoming wall)",
        ETA_RULE,
        lambda s: _eta(s, 1.0e4),
    ),
    Claim("eta_1e3", "η is reduced to 5 % at γ_n = 1e3 (same v₀)", ETA_RULE, lambda s: _eta(s, 1.0e3)),
    Claim(
        "high_damping",
        "γ_n = 1e4: only two rolls, grains slide down the walls, no surface rolls (Fig. 2, first frame)",
        HIGH_DAMPING_RULE,
        _high_damping,
    ),
    Claim(
        "surface_rolls",
        "surface rolls appear below γ_n ≈ 2000: white surface shades over black subsurface ones at "
        "x = 30 (Fig. 3 left)",
        SURFACE_RULE,
        _transition_claim("surface"),
    ),
    Claim(
        "wall_flow",
        "the downward flow along the wall (black area at x = 10, Fig. 3 right) vanishes at γ_n ≈ 200",
        WALL_RULE,
        _transition_claim("wall"),
    ),
    Claim(
        "coexistence",
        "for 200 ≲ γ_n ≲ 2000 surface and inner rolls coexist, rotating in opposite directions",
        COEXISTENCE_RULE,
        _coexistence,
    ),
    Claim(
        "low_damping",
        "at the lowest γ_n the original (bulk) rolls have vanished and surface rolls fill a large part of the system",
        LOW_DAMPING_RULE,
        _low_damping,
    ),
    Claim(
        "bottom_layer",
        "a thin layer of about 3 particle rows at the bottom moves differently, in every frame",
        BOTTOM_RULE,
        _bottom_layer,
    ),
    Claim("free_surface", "the free surface lies at y ≈ 60 (Fig. 3's vertical axis)", SURFACE_HEIGHT_RULE, _surface),
    Claim(
        "lower_acceleration",
        "lower accelerations affect the intensity of the convection but do not change the "
        "basic features of the convection pattern (set-up paragraph)",
        LOWER_ACCELERATION_RULE,
        _lower_acceleration,
    ),
    Claim(
        "amplitude_dependence",
        "the transitions shown in Fig. 3 depend also weakly on the amplitude of the shaking velocity (after eq. 5)",
        AMPLITUDE_RULE,
        _amplitude_dependence,
    ),
    Claim(
        "velocity_indicator",
        "a much better indicator of the convective state is the dimensionless velocity "
        "A2πf/√(Lg) rather than the acceleration Γ = Aω²/g",
        INDICATOR_RULE,
        _indicator,
    ),
    Claim(
        "averaging_invariance",
        "the upward and downward motion at the walls cannot be altered by this particular "
        "averaging procedure (two snapshots per cycle, phases 0 and π)",
        AVERAGING_RULE,
        _averaging,
    ),
    Claim(
        "restitution_boundary",
        "the change of the pattern is set by the restitution at the impact speed "
        "v₀ ≈ A·2πf (η ≈ 50 % at γ_n = 1e4, 5 % at 1e3): the boundary follows a line of constant ε",
        RESTITUTION_BOUNDARY_RULE,
        _restitution_boundary,
    ),
)


def judge_all(study: Reproduction) -> list[tuple[Claim, Verdict]]:
    """Every claim of :data:`CLAIMS` with its verdict on ``study``."""
    return [(c, c.judge(study)) for c in CLAIMS]
