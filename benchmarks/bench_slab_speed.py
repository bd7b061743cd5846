"""The paper-sized 3D slab (depth 3 mean diameters): stock-fix against fused deck, side by side; minutes per point.

``examples/paper.toml`` given ``dimension = 3`` (N grains per cross-section: the slab holds ~3 × 1000 grains at
the 2D bed's height; rough front and back plates of wall particles, ~29 000 of them, or flat plates with
``walls.front = "smooth"``). As in ``bench_speed``: a shaken state is made once (the stock deck's 1 s settle and
two drive cycles), then each deck reads it in its own LAMMPS instance, runs a warm-up cycle, and the decks
alternate one drive cycle each for ``ROUNDS`` rounds. Printed per deck: CPU µs per step and ns per atom-step
(medians), LAMMPS's split of the loop, the speed-up of fused over stock (median of the rounds' CPU-time ratios,
with their range), and the projected wall time of one full point (1 s settle + 220 cycles) on one idle core from
the median CPU time per step (the issue's target: <= 10 min on 2 cores; a second core runs a second point, or
the same point with ``--np 2``, which splits the slab along x). The settle phase is counted at the shaken
phase's cost. The averaging dump is left out (``bench_speed`` measures it).
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

from benchmarks.bench_speed import SECTIONS, compare, paper_spec, shaken_state
from shakerdeck.deck.render import generate
from shakerdeck.specification.derived import derived

ROUNDS = 3
FRONTS = ("rough", "smooth")


def slab_spec(integrator: str, front: str):
    return paper_spec(
        integrator, **{"system.dimension": 3, "system.n_grains_per": "cross_section", "walls.front": front}
    )


def main() -> None:
    here = Path.cwd()
    for front in FRONTS:
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            try:
                data = shaken_state(root, slab_spec("stock", front))
            finally:
                os.chdir(here)
            decks = {name: generate(slab_spec(name, front), root / name) for name in ("stock", "fused")}
            timings = compare(decks, data, root, ROUNDS)
            d = derived(slab_spec("fused", front))
            steps = int(d["settle_steps"] + d["transient_steps"] + d["average_steps"])
            t0 = timings["stock"]
            print(
                f"3D slab, walls.front = {front}: {t0.natoms} atoms, depth {d.get('depth', float('nan')):.3g} cm, "
                f"{ROUNDS} interleaved rounds of {t0.steps} steps"
            )
            for name, t in timings.items():
                cps = statistics.median(t.cpu_per_step())
                split = t.split()
                print(
                    f"  {name:6s} {cps * 1e6:8.1f} CPU us/step {cps / t.natoms * 1e9:6.1f} CPU ns/atom-step   "
                    + " ".join(f"{k} {100 * split.get(k, 0.0):4.1f}%" for k in SECTIONS)
                    + f"   one point ({steps} steps): {steps * cps / 60:.1f} min on one idle core"
                )
            ratios = sorted(a / b for a, b in zip(t0.cpu, timings["fused"].cpu, strict=True))
            print(
                f"  speed-up fused / stock (CPU time): {statistics.median(ratios):.2f} (range {ratios[0]:.2f} .. "
                f"{ratios[-1]:.2f}); target: one point <= 10 min on 2 cores"
            )


if __name__ == "__main__":
    main()
