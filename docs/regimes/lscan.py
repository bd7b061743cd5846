"""The L scan (docs/REGISTERED.md, rule 3's √L part and its amendments): the wall-flow crossing A* at γ_n = 1e4
against the box width L, fitted by ln A* = c_f − β ln L.

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/regimes/lscan.py OUTSTEM BOUNDARY.csv [BOUNDARY.csv ...]

reads the decided wall-flow crossings along the drive at γ_n = 1e4 of each map's ``boundary.csv`` (its
``map.json`` beside it, when present, gives L from ``--at system.width``; else L = 100 cm, the committed maps);
rows with a crossing that is not decided are listed but not fitted. The fit is rule 3's
(:func:`shakerdeck.reproduction.mapclaims.alpha_fit` with L in place of f: one intercept per frequency, a common β, σ_β
scaled by √(χ²/ν) when χ²/ν > 1) and the registered verdict: Aω/√(gL) predicts β = −½ (A* ∝ √L), Γ predicts β = 0.
Writes ``OUTSTEM.csv``, ``OUTSTEM.json`` and ``OUTSTEM.png`` (A* against L, log–log, with the two predictions
through each frequency's L = 100 point). A* in cm, L in cm.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from shakerdeck.reproduction.mapclaims import alpha_fit

GAMMA_N = 1e4
L_DEFAULT = 100.0


def crossings(boundary: Path) -> list[dict]:
    """The wall-flow crossings along x at γ_n = 1e4 of one map (decided or not)."""
    info_path = boundary.parent / "map.json"
    at = json.loads(info_path.read_text()).get("at", {}) if info_path.is_file() else {}
    width = float(at.get("system.width", at.get("width", L_DEFAULT)))
    out = []
    with open(boundary, newline="") as fh:
        for b in csv.DictReader(fh):
            if b["kind"] != "wall_flow" or b["along"] != "x" or not b["value"]:
                continue
            if not math.isclose(float(b["gamma_n"] or "nan"), GAMMA_N):
                continue
            out.append({"source": str(boundary.parent), "L": width, "frequency_Hz": float(b["frequency_Hz"]),
                        "A_star": float(b["value"]), "lo": float(b["lo"]), "hi": float(b["hi"]),
                        "se_ln": float(b["value_se"]) if b["value_se"] else None,
                        "decided": (b.get("decided_z") or b["decided"]) == "true", "n_seeds": b["n_seeds"]})
    return out


def fit(rows: list[dict]) -> dict:
    """β over all frequencies and per frequency, with the registered verdict."""
    pts = [(r["frequency_Hz"], r["L"], r["A_star"], r["se_ln"]) for r in rows if r["decided"] and r["se_ln"]]
    # a frequency with fewer than 2 lengths has nothing to say about β
    per_f = {f: [p for p in pts if p[0] == f] for f in sorted({p[0] for p in pts})}
    pts = [p for ps in per_f.values() if len({q[1] for q in ps}) >= 2 for p in ps]
    out: dict = {"points": len(pts), "rule": "agrees: |β + 1/2| <= 2σ and |β| > 2σ; disagrees: |β + 1/2| > 2σ and "
                 "|β| <= 2σ; else inconclusive; no fit with fewer than 4 points"}
    res = alpha_fit(pts) if len(pts) >= 4 else None
    if res is None:
        out.update(beta=None, verdict="inconclusive", why="too few decided crossings at >= 2 lengths")
    else:
        beta, sigma = res["alpha"], res["sigma"]
        # rule 3's √L part: Aω/√(gL) predicts β = −½, Γ predicts β = 0
        k = 2 * sigma
        if abs(beta + 0.5) <= k and abs(beta) > k:
            verdict = "agrees"
        elif abs(beta + 0.5) > k and abs(beta) <= k:
            verdict = "disagrees"
        else:
            verdict = "inconclusive"
        out.update(beta=beta, sigma=sigma, chi2=res["chi2"], dof=res["dof"], verdict=verdict)
    out["per_frequency"] = {}
    for f, ps in per_f.items():
        out["per_frequency"][f"{f:g}"] = slope(ps) if len({p[1] for p in ps}) >= 2 else None
    return out


def slope(pts: list[tuple[float, float, float, float]]) -> dict[str, float]:
    """β of one frequency alone: the weighted least-squares slope of −ln A* against ln L (weights 1/σ²), its SE
    from the points' σ (exact for two points: β = −Δln A*/Δln L, σ = √(σ₁² + σ₂²)/Δln L)."""
    x = np.array([math.log(p[1]) for p in pts])
    y = np.array([-math.log(p[2]) for p in pts])
    w = np.array([1.0 / p[3] ** 2 for p in pts])
    xm, ym = np.sum(w * x) / np.sum(w), np.sum(w * y) / np.sum(w)
    sxx = float(np.sum(w * (x - xm) ** 2))
    return {"beta": float(np.sum(w * (x - xm) * (y - ym)) / sxx), "sigma": float(1.0 / math.sqrt(sxx)),
            "n": len(pts)}


def main(argv: list[str]) -> int:
    stem, paths = Path(argv[0]), [Path(a) for a in argv[1:]]
    rows = [r for p in paths for r in crossings(p)]
    result = fit(rows)
    with open(stem.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    stem.with_suffix(".json").write_text(json.dumps(result, indent=1) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for i, f in enumerate(sorted({r["frequency_Hz"] for r in rows})):
        rs = sorted((r for r in rows if r["frequency_Hz"] == f), key=lambda r: r["L"])
        for r in rs:
            err = r["A_star"] * (math.exp(r["se_ln"]) - 1) if r["se_ln"] else 0.0
            ax.errorbar(r["L"], r["A_star"], yerr=err, color=f"C{i}", marker="o" if r["decided"] else "x",
                        capsize=3, ls="none")
        ref = [r for r in rs if r["L"] == L_DEFAULT and r["decided"]]
        if ref:
            ls = [min(r["L"] for r in rs) * 0.9, max(r["L"] for r in rs) * 1.1]
            ax.plot(ls, [ref[0]["A_star"] * (x / L_DEFAULT) ** 0.5 for x in ls], color=f"C{i}", ls="--", lw=0.8,
                    label=f"{f:g} Hz: A* ∝ √L (Aω/√(gL))")
            ax.plot(ls, [ref[0]["A_star"]] * 2, color=f"C{i}", ls=":", lw=0.8, label=f"{f:g} Hz: A* fixed (Γ)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("L (cm), N ∝ L")
    ax.set_ylabel("A* (cm), γ_n = 1e4")
    b = result.get("beta")
    ax.set_title("L scan: " + (f"β = {b:.2f} ± {result['sigma']:.2f} ({result['verdict']})" if b is not None
                               else "no fit") + "; x: not decided", fontsize=8)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"))
    for r in rows:
        print(f"f {r['frequency_Hz']:g}  L {r['L']:g}  A* {r['A_star']:.3f} in [{r['lo']:g}, {r['hi']:g}]"
              f"  {'decided' if r['decided'] else 'undecided'}  se(ln) {r['se_ln']}")
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
