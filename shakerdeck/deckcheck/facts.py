"""What a deck says, gathered once in one pass over its commands: the facts every lint rule reads.

Each command is kept as a :class:`Stmt` (variables substituted where known); state that changes along the deck
(groups, fixes in effect, particles, material, speeds) is recorded as the commands build it. ``include`` files
are read where the deck includes them (a missing one is recorded, and the rest of the deck is still read).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import Command, Variables, closing_paren, read_commands, resolved_words
from shakerdeck.deckcheck import insertion
from shakerdeck.deckcheck.groups import Group, Groups, type_list
from shakerdeck.deckcheck.insertion import Box, Speed, Template
from shakerdeck.deckcheck.material import PLUGIN_STYLE, Material, Particles, number, read_data_particles
from shakerdeck.errors import UserError

PLUGIN_FILE = "gran_hertz_viscoelasticplugin.so"
MAX_INCLUDE_DEPTH = 20
MAX_TYPES = 1000  # more atom types than this: treated as unknown (the group cells would not fit)
# LAMMPS's default neighbour skin per `units` style (in that style's length unit)
DEFAULT_SKIN = {
    "lj": 0.3,
    "real": 2.0,
    "metal": 2.0,
    "si": 0.001,
    "cgs": 0.1,
    "electron": 2.0,
    "micro": 0.1,
    "nano": 0.1,
}
# (time, length) unit names per `units` style, for messages
UNIT_NAMES = {
    "lj": ("tau", "sigma"),
    "real": ("fs", "Å"),
    "metal": ("ps", "Å"),
    "si": ("s", "m"),
    "cgs": ("s", "cm"),
    "electron": ("fs", "bohr"),
    "micro": ("µs", "µm"),
    "nano": ("ns", "nm"),
}
# atom styles whose atoms are finite-size spheres (radius, density)
SPHERE_STYLES = ("sphere", "granular", "bpm/sphere")


def keyword(words: tuple[str, ...], key: str) -> str | None:
    """Value following keyword ``key`` (last occurrence), ``None`` if absent."""
    val = None
    for k, w in enumerate(words[:-1]):
        if w == key:
            val = words[k + 1]
    return val


#: shakerdeck's plugin fix that integrates its group (as nve/sphere), applies gravity, keeps a 2D deck's grains
#: in the plane (as enforce2d) and, with ``wiggle GROUP dim A T``, moves another group (as fix move wiggle)
FUSED_STYLE = "shaker/integrate"


def is_integrator(style: str) -> bool:
    """Whether fix style ``style`` time-integrates its atoms (nve/nvt/npt/nph families, rigid bodies, brownian,
    the plugin's shaker/integrate)."""
    base = style.split("/")[0]
    return base in ("nve", "nvt", "npt", "nph", "nvk", "brownian") or style.startswith("rigid") or style == FUSED_STYLE


def enforces_2d(style: str) -> bool:
    """Whether fix style ``style`` keeps its atoms in the plane (``enforce2d``, the plugin's shaker/integrate)."""
    return style in ("enforce2d", FUSED_STYLE)


def fused_wiggle(words: tuple[str, ...]) -> tuple[str, str, str, str] | None:
    """``(GROUP, dim, A, T)`` of a ``fix ID group shaker/integrate ... wiggle GROUP dim A T``, else ``None``."""
    if words[3:4] != (FUSED_STYLE,):
        return None
    for k, w in enumerate(words[4:-4], start=4):
        if w == "wiggle":
            return words[k + 1], words[k + 2], words[k + 3], words[k + 4]
    return None


def is_granular_pair(words: tuple[str, ...]) -> bool:
    """Whether a ``pair_style`` line uses a granular style (they need ghost velocities)."""
    return any(w in ("granular", "gran", PLUGIN_STYLE) or w.startswith("gran/") for w in words[1:])


def is_granular_wall(words: tuple[str, ...]) -> bool:
    """Whether a ``fix`` line is a granular wall (``wall/gran``, ``wall/gran/region``)."""
    return len(words) > 3 and words[0] == "fix" and words[3].startswith("wall/gran")


def parse_time_names(text: str) -> list[str]:
    """Names of the variables LAMMPS substitutes when it reads ``text``: ``$x``, ``${name}`` and the ``v_name``
    inside ``$(...)``; nothing between quotes (LAMMPS leaves quoted text alone)."""
    names: list[str] = []
    quote: str | None = None
    i = 0
    while i < len(text):
        if text.startswith('"""', i):
            quote = None if quote == '"""' else (quote or '"""')
            i += 3
            continue
        ch = text[i]
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "$" and i + 1 < len(text):
            nxt = text[i + 1]
            if nxt == "{":
                j = text.find("}", i + 2)
                if j > 0:
                    names.append(text[i + 2 : j])
                    i = j
            elif nxt == "(":
                j = closing_paren(text, i + 1)
                names += re.findall(r"\bv_(\w+)", text[i + 2 : j])
                i = j
            elif not nxt.isspace():
                names.append(nxt)
                i += 1
        i += 1
    return names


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
    moved_name: str | None = None  # the group it moves (fix move: its own; shaker/integrate: its wiggle group)
    moved: Group | None = None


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
    drive_speed: float = 0.0  # largest velocity amplitude of a `fix move` (wiggle: 2π A/T)
    speeds: list[Speed] = field(default_factory=list)  # insertion and `velocity set` speeds
    gravity: float = 0.0  # largest `fix gravity` magnitude
    box: Box = field(default_factory=Box)
    regions: dict[str, tuple[str, ...]] = field(default_factory=dict)
    templates: dict[str, Template] = field(default_factory=dict)
    distributions: dict[str, list[str]] = field(default_factory=dict)
    atom_style: str = "atomic"
    soft_particles: bool = False
    hard_particles: bool = False
    variables: Variables = field(default_factory=Variables)
    active_fixes: dict[str, FixFact] = field(default_factory=dict)
    current_pair_style: str = ""
    commands: list[Command] = field(default_factory=list)  # every command read, includes inlined
    missing_includes: list[tuple[Stmt, Path, str]] = field(default_factory=list)  # stmt, path, why
    undefined: list[tuple[Stmt, str]] = field(default_factory=list)  # stmt, variable name
    # used after an include that could not be read (which may define it): stmt, variable name, the include
    unknown: list[tuple[Stmt, str, Stmt]] = field(default_factory=list)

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
        """The first granular ``pair_style`` or ``fix wall/gran*`` (they read ghost-atom velocities), else
        ``None``."""
        for s in self.stmts:
            if (s.name == "pair_style" and is_granular_pair(s.words)) or is_granular_wall(s.words):
                return s
        return None

    @property
    def granular(self) -> bool:
        """Whether grains touch through a granular pair style or granular wall."""
        return self.needs_ghost_velocities() is not None

    @property
    def spheres(self) -> bool:
        """Whether the atoms are finite-size spheres (``atom_style sphere``/``granular``, also in a hybrid)."""
        return any(w in SPHERE_STYLES for w in self.atom_style.split())

    def heavy_types(self) -> frozenset[int]:
        """Atom types all of whose atoms are frozen (``fix freeze``) or moved (``fix move``): they are
        infinitely heavy partners in a contact."""
        out: set[int] = set()
        for fix in self.fixes:
            if fix.style in ("freeze", "move"):
                out |= self.groups.types_of(fix.group) or set()
            elif fix.moved is not None:
                out |= self.groups.types_of(fix.moved) or set()
        return frozenset(out)

    def impact_speed(self) -> Speed | None:
        """The fastest approach the deck tells: twice a ``fix move`` speed (grain and wall moving towards each
        other), an insertion or ``velocity set`` speed plus free fall through the box, free fall alone."""
        axis = 2 if self.dimension == 3 else 1
        height = self.box.height(axis)
        fall = math.sqrt(2.0 * self.gravity * height) if self.gravity > 0 and height else 0.0
        cands: list[Speed] = []
        if self.drive_speed > 0:
            cands.append(Speed(2.0 * self.drive_speed, "twice the `fix move` speed"))
        cands += [
            Speed(math.hypot(sp.value, fall), f"{sp.source}{' and free fall' if fall else ''}") for sp in self.speeds
        ]
        if fall:
            cands.append(Speed(fall, f"free fall through the box ({height:g} high)"))
        return max(cands, key=lambda c: c.value) if cands else None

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
        f.dimension = 2 if number(s.words[1]) == 2 else 3
        f.dimension_stmt = s


def _newton(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        f.newton_off = s.words[1] == "off"


def _atom_style(f: DeckFacts, s: Stmt) -> None:
    f.atom_style = " ".join(s.words[1:])


def _read_data(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        path = f.path(s.words[1])
        read_data_particles(path, f.particles)
        f.groups.ntypes = f.particles.ntypes or f.groups.ntypes
        box = insertion.read_data_box(path)
        if box is not None:
            f.box = box


def _create_box(f: DeckFacts, s: Stmt) -> None:
    n = number(s.words[1], f.variables) if len(s.words) > 1 else None
    if n is not None and n >= 1:
        f.particles.ntypes = f.groups.ntypes = int(n) if n <= MAX_TYPES else None
    region = f.regions.get(s.words[2]) if len(s.words) > 2 else None
    box = insertion.block_extent(region, f.variables) if region else None
    if box is not None:
        f.box = box


def _create_atoms(f: DeckFacts, s: Stmt) -> None:
    insertion.create_atoms(s.words, f.particles, f.variables, f.spheres)


def _region(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 2:
        if s.words[2] == "delete":
            f.regions.pop(s.words[1], None)
        else:
            f.regions[s.words[1]] = s.words


def _velocity(f: DeckFacts, s: Stmt) -> None:
    sp = insertion.velocity_speed(s.words, f.variables)
    if sp is not None:
        f.speeds.append(sp)


def _particle_flags(f: DeckFacts, s: Stmt) -> None:
    on = s.words[1:2] == ("yes",)
    if s.name == "soft_particles":
        f.soft_particles = on
    else:
        f.hard_particles = on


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
        if key in ("diameter", "density", "density/disc"):
            f.particles.apply_set(key, number(kv[k + 1], f.variables), types)


def _group(f: DeckFacts, s: Stmt) -> None:
    f.groups.define(s.words)


def _pair_style(f: DeckFacts, s: Stmt) -> None:
    f.current_pair_style = s.words[1] if len(s.words) > 1 else ""
    f.material.pair_style(s.words, f.variables)


def _pair_coeff(f: DeckFacts, s: Stmt) -> None:
    f.material.pair_coeff(s.words, f.current_pair_style, f.particles.ntypes, f.variables)


def _neighbor(f: DeckFacts, s: Stmt) -> None:
    val = number(s.words[1], f.variables) if len(s.words) > 1 else None
    if val is not None:
        f.skin = (val, s)


def _neigh_modify(f: DeckFacts, s: Stmt) -> None:
    check = keyword(s.words, "check")
    every = number(keyword(s.words, "every") or "1") or 1
    delay = number(keyword(s.words, "delay") or "0") or 0
    prev = f.neigh_check
    f.neigh_check = NeighCheck(check != "no" if check else (prev.check if prev else True), int(every), int(delay), s)


def _timestep(f: DeckFacts, s: Stmt) -> None:
    val = number(s.words[1], f.variables) if len(s.words) > 1 else None
    if val is not None:
        f.timestep = (val, s)


def _fix(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) < 4:
        return
    fid, gname, style = s.words[1], s.words[2], s.words[3]
    f.active_fixes.pop(fid, None)  # a fix of the same ID replaces the old one
    group = f.groups.get(gname) or f.groups.unknown()
    moved_name: str | None = gname if style == "move" else None
    wiggle = fused_wiggle(s.words)
    if wiggle is not None:
        moved_name = wiggle[0]
    moved = None if moved_name is None else (f.groups.get(moved_name) or f.groups.unknown())
    fix = FixFact(s, fid, gname, style, group, tuple(f.active_fixes.values()), moved_name, moved)
    f.active_fixes[fid] = fix
    f.fixes.append(fix)
    _fix_facts(f, s, style)


def _fix_facts(f: DeckFacts, s: Stmt, style: str) -> None:
    """What a fix tells about speeds, gravity, grains and material."""
    v = f.variables
    if style == "move":
        sp = insertion.move_speed(s.words, v)
        if sp is not None:
            f.drive_speed = max(f.drive_speed, sp.value)
    elif style == "gravity" and len(s.words) > 4:
        g = number(s.words[4], v)
        if g is not None and math.isfinite(g):
            f.gravity = max(f.gravity, abs(g))
    elif style == FUSED_STYLE:
        g = number(keyword(s.words, "gravity") or "0", v)
        if g is not None and math.isfinite(g):
            f.gravity = max(f.gravity, abs(g))
        wiggle = fused_wiggle(s.words)
        amp, period = (number(wiggle[2], v), number(wiggle[3], v)) if wiggle else (None, None)
        if amp and period and period > 0:
            f.drive_speed = max(f.drive_speed, 2.0 * math.pi * abs(amp) / period)
    elif style == "pour":
        sp = insertion.pour(s.words, f.particles, v, f.dimension)
        if sp is not None:
            f.speeds.append(sp)
    elif style.startswith("particletemplate/sphere"):
        t = insertion.particle_template(s.words, v)
        if t is not None:
            f.templates[s.words[1]] = t
    elif style.startswith("particledistribution"):
        f.distributions[s.words[1]] = insertion.distribution_templates(s.words)
    elif style.startswith("insert/"):
        _insert(f, s)
    elif f.liggghts and style.startswith("property/global"):
        f.material.liggghts_property(s.words, v)


def _insert(f: DeckFacts, s: Stmt) -> None:
    """A LIGGGHTS ``fix insert/*``: the grains of its distribution's templates exist; its ``vel constant``."""
    dist = keyword(s.words, "distributiontemplate")
    for tid in f.distributions.get(dist or "", []):
        t = f.templates.get(tid)
        if t is None:
            continue
        if t.rmin is not None:
            f.particles.add(t.atom_type, t.rmin, t.density, math.inf)
            f.particles.add(t.atom_type, t.rmax or t.rmin, t.density, 0)
        else:
            f.particles.exist(t.atom_type)
    sp = insertion.insertion_speed(s.words, f.variables)
    if sp is not None:
        f.speeds.append(sp)


def _unfix(f: DeckFacts, s: Stmt) -> None:
    if len(s.words) > 1:
        f.active_fixes.pop(s.words[1], None)


GATHER: dict[str, Callable[[DeckFacts, Stmt], None]] = {
    "variable": _variable,
    "units": _units,
    "dimension": _dimension,
    "newton": _newton,
    "read_data": _read_data,
    "create_box": _create_box,
    "set": _set,
    "group": _group,
    "pair_style": _pair_style,
    "pair_coeff": _pair_coeff,
    "neighbor": _neighbor,
    "neigh_modify": _neigh_modify,
    "timestep": _timestep,
    "fix": _fix,
    "unfix": _unfix,
    "atom_style": _atom_style,
    "create_atoms": _create_atoms,
    "region": _region,
    "velocity": _velocity,
    "soft_particles": _particle_flags,
    "hard_particles": _particle_flags,
}


# ------------------------------------------------------------------------------------------------------------


# commands and styles only LIGGGHTS has (a LAMMPS deck cannot contain them)
LIGGGHTS_COMMANDS = ("soft_particles", "hard_particles", "modify_timing")
LIGGGHTS_FIX_PREFIXES = (
    "property/global",
    "property/atom/",
    "mesh/surface",
    "insert/",
    "particletemplate/",
    "particledistribution/",
    "move/mesh",
    "wall/region/sph",
    "check/timestep/gran",
    "multisphere",
    "couple/cfd",
)


def liggghts_signature(c: Command) -> bool:
    """Whether command ``c`` exists only in LIGGGHTS: ``pair_style gran model ...``, ``fix wall/gran model ...``,
    ``fix property/global``, ``fix mesh/surface``, ``fix insert/*``, ``fix particletemplate/*``,
    ``atom_style granular``, ``region ... mesh/tet``, ``soft_particles`` ..."""
    w = c.words
    if c.name in LIGGGHTS_COMMANDS:
        return True
    if c.name == "atom_style" and "granular" in w[1:2]:
        return True
    if c.name == "pair_style" and w[1:3] == ("gran", "model"):
        return True
    if c.name == "region" and w[2:3] == ("mesh/tet",):
        return True
    if c.name == "fix" and len(w) > 3:
        style = w[3]
        if style == "property/global" or style.startswith(LIGGGHTS_FIX_PREFIXES):
            return True
        if style.startswith("wall/gran") and w[4:5] == ("model",):
            return True
    return False


def engine_reason(deck: Path, cmds: list[Command], manifest: Mapping[str, Any]) -> tuple[str, str]:
    """``(engine, why)``: ``lammps`` or ``liggghts`` from the manifest, the file name, then LIGGGHTS-only
    commands and styles (:func:`liggghts_signature`; ``communicate`` alone is no sign: old LAMMPS had it too)."""
    if manifest.get("engine") in ("lammps", "liggghts"):
        return str(manifest["engine"]), "named by the run directory's manifest"
    if "liggghts" in deck.name.lower():
        return "liggghts", "the file name says liggghts"
    sign = next((c for c in cmds if liggghts_signature(c)), None)
    if sign is not None:
        return "liggghts", f"LIGGGHTS-only command at {sign.file.name}:{sign.lineno} (`{' '.join(sign.words[:4])}`)"
    return "lammps", "no LIGGGHTS-only command in the deck"


def guess_engine(deck: Path, cmds: list[Command], manifest: Mapping[str, Any]) -> str:
    """The engine of :func:`engine_reason`."""
    return engine_reason(deck, cmds, manifest)[0]


def plugin_on_path(env: Mapping[str, str]) -> bool:
    """Whether ``LAMMPS_PLUGIN_PATH`` in ``env`` names a folder holding the built plugin."""
    return any(
        folder and (Path(folder) / PLUGIN_FILE).is_file() for folder in env.get("LAMMPS_PLUGIN_PATH", "").split(":")
    )


def _include(facts: DeckFacts, stmt: Stmt, depth: int) -> None:
    """Read the file an ``include`` names (relative to the deck's folder, LAMMPS's working directory)."""
    if len(stmt.words) < 2:
        return
    path = facts.path(stmt.words[1])
    why = ""
    if "$" in stmt.words[1]:
        why = "its name uses a variable the deck does not define"
    elif depth >= MAX_INCLUDE_DEPTH:
        why = f"includes nest deeper than {MAX_INCLUDE_DEPTH} levels (an include loop?)"
    elif not path.is_file():
        why = "no such file"
    if not why:
        try:
            cmds = read_commands(path, follow_includes=False)
        except UserError:
            why = "it cannot be read"
        else:
            _walk(facts, cmds, depth + 1)
            return
    facts.missing_includes.append((stmt, path, why))


def _walk(facts: DeckFacts, cmds: list[Command], depth: int) -> None:
    for cmd in cmds:
        facts.commands.append(cmd)
        if not cmd.words:
            continue
        for name in parse_time_names(cmd.text):
            if name not in facts.variables.values:
                use = Stmt(len(facts.stmts), cmd, cmd.words)
                if facts.missing_includes:
                    facts.unknown.append((use, name, facts.missing_includes[-1][0]))
                else:
                    facts.undefined.append((use, name))
        stmt = Stmt(len(facts.stmts), cmd, resolved_words(cmd, facts.variables) or cmd.words)
        facts.stmts.append(stmt)
        if stmt.name == "include":
            _include(facts, stmt, depth)
            continue
        handler = GATHER.get(stmt.name)
        if handler is not None:
            handler(facts, stmt)


def gather(
    deck: Path,
    *,
    engine: str | None = None,
    manifest: Mapping[str, Any] | None = None,
    env: Mapping[str, str] | None = None,
    cmds: list[Command] | None = None,
    variables: Mapping[str, str] | None = None,
) -> DeckFacts:
    """The facts of ``deck``.

    ``cmds``: its top-level commands if already read (``include`` lines not expanded); ``env`` defaults to
    ``os.environ``; ``variables``: ``-var NAME VALUE`` pairs of the command line (index-style variables).
    """
    cmds = read_commands(deck, follow_includes=False) if cmds is None else cmds
    manifest = dict(manifest or {})
    flat = flat_commands(deck, cmds)
    facts = DeckFacts(
        deck, engine or guess_engine(deck, flat, manifest), manifest, plugin_on_path(os.environ if env is None else env)
    )
    for name, value in (variables or {}).items():
        facts.variables.define(("variable", name, "index", value))
    facts.groups.region_bits = sum(1 for c in flat if c.name == "group" and c.words[2:3] == ("region",))
    _walk(facts, cmds, 0)
    return facts


def flat_commands(deck: Path, cmds: list[Command]) -> list[Command]:
    """``cmds`` with the commands of the include files that exist (for a first look, before variables)."""
    out: list[Command] = []
    for c in cmds:
        out.append(c)
        if c.name == "include" and len(c.words) > 1 and "$" not in c.words[1]:
            p = Path(c.words[1]) if Path(c.words[1]).is_absolute() else deck.parent / c.words[1]
            if p.is_file():
                with contextlib.suppress(UserError):
                    out += read_commands(p)
    return out
