"""The serial driver: the chunked actions executed through the LAMMPS Python module, in this process.

Only the calls into LAMMPS are guarded: the errors the ``lammps`` wheel raises for LAMMPS's own ``ERROR``
(a plain ``Exception``, or ``lammps.MPIAbortException`` after ``error->one``) become :class:`EngineError`
with LAMMPS's message in one line; anything else raised here is a shakerdeck bug and propagates.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np

from shakerdeck.run.job import Job
from shakerdeck.run.outcome import EngineError, lammps_message
from shakerdeck.run.plan import Chunk, final_dump_command, loads_plugin, uses_plugin_style
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.dumps import count_escaped
from shakerdeck.rundir.restarts import RESTART_DIR, record_restart


class LammpsSession:
    """A ``lammps.lammps`` instance whose LAMMPS errors raise :class:`EngineError`."""

    def __init__(self, load_plugin: bool) -> None:
        from shakerdeck.plugins.lammps_runtime import lammps_module, new_lammps

        self._abort = lammps_module().MPIAbortException
        self.usable = True
        with self.guard():
            self.lmp = new_lammps(load_plugin=load_plugin)

    @contextlib.contextmanager
    def guard(self) -> Iterator[None]:
        """Turn LAMMPS's own errors raised inside the block into :class:`EngineError`."""
        try:
            yield
        except self._abort as exc:
            self.usable = False  # after an MPI_Abort-class error the instance must not be touched again
            raise EngineError(lammps_message(exc.message)) from exc
        except Exception as exc:
            if type(exc) is not Exception:  # the wheel raises exactly Exception for LAMMPS's ERROR
                raise
            raise EngineError(lammps_message(str(exc))) from exc

    def command(self, line: str) -> None:
        """Execute one LAMMPS command line."""
        with self.guard():
            self.lmp.command(line)

    def natoms(self) -> int:
        """Atoms in the system now."""
        with self.guard():
            return int(self.lmp.get_natoms())

    def step(self) -> int:
        """The current LAMMPS time step."""
        with self.guard():
            return int(self.lmp.extract_global("ntimestep"))

    def escaped(self, settings: Settings) -> int | None:
        """Grains outside the container now (see :func:`count_escaped`); ``None`` without walls."""
        if not settings.wall_types:
            return None
        with self.guard():
            nlocal = int(self.lmp.extract_global("nlocal"))
            x = np.array(self.lmp.numpy.extract_atom("x"))[:nlocal]
            types = np.array(self.lmp.numpy.extract_atom("type"))[:nlocal]
        return count_escaped(
            types,
            x[:, 0],
            x[:, 1],
            settings.grain_types,
            settings.wall_types,
            settings.ceiling,
            x[:, 2],
            settings.plates,
        )

    def fastest_grain(self, settings: Settings) -> float | None:
        """The largest grain speed now (cm/s); ``None`` without grain types or a usable instance."""
        if not settings.grain_types or not self.usable:
            return None
        with self.guard():
            nlocal = int(self.lmp.extract_global("nlocal"))
            v = np.array(self.lmp.numpy.extract_atom("v"))[:nlocal]
            types = np.array(self.lmp.numpy.extract_atom("type"))[:nlocal]
        grains = np.isin(types, settings.grain_types)
        return float(np.sqrt((v[grains, :2] ** 2).sum(axis=1)).max()) if grains.any() else None

    def close(self) -> None:
        """Free the instance (unless an MPI_Abort-class error left it unusable)."""
        if self.usable:
            self.lmp.close()


FLAT_WALL_PASS = 2.0**1.25
"""A flat wall (``fix wall/hertz/viscoelastic``) leaves a grain alone once ξ ≥ 2R: reached from 2^{5/4} v_pass
(ξ_max ∝ v^{4/5})."""


def lost_atoms_hint(fastest: float | None, v_pass: float | None) -> str:
    """What a "Lost atoms" error most likely means, from the fastest grain left (cm/s) and the speed at which a
    grain passes through a wall (``derived.v_pass_wall``); empty if neither is known or nothing stands out."""
    if fastest is None:
        return ""
    text = f"; the fastest grain left moves at {fastest:.3g} cm/s"
    if v_pass is not None and fastest >= 0.5 * v_pass:
        text += (
            f" ({fastest / v_pass:.2g} v_pass): from v_pass = {v_pass:.3g} cm/s on, a head-on impact compresses "
            f"a grain by more than its radius, and from {FLAT_WALL_PASS * v_pass:.3g} cm/s it passes through a "
            "flat wall: the bed has become a gas that the contact law cannot contain (raise gamma_n or "
            "lower the drive)"
        )
    return text


@contextlib.contextmanager
def explain_lost_atoms(session: LammpsSession, settings: Settings) -> Iterator[None]:
    """Add :func:`lost_atoms_hint` to LAMMPS's "Lost atoms" error."""
    try:
        yield
    except EngineError as exc:
        if "Lost atoms" not in str(exc):
            raise
        try:
            fastest = session.fastest_grain(settings)
        except EngineError:
            fastest = None
        raise EngineError(str(exc) + lost_atoms_hint(fastest, settings.v_pass_wall)) from exc


def run_in_process(job: Job) -> None:
    """Execute ``job.actions`` through the LAMMPS Python module (serial)."""
    plan, prog = job.plan, job.progress
    session = LammpsSession(load_plugin=uses_plugin_style(plan) and not loads_plugin(plan))
    try:
        with contextlib.chdir(job.rundir), explain_lost_atoms(session, job.settings):
            session.command(f"log log.lammps{' append' if job.resume else ''}")
            for act in job.actions:
                if not isinstance(act, Chunk):
                    session.command(act)
                    continue
                if prog.atoms_initial is None:
                    prog.atoms_initial = session.natoms()
                    prog.lost_atoms = 0
                session.command(f"run {act.nsteps}")
                step = session.step()
                if act.restart:
                    session.command(f"write_restart {RESTART_DIR}/restart.{step}")
                    record_restart(job.rundir, step, act.run_index, act.offset_end, prog.atoms_initial, plan.sha256)
                prog.escaped = session.escaped(job.settings)
                prog.chunk(act, step, session.natoms())
            session.command(final_dump_command(plan, "lammps"))
            prog.escaped = session.escaped(job.settings)
    finally:
        session.close()
