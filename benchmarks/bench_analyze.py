"""Analysis speed and memory: frames per second for a 1250-atom dump of 400 frames (the dump columns of a
shakerdeck run), the wall time of the whole analysis (fields, patterns, NetCDF, pictures; target ≤ 3 s), and
the peak memory of the frame loop for 400 versus 1600 frames (must stay flat: frames are streamed).
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from shakerdeck.analysis.dump import extra_columns, open_reader, scan_dump, write_dump
from shakerdeck.analysis.fields import CycleAccumulator, CycleAverage, Drive
from shakerdeck.analysis.pipeline import analyze_dumps

N_ATOMS = 1250
F, A, DT = 10.0, 4.0, 2e-5  # Hz, cm, s
EVERY = 2500  # steps between frames: two per period
TARGET_S = 3.0


def write_bench_dump(path: Path, frames: int, seed: int = 0) -> None:
    """A bed of 1250 grains in a 100 cm box with a two-roll drift, shaken, columns as shakerdeck writes them."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, 100, N_ATOMS)
    y = rng.uniform(0, 60, N_ATOMS)
    radius = rng.uniform(0.6, 1.4, N_ATOMS)
    ids = np.arange(1, N_ATOMS + 1)
    types = np.ones(N_ATOMS, int)
    box = [(-8.2, 108.2), (-4.2, 1500.0), (-0.5, 0.5)]
    with open(path, "w") as fh:
        for k in range(frames):
            step = k * EVERY
            t = step * DT
            x = np.clip(
                x + 0.3 * np.sin(2 * math.pi * x / 100) * np.cos(math.pi * y / 60) + rng.normal(0, 0.2, N_ATOMS), 0, 100
            )
            y = np.clip(y + rng.normal(0, 0.2, N_ATOMS), 0, 60)
            pos = np.column_stack([x + A * math.sin(2 * math.pi * F * t), y, np.zeros(N_ATOMS)])
            extra = {
                "vx": rng.normal(0, 50, N_ATOMS),
                "vy": rng.normal(0, 50, N_ATOMS),
                "vz": np.zeros(N_ATOMS),
                "radius": radius,
                "mass": 2 * math.pi * radius**2,
                "omegaz": rng.normal(0, 10, N_ATOMS),
            }
            write_dump(fh, step, ids, types, pos, box, extra=extra, bounds_flags="ff ff pp")


def frame_loop(path: Path, reader: str = "fast") -> tuple[float, int]:
    """Seconds and frames of scan + MDAnalysis streaming + accumulation."""
    t0 = time.perf_counter()
    info = scan_dump(path)
    acc = CycleAccumulator(Drive(F, A, DT), 100.0, [1])
    traj = open_reader(info, extra_columns(info), DT, reader=reader)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        CycleAverage(traj, info, acc).run(stop=info.n_frames, verbose=False)
    traj.close()
    return time.perf_counter() - t0, info.n_frames


_MEMORY_PROBE = """
import sys
from pathlib import Path
from benchmarks.bench_analyze import frame_loop

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) / 1024

frame_loop(Path(sys.argv[1]))  # warm-up: imports, MDAnalysis and numpy caches
with open("/proc/self/clear_refs", "w") as fh:
    fh.write("5")  # reset the peak resident size (VmHWM) to the current one
base = status("VmRSS")
frame_loop(Path(sys.argv[2]))
print(base, status("VmHWM"))
"""


def peak_memory(warmup: Path, path: Path) -> tuple[float, float]:
    """``(baseline, growth)`` in MiB: resident memory of a warmed-up process, and how far :func:`frame_loop` over
    ``path`` raises its peak above it (Linux ``VmHWM`` after resetting it through ``/proc/self/clear_refs``)."""
    root = Path(__file__).resolve().parent.parent
    out = subprocess.run(
        [sys.executable, "-c", _MEMORY_PROBE, str(warmup), str(path)],
        capture_output=True,
        text=True,
        check=True,
        cwd=root,
    ).stdout.split()
    base, peak = (float(v) for v in out[-2:])
    return base, peak - base


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        small, large = tmp / "d400.txt", tmp / "d1600.txt"
        write_bench_dump(small, 400)
        write_bench_dump(large, 1600)
        frame_loop(small)  # warm-up (imports, caches)
        secs = {}
        for reader in ("fast", "mdanalysis"):
            secs[reader], n = min(frame_loop(small, reader) for _ in range(2))
            print(
                f"frame loop (scan + read + accumulate), {N_ATOMS} atoms, reader {reader}: {n} frames in "
                f"{secs[reader]:.2f} s = {n / secs[reader]:.0f} frames/s"
            )
        print(f"fast reader speed-up over MDAnalysis's line parser: {secs['mdanalysis'] / secs['fast']:.1f}x")
        t0 = time.perf_counter()
        analyze_dumps([small], F, A, 100.0, DT, [1], tmp / "out", progress=False)
        total = time.perf_counter() - t0
        print(
            f"whole analysis of 400 frames, fast reader (fields + patterns + NetCDF + 2 PNGs): {total:.2f} s "
            f"(target ≤ {TARGET_S:g} s: {'met' if total <= TARGET_S else 'NOT met'})"
        )
        secs_l, n_l = frame_loop(large)
        print(
            f"frame loop, {n_l} frames: {secs_l:.2f} s = {n_l / secs_l:.0f} frames/s "
            f"(time ratio 1600/400: {secs_l / secs['fast']:.2f}, ideal 4)"
        )
        (base, m_small), (_, m_large) = peak_memory(small, small), peak_memory(small, large)
        print(
            f"peak memory added by the frame loop (VmHWM over a {base:.0f} MiB warmed-up process): "
            f"400 frames {m_small:.1f} MiB, 1600 frames {m_large:.1f} MiB (difference "
            f"{m_large - m_small:+.1f} MiB; flat ≈ 0)"
        )


if __name__ == "__main__":
    main()
