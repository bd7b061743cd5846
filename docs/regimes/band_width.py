"""The band width's share of a map crossing's error: each decided wall-flow crossing along the drive, recomputed
with the wall band 4, 6 (the headline's) and 8 cm wide.

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/regimes/band_width.py OUTSTEM MAPDIR [MAPDIR ...]

For every decided crossing along x of ``MAPDIR/boundary.csv`` (``kind = wall_flow``, ``along = x``), the points of
its line (same fixed value, every seed) are read from ``p*/analysis/pattern.json`` →
``wall_flow_observable.band_widths``; per width, the seeds' mean at each x (SE: the seeds' spread sd/√n with ≥ 2
seeds, else the blocked SE inflated by the map's excess √k) and the sign change of these means nearest the
headline's crossing give A*_w (linear in ln x on a log axis, :func:`shakerdeck.regime.boundary.crossing`) with its
SE. The width systematic of a crossing is half the range of ln A*_w over the three widths; ``combined_se`` adds it
to the crossing's own ``value_se`` (ln A*) in quadrature. Writes ``OUTSTEM.csv`` and ``OUTSTEM.png`` (A*_w / A*
per crossing). Amplitudes in cm.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import statistics
import sys
from pathlib import Path

from shakerdeck.regime.boundary import crossing, crossing_se

WIDTHS = ("2", "3", "4")   # columns of 2 cm: 4, 6 (the headline's), 8 cm


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def line_values(mapdir: Path, fixed_name: str, fixed_value: float, x_name: str) -> dict[str, dict[float, list]]:
    """Per width: x → [(mean, sem) of every seed] on the line ``fixed_name = fixed_value``."""
    out: dict[str, dict[float, list]] = {w: {} for w in WIDTHS}
    for row in _csv(mapdir / "map.csv"):
        if row.get("state") != "done" or not math.isclose(float(row[fixed_name]), fixed_value, rel_tol=1e-9):
            continue
        pattern = mapdir / row["rundir"] / "analysis" / "pattern.json"
        if not pattern.is_file():
            continue
        widths = json.loads(pattern.read_text())["wall_flow_observable"]["band_widths"]
        for w in WIDTHS:
            both = widths[w]["both"]
            out[w].setdefault(float(row[x_name]), []).append((both["mean"], both["sem"]))
    return out


def _mean_se(samples: list, excess: float) -> tuple[float, float]:
    us = [u for u, _ in samples]
    mean = statistics.fmean(us)
    if len(us) >= 2:
        return mean, statistics.stdev(us) / math.sqrt(len(us))
    return mean, math.sqrt(excess) * samples[0][1]


def width_crossing(by_x: dict[float, list], near: float, excess: float, log: bool) -> tuple[float, float] | None:
    """The sign change of the seeds' means nearest ``near`` and its SE (in ln x when ``log``)."""
    pts = sorted((x, *_mean_se(s, excess)) for x, s in by_x.items())
    best = None
    for (x0, u0, s0), (x1, u1, s1) in itertools.pairwise(pts):
        if u0 * u1 < 0:
            c = crossing(x0, u0, x1, u1, log)
            d = abs(math.log(c / near)) if log else abs(c - near)
            if best is None or d < best[0]:
                best = (d, c, crossing_se(x0, u0, s0, x1, u1, s1, log))
    return None if best is None else (best[1], best[2])


def rows_of(mapdir: Path) -> list[dict]:
    """One row per decided crossing along x of ``mapdir``."""
    info = json.loads((mapdir / "map.json").read_text())
    log = bool(info["x"]["log"])
    out = []
    for b in _csv(mapdir / "boundary.csv"):
        decided = b.get("decided_z") or b["decided"]   # the z rule where the table has it (mapclaims)
        if b["kind"] != "wall_flow" or b["along"] != "x" or decided != "true" or not b["value_se"]:
            continue
        a_star, se = float(b["value"]), float(b["value_se"])
        lines = line_values(mapdir, b["fixed_name"], float(b["fixed_value"]), b["name"])
        at = ";".join(f"{k}={v}" for k, v in sorted(info.get("at", {}).items())
                      if k.removeprefix("drive.") not in ("frequency", "amplitude"))
        row: dict = {"map": mapdir.name, "frequency_Hz": float(b["frequency_Hz"]),
                     "group": f"{b['fixed_name']}={b['fixed_value']}" + (f";{at}" if at else ""),
                     "crossing": a_star, "value_se": se}
        logs = []
        for w in WIDTHS:
            c = width_crossing(lines[w], a_star, float(b["excess"] or 1.0), log)
            row[f"crossing_{2 * int(w)}cm"] = c[0] if c else None
            row[f"crossing_{2 * int(w)}cm_se"] = c[1] if c else None
            if c:
                logs.append(math.log(c[0]))
        row["width_sys"] = 0.5 * (max(logs) - min(logs)) if len(logs) == len(WIDTHS) else None
        row["combined_se"] = math.hypot(se, row["width_sys"]) if row["width_sys"] is not None else None
        out.append(row)
    return out


def main(argv: list[str]) -> int:
    stem, maps = Path(argv[0]), [Path(a) for a in argv[1:]]
    rows = [r for m in maps for r in rows_of(m)]
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(stem.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
    for i, r in enumerate(rows):
        for j, (wcm, marker) in enumerate(((4, "v"), (6, "o"), (8, "^"))):
            c = r.get(f"crossing_{wcm}cm")
            if c:
                ax.plot(i + 0.15 * (j - 1), c / r["crossing"], marker=marker, color=f"C{j}", ls="none",
                        label=f"{wcm} cm band" if i == 0 else None)
        ax.errorbar(i, 1.0, yerr=[[1 - math.exp(-r["value_se"])], [math.exp(r["value_se"]) - 1]], color="0.4",
                    capsize=3, lw=1)
    ax.axhline(1.0, color="0.8", lw=0.8, zorder=0)
    ticks = [f"{r['map']}\n{r['frequency_Hz']:g} Hz\n{r['group'].split(';')[0]}" for r in rows]
    ax.set_xticks(range(len(rows)), ticks, fontsize=6,
              rotation=30)
    ax.set_ylabel("A*(band width) / A*(6 cm)")
    ax.set_title("band width and the crossings along the drive (grey: the crossing's own ±1 SE)", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"))
    for r in rows:
        print(f"{r['map']:>14} {r['frequency_Hz']:>4g} Hz  A* {r['crossing']:.3f}  4/6/8 cm: "
              + " ".join(f"{r[f'crossing_{w}cm']:.3f}" if r[f"crossing_{w}cm"] else "  -  " for w in (4, 6, 8))
              + f"  sys {r['width_sys'] if r['width_sys'] is None else round(r['width_sys'], 4)}"
              + f"  se {r['value_se']:.4f}")
    fits = alpha_by_width(rows)
    for name, fit in fits.items():
        print(f"alpha ({name}): " + ("too few points" if fit is None else
              f"{fit['alpha']:.3f} +- {fit['sigma']:.3f} (chi2 {fit['chi2']:.2f} on {fit['dof']}, n = {fit['n']})"))
    stem.with_suffix(".json").write_text(json.dumps(fits, indent=1) + "\n")
    return 0


def alpha_by_width(rows: list[dict]) -> dict[str, dict | None]:
    """Rule 3's fit ln A* = c_g − α ln f (:func:`shakerdeck.reproduction.mapclaims.alpha_fit`; groups: the line's
    fixed value and the map's non-drive ``--at``) with each band width's crossings, and with the headline's
    crossings and the combined SE."""
    from shakerdeck.reproduction.mapclaims import alpha_fit

    fits: dict[str, dict | None] = {}
    for wcm in (4, 6, 8):
        pts = [(r["group"], r["frequency_Hz"], r[f"crossing_{wcm}cm"], r[f"crossing_{wcm}cm_se"]) for r in rows
               if r.get(f"crossing_{wcm}cm")]
        fits[f"{wcm} cm band"] = alpha_fit(pts)
    fits["6 cm, combined SE"] = alpha_fit([(r["group"], r["frequency_Hz"], r["crossing"], r["combined_se"])
                                           for r in rows if r.get("combined_se")])
    return fits


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
