"""How to chunk and report a run, from the run directory's ``manifest.json`` (every key optional)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.rundir.manifest import Manifest

DEFAULT_CHUNK_STEPS = 1000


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
    ceiling: float | None = None  # the lid's inner face (cm): grains above it have left the container
    plates: tuple[float, float] | None = None  # 3D slab: the plates' inner faces (front, back) in z (cm)
    v_pass_wall: float | None = None  # cm/s: a grain this fast passes through a wall (derived.v_pass_wall)
    manifest: Manifest = field(default_factory=lambda: Manifest(present=False))

    @classmethod
    def from_rundir(cls, rundir: Path) -> Settings:
        """Read ``rundir/manifest.json`` (all keys optional)."""
        m = Manifest.read(rundir)
        s = cls(manifest=m)
        s.engine = m.engine or "lammps"
        s.deck = m.deck_file
        s.steps_per_cycle = m.steps_per_cycle
        s.shake_start_step = (m.phases.shake_start_step if m.phases is not None else None) or 0
        s.timestep = m.timestep
        if s.steps_per_cycle:
            s.chunk_steps = s.steps_per_cycle
        every = m.spec_value("run", "restart_every_cycles")
        if isinstance(every, int | float) and every >= 1:
            s.restart_every_chunks = int(every)
        if m.types is not None:
            s.grain_types = m.types.grain or ()
            s.wall_types = m.types.wall or ()
        faces = m.container.inner_faces if m.container is not None else {}
        s.ceiling = faces.get("lid")
        if "front" in faces and "back" in faces:
            s.plates = (faces["front"], faces["back"])
        v_pass = m.derived_value("v_pass_wall")
        s.v_pass_wall = float(v_pass) if isinstance(v_pass, int | float) else None
        return s

    def cycles(self, step: int) -> int:
        """Whole drive cycles done at LAMMPS step ``step``."""
        if not self.steps_per_cycle:
            return 0
        return max(0, (int(step) - self.shake_start_step) // self.steps_per_cycle)
