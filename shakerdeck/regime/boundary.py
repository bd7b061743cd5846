"""The regime boundary of a map: where the wall-band u_y (both walls) changes sign, and where surface rolls
appear, located from the points' rows of ``map.csv`` (:mod:`shakerdeck.regime.table`), written as
``boundary.csv``.

* **wall_flow** along x (each row, fixed y; grid and refinement points): between neighbours whose u_y (spec seed)
  have opposite signs, the zero crossing interpolated linearly in x (in log x on a log axis) from the seeds' mean
  u_y at both ends (:func:`crossing`), and each seed's own crossing where that seed has both ends and changes
  sign there (``value_min`` … ``value_max``: the seeds' spread). The SE of a point's u_y is the larger of the
  blocked standard errors combined and the seeds' scatter; a point is *decided* when |mean u_y| ≥ 2 SE.
  ``ends_decided``: both ends of the bracket are decided. ``decided``: the sign change itself is established —
  walking outward from the bracket along the line (every point of it, all seeds), the nearest decided point on
  each side has that end's sign (``outer_lo`` … ``outer_hi``), and between those two the line's seed-mean u_y
  changes sign only once. (The refinement bisects towards u_y = 0, so its final brackets' ends are seldom
  decided themselves; the crossing is real when decided points of both signs enclose it.)
  ``value_2se_lo`` … ``value_2se_hi``: the crossing ± 2 SE, propagated from the ends' SEs through the linear
  interpolation (in log x on a log axis), with the drive quantities there (``Gamma_2se_lo`` …).
  The error model of issue 29 (:mod:`shakerdeck.analysis.scatter`) gives the new columns: a point's SE from the
  seeds' spread (at least the blocked SEs inflated by the map's excess ``excess``; one seed: the inflated blocked
  SE), ``decided_z`` / ``ends_decided_z`` / ``outer_lo_z`` … ``outer_hi_z`` as above with |u| ≥ z SE (``z``:
  Bonferroni on the grid's points), ``value_se`` (the crossing's SE from those SEs, in ln x on a log axis) and
  ``value_1se_lo`` … ``value_1se_hi`` (the crossing ∓ 1 SE). The older columns keep their meaning.
  The band width (``map.csv``'s ``wall_band_uy_both_narrow`` / ``_wide``): ``value_narrow`` and ``value_wide``
  are the crossings of the seeds' mean of those values nearest the headline's (:func:`width_crossing`),
  ``width_sys`` half the range of the three crossings (in ln x on a log axis, as ``value_se``) and
  ``value_se_total`` = √(value_se² + width_sys²). The registered rules use ``value_se``; the total is reported.
* **wall_flow** along y (each column of grid x, spec seed): the same, one seed.
* **surface_rolls** along x and along y: between neighbours of which one has ``n_surface_rolls > 0`` and the
  other not; the value is the bracket's midpoint (geometric on a log axis), as ``sweep`` locates transitions.

Every record carries the drive at its value — A (cm), f (Hz), Γ = Aω²/g, Aω/√(gL), A/d̄ (d̄ = radius_min +
radius_max, the mean diameter), Aω (cm/s) — and the point's γ_n, computed from the spec with the map's axes and
``--hold`` (:func:`shakerdeck.regime.axes.resolve`). On a categorical axis no value is interpolated (empty).
The zero line of the map (:func:`zero_line`) is the level-0 contour of the grid's u_y, linear in the plotted
coordinates (log10 on log axes), by ``contourpy`` (matplotlib's contouring).
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import statistics
from collections.abc import Sequence
from typing import Any

import numpy as np

from shakerdeck.analysis import scatter as sc
from shakerdeck.errors import UserError
from shakerdeck.regime.axes import AMPLITUDE, DRIVE_VELOCITY, FREQUENCY, GAMMA, Axis, drive_quantities, resolve
from shakerdeck.regime.plan import MapPlan, enclosing, is_decided, midpoint
from shakerdeck.specification.schema import with_overrides

SPREAD = ("Gamma", "drive_velocity", "amplitude_over_d")
"""Drive quantities also given at the ends of the seeds' spread (``Gamma_min`` … ``amplitude_over_d_max``) and
of the crossing's ± 2 SE (``Gamma_2se_lo`` … ``amplitude_over_d_2se_hi``)."""
ENDS = ("min", "max", "2se_lo", "2se_hi")
COLUMNS = [
    "kind",
    "along",
    "fixed_key",
    "fixed_name",
    "fixed_value",
    "key",
    "name",
    "lo",
    "hi",
    "direction",
    "value",
    "value_min",
    "value_max",
    "n_seeds",
    "n_seeds_crossing",
    "decided",
    "amplitude_cm",
    "frequency_Hz",
    "Gamma",
    "drive_velocity",
    "amplitude_over_d",
    "v_drive_cm_s",
    "gamma_n",
    *(f"{q}_{end}" for q in SPREAD for end in ("min", "max")),
    "ends_decided",
    "outer_lo",
    "outer_hi",
    "value_2se_lo",
    "value_2se_hi",
    *(f"{q}_{end}" for q in SPREAD for end in ("2se_lo", "2se_hi")),
    "z",
    "excess",
    "ends_decided_z",
    "decided_z",
    "outer_lo_z",
    "outer_hi_z",
    "value_se",
    "value_1se_lo",
    "value_1se_hi",
    "value_narrow",
    "value_wide",
    "width_sys",
    "value_se_total",
]


def crossing(x0: float, u0: float, x1: float, u1: float, log: bool) -> float:
    """Zero of the straight line through (x0, u0), (x1, u1) — in log x when ``log``."""
    t = u0 / (u0 - u1)
    if log:
        return math.exp(math.log(x0) + t * (math.log(x1) - math.log(x0)))
    return x0 + t * (x1 - x0)


def crossing_se(x0: float, u0: float, s0: float, x1: float, u1: float, s1: float, log: bool) -> float:
    """SE of the zero of :func:`crossing` from the SEs ``s0``, ``s1`` of ``u0``, ``u1``, to first order
    (independent ends): t = u0/(u0 − u1), σ_t² = (u1² s0² + u0² s1²)/(u0 − u1)⁴, σ = σ_t·|x1 − x0| — in ln x
    when ``log`` (σ_t·|ln x1 − ln x0|, a relative error)."""
    d = u0 - u1
    st = math.sqrt(u1 * u1 * s0 * s0 + u0 * u0 * s1 * s1) / (d * d)
    return st * (abs(math.log(x1) - math.log(x0)) if log else abs(x1 - x0))


def crossing_2se(
    x0: float, u0: float, s0: float, x1: float, u1: float, s1: float, log: bool, sigmas: float = 2.0
) -> tuple[float, float]:
    """The zero of :func:`crossing` ± ``sigmas`` SE (:func:`crossing_se`; in log x when ``log``)."""
    c = crossing(x0, u0, x1, u1, log)
    se = crossing_se(x0, u0, s0, x1, u1, s1, log)
    ends = (
        [math.exp(math.log(c) + k * se) for k in (-sigmas, sigmas)] if log else [c + k * se for k in (-sigmas, sigmas)]
    )
    return min(ends), max(ends)


def width_crossing(profile: Sequence[tuple[float, float | None]], near: float, log: bool) -> float | None:
    """The zero crossing of the line ``profile`` ((x, seeds' mean u) in axis order) nearest ``near`` (in ln x
    when ``log``); ``None`` where u never changes sign."""
    found = [
        crossing(x0, u0, x1, u1, log)
        for (x0, u0), (x1, u1) in itertools.pairwise(profile)
        if u0 is not None and u1 is not None and u0 * u1 < 0
    ]
    if not found:
        return None
    return min(found, key=lambda c: abs(math.log(c / near)) if log else abs(c - near))


def width_systematic(value: float, narrow: float | None, wide: float | None, log: bool) -> float | None:
    """Half the range of the crossings with the three band widths (in ln x when ``log``); ``None`` unless all
    three exist."""
    if narrow is None or wide is None:
        return None
    vals = [math.log(v) for v in (value, narrow, wide)] if log else [value, narrow, wide]
    return 0.5 * (max(vals) - min(vals))


def _num(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return None
    return float(v)


def _same(a: Any, b: Any) -> bool:
    return repr(a) == repr(b) or (_num(a) is not None and _num(b) is not None and math.isclose(a, b, rel_tol=1e-9))


def drive_at(plan: MapPlan, values: dict[str, Any]) -> dict[str, float]:
    """The drive (and γ_n) of a point of the map whose axes have ``values`` (canonical keys)."""
    params = resolve(plan.spec, values, plan.hold)
    spec = with_overrides(plan.spec, {k: v for k, v in params.items() if k not in ("seed", "engine", "model")})
    q = drive_quantities(spec.drive.amplitude, spec.drive.frequency, spec.system.gravity, spec.system.width)
    d_mean = spec.system.radius_min + spec.system.radius_max
    return {
        "amplitude_cm": q[AMPLITUDE],
        "frequency_Hz": q[FREQUENCY],
        "Gamma": q[GAMMA],
        "drive_velocity": q[DRIVE_VELOCITY],
        "amplitude_over_d": q[AMPLITUDE] / d_mean,
        "v_drive_cm_s": q[AMPLITUDE] * 2.0 * math.pi * q[FREQUENCY],
        "gamma_n": spec.material.gamma_n,
    }


def _mean_sem(rows: Sequence[dict]) -> tuple[float | None, float | None]:
    """Seeds' mean u_y at one point and its SE: the larger of the blocked SEs combined and the seeds' scatter."""
    us = [(r["u"], r["sem"]) for r in rows if r["u"] is not None]
    if not us:
        return None, None
    mean = statistics.fmean(u for u, _ in us)
    sems = [s for _, s in us if s is not None]
    blocked = math.sqrt(sum(s * s for s in sems)) / len(us) if len(sems) == len(us) else None
    scatter = statistics.stdev([u for u, _ in us]) / math.sqrt(len(us)) if len(us) > 1 else 0.0
    return mean, (None if blocked is None else max(blocked, scatter))


def _plain_mean(rows: Sequence[dict], key: str) -> float | None:
    """The seeds' plain mean of ``key`` at one point (``None`` unless every seed has it)."""
    vals = [r[key] for r in rows]
    return None if not vals or any(v is None for v in vals) else statistics.fmean(vals)


def _samples(rows: Sequence[dict], plan: MapPlan) -> list[dict]:
    """The rows as samples: x, y, seed (``None``: the spec's), u, sem, surface (bool or None), stage."""
    out = []
    for r in rows:
        n_surf = _num(r.get("n_surface_rolls"))
        seed = r.get("seed")
        out.append(
            {
                "x": r[plan.x.name],
                "y": r[plan.y.name],
                "seed": None if seed in (None, plan.base_seed) else seed,
                "stage": r.get("stage"),
                "u": _num(r.get("wall_band_uy_both")),
                "sem": _num(r.get("wall_band_uy_both_sem")),
                "u_narrow": _num(r.get("wall_band_uy_both_narrow")),
                "u_wide": _num(r.get("wall_band_uy_both_wide")),
                "surface": None if r.get("pattern") in (None, "") else bool(n_surf and n_surf > 0),
            }
        )
    return out


def _record(
    plan: MapPlan,
    kind: str,
    along: str,
    fixed: Any,
    lo: Any,
    hi: Any,
    direction: str,
    value: float | None,
    **extra: Any,
) -> dict:
    ax, other = (plan.x, plan.y) if along == "x" else (plan.y, plan.x)
    rec = {
        "kind": kind,
        "along": along,
        "fixed_key": other.key,
        "fixed_name": other.name,
        "fixed_value": fixed,
        "key": ax.key,
        "name": ax.name,
        "lo": lo,
        "hi": hi,
        "direction": direction,
        "value": value,
        "value_min": None,
        "value_max": None,
        "n_seeds": None,
        "n_seeds_crossing": None,
        "decided": None,
        **extra,
    }
    rec.update(_drive_of_record(plan, ax, other, fixed, lo, hi, value))
    return rec


def _drive_of_record(
    plan: MapPlan, ax: Axis, other: Axis, fixed: Any, lo: Any, hi: Any, value: float | None
) -> dict[str, float]:
    """The drive at a record: at its value along a drive axis (the bracket's midpoint without one); along
    another axis at the bracket's lower point (a real point; Γ and Aω/√(gL) change along g or L only), with
    γ_n = the value where the axis is γ_n. Empty where the spec refuses the point."""
    where = (value if value is not None else midpoint(float(lo), float(hi), ax.log)) if ax.is_drive else lo
    try:
        d = drive_at(plan, {ax.key: where, other.key: fixed})
    except UserError:
        return {}
    if ax.key == "material.gamma_n" and value is not None:
        d["gamma_n"] = value
    return d


def _sign(u: float) -> str:
    return "+" if u > 0 else "-"


def _model_mean_se(rows: Sequence[dict], k: float, measured: bool) -> tuple[float | None, float | None]:
    """Seeds' mean u_y at one point and its SE under the error model (:mod:`shakerdeck.analysis.scatter`)."""
    us = [r for r in rows if r["u"] is not None]
    if not us:
        return None, None
    st = sc.with_excess(sc.raw_stats([r["u"] for r in us], [r["sem"] for r in us]), k, measured)
    return st.mean, st.se


def _excess(samples: Sequence[dict]) -> tuple[float, bool]:
    """The map's excess k over every position's seeds and whether it was measured (some point has ≥ 2)."""
    groups: dict[tuple[str, str], tuple[list[float], list[float | None]]] = {}
    for s in samples:
        if s["u"] is not None:
            us, ss = groups.setdefault((repr(s["x"]), repr(s["y"])), ([], []))
            us.append(s["u"])
            ss.append(s["sem"])
    _, k, _, dof = sc.map_stats(groups)
    return k, dof > 0


def _wall_flow(plan: MapPlan, samples: list[dict], along: str) -> list[dict]:
    ax, other = (plan.x, plan.y) if along == "x" else (plan.y, plan.x)
    k, measured = _excess(samples)
    z = plan.z
    pos = {repr(v): i for i, v in enumerate(ax.values)}
    out = []
    for fv in other.values:
        line = [
            s
            for s in samples
            if _same(s["y" if along == "x" else "x"], fv)
            and (along == "x" or (s["seed"] is None and s["stage"] == "grid"))
        ]
        groups = _groups(line, along, ax, pos)
        profile = [(x, *_mean_sem(rows)) for x, rows in groups]
        model = [(x, *_model_mean_se(rows, k, measured)) for x, rows in groups]
        n_all = max((len(rows) for _, rows in groups), default=0)
        changes = {
            i: crossing(float(a[0]), a[1], float(b[0]), b[1], ax.log) if ax.numeric else None
            for i, (a, b) in enumerate(itertools.pairwise(profile))
            if a[1] is not None and b[1] is not None and a[1] * b[1] < 0
        }
        crossings = [c for c in changes.values() if c is not None]
        alt = {
            key: [(float(x), _plain_mean(rows, key)) for x, rows in groups] if ax.numeric else []
            for key in ("u_narrow", "u_wide")
        }
        for i, value in changes.items():
            (xa, ma, sa), (xb, mb, sb) = profile[i], profile[i + 1]
            assert ma is not None and mb is not None  # `changes` holds the pairs with both means only
            seeds = {s["seed"] for s in groups[i][1]} & {s["seed"] for s in groups[i + 1][1]}
            per_seed = (
                [
                    c
                    for sd in {s["seed"] for s in line}
                    if (c := _own_crossing(line, sd, along, ax, value, crossings)) is not None
                ]
                if value is not None
                else []
            )
            rec = _record(plan, "wall_flow", along, fv, xa, xb, f"{_sign(ma)}{_sign(mb)}", value)
            outer = enclosing(profile, i, i + 1) if len(groups[i][1]) == len(groups[i + 1][1]) == n_all else None
            two_se: tuple[float | None, float | None] = (
                crossing_2se(float(xa), ma, sa, float(xb), mb, sb, ax.log)
                if value is not None and sa is not None and sb is not None
                else (None, None)
            )
            sa_z, sb_z = model[i][2], model[i + 1][2]
            outer_z = enclosing(model, i, i + 1, z) if len(groups[i][1]) == len(groups[i + 1][1]) == n_all else None
            one_se: tuple[float | None, float | None]
            if value is not None and sa_z is not None and sb_z is not None:
                se_z = crossing_se(float(xa), ma, sa_z, float(xb), mb, sb_z, ax.log)
                one_se = crossing_2se(float(xa), ma, sa_z, float(xb), mb, sb_z, ax.log, sigmas=1.0)
            else:
                se_z, one_se = None, (None, None)
            rec.update(
                value_min=min(per_seed) if per_seed else None,
                value_max=max(per_seed) if per_seed else None,
                n_seeds=len(seeds),
                n_seeds_crossing=len(per_seed),
                ends_decided=is_decided(ma, sa) and is_decided(mb, sb),
                decided=outer is not None,
                outer_lo=outer[0] if outer else None,
                outer_hi=outer[1] if outer else None,
                value_2se_lo=two_se[0],
                value_2se_hi=two_se[1],
                z=z,
                excess=k,
                ends_decided_z=is_decided(ma, sa_z, z) and is_decided(mb, sb_z, z),
                decided_z=outer_z is not None,
                outer_lo_z=outer_z[0] if outer_z else None,
                outer_hi_z=outer_z[1] if outer_z else None,
                value_se=se_z,
                value_1se_lo=one_se[0],
                value_1se_hi=one_se[1],
            )
            if value is not None:
                narrow, wide = (width_crossing(alt[key], value, ax.log) for key in ("u_narrow", "u_wide"))
                sys_w = width_systematic(value, narrow, wide, ax.log)
                rec.update(
                    value_narrow=narrow,
                    value_wide=wide,
                    width_sys=sys_w,
                    value_se_total=math.hypot(se_z, sys_w) if se_z is not None and sys_w is not None else None,
                )
            for end in ENDS:
                v = rec[f"value_{end}"]
                if v is not None and ax.is_drive:
                    d = _drive_of_record(plan, ax, other, fv, xa, xb, v)
                    rec.update({f"{q}_{end}": d[q] for q in SPREAD if q in d})
            out.append(rec)
    return out


def _groups(samples: Sequence[dict], along: str, ax: Axis, pos: dict[str, int]) -> list[tuple[Any, list[dict]]]:
    """The samples of a line grouped by position (every seed there), in axis order."""
    groups: list[tuple[Any, list[dict]]] = []
    for s in samples:
        g = next((g for g in groups if _same(g[0], s[along])), None)
        if g is None:
            groups.append((s[along], [s]))
        else:
            g[1].append(s)
    groups.sort(key=lambda g: float(g[0]) if ax.numeric else pos.get(repr(g[0]), 0))
    return groups


def _own_crossing(
    line: Sequence[dict], seed: Any, along: str, ax: Axis, near: float, means: Sequence[float]
) -> float | None:
    """One seed's own zero crossing of u_y along the line (its points alone) that belongs to the mean's crossing
    ``near``: the nearest to it (in log x on a log axis) of the seed's crossings that lie nearer to ``near`` than to
    any other of the line's mean crossings ``means``; ``None`` where there is none."""
    own = sorted((float(s[along]), s["u"]) for s in line if s["seed"] == seed and s["u"] is not None)
    found = [crossing(x0, u0, x1, u1, ax.log) for (x0, u0), (x1, u1) in itertools.pairwise(own) if u0 * u1 < 0]

    def dist(c: float, to: float) -> float:
        return abs(math.log(c / to)) if ax.log else abs(c - to)

    mine = [c for c in found if all(dist(c, near) <= dist(c, m) for m in means)]
    return min(mine, key=lambda c: dist(c, near)) if mine else None


def _surface_rolls(plan: MapPlan, samples: list[dict], along: str) -> list[dict]:
    ax, other = (plan.x, plan.y) if along == "x" else (plan.y, plan.x)
    out = []
    pos = {repr(v): i for i, v in enumerate(ax.values)}
    for fv in other.values:
        line = [
            s
            for s in samples
            if s["seed"] is None
            and _same(s["y" if along == "x" else "x"], fv)
            and (along == "x" or s["stage"] == "grid")
        ]
        line.sort(key=lambda s: float(s[along]) if ax.numeric else pos.get(repr(s[along]), 0))
        for a, b in itertools.pairwise(line):
            if a["surface"] is None or b["surface"] is None or a["surface"] == b["surface"]:
                continue
            value = midpoint(float(a[along]), float(b[along]), ax.log) if ax.numeric else None
            direction = f"{'yes' if a['surface'] else 'no'}-{'yes' if b['surface'] else 'no'}"
            rec = _record(plan, "surface_rolls", along, fv, a[along], b[along], direction, value)
            rec.update(n_seeds=1, decided=True, decided_z=True)
            out.append(rec)
    return out


def boundaries(plan: MapPlan, rows: Sequence[dict]) -> list[dict]:
    """Every boundary record of the map (see the module docstring) from its ``map.csv`` rows (as dicts with the
    axis values, ``seed``, ``stage``, ``wall_band_uy_both``, ``_sem``, ``pattern``, ``n_surface_rolls``)."""
    samples = _samples(rows, plan)
    out = _wall_flow(plan, samples, "x") + _wall_flow(plan, samples, "y")
    return out + _surface_rolls(plan, samples, "x") + _surface_rolls(plan, samples, "y")


def csv_text(records: Sequence[dict]) -> str:
    """``boundary.csv``."""
    from shakerdeck.studies.plan import format_value

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in records:
        w.writerow(
            [
                ""
                if r.get(c) is None
                else format_value(r[c])
                if isinstance(r[c], bool | int | float | str)
                else str(r[c])
                for c in COLUMNS
            ]
        )
    return buf.getvalue()


def plot_coords(values: Sequence[Any], log: bool, numeric: bool) -> np.ndarray:
    """Coordinates of axis values as drawn: log10 on a log axis, the values on a linear one, 0, 1, … for
    categories."""
    if not numeric:
        return np.arange(len(values), dtype=float)
    v = np.asarray(values, dtype=float)
    return np.log10(v) if log else v


def zero_line(
    xs: Sequence[float], ys: Sequence[float], u: np.ndarray, *, log_x: bool = False, log_y: bool = False
) -> list[np.ndarray]:
    """The u = 0 contour of a grid field ``u`` (shape (len(ys), len(xs)), NaN where missing) as polylines of
    (x, y) in data coordinates, interpolated linearly in the plotted coordinates (log10 on log axes)."""
    import contourpy

    xc = np.log10(np.asarray(xs, float)) if log_x else np.asarray(xs, float)
    yc = np.log10(np.asarray(ys, float)) if log_y else np.asarray(ys, float)
    z = np.ma.masked_invalid(np.asarray(u, dtype=float))
    if z.count() < 4 or len(xc) < 2 or len(yc) < 2:
        return []
    gen = contourpy.contour_generator(x=xc, y=yc, z=z, line_type=contourpy.LineType.Separate)
    lines = []
    for seg in gen.lines(0.0):
        seg = np.array(seg, dtype=float)
        if log_x:
            seg[:, 0] = 10.0 ** seg[:, 0]
        if log_y:
            seg[:, 1] = 10.0 ** seg[:, 1]
        lines.append(seg)
    return lines
