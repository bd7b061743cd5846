"""Today's deck (stock fixes) against the fused one on the paper's system, shaken phase, serial, in one run.

Both decks are generated from ``examples/paper.toml`` (``[run] integrator = "stock"`` and ``"fused"``; the fused
deck also carries its own neighbour settings, see :func:`shakerdeck.spec.derived.neighbor_settings`). A shaken
state is made once: the stock deck's settle phase (1 s) and two drive cycles, written at phase 0. Each deck then
reads that state in its own LAMMPS instance, runs its commands up to the shaken phase (the settle ``run`` left
out) and one warm-up cycle; then the decks alternate, one drive cycle each, for ``ROUNDS`` rounds (the machine's
speed drifts; ratios are taken round by round). Printed: seconds per simulated second and ns per atom-step
(medians of LAMMPS's loop times), the speed-up (median of the rounds' ratios, of loop time and of this
process's CPU time: on a shared machine the CPU time is the steadier one), LAMMPS's own split of the loop
(Pair, Neigh, Comm, Modify, Output, Other; summed over the rounds) and the projected wall time of a 30-point study
(1 s settle + 220 cycles per point, as many points at once as this machine has cores) from the median
per-step CPU time (what an idle core would take) and from the loop time (at the present load). Loop times are
LAMMPS's "Loop time" lines (no set-up). On a shared machine the absolute numbers move with the load; the ratios,
measured side by side, are the robust part.
"""

from __future__ import annotations

import os
import re
import statistics
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import read_commands
from shakerdeck.deck.render import generate
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.spec.schema import Spec, load_spec, with_overrides

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "examples" / "paper.toml"
ROUNDS = 7
STUDY_POINTS = 30
ANALYSIS_S = 1.1   # s per point, from docs (shakerdeck analyze of a full paper point); not measured here
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
SECTION = re.compile(r"^(Pair|Bond|Kspace|Neigh|Comm|Output|Modify|Other)\s*\|\s*([0-9.eE+-]*)\s*\|"
                     r"\s*([0-9.eE+-]+)\s*\|", re.MULTILINE)   # min (empty for Other), avg
#: commands of the deck that the benchmark leaves out (restart files and dumps are not what is compared)
DROPPED = frozenset({"restart", "dump", "dump_modify", "undump", "run"})


@dataclass
class Timing:
    """Loop seconds and steps of the timed rounds, and LAMMPS's section seconds summed over them."""

    loops: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)   # CPU seconds of this process over each round
    steps: int = 0
    natoms: int = 0
    sections: dict[str, float] = field(default_factory=lambda: dict.fromkeys(SECTIONS, 0.0))

    def per_step(self) -> list[float]:
        return [t / self.steps for t in self.loops]

    def cpu_per_step(self) -> list[float]:
        return [t / self.steps for t in self.cpu]

    def split(self) -> dict[str, float]:
        total = sum(self.sections.values())
        return {k: v / total for k, v in self.sections.items()} if total else {}


def paper_spec(integrator: str, **overrides: Any) -> Spec:
    return with_overrides(load_spec(PAPER), {"integrator": integrator, **overrides})


def deck_commands(rundir: Path, data: Path) -> list[str]:
    """The deck's commands up to its averaging phase, reading ``data``, without runs, restarts and dumps."""
    out: list[str] = []
    for cmd in read_commands(rundir / "in.lammps"):
        if cmd.marker == "phase average":
            break
        if not cmd.text or cmd.name in DROPPED:
            continue
        if cmd.name == "read_data":
            out.append(f"read_data {data}")
            continue
        out.append(cmd.text)
    return out


def shaken_state(root: Path) -> Path:
    """The stock deck's state after its settle phase and two drive cycles (phase 0), as a data file."""
    rundir = generate(paper_spec("stock"), root / "prepare")
    plan = read_commands(rundir / "in.lammps")
    runs = [c for c in plan if c.name == "run"]
    data = root / "shaken.data"
    lmp = new_lammps()
    try:
        os.chdir(rundir)
        for cmd in plan:
            if cmd.marker == "phase average":
                break
            if not cmd.text or cmd.name in ("restart", "dump", "dump_modify", "undump"):
                continue
            if cmd is runs[1]:   # the transient run: two cycles, ending at phase 0
                lmp.command(f"run {2 * _steps_per_cycle(rundir)}")
                continue
            lmp.command(cmd.text)
        lmp.command(f"write_data {data}")
    finally:
        lmp.close()
    return data


def _steps_per_cycle(rundir: Path) -> int:
    import json

    return int(json.loads((rundir / "manifest.json").read_text())["derived"]["steps_per_cycle"])


def parse_last_run(log: str) -> tuple[float, int, int, dict[str, float]]:
    """Loop seconds, steps, atoms and section seconds of the last run in a LAMMPS log."""
    m = list(LOOP.finditer(log))[-1]
    tail = log[m.end():]
    sections = {name: float(avg) for name, _mn, avg in SECTION.findall(tail.split("Nlocal")[0])}
    return float(m.group(1)), int(m.group(3)), int(m.group(4)), sections


class Deck:
    """One deck in its own LAMMPS instance, ready to run shaken cycles."""

    def __init__(self, name: str, rundir: Path, data: Path, log: Path, extra: tuple[str, ...] = ()) -> None:
        self.name, self.rundir, self.log = name, rundir, log
        self.spc = _steps_per_cycle(rundir)
        self.lmp = new_lammps(log=log)
        os.chdir(rundir)
        self.lmp.commands_list([*deck_commands(rundir, data), *extra])
        self.lmp.command(f"run {self.spc}")   # warm-up: neighbour lists, caches, first rebuilds
        self.timing = Timing()

    def cycle(self) -> float:
        c0 = time.process_time()
        self.lmp.command(f"run {self.spc}")
        cpu = time.process_time() - c0
        loop, steps, natoms, sections = parse_last_run(self.log.read_text())
        t = self.timing
        t.loops.append(loop)
        t.cpu.append(cpu)
        t.steps, t.natoms = steps, natoms
        for k in SECTIONS:
            t.sections[k] += sections.get(k, 0.0)
        return loop

    def close(self) -> None:
        self.lmp.close()


def compare(decks: dict[str, Path], data: Path, root: Path, rounds: int = ROUNDS,
            extra: dict[str, tuple[str, ...]] | None = None) -> dict[str, Timing]:
    """Interleaved rounds of one drive cycle per deck (``extra``: commands added to a deck, by name); the timings
    of each."""
    here = Path.cwd()
    extra = extra or {}
    live = {name: Deck(name, rundir, data, root / f"log.{name}", extra.get(name, ()))
            for name, rundir in decks.items()}
    try:
        for _ in range(rounds):
            for deck in live.values():
                deck.cycle()
    finally:
        for deck in live.values():
            deck.close()
        os.chdir(here)
    return {name: deck.timing for name, deck in live.items()}


def study_seconds(spec: Spec, per_step: float, cores: int) -> tuple[int, float]:
    """Steps of one full paper point and the wall seconds of the 30-point study at ``per_step`` s/step."""
    from shakerdeck.spec.derived import derived

    d = derived(spec)
    steps = int(d["settle_steps"] + d["transient_steps"] + d["average_steps"])
    waves = -(-STUDY_POINTS // max(cores, 1))
    return steps, waves * (steps * per_step + ANALYSIS_S)


def report(timings: dict[str, Timing], dt: float, spec: Spec) -> None:
    cores = os.cpu_count() or 1
    base = timings["stock"]
    print(f"{base.natoms} atoms, {ROUNDS} interleaved rounds of {base.steps} steps (one drive cycle) per deck, "
          f"dt = {dt:.6g} s; {cores} cores (shared machine: absolute times move with the load)")
    print(f"  {'deck':8s} {'s per sim. s':>13s} {'ns/atom-step':>13s} {'us/step':>9s} {'CPU us/step':>12s} "
          f"{'CPU ns/atom-step':>17s}   " + " ".join(f"{k:>6s}" for k in SECTIONS))
    for name, t in timings.items():
        ps = statistics.median(t.per_step())
        cps = statistics.median(t.cpu_per_step())
        split = t.split()
        print(f"  {name:8s} {ps / dt:13.1f} {ps / t.natoms * 1e9:13.1f} {ps * 1e6:9.1f} {cps * 1e6:12.1f} "
              f"{cps / t.natoms * 1e9:17.1f}   " + " ".join(f"{100 * split.get(k, 0.0):5.1f}%" for k in SECTIONS))
    for name, t in timings.items():
        if name == "stock":
            continue
        for what, a_, b_ in (("loop time", base.loops, t.loops), ("CPU time", base.cpu, t.cpu)):
            ratios = sorted(a / b for a, b in zip(a_, b_, strict=True))
            print(f"  speed-up {name} / stock per simulated second ({what}): {statistics.median(ratios):.2f} "
                  f"(median of rounds, range {ratios[0]:.2f} .. {ratios[-1]:.2f}; target >= 1.6, moonshot 2)")
    for name, t in timings.items():
        steps, secs = study_seconds(spec, statistics.median(t.per_step()), cores)
        _, cpu_secs = study_seconds(spec, statistics.median(t.cpu_per_step()), cores)
        print(f"  30-point study, {name}: {steps} steps per point, {cpu_secs / 60:.1f} min on {cores} idle cores "
              f"(CPU time per step), {secs / 60:.1f} min at this load (loop time); "
              f"{-(-STUDY_POINTS // cores)} waves of {min(cores, STUDY_POINTS)} points, analysis {ANALYSIS_S} s "
              "per point included")


def main() -> None:
    from shakerdeck.spec.derived import derived

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        here = Path.cwd()
        try:
            data = shaken_state(root)
        finally:
            os.chdir(here)
        decks = {name: generate(paper_spec(name), root / name) for name in ("stock", "fused")}
        timings = compare(decks, data, root)
        spec = paper_spec("fused")
        report(timings, float(derived(spec)["timestep"]), spec)


if __name__ == "__main__":
    main()
