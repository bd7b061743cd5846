"""`shakerdeck demo`: spec -> run -> analysis in one command, reusing a finished run of the same spec."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.manifests import manifest_view

from shakerdeck.cli import main
from shakerdeck.reproduction.demo import SHORT

pytestmark = pytest.mark.integration

TINY = Path(__file__).resolve().parents[2] / "examples" / "tiny.toml"


def test_demo_end_to_end_then_reused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "-o", str(out), "--spec", str(TINY)]) == 0
    printed = capsys.readouterr().out
    run = out / "run"
    for name in ("analysis/fig2.png", "analysis/pattern.json"):
        assert str((run / name).resolve()) in printed
    manifest = manifest_view(run)
    assert manifest["spec"]["run"]["average_cycles"] == SHORT["average_cycles"]
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "done" and status["escaped_grains"] == 0
    pattern = json.loads((run / "analysis" / "pattern.json").read_text())
    assert pattern["pattern"] in ("bulk", "coexisting", "surface", "none")

    # a second demo of the same spec reuses the finished run (no rerun), redoing only the analysis
    dump = run / manifest["dump"]["file"]
    before = dump.stat().st_mtime_ns
    assert main(["demo", "-o", str(out), "--spec", str(TINY)]) == 0
    assert dump.stat().st_mtime_ns == before

    # another damping is another spec: the run is regenerated
    assert main(["demo", "-o", str(out), "--spec", str(TINY), "--gamma-n", "500"]) == 0
    assert manifest_view(run)["physics"]["gamma_n"] == 500.0
