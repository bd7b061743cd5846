"""The map claims of issue 29, by the rules registered in ``docs/REGISTERED.md`` (before the maps ran): the point
and crossing readings of the error model (``map.csv``: ``seeds_mean``, ``seeds_se``, ``decided``, ``z``;
``boundary.csv``: ``decided_z``, ``value_se``), the transition intervals of the amplitude claim, the α fit of the
indicator claim, the averaging-invariance claim and the restitution-boundary claim. A table without the error
model's columns (a map made before it) falls back to the old 2-SE readings.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from shakerdeck.analysis.scatter import chi2_sf, map_stats
from shakerdeck.regime.reading import MapReading, crossing_decided
from shakerdeck.reproduction.verdicts import AGREES, DISAGREES, INCONCLUSIVE, Verdict

SEPARATION = 2.0
"""Rule 2: two transitions are separated when one interval's lower end is ≥ this × the other's upper end."""
ALPHA_SIGMAS = 2.0
"""Rule 3 (and the L scan): a value of α is excluded when it lies more than 2 σ_α away."""
P_MIN = 0.05
"""Rule 5: a common iso-restitution value is rejected when P(χ²_ν ≥ χ²) < 0.05."""
SPAN_MIN = 10.0
"""Rule 5: the crossings must span a factor ≥ 10 in γ_n."""


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) else None


def has_error_model(m: MapReading) -> bool:
    """The map's tables carry the error model's values (``map.csv: decided``, every wall-flow record's
    ``boundary.csv: decided_z``; empty cells of a table written before it do not count)."""
    return any(r.get("decided") is not None for r in m.rows) and all(
        b.get("decided_z") is not None for b in m.bounds if b.get("kind") == "wall_flow"
    )


def point_sign(row: dict) -> int | None:
    """+1 / −1 for a decided point (error model: the seeds' mean, ``decided``; an older table: the row's own u_y
    with ``undecided`` false), ``None`` otherwise."""
    if row.get("decided") is not None:
        u = _num(row.get("seeds_mean"))
        return None if u is None or u == 0 or row.get("decided") is not True else (1 if u > 0 else -1)
    u = _num(row.get("wall_band_uy_both"))
    if u is None or row.get("undecided") is not False or u == 0:
        return None
    return 1 if u > 0 else -1


# ------------------------------------------------------------------------- rule 2: transition intervals


def transition_interval(pts: Sequence[tuple[float, object]]) -> tuple[float, float] | None:
    """The first change of a property by decreasing γ_n: (γ below, γ above) of the neighbours that bracket it
    (``pts``: (γ_n, value) of the points that have a value, any order); ``None`` without a change."""
    pts = sorted(pts, key=lambda p: -p[0])
    for (g_hi, _), (g_lo, v_lo) in itertools.pairwise(pts):
        if v_lo != pts[0][1]:
            return g_lo, g_hi
    return None


def line_intervals(lines: Sequence[tuple[str, Sequence[tuple[float, object]]]]) -> list[tuple[str, float, float, bool]]:
    """(label, lo, hi, finite) per line with ≥ 2 points: the transition interval, or for a line without a change
    the half-open one of the amendment (0, lowest γ] when its value is the high-γ value of the lines that change,
    else [highest γ, ∞). Lines without a change are left out when no line changes."""
    found = {lab: (transition_interval(p), max(p, key=lambda q: q[0])[1]) for lab, p in lines if len(p) >= 2}
    high = {first for iv, first in found.values() if iv is not None}
    out = []
    for lab, p in lines:
        if lab not in found:
            continue
        iv, first = found[lab]
        if iv is not None:
            out.append((lab, iv[0], iv[1], True))
        elif high:
            gs = [g for g, _ in p]
            out.append((lab, 0.0, min(gs), False) if first in high else (lab, max(gs), math.inf, False))
    return out


def intervals_verdict(ivs: Sequence[tuple[str, float, float, bool]]) -> tuple[str, str]:
    """Rule 2 on one property's intervals: (verdict or ``untested``, text)."""
    finite = [iv for iv in ivs if iv[3]]
    text = (
        ", ".join(
            f"{lab}: {lo:.3g} … {hi:.3g}"
            if fin
            else (f"{lab}: below {hi:.3g}" if lo == 0 else f"{lab}: above {lo:.3g}")
            for lab, lo, hi, fin in ivs
        )
        or "no transition"
    )
    if not finite:
        return "untested", text
    for a in ivs:
        for b in ivs:
            if a is not b and a[1] >= SEPARATION * b[2]:
                return DISAGREES, text + f"; {a[0]} lies a factor ≥ {SEPARATION:g} above {b[0]}"
    overlap = all(a[1] <= b[2] and b[1] <= a[2] for a in finite for b in finite)
    mids = [math.sqrt(lo * hi) for _, lo, hi, _ in finite]
    span = max(mids) / min(mids)
    if len(finite) >= 2 and len(finite) == len(ivs) and overlap and span < SEPARATION:
        return AGREES, text + f"; midpoints span a factor {span:.2g}"
    return INCONCLUSIVE, text + (f"; midpoints span a factor {span:.2g}" if len(finite) >= 2 else "")


# -------------------------------------------------------------------------------- rule 3: the α fit


def alpha_fit(points: Sequence[tuple[object, float, float, float]]) -> dict[str, float] | None:
    """Weighted fit ln A* = c_g − α ln f, a common α and one intercept per group (``points``: (group, f, A*, σ of
    ln A*)); σ_α scaled by √(χ²/ν) when χ²/ν > 1 (ν = n − groups − 1 ≥ 1). ``None`` with fewer than 3 points, a
    single frequency or no freedom to fit α."""
    pts = [p for p in points if p[3] > 0]
    groups = sorted({repr(p[0]) for p in pts})
    if len(pts) < 3 or len({p[1] for p in pts}) < 2 or len(pts) < len(groups) + 1:
        return None
    a = np.zeros((len(pts), len(groups) + 1))
    y = np.array([math.log(p[2]) for p in pts])
    w = np.array([1.0 / p[3] for p in pts])
    for i, p in enumerate(pts):
        a[i, groups.index(repr(p[0]))] = 1.0
        a[i, -1] = -math.log(p[1])
    aw, yw = a * w[:, None], y * w
    sol, *_ = np.linalg.lstsq(aw, yw, rcond=None)
    cov = np.linalg.pinv(aw.T @ aw)
    if np.linalg.matrix_rank(aw) < a.shape[1]:
        return None
    chi2 = float(np.sum((yw - aw @ sol) ** 2))
    dof = len(pts) - len(groups) - 1
    scale = math.sqrt(chi2 / dof) if dof >= 1 and chi2 > dof else 1.0
    return {
        "alpha": float(sol[-1]),
        "sigma": float(math.sqrt(cov[-1, -1])) * scale,
        "chi2": chi2,
        "dof": dof,
        "n": len(pts),
        "groups": len(groups),
    }


def alpha_verdict(alpha: float, sigma: float, *, target: float = 1.0, rival: float = 2.0, null: float = 0.0) -> str:
    """Rule 3: agrees if α is within 2σ of ``target`` and beyond 2σ of ``rival`` and ``null``; disagrees if beyond
    2σ of ``target`` and at least as close to ``rival`` as halfway; inconclusive otherwise."""
    k = ALPHA_SIGMAS * sigma
    if abs(alpha - target) <= k and abs(alpha - rival) > k and abs(alpha - null) > k:
        return AGREES
    if abs(alpha - target) > k and (alpha - 0.5 * (target + rival)) * (rival - target) >= 0:
        return DISAGREES
    return INCONCLUSIVE


def common_value_chi2(groups: dict[object, list[tuple[float, float]]]) -> tuple[float, int]:
    """χ² of one common value per group ((value, σ) of ln q, each group about its weighted mean) and its ν."""
    chi2, dof = 0.0, 0
    for pts in groups.values():
        if len(pts) < 2:
            continue
        w = [1.0 / (s * s) for _, s in pts]
        m = sum(wi * v for wi, (v, _) in zip(w, pts, strict=True)) / sum(w)
        chi2 += sum(wi * (v - m) ** 2 for wi, (v, _) in zip(w, pts, strict=True))
        dof += len(pts) - 1
    return chi2, dof


# -------------------------------------------------------------------------- rule 4: averaging invariance


def _positions(m: MapReading, key: str) -> dict[tuple[str, str], tuple[list[float], list[float | None]]]:
    xn, yn = m.axis("x")["name"], m.axis("y")["name"]
    out: dict[tuple[str, str], tuple[list[float], list[float | None]]] = {}
    for r in m.rows:
        u = _num(r.get(key))
        if u is not None:
            us, ss = out.setdefault((repr(r.get(xn)), repr(r.get(yn))), ([], []))
            us.append(u)
            ss.append(_num(r.get(f"{key}_sem")))
    return out


def _log_crossing(x0: float, u0: float, s0: float, x1: float, u1: float, s1: float) -> tuple[float, float]:
    """The zero of u in log x between (x0, u0), (x1, u1) and its SE in ln x (as ``regime/boundary.py``)."""
    d = u0 - u1
    t = u0 / d
    st = math.sqrt(u1 * u1 * s0 * s0 + u0 * u0 * s1 * s1) / (d * d)
    l0, l1 = math.log(x0), math.log(x1)
    return math.exp(l0 + t * (l1 - l0)), st * abs(l1 - l0)


def averaging_map(m: MapReading) -> tuple[str, str]:
    """Rule 4 on one map: (verdict, text)."""
    if not m.rows or "paper_uy_both" not in m.rows[0] or not has_error_model(m):
        return INCONCLUSIVE, f"{m.label}: no paper_uy_both / error-model columns in map.csv"
    head, _, _, _ = map_stats(_positions(m, "wall_band_uy_both"))
    paper, kp, _, _ = map_stats(_positions(m, "paper_uy_both"))
    z = next((_num(r.get("z")) for r in m.rows if _num(r.get("z")) is not None), None)
    if z is None or not paper:
        return INCONCLUSIVE, f"{m.label}: no paper's value or no z"

    def sign(st: Any) -> int:
        return 0 if st is None or st.se is None or abs(st.mean) < z * st.se else (1 if st.mean > 0 else -1)

    opposite, same = [], 0
    for pos, h in head.items():
        sh, sp = sign(h), sign(paper.get(pos))
        if sh and sp and sh != sp:
            opposite.append(
                f"({pos[0]}, {pos[1]}): headline {h.mean:+.2f} ± {h.se:.2f}, paper "
                f"{paper[pos].mean:+.2f} ± {paper[pos].se:.2f}"
            )
        same += bool(sh and sp and sh == sp)
    moved, compared = [], 0
    for b in m.bounds:
        if b.get("kind") != "wall_flow" or not crossing_decided(b) or _num(b.get("value_se")) is None:
            continue
        along = m.axis(b["along"])["name"]
        other = m.axis("y" if b["along"] == "x" else "x")["name"]
        ends = []
        for x in (b["lo"], b["hi"]):
            pos = (repr(x), repr(b["fixed_value"])) if b["along"] == "x" else (repr(b["fixed_value"]), repr(x))
            ends.append((x, paper.get(pos)))
        (x0, p0), (x1, p1) = ends
        if p0 is None or p1 is None or p0.se is None or p1.se is None or p0.mean * p1.mean >= 0:
            continue
        cp, sp_ = _log_crossing(float(x0), p0.mean, p0.se, float(x1), p1.mean, p1.se)
        compared += 1
        shift = abs(math.log(cp / float(b["value"])))
        limit = 2.0 * math.hypot(float(b["value_se"]), sp_)
        if shift > limit:
            moved.append(
                f"{other} = {b['fixed_value']:g}: {along}* {b['value']:.3g} (headline) vs {cp:.3g} "
                f"(paper), |Δ ln| {shift:.2f} > {limit:.2f}"
            )
    text = (
        f"{m.label}: {same} positions decided alike, {len(opposite)} opposite; {compared} decided crossings "
        f"compared, {len(moved)} moved beyond 2 SE (paper's excess k = {kp:.3g}, z = {z:.3g})"
    )
    if opposite or moved:
        return DISAGREES, text + ": " + "; ".join(opposite + moved)
    return (AGREES if same else INCONCLUSIVE), text


# ------------------------------------------------------------------------ rule 5: restitution boundary


def restitution_points(m: MapReading) -> list[tuple[float, float, float, str]]:
    """(γ_n, v, σ of q, role of the axis it was found along: ``drive`` or ``damping``) of the map's decided
    wall-flow crossings with an SE: along the drive q's σ is ⅕ σ(ln A*), along γ_n it is σ(ln γ_n*)."""
    out = []
    for b in m.bounds:
        se, g, v = _num(b.get("value_se")), _num(b.get("gamma_n")), _num(b.get("v_drive_cm_s"))
        if (
            b.get("kind") != "wall_flow"
            or not crossing_decided(b)
            or se is None
            or g is None
            or v is None
            or g <= 0
            or v <= 0
        ):
            continue
        role = m.axis(b["along"]).get("role")
        if role not in ("drive", "damping"):
            continue
        sigma = se / 5.0 if role == "drive" else se
        out.append((g, v, sigma, role))
    return out


def crossing_epsilons(m: MapReading) -> list[float]:
    """ε (Schwager–Pöschel, Padé) of a grain of the mean radius hitting a wall particle of its radius at each of the
    map's :func:`restitution_points` (γ_n, v), with the map's spec (``map.json: spec_path``; none if unreadable)."""
    from shakerdeck.errors import UserError
    from shakerdeck.specification.schema import load_spec
    from shakerdeck.validation.two_body import Collision

    try:
        spec = load_spec(str(m.identity.get("spec_path")))
    except (UserError, OSError, TypeError, ValueError):
        return []
    s, mat = spec.system, spec.material
    r = 0.5 * (s.radius_min + s.radius_max)
    return [
        Collision(
            gamma_n=g,
            v_n=v,
            radii=(r, r),
            shape=s.mass_model,
            limit_damping=mat.limit_damping,
            y_reduced=mat.y_reduced,
            density=s.density,
            wall=True,
            wall_mass=mat.wall_mass,
        ).theory()["pade"]
        for g, v, _, _ in restitution_points(m)
    ]


def restitution_verdict(points: Sequence[tuple[float, float, float, str]]) -> tuple[str, str]:
    """Rule 5: the χ² of a common q = ln γ_n + ⅕ ln v about its weighted mean."""
    pts = [p for p in points if p[2] > 0]
    if len(pts) < 3:
        return INCONCLUSIVE, f"{len(pts)} decided crossings with an SE (need 3)"
    q = [math.log(g) + 0.2 * math.log(v) for g, v, _, _ in pts]
    w = [1.0 / (s * s) for *_, s, _ in pts]
    mean = sum(wi * qi for wi, qi in zip(w, q, strict=True)) / sum(w)
    chi2 = sum(wi * (qi - mean) ** 2 for wi, qi in zip(w, q, strict=True))
    dof = len(pts) - 1
    p = chi2_sf(chi2, dof)
    gs = [g for g, *_ in pts]
    span = max(gs) / min(gs)
    n_drive = sum(p[3] == "drive" for p in pts)
    text = (
        f"{len(pts)} decided crossings ({n_drive} along the drive) over γ_n {min(gs):.3g} … {max(gs):.3g} "
        f"(a factor {span:.3g}): "
        f"q = ln γ_n + ⅕ ln v spans {min(q):.2f} … {max(q):.2f}; χ² of a common q {chi2:.4g} on ν = {dof}, "
        f"P = {p:.2g}"
    )
    drive = [(g, v) for g, v, _, role in pts if role == "drive"]
    if len({round(g, 6) for g, _ in drive}) >= 2:
        slope = float(np.polyfit(np.log([g for g, _ in drive]), np.log([v for _, v in drive]), 1)[0])
        text += f"; ln(A*ω) against ln γ_n along the drive crossings: slope {slope:+.2f} (iso-restitution: −5)"
    if span < SPAN_MIN or p is None:
        return INCONCLUSIVE, text + f"; span below a factor {SPAN_MIN:g}"
    return (AGREES if p >= P_MIN else DISAGREES), text


def judge_maps(maps: Sequence[MapReading], one: Callable[[MapReading], tuple[str, str]]) -> Verdict:
    """One rule over several maps: disagrees if one map does; agrees if some map agrees and none disagrees."""
    res = [one(m) for m in maps]
    verdicts = [v for v, _ in res]
    verdict = DISAGREES if DISAGREES in verdicts else AGREES if AGREES in verdicts else INCONCLUSIVE
    return Verdict("; ".join(t for _, t in res), verdict, tuple(str(m.root) for m in maps))
