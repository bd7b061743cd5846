"""`shakerdeck run` on the paper's system (1000 grains, exact model): seconds per drive cycle serial and with
2 MPI ranks, and the overhead of the engine's chunked in-process run (one ``run`` per cycle, restart files,
status updates) against one plain in-process execution of the same deck (``lmp -in`` semantics).

A short version of ``examples/paper.toml``: settle 1 s (as the paper spec), 5 transient and 1 averaging
cycle. Seconds per cycle are the median LAMMPS loop time of the shaken cycles (one chunk per cycle in
``log.lammps``). The overhead is the best of two alternating repetitions of each variant (target ≤ 2 %), in
wall and in CPU time (CPU time is the steadier one on a shared machine). MPI timings need idle cores: on a
loaded machine the ranks wait for each other.
"""

from __future__ import annotations

import contextlib
import re
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from shakerdeck.deck.render import generate
from shakerdeck.plugins.lammps_runtime import new_lammps
from shakerdeck.run.engine import run_rundir
from shakerdeck.rundir.manifest import Manifest
from shakerdeck.specification.schema import load_spec, with_overrides

REPO = Path(__file__).resolve().parents[1]
OVERRIDES = {"settle_time": 1.0, "transient_cycles": 5, "average_cycles": 1}
REPEATS = 5  # alternating engine/plain pairs: one machine's speed drifts by ~10 % between runs
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps")


def _rundir(root: Path, name: str) -> Path:
    spec = with_overrides(load_spec(REPO / "examples" / "paper.toml"), OVERRIDES)
    return generate(spec, root / name)


def _shaken_cycle_seconds(rundir: Path, settle_chunks: int) -> list[float]:
    loops = [float(m.group(1)) for m in LOOP.finditer((rundir / "log.lammps").read_text())]
    return loops[settle_chunks:]


def _loop_seconds(rundir: Path) -> float:
    """Sum of LAMMPS's own "Loop time" lines: the time spent integrating, without set-up and orchestration."""
    return sum(float(m.group(1)) for m in LOOP.finditer((rundir / "log.lammps").read_text()))


def _engine(rundir: Path, np_: int = 1) -> tuple[float, float, float]:
    """Wall and CPU seconds of ``shakerdeck run`` (CPU: this process, i.e. in-process LAMMPS), and loop seconds."""
    c0, w0 = time.process_time(), time.perf_counter()
    out = run_rundir(rundir, np=np_, progress=False, force=True)
    if out.state != "done":
        raise RuntimeError(f"{rundir}: {out.state}: {out.reason}")
    return time.perf_counter() - w0, time.process_time() - c0, _loop_seconds(rundir)


def _plain(rundir: Path) -> tuple[float, float, float]:
    """The same deck executed in-process in one go (every ``run N`` whole, the deck's own restart command);
    timed like the engine, LAMMPS start-up and shut-down included."""
    for d in ("dumps", "restart"):
        (rundir / d).mkdir(exist_ok=True)
    c0, w0 = time.process_time(), time.perf_counter()
    lmp = new_lammps()
    try:
        with contextlib.chdir(rundir):
            lmp.command("log log.lammps")
            lmp.file("in.lammps")
    finally:
        lmp.close()
    return time.perf_counter() - w0, time.process_time() - c0, _loop_seconds(rundir)


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="bench-run-") as tmp:
        root = Path(tmp)
        serial = _rundir(root, "serial")
        m = Manifest.read(serial).as_layout1()
        d = m["derived"]
        spc = d["steps_per_cycle"]
        settle_chunks = -(-d["settle_steps"] // spc)
        n_atoms = m["container"]["n_grains"] + m["container"]["n_wall_particles"]
        print(
            f"paper system: {m['container']['n_grains']} grains + {m['container']['n_wall_particles']} wall "
            f"particles, dt = {d['timestep']:.4g} s, {spc} steps/cycle; settle {d['settle_steps']} steps, "
            f"{OVERRIDES['transient_cycles'] + OVERRIDES['average_cycles']} shaken cycles"
        )

        plain_dir = root / "plain"
        shutil.copytree(serial, plain_dir)
        engine_times, plain_times = [], []
        for k in range(REPEATS):
            if k % 2:
                plain_times.append(_plain(plain_dir))
                engine_times.append(_engine(serial))
            else:
                engine_times.append(_engine(serial))
                plain_times.append(_plain(plain_dir))
        per_cycle = _shaken_cycle_seconds(serial, settle_chunks)
        s1 = statistics.median(per_cycle)
        print(
            f"serial (in-process): {s1:.3f} s per shaken cycle "
            f"({n_atoms * spc / s1:.3g} atom-steps/s; cycles {', '.join(f'{t:.3f}' for t in per_cycle)})"
        )

        mpi = root / "mpi"
        shutil.copytree(serial, mpi)
        _engine(mpi, np_=2)
        per_cycle2 = _shaken_cycle_seconds(mpi, settle_chunks)
        s2 = statistics.median(per_cycle2)
        print(f"2 ranks (mpiexec -n 2 lmp): {s2:.3f} s per shaken cycle; speed-up {s1 / s2:.2f}x")

        for k, what in ((0, "wall"), (1, "CPU")):
            ratios = sorted((e[k] - p[k]) / p[k] * 100.0 for e, p in zip(engine_times, plain_times, strict=True))
            e_med = statistics.median(t[k] for t in engine_times)
            p_med = statistics.median(t[k] for t in plain_times)
            print(
                f"whole deck in-process, {what}: chunked engine {e_med:.2f} s,"
                f" plain lmp.file {p_med:.2f} s (medians of {REPEATS});"
                f" difference {statistics.median(ratios):+.1f} % (median of pairs, range {ratios[0]:+.1f} .. "
                f"{ratios[-1]:+.1f} %)"
            )
        # The VM's speed drifts by 10-20 % from one run to the next, which swamps a 2 % effect in the totals.
        # What the engine adds is what happens outside LAMMPS's integration loops (run set-up per chunk,
        # restart files, status updates, dump bookkeeping): measure that directly.
        outside = sorted(
            ((e[0] - e[2]) - (p[0] - p[2])) / p[2] * 100.0 for e, p in zip(engine_times, plain_times, strict=True)
        )
        overhead = statistics.median(outside)
        verdict = "OK" if overhead <= 2.0 else "ABOVE TARGET"
        print(
            f"chunking overhead (wall time outside the integration loops, engine minus plain, relative to the "
            f"plain loop time): {overhead:+.2f} % (range {outside[0]:+.2f} .. {outside[-1]:+.2f} %; "
            f"target <= 2 %): {verdict}"
        )


if __name__ == "__main__":
    main()
