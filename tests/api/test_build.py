"""The release route (issue 27): ``python -m build`` makes an sdist and, from it, a wheel; the sdist holds what a
build needs (the plugin's sources, the Jinja templates, the examples), the wheel carries the compiled plugin, and
the wheel installed into a clean virtualenv generates and runs the tiny box from the command line."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest
from helpers.clean_venv import REPO, clean_env, copy_source, make_venv

pytestmark = [pytest.mark.integration, pytest.mark.slow]

PLUGIN = "shakerdeck/plugins/gran_hertz_viscoelasticplugin.so"


def _tracked(folder: str, pattern: str) -> set[str]:
    """The files of this checkout's ``folder`` matching ``pattern``, relative to the repository."""
    return {str(p.relative_to(REPO)) for p in (REPO / folder).rglob(pattern) if p.is_file()}


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``python -m build`` of a copy of the source tree: ``dist/`` with one sdist and one wheel."""
    tmp = tmp_path_factory.mktemp("build")
    src = copy_source(tmp / "src")
    out = tmp / "dist"
    # both at once: build makes the sdist, then the wheel from the unpacked sdist (so an incomplete sdist fails)
    proc = subprocess.run(
        [sys.executable, "-m", "build", "--sdist", "--wheel", "--outdir", str(out), str(src)],
        env=clean_env(),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    return out


def test_the_sdist_holds_the_plugin_sources_templates_and_examples(dist: Path) -> None:
    (sdist,) = dist.glob("shakerdeck-*.tar.gz")
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    wanted = (
        _tracked("custom_pair", "*.cpp")
        | _tracked("custom_pair", "*.h")
        | _tracked("templates", "*.j2")
        | _tracked("examples", "*.toml")
        | {"LICENSE", "CITATION.cff", "README.md", "setup.py"}
    )
    assert wanted - names == set()
    assert not [n for n in names if n.endswith((".so", ".pyc"))]  # sources only


def test_the_wheel_carries_the_compiled_plugin_templates_and_examples(dist: Path) -> None:
    (wheel,) = dist.glob("shakerdeck-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        entry_points = next(zf.read(n).decode() for n in names if n.endswith(".dist-info/entry_points.txt"))
        with zf.open(PLUGIN) as fh:
            assert fh.read(4) == b"\x7fELF"
    templates = {"shakerdeck/" + t for t in _tracked("templates", "*.j2")}
    assert templates - names == set() and "shakerdeck/examples/tiny.toml" in names
    assert "shakerdeck/py.typed" in names
    assert "shakerdeck = shakerdeck.cli:main" in entry_points and "lammps.plugins" in entry_points


def test_the_wheel_in_a_clean_venv_generates_and_runs_the_tiny_box(dist: Path, tmp_path: Path) -> None:
    (wheel,) = dist.glob("shakerdeck-*.whl")
    env = clean_env()
    python = make_venv(tmp_path / "venv", env)
    pip = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", str(wheel)], env=env, capture_output=True, text=True, timeout=900
    )
    assert pip.returncode == 0, pip.stderr[-3000:]
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(REPO / "examples" / "tiny.toml", work / "tiny.toml")
    exe = tmp_path / "venv" / "bin" / "shakerdeck"
    for argv in (["generate", "tiny.toml", "-o", "runs/tiny"], ["run", "--no-progress", "runs/tiny"]):
        cli = subprocess.run([str(exe), *argv], cwd=work, env=env, capture_output=True, text=True, timeout=300)
        assert cli.returncode == 0, (cli.stdout + cli.stderr)[-3000:]
    status = json.loads((work / "runs" / "tiny" / "status.json").read_text())
    assert status["state"] == "done"
    where = subprocess.run(
        [str(python), "-c", "import shakerdeck as sd; print(sd.plugin_path())"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    plugin = Path(where.stdout.strip())
    assert plugin.is_relative_to(tmp_path / "venv" / "lib") and plugin.is_file()  # the wheel's, not this one's
