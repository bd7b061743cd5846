"""FINDINGS' one-knob tables from a study folder (issue 29's measure and error model).

Usage (from the repository root, with the package installed)::

    .venv/bin/python docs/findings/table.py STUDYDIR GAMMA_N [K]

prints the Markdown table of ``STUDYDIR`` (``study.csv`` and each point's ``analysis/pattern.json``): the knob, the
pattern, the categorical wall flow (left / right, ``wall_flow``: symmetric since issue 29), the depth-resolved
class of both walls from the cuts at ¼, ½, ¾ of the bed depth (``wall_class``), the headline u_y of both walls
± its blocked SE (cm/s, the phase-uniform measure over the dump's 8 phases), the paper's (0, π) value of the same
run, the difference from the baseline in units of the combined SE *inflated by the seeds' excess* √K (K: the
Birge ratio of the seeds' scatter against their blocked SEs; default 1.95, the 10 Hz map's: one run's blocked SE
understates the scatter between seeds by √K), ψ_max (cm²/s), the surface (cm), the rolls, and the command that
reruns the point. ``GAMMA_N`` is the study's ``--at gamma_n`` value (for the commands).
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

K_DEFAULT = 1.95
HEADER = ("| knob = value | pattern | wall flow L / R | class (cuts) | wall-band u_y, both walls (cm/s) | paper's "
          "(0, π) | vs baseline (√K-inflated σ) | ψ_max (cm²/s) | surface (cm) | rolls bulk / surface | command |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|")


def _f(text: str) -> float | None:
    return float(text) if text not in ("", None) else None


def rows(study: Path) -> list[dict]:
    """The study's rows with the pattern's class and paper value added."""
    with open(study / "study.csv", newline="") as fh:
        out = list(csv.DictReader(fh))
    for r in out:
        pattern = study / r["rundir"] / "analysis" / "pattern.json"
        p = json.loads(pattern.read_text()) if pattern.is_file() else {}
        obs = p.get("wall_flow_observable") or {}
        cls = (obs.get("wall_class") or {}).get("both") or {}
        r["class"] = cls.get("class", "") + (f" ({cls['layering']})" if cls.get("layering") else "")
        r["paper"] = ((obs.get("paper_averaging") or {}).get("both") or {}).get("mean")
    return out


def markdown(study: Path, gamma_n: str, k: float = K_DEFAULT) -> str:
    """The table (see the module docstring)."""
    rs = rows(study)
    base = next(r for r in rs if r["knob"] == "baseline")
    b_u, b_s = _f(base["wall_band_uy_both"]), _f(base["wall_band_uy_both_sem"])
    lines = [HEADER]
    for r in rs:
        u, s = _f(r["wall_band_uy_both"]), _f(r["wall_band_uy_both_sem"])
        knob = "baseline" if r["knob"] == "baseline" else f"{r['knob']} = {r['value']}"
        vary = "" if r["knob"] == "baseline" else f" --vary {r['knob']}={r['value']}"
        at = f"--at gamma_n={gamma_n}" if r["knob"] != "gamma_n" else f"--at gamma_n={r['value']}"
        vary = vary if r["knob"] != "gamma_n" else ""
        command = f"`shakerdeck study examples/study.toml {at}{vary} --phases 8 -o DIR`"
        if r["state"] != "done" or u is None:
            lines.append(f"| {knob} | — | — | — | run {r['state']}: {r['note']} | | | | | | {command} |")
            continue
        down = u < 0 and r["wall_flow_left"] == r["wall_flow_right"] == "down"
        value = f"{u:+.2f} ± {s:.2f}"
        vs = "—" if r is base else f"{(u - b_u) / (math.sqrt(k) * math.hypot(s, b_s)):+.1f} σ"
        paper = f"{r['paper']:+.2f}" if isinstance(r["paper"], float) else ""
        lines.append(f"| {'**' + knob + '**' if down else knob} | {r['pattern']} | {r['wall_flow_left']} / "
                     f"{r['wall_flow_right']} | {r['class']} | {'**' + value + '**' if down else value} | {paper} | "
                     f"{vs} | {float(r['psi_max']):.0f} | {float(r['surface_height']):.1f} | "
                     f"{r['n_bulk_rolls']} / {r['n_surface_rolls']} | {command} |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    k = float(argv[2]) if len(argv) > 2 else K_DEFAULT
    print(markdown(Path(argv[0]), argv[1], k))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
