"""What the analysis dump costs at the observable's 8-16 frames per cycle (fused paper deck, shaken phase).

The same deck and shaken state as ``bench_speed``, each variant in its own LAMMPS instance, interleaved rounds of
one drive cycle: no dump; ``dump custom`` text with the deck's columns and format (``%.10g``, sorted by id) at 8
and 16 frames per cycle; the same columns in LAMMPS's binary ``dump custom`` format (file name ``*.bin``) and
gzipped text (``custom/gz``) at 16. Prints CPU µs per step (median) and the cost against no dump. Then the
reading side: the text and binary dumps just written (the same frames) streamed through
:func:`shakerdeck.analysis.dump.iter_frames` (text: MDAnalysis ``LAMMPSDUMP`` with numpy parsing; binary:
``shakerdeck/analysis/dumpbin.py``), alternately, ``READS`` times each: ms per frame and the ratio.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.bench_speed import _steps_per_cycle, compare, paper_spec, shaken_state
from shakerdeck.deck.render import DUMP_COLUMNS, generate

ROUNDS = 5
READS = 5


LABELS = {
    "none": "no dump",
    "text8": "text, 8/cycle",
    "text16": "text, 16/cycle",
    "bin16": "binary, 16/cycle",
    "gz16": "gzip text, 16/cycle",
}


def variants(root: Path, spc: int) -> dict[str, tuple[str, ...]]:
    cols = " ".join(DUMP_COLUMNS)
    out: dict[str, tuple[str, ...]] = {"none": ()}
    for name, frames, fmt in (("text8", 8, "txt"), ("text16", 16, "txt"), ("bin16", 16, "bin"), ("gz16", 16, "gz")):
        style = "custom/gz" if fmt == "gz" else "custom"
        path = root / f"dump.{frames}.{fmt}" if fmt != "gz" else root / f"dump.{frames}.txt.gz"
        modify = "dump_modify d sort id" + ("" if fmt == "bin" else " format float %.10g")
        out[name] = (f"dump d grains {style} {round(spc / frames)} {path} {cols}", modify)
    return out


def main() -> None:
    here = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        try:
            data = shaken_state(root)
        finally:
            os.chdir(here)
        rundir = generate(paper_spec("fused"), root / "fused")
        extra = variants(root, _steps_per_cycle(rundir))
        timings = compare(dict.fromkeys(extra, rundir), data, root, ROUNDS, extra)
        base = statistics.median(timings["none"].cpu_per_step())
        print(f"fused paper deck, {timings['none'].natoms} atoms, {ROUNDS} interleaved rounds of one cycle")
        for name, t in timings.items():
            cps = statistics.median(t.cpu_per_step())
            print(
                f"  {LABELS[name]:22s} {cps * 1e6:7.1f} CPU us/step  {100 * (cps / base - 1):+6.1f} % against no dump"
            )
        read_cost(root / "dump.16.txt", root / "dump.16.bin")


def read_cost(text: Path, binary: Path) -> None:
    """Stream both dumps through the analysis' reader, alternately: CPU ms per frame and the ratio."""
    from shakerdeck.analysis.dump import iter_frames

    columns = ("vx", "vy", "radius", "mass", "omegaz")
    times: dict[str, list[float]] = {"text": [], "binary": []}
    frames = 0
    for _ in range(READS):
        for name, path in (("text", text), ("binary", binary)):
            t0 = time.process_time()
            frames = sum(1 for _ in iter_frames(path, columns))
            times[name].append((time.process_time() - t0) / frames)
    ratios = sorted(a / b for a, b in zip(times["text"], times["binary"], strict=True))
    print(
        f"  reading {frames} frames ({text.stat().st_size / 1e6:.1f} MB text, {binary.stat().st_size / 1e6:.1f} MB "
        f"binary) through iter_frames: text {1e3 * statistics.median(times['text']):.2f} ms/frame, binary "
        f"{1e3 * statistics.median(times['binary']):.2f} ms/frame; binary {statistics.median(ratios):.1f}x faster "
        f"(median of {READS}, range {ratios[0]:.1f} .. {ratios[-1]:.1f})"
    )


if __name__ == "__main__":
    main()
