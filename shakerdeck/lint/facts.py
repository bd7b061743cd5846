"""What a deck says, gathered once in one pass over its commands: the facts every lint rule reads.

Each command is kept as a :class:`Stmt` (variables substituted where known); state that changes along the deck
(groups, fixes in effect, particles, material) is recorded as the commands build it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import Command, Variables, read_commands, resolved_words, to_float
from shakerdeck.lint.groups import Group, Groups, type_list
from shakerdeck.lint.material import PLUGIN_STYLE, Material, Particles, read_data_particles

PLUGIN_FILE = "gran_hertz_viscoelasticplugin.so"
# LAMMPS's default neighbour skin per `units` style (in that style's length unit)
DEFAULT_SKIN = {"lj": 0.3, "real": 2.0, "metal": 2.0, "si": 0.001, "cgs": 0.1, "electron": 2.0, "micro": 0.1,
                "nano": 0.1}
# (time, length) unit names per `units` style, for messages
UNIT_NAMES = {"lj": ("tau", "sigma"), "real": ("fs", "Å"), "metal": ("ps", "Å"), "si": ("s", "m"),
              "cgs": ("s", "cm"), "electron": ("fs", "bohr"), "micro": ("µs", "µm"), "nano": ("ns", "nm")}


def keyword(words: tuple[str, ...], key: str) -> str | None:
    """Value following keyword ``key`` (last occurrence), ``None`` if absent."""
    val = None
    for k, w in enumerate(words[:-1]):
        if w == key:
            val = words[k + 1]
    return val


def is_integrator(style: str) -> bool:
    """Whether fix style ``style`` time-integrates its atoms (nve/nvt/npt/nph families, rigid bodies, brownian)."""
    base = style.split("/")[0]
    return base in ("nve", "nvt", "npt", "nph", "nvk", "brownian") or style.startswith("rigid")


def is_granular_pair(words: tuple[str, ...]) -> bool:
    """Whether a ``pair_style`` line uses a granular style (they need ghost velocities)."""
    return any(w in ("granular", "gran", PLUGIN_STYLE) or w.startswith("gran/") for w in words[1:])


@dataclass(frozen=True)
class Stmt:
    """One command of the deck: its position in the deck (0-based), the command, its words."""

    pos: int
    cmd: Command
    words: tuple[str, ...]

    @property
    def name(self) -> str:
        """The command word."""
        return self.words[0]


@dataclass(frozen=True)
class FixFact:
    """A ``fix ID GROUP STYLE ...`` and the fixes of other IDs in effect when it was defined."""

    stmt: Stmt
    fid: str
    group_name: str
    style: str
    group: Group
    active_before: tuple[FixFact, ...]


@dataclass(frozen=True)
class NeighCheck:
    """The neighbour-list rebuild settings of the last ``neigh_modify`` (``check yes|no``, ``every``, ``delay``)."""

    check: bool
    every: int
    delay: int
    stmt: Stmt


@dataclass
class DeckFacts:
    """Everything the rules need to know about one deck."""

    deck: Path
    engine: str
    manifest: dict[str, Any]
    plugin_on_path: bool
    stmts: list[Stmt] = field(default_factory=list)
    units: str = "lj"
    dimension: int = 3
    dimension_stmt: Stmt | None = None
    newton_off: bool = False
    groups: Groups = field(default_factory=Groups)
    particles: Particles = field(default_factory=Particles)
    material: Material = field(default_factory=Material)
    fixes: list[FixFact] = field(default_factory=list)
    timestep: tuple[float, Stmt] | None = None
    skin: tuple[float, Stmt] | None = None
    neigh_check: NeighCheck | None = None
    drive_speed: float = 0.0          # largest velocity amplitude 2π A/T of a `fix move wiggle`
    variables: Variables = field(default_factory=Variables)
    active_fixes: dict[str, FixFact] = field(default_factory=dict)
    current_pair_style: str = ""

    def named(self, *names: str) -> list[Stmt]:
        """The commands called one of ``names``, in deck order."""
        return [s for s in self.stmts if s.name in names]

    def path(self, word: str) -> Path:
        """A file named in the deck (relative paths: from the deck's folder, LAMMPS's working directory)."""
        p = Path(word)
        return p if p.is_absolute() else self.deck.parent / p

    @property
    def liggghts(self) -> bool:
        """Whether the deck is LIGGGHTS input."""
        return self.engine == "liggghts"

    @property
    def unit_names(self) -> tuple[str, str]:
        """(time, length) unit names of the deck's ``units``."""
        return UNIT_NAMES.get(self.units, ("time units", "length units"))

    def needs_ghost_velocities(self) -> Stmt | None:
        """The first granular ``pair_style`` or ``fix move`` (both need ghost-atom velocities), else ``None``."""
        for s in self.stmts:
            if (s.name == "pair_style" and is_granular_pair(s.words)) or (
                    s.name == "fix" and len(s.words) > 3 and s.words[3] == "move"):
                return s
        return None

    def ghost_velocities_on(self) -> bool:
        """Whether some ``comm_modify`` or ``communicate`` line says ``vel yes``."""
        return any(keyword(s.words, "vel") == "yes" for s in self.named("comm_modify", "communicate"))


# ------------------------------------------------------------------------------------------------------------
# one handler per command that changes the facts


def _variable(f: DeckFacts, s: Stmt) -> None:
    f.variables.define(s.words)


def _units(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        f.units = s.words[1]


def _dimension(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        f.dimension = int(to_float(s.words[1]) or 3)
        f.dimension_stmt = s


def _newton(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        f.newton_off = s.words[1] == "off"


def _read_data(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        read_data_particles(f.path(s.words[1]), f.particles)
        f.groups.ntypes = f.particles.ntypes or f.groups.ntypes


def _create_box(f: DeckFacts, s: Stmt) -> None:
    n = to_float(s.words[1], f.variables) if len(s.words) > 1 else None
    if n is not None and n >= 1:
        f.particles.ntypes = f.groups.ntypes = int(n)


def _set(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) < 5:
        return
    target, ident = s.words[1], s.words[2]
    types: frozenset[int] | None = None
    if target == "type":
        types = type_list((ident,), f.particles.ntypes)
    elif target == "group":
        group = f.groups.get(ident)
        types = f.groups.types_of(group) if group is not None else None
    kv = s.words[3:]
    for k, key in enumerate(kv[:-1]):
        f.particles.apply_set(key, to_float(kv[k + 1], f.variables), types)


def _group(f: DeckFacts, s: Stmt) -> None:
    f.groups.define(s.words)


def _pair_style(f: DeckFacts, s: Stmt) -> None:
    f.current_pair_style = s.words[1] if len(s.words) > 1 else ""
    f.material.pair_style(s.words, f.variables)


def _pair_coeff(f: DeckFacts, s: Stmt) -> None:
    f.material.pair_coeff(s.words, f.current_pair_style, f.particles.ntypes, f.variables)


def _neighbor(f: DeckFacts, s: Stmt) -> None:
    val = to_float(s.words[1], f.variables) if len(s.words) > 1 else None
    if val is not None:
        f.skin = (val, s)


def _neigh_modify(f: DeckFacts, s: Stmt) -> None:
    check = keyword(s.words, "check")
    every = to_float(keyword(s.words, "every") or "1") or 1
    delay = to_float(keyword(s.words, "delay") or "0") or 0
    prev = f.neigh_check
    f.neigh_check = NeighCheck(check != "no" if check else (prev.check if prev else True), int(every), int(delay), s)


def _timestep(f: DeckFacts, s: Stmt) -> None:
    val = to_float(s.words[1], f.variables) if len(s.words) > 1 else None
    if val is not None:
        f.timestep = (val, s)


def _fix(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) < 4:
        return
    fid, gname, style = s.words[1], s.words[2], s.words[3]
    f.active_fixes.pop(fid, None)    # a fix of the same ID replaces the old one
    group = f.groups.get(gname) or f.groups.unknown()
    fix = FixFact(s, fid, gname, style, group, tuple(f.active_fixes.values()))
    f.active_fixes[fid] = fix
    f.fixes.append(fix)
    if style == "move" and len(s.words) > 8 and s.words[4] == "wiggle":
        amps = [to_float(w, f.variables) for w in s.words[5:8]]
        period = to_float(s.words[8], f.variables)
        amp = max((abs(a) for a in amps if a is not None), default=0.0)
        if period and period > 0:
            f.drive_speed = max(f.drive_speed, 2.0 * math.pi * amp / period)
    if f.liggghts and style.startswith("property/global"):
        f.material.liggghts_property(s.words, f.variables)


def _unfix(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        f.active_fixes.pop(s.words[1], None)


GATHER: dict[str, Callable[[DeckFacts, Stmt], None]] = {
    "variable": _variable, "units": _units, "dimension": _dimension, "newton": _newton, "read_data": _read_data,
    "create_box": _create_box, "set": _set, "group": _group, "pair_style": _pair_style, "pair_coeff": _pair_coeff,
    "neighbor": _neighbor, "neigh_modify": _neigh_modify, "timestep": _timestep, "fix": _fix, "unfix": _unfix,
}


# ------------------------------------------------------------------------------------------------------------


def guess_engine(deck: Path, cmds: list[Command], manifest: Mapping[str, Any]) -> str:
    """``lammps`` or ``liggghts``: from the manifest, the file name, then LIGGGHTS-only commands."""
    if manifest.get("engine") in ("lammps", "liggghts"):
        return str(manifest["engine"])
    if "liggghts" in deck.name.lower():
        return "liggghts"
    for c in cmds:
        if c.name == "communicate" or (c.name == "atom_style" and "granular" in c.words[1:2]):
            return "liggghts"
        if c.name == "pair_style" and c.words[1:3] == ("gran", "model"):
            return "liggghts"
    return "lammps"


def plugin_on_path(env: Mapping[str, str]) -> bool:
    """Whether ``LAMMPS_PLUGIN_PATH`` in ``env`` names a folder holding the built plugin."""
    return any(folder and (Path(folder) / PLUGIN_FILE).is_file()
               for folder in env.get("LAMMPS_PLUGIN_PATH", "").split(":"))


def gather(deck: Path, *, engine: str | None = None, manifest: Mapping[str, Any] | None = None,
           env: Mapping[str, str] | None = None, cmds: list[Command] | None = None) -> DeckFacts:
    """The facts of ``deck`` (``cmds``: its commands if already read; ``env`` defaults to ``os.environ``)."""
    cmds = read_commands(deck) if cmds is None else cmds
    manifest = dict(manifest or {})
    facts = DeckFacts(deck, engine or guess_engine(deck, cmds, manifest), manifest,
                      plugin_on_path(os.environ if env is None else env))
    facts.groups.region_bits = sum(1 for c in cmds if c.name == "group" and c.words[2:3] == ("region",))
    for cmd in cmds:
        if not cmd.words:
            continue
        stmt = Stmt(len(facts.stmts), cmd, resolved_words(cmd, facts.variables) or cmd.words)
        facts.stmts.append(stmt)
        handler = GATHER.get(stmt.name)
        if handler is not None:
            handler(facts, stmt)
    return facts
