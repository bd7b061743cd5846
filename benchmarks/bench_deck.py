"""Generated decks: time to generate the paper's run directory, and seconds per shaken cycle of the paper's
system (exact model, one core) with the default very tall particle walls against low walls (150 cm).

Prints the figures and the ratio tall/low (the cost of the "infinite height" container).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from shakerdeck.deck import render as deck
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.resources import examples_dir
from shakerdeck.specification.schema import load_spec, with_overrides

CYCLES = 3


def _seconds_per_cycle(rundir: Path) -> float:
    """Run the deck from RUNDIR line by line; time the transient phase's `run`."""
    cwd = os.getcwd()
    os.chdir(rundir)
    lmp = new_lammps(load_plugin=False)
    try:
        phase = None
        elapsed = float("nan")
        for line in (rundir / "in.lammps").read_text().splitlines():
            if line.startswith("# shakerdeck:phase"):
                phase = line.split()[-1]
            if line.startswith("run") and phase == "transient":
                t0 = time.perf_counter()
                lmp.command(line)
                elapsed = time.perf_counter() - t0
                break
            lmp.command(line)
        return elapsed / CYCLES
    finally:
        lmp.close()
        os.chdir(cwd)


def main() -> None:
    paper = load_spec(examples_dir() / "paper.toml")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        deck.generate(paper, Path(tmp) / "gen")
        print(f"generate paper.toml (1000 grains):           {time.perf_counter() - t0:8.3f} s")
        short = with_overrides(paper, {"transient_cycles": CYCLES, "average_cycles": 1})
        tall = _seconds_per_cycle(deck.generate(short, Path(tmp) / "tall"))
        low = _seconds_per_cycle(deck.generate(with_overrides(short, {"wall_height": 150.0}), Path(tmp) / "low"))
        print(f"paper system, exact, walls {paper.system.wall_height!s:>4} (1009 cm): {tall:8.3f} s per cycle")
        print(f"paper system, exact, walls 150 cm:           {low:8.3f} s per cycle")
        print(f"ratio tall/low walls:                        {tall / low:8.3f}")


if __name__ == "__main__":
    main()
