"""The tables of docs/3D.md from the slab map folders: per point (amplitude, plates) the seeds' mean wall-band
u_y (cm/s) and its SE as the map computed them (``map.csv``: ``seeds_mean``, ``seeds_se``), the same band per depth
layer (``analysis/depth.json``) and the plates' drag with the registered rule (``docs/REGISTERED.md``, amendment
08:31 UTC): the seeds' mean of (plate layers − middle layer), SE from the seeds' spread with ≥ 2 seeds, else the
blocked SE; the plates *drag* where that mean is of the sense opposite to the middle layer's flow and ≥ 2 SE.

    python docs/3d/tables.py MAP_FOLDER OUT_FOLDER     # writes OUT_FOLDER/layers.csv and layers.md
"""

from __future__ import annotations

import csv
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

X, Y = "amplitude", "walls.front"


def _mean_se(values: list[float], sems: list[float]) -> tuple[float, float, str]:
    """Mean of ``values`` and its SE: the seeds' spread with ≥ 2 seeds, else the one run's blocked SE."""
    m = sum(values) / len(values)
    if len(values) >= 2:
        var = sum((v - m) ** 2 for v in values) / (len(values) - 1)
        return m, math.sqrt(var / len(values)), "seeds"
    return m, sems[0], "blocked"


def layer_rows(root: Path) -> list[dict]:
    """One row per (amplitude, plates): seeds, headline, the layers' means and the drag with its verdict."""
    with open(root / "map.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["state"] == "done"]
    groups: dict[tuple[float, str], list[dict]] = defaultdict(list)
    for r in rows:
        groups[(float(r[X]), r[Y])].append(r)
    out = []
    for (a, plates), runs in sorted(groups.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        depth = [json.loads((root / r["rundir"] / "analysis" / "depth.json").read_text()) for r in runs]
        names = depth[0]["names"]
        layer = {n: sum(d["layers"][n]["both"]["mean"] for d in depth) / len(depth) for n in names}
        drag, drag_se, source = _mean_se([d["plate_drag"]["difference"] for d in depth],
                                         [d["plate_drag"]["sem"] for d in depth])
        middle = sum(d["plate_drag"]["middle"]["mean"] for d in depth) / len(depth)
        drags = drag * middle < 0 and abs(drag) >= 2 * drag_se
        last = runs[-1]  # map.csv repeats the point's seeds' mean on every seed's row
        out.append({"amplitude": a, "plates": plates, "n_seeds": len(runs),
                    "seeds": " ".join(sorted({r["seed"] for r in runs})),
                    "uy_mean": float(last["seeds_mean"]), "uy_se": float(last["seeds_se"]),
                    "se_source": last["seeds_se_source"], "decided": last["decided"],
                    "classes": " ".join(r["wall_class_both"] for r in runs),
                    **{f"layer_{n}": layer[n] for n in names},
                    "drag": drag, "drag_se": drag_se, "drag_se_source": source, "plates_drag": drags})
    return out


def _md_row(r: dict, layers: list[str]) -> str:
    cells = [f"{r['amplitude']:g}", r["plates"], r["seeds"],
             f"{r['uy_mean']:+.2f} ± {r['uy_se']:.2f} ({r['se_source']})", r["decided"], r["classes"],
             " / ".join(f"{r[k]:+.2f}" for k in layers), f"{r['drag']:+.2f} ± {r['drag_se']:.2f}",
             "yes" if r["plates_drag"] else "no"]
    return "| " + " | ".join(cells) + " |"


def write(rows: list[dict], out: Path) -> None:
    """``layers.csv`` and ``layers.md`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with open(out / "layers.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    layers = [k for k in keys if k.startswith("layer_")]
    head = ["A (cm)", "plates", "seeds", "u_y (cm/s)", "decided", "classes",
            " / ".join(k.removeprefix("layer_") for k in layers), "plates − middle", "drag?"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += [_md_row(r, layers) for r in rows]
    (out / "layers.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    rows = layer_rows(Path(sys.argv[1]))
    write(rows, Path(sys.argv[2]))
    print((Path(sys.argv[2]) / "layers.md").read_text())
