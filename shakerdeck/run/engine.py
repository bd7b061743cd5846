"""Run a run directory: LAMMPS in-process (serial) or ``mpiexec -n N lmp``, LIGGGHTS, or the reference integrator.

Every ``run N`` of the deck is executed as chunks of ``run n`` (one drive cycle each by default); restart files
``restart/restart.<step>`` (with a JSON side file saying where in the deck they belong) are written at chunk
boundaries. ``resume=True`` replaces the deck's system block (``# shakerdeck:system-begin``/``-end``) by
``read_restart``, skips finished runs, shortens the current one and trims dump frames past the restart step, so
that in serial the final state is bit-identical to an uninterrupted run. ``status.json`` goes
``running`` → ``done`` | ``failed`` | ``cancelled``.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shakerdeck.deck.parse import Command, Variables, read_commands, resolved_words
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import read_manifest
from shakerdeck.rundir.restarts import (
    FINAL_DUMP,
    RESTART_DIR,
    RestartPoint,
    count_escaped,
    finish_dumps,
    list_restarts,
    prepare_dumps,
    read_final_dump,
    record_restart,
)
from shakerdeck.rundir.status import read_status, run_lock, write_status

ENGINES = ("lammps", "liggghts", "reference")
ENGINE_DECK = "engine.in"
DEFAULT_CHUNK_STEPS = 1000
#: commands that change the atoms' state or write files about it; on resume those before the restart point
#: already took effect (their result is in the restart file) and are not repeated
STATE_COMMANDS = frozenset({
    "velocity", "set", "displace_atoms", "create_atoms", "delete_atoms", "change_box", "reset_timestep",
    "read_data", "read_dump", "create_box", "write_data", "write_restart", "write_dump", "write_coeff",
    "minimize", "replicate", "read_restart", "create_particles",
})
#: settings inside the system block that restart files do not (reliably) carry; on resume they are issued
#: again, before ``read_restart``
SYSTEM_SETTINGS = frozenset({
    "comm_modify", "communicate", "comm_style", "newton", "atom_modify", "processors", "package", "suffix",
    "plugin", "neighbor", "neigh_modify",
})
UNSUPPORTED = frozenset({"label", "jump", "next", "clear", "rerun", "loop"})
CHUNK_TAG = "shakerdeck:chunk"
DONE_TAG = "shakerdeck:done"
START_TAG = "shakerdeck:start"


# ------------------------------------------------------------------------------------------------------------
# the plan: the deck's commands, its system block and its runs


@dataclass(frozen=True)
class RunCmd:
    """One ``run N`` of the deck."""

    index: int          # position among the deck's runs
    position: int       # index into Plan.commands
    nsteps: int
    phase: str | None


@dataclass
class Plan:
    """A deck read for execution."""

    deck: Path
    commands: list[Command]
    runs: list[RunCmd]
    system: tuple[int, int] | None   # indices of the begin and end markers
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
            raise UserError(f"{cmd.where}: `{cmd.name}` is not supported by shakerdeck run (it chunks every run); "
                            "unroll the loop or run the deck with lmp directly")
        elif cmd.name == "run":
            words = resolved_words(cmd, variables)
            if words is None or len(words) < 2:
                raise UserError(f"{cmd.where}: cannot work out the length of `{cmd.text}`; "
                                "use a number or a variable defined earlier in the deck")
            if len(words) > 2:
                raise UserError(f"{cmd.where}: `run` with keywords ({' '.join(words[2:])}) is not supported by "
                                "shakerdeck run; use a plain `run N`")
            try:
                nsteps = int(float(words[1]))
            except ValueError:
                raise UserError(f"{cmd.where}: run length {words[1]!r} is not a number") from None
            if nsteps < 0:
                raise UserError(f"{cmd.where}: run length {nsteps} is negative")
            runs.append(RunCmd(len(runs), pos, nsteps, phase))
    system = None
    if begin is not None and end is not None and begin < end:
        system = (begin, end)
    elif begin is not None or end is not None:
        raise UserError(f"{deck}: the `# shakerdeck:system-begin` and `# shakerdeck:system-end` markers must "
                        "come as a pair, begin before end")
    sha = hashlib.sha256(b"".join(c.text.encode() + b"\n" for c in commands)).hexdigest()
    return Plan(deck, commands, runs, system, sha, atom_style, dimension)


# ------------------------------------------------------------------------------------------------------------
# settings from the manifest


def _find_key(data: Any, key: str) -> Any:
    """First value of ``key`` anywhere in nested dicts (depth first), ``None`` if absent."""
    if isinstance(data, dict):
        if key in data:
            return data[key]
        for v in data.values():
            found = _find_key(v, key)
            if found is not None:
                return found
    return None


@dataclass
class Settings:
    """How to chunk and report a run (from ``manifest.json`` where there is one)."""

    engine: str = "lammps"
    deck: str | None = None
    steps_per_cycle: int | None = None
    shake_start_step: int = 0
    timestep: float | None = None
    chunk_steps: int = DEFAULT_CHUNK_STEPS
    restart_every_chunks: int = 1
    grain_types: tuple[int, ...] = ()
    wall_types: tuple[int, ...] = ()
    manifest: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_rundir(cls, rundir: Path) -> Settings:
        """Read ``rundir/manifest.json`` (all keys optional)."""
        manifest = read_manifest(rundir)
        s = cls(manifest=manifest)
        s.engine = str(manifest.get("engine", "lammps"))
        s.deck = (manifest.get("files") or {}).get("deck")
        spc = _find_key(manifest.get("derived", {}), "steps_per_cycle")
        s.steps_per_cycle = int(spc) if spc else None
        s.shake_start_step = int((manifest.get("phases") or {}).get("shake_start_step", 0) or 0)
        dt = manifest.get("timestep", _find_key(manifest.get("derived", {}), "timestep"))
        s.timestep = float(dt) if isinstance(dt, int | float) else None
        if s.steps_per_cycle:
            s.chunk_steps = s.steps_per_cycle
        every = _find_key(manifest.get("spec", {}), "restart_every_cycles")
        if isinstance(every, int | float) and every >= 1:
            s.restart_every_chunks = int(every)
        types = manifest.get("types") or {}
        s.grain_types = tuple(int(t) for t in types.get("grain", ()))
        s.wall_types = tuple(int(t) for t in types.get("wall", ()))
        return s

    def cycles(self, step: int) -> int:
        """Whole drive cycles done at LAMMPS step ``step``."""
        if not self.steps_per_cycle:
            return 0
        return max(0, (int(step) - self.shake_start_step) // self.steps_per_cycle)


def find_deck(rundir: Path, settings: Settings, engine: str) -> Path:
    """The deck of ``rundir`` for ``engine``."""
    names = [settings.deck] if settings.deck else []
    names += ["in.liggghts"] if engine == "liggghts" else ["in.lammps"]
    for name in names:
        if name and (rundir / name).is_file():
            deck = rundir / name
            if engine == "liggghts" and deck.name == "in.lammps":
                break
            if engine == "lammps" and deck.name == "in.liggghts":
                break
            return deck
    want = "in.liggghts" if engine == "liggghts" else "in.lammps"
    raise UserError(f"{rundir} has no {want} for engine {engine}; regenerate it with "
                    f"`shakerdeck generate SPEC -o {rundir} --engine {engine}` or pick the engine it was made for")


# ------------------------------------------------------------------------------------------------------------
# actions: what to execute, shared by the in-process and the subprocess drivers


@dataclass(frozen=True)
class Chunk:
    """``run nsteps`` of run ``run_index``, reaching ``offset_end`` steps of that run."""

    run_index: int
    nsteps: int
    offset_end: int
    restart: bool
    phase: str | None


Action = str | Chunk   # a command line or a chunk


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
    past_end = -1   # commands at positions < past_end already took effect before the restart
    if resume is not None:
        run = plan.runs[resume.run_index]
        past_end = run.position + (1 if resume.offset >= run.nsteps else 0)
    runs_at = {r.position: r for r in plan.runs}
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


# ------------------------------------------------------------------------------------------------------------
# results, progress


@dataclass
class RunOutcome:
    """How a run ended."""

    state: str                  # done | failed | cancelled
    reason: str | None
    exit_code: int
    rundir: Path
    steps_done: int = 0
    lost_atoms: int | None = None
    escaped_grains: int | None = None
    wall_seconds: float = 0.0


class _CancelledError(Exception):
    """SIGTERM (or SIGINT in a subprocess driver)."""


def lammps_message(text: str) -> str:
    """LAMMPS's own error in one line: the first ``ERROR`` line without its source location."""
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    pick = next((ln for ln in lines if ln.startswith("ERROR")), lines[0] if lines else "unknown LAMMPS error")
    return re.sub(r"\s*\([\w./-]*\.(?:cpp|h|c):\d+\)\s*$", "", pick)


class Progress:
    """tqdm bar in drive cycles (or steps) with simulated seconds per wall second, plus status updates."""

    def __init__(self, rundir: Path, settings: Settings, plan: Plan, engine: str, np_: int, start_steps: int,
                 show: bool, atoms_initial: int | None) -> None:
        self.rundir, self.settings, self.plan, self.engine, self.np = rundir, settings, plan, engine, np_
        self.start_steps = start_steps
        self.steps_done = start_steps
        self.atoms_initial = atoms_initial
        self.lost_atoms: int | None = 0 if atoms_initial else None
        self.escaped: int | None = None
        self.step = 0
        self.t0 = time.monotonic()
        self._bar = None
        spc = settings.steps_per_cycle
        self.scale = float(spc) if spc else 1.0
        self.unit = "cycles" if spc else "steps"
        if show:
            from tqdm import tqdm
            total = plan.total_steps / self.scale
            fmt = ("{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} " + self.unit
                   + " [{elapsed}<{remaining}, {rate_fmt}{postfix}]")
            self._bar = tqdm(total=total, initial=start_steps / self.scale, desc=f"run {rundir.name}",
                             unit=self.unit[:-1], bar_format=fmt, file=sys.stderr, dynamic_ncols=True,
                             mininterval=0.5)

    def status(self, state: str, reason: str | None = None) -> None:
        write_status(self.rundir, state, engine=self.engine, reason=reason,
                     cycles_done=self.settings.cycles(self.step), step=self.step,
                     steps_done=self.steps_done, total_steps=self.plan.total_steps, np=self.np,
                     atoms_initial=self.atoms_initial, lost_atoms=self.lost_atoms,
                     escaped_grains=self.escaped)

    def chunk(self, chunk: Chunk, step: int, atoms: int | None) -> None:
        """Record a finished chunk."""
        self.steps_done = self.plan.steps_before(chunk.run_index) + chunk.offset_end
        self.step = step
        if atoms is not None and self.atoms_initial is not None:
            self.lost_atoms = self.atoms_initial - atoms
        if self._bar is not None:
            delta = self.steps_done / self.scale - self._bar.n
            elapsed = max(time.monotonic() - self.t0, 1e-9)
            post = f"phase {chunk.phase or '-'}"
            if self.settings.timestep:
                rate = (self.steps_done - self.start_steps) * self.settings.timestep / elapsed
                post += f", {rate:.3g} sim-s/s"
            if self.escaped:
                post += f", {self.escaped} escaped"
            self._bar.set_postfix_str(post, refresh=False)
            self._bar.update(delta)
        self.status("running")

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


# ------------------------------------------------------------------------------------------------------------
# drivers


def _needs_plugin(plan: Plan) -> bool:
    uses = any(c.name == "pair_style" and "gran/hertz/viscoelastic" in c.text for c in plan.commands)
    loads = any(c.name == "plugin" and len(c.words) > 1 and c.words[1] == "load" for c in plan.commands)
    return uses and not loads


def _in_process(rundir: Path, plan: Plan, settings: Settings, actions: list[Action], resume: RestartPoint | None,
                prog: Progress) -> None:
    """Execute ``actions`` through the LAMMPS Python module (serial)."""
    from shakerdeck.run.lammps_runtime import new_lammps

    lmp = new_lammps(load_plugin=_needs_plugin(plan))
    usable = True
    try:
        with contextlib.chdir(rundir):
            lmp.command(f"log log.lammps{' append' if resume else ''}")
            for act in actions:
                if not isinstance(act, Chunk):
                    lmp.command(act)
                    continue
                if prog.atoms_initial is None:
                    prog.atoms_initial = int(lmp.get_natoms())
                    prog.lost_atoms = 0
                lmp.command(f"run {act.nsteps}")
                step = int(lmp.extract_global("ntimestep"))
                if act.restart:
                    lmp.command(f"write_restart {RESTART_DIR}/restart.{step}")
                    record_restart(rundir, step, act.run_index, act.offset_end, prog.atoms_initial, plan.sha256)
                prog.escaped = _escaped_in_process(lmp, settings)
                prog.chunk(act, step, int(lmp.get_natoms()))
            lmp.command(final_dump_command(plan, "lammps"))
            prog.escaped = _escaped_in_process(lmp, settings)
    except Exception as exc:
        # after an MPI_Abort-class error (LAMMPS's error->one) the instance must not be touched again
        usable = type(exc).__name__ != "MPIAbortException"
        if not usable:
            raise RuntimeError(getattr(exc, "message", str(exc))) from exc
        raise
    finally:
        if usable:
            lmp.close()


def _escaped_in_process(lmp: Any, settings: Settings) -> int | None:
    if not settings.wall_types:
        return None
    nlocal = int(lmp.extract_global("nlocal"))
    x = np.array(lmp.numpy.extract_atom("x"))[:nlocal]
    types = np.array(lmp.numpy.extract_atom("type"))[:nlocal]
    return count_escaped(types, x[:, 0], x[:, 1], settings.grain_types, settings.wall_types)


def render_engine_deck(plan: Plan, settings: Settings, actions: list[Action], resume: RestartPoint | None,
                       engine: str) -> str:
    """The chunked deck a subprocess engine runs (``run n``, ``write_restart``, progress ``print`` lines)."""
    log = "log.liggghts" if engine == "liggghts" else "log.lammps"
    out = [f"# generated by shakerdeck run from {plan.deck.name} (deck sha256 {plan.sha256[:12]}); do not edit",
           f"log {log}{' append' if resume else ''}",
           "variable sd_step equal step",
           "variable sd_atoms equal atoms"]
    if plan.dimension == 2 and not any(c.name == "processors" for c in plan.commands):
        # a tall 2D box split along y puts the whole bed on one rank: split along x only
        out.append("processors * 1 1")
    started = False
    for act in actions:
        if isinstance(act, Chunk):
            if not started:
                out.append(f'print "{START_TAG} atoms=${{sd_atoms}}"')
                started = True
            out.append(f"run {act.nsteps}")
            if act.restart:
                out.append(f"write_restart {RESTART_DIR}/restart.*")
            out.append(f'print "{CHUNK_TAG} run={act.run_index} offset={act.offset_end} '
                       f'restart={int(act.restart)} step=${{sd_step}} atoms=${{sd_atoms}}"')
        else:
            out.append(act)
    out.append(final_dump_command(plan, engine))
    out.append(f'print "{DONE_TAG} step=${{sd_step}} atoms=${{sd_atoms}}"')
    return "\n".join(out) + "\n"


def _pdeathsig() -> None:  # pragma: no cover - runs in the child
    """Make the child die with its parent (Linux ``PR_SET_PDEATHSIG``), even after ``kill -9`` of the parent."""
    with contextlib.suppress(Exception):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)


def subprocess_argv(engine: str, np_: int, deck_name: str) -> tuple[list[str], dict[str, str]]:
    """Command line and environment of the subprocess engine."""
    if engine == "lammps":
        from shakerdeck.run.lammps_runtime import lmp_argv, lmp_env
        return [*lmp_argv(np_), "-nocite", "-log", "none", "-echo", "none", "-in", deck_name], lmp_env()
    exe = shutil.which("liggghts")
    if exe is None:
        raise UserError("the liggghts binary is not installed: `apt-get install liggghts` (Debian), "
                        "or run the LAMMPS deck with --engine lammps")
    env = dict(os.environ)
    argv = [exe, "-log", "none", "-echo", "none", "-in", deck_name]
    if np_ > 1:
        mpirun = shutil.which("mpirun.openmpi") or "/usr/bin/mpirun"
        if not Path(mpirun).exists():
            raise UserError("OpenMPI's mpirun is missing: `apt-get install openmpi-bin`, or run with --np 1")
        extra = ["--allow-run-as-root"] if os.geteuid() == 0 else []
        argv = [mpirun, *extra, "--oversubscribe", "-np", str(np_), *argv]
    return argv, env


def _subprocess(rundir: Path, plan: Plan, settings: Settings, actions: list[Action], resume: RestartPoint | None,
                prog: Progress, engine: str, np_: int) -> None:
    """Run the chunked deck with ``[mpiexec -n N] lmp`` or ``liggghts``; progress from its screen output."""
    text = render_engine_deck(plan, settings, actions, resume, engine)
    (rundir / ENGINE_DECK).write_text(text)
    argv, env = subprocess_argv(engine, np_, ENGINE_DECK)
    chunks = {(a.run_index, a.offset_end): a for a in actions if isinstance(a, Chunk)}
    tail: deque[str] = deque(maxlen=200)
    errors: list[str] = []
    done = False
    proc = subprocess.Popen(argv, cwd=rundir, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, text=True, errors="replace", bufsize=1,
                            preexec_fn=_pdeathsig, start_new_session=True)
    pat = re.compile(rf"{CHUNK_TAG} run=(\d+) offset=(\d+) restart=(\d) step=(-?\d+) atoms=(\d+)")
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            tail.append(line.rstrip())
            if line.startswith("ERROR"):
                errors.append(line.strip())
            m = pat.search(line)
            if m and not line.startswith("print"):
                run_index, offset, restart, step, atoms = (int(g) for g in m.groups())
                chunk = chunks.get((run_index, offset))
                if chunk is None:
                    continue
                if prog.atoms_initial is None:
                    prog.atoms_initial = atoms
                if restart:
                    record_restart(rundir, step, run_index, offset, prog.atoms_initial, plan.sha256)
                prog.chunk(chunk, step, atoms)
            elif line.startswith(DONE_TAG):
                done = True
            elif line.startswith(START_TAG) and prog.atoms_initial is None:
                m0 = re.search(r"atoms=(\d+)", line)
                if m0:
                    prog.atoms_initial = int(m0.group(1))
                    prog.lost_atoms = 0
        rc = proc.wait()
    except BaseException:
        _stop(proc)
        raise
    if rc != 0 or not done:
        msg = errors[0] if errors else next((ln for ln in reversed(tail) if ln.strip()), f"exit status {rc}")
        raise _EngineError(lammps_message(msg) if errors else f"{Path(argv[0]).name} exited with status {rc}: "
                           f"{msg.strip()}")
    final = rundir / FINAL_DUMP
    if final.is_file():
        cols = read_final_dump(final)
        if "type" in cols:
            prog.escaped = count_escaped(cols["type"].astype(int), cols["x"], cols["y"], settings.grain_types,
                                          settings.wall_types)


def _stop(proc: subprocess.Popen[str]) -> None:
    """Stop a subprocess engine and its MPI ranks (SIGINT, then SIGTERM, then SIGKILL to its group)."""
    for sig, wait in ((signal.SIGINT, 5.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=wait)


class _EngineError(Exception):
    """The engine aborted; the message is LAMMPS's (or LIGGGHTS's) own, one line."""


@contextlib.contextmanager
def _sigterm_cancels() -> Iterator[None]:
    """Turn SIGTERM into :class:`_CancelledError` while running (main thread only)."""
    def handler(signum: int, frame: Any) -> None:
        raise _CancelledError(f"terminated by signal {signum}")
    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


# ------------------------------------------------------------------------------------------------------------
# entry point


def run_rundir(rundir: str | Path, *, np: int = 1, resume: bool = False, engine: str | None = None,
               force: bool = False, progress: bool = True, chunk_steps: int | None = None,
               restart_every_chunks: int | None = None) -> RunOutcome:
    """Run (or resume) the run directory ``rundir``.

    Parameters
    ----------
    np
        MPI ranks; 1 runs LAMMPS in-process, more run ``mpiexec -n np lmp`` (LIGGGHTS: ``mpirun``).
    resume
        Continue from the last restart file (after any interruption, ``kill -9`` included).
    engine
        ``lammps``, ``liggghts`` or ``reference``; default from ``manifest.json``.
    force
        Start over even if the run is done or was interrupted.
    progress
        Show a tqdm bar on stderr.
    chunk_steps, restart_every_chunks
        Override the chunk length (default: one drive cycle) and how many chunks lie between restart files
        (default: ``restart_every_cycles`` of the spec).

    Returns
    -------
    RunOutcome
        ``exit_code`` 0 (done), 1 (failed: the engine's own message in ``reason``) or 130 (cancelled).

    Raises
    ------
    UserError
        Bad arguments, a missing run directory or deck, or a state that forbids the request.
    """
    rundir = Path(rundir).resolve()  # LAMMPS runs with the run directory as its working directory
    if not rundir.is_dir():
        raise UserError(f"run directory {rundir} does not exist; create it with `shakerdeck generate SPEC -o DIR`")
    if np < 1:
        raise UserError(f"--np must be at least 1 (got {np})")
    if resume and force:
        raise UserError("--resume and --force exclude each other: --resume continues, --force starts over")
    settings = Settings.from_rundir(rundir)
    engine = engine or settings.engine
    if engine not in ENGINES:
        raise UserError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if chunk_steps is not None:
        if chunk_steps < 1:
            raise UserError(f"chunk_steps must be at least 1 (got {chunk_steps})")
        settings.chunk_steps = chunk_steps
    if restart_every_chunks is not None:
        settings.restart_every_chunks = max(1, restart_every_chunks)

    with run_lock(rundir):
        status = read_status(rundir)
        state = status.get("state")
        if state == "done" and not force:
            if resume:
                return RunOutcome("done", "already done; nothing to resume", 0, rundir)
            raise UserError(f"{rundir} is already done; use --force to run it again from the start")
        if state in ("running", "cancelled") and not (resume or force):
            raise UserError(f"{rundir} was interrupted (state {state}); continue it with --resume "
                            "or start over with --force")
        if engine == "reference":
            return _run_reference(rundir, np, resume, progress)
        deck = find_deck(rundir, settings, engine)
        plan = read_plan(deck)
        point: RestartPoint | None = None
        if resume:
            points = list_restarts(rundir)
            if points:
                point = points[-1]
                if point.deck_sha256 != plan.sha256:
                    raise UserError(f"{deck.name} changed since restart {point.file.name} was written; "
                                    "start over with --force")
                if plan.system is None:
                    raise UserError(f"{deck} has no `# shakerdeck:system-begin/-end` markers, so it cannot be "
                                    "resumed; start over with --force")
        else:
            shutil.rmtree(rundir / RESTART_DIR, ignore_errors=True)
            with contextlib.suppress(FileNotFoundError):
                (rundir / FINAL_DUMP).unlink()
        (rundir / RESTART_DIR).mkdir(exist_ok=True)
        prepare_dumps(rundir, plan.commands, point)
        actions = build_actions(plan, settings, point)
        start_steps = plan.steps_before(point.run_index) + point.offset if point else 0
        prog = Progress(rundir, settings, plan, engine, np, start_steps, progress,
                        point.atoms_initial if point else None)
        if point is not None:
            prog.step = point.step
        prog.status("running")
        t0 = time.monotonic()
        outcome: RunOutcome
        try:
            with _sigterm_cancels():
                if engine == "lammps" and np == 1:
                    _in_process(rundir, plan, settings, actions, point, prog)
                else:
                    _subprocess(rundir, plan, settings, actions, point, prog, engine, np)
                finish_dumps(rundir, plan.commands)
            outcome = RunOutcome("done", None, 0, rundir)
        except (KeyboardInterrupt, _CancelledError) as exc:
            reason = str(exc) if isinstance(exc, _CancelledError) else "interrupted (SIGINT)"
            outcome = RunOutcome("cancelled", reason, 130, rundir)
        except _EngineError as exc:
            outcome = RunOutcome("failed", str(exc), 1, rundir)
        except UserError:
            prog.close()
            prog.status("failed", "could not start the engine")
            raise
        except Exception as exc:  # the LAMMPS module raises plain Exception with LAMMPS's message
            outcome = RunOutcome("failed", lammps_message(str(exc)), 1, rundir)
        finally:
            prog.close()
        outcome.steps_done = prog.steps_done
        outcome.lost_atoms, outcome.escaped_grains = prog.lost_atoms, prog.escaped
        outcome.wall_seconds = time.monotonic() - t0
        if outcome.state == "done" and prog.lost_atoms:
            outcome = RunOutcome("failed", f"{prog.lost_atoms} atoms were lost", 1, rundir, prog.steps_done,
                                 prog.lost_atoms, prog.escaped, outcome.wall_seconds)
        if outcome.state == "done":
            prog.steps_done = plan.total_steps
        prog.status(outcome.state, outcome.reason)
        return outcome


def _run_reference(rundir: Path, np_: int, resume: bool, progress: bool) -> RunOutcome:
    """Dispatch to :func:`shakerdeck.reference.run_rundir` with a status file around it."""
    if np_ != 1:
        raise UserError("the reference engine runs serially; drop --np")
    if resume:
        raise UserError("the reference engine cannot resume; run again without --resume (use --force)")
    from shakerdeck.reference import run_rundir as reference_run  # numba compiles on first use: import lazily
    settings = Settings.from_rundir(rundir)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(desc=f"reference {rundir.name}", unit="step", file=sys.stderr, mininterval=0.5)
    last = {"done": 0, "total": None}

    def status(state: str, reason: str | None = None) -> None:
        write_status(rundir, state, engine="reference", reason=reason, cycles_done=settings.cycles(last["done"]),
                     step=last["done"], steps_done=last["done"], total_steps=last["total"], np=1)

    def report(done: int, total: int | None = None, *_: Any, **__: Any) -> None:
        if bar is not None:
            if total is not None and bar.total != total:
                bar.total = total
            bar.update(done - bar.n)
        last["done"], last["total"] = int(done), total
        status("running")

    status("running")
    t0 = time.monotonic()
    try:
        with _sigterm_cancels():
            reference_run(rundir, progress=report)
        out = RunOutcome("done", None, 0, rundir)
    except (KeyboardInterrupt, _CancelledError) as exc:
        out = RunOutcome("cancelled", str(exc) or "interrupted (SIGINT)", 130, rundir)
    except UserError:
        status("failed", "bad input")
        raise
    except Exception as exc:
        out = RunOutcome("failed", f"{type(exc).__name__}: {exc}".splitlines()[0], 1, rundir)
    finally:
        if bar is not None:
            bar.close()
    out.wall_seconds = time.monotonic() - t0
    out.steps_done = int(last["done"])
    status(out.state, out.reason)
    return out
