"""Static checks of LAMMPS/LIGGGHTS decks (hand-written or generated), every problem at once, with line numbers.

Rules (the ``rule`` of each :class:`Problem`):

``units-box``        a ``region`` or ``fix move`` without ``units box`` (both default to lattice units; not
                     flagged after an explicit ``lattice`` command)
``move-integrated``  a group moved by ``fix move`` that is also time-integrated (nve, nvt, rigid, ...)
``comm-vel``         granular pair style or ``fix move`` without ``comm_modify vel yes``
``enforce2d``        ``dimension 2`` without ``fix enforce2d``
``timestep``         time step above t_c/20 for the shortest Hertz contact (radii from the data file / ``set``)
``skin``             neighbour skin below 10 % of the largest radius (or too small for ``check no``)
``plugin``           ``gran/hertz/viscoelastic`` used without ``plugin load`` (or ``LAMMPS_PLUGIN_PATH``)
``dump-columns``     ``dump`` lacking ``id type x y z`` (our dumps: also ``vx vy vz radius``)
``liggghts-comm``    LIGGGHTS without ``communicate single vel yes`` (or with LAMMPS's ``comm_modify``)
``liggghts-newton``  LIGGGHTS history models without ``newton off``
``liggghts-2d``      LIGGGHTS insertion fixes in 2D (they refuse it)
``engine``           LAMMPS's own parse (``-skiprun``) failed (only with ``engine_check``)
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import Command, Variables, read_commands, resolved_words, split_words, to_float
from shakerdeck.errors import UserError
from shakerdeck.model.particles import particle_mass
from shakerdeck.model.restitution import hertz_contact_time
from shakerdeck.rundir.manifest import read_manifest

PLUGIN_STYLE = "gran/hertz/viscoelastic"
PLUGIN_FILE = "gran_hertz_viscoelasticplugin.so"
ANALYZE_COLUMNS = ("id", "type", "x", "y", "z")
OUR_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")
DT_OVER_TC_MAX = 1.0 / 20.0
SKIN_OVER_RMAX_MIN = 0.1
DEFAULT_SKIN_CGS = 0.1
DEFAULT_IMPACT_SPEED = 100.0   # cm/s, when the deck has no fix move wiggle to estimate it from
INTEGRATORS = ("nve", "nvt", "npt", "nph", "rigid", "nve/sphere", "nve/asphere", "nve/limit", "nve/noforce")


@dataclass(frozen=True)
class Problem:
    """One finding: where, which rule, what to do."""

    file: Path
    line: int
    rule: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: [{self.rule}] {self.message}"


def _is_integrator(style: str) -> bool:
    base = style.split("/")[0]
    return base in ("nve", "nvt", "npt", "nph") or style.startswith("rigid")


def _is_granular_pair(words: tuple[str, ...]) -> bool:
    return any(w == "granular" or w.startswith("gran/") or w == "gran" or w == PLUGIN_STYLE for w in words[1:])


def _type_list(words: tuple[str, ...], ntypes: int | None) -> frozenset[int] | None:
    """Types named by ``group ID type ...`` arguments (``1 2``, ``1*3``, ``1:3``, ``<> 1 3``, ``< 3``)."""
    out: set[int] = set()
    if not words:
        return frozenset()
    if words[0] in ("<", "<=", ">", ">=", "<>", "==", "!="):
        try:
            vals = [int(w) for w in words[1:]]
        except ValueError:
            return None
        top = ntypes or max(vals)
        rng = range(1, top + 1)
        op = words[0]
        tests = {"<": lambda t: t < vals[0], "<=": lambda t: t <= vals[0], ">": lambda t: t > vals[0],
                 ">=": lambda t: t >= vals[0], "==": lambda t: t == vals[0], "!=": lambda t: t != vals[0],
                 "<>": lambda t: vals[0] <= t <= vals[-1]}
        return frozenset(t for t in rng if tests[op](t))
    for w in words:
        m = re.fullmatch(r"(\d*)[*:](\d*)(?::\d+)?", w)
        try:
            if m:
                lo = int(m.group(1)) if m.group(1) else 1
                hi = int(m.group(2)) if m.group(2) else (ntypes or lo)
                out.update(range(lo, hi + 1))
            else:
                out.add(int(w))
        except ValueError:
            return None
    return frozenset(out)


@dataclass
class _Groups:
    """Rough group membership: a set of atom types where known, plus 'excludes' from ``subtract``."""

    ntypes: int | None = None
    types: dict[str, frozenset[int] | None] = field(default_factory=lambda: {"all": None})
    excludes: dict[str, set[str]] = field(default_factory=dict)

    def all_types(self) -> frozenset[int] | None:
        return frozenset(range(1, self.ntypes + 1)) if self.ntypes else None

    def get(self, name: str) -> frozenset[int] | None:
        return self.all_types() if name == "all" else self.types.get(name)

    def define(self, words: tuple[str, ...]) -> None:
        if len(words) < 3:
            return
        gid, style, args = words[1], words[2], words[3:]
        if style == "delete":
            self.types.pop(gid, None)
            self.excludes.pop(gid, None)
            return
        if style in ("clear", "empty"):
            self.types[gid] = frozenset()
            return
        new: frozenset[int] | None
        if style == "type":
            new = _type_list(args, self.ntypes)
        elif style in ("subtract", "union", "intersect") and args:
            sets = [self.get(a) for a in args]
            if style == "subtract":
                self.excludes.setdefault(gid, set()).update(args[1:])
            if any(s is None for s in sets):
                new = None
            elif style == "subtract":
                new = sets[0]
                for s in sets[1:]:
                    new = new - s  # type: ignore[operator]
            elif style == "union":
                new = frozenset().union(*sets)  # type: ignore[arg-type]
            else:
                new = sets[0]
                for s in sets[1:]:
                    new = new & s  # type: ignore[operator]
        else:
            new = None
        old = self.types.get(gid, frozenset()) if gid in self.types else frozenset()
        self.types[gid] = None if (new is None or old is None) else (old | new)

    def overlap(self, a: str, b: str) -> bool:
        """Whether groups ``a`` and ``b`` surely share atoms (unknown membership counts as no)."""
        if b in self.excludes.get(a, set()) or a in self.excludes.get(b, set()):
            return False
        if a == b or "all" in (a, b):
            ta, tb = self.get(a), self.get(b)
            if ta is not None and tb is not None:
                return bool(ta & tb)
            return True
        ta, tb = self.get(a), self.get(b)
        if ta is None or tb is None:
            return False
        return bool(ta & tb)


@dataclass
class _Particles:
    """Radii and densities per atom type, from data files and ``set`` commands."""

    rmin: dict[int, float] = field(default_factory=dict)
    rmax: dict[int, float] = field(default_factory=dict)
    density: dict[int, float] = field(default_factory=dict)
    disc: bool = False
    ntypes: int | None = None

    def add(self, t: int, radius: float, density: float | None) -> None:
        self.rmin[t] = min(self.rmin.get(t, math.inf), radius)
        self.rmax[t] = max(self.rmax.get(t, 0.0), radius)
        if density is not None:
            self.density[t] = density

    def mass(self, t: int, r: float) -> float | None:
        rho = self.density.get(t)
        if rho is None:
            return None
        return float(particle_mass(r, rho, "disc" if self.disc else "sphere"))


def read_data_particles(path: Path, parts: _Particles, max_bytes: int = 200_000_000) -> bool:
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
            parts.ntypes = int(m.group(1))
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
        if d > 0:
            parts.add(t, d / 2.0, rho)
    return bool(parts.rmax)


# ------------------------------------------------------------------------------------------------------------


@dataclass
class _Material:
    """Per type pair: y_reduced = Y/(1-nu^2) (= 2 E*) for Hertz laws, or kn (force/length) for Hooke laws."""

    hertz: dict[tuple[int, int] | None, float] = field(default_factory=dict)   # None key: all pairs
    hooke: dict[tuple[int, int] | None, float] = field(default_factory=dict)
    young: list[float] = field(default_factory=list)      # LIGGGHTS per-type properties
    poisson: list[float] = field(default_factory=list)
    kn_matrix: list[float] = field(default_factory=list)  # LIGGGHTS hertz/stiffness kn peratomtypepair

    def pair_value(self, table: dict[tuple[int, int] | None, float], i: int, j: int) -> float | None:
        for key in ((i, j), (j, i)):
            if key in table:
                return table[key]
        return table.get(None)


def _pair_targets(words: tuple[str, ...], ntypes: int | None) -> list[tuple[int, int]] | None:
    """Type pairs of ``pair_coeff I J ...`` (``*`` and ranges); ``None`` means all pairs."""
    if len(words) < 3:
        return []
    if words[1] in ("*", "*:*") and words[2] in ("*", "*:*"):
        return None
    a = _type_list((words[1],), ntypes)
    b = _type_list((words[2],), ntypes)
    if a is None or b is None:
        return None
    return [(i, j) for i in a for j in b]


class _Linter:
    def __init__(self, deck: Path, *, engine: str | None, manifest: Mapping[str, Any] | None,
                 env: Mapping[str, str] | None) -> None:
        self.deck = deck
        self.manifest = dict(manifest or {})
        self.env = dict(os.environ if env is None else env)
        self.cmds = read_commands(deck)
        self.engine = engine or self._guess_engine()
        self.problems: list[Problem] = []
        self.vars = Variables()
        self.groups = _Groups()
        self.parts = _Particles()
        self.mat = _Material()
        self.lattice = False   # an explicit lattice makes lattice units deliberate

    def _guess_engine(self) -> str:
        if self.manifest.get("engine") in ("lammps", "liggghts"):
            return str(self.manifest["engine"])
        if "liggghts" in self.deck.name.lower():
            return "liggghts"
        for c in self.cmds:
            if c.name == "communicate" or (c.name == "atom_style" and "granular" in c.words[1:2]):
                return "liggghts"
            if c.name == "pair_style" and c.words[1:3] == ("gran", "model"):
                return "liggghts"
        return "lammps"

    def add(self, cmd: Command | None, rule: str, message: str) -> None:
        file = cmd.file if cmd else self.deck
        line = cmd.lineno if cmd else 1
        self.problems.append(Problem(file, line, rule, message))

    # ---------------------------------------------------------------------------------------------------
    def run(self) -> list[Problem]:
        ligg = self.engine == "liggghts"
        dimension, dim_cmd = 3, None
        comm_vel = False
        plugin_loaded = self._plugin_on_path()
        newton_off = False
        enforce2d = False
        timestep: tuple[float, Command] | None = None
        skin: tuple[float, Command] | None = None
        neigh_check: tuple[bool, int, int, Command] | None = None
        first_needs_vel: Command | None = None
        pair_cmds: list[Command] = []
        history_pair: Command | None = None
        plugin_missing_reported = False
        moves: dict[str, tuple[str, Command]] = {}      # fix id -> (group, cmd)
        integrators: dict[str, tuple[str, Command]] = {}
        wiggle_speed = 0.0
        dumps: list[tuple[tuple[str, ...], Command]] = []
        ran = False

        for cmd in self.cmds:
            if not cmd.words:
                continue
            words = resolved_words(cmd, self.vars) or cmd.words
            name = words[0]
            if name == "variable":
                self.vars.define(words)
            elif name == "dimension" and len(words) > 1:
                dimension = int(to_float(words[1]) or 3)
                dim_cmd = cmd
            elif name == "plugin" and len(words) > 2 and words[1] == "load":
                path = Path(words[2])
                path = path if path.is_absolute() else self.deck.parent / path
                if not path.is_file():
                    self.add(cmd, "plugin", f"plugin file {words[2]} does not exist; build it with `make dev` "
                             "and give its path (`shakerdeck plugin --path`)")
                else:
                    plugin_loaded = True
            elif name == "comm_modify":
                if ligg:
                    self.add(cmd, "liggghts-comm", "LIGGGHTS 3.8 has no comm_modify; use "
                             "`communicate single vel yes`")
                if _keyword(words, "vel") == "yes":
                    comm_vel = True
            elif name == "communicate":
                if not ligg:
                    self.add(cmd, "comm-vel", "`communicate` is LIGGGHTS syntax; LAMMPS needs "
                             "`comm_modify vel yes`")
                if _keyword(words, "vel") == "yes":
                    comm_vel = True
            elif name == "newton" and len(words) > 1:
                newton_off = words[1] == "off"
            elif name == "read_data" and len(words) > 1:
                path = Path(words[1])
                path = path if path.is_absolute() else self.deck.parent / path
                read_data_particles(path, self.parts)
                if self.parts.ntypes:
                    self.groups.ntypes = self.parts.ntypes
            elif name == "set":
                self._set(words)
            elif name == "group":
                self.groups.define(words)
            elif name == "lattice" and len(words) > 1:
                self.lattice = words[1] != "none"
            elif name == "region":
                if _keyword(words, "units") != "box" and not self.lattice:
                    self.add(cmd, "units-box", f"region {words[1] if len(words) > 1 else ''} has no "
                             "`units box` (the default is lattice units); append `units box`")
            elif name == "pair_style":
                pair_cmds.append(cmd)
                if _is_granular_pair(words) and first_needs_vel is None:
                    first_needs_vel = cmd
                if PLUGIN_STYLE in words[1:] and not plugin_loaded and not plugin_missing_reported:
                    plugin_missing_reported = True
                    self.add(cmd, "plugin", f"pair style {PLUGIN_STYLE} is a plugin but no `plugin load` comes "
                             "before it (nor is LAMMPS_PLUGIN_PATH set); add `plugin load "
                             f"<path to {PLUGIN_FILE}>` (path: `shakerdeck plugin --path`)")
                self._pair_style(words)
                if ligg and words[1:3] == ("gran", "model"):
                    tang = _keyword(words, "tangential")
                    if tang is None or ("history" in tang and tang != "no_history"):
                        history_pair = cmd
            elif name == "pair_coeff":
                self._pair_coeff(words, pair_cmds[-1] if pair_cmds else None)
            elif name == "neighbor" and len(words) > 1:
                val = to_float(words[1], self.vars)
                if val is not None:
                    skin = (val, cmd)
            elif name == "neigh_modify":
                check = _keyword(words, "check")
                every = to_float(_keyword(words, "every") or "1") or 1
                delay = to_float(_keyword(words, "delay") or "0") or 0
                prev = neigh_check
                neigh_check = (check != "no" if check else (prev[0] if prev else True), int(every),
                               int(delay), cmd)
            elif name == "timestep" and len(words) > 1:
                val = to_float(words[1], self.vars)
                if val is not None:
                    timestep = (val, cmd)
            elif name == "fix" and len(words) >= 4:
                wiggle_speed = max(wiggle_speed, self._fix(cmd, words, moves, integrators, ligg, dimension))
                if words[3] == "move" and first_needs_vel is None:
                    first_needs_vel = cmd
                if words[3] == "enforce2d":
                    enforce2d = True
                if ligg and words[3].startswith("property/global"):
                    self._liggghts_property(words)
            elif name == "unfix" and len(words) > 1:
                moves.pop(words[1], None)
                integrators.pop(words[1], None)
            elif name == "dump":
                dumps.append((words, cmd))
            elif name in ("run", "minimize"):
                ran = True
        del ran

        if first_needs_vel is not None and not comm_vel:
            if ligg:
                self.add(first_needs_vel, "liggghts-comm", "granular contacts (or fix move) need ghost "
                         "velocities: add `communicate single vel yes`")
            else:
                self.add(first_needs_vel, "comm-vel", "granular pair styles and fix move need ghost velocities: "
                         "add `comm_modify vel yes`")
        if ligg and history_pair is not None and not newton_off:
            self.add(history_pair, "liggghts-newton", "LIGGGHTS history (shear) models need `newton off` "
                     "before the box is created (or use `tangential no_history`)")
        if dimension == 2 and not enforce2d:
            self.add(dim_cmd, "enforce2d", "2D deck without `fix ID all enforce2d`; add it after the "
                     "integrator fixes")
        self._check_timestep(timestep, wiggle_speed)
        self._check_skin(skin, neigh_check, timestep, wiggle_speed, pair_cmds)
        self._check_dumps(dumps)
        return self.problems

    # ---------------------------------------------------------------------------------------------------
    def _plugin_on_path(self) -> bool:
        for folder in self.env.get("LAMMPS_PLUGIN_PATH", "").split(":"):
            if folder and (Path(folder) / PLUGIN_FILE).is_file():
                return True
        return False

    def _set(self, words: tuple[str, ...]) -> None:
        if len(words) < 5:
            return
        target, ident = words[1], words[2]
        types: frozenset[int] | None
        if target == "type":
            types = _type_list((ident,), self.parts.ntypes)
        elif target == "group":
            types = self.groups.get(ident)
        else:
            types = None
        kv = list(words[3:])
        for k, key in enumerate(kv[:-1]):
            val = to_float(kv[k + 1], self.vars)
            if val is None or types is None:
                if key == "density/disc":
                    self.parts.disc = True
                continue
            if key in ("density", "density/disc"):
                self.parts.disc = self.parts.disc or key == "density/disc"
                for t in types:
                    self.parts.density[t] = val
            elif key == "diameter":
                for t in types:
                    self.parts.rmin[t] = val / 2.0
                    self.parts.rmax[t] = val / 2.0

    def _pair_style(self, words: tuple[str, ...]) -> None:
        style = words[1] if len(words) > 1 else ""
        args = [to_float(w, self.vars) for w in words[2:]]
        if style.startswith("gran/hertz/history") and args and args[0] is not None:
            self.mat.hertz[None] = 1.5 * args[0]
        elif style.startswith("gran/hooke") and args and args[0] is not None:
            self.mat.hooke[None] = args[0]

    def _pair_coeff(self, words: tuple[str, ...], style_cmd: Command | None) -> None:
        style = style_cmd.words[1] if style_cmd and len(style_cmd.words) > 1 else ""
        targets = _pair_targets(words, self.parts.ntypes)
        keys: list[tuple[int, int] | None] = [None] if targets is None else list(targets)
        rest = words[3:]
        if style == PLUGIN_STYLE and len(rest) >= 2:
            y, nu = to_float(rest[0], self.vars), to_float(rest[1], self.vars)
            if y is not None and nu is not None and abs(nu) < 1:
                for k in keys:
                    self.mat.hertz[k] = y / (1.0 - nu * nu)
        elif style == "granular" and rest:
            model = rest[0]
            vals = [to_float(w, self.vars) for w in rest[1:4]]
            if model in ("hertz/material", "dmt", "jkr") and len(vals) >= 3 and None not in vals:
                e, nu = vals[0], vals[2]
                for k in keys:
                    self.mat.hertz[k] = e / (1.0 - nu * nu)  # type: ignore[operator]
            elif model == "hertz" and vals and vals[0] is not None:
                for k in keys:
                    self.mat.hertz[k] = 1.5 * vals[0]
            elif model == "hooke" and vals and vals[0] is not None:
                for k in keys:
                    self.mat.hooke[k] = vals[0]

    def _liggghts_property(self, words: tuple[str, ...]) -> None:
        if len(words) < 6:
            return
        prop, kind = words[4], words[5]
        nums = [to_float(w, self.vars) for w in words[6:]]
        if kind == "peratomtypepair" and nums:
            nums = nums[1:]
        vals = [v for v in nums if v is not None]
        if prop == "youngsModulus":
            self.mat.young = vals
        elif prop == "poissonsRatio":
            self.mat.poisson = vals
        elif prop == "kn":
            self.mat.kn_matrix = vals

    def _fix(self, cmd: Command, words: tuple[str, ...], moves: dict[str, tuple[str, Command]],
             integrators: dict[str, tuple[str, Command]], ligg: bool, dimension: int) -> float:
        fid, group, style = words[1], words[2], words[3]
        speed = 0.0
        if style == "move":
            if _keyword(words, "units") != "box" and not self.lattice:
                self.add(cmd, "units-box", f"fix {fid} move has no `units box` (the default is lattice "
                         "units); append `units box`")
            for other_id, (g, ocmd) in integrators.items():
                if self.groups.overlap(group, g):
                    self.add(cmd, "move-integrated", f"group {group} moved by fix {fid} is also integrated by "
                             f"fix {other_id} (line {ocmd.lineno}); integrate only the other atoms, e.g. "
                             f"`group free subtract all {group}`")
            moves[fid] = (group, cmd)
            if len(words) > 8 and words[4] == "wiggle":
                amps = [to_float(w, self.vars) for w in words[5:8]]
                period = to_float(words[8], self.vars)
                amp = max((abs(a) for a in amps if a is not None), default=0.0)
                if period and period > 0:
                    speed = 2.0 * math.pi * amp / period
        elif _is_integrator(style):
            for other_id, (g, mcmd) in moves.items():
                if self.groups.overlap(group, g):
                    self.add(cmd, "move-integrated", f"fix {fid} {style} integrates group {group}, which fix "
                             f"{other_id} (line {mcmd.lineno}) already moves; leave the moved atoms out")
            integrators[fid] = (group, cmd)
        elif ligg and style.startswith("insert") and dimension == 2:
            self.add(cmd, "liggghts-2d", f"LIGGGHTS insertion fix {style} refuses 2D; place the grains with "
                     "read_data or create_atoms")
        return speed

    # ---------------------------------------------------------------------------------------------------
    def _y_reduced(self, i: int, j: int) -> float | None:
        v = self.mat.pair_value(self.mat.hertz, i, j)
        if v is not None:
            return v
        n = self.parts.ntypes or 0
        if self.mat.young and self.mat.poisson and n and len(self.mat.young) >= max(i, j):
            yi, yj = self.mat.young[i - 1], self.mat.young[j - 1]
            ni = self.mat.poisson[i - 1] if len(self.mat.poisson) >= i else 0.0
            nj = self.mat.poisson[j - 1] if len(self.mat.poisson) >= j else 0.0
            return 2.0 / ((1 - ni * ni) / yi + (1 - nj * nj) / yj)
        if self.mat.kn_matrix and n and len(self.mat.kn_matrix) >= n * n:
            return 1.5 * self.mat.kn_matrix[(i - 1) * n + (j - 1)]
        return None

    def shortest_contact(self, speed: float) -> tuple[float, str] | None:
        """Shortest contact time (s) over the type pairs present, and which pair gives it."""
        best: tuple[float, str] | None = None
        types = sorted(self.parts.rmin)
        for a in types:
            for b in types:
                if b < a:
                    continue
                ra, rb = self.parts.rmin[a], self.parts.rmin[b]
                ma, mb = self.parts.mass(a, ra), self.parts.mass(b, rb)
                if ma is None or mb is None:
                    continue
                meff = ma * mb / (ma + mb)
                reff = ra * rb / (ra + rb)
                y = self._y_reduced(a, b)
                if y is not None and y > 0:
                    tc = float(hertz_contact_time(speed, reff, meff, y))
                else:
                    kn = self.mat.pair_value(self.mat.hooke, a, b)
                    if kn is None or kn <= 0:
                        continue
                    tc = math.pi * math.sqrt(meff / kn)
                if best is None or tc < best[0]:
                    best = (tc, f"types {a}-{b}, radii {ra:g} and {rb:g} cm")
        return best

    def _check_timestep(self, timestep: tuple[float, Command] | None, wiggle_speed: float) -> None:
        if timestep is None:
            return
        speed = 2.0 * wiggle_speed if wiggle_speed > 0 else DEFAULT_IMPACT_SPEED
        found = self.shortest_contact(speed)
        if found is None:
            return
        tc, where = found
        dt, cmd = timestep
        if dt > DT_OVER_TC_MAX * tc:
            self.add(cmd, "timestep", f"timestep {dt:g} s exceeds t_c/20 = {tc * DT_OVER_TC_MAX:.3g} s "
                     f"(shortest Hertz contact t_c = {tc:.3g} s at {speed:.3g} cm/s, {where}); "
                     f"use about t_c/50 = {tc / 50:.3g} s")

    def _check_skin(self, skin: tuple[float, Command] | None, check: tuple[bool, int, int, Command] | None,
                    timestep: tuple[float, Command] | None, wiggle_speed: float,
                    pair_cmds: list[Command]) -> None:
        if not self.parts.rmax or not pair_cmds:
            return
        rmax = max(self.parts.rmax.values())
        value, cmd = skin if skin else (DEFAULT_SKIN_CGS, pair_cmds[0])
        if value < SKIN_OVER_RMAX_MIN * rmax:
            what = f"neighbour skin {value:g} cm" if skin else f"no `neighbor` command: the default skin {value:g} cm"
            self.add(cmd, "skin", f"{what} is below {SKIN_OVER_RMAX_MIN:g} x the largest radius {rmax:g} cm; "
                     f"use `neighbor {0.3 * rmax:.3g} bin`")
        elif check is not None and not check[0] and timestep is not None:
            speed = 2.0 * wiggle_speed if wiggle_speed > 0 else DEFAULT_IMPACT_SPEED
            travel = speed * timestep[0] * max(check[1], check[2], 1)
            if travel > value / 2.0:
                self.add(check[3], "skin", f"with `check no` grains move up to {travel:.3g} cm between "
                         f"rebuilds, more than half the skin {value:g} cm; use `check yes` or a larger skin")

    def _check_dumps(self, dumps: list[tuple[tuple[str, ...], Command]]) -> None:
        ours_file = (self.manifest.get("dump") or {}).get("file")
        ours_cols = tuple((self.manifest.get("dump") or {}).get("columns") or OUR_COLUMNS)
        seen_ours = False
        for words, cmd in dumps:
            if len(words) < 6:
                continue
            style, file = words[3], words[5]
            if style == "atom":
                self.add(cmd, "dump-columns", f"dump {words[1]} style atom writes scaled coordinates; analyze "
                         f"needs `dump custom` with {' '.join(ANALYZE_COLUMNS)}")
                continue
            if not style.startswith("custom"):
                continue
            cols = set(words[6:])
            cols |= {c[:-1] for c in cols if c in ("xu", "yu", "zu")}
            ours = ours_file is not None and file == ours_file
            seen_ours = seen_ours or ours
            need = ours_cols if ours else ANALYZE_COLUMNS
            missing = [c for c in need if c not in cols]
            if missing:
                self.add(cmd, "dump-columns", f"dump {words[1]} lacks column(s) {' '.join(missing)} that analyze "
                         f"needs{' (manifest dump)' if ours else ''}; add them")
        if ours_file and not seen_ours:
            self.add(None, "dump-columns", f"the manifest names dump file {ours_file} but no `dump custom` "
                     "writes it; add the averaging dump")


def _keyword(words: tuple[str, ...], key: str) -> str | None:
    """Value following keyword ``key`` (last occurrence), ``None`` if absent."""
    val = None
    for k, w in enumerate(words[:-1]):
        if w == key:
            val = words[k + 1]
    return val


# ------------------------------------------------------------------------------------------------------------
# entry points


def resolve_target(target: str | Path) -> tuple[Path, dict[str, Any]]:
    """The deck of ``target`` (a deck file or a run directory) and the run directory's manifest (or ``{}``)."""
    target = Path(target)
    if target.is_dir():
        manifest = read_manifest(target)
        name = (manifest.get("files") or {}).get("deck")
        for cand in ([name] if name else []) + ["in.lammps", "in.liggghts"]:
            if cand and (target / cand).is_file():
                return target / cand, manifest
        raise UserError(f"{target} holds no deck (in.lammps or in.liggghts); give a deck file or a run directory")
    if not target.is_file():
        raise UserError(f"{target} does not exist; give a LAMMPS deck or a run directory")
    manifest = {}
    mpath = target.parent / "manifest.json"
    if mpath.is_file():
        try:
            m = json.loads(mpath.read_text())
            if (m.get("files") or {}).get("deck") == target.name:
                manifest = m
        except json.JSONDecodeError:
            pass
    return target, manifest


def lint_deck(deck: str | Path, *, engine: str | None = None, manifest: Mapping[str, Any] | None = None,
              env: Mapping[str, str] | None = None) -> list[Problem]:
    """Every static problem of ``deck``.

    Parameters
    ----------
    deck
        LAMMPS or LIGGGHTS input file.
    engine
        ``lammps`` or ``liggghts``; guessed from the manifest, the file name and the commands if not given.
    manifest
        The run directory's manifest (names our dump and its columns).
    env
        Environment consulted for ``LAMMPS_PLUGIN_PATH`` (default ``os.environ``).
    """
    if engine not in (None, "lammps", "liggghts"):
        raise UserError(f"--engine must be lammps or liggghts (got {engine!r})")
    return _Linter(Path(deck), engine=engine, manifest=manifest, env=env).run()


def lint(target: str | Path, *, engine: str | None = None, engine_check: bool = False,
         env: Mapping[str, str] | None = None, timeout: float = 120.0) -> list[Problem]:
    """Lint a deck file or run directory; with ``engine_check`` also let the engine parse it."""
    deck, manifest = resolve_target(target)
    linter = _Linter(deck, engine=engine, manifest=manifest, env=env)
    problems = linter.run()
    if engine_check:
        problems += engine_parse(deck, engine=linter.engine, timeout=timeout)
    return problems


def _staging_copy(deck: Path, dest: Path, max_bytes: int = 200_000_000) -> Path:
    """Copy what the deck reads into ``dest`` for a dry parse: the deck, every existing file a command names
    by a relative path, and the deck folder's sub-folders (empty, for output paths)."""
    src = deck.parent
    dest.mkdir(parents=True, exist_ok=True)
    for sub in src.iterdir():
        if sub.is_dir() and not sub.name.startswith("."):
            (dest / sub.name).mkdir(exist_ok=True)
    shutil.copy2(deck, dest / deck.name)
    for cmd in read_commands(deck):
        for w in cmd.words[1:]:
            p = Path(w)
            if p.is_absolute() or ".." in p.parts or "*" in w:
                continue
            f = src / p
            if f.is_file() and f.stat().st_size <= max_bytes and f.resolve() != deck:
                (dest / p).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, dest / p)
    return dest / deck.name


def _line_of(cmds: list[Command], text: str) -> Command | None:
    want = " ".join(text.split())
    for c in reversed(cmds):
        if c.text and " ".join(c.text.split()) == want:
            return c
    for c in reversed(cmds):
        if c.text and want.startswith(" ".join(c.text.split()[:2])):
            return c
    return None


def engine_parse(deck: str | Path, *, engine: str = "lammps", timeout: float = 120.0) -> list[Problem]:
    """Let the engine parse ``deck`` without running (LAMMPS ``-skiprun``; LIGGGHTS: every run made ``run 0``).

    Runs in a temporary copy of the deck's folder, so nothing there is overwritten.
    """
    deck = Path(deck).resolve()
    cmds = read_commands(deck)
    with tempfile.TemporaryDirectory(prefix="shakerdeck-lint-") as tmp:
        staged = _staging_copy(deck, Path(tmp) / "deck")
        if engine == "liggghts":
            exe = shutil.which("liggghts")
            if exe is None:
                raise UserError("--engine-check of a LIGGGHTS deck needs the liggghts binary "
                                "(`apt-get install liggghts`)")
            lines = staged.read_text().splitlines()
            lines = [re.sub(r"^(\s*run\s+)\S+", r"\g<1>0", ln) for ln in lines]
            staged.write_text("\n".join(lines) + "\n")
            argv = [exe, "-echo", "screen", "-log", "none", "-in", staged.name]
            env = dict(os.environ)
        else:
            from shakerdeck.run.lammps_runtime import lmp_argv, lmp_env
            argv = [*lmp_argv(1), "-skiprun", "-nocite", "-echo", "screen", "-log", "none", "-in", staged.name]
            env = lmp_env()
        try:
            proc = subprocess.run(argv, cwd=staged.parent, env=env, capture_output=True, text=True,
                                  errors="replace", timeout=timeout, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            return [Problem(deck, 1, "engine", f"{engine} did not finish parsing within {timeout:g} s")]
    out = (proc.stdout or "") + "\n" + (proc.stderr or "")
    lines = out.splitlines()
    err_idx = next((k for k, ln in enumerate(lines) if ln.lstrip().startswith("ERROR")), None)
    if err_idx is None:
        if proc.returncode != 0:
            tail = next((ln for ln in reversed(lines) if ln.strip()), f"exit status {proc.returncode}")
            return [Problem(deck, 1, "engine", f"{engine} failed: {tail.strip()}")]
        return []
    from shakerdeck.run.engine import lammps_message

    message = lammps_message(lines[err_idx])
    where: Command | None = None
    for ln in lines[err_idx + 1:err_idx + 4]:
        m = re.match(r"\s*Last (?:command|input line):\s*(.*)", ln)
        if m:
            where = _line_of(cmds, m.group(1))
            break
    if where is None:
        echoed = [ln for ln in lines[:err_idx] if ln.strip() and split_words(ln)]
        for ln in reversed(echoed):
            where = _line_of(cmds, ln)
            if where is not None:
                break
    return [Problem(where.file if where else deck, where.lineno if where else 1, "engine", message)]
