"""The map claims (docs/REGISTERED.md) judged on finished map folders:
`python docs/regimes/map_claims.py MAPDIR ...`."""
import sys
from pathlib import Path

from shakerdeck.regime.reading import read_map_folder
from shakerdeck.reproduction.claims import CLAIMS
from shakerdeck.reproduction.readings import Reproduction

maps = [read_map_folder(p) for p in sys.argv[1:]]
study = Reproduction(outdir=Path("/tmp"), record={}, frames={}, states={}, transitions={}, restitution=None, maps=maps)
for c in CLAIMS:
    if c.name in ("lower_acceleration", "amplitude_dependence", "velocity_indicator", "averaging_invariance",
                 "restitution_boundary"):
        v = c.judge(study)
        print(f"## {c.name}: {v.verdict}\n{v.value}\n")
