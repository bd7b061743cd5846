"""The registered verdicts of issue 28's study (docs/REGISTERED.md, amendment 08:31 UTC) from the committed map
tables: per (floor, plates, depth) row whether the wall flow's boundary survives, and where it does whether it
moved against 2D (|ln(A*_3D / A*_2D)| > 2 σ, σ the two crossings' ln-errors in quadrature: the 3D map's
``value_se_total``, else half its ``value_2se`` interval in ln A; the 2D map's ``value_se``).

    python docs/3d/verdicts.py          # prints the Markdown table of docs/3D.md
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
REGIMES = HERE.parent / "regimes"
ROWS = [  # (folder, floor, depth in mean diameters, the 2D map of that floor)
    ("slab-f10", "rough", 3, "f10-uniform"),
    ("slab-f10-smooth-floor", "smooth", 3, "smooth-uniform"),
    ("slab-f10-d12", "rough", 6, "f10-uniform"),
    ("slab-f10-d12-smooth-floor", "smooth", 6, "smooth-uniform"),
]


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return [r for r in csv.DictReader(fh) if r["kind"] == "wall_flow" and r["along"] == "x"]


def crossing_2d(name: str) -> tuple[float, float]:
    """A* (cm) and its ln-error of the 2D map ``name`` at γ_n = 1e4."""
    for r in _rows(REGIMES / name / "boundary.csv"):
        if abs(float(r["fixed_value"]) - 1e4) < 1 and r["decided"] == "true":
            return float(r["value"]), float(r["value_se"])
    raise SystemExit(f"{name}: no decided crossing at 1e4")


def _ln_error(r: dict) -> float:
    if r.get("value_se_total"):
        return float(r["value_se_total"])
    return 0.25 * math.log(float(r["value_2se_hi"]) / float(r["value_2se_lo"]))


def decided_signs(folder: Path, plates: str) -> set[str]:
    """The signs of the row's decided points (``map.csv``: the seeds' mean, ``decided``)."""
    with open(folder / "map.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["walls.front"] == plates and r["state"] == "done"]
    return {"+" if float(r["seeds_mean"]) > 0 else "-" for r in rows if r["decided"] == "true"}


def verdicts() -> list[dict]:
    out = []
    for name, floor, depth, ref in ROWS:
        folder = HERE / name
        if not (folder / "boundary.csv").is_file():
            continue
        a2, s2 = crossing_2d(ref)
        found = {r["fixed_value"]: r for r in _rows(folder / "boundary.csv")}
        with open(folder / "map.csv", newline="") as fh:
            plates_rows = {r["walls.front"] for r in csv.DictReader(fh)}
        for plates in sorted(plates_rows):
            r = found.get(plates)
            signs = decided_signs(folder, plates)
            rec = {"floor": floor, "depth": depth, "plates": plates, "A2d": a2}
            if r is not None and r["decided"] == "true" and r["direction"] == "-+":
                a3, s3 = float(r["value"]), _ln_error(r)
                z = abs(math.log(a3 / a2)) / math.hypot(s3, s2)
                rec |= {"verdict": "survives", "A3d": a3, "se": s3, "z": z, "moved": "moved" if z > 2 else "the same"}
            elif len(signs) <= 1:
                rec |= {"verdict": "absent", "signs": "".join(sorted(signs))}
            else:
                rec |= {"verdict": "undecided"}
            out.append(rec)
    return out


def table(rows: list[dict]) -> str:
    lines = ["| floor | depth | plates | boundary | A* (cm) | against 2D (A* = 2D's) |", "|---|---|---|---|---|---|"]
    for r in rows:
        if r["verdict"] == "survives":
            cross = f"{r['A3d']:.2f} (± {100 * r['se']:.0f} % in ln A)"
            move = f"{r['moved']}: {r['z']:.1f} σ from {r['A2d']:.2f}"
        else:
            cross = "–" if r["verdict"] != "absent" else f"– (decided points all {r.get('signs') or 'none'})"
            move = "–"
        lines.append(f"| {r['floor']} | {r['depth']} d̄ | {r['plates']} | {r['verdict']} | {cross} | {move} |")
    return "\n".join(lines)


def depth_table(rows: list[dict]) -> str:
    """Depth 6 d̄ against 3 d̄, same floor and plates, by the same 2 σ test on the two A*."""
    by = {(r["floor"], r["plates"], r["depth"]): r for r in rows}
    lines = ["| floor | plates | A*(3 d̄) | A*(6 d̄) | verdict |", "|---|---|---|---|---|"]
    for (floor, plates, depth), r3 in by.items():
        r6 = by.get((floor, plates, 6))
        if depth != 3 or r6 is None:
            continue
        if r3["verdict"] == r6["verdict"] == "survives":
            z = abs(math.log(r6["A3d"] / r3["A3d"])) / math.hypot(r3["se"], r6["se"])
            verdict = f"{'moved' if z > 2 else 'the same'} ({z:.1f} σ)"
            a3, a6 = f"{r3['A3d']:.2f}", f"{r6['A3d']:.2f}"
        else:
            verdict = "a bound: no decided crossing at one depth"
            a3 = f"{r3['A3d']:.2f}" if "A3d" in r3 else r3["verdict"]
            a6 = f"{r6['A3d']:.2f}" if "A3d" in r6 else r6["verdict"]
        lines.append(f"| {floor} | {plates} | {a3} | {a6} | {verdict} |")
    return "\n".join(lines)


if __name__ == "__main__":
    rows = verdicts()
    print(table(rows))
    print()
    print(depth_table(rows))
