"""A wheel built from the repository, installed into a fresh venv outside the checkout, has a working plugin."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow

DECK = """plugin load {plugin}
units cgs
dimension 2
atom_style sphere
atom_modify map array
comm_modify vel yes
region box block 0 10 0 10 -0.5 0.5 units box
create_box 1 box
create_atoms 1 single 4 5 0 units box
create_atoms 1 single 5.8 5.1 0 units box
set type 1 diameter 2.0
set type 1 density 2.0
pair_style gran/hertz/viscoelastic limit_damping
pair_coeff * * 1e8 0 1e-4 1e3 0.5
velocity all set 0 0 0 units box
set atom 2 vx -10
fix 1 all nve/sphere
run 100
print "VX1 $(vx[1])"
"""


def test_wheel_in_fresh_venv(tmp_path: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(
        REPO,
        src,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "build", "dist", "*.egg-info", "*.so", "__pycache__", ".pytest_cache", "runs"
        ),
    )
    wheels = tmp_path / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(src)], check=True, timeout=900
    )
    (wheel,) = wheels.glob("shakerdeck-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "shakerdeck/plugins/gran_hertz_viscoelasticplugin.so" in names
    assert any(n.startswith("shakerdeck/templates/") for n in names) or not (REPO / "templates").exists()

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", str(wheel)], check=True, timeout=900)

    out = subprocess.run(
        [str(venv / "bin" / "shakerdeck"), "plugin", "--path"], capture_output=True, text=True, check=True, cwd=tmp_path
    )
    plugin = Path(out.stdout.strip())
    assert plugin.is_absolute() and plugin.is_file()
    assert venv in plugin.parents, f"{plugin} is not the installed copy"

    deck = tmp_path / "in.check"
    deck.write_text(DECK.format(plugin=plugin))
    run = subprocess.run(
        [str(venv / "bin" / "lmp"), "-in", str(deck), "-log", "none"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout[-2000:]
    # the spheres collided: sphere 1 (started at rest) was pushed to -x
    (vx1,) = [float(line.split()[1]) for line in run.stdout.splitlines() if line.startswith("VX1 ")]
    assert vx1 < 0

    # the wheel's lmp finds the plugin through the lammps.plugins entry point, without `plugin load`
    deck.write_text(DECK.format(plugin=plugin).replace(f"plugin load {plugin}\n", ""))
    auto = subprocess.run(
        [str(venv / "bin" / "lmp"), "-in", str(deck), "-log", "none"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert auto.returncode == 0, auto.stdout[-2000:]
    assert f"Loaded 1 plugins from {plugin.parent}" in auto.stdout
