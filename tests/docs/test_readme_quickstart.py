"""The README's quick start is real (issue 27): its three commands and its Python block, run as written on
``examples/tiny.toml``, give an analysed run."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


def quick_start() -> tuple[list[list[str]], str]:
    """The ``sh`` commands and the ``python`` block of the README's "Quick start" section."""
    section = (REPO / "README.md").read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    sh = re.search(r"```sh\n(.*?)```", section, re.DOTALL)
    py = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    assert sh and py, "README.md: the Quick start section needs an sh and a python block"
    commands = [shlex.split(line, comments=True) for line in sh.group(1).splitlines() if line.strip()]
    return commands, py.group(1)


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "examples").mkdir()
    shutil.copy(REPO / "examples" / "tiny.toml", tmp_path / "examples" / "tiny.toml")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_quick_start_commands_run_as_written(work: Path) -> None:
    commands, _ = quick_start()
    assert [c[:2] for c in commands] == [[".venv/bin/shakerdeck", verb] for verb in ("generate", "run", "analyze")]
    for argv in commands:
        proc = subprocess.run(
            [sys.executable, "-m", "shakerdeck", *argv[1:]], cwd=work, capture_output=True, text=True, timeout=300
        )
        assert proc.returncode == 0, (argv, proc.stderr[-2000:])
    out = work / "runs" / "tiny" / "analysis"
    assert (out / "fig2.png").stat().st_size > 0
    assert "wall_band_uy" in json.loads((out / "pattern.json").read_text())


def test_the_quick_start_python_block_runs_as_written(work: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, code = quick_start()
    exec(compile(code, "README.md (Quick start)", "exec"), {})
    printed = capsys.readouterr().out.split()
    pattern = json.loads((work / "runs" / "tiny-py" / "analysis" / "pattern.json").read_text())
    assert float(printed[-1]) == pytest.approx(pattern["wall_band_uy"]["both"]["mean"])
