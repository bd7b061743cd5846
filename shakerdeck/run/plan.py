"""A deck read for execution: its commands, its system block and its ``run N`` commands, and the actions
(command lines and chunks of ``run n``) that a driver executes, fresh or from a restart point.

Every ``run N`` of the deck becomes chunks of ``run n`` (one drive cycle each by default) with restart files
at chunk boundaries. On resume the deck's system block (``# shakerdeck:system-begin``/``-end``) is replaced
by ``read_restart``, finished runs are skipped and the current one is shortened.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.deck.parse import Command, Variables, read_commands, resolved_words
from shakerdeck.errors import UserError
from shakerdeck.plugins import STYLE as PLUGIN_STYLE
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.dumps import FINAL_DUMP, continuation_name, continued_binary, deck_dumps
from shakerdeck.rundir.restarts import RESTART_DIR, RestartPoint

#: commands that change the atoms' state or write files about it; on resume those before the restart point
#: already took effect (their result is in the restart file) and are not repeated
STATE_COMMANDS = frozenset(
    {
        "velocity",
        "set",
        "displace_atoms",
        "create_atoms",
        "delete_atoms",
        "change_box",
        "reset_timestep",
        "read_data",
        "read_dump",
        "create_box",
        "write_data",
        "write_restart",
        "write_dump",
        "write_coeff",
        "minimize",
        "replicate",
        "read_restart",
        "create_particles",
    }
)
#: settings inside the system block that restart files do not (reliably) carry; on resume they are issued
#: again, before ``read_restart``
SYSTEM_SETTINGS = frozenset(
    {
        "comm_modify",
        "communicate",
        "comm_style",
        "newton",
        "atom_modify",
        "processors",
        "package",
        "suffix",
        "plugin",
        "neighbor",
        "neigh_modify",
    }
)
UNSUPPORTED = frozenset({"label", "jump", "next", "clear", "rerun", "loop"})


@dataclass(frozen=True)
class RunCmd:
    """One ``run N`` of the deck."""

    index: int  # position among the deck's runs
    position: int  # index into Plan.commands
    nsteps: int
    phase: str | None


@dataclass
class Plan:
    """A deck read for execution."""

    deck: Path
    commands: list[Command]
    runs: list[RunCmd]
    system: tuple[int, int] | None  # indices of the begin and end markers
    sha256: str
    atom_style: str = "atomic"
    dimension: int = 3

    @property
    def total_steps(self) -> int:
        """Steps of all runs together."""
        return sum(r.nsteps for r in self.runs)

    def steps_before(self, run_index: int) -> int:
        """Steps of the runs before run ``run_index``."""
        return sum(r.nsteps for r in self.runs[:run_index])

    @property
    def sphere(self) -> bool:
        """Whether atoms carry radius and angular velocity."""
        return any(s in self.atom_style for s in ("sphere", "granular", "bpm/sphere"))


def read_plan(deck: Path) -> Plan:
    """Read ``deck`` and find its system block and runs.

    Raises
    ------
    UserError
        For constructs the engine cannot chunk (``jump`` loops, ``run`` with keywords or an unknown length).
    """
    commands = read_commands(deck)
    variables = Variables()
    runs: list[RunCmd] = []
    begin = end = None
    phase: str | None = None
    atom_style = "atomic"
    dimension = 3
    for pos, cmd in enumerate(commands):
        if cmd.marker:
            if cmd.marker == "system-begin":
                begin = pos
            elif cmd.marker == "system-end":
                end = pos
            elif cmd.marker.startswith("phase"):
                phase = cmd.marker.split()[1] if len(cmd.marker.split()) > 1 else None
            continue
        if not cmd.words:
            continue
        if cmd.name == "variable":
            words = resolved_words(cmd, variables) or cmd.words
            variables.define(words)
        elif cmd.name == "atom_style" and len(cmd.words) > 1:
            atom_style = " ".join(cmd.words[1:])
        elif cmd.name == "dimension" and len(cmd.words) > 1 and cmd.words[1] in ("2", "3"):
            dimension = int(cmd.words[1])
        elif cmd.name in UNSUPPORTED:
            raise UserError(
                f"{cmd.where}: `{cmd.name}` is not supported by shakerdeck run (it chunks every run); "
                "unroll the loop or run the deck with lmp directly"
            )
        elif cmd.name == "run":
            resolved = resolved_words(cmd, variables)
            if resolved is None or len(resolved) < 2:
                raise UserError(
                    f"{cmd.where}: cannot work out the length of `{cmd.text}`; "
                    "use a number or a variable defined earlier in the deck"
                )
            if len(resolved) > 2:
                raise UserError(
                    f"{cmd.where}: `run` with keywords ({' '.join(resolved[2:])}) is not supported by "
                    "shakerdeck run; use a plain `run N`"
                )
            try:
                nsteps = int(float(resolved[1]))
            except ValueError:
                raise UserError(f"{cmd.where}: run length {resolved[1]!r} is not a number") from None
            if nsteps < 0:
                raise UserError(f"{cmd.where}: run length {nsteps} is negative")
            runs.append(RunCmd(len(runs), pos, nsteps, phase))
    system = None
    if begin is not None and end is not None and begin < end:
        system = (begin, end)
    elif begin is not None or end is not None:
        raise UserError(
            f"{deck}: the `# shakerdeck:system-begin` and `# shakerdeck:system-end` markers must "
            "come as a pair, begin before end"
        )
    sha = hashlib.sha256(b"".join(c.text.encode() + b"\n" for c in commands)).hexdigest()
    return Plan(deck, commands, runs, system, sha, atom_style, dimension)


@dataclass(frozen=True)
class Chunk:
    """``run nsteps`` of run ``run_index``, reaching ``offset_end`` steps of that run."""

    run_index: int
    nsteps: int
    offset_end: int
    restart: bool
    phase: str | None


Action = str | Chunk  # a command line or a chunk


def chunk_sizes(nsteps: int, chunk: int, start: int = 0) -> Iterator[tuple[int, int]]:
    """``(n, offset_end)`` of the chunks of a run of ``nsteps``, beginning at ``start`` steps done."""
    done = start
    while done < nsteps:
        n = min(chunk, nsteps - done)
        done += n
        yield n, done


def build_actions(plan: Plan, settings: Settings, resume: RestartPoint | None) -> list[Action]:
    """The command lines and chunks to execute (fresh or from ``resume``)."""
    actions: list[Action] = []
    past_end = -1  # commands at positions < past_end already took effect before the restart
    flush = False  # a restart at the end of a run: flush its fix state before the next phase's commands
    if resume is not None:
        run = plan.runs[resume.run_index]
        flush = resume.offset >= run.nsteps
        past_end = run.position + (1 if flush else 0)
    runs_at = {r.position: r for r in plan.runs}
    # a resumed binary dump is written to its continuation file, joined to the dump by rundir.dumps
    continued = {d.position: d for d in deck_dumps(plan.commands) if continued_binary(d)} if resume else {}
    for pos, cmd in enumerate(plan.commands):
        if plan.system and plan.system[0] <= pos <= plan.system[1]:
            if resume is not None:
                if cmd.name in SYSTEM_SETTINGS:
                    actions.append(cmd.text)
                if pos == plan.system[1]:
                    actions.append(f"read_restart {RESTART_DIR}/{resume.file.name}")
                continue
            if cmd.text:
                actions.append(cmd.text)
            continue
        if not cmd.text:
            continue
        if flush and pos >= past_end:
            # LAMMPS hands a restart file's fix state to every later fix of the same ID until the first run's
            # init: without this `run 0`, a fix redefined at the phase start (the flat walls, now with their
            # drive) would get the old fix's time origin instead of this step, unlike the uninterrupted run
            actions.append("run 0 post no")
            flush = False
        if cmd.name == "restart":
            continue  # the engine writes its own restart files
        if pos in runs_at:
            run = runs_at[pos]
            start = 0
            if resume is not None:
                if run.index < resume.run_index:
                    continue
                if run.index == resume.run_index:
                    start = min(resume.offset, run.nsteps)
            for n, end in chunk_sizes(run.nsteps, settings.chunk_steps, start):
                k = math.ceil(end / settings.chunk_steps)
                due = end == run.nsteps or k % settings.restart_every_chunks == 0
                actions.append(Chunk(run.index, n, end, due, run.phase))
            continue
        if resume is not None and pos < past_end and cmd.name in STATE_COMMANDS:
            continue
        if resume is not None and pos in continued:  # LAMMPS cannot append to a binary dump
            words = list(cmd.words)
            words[5] = continuation_name(continued[pos].file)
            actions.append(" ".join(words))
            continue
        actions.append(cmd.text)
        if resume is not None and cmd.name == "dump" and len(cmd.words) > 1:
            actions.append(f"dump_modify {cmd.words[1]} append yes")
    return actions


def final_dump_command(plan: Plan, engine: str) -> str:
    """``write_dump`` of the final state, sorted by id, full precision (LAMMPS)."""
    cols = "id type x y z vx vy vz"
    if plan.sphere:
        cols += " omegax omegay omegaz radius"
    if engine == "liggghts":
        return f"write_dump all custom {FINAL_DUMP} {cols} modify sort id"
    return f"write_dump all custom {FINAL_DUMP} {cols} modify sort id format float %.17g"


def uses_plugin_style(plan: Plan) -> bool:
    """Whether the deck sets the plugin's pair style (``pair_style gran/hertz/viscoelastic``)."""
    return any(c.name == "pair_style" and PLUGIN_STYLE in c.words[1:] for c in plan.commands)


def loads_plugin(plan: Plan) -> bool:
    """Whether the deck loads a plugin itself (``plugin load FILE``)."""
    return any(c.name == "plugin" and len(c.words) > 1 and c.words[1] == "load" for c in plan.commands)
