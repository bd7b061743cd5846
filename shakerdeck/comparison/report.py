"""The comparison of a cross-check and its files: ``crosscheck.json`` (everything: per ``--at`` combination,
each variant's per-seed observables and its paired statistics against the first variant, the field
comparison, the pairing check), ``crosscheck.md`` (the tables) and ``crosscheck.png`` (paired differences with
±2 SE). cgs units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.comparison.observables import (
    OBSERVABLES,
    initial_data_digest,
    point_field,
    point_observables,
)
from shakerdeck.comparison.paired import ALPHA, field_comparison, paired_difference
from shakerdeck.comparison.plan import CrosscheckPlan
from shakerdeck.fileio import write_json_atomic
from shakerdeck.studies.plan import short_value
from shakerdeck.studies.results import PointResult

JSON_FILE, MD_FILE, PNG_FILE = "crosscheck.json", "crosscheck.md", "crosscheck.png"


def _clean(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, np.floating | np.integer):
        return _clean(o.item())
    return o


def _stack(fields: Sequence[tuple[np.ndarray, np.ndarray]], which: int, shape: tuple[int, int]) -> np.ndarray:
    """The fields cropped to ``shape``: every grid of one spec starts at the same corner with the same cells and
    reaches as high as its grains did, so the common part is the lowest rows."""
    return np.stack([f[which][: shape[0], : shape[1]] for f in fields])


def _combo_block(plan: CrosscheckPlan, combo: dict, by_id: dict[str, PointResult]) -> dict:
    per_variant: list[dict[str, Any]] = []
    for i, variant in enumerate(plan.variants):
        points = plan.points_of(combo, i)
        rows = []
        for p in points:
            r = by_id[p.id]
            obs = point_observables(r) if r.state == "done" else None
            rows.append(
                {
                    "seed": p.params["seed"],
                    "point": p.id,
                    "state": r.state,
                    "observables": obs,
                    "initial_data_sha256": initial_data_digest(r.rundir),
                }
            )
        per_variant.append(
            {"variant": variant.label, "option": variant.label_option(), "engine": variant.engine, "seeds": rows}
        )
    base = per_variant[0]
    pairing_ok = all(
        a["initial_data_sha256"] == b["initial_data_sha256"]
        for v in per_variant[1:]
        for a, b in zip(base["seeds"], v["seeds"], strict=True)
    )
    base_fields = [point_field(by_id[p.id]) if by_id[p.id].state == "done" else None for p in plan.points_of(combo, 0)]
    for i, v in enumerate(per_variant[1:], start=1):
        v["paired"] = {}
        for key in OBSERVABLES:
            a = [np.nan if s["observables"] is None else s["observables"][key] for s in base["seeds"]]
            b = [np.nan if s["observables"] is None else s["observables"][key] for s in v["seeds"]]
            v["paired"][key] = paired_difference(np.array(a), np.array(b))
        other = [point_field(by_id[p.id]) if by_id[p.id].state == "done" else None for p in plan.points_of(combo, i)]
        both = [(x, y) for x, y in zip(base_fields, other, strict=True) if x is not None and y is not None]
        v["field"] = {}
        if len(both) < 2:
            v["field"] = {"ux": None, "uy": None}
            continue
        shape = tuple(min(f[0].shape[d] for pair in both for f in pair) for d in (0, 1))
        for which, name in ((0, "ux"), (1, "uy")):
            v["field"][name] = field_comparison(
                _stack([x for x, _ in both], which, shape), _stack([y for _, y in both], which, shape)
            )
    return {"at": combo, "pairing_ok": pairing_ok, "variants": per_variant}


def compare(plan: CrosscheckPlan, results: Sequence[PointResult], *, progress: bool = True) -> dict:
    """Every variant against the first, per ``--at`` combination (see the module docstring)."""
    by_id = {r.point.id: r for r in results}
    combos = [_combo_block(plan, c, by_id) for c in plan.combos()]
    return {
        "alpha": ALPHA,
        "seeds": list(plan.seeds),
        "variants": [v.label for v in plan.variants],
        "observables": OBSERVABLES,
        "combos": combos,
        "n_points": len(plan.points),
        "n_done": sum(r.state == "done" for r in results),
    }


def _at_text(combo: dict) -> str:
    return ", ".join(f"{k.rpartition('.')[2]} = {short_value(v)}" for k, v in combo.items()) or "the spec"


def markdown(report: dict) -> str:
    """``crosscheck.md``: per ``--at`` combination, the paired differences and the field's z statistics."""
    lines = [
        "# Cross-check: paired ensembles",
        "",
        f"Rerun (resumes): `{report.get('command', '')}`",
        "",
        f"{report['n_done']} of {report['n_points']} runs done; seeds {report['seeds']}. Each variant is "
        f"compared with **{report['variants'][0]}** seed by seed (same initial data); ± is the standard "
        f"error over seeds; a variant *differs* where the paired t test gives p < {report['alpha']:g}, "
        "otherwise it *agrees within* |mean| + t_crit SE (the 99 % bound).",
        "",
    ]
    for block in report["combos"]:
        lines += [f"## {_at_text(block['at'])}", ""]
        if not block["pairing_ok"]:
            lines += ["**Warning: the variants of a seed do not share their initial data.**", ""]
        base = block["variants"][0]
        head = (
            "| observable | "
            + " | ".join([base["variant"]] + [v["variant"] + " − " + base["variant"] for v in block["variants"][1:]])
            + " |"
        )
        lines += [head, "|" + "---|" * (len(block["variants"]) + 1)]
        for key, what in OBSERVABLES.items():
            vals = [s["observables"][key] for s in base["seeds"] if s["observables"] is not None]
            cell0 = f"{np.mean(vals):.4g} ± {np.std(vals, ddof=1) / math.sqrt(len(vals)):.2g}" if len(vals) > 1 else "–"
            cells = [cell0]
            for v in block["variants"][1:]:
                s = v["paired"][key]
                cells.append(
                    f"{s['mean']:+.3g} ± {s['se']:.2g} ({s['verdict']}, n={s['n']})" if s["n"] >= 2 else s["text"]
                )
            lines.append(f"| {what} | " + " | ".join(cells) + " |")
        lines += [
            "",
            "Field, cell by cell (paired z of each cell over seeds; with no difference mean z² = (K−1)/(K−3)):",
            "",
            "| variant | field | cells | mean z² (expected) | fraction abs(z) > 3 (expected) |",
            "|---|---|---|---|---|",
        ]
        for v in block["variants"][1:]:
            for name, f in (v.get("field") or {}).items():
                if f is None:
                    lines.append(f"| {v['variant']} | {name} | – | – | – |")
                    continue
                lines.append(
                    f"| {v['variant']} | {name} | {f['n_cells']} | {f['mean_z2']:.2f} "
                    f"({f['mean_z2_expected']:.2f}) | {f['frac_abs_z_gt_3']:.1%} "
                    f"({f['frac_abs_z_gt_3_expected']:.1%}) |"
                )
        lines += [
            "",
            "Per seed (wall band u_y, both walls, cm/s):",
            "",
            "| seed | " + " | ".join(v["variant"] for v in block["variants"]) + " |",
            "|" + "---|" * (len(block["variants"]) + 1),
        ]
        for j, s in enumerate(base["seeds"]):
            cells = []
            for v in block["variants"]:
                o = v["seeds"][j]["observables"]
                cells.append("–" if o is None else f"{o['wall_uy_both']:+.2f}")
            lines.append(f"| {s['seed']} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def figure(report: dict, path: Path) -> Path:
    """``crosscheck.png``: one panel per observable, each variant's paired difference with ±2 SE bars."""
    from shakerdeck.analysis.plots import new_figure

    keys = list(OBSERVABLES)
    ncol = 4
    nrow = math.ceil(len(keys) / ncol)
    fig = new_figure((4.0 * ncol, 3.0 * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False)
    blocks = report["combos"]
    for ax, key in zip(axes.ravel(), keys, strict=False):
        labels = []
        for bi, block in enumerate(blocks):
            for vi, v in enumerate(block["variants"][1:]):
                s = v["paired"][key]
                x = vi + bi * (len(block["variants"]))
                mean = s["mean"] if s["mean"] is not None else math.nan
                se = s["se"] if s["se"] is not None else math.nan
                ax.errorbar(
                    [x], [mean], yerr=[2.0 * se], fmt="o", capsize=4, color="C3" if s["verdict"] == "differ" else "C0"
                )
                labels.append((x, f"{v['variant']}\n{_at_text(block['at'])}"))
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xticks([x for x, _ in labels], [t for _, t in labels], rotation=60, ha="right", fontsize=6)
        ax.set_title(OBSERVABLES[key], fontsize=8)
    for ax in axes.ravel()[len(keys) :]:
        ax.set_visible(False)
    base = report["variants"][0]
    fig.suptitle(f"paired differences from {base} (±2 SE over seeds; red: p < {report['alpha']:g})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def write_outputs(root: Path, report: dict) -> dict[str, Path]:
    """``crosscheck.json``, ``crosscheck.md``, ``crosscheck.png`` into ``root``; returns their paths."""
    paths = {"json": root / JSON_FILE, "md": root / MD_FILE, "png": root / PNG_FILE}
    write_json_atomic(paths["json"], _clean(report), durable=False)
    paths["md"].write_text(markdown(report))
    figure(report, paths["png"])
    return paths
