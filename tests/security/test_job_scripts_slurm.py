"""A sweep folder named with a command substitution runs through a real single-node SLURM (tools/slurm/): the
points and the analysis job complete, their logs land in the folder, and the substitution never runs."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from helpers.batch_helpers import REPO, tiny_sweep

from shakerdeck.campaigns.batch import submit, sweep_status

pytestmark = pytest.mark.slurm
SLURM_DIR = os.environ.get("SLURM_LOCAL_DIR", "/tmp/shakerdeck-slurm")


@pytest.fixture(scope="module")
def slurm() -> Iterator[None]:
    """A running single-node SLURM; stopped afterwards (by pid) if this fixture started it."""
    env = {**os.environ, "SLURM_LOCAL_DIR": SLURM_DIR}
    r = subprocess.run(
        [str(REPO / "tools/slurm/start-slurm.sh")], env=env, capture_output=True, text=True, timeout=300, check=False
    )
    if r.returncode != 0:
        subprocess.run([str(REPO / "tools/slurm/stop-slurm.sh")], env=env, timeout=120, check=False)
    assert r.returncode == 0, r.stderr + r.stdout
    started_here = "already running" not in r.stdout
    yield
    if started_here:
        subprocess.run([str(REPO / "tools/slurm/stop-slurm.sh")], env=env, timeout=120, check=False)


def job_state(job: str) -> str:
    out = subprocess.run(["scontrol", "show", "job", "-o", job], capture_output=True, text=True, check=True).stdout
    return dict(kv.split("=", 1) for kv in out.split() if "=" in kv)["JobState"]


def test_substitution_in_the_sweep_folder_under_real_slurm(slurm: None, tmp_path: Path) -> None:
    sweep = tiny_sweep(tmp_path / "sw$(touch${IFS}PWNED)", {"gamma_n": [1e4]})
    sub = submit(sweep, scheduler="slurm", then_analyze=True)
    assert sub.job_id and sub.analyze_job_id
    end = time.monotonic() + 180
    while job_state(sub.analyze_job_id) in ("PENDING", "RUNNING") and time.monotonic() < end:
        time.sleep(0.5)
    assert job_state(sub.analyze_job_id) == "COMPLETED"
    assert [s.state for s in sweep_status(sweep)] == ["done"]
    logs = sorted(p.name for p in (sweep.path / "batch" / "logs").iterdir())
    assert f"slurm-{sub.job_id}_0.out" in logs and any(n.endswith("-analyze.out") for n in logs), logs
    assert (sweep.path / "analysis" / "fig3.png").is_file()
    assert list(tmp_path.rglob("PWNED")) == [] and not (Path(SLURM_DIR) / "PWNED").exists()
