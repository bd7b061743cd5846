"""The README's "From Python" block is real: run exactly it, on ``examples/tiny.toml`` and a two-point sweep."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import xarray as xr

import shakerdeck as sd

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"
pytestmark = pytest.mark.slow

# the only changes to the README's code: the tiny spec for the paper's, two sweep points for thirty
REDUCTIONS = {'"examples/paper.toml"': repr(str(TINY)), '"log:50:10000:30"': '"log:50:10000:2"'}


def readme_block() -> str:
    """The first ``python`` code block of the README's "From Python" section."""
    text = (REPO / "README.md").read_text()
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    match = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    assert match, "README.md: no python block in the From Python section"
    return match.group(1)


def test_the_readme_example_runs(tmp_path, monkeypatch):
    code = readme_block()
    for old, new in REDUCTIONS.items():
        assert code.count(old) == 1, f"the README block no longer says {old}: update REDUCTIONS"
        code = code.replace(old, new)
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(code, "README.md (From Python)", "exec"), ns)

    tiny = sd.load_spec(TINY)
    run, result, sweep, findings = ns["run"], ns["result"], ns["sweep"], ns["findings"]
    assert run.path == tmp_path / "runs" / "g2000"
    assert run.manifest["spec"]["material"]["gamma_n"] == 2000.0 and run.manifest["seed"] == 1
    status = run.status
    assert (status.state, status.escaped_grains) == ("done", 0)
    assert status.cycles_done == tiny.run.transient_cycles + tiny.run.average_cycles
    assert status.raw == json.loads((run.path / "status.json").read_text())

    analysis = run.path / "analysis"
    with xr.open_dataset(analysis / "fields.nc") as on_disk:
        xr.testing.assert_identical(result.fields, on_disk.load())
    assert json.loads(json.dumps(result.pattern, default=str)) == json.loads((analysis / "pattern.json").read_text())
    assert result.phases.sizes["phase"] == 8
    assert set(result.figures) == {"fig2", "sections", "phases"}

    assert sweep.params == {"gamma_n": [50.0, 10000.0]}
    assert [s.state for s in sweep.status] == ["done", "done"]
    spec_file = tmp_path / "sweeps" / "fig3" / "spec.toml"  # the overridden spec, as the sweep's points were made of
    assert sd.load_spec(spec_file) == ns["spec"]
    assert [r.manifest["spec"]["material"]["gamma_n"] for r in sweep.runs] == [50.0, 10000.0]
    table = sweep.analysis.table
    assert sorted(table["gamma_n"]) == [50.0, 10000.0] and set(table["state"]) == {"done"}
    assert sweep.analysis.fig3.is_file()
    assert isinstance(findings, list) and all(isinstance(f, sd.Finding) for f in findings)
