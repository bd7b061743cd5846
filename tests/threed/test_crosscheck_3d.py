"""``shakerdeck crosscheck`` at a 3D point: the tiny slab (smooth plates, 1 s/10 settling, 1 + 1 cycles), six
paired seeds, LAMMPS against the reference engine.

A chaotic bed is compared as an ensemble, never one trajectory to a fixed tolerance: for each of four observables
(wall-band u_y, mean grain height, kinetic energy, rms spin) the mean paired difference over the seeds must lie
within max(2 %, t(1 − α/2, 5) · SE) (``validate.suite.ensemble_row``; SE from the seeds' spread) with α = 1e-3.
If the engines agree (within the 2 % floor), each check fails by chance with probability ≤ 1e-3, the four
together ≤ 4e-3 (Bonferroni): about one CI run in 250 at most.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.batch_helpers import cli
from helpers.manifests import manifest_view

from shakerdeck.validation.suite import STAT_FLOOR, ensemble_row

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
ALPHA = 1e-3
OBSERVABLES = ("wall_uy_both", "mean_height", "kinetic_energy", "spin_rms")


def test_a_3d_crosscheck_pairs_the_engines_over_seeds(tmp_path: Path) -> None:
    spec = tmp_path / "slab.toml"
    text = (REPO / "examples" / "tiny.toml").read_text()
    text = text.replace("[system]", '[system]\ndimension = 3\nn_grains_per = "cross_section"', 1)
    text = text.replace("settle_time = 0.3", "settle_time = 0.1").replace("average_cycles = 2", "average_cycles = 1")
    spec.write_text(text + '\n[walls]\nfront = "smooth"\n')
    out = tmp_path / "cc"
    r = cli(
        "crosscheck", str(spec), "--seeds", "6", "-o", str(out), "--max-parallel", "1", "--no-progress", timeout=600
    )
    assert r.returncode == 0, r.stdout + r.stderr
    report = json.loads((out / "crosscheck.json").read_text())
    block = report["combos"][0]
    assert block["pairing_ok"] and report["n_done"] == 12
    base, ref = block["variants"]
    assert manifest_view(out / "p0001")["physics"]["dimension"] == 3
    rows = []
    for key in OBSERVABLES:
        lmp = [s["observables"][key] for s in base["seeds"]]
        rv = [s["observables"][key] for s in ref["seeds"]]
        assert len(lmp) == len(rv) == 6 and len(set(lmp)) == 6  # six different beds
        rows.append(ensemble_row(8, key, lmp, rv, STAT_FLOOR, alpha=ALPHA))
    assert all(row.passed for row in rows), [(row.quantity, row.note) for row in rows]
