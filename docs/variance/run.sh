#!/bin/sh
# The variance components of issue 29 (docs/VARIANCE.md): at 3 points near the 10 Hz boundary, a fixed floor
# (walls.seed = 1) under 5 grain seeds (seed = 1 … 5) and fixed grains (seed = 1) on 5 floors (walls.seed = 1 … 5);
# 9 runs per point (the pair seed 1, floor 1 is shared). Run from the repository root; OUT defaults to
# /work/runs/variance. Every run is niced; at most 2 at a time.
set -e
OUT=${OUT:-/work/runs/variance}
for pt in "2.75 1e4" "2.0 3e3" "4.0 1e5"; do
  set -- $pt
  nice -n 19 .venv/bin/shakerdeck study examples/paper.toml --at amplitude=$1 --at gamma_n=$2 --at walls.seed=1 \
    --vary seed=2,3,4,5 --vary walls.seed=2,3,4,5 --max-parallel 2 --no-progress -o "$OUT/A$1-g$2"
done
