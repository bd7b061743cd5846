"""A clean virtualenv for the install tests (``tests/api/test_install.py``, ``tests/api/test_build.py``): the
source tree copied without its build outputs, an environment with no trace of this checkout, a venv without
system site packages."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# what a source tree holds besides its sources: build outputs, environments, caches, run folders
LEFT_OUT = (
    ".git",
    ".venv",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".pytest_cache",
    ".ruff_cache",
    "*.so",
    "runs",
    "demo-output",
    ".bench",
    "_build",
)


def clean_env() -> dict[str, str]:
    """The environment a user's shell would have: no trace of this checkout's virtualenv or plugin."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k
        not in ("PYTHONPATH", "VIRTUAL_ENV", "LAMMPS_PLUGIN_PATH", "SHAKERDECK_PLUGIN", "PYTHONHOME", "PYTHONSTARTUP")
    }
    env["PATH"] = os.pathsep.join(
        p for p in env.get("PATH", "").split(os.pathsep) if not p.startswith(str(REPO / ".venv"))
    )
    return env


def copy_source(dest: Path) -> Path:
    """This checkout's source tree, without :data:`LEFT_OUT`, copied to ``dest``."""
    shutil.copytree(REPO, dest, ignore=shutil.ignore_patterns(*LEFT_OUT))
    return dest


def make_venv(dest: Path, env: dict[str, str]) -> Path:
    """A fresh virtualenv at ``dest`` (no system site packages); returns its ``python``."""
    base = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base, "-m", "venv", str(dest)], check=True, env=env, timeout=120)
    assert "include-system-site-packages = false" in (dest / "pyvenv.cfg").read_text()
    return dest / "bin" / "python"
