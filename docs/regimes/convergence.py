"""Convergence of the phase-uniform wall-flow headline in the number of sampled phases K, over a map's points.

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/regimes/convergence.py MAPDIR OUTSTEM

reads every analysed point of the map folder ``MAPDIR`` (``pattern.json`` → ``wall_flow_observable.convergence``,
written by ``shakerdeck analyze``) and writes ``OUTSTEM.csv`` (one row per point: the drive, γ_n, the headline
with its SE, the paper's (0, π) value, and for each K the spread max − min of the both-walls value over the K-phase
subsets that the dump holds) and ``OUTSTEM.png`` (the spreads against K, up to the largest K below the dump's
frames per cycle). Units: cm/s.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path


def point_rows(mapdir: Path) -> list[dict]:
    """One row per analysed point of ``mapdir``."""
    rows = []
    for pattern in sorted(mapdir.glob("p*/analysis/pattern.json")):
        p = json.loads(pattern.read_text())
        obs = p.get("wall_flow_observable")
        if not obs:
            continue
        spec = json.loads((pattern.parent.parent / "manifest.json").read_text())["spec"]
        row = {"point": pattern.parent.parent.name, "amplitude": spec["drive"]["amplitude"],
               "gamma_n": spec["material"]["gamma_n"], "seed": spec["run"]["seed"],
               "headline": p["wall_band_uy"]["both"]["mean"], "headline_sem": p["wall_band_uy"]["both"]["sem"],
               "paper_0_pi": obs["paper_averaging"]["both"]["mean"]}
        for c in obs["convergence"]:
            row[f"spread_K{c['K']}"] = c["both_spread"]
        rows.append(row)
    return rows


def main(argv: list[str]) -> int:
    mapdir, stem = Path(argv[0]), Path(argv[1])
    rows = point_rows(mapdir)
    keys = sorted({k for r in rows for k in r if k.startswith("spread_K")}, key=lambda k: int(k[8:]))
    fields = ["point", "amplitude", "gamma_n", "seed", "headline", "headline_sem", "paper_0_pi", *keys]
    with open(stem.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = keys[:-1]        # the largest K is the dump's every frame: one subset, no spread to show
    ks = [int(k[8:]) for k in keys]
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for r in rows:
        ax.plot(ks, [max(r.get(k, float("nan")), 1e-5) for k in keys], color="0.6", lw=0.8, marker=".")
    med = [sorted(r[k] for r in rows if k in r)[len(rows) // 2] for k in keys]
    ax.plot(ks, med, color="C3", lw=2, marker="o", label="median over points")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(ks, [str(k) for k in ks])
    ax.set_xlabel("K: phases sampled per cycle")
    ax.set_ylabel("spread of wall-band u_y over phase subsets (cm/s)")
    ax.set_title(f"{len(rows)} points of {mapdir.name}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"))
    top = [max(r[k] for r in rows if k in r) for k in keys]
    print(f"{len(rows)} points; spread over phase subsets, median (max): "
          + ", ".join(f"K={k}: {m:.3g} ({t:.3g})" for k, m, t in zip(ks, med, top, strict=True)) + " cm/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
