"""What the analysis dump costs at the observable's 8-16 frames per cycle (fused paper deck, shaken phase).

The same deck and shaken state as ``bench_speed``, each variant in its own LAMMPS instance, interleaved rounds of
one drive cycle: no dump; ``dump custom`` text with the deck's columns and format (``%.10g``, sorted by id) at 8
and 16 frames per cycle; the same columns in LAMMPS's binary ``dump custom`` format (file name ``*.bin``) and
gzipped text (``custom/gz``) at 16. Prints CPU µs per step (median) and the cost against no dump. The analysis
reads text dumps only (MDAnalysis ``LAMMPSDUMP``); a binary reader would be new code.
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

from benchmarks.bench_speed import _steps_per_cycle, compare, paper_spec, shaken_state
from shakerdeck.deck.render import DUMP_COLUMNS, generate

ROUNDS = 5


LABELS = {"none": "no dump", "text8": "text, 8/cycle", "text16": "text, 16/cycle", "bin16": "binary, 16/cycle",
          "gz16": "gzip text, 16/cycle"}


def variants(root: Path, spc: int) -> dict[str, tuple[str, ...]]:
    cols = " ".join(DUMP_COLUMNS)
    out: dict[str, tuple[str, ...]] = {"none": ()}
    for name, frames, fmt in (("text8", 8, "txt"), ("text16", 16, "txt"), ("bin16", 16, "bin"),
                              ("gz16", 16, "gz")):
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
            print(f"  {LABELS[name]:22s} {cps * 1e6:7.1f} CPU us/step  {100 * (cps / base - 1):+6.1f} % against "
                  "no dump")


if __name__ == "__main__":
    main()
