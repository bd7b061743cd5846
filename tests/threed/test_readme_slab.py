"""The README's 3D section is real: its three commands, exactly, on the committed ``examples/slab.toml``."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from shakerdeck.cli import main
from shakerdeck.rundir.manifest import Manifest

REPO = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.slow, pytest.mark.integration]


def readme_commands() -> list[list[str]]:
    """The ``shakerdeck`` command lines of the bash block in the README's "A 3D slab" section (comments cut)."""
    section = (REPO / "README.md").read_text().split("## A 3D slab", 1)[1].split("\n## ", 1)[0]
    match = re.search(r"```bash\n(.*?)```", section, re.DOTALL)
    assert match, "README.md: no bash block in the 3D section"
    lines = [shlex.split(line, comments=True) for line in match.group(1).splitlines()]
    return [words for words in lines if words]


def test_the_readme_slab_commands_run(tmp_path, monkeypatch) -> None:
    commands = readme_commands()
    assert [c[:2] for c in commands] == [["shakerdeck", "generate"], ["shakerdeck", "run"], ["shakerdeck", "analyze"]]
    monkeypatch.chdir(REPO)  # the README's paths are relative to the repository root
    out = tmp_path / "slab"
    for words in commands:
        args = [str(out) if w == "runs/slab" else w for w in words[1:]]
        assert main(args) == 0, words
    manifest = Manifest.read(out)
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "done" and status["lost_atoms"] == 0 and status["escaped_grains"] == 0
    assert manifest.spec["system"]["dimension"] == 3
    pattern = json.loads((out / "analysis" / "pattern.json").read_text())
    depth = json.loads((out / "analysis" / "depth.json").read_text())
    assert set(depth["layers"]) == {"front", "middle", "back"}  # rough plates, D = 3 mean diameters
    assert depth["depth_cm"] == pytest.approx(6.0)
    # the depth average of the bands is the headline of pattern.json: the layers' samples weighted by their counts
    both = [depth["layers"][n]["both"] for n in depth["names"]]
    weighted = sum(b["mean"] * b["n_samples"] for b in both) / sum(b["n_samples"] for b in both)
    assert weighted == pytest.approx(pattern["wall_band_uy"]["both"]["mean"], rel=0.02, abs=0.05)
