"""``map.csv`` and ``map.md``: one row per point and seed, read from its run folder's ``manifest.json`` (the
drive) and ``analysis/pattern.json`` (``phases.json`` with ``--phases``). Velocities cm/s, lengths cm, ψ cm²/s.

Columns: the two axes (named as written), ``seed``, ``stage`` (grid, refine-1 …, seeds), ``engine``, ``state``,
``amplitude_cm``, ``frequency_Hz``, ``Gamma`` (Aω²/g), ``drive_velocity`` (Aω/√(gL)), ``amplitude_over_d`` (A/d̄,
d̄ = radius_min + radius_max), ``v_drive_cm_s`` (Aω), ``gamma_n``, ``pattern``, ``wall_flow_left`` / ``_right``,
``wall_band_uy_{left,right,both}`` with ``_sem`` (blocked standard error), ``undecided`` (|u_y both| < 2 SE),
``n_bulk_rolls``, ``n_surface_rolls``, ``psi_max``, ``surface_height``, ``cycles_averaged``,
``transport_{left,right}_{compression,expansion}`` (``--phases``), ``note``, ``rundir`` (relative to the map).

``paper_uy_both`` with ``_sem`` (the paper's 2-snapshot average, phases 0 and π, of the same run),
``paper_minus_headline`` with ``_sem`` (their paired difference), ``wall_class_both`` (down / up / layered / none).

The error model's columns (:mod:`shakerdeck.analysis.scatter`), the same in every row of a point (all its seeds):
``point_n_seeds``, ``seeds_mean`` (the seeds' mean u_y both walls), ``seeds_se`` (its SE: from the seeds' spread,
at least the blocked SEs inflated by the map's excess; one seed: the inflated blocked SE) with ``seeds_se_source``
(spread / inflated / blocked), ``seeds_chi2`` and ``seeds_dof`` (the seeds about their weighted mean with their
blocked SEs; empty with one seed), ``excess`` (the map's k = max(1, Σχ²/Σν)), ``z`` (the map's Bonferroni z) and
``decided`` (|seeds_mean| ≥ z·seeds_se). ``undecided`` keeps its old meaning (the row's own |u_y| < 2 blocked SE).

The band width's columns: ``wall_band_uy_both_narrow`` and ``wall_band_uy_both_wide`` (the same run's headline with
the narrowest and the widest band of ``wall_flow_observable.band_widths``: 2 and 4 cell columns against the
headline's 3, i.e. 4 and 8 cm against 6 cm on the default grid), from which ``boundary.csv`` gives each crossing's
band-width systematic.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from shakerdeck.analysis.scatter import PointStats, is_decided_z, map_stats
from shakerdeck.regime.plan import MapPlan, MapPoint, is_decided
from shakerdeck.studies.plan import short_value
from shakerdeck.studies.results import PointResult
from shakerdeck.studies.table import HALVES, SIDES, cell_text, reproduce_command, study_row

DRIVE = ["amplitude_cm", "frequency_Hz", "Gamma", "drive_velocity", "amplitude_over_d", "v_drive_cm_s", "gamma_n"]
TAIL = [
    "engine",
    "state",
    *DRIVE,
    "pattern",
    "wall_flow_left",
    "wall_flow_right",
    "wall_band_uy_left",
    "wall_band_uy_left_sem",
    "wall_band_uy_right",
    "wall_band_uy_right_sem",
    "wall_band_uy_both",
    "wall_band_uy_both_sem",
    "undecided",
    "n_bulk_rolls",
    "n_surface_rolls",
    "psi_max",
    "surface_height",
    "cycles_averaged",
    *(f"transport_{s}_{h}" for s in SIDES for h in HALVES),
    "note",
    "rundir",
]
PAPER = ["paper_uy_both", "paper_uy_both_sem", "paper_minus_headline", "paper_minus_headline_sem", "wall_class_both"]
"""The paper's 2-snapshot value of the same run (``wall_flow_observable.paper_averaging``: phases 0 and π) with its
blocked SE, its paired difference from the headline, and the depth-resolved class of both walls (``wall_class``)."""
POINT = [
    "point_n_seeds",
    "seeds_mean",
    "seeds_se",
    "seeds_se_source",
    "seeds_chi2",
    "seeds_dof",
    "excess",
    "z",
    "decided",
]
"""The error model's columns, after the old ones (a committed table's columns keep their places)."""
WIDTH = ["wall_band_uy_both_narrow", "wall_band_uy_both_wide"]
"""The headline of the same run with the narrowest and the widest band (``band_widths``), after the error model's."""


def columns(plan: MapPlan) -> list[str]:
    return [plan.x.name, plan.y.name, "seed", "stage", *TAIL, *PAPER, *POINT, *WIDTH]


def _paper(pattern: dict | None) -> dict[str, object]:
    """The :data:`PAPER` columns from a ``pattern.json`` (``None`` where absent: an older analysis)."""
    out: dict[str, object] = dict.fromkeys(PAPER)
    pat = pattern or {}
    obs = pat.get("wall_flow_observable") or {}
    paper = obs.get("paper_averaging") or {}
    both, diff = paper.get("both") or {}, (paper.get("difference") or {}).get("both") or {}
    out.update(
        paper_uy_both=both.get("mean"),
        paper_uy_both_sem=both.get("sem"),
        paper_minus_headline=diff.get("mean"),
        paper_minus_headline_sem=diff.get("sem"),
        wall_class_both=(pat.get("wall_class") or {}).get("both"),
    )
    return out


def _widths(pattern: dict | None) -> dict[str, object]:
    """The :data:`WIDTH` columns from a ``pattern.json`` (``None`` where absent: an older analysis)."""
    widths = ((pattern or {}).get("wall_flow_observable") or {}).get("band_widths") or {}
    if len(widths) < 2:
        return dict.fromkeys(WIDTH)
    cols = sorted(widths, key=int)
    return {WIDTH[0]: widths[cols[0]]["both"]["mean"], WIDTH[1]: widths[cols[-1]]["both"]["mean"]}


def _position(plan: MapPlan, row: dict) -> tuple[str, str]:
    return repr(row.get(plan.x.name)), repr(row.get(plan.y.name))


def point_stats(plan: MapPlan, rows: Sequence[dict]) -> tuple[dict[tuple[str, str], PointStats], float, float, int]:
    """The error model over ``rows`` (:func:`shakerdeck.analysis.scatter.map_stats`): per position (x, y) the
    seeds' :class:`PointStats` (rows with a u_y both walls), the excess k, Σχ², Σν."""
    groups: dict[tuple[str, str], tuple[list[float], list[float | None]]] = {}
    for r in rows:
        u = r.get("wall_band_uy_both")
        if isinstance(u, int | float) and not isinstance(u, bool) and math.isfinite(u):
            us, ss = groups.setdefault(_position(plan, r), ([], []))
            s = r.get("wall_band_uy_both_sem")
            us.append(float(u))
            ss.append(float(s) if isinstance(s, int | float) and not isinstance(s, bool) else None)
    return map_stats(groups)


def with_point_stats(plan: MapPlan, rows: Sequence[dict]) -> list[dict]:
    """``rows`` with the error model's columns (:data:`POINT`; ``None`` where a point has no u_y)."""
    stats, k, _, _ = point_stats(plan, rows)
    z = plan.z
    out = []
    for r in rows:
        st = stats.get(_position(plan, r))
        extra: dict[str, object] = dict.fromkeys(POINT)
        if st is not None:
            extra.update(
                point_n_seeds=st.n,
                seeds_mean=st.mean,
                seeds_se=st.se,
                seeds_se_source=st.source,
                seeds_chi2=st.chi2,
                seeds_dof=st.dof if st.n > 1 else None,
                excess=k,
                z=z,
                decided=is_decided_z(st.mean, st.se, z),
            )
        out.append({**r, **extra})
    return out


def _drive(rundir: Path) -> dict[str, object]:
    """The drive of a run folder from its manifest (spec and derived quantities)."""
    from shakerdeck.rundir.manifest import Manifest

    m = Manifest.read(rundir)
    a, f = m.spec_value("drive", "amplitude"), m.spec_value("drive", "frequency")
    d_mean = (m.spec_value("system", "radius_min") or 0.0) + (m.spec_value("system", "radius_max") or 0.0)
    return {
        "amplitude_cm": a,
        "frequency_Hz": f,
        "Gamma": m.derived_value("Gamma"),
        "drive_velocity": m.derived_value("froude_like"),
        "amplitude_over_d": a / d_mean if a is not None and d_mean else None,
        "v_drive_cm_s": m.derived_value("v_drive"),
        "gamma_n": m.spec_value("material", "gamma_n"),
    }


def map_row(plan: MapPlan, p: MapPoint, res: PointResult) -> dict[str, object]:
    """One row (see the module docstring); ``None`` where there is no value."""
    s = study_row(res)
    row: dict[str, object] = {
        plan.x.name: p.x,
        plan.y.name: p.y,
        "seed": p.seed or plan.base_seed,
        "stage": p.stage,
        **_drive(res.rundir),
    }
    for k in TAIL:
        if k in s and k not in row:
            row[k] = s[k]
    mean, sem = row.get("wall_band_uy_both"), row.get("wall_band_uy_both_sem")
    row["undecided"] = None if mean is None else not is_decided(mean, sem)  # type: ignore[arg-type]
    row["rundir"] = p.id
    row.update(_paper(res.pattern))
    row.update(_widths(res.pattern))
    return row


def csv_text(plan: MapPlan, rows: Sequence[dict]) -> str:
    """``map.csv``."""
    cols = columns(plan)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for row in rows:
        w.writerow([cell_text(row.get(c)) for c in cols])
    return buf.getvalue()


def _pm(mean: object, sem: object) -> str:
    if not isinstance(mean, int | float):
        return ""
    return f"{mean:+.3g}" + (f" ± {sem:.2g}" if isinstance(sem, int | float) else "")


def _g(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, int | float) and not isinstance(v, bool) else ("" if v is None else str(v))


def error_model_lines(plan: MapPlan, rows: Sequence[dict]) -> list[str]:
    """The ``map.md`` section on the error model and the decided rule (:mod:`shakerdeck.analysis.scatter`)."""
    from shakerdeck.analysis.scatter import EXPECTED_FALSE, Z_MIN, chi2_sf, expected_false_decisions, false_rate

    stats, k, tot, dof = point_stats(plan, rows)
    z, n = plan.z, plan.n_tests
    multi = [st for st in stats.values() if st.n > 1]
    decided = sum(1 for st in stats.values() if is_decided_z(st.mean, st.se, z))
    p = chi2_sf(tot, dof)
    chi = (
        f"Σχ² = {tot:.4g} on Σν = {dof} degrees of freedom over the {len(multi)} points with ≥ 2 seeds "
        f"(P(χ²_ν ≥ Σχ²) = {p:.2g} under the blocked SEs alone): excess k = {k:.3g}, so a 1-seed point's SE is "
        f"its blocked SE × √k = × {math.sqrt(k):.3g}."
        if dof
        else "No point has ≥ 2 seeds with SEs: the excess is not measured (k = 1) and a 1-seed point's SE is its "
        "blocked SE alone, which understates the seed-to-seed scatter (the decisions are optimistic)."
    )
    return [
        "## Error model and decided rule",
        "",
        "A point's u_y is the mean of its seeds; its SE is the SE of that mean from the seeds' spread "
        "(sd/√n), at least the blocked SEs combined and inflated by the map's excess √k; a 1-seed point's SE "
        "is its blocked SE × √k. k = max(1, Σχ²/Σν) of the seeds about their weighted mean with their blocked "
        "SEs (column `seeds_chi2`, `seeds_dof` per point).",
        "",
        chi,
        "",
        f"*Decided* (column `decided`): |u_y| ≥ z SE with z = {z:.3f}, Bonferroni on the N = {n} grid "
        f"points: α = {EXPECTED_FALSE:g}/N = {EXPECTED_FALSE / n:.3g} per point"
        + ("" if z > Z_MIN else f" (z never below {Z_MIN:g}: α = {false_rate(z):.3g})")
        + f", so that with u_y = 0 at every grid point the expected number of false decisions is "
        f"{expected_false_decisions(n, z):.2g}; "
        f"over the table's {len(stats)} positions (refinement included) it is "
        f"{expected_false_decisions(len(stats), z):.2g}. {decided} of {len(stats)} positions are decided. "
        "The column `undecided` is the old rule (the row's own |u_y| < 2 blocked SE).",
        "",
    ]


def markdown(
    plan: MapPlan,
    points: Sequence[MapPoint],
    results: Sequence[PointResult],
    rows: Sequence[dict],
    bounds: Sequence[dict],
    *,
    spec: str,
    command: str,
    phases: int | None = None,
    np: int = 1,
    notes: Sequence[str] = (),
) -> str:
    """``map.md``: how the map was made, the boundary, the table and per row the command that reruns it."""
    head = [
        plan.x.name,
        plan.y.name,
        "seed",
        "stage",
        "Γ",
        "Aω/√(gL)",
        "A/d̄",
        "pattern",
        "u_y left (cm/s)",
        "u_y right (cm/s)",
        "u_y both (cm/s)",
        "undecided",
        "rolls bulk / surface",
        "ψ_max (cm²/s)",
        "surface (cm)",
        "state",
        "run folder",
        "rerun",
    ]
    lines = [
        "# Regime map",
        "",
        f"Spec `{spec}`. Made by:",
        "",
        f"    {command}",
        "",
        "u_y: count-weighted mean vertical velocity in the wall bands (3 cell columns next to each wall, from 3 "
        "rows above the floor to the surface) ± its standard error from blocking over cycles; *undecided*: "
        "|u_y both| < 2 SE. Γ = Aω²/g, Aω/√(gL), A/d̄ with d̄ the mean grain diameter.",
        "",
    ]
    lines += error_model_lines(plan, rows)
    wall = [b for b in bounds if b["kind"] == "wall_flow"]
    lines += ["## Where u_y (both walls) changes sign", ""]
    if wall:
        lines += [
            "The crossing is interpolated from the seeds' mean u_y at the ends of the bracket; ± 2 SE from "
            "their SEs; *seeds' spread*: each seed's own crossing on the line (how many seeds have one); "
            "*decided*: decided points (|u_y| ≥ 2 SE) of the two signs enclose it with no other sign change "
            "between them (their positions given).",
            "",
            "| along | at | between | sign | crossing | ± 2 SE | seeds' spread | decided | Γ | Aω/√(gL) | A/d̄ |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for b in wall:
            spread = (
                f"{_g(b['value_min'])} … {_g(b['value_max'])} ({b['n_seeds_crossing']} of {b['n_seeds']})"
                if b.get("n_seeds") and b["n_seeds"] > 1
                else ""
            )
            two_se = (
                f"{_g(b.get('value_2se_lo'))} … {_g(b.get('value_2se_hi'))}"
                if b.get("value_2se_lo") is not None
                else ""
            )
            decided = (
                f"yes ({short_value(b['outer_lo'])} – {short_value(b['outer_hi'])})"
                if b["decided"] and b.get("outer_lo") is not None
                else "yes"
                if b["decided"]
                else "no"
            )
            lines.append(
                f"| {b['name']} | {b['fixed_name']} = {short_value(b['fixed_value'])} | "
                f"{short_value(b['lo'])} – {short_value(b['hi'])} | {b['direction']} | {_g(b['value'])} | "
                f"{two_se} | {spread} | {decided} | {_g(b.get('Gamma'))} | "
                f"{_g(b.get('drive_velocity'))} | {_g(b.get('amplitude_over_d'))} |"
            )
    else:
        lines.append("No sign change between neighbouring points.")
    lines += ["", "## Points", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    by_id = {p.id: p for p in points}
    for res, r in zip(results, rows, strict=True):
        p = by_id[res.point.id]
        und = r.get("undecided")
        cells = [
            short_value(p.x),
            short_value(p.y),
            str(r["seed"]),
            str(r["stage"]),
            _g(r.get("Gamma")),
            _g(r.get("drive_velocity")),
            _g(r.get("amplitude_over_d")),
            str(r.get("pattern") or ""),
            _pm(r.get("wall_band_uy_left"), r.get("wall_band_uy_left_sem")),
            _pm(r.get("wall_band_uy_right"), r.get("wall_band_uy_right_sem")),
            _pm(r.get("wall_band_uy_both"), r.get("wall_band_uy_both_sem")),
            "" if und is None else ("yes" if und else "no"),
            f"{r.get('n_bulk_rolls')} / {r.get('n_surface_rolls')}" if r.get("pattern") else "",
            _g(r.get("psi_max")),
            _g(r.get("surface_height")),
            str(r["state"]) + (f": {r['note']}" if r.get("note") else ""),
            f"`{p.id}`",
            f"`{reproduce_command(spec, res.point, phases=phases, np=np)}`",
        ]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    if notes:
        lines += ["", "Notes:", "", *(f"- {n}" for n in notes)]
    return "\n".join(lines) + "\n"
