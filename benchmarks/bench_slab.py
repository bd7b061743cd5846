"""A 3D slab point against its 2D cross-section, measured side by side: seconds per shaken cycle on one core and
with ``--np 2``, the ratios, and what a study point (1 s settle + 220 cycles) would cost.

The slab is ``examples/slab.toml`` (width 30 cm, depth 3 d̄ = 6 cm between rough plates, the grains that keep the
2D bed's height); the 2D point is the same spec with ``dimension = 2`` (its 100 grains), in the same process, run
right before. ``SHAKERDECK_BENCH_SLAB=paper`` measures the paper-sized slab instead (width 100 cm, 1000 grains per
cross-section: ~3000 grains and ~29000 wall particles; a few minutes). Short runs: settle 0.2 s, 2 transient + 1
averaging cycle; seconds per cycle are the median LAMMPS loop time of the shaken cycles (one chunk per cycle in
``log.lammps``). MPI timings need idle cores: on a loaded machine the ranks wait for each other, and every
timing here drifts with the machine's other jobs (rerun on an idle machine before quoting a number).
"""

from __future__ import annotations

import os
import re
import statistics
import tempfile
from pathlib import Path

from shakerdeck.deck.render import generate
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.specification.schema import Spec, load_spec, spec_from_dict, with_overrides

REPO = Path(__file__).resolve().parents[1]
RUN = {"run.settle_time": 0.2, "run.transient_cycles": 2, "run.average_cycles": 1}
PAPER = {"system.width": 100.0, "system.n_grains": 1000}
STUDY_SETTLE_S, STUDY_CYCLES = 1.0, 220
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps")


def specs() -> tuple[Spec, Spec]:
    """(3D slab, its 2D cross-section) of the benchmark."""
    extra = PAPER if os.environ.get("SHAKERDECK_BENCH_SLAB") == "paper" else {}
    slab = with_overrides(load_spec(REPO / "examples" / "slab.toml"), {**RUN, **extra})
    flat = dict(slab.to_dict())
    flat["system"] = {k: v for k, v in flat["system"].items() if k not in ("depth", "n_grains_per")}
    flat["system"]["dimension"] = 2
    flat["walls"] = {k: v for k, v in flat["walls"].items() if k != "front"}
    return slab, spec_from_dict(flat)


def shaken_cycle_seconds(rundir: Path) -> tuple[float, list[float]]:
    """Median and all loop times (s) of the shaken cycles of a finished run folder."""
    m = Manifest.read(rundir)
    settle, per_cycle = m.phases.settle_steps if m.phases else None, m.steps_per_cycle
    if settle is None or per_cycle is None:
        raise RuntimeError(f"{rundir}: manifest without settle_steps or steps_per_cycle")
    settle_chunks = -(-settle // per_cycle)
    loops = [float(g.group(1)) for g in LOOP.finditer((rundir / "log.lammps").read_text())][settle_chunks:]
    return statistics.median(loops), loops


def _point(spec: Spec, root: Path, name: str, np_: int) -> tuple[float, Manifest]:
    rundir = generate(spec, root / name)
    out = run_rundir(rundir, np=np_, progress=False)
    if out.state != "done":
        raise RuntimeError(f"{rundir}: {out.state}: {out.reason}")
    s, _ = shaken_cycle_seconds(rundir)
    return s, Manifest.read(rundir)


def main() -> None:
    slab, flat = specs()
    with tempfile.TemporaryDirectory(prefix="bench-slab-") as tmp:
        root = Path(tmp)
        s2d, m2 = _point(flat, root, "2d", 1)
        s3d, m3 = _point(slab, root, "3d", 1)
        s3d2, _ = _point(slab, root, "3d-np2", 2)
    c2, c3 = m2.container, m3.container
    spc = m3.steps_per_cycle
    slab_block = m3.slab or {}
    if c2 is None or c3 is None:
        raise RuntimeError("a benchmark run's manifest has no container block")
    settle_cycles = STUDY_SETTLE_S * slab.drive.frequency
    print(
        f"2D: {c2.n_grains} grains + {c2.n_wall_particles} wall particles; 3D slab (depth "
        f"{m3.depth:g} cm, front {m3.slab_front}): {c3.n_grains} grains + "
        f"{c3.n_wall_particles} wall particles; {spc} steps per cycle"
    )
    print(f"seconds per shaken cycle: 2D {s2d:.3f}, 3D {s3d:.3f} (1 core), 3D {s3d2:.3f} (--np 2)")
    print(f"ratio 3D / 2D (1 core): {s3d / s2d:.1f}x (the deck header's estimate: {slab_block['cost_ratio']:.1f}x)")
    print(f"speed-up of --np 2 on the slab: {s3d / s3d2:.2f}x")
    for what, s in (("2D", s2d), ("3D, 1 core", s3d), ("3D, --np 2", s3d2)):
        print(
            f"a study point ({STUDY_SETTLE_S:g} s settle + {STUDY_CYCLES} cycles) at this size, {what}: "
            f"~{(settle_cycles + STUDY_CYCLES) * s / 60.0:.1f} min"
        )


if __name__ == "__main__":
    main()
