"""How to chunk and report a run, from the run directory's ``manifest.json`` (every key optional)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.rundir.manifest import read_manifest

DEFAULT_CHUNK_STEPS = 1000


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
    ceiling: float | None = None     # the lid's inner face (cm): grains above it have left the container
    plates: tuple[float, float] | None = None  # 3D slab: the plates' inner faces (front, back) in z (cm)
    v_pass_wall: float | None = None  # cm/s: a grain this fast passes through a wall (derived.v_pass_wall)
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
        lid = ((manifest.get("container") or {}).get("inner_faces") or {}).get("lid")
        s.ceiling = float(lid) if isinstance(lid, int | float) else None
        faces = (manifest.get("container") or {}).get("inner_faces") or {}
        if isinstance(faces.get("front"), int | float) and isinstance(faces.get("back"), int | float):
            s.plates = (float(faces["front"]), float(faces["back"]))
        v_pass = _find_key(manifest.get("derived", {}), "v_pass_wall")
        s.v_pass_wall = float(v_pass) if isinstance(v_pass, int | float) else None
        return s

    def cycles(self, step: int) -> int:
        """Whole drive cycles done at LAMMPS step ``step``."""
        if not self.steps_per_cycle:
            return 0
        return max(0, (int(step) - self.shake_start_step) // self.steps_per_cycle)

