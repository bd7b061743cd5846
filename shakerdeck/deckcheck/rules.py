"""The lint rules: each a small function of the deck's facts, all registered in one table, :data:`RULES`.

A check yields ``(stmt, message)`` pairs (``stmt`` ``None`` for the deck as a whole), or ``(stmt, message,
severity)`` where a finding is milder than its rule's severity; the runner adds the file, line, rule name and
severity. Each rule carries a short *why* and the documentation it rests on; ``docs/LINT_RULES.md`` is rendered
from this table.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from shakerdeck.deck.parse import split_words
from shakerdeck.deckcheck.contact_time import shortest
from shakerdeck.deckcheck.facts import DEFAULT_SKIN, DeckFacts, FixFact, Stmt, enforces_2d, is_integrator, keyword
from shakerdeck.deckcheck.finding import Severity
from shakerdeck.deckcheck.insertion import Speed, template_refusal
from shakerdeck.deckcheck.material import PLUGIN_STYLE, number
from shakerdeck.deckcheck.side_effects import (
    carried_commands,
    deck_path,
    foreign_plugin,
    is_file,
    outside_writes,
    runs_code,
)
from shakerdeck.rundir.consistency import deck_mismatches
from shakerdeck.rundir.manifest import DumpBlock, Manifest

Hit = tuple[Stmt | None, str] | tuple[Stmt | None, str, Severity]
Check = Callable[[DeckFacts], Iterator[Hit]]

ANALYZE_COLUMNS = ("id", "type", "x", "y", "z")
OUR_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")
DT_OVER_TC_WARN = 1.0 / 20.0  # warn above t_c/20
DT_OVER_TC_ERROR = 1.0 / 5.0  # error above t_c/5: a contact resolved by fewer than 5 steps
# impact speed (per `units` style) when the deck tells none (no move, insertion velocity or gravity): 1 m/s
DEFAULT_IMPACT_SPEED = {"cgs": 100.0, "si": 1.0}
# regions whose arguments hold no distances (the lattice cannot scale them)
NO_DISTANCE_REGIONS = ("union", "intersect", "delete", "mesh/tet")


@dataclass(frozen=True)
class Rule:
    """One lint rule: name, severity, one-line doc, check (``None``: found by the engine parse), and for the
    docs page a short why and the documentation it rests on."""

    name: str
    severity: Severity
    doc: str
    check: Check | None
    why: str = ""
    source: str = ""


def _impact_speed(f: DeckFacts) -> Speed | None:
    """The deck's fastest approach (:meth:`DeckFacts.impact_speed`), else an assumed 1 m/s in cgs and si."""
    found = f.impact_speed()
    if found is not None:
        return found
    default = DEFAULT_IMPACT_SPEED.get(f.units)
    return Speed(default, "assumed (the deck tells no speed)") if default else None


# ------------------------------------------------------------------------------------------------------------
# geometry and integration


def _is_default_lattice(words: tuple[str, ...]) -> bool:
    return words[1:2] == ("none",) and number(words[2] if len(words) > 2 else "1") == 1.0


def _has_distances(words: tuple[str, ...]) -> bool:
    """Whether a region's arguments hold a distance the lattice would scale (not union/intersect, not all INF);
    an immediate expression (``$(xlo+0.5)``, box coordinates) is one."""
    if len(words) < 3 or words[2] in NO_DISTANCE_REGIONS:
        return False
    return any(number(w) is not None or w.startswith("$(") for w in words[3:])


def _box_unit_sizes(f: DeckFacts) -> bool:
    """Whether the deck gives grain sizes, which are always in box units (data file, ``set diameter``, ``fix pour
    diam``, particle templates)."""
    return bool(f.particles.rmin) or bool(f.templates)


def check_units_box(f: DeckFacts) -> Iterator[Hit]:
    """Granular decks only: regions and moves in lattice units while a ``lattice`` with a spacing is in effect.

    In a deck without grain sizes (LJ atoms on a lattice) lattice units are the deck's own length unit, as in
    LAMMPS's examples; a granular deck mixes them with box-unit sizes and walls.
    """
    if not f.granular or not _box_unit_sizes(f):
        return
    lattice: Stmt | None = None
    for s in f.stmts:
        if s.name == "lattice" and len(s.words) > 1:
            lattice = None if _is_default_lattice(s.words) else s
            continue
        if lattice is None or keyword(s.words, "units") is not None:
            continue
        where = f"`lattice` on line {lattice.cmd.lineno}"
        if s.name == "region" and _has_distances(s.words):
            yield (
                s,
                (
                    f"region {s.words[1]} is in lattice units, which the {where} scales, while the grain sizes "
                    "are in box units; append `units box` if its numbers are distances (or `units lattice` if "
                    "the scaling is meant)"
                ),
            )
        elif s.name == "fix" and s.words[3:4] == ("move",) and s.words[4:5] != ("variable",):
            yield (
                s,
                (
                    f"fix {s.words[1]} move is in lattice units, which the {where} scales, while the grain "
                    "sizes are in box units; append `units box` if its numbers are distances (or `units "
                    "lattice` if the scaling is meant)"
                ),
            )


def _overlapping(fix: FixFact, f: DeckFacts, wanted: Callable[[FixFact], bool]) -> Iterator[FixFact]:
    for other in fix.active_before:
        if wanted(other) and f.groups.overlap(fix.group, other.group):
            yield other


def _moves_over(fix: FixFact, f: DeckFacts, other: FixFact) -> bool:
    """Whether ``fix`` moves atoms that ``other`` integrates (``fix move``, or shaker/integrate's wiggle group)."""
    return fix.moved is not None and is_integrator(other.style) and bool(f.groups.overlap(fix.moved, other.group))


def check_move_integrated(f: DeckFacts) -> Iterator[Hit]:
    """Each ``fix move`` (or shaker/integrate ``wiggle`` group) against the integrators in effect, and each
    integrator against the moves in effect; shaker/integrate's wiggle group against its own group."""
    for fix in f.fixes:
        if fix.moved is not None:
            others = [o for o in fix.active_before if _moves_over(fix, f, o)]
            if fix.style != "move" and f.groups.overlap(fix.moved, fix.group):
                others.append(fix)
            for other in others:
                yield (
                    fix.stmt,
                    (
                        f"group {fix.moved_name} moved by fix {fix.fid} is also integrated by fix "
                        f"{other.fid} (line {other.stmt.cmd.lineno}); integrate only the other atoms, "
                        f"e.g. `group free subtract all {fix.moved_name}`"
                    ),
                )
        if is_integrator(fix.style):
            for other in fix.active_before:
                if other.moved is not None and f.groups.overlap(fix.group, other.moved):
                    yield (
                        fix.stmt,
                        (
                            f"fix {fix.fid} {fix.style} integrates group {fix.group_name}, which fix "
                            f"{other.fid} (line {other.stmt.cmd.lineno}) already moves; leave the moved "
                            "atoms out"
                        ),
                    )


def check_move_null(f: DeckFacts) -> Iterator[Hit]:
    """``fix move wiggle|linear`` with ``NULL`` for an axis the grains push along (x, y; z too in 3D): fix move
    integrates a NULL component from the force (as fix nve), it does not hold it."""
    if not f.granular:
        return
    axes = "xyz" if f.dimension == 3 else "xy"
    for fix in f.fixes:
        words = fix.stmt.words
        if fix.style != "move" or len(words) < 8 or words[4] not in ("wiggle", "linear"):
            continue
        null = [axis for axis, w in zip(axes, words[5:8], strict=False) if w == "NULL"]
        if null:
            hold = " ".join("0.0" if w == "NULL" and a in axes else w for a, w in zip("xyz", words[5:8], strict=True))
            yield (
                fix.stmt,
                (
                    f"fix {fix.fid} move {words[4]} leaves {', '.join(null)} NULL: fix move integrates a NULL "
                    f"component from the force, so the grains push group {fix.group_name} off along "
                    f"{', '.join(null)}; hold it with 0.0 (`{words[4]} {hold}`)"
                ),
            )


def check_double_integration(f: DeckFacts) -> Iterator[Hit]:
    """Each integrator against the integrators in effect (LAMMPS only warns; every step moves the atoms twice)."""
    for fix in f.fixes:
        if not is_integrator(fix.style):
            continue
        for other in _overlapping(fix, f, lambda o: is_integrator(o.style)):
            yield (
                fix.stmt,
                (
                    f"fix {fix.fid} {fix.style} integrates atoms of group {fix.group_name} that fix "
                    f"{other.fid} {other.style} (line {other.stmt.cmd.lineno}, group {other.group_name}) "
                    "already integrates; integrate each atom once (`unfix` one, or split the groups "
                    "with `group ... subtract`)"
                ),
            )


def check_enforce2d(f: DeckFacts) -> Iterator[Hit]:
    """A 2D granular deck needs ``fix enforce2d`` somewhere (point particles with in-plane forces stay put)."""
    if f.dimension == 2 and f.granular and not any(enforces_2d(fix.style) for fix in f.fixes):
        yield (
            f.dimension_stmt,
            (
                "2D granular deck without `fix ID all enforce2d`; add it after the integrator fixes "
                "so that grains stay in the plane"
            ),
        )


# ------------------------------------------------------------------------------------------------------------
# communication and the plugin


def check_comm_vel(f: DeckFacts) -> Iterator[Hit]:
    """LAMMPS decks only: ghost velocities for granular pair styles and walls; no ``communicate``."""
    if f.liggghts:
        return
    for s in f.named("communicate"):
        yield (
            s,
            (
                "`communicate` is not a LAMMPS command (LAMMPS replaced it by `comm_modify` in 2014; LIGGGHTS "
                "keeps it); write `comm_modify vel yes`"
            ),
        )
    first = f.needs_ghost_velocities()
    if first is not None and not f.ghost_velocities_on():
        yield first, ("granular pair styles and granular walls read ghost-atom velocities: add `comm_modify vel yes`")


def check_plugin(f: DeckFacts) -> Iterator[Hit]:
    """Every ``plugin load`` names an existing file; one is loaded before the first plugin ``pair_style``."""
    loaded_at: int | None = 0 if f.plugin_on_path else None
    for s in f.named("plugin"):
        if s.words[1:2] == ("load",) and len(s.words) > 2:
            if f.path(s.words[2]).is_file():
                loaded_at = s.pos if loaded_at is None else loaded_at
            else:
                yield (
                    s,
                    (
                        f"plugin file {s.words[2]} does not exist; build it with `make dev` and give its path "
                        "(`shakerdeck plugin --path`)"
                    ),
                )
    first = next((s for s in f.named("pair_style") if PLUGIN_STYLE in s.words[1:]), None)
    if first is not None and (loaded_at is None or loaded_at > first.pos):
        yield (
            first,
            (
                f"pair style {PLUGIN_STYLE} is a plugin but no `plugin load` comes before it (nor is "
                "LAMMPS_PLUGIN_PATH set); add `plugin load <path to gran_hertz_viscoelasticplugin.so>` "
                "(path: `shakerdeck plugin --path`)"
            ),
        )


# ------------------------------------------------------------------------------------------------------------
# time step and neighbour lists


def check_timestep(f: DeckFacts) -> Iterator[Hit]:
    """dt against the shortest contact: warning above t_c/20, error above t_c/5 (under 5 steps per contact;
    velocity Verlet itself turns unstable at ω dt = 2, dt ≈ 0.64 t_c for a Hooke contact)."""
    if f.timestep is None:
        return
    speed = _impact_speed(f)
    found = shortest(f.particles, f.material, speed.value if speed else None, f.heavy_types())
    if found is None:
        return
    dt, stmt = f.timestep
    if not dt > 0 or dt <= DT_OVER_TC_WARN * found.tc:
        return
    t, x = f.unit_names
    law = (
        "Hooke, π √(m_eff/kn), the same at any speed"
        if found.law == "hooke"
        else f"Hertz at {speed.value:.3g} {x}/{t}, {speed.source}"
        if speed
        else "Hertz"
    )
    steps = found.tc / dt
    sev = Severity.ERROR if dt > DT_OVER_TC_ERROR * found.tc else Severity.WARNING
    limit = "t_c/5: a contact lasts under 5 steps" if sev is Severity.ERROR else "t_c/20"
    yield (
        stmt,
        (
            f"timestep {dt:g} {t} exceeds {limit} (shortest contact t_c = {found.tc:.3g} {t}, "
            f"{steps:.3g} steps; {found.where} {x}; {law}); use about t_c/50 = {found.tc / 50:.3g} {t}"
        ),
        sev,
    )


def check_skin(f: DeckFacts) -> Iterator[Hit]:
    """Travel between neighbour-list checks (``every``/``delay``, all of them with ``check no``) at the impact
    speed ≤ skin/2 (LAMMPS rebuilds once an atom moved half the skin, but only when it checks)."""
    if not f.granular or f.timestep is None:
        return
    speed = f.impact_speed()
    if speed is None:
        return
    x = f.unit_names[1]
    value, stmt = f.skin or (DEFAULT_SKIN.get(f.units, DEFAULT_SKIN["lj"]), None)
    check = f.neigh_check
    steps = max(check.every, check.delay, 1) if check is not None else 1
    travel = speed.value * f.timestep[0] * steps
    if travel > value / 2.0:
        what = f"neighbour skin {value:g} {x}" if f.skin else f"the default skin {value:g} {x}"
        yield (
            (check.stmt if check is not None else stmt),
            (
                f"grains move up to {travel:.3g} {x} ({speed.source}) in the {steps} step(s) between neighbour-list "
                f"checks, more than half the {what}; check more often (`neigh_modify delay 0 every 1 check yes`) "
                "or enlarge the skin"
            ),
        )


# ------------------------------------------------------------------------------------------------------------
# includes, variables


def check_include(f: DeckFacts) -> Iterator[Hit]:
    """Every ``include`` names a readable file (the rest of the deck is linted either way)."""
    for stmt, path, why in f.missing_includes:
        yield (
            stmt,
            (
                f"`include {stmt.words[1]}` looked for {path}: {why}; the commands in it were not checked "
                "(LAMMPS reads include paths from its working directory, the deck's folder here)"
            ),
        )


def check_encoding(f: DeckFacts) -> Iterator[Hit]:
    """Deck files (the deck and what it includes) that are not UTF-8: read as Latin-1, on the first such line."""
    from shakerdeck.deck.parse import Command
    from shakerdeck.deckcheck.sandbox import first_bad_line

    for file in dict.fromkeys(c.file for c in f.commands):
        try:
            data = file.read_bytes()
            data.decode("utf-8")
        except UnicodeDecodeError:
            line = first_bad_line(data)
            yield (
                Stmt(0, Command(file, line, "", ()), ()),
                ("the file is not UTF-8 (a byte on this line is not); read as Latin-1"),
            )
        except OSError:
            continue


def check_undefined_variable(f: DeckFacts) -> Iterator[Hit]:
    """Every ``$x``/``${x}`` (and ``v_x`` inside ``$(...)``) is defined before the line that uses it; after an
    ``include`` that could not be read a variable is unknown rather than undefined (a warning naming it)."""
    seen: set[str] = set()
    for stmt, name, inc in f.unknown:
        if name in seen:
            continue
        seen.add(name)
        yield (
            stmt,
            (
                f"variable {name} is not defined before this line unless `include {inc.words[1]}` (line "
                f"{inc.cmd.lineno}, not read) defines it: check that include first"
            ),
            Severity.WARNING,
        )
    for stmt, name in f.undefined:
        if name in seen:
            continue
        seen.add(name)
        yield (
            stmt,
            (
                f"variable {name} is used but not defined before this line (by `variable`, a loop or "
                f"`-var {name} VALUE` on the command line); {'LIGGGHTS' if f.liggghts else 'LAMMPS'} stops "
                'with "Substitution for illegal variable"'
            ),
        )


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
            yield (
                s,
                (
                    f"dump {s.words[1]} style atom writes scaled coordinates; analyze needs `dump custom` "
                    f"with {' '.join(ANALYZE_COLUMNS)}"
                ),
            )


def check_dump_columns(f: DeckFacts) -> Iterator[Hit]:
    """Columns of every ``dump custom`` (``xu`` counts as ``x``); the manifest's dump file must be written."""
    dump = Manifest.from_json(dict(f.manifest)).dump or DumpBlock()
    ours_file = dump.file
    ours_cols = tuple(dump.columns or OUR_COLUMNS)
    seen_ours = False
    for s in _dumps(f, "custom"):
        cols = set(s.words[6:])
        cols |= {c[:-1] for c in cols if c in ("xu", "yu", "zu")}
        ours = ours_file is not None and s.words[5] == ours_file
        seen_ours = seen_ours or ours
        missing = [c for c in (ours_cols if ours else ANALYZE_COLUMNS) if c not in cols]
        if missing:
            yield (
                s,
                (
                    f"dump {s.words[1]} lacks column(s) {' '.join(missing)} that analyze needs"
                    f"{' (manifest dump)' if ours else ''}; add them"
                ),
            )
    if ours_file and not seen_ours:
        yield None, f"the manifest names dump file {ours_file} but no `dump custom` writes it; add the averaging dump"


def check_manifest(f: DeckFacts) -> Iterator[Hit]:
    """A run folder's manifest against its deck (:mod:`shakerdeck.rundir.consistency`)."""
    stmts = {(s.cmd.file, s.cmd.lineno): s for s in f.stmts}
    for m in deck_mismatches(f.commands, f.manifest):
        stmt = stmts.get((m.command.file, m.command.lineno)) if m.command else None
        yield (
            stmt,
            (
                f"{m.text()}: the run would use the deck's value and label it with the manifest's; "
                f"regenerate the folder with `shakerdeck generate SPEC -o {f.deck.parent} --force`"
            ),
        )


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
        yield first, "granular contacts and walls need ghost velocities: add `communicate single vel yes`"


def check_liggghts_newton(f: DeckFacts) -> Iterator[Hit]:
    """LIGGGHTS decks only: a ``gran model`` pair style with shear history needs ``newton off``."""
    if not f.liggghts or f.newton_off:
        return
    for s in f.named("pair_style"):
        tangential = keyword(s.words, "tangential") or "history"
        if s.words[1:3] == ("gran", "model") and "history" in tangential and tangential != "no_history":
            yield (
                s,
                (
                    "LIGGGHTS history (shear) models need `newton off` before the box is created (or use "
                    "`tangential no_history`)"
                ),
            )
            return


def check_liggghts_2d(f: DeckFacts) -> Iterator[Hit]:
    """LIGGGHTS 2D decks only: no ``insert*`` fixes."""
    if not f.liggghts or f.dimension != 2:
        return
    for fix in f.fixes:
        if fix.style.startswith("insert"):
            yield (
                fix.stmt,
                (f"LIGGGHTS insertion fix {fix.style} refuses 2D; place the grains with read_data or create_atoms"),
            )


# youngsModulus bounds LIGGGHTS enforces per `units` (src/global_properties.cpp: createYoungsModulus)
LIGGGHTS_Y_MIN = {"si": 5e6, "cgs": 5e7}
LIGGGHTS_Y_MAX = {"si": 1e9, "cgs": 1e10}


def check_liggghts_refusals(f: DeckFacts) -> Iterator[Hit]:
    """LIGGGHTS decks only: what LIGGGHTS-PUBLIC 3.8's source refuses (``pair gran`` with ``units metal|real``;
    poissonsRatio outside [0, 0.5]; youngsModulus outside its bounds for si/cgs without ``soft_particles`` /
    ``hard_particles``) or warns about (``neigh_modify delay`` ≠ 0 with a granular pair style)."""
    if not f.liggghts:
        return
    gran = [s for s in f.named("pair_style") if s.words[1:2] == ("gran",)]
    if gran and f.units in ("metal", "real"):
        yield (
            gran[0],
            (
                f'LIGGGHTS refuses pair gran with `units {f.units}` ("Cannot use a non-consistent unit '
                'system with pair gran. Please use si,cgs or lj.")'
            ),
        )
    for s in f.named("fix"):
        if s.words[3:4] == ("particletemplate/sphere",):
            bad = template_refusal(s.words)
            if bad:
                yield (
                    s,
                    (
                        f'LIGGGHTS-PUBLIC refuses `{bad}` in particletemplate/sphere ("invalid radius random '
                        'style"): only `constant` radii and densities'
                    ),
                )
            continue
        if s.words[3:5] not in (("property/global", "poissonsRatio"), ("property/global", "youngsModulus")):
            continue
        vals = [number(w, f.variables) for w in s.words[6:]]
        nums = [v for v in vals if v is not None]
        if s.words[4] == "poissonsRatio":
            out_of_range = [v for v in nums if v < 0 or v > 0.5]
            if out_of_range:
                yield s, f'LIGGGHTS refuses poissonsRatio {out_of_range[0]:g} ("0 <= poissonsRatio <= 0.5 required")'
            continue
        lo, hi = LIGGGHTS_Y_MIN.get(f.units), LIGGGHTS_Y_MAX.get(f.units)
        if lo is not None and not f.soft_particles and any(v < lo for v in nums):
            yield (
                s,
                (
                    f"LIGGGHTS refuses youngsModulus below {lo:g} in {f.units} units unless `soft_particles "
                    "yes` comes first"
                ),
            )
        elif hi is not None and not f.hard_particles and any(v > hi for v in nums):
            yield (
                s,
                (
                    f"LIGGGHTS refuses youngsModulus above {hi:g} in {f.units} units unless `hard_particles "
                    "yes` comes first"
                ),
            )
    check = f.neigh_check
    if gran and check is not None and check.delay != 0:
        yield (
            check.stmt,
            (
                "LIGGGHTS warns \"It is heavily recommended to use 'neigh_modify delay 0' with "
                'granular pair styles": contacts can be missed between rebuilds'
            ),
            Severity.WARNING,
        )


# ------------------------------------------------------------------------------------------------------------
# side effects


def check_side_effects(f: DeckFacts) -> Iterator[Hit]:
    """Commands that do more than simulate: run code (``shell``, ``python``, ...) or write outside the deck's
    folder (an absolute, ``~`` or ``..`` path in an output file)."""
    for s in f.stmts:
        lib = foreign_plugin(s.words)
        if lib is not None and is_file(deck_path(lib, f.deck.parent)):  # a missing one: the `plugin` rule
            yield (
                s,
                (
                    f"`plugin load {lib}` loads compiled code other than shakerdeck's plugin: it runs with the "
                    "user's rights (--engine-check never loads it)"
                ),
            )
        for words in [s.words, *(split_words(c) for c in carried_commands(s.words))]:
            if not words:
                continue
            name = words[0] if words is s.words else f"{s.name} ... {words[0]}"
            why = runs_code(words)
            if why:
                yield (
                    s,
                    (
                        f"`{name}` {why}: the deck does more than simulate; read what it runs before running "
                        "it (--engine-check never runs it)"
                    ),
                )
            paths = outside_writes(words, f.deck.resolve().parent)
            if paths:
                yield (
                    s,
                    (
                        f"`{name}` writes {', '.join(paths)}, outside the deck's folder: a deck that writes "
                        "elsewhere can overwrite any file its user may write"
                    ),
                )


ERROR, WARNING, INFO = Severity.ERROR, Severity.WARNING, Severity.INFO
LAMMPS_DOC = "https://docs.lammps.org/"
LIGGGHTS_DOC = "https://www.cfdem.com/media/DEM/docu/"

RULES: dict[str, Rule] = {
    r.name: r
    for r in (
        Rule(
            "move-null",
            WARNING,
            "granular decks: `fix move wiggle|linear` with NULL for x or y (or z in 3D)",
            check_move_null,
            "a NULL component of fix move is time-integrated from the force, not held: grains push the moved wall "
            "particles off along it (a 3D slab with rough plates lost ~40 wall particles in 1500 steps with a NULL "
            "z); in 2D a NULL z is harmless",
            f"{LAMMPS_DOC}fix_move.html (NULL components are time-integrated, like fix nve)",
        ),
        Rule(
            "double-integration",
            ERROR,
            "the same atoms time-integrated by two fixes at once (nve/sphere on `all` "
            "twice, or integrators on overlapping groups)",
            check_double_integration,
            "each integrator advances positions every step, so doubly integrated atoms move twice as far",
            f"{LAMMPS_DOC}fix_nve_sphere.html, {LAMMPS_DOC}Howto_thermostat.html (one integrator per atom)",
        ),
        Rule(
            "move-integrated",
            ERROR,
            "a group moved by `fix move` that is also time-integrated (nve, nvt, rigid, ...)",
            check_move_integrated,
            "fix move sets positions and velocities itself; an integrator on the same atoms fights it",
            f'{LAMMPS_DOC}fix_move.html ("do not use a time integration fix on the same atoms")',
        ),
        Rule(
            "timestep",
            ERROR,
            "time step above t_c/20 for the shortest contact (warning; error above t_c/5) - "
            "radii and densities from data files, `create_atoms`/`set`, `fix pour`, LIGGGHTS particle templates; "
            "only type pairs that can meet",
            check_timestep,
            "a contact must span many steps to be integrated accurately; Hooke's t_c = π √(m_eff/kn) is the same "
            "at any speed, Hertz's shortens with the impact speed (fix move, velocity, insertion velocity, free "
            "fall); frozen or moved partners are infinitely heavy",
            f"{LAMMPS_DOC}pair_gran.html, {LAMMPS_DOC}pair_granular.html, {LAMMPS_DOC}fix_pour.html (defaults "
            f"diam 1, dens 1), {LAMMPS_DOC}set.html, {LIGGGHTS_DOC}fix_particletemplate_sphere.html",
        ),
        Rule(
            "plugin",
            ERROR,
            f"`{PLUGIN_STYLE}` used without `plugin load` (or LAMMPS_PLUGIN_PATH), or a "
            "`plugin load` of a missing file",
            check_plugin,
            "LAMMPS knows the style only once the plugin is loaded",
            f"{LAMMPS_DOC}plugin.html",
        ),
        Rule(
            "comm-vel",
            ERROR,
            "granular pair style or granular wall without `comm_modify vel yes`, or the removed "
            "`communicate` command in a LAMMPS deck",
            check_comm_vel,
            'granular forces use ghost-atom velocities (LAMMPS stops: "Pair granular requires ghost atoms store '
            'velocity"); fix move needs none; `communicate` was replaced by comm_modify',
            f"{LAMMPS_DOC}comm_modify.html, {LAMMPS_DOC}pair_granular.html (restrictions)",
        ),
        Rule(
            "liggghts-comm",
            ERROR,
            "LIGGGHTS deck without `communicate single vel yes`, or with LAMMPS's `comm_modify`",
            check_liggghts_comm,
            "LIGGGHTS's pair gran also needs ghost velocities and has no comm_modify",
            f"{LIGGGHTS_DOC}communicate.html, LIGGGHTS-PUBLIC src/pair_gran.cpp (init_style)",
        ),
        Rule(
            "liggghts-newton",
            ERROR,
            "LIGGGHTS history (shear) model without `newton off`",
            check_liggghts_newton,
            "LIGGGHTS's contact history needs newton off",
            f"{LIGGGHTS_DOC}pair_gran.html (restrictions)",
        ),
        Rule(
            "liggghts-2d",
            ERROR,
            "LIGGGHTS insertion fix in a 2D deck (LIGGGHTS refuses it)",
            check_liggghts_2d,
            "LIGGGHTS's insertion fixes are 3D only",
            f"{LIGGGHTS_DOC}fix_insert_pack.html (restrictions)",
        ),
        Rule(
            "liggghts-refusals",
            ERROR,
            "what LIGGGHTS refuses: pair gran with `units metal|real`, poissonsRatio "
            "outside [0, 0.5], youngsModulus out of bounds in si/cgs, particle templates with non-constant radius or "
            "density; warning: `neigh_modify delay` ≠ 0 with pair gran",
            check_liggghts_refusals,
            "LIGGGHTS stops on these (or, for the delay, warns) before the first step",
            "LIGGGHTS-PUBLIC src/pair_gran.cpp (init_style), src/global_properties.cpp (createYoungsModulus, "
            "createPoissonsRatio), src/fix_template_sphere.cpp",
        ),
        Rule(
            "include",
            WARNING,
            "an `include` whose file is missing or unreadable (the rest of the deck is still linted)",
            check_include,
            "the engine stops at that line; what the file holds cannot be checked",
            f"{LAMMPS_DOC}include.html",
        ),
        Rule(
            "encoding",
            INFO,
            "a deck file (or a file it includes) that is not UTF-8: read as Latin-1",
            check_encoding,
            "LAMMPS reads bytes and only compares ASCII words, so a Latin-1 comment is harmless to it; the linter "
            "reads such a file as Latin-1 instead of failing on it",
            f"{LAMMPS_DOC}Commands_parse.html",
        ),
        Rule(
            "undefined-variable",
            ERROR,
            "`$x`/`${x}` (or `v_x` in `$(...)`) used before any `variable`, loop or "
            "`-var NAME VALUE` defines it (a warning after an `include` that could not be read, which may define it)",
            check_undefined_variable,
            "the engine substitutes variables as it reads each line and stops on an unknown one; quoted text is "
            "substituted later and not checked",
            f"{LAMMPS_DOC}Commands_parse.html, {LAMMPS_DOC}variable.html, {LAMMPS_DOC}Run_options.html (-var)",
        ),
        Rule(
            "engine",
            ERROR,
            "the engine's own parse (LAMMPS `-skiprun`, LIGGGHTS `run 0`) failed; only with "
            "`--engine-check`, which runs a scratch copy that cannot run code or write outside it (`shell`, `python`, "
            "foreign plugins commented out, outside paths redirected into the scratch folder, a `processors` grid "
            "run on one rank: info findings)",
            None,
            "the engine is the final word on syntax; a style missing from the installed build (LIGGGHTS: also a "
            "contact model, primitive wall or mesh module) is reported as a build limitation, a near miss of an "
            "installed one as an error. `-skiprun` still executes every command but run/minimize, so the copy is made "
            "harmless first: a linter is the tool one points at a deck one does not trust. The copy of the deck's "
            "folder sits as deep in the scratch folder as its `..` paths climb, so they keep working; LIGGGHTS runs "
            "unbuffered, so its ERROR line survives an abort on one rank",
            f"{LAMMPS_DOC}Run_options.html (-skiprun)",
        ),
        Rule(
            "units-box",
            WARNING,
            "granular decks: region or `fix move` without `units box` after a `lattice` "
            "command set a spacing (lattice units scale it, grain sizes are in box units)",
            check_units_box,
            "regions and moves default to lattice units; in a granular deck whose sizes and walls are box units "
            "that is rarely meant. Not for union/intersect regions (no distances) nor for decks without grain "
            "sizes, where the lattice is the deck's length unit",
            f"{LAMMPS_DOC}region.html (units keyword), {LAMMPS_DOC}fix_move.html, {LAMMPS_DOC}lattice.html",
        ),
        Rule(
            "skin",
            WARNING,
            "granular decks: grains move more than half the neighbour skin between two neighbour-"
            "list checks (`neigh_modify every/delay`, or `check no`) at the impact speed",
            check_skin,
            "LAMMPS rebuilds the lists once an atom moved half the skin, but only when it checks; a small skin "
            "with frequent checks only costs speed",
            f"{LAMMPS_DOC}neighbor.html, {LAMMPS_DOC}neigh_modify.html",
        ),
        Rule(
            "enforce2d",
            WARNING,
            "granular `dimension 2` deck without `fix enforce2d`",
            check_enforce2d,
            "enforce2d zeroes z forces and velocities so that grains stay in the plane; point particles with "
            "in-plane pair forces stay there anyway",
            f"{LAMMPS_DOC}fix_enforce2d.html, {LAMMPS_DOC}Howto_2d.html",
        ),
        Rule(
            "side-effects",
            WARNING,
            "a command that runs code (`shell`, `python`, Python styles, `plugin load` of "
            "another plugin, other programs: MDI, i-PI, MESSAGE, PLUMED, Colvars, KIM), also carried by `if`, `run "
            "every` or `partition`, or that writes a file outside the deck's folder (absolute, `~` or `..` path in "
            "`log`, `dump`, `write_*`, `restart`, `info`, `balance`, `print`/`fix ... file`)",
            check_side_effects,
            "a deck is a program: LAMMPS runs `shell` and `python` with the user's rights, and an output path can "
            "name any file; one looks at such lines before running a deck one did not write",
            f"{LAMMPS_DOC}shell.html, {LAMMPS_DOC}python.html, {LAMMPS_DOC}plugin.html, {LAMMPS_DOC}print.html, "
            f"{LAMMPS_DOC}dump.html, {LAMMPS_DOC}log.html",
        ),
        Rule(
            "dump-atom",
            INFO,
            "`dump atom` (scaled coordinates): `shakerdeck analyze` needs `dump custom`",
            check_dump_atom,
            "analyze reads unscaled x y z",
            f"{LAMMPS_DOC}dump.html",
        ),
        Rule(
            "dump-columns",
            INFO,
            "`dump custom` lacking `id type x y z` that analyze needs (the manifest's dump: "
            "also `vx vy vz radius`), or the manifest's dump missing",
            check_dump_columns,
            "analyze needs these columns",
            "docs/CONTRACTS.md (dump columns)",
        ),
        Rule(
            "manifest",
            ERROR,
            "a run folder's manifest.json disagrees with its deck (contact coefficients, flat "
            "walls, drive, time step, gravity, phases, the analysis dump)",
            check_manifest,
            "LAMMPS runs the deck while the reference engine and analyze read the manifest: a manifest edited after "
            "generate makes one physics run and another be reported",
            "docs/CONTRACTS.md (Consistency between a folder's files)",
        ),
    )
}
