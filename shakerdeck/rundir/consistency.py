"""Cross-checks between a run folder's files: the manifest against the deck, the dump against the manifest.

``generate`` writes the deck and ``manifest.json`` from one spec, but the engines and the analysis each trust
one of them: LAMMPS runs the deck, the reference engine and ``analyze`` read the manifest. A manifest edited
after ``generate`` (γ_n 1e4 → 100 while the deck keeps B = 1e-4) would make LAMMPS run one physics and label it
another. So the physics is compared where it is used (``run``, ``analyze``, ``lint RUNDIR``):

* :func:`deck_mismatches` parses the deck (:mod:`shakerdeck.deck.parse`) and compares what it says with every
  place of the manifest that holds the same value (cgs; relative tolerance :data:`RTOL`, the decks print 10
  significant digits): the plugin's ``pair_coeff`` and ``fix wall/hertz/viscoelastic`` coefficients (Y/(1−ν²),
  B, γ_n = B·Y/(1−ν²), γ_s, μ; ``limit_damping``, ``wall_mass``, ``torque`` of the pair style) and the flat
  walls' planes (exact model only: the stock and LIGGGHTS decks hold per-type-pair approximations), the grain
  density (``set type T density``), the drive (``fix move wiggle`` amplitude and period, the flat walls'
  ``wiggle x A T``), the time step, gravity, the phases' ``run N`` and the analysis dump's interval and file.
  ``engine`` is not compared (``study`` rewrites it after ``generate``), nor anything the deck does not say.
* :func:`dump_mismatch` compares a dump's steps with the manifest's average phase: every frame must lie on a
  step ``average_start_step + k·every_steps`` of it (else the dump is another run's), and a ``done`` run must
  hold every one of its ``dump.frames`` frames (else the dump was cut or replaced).

A mismatch is a :class:`UserError` of one line naming the field, both values and the fix (``generate
--force``); lint reports the same as its ``manifest`` rule.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import Command, Variables, read_commands, resolved_words, to_float
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import Manifest

RTOL = 1e-8  # the decks print numbers with 10 significant digits
PLUGIN_PAIR = "gran/hertz/viscoelastic"
PLUGIN_WALL = "wall/hertz/viscoelastic"

#: deck quantity -> the manifest paths that hold the same value: its one home in a schema-2 manifest (the spec
#: or ``derived``) and the copies a schema-1 manifest also held (``physics``, ``drive``, ``timestep``, ``phases``,
#: ``dump.every_steps``), each compared where the file has it
MANIFEST_PATHS: dict[str, tuple[str, ...]] = {
    "y_reduced": ("physics.y_reduced", "spec.material.y_reduced"),
    "B": ("physics.B", "derived.B"),
    "gamma_n": ("physics.gamma_n", "spec.material.gamma_n"),
    "gamma_s": ("physics.gamma_s", "spec.material.gamma_s"),
    "mu": ("physics.mu", "spec.material.mu"),
    "limit_damping": ("physics.limit_damping", "spec.material.limit_damping"),
    "wall_mass": ("physics.wall_mass", "spec.material.wall_mass"),
    "torque": ("physics.torque", "spec.material.torque"),
    "density": ("physics.density", "spec.system.density"),
    "gravity": ("physics.gravity", "spec.system.gravity"),
    "amplitude": ("drive.amplitude", "physics.amplitude", "spec.drive.amplitude"),
    "period": ("drive.period", "derived.period"),
    "frequency": ("drive.frequency", "physics.frequency", "spec.drive.frequency"),
    "timestep": ("timestep", "derived.timestep"),
    "xplane_lo": ("walls.flat.xplane.0",),
    "xplane_hi": ("walls.flat.xplane.1",),
    "yplane_lo": ("walls.flat.yplane.0",),
    "yplane_hi": ("walls.flat.yplane.1",),
    "ymin": ("walls.flat.ymin",),
    "settle_steps": ("phases.settle_steps", "derived.settle_steps"),
    "transient_steps": ("phases.transient_steps", "derived.transient_steps"),
    "average_steps": ("phases.average_steps", "derived.average_steps"),
    "dump_every_steps": ("dump.every_steps", "derived.dump_every_steps"),
    "dump_file": ("dump.file",),
}


@dataclass(frozen=True)
class Mismatch:
    """One value the manifest and the deck disagree on: ``field`` the manifest path, ``command`` the deck line."""

    field: str
    manifest: Any
    deck: Any
    command: Command | None

    def text(self) -> str:
        """``manifest.json says physics.gamma_n = 100 but in.lammps:75 (pair_coeff) has 10000``."""
        where = f"{self.command.file.name}:{self.command.lineno} ({self.command.name})" if self.command else "the deck"
        return f"manifest.json says {self.field} = {_show(self.manifest)} but {where} has {_show(self.deck)}"


def _show(value: Any) -> str:
    return f"{value:.10g}" if isinstance(value, float) else str(value)


_MISSING = object()


def _typed(manifest: Mapping[str, Any]) -> Manifest:
    """``manifest`` as a :class:`Manifest` (lint hands on the file's object as a dict)."""
    return manifest if isinstance(manifest, Manifest) else Manifest.from_json(dict(manifest))


def _lookup(manifest: Mapping[str, Any], path: str) -> Any:
    """The manifest's value at dotted ``path`` (list items by index); ``_MISSING`` where it has none."""
    node: Any = manifest
    for key in path.split("."):
        if isinstance(node, list) and key.isdigit() and int(key) < len(node):
            node = node[int(key)]
        elif isinstance(node, Mapping) and key in node:
            node = node[key]
        else:
            return _MISSING
    return node


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return a == b
    try:
        x, y = float(a), float(b)
    except (TypeError, ValueError):
        return a == b
    return math.isclose(x, y, rel_tol=RTOL, abs_tol=1e-12)


def _num(words: Sequence[str], i: int, variables: Variables) -> float | None:
    return to_float(words[i], variables) if i < len(words) else None


def _coefficients(words: Sequence[str], start: int, variables: Variables) -> dict[str, float]:
    """Y nu B gamma_s mu at ``words[start:]`` as the manifest's quantities (none if any is not a number)."""
    found = [_num(words, start + k, variables) for k in range(5)]
    vals = [v for v in found if v is not None]
    if len(vals) < 5 or abs(vals[1]) >= 1:
        return {}
    y, nu, b, gs, mu = (float(v) for v in vals)
    yr = y / (1.0 - nu * nu)
    return {"y_reduced": yr, "B": b, "gamma_n": b * yr, "gamma_s": gs, "mu": mu}


_WALL_KEYS = ("xplane", "yplane", "ymin", "wiggle", "limit_damping")
#: the keywords of the plugin's fused fix ``shaker/integrate`` (its flat walls take the wall fix's keywords)
_FUSED_KEYS = (*_WALL_KEYS, "flat", "gravity", "spin", "inertia")
FUSED_FIX = "shaker/integrate"


def _keyword_values(words: Sequence[str], start: int, keys: Sequence[str] = _WALL_KEYS) -> dict[str, list[str]]:
    """``keyword v1 v2 ...`` options after ``start`` (the words up to the next keyword of ``keys``)."""
    out: dict[str, list[str]] = {}
    key = None
    for w in words[start:]:
        if w in keys:
            key = w
            out[key] = []
        elif key is not None:
            out[key].append(w)
    return out


def deck_quantities(commands: Iterable[Command], manifest: Mapping[str, Any]) -> list[tuple[str, Any, Command]]:
    """``(quantity, value, command)`` for everything the deck says that the manifest holds too (see the module
    docstring); the exact model's contact coefficients only where the deck uses the plugin."""
    m = _typed(manifest)
    exact = (m.model or "exact") == "exact"
    grain_types = {str(t) for t in (m.types.grain if m.types is not None and m.types.grain else ())}
    variables = Variables()
    out: list[tuple[str, Any, Command]] = []
    phase: str | None = None
    phase_run_seen = False
    for cmd in commands:
        if cmd.marker and cmd.marker.startswith("phase "):
            phase, phase_run_seen = cmd.marker.split()[1], False
            continue
        if not cmd.words:
            continue
        if cmd.name == "variable":
            variables.define(cmd.words)
            continue
        words = resolved_words(cmd, variables)
        if words is None:
            continue
        name = words[0]
        if name == "timestep" and len(words) > 1:
            out.append(("timestep", _num(words, 1, variables), cmd))
        elif name == "run" and phase and not phase_run_seen and len(words) > 1:
            phase_run_seen = True
            out.append((f"{phase}_steps", _num(words, 1, variables), cmd))
        elif name == "dump" and len(words) > 5 and words[1] == "avg":
            out.append(("dump_every_steps", _num(words, 4, variables), cmd))
            out.append(("dump_file", words[5], cmd))
        elif name == "pair_style" and exact and len(words) > 1 and words[1] == PLUGIN_PAIR:
            opts = list(words[2:])
            out.append(("limit_damping", "limit_damping" in opts, cmd))
            for key, default in (("wall_mass", "infinite"), ("torque", "physical")):
                out.append((key, opts[opts.index(key) + 1] if key in opts[:-1] else default, cmd))
        elif name == "pair_coeff" and exact and len(words) >= 8:
            out.extend((k, v, cmd) for k, v in _coefficients(words, 3, variables).items())
        elif (
            name == "set"
            and exact
            and len(words) >= 5
            and words[1] == "type"
            and words[2] in grain_types
            and words[3] in ("density", "density/disc")
        ):
            out.append(("density", _num(words, 4, variables), cmd))
        elif name == "fix" and len(words) > 4:
            style = words[3]
            if style == "gravity":
                out.append(("gravity", _num(words, 4, variables), cmd))
            elif style == "move" and words[4] == "wiggle" and len(words) > 8:
                period = _num(words, 8, variables)
                out.append(("amplitude", _num(words, 5, variables), cmd))
                out.append(("period", period, cmd))
                if period:
                    out.append(("frequency", 1.0 / period, cmd))
            elif style == FUSED_FIX:  # the fused fix: gravity, the flat walls and the drive in one command
                fused = _keyword_values(words, 4, _FUSED_KEYS)
                if fused.get("gravity"):
                    out.append(("gravity", to_float(fused["gravity"][0], variables), cmd))
                if exact and len(fused.get("flat", [])) >= 5:
                    out.extend((k, v, cmd) for k, v in _coefficients(["flat", *fused["flat"]], 1, variables).items())
                out.extend(_flat_walls(fused, variables, cmd, wiggle_at=2))
            elif style == PLUGIN_WALL and exact:
                out.extend((k, v, cmd) for k, v in _coefficients(words, 4, variables).items())
                out.extend(_flat_walls(_keyword_values(words, 9), variables, cmd, wiggle_at=1))
    return [(k, v, c) for k, v, c in out if v is not None or k.startswith(("xplane", "yplane"))]  # NULL planes


def _flat_walls(
    opts: dict[str, list[str]], variables: Variables, cmd: Command, wiggle_at: int
) -> list[tuple[str, Any, Command]]:
    """The planes, ``ymin`` and the drive (``wiggle [GROUP] dim A T``: A at ``wiggle_at``) of a wall keyword list."""
    out: list[tuple[str, Any, Command]] = []
    for plane in ("xplane", "yplane"):
        for side, word in zip(("lo", "hi"), opts.get(plane, []), strict=False):
            out.append((f"{plane}_{side}", None if word == "NULL" else to_float(word, variables), cmd))
    if opts.get("ymin"):
        out.append(("ymin", to_float(opts["ymin"][0], variables), cmd))
    wiggle = opts.get("wiggle", [])
    if len(wiggle) >= wiggle_at + 2:
        amp = to_float(wiggle[wiggle_at], variables)
        period = to_float(wiggle[wiggle_at + 1], variables)
        out.append(("amplitude", amp, cmd))
        out.append(("period", period, cmd))
        if period:
            out.append(("frequency", 1.0 / period, cmd))
    return out


def deck_mismatches(commands: Iterable[Command], manifest: Mapping[str, Any]) -> list[Mismatch]:
    """Every value of the manifest that the deck contradicts (empty for a deck without a manifest)."""
    if not manifest:
        return []
    found: list[Mismatch] = []
    seen: set[tuple[str, int]] = set()
    for quantity, value, cmd in deck_quantities(commands, manifest):
        for path in MANIFEST_PATHS[quantity]:
            want = _lookup(manifest, path)
            if want is _MISSING:
                continue
            if not _same(want, value) and (path, cmd.lineno) not in seen:
                seen.add((path, cmd.lineno))
                found.append(Mismatch(path, want, value, cmd))
    return found


def deck_of(rundir: Path, manifest: Mapping[str, Any]) -> Path | None:
    """The deck the manifest names (``files.deck``), if it is there."""
    name = _typed(manifest).deck_file
    path = Path(rundir) / name if name is not None else None
    return path if path is not None and path.is_file() else None


def check_deck(rundir: str | Path, manifest: Mapping[str, Any], deck: Path | None = None) -> None:
    """Raise a one-line :class:`UserError` if the run folder's deck contradicts its manifest.

    Parameters
    ----------
    rundir
        The run folder.
    manifest
        Its ``manifest.json`` (nothing is checked without one).
    deck
        The deck to compare (default: the manifest's ``files.deck``; none there: nothing to compare).
    """
    rundir = Path(rundir)
    deck = deck or deck_of(rundir, manifest)
    if not manifest or deck is None:
        return
    found = deck_mismatches(read_commands(deck), manifest)
    if found:
        others = list(dict.fromkeys(m.field for m in found[1:] if m.field != found[0].field))
        more = f" (also {', '.join(others[:3])}{', ...' if len(others) > 3 else ''})" if others else ""
        raise UserError(
            f"{rundir}: {found[0].text()}{more}: the two files disagree (edited after generate?); "
            f"regenerate the folder with `shakerdeck generate SPEC -o {rundir} --force`"
        )


def dump_mismatch(steps: Sequence[int], manifest: Mapping[str, Any], done: bool) -> str | None:
    """What is wrong with a dump of ``steps`` for this manifest (``None``: nothing, or nothing to compare).

    Every step must be one of the average phase's dump steps; with ``done`` every one of them must be there.
    """
    m = _typed(manifest)
    if m.phases is None or m.dump is None:
        return None
    first, steps_of, dump_every = m.phases.average_start_step, m.phases.average_steps, m.dump.every_steps
    if first is None or steps_of is None or dump_every is None:
        return None
    start, length, every = int(first), int(steps_of), int(dump_every)
    if every <= 0 or not steps:
        return None
    end = start + length
    expected = length // every + 1
    unique = sorted({int(s) for s in steps})
    foreign = [s for s in unique if s < start or s > end or (s - start) % every]
    where = f"the manifest's average phase is steps {start}..{end} every {every} ({expected} frames)"
    if foreign:
        return (
            f"holds steps {unique[0]}..{unique[-1]} ({len(unique)} frames, {len(foreign)} of them off its "
            f"steps, first {foreign[0]}) but {where}: the dump belongs to another run"
        )
    if done and len(unique) != expected:
        missing = sorted(set(range(start, end + 1, every)) - set(unique))
        return (
            f"holds {len(unique)} of the {expected} frames (steps {unique[0]}..{unique[-1]}, first missing "
            f"{missing[0]}) although the run is done ({where}): the dump was cut or replaced"
        )
    return None
