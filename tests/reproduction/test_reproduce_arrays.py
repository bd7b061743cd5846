"""``shakerdeck reproduce --scheduler slurm``: one job array per sweep (its own points only), then one report job
that waits for all of them (``afterok``) and runs ``reproduce --report-only``. SLURM's tools are stand-ins that
record their arguments and hand out job ids; nothing runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from shakerdeck.cli import main

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
TINY = REPO / "examples" / "tiny.toml"

SBATCH = r"""#!{python}
import json, pathlib, sys
log = pathlib.Path({log!r})
calls = json.loads(log.read_text()) if log.exists() else []
calls.append(sys.argv[1:])
log.write_text(json.dumps(calls))
print(1000 + len(calls))
"""
QUIET = "#!/bin/sh\nexit 0\n"  # squeue, sacct, scontrol: the jobs are unknown to them


@pytest.fixture
def fake_slurm(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "sbatch.json"
    (bindir / "sbatch").write_text(SBATCH.format(python=sys.executable, log=str(log)))
    for tool in ("squeue", "sacct", "scontrol"):
        (bindir / tool).write_text(QUIET)
    for f in bindir.iterdir():
        f.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{os.environ['PATH']}")
    return log


def test_arrays_then_one_report_job_afterok(
    fake_slurm: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "repro"
    args = [
        "reproduce",
        "--quick",
        "--spec",
        str(TINY),
        "--seeds",
        "1",
        "-o",
        str(root),
        "--scheduler",
        "slurm",
        "--partition",
        "short",
        "--time",
        "30",
        "--no-progress",
    ]
    assert main(args) == 0
    printed = capsys.readouterr().out
    calls = json.loads(fake_slurm.read_text())
    # fig2: 4 points; fig3: only 50 (its others are fig2's); seeds (the spec's seed): 2000 and 200 (1e4, 50 linked)
    assert [c[-1].rsplit("/", 3)[-3] for c in calls[:3]] == ["fig2", "fig3", "seeds"]
    arrays = [Path(c[-1]).read_text() for c in calls[:3]]
    assert "--array=0-3" in arrays[0] and "--array=0-0" in arrays[1] and "--array=0-1" in arrays[2]
    report_call = calls[3]
    assert len(calls) == 4 and "--dependency=afterok:1001:1002:1003" in report_call
    script = Path(report_call[-1]).read_text()
    assert f"reproduce --quick -o {root} --report-only --no-progress" in script
    assert "#SBATCH --partition=short" in script and "#SBATCH --time=00:30:00" in script
    assert "report job 1004" in printed and not (root / "report.md").exists()
    record = json.loads((root / "reproduction.json").read_text())
    assert record["report_jobs"][0] == {**record["report_jobs"][0], "job_id": "1004", "after": ["1001", "1002", "1003"]}
    assert record["sessions"][-1]["outcome"] == "submitted"

    # the report job itself, run here before any point has finished: a report that says so, nothing submitted
    line = next(x for x in script.splitlines() if x.startswith("exec "))
    r = subprocess.run(["bash", "-c", line.removeprefix("exec ")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    md = (root / "report.md").read_text()
    assert "INCOMPLETE" in md and "fig2: 4 points" in md
    verdicts = json.loads((root / "verdicts.json").read_text())["claims"]
    assert {c["name"]: c["verdict"] for c in verdicts}["high_damping"] == "inconclusive"
    assert len(json.loads(fake_slurm.read_text())) == 4
