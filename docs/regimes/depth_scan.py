"""The depth scan (docs/REGISTERED.md, amendment 05:45 UTC): the wall flow at N = 500 … 3000 grains in the same
box, judged by the registered rule.

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/regimes/depth_scan.py SWEEPDIR OUTSTEM

reads every analysed run of the sweep folder (``p*/analysis/pattern.json`` and ``manifest.json``), groups the runs
by (A, N), and applies the map's error model (:func:`shakerdeck.analysis.scatter.map_stats`: the seeds' mean, SE
the larger of the spread's and the excess-inflated blocked SEs) and decided rule (``decided_z`` of the number of
(A, N) points). Per amplitude the registered verdict: *reverses* (two N decided with opposite signs), *size only*
(not that, and the χ² of a common value over N has P < 0.05), *none found* otherwise. Writes ``OUTSTEM.csv`` (one
row per (A, N)), ``OUTSTEM.json`` (the verdicts) and ``OUTSTEM.png`` (u_y against N per amplitude, each seed and
the mean ± SE). u_y in cm/s, A in cm, the settled bed height in cm.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from collections import Counter
from pathlib import Path

from shakerdeck.analysis.scatter import chi2_sf, decided_z, is_decided_z, map_stats

REVERSES, SIZE_ONLY, NONE_FOUND = "the depth reverses the wall flow", "the depth changes its size, not its sense", \
    "no depth dependence found"


def runs(sweepdir: Path) -> list[dict]:
    """One record per analysed run: A, N, seed, the headline and its blocked SE, the class, the bed height."""
    out = []
    for pattern in sorted(sweepdir.glob("p*/analysis/pattern.json")):
        p = json.loads(pattern.read_text())
        spec = json.loads((pattern.parent.parent / "manifest.json").read_text())["spec"]
        both = p["wall_band_uy"]["both"]
        out.append({"run": pattern.parent.parent.name, "amplitude": float(spec["drive"]["amplitude"]),
                    "n_grains": int(spec["system"]["n_grains"]), "seed": spec["run"]["seed"],
                    "uy": both["mean"], "sem": both["sem"],
                    "wall_class": p["wall_flow_observable"]["wall_class"]["both"]["class"],
                    "surface_height": p.get("surface_height")})
    return out


def judge(records: list[dict]) -> tuple[list[dict], dict]:
    """The (A, N) table and the verdict per amplitude."""
    points = {}
    for r in records:
        us, ss = points.setdefault((r["amplitude"], r["n_grains"]), ([], []))
        us.append(r["uy"])
        ss.append(r["sem"])
    stats, k, tot, dof = map_stats(points)
    z = decided_z(len(stats))
    table = []
    for (a, n), s in sorted(stats.items()):
        classes = Counter(r["wall_class"] for r in records if (r["amplitude"], r["n_grains"]) == (a, n))
        heights = [r["surface_height"] for r in records if (r["amplitude"], r["n_grains"]) == (a, n)
                   and r["surface_height"] is not None]
        table.append({"amplitude": a, "n_grains": n, "n_seeds": s.n, "mean": s.mean, "se": s.se,
                      "se_source": s.source, "seeds_chi2": s.chi2, "seeds_dof": s.dof,
                      "decided": is_decided_z(s.mean, s.se, z),
                      "classes": ";".join(f"{c}:{m}" for c, m in sorted(classes.items())),
                      "surface_height": sum(heights) / len(heights) if heights else None})
    verdicts: dict = {"z": z, "excess": k, "excess_chi2": tot, "excess_dof": dof, "by_amplitude": {}}
    for a in sorted({row["amplitude"] for row in table}):
        rows = [row for row in table if row["amplitude"] == a]
        signs = {math.copysign(1, row["mean"]) for row in rows if row["decided"]}
        w = [1 / row["se"] ** 2 for row in rows]
        mw = sum(wi * row["mean"] for wi, row in zip(w, rows, strict=True)) / sum(w)
        chi2 = sum(wi * (row["mean"] - mw) ** 2 for wi, row in zip(w, rows, strict=True))
        p = chi2_sf(chi2, len(rows) - 1)
        verdict = REVERSES if len(signs) == 2 else SIZE_ONLY if p is not None and p < 0.05 else NONE_FOUND
        verdicts["by_amplitude"][f"{a:g}"] = {"verdict": verdict, "common_value": mw, "chi2": chi2,
                                              "dof": len(rows) - 1, "p": p}
    verdicts["decisive"] = any(v["verdict"] == REVERSES for v in verdicts["by_amplitude"].values())
    return table, verdicts


def main(argv: list[str]) -> int:
    sweepdir, stem = Path(argv[0]), Path(argv[1])
    records = runs(sweepdir)
    table, verdicts = judge(records)
    with open(stem.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        for r in table:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    stem.with_suffix(".json").write_text(json.dumps(verdicts, indent=1) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for i, a in enumerate(sorted({r["amplitude"] for r in table})):
        rows = [r for r in table if r["amplitude"] == a]
        label = f"A = {a:g} cm: {verdicts['by_amplitude'][f'{a:g}']['verdict']}"
        ax.errorbar([r["n_grains"] for r in rows], [r["mean"] for r in rows], yerr=[r["se"] for r in rows],
                    color=f"C{i}", marker="o", capsize=3, label=label)
        seeds = [r for r in records if r["amplitude"] == a]
        ax.plot([r["n_grains"] for r in seeds], [r["uy"] for r in seeds], color=f"C{i}", marker=".", ls="none",
                alpha=0.5)
    ax.axhline(0, color="0.7", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("N (grains, L = 100 cm)")
    ax.set_ylabel("wall-band u_y, both walls (cm/s)")
    ax.set_title(f"depth scan, 10 Hz, γ_n = 1e4 (mean ± SE of the seeds; decided: |u| ≥ {verdicts['z']:.2f} SE)",
                 fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"))
    for r in table:
        print(f"A {r['amplitude']:g}  N {r['n_grains']:5d}  u_y {r['mean']:+.2f} ± {r['se']:.2f} ({r['se_source']})"
              f"  {'decided' if r['decided'] else 'undecided'}  {r['classes']}")
    for a, v in verdicts["by_amplitude"].items():
        print(f"A = {a} cm: {v['verdict']} (common value χ² {v['chi2']:.1f} on {v['dof']}, P = {v['p']:.2g})")
    print(f"z = {verdicts['z']:.2f}, excess k = {verdicts['excess']:.2f}; 'decisive': {verdicts['decisive']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
