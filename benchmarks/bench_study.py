"""The paper's whole study on this machine: cost per drive cycle, projected wall time, accuracy against dt → 0.

Three parts, printed as ratios measured side by side in this one run:

1. **Cost per cycle** of the paper system (``examples/paper.toml``: 1000 grains, exact model) in the first
   round's configuration (particle walls and lid up to 25 bed heights, ``enforce2d`` on every atom,
   dt = t_c/50) and in today's (rough particle walls up to 3.5 bed heights with flat walls of the same law
   above, ``enforce2d`` on the grains, the time step of ``timestep = "auto"``), interleaved round by round,
   each deck run by plain ``lmp -in`` after a short settle. Seconds per cycle are LAMMPS's own loop time of the
   shaken phase divided by its cycles.
2. **Projected wall time** of the full study (30 γ_n points × (settle + 20 transient + 200 averaged cycles))
   on this machine's cores: one point per core, with the slow-down measured when every core runs a point at
   once (a shared machine's cores are not independent), times the engine's measured overhead over ``lmp -in``.
3. **Accuracy**: the bed's statistics — mean grain height, mean kinetic energy per grain, the velocity
   field's ψ_max and the wall bands' mean u_y — at dt = t_c/25, t_c/35, t_c/50, t_c/100 of the same seed and
   settled start, each against the dt → 0 value extrapolated linearly in dt (velocity Verlet with damping
   forces is first order). Every deviation is printed with its standard error (block averages over cycles),
   so a deviation inside the noise reads as such.

``python -m benchmarks study`` runs all three (about 15 minutes on 2 cores); ``BENCH_STUDY_QUICK=1`` shortens
part 3 to 30 averaged cycles (noisier).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import statistics
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from shakerdeck.deck.render import generate
from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.specification.derived import derived
from shakerdeck.specification.schema import load_spec, with_overrides

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "examples" / "paper.toml"
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps")
ROUNDS = 3
COST_CYCLES = 5
STUDY_POINTS, STUDY_CYCLES = 30, 220
DT_DIVISORS = (25, 35, 50, 100)

FIRST_ROUND = {"walls.upper": "particles", "timestep": "t_c/50"}
TODAY: dict[str, object] = {}


def _spec(overrides: dict[str, object], **run: object):
    spec = load_spec(PAPER)
    over = dict(overrides)
    if over.get("timestep") == "t_c/50":
        over["timestep"] = derived(spec)["t_contact_min"] / 50.0
        over["force_timestep"] = True
    return with_overrides(spec, {**over, **run})


def _first_round_deck(rundir: Path) -> None:
    """The first round's deck differed from today's particle-wall deck only in ``enforce2d`` on all atoms."""
    deck = rundir / "in.lammps"
    text = deck.read_text()
    deck.write_text(text.replace("fix             planar grains enforce2d", "fix             planar all enforce2d"))


def _lmp() -> tuple[list[str], dict[str, str]]:
    return lmp_argv(1), lmp_env(require_plugin=True)


def _run_lmp(rundir: Path) -> tuple[float, list[tuple[float, int]]]:
    argv, env = _lmp()
    t0 = time.perf_counter()
    subprocess.run(
        [*argv, "-in", "in.lammps", "-log", "log.lammps", "-screen", "none"], cwd=rundir, env=env, check=True
    )
    wall = time.perf_counter() - t0
    loops = [(float(m.group(1)), int(m.group(3))) for m in LOOP.finditer((rundir / "log.lammps").read_text())]
    return wall, loops


def _make(root: Path, name: str, overrides: dict[str, object], **run: object) -> tuple[Path, dict]:
    spec = _spec(overrides, **run)
    rundir = generate(spec, root / name, force=True)
    if overrides is FIRST_ROUND:
        _first_round_deck(rundir)
    return rundir, Manifest.read(rundir).as_layout1()


def cost_per_cycle(root: Path) -> dict[str, list[float]]:
    """Seconds per shaken cycle of each configuration, interleaved over ROUNDS rounds."""
    run = {"settle_time": 0.3, "transient_cycles": COST_CYCLES, "average_cycles": 1}
    decks = {name: _make(root, name, over, **run) for name, over in (("first_round", FIRST_ROUND), ("today", TODAY))}
    out: dict[str, list[float]] = {name: [] for name in decks}
    for _ in range(ROUNDS):
        for name, (rundir, man) in decks.items():
            _, loops = _run_lmp(rundir)
            shaken = loops[1:]  # settle, transient, average
            steps = sum(n for _, n in shaken)
            out[name].append(sum(t for t, _ in shaken) / (steps / man["derived"]["steps_per_cycle"]))
    return out


def concurrency_slowdown(root: Path, cores: int) -> float:
    """Per-cycle cost with `cores` points at once over the cost of one alone (today's configuration)."""
    run = {"settle_time": 0.3, "transient_cycles": COST_CYCLES, "average_cycles": 1}
    dirs = [_make(root, f"conc{i}", TODAY, **run)[0] for i in range(cores)]
    argv, env = _lmp()

    def loop_total(rundir: Path) -> float:
        return sum(float(m.group(1)) for m in LOOP.finditer((rundir / "log.lammps").read_text()))

    _run_lmp(dirs[0])
    alone = loop_total(dirs[0])
    procs = [
        subprocess.Popen([*argv, "-in", "in.lammps", "-log", "log.lammps", "-screen", "none"], cwd=d, env=env)
        for d in dirs
    ]
    for p in procs:
        p.wait()
    together = statistics.mean(loop_total(d) for d in dirs)
    return together / alone


def _frames(rundir: Path):
    """The averaging dump's frames (the manifest's file, text or binary) as column arrays, atoms sorted by id."""
    from shakerdeck.analysis.dump import iter_frames

    block = Manifest.read(rundir).dump
    if block is None or block.file is None:
        raise RuntimeError(f"{rundir}: manifest without an averaging dump")
    dump = block.file
    for fr in iter_frames(rundir / dump, ("mass", "vx", "vy")):
        yield {"y": fr.positions[:, 1], **fr.data}


def _block_se(values: np.ndarray, blocks: int = 10) -> float:
    k = len(values) // blocks
    means = values[: k * blocks].reshape(blocks, k).mean(axis=1)
    return float(means.std(ddof=1) / math.sqrt(blocks))


def bed_statistics(rundir: Path) -> dict[str, tuple[float, float]]:
    """(value, standard error) of the four statistics of one run folder (cgs)."""
    from shakerdeck.analysis.pipeline import analyze_rundir

    heights, kinetic = [], []
    for fr in _frames(rundir):
        heights.append(fr["y"].mean())
        kinetic.append((0.5 * fr["mass"] * (fr["vx"] ** 2 + fr["vy"] ** 2)).mean())
    with warnings.catch_warnings():  # run by plain lmp: status.json still says "generated"
        warnings.simplefilter("ignore", UserWarning)
        analyze_rundir(rundir, progress=False)
    pattern = json.loads((rundir / "analysis" / "pattern.json").read_text())
    band = pattern.get("wall_band_uy", {}).get("both", {})
    return {
        "mean height (cm)": (float(np.mean(heights)), _block_se(np.asarray(heights))),
        "kinetic energy (erg/grain)": (float(np.mean(kinetic)), _block_se(np.asarray(kinetic))),
        "psi_max (cm^2/s)": (float(pattern["psi_max"]), float("nan")),
        "wall-band u_y (cm/s)": (float(band.get("mean", float("nan"))), float(band.get("sem", float("nan")))),
    }


def accuracy(root: Path, cycles: int) -> tuple[list[float], dict[str, list[tuple[float, float]]]]:
    """Statistics at each dt of DT_DIVISORS (same seed, same settled start)."""
    base = load_spec(PAPER)
    t_c = derived(base)["t_contact_min"]
    run = {"settle_time": 0.5, "transient_cycles": 10, "average_cycles": cycles, "snapshots_per_cycle": 4}
    dts, stats = [], {}
    for div in DT_DIVISORS:
        rundir, man = _make(root, f"dt{div}", {"timestep": t_c / div, "force_timestep": True}, **run)
        _run_lmp(rundir)
        dts.append(man["derived"]["timestep"])
        for key, value in bed_statistics(rundir).items():
            stats.setdefault(key, []).append(value)
        shutil.rmtree(rundir / "dumps")
    return dts, stats


def _extrapolate(dts: list[float], values: list[float]) -> float:
    _slope, intercept = np.polyfit(np.asarray(dts), np.asarray(values), 1)
    return float(intercept)


def main() -> None:
    quick = os.environ.get("BENCH_STUDY_QUICK") == "1"
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        root = Path(tmp)
        cost = cost_per_cycle(root)
        ratios = [a / b for a, b in zip(cost["first_round"], cost["today"], strict=True)]
        print(f"cost per cycle, {ROUNDS} interleaved rounds (plain lmp -in, 1 core):")
        for name, vals in cost.items():
            med = statistics.median(vals)
            print(f"  {name:12s} " + "  ".join(f"{v:.3f}" for v in vals) + f"  s/cycle (median {med:.3f})")
        print(
            f"  speed-up today / first round: median {statistics.median(ratios):.2f}x "
            f"(rounds {min(ratios):.2f}..{max(ratios):.2f})"
        )

        slow = concurrency_slowdown(root, cores) if cores > 1 else 1.0
        man = Manifest.read(root / "today").as_layout1()
        settle_cycles = load_spec(PAPER).run.settle_time * load_spec(PAPER).drive.frequency
        per_point = (settle_cycles + STUDY_CYCLES) * statistics.median(cost["today"]) * slow
        waves = math.ceil(STUDY_POINTS / cores)
        print(f"running {cores} points at once costs {slow:.2f}x per cycle")
        print(
            f"projected full study ({STUDY_POINTS} points x {STUDY_CYCLES:.0f} cycles + settle, {cores} cores, "
            f"dt = {man['derived']['timestep']:.4g} s): {waves} waves x {per_point:.0f} s = "
            f"{waves * per_point / 60:.1f} min of LAMMPS loop time (plus the engine's overhead, "
            "benchmarks/bench_engine_overhead.py)"
        )

        cycles = 30 if quick else 100
        dts, stats = accuracy(root, cycles)
        print(f"accuracy against dt -> 0 (linear extrapolation; {cycles} averaged cycles each, same seed):")
        print("  " + " " * 28 + "".join(f"t_c/{d:<9d}" for d in DT_DIVISORS) + "dt->0")
        for key, vals in stats.items():
            limit = _extrapolate(dts, [v for v, _ in vals])
            cells = []
            for v, se in vals:
                dev = (v - limit) / abs(limit) if limit else float("nan")
                rel_se = se / abs(limit) if limit and math.isfinite(se) else float("nan")
                cells.append(f"{100 * dev:+5.1f}%" + (f"±{100 * rel_se:.1f}" if math.isfinite(rel_se) else "     "))
            print(f"  {key:28s}" + " ".join(f"{c:12s}" for c in cells) + f"{limit:.4g}")
