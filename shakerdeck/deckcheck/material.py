"""What a deck says about its grains and their contacts: radii, densities and atom counts per atom type (data
file, ``create_atoms``/``set``, ``fix pour``, LIGGGHTS particle templates), and the contact stiffness per type pair
(``pair_style``/``pair_coeff``, LIGGGHTS ``fix property/global``).

Lengths in the deck's length unit (cm in cgs), densities in its mass per volume (per area for ``density/disc``).
Physically meaningless values (radius or density ≤ 0, Y ≤ 0, |ν| ≥ 1) are kept out, so no contact time is
computed from them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.deck.parse import Variables, to_float
from shakerdeck.deckcheck.groups import type_list
from shakerdeck.model.contact import hertz_stiffness, reduced_modulus
from shakerdeck.model.particles import particle_mass

PLUGIN_STYLE = "gran/hertz/viscoelastic"
PairKey = tuple[int, int] | None  # None: every pair


def number(word: str, variables: Variables | None = None) -> float | None:
    """``word`` as a finite float (``v_name`` resolved through ``variables``), else ``None`` (also for inf, nan)."""
    value = to_float(word, variables)
    return value if value is not None and math.isfinite(value) else None


def valid_reduced_modulus(youngs: float | None, poisson: float | None) -> float | None:
    """Y* = Y/(1-ν²) (dyn/cm²) where it is a finite positive number (Y > 0, |ν| < 1), else ``None``."""
    if youngs is None or poisson is None or not (youngs > 0 and abs(poisson) < 1):
        return None
    return float(reduced_modulus(youngs, poisson))


def y_reduced_from_kn(kn: float) -> float:
    """Y* = Y/(1-ν²) of a LAMMPS/LIGGGHTS Hertz ``kn``: their elastic force kn ξ √(R_eff ξ) is the Hertz
    stiffness of :func:`shakerdeck.model.contact.hertz_stiffness` times ξ^{3/2}, so kn = k/√R_eff."""
    return kn / float(hertz_stiffness(1.0, 1.0))


@dataclass
class Particles:
    """Smallest and largest radius, the density and how many atoms (``math.inf``: inserted, created on a lattice
    or at random) of each atom type."""

    rmin: dict[int, float] = field(default_factory=dict)
    rmax: dict[int, float] = field(default_factory=dict)
    density: dict[int, float] = field(default_factory=dict)
    count: dict[int, float] = field(default_factory=dict)
    disc: bool = False
    ntypes: int | None = None

    def add(self, t: int, radius: float, density: float | None, n: float = 1) -> None:
        """``n`` atoms of type ``t`` with radius ``radius`` (ignored unless > 0) and density ``density``."""
        if t < 1:
            return
        self.count[t] = self.count.get(t, 0) + n
        if radius > 0 and math.isfinite(radius):
            self.rmin[t] = min(self.rmin.get(t, math.inf), radius)
            self.rmax[t] = max(self.rmax.get(t, 0.0), radius)
        if density is not None and density > 0:
            self.density[t] = density

    def exist(self, t: int, n: float = math.inf) -> None:
        """``n`` more atoms of type ``t`` whose size the command does not tell."""
        if t >= 1:
            self.count[t] = self.count.get(t, 0) + n

    def forget_radius(self, t: int) -> None:
        """Type ``t``'s radii are no longer known (set from a per-atom variable)."""
        self.rmin.pop(t, None)
        self.rmax.pop(t, None)

    def mass(self, t: int, r: float) -> float | None:
        """Mass of a type-``t`` grain of radius ``r`` (``None`` without a density)."""
        rho = self.density.get(t)
        if rho is None:
            return None
        return float(particle_mass(r, rho, "disc" if self.disc else "sphere"))

    def apply_set(self, key: str, value: float | None, types: Iterable[int] | None) -> None:
        """A ``set ... KEY VALUE`` on the atoms of ``types`` (``None``: atoms not known by type)."""
        if key == "density/disc":
            self.disc = True
        if types is None:
            return
        for t in types:
            if key in ("density", "density/disc"):
                if value is not None and value > 0:
                    self.density[t] = value
                else:
                    self.density.pop(t, None)
            elif key == "diameter":
                if value is not None and value > 0:
                    self.rmin[t] = self.rmax[t] = value / 2.0
                else:
                    self.forget_radius(t)


def read_data_particles(path: Path, parts: Particles, max_bytes: int = 200_000_000) -> bool:
    """Fill ``parts`` from a LAMMPS data file (``Atoms # sphere``/``granular``: id type diameter density x y z)."""
    try:
        if path.stat().st_size > max_bytes:
            return False
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return False
    section = None
    style = None
    for raw in lines[1:]:
        line = raw.split("#", 1)[0].strip()
        head = raw.strip()
        m = re.match(r"(\d+)\s+atom\s+types", line)
        if m and section is None:
            parts.ntypes = int(m.group(1)) if int(m.group(1)) <= 1000 else None
            continue
        if head and head.split()[0][0].isalpha():
            section = head.split()[0]
            style = head.split("#", 1)[1].strip() if "#" in head else None
            continue
        if section != "Atoms" or not line:
            continue
        w = line.split()
        if style not in (None, "sphere", "granular") or len(w) < 7:
            continue
        try:
            t, d, rho = int(w[1]), float(w[2]), float(w[3])
        except ValueError:
            continue
        if not (math.isfinite(d) and math.isfinite(rho)):
            continue
        parts.add(t, d / 2.0, rho)
    return bool(parts.rmax)


def pair_targets(words: tuple[str, ...], ntypes: int | None) -> list[tuple[int, int]] | None:
    """Type pairs of ``pair_coeff I J ...`` (``*`` and ranges); ``None`` means all pairs."""
    if len(words) < 3:
        return []
    if words[1] in ("*", "*:*") and words[2] in ("*", "*:*"):
        return None
    a = type_list((words[1],), ntypes)
    b = type_list((words[2],), ntypes)
    if a is None or b is None:
        return None
    return [(i, j) for i in a for j in b]


@dataclass
class Material:
    """Contact stiffness: Y* = Y/(1-ν²) per type pair for Hertz laws, or kn (force/length) for Hooke laws."""

    hertz: dict[PairKey, float] = field(default_factory=dict)
    hooke: dict[PairKey, float] = field(default_factory=dict)
    young: list[float] = field(default_factory=list)  # LIGGGHTS per-type properties
    poisson: list[float] = field(default_factory=list)
    kn_matrix: list[float] = field(default_factory=list)  # LIGGGHTS hertz/stiffness kn peratomtypepair

    @staticmethod
    def pair_value(table: dict[PairKey, float], i: int, j: int) -> float | None:
        """The entry for pair (i, j), either order, else the all-pairs entry."""
        for key in ((i, j), (j, i)):
            if key in table:
                return table[key]
        return table.get(None)

    def pair_style(self, words: tuple[str, ...], variables: Variables) -> None:
        """Global stiffness given on the ``pair_style`` line (``gran/hertz/history``, ``gran/hooke*``, also as a
        sub-style of ``hybrid``)."""
        if words[1:2] in (("hybrid",), ("hybrid/overlay",), ("hybrid/scaled",)):
            sub = next((k for k, w in enumerate(words) if w.startswith("gran/")), None)
            if sub is None:
                return
            words = ("pair_style", *words[sub:])
        style = words[1] if len(words) > 1 else ""
        kn = number(words[2], variables) if len(words) > 2 else None
        if kn is None or kn <= 0:
            return
        if style.startswith("gran/hertz/history"):
            self.hertz[None] = y_reduced_from_kn(kn)
        elif style.startswith("gran/hooke"):
            self.hooke[None] = kn

    def pair_coeff(self, words: tuple[str, ...], style: str, ntypes: int | None, variables: Variables) -> None:
        """Per-pair stiffness of a ``pair_coeff`` line under pair style ``style``."""
        targets = pair_targets(words, ntypes)
        keys: list[PairKey] = [None] if targets is None else list(targets)
        rest = words[3:]
        if style == PLUGIN_STYLE and len(rest) >= 2:
            y, nu = number(rest[0], variables), number(rest[1], variables)
            if (y_reduced := valid_reduced_modulus(y, nu)) is not None:
                self._put(self.hertz, keys, y_reduced)
        elif style == "granular" and rest:
            model, vals = rest[0], [number(w, variables) for w in rest[1:4]]
            if (
                model in ("hertz/material", "dmt", "jkr")
                and len(vals) == 3
                and (y_reduced := valid_reduced_modulus(vals[0], vals[2])) is not None
            ):
                self._put(self.hertz, keys, y_reduced)
            elif model == "hertz" and vals and vals[0] is not None and vals[0] > 0:
                self._put(self.hertz, keys, y_reduced_from_kn(vals[0]))
            elif model == "hooke" and vals and vals[0] is not None and vals[0] > 0:
                self._put(self.hooke, keys, vals[0])

    @staticmethod
    def _put(table: dict[PairKey, float], keys: list[PairKey], value: float) -> None:
        for k in keys:
            table[k] = value

    def liggghts_property(self, words: tuple[str, ...], variables: Variables) -> None:
        """``fix ID all property/global youngsModulus|poissonsRatio|kn KIND values...``."""
        if len(words) < 6:
            return
        prop, kind = words[4], words[5]
        nums = [number(w, variables) for w in words[6:]]
        if kind == "peratomtypepair" and nums:
            nums = nums[1:]
        vals = [v for v in nums if v is not None]
        if prop == "youngsModulus":
            self.young = vals
        elif prop == "poissonsRatio":
            self.poisson = vals
        elif prop == "kn":
            self.kn_matrix = vals

    def y_reduced(self, i: int, j: int, ntypes: int | None) -> float | None:
        """Y* of the contact between types i and j: 2 E* with 1/E* = 1/(2 Y*_i) + 1/(2 Y*_j) for LIGGGHTS's
        per-type moduli, else the pair's Hertz entry."""
        v = self.pair_value(self.hertz, i, j)
        if v is not None:
            return v
        n = ntypes or len(self.young)
        if min(i, j) < 1:
            return None
        if self.young and self.poisson and n and len(self.young) >= max(i, j):
            nu_i = self.poisson[i - 1] if len(self.poisson) >= i else 0.0
            nu_j = self.poisson[j - 1] if len(self.poisson) >= j else 0.0
            y_i, y_j = valid_reduced_modulus(self.young[i - 1], nu_i), valid_reduced_modulus(self.young[j - 1], nu_j)
            if y_i is None or y_j is None:
                return None
            y = 2.0 / (1.0 / y_i + 1.0 / y_j)
            return y if math.isfinite(y) else None
        if self.kn_matrix and n and len(self.kn_matrix) >= n * n:
            kn = self.kn_matrix[(i - 1) * n + (j - 1)]
            return y_reduced_from_kn(kn) if kn > 0 else None
        return None
