"""The lint rules: each a small function of the deck's facts, all registered in one table, :data:`RULES`.

A check yields ``(stmt, message)`` pairs (``stmt`` ``None`` for the deck as a whole); the runner adds the file,
line, rule name and severity. The rule list in ``docs/LINT_RULES.md`` is rendered from this table.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from shakerdeck.deck.parse import to_float
from shakerdeck.lint.contact_time import shortest_contact
from shakerdeck.lint.facts import DEFAULT_SKIN, DeckFacts, FixFact, Stmt, is_integrator, keyword
from shakerdeck.lint.finding import Severity
from shakerdeck.lint.material import PLUGIN_STYLE

Hit = tuple[Stmt | None, str]
Check = Callable[[DeckFacts], Iterator[Hit]]

ANALYZE_COLUMNS = ("id", "type", "x", "y", "z")
OUR_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")
DT_OVER_TC_MAX = 1.0 / 20.0
SKIN_OVER_RMAX_MIN = 0.1
# impact speed (per `units` style) when the deck has no `fix move wiggle` to estimate it from: 100 cm/s
DEFAULT_IMPACT_SPEED = {"cgs": 100.0, "si": 1.0}


@dataclass(frozen=True)
class Rule:
    """One lint rule: its name, severity, one-line doc and check (``None``: found by the engine parse)."""

    name: str
    severity: Severity
    doc: str
    check: Check | None


def _impact_speed(f: DeckFacts) -> float | None:
    """Relative speed of the hardest impacts: twice the drive's velocity amplitude, else a default per units."""
    return 2.0 * f.drive_speed if f.drive_speed > 0 else DEFAULT_IMPACT_SPEED.get(f.units)


# ------------------------------------------------------------------------------------------------------------
# geometry and integration


def _is_default_lattice(words: tuple[str, ...]) -> bool:
    return words[1:2] == ("none",) and to_float(words[2] if len(words) > 2 else "1") == 1.0


def check_units_box(f: DeckFacts) -> Iterator[Hit]:
    """Regions and moves in lattice units while a ``lattice`` other than the default ``none 1.0`` is in effect."""
    lattice: Stmt | None = None
    for s in f.stmts:
        if s.name == "lattice" and len(s.words) > 1:
            lattice = None if _is_default_lattice(s.words) else s
            continue
        if lattice is None or keyword(s.words, "units") is not None:
            continue
        where = f"`lattice` on line {lattice.cmd.lineno}"
        if s.name == "region" and len(s.words) > 2 and s.words[2] != "delete":
            yield s, (f"region {s.words[1]} is in lattice units, which the {where} scales; append `units box` "
                      "if its numbers are distances (or `units lattice` if the scaling is meant)")
        elif s.name == "fix" and s.words[3:4] == ("move",) and s.words[4:5] != ("variable",):
            yield s, (f"fix {s.words[1]} move is in lattice units, which the {where} scales; append "
                      "`units box` if its numbers are distances (or `units lattice` if the scaling is meant)")


def _overlapping(fix: FixFact, f: DeckFacts, wanted: Callable[[FixFact], bool]) -> Iterator[FixFact]:
    for other in fix.active_before:
        if wanted(other) and f.groups.overlap(fix.group, other.group):
            yield other


def check_move_integrated(f: DeckFacts) -> Iterator[Hit]:
    """Each ``fix move`` against the integrators in effect, and each integrator against the moves in effect."""
    for fix in f.fixes:
        if fix.style == "move":
            for other in _overlapping(fix, f, lambda o: is_integrator(o.style)):
                yield fix.stmt, (f"group {fix.group_name} moved by fix {fix.fid} is also integrated by fix "
                                 f"{other.fid} (line {other.stmt.cmd.lineno}); integrate only the other atoms, "
                                 f"e.g. `group free subtract all {fix.group_name}`")
        elif is_integrator(fix.style):
            for other in _overlapping(fix, f, lambda o: o.style == "move"):
                yield fix.stmt, (f"fix {fix.fid} {fix.style} integrates group {fix.group_name}, which fix "
                                 f"{other.fid} (line {other.stmt.cmd.lineno}) already moves; leave the moved "
                                 "atoms out")


def check_double_integration(f: DeckFacts) -> Iterator[Hit]:
    """Each integrator against the integrators in effect (LAMMPS only warns; every step moves the atoms twice)."""
    for fix in f.fixes:
        if not is_integrator(fix.style):
            continue
        for other in _overlapping(fix, f, lambda o: is_integrator(o.style)):
            yield fix.stmt, (f"fix {fix.fid} {fix.style} integrates atoms of group {fix.group_name} that fix "
                             f"{other.fid} {other.style} (line {other.stmt.cmd.lineno}, group {other.group_name}) "
                             "already integrates; integrate each atom once (`unfix` one, or split the groups "
                             "with `group ... subtract`)")


def check_enforce2d(f: DeckFacts) -> Iterator[Hit]:
    """A 2D deck needs ``fix enforce2d`` somewhere."""
    if f.dimension == 2 and not any(fix.style == "enforce2d" for fix in f.fixes):
        yield f.dimension_stmt, "2D deck without `fix ID all enforce2d`; add it after the integrator fixes"


# ------------------------------------------------------------------------------------------------------------
# communication and the plugin


def check_comm_vel(f: DeckFacts) -> Iterator[Hit]:
    """LAMMPS decks only: ghost velocities for granular contacts and moves; no LIGGGHTS ``communicate``."""
    if f.liggghts:
        return
    for s in f.named("communicate"):
        yield s, "`communicate` is LIGGGHTS syntax; LAMMPS needs `comm_modify vel yes`"
    first = f.needs_ghost_velocities()
    if first is not None and not f.ghost_velocities_on():
        yield first, "granular pair styles and fix move need ghost velocities: add `comm_modify vel yes`"


def check_plugin(f: DeckFacts) -> Iterator[Hit]:
    """Every ``plugin load`` names an existing file; one is loaded before the first plugin ``pair_style``."""
    loaded_at: int | None = 0 if f.plugin_on_path else None
    for s in f.named("plugin"):
        if s.words[1:2] == ("load",) and len(s.words) > 2:
            if f.path(s.words[2]).is_file():
                loaded_at = s.pos if loaded_at is None else loaded_at
            else:
                yield s, (f"plugin file {s.words[2]} does not exist; build it with `make dev` and give its path "
                          "(`shakerdeck plugin --path`)")
    first = next((s for s in f.named("pair_style") if PLUGIN_STYLE in s.words[1:]), None)
    if first is not None and (loaded_at is None or loaded_at > first.pos):
        yield first, (f"pair style {PLUGIN_STYLE} is a plugin but no `plugin load` comes before it (nor is "
                      "LAMMPS_PLUGIN_PATH set); add `plugin load <path to gran_hertz_viscoelasticplugin.so>` "
                      "(path: `shakerdeck plugin --path`)")


# ------------------------------------------------------------------------------------------------------------
# time step and neighbour lists


def check_timestep(f: DeckFacts) -> Iterator[Hit]:
    """dt ≤ t_c/20 for the shortest contact; Hertz contacts at twice the drive speed (or a default per ``units``)."""
    speed = _impact_speed(f)
    found = shortest_contact(f.particles, f.material, speed) if f.timestep is not None else None
    if found is None or f.timestep is None:
        return
    tc, where = found
    dt, stmt = f.timestep
    t, x = f.unit_names
    at = f" at {speed:.3g} {x}/{t}" if speed is not None else ""
    if dt > DT_OVER_TC_MAX * tc:
        yield stmt, (f"timestep {dt:g} {t} exceeds t_c/20 = {tc * DT_OVER_TC_MAX:.3g} {t} (shortest contact "
                     f"t_c = {tc:.3g} {t}{at}, {where} {x}); use about t_c/50 = {tc / 50:.3g} {t}")


def check_skin(f: DeckFacts) -> Iterator[Hit]:
    """skin ≥ 0.1 R_max; with ``check no``, travel between rebuilds at the impact speed ≤ skin/2."""
    pairs = f.named("pair_style")
    if not f.particles.rmax or not pairs:
        return
    rmax = max(f.particles.rmax.values())
    x = f.unit_names[1]
    value, stmt = f.skin or (DEFAULT_SKIN.get(f.units, DEFAULT_SKIN["lj"]), pairs[0])
    check, speed = f.neigh_check, _impact_speed(f)
    if value < SKIN_OVER_RMAX_MIN * rmax:
        what = f"neighbour skin {value:g} {x}" if f.skin else f"no `neighbor` command: the default skin {value:g} {x}"
        yield stmt, (f"{what} is below {SKIN_OVER_RMAX_MIN:g} x the largest radius {rmax:g} {x}; use "
                     f"`neighbor {0.3 * rmax:.3g} bin`")
    elif check is not None and not check.check and f.timestep is not None and speed is not None:
        travel = speed * f.timestep[0] * max(check.every, check.delay, 1)
        if travel > value / 2.0:
            yield check.stmt, (f"with `check no` grains move up to {travel:.3g} {x} between rebuilds, more than "
                               f"half the skin {value:g} {x}; use `check yes` or a larger skin")


# ------------------------------------------------------------------------------------------------------------
# dumps for `shakerdeck analyze`


def _dumps(f: DeckFacts, style: str) -> Iterator[Stmt]:
    """``dump ID GROUP STYLE N FILE ...`` commands whose style starts with ``style``."""
    for s in f.named("dump"):
        if len(s.words) >= 6 and s.words[3].startswith(style):
            yield s


def check_dump_atom(f: DeckFacts) -> Iterator[Hit]:
    """Every ``dump ... atom``."""
    for s in _dumps(f, "atom"):
        if s.words[3] in ("atom", "atom/gz", "atom/zstd", "atom/mpiio"):
            yield s, (f"dump {s.words[1]} style atom writes scaled coordinates; analyze needs `dump custom` "
                      f"with {' '.join(ANALYZE_COLUMNS)}")


def check_dump_columns(f: DeckFacts) -> Iterator[Hit]:
    """Columns of every ``dump custom`` (``xu`` counts as ``x``); the manifest's dump file must be written."""
    dump = f.manifest.get("dump") or {}
    ours_file = dump.get("file")
    ours_cols = tuple(dump.get("columns") or OUR_COLUMNS)
    seen_ours = False
    for s in _dumps(f, "custom"):
        cols = set(s.words[6:])
        cols |= {c[:-1] for c in cols if c in ("xu", "yu", "zu")}
        ours = ours_file is not None and s.words[5] == ours_file
        seen_ours = seen_ours or ours
        missing = [c for c in (ours_cols if ours else ANALYZE_COLUMNS) if c not in cols]
        if missing:
            yield s, (f"dump {s.words[1]} lacks column(s) {' '.join(missing)} that analyze needs"
                      f"{' (manifest dump)' if ours else ''}; add them")
    if ours_file and not seen_ours:
        yield None, f"the manifest names dump file {ours_file} but no `dump custom` writes it; add the averaging dump"


# ------------------------------------------------------------------------------------------------------------
# LIGGGHTS


def check_liggghts_comm(f: DeckFacts) -> Iterator[Hit]:
    """LIGGGHTS decks only: ghost velocities via ``communicate``, never ``comm_modify``."""
    if not f.liggghts:
        return
    for s in f.named("comm_modify"):
        yield s, "LIGGGHTS 3.8 has no comm_modify; use `communicate single vel yes`"
    first = f.needs_ghost_velocities()
    if first is not None and not f.ghost_velocities_on():
        yield first, "granular contacts (or fix move) need ghost velocities: add `communicate single vel yes`"


def check_liggghts_newton(f: DeckFacts) -> Iterator[Hit]:
    """LIGGGHTS decks only: a ``gran model`` pair style with shear history needs ``newton off``."""
    if not f.liggghts or f.newton_off:
        return
    for s in f.named("pair_style"):
        tangential = keyword(s.words, "tangential") or "history"
        if s.words[1:3] == ("gran", "model") and "history" in tangential and tangential != "no_history":
            yield s, ("LIGGGHTS history (shear) models need `newton off` before the box is created (or use "
                      "`tangential no_history`)")
            return


def check_liggghts_2d(f: DeckFacts) -> Iterator[Hit]:
    """LIGGGHTS 2D decks only: no ``insert*`` fixes."""
    if not f.liggghts or f.dimension != 2:
        return
    for fix in f.fixes:
        if fix.style.startswith("insert"):
            yield fix.stmt, (f"LIGGGHTS insertion fix {fix.style} refuses 2D; place the grains with read_data or "
                             "create_atoms")


ERROR, WARNING, INFO = Severity.ERROR, Severity.WARNING, Severity.INFO

RULES: dict[str, Rule] = {r.name: r for r in (
    Rule("double-integration", ERROR, "the same atoms time-integrated by two fixes at once (nve/sphere on `all` "
         "twice, or integrators on overlapping groups)", check_double_integration),
    Rule("move-integrated", ERROR, "a group moved by `fix move` that is also time-integrated (nve, nvt, rigid, "
         "...)", check_move_integrated),
    Rule("timestep", ERROR, "time step above t_c/20 for the shortest contact (radii from the data file or `set`)",
         check_timestep),
    Rule("plugin", ERROR, f"`{PLUGIN_STYLE}` used without `plugin load` (or LAMMPS_PLUGIN_PATH), or a "
         "`plugin load` of a missing file", check_plugin),
    Rule("comm-vel", ERROR, "granular pair style or `fix move` without `comm_modify vel yes`, or LIGGGHTS's "
         "`communicate` in a LAMMPS deck", check_comm_vel),
    Rule("liggghts-comm", ERROR, "LIGGGHTS deck without `communicate single vel yes`, or with LAMMPS's "
         "`comm_modify`", check_liggghts_comm),
    Rule("liggghts-newton", ERROR, "LIGGGHTS history (shear) model without `newton off`", check_liggghts_newton),
    Rule("liggghts-2d", ERROR, "LIGGGHTS insertion fix in a 2D deck (LIGGGHTS refuses it)", check_liggghts_2d),
    Rule("engine", ERROR, "the engine's own parse (LAMMPS `-skiprun`) failed; only with `--engine-check`", None),
    Rule("units-box", WARNING, "region or `fix move` without `units box` after a `lattice` command set a "
         "spacing (lattice units scale it)", check_units_box),
    Rule("skin", WARNING, "neighbour skin below 0.1 x the largest radius, or (with `check no`) below twice the "
         "distance grains move between rebuilds", check_skin),
    Rule("enforce2d", WARNING, "`dimension 2` without `fix enforce2d`", check_enforce2d),
    Rule("dump-atom", INFO, "`dump atom` (scaled coordinates): `shakerdeck analyze` needs `dump custom`",
         check_dump_atom),
    Rule("dump-columns", INFO, "`dump custom` lacking `id type x y z` that analyze needs (the manifest's dump: "
         "also `vx vy vz radius`), or the manifest's dump missing", check_dump_columns),
)}
