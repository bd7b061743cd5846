"""Grains a deck creates or inserts, and how fast they hit: LAMMPS ``create_atoms`` and ``fix pour``, LIGGGHTS
``fix particletemplate/sphere``, ``fix particledistribution/discrete`` and ``fix insert/*``; speeds from
``fix move``, ``velocity``, insertion velocities and free fall under ``fix gravity`` (deck units).

The option defaults are those of the LAMMPS ``fix pour`` page (``diam one 1.0``, ``dens 1.0 1.0``, ``vel 0``) and
of the ``atom_style sphere`` page (``create_atoms`` makes spheres of diameter 1 and density 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.deck.parse import Variables
from shakerdeck.deckcheck.material import Particles, number


@dataclass(frozen=True)
class Speed:
    """A speed (deck units) and where it comes from, for messages."""

    value: float
    source: str


@dataclass(frozen=True)
class Template:
    """A LIGGGHTS ``particletemplate/sphere``: atom type, smallest and largest radius, density."""

    atom_type: int
    rmin: float | None
    rmax: float | None
    density: float | None


def _after(words: tuple[str, ...], key: str, n: int, variables: Variables) -> list[float | None] | None:
    """The ``n`` numbers following keyword ``key`` (last occurrence), ``None`` if the keyword is absent."""
    idx = [k for k, w in enumerate(words) if w == key]
    if not idx:
        return None
    k = idx[-1]
    return [number(w, variables) for w in words[k + 1 : k + 1 + n]] + [None] * max(0, k + 1 + n - len(words))


def pour(words: tuple[str, ...], parts: Particles, variables: Variables, dimension: int) -> Speed | None:
    """``fix ID group pour N type seed ...``: its atom type with diameters and densities; its insertion speed."""
    if len(words) < 7:
        return None
    ptype = number(words[5], variables)
    if ptype is None or ptype < 1 or "mol" in words[7:]:
        return None
    t = int(ptype)
    rest = words[7:]
    dlo = dhi = 1.0
    if "diam" in rest:
        k = rest.index("diam")
        kind = rest[k + 1] if k + 1 < len(rest) else ""
        vals = [number(w, variables) for w in rest[k + 2 : k + 4]]
        if kind == "one" and vals and vals[0] is not None:
            dlo = dhi = vals[0]
        elif kind == "range" and len(vals) == 2 and None not in vals:
            dlo, dhi = float(vals[0] or 0.0), float(vals[1] or 0.0)
        elif number(kind, variables) is not None and vals and vals[0] is not None:
            dlo, dhi = float(number(kind, variables) or 0.0), float(vals[0])  # old syntax: diam lo hi
        elif kind == "poly":
            n = int(number(rest[k + 2], variables) or 0) if k + 2 < len(rest) else 0
            ds = [number(w, variables) for w in rest[k + 3 : k + 3 + 2 * n : 2]]
            known = [d for d in ds if d is not None]
            if not known:
                return None
            dlo, dhi = min(known), max(known)
        else:
            return None
    dens = _after(rest, "dens", 2, variables) or [1.0, 1.0]
    rho = dens[0] if dens[0] is not None else None
    parts.add(t, dlo / 2.0, rho, math.inf)
    parts.add(t, dhi / 2.0, rho, 0)
    n = 3 if dimension == 3 else 2
    vel = _after(rest, "vel", 5 if dimension == 3 else 3, variables)
    if vel is None or None in vel:
        return None
    vx = max(abs(vel[0] or 0.0), abs(vel[1] or 0.0))
    vy = max(abs(vel[2] or 0.0), abs(vel[3] or 0.0)) if n == 3 else 0.0
    vz = abs(vel[-1] or 0.0)
    speed = math.hypot(vx, vy, vz)
    return Speed(speed, f"`fix {words[1]} pour` vel") if speed > 0 else None


def create_atoms(words: tuple[str, ...], parts: Particles, variables: Variables, spheres: bool) -> None:
    """``create_atoms TYPE STYLE ...``: atoms of that type exist (one for ``single``); spheres of diameter 1 and
    density 1 unless the type's size is known already (``set`` changes them later)."""
    if len(words) < 3 or "mol" in words[3:]:
        return
    t = number(words[1], variables)
    if t is None or t < 1:
        return
    n = 1 if words[2] == "single" else math.inf
    if spheres and int(t) not in parts.rmin:
        parts.add(int(t), 0.5, parts.density.get(int(t), 1.0), n)
    else:
        parts.exist(int(t), n)


def particle_template(words: tuple[str, ...], variables: Variables) -> Template | None:
    """``fix ID group particletemplate/sphere SEED atom_type T density constant RHO radius constant R`` (the only
    distributions LIGGGHTS-PUBLIC 3.8 accepts, src/fix_template_sphere.cpp; others leave the size unknown)."""
    at = _after(words, "atom_type", 1, variables)
    if at is None or at[0] is None:
        return None
    values = {}
    for key in ("density", "radius"):
        k = words.index(key) if key in words else -1
        ok = k >= 0 and words[k + 1 : k + 2] == ("constant",) and k + 2 < len(words)
        values[key] = number(words[k + 2], variables) if ok else None
    r = values["radius"]
    return Template(int(at[0]), r, r, values["density"])


def template_refusal(words: tuple[str, ...]) -> str | None:
    """What LIGGGHTS-PUBLIC refuses in a ``particletemplate/sphere``: a ``radius``/``density`` other than
    ``constant``."""
    for key in ("radius", "density"):
        if key in words:
            k = words.index(key)
            kind = words[k + 1] if k + 1 < len(words) else ""
            if kind != "constant":
                return f"{key} {kind}"
    return None


def distribution_templates(words: tuple[str, ...]) -> list[str]:
    """Template IDs of ``fix ID group particledistribution/discrete SEED N t1 p1 t2 p2 ...``."""
    return list(words[6::2]) if len(words) > 6 else []


def insertion_speed(words: tuple[str, ...], variables: Variables) -> Speed | None:
    """``vel constant vx vy vz`` of a LIGGGHTS ``fix insert/*``."""
    if "vel" not in words:
        return None
    k = words.index("vel")
    if words[k + 1 : k + 2] != ("constant",):
        return None
    vals = [number(w, variables) for w in words[k + 2 : k + 5]]
    if len(vals) < 3 or None in vals:
        return None
    speed = math.hypot(*(float(v or 0.0) for v in vals))
    return Speed(speed, f"`fix {words[1]} {words[3]}` vel") if speed > 0 else None


def move_speed(words: tuple[str, ...], variables: Variables) -> Speed | None:
    """Largest speed of a ``fix ID group move wiggle|linear ...`` (wiggle: 2π A/T)."""
    style = words[4] if len(words) > 4 else ""
    if style == "wiggle" and len(words) > 8:
        amps = [number(w, variables) for w in words[5:8]]
        period = number(words[8], variables)
        amp = math.hypot(*(a or 0.0 for a in amps))
        if period and period > 0 and amp > 0:
            return Speed(2.0 * math.pi * amp / period, f"`fix {words[1]} move wiggle`")
    elif style == "linear" and len(words) > 7:
        vs = [number(w, variables) for w in words[5:8]]
        v = math.hypot(*(x or 0.0 for x in vs))
        if v > 0:
            return Speed(v, f"`fix {words[1]} move linear`")
    return None


def velocity_speed(words: tuple[str, ...], variables: Variables) -> Speed | None:
    """``velocity GROUP set vx vy vz``: the speed it gives."""
    if len(words) < 6 or words[2] != "set":
        return None
    vs = [number(w, variables) for w in words[3:6]]
    v = math.hypot(*(x or 0.0 for x in vs))
    return Speed(v, f"`velocity {words[1]} set`") if v > 0 else None


@dataclass
class Box:
    """The simulation box's extent (deck length units) where the deck tells it."""

    lo: list[float | None] = field(default_factory=lambda: [None, None, None])
    hi: list[float | None] = field(default_factory=lambda: [None, None, None])

    def height(self, axis: int) -> float | None:
        """Extent along ``axis`` (0, 1, 2), ``None`` if unknown."""
        lo, hi = self.lo[axis], self.hi[axis]
        return hi - lo if lo is not None and hi is not None and hi > lo else None


def block_extent(words: tuple[str, ...], variables: Variables) -> Box | None:
    """Extent of ``region ID block xlo xhi ylo yhi zlo zhi ...`` (``None`` for other styles)."""
    if len(words) < 9 or words[2] != "block":
        return None
    vals = [number(w, variables) for w in words[3:9]]
    return Box([vals[0], vals[2], vals[4]], [vals[1], vals[3], vals[5]])


def read_data_box(path: Path, max_lines: int = 60) -> Box | None:
    """The box of a LAMMPS data file's header (``xlo xhi`` ... lines), ``None`` if unreadable."""
    try:
        with path.open(errors="replace") as fh:
            head = [next(fh, "") for _ in range(max_lines)]
    except OSError:
        return None
    box = Box()
    for line in head:
        w = line.split("#", 1)[0].split()
        for axis, (lo, hi) in enumerate((("xlo", "xhi"), ("ylo", "yhi"), ("zlo", "zhi"))):
            if w[2:4] == [lo, hi]:
                box.lo[axis], box.hi[axis] = number(w[0]), number(w[1])
    return box if any(v is not None for v in box.lo) else None
