"""The install route into one's own environment (README, "Install into your own environment"): ``pip install`` of
the source tree into a clean virtualenv (no system site packages) builds the plugin against the ``lammps`` wheel,
and ``generate → run → analyze`` of ``examples/tiny.toml`` (and the way into the grains) then works there, from
Python and from the command."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from helpers.clean_venv import REPO, clean_env, copy_source, make_venv

SCRIPT = """
import os, sys
import shakerdeck as sd

run = sd.generate("tiny.toml", "runs/tiny")
outcome = run.run(progress=False)
result = sd.analyze(run, progress=False)
print("module", sd.__file__)
print("plugin", sd.plugin_path())
print("state", run.status.state, outcome.state)
print("fields", dict(result.fields.sizes))
print("grains", len(run.universe().grains), run.manifest.container.n_grains)
print("thermo", list(run.thermo["phase"].unique()))
"""


@pytest.mark.integration
@pytest.mark.slow
def test_pip_install_into_a_clean_venv_runs_the_tiny_box(tmp_path):
    src = copy_source(tmp_path / "src")
    venv = tmp_path / "venv"
    env = clean_env()
    python = make_venv(venv, env)
    pip = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", str(src)], env=env, capture_output=True, text=True, timeout=900
    )
    assert pip.returncode == 0, pip.stderr[-3000:]

    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(REPO / "examples" / "tiny.toml", work / "tiny.toml")
    out = subprocess.run([str(python), "-c", SCRIPT], cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines() if " " in line)
    site = venv / "lib"
    assert Path(lines["module"]).is_relative_to(site)  # the installed package, not this checkout
    assert Path(lines["plugin"]).is_relative_to(site) and Path(lines["plugin"]).is_file()
    assert lines["state"] == "done done"
    assert "'x'" in lines["fields"] and "'y'" in lines["fields"]
    assert lines["grains"] == "50 50"  # MDAnalysis and pandas came with the install
    assert lines["thermo"] == "['settle', 'transient', 'average']"

    cli = subprocess.run(
        [str(venv / "bin" / "shakerdeck"), "status", "runs/tiny"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert cli.returncode == 0 and "done" in cli.stdout, cli.stderr[-2000:]
