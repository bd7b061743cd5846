"""Progress of a run: a tqdm bar in drive cycles (or steps) with simulated seconds per wall second, and the
``status.json`` updates that go with it."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from shakerdeck.run.plan import Chunk, Plan
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.status import write_status


class Progress:
    """tqdm bar in drive cycles (or steps) with simulated seconds per wall second, plus status updates."""

    def __init__(
        self,
        rundir: Path,
        settings: Settings,
        plan: Plan,
        engine: str,
        np_: int,
        start_steps: int,
        show: bool,
        atoms_initial: int | None,
    ) -> None:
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
            from tqdm.auto import tqdm

            total = plan.total_steps / self.scale
            fmt = (
                "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} "
                + self.unit
                + " [{elapsed}<{remaining}, {rate_fmt}{postfix}]"
            )
            self._bar = tqdm(
                total=total,
                initial=start_steps / self.scale,
                desc=f"run {rundir.name}",
                unit=self.unit[:-1],
                bar_format=fmt,
                file=sys.stderr,
                dynamic_ncols=True,
                mininterval=0.5,
            )

    def status(self, state: str, reason: str | None = None) -> None:
        """Write ``status.json`` with the progress so far."""
        write_status(
            self.rundir,
            state,
            engine=self.engine,
            reason=reason,
            cycles_done=self.settings.cycles(self.step),
            step=self.step,
            steps_done=self.steps_done,
            total_steps=self.plan.total_steps,
            np=self.np,
            atoms_initial=self.atoms_initial,
            lost_atoms=self.lost_atoms,
            escaped_grains=self.escaped,
        )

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
        """Close the bar (idempotent)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
