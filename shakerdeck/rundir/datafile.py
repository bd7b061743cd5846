"""A run folder's ``initial.data``: the LAMMPS data file ``generate`` writes (``atom_style sphere``; cm, g/cm³),
read back for the reference engine and the movie."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.errors import UserError


def read_data(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a LAMMPS data file, ``atom_style sphere`` (``id type diameter density x y z [ix iy iz]``).

    Returns ids, types, radius, density, x (n, 3), v and omega (n, 3, from ``Velocities`` if present) and box
    (3 (lo, hi) pairs), sorted by id.
    """
    p = Path(path)
    if not p.is_file():
        raise UserError(f"data file {p} not found: regenerate the run directory with `shakerdeck generate`")
    lines = p.read_text().splitlines()
    natoms = None
    box = [(-0.5, 0.5)] * 3
    sections: dict[str, list[str]] = {}
    i = 1
    while i < len(lines):
        s = lines[i].split("#")[0].strip()
        words = s.split()
        if len(words) >= 2 and words[-1] == "atoms" and natoms is None:
            natoms = int(words[0])
        elif len(words) == 4 and words[2] in ("xlo", "ylo", "zlo"):
            box[("xlo", "ylo", "zlo").index(words[2])] = (float(words[0]), float(words[1]))
        elif s in ("Atoms", "Velocities"):
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            body = []
            while j < len(lines) and lines[j].strip():
                body.append(lines[j])
                j += 1
            sections[s] = body
            i = j
            continue
        i += 1
    if natoms is None or "Atoms" not in sections or len(sections["Atoms"]) != natoms:
        raise UserError(
            f"{p} is not a complete LAMMPS data file with an `Atoms # sphere` section of the "
            "declared atom count: regenerate it with `shakerdeck generate`"
        )
    a = np.array([[float(w) for w in ln.split("#")[0].split()[:7]] for ln in sections["Atoms"]])
    order = np.argsort(a[:, 0])
    a = a[order]
    out: dict[str, Any] = {
        "ids": a[:, 0].astype(np.int64),
        "types": a[:, 1].astype(np.int64),
        "radius": 0.5 * a[:, 2],
        "density": a[:, 3],
        "x": a[:, 4:7].copy(),
        "box": box,
    }
    v = np.zeros((natoms, 3))
    w = np.zeros((natoms, 3))
    if "Velocities" in sections:
        vel = np.array([[float(x) for x in ln.split()[:7]] for ln in sections["Velocities"]])
        pos = np.searchsorted(out["ids"], vel[:, 0].astype(np.int64))
        v[pos] = vel[:, 1:4]
        w[pos] = vel[:, 4:7]
    out["v"], out["omega"] = v, w
    return out
