"""One row of a map with every point at several seeds (the 20 Hz γ_n = 1e5 row of issue 29), judged with the
map's error model: the seeds' mean per amplitude, its SE, the decided rule, and the sign changes of the mean with
their crossing (linear in ln A) and its SE.

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/regimes/seeded_row.py SWEEPDIR OUTSTEM

reads every analysed run of the sweep folder (``p*/analysis/pattern.json``, ``manifest.json``), groups the runs by
amplitude and applies :func:`shakerdeck.analysis.scatter.map_stats` (SE: the larger of the seeds' spread and the
excess-inflated blocked SEs) with z = ``decided_z`` of the number of amplitudes. A sign change of the mean between
neighbours is *decided* when the nearest decided points on both sides have the two signs and the mean changes sign
only once between them (the map's rule). Writes ``OUTSTEM.csv`` (one row per amplitude) and ``OUTSTEM.json``
(the crossings). u_y in cm/s, A in cm.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import sys
from pathlib import Path

from shakerdeck.analysis.scatter import decided_z, is_decided_z, map_stats
from shakerdeck.regime.boundary import crossing, crossing_se


def main(argv: list[str]) -> int:
    sweepdir, stem = Path(argv[0]), Path(argv[1])
    points: dict[float, tuple[list[float], list[float]]] = {}
    for pattern in sorted(sweepdir.glob("p*/analysis/pattern.json")):
        spec = json.loads((pattern.parent.parent / "manifest.json").read_text())["spec"]
        both = json.loads(pattern.read_text())["wall_band_uy"]["both"]
        us, ss = points.setdefault(float(spec["drive"]["amplitude"]), ([], []))
        us.append(both["mean"])
        ss.append(both["sem"])
    stats, k, tot, dof = map_stats(points)
    z = decided_z(len(stats))
    rows = [{"amplitude": a, "n_seeds": s.n, "mean": s.mean, "se": s.se, "se_source": s.source,
             "seeds_chi2": s.chi2, "seeds_dof": s.dof, "decided": is_decided_z(s.mean, s.se, z)}
            for a, s in sorted(stats.items())]
    crossings = []
    for i, (a, b) in enumerate(itertools.pairwise(rows)):
        if a["mean"] * b["mean"] >= 0:
            continue
        lo = next((r for r in reversed(rows[:i + 1]) if r["decided"]), None)
        hi = next((r for r in rows[i + 1:] if r["decided"]), None)
        between = [r for r in rows if lo and hi and lo["amplitude"] <= r["amplitude"] <= hi["amplitude"]]
        changes = sum(1 for x, y in itertools.pairwise(between) if x["mean"] * y["mean"] < 0)
        decided = bool(lo and hi and lo["mean"] * a["mean"] > 0 and hi["mean"] * b["mean"] > 0 and changes == 1)
        crossings.append({"lo": a["amplitude"], "hi": b["amplitude"], "decided": decided,
                          "value": crossing(a["amplitude"], a["mean"], b["amplitude"], b["mean"], True),
                          "se_ln": crossing_se(a["amplitude"], a["mean"], a["se"], b["amplitude"], b["mean"],
                                               b["se"], True)})
    with open(stem.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({key: (f"{v:.6g}" if isinstance(v, float) else v) for key, v in r.items()})
    stem.with_suffix(".json").write_text(json.dumps({"z": z, "excess": k, "excess_chi2": tot, "excess_dof": dof,
                                                      "crossings": crossings}, indent=1) + "\n")
    for r in rows:
        print(f"A {r['amplitude']:g}: {r['mean']:+.2f} ± {r['se']:.2f} ({r['n_seeds']} seeds, {r['se_source']})"
              f"{'  decided' if r['decided'] else ''}")
    for c in crossings:
        print(f"sign change {c['lo']:g} … {c['hi']:g}: A* ≈ {c['value']:.3f} (± {math.expm1(c['se_ln']):.1%}), "
              f"{'decided' if c['decided'] else 'not decided'}")
    print(f"z = {z:.2f}, excess k = {k:.2f} (Σχ² {tot:.1f} on {dof})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
