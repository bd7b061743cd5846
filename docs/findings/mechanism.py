"""FINDINGS' mechanism table from the runs' ``pattern.json`` (issue 29's observable): the headline, the exact
decomposition of each wall's headline into the wall's compression and expansion halves, the band's mass budget
per cycle and the depth-resolved class.

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/findings/mechanism.py OUT.csv LABEL=RUNDIR [LABEL=RUNDIR ...]

Per run: ``uy_both`` ± ``sem`` (cm/s, the headline); per wall (left, right) ``compression`` and ``expansion`` (cm
per cycle, ``wall_flow_observable.decomposition``: their sum is the wall's headline × T to round-off, checked
here); ``in_bottom``, ``in_side``, ``out_top`` (net grains per cycle into the band region through its bottom edge,
its vertical edges, out through its top: ``budget``, summed over the cycle's frame intervals; the band's count
changes by in_bottom + in_side − out_top, zero over a cycle in a steady state) and ``in_bottom_compression`` (the
part of in_bottom during the wall's compression half); the class of both walls from the cuts at ¼, ½, ¾ of the
bed depth, with their fluxes (net grains per cycle, ± blocked SE); the paper's (0, π) value of the same run.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

from shakerdeck.analysis.phases import compression_fraction


def row(label: str, rundir: Path) -> dict:
    """The mechanism row of one analysed run."""
    p = json.loads((rundir / "analysis" / "pattern.json").read_text())
    obs = p["wall_flow_observable"]
    period = 1.0 / float(json.loads((rundir / "manifest.json").read_text())["spec"]["drive"]["frequency"])
    out: dict = {"run": label, "rundir": str(rundir), "uy_both": p["wall_band_uy"]["both"]["mean"],
                 "uy_both_sem": p["wall_band_uy"]["both"]["sem"],
                 "paper_0_pi": obs["paper_averaging"]["both"]["mean"], "n_phases": obs["n_phases"]}
    S = obs["n_phases"]
    for side in ("left", "right"):
        d = obs["decomposition"][side]
        out[f"{side}_compression"] = d["compression_cm_per_cycle"]
        out[f"{side}_expansion"] = d["expansion_cm_per_cycle"]
        total = p["wall_band_uy"][side]["mean"] * period
        if not math.isclose(d["compression_cm_per_cycle"] + d["expansion_cm_per_cycle"], total, abs_tol=1e-9):
            raise SystemExit(f"{rundir}: the {side} decomposition does not sum to the headline")
        b = obs["budget"][side]
        comp = [compression_fraction(k, S, side) for k in range(S)]
        for key in ("in_bottom", "in_side", "out_top"):
            out[f"{side}_{key}"] = sum(b[key])
        out[f"{side}_in_bottom_compression"] = sum(c * v for c, v in zip(comp, b["in_bottom"], strict=True))
    cls = obs["wall_class"]["both"]
    cuts = obs["cuts"]["both"]
    out["class_both"] = cls["class"] + (f" ({cls['layering']})" if cls.get("layering") else "")
    out["cut_fluxes"] = " / ".join(f"{f:+.2f} ± {s:.2f}" for f, s in zip(cuts["flux"], cuts["sem"], strict=True))
    return out


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    rows = [row(*a.split("=", 1)[0:1], Path(a.split("=", 1)[1])) for a in argv[1:]]
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    for r in rows:
        print(f"| {r['run']} | {r['uy_both']:+.2f} ± {r['uy_both_sem']:.2f} | {r['paper_0_pi']:+.2f} | "
              f"{r['left_compression']:+.3f} / {r['left_expansion']:+.3f} | "
              f"{r['right_compression']:+.3f} / {r['right_expansion']:+.3f} | "
              f"{r['left_in_bottom']:+.2f} ({r['left_in_bottom_compression']:+.2f}) / {r['left_in_side']:+.2f} / "
              f"{r['left_out_top']:+.2f} | {r['class_both']}: {r['cut_fluxes']} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
