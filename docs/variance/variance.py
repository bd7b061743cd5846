"""Variance components of the wall-band headline (issue 29, docs/VARIANCE.md) from the study folders that
docs/variance/run.sh writes: at each point, design F (floor fixed, walls.seed = 1; grain seeds 1 … 5) and design G
(grains fixed, seed = 1; floors 1 … 5), sharing the run (seed 1, floor 1).

Model of one run's headline u (wall_band_uy.both.mean): u = μ + f (floor, variance σ_f²) + t (the trajectory
beyond the averaging noise, σ_t²) + e (finite averaging, variance SE², the run's blocked SE). A new grain seed on
the same floor draws t and e anew; a new floor also changes the trajectory (the bed is chaotic), so it draws f, t
and e. Hence E s_F² = σ_t² + ⟨SE²⟩ and E s_G² = σ_f² + σ_t² + ⟨SE²⟩ (s²: the sample variance over the 5 runs), and
σ_t² = s_F² − ⟨SE²_F⟩, σ_f² = s_G² − s_F² (method of moments, the one-way random-effects ANOVA with the within
variance known from blocking). Errors: Var s² = 2σ⁴/(n − 1) for normal u; the shared run is ignored (it makes
the two s² slightly positively correlated, so the SE of the difference is a little overstated). Also: the χ² of
each design about its mean with the blocked SEs, and F = s_G²/s_F² with its p (F(4, 4), one-sided).

Usage: python docs/variance/variance.py [RUNS] (default /work/runs/variance) → docs/variance/variance.json and
variance.png; prints the tables of docs/VARIANCE.md.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
POINTS = [("A2.75-g1e4", 2.75, 1e4), ("A2.0-g3e3", 2.0, 3e3), ("A4.0-g1e5", 4.0, 1e5)]


def read_point(folder: Path) -> list[dict]:
    """One row per run: grain seed, floor seed, headline and paper's value with their blocked SEs, class."""
    rows = []
    for r in csv.DictReader((folder / "sweep.csv").open()):
        pat = json.loads((folder / r["rundir"] / "analysis" / "pattern.json").read_text())
        head = pat["wall_band_uy"]["both"]
        paper = pat["wall_flow_observable"]["paper_averaging"]
        rows.append({"run": r["rundir"], "seed": int(r["seed"] or 1), "floor": int(r["walls.seed"]),
                     "u": head["mean"], "se": head["sem"], "paper": paper["both"]["mean"],
                     "paper_se": paper["both"]["sem"], "diff": paper["difference"]["both"]["mean"],
                     "diff_se": paper["difference"]["both"]["sem"], "class": pat["wall_class"]["both"],
                     "n_phases": pat["wall_flow_observable"]["n_phases"]})
    return rows


def design(rows: list[dict], key: str = "u", se: str = "se") -> dict:
    """Mean, sample variance, mean blocked SE², χ² about the mean with the blocked SEs, of a design's runs."""
    us = [r[key] for r in rows]
    n = len(us)
    mean = statistics.fmean(us)
    s2 = statistics.variance(us)
    se2 = statistics.fmean(r[se] ** 2 for r in rows)
    chi2 = sum((r[key] - mean) ** 2 / r[se] ** 2 for r in rows)
    return {"n": n, "mean": mean, "sd": math.sqrt(s2), "s2": s2, "s2_se": s2 * math.sqrt(2 / (n - 1)),
            "mean_se2": se2, "chi2": chi2, "dof": n - 1}


def components(rows: list[dict], key: str = "u", se: str = "se") -> dict:
    from scipy.stats import chi2 as chi2_dist
    from scipy.stats import f as f_dist

    fixed_floor = [r for r in rows if r["floor"] == 1]
    fixed_grains = [r for r in rows if r["seed"] == 1]
    f_, g_ = design(fixed_floor, key, se), design(fixed_grains, key, se)
    sig_t2 = f_["s2"] - f_["mean_se2"]
    sig_f2 = g_["s2"] - f_["s2"]
    ratio = g_["s2"] / f_["s2"]
    return {
        "fixed_floor": {**f_, "chi2_p": float(chi2_dist.sf(f_["chi2"], f_["dof"]))},
        "fixed_grains": {**g_, "chi2_p": float(chi2_dist.sf(g_["chi2"], g_["dof"]))},
        "sigma_traj2": sig_t2, "sigma_traj2_se": f_["s2_se"],
        "sigma_floor2": sig_f2, "sigma_floor2_se": math.hypot(f_["s2_se"], g_["s2_se"]),
        "F": ratio, "F_p": float(f_dist.sf(ratio, g_["dof"], f_["dof"])),
        "excess_F": f_["s2"] / f_["mean_se2"], "excess_G": g_["s2"] / g_["mean_se2"],
    }


def main(runs: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: dict = {"runs": str(runs), "points": []}
    fig, axes = plt.subplots(1, len(POINTS), figsize=(12, 3.8), sharey=False)
    for ax, (name, a, g) in zip(axes, POINTS, strict=True):
        rows = read_point(runs / name)
        comp = components(rows)
        comp_paper = components(rows, "paper", "paper_se")
        out["points"].append({"folder": name, "amplitude": a, "gamma_n": g, "runs": rows, "headline": comp,
                              "paper": comp_paper,
                              "paper_minus_headline_mean": statistics.fmean(r["diff"] for r in rows),
                              "paper_minus_headline_sd": statistics.stdev(r["diff"] for r in rows)})
        for k, (lab, sel, col) in enumerate((("grain seeds 1–5, floor 1", lambda r: r["floor"] == 1, "tab:blue"),
                                             ("floors 1–5, grain seed 1", lambda r: r["seed"] == 1, "tab:red"))):
            rs = sorted((r for r in rows if sel(r)), key=lambda r: (r["seed"], r["floor"]))
            xs = [k * 6 + i for i in range(len(rs))]
            ax.errorbar(xs, [r["u"] for r in rs], yerr=[r["se"] for r in rs], fmt="o", color=col, label=lab,
                        capsize=2)
            m = statistics.fmean(r["u"] for r in rs)
            ax.hlines(m, xs[0] - 0.3, xs[-1] + 0.3, colors=col, linestyles="--", lw=1)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks([2, 8], ["fixed floor", "fixed grains"])
        ax.set_title(f"A = {a:g} cm, γ_n = {g:g}: σ_t² {comp['sigma_traj2']:+.2f}, σ_f² {comp['sigma_floor2']:+.2f} (cm/s)²",
                     fontsize=8)
        ax.set_ylabel("wall-band u_y, both walls (cm/s)")
    axes[0].legend(fontsize=7)
    from scipy.stats import chi2 as chi2_dist

    pooled = {}
    for d in ("fixed_floor", "fixed_grains"):
        chi = sum(p["headline"][d]["chi2"] for p in out["points"])
        dof = sum(p["headline"][d]["dof"] for p in out["points"])
        pooled[d] = {"chi2": chi, "dof": dof, "p": float(chi2_dist.sf(chi, dof)), "excess": chi / dof}
    for comp in ("sigma_traj2", "sigma_floor2"):
        vals = [p["headline"][comp] for p in out["points"]]
        ses = [p["headline"][f"{comp}_se"] for p in out["points"]]
        pooled[comp] = {"mean": statistics.fmean(vals), "se": math.sqrt(sum(x * x for x in ses)) / len(ses)}
    for p in out["points"]:
        for key in ("u", "paper"):
            vals = [r[key] for r in p["runs"]]
            p[f"all9_{key}"] = {"mean": statistics.fmean(vals), "se": statistics.stdev(vals) / math.sqrt(len(vals))}
    out["pooled"] = pooled
    fig.suptitle("Headline over 5 grain seeds on one floor and 5 floors under one grain seed (± blocked SE); dashed: "
                 "the design's mean", fontsize=9)
    fig.tight_layout()
    fig.savefig(HERE / "variance.png", dpi=120)
    (HERE / "variance.json").write_text(json.dumps(out, indent=1) + "\n")
    for p in out["points"]:
        c = p["headline"]
        print(f"| A = {p['amplitude']:g}, γ_n = {p['gamma_n']:g} | "
              f"{c['fixed_floor']['mean']:+.2f} ± {c['fixed_floor']['sd'] / math.sqrt(5):.2f} | "
              f"{c['fixed_grains']['mean']:+.2f} ± {c['fixed_grains']['sd'] / math.sqrt(5):.2f} | "
              f"{c['fixed_floor']['sd']:.2f} | {c['fixed_grains']['sd']:.2f} | {math.sqrt(c['fixed_floor']['mean_se2']):.2f} | "
              f"{c['fixed_floor']['chi2']:.1f} (p = {c['fixed_floor']['chi2_p']:.2g}) | "
              f"{c['fixed_grains']['chi2']:.1f} (p = {c['fixed_grains']['chi2_p']:.2g}) | "
              f"{c['sigma_traj2']:+.2f} ± {c['sigma_traj2_se']:.2f} | {c['sigma_floor2']:+.2f} ± "
              f"{c['sigma_floor2_se']:.2f} | {c['F']:.2f} (p = {c['F_p']:.2g}) |")
    print("pooled:", json.dumps(pooled))
    for p in out["points"]:
        print(p["folder"], "runs:", ", ".join(f"{r['run']} s{r['seed']} f{r['floor']} {r['u']:+.2f}±{r['se']:.2f} "
                                              f"paper {r['paper']:+.2f} {r['class']}" for r in p["runs"]))
        print("  all 9 runs: headline", f"{p['all9_u']['mean']:+.2f} ± {p['all9_u']['se']:.2f}", "paper",
              f"{p['all9_paper']['mean']:+.2f} ± {p['all9_paper']['se']:.2f}")
        print("  paper − headline mean", f"{p['paper_minus_headline_mean']:+.2f}, sd {p['paper_minus_headline_sd']:.2f}",
              "paper σ_t²", f"{p['paper']['sigma_traj2']:+.2f}", "σ_f²", f"{p['paper']['sigma_floor2']:+.2f}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("/work/runs/variance"))
