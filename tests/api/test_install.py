"""The install route into one's own environment (README, "Install into your own environment"): ``pip install`` of
the source tree into a clean virtualenv (no system site packages) builds the plugin against the ``lammps`` wheel,
and ``generate → run → analyze`` of ``examples/tiny.toml`` (and the way into the grains) then works there, from
Python and from the command."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
# what a source tree holds besides its sources: build outputs, environments, caches, run folders
LEFT_OUT = (".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".ruff_cache", "*.so",
            "runs", "demo-output", ".bench", "_build")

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
print("grains", len(run.universe().grains), run.manifest["container"]["n_grains"])
print("thermo", list(run.thermo["phase"].unique()))
"""


def _clean_env() -> dict[str, str]:
    """The environment a user's shell would have: no trace of this checkout's virtualenv or plugin."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "LAMMPS_PLUGIN_PATH", "SHAKERDECK_PLUGIN", "PYTHONHOME",
                         "PYTHONSTARTUP")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if not p.startswith(str(REPO / ".venv")))
    return env


@pytest.mark.integration
@pytest.mark.slow
def test_pip_install_into_a_clean_venv_runs_the_tiny_box(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(*LEFT_OUT))
    venv = tmp_path / "venv"
    env = _clean_env()
    base = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base, "-m", "venv", str(venv)], check=True, env=env, timeout=120)
    assert "include-system-site-packages = false" in (venv / "pyvenv.cfg").read_text()
    python = venv / "bin" / "python"
    pip = subprocess.run([str(python), "-m", "pip", "install", "-q", str(src)], env=env, capture_output=True,
                         text=True, timeout=900)
    assert pip.returncode == 0, pip.stderr[-3000:]

    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(REPO / "examples" / "tiny.toml", work / "tiny.toml")
    out = subprocess.run([str(python), "-c", SCRIPT], cwd=work, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines() if " " in line)
    site = venv / "lib"
    assert Path(lines["module"]).is_relative_to(site)          # the installed package, not this checkout
    assert Path(lines["plugin"]).is_relative_to(site) and Path(lines["plugin"]).is_file()
    assert lines["state"] == "done done"
    assert "'x'" in lines["fields"] and "'y'" in lines["fields"]
    assert lines["grains"] == "50 50"                           # MDAnalysis and pandas came with the install
    assert lines["thermo"] == "['settle', 'transient', 'average']"

    cli = subprocess.run([str(venv / "bin" / "shakerdeck"), "status", "runs/tiny"], cwd=work, env=env,
                         capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0 and "done" in cli.stdout, cli.stderr[-2000:]
