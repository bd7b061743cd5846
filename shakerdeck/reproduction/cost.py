"""What the runs cost, from their own files: LAMMPS's ``Loop time`` lines in ``log.lammps`` (every chunk of a run,
resumed legs included: the log is appended), ``status.json`` (steps done, MPI ranks) and the manifest (steps per
drive period). CPU seconds = loop wall seconds × MPI ranks; periods include the settling time.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import Manifest

_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs")


@dataclass(frozen=True)
class RunCost:
    """One run: loop wall time (s), CPU time (s), drive periods simulated, atoms."""

    rundir: Path
    wall_s: float
    cpu_s: float
    periods: float
    atoms: int | None

    @property
    def periods_per_s(self) -> float:
        """Simulated drive periods per second of loop time."""
        return self.periods / self.wall_s if self.wall_s > 0 else float("nan")


def loop_times(log: Path) -> tuple[float, float]:
    """``(wall, cpu)`` seconds summed over the ``Loop time of T on P procs`` lines of a LAMMPS log."""
    wall = cpu = 0.0
    if not log.is_file():
        return wall, cpu
    with open(log, errors="replace") as fh:
        for line in fh:
            m = _LOOP.match(line)
            if m:
                t, p = float(m.group(1)), int(m.group(2))
                wall += t
                cpu += t * p
    return wall, cpu


def _json(path: Path) -> dict:
    try:
        return json.loads(path.read_text()) if path.is_file() else {}
    except json.JSONDecodeError:
        return {}


def _steps_per_cycle(rundir: Path) -> int:
    try:
        return Manifest.read(rundir).steps_per_cycle or 0
    except UserError:
        return 0


def run_cost(rundir: Path) -> RunCost:
    """The cost of one run folder."""
    wall, cpu = loop_times(rundir / "log.lammps")
    status = _json(rundir / "status.json")
    per = _steps_per_cycle(rundir)
    steps = status.get("steps_done") or 0
    return RunCost(rundir, wall, cpu, steps / per if per else 0.0, status.get("atoms_initial"))


def total(costs: Iterable[RunCost]) -> dict[str, float]:
    """Sums over runs: ``runs``, ``wall_s``, ``cpu_s``, ``periods`` and ``periods_per_s`` (periods / wall)."""
    cs = list(costs)
    wall = sum(c.wall_s for c in cs)
    periods = sum(c.periods for c in cs)
    return {
        "runs": len(cs),
        "wall_s": wall,
        "cpu_s": sum(c.cpu_s for c in cs),
        "periods": periods,
        "periods_per_s": periods / wall if wall > 0 else float("nan"),
    }
